#!/usr/bin/python3
"""One run's plots, the paper's triplet (sec. IV-B figures): trajectories overlaid after alignment,
position error against distance travelled, error histogram with the chi-square fit; plus the
unaligned error against truth over time and distance when truth_samples.csv is present.

Input folder (written by tamar::eval::writeRunPlotInput): meta.csv (key,value), and any of
paper_samples.csv, ate_samples.csv, truth_samples.csv. A top-down map image is drawn under the
trajectories when meta.csv gives background and its world extents (ENU metres).

usage: /usr/bin/python3 plot_run.py --input DIR --output DIR [--input DIR --output DIR ...]
Several pairs are plotted by one interpreter (matplotlib's import costs about half a second); a
pair that fails is reported on stderr ("error: INPUT: ...") and the others are still drawn; the
exit status is then 2.
"""
import argparse
import os
import sys

import tamar_plot_common as c


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--input", required=True, action="append")
    ap.add_argument("--output", required=True, action="append")
    args = ap.parse_args()
    if len(args.input) != len(args.output):
        c.fail("--input and --output must come in pairs")
    failed = 0
    for input_dir, output_dir in zip(args.input, args.output):
        try:
            plot_one(argparse.Namespace(input=input_dir, output=output_dir))
        except SystemExit:  # c.fail() has written the reason
            failed += 1
            sys.stderr.write(f"error: {input_dir}: not plotted\n")
        except Exception as err:  # noqa: BLE001 - one bad input must not cost the others their plots
            failed += 1
            sys.stderr.write(f"error: {input_dir}: {type(err).__name__}: {err}\n")
        finally:
            c.plt.close("all")
    if failed:
        sys.exit(2)


def plot_one(args):
    meta_path = os.path.join(args.input, "meta.csv")
    meta_cols = c.read_csv(meta_path, ["key", "value"])
    meta = dict(zip(meta_cols["key"], meta_cols["value"]))
    title = meta.get("title", "run")
    os.makedirs(args.output, exist_ok=True)

    # The triplet comes from the paper metric when present, else from the ATE alignment.
    paper = os.path.join(args.input, "paper_samples.csv")
    ate = os.path.join(args.input, "ate_samples.csv")
    src, label = None, None
    if os.path.exists(paper):
        src, label = paper, "paper metric (affine fit, eq. 19)"
    elif os.path.exists(ate):
        src, label = ate, "ATE (" + meta.get("ate_alignment", "?") + " alignment)"
    if src:
        cols = c.read_csv(src, ["distance_m", "ref_x_m", "ref_y_m", "est_x_m", "est_y_m", "error_m"])
        d = c.floats(src, cols, "distance_m")
        rx, ry = c.floats(src, cols, "ref_x_m"), c.floats(src, cols, "ref_y_m")
        ex, ey = c.floats(src, cols, "est_x_m"), c.floats(src, cols, "est_y_m")
        e = c.floats(src, cols, "error_m")
        if not e:
            c.fail(f"{src}: no samples")

        fig, ax = c.plt.subplots(figsize=(7, 6))
        if "background" in meta:
            img_path = meta["background"]
            try:
                img = c.plt.imread(img_path)
            except (OSError, ValueError) as err:
                c.fail(f"background image '{img_path}': {err}")
            ext = [float(meta[k]) for k in ("background_x_min_m", "background_x_max_m",
                                            "background_y_min_m", "background_y_max_m")]
            ax.imshow(img, extent=ext, origin="upper", zorder=0)
        ax.plot(rx, ry, color="tab:blue", lw=2.0, label="reference (GPS / truth)", zorder=2)
        ax.plot(ex, ey, color="tab:red", lw=1.5, label="estimate, aligned", zorder=3)
        ax.plot(rx[0], ry[0], "o", color="k", ms=6, label="start of the evaluated span (u = 0)", zorder=4)
        span = max(max(rx + ex) - min(rx + ex), max(ry + ey) - min(ry + ey), 1.0)
        pad = max(10.0, 0.15 * span)
        ax.set_xlim(min(rx + ex) - pad, max(rx + ex) + pad)
        ax.set_ylim(min(ry + ey) - pad, max(ry + ey) + pad)
        ax.set_xlabel("east x (m)")
        ax.set_ylabel("north y (m)")
        ax.set_aspect("equal", adjustable="box")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
        ax.set_title(f"{title}: trajectories, {label}")
        c.save(fig, os.path.join(args.output, "trajectories.png"))

        fig, ax = c.plt.subplots(figsize=(7, 4))
        ax.plot(d, e, color="tab:red", lw=1.2)
        ax.set_xlabel("distance travelled (m)")
        ax.set_ylabel("position error (m)")
        ax.set_xlim(0, max(d) if max(d) > 0 else 1)
        ax.set_ylim(bottom=0)
        ax.grid(True, alpha=0.3)
        ax.set_title(f"{title}: error vs distance (max {max(e):.2f} m, mean {sum(e) / len(e):.2f} m)")
        c.save(fig, os.path.join(args.output, "error_vs_distance.png"))

        fig, ax = c.plt.subplots(figsize=(7, 4))
        ax.hist(e, bins=30, density=True, color="tab:gray", alpha=0.7, label="samples")
        fit = None
        if "chi2_dof" in meta:
            fit = float(meta["chi2_dof"]), float(meta["chi2_scale_m"])
        else:
            fit = c.fit_chi2_moments(e)
        if fit:
            hi = max(e)
            xs = [hi * (k + 0.5) / 200.0 for k in range(200)]
            ax.plot(xs, [c.chi2_pdf(x, *fit) for x in xs], color="tab:blue", lw=2,
                    label=f"c·χ²(k): k={fit[0]:.2f}, c={fit[1]:.3g} m")
        if "rayleigh_sigma_m" in meta:
            sg = float(meta["rayleigh_sigma_m"])
            hi = max(e)
            xs = [hi * (k + 0.5) / 200.0 for k in range(200)]
            ax.plot(xs, [x / sg ** 2 * c.math.exp(-x * x / (2 * sg * sg)) for x in xs], "--", color="tab:green",
                    lw=1.5, label=f"Rayleigh (2D Gaussian): σ={sg:.3g} m")
        ax.set_xlabel("position error (m)")
        ax.set_ylabel("density (1/m)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
        ax.set_title(f"{title}: error distribution (n={len(e)})")
        c.save(fig, os.path.join(args.output, "error_histogram.png"))

    truth = os.path.join(args.input, "truth_samples.csv")
    if os.path.exists(truth):
        cols = c.read_csv(truth, ["t_s", "distance_m", "error_m"])
        t = c.floats(truth, cols, "t_s")
        d = c.floats(truth, cols, "distance_m")
        e = c.floats(truth, cols, "error_m")
        if not e:
            c.fail(f"{truth}: no samples")
        fig, (a1, a2) = c.plt.subplots(1, 2, figsize=(11, 4))
        a1.plot([x - t[0] for x in t], e, color="tab:red")
        a1.set_xlabel("time since start (s)")
        a1.set_ylabel("unaligned position error (m)")
        a2.plot(d, e, color="tab:red")
        a2.set_xlabel("distance travelled (m)")
        a2.set_ylabel("unaligned position error (m)")
        for a in (a1, a2):
            a.grid(True, alpha=0.3)
            a.set_ylim(bottom=0)
        pct = meta.get("truth_final_error_pct")
        fig.suptitle(f"{title}: against truth, final {e[-1]:.2f} m" + (f" ({float(pct):.2f} % of distance)" if pct else ""))
        c.save(fig, os.path.join(args.output, "truth_error.png"))


if __name__ == "__main__":
    main()
