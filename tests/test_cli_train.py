"""``polyrl train`` end to end on Hopper-v5, and every kind of bad input it refuses."""

from __future__ import annotations

import dataclasses
import io
import json

import numpy as np
import pytest
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from polyrl.agents import learner_names
from polyrl.cli.main import main
from polyrl.explore import explorer_names
from polyrl.settings import LoopConfig
from polyrl.settings.schema import agent_fields, explorer_params
from polyrl.training import METRICS_COLUMNS, RunDirectory

# A few thousand steps of Algorithm 1 on Hopper-v5 with small networks: two cycles of
# 1000 exploration and 1000 DDPG steps, evaluated twice.
HOPPER = [
    "train", "--env", "Hopper-v5", "--explorer", "polyrl", "--agent", "ddpg",
    "--preset", "fast", "--steps", "3000", "--seed", "0",
    "--exploration-steps", "1000", "--policy-steps", "1000", "--block-size", "500",
    "--learning-starts", "500", "--hidden-sizes", "32,32", "--batch-size", "32",
    "--eval-every", "1500", "--eval-episodes", "2", "--eval-max-steps", "200",
    "--log-every", "500", "--checkpoint-every", "1000",
]  # fmt: skip


def test_train_on_hopper_writes_the_whole_run_directory(tmp_path, capsys) -> None:
    out = tmp_path / "hopper"
    assert main([*HOPPER, "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "3000 env steps" in captured.out
    assert "step/s" in captured.err and "eval=" in captured.err  # the progress bar

    run = RunDirectory(out)
    assert run.status()["state"] == "completed"
    config = json.loads((out / "config.json").read_text())
    assert config["config"]["loop"]["env"] == "Hopper-v5"
    assert {"polyrl", "jax", "mujoco", "gymnasium"} <= set(config["versions"])

    rows = run.read_metrics()
    assert tuple(rows[0]) == METRICS_COLUMNS
    assert [int(r["env_step"]) for r in rows] == list(range(500, 3001, 500))
    assert {r["phase"] for r in rows} == {"explore", "policy"}
    evals = [float(r["eval_return"]) for r in rows if r["eval_return"]]
    assert len(evals) == 2 and all(np.isfinite(evals))
    assert all(float(r["sps"]) > 0 for r in rows)
    # The exploration phase trains the critic only: no actor loss there once training ran.
    explore = [r for r in rows if r["phase"] == "explore" and r["critic_loss"]]
    assert explore and all(r["actor_loss"] == "nan" for r in explore)

    exploration = run.read_exploration()
    assert exploration["action"].shape == (2000, 3) and exploration["obs"].shape == (2000, 11)
    assert np.all(np.abs(exploration["action"]) <= 1.0)  # inside Hopper's action box
    assert set(np.unique(exploration["cycle"])) == {0, 1}
    assert (out / "checkpoint.npz").stat().st_size > 0

    events = EventAccumulator(str(out / "tensorboard"))
    events.Reload()
    assert [e.step for e in events.Scalars("eval/return_mean")] == [1500, 3000]
    assert [e.value for e in events.Scalars("eval/return_mean")] == pytest.approx(evals)


def _refused(argv: list[str], capsys, *phrases: str) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("polyrl train: error:"), err
    for phrase in phrases:
        assert phrase in err, err
    return err


@pytest.mark.parametrize(
    ("args", "phrases"),
    [
        (["--env", "Hoper-v5"], ["unknown env 'Hoper-v5'", "did you mean 'Hopper-v5'"]),
        (["--env", "CartPole-v1"], ["Discrete action space", "Box"]),
        (["--actor-lr", "0"], ["actor_lr must be > 0"]),
        (["--critic-lr", "nan"], ["critic_lr must be finite"]),
        (["--steps", "0"], ["steps must be an integer >= 1"]),
        (["--exploration-steps", "-3"], ["exploration_steps must be an integer >= 1"]),
        (["--batch-size", "0"], ["batch_size must be an integer >= 1"]),
        (["--persistence-length", "-0.1"], ["persistence_length must be > 0"]),
        (["--explorer", "gausian"], ["did you mean 'gaussian'"]),
    ],
)
def test_bad_input_is_refused_and_nothing_is_written(tmp_path, capsys, args, phrases) -> None:
    out = tmp_path / "run"
    _refused(["train", "--preset", "fast", *args, "--out", str(out)], capsys, *phrases)
    assert not out.exists()


def test_bad_toml_is_refused_with_line_and_closest_key(tmp_path, capsys) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("steps = 100\n[agent]\ncritic_lr = 1e-3 x\n")
    out = tmp_path / "run"
    _refused(["train", "--config", str(bad), "--out", str(out)], capsys, "line 3, column")
    bad.write_text("eval_evry = 100\n")
    _refused(["train", "--config", str(bad), "--out", str(out)], capsys, "'eval_every'")
    assert not out.exists()


SHORT = [
    "train", "--env", "Pendulum-v1", "--explorer", "gaussian", "--preset", "fast",
    "--steps", "400", "--learning-starts", "100", "--hidden-sizes", "16,16",
    "--eval-every", "400", "--eval-episodes", "1", "--eval-max-steps", "50",
    "--log-every", "200", "--no-progress",
]  # fmt: skip


def test_completed_run_is_not_overwritten_unless_forced(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    assert main([*SHORT, "--out", str(out)]) == 0
    before = (out / "metrics.csv").read_bytes()
    _refused([*SHORT, "--out", str(out)], capsys, "holds a completed run", "--force")
    assert (out / "metrics.csv").read_bytes() == before
    assert main([*SHORT, "--seed", "1", "--out", str(out), "--force"]) == 0
    assert json.loads((out / "config.json").read_text())["config"]["loop"]["seed"] == 1


def test_resume_refuses_a_corrupt_or_mismatched_checkpoint(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    assert main([*SHORT, "--out", str(out)]) == 0
    ckpt = out / "checkpoint.npz"
    good = ckpt.read_bytes()
    (out / "status.json").write_text('{"state": "running"}')
    metrics = (out / "metrics.csv").read_bytes()

    ckpt.write_bytes(good[: len(good) // 2])
    _refused(["train", "--resume", str(out)], capsys, "is corrupt")
    ckpt.write_bytes(b"not a checkpoint at all")
    _refused(["train", "--resume", str(out)], capsys, "is corrupt", "delete it to restart")

    with np.load(io.BytesIO(good), allow_pickle=False) as data:
        arrays = {name: data[name] for name in data.files}
    meta = json.loads(arrays["__meta__"].tobytes())
    meta["config"]["loop"]["seed"] = 99
    arrays["__meta__"] = np.frombuffer(json.dumps(meta).encode(), np.uint8)
    np.savez(ckpt, **arrays)
    _refused(["train", "--resume", str(out)], capsys, "another configuration", "loop.seed")
    assert (out / "metrics.csv").read_bytes() == metrics  # nothing rewritten

    _refused(["train", "--resume", str(tmp_path / "nowhere")], capsys, "no such run directory")
    _refused(["train", "--resume", str(out), "--steps", "5"], capsys, "--resume takes")


def test_help_lists_every_setting_with_its_default(capsys) -> None:
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    flags = [f.name for f in dataclasses.fields(LoopConfig)]
    flags += [name for agent in learner_names() for name in agent_fields(agent)]
    flags = [{"wrappers": "wrapper"}.get(f, f) for f in flags]  # one --wrapper each
    for flag in flags:
        assert f"--{flag.replace('_', '-')}" in text, flag
    assert "--wrapper-kwargs KEY=VALUE" in text
    for strategy in explorer_names():
        for name, default in explorer_params(strategy).items():
            # A table of settings is set in the config file, and the help says so, naming
            # it as the file does (vime's noise_params); a flag has dashes.
            shown = f"{strategy}'s {name}" if isinstance(default, dict) else name.replace("_", "-")
            assert shown in text, (strategy, name)
    assert (
        "--exploration-steps N E: exploration-phase steps per cycle [fast: 2000, paper: "
        "20000, polyrl: 20000]" in text
    )
    assert "--batch-size N minibatch size [fast: 128, paper: 32, polyrl: 32]" in text


def test_config_file_settings_reach_the_run_and_the_command_line_wins(tmp_path) -> None:
    settings = tmp_path / "run.toml"
    settings.write_text("steps = 300\nseed = 5\n[agent]\nhidden_sizes = [8, 8]\ntau = 0.01\n")
    out = tmp_path / "run"
    assert main([*SHORT, "--config", str(settings), "--seed", "6", "--out", str(out)]) == 0
    config = json.loads((out / "config.json").read_text())["config"]
    assert config["loop"]["seed"] == 6 and config["agent"]["tau"] == 0.01
    # SHORT's own --steps and --hidden-sizes are command-line values too: they win.
    assert config["loop"]["steps"] == 400 and config["agent"]["hidden_sizes"] == [16, 16]
