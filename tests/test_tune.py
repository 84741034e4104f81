"""`polyrl tune`: an Optuna search whose trials train on the sweep's workers.

The tune here searches the noise scale of Gaussian and OU noise with DDPG on Pendulum-v1
(dense, so trials differ and the median pruner acts): 4 trials a part on one tuning seed,
1,200 steps a trial, one worker, so that the trials' order is fixed and a tune run twice
stores the same trials to the last bit.
"""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

import polyrl
from polyrl.cli.main import main
from polyrl.experiments.suites import load_suite
from polyrl.training.run_dir import RunDirectory

TUNE = """
description = "the noises' scale on Pendulum, tiny"
preset = "fast"
trials = 4
seeds = [100]
startup_trials = 1
warmup_evaluations = 0
[base]
env = "Pendulum-v1"
steps = 1200
eval_every = 300
log_every = 300
eval_episodes = 2
learning_starts = 200
[base.agent]
hidden_sizes = [16, 16]
batch_size = 16
[[part]]
name = "gaussian"
explorer = "gaussian"
agent = "ddpg"
[part.search]
"explorer.sigma" = { low = 0.05, high = 0.8, log = true }
[[part]]
name = "ou"
explorer = "ou"
agent = "ddpg"
[part.search]
"explorer.sigma" = { low = 0.05, high = 1.0, log = true }
"""


def _trials(out: Path) -> list[dict[str, str]]:
    return list(csv.DictReader((out / "trials.csv").read_text().splitlines()))


@pytest.fixture(scope="module")
def whole_tune(tmp_path_factory) -> tuple[Path, Path]:
    """The tune file and the directory of the tune run whole, uninterrupted."""
    root = tmp_path_factory.mktemp("tune")
    file = root / "noise.toml"
    file.write_text(TUNE)
    polyrl.tune(file, out=root / "whole", workers=1, progress=False)
    return file, root / "whole"


@pytest.mark.slow
def test_a_tune_completes_prunes_and_chooses_within_its_ranges(whole_tune):
    _, out = whole_tune
    trials = _trials(out)
    for part in ("gaussian", "ou"):
        mine = [t for t in trials if t["part"] == part]
        assert [int(t["trial"]) for t in mine] == [0, 1, 2, 3]  # the same budget each
        assert {t["state"] for t in mine} <= {"complete", "pruned"}
    pruned = [t for t in trials if t["state"] == "pruned"]
    assert pruned, "the median pruner pruned nothing: the pruning path went untested"
    for t in pruned:  # a pruned trial's run was asked to stop, unless it had ended before
        # the tune read the evaluation that pruned it; where the request reached it before
        # its end (a matter of timing: these runs take about a second), it stopped
        run = RunDirectory(out / "runs" / f"{t['part']}__trial={int(t['trial']):04d}__seed=100")
        reason = run.stop_requested()
        if reason is None:
            assert run.status()["state"] == "completed" and run.status()["env_step"] == 1200
        else:
            assert reason.startswith("pruned by the tune's median pruner")
        assert ("stopped" in run.status()) == (run.status()["env_step"] < 1200)
        assert int(t["evaluations"]) < 4  # nothing reported after the pruning evaluation
    chosen = tomllib.loads((out / "chosen.toml").read_text())
    best = {
        part: max((t for t in trials if t["part"] == part and t["state"] == "complete"),
                  key=lambda t: float(t["objective"]))
        for part in ("gaussian", "ou")
    }  # fmt: skip
    for part, (low, high) in {"gaussian": (0.05, 0.8), "ou": (0.05, 1.0)}.items():
        sigma = chosen["explorer"][part]["sigma"]
        assert low <= sigma <= high
        assert sigma == float(best[part]["explorer.sigma"])  # the best complete trial's


@pytest.mark.slow
def test_the_choice_feeds_a_suite(whole_tune):
    _, out = whole_tune
    chosen = tomllib.loads((out / "chosen.toml").read_text())["explorer"]
    suite = load_suite("dense", "small", seeds=1, settings=[out / "chosen.toml"])
    for run in suite.runs:
        name = run.config.loop.explorer
        if name in chosen:  # the tune's value, over the packaged tuned-small's
            assert run.config.explorer.sigma == chosen[name]["sigma"]
    assert any(r.config.loop.explorer == "gaussian" for r in suite.runs)
    # The study's reproduce commands carry the settings file.
    from polyrl.experiments.study import study_command

    assert "--settings" in study_command(suite, None)


@pytest.mark.slow
def test_the_report_leaves_out_the_pruned_runs(whole_tune, tmp_path):
    _, out = whole_tune
    built = polyrl.report(out, out=tmp_path / "report")
    skipped = {p.name: why for p, why in built.skipped}
    stopped = [n for n, why in skipped.items() if why.startswith("stopped before its budget")]
    runs = [RunDirectory(d).status() for d in (out / "runs").iterdir()]
    assert len(stopped) == sum("stopped" in s for s in runs)
    assert "Sensitivity" in built.markdown.read_text()  # one setting varied per method


