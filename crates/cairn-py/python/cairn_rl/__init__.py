"""Cairn from Python: fast sparse-reward goal envs for Gymnasium and Stable-Baselines3, and Cairn's trainer.

Importing the package registers a Gymnasium id for every shipped task::

    import gymnasium as gym
    import cairn_rl

    gym.register_envs(cairn_rl)
    env = gym.make("Cairn/ChestPush-v0")
    obs, info = env.reset(seed=11)

``cairn_rl.tasks()`` lists them. Each env is a goal env (``observation`` / ``achieved_goal`` /
``desired_goal``, ``compute_reward`` batched as Stable-Baselines3's HER calls it) and carries its task's
decomposition (``subgoal_names``, ``subgoal(k, obs)``, ``set_desired_goal``). ``CairnVectorEnv`` steps N envs in
Rust; ``cairn_rl.sb3.CairnSb3VecEnv`` adapts it to Stable-Baselines3, and ``cairn_rl.sb3`` also has what SB3
needs to learn these tasks as Cairn's learners do (``GoalVecNormalize``, ``TerminalOnSuccessHerReplayBuffer``,
``clip_targets``). ``cairn_rl.train`` trains a task as ``cairn train`` does, into the same run directory.
"""

from __future__ import annotations

import gymnasium

from . import _native, errors
from .envs import CairnGoalEnv, task_name
from .errors import CairnError
from .decompose import decompose
from .report import report
from .training import Interrupted, Run, read_metrics, resume, train
from .vector import CairnVectorEnv

__version__ = _native.__version__

__all__ = [
    "CairnError",
    "CairnGoalEnv",
    "CairnVectorEnv",
    "Interrupted",
    "Run",
    "decompose",
    "errors",
    "read_metrics",
    "report",
    "resume",
    "task_name",
    "tasks",
    "train",
]


def tasks() -> list[dict]:
    """Every shipped task: its name (what ``cairn train --task`` takes), Gymnasium id, description and episode
    length."""
    return [
        {"name": name, "id": gym_id, "description": description, "max_episode_steps": steps}
        for name, gym_id, description, steps in _native.tasks()
    ]


def _register() -> None:
    for task in tasks():
        if task["id"] in gymnasium.registry:
            continue
        gymnasium.register(
            id=task["id"],
            entry_point="cairn_rl.envs:CairnGoalEnv",
            vector_entry_point="cairn_rl.vector:CairnVectorEnv",
            kwargs={"task": task["name"]},
            max_episode_steps=task["max_episode_steps"],
        )


_register()
