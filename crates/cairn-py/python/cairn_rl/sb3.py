"""``CairnSb3VecEnv``: the native vector env as a Stable-Baselines3 ``VecEnv`` (needs ``stable-baselines3``).

    from stable_baselines3 import SAC, HerReplayBuffer
    from cairn_rl.sb3 import CairnSb3VecEnv

    env = CairnSb3VecEnv("chest-push", num_envs=1)
    model = SAC("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer)

Stable-Baselines3's conventions: an episode that ends is reset in the same step; ``dones`` is
``terminated or truncated``; ``infos[i]["terminal_observation"]`` holds the last observation and
``infos[i]["TimeLimit.truncated"]`` whether the episode was cut by its time limit rather than ended.
``env_method("compute_reward", ...)`` is what its ``HerReplayBuffer`` calls.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from .vector import CairnVectorEnv


class CairnSb3VecEnv(VecEnv):
    """``num_envs`` envs of a Cairn task stepped in Rust, for Stable-Baselines3."""

    def __init__(self, task: str = "chest-push", num_envs: int = 1, *, blocks: int | None = None, threads: int = 1):
        self.vector = CairnVectorEnv(
            task, num_envs, autoreset_mode=AutoresetMode.SAME_STEP, blocks=blocks, threads=threads
        )
        super().__init__(num_envs, self.vector.single_observation_space, self.vector.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self):
        seeds = [None if s is None else int(s) for s in self._seeds]
        if all(s is None for s in seeds):
            seed_arg: Any = None
        else:
            seed_arg = seeds
        obs, info = self.vector.reset(seed=seed_arg)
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
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.vector, attr_name) for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self.vector, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        """``compute_reward`` (and the other goal-env methods), as the envs share one reward function."""
        method = getattr(self.vector, method_name)
        return [method(*method_args, **method_kwargs) for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self):
        return list(self.vector.render() or [])
