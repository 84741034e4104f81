"""reward_scale: the learner's factor on the reward in the critic's target (the authors'
PolyRL-DDPG ran rllab's DDPG at scale_reward = 0.01).

A learner at reward_scale c trains as an unscaled learner on rewards multiplied by c.
With c = 0.5 the scaled rewards themselves are bitwise equal (multiplying by a power of
two is exact in float32 and float64 alike, away from the subnormals), but the trained
parameters agree to float32 rounding only, not bitwise: the two targets are different
XLA graphs (c r + γ (1 - d) Q' against r' + γ (1 - d) Q'), which XLA may fuse into
multiply-adds differently, and a 1-ulp difference of the target then spreads through
the Adam steps (measured: 1e-10 absolute on SAC's temperature after 5 updates, 4e-7 on
DDPG's actions after 600 env steps). So they are compared at a tolerance far below any
difference a wrong scale would make (a factor of 2 on every reward).
"""

from __future__ import annotations

import json

import gymnasium
import jax
import numpy as np
import pytest

import polyrl
from polyrl import agents
from polyrl.agents.base import AgentSpec, Batch
from polyrl.settings import get_preset, resolve_config
from polyrl.training import RunDirectory

SCALE = 0.5
SPEC = AgentSpec(obs_dim=4, action_dim=2, action_low=(-1.0, -1.0), action_high=(1.0, 1.0))
SMALL = {"hidden_sizes": (16, 16), "batch_size": 16}


class HalfReward(gymnasium.RewardWrapper):
    """The task's reward times SCALE (a wrapper a run names as ``module:Class``)."""

    def reward(self, reward):
        return SCALE * reward


def _batch(seed: int, reward_factor: float = 1.0) -> Batch:
    rng = np.random.default_rng(seed)
    return Batch(
        obs=rng.normal(size=(16, 4)).astype(np.float32),
        action=rng.uniform(-1, 1, size=(16, 2)).astype(np.float32),
        reward=(rng.normal(size=16).astype(np.float32) * np.float32(reward_factor)),
        next_obs=rng.normal(size=(16, 4)).astype(np.float32),
        terminated=(rng.uniform(size=16) < 0.2).astype(np.float32),
    )


def _assert_trees_close(a, b):
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=1e-4, atol=1e-6)


# DDPG's updates, full and critic-only, are checked by the run below.
@pytest.mark.parametrize("name", ["td3", "sac"])
def test_scaled_learner_trains_as_the_unscaled_one_on_scaled_rewards(name):
    learner = agents.get_learner(name)
    scaled = learner.init(
        jax.random.key(1), SPEC, agents.config_for(name, reward_scale=SCALE, **SMALL)
    )
    plain = learner.init(jax.random.key(1), SPEC, agents.config_for(name, **SMALL))
    for seed in range(5):
        scaled, _ = learner.update(scaled, _batch(seed))
        plain, _ = learner.update(plain, _batch(seed, reward_factor=SCALE))
    _assert_trees_close(scaled.replace(config=plain.config), plain)
    # A wrong scale is far outside that tolerance: the unscaled learner on the raw rewards.
    raw = learner.init(jax.random.key(1), SPEC, agents.config_for(name, **SMALL))
    for seed in range(5):
        raw, _ = learner.update(raw, _batch(seed))
    with pytest.raises(AssertionError):
        _assert_trees_close(raw.critic_params, plain.critic_params)


def test_reward_scale_is_refused_outside_its_bounds():
    for bad in (0.0, -1.0, float("inf"), float("nan")):
        with pytest.raises(ValueError, match="reward_scale"):
            agents.config_for("ddpg", reward_scale=bad)


def _run(tmp_path, name, **settings):
    out = tmp_path / name
    polyrl.train(
        "Pendulum-v1", out=out, preset="fast", agent="ddpg", explorer="polyrl", steps=600,
        learning_starts=100, exploration_steps=200, policy_steps=100, train_every=50,
        eval_every=600, eval_episodes=1, eval_max_steps=50, log_every=100,
        checkpoint_every=600, hidden_sizes=(16, 16), batch_size=16, progress=False,
        **settings,
    )  # fmt: skip
    return out


def test_a_run_at_reward_scale_c_learns_as_one_on_a_task_whose_reward_is_c_times(tmp_path):
    # PolyRL-DDPG (Algorithm 1): critic-only updates while the chain explores, then full
    # DDPG updates in the policy phase; three cycles of 300 steps.
    scaled = _run(tmp_path, "scaled", reward_scale=SCALE)
    wrapped = _run(tmp_path, "wrapped", wrappers=[{"name": f"{__name__}:HalfReward"}])
    one, other = polyrl.load(scaled), polyrl.load(wrapped)
    obs = np.random.default_rng(0).normal(size=(64, 3)).astype(np.float32)
    np.testing.assert_allclose(one.act(obs), other.act(obs), rtol=1e-4, atol=1e-5)
    # The learner's view is the same: its losses and update counts, row by row. The returns
    # logged are the env's own, so the wrapped task's are half the scaled run's.
    rows = {r: RunDirectory(r).read_metrics() for r in (scaled, wrapped)}
    compared = 0
    for a, b in zip(rows[scaled], rows[wrapped], strict=True):
        assert a["env_step"] == b["env_step"]
        for column in ("critic_loss", "actor_loss", "actor_updates", "critic_updates"):
            if a.get(column) not in (None, "", "nan"):
                np.testing.assert_allclose(float(a[column]), float(b[column]), rtol=1e-4)
                compared += 1
    assert compared > 0
    config = json.loads((scaled / "config.json").read_text())["config"]
    assert config["agent"]["reward_scale"] == SCALE


def test_an_unscaled_run_writes_the_config_json_of_before():
    config = resolve_config(get_preset("fast"), given={"loop": {"env": "Pendulum-v1"}})
    assert config.agent.reward_scale == 1.0
    written = config.to_dict()
    # The agent part of a fast DDPG run's config.json, as it was before reward_scale.
    assert written["agent"] == {
        "hidden_sizes": [256, 256],
        "actor_lr": 0.001,
        "critic_lr": 0.001,
        "gamma": 0.99,
        "tau": 0.005,
        "batch_size": 128,
    }
    assert type(config).from_dict(written) == config  # and it reads back as the same run


@pytest.mark.parametrize("agent", ["sb3-ddpg", "sb3-td3", "sb3-sac", "sb3-trpo"])
def test_sb3_learners_refuse_a_given_reward_scale_and_list_the_presets_as_not_applied(agent):
    from polyrl.settings.learners import declaration

    explorer = "none" if agent in ("sb3-sac", "sb3-trpo") else "gaussian"
    loop = {"env": "Pendulum-v1", "agent": agent, "explorer": explorer}
    with pytest.raises(ValueError, match=r"cannot take these settings.*reward_scale"):
        resolve_config(get_preset("fast"), given={"loop": loop, "agent": {"reward_scale": 0.5}})
    written = resolve_config(get_preset("paper"), given={"loop": loop}).to_dict()
    lines = declaration(agent).not_applied(written)
    assert [line for line in lines if line.startswith("reward_scale")] == [
        "reward_scale = 0.01: SB3 learns from the env's reward as it is (polyrl does not wrap it)"
    ]
    unscaled = resolve_config(get_preset("fast"), given={"loop": loop}).to_dict()
    assert not any(
        line.startswith("reward_scale") for line in declaration(agent).not_applied(unscaled)
    )
