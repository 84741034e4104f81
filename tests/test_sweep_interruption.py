"""Ctrl-C to a sweep: its running run stops at a safe point and says interrupted, and
rerunning the sweep resumes it (no --retry-failed needed), keeping the rows it had."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import pytest

from polyrl.cli.main import main
from polyrl.experiments.store import SweepStore

# Long enough that the run is still going when the signal lands on a loaded 2-core CI
# machine: quiet, its first metrics row comes 8 s after start and 20,000 steps 8 s later.
STEPS = 60_000
# A small sweep file (tests/conftest.py) of that many steps, checkpointed every 200: one
# run of the plain loop, so without Algorithm 1's phase lengths.
SWEEP = {
    "steps": STEPS, "checkpoint_every": 200, "train_every": 25, "exploration_steps": None,
    "policy_steps": None,
}  # fmt: skip
GRID = 'env = ["Pendulum-v1"]\nexplorer = ["gaussian"]\nseed = [0]\n'


@pytest.mark.slow
def test_ctrl_c_interrupts_the_sweeps_run_and_a_rerun_resumes_it(
    tmp_path, capsys, sweep_file
) -> None:
    path = sweep_file(GRID, **SWEEP)
    out = tmp_path / "sw"
    # As a terminal's foreground process has it: Ctrl-C's SIGINT raises KeyboardInterrupt,
    # whatever disposition the test's own process passes on to its children.
    as_in_a_terminal = (
        "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
        "from polyrl.cli.main import main; sys.exit(main(sys.argv[1:]))"
    )
    cmd = [sys.executable, "-c", as_in_a_terminal, "sweep", str(path), "--out", str(out)]
    sweep = subprocess.Popen([*cmd, "--workers", "1", "--no-progress"], stderr=subprocess.PIPE)
    store = SweepStore(out)
    deadline = time.monotonic() + 120
    run = None
    while run is None or not (run / "metrics.csv").exists():
        assert sweep.poll() is None and time.monotonic() < deadline
        names = store.names() if (out / "manifest.json").exists() else []
        run = store.run_path(names[0]) if names else None
        time.sleep(0.05)
    sweep.send_signal(signal.SIGINT)  # as Ctrl-C does: the sweep passes it to its run
    assert sweep.wait(timeout=120) == 130
    assert sweep.stderr.read().decode().strip().splitlines()[-1] == "polyrl sweep: interrupted"

    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "interrupted" and status["signal"] == "SIGINT"
    assert 0 < status["env_step"] < STEPS
    assert [s.state for s in store.states()] == ["interrupted"]
    kept = (run / "metrics.csv").read_text().splitlines()

    assert main(["status", str(out)]) == 0
    assert "1 interrupted of 1 runs" in capsys.readouterr().out
    assert main(["sweep", str(path), "--out", str(out), "--no-progress"]) == 0
    [state] = store.states()
    assert state.state == "completed" and state.env_step == STEPS
    rows = (run / "metrics.csv").read_text().splitlines()
    assert rows[: len(kept)] == kept  # resumed from its checkpoint, not started over
    assert [int(r.split(",")[0]) for r in rows[1:]] == list(range(100, STEPS + 1, 100))
