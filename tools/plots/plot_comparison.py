#!/usr/bin/python3
"""Estimator comparison: one box plot per estimator of a per-run figure (e.g. the paper metric's
max error, or the final error in % of distance), runs as points over the boxes.

Input CSV with a header and the columns estimator,run,value (one row per run and estimator).

usage: /usr/bin/python3 plot_comparison.py --input runs.csv --output out.png [--title T] [--ylabel L]
"""
import argparse

import tamar_plot_common as c


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--input", required=True)
    ap.add_argument("--output", required=True)
    ap.add_argument("--title", default="estimator comparison")
    ap.add_argument("--ylabel", default="error (m)")
    args = ap.parse_args()
    cols = c.read_csv(args.input, ["estimator", "run", "value"])
    vals = c.floats(args.input, cols, "value")
    if not vals:
        c.fail(f"{args.input}: no rows")
    names = []
    groups = {}
    for name, v in zip(cols["estimator"], vals):
        if name not in groups:
            names.append(name)
            groups[name] = []
        groups[name].append(v)
    fig, ax = c.plt.subplots(figsize=(max(5, 1.6 * len(names) + 2), 4.5))
    data = [groups[n] for n in names]
    ax.boxplot(data, showmeans=True)
    ax.set_xticks(range(1, len(names) + 1))
    ax.set_xticklabels([f"{n}\n(n={len(groups[n])})" for n in names])
    for i, d in enumerate(data, start=1):
        ax.plot([i] * len(d), d, ".", color="tab:blue", alpha=0.4)
    ax.set_ylabel(args.ylabel)
    ax.grid(True, axis="y", alpha=0.3)
    ax.set_title(args.title)
    c.save(fig, args.output)


if __name__ == "__main__":
    main()
