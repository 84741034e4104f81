"""A run whose losses or actions go non-finite stops as "diverged at env step N", in one
line and in its status.json, which stays standard JSON."""

from __future__ import annotations

import pytest

from polyrl.cli.main import main

# Learning rates no network survives: the weights overflow within a few updates.
DIVERGING = [
    "train", "--env", "Pendulum-v1", "--preset", "fast", "--seed", "0",
    "--learning-starts", "100", "--hidden-sizes", "16,16", "--batch-size", "16",
    "--eval-episodes", "1", "--eval-max-steps", "50", "--log-every", "100",
    "--actor-lr", "1e10", "--critic-lr", "1e10", "--no-progress",
]  # fmt: skip
PLAIN = ["--explorer", "gaussian", "--steps", "600", "--eval-every", "300"]
POLYRL = [
    "--explorer", "polyrl", "--steps", "1200", "--exploration-steps", "300",
    "--policy-steps", "300", "--block-size", "100", "--eval-every", "1200",
]  # fmt: skip
LOOPS = {
    # The actor's next action is NaN: caught before it reaches the env.
    "plain": (PLAIN, "the action is not finite"),
    # The exploration phase trains the critic alone: its loss goes NaN first.
    "polyrl": (POLYRL, "the learner's critic_loss is nan"),
}


@pytest.mark.parametrize("loop", sorted(LOOPS))
def test_a_diverging_run_stops_and_says_at_which_env_step(
    tmp_path, capsys, strict_json, metrics_rows, loop
) -> None:
    args, cause = LOOPS[loop]
    out = tmp_path / loop
    assert main([*DIVERGING, *args, "--out", str(out)]) == 1
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("polyrl train: error: diverged at env step ")
    assert cause in line

    status = strict_json((out / "status.json").read_text())
    assert status["state"] == "failed"
    step = status["diverged_at"]
    assert line == f"polyrl train: error: {status['error'].removeprefix('DivergedError: ')}"
    assert f"diverged at env step {step}: " in status["error"]
    assert 100 < step < int(args[args.index("--steps") + 1])  # after learning began, not at the end
    # Every row written before it stopped has finite losses: nothing diverged got recorded.
    assert all("nan" not in r["critic_loss"] for r in metrics_rows(out))
    for name in ("config.json", "policy-best.json"):
        if (out / name).exists():
            strict_json((out / name).read_text())
