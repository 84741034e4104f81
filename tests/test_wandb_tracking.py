"""``polyrl train --track`` writes a real W&B run (wandb's offline mode, no account or
network) whose history holds what TensorBoard got: the evaluation returns at the steps
metrics.csv has them. The offline run is read back from its .wandb file."""

from __future__ import annotations

import csv
import json
import os
import struct
import subprocess
import sys
from pathlib import Path

import pytest
from wandb.proto import wandb_internal_pb2

from polyrl.cli.main import main
from polyrl.integrations.wandb_tracking import run_id

pytestmark = pytest.mark.slow

RUN = [
    "train", "--env", "Pendulum-v1", "--explorer", "gaussian", "--agent", "ddpg",
    "--preset", "fast", "--steps", "1500", "--learning-starts", "500", "--eval-every", "500",
    "--eval-episodes", "2", "--hidden-sizes", "32,32", "--no-progress",
]  # fmt: skip


def _records(path: Path):
    """The protobuf records of a .wandb file: wandb's header (":W&B", magic, version),
    then a LevelDB-style log of 32 KiB blocks, each record in chunks of a 7-byte header
    (crc32, length, type: 1 full, 2 first, 3 middle, 4 last). wandb ships no reader."""
    data = path.read_bytes()
    assert data[:4] == b":W&B"
    block, header, pos, pending = 32 * 1024, 7, 7, b""
    while pos + header <= len(data):
        if block - pos % block < header:  # a block's tail too short for a header: padding
            pos += block - pos % block
            continue
        _, length, kind = struct.unpack("<IHB", data[pos : pos + header])
        pending += data[pos + header : pos + header + length]
        pos += header + length
        if kind in (1, 4):
            record = wandb_internal_pb2.Record()
            record.ParseFromString(pending)
            pending = b""
            yield record


def test_a_tracked_run_writes_a_wandb_run_whose_history_has_the_evaluations(tmp_path):
    env = {**os.environ, "WANDB_MODE": "offline", "WANDB_DIR": str(tmp_path),
           "WANDB_SILENT": "true"}  # fmt: skip
    track = ["--track", "--track-project", "polyrl-test", "--track-tags", "dense,check"]
    out = tmp_path / "run"
    done = subprocess.run(
        [sys.executable, "-m", "polyrl", *RUN, *track, "--out", str(out)],
        env=env, cwd=tmp_path, capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    [wandb_file] = (tmp_path / "wandb").glob(f"offline-run-*-{run_id(out)}/run-*.wandb")
    records = list(_records(wandb_file))

    [run] = [r.run for r in records if r.WhichOneof("record_type") == "run"]
    assert run.project == "polyrl-test" and list(run.tags) == ["dense", "check"]
    config = {item.key: json.loads(item.value_json) for item in run.config.update}
    assert config["loop"]["env"] == "Pendulum-v1" and config["agent"]["hidden_sizes"] == [32, 32]

    history = {}
    for r in records:
        if r.WhichOneof("record_type") == "history":
            items = {  # a key with "/" is stored as its parts
                item.key or "/".join(item.nested_key): json.loads(item.value_json)
                for item in r.history.item
            }
            if "eval/return_mean" in items:
                history[int(items["global_step"])] = items["eval/return_mean"]
    with open(out / "metrics.csv", newline="") as f:
        rows = {int(r["env_step"]): float(r["eval_return"]) for r in csv.DictReader(f)}
    assert sorted(history) == [500, 1000, 1500]  # every evaluation, the rows' included
    for step, value in rows.items():  # float32 in the events: 1e-6 relative
        assert history[step] == pytest.approx(value, rel=1e-6)


def test_a_tracking_option_without_track_is_refused(tmp_path, capsys):
    assert main([*RUN, "--track-project", "p", "--out", str(tmp_path / "run")]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line == "polyrl train: error: --track-project needs --track"
    assert not (tmp_path / "run").exists()


def _wandb_run(tmp_path: Path, out: Path):
    [wandb_file] = (tmp_path / "wandb").glob(f"offline-run-*-{run_id(out)}/run-*.wandb")
    [run] = [r.run for r in _records(wandb_file) if r.WhichOneof("record_type") == "run"]
    return run


OFFLINE = {"WANDB_MODE": "offline", "WANDB_SILENT": "true"}


def test_a_config_file_s_track_table_tracks_its_run_and_flags_override_it(tmp_path):
    config = tmp_path / "run.toml"
    config.write_text('[track]\nproject = "from-file"\ngroup = "g1"\ntags = ["a", "b"]\n')
    out = tmp_path / "run"
    done = subprocess.run(
        [sys.executable, "-m", "polyrl", *RUN, "--config", str(config), "--track-group", "g2",
         "--out", str(out)],
        env={**os.environ, **OFFLINE, "WANDB_DIR": str(tmp_path)}, cwd=tmp_path,
        capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    run = _wandb_run(tmp_path, out)
    assert (run.project, run.run_group, list(run.tags)) == ("from-file", "g2", ["a", "b"])


def test_a_sweep_file_s_track_table_tracks_every_run_grouped_by_the_sweep(tmp_path, sweep_file):
    file = sweep_file('explorer = ["gaussian"]\nagent = ["ddpg"]\nseed = [0, 1]', steps=600,
                      learning_starts=200)  # fmt: skip
    file.write_text(file.read_text() + '\n[track]\nproject = "sweeps"\n')
    out = tmp_path / "sweep"
    done = subprocess.run(
        [sys.executable, "-m", "polyrl", "sweep", str(file), "--out", str(out), "--workers", "1",
         "--no-progress"],
        env={**os.environ, **OFFLINE, "WANDB_DIR": str(tmp_path)}, cwd=tmp_path,
        capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    for seed in (0, 1):
        run = _wandb_run(tmp_path, out / "runs" / f"gaussian__ddpg__seed={seed}")
        assert (run.project, run.run_group) == ("sweeps", "sweep")  # the file's name


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ('project = "p"\nprojet = "q"', "unknown [track] key 'projet'; did you mean 'project'"),
        ('tags = "a"', "[track] tags must be a list of strings"),
        ('project = ""', "track project must be a non-empty string"),
    ],
)
def test_a_bad_track_table_is_refused_before_anything_runs(table, message, tmp_path, capsys):
    config = tmp_path / "run.toml"
    config.write_text(f"[track]\n{table}\n")
    assert main([*RUN, "--config", str(config), "--out", str(tmp_path / "run")]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"polyrl train: error: config file {str(config)!r}: ")
    assert message in line, line
    assert not (tmp_path / "run").exists()
