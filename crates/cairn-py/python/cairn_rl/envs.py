"""``CairnGoalEnv``: one Cairn task as a Gymnasium goal env."""

from __future__ import annotations

import json
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from . import _native
from .errors import InputError

# The largest episode seed drawn from the env's generator (Cairn's reset takes an unsigned 64-bit seed).
_SEED_BOUND = 2**63


def task_name(task: str, blocks: int | None = None) -> str:
    """The Cairn task of a name and a BlockStack block count (``blocks=3`` makes ``block-stack`` the 3-block
    one; 2 to 6 blocks ship)."""
    if not isinstance(task, str):
        raise TypeError(f"task must be a task name (str), not {type(task).__name__}")
    if blocks is None:
        return task
    if task != "block-stack" and not task.startswith("block-stack-"):
        raise InputError(f"blocks={blocks!r} applies to BlockStack only, not to task {task!r}")
    if isinstance(blocks, bool) or not isinstance(blocks, (int, np.integer)):
        raise TypeError(f"blocks must be an int, not {type(blocks).__name__}")
    name = "block-stack" if blocks == 2 else f"block-stack-{int(blocks)}"
    shipped = [n for n, *_ in _native.tasks() if n == "block-stack" or n.startswith("block-stack-")]
    if name not in shipped:
        counts = ", ".join("2" if n == "block-stack" else n.rsplit("-", 1)[1] for n in shipped)
        raise InputError(f"blocks={blocks} is not a BlockStack Cairn ships: {counts} blocks")
    return name


def _episode_seed(options: dict | None) -> int | None:
    """The ``episode_seed`` of reset options, checked."""
    if not options or "episode_seed" not in options:
        return None
    value = options["episode_seed"]
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"options['episode_seed'] must be an int, not {type(value).__name__}")
    if not 0 <= int(value) < 2**64:
        raise InputError(f"options['episode_seed'] is from 0 to 2**64 - 1, got {value}")
    return int(value)


def spaces_of(spec: dict) -> tuple[spaces.Dict, spaces.Space]:
    """The observation and action spaces of a Cairn env spec."""
    obs_dim = sum(c["width"] for c in spec["observation_layout"]["components"])
    goal_dim = sum(c["width"] for c in spec["goal_layout"]["components"])
    unbounded = {"low": -np.inf, "high": np.inf, "dtype": np.float32}
    observation_space = spaces.Dict(
        {
            "observation": spaces.Box(shape=(obs_dim,), **unbounded),
            "achieved_goal": spaces.Box(shape=(goal_dim,), **unbounded),
            "desired_goal": spaces.Box(shape=(goal_dim,), **unbounded),
        }
    )
    action = spec["action_space"]
    if "Discrete" in action:
        action_space: spaces.Space = spaces.Discrete(action["Discrete"]["n"])
    else:
        box = action["Box"]
        low, high = np.asarray(box["low"], np.float32), np.asarray(box["high"], np.float32)
        action_space = spaces.Box(low=low, high=high, dtype=np.float32)
    return observation_space, action_space


def as_goals(values: Any, what: str) -> np.ndarray:
    """A float32, C-contiguous array of goals, or a TypeError naming ``what``."""
    array = np.asarray(values)
    if array.dtype.kind not in "fiu":
        raise TypeError(f"{what} must hold numbers, not {array.dtype}")
    return np.ascontiguousarray(array, dtype=np.float32)


def as_actions(values: Any, action_space: spaces.Space, rows: int | None) -> np.ndarray:
    """Actions as Cairn takes them: float32, one row per env (``rows``; ``None`` for one env), a discrete action as
    its index. Raises TypeError for a dtype that is not numeric, ValueError for a wrong shape or index."""
    array = np.asarray(values)
    if array.dtype.kind not in "fiu":
        raise TypeError(f"actions must be numbers, not {array.dtype}")
    if isinstance(action_space, spaces.Discrete):
        expected: tuple[int, ...] = (rows,) if rows is not None else ()
        if array.shape != expected and not (rows is None and array.shape == (1,)):
            raise InputError(f"a discrete action has shape {expected}, got {array.shape}")
        if array.dtype.kind == "f" and not np.all(np.isfinite(array) & (array == np.round(array))):
            raise InputError(f"a discrete action is a whole number from 0 to {action_space.n - 1}, got {array}")
        if np.any((array < 0) | (array >= action_space.n)):
            raise InputError(f"a discrete action is from 0 to {action_space.n - 1}, got {array}")
        return np.ascontiguousarray(array.reshape(-1, 1) if rows is not None else array.reshape(1), np.float32)
    expected = (rows, *action_space.shape) if rows is not None else action_space.shape
    if array.shape != expected:
        raise InputError(f"actions have shape {expected}, got {array.shape}")
    return np.ascontiguousarray(array, dtype=np.float32)


