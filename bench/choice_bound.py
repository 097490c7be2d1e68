#!/usr/bin/env python3
"""What the accuracy study's time criterion asks of any error model (BENCHMARKS.md, "Issue 21,
seventh pass").

    bench/choice_bound.py CELLS_CSV [PHASE_CSV]

CELLS_CSV is a cells CSV of shadepipe_accuracy_study (--cells): every grid cell of every
scene with its measured error, the model's prediction and its time (the head-to-head time
where the cell has one, else the first pass's). PHASE_CSV, from `shadepipe_accuracy_study
--phase`, has every grid cell measured again at 4 sub-pixel shifts of the camera.

Each case is a scene and a budget (2, 0.5, 0.1) where some grid cell meets the budget. A
predictor chooses, among the scene's grid cells, the fastest one it predicts within the
budget (or, where it predicts none, the one it predicts least); the case is within when
that cell's measured error is, and in time when that cell's time is at most 1.25 x the
fastest cell that measures within. (The service's plan chooses per object and can land
between grid cells, which this leaves out: with the model's own predictions the grid
choice is in time in fewer cases than the plan, 319 against 370 of 508 in the sixth pass.)

It prints, for the model's predictions and for predictors that know the measured error:
  - the oracle scaled by s: measured x s;
  - a noisy oracle, measured x exp(sigma z) x s (z standard normal, fixed seed), with the
    least s of a ladder that keeps 99 % of the cases within;
  - with PHASE_CSV, the phase-blind oracle: judged at every shift (times from CELLS_CSV),
    each cell predicted by its mean error over the 3 other shifts (what a model that knew
    everything but where the edges fall against the pixel grid could know), also with the
    least s of the ladder that keeps 99 % within; and the spread of each cell's error over
    the shifts.
"""
import collections
import csv
import math
import random
import sys

BUDGETS = [2.0, 0.5, 0.1]
SCALES = [1.0, 1.01, 1.02, 1.03, 1.04, 1.05, 1.1, 1.15, 1.2, 1.3, 1.4, 1.5, 1.6, 1.8, 2.0, 2.5]


def key(r):
    return (r["scene"], r["config"], r["msaa"])


def load_cells(path):
    cells = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            if not r["measured"]:
                continue
            cells[key(r)] = {
                "key": key(r),
                "scene": r["scene"],
                "measured": float(r["measured"]),
                "predicted": float(r["predicted"]),
                "ms": float(r["retimed_ms"] or r["min_ms"]),
                "msaa": int(r["msaa"]),
            }
    return cells


def choose(cells, budget, predict):
    """The fastest cell predicted within the budget, else the least predicted."""
    ok = [c for c in cells if predict(c) <= budget]
    if ok:
        return min(ok, key=lambda c: c["ms"])
    return min(cells, key=predict)


def judge(cases, predict, jumps=None):
    """cases: lists of cells (each with measured, ms and msaa) per (scene, budget). Returns
    (cases, within, in time); appends to `jumps` the cases out of time where no cell with
    the sample count of the fastest cell within the budget is predicted within it."""
    n = within = in_time = 0
    for cells, budget in cases:
        meeting = [c for c in cells if c["measured"] <= budget]
        if not meeting:
            continue
        best = min(meeting, key=lambda c: c["ms"])
        chosen = choose(cells, budget, predict)
        n += 1
        within += chosen["measured"] <= budget
        in_time += chosen["ms"] <= 1.25 * best["ms"]
        if (jumps is not None and chosen["ms"] > 1.25 * best["ms"]
                and not any(predict(c) <= budget for c in cells if c["msaa"] == best["msaa"])):
            jumps.append((cells, budget))
    return n, within, in_time


def line(label, result):
    n, within, in_time = result
    return (f"{label:44s} within {within}/{n} ({100.0 * within / n:.1f} %), "
            f"in time {in_time}/{n} ({100.0 * in_time / n:.1f} %)")


def least_scale(cases, predict_at):
    """The least s of SCALES whose predictor keeps 99 % of the cases within, and its result."""
    for s in SCALES:
        result = judge(cases, predict_at(s))
        if result[1] >= 0.99 * result[0]:
            return s, result
    return None, None


