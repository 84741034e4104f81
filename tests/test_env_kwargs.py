"""A task's keyword arguments and ``module:id`` envs, from the command line, config and
sweep files to the training, evaluation, exploration and SB3 envs.

The probe task is a real gymnasium env in a module of its own, outside polyrl: its reward
is its ``reward`` kwarg at every step and its episodes last ``length`` steps, so a return
of ``reward * length`` shows which kwargs the env that produced it was made with.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

import polyrl
from polyrl.cli.main import main
from polyrl.envs.kwargs import parse_env_kwarg
from polyrl.experiments.grid import expand
from polyrl.experiments.sweep_file import load_sweep
from polyrl.settings import TrainConfig, get_preset, load_toml, resolve_config

PROBE_MODULE = "polyrl_test_probe_env"
PROBE = f"{PROBE_MODULE}:ProbeConstant-v0"
PROBE_SOURCE = """
import gymnasium
import numpy as np


class ConstantRewardEnv(gymnasium.Env):
    metadata = {"render_modes": ["rgb_array"]}  # SB3's make_vec_env asks for it

    def __init__(self, reward: float = 1.0, length: int = 10, render_mode=None):
        self.reward, self.length, self.render_mode = reward, length, render_mode
        self.observation_space = gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(2, np.float32), {}

    def step(self, action):
        self.t += 1
        return np.zeros(2, np.float32), self.reward, False, self.t >= self.length, {}


if "ProbeConstant-v0" not in gymnasium.registry:
    gymnasium.register(
        "ProbeConstant-v0", entry_point=f"{__name__}:ConstantRewardEnv", max_episode_steps=50
    )
