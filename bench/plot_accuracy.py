#!/usr/bin/env python3
"""Predicted against measured error of the accuracy study (bench/accuracy_study.cpp).

    bench/plot_accuracy.py CELLS.csv SCENES.csv OUT.png

Left: every grid cell (grey) and the model's choice per budget (coloured), log-log, with
the diagonal: points below it are errors the model over-predicts (conservative), above it
errors it under-predicts. Right: the model's measured error against its budget per case,
with the share within the budget.
"""

import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def floats(rows, key):
    return [max(float(r[key]), 1e-4) for r in rows]


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    cells = list(csv.DictReader(open(sys.argv[1])))
    scenes = list(csv.DictReader(open(sys.argv[2])))
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 5.2))
    left.scatter(floats(cells, "predicted"), floats(cells, "measured"), s=4, c="0.7",
                 label=f"grid cells ({len(cells)})")
    budgets = sorted({float(r["budget"]) for r in scenes}, reverse=True)
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]
    for budget, colour in zip(budgets, colours):
        rows = [r for r in scenes if float(r["budget"]) == budget]
        left.scatter(floats(rows, "predicted"), floats(rows, "measured"), s=10, c=colour,
                     label=f"model choice, budget {budget:g}")
        right.scatter([budget * (0.8 + 0.4 * i / max(len(rows) - 1, 1))
                       for i in range(len(rows))], floats(rows, "measured"), s=8, c=colour)
        within = sum(1 for r in rows if r["within"] == "1")
        right.annotate(f"{within}/{len(rows)} within", (budget, budget * 1.15), ha="center",
                       fontsize=8)
        right.plot([budget * 0.75, budget * 1.25], [budget, budget], c="k", lw=1)
    lo, hi = 1e-3, 1e2
    left.plot([lo, hi], [lo, hi], c="k", lw=1, label="measured = predicted")
    for ax in (left, right):
        ax.set_xscale("log")
        ax.set_yscale("log")
    left.set_xlim(lo, hi)
    left.set_ylim(lo, hi)
    left.set_xlabel("predicted mean abs error (levels)")
    left.set_ylabel("measured mean abs error (levels)")
    left.set_title("accuracy model: predicted against measured")
    left.legend(fontsize=8, loc="upper left")
    right.set_xlabel("budget (levels; cases spread around it)")
    right.set_ylabel("measured error of the model's choice (levels)")
    right.set_title("model's choices against their budget (line: the budget)")
    fig.tight_layout()
    fig.savefig(sys.argv[3], dpi=110)


if __name__ == "__main__":
    main()
