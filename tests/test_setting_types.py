"""Every setting is checked against its type on every path: config files, sweep axes, the
Python API, and the Stable-Baselines3 runs. A bool takes only a bool, a number only a
number (an int for a float is fine), an integer no fraction and no bool."""

from __future__ import annotations

import numpy as np
import pytest

import polyrl
from polyrl.cli.main import main
from polyrl.settings import LoopConfig

WRONG_IN_FILE = [
    ("steps = true", "steps must be an integer >= 1, got True"),
    ("steps = 2.5", "steps must be an integer >= 1, got 2.5"),
    ('seed = "3"', "seed must be an integer >= 0, got '3'"),
    ('policy_noise = "0.1"', "policy_noise must be a number, got '0.1' (str)"),
    ("policy_noise = false", "policy_noise must be a number, got False (bool)"),
    ("[agent]\nbatch_size = 2.5", "batch_size must be an integer >= 1, got 2.5"),
    ('[agent]\nactor_lr = "0.001"', "actor_lr must be a number, got '0.001' (str)"),
    ("[agent]\ngamma = true", "gamma must be a number, got True (bool)"),
    ("[agent]\nhidden_sizes = [true, 64]", "hidden_sizes[0] must be an integer >= 1, got True"),
    ('[explorer]\nname = "polyrl"\ncalibrate = "no"', "calibrate must be true or false"),
    ('[explorer]\nname = "polyrl"\npersistence_length = "0.08"', "must be a number"),
]


@pytest.mark.parametrize(("text", "message"), WRONG_IN_FILE)
def test_a_config_file_value_of_the_wrong_type_is_refused(tmp_path, capsys, text, message):
    path = tmp_path / "run.toml"
    path.write_text('env = "Pendulum-v1"\n' + text + "\n")
    out = tmp_path / "out"
    assert main(["train", "--config", str(path), "--out", str(out)]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert message in line
    assert not out.exists()


@pytest.mark.parametrize(
    ("axis", "message"),
    [
        ("seed = [0, true]", "seed must be an integer >= 0, got True"),
        ("steps = [300.5]", "steps must be an integer >= 1, got 300.5"),
        ('"agent.batch_size" = [2.5]', "batch_size must be an integer >= 1, got 2.5"),
        ('"agent.actor_lr" = ["1e-3"]', "actor_lr must be a number, got '1e-3' (str)"),
        ('"explorer.calibrate" = ["no", "yes"]', "calibrate must be true or false, got 'no'"),
    ],
)
def test_a_sweep_axis_value_of_the_wrong_type_is_refused(tmp_path, capsys, axis, message):
    path = tmp_path / "sweep.toml"
    path.write_text(f'[base]\nenv = "Pendulum-v1"\n[grid]\nexplorer = ["polyrl"]\n{axis}\n')
    assert main(["sweep", str(path), "--out", str(tmp_path / "sw"), "--dry-run"]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert "sweep point" in line and message in line
    assert not (tmp_path / "sw").exists()


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"steps": True}, "steps must be an integer >= 1, got True"),
        ({"learning_starts": 2.5}, "learning_starts must be an integer >= 0, got 2.5"),
        ({"policy_noise": "0.1"}, "policy_noise must be a number, got '0.1' (str)"),
        ({"batch_size": True}, "batch_size must be an integer >= 1, got True"),
        ({"explorer": "polyrl", "calibrate": "no"}, "calibrate must be true or false"),
    ],
)
def test_the_python_api_refuses_a_setting_of_the_wrong_type(tmp_path, settings, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        polyrl.train("Pendulum-v1", out=tmp_path / "out", progress=False, **settings)
    assert not (tmp_path / "out").exists()


def test_a_numpy_integer_is_an_integer() -> None:
    assert LoopConfig(steps=np.int64(500), seed=np.int32(3)).steps == 500


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"seed": "3"}, "seed must be an integer >= 0, got '3'"),
        ({"seed": True}, "seed must be an integer >= 0, got True"),
        ({"actor_lr": "1e-3", "critic_lr": "1e-3"}, "actor_lr must be a number, got '1e-3'"),
        ({"batch_size": 2.5}, "batch_size must be an integer >= 1, got 2.5"),
        ({"gamma": "0.9"}, "gamma must be a number, got '0.9' (str)"),
        ({"tau": True}, "tau must be a number, got True (bool)"),
        ({"hidden_sizes": [True]}, "hidden_sizes[0] must be an integer >= 1, got True"),
    ],
)
def test_a_stable_baselines3_run_refuses_a_setting_of_the_wrong_type(tmp_path, settings, message):
    out = tmp_path / "sb3"
    with pytest.raises(ValueError) as refused:
        polyrl.train("Pendulum-v1", agent="sb3-ddpg", out=out, steps=10, progress=False, **settings)
    assert message in str(refused.value)
    assert not out.exists()
