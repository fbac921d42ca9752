"""Checks the interval estimates of `cargo xtask report` against `rliable` (Agarwal et al., NeurIPS 2021) on the
same final scores.

    python -m venv /tmp/rl && /tmp/rl/bin/pip install rliable "pandas<3"   # arch 7.2, which rliable uses, breaks on pandas 3
    cargo xtask report --runs docs/results/fast          # writes docs/results/fast/scores.json
    /tmp/rl/bin/python docs/stats/check_rliable.py docs/results/fast/scores.json

For every cell it recomputes the mean and the IQM of the final scores with their 95 % stratified-bootstrap
percentile intervals, and for every comparison the probability of improvement with its interval, with rliable's
own functions and as many replicates as the report used. Point estimates must agree to 1e-9; interval ends come
from two different random streams, so they must agree within 0.05 (the bootstrap's own noise at 10,000 replicates on
three to five seeds is about 0.01). Prints a markdown table of both and the largest differences; exits 1 if a check
fails. Its output is in docs/statistics.md.
"""

import json
import sys

import numpy as np
from scipy import stats
from rliable import library as rly
from rliable import metrics

POINT_TOLERANCE = 1e-9
INTERVAL_TOLERANCE = 0.05


def cairn(estimate):
    return estimate["point"], estimate["low"], estimate["high"]


def check(name, ours, theirs, failures, worst):
    point_gap = abs(ours[0] - theirs[0])
    interval_gap = max(abs(ours[1] - theirs[1]), abs(ours[2] - theirs[2]))
    worst["checks"] = worst.get("checks", 0) + 1
    worst["point"] = max(worst["point"], point_gap)
    worst["interval"] = max(worst["interval"], interval_gap)
    if point_gap > POINT_TOLERANCE or interval_gap > INTERVAL_TOLERANCE:
        failures.append(f"{name}: cairn {ours}, rliable {theirs}")
    return point_gap, interval_gap


def fmt(triple):
    return f"{triple[0]:.3f} [{triple[1]:.3f}, {triple[2]:.3f}]"


def main(path):
    data = json.load(open(path))
    reps = data["replicates"]
    failures = []
    worst = {"point": 0.0, "interval": 0.0}
    print(f"rliable check of {path} ({reps} replicates)\n")
    print("| cell | statistic | cairn | rliable |")
    print("|---|---|---|---|")
    for cell in data["cells"]:
        scores = np.array([run["score"] for run in cell["runs"]], dtype=float)[:, None]
        name = f"{cell['task']} {cell['algo']} {cell['variant']}"

        def aggregate(s):
            return np.array([metrics.aggregate_mean(s), metrics.aggregate_iqm(s)])

        points, intervals = rly.get_interval_estimates({name: scores}, aggregate, reps=reps)
        for index, statistic in enumerate(["mean", "iqm"]):
            theirs = (points[name][index], intervals[name][0][index], intervals[name][1][index])
            ours = cairn(cell[statistic])
            check(f"{name} {statistic}", ours, theirs, failures, worst)
            print(f"| {name} | {statistic} | {fmt(ours)} | {fmt(theirs)} |")
    # Performance profiles: rliable's share of runs above tau and its bootstrap band, at every tau of cairn's.
    for cell in data["cells"]:
        scores = np.array([run["score"] for run in cell["runs"]], dtype=float)[:, None]
        name = f"{cell['task']} {cell['algo']} {cell['variant']}"
        taus = np.array([point["tau"] for point in cell["profile"]])
        profiles, bands = rly.create_performance_profile({name: scores}, taus, reps=data["profile_replicates"])
        for i, point in enumerate(cell["profile"]):
            theirs = (float(profiles[name][i]), float(bands[name][0][i]), float(bands[name][1][i]))
            check(f"{name} profile at {point['tau']:.2f}", cairn(point["share"]), theirs, failures, worst)
        print(f"| {name} | profile ({len(taus)} taus) | checked | checked |")
    for comparison in data["improvements"]:
        key = (comparison["task"], comparison["algo"])
        by_variant = {c["variant"]: c for c in data["cells"] if (c["task"], c["algo"]) == key}
        x = np.array([r["score"] for r in by_variant[comparison["x"]]["runs"]], dtype=float)[:, None]
        y = np.array([r["score"] for r in by_variant[comparison["y"]]["runs"]], dtype=float)[:, None]
        name = f"{key[0]} {key[1]} P({comparison['x']} > {comparison['y']})"
        points, intervals = rly.get_interval_estimates(
            {name: (x, y)}, metrics.probability_of_improvement, reps=reps
        )
        theirs = (float(np.squeeze(points[name])), float(np.squeeze(intervals[name][0])), float(np.squeeze(intervals[name][1])))
        ours = cairn(comparison["estimate"])
        check(name, ours, theirs, failures, worst)
        print(f"| {key[0]} {key[1]} | P({comparison['x']} > {comparison['y']}) | {fmt(ours)} | {fmt(theirs)} |")
        # The exact one-sided p-value: scipy's permutation test over every split of the pooled runs, on the
        # Mann-Whitney statistic (ties one half), against cairn's.
        def u(a, b, axis=-1):
            a, b = np.asarray(a)[..., :, None], np.asarray(b)[..., None, :]
            return ((a > b) + 0.5 * (a == b)).sum(axis=(-1, -2))
        exact = stats.permutation_test(
            (x[:, 0], y[:, 0]), u, permutation_type="independent", alternative="greater", n_resamples=np.inf,
            vectorized=True,
        ).pvalue
        p = comparison["p"]["p"]
        if abs(p - exact) > 1e-9:
            failures.append(f"{name} exact p: cairn {p}, scipy {exact}")
        worst["p"] = max(worst.get("p", 0.0), abs(p - exact))
        print(f"| {key[0]} {key[1]} | p({comparison['x']} > {comparison['y']}), exact | {p:.4f} | {exact:.4f} |")
    print(
        f"\nlargest difference: point estimates {worst['point']:.2e}, interval ends {worst['interval']:.3f}, "
        f"exact p-values {worst.get('p', 0.0):.1e}; {worst['checks']} estimates compared, "
        f"{len(failures)} check(s) failed"
    )
    for failure in failures:
        print(f"FAILED {failure}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
