"""`cairn_rl.decompose`: a decomposition inferred from episodes, from a task's solver or a file."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import cairn_rl


def test_the_solvers_episodes_give_doorkeys_decomposition(tmp_path: Path) -> None:
    text, path = cairn_rl.decompose("door-key-15", episodes=3, out=tmp_path / "door-key.toml")
    assert path == tmp_path / "door-key.toml" and path.read_text() == text
    assert 'cell = { observation = "key" }' in text and 'cell = { observation = "door" }' in text
    assert "in 3 of 3 episodes" in text


def test_a_file_of_episodes_written_from_python(tmp_path: Path) -> None:
    # A pointer that visits a fixed station at (1, 1), then a goal that differs by episode.
    episodes = tmp_path / "station.jsonl"
    header = {"format": "cairn-episodes", "version": 1, "observation_layout": [["pointer", 2]],
              "goal_layout": [["pointer", 2]], "success_threshold": 0.05}
    lines = [json.dumps(header)]
    for e, goal in enumerate([[2.0, 0.0], [0.0, 2.5], [3.0, 3.0]]):
        path = [[i / 10, i / 10] for i in range(11)] + [[1.0, 1.0]] * 3
        path += [[1 + i / 10 * (goal[0] - 1), 1 + i / 10 * (goal[1] - 1)] for i in range(1, 11)] + [goal] * 3
        for t, point in enumerate(path):
            lines.append(json.dumps({"episode": e, "t": t, "observation": point, "achieved_goal": point,
                                     "desired_goal": goal}))
    episodes.write_text("\n".join(lines) + "\n")
    text, path = cairn_rl.decompose(from_file=episodes)
    assert path is None
    assert "pointer = { constant = [1.0, 1.0] }" in text


def test_bad_input_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="give a task"):
        cairn_rl.decompose()
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"format": "something else"}\n')
    with pytest.raises(ValueError, match="line 1"):
        cairn_rl.decompose(from_file=bad)
    with pytest.raises(ValueError, match="episodes"):
        cairn_rl.decompose("door-key-15", episodes=0)


def test_a_trained_runs_policy_records_the_episodes(tmp_path: Path) -> None:
    run = cairn_rl.train("door-key-15", "dqn", "ad", 22, "smoke", tmp_path, epochs=1)
    try:
        text, _ = cairn_rl.decompose(run=run.dir, episodes=1)
    except cairn_rl.errors.InputError as error:
        # A one-epoch smoke policy may solve no episode: the error says so.
        assert "episodes succeeded" in str(error)
    else:
        assert "task = \"door-key-15\"" in text and "in 1 of 1 episodes" in text
    with pytest.raises(cairn_rl.errors.InputError, match="config.toml"):
        cairn_rl.decompose(run=tmp_path / "no-run")


def test_closed_loop_records_chest_push_at_a_noise_the_replayed_plan_does_not_survive():
    text, _ = cairn_rl.decompose("chest-push", episodes=3, noise=0.3, closed_loop=True)
    assert "gripper at block as it moves: in 3 of 3" in text
    with pytest.raises(ValueError, match="closed-loop expert"):
        cairn_rl.decompose("door-key-15", closed_loop=True)
