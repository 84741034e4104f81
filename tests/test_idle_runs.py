"""Runs that never train or never use their strategy, for every learner family: the
command line warns in one line before the run, status.json records what the accounting
says the run never did, and a report sets such runs aside instead of ranking them.

The two commands are those a new user tried, at tiny budgets: ``--agent sb3-ddpg`` at the
default preset (learning_starts 10,000) makes no update in fewer steps, and ``--agent
td3`` (random_steps 25,000 by default) spends all its steps on uniform random actions.
"""

from __future__ import annotations

import json

import pytest

from polyrl.cli.main import main

pytestmark = pytest.mark.slow

SMALL = [
    "--env", "Pendulum-v1", "--steps", "300", "--eval-every", "300", "--eval-episodes", "1",
    "--log-every", "100", "--hidden-sizes", "16,16", "--batch-size", "16", "--no-progress",
]  # fmt: skip
CASES = {
    "sb3-ddpg": (
        ["--agent", "sb3-ddpg"],
        "learning_starts (10000) >= the run's 300 env steps: the learner never trains; "
        "lower --learning-starts or raise --steps",
        "its learner never trained (0 actor updates)",
    ),
    "td3": (
        ["--agent", "td3", "--explorer", "gaussian", "--learning-starts", "100"],
        "random_steps (25000) >= the run's 300 env steps: every action is uniform random "
        "and strategy 'gaussian' never acts; lower --random-steps or raise --steps",
        "its strategy never acted (all 300 env steps were uniform random)",
    ),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_an_idle_run_warns_records_it_and_the_report_sets_it_aside(name, tmp_path, capsys):
    flags, warning, fact = CASES[name]
    idle, good = tmp_path / "runs" / "idle", tmp_path / "runs" / "good"
    assert main(["train", *SMALL, *flags, "--out", str(idle)]) == 0
    assert capsys.readouterr().err.splitlines().count(f"polyrl train: warning: {warning}") == 1
    status = json.loads((idle / "status.json").read_text())
    assert status["state"] == "completed" and status["idle"] == [fact]

    # The same learner given room to act and learn: no warning, nothing recorded.
    room = ["--learning-starts", "100", "--random-steps", "0"]
    assert main(["train", *SMALL, *flags, *room, "--out", str(good)]) == 0
    assert "warning" not in capsys.readouterr().err
    assert "idle" not in json.loads((good / "status.json").read_text())

    # Shown, marked, and left out of the comparisons: one method, one of its runs idle.
    out = tmp_path / "report"
    assert main(["report", str(tmp_path / "runs"), "--out", str(out)]) == 0
    assert f"polyrl report: not compared {idle}: {fact}" in capsys.readouterr().err
    md = (out / "report.md").read_text()
    assert "2 completed runs on 1 task(s)" in md
    method = "gaussian + sb3-ddpg" if name == "sb3-ddpg" else "gaussian + td3"
    assert f"- {method}: 1 run(s): {fact}" in md  # in the task's section
    closing = md[md.index("## Runs not compared") :]
    assert f"- {idle}: {fact}" in closing and str(good) not in closing
