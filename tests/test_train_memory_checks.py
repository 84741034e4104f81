"""Runs that cannot fit in memory, or would never train, are refused (or warned about)
before anything is allocated or written; the estimate matches what a run allocates."""

from __future__ import annotations

import jax
import numpy as np
import pytest

import polyrl
from polyrl import replay
from polyrl.agents import get_learner
from polyrl.checks import machine_memory
from polyrl.cli.main import main
from polyrl.envs.making import make_env
from polyrl.settings import LoopConfig, get_preset, resolve_config
from polyrl.training.environment import agent_spec
from polyrl.training.idle import IdleRunWarning
from polyrl.training.memory import estimate

PENDULUM = ["train", "--env", "Pendulum-v1", "--preset", "fast", "--no-progress"]


def _nbytes(tree) -> int:
    return sum(np.asarray(leaf).nbytes for leaf in jax.tree.leaves(tree))


@pytest.mark.parametrize(("explorer", "agent"), [("gaussian", "td3"), ("polyrl", "sac")])
def test_the_estimate_counts_what_the_run_allocates(explorer, agent) -> None:
    loop = {"env": "Pendulum-v1", "explorer": explorer, "agent": agent, "buffer_size": 3000}
    config = resolve_config(get_preset("fast"), given={"loop": loop})
    spec = agent_spec(make_env("Pendulum-v1"))
    parts = estimate(config, spec).parts
    learner = get_learner(agent).init(jax.random.PRNGKey(0), spec, config.agent)
    assert parts["learner state"] == _nbytes(learner)
    buffers = [config.loop.buffer_size]
    if explorer == "polyrl":
        buffers.append(config.loop.exploration_buffer_size)
    allocated = sum(_nbytes(replay.init(n, spec.obs_dim, spec.action_dim)) for n in buffers)
    assert parts["replay buffers"] == allocated - 8 * len(buffers)  # less the two counters


@pytest.mark.parametrize(
    ("flags", "part", "hint"),
    [
        (["--buffer-size", "1e11"], "replay buffers", "lower buffer_size 100000000000"),
        (["--hidden-sizes", "100000,100000"], "learner state", "hidden_sizes 100000,100000"),
        (["--batch-size", "100000000"], "update batch", "lower batch_size 100000000"),
        (["--explorer", "polyrl", "--steps", "1e12"], "exploration record", "lower steps 1000"),
    ],
)
def test_a_run_too_big_for_the_machine_is_refused_with_the_estimate(
    tmp_path, capsys, flags, part, hint
) -> None:
    out = tmp_path / "big"
    assert main([*PENDULUM, *flags, "--out", str(out)]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("polyrl train: error: this run needs about ")
    assert f"{part} " in line and "GiB" in line and "but this machine's memory is" in line
    assert hint in line  # the settings of the largest part
    assert not out.exists()


def test_a_chain_too_big_for_the_machine_is_refused_with_the_estimate(tmp_path, capsys) -> None:
    # 100000 dimensions: the positions alone outgrow the memory past this many steps.
    steps = max(20000, machine_memory() // (100_000 * 8))
    out = tmp_path / "chain"
    args = ["chain", "--dim", "100000", "--steps", str(steps), "--out", str(out)]
    assert main(args) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"polyrl chain: error: --dim 100000 with --steps {steps} needs about")
    assert "lower --steps or --dim" in line
    assert not out.exists()


def test_a_buffer_that_could_never_train_is_refused() -> None:
    with pytest.raises(ValueError, match=r"buffer_size must be > learning_starts \(1000\), got"):
        LoopConfig(buffer_size=1000, learning_starts=1000)


@pytest.mark.parametrize(
    ("explorer", "warning"),
    [
        ("gaussian", "learning_starts (100) >= the run's 50 env steps: the learner never trains"),
        (
            "polyrl",
            "learning_starts (100) >= the 0 policy-phase steps the run adds to B^d: the actor "
            "never trains",
        ),
    ],
)
def test_a_run_that_ends_before_it_trains_warns_in_one_line(
    tmp_path, capsys, explorer, warning
) -> None:
    args = ["--explorer", explorer, "--steps", "50", "--learning-starts", "100"]
    assert main([*PENDULUM, *args, "--eval-episodes", "1", "--out", str(tmp_path / "r")]) == 0
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line == f"polyrl train: warning: {warning}; lower --learning-starts or raise --steps"


def test_the_python_api_warns_with_a_warning_of_its_own(tmp_path) -> None:
    with pytest.warns(IdleRunWarning, match="the learner never trains"):
        polyrl.train(
            "Pendulum-v1", explorer="gaussian", steps=20, learning_starts=20,
            eval_episodes=1, out=tmp_path / "r", progress=False,
        )  # fmt: skip
