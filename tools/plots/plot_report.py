#!/usr/bin/python3
"""A run's overview figures, every estimator side by side (the run report's first section):

  overview_map.png            truth, the GPS fixes given to the estimators, those withheld from
                              them (outage, dropouts; drawn apart and labelled "withheld"), planned
                              route, the outage start and end and every estimator UNALIGNED, over
                              the top-down map; left the whole run, right the outage
  overview_map.json           what the map drew: counts of received and withheld fixes
  truth_error_overlay.png     unaligned error against truth vs distance travelled in the outage
  paper_metric_overlay.png    the paper's metric (affine-aligned, sec. IV-A) vs distance, with its
                              floor (the true track scored against the noisy GPS)

Input: the run folder as tamar run writes it: metrics.json (outage, map, route), truth.tum,
gps.tum (every epoch's measurement), gps_received.tum (the fixes the estimators were given; when
absent, those outside the outage window), <estimator>.tum, plots/<estimator>/{truth,paper}_samples.csv and
plots/paper_floor/paper_samples.csv (those present). --estimators gives the order (ours first);
--baseline names the dead-reckoning baseline, drawn dashed.

usage: /usr/bin/python3 plot_report.py --run DIR --estimators a,b,c [--baseline NAME] [--output DIR]
"""
import argparse
import json
import math
import os

import tamar_plot_common as c

PALETTE = ["tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:pink",
           "tab:olive", "tab:cyan"]


def read_tum(path):
    """(t_s, x, y) lists of a TUM file; empty when absent."""
    t, x, y = [], [], []
    if not os.path.exists(path):
        return t, x, y
    with open(path) as f:
        for n, line in enumerate(f, start=1):
            s = line.strip()
            if not s or s.startswith("#"):
                continue
            v = s.split()
            if len(v) < 4:
                c.fail(f"{path}:{n}: expected 8 TUM fields")
            try:
                vals = [float(a) for a in v[:3]]
            except ValueError:
                c.fail(f"{path}:{n}: not numbers")
            t.append(vals[0])
            x.append(vals[1])
            y.append(vals[2])
    return t, x, y


def samples(path, cols):
    if not os.path.exists(path):
        return None
    d = c.read_csv(path, cols)
    return [c.floats(path, d, k) for k in cols]


def style(i, name, baseline):
    if name == baseline:
        return dict(color="k", ls="--", lw=1.6, label=f"{name} (baseline)")
    return dict(color=PALETTE[i % len(PALETTE)], ls="-", lw=1.6 if i else 2.2, label=name)


def at_time(t, x, y, ts):
    """Position of a track at its sample nearest to ts (None for an empty track)."""
    if not t:
        return None
    k = min(range(len(t)), key=lambda i: abs(t[i] - ts))
    return x[k], y[k]


def bounds(xs, ys, margin_frac, min_margin):
    lo_x, hi_x, lo_y, hi_y = min(xs), max(xs), min(ys), max(ys)
    m = max(min_margin, margin_frac * max(hi_x - lo_x, hi_y - lo_y))
    return lo_x - m, hi_x + m, lo_y - m, hi_y + m


def draw_map(ax, meta, run, names, baseline, tracks, truth, gps, window, zoom):
    bg = meta.get("map")
    if bg and os.path.exists(os.path.join(run, bg.get("image", ""))):
        img = c.plt.imread(os.path.join(run, bg["image"]))
        ax.imshow(img, extent=[bg["x_min_m"], bg["x_max_m"], bg["y_min_m"], bg["y_max_m"]], origin="upper", zorder=0)
    route = meta.get("route_enu_m")
    if route:
        ax.plot([p[0] for p in route], [p[1] for p in route], "--", color="yellow", lw=1.2, zorder=1,
                label="planned route")
    tt, tx, ty = truth
    ax.plot(tx, ty, color="k", lw=2.6, zorder=2, label="truth")
    (rt, rx, ry), (wt, wx, wy) = gps
    gx, gy = rx + wx, ry + wy
    if rx:
        ax.plot(rx, ry, "o", color="white", mec="k", mew=0.5, ms=4, alpha=0.8, zorder=3,
                label="GPS fixes (to the estimators)")
    if wx:
        ax.plot(wx, wy, "x", color="0.45", mew=1.0, ms=4, alpha=0.9, zorder=3,
                label="GPS withheld (not given to the estimators)")
    for i, n in enumerate(names):
        t, x, y = tracks[n]
        if x:
            st = style(i, n, baseline)
            ax.plot(x, y, zorder=4, **{**st, "label": st["label"] + " (unaligned)"})
    if tx:
        ax.plot(tx[0], ty[0], "o", color="white", mec="k", ms=7, zorder=6, label="start of run")
    if window:
        s = at_time(tt, tx, ty, window[0])
        e = at_time(tt, tx, ty, window[1])
        if s:
            ax.plot(*s, "v", color="yellow", mec="k", ms=11, zorder=7, label=f"GPS lost ({window[0]:.0f} s)")
        if e:
            ax.plot(*e, "^", color="lime", mec="k", ms=11, zorder=7, label=f"outage end ({window[1]:.0f} s)")
    if zoom and window:
        pts = [(x, y) for t, x, y in zip(tt, tx, ty) if window[0] - 1 <= t <= window[1] + 1]
        if pts:
            lims = bounds([p[0] for p in pts], [p[1] for p in pts], 0.25, 20.0)
        else:
            lims = bounds(tx, ty, 0.05, 20.0)
    else:
        lims = bounds(tx + gx, ty + gy, 0.08, 30.0)
    ax.set_xlim(lims[0], lims[1])
    ax.set_ylim(lims[2], lims[3])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("east x (m)")
    ax.set_ylabel("north y (m)")
    ax.grid(True, alpha=0.3)


