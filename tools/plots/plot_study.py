#!/usr/bin/python3
"""A Monte-Carlo study's figures (the study report): for each metric, the distribution of every
estimator across runs (box plot with the runs as points), and for each --vary key a scatter of
the headline error against the value drawn for the run.

Input: runs.csv as tamar montecarlo writes it (run,seed,estimator,status, one column per metric,
vary.<key> per varied key). Non-finite or empty values (failed runs) are left out and counted.

usage: /usr/bin/python3 plot_study.py --input runs.csv --output DIR --estimators a,b
           --metrics m1,m2 [--vary k1,k2] [--scatter-metric truth.final_m] [--baseline NAME]
Writes DIR/study_<metric>.png per metric and DIR/scatter_<key>.png per varied key.
"""
import argparse
import math
import os

import tamar_plot_common as c

PALETTE = ["tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:pink",
           "tab:olive", "tab:cyan"]
UNITS = {"_m": "m", "_pct": "% of distance", "_ms": "ms", "_mps": "m/s", "_deg": "deg"}


def label(metric):
    for suffix, unit in UNITS.items():
        if metric.endswith(suffix):
            return f"{metric} ({unit})"
    return metric


def colour(i, name, baseline):
    return "k" if name == baseline else PALETTE[i % len(PALETTE)]


def values(cols, metric, est, name):
    """(run index list, value list) of one estimator for one metric, finite values only."""
    runs, vals = [], []
    for r, e, v in zip(cols["run"], cols["estimator"], cols[metric]):
        if e != est:
            continue
        try:
            x = float(v)
        except ValueError:
            continue
        if math.isfinite(x):
            runs.append(r)
            vals.append(x)
    return runs, vals


def box(cols, metric, names, baseline, out):
    fig, ax = c.plt.subplots(figsize=(max(6.5, 1.7 * len(names) + 2.5), 5))
    data, ticks = [], []
    for n in names:
        _, v = values(cols, metric, n, n)
        total = sum(1 for e in cols["estimator"] if e == n)
        data.append(v if v else [float("nan")])
        ticks.append(f"{n}{' (baseline)' if n == baseline else ''}\nn={len(v)}" + (f" of {total}" if len(v) != total else ""))
    ax.boxplot(data, showmeans=True, widths=0.5)
    for i, (n, v) in enumerate(zip(names, data), start=1):
        ax.plot([i] * len(v), v, "o", color=colour(i - 1, n, baseline), alpha=0.55, ms=5)
    ax.set_xticks(range(1, len(names) + 1))
    ax.set_xticklabels(ticks)
    ax.set_ylabel(label(metric))
    flat = [x for v in data for x in v if math.isfinite(x)]
    if flat and min(flat) > 0 and max(flat) / min(flat) > 30:
        ax.set_yscale("log")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    ax.set_title(f"{metric} across runs (box: quartiles, line: median, triangle: mean)")
    c.save(fig, out)


def scatter(cols, key, metric, names, baseline, out):
    fig, ax = c.plt.subplots(figsize=(9, 5))
    positive = True
    for i, n in enumerate(names):
        xs, ys = [], []
        for e, xv, yv in zip(cols["estimator"], cols[key], cols[metric]):
            if e != n:
                continue
            try:
                x, y = float(xv), float(yv)
            except ValueError:
                continue
            if math.isfinite(x) and math.isfinite(y):
                xs.append(x)
                ys.append(y)
                positive = positive and y > 0
        if xs:
            ax.plot(xs, ys, "o", color=colour(i, n, baseline), ms=6, alpha=0.8,
                    label=n + (" (baseline)" if n == baseline else ""))
    if positive and ax.lines:
        ax.set_yscale("log")
    ax.set_xlabel(f"{key[len('vary.'):]} (drawn per run)")
    ax.set_ylabel(label(metric))
    ax.grid(True, which="both", alpha=0.3)
    if ax.lines:
        ax.legend(loc="best")
    ax.set_title(f"{metric} against the drawn {key[len('vary.'):]}")
    c.save(fig, out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--input", required=True)
    ap.add_argument("--output", required=True)
    ap.add_argument("--estimators", required=True)
    ap.add_argument("--metrics", required=True)
    ap.add_argument("--vary", default="")
    ap.add_argument("--scatter-metric", default="truth.final_m")
    ap.add_argument("--baseline", default="deadreckoning")
    args = ap.parse_args()
    names = [n for n in args.estimators.split(",") if n]
    metrics = [m for m in args.metrics.split(",") if m]
    vary = ["vary." + k for k in args.vary.split(",") if k]
    cols = c.read_csv(args.input, ["run", "estimator"] + metrics + vary + [args.scatter_metric])
    os.makedirs(args.output, exist_ok=True)
    c.plt.rcParams.update({"font.size": 11})
    for m in metrics:
        box(cols, m, names, args.baseline, os.path.join(args.output, f"study_{m}.png"))
    for k in vary:
        scatter(cols, k, args.scatter_metric, names, args.baseline,
                os.path.join(args.output, f"scatter_{k[len('vary.'):]}.png"))


if __name__ == "__main__":
    main()
