"""Cairn's trainer from Python: ``train`` and ``resume`` as ``cairn train`` does them, and a run's metrics."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import _native
from .errors import CairnError, InternalError


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT), or SIGTERM (a scheduler's stop), stopped a run: it checkpointed at the next cycle boundary
    first. ``dir`` is its run directory, ``signal`` the signal's name; ``cairn_rl.resume(dir)`` (or ``cairn train
    --resume``) continues it."""

    def __init__(self, dir: Path, signal: str = "SIGINT"):
        super().__init__(f"interrupted by {signal}; the run checkpointed in {dir} (resume it with cairn_rl.resume)")
        self.dir = dir
        self.signal = signal


class _Terminated(KeyboardInterrupt):
    """SIGTERM while a run trains, raised by the handler ``_signals`` installs; the trainer checkpoints on it as on
    Ctrl-C."""


@contextlib.contextmanager
def _signals() -> Iterator[list[str]]:
    """While a run trains on the main thread: SIGTERM stops it like Ctrl-C (a checkpoint, then ``Interrupted``),
    where the host left SIGTERM at its default (which would kill the process without a checkpoint). Yields the names
    of the signals that came."""
    came: list[str] = []
    install = threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGTERM) in (
        signal.SIG_DFL,
        None,
    )
    previous = signal.getsignal(signal.SIGTERM) if install else None

    def on_term(signum: int, frame: object) -> None:
        came.append("SIGTERM")
        raise _Terminated()

    if install:
        signal.signal(signal.SIGTERM, on_term)
    try:
        yield came
    finally:
        if install:
            signal.signal(signal.SIGTERM, previous)


def _native_call(call: Callable[[], tuple[str, str | None, bool]]) -> Run:
    """Runs a training call of the extension: signals as above, a Rust panic (a bug) as ``InternalError``, which
    ``except Exception`` catches where the extension's ``PanicException`` escapes it."""
    with _signals() as came:
        try:
            result = call()
        except CairnError:
            raise
        except BaseException as error:
            if type(error).__name__ == "PanicException":
                raise InternalError(f"a bug in Cairn (a Rust panic): {error}") from error
            raise
    return _finish(result, came[0] if came else "SIGINT")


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


def _finish(result: tuple[str, str | None, bool], signal_name: str = "SIGINT") -> Run:
    directory, summary, interrupted = result
    if interrupted:
        raise Interrupted(Path(directory), signal_name)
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

    ``variant`` is one of ``vanilla``, ``ad``, ``adae``, ``ae``, ``mo`` and ``admo`` (motion-level demonstrations,
    with or without abstract ones: ``[demonstrations]``). ``overrides`` are ``--set`` pairs, as a mapping
    (``{"schedule.batch_size": 256}``) or ``"key=value"`` strings.
    Unknown keys and out-of-range values raise ``ConfigError`` (a ``ValueError``) naming the key. Ctrl-C or SIGTERM
    checkpoints the run and raises ``Interrupted``. ``quiet=False`` prints a line per epoch on standard error.
    Failures are ``cairn_rl.errors.CairnError``s: ``RunBusy``, ``RunExists``, ``Diverged``, ``OutOfMemory``, ...
    """
    args = (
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
    return _native_call(lambda: _native.train(*args))


def resume(
    dir: str | os.PathLike, epochs: int | None = None, *, quiet: bool = True, fallback: bool = False
) -> Run:
    """Continues a killed, interrupted or finished run from its last checkpoint (``cairn train --resume DIR``);
    ``epochs`` sets its new budget, to train a finished run further. A directory that cannot be resumed as it is
    raises ``ResumeRefused`` (its ``reason``: ``damaged``, ``lost``, ...); ``fallback=True`` (``--fallback``) trains
    on from the newest older checkpoint that verifies instead."""
    epochs = None if epochs is None else int(epochs)
    return _native_call(lambda: _native.resume(Path(dir), epochs, bool(quiet), bool(fallback)))


def read_metrics(dir: str | os.PathLike) -> dict[str, np.ndarray]:
    """A run directory's ``metrics.csv``: one float64 array per column, one entry per epoch (NaN where a field is
    empty). Rows are read as Cairn's own tools read them (a resumed run's repeated epochs replace the earlier)."""
    columns, values = _native.read_metrics(Path(dir))
    return {name: values[:, i].copy() for i, name in enumerate(columns)}
