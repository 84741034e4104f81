"""Every value of the paper preset has a source (the paper's text, the authors' code or
ours), and ``polyrl train --print-config`` shows it beside the value."""

from __future__ import annotations

import pytest

from polyrl.cli.main import main
from polyrl.settings import get_preset, load_toml, resolve_config
from polyrl.settings.presets import (
    AUTHORS_CODE,
    OURS,
    PAPER,
    PAPER_SOURCES,
    PAPER_TEXT,
    SOURCE_KINDS,
    Sourced,
)


def _leaves(values: dict, prefix: str = "") -> set[str]:
    keys: set[str] = set()
    for key, value in values.items():
        if isinstance(value, dict):
            keys |= _leaves(value, f"{prefix}{key}.")
        else:
            keys.add(f"{prefix}{key}")
    return keys


def test_every_paper_setting_has_a_source_and_a_note():
    assert set(PAPER_SOURCES) == _leaves(PAPER)
    for key, sourced in PAPER_SOURCES.items():
        assert sourced.source in SOURCE_KINDS, key
        assert sourced.note.strip(), key
    assert all(PAPER_SOURCES[k].value is not None for k in PAPER_SOURCES)


def test_the_paper_text_wins_where_the_code_contradicts_it_and_the_code_fills_its_silences():
    kinds = {key: sourced.source for key, sourced in PAPER_SOURCES.items()}
    text = ["loop.exploration_steps", "loop.policy_steps", "loop.block_size",
            "loop.buffer_size", "loop.exploration_buffer_size", "loop.learning_starts",
            "agent.batch_size", "agent.actor_lr", "agent.critic_lr", "agent.gamma",
            "explorer.polyrl.persistence_length", "explorer.polyrl.step_size",
            "explorer.polyrl.boundary"]  # fmt: skip
    code = ["agent.hidden_sizes", "agent.tau", "agent.reward_scale",
            "explorer.polyrl.angle_std", "explorer.polyrl.calibrate"]  # fmt: skip
    assert all(kinds[k] == PAPER_TEXT for k in text)
    assert all(kinds[k] == AUTHORS_CODE for k in code)
    assert kinds["loop.steps"] == OURS and kinds["explorer.gaussian.sigma"] == OURS
    # The text's 1e-3 for the actor, against the code's 1e-4; the text's restart at the
    # wall, against the code's clipping; the text's one 10^6 pool, against a fresh one.
    assert PAPER["agent"]["actor_lr"] == 1e-3 and "1e-4" in PAPER_SOURCES["agent.actor_lr"].note
    assert PAPER["explorer"]["polyrl"]["boundary"] == "restart"
    assert "clips" in PAPER_SOURCES["explorer.polyrl.boundary"].note
    assert "fresh pool" in PAPER_SOURCES["loop.exploration_buffer_size"].note
    assert PAPER["agent"]["hidden_sizes"] == (32, 32)
    assert PAPER["agent"]["reward_scale"] == 0.01
    assert PAPER["explorer"]["polyrl"]["angle_std"] == 0.1


def test_a_source_is_one_of_the_three_and_says_why():
    with pytest.raises(ValueError, match="source"):
        Sourced(1, "folklore", "why not")
    with pytest.raises(ValueError, match="note"):
        Sourced(1, OURS, "")


def _print_config(capsys, *argv: str) -> str:
    assert main(["train", *argv, "--print-config"]) == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("explorer", ["polyrl", "gaussian"])
def test_print_config_shows_each_paper_setting_with_its_source(capsys, explorer):
    out = _print_config(capsys, "--preset", "paper", "--env", "Pendulum-v1", "--explorer", explorer)
    lines = out.splitlines()
    shown = 0
    for key, sourced in PAPER_SOURCES.items():
        _, *strategy, name = key.split(".")
        if strategy and strategy[0] != explorer:
            continue
        comment = f"  # {sourced.source}: {sourced.note}"
        assert any(line.startswith(f"{name} = ") and line.endswith(comment) for line in lines), key
        shown += 1
    assert shown >= len(PAPER["loop"]) + len(PAPER["agent"]) + 1
    assert 'env = "Pendulum-v1"  # command line' in lines
    assert "random_steps = 0  # default" in lines


def test_print_config_of_another_preset_names_the_preset(capsys):
    out = _print_config(capsys, "--preset", "fast", "--env", "Pendulum-v1", "--batch-size", "64")
    lines = out.splitlines()
    assert "hidden_sizes = [256, 256]  # preset fast" in lines
    assert "batch_size = 64  # command line" in lines
    # As in its config.json, an unscaled reward_scale is left out.
    assert not any(line.startswith("reward_scale") for line in lines)
    assert not any(f"# {kind}:" in out for kind in SOURCE_KINDS)


def test_print_config_reads_back_as_the_same_run(capsys, tmp_path):
    out = _print_config(capsys, "--preset", "paper", "--env", "Pendulum-v1", "--seed", "3")
    path = tmp_path / "printed.toml"
    path.write_text(out)
    given = {"loop": {"env": "Pendulum-v1", "seed": 3}}
    assert resolve_config(get_preset("paper"), load_toml(path)) == resolve_config(
        get_preset("paper"), given=given
    )
    again = _print_config(capsys, "--preset", "paper", "--config", str(path))
    assert again.splitlines()[4] == 'env = "Pendulum-v1"  # config file'
