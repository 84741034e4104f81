"""Wrappers by name (``--wrapper MODULE:CLASS --wrapper-kwargs ...``, ``[[wrapper]]``
tables): recorded in config.json and policy files, and applied in order wherever the task
is made: training, evaluation, ``polyrl evaluate``, ``polyrl explore``, SB3 runs, sweeps.

Pendulum-v1 registers 200-step episodes; gymnasium's own TimeLimit(100) wrapped around it
ends them at 100, so an episode count or length of 100 steps shows the wrapper was on.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import polyrl
from polyrl.cli.main import main
from polyrl.experiments.grid import expand
from polyrl.experiments.sweep_file import load_sweep
from polyrl.integrations.policy_evaluation import evaluate
from polyrl.settings import TrainConfig
from polyrl.training.evaluation import evaluator_for

TIME_LIMIT = "gymnasium.wrappers:TimeLimit"
WRAPPED = ["--wrapper", TIME_LIMIT, "--wrapper-kwargs", "max_episode_steps=100"]
RECORDED = [{"name": TIME_LIMIT, "kwargs": {"max_episode_steps": 100}}]
# 1,000 steps of DDPG with Gaussian noise and tiny networks on Pendulum.
TINY = [
    "--env", "Pendulum-v1", "--preset", "fast", "--explorer", "gaussian", "--agent", "ddpg",
    "--steps", "1000", "--learning-starts", "200", "--train-every", "50",
    "--buffer-size", "2000", "--hidden-sizes", "8,8", "--batch-size", "16",
    "--eval-every", "500", "--eval-episodes", "2", "--log-every", "100",
    "--checkpoint-every", "500", "--no-progress",
]  # fmt: skip


def _config(out) -> dict:
    return json.loads((out / "config.json").read_text())["config"]


def test_a_time_limit_wrapper_makes_100_step_episodes_in_training_and_evaluation(tmp_path):
    out = tmp_path / "run"
    assert main(["train", *TINY, *WRAPPED, "--out", str(out)]) == 0
    assert _config(out)["loop"]["wrappers"] == RECORDED
    rows = polyrl.training.RunDirectory(out).read_metrics()
    # One training episode ends every 100 steps: 10 by step 1000 (unwrapped, 5).
    assert [int(r["episode"]) for r in rows] == list(range(1, 11))
    # The run's evaluation envs end their episodes at 100 steps too: the lockstep loop
    # calls the actor once a step until every episode has ended.
    config = TrainConfig.from_dict(json.loads((out / "config.json").read_text())["config"])
    assert config.loop.eval_max_steps == 1000  # the run's own cap is not what ends them
    evaluator = evaluator_for(config.loop)
    calls = []

    def act(state, obs):
        calls.append(obs.shape)
        return np.zeros((len(obs), 1))

    try:
        evaluator.evaluate(act, None, np.random.default_rng(0))
    finally:
        evaluator.close()
    assert len(calls) == 100


def test_a_policy_file_keeps_the_wrappers_and_acts_with_them_on(tmp_path):
    out = tmp_path / "run"
    assert main(["train", *TINY, *WRAPPED, "--out", str(out)]) == 0
    assert json.loads((out / "policy-final.json").read_text())["wrappers"] == RECORDED
    policy = polyrl.load(out)
    assert policy.wrappers == RECORDED
    evaluation = evaluate(policy, episodes=2)
    assert evaluation.lengths == (100, 100)  # the env's own limit is 200
    assert main(["evaluate", str(out), "--episodes", "2"]) == 0
    written = json.loads((out / "evaluation.json").read_text())
    assert written["lengths"] == [100, 100] and written["wrappers"] == RECORDED


def test_a_run_without_wrappers_keeps_its_files_as_before(tmp_path):
    out = tmp_path / "run"
    assert main(["train", *TINY, "--steps", "300", "--out", str(out)]) == 0
    assert "wrappers" not in _config(out)["loop"]
    assert "wrappers" not in json.loads((out / "policy-final.json").read_text())
    assert evaluate(polyrl.load(out), episodes=1).lengths == (200,)


def test_a_wrapped_run_killed_and_resumed_keeps_its_wrappers(tmp_path):
    out = tmp_path / "run"
    argv = [*TINY, *WRAPPED, "--steps", "4000", "--checkpoint-every", "500", "--out", str(out)]
    process = subprocess.Popen(
        [sys.executable, "-m", "polyrl.cli.main", "train", *argv],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )  # fmt: skip
    deadline = time.monotonic() + 240
    while process.poll() is None and time.monotonic() < deadline:
        status = json.loads(_read(out / "status.json") or "{}")
        if status.get("state") == "running" and status.get("env_step", 0) >= 500:
            os.kill(process.pid, signal.SIGKILL)  # after its first checkpoint
            break
        time.sleep(0.01)
    process.wait()
    assert process.returncode == -signal.SIGKILL, process.stderr.read().decode()
    assert main(["train", "--resume", str(out), "--no-progress"]) == 0
    rows = polyrl.training.RunDirectory(out).read_metrics()
    assert int(rows[-1]["env_step"]) == 4000 and int(rows[-1]["episode"]) == 40


def _read(path) -> str | None:
    try:
        return path.read_text()
    except FileNotFoundError:
        return None


def test_an_sb3_run_wraps_its_env(tmp_path):
    out = tmp_path / "sb3"
    tiny = ["--env", "Pendulum-v1", "--agent", "sb3-td3", "--steps", "300", "--eval-every",
            "300", "--eval-episodes", "1", "--log-every", "100", "--hidden-sizes", "8,8",
            "--random-steps", "0", "--no-progress"]  # fmt: skip
    assert main(["train", *tiny, *WRAPPED, "--out", str(out)]) == 0
    assert _config(out)["loop"]["wrappers"] == RECORDED
    rows = polyrl.training.RunDirectory(out).read_metrics()
    assert [int(r["episode"]) for r in rows] == [1, 2, 3]
    policy = polyrl.load(out)
    assert policy.wrappers == RECORDED
    assert evaluate(policy, episodes=1).lengths == (100,)


def test_explore_wraps_its_env(tmp_path):
    out = tmp_path / "explore"
    args = ["explore", "--env", "Swimmer-v5", "--explorer", "gaussian", "--steps", "250"]
    assert main([*args, *WRAPPED, "--out", str(out)]) == 0
    data = np.load(out / "exploration.npz")
    assert int(data["episode_start"].sum()) == 3  # episodes at steps 0, 100 and 200
    assert json.loads((out / "config.json").read_text())["config"]["wrappers"] == RECORDED


def test_config_file_tables_apply_in_order_and_the_flags_replace_them(tmp_path):
    config = tmp_path / "run.toml"
    config.write_text(
        "[[wrapper]]\n"
        f'name = "{TIME_LIMIT}"\n'
        "kwargs = { max_episode_steps = 50 }\n"
        "[[wrapper]]\n"
        'name = "gymnasium.wrappers:RescaleAction"\n'
        "kwargs = { min_action = -1.0, max_action = 1.0 }\n"
    )
    out = tmp_path / "run"
    assert main(["train", *TINY, "--steps", "200", "--config", str(config), "--out", str(out)]) == 0
    assert _config(out)["loop"]["wrappers"] == [
        {"name": TIME_LIMIT, "kwargs": {"max_episode_steps": 50}},
        {
            "name": "gymnasium.wrappers:RescaleAction",
            "kwargs": {"min_action": -1.0, "max_action": 1.0},
        },
    ]
    rows = polyrl.training.RunDirectory(out).read_metrics()
    assert int(rows[-1]["episode"]) == 4  # 50-step episodes
    policy = polyrl.load(out)  # Pendulum's box is [-2, 2]; the rescaled one [-1, 1]
    assert policy.action_low.tolist() == [-1.0] and policy.action_high.tolist() == [1.0]
    flags = tmp_path / "flags"
    argv = [*TINY, "--steps", "200", "--config", str(config), *WRAPPED, "--out", str(flags)]
    assert main(["train", *argv]) == 0
    assert _config(flags)["loop"]["wrappers"] == RECORDED  # the list is replaced whole


def test_a_sweep_base_takes_wrapper_tables(tmp_path):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(
        'preset = "fast"\n'
        "[base]\nsteps = 500\n"
        f'[[base.wrapper]]\nname = "{TIME_LIMIT}"\nkwargs = {{ max_episode_steps = 100 }}\n'
        '[grid]\nenv = ["Pendulum-v1"]\nexplorer = ["gaussian", "ou"]\nagent = ["ddpg"]\n'
    )
    points = expand(load_sweep(sweep))
    assert len(points) == 2
    assert all(p.config.loop.wrappers == RECORDED for p in points)


@pytest.mark.parametrize(
    ("wrapper", "message"),
    [
        (["--wrapper", "nosuchmodule:Wrap"], "cannot import module 'nosuchmodule'"),
        (["--wrapper", "gymnasium.wrappers:TimeLimits"], "did you mean 'TimeLimit'"),
        (["--wrapper", "gymnasium.wrappers"], "must be 'module:Class'"),
        ([*WRAPPED[:3], "max_episode_step=100"], "did you mean 'max_episode_steps'"),
        ([*WRAPPED[:3], "max_episode_steps='many'"], "a wrapper refused its kwargs"),
    ],
)
def test_a_bad_wrapper_is_refused_before_anything_is_written(wrapper, message, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", *TINY, *wrapper, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1  # one line
    assert not out.exists()


def test_wrapper_kwargs_before_any_wrapper_is_an_argument_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["train", *TINY, "--wrapper-kwargs", "a=1", "--out", str(tmp_path / "run")])
    assert exit_.value.code == 2
    assert "give --wrapper MODULE:CLASS before its kwargs" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_a_wrapper_table_with_an_unknown_key_is_refused(tmp_path, capsys):
    config = tmp_path / "run.toml"
    config.write_text(f'[[wrapper]]\nname = "{TIME_LIMIT}"\nkwarg = {{ max_episode_steps = 5 }}\n')
    out = tmp_path / "run"
    assert main(["train", *TINY, "--config", str(config), "--out", str(out)]) == 2
    assert "did you mean 'kwargs'" in capsys.readouterr().err
    assert not out.exists()
