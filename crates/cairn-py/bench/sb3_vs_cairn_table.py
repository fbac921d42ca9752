"""The side-by-side table of `sb3_vs_cairn.py`'s runs: per algorithm and seed, both sides' episodes and wall time to
the first test at >= 0.9, wall time per 1,000 episodes, and the success of every test.

    python crates/cairn-py/bench/sb3_vs_cairn_table.py runs/sb3-vs-cairn [MORE_CAIRN_RUNS...]

A Cairn side is looked for in the first folder, then in the others (the ChestPick baseline check's SB3 run is set up
from the committed run in docs/results/fast). An SB3 file `sb3__NAME.partial.csv` is a run stopped before its
budget, shown with the tests it made. A folder `OUT/LABEL/NAME` is Cairn trained with `--label LABEL --set ...`
(some of its departures from SB3 turned off), shown as the side "Cairn, LABEL"; a file `OUT/LABEL/sb3__NAME.csv` is
SB3 trained with `--reference --label LABEL` (given the reference's two departures), "SB3, LABEL".

Cairn's side is its run directory's `metrics.csv` (a test of 30 episodes after every epoch of 320), SB3's the CSV
the script wrote (the same tests at the same episode counts). Only the standard library: it runs anywhere.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path


def rows(path: Path) -> list[tuple[int, float, float]]:
    """(episodes, final_success, wall_seconds) of every test."""
    with path.open() as file:
        return [(int(r["episodes"]), float(r["final_success"]), float(r["wall_seconds"])) for r in csv.DictReader(file)]


def first_at(tests: list[tuple[int, float, float]], level: float = 0.9) -> tuple[str, str]:
    for episodes, success, wall in tests:
        if success >= level:
            return f"{episodes:,}", f"{wall:,.0f} s"
    return f"> {tests[-1][0]:,}" if tests else "-", "not reached"


def per_thousand(tests: list[tuple[int, float, float]]) -> str:
    episodes, _, wall = tests[-1]
    return f"{1000 * wall / episodes:,.0f} s"


def main() -> None:
    args = sys.argv[1:]
    out = Path(args[0] if args else "runs/sb3-vs-cairn")
    # Where else a Cairn side may be: the baseline check's SB3 run is set up from a committed Cairn run.
    elsewhere = [Path(a) for a in args[1:]]
    print("| task | algo | seed | side | episodes to 0.9 | wall to 0.9 | wall / 1,000 episodes | tests (every 320 episodes) |")
    print("|---|---|---|---|---|---|---|---|")
    labels = sorted(d for d in out.iterdir() if d.is_dir())  # run directories and LABEL folders
    for sb3 in sorted(out.glob("sb3__*.csv")):
        name = sb3.name.removeprefix("sb3__").removesuffix(".csv")
        stopped = name.endswith(".partial")  # a run stopped before its budget: its tests so far
        name = name.removesuffix(".partial")
        task, algo, _, seed = name.split("__")
        cairn = next((d / name / "metrics.csv" for d in [out, *elsewhere] if (d / name / "metrics.csv").is_file()), None)
        # Cairn with some of its departures from SB3 turned off (`sb3_vs_cairn.py --label L --set ...`): OUT/L/NAME.
        # SB3 given the reference's two departures (`--reference --label L`): OUT/L/sb3__NAME.csv.
        variants = [(f"Cairn, {d.name}", d / name / "metrics.csv") for d in labels
                    if (d / name / "metrics.csv").is_file()]
        variants += [(f"SB3, {d.name}{' (stopped)' if f.name.endswith('.partial.csv') else ''}", f)
                     for d in labels
                     for f in (d / f"sb3__{name}.csv", d / f"sb3__{name}.partial.csv") if f.is_file()]
        for side, path in (("Cairn", cairn), ("SB3 (stopped)" if stopped else "SB3", sb3), *variants):
            if path is None:
                continue
            tests = rows(path)
            episodes, wall = first_at(tests)
            curve = " ".join(f"{s:.2f}" for _, s, _ in tests)
            print(f"| {task} | {algo} | {seed} | {side} | {episodes} | {wall} | {per_thousand(tests)} | {curve} |")


if __name__ == "__main__":
    main()
