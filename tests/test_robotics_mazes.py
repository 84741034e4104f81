"""gymnasium-robotics' PointMaze (the robotics extra, installed by dev): a goal-conditioned
task whose Dict observation polyrl lays flat trains, resumes exactly after SIGKILL,
evaluates, loads as a policy that takes the env's own Dict, and reports."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import polyrl
from polyrl.cli.main import main

pytestmark = pytest.mark.slow

ENV = "gymnasium_robotics:PointMaze_UMaze-v3"
TRAIN = [
    "train", "--env", ENV, "--explorer", "gaussian", "--agent", "ddpg", "--preset", "fast",
    "--steps", "1500", "--seed", "2", "--learning-starts", "300", "--hidden-sizes", "32,32",
    "--batch-size", "32", "--eval-every", "500", "--eval-episodes", "2", "--log-every", "100",
    "--checkpoint-every", "300", "--no-progress",
]  # fmt: skip
LAYOUT = [["achieved_goal", 2], ["desired_goal", 2], ["observation", 4]]


def _train(out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "polyrl", *TRAIN, *extra, "--out", str(out)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )  # fmt: skip


def test_a_point_maze_run_records_its_layout_and_resumes_exactly_after_sigkill(
    tmp_path, metrics_rows
):
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    reference, interrupted = _train(whole), _train(killed)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:  # kill it past a checkpoint, mid-run
        try:
            status = json.loads((killed / "status.json").read_text())
        except (FileNotFoundError, ValueError):
            status = {}
        rows = metrics_rows(killed) if (killed / "metrics.csv").exists() else []
        saved = status.get("env_step", 0) if status.get("state") == "running" else 0
        if saved and rows and int(rows[-1]["env_step"]) >= saved + 100:
            os.kill(interrupted.pid, signal.SIGKILL)
            interrupted.wait()
            break
        assert interrupted.poll() is None, interrupted.stderr.read().decode()
        time.sleep(0.01)
    else:
        pytest.fail("the run never got past a checkpoint")
    resumed = subprocess.run(
        [sys.executable, "-m", "polyrl", "train", "--resume", str(killed), "--no-progress"],
        capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    assert reference.wait(timeout=300) == 0, reference.stderr.read().decode()
    assert metrics_rows(killed, timing=False) == metrics_rows(whole, timing=False)
    config = json.loads((whole / "config.json").read_text())
    assert config["observation"] == {"flattened_dict": LAYOUT}

    # The policy file records the layout and takes the env's own Dict observations.
    policy = polyrl.load(whole)
    assert [list(p) for p in policy.observation_layout] == LAYOUT
    env = gymnasium.make(ENV)
    obs, _ = env.reset(seed=0)
    flat = np.concatenate([obs["achieved_goal"], obs["desired_goal"], obs["observation"]])
    np.testing.assert_array_equal(policy.act(obs), policy.act(flat.astype(np.float32)))
    env.close()

    # polyrl evaluate makes the task as training did, and the report reads the runs.
    assert main(["evaluate", str(whole), "--episodes", "2", "--no-progress"]) == 0
    assert json.loads((whole / "evaluation.json").read_text())["episodes"] == 2
    built = polyrl.report(whole, killed, out=tmp_path / "report")
    assert f"## {ENV}" in built.markdown.read_text()
    assert not built.skipped


def test_a_box_policy_refuses_a_dict_observation(tmp_path, tiny_run):
    tiny_run(tmp_path / "run")
    policy = polyrl.load(tmp_path / "run")
    assert policy.observation_layout is None
    with pytest.raises(ValueError, match="takes flat observations of 3 values, not a dict"):
        policy.act({"observation": np.zeros(3)})


def test_an_sb3_run_on_a_point_maze_loads_as_a_policy_that_takes_the_env_s_dict(tmp_path):
    out = tmp_path / "sb3"
    assert main([
        "train", "--env", ENV, "--agent", "sb3-td3", "--explorer", "gaussian", "--preset",
        "fast", "--steps", "300", "--random-steps", "100", "--learning-starts", "100",
        "--eval-every", "300", "--eval-episodes", "1", "--no-progress", "--out", str(out),
    ]) == 0  # fmt: skip
    assert json.loads((out / "config.json").read_text())["observation"] == {
        "flattened_dict": LAYOUT
    }
    policy = polyrl.load(out)
    env = gymnasium.make(ENV)
    obs, _ = env.reset(seed=1)
    flat = np.concatenate([obs["achieved_goal"], obs["desired_goal"], obs["observation"]])
    np.testing.assert_array_equal(policy.act(obs), policy.act(flat.astype(np.float32)))
    env.close()


def test_the_ant_maze_s_position_is_its_achieved_goal():
    from polyrl.envs import position_xy
    from polyrl.envs.making import make_env

    env_id = "gymnasium_robotics:AntMaze_UMaze-v5"
    flat, raw = make_env(env_id), gymnasium.make(env_id)
    flat.reset(seed=0)
    want, _ = raw.reset(seed=0)
    action = np.zeros(8, dtype=np.float32)
    for _ in range(5):
        np.testing.assert_array_equal(position_xy(flat), want["achieved_goal"])
        flat.step(action)
        want, *_ = raw.step(action)
    flat.close()
    raw.close()
