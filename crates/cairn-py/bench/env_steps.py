"""Env steps per second through Python: Cairn's tasks against MuJoCo's Fetch and panda-gym's Panda tasks, one env
and a vector env of 16, random actions, resets counted (as a user's loop sees them).

    python crates/cairn-py/bench/env_steps.py [--steps N] [--rounds R] [--only cairn|fetch|panda] [--threads T]

With ``--threads T`` (T > 1) Cairn's vector env is also measured stepping its envs on T threads (a column of its
own; the peers' rows have none: their vector envs step in one process).

The rounds alternate between the envs, so a change in the machine's load reaches every env alike; the median of
the rounds is reported, with the min and max. The peers are installed as ../shared/peers.md says; an env whose
package is missing is skipped with a note. docs/python.md has the figures and the machine they came from.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
import warnings

import gymnasium as gym
import numpy as np

warnings.filterwarnings("ignore")

PAIRS = [
    ("Cairn/ChestPush-v0", "FetchPush-v4", "PandaPush-v3"),
    ("Cairn/ChestPick-v0", "FetchPickAndPlace-v4", "PandaPickAndPlace-v3"),
    ("Cairn/BlockStack-v0", None, "PandaStack-v3"),
]


def family(gym_id: str) -> str:
    return "cairn" if gym_id.startswith("Cairn/") else "fetch" if gym_id.startswith("Fetch") else "panda"


def register(kind: str) -> bool:
    try:
        if kind == "cairn":
            import cairn_rl

            gym.register_envs(cairn_rl)
        elif kind == "fetch":
            import gymnasium_robotics

            gym.register_envs(gymnasium_robotics)
        else:
            import panda_gym  # noqa: F401
    except ImportError as missing:
        print(f"# {kind}: {missing}; skipped")
        return False
    return True


def single(gym_id: str):
    env = gym.make(gym_id)
    env.reset(seed=0)
    env.action_space.seed(0)

    def run(steps: int) -> float:
        start = time.perf_counter()
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                env.reset()
        return steps / (time.perf_counter() - start)

    return run


def vector(gym_id: str, n: int, threads: int = 1):
    if family(gym_id) == "cairn":
        import cairn_rl

        envs = cairn_rl.CairnVectorEnv(gym.spec(gym_id).kwargs["task"], n, threads=threads)
    else:
        envs = gym.vector.SyncVectorEnv([lambda: gym.make(gym_id) for _ in range(n)])
    envs.reset(seed=0)
    envs.action_space.seed(0)
    actions = [envs.action_space.sample() for _ in range(64)]

    def run(steps: int) -> float:
        rounds = max(1, steps // n)
        start = time.perf_counter()
        for t in range(rounds):
            envs.step(actions[t % 64])
        return rounds * n / (time.perf_counter() - start)

    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="env steps a round (default 3000)")
    parser.add_argument("--rounds", type=int, default=5, help="rounds (default 5)")
    parser.add_argument("--vector", type=int, default=16, help="envs of the vector env (default 16)")
    parser.add_argument("--only", choices=["cairn", "fetch", "panda"], help="one family of envs")
    parser.add_argument("--threads", type=int, default=1, help="also Cairn's vector env on this many threads")
    args = parser.parse_args()
    threaded = args.threads > 1
    kinds = {k for k in ("cairn", "fetch", "panda") if args.only in (None, k) and register(k)}
    runners = {}
    for row in PAIRS:
        for gym_id in row:
            if gym_id and family(gym_id) in kinds:
                runners[(gym_id, 1)] = single(gym_id)
                runners[(gym_id, args.vector)] = vector(gym_id, args.vector)
                if threaded and family(gym_id) == "cairn":
                    runners[(gym_id, "threads")] = vector(gym_id, args.vector, args.threads)
    rates: dict = {key: [] for key in runners}
    for key, run in runners.items():
        run(200)  # warm-up
    for _ in range(args.rounds):
        for key, run in runners.items():
            rates[key].append(run(args.steps))
    print(f"# {platform.processor() or platform.machine()}, load {os.getloadavg()[0]:.2f}, {args.rounds} rounds of "
          f"{args.steps} steps; steps/s median (min-max)")
    columns = [1, args.vector] + (["threads"] if threaded else [])
    extra = f" {args.threads} threads |" if threaded else ""
    print(f"| env | 1 env | vector of {args.vector} |{extra}")
    print("|---|---|---|" + ("---|" if threaded else ""))
    for row in PAIRS:
        for gym_id in row:
            if (gym_id, 1) not in rates:
                continue
            cells = []
            for column in columns:
                r = rates.get((gym_id, column))
                cells.append(f"{statistics.median(r):,.0f} ({min(r):,.0f}-{max(r):,.0f})" if r else "")
            print(f"| {gym_id} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
