"""Shared fixtures of the Python tests (run by `.ci/run`: `pytest crates/cairn-py/tests/python`)."""

from __future__ import annotations

import os
from pathlib import Path

import gymnasium as gym
import pytest

import cairn_rl

gym.register_envs(cairn_rl)

REPO = Path(__file__).resolve().parents[4]
IDS = [task["id"] for task in cairn_rl.tasks()]


@pytest.fixture(scope="session")
def cairn_binary() -> Path:
    """The `cairn` command the trainer is compared with: $CAIRN_BIN, else the workspace's debug build (which
    `cargo test --workspace` makes)."""
    path = Path(os.environ.get("CAIRN_BIN", REPO / "target" / "debug" / "cairn"))
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `cargo build -p cairn` (or set CAIRN_BIN)")
    return path
