"""SIGINT and SIGTERM at any moment of a run's start leave it interrupted, or nothing
written: never a status that says running, a run that trains on, or a traceback once
the run has begun writing.

Each run is a real process started as a terminal starts one (SIGINT raises
KeyboardInterrupt), signalled 0.1, 0.5, 1 and 3 s after it starts: while Python imports
polyrl (nothing is written yet, and the signal ends the process as it would any
program), while it writes its first files, builds its envs and compiles (the signal is
held: ``polyrl.training.interruption.signals_held``), or once its loop runs. Signals in
the middle of a run are tested in test_cli_train_resume.py and test_cli_train_sb3.py.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

from polyrl.training.run_dir import RunDirectory

AS_IN_A_TERMINAL = (
    "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
    "from polyrl.cli.main import main; sys.exit(main(sys.argv[1:]))"
)
# Long enough never to end before its signal; small networks.
RUN = [
    "train", "--env", "Pendulum-v1", "--preset", "fast", "--steps", "100000",
    "--learning-starts", "100", "--hidden-sizes", "16,16", "--batch-size", "16",
    "--eval-every", "50000", "--eval-episodes", "1", "--log-every", "100", "--no-progress",
]  # fmt: skip
FAMILIES = {
    "jax": ["--agent", "ddpg", "--explorer", "gaussian"],
    "sb3": ["--agent", "sb3-td3", "--random-steps", "100", "--train-every", "1"],
}
DELAYS_S = (0.1, 0.5, 1.0, 3.0)


def _as_a_shell_starts_it() -> None:
    """SIGINT and SIGTERM at their defaults in the child, as a terminal starts a program.

    A test run started as a background job of a non-interactive shell (``bash .ci/run &``)
    has SIGINT ignored, and a child inherits an ignored signal: a SIGINT that came before
    the child's first line (a loaded machine can take over 0.1 s to get there) was then
    lost, and the run trained to its end.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


@pytest.mark.slow
@pytest.mark.parametrize("family", sorted(FAMILIES))
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_a_run_starts_leaves_it_interrupted_or_unwritten(tmp_path, family, sig):
    processes = {}
    for delay in DELAYS_S:  # started together, each signalled at its own delay
        out = tmp_path / f"run-{delay}"
        cmd = [sys.executable, "-c", AS_IN_A_TERMINAL, *RUN, *FAMILIES[family], "--out", str(out)]
        process = subprocess.Popen(cmd, stderr=subprocess.PIPE, preexec_fn=_as_a_shell_starts_it)
        processes[delay] = (out, process, time.monotonic())
    for delay, (_, process, started) in sorted(processes.items()):
        time.sleep(max(0.0, started + delay - time.monotonic()))
        process.send_signal(sig)
    for delay, (out, process, _) in processes.items():
        code = process.wait(timeout=240)
        err = process.stderr.read().decode().strip()
        status = RunDirectory(out).status() if (out / "status.json").exists() else None
        if status is None:  # stopped before the run wrote its status: by Python itself
            assert code != 0, (delay, err)  # (-n, or 1 where Python was still starting)
            continue
        assert code == 128 + sig, (delay, code, err)  # polyrl's own exit
        assert status["state"] == "interrupted", (delay, status)
        assert status["signal"] == sig.name and status["env_step"] < 100_000
        assert "Traceback" not in err, (delay, err)
        assert err.splitlines()[-1].startswith(
            f"polyrl train: interrupted by {sig.name} at env step"
        )
