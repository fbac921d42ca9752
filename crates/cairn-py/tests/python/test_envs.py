"""Every registered id is a Gymnasium goal env that passes Gymnasium's own checker, rewards as it steps, and
replays an episode from its seed."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import cairn_rl
from conftest import IDS


def test_every_shipped_task_is_registered():
    names = {task["name"] for task in cairn_rl.tasks()}
    assert {"chest-push", "chest-pick", "block-stack", "door-key-15", "door-key-25", "door-key-35"} <= names
    assert {"point-reach", "bit-flip-10"} <= names
    for gym_id in ["Cairn/ChestPush-v0", "Cairn/ChestPick-v0", "Cairn/BlockStack-v0", "Cairn/DoorKey-15-v0",
                   "Cairn/DoorKey-25-v0", "Cairn/DoorKey-35-v0", "Cairn/PointReach-v0", "Cairn/BitFlip-10-v0"]:
        assert gym_id in gym.registry, gym_id


@pytest.mark.parametrize("gym_id", IDS)
def test_gymnasium_check_env_passes(gym_id):
    env = gym.make(gym_id)
    modes = env.unwrapped.metadata["render_modes"]
    check_env(env.unwrapped, skip_render_check=False)
    for mode in modes:
        drawn = gym.make(gym_id, render_mode=mode)
        check_env(drawn.unwrapped, skip_render_check=False)
        drawn.reset(seed=1)
        frame = drawn.render()
        if mode == "rgb_array":
            assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
            assert frame.std() > 0, "a blank picture"
        else:
            assert isinstance(frame, str) and "G" in frame


def test_the_rapier_tasks_draw_pictures_and_door_key_text():
    for gym_id in ["Cairn/ChestPush-v0", "Cairn/ChestPick-v0", "Cairn/BlockStack-v0"]:
        assert gym.make(gym_id).unwrapped.metadata["render_modes"] == ["rgb_array"]
    assert gym.make("Cairn/DoorKey-25-v0").unwrapped.metadata["render_modes"] == ["ansi"]


def test_a_view_draws_the_same_episode_from_another_camera():
    front = gym.make("Cairn/ChestPush-v0", render_mode="rgb_array")
    side = gym.make("Cairn/ChestPush-v0", render_mode="rgb_array", view="side")
    obs_f, _ = front.reset(seed=4)
    obs_s, _ = side.reset(seed=4)
    np.testing.assert_array_equal(obs_f["observation"], obs_s["observation"])
    a, b = front.render(), side.render()
    assert a.shape == b.shape == (360, 480, 3) and not np.array_equal(a, b)
    with pytest.raises(ValueError, match=r"no view `top` \(its views: front, side\)"):
        gym.make("Cairn/ChestPush-v0", view="top")
    with pytest.raises(ValueError, match="its views: none"):
        gym.make("Cairn/DoorKey-15-v0", view="side")
    with pytest.raises(TypeError, match="view must be a str"):
        gym.make("Cairn/ChestPush-v0", view=1)


def rollout(env, seed: int, steps: int, action_seed: int = 0):
    """Observations, rewards and infos of `steps` random steps (resetting when an episode ends)."""
    obs, info = env.reset(seed=seed)
    env.action_space.seed(action_seed)
    trace = [(obs, 0.0, info)]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        trace.append((obs, reward, info))
        if terminated or truncated:
            obs, info = env.reset()
            trace.append((obs, 0.0, info))
    return trace


@pytest.mark.parametrize("gym_id", IDS)
def test_batched_compute_reward_equals_the_step_rewards(gym_id):
    env = gym.make(gym_id)
    achieved, desired, rewards, successes = [], [], [], []
    obs, _ = env.reset(seed=5)
    env.action_space.seed(5)
    for _ in range(60):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        achieved.append(obs["achieved_goal"])
        desired.append(obs["desired_goal"])
        rewards.append(reward)
        successes.append(info["is_success"])
        if terminated or truncated:
            obs, _ = env.reset()
    achieved, desired = np.array(achieved), np.array(desired)
    unwrapped = env.unwrapped
    batched = unwrapped.compute_reward(achieved, desired, {})
    assert batched.shape == (60,) and batched.dtype == np.float32
    np.testing.assert_array_equal(batched, np.array(rewards, dtype=np.float32))
    np.testing.assert_array_equal(batched == 0.0, np.array(successes))
    # Leading axes of any shape, as Stable-Baselines3's HER buffer passes them (and float64 goals).
    grid = unwrapped.compute_reward(achieved.reshape(3, 20, -1).astype(np.float64), desired.reshape(3, 20, -1), None)
    np.testing.assert_array_equal(grid, batched.reshape(3, 20))
    single = unwrapped.compute_reward(achieved[7], desired[7], {})
    assert float(single) == rewards[7]
    assert unwrapped.compute_terminated(achieved, desired, {}).shape == (60,)
    assert not unwrapped.compute_truncated(achieved, desired, {}).any()


@pytest.mark.parametrize("gym_id", ["Cairn/ChestPush-v0", "Cairn/DoorKey-15-v0", "Cairn/BitFlip-10-v0"])
def test_the_same_seed_gives_the_same_episode_and_its_cairn_seed_is_recoverable(gym_id):
    first = rollout(gym.make(gym_id), seed=42, steps=80)
    second = rollout(gym.make(gym_id), seed=42, steps=80)
    for (obs_a, r_a, info_a), (obs_b, r_b, info_b) in zip(first, second, strict=True):
        for key in obs_a:
            np.testing.assert_array_equal(obs_a[key], obs_b[key])
        assert r_a == r_b and info_a == info_b
    other = rollout(gym.make(gym_id), seed=43, steps=1)
    assert not all(np.array_equal(first[0][0][k], other[0][0][k]) for k in first[0][0])
    # The episode seed Cairn's reset got: drawn from the generator `reset(seed=42)` made, and replayable alone.
    episode_seed = first[0][2]["episode_seed"]
    assert episode_seed == int(np.random.default_rng(42).integers(0, 2**63))
    replay, info = gym.make(gym_id).reset(options={"episode_seed": episode_seed})
    assert info["episode_seed"] == episode_seed
    for key in replay:
        np.testing.assert_array_equal(replay[key], first[0][0][key])


def test_block_stack_takes_its_block_count_as_a_keyword():
    two = gym.make("Cairn/BlockStack-v0")
    three = gym.make("Cairn/BlockStack-v0", blocks=3)
    assert three.unwrapped.task == "block-stack-3" and two.unwrapped.task == "block-stack"
    assert three.observation_space["desired_goal"].shape[0] > two.observation_space["desired_goal"].shape[0]
    assert len(three.unwrapped.subgoal_names) > len(two.unwrapped.subgoal_names)


def test_the_decomposition_hands_subgoals_over():
    env = gym.make("Cairn/ChestPush-v0").unwrapped
    assert env.subgoal_names == ("open-door", "reach-block", "push-in")
    obs, _ = env.reset(seed=3)
    final = env.subgoal(len(env.subgoal_names) - 1, obs)
    np.testing.assert_array_equal(final, obs["desired_goal"])
    open_door = env.subgoal(0, obs)
    env.set_desired_goal(open_door)
    obs, reward, *_ = env.step(np.zeros(env.action_space.shape, np.float32))
    np.testing.assert_array_equal(obs["desired_goal"], open_door)
    assert reward == float(env.compute_reward(obs["achieved_goal"], open_door, {}))
    np.testing.assert_array_equal(env.final_goal, final)


def test_door_key_ends_on_its_final_goal_only():
    env = gym.make("Cairn/DoorKey-15-v0").unwrapped
    obs, _ = env.reset(seed=1)
    assert env.compute_terminated(obs["desired_goal"], obs["desired_goal"], {})
    key = env.subgoal(0, obs)
    assert not env.compute_terminated(key, key, {})
