"""Bad input raises a Python exception whose message names what was wrong; nothing crashes."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import cairn_rl


@pytest.fixture()
def push():
    env = gym.make("Cairn/ChestPick-v0").unwrapped  # 4 action entries
    env.reset(seed=0)
    return env


def test_an_action_of_the_wrong_shape_is_a_value_error(push):
    with pytest.raises(ValueError, match=r"shape \(4,\), got \(3,\)"):
        push.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match="shape"):
        push.step(np.zeros((1, 4), np.float32))


def test_an_action_that_is_not_numbers_is_a_type_error(push):
    with pytest.raises(TypeError, match="numbers"):
        push.step(np.array(["a", "b", "c", "d"]))
    with pytest.raises(TypeError):
        push.step(None)


def test_a_nan_action_is_a_value_error_and_changes_nothing(push):
    before = push._native.observe()
    with pytest.raises(ValueError, match="(?i)finite|nan"):
        push.step(np.array([0.0, np.nan, 0.0, 0.0], np.float32))
    after = push._native.observe()
    for a, b in zip(before, after, strict=True):
        np.testing.assert_array_equal(a, b)
    push.step(np.zeros(4, np.float32))


def test_discrete_actions_out_of_range_are_value_errors():
    env = gym.make("Cairn/DoorKey-15-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="from 0 to"):
        env.step(99)
    with pytest.raises(ValueError, match="whole number"):
        env.step(1.5)
    env.step(np.int64(2))


def test_a_step_before_reset_is_a_value_error():
    env = cairn_rl.CairnGoalEnv("point-reach")
    with pytest.raises(ValueError, match="before the first reset"):
        env.step(np.zeros(2, np.float32))


def test_unknown_tasks_ids_and_keywords_are_named():
    with pytest.raises(ValueError, match="'nope'.*chest-push"):
        cairn_rl.CairnGoalEnv("nope")
    with pytest.raises(gym.error.NameNotFound):
        gym.make("Cairn/Nope-v0")
    with pytest.raises(TypeError, match="colour"):
        gym.make("Cairn/ChestPush-v0", colour="red")
    with pytest.raises(ValueError, match="blocks=7.*2, 3, 4, 5, 6 blocks"):
        gym.make("Cairn/BlockStack-v0", blocks=7)
    with pytest.raises(ValueError, match="BlockStack only"):
        gym.make("Cairn/ChestPush-v0", blocks=2)
    with pytest.raises(ValueError, match="render_mode='human'"):
        cairn_rl.CairnGoalEnv("chest-push", render_mode="human")
    with pytest.raises(ValueError, match="1 to 4096 envs, not 0"):
        cairn_rl.CairnVectorEnv("chest-push", 0)


def test_goals_of_the_wrong_shape_are_value_errors(push):
    with pytest.raises(ValueError, match="shape"):
        push.compute_reward(np.zeros((2, 3)), np.zeros((3, 3)), {})
    with pytest.raises(ValueError, match="last axis"):
        push.compute_reward(np.zeros((2, 5)), np.zeros((2, 5)), {})
    with pytest.raises(TypeError, match="achieved_goal"):
        push.compute_reward(np.array(["x"]), np.zeros(1), {})
    with pytest.raises(ValueError, match="out of range"):
        push.subgoal(7, {"achieved_goal": np.zeros(3), "observation": np.zeros(3)})
    with pytest.raises(ValueError, match="goal"):
        push.set_desired_goal(np.zeros(2))
    with pytest.raises(ValueError):
        push.set_desired_goal(np.full(push.observation_space["desired_goal"].shape, np.inf))


def test_a_bad_number_of_threads_is_named():
    with pytest.raises(ValueError, match="1 to 256 threads, not 0"):
        cairn_rl.CairnVectorEnv("chest-push", 2, threads=0)
    with pytest.raises(ValueError, match="threads"):
        cairn_rl.CairnVectorEnv("chest-push", 2, threads=-1)
    with pytest.raises(TypeError, match="threads must be an int"):
        cairn_rl.CairnVectorEnv("chest-push", 2, threads="2")
    assert cairn_rl.CairnVectorEnv("chest-push", 2, threads=8).threads == 2, "at most one thread per env"


def test_vector_actions_of_the_wrong_shape_are_named():
    envs = cairn_rl.CairnVectorEnv("chest-pick", 2)
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 4\), got \(4,\)"):
        envs.step(np.zeros(4, np.float32))
    with pytest.raises(ValueError, match="env 1"):
        envs.step(np.array([[0, 0, 0, 0], [0, np.inf, 0, 0]], np.float32))
    # The extension itself checks the shape, not only the count: 4 envs of 2 actions are not 2 rows of 4.
    reach = cairn_rl.CairnVectorEnv("point-reach", 4)
    reach.reset(seed=0)
    with pytest.raises(cairn_rl.errors.InputError, match=r"shape \[2, 4\], expected \[4, 2\]"):
        reach._native.step(np.zeros((2, 4), np.float32), None)
