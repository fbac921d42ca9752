"""Times two commands against each other, pair by pair: A B A B ..., each a whole process (start-up included).

    python crates/cairn-py/bench/paired.py -n 4 --a "sh one_epoch_cairn.sh" --b "sh one_epoch_sb3.sh"

Prints each pair's wall and CPU seconds and the ratio A / B of that pair, then the median, min and max of each.
Running the two in turn keeps the ratio meaningful when the machine's speed drifts during the call (another run on
the other core finishing, a build starting): quote the median ratio, and read a wide min-max spread as a noisy
machine. The commands' output is thrown away; one that needs a pipe is written as `sh -c '...'`.
"""

from __future__ import annotations

import argparse
import resource
import shlex
import statistics
import subprocess
import time


def timed(command: str) -> tuple[float, float]:
    """Wall and CPU (user + system) seconds of one run of `command` and its children."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    finished = subprocess.run(shlex.split(command), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if finished.returncode != 0:
        raise SystemExit(f"`{command}` exited with {finished.returncode}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def spread(values: list[float]) -> str:
    return f"median {statistics.median(values):.3f}  min {min(values):.3f}  max {max(values):.3f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=int, default=5, help="pairs to run (default 5)")
    parser.add_argument("--a", required=True, help="command A (the one measured)")
    parser.add_argument("--b", required=True, help="command B (the yardstick)")
    args = parser.parse_args()
    if args.n < 1:
        parser.error(f"-n must be at least 1, got {args.n}")
    rows = []
    for pair in range(1, args.n + 1):
        a, b = timed(args.a), timed(args.b)
        rows.append((a, b))
        print(f"pair {pair}: A wall {a[0]:.2f} s cpu {a[1]:.2f} s | B wall {b[0]:.2f} s cpu {b[1]:.2f} s | "
              f"A/B wall {a[0] / b[0]:.4f}", flush=True)
    print("A wall s   ", spread([a[0] for a, _ in rows]))
    print("B wall s   ", spread([b[0] for _, b in rows]))
    print("A/B wall   ", spread([a[0] / b[0] for a, b in rows]))
    if all(b[1] > 0 for _, b in rows):
        print("A/B cpu    ", spread([a[1] / b[1] for a, b in rows]))


if __name__ == "__main__":
    main()
