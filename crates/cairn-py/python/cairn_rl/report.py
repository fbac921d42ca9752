"""The report's numbers from Python: what ``cargo xtask report`` prints, as data (``cairn-report``, the same code)."""

from __future__ import annotations

import json
import os
from typing import Any, Iterable, Union

from . import _native
from .errors import InputError

PathLike = Union[str, "os.PathLike[str]"]


def report(
    dirs: Union[PathLike, Iterable[PathLike]], smoothing: int = 5, baseline: PathLike | None = None
) -> dict[str, Any]:
    """The interval estimates, exact tests and claims of the runs under ``dirs`` (run directories
    ``task__algo__variant__seed``, found up to three folders deep), as ``scores.json`` holds them.

    Keys: ``cells`` (each task, algorithm and variant: its runs' scores, as shares and as integer counts of
    ``successes`` out of ``episodes``, the estimator used, each run's episodes to 0.9 and whether it was censored,
    the processor that created it; the mean and IQM with 95 % bootstrap intervals; the Kaplan-Meier median of the
    episodes to 0.9), ``other`` (the cells scored by the other estimator), ``improvements`` (P(X > Y) with its
    interval and the exact one-sided Mann-Whitney p-value), ``spreads`` (std(AD+AE) / std(AD) with its interval) and
    ``claims`` (the paper's claims a row per task and algorithm, with the exact p-value, Holm's correction within the
    claim and over all rows, and the verdict). An unbounded interval end (a median not reached, a ratio over no
    spread) is ``None``. ``smoothing`` is the trailing window of tests, in epochs, that decides the episodes to 0.9.
    With ``baseline`` (a directory of runs of the same cells: the hand-written decomposition's, another profile's),
    ``against`` holds each cell found in both: P(here > baseline) with its interval and exact p-value, both sides
    scored by one estimator, and each side's median episodes to 0.9 with their ratio.

    Raises ``FileNotFoundError`` for a directory that does not exist, ``ValueError`` for ``smoothing < 1``.
    """
    if isinstance(dirs, (str, os.PathLike)):
        dirs = [dirs]
    paths = [os.fspath(d) for d in dirs]
    if isinstance(smoothing, bool) or not isinstance(smoothing, int) or smoothing < 1:
        raise InputError(f"smoothing must be an integer of at least 1 (epochs), not {smoothing!r}")
    base = None if baseline is None else os.fspath(baseline)
    return json.loads(_native.report(paths, smoothing, base))
