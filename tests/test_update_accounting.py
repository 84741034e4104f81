"""Every run records its updates and env steps per phase, and reports show them."""

from __future__ import annotations

import csv

import pytest

from polyrl.reporting.build import build_report
from polyrl.training.run_dir import ACCOUNTING_COLUMNS, RunDirectory

# Algorithm 1 in two cycles of E = 200 exploration and T = 300 policy steps; both buffers
# train once they hold more than 250 transitions. Tiny runs (tests/conftest.py) otherwise.
CYCLES = {
    "agent": "ddpg", "explorer": "polyrl", "steps": 1000, "seed": 0,
    "exploration_steps": 200, "policy_steps": 300, "block_size": 100, "train_every": 50,
    "learning_starts": 250, "buffer_size": 1000, "exploration_buffer_size": 1000,
    "eval_every": 500, "eval_episodes": 1, "log_every": 100, "checkpoint_every": 500,
}  # fmt: skip


@pytest.fixture(scope="module")
def runs(tmp_path_factory, tiny_run):
    root = tmp_path_factory.mktemp("accounting")
    polyrl = tiny_run(root / "polyrl", **CYCLES).path
    plain = {**CYCLES, "explorer": "gaussian", "random_steps": 150}
    gaussian = tiny_run(root / "gaussian", **plain).path
    chain = tiny_run(root / "polyrl-2021", **{**plain, "explorer": "polyrl-2021"}).path
    return polyrl, gaussian, chain


def test_algorithm_1_counts_its_updates_and_phases(runs, metrics_rows):
    polyrl, _, _ = runs
    rows = metrics_rows(polyrl)
    last = rows[-1]
    # B^e holds 300 and 400 after the second cycle's blocks of 100: 200 critic-only updates.
    # B^d passes 250 with the block that brings it to 300 (env step 500), then trains on
    # each of the 6 blocks of 50 of the second policy phase: 7 blocks, 350 updates.
    assert int(last["critic_updates"]) == 200 + 350
    assert int(last["actor_updates"]) == 350
    assert int(last["first_actor_update"]) == 500
    assert (int(last["steps_explore"]), int(last["steps_policy"])) == (400, 600)
    assert int(last["steps_random"]) == int(last["steps_train"]) == 0
    for row in rows:  # every env step belongs to one phase
        assert int(row["steps_explore"]) + int(row["steps_policy"]) == int(row["env_step"])
    # No actor update before env step 500: the column is blank until then.
    assert all(r["first_actor_update"] == "" for r in rows if int(r["env_step"]) < 500)
    status = RunDirectory(polyrl).status()
    assert {c: status[c] for c in ACCOUNTING_COLUMNS} == {
        c: int(last[c]) if last[c] != "" else None for c in ACCOUNTING_COLUMNS
    }  # blank where the column is not this strategy's (the 2021 chain's counts)


def test_the_plain_loop_counts_its_random_steps_apart(runs, metrics_rows):
    _, gaussian, _ = runs
    rows = metrics_rows(gaussian)
    assert [r["phase"] for r in rows[:2]] == ["random", "train"]  # 150 random steps
    last = rows[-1]
    assert (int(last["steps_random"]), int(last["steps_train"])) == (150, 850)
    # Blocks of 50 train from the one that brings the buffer to 300: 15 blocks.
    assert int(last["actor_updates"]) == int(last["critic_updates"]) == 750
    assert int(last["first_actor_update"]) == 300


def test_the_report_shows_the_accounting_beside_the_returns(runs, tmp_path):
    built = build_report(list(runs[:2]), tmp_path / "report")
    text = built.markdown.read_text()
    assert "first actor update (env step)" in text
    # The accounting table comes right after the final returns, before the statistics.
    assert text.index("Final evaluation return") < text.index("Accounting:")
    assert text.index("Accounting:") < text.index("What the data can and cannot support")
    table = list(csv.DictReader((tmp_path / "report" / "Pendulum-v1_accounting.csv").open()))
    by_method = {r["method"]: r for r in table}
    assert float(by_method["polyrl + ddpg"]["first_actor_update"]) == 500
    assert float(by_method["polyrl + ddpg"]["actor_updates"]) == 350
    assert float(by_method["gaussian + ddpg"]["steps_random"]) == 150


def test_the_2021_form_counts_its_chain_steps_and_exits_and_others_leave_them_blank(
    runs, metrics_rows
):
    _, gaussian, chain = runs
    rows = metrics_rows(chain)
    steps = [int(r["steps_chain"]) for r in rows]
    trained = [int(r["steps_train"]) for r in rows]
    # Never more than the strategy's own steps, never fewer than before; with ε ~ 0 after
    # a few episodes, the chain acts in most of them.
    assert all(0 <= s <= t for s, t in zip(steps, trained, strict=True))
    assert steps == sorted(steps) and steps[-1] > 0.5 * trained[-1]
    assert int(rows[-1]["chain_exits"]) >= 0
    status = RunDirectory(chain).status()
    assert (status["steps_chain"], status["chain_exits"]) == (
        steps[-1],
        int(rows[-1]["chain_exits"]),
    )
    assert {r["steps_chain"] for r in metrics_rows(gaussian)} == {""}
    assert {r["chain_exits"] for r in metrics_rows(gaussian)} == {""}
