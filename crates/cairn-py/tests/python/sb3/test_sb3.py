"""Stable-Baselines3 on Cairn's envs (needs stable-baselines3 and torch; not in CI, see docs/python.md):

    pytest crates/cairn-py/tests/python/sb3
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3", reason="the SB3 tests need stable-baselines3 (docs/python.md)")

import torch  # noqa: E402
from stable_baselines3 import SAC, TD3, HerReplayBuffer  # noqa: E402
from stable_baselines3.common.env_checker import check_env  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

import cairn_rl  # noqa: E402
from cairn_rl.sb3 import CairnSb3VecEnv, GoalVecNormalize, TerminalOnSuccessHerReplayBuffer, clip_targets  # noqa: E402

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


def test_goal_vec_normalize_puts_desired_goals_through_the_achieved_goals_statistics():
    env = GoalVecNormalize(DummyVecEnv([lambda: gym.make("Cairn/ChestPush-v0")]), norm_reward=False, clip_obs=5.0)
    env.seed(3)
    env.reset()
    env.action_space.seed(3)
    for _ in range(60):  # past an episode's end, so the statistics have moved
        obs, _, _, _ = env.step(np.stack([env.action_space.sample()]))
    original = env.get_original_obs()
    rms = env.obs_rms["achieved_goal"]
    expected = np.clip((original["desired_goal"] - rms.mean) / np.sqrt(rms.var + env.epsilon), -5.0, 5.0)
    np.testing.assert_allclose(obs["desired_goal"], expected, rtol=1e-5, atol=1e-5)
    assert "desired_goal" not in env.obs_rms  # no statistics of its own: ChestPush's desired goal never varies
    # Within the clip the inverse gives back what the env said, desired goal included (SB3 stores an episode's last
    # observation through it).
    inside = dict(original)
    normalized = env.normalize_obs(inside)
    back = env.unnormalize_obs(normalized)
    for key in ("observation", "achieved_goal"):
        within = np.abs(normalized[key]) < 5.0
        np.testing.assert_allclose(back[key][within], inside[key][within], rtol=1e-4, atol=1e-4)
    achieved = dict(inside, desired_goal=inside["achieved_goal"])
    np.testing.assert_allclose(env.unnormalize_obs(env.normalize_obs(achieved))["desired_goal"],
                               achieved["desired_goal"], rtol=1e-4, atol=1e-4)
    with pytest.raises(ValueError, match="desired_goal"):
        GoalVecNormalize(DummyVecEnv([lambda: gym.make("Cairn/PointReach-v0")]),
                         norm_obs_keys=["observation", "desired_goal"])


def test_a_sampled_transition_is_terminal_exactly_where_its_goal_is_reached():
    env = DummyVecEnv([lambda: gym.make("Cairn/PointReach-v0")])
    model = TD3("MultiInputPolicy", env, replay_buffer_class=TerminalOnSuccessHerReplayBuffer, learning_starts=10_000,
                seed=1, device="cpu", policy_kwargs={"net_arch": [16]})
    model.learn(600)  # random actions only: episodes in the buffer, no update
    batch = model.replay_buffer.sample(512, env=None)
    rewards, dones = batch.rewards.numpy().ravel(), batch.dones.numpy().ravel()
    assert 0 < (rewards == 0).sum() < len(rewards), "the batch should hold reached and missed goals"
    np.testing.assert_array_equal(dones, (rewards == 0).astype(np.float32))


def test_clip_targets_clamps_the_target_critics_only():
    env = DummyVecEnv([lambda: gym.make("Cairn/PointReach-v0")])
    model = SAC("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer, gamma=0.98, seed=2, device="cpu",
                policy_kwargs={"net_arch": [16]})
    for parameter in model.critic.parameters():  # large weights, so that unclamped values leave [-50, 0]
        parameter.data.normal_(0.0, 3.0)
    model.critic_target.load_state_dict(model.critic.state_dict())
    assert clip_targets(model) is model
    obs = {key: torch.as_tensor(np.stack([space.sample() for _ in range(256)]))
           for key, space in env.observation_space.spaces.items()}
    actions = torch.as_tensor(np.stack([env.action_space.sample() for _ in range(256)]))
    with torch.no_grad():
        raw = torch.cat(model.critic(obs, actions), dim=1)
        clipped = torch.cat(model.critic_target(obs, actions), dim=1)
    assert raw.max() > 0 and raw.min() < -50, "the test needs values outside the range"
    assert clipped.min() >= -50.0 - 1e-4 and clipped.max() <= 0.0
    torch.testing.assert_close(clipped, raw.clamp(-1 / (1 - 0.98), 0.0))
    with pytest.raises(ValueError, match="already"):
        clip_targets(model)
    with pytest.raises(TypeError, match="no target critics"):
        clip_targets(object())


def test_the_adapter_honours_indices_and_reset_options():
    from cairn_rl.errors import InputError

    env = CairnSb3VecEnv("point-reach", 3)
    env.seed(3)
    env.set_options({"episode_seed": 42})
    obs = env.reset()
    # Every env started Cairn's episode 42, as the single env does with the same option.
    single = cairn_rl.CairnGoalEnv("point-reach")
    first, _ = single.reset(options={"episode_seed": 42})
    for key in first:
        for i in range(3):
            np.testing.assert_array_equal(obs[key][i], first[key])
    # Options are used once: the next reset draws from the seeds again.
    again = env.reset()
    assert not np.array_equal(again["desired_goal"][0], first["desired_goal"])
    env.set_options([None, {"episode_seed": 42}, None])
    obs = env.reset()
    np.testing.assert_array_equal(obs["desired_goal"][1], first["desired_goal"])
    env.set_options({"colour": "red"})
    with pytest.raises(InputError, match="colour"):
        env.reset()
    env.set_options({})  # a refused reset keeps its options, to be fixed
    # Indices: checked, and a method of one env is that env's.
    assert len(env.get_attr("single_action_space", indices=[0, 2])) == 2
    with pytest.raises(InputError, match="out of range"):
        env.get_attr("single_action_space", indices=[3])
    with pytest.raises(InputError, match="for all 3 envs"):
        env.set_attr("render_mode", None, indices=[1])
    env.set_attr("render_mode", None)
    obs = env.reset()
    row = {key: value[2] for key, value in obs.items()}
    [subgoal] = env.env_method("subgoal", 0, row, indices=[2])
    np.testing.assert_array_equal(subgoal, env.vector.subgoal(2, 0, row))
    rewards = env.env_method("compute_reward", obs["achieved_goal"], obs["desired_goal"], None, indices=[0, 1])
    assert len(rewards) == 2
