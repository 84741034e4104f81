"""Training configuration: presets, precedence, TOML files and validation."""

from __future__ import annotations

import math
from dataclasses import asdict

import pytest

from polyrl.settings import LoopConfig, TrainConfig, get_preset, load_toml, resolve_config


def test_paper_preset_holds_every_number_of_the_paper() -> None:
    config = resolve_config(get_preset("paper"))
    loop, agent, chain = config.loop, config.agent, config.explorer
    assert (loop.exploration_steps, loop.policy_steps, loop.block_size) == (20_000, 1_000, 1_000)
    assert loop.buffer_size == loop.exploration_buffer_size == 1_000_000
    assert loop.learning_starts == 10_000
    assert loop.eval_max_steps == 1_000
    assert (agent.batch_size, agent.actor_lr, agent.critic_lr) == (32, 1e-3, 1e-3)
    assert agent.gamma == 0.99
    assert (chain.persistence_length, chain.step_size) == (0.08, 0.0004)
    assert (chain.calibrate, chain.boundary) == (False, "restart")
    # Where the paper is silent, the authors' code: (32, 32) networks, τ = 0.001, rewards
    # scaled by 0.01 (rllab's DDPG) and σ = 0.1 rad of the bond angle.
    assert agent.hidden_sizes == (32, 32) and agent.tau == 0.001
    assert agent.reward_scale == 0.01
    assert chain.angle_std == 0.1


def test_polyrl_and_fast_presets_keep_their_values_of_before_paper_followed_the_code() -> None:
    polyrl = resolve_config(get_preset("polyrl"))
    assert polyrl.agent.hidden_sizes == (400, 300) and polyrl.agent.tau == 0.001
    assert (polyrl.agent.batch_size, polyrl.agent.actor_lr) == (32, 1e-3)
    assert polyrl.agent.reward_scale == 1.0 and polyrl.explorer.angle_std == 0.05
    fast = resolve_config(get_preset("fast"))
    assert fast.agent.hidden_sizes == (256, 256) and fast.agent.tau == 0.005
    assert fast.agent.batch_size == 128
    assert fast.agent.reward_scale == 1.0 and fast.explorer.angle_std == 0.05
    # Their loops are the paper's, fast's shortened.
    assert asdict(polyrl.loop) == asdict(resolve_config(get_preset("paper")).loop)
    assert (fast.loop.steps, fast.loop.exploration_steps, fast.loop.policy_steps) == (
        100_000,
        2_000,
        3_000,
    )


def test_preset_is_overridden_by_file_which_is_overridden_by_command_line(tmp_path) -> None:
    path = tmp_path / "run.toml"
    path.write_text("steps = 5000\nseed = 3\n[agent]\nactor_lr = 0.002\ncritic_lr = 0.004\n")
    config = resolve_config(
        get_preset("fast"), load_toml(path), {"loop": {"seed": 7}, "agent": {"critic_lr": 0.1}}
    )
    assert config.loop.steps == 5000  # file over preset
    assert config.loop.seed == 7  # command line over file
    assert config.agent.actor_lr == 0.002
    assert config.agent.critic_lr == 0.1
    assert config.loop.train_every == get_preset("fast")["loop"]["train_every"]  # preset kept


def test_preset_explorer_values_apply_per_strategy() -> None:
    gaussian = resolve_config(get_preset("paper"), given={"loop": {"explorer": "gaussian"}})
    assert asdict(gaussian.explorer) == {"sigma": 0.1}
    ou = resolve_config(get_preset("paper"), given={"loop": {"explorer": "ou"}})
    assert "persistence_length" not in asdict(ou.explorer)


def test_config_round_trips_through_its_dict() -> None:
    config = resolve_config(get_preset("fast"), given={"loop": {"agent": "td3"}})
    assert TrainConfig.from_dict(config.to_dict()) == config


def test_malformed_toml_reports_line_and_column(tmp_path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("steps = 100\nseed = = 3\n")
    with pytest.raises(ValueError, match=r"not valid TOML.*line 2, column"):
        load_toml(path)


def test_unknown_toml_key_names_the_closest_valid_key(tmp_path) -> None:
    path = tmp_path / "typo.toml"
    path.write_text("stepz = 100\n")
    with pytest.raises(ValueError, match=r"unknown key 'stepz'; did you mean 'steps'"):
        load_toml(path)
    path.write_text("[agent]\nactor_lrr = 0.1\n")
    with pytest.raises(ValueError, match=r"'actor_lrr'; did you mean 'actor_lr'"):
        load_toml(path)
    path.write_text("actor_lr = 0.1\n")
    with pytest.raises(ValueError, match=r"'actor_lr' belongs in the \[agent\] table"):
        load_toml(path)


@pytest.mark.parametrize(
    ("section", "key", "value", "message"),
    [
        ("loop", "steps", 0, "steps must be an integer >= 1"),
        ("loop", "buffer_size", -5, "buffer_size must be an integer >= 1"),
        ("loop", "exploration_steps", 0, "exploration_steps must be an integer >= 1"),
        ("loop", "policy_noise", math.nan, "policy_noise must be finite"),
        ("loop", "eval_episodes", 2.5, "eval_episodes must be an integer"),
        ("agent", "actor_lr", 0.0, "actor_lr must be > 0"),
        ("agent", "critic_lr", math.nan, "critic_lr must be finite"),
        ("agent", "batch_size", 0, "batch_size must be an integer >= 1"),
        ("agent", "hidden_sizes", (0, 64), r"hidden_sizes\[0\] must be an integer >= 1"),
        ("explorer", "persistence_length", -1.0, "persistence_length must be > 0"),
        ("explorer", "step_size", math.nan, "step_size must be finite"),
    ],
)
def test_invalid_hyperparameters_are_refused_with_their_range(section, key, value, message):
    with pytest.raises(ValueError, match=message):
        resolve_config(get_preset("fast"), given={section: {key: value}})


def test_a_block_larger_than_its_buffer_is_refused() -> None:
    with pytest.raises(ValueError, match=r"train_every must be <= buffer_size \(10\)"):
        LoopConfig(buffer_size=10, train_every=11)


def test_unknown_names_suggest_the_closest_ones() -> None:
    with pytest.raises(ValueError, match=r"unknown agent 'ddgp'; did you mean 'ddpg'"):
        resolve_config(get_preset("fast"), given={"loop": {"agent": "ddgp"}})
    with pytest.raises(ValueError, match=r"unknown explorer 'gausian'; did you mean 'gaussian'"):
        resolve_config(get_preset("fast"), given={"loop": {"explorer": "gausian"}})
    # A setting of another learner or strategy is refused, not ignored.
    with pytest.raises(ValueError, match="policy_delay"):
        resolve_config(get_preset("fast"), given={"agent": {"policy_delay": 2}})
    with pytest.raises(ValueError, match="parameter of explorer 'polyrl'"):
        resolve_config(get_preset("fast"), given={"explorer": {"sigma": 0.2}})


def test_settings_renamed_since_runs_were_written_are_read_under_their_new_names(tmp_path):
    old = tmp_path / "old.toml"
    old.write_text("ddpg_steps = 500\nddpg_noise = 0.2\n")
    config = resolve_config(get_preset("fast"), load_toml(old))
    assert (config.loop.policy_steps, config.loop.policy_noise) == (500, 0.2)
    # A config.json written by an earlier version reads the same way.
    assert TrainConfig.from_dict({"loop": {"ddpg_steps": 7}}).loop.policy_steps == 7
