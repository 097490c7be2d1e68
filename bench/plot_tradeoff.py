#!/usr/bin/env python3
"""Plots shadepipe_tradeoff's CSV: error against render time, one panel per scene.

Each cell is a point (colour = shading, marker = msaa, size grows with tessellation); the
Pareto front (the column pareto_mean_abs, or pareto_pct_over_2 with --metric pct_over_2)
is drawn as a step line through its cells and labelled. Both axes are logarithmic; an
error of 0 is drawn at the bottom of the axis.

Usage: plot_tradeoff.py RESULTS.csv OUT.png [--metric mean_abs|pct_over_2]
"""

import argparse
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = {"flat": "tab:orange", "gouraud": "tab:green", "phong": "tab:blue",
           "phong-exact": "tab:red"}
MARKERS = {1: "o", 2: "D", 4: "s", 8: "^", 16: "v"}
LABELS = {
    "mean_abs": ("mean |error| (8-bit levels)", "pareto_mean_abs"),
    "pct_over_2": ("% pixels > 2 levels off", "pareto_pct_over_2"),
}


def read_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in ("slices", "stacks", "msaa", "width", "height", "max_diff"):
            r[k] = int(r[k])
        for k in ("median_ms", "mean_abs", "pct_over_2"):
            r[k] = float(r[k])
    return rows


def tess_label(r):
    if r["shading"] == "phong-exact":
        return "exact"
    return "as given" if r["slices"] == 0 else f"{r['slices']}x{r['stacks']}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--metric", choices=sorted(LABELS), default="mean_abs")
    args = ap.parse_args()

    rows = read_rows(args.csv)
    if not rows:
        sys.exit("plot_tradeoff.py: no cells in " + args.csv)
    ylabel, front_column = LABELS[args.metric]
    scenes = list(dict.fromkeys(r["scene"] for r in rows))

    fig, axes = plt.subplots(1, len(scenes), figsize=(5.4 * len(scenes), 5.0), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        cells = [r for r in rows if r["scene"] == scene]
        positive = [r[args.metric] for r in cells if r[args.metric] > 0]
        floor = min(positive) / 2 if positive else 1e-3

        def y(r):
            return max(r[args.metric], floor)

        for r in cells:
            size = 14 + 10 * math.log2(max(r["slices"], 8) / 8) if r["slices"] else 40
            ax.scatter(r["median_ms"], y(r), s=size, c=COLOURS.get(r["shading"], "grey"),
                       marker=MARKERS.get(r["msaa"], "x"), alpha=0.75, linewidths=0)

        front = sorted((r for r in cells if r[front_column] == "1"), key=lambda r: r["median_ms"])
        if front:
            ax.step([r["median_ms"] for r in front], [y(r) for r in front], where="post",
                    color="black", linewidth=1, zorder=1)
            for i, r in enumerate(front):
                ax.scatter(r["median_ms"], y(r), s=60, facecolors="none", edgecolors="black",
                           linewidths=1, zorder=3)
                ax.annotate(f"{r['shading'][0]} {tess_label(r)} m{r['msaa']}",
                            (r["median_ms"], y(r)), textcoords="offset points",
                            xytext=(5, 4) if i % 2 == 0 else (-4, -10),
                            ha="left" if i % 2 == 0 else "right", fontsize=6.5)
        ax.set_xscale("log")
        ax.margins(x=0.12, y=0.08)
        ax.set_yscale("log")
        ax.set_title(f"{scene} ({cells[0]['width']}x{cells[0]['height']})", fontsize=10)
        ax.set_xlabel("median warm render time (ms)")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", linewidth=0.3, alpha=0.5)

    handles = [plt.Line2D([], [], linestyle="", marker="o", color=c, label=s)
               for s, c in COLOURS.items()]
    handles += [plt.Line2D([], [], linestyle="", marker=MARKERS[m], color="grey",
                           label=f"msaa {m}")
                for m in sorted({r["msaa"] for r in rows}) if m in MARKERS]
    handles.append(plt.Line2D([], [], color="black", linewidth=1, marker="o",
                              markerfacecolor="none", label="Pareto front"))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8,
               frameon=False)
    fig.suptitle("shadepipe: error against the float64 reference vs. GL render time "
                 "(point size grows with tessellation; f/g/p = flat/gouraud/phong)",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 0.95))
    fig.savefig(args.png, dpi=90)


if __name__ == "__main__":
    main()
