"""Cairn's trainer from Python: ``train`` and ``resume`` as ``cairn train`` does them, and a run's metrics."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import _native


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) stopped a run: it checkpointed at the next cycle boundary first. ``dir`` is its run
    directory; ``cairn_rl.resume(dir)`` (or ``cairn train --resume``) continues it."""

    def __init__(self, dir: Path):
        super().__init__(f"interrupted; the run checkpointed in {dir} (resume it with cairn_rl.resume)")
        self.dir = dir


@dataclass(frozen=True)
class Run:
    """A finished run: its directory and ``summary.json``."""

    dir: Path
    summary: dict

    def metrics(self) -> dict[str, np.ndarray]:
        """``metrics.csv`` as one float64 array per column (see ``read_metrics``)."""
        return read_metrics(self.dir)


def _toml_value(value: Any) -> str:
    """A Python value as the TOML literal ``--set key=value`` takes."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float, np.integer, np.floating)):
        return repr(value.item() if isinstance(value, np.generic) else value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"an override value must be a bool, number, string or list, not {type(value).__name__}")


def _overrides(overrides: Mapping[str, Any] | Sequence[str] | None) -> list[str]:
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [f"{key}={_toml_value(value)}" for key, value in overrides.items()]
    if isinstance(overrides, str):
        raise TypeError("overrides must be a mapping or a list of 'key=value' strings, not one string")
    return [str(item) for item in overrides]


def _path(value: str | os.PathLike | None) -> Path | None:
    return None if value is None else Path(value)


def _finish(result: tuple[str, str | None, bool]) -> Run:
    directory, summary, interrupted = result
    if interrupted:
        raise Interrupted(Path(directory))
    return Run(Path(directory), json.loads(summary))


def train(
    task: str,
    algo: str,
    variant: str = "adae",
    seed: int = 11,
    profile: str = "paper",
    out: str | os.PathLike = "runs",
    *,
    config: str | os.PathLike | None = None,
    overrides: Mapping[str, Any] | Sequence[str] | None = None,
    epochs: int | None = None,
    decomposition: str | os.PathLike | None = None,
    quiet: bool = True,
) -> Run:
    """Trains one configuration and seed into ``out/task__algo__variant__seed``, exactly as ``cairn train`` with the
    same options does (the same ``metrics.csv``).

    ``overrides`` are ``--set`` pairs, as a mapping (``{"schedule.batch_size": 256}``) or ``"key=value"`` strings.
    Unknown keys and out-of-range values raise ValueError naming the key. Ctrl-C checkpoints the run and raises
    ``Interrupted``. ``quiet=False`` prints a line per epoch on standard error.
    """
    result = _native.train(
        task,
        algo,
        variant,
        int(seed),
        profile,
        Path(out),
        _path(config),
        _overrides(overrides),
        None if epochs is None else int(epochs),
        _path(decomposition),
        bool(quiet),
    )
    return _finish(result)


def resume(dir: str | os.PathLike, epochs: int | None = None, *, quiet: bool = True) -> Run:
    """Continues a killed, interrupted or finished run from its last checkpoint (``cairn train --resume DIR``);
    ``epochs`` sets its new budget, to train a finished run further."""
    return _finish(_native.resume(Path(dir), None if epochs is None else int(epochs), bool(quiet)))


def read_metrics(dir: str | os.PathLike) -> dict[str, np.ndarray]:
    """A run directory's ``metrics.csv``: one float64 array per column, one entry per epoch (NaN where a field is
    empty). Rows are read as Cairn's own tools read them (a resumed run's repeated epochs replace the earlier)."""
    columns, values = _native.read_metrics(Path(dir))
    return {name: values[:, i].copy() for i, name in enumerate(columns)}
