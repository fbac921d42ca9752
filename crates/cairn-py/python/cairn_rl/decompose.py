"""Decompositions inferred from a few successful episodes, from Python (``cairn-decompose``, the same code as
``cairn decompose``)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional, Union

from . import _native
from .errors import InputError

PathLike = Union[str, "os.PathLike[str]"]


def decompose(
    task: Optional[str] = None,
    episodes: int = 3,
    noise: float = 0.0,
    seed: int = 1,
    from_file: Optional[PathLike] = None,
    out: Optional[PathLike] = None,
    run: Optional[PathLike] = None,
    closed_loop: bool = False,
) -> tuple[str, Optional[Path]]:
    """Infers a decomposition from successful episodes: ``episodes`` recorded from ``task``'s scripted solver (with
    ``closed_loop=True`` deciding every action from the state, so that it corrects the noise), or
    from the policy of the trained run directory ``run`` (closed loop; with ``noise`` on its actions, from reset
    seed ``seed`` on), or read from ``from_file`` (JSON lines: a header with the
    layouts and the success threshold, then one line per step; ``docs/decompose.md``). Returns the TOML text, each
    subgoal with its evidence as a comment, and the path it was written to (``out``, else ``None``); pass the path to
    ``cairn_rl.train(..., decomposition=path)``.

    Raises ``ValueError`` naming the problem: no successful episode, episodes of another layout, too short, a file
    that does not parse, neither a task nor a run nor a file (``InputError``, a ``ValueError``).
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise InputError(f"episodes must be a positive integer, not {episodes!r}")
    if not 0.0 <= float(noise) <= 1.0:
        raise InputError(f"noise must be in [0, 1], not {noise!r}")
    source = None if from_file is None else os.fspath(from_file)
    target = None if out is None else os.fspath(out)
    policy = None if run is None else os.fspath(run)
    text = _native.decompose(task, episodes, float(noise), int(seed), source, target, policy, bool(closed_loop))
    return text, None if target is None else Path(target)
