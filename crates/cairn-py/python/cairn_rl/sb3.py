"""Stable-Baselines3 on Cairn's tasks (needs ``stable-baselines3``): ``CairnSb3VecEnv``, the native vector env as an
SB3 ``VecEnv``, and the three pieces SB3 lacks that Cairn's learners (as the paper's reference) have, which decide
whether HER learns these tasks in their budgets (docs/python.md, "Measured: the training loop against
Stable-Baselines3"):

    from stable_baselines3 import TD3, HerReplayBuffer
    from stable_baselines3.common.vec_env import DummyVecEnv
    from cairn_rl.sb3 import CairnSb3VecEnv, GoalVecNormalize, TerminalOnSuccessHerReplayBuffer, clip_targets

    env = GoalVecNormalize(CairnSb3VecEnv("push", num_envs=1), norm_reward=False, clip_obs=5.0)
    model = TD3("MultiInputPolicy", env, replay_buffer_class=TerminalOnSuccessHerReplayBuffer)
    clip_targets(model)                                  # again after every `TD3.load`

- ``GoalVecNormalize``: ``VecNormalize`` whose desired goals go through the achieved goals' statistics. A plain one
  fails on a task whose desired goal is the same in every episode (ChestPush): that key's variance is 0, and every
  hindsight goal is then normalised to thousands and clipped.
- ``TerminalOnSuccessHerReplayBuffer``: a sampled transition whose goal, relabelled or not, is reached (reward 0) is
  terminal for bootstrapping (Cairn's ``her.terminal_on_success``).
- ``clip_targets``: the target critics' values clamped to the return's range, ``[-1 / (1 - gamma), 0]`` for Cairn's
  -1 / 0 rewards (Cairn's ``clip_target``).

Measured on Cairn's ``push`` (a block pushed to a point) with DDPG (SB3's TD3 without delay or smoothing) and
Cairn's ``fast`` hyperparameters, seed 11: SB3 with its defaults tested 0.00 at 18 of 20 tests in 6,400 episodes;
with the last two it first tested 0.9 at 3,840 episodes (Cairn's own vanilla: 4,160).
On the whole of ChestPush (open the chest, then push) with DDPG, seed 11, SB3 given the last two and Cairn's other
settings (initialisation, 16 envs in lockstep, Adam's epsilon, the networks' input) learned only with one critic,
``policy_kwargs=dict(n_critics=1)``: first 0.9 at 5,440 episodes, as Cairn's vanilla; with TD3's two critics it
never did in 6,400 episodes. One seed: a finding, not yet a rule (docs/python.md, "Looking for it").

``CairnSb3VecEnv`` keeps Stable-Baselines3's conventions: an episode that ends is reset in the same step; ``dones``
is ``terminated or truncated``; ``infos[i]["terminal_observation"]`` holds the last observation and
``infos[i]["TimeLimit.truncated"]`` whether the episode was cut by its time limit rather than ended.
``env_method("compute_reward", ...)`` is what its ``HerReplayBuffer`` calls.
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.vec_env import VecNormalize
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from .envs import _episode_seed
from .errors import InputError
from .vector import CairnVectorEnv


def _episode_seed_of(options: dict | None) -> int | None:
    """An env's reset options as SB3 holds them: ``episode_seed`` (checked), nothing else."""
    unknown = sorted(set(options or {}) - {"episode_seed"})
    if unknown:
        raise InputError(f"unknown reset option(s) {unknown}: CairnSb3VecEnv takes episode_seed")
    return _episode_seed(options)


