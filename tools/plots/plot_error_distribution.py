#!/usr/bin/python3
"""Monte-Carlo error distribution over many runs (the paper's Fig. "position error distribution
obtained from 8 routes"): histogram of every sample of every run, with a scaled chi-square fit
(maximum likelihood when --dof/--scale are given by tamar::eval::fitChiSquare, else moments).

Input CSV with a header and the columns run,error_m (one row per sample).

usage: /usr/bin/python3 plot_error_distribution.py --input errors.csv --output out.png [--title T]
"""
import argparse

import tamar_plot_common as c


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--input", required=True)
    ap.add_argument("--output", required=True)
    ap.add_argument("--title", default="position error distribution")
    ap.add_argument("--bins", type=int, default=40)
    ap.add_argument("--dof", type=float)
    ap.add_argument("--scale", type=float)
    args = ap.parse_args()
    cols = c.read_csv(args.input, ["run", "error_m"])
    e = c.floats(args.input, cols, "error_m")
    if not e:
        c.fail(f"{args.input}: no samples")
    if any(x < 0 for x in e):
        c.fail(f"{args.input}: negative error_m")
    runs = len(set(cols["run"]))
    fig, ax = c.plt.subplots(figsize=(7, 4.5))
    ax.hist(e, bins=args.bins, density=True, color="tab:gray", alpha=0.7, label=f"{len(e)} samples, {runs} runs")
    fit = (args.dof, args.scale) if args.dof and args.scale else c.fit_chi2_moments(e)
    if fit:
        hi = max(e)
        xs = [hi * (k + 0.5) / 300.0 for k in range(300)]
        ax.plot(xs, [c.chi2_pdf(x, *fit) for x in xs], color="tab:blue", lw=2,
                label=f"c·χ²(k): k={fit[0]:.2f}, c={fit[1]:.3g} m")
    ax.set_xlabel("position error (m)")
    ax.set_ylabel("density (1/m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    ax.set_title(args.title)
    c.save(fig, args.output)


if __name__ == "__main__":
    main()