def quantile(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, int(q * len(values)))]


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    cells = load_cells(sys.argv[1])
    by_scene = collections.defaultdict(list)
    for c in cells.values():
        by_scene[c["scene"]].append(c)
    cases = [(by_scene[s], b) for s in sorted(by_scene, key=int) for b in BUDGETS]

    print(line("the model's predictions", judge(cases, lambda c: c["predicted"])))
    for s in (1.0, 1.05, 1.1, 1.2, 1.3):
        print(line(f"oracle x {s:g}", judge(cases, lambda c, s=s: c["measured"] * s)))
    rng = random.Random(21)
    noise = {id(c): rng.gauss(0.0, 1.0) for c in cells.values()}
    for sigma in (0.02, 0.05, 0.1, 0.2, 0.3):
        s, result = least_scale(
            cases, lambda s, sigma=sigma: lambda c: c["measured"] * math.exp(sigma * noise[id(c)]) * s)
        label = f"oracle, log-noise {sigma:g}, x {s:g}" if s else f"oracle, log-noise {sigma:g}"
        print(line(label, result) if s else f"{label}: no scale of the ladder keeps 99 % within")

    if len(sys.argv) < 3:
        return
    shifted = collections.defaultdict(dict)  # (scene, config, msaa) -> shift -> measured
    with open(sys.argv[2], newline="") as f:
        for r in csv.DictReader(f):
            shifted[key(r)][r["shift"]] = float(r["measured"])
    shifts = sorted({shift for by_shift in shifted.values() for shift in by_shift})
    spreads = []
    for by_shift in shifted.values():
        values = list(by_shift.values())
        if len(values) > 1 and min(values) > 0.005:
            mean = sum(values) / len(values)
            log_spread = math.sqrt(sum(math.log(v / mean) ** 2 for v in values) / (len(values) - 1))
            spreads.append((log_spread, max(values) / min(values)))
    print(f"error over {len(shifts)} shifts, {len(spreads)} cells over 0.005 levels: log-spread median "
          f"{quantile([s for s, _ in spreads], 0.5):.3f}, p90 {quantile([s for s, _ in spreads], 0.9):.3f}; "
          f"max / min median {quantile([r for _, r in spreads], 0.5):.2f}, "
          f"p90 {quantile([r for _, r in spreads], 0.9):.2f}")
    # Every shift a case of its own, the cell's time from CELLS_CSV.
    shift_cases = []
    for scene, scene_cells in sorted(by_scene.items(), key=lambda kv: int(kv[0])):
        for shift in shifts:
            here = []
            for c in scene_cells:
                by_shift = shifted.get(c["key"], {})
                if shift not in by_shift:
                    break
                others = [v for k, v in by_shift.items() if k != shift]
                mean = sum(others) / len(others)
                here.append(
                    {"measured": by_shift[shift], "mean": mean, "ms": c["ms"], "msaa": c["msaa"]})
            else:
                shift_cases.extend((here, b) for b in BUDGETS)
    each = f"(each of {len(shifts)} shifts)"
    print(line(f"phase-blind oracle x 1 {each}", judge(shift_cases, lambda c: c["mean"])))
    s, result = least_scale(shift_cases, lambda s: lambda c: c["mean"] * s)
    if not s:
        print("phase-blind oracle: no scale of the ladder keeps 99 % within")
        return
    print(line(f"phase-blind oracle x {s:g} {each}", result))
    # msaa is the frame's: where every cell at the best's sample count is predicted over the
    # budget, so is (about) every plan per object at that count, the least-error one being
    # a grid cell (each object at its finest): only another sample count remains.
    jumps = []
    judge(shift_cases, lambda c: c["mean"] * s, jumps)
    n = result[0]
    print(f"  of which out of time with every cell at the best's msaa predicted over: {len(jumps)}; were every other case "
          f"in time, {n - len(jumps)}/{n} ({100.0 * (n - len(jumps)) / n:.1f} %)")


if __name__ == "__main__":
    main()
