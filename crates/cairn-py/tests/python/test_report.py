"""`cairn_rl.report`: the report's numbers as data, the same as `cargo xtask report` writes to `scores.json`."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import cairn_rl

from conftest import REPO

HEADER = "epoch,episodes,env_steps,wall_seconds,final_success"


def write_run(root: Path, variant: str, seed: int, successes: list[int]) -> None:
    """A finished ChestPush DDPG run whose tests succeeded `successes[i]` times of 30 at epoch i + 1."""
    name = f"chest-push__ddpg__{variant}__{seed}"
    run = root / name
    run.mkdir(parents=True)
    (run / "config.toml").write_text("[schedule]\ntest_episodes = 30\n")
    # Rates as the trainer writes them (float32 printed), so counts must be recovered from them.
    rows = [f"{i + 1},{320 * (i + 1)},{16000 * (i + 1)},{30 * (i + 1)},{repr(float(f'{k / 30:.8g}'))}" for i, k in
            enumerate(successes)]
    (run / "metrics.csv").write_text(HEADER + "\n" + "\n".join(rows) + "\n")
    summary = {
        "name": name, "task": "chest-push", "algo": "ddpg", "variant": variant, "seed": seed, "profile": "fast",
        "epochs_planned": len(successes), "epochs_done": len(successes), "finished": True,
        "final_success": successes[-1] / 30, "best_success": max(successes) / 30, "episodes": 320 * len(successes),
        "env_steps": 0, "updates": 0, "wall_seconds": 30.0 * len(successes), "subgoals": ["push-in"],
    }
    (run / "summary.json").write_text(json.dumps(summary))


def test_three_seeds_all_above_give_one_split_in_twenty(tmp_path: Path) -> None:
    for seed in (1, 2, 3):
        write_run(tmp_path, "ad", seed, [10, 27, 29, 25, 30, 30])
        write_run(tmp_path, "vanilla", seed, [0, 0, 1, 2, 3, 4])
    numbers = cairn_rl.report(tmp_path)
    ad = next(c for c in numbers["cells"] if c["variant"] == "ad")
    run = ad["runs"][0]
    # The last five tests pooled as counts: 27 + 29 + 25 + 30 + 30 of 150.
    assert (run["successes"]["successes"], run["successes"]["episodes"]) == (141, 150)
    assert run["source"] == "last_epochs"
    # 29/30 and 25/30 pooled over five tests with 27/30, 10/30 ... the window's first pass of 0.9 is exact.
    assert run["time"]["censored"] is False
    claim = next(c for c in numbers["claims"] if c["claim"] == "ad_above_vanilla")
    assert claim["p"]["p"] == pytest.approx(1 / 20) and claim["p"]["exact"] is True
    assert claim["seeds"] == [3, 3]
    improvement = numbers["improvements"][0]
    assert (improvement["x"], improvement["y"], improvement["estimate"]["point"]) == ("ad", "vanilla", 1.0)
    # Vanilla never reaches 0.9: its Kaplan-Meier median is not reached, an unbounded end is None.
    vanilla = next(c for c in numbers["cells"] if c["variant"] == "vanilla")
    assert vanilla["median_time"]["point"] is None


def test_a_baseline_directory_compares_the_cells_both_have(tmp_path: Path) -> None:
    for seed in (1, 2, 3):
        write_run(tmp_path / "new", "ad", seed, [27, 29, 30, 30, 30, 30])
        write_run(tmp_path / "old", "ad", seed, [10, 28, 29, 30, 30, 29])
        write_run(tmp_path / "old", "vanilla", seed, [0, 0, 0, 0, 0, 0])
    numbers = cairn_rl.report(tmp_path / "new", baseline=tmp_path / "old")
    [row] = numbers["against"]
    assert (row["variant"], row["source"], row["improvement"]["point"]) == ("ad", "last_epochs", 1.0)
    assert row["p"]["p"] == pytest.approx(1 / 20)
    assert row["ratio"] < 1.0, "reached sooner here"
    assert "against" not in cairn_rl.report(tmp_path / "new")


def test_the_numbers_are_the_committed_reports() -> None:
    committed = json.loads((REPO / "docs/results/fast/scores.json").read_text())
    assert cairn_rl.report(REPO / "docs/results/fast") == committed


def test_bad_input_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="does not exist"):
        cairn_rl.report(tmp_path / "absent")
    with pytest.raises(ValueError, match="smoothing"):
        cairn_rl.report(tmp_path, smoothing=0)
    # An empty directory is no error: no cells.
    assert cairn_rl.report(tmp_path)["cells"] == []
