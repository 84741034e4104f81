"""A run's settings are merged once and its choices made in one place, on every path:
train, resume, a sweep's expansion and its worker, SB3 runs included."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import polyrl
import polyrl.settings.resolve as resolve_module
from polyrl.experiments.grid import expand
from polyrl.experiments.sweep_file import load_sweep
from polyrl.launch import run_sweep_point
from polyrl.settings import TrainConfig
from polyrl.settings.learners import declaration

SRC = Path(polyrl.__file__).parent
# A tiny JAX run (tests/conftest.py): 300 steps of Pendulum, one evaluation at the end.
TINY = {
    "explorer": "gaussian", "agent": "ddpg", "steps": 300, "train_every": 50,
    "eval_every": 300, "log_every": 300, "checkpoint_every": 300,
}  # fmt: skip


@pytest.fixture
def merges(monkeypatch) -> list[int]:
    """One entry per call of the merge, wherever a run's settings are resolved."""
    calls: list[int] = []
    real = resolve_module.merge_layers

    def counting(*layers):
        calls.append(1)
        return real(*layers)

    monkeypatch.setattr(resolve_module, "merge_layers", counting)
    return calls


def _callers(name: str) -> set[str]:
    """The modules of src/polyrl whose code calls a function called ``name``."""
    found = set()
    for path in SRC.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call):
                func = node.func
                called = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
                if called == name:
                    found.add(str(path.relative_to(SRC)))
    return found


def test_the_merge_and_the_choice_each_have_one_call_site():
    assert _callers("merge_layers") == {"settings/resolve.py"}
    assert _callers("choose") == {"settings/loop.py"}  # LoopConfig, as it is built


def test_a_run_merges_its_layers_once_and_resuming_it_merges_none(tmp_path, merges, tiny_run):
    tiny_run(tmp_path / "run", **TINY)
    assert len(merges) == 1
    polyrl.resume(tmp_path / "run", progress=False)  # its config.json, already resolved
    assert len(merges) == 1


def test_a_sweep_merges_once_per_point_and_its_worker_none(tmp_path, merges, sweep_file):
    path = sweep_file(
        'explorer = ["gaussian", "ou", "polyrl"]\nagent = ["ddpg", "sb3-ddpg"]\n'
        '"explorer.sigma" = [0.1, 0.2]\n',
        env="Pendulum-v1", learning_starts=100,
    )  # fmt: skip
    runs = expand(load_sweep(path))
    # 3 strategies x 2 learners x 2 sigmas, merged once each; polyrl has no sigma and
    # sb3-ddpg with polyrl is the same point twice, so 10 runs remain.
    assert len(merges) == 12 and len(runs) == 10
    config = TrainConfig.from_dict(runs[0].config.to_dict())  # as the worker rebuilds it
    run_sweep_point(config, tmp_path / "worker-run")
    assert len(merges) == 12


@pytest.mark.parametrize(
    ("agent", "explorer", "algorithm", "family"),
    [
        ("ddpg", "polyrl", "polyrl-ddpg", "jax"),  # Algorithm 1
        ("td3", "polyrl", "polyrl-ddpg", "jax"),
        ("sac", "polyrl", "polyrl-ddpg", "jax"),  # any JAX learner runs Algorithm 1
        ("sb3-td3", "gaussian", "off-policy", "sb3"),  # SB3 runs its own plain loop
        ("sb3-sac", "none", "off-policy", "sb3"),
        ("sb3-trpo", "none", "off-policy", "sb3"),
    ],
)
def test_each_learner_gets_its_default_strategy_loop_and_family(agent, explorer, algorithm, family):
    config = TrainConfig.from_dict({"loop": {"agent": agent}})
    assert config.loop.explorer == declaration(agent).default_explorer == explorer
    assert (config.loop.algorithm, config.family) == (algorithm, family)
