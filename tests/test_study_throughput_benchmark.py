"""benchmarks/study_throughput.py: the SB3 and SBX runs get the fast preset's settings and
the explorer's own noise; bad options are refused."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
SCRIPT = BENCHMARKS / "study_throughput.py"


def _load(name: str):
    """A benchmark script as a module, by path (benchmarks/ is no package)."""
    sys.path.insert(0, str(BENCHMARKS))  # for "from _machine import describe"
    try:
        spec = importlib.util.spec_from_file_location(f"polyrl_bench_{name}", BENCHMARKS / name)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module  # its dataclasses look their module up there
        spec.loader.exec_module(module)
        return module
    finally:
        sys.path.remove(str(BENCHMARKS))


def test_a_baseline_run_gets_the_fast_presets_settings(tmp_path):
    study = _load("study_throughput.py")
    config = study.run_config("Hopper-v5", "ddpg", "ou", 1, 3000)
    job = study.baseline_job(config, "sbx", tmp_path)
    assert job["batch_size"] == 128 and job["hidden_sizes"] == [256, 256]
    assert job["learning_rate"] == 1e-3 and job["tau"] == 0.005 and job["gamma"] == 0.99
    assert job["learning_starts"] == 1000 and job["buffer_size"] == 100_000
    assert job["train_freq"] == 50 and job["gradient_steps"] == 50
    assert job["steps"] == 3000 and job["seed"] == 1 and job["eval_episodes"] == 1
    assert job["threads"] == 1
    assert job["explorer_params"] == {"theta": 0.15, "sigma": 0.3, "dt": 0.01}
    # The grid's networks and batch, where given, for both sides alike.
    small = study.baseline_job(
        study.run_config("Hopper-v5", "ddpg", "ou", 1, 3000, 64, 32), "sb3", tmp_path
    )
    assert small["hidden_sizes"] == [64, 64] and small["batch_size"] == 32


def test_the_explorers_map_to_sb3_action_noise_with_their_parameters():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    run = _load("_baseline_run.py")
    gaussian = run.action_noise("gaussian", {"sigma": 0.1}, 3)
    assert isinstance(gaussian, NormalActionNoise) and list(gaussian._sigma) == [0.1] * 3
    ou = run.action_noise("ou", {"theta": 0.15, "sigma": 0.3, "dt": 0.01}, 3)
    assert isinstance(ou, OrnsteinUhlenbeckActionNoise)
    assert (ou._theta, ou._dt, list(ou._sigma)) == (0.15, 0.01, [0.3] * 3)
    assert run.action_noise("none", {}, 3) is None
    with pytest.raises(ValueError, match="no SB3 action noise for explorer 'pink'"):
        run.action_noise("pink", {}, 3)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--explorers", "gausian"], "unknown explorer 'gausian'; did you mean 'gaussian'?"),
        (["--env", "Hoper-v5"], "Did you mean: `Hopper`?"),
        (["--workers", "0"], "must be an integer >= 1, got '0'"),
        (["--agent", "sac"], "unknown agent 'sac'"),
    ],
)
def test_bad_options_are_refused_before_any_run(args, message):
    res = subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True)
    assert res.returncode == 2 and message in res.stderr
    assert "repeat 1" not in res.stdout
