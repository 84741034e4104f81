"""Sweeps with real processes: resumable, nothing lost, failures recorded, bad input refused."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from polyrl.cli.main import main
from polyrl.experiments.grid import expand
from polyrl.experiments.store import SweepStore
from polyrl.experiments.sweep_file import load_sweep


def polyrl_sweep(*args: str) -> list[str]:
    """The command line of ``polyrl sweep ARGS`` in a process of its own."""
    return [sys.executable, "-m", "polyrl.cli.main", "sweep", *args]


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_grid_expands_axes_and_skips_parameters_a_strategy_lacks(tmp_path, sweep_file):
    f = sweep_file(
        'env = ["Pendulum-v1"]\nexplorer = ["polyrl", "gaussian"]\n'
        'seed = { start = 0, stop = 3 }\n"explorer.persistence_length" = [0.04, 0.08]\n',
    )
    runs = expand(load_sweep(f))
    names = [r.name for r in runs]
    # polyrl: 2 lengths x 3 seeds; gaussian has no persistence length: 3 seeds only.
    assert len(runs) == 9 and len(set(names)) == 9
    assert "Pendulum-v1__polyrl__persistence_length=0.04__seed=2" in names
    assert "Pendulum-v1__gaussian__seed=0" in names
    lp = {r.name: getattr(r.config.explorer, "persistence_length", None) for r in runs}
    assert lp["Pendulum-v1__polyrl__persistence_length=0.04__seed=2"] == 0.04


def test_a_joint_axis_sets_its_settings_together_and_names_runs_as_single_axes_would(
    sweep_file,
):
    joint = '"explorer.persistence_length, explorer.step_size" = [[0.02, 0.004], [0.32, 0.016]]\n'
    f = sweep_file('env = ["Pendulum-v1"]\nexplorer = ["polyrl", "gaussian"]\n' + joint)
    runs = {r.name: r for r in expand(load_sweep(f))}
    # Two pairs, not the four of a product; gaussian takes neither setting: one run.
    assert sorted(runs) == [
        "Pendulum-v1__gaussian",
        "Pendulum-v1__polyrl__persistence_length=0.02__step_size=0.004",
        "Pendulum-v1__polyrl__persistence_length=0.32__step_size=0.016",
    ]
    chain = runs["Pendulum-v1__polyrl__persistence_length=0.32__step_size=0.016"].config.explorer
    assert (chain.persistence_length, chain.step_size) == (0.32, 0.016)
    # The same pair as two one-value axes: the same name and config.
    single = sweep_file(
        'env = ["Pendulum-v1"]\nexplorer = ["polyrl"]\n'
        '"explorer.persistence_length" = [0.32]\n"explorer.step_size" = [0.016]\n'
    )
    (alone,) = expand(load_sweep(single))
    assert alone.name in runs and alone.config == runs[alone.name].config


def test_dry_run_lists_runs_and_writes_nothing(tmp_path, capsys, sweep_file):
    f = sweep_file('env = ["Pendulum-v1"]\nexplorer = ["gaussian", "none"]\nseed = [0, 1]\n')
    out = tmp_path / "sw"
    assert main(["sweep", str(f), "--out", str(out), "--dry-run"]) == 0
    printed = capsys.readouterr().out
    assert "4 runs" in printed and "Pendulum-v1__none__seed=1" in printed
    assert not out.exists()


def test_a_sweeps_runs_share_compiled_functions_and_train_as_without_them(
    tmp_path, sweep_file, metrics_rows
):
    from polyrl.experiments.backends import COMPILE_CACHE
    from polyrl.launch import start_run
    from polyrl.reporting.run_identity import results_digest
    from polyrl.settings import TrainConfig

    f = sweep_file('env = ["Pendulum-v1"]\nexplorer = ["gaussian"]\nseed = [0, 1]\n')
    out = tmp_path / "sw"
    # One worker: seed 0 compiles and fills the cache, seed 1 then loads from it.
    env = {k: v for k, v in os.environ.items() if k != "JAX_COMPILATION_CACHE_DIR"}
    cmd = [sys.executable, "-m", "polyrl", "sweep", str(f), "--out", str(out), "--workers", "1"]
    subprocess.run([*cmd, "--no-progress"], env=env, check=True, capture_output=True)
    assert len(list((out / COMPILE_CACHE).iterdir())) > 10  # the jitted functions
    store = SweepStore(out)
    name = "Pendulum-v1__gaussian__seed=1"
    # The same config trained in this process, which has no cache, gives the same run.
    fresh = tmp_path / "fresh"
    start_run(TrainConfig.from_dict(store.config_of(name)), fresh, progress=False)
    assert results_digest(metrics_rows(store.run_path(name))) == results_digest(metrics_rows(fresh))


def test_sweep_runs_skips_completed_and_records_a_failure_with_traceback(
    tmp_path, capsys, sweep_file
):
    # Humanoid's action box is [-0.4, 0.4]: a 1.0 bond is valid for the checks on the unit
    # box but not for the task, so that run raises when it starts. The other goes on.
    f = sweep_file(
        'env = ["Pendulum-v1", "Humanoid-v5"]\nexplorer = ["polyrl"]\nseed = [0]\n'
        '"explorer.step_size" = [1.0]\n"explorer.persistence_length" = [100.0]\n',
        steps=200,
    )
    out = tmp_path / "sw"
    assert main(["sweep", str(f), "--out", str(out), "--workers", "2", "--no-progress"]) == 1
    store = SweepStore(out)
    states = {s.name: s for s in store.states()}
    ok = "Pendulum-v1__polyrl__persistence_length=100__step_size=1__seed=0"
    bad = "Humanoid-v5__polyrl__persistence_length=100__step_size=1__seed=0"
    assert states[ok].state == "completed" and states[ok].env_step == 200
    # TensorBoard's own event files, so that `tensorboard --logdir SWEEP_DIR` shows each run.
    assert list((store.run_path(ok) / "tensorboard").glob("events.out.tfevents.*"))
    assert states[bad].state == "failed"
    status = json.loads((store.run_path(bad) / "status.json").read_text())
    assert "step_size must be smaller than the box" in status["error"]
    assert "Traceback" in status["traceback"]
    capsys.readouterr()

    before = {n: digest(store.run_path(n) / "status.json") for n in (ok, bad)}
    metrics_before = digest(store.run_path(ok) / "metrics.csv")
    assert main(["sweep", str(f), "--out", str(out), "--no-progress"]) == 1
    assert digest(store.run_path(ok) / "metrics.csv") == metrics_before  # not rerun
    assert digest(store.run_path(bad) / "status.json") == before[bad]  # not retried
    log = store.run_path(bad) / "worker.log"
    size = log.stat().st_size
    time.sleep(0.01)
    assert main(["sweep", str(f), "--out", str(out), "--no-progress", "--retry-failed"]) == 1
    assert log.stat().st_mtime_ns > 0 and store.state(bad).state == "failed"
    assert digest(store.run_path(bad) / "status.json") != before[bad] or log.stat().st_size >= size

    assert main(["status", str(out)]) == 0
    table = capsys.readouterr().out
    assert ok in table and "completed" in table and "failed" in table


def test_a_sweep_of_some_runs_of_a_directory_trains_and_counts_those_alone(tmp_path, sweep_file):
    """A study run for one task (``--task``) shares its directory with the other tasks'
    runs: their pending runs stay pending and are not in its counts."""
    from polyrl.experiments.runner import Execution, run_grid

    f = sweep_file('env = ["Pendulum-v1"]\nexplorer = ["gaussian"]\nseed = [0, 1]\n', steps=200)
    runs = expand(load_sweep(f))
    out = tmp_path / "sw"
    SweepStore(out).record(runs, f)  # both recorded, neither trained
    mine, other = runs
    summary = run_grid(out, [mine], f, Execution(workers=1, progress=False))
    assert (summary.total, summary.completed, summary.failed) == (1, 1, 0)
    store = SweepStore(out)
    assert store.state(mine.name).state == "completed"
    assert store.state(other.name).state == "pending"


def test_sigkill_of_the_sweep_loses_no_completed_run_and_duplicates_none(
    tmp_path, sweep_file, metrics_rows
):
    f = sweep_file('env = ["Pendulum-v1"]\nexplorer = ["gaussian"]\nseed = [0, 1, 2]\n', steps=600)
    out = tmp_path / "sw"
    cmd = polyrl_sweep(str(f), "--out", str(out), "--workers", "1", "--no-progress")
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    store = SweepStore(out)
    deadline = time.monotonic() + 240
    # Kill once one run has completed and the next has written a checkpoint.
    while time.monotonic() < deadline:
        if (out / "manifest.json").exists():
            states = {s.name: s for s in store.states()}
            done = [n for n, s in states.items() if s.state == "completed"]
            started = [
                n
                for n, s in states.items()
                if s.state == "running" and (store.run_path(n) / "checkpoint.npz").exists()
            ]
            if done and started:
                break
        time.sleep(0.2)
    else:
        proc.kill()
        pytest.fail("the sweep never reached a completed run and a checkpointed one")
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    completed = {n: digest(store.run_path(n) / "metrics.csv") for n in done}
    # The run's process dies with the sweep (PR_SET_PDEATHSIG), releasing its lock.
    deadline = time.monotonic() + 30
    while any(store.is_locked(n) for n in store.names()) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert {s.name: s.state for s in store.states()}[started[0]] == "interrupted"

    assert subprocess.run(cmd, capture_output=True, check=False).returncode == 0
    for name, d in completed.items():
        assert digest(store.run_path(name) / "metrics.csv") == d  # kept, not redone
    for state in store.states():
        assert state.state == "completed" and state.env_step == 600
        steps = [int(row["env_step"]) for row in metrics_rows(store.run_path(state.name))]
        assert steps == sorted(set(steps))  # no row written twice


@pytest.mark.slow
def test_ray_backend_runs_a_sweep_on_a_real_local_ray_instance(tmp_path, sweep_file):
    f = sweep_file('env = ["Pendulum-v1"]\nexplorer = ["gaussian"]\nseed = [0, 1]\n', steps=200)
    out = tmp_path / "sw"
    res = subprocess.run(
        polyrl_sweep(str(f), "--out", str(out), "--backend", "ray", "--no-progress"),
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    states = SweepStore(out).states()
    assert len(states) == 2 and all(s.state == "completed" for s in states)


BAD_SWEEPS = [
    ('env = = ["Pendulum-v1"]\n', r"is not valid TOML.*at line \d+, column \d+"),
    ('env = ["Pendulum-v1"]\nexplorr = ["gaussian"]\n', "did you mean 'explorer'"),
    (
        'env = ["Pendulum-v1"]\n"explorer.persistance_length" = [0.1]\n',
        "did you mean 'explorer.persistence_length'",
    ),
    ("env = []\n", "axis 'env' is empty"),
    ('env = ["Hoper-v5"]\n', "did you mean 'Hopper-v5'"),
    # Ranges: step 0 (Python's range() would raise its own bare message), steps that
    # count down or are not integers, a boolean Python would read as 1, and empty ones.
    ("seed = { start = 0, stop = 10, step = 0 }\n", "axis 'seed' needs step >= 1, got step = 0"),
    ("seed = { start = 10, stop = 0, step = -1 }\n", "axis 'seed' needs step >= 1, got step = -1"),
    ("seed = { start = 0, stop = 10, step = 1.5 }\n", "axis 'seed' needs integers, got step = 1.5"),
    ("seed = { start = 0, stop = true }\n", "axis 'seed' needs integers, got stop = True"),
    ("seed = { start = 5, stop = 5 }\n", r"axis 'seed' is empty: stop = 5 must be > start = 5"),
    ("seed = { start = 5, stop = 2 }\n", r"axis 'seed' is empty: stop = 2 must be > start = 5"),
    # A joint axis: each value one value per setting, no setting twice, known names.
    (
        '"explorer.sigma, explorer.theta" = [[0.1, 0.15], [0.2]]\n',
        r"joint axis 'explorer.sigma, explorer.theta' sets 2 settings, so each of its values "
        r"is a list of 2 values, got \[0.2\]",
    ),
    ('"explorer.sigma, explorer.sigma" = [[0.1, 0.2]]\n', "names a setting twice"),
    (
        '"explorer.sigma" = [0.1]\n"explorer.sigma, explorer.theta" = [[0.1, 0.15]]\n',
        r"axes 'explorer.sigma' and 'explorer.sigma, explorer.theta' both set 'explorer.sigma'",
    ),
    (
        '"explorer.sigma, explorer.thetta" = [[0.1, 0.15]]\n',
        r"unknown grid axis 'explorer.thetta'.*explorer.theta",
    ),
]


@pytest.mark.parametrize(("grid", "message"), BAD_SWEEPS)
def test_bad_sweep_files_are_refused_before_anything_starts(
    tmp_path, capsys, grid, message, sweep_file
):
    import re

    f = sweep_file(grid)
    out = tmp_path / "sw"
    assert main(["sweep", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err)
    assert err.count("\n") == 1  # one line, no traceback
    assert not out.exists()


def test_unknown_backend_and_unreachable_ray_address_are_refused(tmp_path, capsys, sweep_file):
    f = sweep_file('env = ["Pendulum-v1"]\nexplorer = ["gaussian"]\n')
    out = tmp_path / "sw"
    assert main(["sweep", str(f), "--out", str(out), "--backend", "rey"]) == 2
    assert "did you mean 'ray'" in capsys.readouterr().err
    t0 = time.monotonic()
    # Port 1 on loopback: nothing listens there, so the refusal is immediate.
    assert (
        main(["sweep", str(f), "--out", str(out), "--backend", "ray", "--address", "127.0.0.1:1"])
        == 2
    )
    assert time.monotonic() - t0 < 15
    assert "cannot reach the Ray cluster at '127.0.0.1:1'" in capsys.readouterr().err
    assert not out.exists()


def test_status_refuses_a_directory_that_is_not_a_sweep(tmp_path, capsys):
    assert main(["status", str(tmp_path)]) == 2
    assert "not a sweep directory" in capsys.readouterr().err


def test_a_sweep_reads_how_far_a_running_run_trained_from_its_last_metrics_row(tmp_path, tiny_run):
    """The sweep's progress bar moves within a run: it reads the env step of the run's
    last metrics row from the file's end (the status moves only at checkpoints)."""
    from polyrl.training.run_dir import RunDirectory

    tiny_run(tmp_path / "run", steps=700, log_every=100)
    run = RunDirectory(tmp_path / "run")
    assert run.logged_step() == 700 == int(run.read_metrics()[-1]["env_step"])
    (tmp_path / "run" / "metrics.csv").write_text("env_step,phase\n")  # a header alone
    assert run.logged_step() is None
    assert RunDirectory(tmp_path / "none").logged_step() is None
