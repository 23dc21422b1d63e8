"""Shared helpers for Tamar's plot scripts (Debian's matplotlib on /usr/bin/python3, Agg backend)."""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")  # headless: no display, no GUI toolkit
import matplotlib.pyplot as plt  # noqa: E402


def fail(msg):
    sys.stderr.write("error: " + msg + "\n")
    sys.exit(2)


def read_csv(path, required):
    """Rows of a CSV with a header as a dict of column -> list of str; checks required columns."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        fail(f"{path}: cannot read ({e.strerror})")
    if not rows:
        fail(f"{path}: empty file (expected a header line)")
    header = [h.strip() for h in rows[0]]
    for col in required:
        if col not in header:
            fail(f"{path}:1: missing column '{col}' (have {', '.join(header)})")
    cols = {h: [] for h in header}
    for n, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        if len(row) != len(header):
            fail(f"{path}:{n}: {len(row)} fields, header has {len(header)}")
        for h, v in zip(header, row):
            cols[h].append(v.strip())
    return cols


def floats(path, cols, name):
    out = []
    for n, v in enumerate(cols[name], start=2):
        try:
            x = float(v)
        except ValueError:
            fail(f"{path}:{n}: column '{name}': '{v}' is not a number")
        if not math.isfinite(x):
            fail(f"{path}:{n}: column '{name}' is not finite")
        out.append(x)
    return out


def chi2_pdf(x, dof, scale):
    """Density of scale * chi^2(dof) at x > 0."""
    if x <= 0.0:
        return 0.0
    a, th = 0.5 * dof, 2.0 * scale
    return math.exp((a - 1.0) * math.log(x) - x / th - math.lgamma(a) - a * math.log(th))


def fit_chi2_moments(errors):
    """Method-of-moments scaled chi-square: mean = k c, var = 2 k c^2."""
    n = len(errors)
    m = sum(errors) / n
    v = sum((e - m) ** 2 for e in errors) / n
    if m <= 0.0 or v <= 0.0:
        return None
    return 2.0 * m * m / v, v / (2.0 * m)


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
