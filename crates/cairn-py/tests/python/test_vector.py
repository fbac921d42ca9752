"""The native vector env equals Gymnasium's sync vector env over the same ids, step for step."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import cairn_rl

CASES = [
    ("Cairn/PointReach-v0", "point-reach"),
    ("Cairn/DoorKey-15-v0", "door-key-15"),
    ("Cairn/BitFlip-10-v0", "bit-flip-10"),
    ("Cairn/ChestPush-v0", "chest-push"),
]


def assert_same_obs(a, b, what):
    for key in ("observation", "achieved_goal", "desired_goal"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=f"{what}: {key}")


@pytest.mark.parametrize("threads", [1, 3])
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("gym_id,task", CASES)
def test_native_vector_env_equals_sync_vector_env(gym_id, task, mode, threads):
    n, steps = 4, 130
    native = cairn_rl.CairnVectorEnv(task, n, autoreset_mode=mode, threads=threads)
    assert native.threads == threads
    sync = SyncVectorEnv([lambda: gym.make(gym_id) for _ in range(n)], autoreset_mode=mode)
    assert native.single_observation_space == sync.single_observation_space
    assert native.single_action_space == sync.single_action_space
    obs_n, info_n = native.reset(seed=7)
    obs_s, info_s = sync.reset(seed=7)
    assert_same_obs(obs_n, obs_s, "reset")
    np.testing.assert_array_equal(info_n["episode_seed"], info_s["episode_seed"])
    sync.action_space.seed(3)
    ended = 0
    for t in range(steps):
        actions = sync.action_space.sample()
        obs_n, rew_n, term_n, trunc_n, info_n = native.step(actions)
        obs_s, rew_s, term_s, trunc_s, info_s = sync.step(actions)
        assert_same_obs(obs_n, obs_s, f"step {t}")
        np.testing.assert_array_equal(rew_n, rew_s, err_msg=f"step {t}")
        assert rew_n.dtype == rew_s.dtype
        np.testing.assert_array_equal(term_n, term_s, err_msg=f"step {t}")
        np.testing.assert_array_equal(trunc_n, trunc_s, err_msg=f"step {t}")
        np.testing.assert_array_equal(info_n["is_success"], info_s["is_success"], err_msg=f"step {t}")
        assert ("episode_seed" in info_n) == ("episode_seed" in info_s), f"step {t}"
        if "episode_seed" in info_s:
            np.testing.assert_array_equal(info_n["_episode_seed"], info_s["_episode_seed"])
            np.testing.assert_array_equal(info_n["episode_seed"], info_s["episode_seed"])
        assert ("final_obs" in info_n) == ("final_obs" in info_s), f"step {t}"
        if "final_obs" in info_s:
            np.testing.assert_array_equal(info_n["_final_obs"], info_s["_final_obs"])
            for i in np.flatnonzero(info_s["_final_obs"]):
                assert_same_obs(info_n["final_obs"][i], info_s["final_obs"][i], f"step {t}, final obs of env {i}")
            np.testing.assert_array_equal(
                info_n["final_info"]["is_success"], info_s["final_info"]["is_success"], err_msg=f"step {t}"
            )
        ended += int(np.sum(term_s | trunc_s))
    assert ended > 0, "the comparison must cross episode ends"


def test_make_vec_builds_the_native_vector_env():
    envs = gym.make_vec("Cairn/ChestPick-v0", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(envs.unwrapped, cairn_rl.CairnVectorEnv) and envs.num_envs == 3
    obs, _ = envs.reset(seed=0)
    assert obs["observation"].shape[0] == 3 and obs["observation"].dtype == np.float32


def test_disabled_autoreset_refuses_to_step_an_ended_episode_until_reset():
    envs = cairn_rl.CairnVectorEnv("point-reach", 2, autoreset_mode=AutoresetMode.DISABLED)
    envs.reset(seed=0)
    limit = envs.cairn_spec["max_episode_steps"]
    for _ in range(limit):
        _, _, term, trunc, _ = envs.step(np.zeros((2, 2), np.float32))
    assert (term | trunc).all()
    with pytest.raises(ValueError, match="reset them first"):
        envs.step(np.zeros((2, 2), np.float32))
    envs.reset(options={"reset_mask": np.array([True, True])})
    envs.step(np.zeros((2, 2), np.float32))


def test_subgoals_and_rewards_through_the_vector_env():
    envs = cairn_rl.CairnVectorEnv("chest-push", 2)
    obs, _ = envs.reset(seed=4)
    row = {key: value[1] for key, value in obs.items()}
    np.testing.assert_array_equal(envs.subgoal(1, 2, row), obs["desired_goal"][1])
    rewards = envs.compute_reward(obs["achieved_goal"], obs["desired_goal"], {})
    assert rewards.shape == (2,)
