"""The loops learn: DDPG with Gaussian noise, and Algorithm 1 through both its phases.

Pendulum-v1 (200-step episodes, return in about [-1800, 0]): an untrained actor scores
about -1200 to -1700; a policy that swings the pendulum up and holds it scores about -150
to -250 from most starts.
"""

from __future__ import annotations

import json

import jax
import numpy as np
import pytest

from polyrl.agents import get_learner
from polyrl.envs.making import make_env
from polyrl.settings import get_preset, resolve_config
from polyrl.training import RunDirectory, checkpoint, state_decoding
from polyrl.training.environment import agent_spec
from polyrl.training.seeding import Streams

SMALL_NETWORKS = {"hidden_sizes": (64, 64), "batch_size": 64}
# A tiny run's settings (tests/conftest.py) grown for learning: 5 full evaluation episodes.
PENDULUM = {
    "eval_episodes": 5, "eval_max_steps": 200, "log_every": 500, "learning_starts": 1000,
    "train_every": 50, "buffer_size": 20_000, "exploration_buffer_size": 20_000,
    "checkpoint_every": 100_000, **SMALL_NETWORKS,
}  # fmt: skip


def _run(tiny_run, out, **loop) -> list[dict[str, str]]:
    """A run of ``PENDULUM`` with ``loop`` over it into ``out``; its metrics rows."""
    return RunDirectory(tiny_run(out, **{**PENDULUM, **loop}).path).read_metrics()


@pytest.mark.slow
def test_ddpg_with_gaussian_noise_learns_pendulum(tmp_path, tiny_run) -> None:
    # Seed 0 reaches about -190 by 8000 steps here (seeds 1 and 2 by 10000-12000). The
    # threshold of -400 leaves room for numerical differences between machines while
    # lying far above anything an untrained actor scores.
    rows = _run(
        tiny_run, tmp_path / "run", explorer="gaussian", seed=0, steps=10_000, eval_every=2000
    )
    evals = [float(r["eval_return"]) for r in rows if r["eval_return"]]
    assert len(evals) == 5
    assert evals[0] < -900  # before learning
    assert max(evals) > -400


@pytest.mark.slow
def test_polyrl_ddpg_trains_its_critic_in_exploration_then_runs_ddpg(tmp_path, tiny_run) -> None:
    rows = _run(
        tiny_run, tmp_path / "run", explorer="polyrl", seed=0, steps=6000, exploration_steps=5000,
        policy_steps=1000, block_size=500, learning_starts=500, eval_every=6000,
    )  # fmt: skip
    explore = [r for r in rows if r["phase"] == "explore" and r["critic_loss"]]
    ddpg = [r for r in rows if r["phase"] == "policy"]
    assert [int(r["env_step"]) for r in ddpg] == [5500, 6000]
    assert all(r["actor_loss"] == "nan" for r in explore)  # the critic alone learns
    assert np.isfinite(float(ddpg[-1]["actor_loss"]))
    # The first trained block's mean loss includes fitting a random critic; the next
    # blocks' are 9-16x lower at seeds 0-3 (it creeps up again as Q's scale grows towards
    # the discounted return, and each 200-step episode restarts the chain at a new A_0).
    # Falling below a quarter, at least twice the margin of every seed measured, is the
    # stated tolerance.
    losses = [float(r["critic_loss"]) for r in explore]
    assert len(losses) == 9
    assert min(losses[1:]) < 0.25 * losses[0]


def test_exploration_phase_changes_the_critic_and_never_the_actor(tmp_path, tiny_run) -> None:
    _run(
        tiny_run, tmp_path / "run", explorer="polyrl", seed=2, steps=1000, exploration_steps=1000,
        block_size=250, learning_starts=250, eval_every=1000, eval_episodes=1,
    )  # fmt: skip
    with np.load(tmp_path / "run" / "checkpoint.npz", allow_pickle=False) as data:
        arrays = {name: data[name] for name in data.files}
    saved = json.loads(arrays.pop(checkpoint.META).tobytes())["state"]
    env = make_env("Pendulum-v1")
    config = resolve_config(get_preset("fast"), given={"agent": SMALL_NETWORKS})
    initial = get_learner("ddpg").init(
        Streams(2).jax_key("networks"), agent_spec(env), config.agent
    )
    # The saved learner alone, restored into a fresh one (which it leaves as it is).
    trained = state_decoding.decode(saved["items"]["run"]["items"]["learner"], arrays, initial)
    same = jax.tree.map(np.array_equal, initial.actor_params, trained.actor_params)
    assert all(jax.tree.leaves(same))
    moved = jax.tree.map(np.array_equal, initial.critic_params, trained.critic_params)
    assert not any(jax.tree.leaves(moved))
    assert int(trained.updates) == 750  # blocks 2-4 of 250, one update per step
