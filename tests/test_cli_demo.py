"""`polyrl demo`: the README's main job, end to end on a tiny budget."""

from __future__ import annotations

from polyrl.cli.main import main
from polyrl.experiments.store import SweepStore

STRATEGIES = ("polyrl", "polyrl-2021", "gaussian", "pink")


def test_demo_opens_with_coverage_then_returns_for_each_strategy(tmp_path, capsys):
    out = tmp_path / "demo"
    argv = ["demo", "--seeds", "1", "--steps", "1000", "--coverage-steps", "300"]
    assert main([*argv, "--out", str(out)]) == 0
    assert f"report: {out / 'report' / 'report.html'}" in capsys.readouterr().out
    states = {s.name: s.state for s in SweepStore(out / "sweep").states()}
    # The training runs, and each strategy alone (its coverage run), on the same workers.
    training = {f"{s}__ddpg__seed=0" for s in STRATEGIES}
    coverage = {n for n in states if n.startswith("coverage__")}
    assert set(states) == training | coverage and set(states.values()) == {"completed"}
    assert len(coverage) == len(STRATEGIES)
    md = (out / "report" / "report.md").read_text()
    coverage = md.index("## polyrl/Room2D-v0: state coverage of each strategy")
    goal = md.index("episodes that reached the goal")
    returns = md.index("Final evaluation return")
    assert coverage < goal < returns
    assert "(polyrl_Room2D-v0_state_coverage_by_strategy.png)" in md[coverage:goal]
    rows = (out / "report" / "polyrl_Room2D-v0_state_coverage.csv").read_text().splitlines()
    assert rows[0] == "strategy,seed,steps,free_cells_visited,free_cells,area"
    assert {r.split(",")[0] for r in rows[1:]} == set(STRATEGIES)
    assert all(1 <= int(r.split(",")[3]) <= 20 for r in rows[1:])  # the room: 20 free cells
    assert "gaussian + ddpg: 1, pink + ddpg: 1, polyrl + ddpg: 1, polyrl-2021 + ddpg: 1" in md


def test_demo_refuses_bad_budgets_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--seeds", "0", "--out", str(out)]) == 2
    assert "--seeds must be an integer >= 1" in capsys.readouterr().err
    assert main(["demo", "--steps", "10", "--out", str(out)]) == 2
    assert "--steps must be an integer >= 1000" in capsys.readouterr().err
    assert main(["demo", "--coverage-steps", "5", "--out", str(out)]) == 2
    assert "--coverage-steps must be an integer >= 100" in capsys.readouterr().err
    assert not out.exists()


def test_the_demo_says_what_it_runs_before_loading_any_heavy_library(tmp_path):
    """Its first line comes before matplotlib, MuJoCo, JAX or torch is imported (each
    takes a fraction of a second to seconds), so the demo answers at once; -X importtime
    writes each import as it completes, in order with the unbuffered output."""
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-u", "-X", "importtime", "-m", "polyrl", "demo", "--seeds", "1",
         "--steps", "1000", "--coverage-steps", "100", "--out", str(tmp_path / "demo")],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout[-2000:]
    lines = done.stdout.splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("polyrl demo: "))
    imported = {line.rsplit("|", 1)[1].strip() for line in lines[:first] if "|" in line}
    assert not imported & {"matplotlib", "mujoco", "jax", "torch"}, sorted(imported)
    assert "report: " in done.stdout
