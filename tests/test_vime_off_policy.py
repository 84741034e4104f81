"""VIME's bonus on polyrl's own off-policy learners (polyrl.training.vime_bonus): η = 0 is
the inner strategy's run bit for bit, η > 0 trains on r + η·bonus with the extrinsic
reward and the bonus kept apart in the replay buffer, the bonus's columns are filled, and
what cannot run it is refused naming the value.

Real Pendulum-v1 runs through ``polyrl.train``: 600 steps (three 200-step episodes),
blocks of 25, a BNN of 8 units and 2 weight samples trained for 20 Adam steps every 200
env steps once the buffer holds 100 transitions (so at steps 200, 400 and 600).
"""

from __future__ import annotations

import math

import jax
import numpy as np
import pytest

import polyrl
from polyrl.agents.vime import VimeParams
from polyrl.cli.main import main
from polyrl.envs.making import make_env
from polyrl.explore.noise import GaussianNoise, NoExploration
from polyrl.replay import sample
from polyrl.settings import PRESETS
from polyrl.settings.resolve import resolve_config
from polyrl.training import off_policy
from polyrl.training.environment import agent_spec
from polyrl.training.idle import idle_reasons
from polyrl.training.jax_run import restore_run
from polyrl.training.run_dir import TIMING_COLUMNS, RunDirectory
from polyrl.training.seeding import Streams

STEPS = 600
TINY = {
    "hidden_units": 8, "weight_samples": 2, "updates_per_batch": 20, "min_pool_size": 100,
    "minibatch_size": 8, "model_every": 200,
}  # fmt: skip
COMMON = {
    "agent": "ddpg", "preset": "fast", "steps": STEPS, "seed": 5, "learning_starts": 100,
    "train_every": 25, "hidden_sizes": (32, 32), "batch_size": 32, "eval_every": 300,
    "eval_episodes": 1, "eval_max_steps": 50, "log_every": 100, "checkpoint_every": 200,
    "progress": False,
}  # fmt: skip
LOOP = {"agent": "ddpg", "explorer": "vime", "env": "Pendulum-v1", "steps": STEPS,
        "learning_starts": 100}  # fmt: skip
BONUS_COLUMNS = ("bonus_mean", "bonus_normalizer", "model_loss", "bonus_seconds", "reward_mean")
ETA = 0.5


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """DDPG with Gaussian noise (σ 0.1), and DDPG with VIME around the same noise at η = 0
    and at η = 0.5, one seed."""
    root = tmp_path_factory.mktemp("vime-off-policy")
    polyrl.train("Pendulum-v1", out=root / "plain", explorer="gaussian", sigma=0.1, **COMMON)
    noise = {"noise": "gaussian", "noise_params": {"sigma": 0.1}}
    for name, eta in (("zero", 0.0), ("bonus", ETA)):
        polyrl.train(
            "Pendulum-v1", out=root / name, explorer="vime", eta=eta, **noise, **TINY, **COMMON
        )
    return {name: root / name for name in ("plain", "zero", "bonus")}


def _rows(out, skip=()) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if k not in skip} for r in RunDirectory(out).read_metrics()]


def _leaves(out) -> list[np.ndarray]:
    return [np.asarray(x) for x in jax.tree.leaves(restore_run(out).run.learner)]