class CairnGoalEnv(gymnasium.Env):
    """A Cairn task as a Gymnasium goal env.

    Observations are dicts of float32 ``observation``, ``achieved_goal`` and ``desired_goal``; the reward is
    Cairn's sparse reward (0 when the achieved goal meets the desired one, else -1); ``info["is_success"]`` says
    whether it does. ``reset(seed=s)`` seeds the env's generator, from which every episode's Cairn seed is drawn
    (``info["episode_seed"]``; ``cairn`` commands take it as ``--seed``): the same seed gives the same episode.

    The task's decomposition: ``subgoal_names``, ``subgoal(k, obs)`` (subgoal ``k``'s goal at a state) and
    ``set_desired_goal(goal)`` hand subgoals over, for abstract demonstrations with any agent.
    """

    metadata = {"render_modes": ["rgb_array", "ansi"], "render_fps": 25}

    def __init__(
        self, task: str = "chest-push", render_mode: str | None = None, blocks: int | None = None, view: str | None = None
    ):
        """``view`` draws ``render()`` from another of the task's views (the manipulation tasks' ``"side"`` camera;
        ``cairn tasks --json`` lists them); the env's episodes are the same from any view."""
        self.task = task_name(task, blocks)
        if view is not None and not isinstance(view, str):
            raise TypeError(f"view must be a str, not {type(view).__name__}")
        try:
            self._native = _native.Env(self.task, view)
        except ValueError as error:
            raise InputError(f"Cairn task {self.task!r}: {error}") from None
        about = json.loads(self._native.spec_json())
        self.cairn_spec: dict = about["spec"]
        self.description: str = about["description"]
        self.subgoal_names: tuple[str, ...] = tuple(about["subgoals"])
        self.observation_space, self.action_space = spaces_of(self.cairn_spec)
        drawn = about["render_mode"]
        self.metadata = {
            "render_modes": [drawn] if drawn else [],
            "render_fps": 4 if drawn == "ansi" else 25,
        }
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(
                f"render_mode={render_mode!r}: task {self.task!r} renders {self.metadata['render_modes'] or 'nothing'}"
            )
        self.render_mode = render_mode
        self.terminates_on_success: bool = self.cairn_spec["terminates_on_success"]

    @staticmethod
    def _dict(triple) -> dict[str, np.ndarray]:
        observation, achieved, desired = triple
        return {"observation": observation, "achieved_goal": achieved, "desired_goal": desired}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Starts an episode. ``options={"episode_seed": n}`` starts Cairn's episode ``n`` itself (what ``cairn
        render --seed n`` shows, and what ``info["episode_seed"]`` of another reset names) without drawing from the
        generator."""
        super().reset(seed=seed)
        episode_seed = _episode_seed(options)
        if episode_seed is None:
            episode_seed = int(self.np_random.integers(0, _SEED_BOUND))
        obs = self._dict(self._native.reset(episode_seed))
        success = bool(self._native.compute_reward(obs["achieved_goal"], obs["desired_goal"]) == 0.0)
        return obs, {"episode_seed": episode_seed, "is_success": success}

    def step(self, action):
        triple, reward, terminated, truncated, success = self._native.step(as_actions(action, self.action_space, None))
        return self._dict(triple), float(reward), terminated, truncated, {"is_success": success}

    def compute_reward(self, achieved_goal, desired_goal, info=None):
        """Rewards over the leading axes (the last axis is the goal), as Stable-Baselines3's HER calls it: a float32
        array of the leading shape (a 0-d one for a single pair)."""
        achieved = as_goals(achieved_goal, "achieved_goal")
        desired = as_goals(desired_goal, "desired_goal")
        return self._native.compute_reward(achieved, desired)

    def compute_terminated(self, achieved_goal, desired_goal, info=None):
        """Whether reaching ``desired_goal`` would end the episode: only in an env that ends on success (DoorKey),
        and only for the episode's final goal (a subgoal handed over is a success, not an end)."""
        rewards = self.compute_reward(achieved_goal, desired_goal, info)
        if not self.terminates_on_success:
            return np.zeros(np.shape(rewards), dtype=bool)
        final = self._native.final_goal()
        is_final = np.all(as_goals(desired_goal, "desired_goal") == final, axis=-1) if final is not None else False
        return (rewards == 0.0) & is_final

    def compute_truncated(self, achieved_goal, desired_goal, info=None):
        """Never from goals: an episode is truncated by its step count only."""
        return np.zeros(np.shape(self.compute_reward(achieved_goal, desired_goal, info)), dtype=bool)

    @property
    def final_goal(self) -> np.ndarray | None:
        """The running episode's final goal (what its reset drew), whatever goal is shown now."""
        return self._native.final_goal()

    def subgoal(self, k: int, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Subgoal ``k`` of the task's decomposition at the state ``obs`` (its achieved goal and observation),
        towards the running episode's final goal. The last subgoal is the final goal."""
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise TypeError(f"k must be a subgoal index (int), not {type(k).__name__}")
        if not 0 <= k < len(self.subgoal_names):
            raise InputError(f"subgoal {k} is out of range: the task has {len(self.subgoal_names)} subgoals")
        achieved = as_goals(obs["achieved_goal"], "achieved_goal")
        return self._native.subgoal(int(k), achieved, as_goals(obs["observation"], "observation"))

    def set_desired_goal(self, goal) -> None:
        """Shows ``goal`` as the desired goal until the next reset: the next observations and rewards are against
        it (how a subgoal is handed over)."""
        self._native.set_desired_goal(as_goals(goal, "goal"))

    def render(self):
        """An (H, W, 3) uint8 picture for ``rgb_array``, the grid as text for ``ansi``; None without a mode."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() without a render_mode: pass render_mode= to gymnasium.make")
            return None
        return self._native.render()
