#!/usr/bin/env python3
"""Fits the accuracy model's per-term constants to the study's measurements (BENCHMARKS.md,
"Issue 21"; render/src/scene/accuracy_model.cpp).

    bench/fit_accuracy.py TERMS_CSV [MEASURED_CSV] [--quantile Q]

(It needs NumPy and SciPy, which the test dependencies leave out: on Debian 12,
`apt-get install python3-numpy python3-scipy`, and run it with /usr/bin/python3.)

TERMS_CSV is a cells CSV of shadepipe_accuracy_study (--cells): every grid cell's predicted
error split by term, under the model's current constants. MEASURED_CSV (default: TERMS_CSV
itself) gives each cell's measured error; pass the cells CSV of an earlier full run with the
terms of `shadepipe_accuracy_study --model-only` to refit without rendering again.

The fit: one multiplier per term (the edge terms per sample count, meshes and exact spheres
apart) such that the prediction stays above the measurement in about Q of the cells (default
0.99: with the fourth to sixth passes' terms that keeps the choices within their budgets in
99 % of the study's cases; 0.98 did not, BENCHMARKS.md): a quantile regression of the
measured error on the terms, each cell weighted by 1 / measured so that small errors count
as much as large ones, solved as a linear program.
Cells measured under 0.005 levels (quantisation noise) are left out. The terms named by
--keep (default "highlight,flat,edge_bend msaa 1") are not fitted but kept as they are: the
highlight and flat shading make a fifth of the prediction in too few cells (a dozen, none)
for the fit to see them, and the curved silhouette at one sample goes, like the edge term,
with contrast x length, so the fit cannot tell the two apart (left free, it trades one for
the other). (The Lambert term was kept too until its fourth-pass shape, the visible
surface's diffuse colour instead of the lights' full strengths, made it fit.)
It prints the multipliers (new constant = old constant x multiplier) and, before and after,
the share of cells the prediction bounds and the spread of measured / predicted.
"""
import argparse
import csv
import sys

import numpy as np
from scipy.optimize import linprog

# The study's term columns (shadepipe/accuracy.hpp, accuracy_terms()).
TERMS = ["edge", "edge_exact", "edge_bend", "chord", "facets", "highlight", "lambert", "flat",
         "planar", "spot", "spot_smear", "terminator", "terminator_smear", "sampling"]


def features(row):
    """The columns the fit scales: the edge terms split by sample count (meshes and exact
    spheres apart), every other term as it is."""
    t = {k: float(row[k]) for k in TERMS}
    multi = row["msaa"] != "1"
    return {
        "edge msaa 1": 0.0 if multi else t["edge"],
        "edge msaa 4": t["edge"] if multi else 0.0,
        "edge_exact msaa 1": 0.0 if multi else t["edge_exact"],
        "edge_exact msaa 4": t["edge_exact"] if multi else 0.0,
        "edge_bend msaa 1": 0.0 if multi else t["edge_bend"],
        "edge_bend msaa 4": t["edge_bend"] if multi else 0.0,
        **{k: t[k] for k in TERMS[3:]},
    }


def load(terms_path, measured_path):
    key = lambda r: (r["scene"], r["config"], r["msaa"])  # noqa: E731
    with open(measured_path, newline="") as f:
        measured = {key(r): float(r["measured"]) for r in csv.DictReader(f) if r["measured"]}
    names, rows, m = None, [], []
    with open(terms_path, newline="") as f:
        for r in csv.DictReader(f):
            value = measured.get(key(r))
            if value is None or value <= 0.005:
                continue
            x = features(r)
            names = list(x)
            rows.append(list(x.values()))
            m.append(value)
    return names, np.array(rows), np.array(m)


def fit(x, target, m, q):
    """Weighted quantile regression of target on x, non-negative coefficients, weights
    1 / m: min sum w pinball_q."""
    n, p = x.shape
    w = 1.0 / m
    cost = np.concatenate([np.zeros(p), w * q, w * (1.0 - q)])
    a_eq = np.hstack([x, np.eye(n), -np.eye(n)])
    res = linprog(cost, A_eq=a_eq, b_eq=target, bounds=[(0, None)] * (p + 2 * n), method="highs")
    if not res.success:
        sys.exit(f"fit_accuracy: the linear program failed: {res.message}")
    return res.x[:p]


def report(label, predicted, m):
    ratio = m / predicted
    print(f"{label}: bounds {np.mean(predicted >= m) * 100:.1f} % of {len(m)} cells; "
          f"measured / predicted median {np.median(ratio):.2f}, p90 {np.quantile(ratio, 0.9):.2f}, "
          f"p99 {np.quantile(ratio, 0.99):.2f}, max {ratio.max():.2f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("terms")
    ap.add_argument("measured", nargs="?")
    ap.add_argument("--quantile", type=float, default=0.99)
    ap.add_argument("--keep", default="highlight,flat,edge_bend msaa 1")
    args = ap.parse_args()
    names, x, m = load(args.terms, args.measured or args.terms)
    kept = args.keep.split(",")
    used = np.array([n not in kept and x[:, i].any() for i, n in enumerate(names)])
    k = np.ones(len(names))
    k[used] = fit(x[:, used], m - x[:, ~used].sum(axis=1), m, args.quantile)
    report("current constants", x.sum(axis=1), m)
    report("fitted", x @ k, m)
    for name, value, u in zip(names, k, used):
        print(f"  {name:18s} x {value:.3f}" + ("" if u else "  (kept)"))


if __name__ == "__main__":
    main()
