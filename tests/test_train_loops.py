"""The loops on real tasks: where the chain restarts, and every learner and strategy."""

from __future__ import annotations

import numpy as np
import pytest

from polyrl.agents import learner_names
from polyrl.explore import explorer_names
from polyrl.training import RunDirectory

STEP_SIZE = 0.0004  # b0: consecutive actions of one chain are this far apart, at most


def _explore_only(tiny_run, tmp_path, env: str) -> tuple[np.ndarray, list[dict[str, str]]]:
    """A tiny run (tests/conftest.py) on ``env`` of 600 steps, all of them exploration."""
    result = tiny_run(
        tmp_path / env, env=env, explorer="polyrl", seed=5, steps=600, exploration_steps=600,
        block_size=200, learning_starts=10_000, log_every=600, eval_every=600,
        eval_max_steps=10, hidden_sizes=(8,),
    )  # fmt: skip
    run = RunDirectory(result.path)
    return run.read_exploration()["action"], run.read_metrics()


def _jumps(actions: np.ndarray) -> int:
    """Steps where the action moved further than one bond: a chain's new start A_0."""
    return int((np.linalg.norm(np.diff(actions, axis=0), axis=1) > 2 * STEP_SIZE).sum())


def test_a_terminated_episode_restarts_the_chain(tmp_path, tiny_run) -> None:
    # Hopper-v5 falls (terminates) within a few dozen steps of the chain's near-constant
    # actions; after each fall the env resets and a new chain starts at a uniform A_0.
    actions, rows = _explore_only(tiny_run, tmp_path, "Hopper-v5")
    episodes = int(rows[-1]["episode"])
    assert episodes >= 5
    # Every fall but possibly one on the phase's very last step is followed by a restart.
    assert _jumps(actions) in (episodes - 1, episodes)


def test_a_time_limit_truncation_restarts_the_chain_too(tmp_path, tiny_run) -> None:
    # Pendulum-v1 never terminates; its 200-step time limit truncates twice in 600 steps,
    # and each truncation, as every episode end, starts a new chain at a uniform A_0.
    actions, rows = _explore_only(tiny_run, tmp_path, "Pendulum-v1")
    assert int(rows[-1]["episode"]) == 3
    assert _jumps(actions) == 2


# Tiny runs (tests/conftest.py) of 400 steps: Algorithm 1 in one cycle of 200 + 200.
SHORT = {
    "exploration_steps": 200, "policy_steps": 200, "block_size": 100, "log_every": 200,
    "eval_max_steps": 20, "hidden_sizes": (8,), "batch_size": 8,
}  # fmt: skip


def _short_run(tiny_run, tmp_path, agent: str, explorer: str) -> list[dict[str, str]]:
    out = tmp_path / f"{agent}-{explorer}"
    return RunDirectory(tiny_run(out, agent=agent, explorer=explorer, **SHORT).path).read_metrics()


# gsde runs only inside SB3's SAC (tests/test_gsde.py); vime acts with its inner strategy
# here, its bonus and BNN in tests/test_vime_off_policy.py.
@pytest.mark.parametrize("explorer", [e for e in explorer_names() if e not in ("polyrl", "gsde")])
def test_every_registered_strategy_trains_through_the_plain_loop(
    tmp_path, tiny_run, explorer
) -> None:
    rows = _short_run(tiny_run, tmp_path, "ddpg", explorer)
    assert [r["phase"] for r in rows] == ["train", "train"]
    assert np.isfinite(float(rows[-1]["critic_loss"])) and rows[-1]["eval_return"]


@pytest.mark.parametrize("agent", [a for a in learner_names() if a != "ddpg"])
def test_other_learners_run_both_loops(tmp_path, tiny_run, agent) -> None:
    plain = _short_run(tiny_run, tmp_path, agent, "gaussian")
    assert np.isfinite(float(plain[-1]["actor_loss"]))
    phases = _short_run(tiny_run, tmp_path, agent, "polyrl")
    assert [r["phase"] for r in phases] == ["explore", "policy"]
    assert phases[0]["actor_loss"] == "nan" and np.isfinite(float(phases[1]["actor_loss"]))


def test_the_loop_is_a_setting_of_its_own(tmp_path, tiny_run) -> None:
    # Algorithm 1's phases with pink noise driving the exploration phase, and the plain
    # loop with the PolyRL chain as its behaviour.
    for explorer, algorithm, phases in (
        ("pink", "polyrl-ddpg", ["explore", "policy"]),
        ("polyrl", "off-policy", ["train", "train"]),
    ):
        out = tmp_path / algorithm
        tiny_run(out, explorer=explorer, algorithm=algorithm, **SHORT)
        run = RunDirectory(out)
        assert run.read_config()["loop"]["algorithm"] == algorithm
        assert [r["phase"] for r in run.read_metrics()] == phases