class CairnSb3VecEnv(VecEnv):
    """``num_envs`` envs of a Cairn task stepped in Rust, for Stable-Baselines3."""

    def __init__(self, task: str = "chest-push", num_envs: int = 1, *, blocks: int | None = None, threads: int = 1):
        self.vector = CairnVectorEnv(
            task, num_envs, autoreset_mode=AutoresetMode.SAME_STEP, blocks=blocks, threads=threads
        )
        super().__init__(num_envs, self.vector.single_observation_space, self.vector.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self):
        """Resets every env, with the seeds of ``seed()`` and the options of ``set_options()``: per env,
        ``{"episode_seed": n}`` starts Cairn's episode ``n`` itself (as ``CairnGoalEnv.reset`` takes it); an
        unknown option is an error, not ignored."""
        seeds = [None if s is None else int(s) for s in self._seeds]
        if all(s is None for s in seeds):
            seed_arg: Any = None
        else:
            seed_arg = seeds
        episode_seeds = [_episode_seed_of(options) for options in self._options]
        obs, info = self.vector.reset(seed=seed_arg)
        given = [i for i, s in enumerate(episode_seeds) if s is not None]
        if given:
            fresh = self.vector.reset_at(given, [episode_seeds[i] for i in given])
            for key in obs:
                obs[key][given] = fresh[key][given]
            info["is_success"][given] = self.vector._successes(fresh)[given]
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{"is_success": bool(info["is_success"][i])} for i in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, reward, terminated, truncated, info = self.vector.step(self._actions)
        dones = terminated | truncated
        infos: list[dict] = []
        for i in range(self.num_envs):
            if dones[i]:
                entry = {
                    "is_success": bool(info["final_info"]["is_success"][i]),
                    "terminal_observation": info["final_obs"][i],
                    "TimeLimit.truncated": bool(truncated[i] and not terminated[i]),
                }
            else:
                entry = {"is_success": bool(info["is_success"][i])}
            infos.append(entry)
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        pass

    def _indices(self, indices) -> list[int]:
        """The env indices SB3 names (``None``: all; an int; a sequence), each checked to be one of the envs."""
        if indices is None:
            return list(range(self.num_envs))
        chosen = [indices] if isinstance(indices, (int, np.integer)) else list(indices)
        for i in chosen:
            if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < self.num_envs:
                raise InputError(f"env index {i!r} is out of range for {self.num_envs} envs")
        return [int(i) for i in chosen]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        """An attribute of the envs, one entry per index (the envs of one task share their attributes)."""
        return [getattr(self.vector, attr_name) for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        """Sets an attribute the envs share: only for all of them at once (``indices`` of every env, or ``None``);
        setting it for some would set it for all, so that is refused."""
        if sorted(set(self._indices(indices))) != list(range(self.num_envs)):
            raise InputError(f"the envs share `{attr_name}`: set it for all {self.num_envs} envs, not for some")
        setattr(self.vector, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        """A goal-env method, one result per index: one that takes an env's ``index`` first (``subgoal``) is called
        for each env named; the others (``compute_reward``) are the envs' shared one."""
        method = getattr(self.vector, method_name)
        chosen = self._indices(indices)
        parameters = list(inspect.signature(method).parameters)
        if parameters and parameters[0] == "index":
            return [method(i, *method_args, **method_kwargs) for i in chosen]
        return [method(*method_args, **method_kwargs) for _ in chosen]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self):
        return list(self.vector.render() or [])


class GoalVecNormalize(VecNormalize):
    """``VecNormalize`` for goal envs: ``observation`` and ``achieved_goal`` normalised by their own running
    statistics, ``desired_goal`` by the achieved goals' (the same space: a desired goal is a state to achieve), as
    Cairn's learners normalise goals. Keyword arguments are ``VecNormalize``'s; ``norm_obs_keys`` defaults to the
    two keys whose statistics it keeps."""

    def __init__(self, venv: VecEnv, **kwargs):
        kwargs.setdefault("norm_obs_keys", ["observation", "achieved_goal"])
        if "desired_goal" in kwargs["norm_obs_keys"]:
            raise InputError("desired_goal is normalised by the achieved goals' statistics: leave it out of norm_obs_keys")
        super().__init__(venv, **kwargs)

    def normalize_obs(self, obs):
        return self._desired_goals(obs, super().normalize_obs(obs), self._normalize_obs)

    def unnormalize_obs(self, obs):
        # SB3 applies it to an episode's last observation before storing it (VecNormalize hands that one over
        # normalised), so it must invert the desired goal too.
        return self._desired_goals(obs, super().unnormalize_obs(obs), self._unnormalize_obs)

    def _desired_goals(self, obs, result, transform):
        """``result`` with ``obs``'s desired goal put through ``transform`` with the achieved goals' statistics."""
        if isinstance(obs, dict) and self.norm_obs:
            goals = transform(obs["desired_goal"], self.obs_rms["achieved_goal"])
            result["desired_goal"] = goals.astype(np.float32)
        return result


class TerminalOnSuccessHerReplayBuffer(HerReplayBuffer):
    """``HerReplayBuffer`` whose sampled transitions are terminal where their goal, relabelled or not, is reached:
    reward 0, Cairn's success reward (``her.terminal_on_success``, the paper's reference). SB3 keeps the stored
    ``done`` instead, which for a relabelled goal says nothing about that goal."""

    def sample(self, batch_size: int, env: VecNormalize | None = None):
        batch = super().sample(batch_size, env)
        return batch._replace(dones=(batch.rewards == 0).float())


def clip_targets(model, low: float | None = None, high: float = 0.0):
    """Clamps the target critics' values of an SB3 actor-critic (TD3, DDPG, SAC) to ``[low, high]``, by default
    ``[-1 / (1 - gamma), 0]``: the range of a discounted return of -1 / 0 rewards, so that the bootstrapped target
    ``r + gamma * Q'`` lies in it too (SAC's entropy term is added after the clamp). Cairn clips the target itself
    (``clip_target``); clamping ``Q'`` is the same wherever ``Q'`` is in range. The clamp is on this model object:
    call it again after ``load``. Returns the model."""
    critic_target = getattr(model, "critic_target", None)
    if critic_target is None:
        raise TypeError(f"{type(model).__name__} has no target critics (clip_targets is for TD3, DDPG and SAC)")
    if getattr(critic_target, "_cairn_clipped", False):
        raise InputError("clip_targets was already applied to this model")
    low = -1.0 / (1.0 - model.gamma) if low is None else float(low)
    if not low < high:
        raise InputError(f"clip_targets needs low < high, got [{low}, {high}]")
    forward = critic_target.forward
    critic_target.forward = lambda obs, actions: tuple(q.clamp(low, high) for q in forward(obs, actions))
    critic_target._cairn_clipped = True
    return model
