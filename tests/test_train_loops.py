"""The loops on real tasks: where the chain restarts, and every learner and strategy."""

from __future__ import annotations

import numpy as np
import pytest

from polyrl.agents import learner_names
from polyrl.explore import explorer_names
from polyrl.launch import start_run
from polyrl.settings import get_preset, resolve_config
from polyrl.training import RunDirectory

STEP_SIZE = 0.0004  # b0: consecutive actions of one chain are this far apart, at most


def _explore_only(tmp_path, env: str) -> tuple[np.ndarray, list[dict[str, str]]]:
    loop = {
        "env": env, "explorer": "polyrl", "seed": 5, "steps": 600, "exploration_steps": 600,
        "block_size": 200, "learning_starts": 10_000, "log_every": 600, "eval_every": 600,
        "eval_episodes": 1, "eval_max_steps": 10,
    }  # fmt: skip
    config = resolve_config(
        get_preset("fast"), given={"loop": loop, "agent": {"hidden_sizes": (8,)}}
    )
    start_run(config, tmp_path / env, progress=False)
    run = RunDirectory(tmp_path / env)
    return run.read_exploration()["action"], run.read_metrics()


def _jumps(actions: np.ndarray) -> int:
    """Steps where the action moved further than one bond: a chain's new start A_0."""
    return int((np.linalg.norm(np.diff(actions, axis=0), axis=1) > 2 * STEP_SIZE).sum())


def test_a_terminated_episode_restarts_the_chain(tmp_path) -> None:
    # Hopper-v5 falls (terminates) within a few dozen steps of the chain's near-constant
    # actions; after each fall the env resets and a new chain starts at a uniform A_0.
    actions, rows = _explore_only(tmp_path, "Hopper-v5")
    episodes = int(rows[-1]["episode"])
    assert episodes >= 5
    # Every fall but possibly one on the phase's very last step is followed by a restart.
    assert _jumps(actions) in (episodes - 1, episodes)


def test_a_time_limit_truncation_restarts_the_chain_too(tmp_path) -> None:
    # Pendulum-v1 never terminates; its 200-step time limit truncates twice in 600 steps,
    # and each truncation, as every episode end, starts a new chain at a uniform A_0.
    actions, rows = _explore_only(tmp_path, "Pendulum-v1")
    assert int(rows[-1]["episode"]) == 3
    assert _jumps(actions) == 2


def _short_run(tmp_path, agent: str, explorer: str) -> list[dict[str, str]]:
    loop = {
        "env": "Pendulum-v1", "agent": agent, "explorer": explorer, "steps": 400,
        "learning_starts": 100, "exploration_steps": 200, "policy_steps": 200, "block_size": 100,
        "log_every": 200, "eval_every": 400, "eval_episodes": 1, "eval_max_steps": 20,
    }  # fmt: skip
    agent_values = {"hidden_sizes": (8,), "batch_size": 8}
    config = resolve_config(get_preset("fast"), given={"loop": loop, "agent": agent_values})
    start_run(config, tmp_path / f"{agent}-{explorer}", progress=False)
    return RunDirectory(tmp_path / f"{agent}-{explorer}").read_metrics()


# gsde runs only inside SB3's SAC (tests/test_gsde.py).
@pytest.mark.parametrize("explorer", [e for e in explorer_names() if e not in ("polyrl", "gsde")])
def test_every_registered_strategy_trains_through_the_plain_loop(tmp_path, explorer) -> None:
    rows = _short_run(tmp_path, "ddpg", explorer)
    assert [r["phase"] for r in rows] == ["train", "train"]
    assert np.isfinite(float(rows[-1]["critic_loss"])) and rows[-1]["eval_return"]


@pytest.mark.parametrize("agent", [a for a in learner_names() if a != "ddpg"])
def test_other_learners_run_both_loops(tmp_path, agent) -> None:
    plain = _short_run(tmp_path, agent, "gaussian")
    assert np.isfinite(float(plain[-1]["actor_loss"]))
    phases = _short_run(tmp_path, agent, "polyrl")
    assert [r["phase"] for r in phases] == ["explore", "policy"]
    assert phases[0]["actor_loss"] == "nan" and np.isfinite(float(phases[1]["actor_loss"]))


def test_the_loop_is_a_setting_of_its_own(tmp_path) -> None:
    # Algorithm 1's phases with pink noise driving the exploration phase, and the plain
    # loop with the PolyRL chain as its behaviour.
    loop = {
        "env": "Pendulum-v1", "steps": 400, "learning_starts": 100, "exploration_steps": 200,
        "policy_steps": 200, "block_size": 100, "log_every": 200, "eval_every": 400,
        "eval_episodes": 1, "eval_max_steps": 20,
    }  # fmt: skip
    for explorer, algorithm, phases in (
        ("pink", "polyrl-ddpg", ["explore", "policy"]),
        ("polyrl", "off-policy", ["train", "train"]),
    ):
        values = {"loop": {**loop, "explorer": explorer, "algorithm": algorithm}}
        config = resolve_config(get_preset("fast"), given=values)
        assert config.loop.algorithm == algorithm
        start_run(config, tmp_path / algorithm, progress=False)
        assert [r["phase"] for r in RunDirectory(tmp_path / algorithm).read_metrics()] == phases
