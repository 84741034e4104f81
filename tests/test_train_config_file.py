"""A config file chooses its learner and strategy in their own tables (``name``), beside
their settings; the old top-level form still reads, and so do sweep ``[base]`` tables."""

from __future__ import annotations

import json
import re
from dataclasses import asdict
from pathlib import Path

import pytest

from polyrl.cli.main import main
from polyrl.experiments.grid import expand
from polyrl.experiments.sweep_file import load_sweep
from polyrl.settings import get_preset, load_toml, resolve_config

README = Path(__file__).resolve().parents[1] / "README.md"
TABLES = """
env = "Pendulum-v1"
steps = 300
[agent]
name = "td3"
actor_lr = 0.002
[explorer]
name = "gaussian"
sigma = 0.3
"""
# The form older files use: the names at the top level, so without the tables (TOML
# cannot hold both a key "agent" and a table [agent]).
TOP_LEVEL = """
env = "Pendulum-v1"
steps = 300
agent = "td3"
explorer = "gaussian"
"""


def _resolved(tmp_path: Path, text: str):
    path = tmp_path / "run.toml"
    path.write_text(text)
    return resolve_config(get_preset("fast"), load_toml(path))


def test_the_tables_name_the_learner_and_the_strategy(tmp_path) -> None:
    config = _resolved(tmp_path, TABLES)
    assert (config.loop.agent, config.loop.explorer) == ("td3", "gaussian")
    assert config.agent.actor_lr == 0.002 and asdict(config.explorer) == {"sigma": 0.3}


def test_names_at_the_top_level_still_read(tmp_path) -> None:
    old = _resolved(tmp_path, TOP_LEVEL)
    assert (old.loop.agent, old.loop.explorer) == ("td3", "gaussian")
    # The same settings in the new form make the same run.
    new = TABLES.replace("actor_lr = 0.002\n", "").replace("sigma = 0.3\n", "")
    assert old.to_dict() == _resolved(tmp_path, new).to_dict()


def test_inline_tables_name_them_too(tmp_path) -> None:
    text = 'agent = { name = "sac" }\nexplorer = { name = "ou", theta = 0.2 }\n'
    config = _resolved(tmp_path, text)
    assert (config.loop.agent, config.loop.explorer) == ("sac", "ou")
    assert config.explorer.theta == 0.2


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[explorer]\nname = 3\n", "[explorer] name must be a explorer name (a string), got 3"),
        ('[explorer]\nname = "gausian"\n', "unknown explorer 'gausian'; did you mean 'gaussian'"),
        ('[agent]\nname = "td3"\nnmae = 1\n', "unknown [agent] key 'nmae'; did you mean 'name'"),
        (
            "[explorer.gaussian]\nsgima = 0.4\n",
            "unknown [explorer.gaussian] key 'sgima'; did you mean 'sigma'",
        ),
    ],
)
def test_a_bad_name_is_refused_in_one_line(tmp_path, capsys, text, message) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["train", "--config", str(path), "--out", str(out)]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert message in line
    assert not out.exists()


def test_a_sweep_base_names_its_strategy_in_its_table(tmp_path) -> None:
    path = tmp_path / "sweep.toml"
    path.write_text(
        '[base]\nenv = "Pendulum-v1"\nsteps = 300\n[base.agent]\nname = "td3"\n'
        '[base.explorer]\nname = "gaussian"\nsigma = 0.3\n[grid]\nseed = [0, 1]\n'
    )
    runs = expand(load_sweep(path))
    assert [r.name for r in runs] == ["seed=0", "seed=1"]
    for run in runs:
        assert (run.config.loop.agent, run.config.loop.explorer) == ("td3", "gaussian")
        assert asdict(run.config.explorer) == {"sigma": 0.3}


# Each strategy's own values, under its name, in one file.
PER_STRATEGY = """
env = "Pendulum-v1"
steps = 300
[explorer.gaussian]
sigma = 0.4
[explorer.ou]
sigma = 0.6
[explorer.warmup.params.polyrl-2021]
angle_mean = 0.07
"""


def test_a_strategys_own_table_applies_to_it_alone(tmp_path) -> None:
    path = tmp_path / "run.toml"
    path.write_text(PER_STRATEGY)
    values = load_toml(path)

    def resolved(explorer: str, **cli: object):
        given = {"loop": {"explorer": explorer}, "explorer": cli}
        return resolve_config(get_preset("fast"), values, given).explorer

    assert (resolved("gaussian").sigma, resolved("ou").sigma) == (0.4, 0.6)
    pink_default = resolve_config(get_preset("fast"), {"loop": {"explorer": "pink"}}).explorer
    assert resolved("pink") == pink_default  # no table of its own: the others' do not apply
    assert resolved("ou", sigma=0.9).sigma == 0.9  # the command line is the layer above
    # A warm-up keeps its own strategy's table of parameters, and only that one.
    assert resolved("warmup", strategy="polyrl-2021").params == {"angle_mean": 0.07}
    assert resolved("warmup", strategy="uniform").params == {}


def test_a_sweep_gives_each_strategy_of_its_grid_its_own_value(tmp_path) -> None:
    path = tmp_path / "sweep.toml"
    path.write_text(
        '[base]\nenv = "Pendulum-v1"\nsteps = 300\n'
        "[base.explorer.gaussian]\nsigma = 0.4\n[base.explorer.pink]\nsigma = 0.3\n"
        '[grid]\nexplorer = ["gaussian", "pink", "ou"]\n'
    )
    sigma = {r.config.loop.explorer: r.config.explorer.sigma for r in expand(load_sweep(path))}
    ou_default = resolve_config(get_preset("fast"), {"loop": {"explorer": "ou"}}).explorer
    assert sigma == {"gaussian": 0.4, "pink": 0.3, "ou": ou_default.sigma}


def test_the_readme_example_config_file_trains(tmp_path, capsys) -> None:
    section = README.read_text().split("A config file", 1)[1]
    example = re.search(r"```toml\n(.*?)```", section, re.S).group(1)
    path = tmp_path / "hopper.toml"
    path.write_text(example)
    out = tmp_path / "run"
    # The file's own settings, with its budget and networks cut down by flags.
    tiny = [
        "--steps", "300", "--exploration-steps", "100", "--policy-steps", "100",
        "--block-size", "50", "--learning-starts", "50", "--hidden-sizes", "16,16",
        "--eval-every", "300", "--eval-episodes", "1", "--eval-max-steps", "20",
        "--log-every", "100", "--no-progress",
    ]  # fmt: skip
    assert main(["train", "--config", str(path), *tiny, "--out", str(out)]) == 0
    config = json.loads((out / "config.json").read_text())["config"]
    assert config["loop"]["env"] == "Hopper-v5"
    assert (config["loop"]["agent"], config["loop"]["explorer"]) == ("td3", "polyrl")
    assert config["agent"]["policy_delay"] == 2 and config["agent"]["actor_lr"] == 0.0003
    assert config["explorer"]["persistence_length"] == 0.04
