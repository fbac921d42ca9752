"""The pieces of `bench/sb3_vs_cairn.py` that set SB3 up as Cairn (needs stable-baselines3 and torch; not in CI):

    pytest crates/cairn-py/tests/python/sb3
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="the SB3 tests need stable-baselines3 (docs/python.md)")

import torch  # noqa: E402
from stable_baselines3 import SAC, TD3  # noqa: E402

import cairn_rl  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "bench"))
import sb3_vs_cairn as script  # noqa: E402

gym.register_envs(cairn_rl)


class Identity:
    """A training env's normaliser that leaves observations as they are."""

    def normalize_obs(self, obs):
        return obs


class Towards:
    """A policy that moves the gripper straight to the desired goal (Reach: the goal is the gripper's position)."""

    def predict(self, obs, deterministic):
        return np.clip(20.0 * (obs["desired_goal"] - obs["achieved_goal"]), -1.0, 1.0).astype(np.float32), None


class Still:
    def predict(self, obs, deterministic):
        return np.zeros(3, dtype=np.float32), None


def test_the_chained_test_counts_a_subgoal_held_and_not_one_missed():
    assert script.chained_test(Towards(), Identity(), "Cairn/Reach-v0", 0, 10, 3, 3) == 1.0
    assert script.chained_test(Still(), Identity(), "Cairn/Reach-v0", 0, 10, 3, 3) == 0.0
    # Holding a goal once is not holding it three steps.
    assert script.chained_test(Towards(), Identity(), "Cairn/Reach-v0", 0, 10, 3, 1000) == 0.0


def test_the_chained_test_of_the_final_subgoal_equals_the_final_goal_test_for_one_subgoal():
    for model in (Towards(), Still()):
        chained = script.chained_test(model, Identity(), "Cairn/Reach-v0", 0, 10, 4, 3)
        assert chained == script.test(model, Identity(), "Cairn/Reach-v0", 10, 4, 3)


def _options(**set):
    defaults = dict(adam_epsilon=None, goal_inputs=False, critics=None)
    return argparse.Namespace(**{**defaults, **set})


@pytest.mark.parametrize("algo", [TD3, SAC])
def test_cairn_init_is_orthogonal_with_zero_biases_and_copies_the_targets(algo):
    env = gym.make("Cairn/ChestPush-v0")
    model = algo("MultiInputPolicy", env, policy_kwargs=script.policy_options(_options(), [64, 64]), buffer_size=100,
                 device="cpu", seed=3)
    script.cairn_init(model)
    hidden = model.critic.q_networks[0][2].weight.detach()
    assert torch.allclose(hidden @ hidden.T, 2.0 * torch.eye(64), atol=1e-4)
    output = model.critic.q_networks[0][4].weight.detach()
    assert torch.allclose((output ** 2).sum(), torch.tensor(1.0), atol=1e-5)
    assert all(not layer.bias.detach().any() for layer in model.critic.q_networks[1] if isinstance(layer, torch.nn.Linear))
    for online, target in zip(model.critic.parameters(), model.critic_target.parameters()):
        assert torch.equal(online, target)
    if algo is TD3:
        for online, target in zip(model.actor.parameters(), model.actor_target.parameters()):
            assert torch.equal(online, target)


def test_the_policy_options_reach_sb3():
    env = gym.make("Cairn/ChestPush-v0")
    model = TD3("MultiInputPolicy", env, buffer_size=100, device="cpu",
                policy_kwargs=script.policy_options(_options(adam_epsilon=1e-5, goal_inputs=True, critics=1), [32]))
    assert len(model.critic.q_networks) == 1
    assert model.actor.optimizer.defaults["eps"] == 1e-5
    # The observation (44) and the desired goal (7), not the achieved goal.
    assert model.actor.mu[0].in_features == 51


def test_lockstep_collects_n_episodes_then_makes_n_times_the_updates():
    assert script.collection(1, 50, 10) == dict(train_freq=(1, "episode"), gradient_steps=10)
    assert script.collection(16, 50, 10) == dict(train_freq=(50, "step"), gradient_steps=160)


def test_the_actor_can_follow_the_smallest_critic():
    env = gym.make("Cairn/ChestPush-v0")
    model = TD3("MultiInputPolicy", env, buffer_size=100, device="cpu", seed=2, policy_kwargs=dict(net_arch=[16]))
    one = model.policy.obs_to_tensor(env.reset(seed=0)[0])[0]
    obs = {key: value.repeat(64, 1) for key, value in one.items()}
    actions = torch.rand(64, 3, generator=torch.Generator().manual_seed(0)) * 2 - 1
    first = model.critic.q1_forward(obs, actions)
    script.actor_on_smallest_critic(model)
    both = torch.cat(model.critic(obs, actions), dim=1)
    assert torch.equal(first, both[:, :1])
    assert (both[:, 1] < both[:, 0]).any(), "a batch where the second critic is sometimes the smaller"
    assert torch.equal(model.critic.q1_forward(obs, actions), both.min(dim=1, keepdim=True)[0])
