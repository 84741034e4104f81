"""polyrl from Python: train in one call, load the agent, evaluate it, stop a run from a
callback and resume it. Real runs on Pendulum-v1 at tiny budgets."""

from __future__ import annotations

import json
import subprocess
import sys

import gymnasium
import numpy as np
import pytest

import polyrl
from polyrl.cli.main import main
from polyrl.training import RunDirectory

# Tiny runs (tests/conftest.py) of 1200 steps, evaluated on 2 episodes every 400.
RUN = {"steps": 1200, "seed": 0, "learning_starts": 300, "eval_every": 400, "eval_episodes": 2}


def test_train_returns_a_run_whose_agent_acts_as_the_evaluate_command_says(
    tmp_path, capsys, tiny_run
):
    out = tmp_path / "p0"
    run = tiny_run(out, explorer="gaussian", agent="ddpg", **RUN)
    assert run.env_step == 1200 and run.last_eval is not None
    agent = run.agent
    # A user's own loop: episode i resets with seed 7 + i.
    env = gymnasium.make("Pendulum-v1")
    returns = []
    for i in range(3):
        obs, _ = env.reset(seed=7 + i)
        total, done = 0.0, False
        while not done:
            action, state = agent.predict(obs, deterministic=True)
            assert state is None and action.shape == (1,) and action.dtype == np.float32
            obs, reward, terminated, truncated, _ = env.step(action)
            total, done = total + float(reward), terminated or truncated
        returns.append(total)
    assert main(["evaluate", str(out), "--episodes", "3", "--seed", "7"]) == 0
    report = json.loads((out / "evaluation.json").read_text())
    assert report["returns"] == pytest.approx(returns, rel=0, abs=1e-9)
    assert f"{np.mean(returns):.2f}" in capsys.readouterr().out


def test_the_final_policy_file_acts_bitwise_as_the_checkpoints_learner(tmp_path, tiny_run):
    out = tmp_path / "p1"
    tiny_run(out, explorer="ou", agent="td3", **RUN)
    obs = np.random.default_rng(0).normal(size=(5, 3)).astype(np.float32)
    # A fresh process, which has neither the checkpoint's state nor the run's buffers.
    code = (
        "import sys, numpy as np, polyrl; obs = np.load(sys.argv[2]);"
        "np.save(sys.argv[3], polyrl.load(sys.argv[1]).act(obs))"
    )
    np.save(tmp_path / "obs.npy", obs)
    subprocess.run(
        [sys.executable, "-c", code, str(out), str(tmp_path / "obs.npy"), str(tmp_path / "a")],
        check=True,
    )
    from_file = np.load(tmp_path / "a.npy")
    # The same actions from the learner state the checkpoint restores.
    from polyrl.agents import get_learner
    from polyrl.training.jax_run import restore_run

    restored = restore_run(out)
    actions = get_learner("td3").act(restored.run.learner, obs)
    np.testing.assert_array_equal(from_file, np.asarray(actions))


def test_a_callback_stops_the_run_cleanly_and_resume_finishes_it(tmp_path, tiny_run):
    out = tmp_path / "p2"
    seen = []

    def stop_after_first_evaluation(event):
        seen.append((event.kind, event.env_step))
        if event.kind == "evaluation":
            assert event.returns.shape == (2,)
            assert event.mean_return == pytest.approx(float(event.returns.mean()))
            return False
        return None

    run = tiny_run(out, explorer="gaussian", callback=stop_after_first_evaluation, **RUN)
    assert seen[0] == ("evaluation", 400) and run.env_step < 1200
    status = RunDirectory(out).status()
    assert status["state"] == "completed"
    assert "callback stopped the run at its evaluation at env step 400" in status["stopped"]
    resumed = polyrl.resume(out, progress=False)
    assert resumed.env_step == 1200
    assert "stopped" not in RunDirectory(out).status()


def test_a_bad_setting_is_refused_with_the_closest_names_and_nothing_written(tmp_path, tiny_run):
    out = tmp_path / "p3"
    with pytest.raises(ValueError, match=r"unknown setting .*'learning_start'.*learning_starts"):
        tiny_run(out, learning_start=10, **RUN)
    with pytest.raises(ValueError, match="calibrate must be true or false, got 'no'"):
        tiny_run(out, explorer="polyrl", calibrate="no", **RUN)
    assert not out.exists()


def test_a_strategy_setting_named_like_a_loop_setting_takes_the_explorer_prefix(tmp_path, tiny_run):
    out = tmp_path / "p4"
    settings = {**RUN, "steps": 400, "eval_every": 400}
    tiny_run(out, explorer="warmup", agent="sac", explorer_steps=100, **settings)
    config = RunDirectory(out).read_config()
    assert config["loop"]["steps"] == 400 and config["explorer"]["steps"] == 100


def test_sweep_and_report_from_python(tmp_path, sweep_file):
    path = sweep_file(
        'explorer = ["gaussian", "ou"]\nseed = { start = 0, stop = 1 }\n',
        env="Pendulum-v1", eval_max_steps=20, learning_starts=100,
        agent={"hidden_sizes": [8], "batch_size": 8},
    )  # fmt: skip
    summary = polyrl.sweep(path, out=tmp_path / "sweep", workers=2, progress=False)
    assert (summary.total, summary.completed, summary.failed) == (2, 2, 0)
    again = polyrl.sweep(path, out=tmp_path / "sweep", workers=2, progress=False)
    assert again.skipped == 2  # rerunning skips what is done
    built = polyrl.report(tmp_path / "sweep", out=tmp_path / "report")
    assert "gaussian" in built.markdown.read_text() and "ou" in built.markdown.read_text()
