"""What threads buy the native vector env: 16 envs of a task stepped `STEPS` times through `CairnVectorEnv.step`.

    python crates/cairn-py/bench/vec_threads.py TASK THREADS STEPS            # the loop alone (for paired.py)
    python crates/cairn-py/bench/vec_threads.py TASK THREADS STEPS --report   # also prints ms per vector step

`python paired.py --a "$PY vec_threads.py chest-push 2 1000" --b "$PY vec_threads.py chest-push 1 1000"` gives the
whole process's wall ratio (docs/python.md); `--report` times the native step alone and the full Gymnasium step.
"""

import sys
import time

import numpy as np

import cairn_rl

task, threads, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
envs = cairn_rl.CairnVectorEnv(task, 16, threads=threads)
envs.reset(seed=0)
envs.action_space.seed(0)
actions = [envs.action_space.sample() for _ in range(64)]
start = time.perf_counter()
for i in range(steps):
    envs.step(actions[i % 64])
full = (time.perf_counter() - start) / steps
if "--report" in sys.argv:
    native = cairn_rl.CairnVectorEnv(task, 16, threads=threads, autoreset_mode="SameStep")
    native.reset(seed=0)
    inner, done, start = native._native, 0, time.perf_counter()
    for i in range(steps):
        try:
            inner.step(np.ascontiguousarray(actions[i % 64], dtype=np.float32))
        except ValueError:  # every episode ended: reset them all, as the measurement in docs/python.md did
            native.reset(seed=i)
        done += 1
    print(f"{task}, {threads} threads: native {1e3 * (time.perf_counter() - start) / done:.2f} ms, "
          f"full {1e3 * full:.2f} ms per vector step")
