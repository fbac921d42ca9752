"""Stable-Baselines3 on Cairn's envs (needs stable-baselines3 and torch; not in CI, see docs/python.md):

    pytest crates/cairn-py/tests/python/sb3
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3", reason="the SB3 tests need stable-baselines3 (docs/python.md)")

from stable_baselines3 import SAC, HerReplayBuffer  # noqa: E402
from stable_baselines3.common.env_checker import check_env  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

import cairn_rl  # noqa: E402
from cairn_rl.sb3 import CairnSb3VecEnv  # noqa: E402

IDS = [task["id"] for task in cairn_rl.tasks()]


@pytest.mark.parametrize("gym_id", IDS)
def test_sb3_check_env_passes(gym_id):
    check_env(gym.make(gym_id).unwrapped, warn=True)
    for mode in gym.make(gym_id).unwrapped.metadata["render_modes"]:
        check_env(gym.make(gym_id, render_mode=mode).unwrapped, warn=True, skip_render_check=False)


@pytest.mark.parametrize("task,gym_id", [("point-reach", "Cairn/PointReach-v0"), ("door-key-15", "Cairn/DoorKey-15-v0")])
def test_the_adapter_equals_sb3s_dummy_vec_env(task, gym_id):
    n = 3
    ours = CairnSb3VecEnv(task, n)
    theirs = DummyVecEnv([lambda: gym.make(gym_id) for _ in range(n)])
    ours.seed(5)
    theirs.seed(5)
    obs_a, obs_b = ours.reset(), theirs.reset()
    for key in obs_b:
        np.testing.assert_array_equal(obs_a[key], obs_b[key])
    theirs.action_space.seed(1)
    ends = 0
    for t in range(150):
        actions = np.stack([theirs.action_space.sample() for _ in range(n)])
        obs_a, rew_a, done_a, info_a = ours.step(actions)
        obs_b, rew_b, done_b, info_b = theirs.step(actions)
        for key in obs_b:
            np.testing.assert_array_equal(obs_a[key], obs_b[key], err_msg=f"step {t}")
        np.testing.assert_array_equal(rew_a, rew_b)
        np.testing.assert_array_equal(done_a, done_b)
        for a, b in zip(info_a, info_b, strict=True):
            assert a["is_success"] == b["is_success"]
            assert a.get("TimeLimit.truncated", False) == b.get("TimeLimit.truncated", False)
            if "terminal_observation" in b:
                for key in b["terminal_observation"]:
                    np.testing.assert_array_equal(a["terminal_observation"][key], b["terminal_observation"][key])
        ends += int(done_b.sum())
    assert ends > 0


def test_sac_with_her_learns_point_reach_through_the_adapter():
    env = CairnSb3VecEnv("point-reach", 1)
    model = SAC(
        "MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
        learning_starts=500, batch_size=256, learning_rate=1e-3, gamma=0.95, tau=0.05,
        policy_kwargs={"net_arch": [64, 64]}, seed=0, device="cpu",
    )
    model.learn(6000)
    test = gym.make("Cairn/PointReach-v0")
    successes = []
    for episode in range(20):
        obs, _ = test.reset(seed=1000 + episode)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = test.step(action)
            done = terminated or truncated
        successes.append(info["is_success"])
    assert np.mean(successes) >= 0.8, successes