def test_eta_zero_is_the_inner_strategys_run_bit_for_bit(runs):
    skip = {*TIMING_COLUMNS, *BONUS_COLUMNS, "model_updates"}
    plain, zero = _rows(runs["plain"], skip), _rows(runs["zero"], skip)
    assert len(plain) == STEPS // 100 and plain == zero  # returns, losses, counts: all
    a, b = _leaves(runs["plain"]), _leaves(runs["zero"])
    assert len(a) == len(b)
    assert all(x.dtype == y.dtype and np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    # VIME did run: its BNN trained three times and its bonus, η·IG = 0, was computed.
    last = RunDirectory(runs["zero"]).read_metrics()[-1]
    assert int(last["model_updates"]) == 3 * TINY["updates_per_batch"]
    assert float(last["bonus_mean"]) == 0.0 and float(last["bonus_normalizer"]) > 0


def test_the_report_gives_the_bonus_per_step_beside_the_accounting(runs, tmp_path):
    import csv

    out = tmp_path / "report"
    assert main(["report", str(runs["bonus"]), str(runs["plain"]), "--out", str(out)]) == 0
    table = {r["method"]: r for r in csv.DictReader((out / "Pendulum-v1_accounting.csv").open())}
    rows = RunDirectory(runs["bonus"]).read_metrics()
    bonus = np.mean([float(r["bonus_mean"]) for r in rows if r["bonus_mean"]])
    (vime,) = (r for m, r in table.items() if m.startswith("vime"))
    assert float(vime["bonus_mean"]) == pytest.approx(bonus)
    # Pendulum's rewards are negative, so a share of their sum with the bonus says
    # nothing: none is given (bonus_figures' docstring); the noise alone has no bonus.
    assert vime["bonus_share"] == "" and table["gaussian + ddpg"]["bonus_mean"] == ""


def test_the_bonus_share_is_of_the_reward_learned_from_weighing_every_row_alike():
    from polyrl.reporting.run_records import bonus_figures

    rows = [
        {"bonus_mean": "", "reward_mean": ""},  # before the model trained: no bonus
        {"bonus_mean": "0.1", "reward_mean": "0.0"},
        {"bonus_mean": "0.3", "reward_mean": "0.6"},
    ]
    mean, share = bonus_figures(rows)
    assert mean == pytest.approx(0.2) and share == pytest.approx(0.4 / 1.0)
    assert bonus_figures([{"bonus_mean": "", "reward_mean": ""}]) == (None, None)
    assert bonus_figures([{"bonus_mean": "0.5", "reward_mean": "-2"}])[1] is None


def test_eta_above_zero_changes_what_the_learner_trains_on(runs):
    zero, bonus = _rows(runs["zero"]), _rows(runs["bonus"])
    # Identical until the first bonus enters the buffer (the blocks after step 200).
    assert zero[:2] == [{**r, "sps": zero[i]["sps"], "wall_time": zero[i]["wall_time"],
                         "bonus_seconds": zero[i]["bonus_seconds"]}
                        for i, r in enumerate(bonus[:2])]  # fmt: skip
    assert [r["critic_loss"] for r in zero[2:]] != [r["critic_loss"] for r in bonus[2:]]
    a, b = _leaves(runs["zero"]), _leaves(runs["bonus"])
    assert any(not np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_the_bonus_columns_are_filled_and_finite(runs):
    rows = RunDirectory(runs["bonus"]).read_metrics()
    # The block ending at step 200 is learned from at step 201, after the row of step 200:
    # the BNN first trains there, so no row before has a loss or a bonus.
    for row in rows[:2]:
        assert all(row[c] == "" for c in BONUS_COLUMNS[:3])
    for row in rows[2:]:
        assert float(row["bonus_mean"]) > 0 and math.isfinite(float(row["bonus_mean"]))
        # Pendulum's reward per step lies in [-(π² + 0.1·8² + 0.001·2²), 0] = [-16.27, 0].
        assert -16.28 <= float(row["reward_mean"]) < 0
        assert float(row["bonus_normalizer"]) > 0 and math.isfinite(float(row["model_loss"]))
        assert 0 < float(row["bonus_seconds"]) < 60
    # Trained at steps 200, 400 and 600 (the last block is learned from before its row).
    assert [int(r["model_updates"]) for r in rows] == [0, 0, 20, 20, 40, 60]
    plain = RunDirectory(runs["plain"]).read_metrics()[-1]
    assert all(plain[c] == "" for c in BONUS_COLUMNS) and plain["model_updates"] == "0"
    status = RunDirectory(runs["bonus"]).status()
    assert status["model_updates"] == 60


def _pendulum_reward(obs: np.ndarray, action: np.ndarray) -> np.ndarray:
    """Pendulum-v1's reward of each (s, a) row: -(θ² + 0.1 θ̇² + 0.001 u²), θ in [-π, π)."""
    theta = np.arctan2(obs[:, 1], obs[:, 0])
    u = np.clip(action[:, 0], -2.0, 2.0)
    return -(theta**2 + 0.1 * obs[:, 2] ** 2 + 0.001 * u**2)


def test_the_buffer_keeps_the_reward_and_the_bonus_apart(runs):
    buffer = restore_run(runs["bonus"]).loop.replay
    data = jax.device_get(buffer.data)
    n = buffer.count
    assert n == STEPS
    reward, bonus = np.asarray(data.reward[:n]), np.asarray(data.bonus[:n])
    # The reward column is the env's extrinsic reward alone.
    expected = _pendulum_reward(np.asarray(data.obs[:n]), np.asarray(data.action[:n]))
    np.testing.assert_allclose(reward, expected, rtol=1e-5, atol=1e-5)
    # No bonus before the BNN first trained (at the block ending at step 200), η·IG after.
    assert np.all(bonus[:200] == 0)
    assert np.all(bonus[200:] >= 0) and np.mean(bonus[200:] > 0) > 0.9
    assert np.all(np.isfinite(bonus))
    # The learner samples r + bonus.
    key = jax.random.PRNGKey(0)
    batch = sample(buffer.data, key, 64)
    index = jax.random.randint(key, (64,), 0, n)
    np.testing.assert_array_equal(np.asarray(batch.reward), reward[index] + bonus[index])
    # A run without VIME has no bonus column.
    assert restore_run(runs["plain"]).loop.replay.data.bonus is None


@pytest.mark.slow
@pytest.mark.parametrize("agent", ["td3", "sac"])
def test_td3_and_sac_train_on_the_bonus(tmp_path, agent):
    out = tmp_path / agent
    settings = {**COMMON, "agent": agent, "steps": 300, "random_steps": 0}
    polyrl.train("Pendulum-v1", out=out, explorer="vime", eta=ETA, **TINY, **settings)
    rows = RunDirectory(out).read_metrics()
    assert int(rows[-1]["model_updates"]) == TINY["updates_per_batch"]  # at step 200
    assert float(rows[-1]["bonus_mean"]) > 0 and math.isfinite(float(rows[-1]["model_loss"]))
    restored = restore_run(out)
    bonus = np.asarray(restored.loop.replay.data.bonus[:300])
    assert np.all(bonus[:200] == 0) and np.all(bonus[200:] >= 0) and np.mean(bonus[200:] > 0) > 0.9
    assert restored.config.loop.agent == agent


@pytest.mark.parametrize(
    ("values", "warning"),
    [
        ({"model_every": 700}, "VIME's BNN first trains at env step 700 (max of model_every and "
         "min_pool_size) >= the run's 600 env steps: no transition gets a bonus"),
        ({"min_pool_size": 900, "pool_size": 1000}, "VIME's min_pool_size (900) > buffer_size "
         "(800): the replay buffer never holds enough"),
    ],
)  # fmt: skip
def test_a_run_that_never_gets_a_bonus_is_warned_about(values, warning):
    given = {
        "loop": {**LOOP, "buffer_size": 800, "learning_starts": 100},
        "explorer": {**TINY, **values},
    }
    config = resolve_config(PRESETS["fast"], {}, given)
    assert any(r.startswith(warning) for r in idle_reasons(config.loop, config.explorer))
    fine = resolve_config(PRESETS["fast"], {}, {"loop": LOOP, "explorer": TINY})
    assert idle_reasons(fine.loop, fine.explorer) == []


def _fresh_loop(agent: str, explorer: dict) -> off_policy.OffPolicyState:
    given = {"loop": {"agent": agent, "explorer": "vime", "env": "Pendulum-v1"},
             "explorer": explorer}  # fmt: skip
    config = resolve_config(PRESETS["fast"], {}, given)
    env = make_env("Pendulum-v1")
    try:
        return off_policy.init(config, agent_spec(env), Streams(0))
    finally:
        env.close()


@pytest.mark.parametrize(
    ("agent", "inner"), [("ddpg", GaussianNoise), ("td3", GaussianNoise), ("sac", NoExploration)]
)
def test_the_inner_strategy_is_the_learners_usual_one(agent, inner):
    state = _fresh_loop(agent, {"hidden_units": 4})
    assert type(state.explorer) is inner
    assert state.bonus is not None and state.replay.data.bonus is not None
    # Drawn from the explorer stream as the strategy alone would be.
    alone = np.random.default_rng(Streams(0).sequence("explorer"))
    assert state.explorer.rng.bit_generator.state == alone.bit_generator.state
    named = _fresh_loop(agent, {"noise": "ou", "noise_params": {"theta": 0.3}})
    assert named.explorer.name == "ou" and named.explorer.theta == 0.3


def test_vime_in_algorithm_1_is_refused_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["train", "--agent", "ddpg", "--explorer", "vime", "--algorithm", "polyrl-ddpg"]
    assert main([*argv, "--env", "Pendulum-v1", "--out", str(out), "--no-progress"]) == 2
    assert not out.exists()
    err = capsys.readouterr().err
    assert "Algorithm 1" in err and "'polyrl-ddpg'" in err and "off-policy" in err


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"model_every": 0}, "model_every must be an integer >= 1, got 0"),
        ({"model_every": 2.5}, "model_every must be an integer, got 2.5"),
        (
            {"noise": "vime"},
            "unknown VIME's noise (its inner strategy) 'vime'; valid: auto, gaussian, none, ou, "
            "pink, polyrl, polyrl-2021, uniform, warmup",
        ),
        ({"noise": "gsde"}, "unknown VIME's noise (its inner strategy) 'gsde'"),
        ({"noise": "gaussian", "noise_params": {"sigma": -1.0}}, "sigma must be >= 0, got -1.0"),
        (
            {"noise": "gaussian", "noise_params": {"theta": 1.0}},
            "unknown parameter of explorer 'gaussian' 'theta'",
        ),
    ],
)
def test_bad_vime_values_are_refused_naming_them(values, message):
    with pytest.raises(ValueError) as err:
        VimeParams(**values)
    assert str(err.value).startswith(message)


def test_bad_auto_noise_values_are_refused_when_the_run_is_made():
    # auto's strategy is known with the learner: its values are checked as the loop is made.
    with pytest.raises(ValueError, match=r"^sigma must be >= 0, got -1\.0"):
        _fresh_loop("ddpg", {"noise_params": {"sigma": -1.0}})
