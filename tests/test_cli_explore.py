"""`polyrl explore` end to end on real tasks, and refusals that write nothing."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from polyrl.cli.main import main


def _run(tmp_path, *extra: str, env: str = "Swimmer-v5", steps: int = 1500) -> list[str]:
    out = tmp_path / "run"
    return [
        "explore",
        "--env",
        env,
        "--steps",
        str(steps),
        "--seed",
        "0",
        "--out",
        str(out),
        "--no-progress",
        *extra,
    ]


def test_explore_writes_the_run_directory_and_prints_the_table(tmp_path, capsys):
    assert main(_run(tmp_path, "--explorer", "polyrl")) == 0
    printed = capsys.readouterr().out
    for label in ("action-space coverage", "state-space coverage", "persistence length"):
        assert label in printed
    out = tmp_path / "run"
    config = json.loads((out / "config.json").read_text())["config"]
    assert config["env"] == "Swimmer-v5" and config["explorer"] == "polyrl"
    assert config["steps"] == 1500 and config["seed"] == 0
    data = np.load(out / "exploration.npz")
    assert data["actions"].shape == (1500, 2)
    assert data["states"].shape == (1500, 8)
    assert data["positions"].shape == (1500, 2)
    assert data["episode_start"][[0, 1000]].all() and data["episode_start"].sum() == 2
    status = json.loads((out / "status.json").read_text())
    assert status["state"] == "completed" and status["env_step"] == 1500
    # The chain's persistence length, measured within episodes: the default Lp is 0.08.
    assert status["summary"]["action_persistence_length"] == pytest.approx(0.08, rel=0.3)
    img = np.asarray(Image.open(out / "actions.png").convert("L"))
    assert img.shape[0] > 300 and img.std() > 10


def test_same_seed_same_exploration(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        args = _run(tmp_path, "--explorer", "ou", steps=300)
        args[args.index("--out") + 1] = str(out)
        assert main(args) == 0
    np.testing.assert_array_equal(
        np.load(a / "exploration.npz")["states"], np.load(b / "exploration.npz")["states"]
    )


def test_strategy_parameters_reach_the_strategy(tmp_path):
    assert main(_run(tmp_path, "--explorer", "gaussian", "--param", "sigma=0.5", steps=400)) == 0
    actions = np.load(tmp_path / "run" / "exploration.npz")["actions"]
    # Clipped at ±1, N(0, 0.5²) has a std of about 0.47; N(0, 0.1²) would give 0.1.
    assert 0.4 < actions.std() < 0.55


def test_explore_on_hopper_uses_principal_components_and_the_x_z_position(tmp_path):
    assert main(_run(tmp_path, "--explorer", "polyrl-2021", env="Hopper-v5", steps=300)) == 0
    data = np.load(tmp_path / "run" / "exploration.npz")
    assert data["actions"].shape == (300, 3)
    # Hopper's position is (x, z): the torso stands about 1.25 m high at the start.
    assert data["positions"][0, 1] == pytest.approx(1.25, abs=0.1)


def test_explore_on_the_maze(tmp_path):
    assert main(_run(tmp_path, "--explorer", "uniform", env="polyrl/Maze2D-v0", steps=300)) == 0
    status = json.loads((tmp_path / "run" / "status.json").read_text())
    assert status["summary"]["state_area"] > 0


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--explorer", "gausian"], "did you mean 'gaussian'"),
        (["--explorer", "nope"], "did you mean 'none'? Valid: gaussian, gsde, none, ou, pink"),
        (["--explorer", "pink", "--param", "sequence_length=1"], "sequence_length must be"),
        (["--explorer", "ou", "--param", "sigma=-1"], "sigma must be >= 0"),
        (["--explorer", "ou", "--param", "sigmaa=1"], "did you mean 'sigma'"),
        (["--explorer", "ou", "--param", "sigma"], "--param must be NAME=VALUE"),
        (["--explorer", "ou", "--steps", "1"], "--steps must be an integer >= 2"),
        (["--explorer", "ou", "--env", "NoSuchEnv-v0"], "unknown env 'NoSuchEnv-v0'"),
    ],
)
def test_bad_input_exits_non_zero_and_writes_nothing(tmp_path, capsys, extra, message):
    args = _run(tmp_path, steps=100)
    assert main(args + extra) == 2
    err = capsys.readouterr().err
    assert err.startswith("polyrl explore: error:")
    assert message in err
    assert not (tmp_path / "run").exists()


def test_an_existing_run_is_refused_unless_forced(tmp_path, capsys):
    args = _run(tmp_path, "--explorer", "uniform", steps=50)
    assert main(args) == 0
    before = (tmp_path / "run" / "exploration.npz").read_bytes()
    assert main(args) == 2
    assert "holds a run already" in capsys.readouterr().err
    assert (tmp_path / "run" / "exploration.npz").read_bytes() == before
    assert main([*args, "--force", "--seed", "1"]) == 0
    assert (tmp_path / "run" / "exploration.npz").read_bytes() != before


def test_explore_help_describes_the_command():
    res = subprocess.run(
        [sys.executable, "-m", "polyrl.cli.main", "explore", "--help"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "--explorer" in res.stdout and "--param NAME=VALUE" in res.stdout
    assert "polyrl-2021" in res.stdout