@pytest.mark.slow
def test_a_tune_killed_with_sigkill_continues_to_the_same_trials(whole_tune, tmp_path):
    file, whole = whole_tune
    out = tmp_path / "killed"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "polyrl", "tune", str(file), "--out", str(out), "--workers", "1",
         "--no-progress"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    # Kill it with a trial told and the next one training: mid-tune, mid-run.
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        done = len(_trials(out)) if (out / "trials.csv").exists() else 0
        if done >= 2 and any((out / "runs").glob("*/checkpoint.npz")):
            break
        time.sleep(0.2)
    else:
        proc.kill()
        pytest.fail("the tune did not reach its second trial in 240 s")
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert len(_trials(out)) < 8  # it was stopped before its end
    summary = polyrl.tune(file, out=out, workers=1, progress=False)
    assert [(p.complete + p.pruned) for p in summary.parts] == [4, 4]
    # Every trial as the uninterrupted tune stored it: values, states and objectives.
    assert _trials(out) == _trials(whole)
    assert (out / "chosen.toml").read_text() == (whole / "chosen.toml").read_text()


def _write(tmp_path: Path, text: str) -> Path:
    file = tmp_path / "t.toml"
    file.write_text(text)
    return file


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("trials = 4", "trials = 0"), "trials must be an integer in [1, 10000], got 0"),
        (("seeds = [100]", "seeds = [3, 100]"), "tuning seeds must be >= 100, got [3]"),
        (("trials = 4", "trails = 4"), "unknown top-level key 'trails'; did you mean 'trials'"),
        (
            ('name = "ou"\nexplorer = "ou"', 'name = "ou"\nexplorer = "polyrl"'),
            "explorer.sigma does not apply to explorer 'polyrl'",
        ),
        (("low = 0.05, high = 0.8", "low = 0.8, high = 0.05"), "needs finite numbers low < high"),
        (("low = 0.05, high = 0.8, log = true", "low = -1.0, high = 0.8"),
         "at the low end of its search: "),
        (("log_every = 300", "log_every = 200"), "must be a multiple of log_every (200)"),
        (("learning_starts = 200", "learning_starts = 5000"), "the learner never trains"),
        (('agent = "ddpg"\n[part.search]\n"explorer.sigma" = { low = 0.05, high = 1.0',
          'agent = "sb3-ddpg"\n[part.search]\n"explorer.sigma" = { low = 0.05, high = 1.0'),
         "a pruner cannot stop early"),
    ],
)  # fmt: skip
def test_a_bad_tune_file_is_refused_in_one_line_and_nothing_written(
    change, message, tmp_path, capsys
):
    old, new = change
    assert old in TUNE
    file = _write(tmp_path, TUNE.replace(old, new, 1))
    out = tmp_path / "out"
    assert main(["tune", str(file), "--out", str(out)]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("polyrl tune: error: tune file ")
    assert message in line, line
    assert not out.exists()


def test_the_dry_run_lists_the_parts_and_trains_nothing(tmp_path, capsys):
    file = _write(tmp_path, TUNE)
    assert main(["tune", str(file), "--out", str(tmp_path / "out"), "--dry-run"]) == 0
    text = capsys.readouterr().out
    assert "2 part(s), 4 trials each on tuning seeds [100]" in text
    assert "gaussian: gaussian + ddpg, searching explorer.sigma in [0.05, 0.8] (log)" in text
    assert not (tmp_path / "out").exists()


def test_a_run_asked_to_stop_ends_completed_at_its_next_safe_point(tmp_path, sweep_file):
    """The worker's side of pruning, without Optuna: a sweep run whose stop was asked
    before it started stops at its first evaluation or checkpoint, completed, saying why."""
    file = sweep_file('explorer = ["gaussian"]\nagent = ["ddpg"]\nseed = [0]', steps=600,
                      eval_every=200, log_every=200, learning_starts=100)  # fmt: skip
    from polyrl.experiments.grid import expand
    from polyrl.experiments.store import SweepStore
    from polyrl.experiments.sweep_file import load_sweep

    [run] = expand(load_sweep(file))
    out = tmp_path / "sweep"
    SweepStore(out).record([run], file)
    RunDirectory(SweepStore(out).run_path(run.name)).request_stop("asked by the test")
    summary = polyrl.sweep(file, out=out, workers=1, progress=False)
    assert summary.completed == 1
    status = RunDirectory(SweepStore(out).run_path(run.name)).status()
    assert status["state"] == "completed" and status["stopped"].startswith("the callback")
    assert status["env_step"] < 600  # at its first evaluation or checkpoint, whichever first


def test_without_optuna_the_tune_is_refused_saying_how_to_install_it(tmp_path, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_optuna(name, *args, **kwargs):
        if name == "optuna" or name.startswith("optuna."):
            raise ImportError("No module named 'optuna'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_optuna)
    file = _write(tmp_path, TUNE)
    with pytest.raises(ValueError, match=r'tuning needs Optuna.*pip install "polyrl\[tune\]"'):
        polyrl.tune(file, out=tmp_path / "out", workers=1, progress=False)
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_a_tune_s_trials_run_on_a_real_local_ray_instance(tmp_path):
    """The trials are runs of the sweep store, so they run on Ray as on the local pool."""
    text = (
        TUNE.replace("trials = 4", "trials = 2")
        .replace('pruner = "median"\n', "")
        .replace("startup_trials = 1", 'startup_trials = 1\npruner = "none"')
        .replace("steps = 1200", "steps = 600")
    )
    text = text[: text.index('[[part]]\nname = "ou"')]  # the Gaussian part alone
    file = _write(tmp_path, text)
    out = tmp_path / "ray"
    done = subprocess.run(
        [sys.executable, "-m", "polyrl", "tune", str(file), "--out", str(out), "--backend", "ray",
         "--no-progress"],
        capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    trials = _trials(out)
    assert [(t["part"], t["state"]) for t in trials] == [("gaussian", "complete")] * 2
    assert "sigma" in tomllib.loads((out / "chosen.toml").read_text())["explorer"]["gaussian"]
