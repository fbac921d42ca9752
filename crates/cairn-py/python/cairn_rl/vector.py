"""``CairnVectorEnv``: N envs of one Cairn task stepped in Rust, as a ``gymnasium.vector.VectorEnv``."""

from __future__ import annotations

import json

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _native
from .errors import InputError
from .envs import _SEED_BOUND, as_actions, as_goals, spaces_of, task_name


class CairnVectorEnv(VectorEnv):
    """``num_envs`` envs of one task, stepped together in Rust with the interpreter's lock released.

    It behaves as ``gymnasium.vector.SyncVectorEnv`` over ``gymnasium.make`` of the same id, step for step
    (``tests/python/test_vector.py`` checks it): ``reset(seed=s)`` seeds env ``i`` with ``s + i``, and every
    episode's Cairn seed is drawn from that env's generator, as ``CairnGoalEnv`` draws it.

    Autoreset (``autoreset_mode``, Gymnasium's modes):

    - ``NEXT_STEP`` (the default, Gymnasium's): the step that ends an episode returns its last observation; the
      next step resets that env instead of stepping it (its action is ignored) and returns reward 0, not ended,
      with the reset's info (``episode_seed``).
    - ``SAME_STEP``: the step that ends an episode resets the env at once and returns the new episode's first
      observation; the last one is in ``info["final_obs"]`` (an object array of per-env dicts) and its info in
      ``info["final_info"]``. This is Stable-Baselines3's convention (``cairn_rl.sb3``).
    - ``DISABLED``: the caller resets ended envs with ``reset(options={"reset_mask": mask})``.

    Infos hold ``is_success`` (and its mask ``_is_success``) every step, ``episode_seed`` for envs just reset.
    """

    def __init__(
        self,
        task: str = "chest-push",
        num_envs: int = 1,
        *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        blocks: int | None = None,
        max_episode_steps: int | None = None,
        threads: int = 1,
    ):
        """``threads``: how many threads a step uses (at most one per env), each stepping a contiguous group of
        envs; the results are the same as on one thread. ``max_episode_steps`` is what ``gymnasium.make_vec``
        passes from the registration: a Cairn task's episode length is its own, so only that value (or None) is
        accepted."""
        self.task = task_name(task, blocks)
        for name, value in (("num_envs", num_envs), ("threads", threads)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise TypeError(f"{name} must be an int, not {type(value).__name__}")
        try:
            self._native = _native.VecEnv(self.task, int(num_envs), int(threads))
        except (ValueError, OverflowError) as error:
            raise InputError(f"Cairn task {self.task!r}, {num_envs} envs, {threads} threads: {error}") from None
        self.threads: int = self._native.threads
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        about = json.loads(self._native.spec_json())
        self.cairn_spec: dict = about["spec"]
        steps = self.cairn_spec["max_episode_steps"]
        if max_episode_steps is not None and max_episode_steps != steps:
            raise InputError(f"max_episode_steps={max_episode_steps}: task {self.task!r} has episodes of {steps} steps")
        self.subgoal_names: tuple[str, ...] = tuple(about["subgoals"])
        self.num_envs = int(num_envs)
        self.single_observation_space, self.single_action_space = spaces_of(self.cairn_spec)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        drawn = about["render_mode"]
        self.metadata = {"autoreset_mode": self.autoreset_mode, "render_modes": [drawn] if drawn else []}
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(
                f"render_mode={render_mode!r}: task {self.task!r} renders {self.metadata['render_modes'] or 'nothing'}"
            )
        self.render_mode = render_mode
        self._generators: list[np.random.Generator | None] = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._seeds = np.zeros(self.num_envs, dtype=np.uint64)

    # -- seeds --------------------------------------------------------------------------------------------------

    def _draw(self, indices) -> list[int]:
        """The next episode seed of each env in ``indices``, from its own generator (as ``CairnGoalEnv.reset``)."""
        drawn = []
        for i in indices:
            if self._generators[i] is None:
                self._generators[i], _ = seeding.np_random(None)
            drawn.append(int(self._generators[i].integers(0, _SEED_BOUND)))
        return drawn

    @staticmethod
    def _dict(triple) -> dict[str, np.ndarray]:
        observation, achieved, desired = triple
        return {"observation": observation, "achieved_goal": achieved, "desired_goal": desired}

    def _successes(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return self._native.compute_reward(obs["achieved_goal"], obs["desired_goal"]) == 0.0

    def _reset_envs(self, indices: np.ndarray) -> dict[str, np.ndarray]:
        seeds = self._draw(indices)
        self._seeds[indices] = seeds
        return self._dict(self._native.reset([int(i) for i in indices], seeds))

    def reset_at(self, indices: list[int], episode_seeds: list[int]) -> dict[str, np.ndarray]:
        """Starts Cairn's episode ``episode_seeds[j]`` in env ``indices[j]`` (as ``CairnGoalEnv.reset`` with
        ``options={"episode_seed": n}``); returns every env's observation (the others' as they were)."""
        if len(indices) != len(episode_seeds):
            raise InputError(f"{len(indices)} envs for {len(episode_seeds)} episode seeds")
        for i in indices:
            if not 0 <= int(i) < self.num_envs:
                raise InputError(f"env index {i} is out of range for {self.num_envs} envs")
        seeds = [int(s) for s in episode_seeds]
        self._seeds[list(indices)] = seeds
        self._autoreset[list(indices)] = False
        return self._dict(self._native.reset([int(i) for i in indices], seeds))

    # -- the VectorEnv API --------------------------------------------------------------------------------------

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        """Resets every env (or those of ``options["reset_mask"]``); ``seed`` as ``SyncVectorEnv`` takes it."""
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise InputError(f"{len(seeds)} seeds for {self.num_envs} envs")
        mask = np.ones(self.num_envs, dtype=bool)
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"], dtype=bool)
            if mask.shape != (self.num_envs,):
                raise InputError(f"reset_mask has shape {mask.shape}, expected ({self.num_envs},)")
        for i, s in enumerate(seeds):
            if s is not None and mask[i]:
                self._generators[i], _ = seeding.np_random(s)
        indices = np.flatnonzero(mask)
        obs = self._reset_envs(indices)
        self._autoreset[indices] = False
        info = {
            "episode_seed": np.where(mask, self._seeds, 0),
            "_episode_seed": mask,
            "is_success": self._successes(obs) & mask,
            "_is_success": mask.copy(),
        }
        return obs, info

    def step(self, actions):
        actions = as_actions(actions, self.single_action_space, self.num_envs)
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset.any():
            ended = np.flatnonzero(self._autoreset).tolist()
            raise InputError(f"envs {ended} ended their episodes: reset them first (autoreset is disabled)")
        resetting = self._autoreset if self.autoreset_mode == AutoresetMode.NEXT_STEP else None
        active = None if resetting is None or not resetting.any() else (~resetting).tolist()
        triple, reward, terminated, truncated, success = self._native.step(actions, active)
        obs = self._dict(triple)
        reward = reward.astype(np.float64)
        info: dict = {"is_success": success, "_is_success": np.ones(self.num_envs, dtype=bool)}
        if active is not None:
            indices = np.flatnonzero(resetting)
            fresh = self._reset_envs(indices)
            for key in obs:
                obs[key][indices] = fresh[key][indices]
            self._add_reset_info(info, obs, indices)
        ended = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP and ended.any():
            indices = np.flatnonzero(ended)
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in indices:
                final_obs[i] = {key: value[i].copy() for key, value in obs.items()}
            info["final_obs"], info["_final_obs"] = final_obs, ended.copy()
            info["final_info"] = {"is_success": success & ended, "_is_success": ended.copy()}
            info["_final_info"] = ended.copy()
            fresh = self._reset_envs(indices)
            for key in obs:
                obs[key][indices] = fresh[key][indices]
            self._add_reset_info(info, obs, indices)
        self._autoreset = ended if self.autoreset_mode != AutoresetMode.SAME_STEP else np.zeros_like(ended)
        return obs, reward, terminated, truncated, info

    def _add_reset_info(self, info: dict, obs: dict[str, np.ndarray], indices: np.ndarray) -> None:
        """The infos of envs just reset: their episode seeds and whether their first state meets its goal."""
        mask = np.zeros(self.num_envs, dtype=bool)
        mask[indices] = True
        info["episode_seed"] = np.where(mask, self._seeds, 0)
        info["_episode_seed"] = mask
        success = info["is_success"].copy()
        success[indices] = self._successes(obs)[indices]
        info["is_success"] = success

    # -- goals and subgoals -------------------------------------------------------------------------------------

    def compute_reward(self, achieved_goal, desired_goal, info=None):
        """Rewards over the leading axes, as ``CairnGoalEnv.compute_reward``."""
        return self._native.compute_reward(as_goals(achieved_goal, "achieved_goal"), as_goals(desired_goal, "desired_goal"))

    def subgoal(self, index: int, k: int, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Subgoal ``k`` of env ``index`` at the state ``obs`` (that env's row), as ``CairnGoalEnv.subgoal``."""
        achieved = as_goals(obs["achieved_goal"], "achieved_goal")
        return self._native.subgoal(int(index), int(k), achieved, as_goals(obs["observation"], "observation"))

    def render(self):
        """Every env's picture (a tuple), with ``render_mode`` set."""
        if self.render_mode is None:
            return None
        return tuple(self._native.render(i) for i in range(self.num_envs))
