"""docs/python.md's side-by-side table against Stable-Baselines3, and the ChestPick baseline check's rows in
docs/results.md, are what `bench/sb3_vs_cairn_table.py` makes of the committed runs (docs/results/sb3-vs-cairn, and
the Cairn side of the ChestPick check in docs/results/fast): a run committed without its row, or a row edited by
hand, fails here."""

from __future__ import annotations

import subprocess
import sys

from conftest import REPO

TABLE = REPO / "crates" / "cairn-py" / "bench" / "sb3_vs_cairn_table.py"
RUNS = REPO / "docs" / "results" / "sb3-vs-cairn"


def table_lines(*dirs) -> list[str]:
    result = subprocess.run([sys.executable, str(TABLE), *map(str, dirs)], capture_output=True, text=True, check=True)
    return result.stdout.splitlines()


def test_the_docs_table_is_what_the_script_makes_of_the_committed_runs():
    lines = table_lines(RUNS, REPO / "docs" / "results" / "fast")
    assert len(lines) > 2 + 8, "the table lost its committed rows"
    docs = (REPO / "docs" / "python.md").read_text().splitlines()
    missing = [line for line in lines if line not in docs]
    assert not missing, "docs/python.md lacks these rows of `sb3_vs_cairn_table.py " + "docs/results/sb3-vs-cairn " \
        "docs/results/fast` (rerun it and paste its table):\n" + "\n".join(missing)
    results = (REPO / "docs" / "results.md").read_text().splitlines()
    pick = [line for line in lines if line.startswith("| chest-pick |")]
    assert pick, "the ChestPick baseline check's rows are not committed"
    missing = [line for line in pick if line not in results]
    assert not missing, "docs/results.md's baseline check lacks these rows:\n" + "\n".join(missing)


def test_the_table_reads_every_kind_of_side(tmp_path):
    def write(path, tests):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("episodes,final_success,wall_seconds\n" + "".join(f"{e},{s},{w}\n" for e, s, w in tests))

    name = "chest-push__ddpg__vanilla__11"
    write(tmp_path / name / "metrics.csv", [(320, 0.5, 40.0), (640, 0.93, 80.0)])
    write(tmp_path / f"sb3__{name}.partial.csv", [(320, 0.0, 100.0)])
    write(tmp_path / "sb3-like" / name / "metrics.csv", [(320, 0.0, 30.0)])
    write(tmp_path / "sb3-reference" / f"sb3__{name}.csv", [(320, 0.9, 90.0)])
    rows = table_lines(tmp_path)[2:]
    assert rows == [
        "| chest-push | ddpg | 11 | Cairn | 640 | 80 s | 125 s | 0.50 0.93 |",
        "| chest-push | ddpg | 11 | SB3 (stopped) | > 320 | not reached | 312 s | 0.00 |",
        "| chest-push | ddpg | 11 | Cairn, sb3-like | > 320 | not reached | 94 s | 0.00 |",
        "| chest-push | ddpg | 11 | SB3, sb3-reference | 320 | 90 s | 281 s | 0.90 |",
    ]
