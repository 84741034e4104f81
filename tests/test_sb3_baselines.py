"""SB3 baseline runs: real SB3 learners on tiny budgets, started through polyrl's one run
entry from the same settings as a JAX run, write polyrl's run directory."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env

import polyrl
from polyrl.explore import make_explorer
from polyrl.integrations.sb3_learners import SB3_LEARNERS
from polyrl.integrations.sb3_models import SACWithWarmup
from polyrl.training.run_dir import METRICS_COLUMNS, RunDirectory

# Small networks and budgets, every interval evaluated; off-policy learners train from
# step 100 on and act uniformly until then (random_steps), one update per step.
COMMON = {
    "preset": "fast", "steps": 400, "seed": 0, "eval_every": 200, "eval_episodes": 1,
    "log_every": 200, "batch_size": 32, "hidden_sizes": (16, 16), "progress": False,
}  # fmt: skip
OFF_POLICY = {"learning_starts": 100, "random_steps": 100, "train_every": 1}


@pytest.mark.parametrize(
    ("agent", "settings", "explorer"),
    [
        ("sb3-td3", OFF_POLICY, "polyrl"),
        ("sb3-ddpg", OFF_POLICY, None),
        ("sb3-sac", {**OFF_POLICY, "learning_starts": 250, "random_steps": 250}, "polyrl-2021"),
        ("sb3-trpo", {}, None),  # on-policy: none of the off-policy loop's settings
    ],
)
def test_each_learner_writes_config_metrics_and_status(
    tmp_path, metrics_rows, agent, settings, explorer
):
    out = tmp_path / agent
    chosen = {"explorer": explorer} if explorer else {}
    polyrl.train("Pendulum-v1", out=out, agent=agent, **chosen, **COMMON, **settings)
    run = RunDirectory(out)
    config = run.read_config()
    loop = config["loop"]
    assert loop["agent"] == agent and loop["env"] == "Pendulum-v1" and loop["seed"] == 0
    assert loop["explorer"] == (explorer or SB3_LEARNERS[agent].default_explorer)
    assert config["agent"]["batch_size"] == 32
    assert config["stable_baselines3_kwargs"]["policy_kwargs"] == {"net_arch": [16, 16]}
    # polyrl's metrics.csv, with polyrl's columns.
    header = (out / "metrics.csv").read_text().splitlines()[0]
    assert tuple(header.split(",")) == METRICS_COLUMNS
    rows = metrics_rows(out)
    # One row per interval, the last at the end: TRPO collects whole rollouts of SB3's
    # 2048 steps, so it ends there.
    expected = [200, 2048] if agent == "sb3-trpo" else [200, 400]
    assert [int(r["env_step"]) for r in rows] == expected
    warm = settings.get("random_steps", 0)
    assert [r["phase"] for r in rows] == ["random" if s <= warm else "train" for s in expected]
    assert all(float(r["eval_return"]) < 0 for r in rows)
    # Pendulum episodes last 200 steps: each interval of 200 ends one.
    assert all(float(r["train_return"]) < 0 for r in rows[:2])
    assert int(rows[0]["episode"]) == 1
    assert int(rows[1]["episode"]) == expected[1] // 200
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


def test_trpo_takes_its_rollout_length_gae_lambda_and_target_kl(tmp_path, metrics_rows):
    out = tmp_path / "trpo"
    own = {"rollout_steps": 256, "gae_lambda": 0.9, "target_kl": 0.02}
    polyrl.train("Pendulum-v1", out=out, agent="sb3-trpo", **COMMON, **own)
    config = RunDirectory(out).read_config()
    assert {k: config["agent"][k] for k in own} == own
    sb3 = config["stable_baselines3_kwargs"]
    assert (sb3["n_steps"], sb3["gae_lambda"], sb3["target_kl"]) == (256, 0.9, 0.02)
    # Whole rollouts of 256 steps: 400 steps end at the second one's end, 512.
    assert [int(r["env_step"]) for r in metrics_rows(out)] == [200, 512]
    assert not any(line.startswith(tuple(own)) for line in config["not_applied"])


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
    settings = {**COMMON, **OFF_POLICY, "steps": 120, "eval_every": 120, "log_every": 120}
    settings.update(learning_starts=120, random_steps=120, seed=3)
    polyrl.train("Pendulum-v1", out=out, agent="sb3-sac", explorer="uniform", **settings)
    exploration = RunDirectory(out).read_config()["exploration"]
    assert exploration.startswith("warm-up: uniform") and "first 120 steps" in exploration


def test_same_seed_same_metrics(tmp_path, metrics_rows):
    settings = {**COMMON, **OFF_POLICY, "steps": 250, "eval_every": 250, "seed": 5}
    for name in ("a", "b"):
        polyrl.train("Pendulum-v1", out=tmp_path / name, agent="sb3-td3", **settings)
    a, b = metrics_rows(tmp_path / "a"), metrics_rows(tmp_path / "b")
    cols = ("env_step", "phase", "eval_return", "train_return", "critic_loss")
    assert [[r[c] for c in cols] for r in a] == [[r[c] for c in cols] for r in b]


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"agent": "sb3-td4"}, "did you mean 'sb3-td3'"),
        ({"actor_lr": 1e-3, "critic_lr": 3e-4}, "one learning rate"),
        ({"agent": "sb3-trpo", "explorer": "polyrl"}, "set explorer to none or vime"),
        ({"agent": "sb3-trpo", "learning_starts": 10}, "sb3-trpo cannot take these settings"),
        ({"agent": "sb3-trpo", "rollout_steps": 1}, "rollout_steps must be an integer >= 2"),
        ({"agent": "sb3-trpo", "gae_lambda": 1.5}, r"gae_lambda must be in \[0.0, 1.0\]"),
        ({"agent": "sb3-trpo", "target_kl": 0.0}, "target_kl must be > 0"),
        ({"rollout_steps": 256}, "unknown td3 config field 'rollout_steps'"),
        ({"explorer": "polyrll"}, "did you mean 'polyrl'"),
        ({"steps": 0}, "steps must be an integer >= 1"),
        ({"eval_every": 0}, "eval_every must be an integer >= 1"),
        ({"env": "NoSuchEnv-v0"}, "unknown env 'NoSuchEnv-v0'"),
        ({"exploration_steps": 5}, "sb3-td3 cannot take these settings"),
    ],
)
def test_bad_input_is_refused_before_anything_is_written(tmp_path, settings, message):
    given = {"agent": "sb3-td3", "env": "Pendulum-v1", **COMMON, "steps": 100, **settings}
    with pytest.raises(ValueError, match=message):
        polyrl.train(given.pop("env"), out=tmp_path / "never", **given)
    assert not (tmp_path / "never").exists()


def test_an_existing_run_is_refused_unless_forced(tmp_path):
    settings = {**COMMON, **OFF_POLICY, "steps": 100, "eval_every": 100}
    polyrl.train("Pendulum-v1", out=tmp_path / "run", agent="sb3-td3", **settings)
    before = (tmp_path / "run" / "metrics.csv").read_text()
    with pytest.raises(ValueError, match="holds a completed run"):
        polyrl.train("Pendulum-v1", out=tmp_path / "run", agent="sb3-td3", **settings)
    assert (tmp_path / "run" / "metrics.csv").read_text() == before
    polyrl.train("Pendulum-v1", out=tmp_path / "run", agent="sb3-td3", force=True, **settings)