def split_gps(run, window):
    """(received, withheld) fixes, each (t, x, y): received are those in gps_received.tum (what the
    estimators were given), withheld the other epochs of gps.tum; without gps_received.tum (older
    runs), withheld are the epochs inside the outage window."""
    t, x, y = read_tum(os.path.join(run, "gps.tum"))
    received_path = os.path.join(run, "gps_received.tum")
    if os.path.exists(received_path):
        given = set(round(s, 6) for s in read_tum(received_path)[0])
        keep = [round(s, 6) in given for s in t]
    else:
        keep = [not (window and window[0] <= s < window[1]) for s in t]
    pick = lambda k: ([a for a, m in zip(t, keep) if m == k], [a for a, m in zip(x, keep) if m == k],
                      [a for a, m in zip(y, keep) if m == k])
    return pick(True), pick(False)


def overview_map(run, meta, names, baseline, out):
    tracks = {n: read_tum(os.path.join(run, n + ".tum")) for n in names}
    truth = read_tum(os.path.join(run, "truth.tum"))
    if not truth[0]:
        c.fail(f"{run}/truth.tum: missing or empty")
    o = meta.get("outage", {})
    window = None
    if o.get("distance_m", 0) and o.get("distance_m", 0) > 0:
        window = (o["start_s"], o["end_s"])  # TUM stamps are simulation seconds, as the outage
    gps = split_gps(run, window)
    received, withheld = gps
    with open(os.path.splitext(out)[0] + ".json", "w") as f:
        json.dump({"gps_received": len(received[0]), "gps_withheld": len(withheld[0]),
                   "gps_withheld_t_s": [min(withheld[0]), max(withheld[0])] if withheld[0] else None,
                   "gps_received_source": "gps_received.tum" if os.path.exists(os.path.join(run, "gps_received.tum"))
                   else "gps.tum outside the outage window"}, f, indent=1)
    fig, (a1, a2) = c.plt.subplots(1, 2, figsize=(15, 7.2))
    draw_map(a1, meta, run, names, baseline, tracks, truth, gps, window, zoom=False)
    a1.set_title("whole run, every estimator unaligned")
    draw_map(a2, meta, run, names, baseline, tracks, truth, gps, window, zoom=True)
    a2.set_title("the GPS outage (zoom)" if window else "no outage")
    h, lab = a1.get_legend_handles_labels()
    fig.legend(h, lab, loc="lower center", ncol=min(5, len(lab)), fontsize=10, frameon=True)
    fig.suptitle(f"{meta.get('scenario', 'run')} seed {meta.get('seed', '?')}: tracks against truth, no alignment",
                 fontsize=13)
    fig.tight_layout(rect=(0, 0.13, 1, 0.95))
    fig.savefig(out, dpi=100)
    c.plt.close(fig)


def overlay(run, names, baseline, kind, out, meta):
    fig, ax = c.plt.subplots(figsize=(11, 5.5))
    drawn = 0
    positive = True
    for i, n in enumerate(names):
        s = samples(os.path.join(run, "plots", n, kind + "_samples.csv"), ["distance_m", "error_m"])
        if not s or not s[0]:
            continue
        d, e = s
        positive = positive and min(e) > 0
        ax.plot(d, e, **style(i, n, baseline))
        drawn += 1
    if kind == "paper":
        f = samples(os.path.join(run, "plots", "paper_floor", "paper_samples.csv"), ["distance_m", "error_m"])
        if f and f[0]:
            ax.plot(f[0], f[1], color="tab:gray", lw=1.2, alpha=0.8,
                    label="paper_floor: truth scored against GPS")
            positive = positive and min(f[1]) > 0
    if drawn == 0:
        ax.text(0.5, 0.5, "no estimator could be evaluated", ha="center", va="center", transform=ax.transAxes)
    elif kind == "truth" and positive:
        ax.set_yscale("log")  # a lost estimator is 100x off a good one: both must stay readable
    else:
        ax.set_ylim(bottom=0)
    ax.set_xlabel("distance travelled in the outage (m)")
    if kind == "truth":
        ax.set_ylabel("unaligned position error against truth (m)")
        ax.set_title("error against truth, no alignment (what a navigator suffers)")
    else:
        ax.set_ylabel("paper-metric error (m)")
        ax.set_title("the paper's metric: error after a 2D affine fit to GPS (sec. IV-A; cannot rank estimators)")
    ax.grid(True, which="both", alpha=0.3)
    if drawn:
        ax.legend(loc="best", fontsize=10)
    c.save(fig, out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", required=True)
    ap.add_argument("--estimators", required=True)
    ap.add_argument("--baseline", default="deadreckoning")
    ap.add_argument("--output")
    args = ap.parse_args()
    out = args.output or args.run
    os.makedirs(out, exist_ok=True)
    try:
        with open(os.path.join(args.run, "metrics.json")) as f:
            meta = json.load(f)
    except (OSError, ValueError) as e:
        c.fail(f"{args.run}/metrics.json: {e}")
    names = [n for n in args.estimators.split(",") if n]
    c.plt.rcParams.update({"font.size": 11})
    overview_map(args.run, meta, names, args.baseline, os.path.join(out, "overview_map.png"))
    overlay(args.run, names, args.baseline, "truth", os.path.join(out, "truth_error_overlay.png"), meta)
    overlay(args.run, names, args.baseline, "paper", os.path.join(out, "paper_metric_overlay.png"), meta)


if __name__ == "__main__":
    main()
