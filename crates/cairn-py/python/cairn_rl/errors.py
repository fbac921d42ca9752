"""The exceptions of ``cairn_rl``: one base, ``CairnError``, and a class per kind of failure, each also the builtin
exception a caller would catch without knowing Cairn (``OSError`` for files, ``ValueError`` for what was passed
wrong, ``MemoryError``, ``FloatingPointError``). Catch ``CairnError`` for everything Cairn raises.

The native extension raises them by name (``crates/cairn-py/src/python.rs``, ``to_py``).
"""

from __future__ import annotations


class CairnError(Exception):
    """Anything Cairn raises on purpose."""


class ConfigError(CairnError, ValueError):
    """A configuration that does not parse or is out of range: an unknown key, a value out of range, an unknown
    task, profile or algorithm. The message names the key."""


class InputError(CairnError, ValueError):
    """An env or a report refused what it was handed: a vector of the wrong length, a NaN action, an index out of
    range, a step before the first reset, episodes of another layout."""


class RunFileError(CairnError, OSError):
    """A file of a run directory could not be read or written (the disk is full, a permission, a path)."""


class RunBusy(CairnError, OSError):
    """Another process trains this run directory (it holds the directory's lock, or its lease)."""


class RunExists(CairnError, FileExistsError):
    """A new run was asked for in a directory that already holds one; ``resume`` it, or remove it."""


class ResumeRefused(CairnError, ValueError):
    """The run directory cannot be resumed as it is, and nothing was changed. ``reason`` says why in one word:
    ``config``, ``pointer``, ``damaged``, ``lost``, ``metrics`` or ``mismatch``; for ``damaged`` and ``lost`` the
    message names the checkpoint ``resume(dir, fallback=True)`` would train on from."""

    def __init__(self, message: str, reason: str | None = None):
        super().__init__(message)
        self.reason = reason


class Diverged(CairnError, FloatingPointError):
    """Training produced a NaN or an infinity (a loss, a weight, an env's observation); the last good checkpoint
    is untouched."""


class OutOfMemory(CairnError, MemoryError):
    """The run would not fit in this machine's memory (or its cgroup's limit); nothing was allocated. The message
    names the key of the largest part."""


class InternalError(CairnError, RuntimeError):
    """A bug in Cairn: a Rust panic caught at the boundary, with its message. Please report it."""


__all__ = [
    "CairnError",
    "ConfigError",
    "Diverged",
    "InputError",
    "InternalError",
    "OutOfMemory",
    "ResumeRefused",
    "RunBusy",
    "RunExists",
    "RunFileError",
]
