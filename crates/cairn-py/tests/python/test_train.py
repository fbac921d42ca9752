"""Cairn's trainer from Python: the same run directory and metrics as `cairn train`, resume, Ctrl-C."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import cairn_rl

# A smoke run of DoorKey-15 with DQN and abstract demonstrations: seconds, every part of the loop.
RUN = {"task": "door-key-15", "algo": "dqn", "variant": "ad", "seed": 22, "profile": "smoke"}
NAME = "door-key-15__dqn__ad__22"


def without_wall_clock(path: Path) -> list[str]:
    lines = path.read_text().splitlines()
    drop = lines[0].split(",").index("wall_seconds")
    return [",".join(v for i, v in enumerate(line.split(",")) if i != drop) for line in lines]


def test_the_trainer_from_python_writes_the_metrics_the_command_line_writes(tmp_path, cairn_binary):
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    subprocess.run(
        [str(cairn_binary), "train", "--task", RUN["task"], "--algo", RUN["algo"], "--variant", RUN["variant"],
         "--seed", str(RUN["seed"]), "--profile", RUN["profile"], "--out", str(tmp_path / "cli"), "--quiet"],
        check=True, env=env,
    )
    run = cairn_rl.train(**RUN, out=tmp_path / "python")
    assert run.dir == tmp_path / "python" / NAME
    assert run.summary["epochs_done"] == 2 and run.summary["name"] == NAME
    cli = without_wall_clock(tmp_path / "cli" / NAME / "metrics.csv")
    python = without_wall_clock(run.dir / "metrics.csv")
    assert len(python) == 3 and python == cli
    config = (run.dir / "config.toml").read_text().splitlines()[1:]  # the first line is the writer's provenance
    assert config == (tmp_path / "cli" / NAME / "config.toml").read_text().splitlines()[1:]

    metrics = run.metrics()
    np.testing.assert_array_equal(metrics["epoch"], [1.0, 2.0])
    assert metrics["final_success"].dtype == np.float64 and "chained_success_0" in metrics
    assert metrics["final_success"][-1] == pytest.approx(run.summary["final_success"])


def test_a_finished_run_resumes_to_a_larger_budget_and_overrides_are_typed(tmp_path):
    run = cairn_rl.train(**RUN, out=tmp_path, epochs=1, overrides={"schedule.test_episodes": 3, "dqn.learner.hidden": [32]})
    assert len(run.metrics()["epoch"]) == 1
    longer = cairn_rl.resume(run.dir, epochs=2)
    np.testing.assert_array_equal(longer.metrics()["epoch"], [1.0, 2.0])
    assert "test_episodes = 3" in (run.dir / "config.toml").read_text()


def test_configuration_errors_name_what_was_wrong(tmp_path):
    with pytest.raises(ValueError, match="schedule.batch_sise"):
        cairn_rl.train(**RUN, out=tmp_path, overrides=["schedule.batch_sise=3"])
    with pytest.raises(ValueError, match="ppo"):
        cairn_rl.train("door-key-15", "ppo", out=tmp_path)
    with pytest.raises(ValueError, match="unknown task `nope`"):
        cairn_rl.train("nope", "dqn", out=tmp_path)
    with pytest.raises(TypeError, match="override"):
        cairn_rl.train(**RUN, out=tmp_path, overrides={"schedule.batch_size": object()})
    with pytest.raises((OSError, ValueError), match="metrics.csv"):
        cairn_rl.read_metrics(tmp_path / "no-such-run")


SCRIPT = textwrap.dedent(
    """
    import signal
    import sys
    import cairn_rl
    # A process started from a background job of a non-interactive shell (nohup ... &) inherits SIGINT ignored, and
    # Python then installs no KeyboardInterrupt handler: give it Python's default, as an interactive user has it.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        cairn_rl.train("door-key-15", "dqn", "ad", 22, "smoke", sys.argv[1], epochs=10_000, quiet=False)
    except cairn_rl.Interrupted as stop:
        print("INTERRUPTED", stop.dir, flush=True)
        sys.exit(130)
    """
)


TERM_SCRIPT = textwrap.dedent(
    """
    import sys
    import cairn_rl
    try:
        cairn_rl.train("door-key-15", "dqn", "ad", 22, "smoke", sys.argv[1], epochs=10_000, quiet=False)
    except cairn_rl.Interrupted as stop:
        print("INTERRUPTED", stop.signal, stop.dir, flush=True)
        sys.exit(130)
    """
)


def signalled(script: str, out: Path, sig: int) -> str:
    """Runs `script` training into `out` in a child, sends it `sig` once its first epoch is done, and returns its
    standard output after it exited with 130."""
    child = subprocess.Popen(
        [sys.executable, "-c", script, str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ, RAYON_NUM_THREADS="1"),
    )
    line = child.stderr.readline()  # the first epoch's line: the run is training
    assert "epoch" in line, line
    time.sleep(0.5)
    child.send_signal(sig)
    stdout, err = child.communicate(timeout=120)
    assert child.returncode == 130, err
    return stdout


def test_sigterm_ends_in_a_checkpoint_too(tmp_path):
    # A scheduler's stop (Slurm's SIGTERM): without a handler it would kill the interpreter with no checkpoint.
    out = signalled(TERM_SCRIPT, tmp_path, signal.SIGTERM)
    assert f"INTERRUPTED SIGTERM {tmp_path / NAME}" in out
    assert (tmp_path / NAME / "checkpoints" / "LATEST").is_file()
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL, "this interpreter's own handler is untouched"


def test_failures_are_cairn_errors_and_the_right_builtins(tmp_path):
    from cairn_rl import errors

    with pytest.raises(errors.ConfigError, match="schedule.batch_sise") as caught:
        cairn_rl.train(**RUN, out=tmp_path, overrides=["schedule.batch_sise=3"])
    assert isinstance(caught.value, ValueError) and isinstance(caught.value, cairn_rl.CairnError)
    with pytest.raises(errors.OutOfMemory, match="her.capacity") as caught:
        cairn_rl.train(**RUN, out=tmp_path, overrides={"her.capacity": 4_000_000_000})
    assert isinstance(caught.value, MemoryError)
    with pytest.raises(errors.Diverged) as caught:
        cairn_rl.train(**RUN, out=tmp_path / "diverged", overrides={"dqn.learner.learning_rate": 1e38})
    assert isinstance(caught.value, FloatingPointError)
    run = cairn_rl.train(**RUN, out=tmp_path / "twice", epochs=2)
    with pytest.raises(errors.RunExists) as caught:
        cairn_rl.train(**RUN, out=tmp_path / "twice", epochs=2)
    assert isinstance(caught.value, FileExistsError) and isinstance(caught.value, OSError)
    # The pointer and the summary lost: refused with its reason, nothing changed; the fallback resumes it.
    (run.dir / "checkpoints" / "LATEST").unlink()
    (run.dir / "summary.json").unlink()
    metrics = (run.dir / "metrics.csv").read_bytes()
    with pytest.raises(errors.ResumeRefused, match="--fallback") as caught:
        cairn_rl.resume(run.dir)
    assert caught.value.reason == "lost" and isinstance(caught.value, ValueError)
    assert (run.dir / "metrics.csv").read_bytes() == metrics
    resumed = cairn_rl.resume(run.dir, epochs=3, fallback=True)
    assert resumed.summary["epochs_done"] == 3


def test_ctrl_c_ends_in_a_checkpoint_and_the_run_resumes(tmp_path):
    out = signalled(SCRIPT, tmp_path, signal.SIGINT)
    assert f"INTERRUPTED {tmp_path / NAME}" in out
    done = len(cairn_rl.read_metrics(tmp_path / NAME)["epoch"])
    assert (tmp_path / NAME / "checkpoints" / "LATEST").is_file()
    finished = cairn_rl.resume(tmp_path / NAME, epochs=done + 1)
    assert finished.summary["epochs_done"] == done + 1


def test_training_leaves_the_interpreters_float_mode_as_it_was(tmp_path):
    # The trainer flushes subnormal floats to zero while it runs (Adam's moments would slow it); NumPy and Python
    # on the same thread afterwards must compute with subnormals again.
    tiny = np.float32(1e-42)
    assert tiny * np.float32(1.0) != 0
    cairn_rl.train(**RUN, out=tmp_path, epochs=1)
    assert np.float32(1e-42) * np.float32(1.0) != 0, "subnormals are flushed after train"
    assert 5e-324 * 1.0 != 0.0
    cairn_rl.resume(tmp_path / NAME, epochs=2)
    assert np.float32(1e-42) * np.float32(1.0) != 0, "subnormals are flushed after resume"


def test_motion_level_demonstrations_train_from_python_and_a_discrete_learner_refuses_them(tmp_path):
    import json

    run = cairn_rl.train(
        "chest-push", "ddpg", "admo", seed=3, profile="smoke", out=tmp_path, epochs=1,
        overrides={"demonstrations.episodes": 3, "ddpg.cloning.weight": 10.0},
    )
    start = json.loads((run.dir / "events.jsonl").read_text().splitlines()[0])
    assert start["demonstrations"]["episodes"] == 3
    assert "weight = 10.0" in (run.dir / "config.toml").read_text()
    with pytest.raises(cairn_rl.errors.ConfigError, match="run.variant"):
        cairn_rl.train("door-key-15", "dqn", "mo", profile="smoke", out=tmp_path)


def test_a_run_another_process_trains_is_busy_and_left_alone(tmp_path):
    child = subprocess.Popen(
        [sys.executable, "-c", TERM_SCRIPT, str(tmp_path)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ, RAYON_NUM_THREADS="1"),
    )
    try:
        line = child.stderr.readline()  # the first epoch's line: the child holds the run
        assert "epoch" in line, line
        with pytest.raises(cairn_rl.errors.RunBusy, match=str(child.pid)) as caught:
            cairn_rl.resume(tmp_path / NAME, epochs=1)
        assert isinstance(caught.value, OSError) and isinstance(caught.value, cairn_rl.CairnError)
    finally:
        child.send_signal(signal.SIGTERM)
        child.communicate(timeout=120)
    assert child.returncode == 130, "the busy run's own process stopped as asked, with its checkpoint"
    assert (tmp_path / NAME / "checkpoints" / "LATEST").is_file()


def test_a_rust_panic_reaching_python_is_an_internal_error_that_except_exception_catches():
    from cairn_rl import training

    class PanicException(BaseException):  # what pyo3 raises for a Rust panic: not an Exception
        pass

    def panicking():
        raise PanicException("index out of bounds: the len is 3 but the index is 7")

    with pytest.raises(cairn_rl.errors.InternalError, match="the index is 7") as caught:
        training._native_call(panicking)
    assert isinstance(caught.value, RuntimeError) and isinstance(caught.value, Exception)
    assert isinstance(caught.value.__cause__, PanicException)