"""
# A few hundred steps of DDPG with Gaussian noise and tiny networks.
TINY = [
    "--preset", "fast", "--explorer", "gaussian", "--agent", "ddpg", "--steps", "200",
    "--learning-starts", "100", "--train-every", "50", "--buffer-size", "1000",
    "--hidden-sizes", "8,8", "--batch-size", "16", "--eval-every", "100",
    "--eval-episodes", "2", "--eval-max-steps", "50", "--log-every", "100",
    "--checkpoint-every", "100", "--no-progress",
]  # fmt: skip


@pytest.fixture
def probe(tmp_path_factory, monkeypatch):
    """The probe module on sys.path, and on PYTHONPATH for child processes."""
    folder = tmp_path_factory.getbasetemp() / "probe_module"
    folder.mkdir(exist_ok=True)
    (folder / f"{PROBE_MODULE}.py").write_text(PROBE_SOURCE)
    monkeypatch.syspath_prepend(str(folder))
    yield PROBE
    sys.modules.pop(PROBE_MODULE, None)


def _config(out) -> dict:
    return json.loads((out / "config.json").read_text())["config"]


@pytest.mark.parametrize(
    ("item", "parsed"),
    [
        ("threshold=0.5", ("threshold", 0.5)),
        ("frame_skip=4", ("frame_skip", 4)),
        ("terminate_when_unhealthy=false", ("terminate_when_unhealthy", False)),
        ("layout='U-maze'", ("layout", "U-maze")),
        ('xml_file="a b.xml"', ("xml_file", "a b.xml")),
        ("healthy_z_range=[0.7, 2]", ("healthy_z_range", [0.7, 2])),
    ],
)
def test_values_are_toml_literals(item, parsed):
    assert parse_env_kwarg(item) == parsed


@pytest.mark.parametrize(
    ("item", "message"),
    [
        ("layout=U-maze", "a bare word is not read as a string"),
        ("threshold=0,5", "not a TOML value"),
        ("threshold=1\nother = 2", "not a TOML value"),  # one value, not a TOML file
        ("threshold=inf", "must be a finite number"),
        ("threshold", "must be KEY=VALUE"),
        ("2x=1", "KEY a Python name"),
    ],
)
def test_a_bad_item_is_refused(item, message):
    with pytest.raises(ValueError, match=message):
        parse_env_kwarg(item)


def test_kwargs_reach_training_evaluation_and_polyrl_evaluate(probe, tmp_path, capsys):
    out = tmp_path / "run"
    kwargs = ["--env-kwargs", "reward=0.25", "length=5"]
    assert main(["train", "--env", probe, *kwargs, *TINY, "--out", str(out)]) == 0
    assert "last evaluation return 1.25" in capsys.readouterr().out  # 5 steps of 0.25
    assert _config(out)["loop"]["env_kwargs"] == {"reward": 0.25, "length": 5}
    rows = polyrl.training.RunDirectory(out).read_metrics()
    train_returns = {float(r["train_return"]) for r in rows if r["train_return"]}
    assert train_returns == {1.25}  # the training env's episodes too
    policy = json.loads((out / "policy-final.json").read_text())
    assert policy["env_kwargs"] == {"reward": 0.25, "length": 5}
    assert main(["evaluate", str(out), "--episodes", "2"]) == 0
    evaluation = json.loads((out / "evaluation.json").read_text())
    assert evaluation["mean_return"] == pytest.approx(1.25)
    assert evaluation["env_kwargs"] == {"reward": 0.25, "length": 5}


def test_kwargs_reach_an_sb3_run_and_its_policy(probe, tmp_path):
    out = tmp_path / "sb3"
    args = ["--env", probe, "--env-kwargs", "reward=0.5", "length=4", "--agent", "sb3-td3"]
    tiny = ["--steps", "200", "--eval-every", "100", "--eval-episodes", "1", "--log-every", "100"]
    tiny.append("--no-progress")
    assert main(["train", *args, *tiny, "--hidden-sizes", "8,8", "--out", str(out)]) == 0
    assert _config(out)["loop"]["env_kwargs"] == {"reward": 0.5, "length": 4}
    rows = polyrl.training.RunDirectory(out).read_metrics()
    assert [float(r["eval_return"]) for r in rows] == [2.0, 2.0]  # 4 steps of 0.5
    assert polyrl.load(out).env_kwargs == {"reward": 0.5, "length": 4}


def test_sparse_hopper_trains_with_its_threshold_and_a_bad_kwarg_writes_nothing(tmp_path, capsys):
    out = tmp_path / "hopper"
    env = ["--env", "polyrl/SparseHopper-v0"]
    assert main(["train", *env, "--env-kwargs", "threshold=0.5", *TINY, "--out", str(out)]) == 0
    assert _config(out)["loop"]["env_kwargs"] == {"threshold": 0.5}
    assert polyrl.load(out).env_kwargs == {"threshold": 0.5}
    capsys.readouterr()

    refused = tmp_path / "refused"
    code = main(["train", *env, "--env-kwargs", "treshold=0.5", *TINY, "--out", str(refused)])
    err = capsys.readouterr().err
    assert code == 2 and "unknown env kwarg 'treshold'; did you mean 'threshold'?" in err
    assert "frame_skip" in err  # what the env accepts, read from its constructor
    assert not refused.exists()


@pytest.mark.parametrize("command", ["train", "explore"])
def test_a_kwarg_of_the_wrong_kind_is_refused_before_anything_is_written(command, tmp_path, capsys):
    """The name is one the env accepts, so only using the value tells: Hopper multiplies
    its control cost by it on every step."""
    out = tmp_path / "run"
    args = ["--env", "Hopper-v5", "--env-kwargs", "ctrl_cost_weight='abc'"]
    extra = TINY if command == "train" else ["--explorer", "gaussian", "--steps", "100"]
    assert main([command, *args, *extra, "--out", str(out)]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line == (
        f"polyrl {command}: error: env 'Hopper-v5' with env_kwargs {{'ctrl_cost_weight': "
        "'abc'} fails on its first reset and step, TypeError: can't multiply sequence by "
        "non-int of type 'numpy.float32'"
    )
    assert not out.exists()


def test_explore_makes_its_env_with_the_kwargs(tmp_path):
    out = tmp_path / "explore"
    kwargs = ["--env-kwargs", "max_episode_steps=40", "terminate_when_unhealthy=false"]
    args = ["explore", "--env", "polyrl/SparseHopper-v0", *kwargs, "--explorer", "gaussian"]
    assert main([*args, "--steps", "200", "--no-progress", "--out", str(out)]) == 0
    # Episodes of exactly 40 steps: the time limit given, and no fall ends one early.
    starts = np.flatnonzero(np.load(out / "exploration.npz")["episode_start"])
    np.testing.assert_array_equal(starts, [0, 40, 80, 120, 160])
    assert _config(out)["env_kwargs"] == {
        "max_episode_steps": 40,
        "terminate_when_unhealthy": False,
    }


def test_a_config_file_table_and_the_flags_merge_key_by_key(tmp_path):
    path = tmp_path / "run.toml"
    path.write_text(
        'env = "polyrl/SparseHopper-v0"\n[env_kwargs]\nthreshold = 0.5\nframe_skip = 2\n'
    )
    flags = {"loop": {"env_kwargs": {"frame_skip": 3}}}
    config = resolve_config(get_preset("fast"), load_toml(path), flags)
    assert config.loop.env_kwargs == {"threshold": 0.5, "frame_skip": 3}
    assert TrainConfig.from_dict(config.to_dict()) == config  # as a run resumes it
    # A run without kwargs writes the config.json it wrote before they existed.
    assert "env_kwargs" not in resolve_config(get_preset("fast")).to_dict()["loop"]


def test_a_sweep_takes_a_kwargs_table_and_kwargs_as_axes(probe, tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(
        f'[base]\nenv = "{probe}"\n[base.env_kwargs]\nlength = 5\n'
        '[grid]\nexplorer = ["gaussian"]\n"env_kwargs.reward" = [0.25, 0.5]\n'
    )
    runs = expand(load_sweep(path))
    assert [r.name for r in runs] == ["gaussian__reward=0.25", "gaussian__reward=0.5"]
    assert [r.config.loop.env_kwargs for r in runs] == [
        {"length": 5, "reward": 0.25},
        {"length": 5, "reward": 0.5},
    ]
    path.write_text(path.read_text().replace('"env_kwargs.reward"', '"env_kwargs.rewrd"'))
    with pytest.raises(ValueError, match=r"sweep point .*unknown env kwarg 'rewrd'.*'reward'"):
        expand(load_sweep(path))


@pytest.mark.parametrize(
    ("env", "message"),
    [
        ("no_such_module:ProbeConstant-v0", "cannot import module 'no_such_module'"),
        ("json:NoSuchEnv-v0", "unknown env 'NoSuchEnv-v0' after importing 'json'"),
        ("raises_on_import:Env-v0", "importing module 'raises_on_import' raised RuntimeError: no"),
    ],
)
def test_a_module_id_that_registers_nothing_is_refused(env, message, tmp_path, capsys, monkeypatch):
    (tmp_path / "raises_on_import.py").write_text("raise RuntimeError('no')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    out = tmp_path / "never"
    assert main(["train", "--env", env, *TINY, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
