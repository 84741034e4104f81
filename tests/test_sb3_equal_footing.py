"""An SB3 run and a JAX run of one config: the same settings, the same evaluation."""

from __future__ import annotations

import json

import numpy as np
import pytest

import polyrl
from polyrl.cli.main import main
from polyrl.envs.making import make_env
from polyrl.experiments.grid import expand
from polyrl.experiments.sweep_file import load_sweep
from polyrl.integrations.sb3_models import AGENTS
from polyrl.training.evaluation import Evaluator
from polyrl.training.seeding import Streams

# One config file for both runs: every learner setting differs from the presets'.
CONFIG = """
env = "Pendulum-v1"
seed = 3
steps = 600
eval_every = 200
eval_episodes = 2
eval_max_steps = 120
log_every = 100
learning_starts = 150
random_steps = 100
train_every = 25
updates_per_step = 2
buffer_size = 2000
[agent]
batch_size = 24
hidden_sizes = [24, 16]
actor_lr = 0.002
critic_lr = 0.002
tau = 0.02
gamma = 0.97
[explorer]
sigma = 0.3
"""


def _run(tmp_path, agent: str, metrics_rows):
    config = tmp_path / "run.toml"
    config.write_text(CONFIG)
    out = tmp_path / agent
    args = ["train", "--config", str(config), "--agent", agent, "--explorer", "gaussian"]
    assert main([*args, "--no-progress", "--out", str(out)]) == 0
    recorded = json.loads((out / "config.json").read_text())["config"]
    return out, recorded, metrics_rows(out)


@pytest.fixture(scope="module")
def both(tmp_path_factory, metrics_rows):
    tmp_path = tmp_path_factory.mktemp("footing")
    return _run(tmp_path, "ddpg", metrics_rows), _run(tmp_path, "sb3-ddpg", metrics_rows)


def test_both_runs_record_the_same_settings(both):
    (_, jax_config, _), (_, sb3_config, _) = both
    assert sb3_config["agent"] == jax_config["agent"]
    assert sb3_config["explorer"] == jax_config["explorer"] == {"sigma": 0.3}
    assert {k: v for k, v in sb3_config["loop"].items() if k != "agent"} == {
        k: v for k, v in jax_config["loop"].items() if k != "agent"
    }
    assert any(line.startswith("exploration_steps = ") for line in sb3_config["not_applied"])


def test_the_sb3_model_trained_with_those_settings(both):
    _, (out, config, _) = both
    model = AGENTS["sb3-ddpg"].load(out / "model.zip", device="cpu")
    assert (model.batch_size, model.tau, model.gamma) == (24, 0.02, 0.97)
    assert (model.learning_starts, model.buffer_size) == (150, 2000)
    assert (model.train_freq.frequency, model.gradient_steps) == (25, 50)
    assert model.learning_rate == 0.002
    assert model.policy.net_arch == [24, 16]
    assert config["stable_baselines3_kwargs"]["train_freq"] == [25, "step"]


def test_both_runs_evaluate_at_the_same_steps_on_the_same_episodes(both):
    (jax_out, _, jax_rows), (sb3_out, _, sb3_rows) = both
    assert [r["env_step"] for r in sb3_rows] == [r["env_step"] for r in jax_rows]
    evaluated = [int(r["env_step"]) for r in jax_rows if r["eval_return"]]
    assert evaluated == [200, 400, 600]
    assert [int(r["env_step"]) for r in sb3_rows if r["eval_return"]] == evaluated
    assert [r["phase"] for r in sb3_rows] == [r["phase"] for r in jax_rows]
    # Each final policy, evaluated by polyrl's Evaluator on the eval_env stream where the
    # third evaluation starts, gives the run's last evaluation return: both runs were
    # evaluated by it, on the same episodes' starts, for at most eval_max_steps steps.
    for out, rows in ((jax_out, jax_rows), (sb3_out, sb3_rows)):
        policy = polyrl.load(out)
        evaluator = Evaluator(lambda: make_env("Pendulum-v1"), 2, 120)
        rng = Streams(3).generator("eval_env")
        for _ in range(2):  # the earlier evaluations' resets
            evaluator.evaluate(lambda _, obs: np.zeros((len(obs), 1)), None, rng)
        returns = evaluator.evaluate(lambda p, obs: p.act(obs), policy, rng)
        assert float(returns.mean()) == pytest.approx(float(rows[-1]["eval_return"]), rel=1e-5)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--actor-lr", "1e-3", "--critic-lr", "3e-4"], "give actor_lr, critic_lr the same"),
        (["--exploration-steps", "50"], "exploration_steps (--exploration-steps): Algorithm 1"),
        (["--agent", "sb3-trpo", "--explorer", "polyrl"], "sb3-trpo explores through its own"),
        (["--agent", "sb3-trpo", "--tau", "0.1"], "tau (--tau): TRPO is on-policy"),
        (["--agent", "sb3-ddpg", "--algorithm", "polyrl-ddpg"], "algorithm must be off-policy"),
    ],
)
def test_what_sb3_cannot_take_is_refused_and_nothing_written(tmp_path, capsys, extra, message):
    out = tmp_path / "never"
    args = ["train", "--agent", "sb3-sac", "--env", "Pendulum-v1", "--steps", "100"]
    assert main([*args, *extra, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_sb3_learners_are_sweep_axes(tmp_path):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(
        'preset = "fast"\n[base]\nsteps = 300\nexploration_steps = 100\n'
        '[grid]\nenv = ["Pendulum-v1"]\nagent = ["ddpg", "sb3-ddpg", "sb3-sac"]\n'
        'explorer = ["gaussian"]\npolicy_steps = [100, 200]\n'
    )
    runs = {r.name: r for r in expand(load_sweep(sweep))}
    # Algorithm 1's policy_steps does not apply to SB3's points: one run each.
    assert sorted(runs) == [
        "Pendulum-v1__gaussian__ddpg__policy_steps=100",
        "Pendulum-v1__gaussian__ddpg__policy_steps=200",
        "Pendulum-v1__gaussian__sb3-ddpg",
        "Pendulum-v1__gaussian__sb3-sac",
    ]
    sac = runs["Pendulum-v1__gaussian__sb3-sac"].config
    assert sac.loop.agent == "sb3-sac" and sac.loop.random_steps == 10_000
    assert sac.agent.actor_lr == sac.agent.critic_lr == 1e-3  # the preset's, SAC's names


def test_a_sweep_runs_an_sb3_point_through_the_worker(tmp_path, sweep_file, metrics_rows):
    # A small sweep file (tests/conftest.py) without the settings SB3's loop does not take.
    sweep = sweep_file(
        'env = ["Pendulum-v1"]\nagent = ["sb3-td3"]\n', steps=200, eval_every=100,
        checkpoint_every=None, exploration_steps=None, policy_steps=None,
    )  # fmt: skip
    summary = polyrl.sweep(sweep, out=tmp_path / "sweep", workers=1, progress=False)
    assert (summary.completed, summary.failed) == (1, 0)
    run = next((tmp_path / "sweep" / "runs").iterdir())
    rows = metrics_rows(run)
    assert [int(r["env_step"]) for r in rows] == [100, 200]
    assert json.loads((run / "config.json").read_text())["config"]["loop"]["agent"] == "sb3-td3"
