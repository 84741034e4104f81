"""train_sb3: real SB3 learners on tiny budgets write polyrl's run directory."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from polyrl.training.external_learners import DEFAULT_EXPLORERS
from stable_baselines3.common.env_util import make_vec_env

from polyrl.explore import make_explorer
from polyrl.integrations.sb3_baselines import SACWithWarmup, train_sb3
from polyrl.training.run_dir import METRICS_COLUMNS, RunDirectory

TINY = {"learning_starts": 100, "batch_size": 32, "policy_kwargs": {"net_arch": [16, 16]}}


def _rows(out):
    with open(out / "metrics.csv", newline="") as f:
        reader = csv.DictReader(f)
        assert tuple(reader.fieldnames) == METRICS_COLUMNS
        return list(reader)


@pytest.mark.parametrize(
    ("agent", "hyperparams", "explorer"),
    [
        ("sb3-td3", TINY, "polyrl"),
        ("sb3-ddpg", TINY, None),
        ("sb3-sac", {**TINY, "learning_starts": 250}, "polyrl-2021"),
        ("sb3-trpo", {"n_steps": 128, "batch_size": 64, "policy_kwargs": {"net_arch": [16]}}, None),
    ],
)
def test_each_learner_writes_config_metrics_and_status(tmp_path, agent, hyperparams, explorer):
    out = tmp_path / agent
    train_sb3(
        agent,
        "Pendulum-v1",
        steps=400,
        seed=0,
        out=out,
        eval_every=200,
        eval_episodes=1,
        hyperparams=hyperparams,
        explorer=explorer,
    )
    run = RunDirectory(out)
    config = run.read_config()
    loop = config["loop"]
    assert loop["agent"] == agent and loop["env"] == "Pendulum-v1" and loop["seed"] == 0
    assert loop["explorer"] == (explorer or DEFAULT_EXPLORERS[agent])
    assert config["agent"]["batch_size"] == hyperparams["batch_size"]
    rows = _rows(out)
    # One row per evaluation interval, the last at the end: TRPO collects whole rollouts
    # of 128 steps, so it ends at 512.
    expected = [200, 512] if agent == "sb3-trpo" else [200, 400]
    assert [int(r["env_step"]) for r in rows] == expected
    # SB3's own rule without random_steps: uniform actions for learning_starts steps.
    warm = 0 if agent == "sb3-trpo" else hyperparams["learning_starts"]
    assert [r["phase"] for r in rows] == ["random" if s <= warm else "train" for s in expected]
    assert all(float(r["eval_return"]) < 0 for r in rows)
    # Pendulum episodes last 200 steps: each interval of 200 ends one.
    assert all(float(r["train_return"]) < 0 for r in rows[:2])
    assert [int(r["episode"]) for r in rows[:2]] == [1, 2]
    for row in rows:
        for col in ("eval_return", "train_return", "critic_loss", "actor_loss", "sps"):
            assert row[col] == "" or np.isfinite(float(row[col]))
    assert float(rows[-1]["critic_loss"]) > 0
    if agent != "sb3-trpo":
        # Updates began at learning_starts < 400, and the actor trained too.
        assert rows[-1]["actor_loss"] != ""
    status = run.status()
    assert status["state"] == "completed" and status["env_step"] == expected[-1]
    assert status["last_eval"] == pytest.approx(float(rows[-1]["eval_return"]))


def test_sac_warmup_actions_come_from_the_explorer():
    env = make_vec_env("Pendulum-v1", n_envs=1, seed=0)
    warmup = make_explorer("polyrl", low=-2.0, high=2.0, dim=1, seed=0, step_size=0.01)
    model = SACWithWarmup(
        "MlpPolicy",
        env,
        warmup=warmup,
        learning_starts=150,
        batch_size=32,
        policy_kwargs={"net_arch": [16, 16]},
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=250)
    # Stored actions are scaled from [-2, 2] to [-1, 1]: the chain's steps of 0.01 become
    # 0.005. After the warm-up SAC samples its own policy, which jumps much further.
    stored = model.replay_buffer.actions[:250, 0, 0]
    steps = np.abs(np.diff(stored))
    assert steps[1:149].max() <= 0.005 + 1e-6
    assert steps[150:].max() > 0.05


def test_sac_run_records_its_warmup(tmp_path):
    out = tmp_path / "sac"
    train_sb3(
        "sb3-sac",
        "Pendulum-v1",
        steps=120,
        seed=3,
        out=out,
        eval_every=120,
        eval_episodes=1,
        hyperparams={**TINY, "learning_starts": 120},
        explorer="uniform",
    )
    exploration = RunDirectory(out).read_config()["exploration"]
    assert exploration.startswith("warm-up: uniform") and "first 120 steps" in exploration


def test_same_seed_same_metrics(tmp_path):
    for name in ("a", "b"):
        train_sb3(
            "sb3-td3",
            "Pendulum-v1",
            steps=250,
            seed=5,
            out=tmp_path / name,
            eval_every=250,
            eval_episodes=1,
            hyperparams=TINY,
        )
    a, b = _rows(tmp_path / "a"), _rows(tmp_path / "b")
    cols = ("env_step", "phase", "eval_return", "train_return", "critic_loss")
    assert [[r[c] for c in cols] for r in a] == [[r[c] for c in cols] for r in b]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"agent": "sb3-td4"}, "did you mean 'sb3-td3'"),
        ({"hyperparams": {"learning_rat": 1e-3}}, "did you mean 'learning_rate'"),
        ({"agent": "sb3-trpo", "explorer": "polyrl"}, "takes no explorer"),
        ({"explorer": "polyrll"}, "did you mean 'polyrl'"),
        ({"steps": 0}, "steps must be an integer >= 1"),
        ({"eval_every": 0}, "eval_every must be an integer >= 1"),
        ({"env_id": "NoSuchEnv-v0"}, "unknown env 'NoSuchEnv-v0'"),
        ({"explorer_params": {"sigma": 0.2}}, "explorer_params given without an explorer"),
    ],
)
def test_bad_input_is_refused_before_anything_is_written(tmp_path, kwargs, message):
    args = {
        "agent": "sb3-td3",
        "env_id": "Pendulum-v1",
        "steps": 100,
        "seed": 0,
        "out": tmp_path / "never",
        "eval_every": 50,
        "eval_episodes": 1,
        **kwargs,
    }
    agent, env_id = args.pop("agent"), args.pop("env_id")
    with pytest.raises(ValueError, match=message):
        train_sb3(agent, env_id, **args)
    assert not (tmp_path / "never").exists()


def test_an_existing_run_is_refused_unless_forced(tmp_path):
    args = {"steps": 100, "seed": 0, "eval_every": 100, "eval_episodes": 1, "hyperparams": TINY}
    train_sb3("sb3-td3", "Pendulum-v1", out=tmp_path / "run", **args)
    before = (tmp_path / "run" / "metrics.csv").read_text()
    with pytest.raises(ValueError, match="holds a run already"):
        train_sb3("sb3-td3", "Pendulum-v1", out=tmp_path / "run", **args)
    assert (tmp_path / "run" / "metrics.csv").read_text() == before
    train_sb3("sb3-td3", "Pendulum-v1", out=tmp_path / "run", force=True, **args)
