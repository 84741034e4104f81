"""Every file of a run directory is read as untrusted: planted pickles never run, archives
that declare gigabytes are refused before they are decompressed, and a policy file's
fields are checked like a config's. Each refusal is one line naming the file.

The zip bombs are real: a member whose deflate stream expands to what it declares
(10 GiB of zeros, repeated fully-flushed deflate blocks, so that the file is ~10 MB and
is made in a second). Their CRC is left 0, since a CRC is checked only once a member has
been decompressed whole, which is what the reader must never begin.
"""

from __future__ import annotations

import base64
import json
import os
import pickle
import shutil
import subprocess
import sys
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest

import polyrl
from polyrl.agents.policy_metadata import MAX_PARAMS
from polyrl.bounded_read import read_npz
from polyrl.cli.main import main
from polyrl.integrations import SB3_MODEL
from polyrl.training.run_dir import RunDirectory

GiB = 1 << 30
_CHUNK = 64 << 20


def plant_bomb(archive: Path, name: str, size: int = 10 * GiB) -> None:
    """Append to zip ``archive`` a deflated .npy member ``name`` of ``size`` bytes
    (a float64 array of zeros, as its header says)."""
    header = _npy_header(size)
    compressor = zlib.compressobj(9, zlib.DEFLATED, -15)
    head = compressor.compress(header) + compressor.flush(zlib.Z_FULL_FLUSH)
    zeros = bytes(_CHUNK)
    block = compressor.compress(zeros) + compressor.flush(zlib.Z_FULL_FLUSH)
    chunks = (size - len(header)) // _CHUNK
    rest = (size - len(header)) - chunks * _CHUNK
    tail = compressor.compress(bytes(rest)) + compressor.flush()
    with zipfile.ZipFile(archive, "a") as zf:
        info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
        info.compress_type = zipfile.ZIP_DEFLATED
        info.file_size = size
        info.compress_size = len(head) + chunks * len(block) + len(tail)
        info.CRC = 0
        zf.fp.seek(zf.start_dir)
        info.header_offset = zf.fp.tell()
        zf.fp.write(info.FileHeader(zip64=True))
        zf.fp.write(head)
        for _ in range(chunks):
            zf.fp.write(block)
        zf.fp.write(tail)
        zf.start_dir = zf.fp.tell()
        zf.filelist.append(info)
        zf.NameToInfo[name] = info
        zf._didModify = True
    assert archive.stat().st_size < 20 * (1 << 20)


def _npy_header(size: int) -> bytes:
    """A .npy v2 header of a float64 vector filling ``size`` bytes with its header."""
    for _ in range(2):  # the header's length depends on the shape's digits
        shape = (size - 128) // 8
        text = f"{{'descr': '<f8', 'fortran_order': False, 'shape': ({shape},), }}"
        text = text.ljust(128 - 12 - 1) + "\n"
        header = b"\x93NUMPY\x02\x00" + len(text).to_bytes(4, "little") + text.encode()
    assert len(header) == 128
    return header


def run_cli(*argv: str) -> tuple[int, str, int]:
    """(exit status, stderr less its last line, peak RSS in bytes) of ``polyrl ARGV`` in a
    fresh process that reports its own peak RSS on stderr's last line."""
    code = (
        "import sys\n"
        "from polyrl.cli.main import main\n"
        "try:\n    rc = main(sys.argv[1:])\n"
        "finally:\n"
        # VmHWM, this process's own peak: ru_maxrss keeps the forking parent's across exec
        "    hwm = [ln for ln in open('/proc/self/status') if ln.startswith('VmHWM')]\n"
        "    print(int(hwm[0].split()[1]) * 1024, file=sys.stderr)\n"
        "sys.exit(rc)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, *argv], capture_output=True, text=True, timeout=300
    )
    *lines, rss = done.stderr.strip().splitlines()
    return done.returncode, "\n".join(lines), int(rss)


def refused_in_one_line(rc: int, err: str, *parts: str) -> None:
    assert rc == 2, err
    assert "\n" not in err and "Traceback" not in err, err
    for part in parts:
        assert part in err, err


# --- archives -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def checkpointed(tmp_path_factory, tiny_run):
    """A tiny Algorithm 1 run with exploration parts and a checkpoint."""
    out = tmp_path_factory.mktemp("untrusted") / "run"
    tiny_run(out, explorer="polyrl", steps=300, checkpoint_every=100, exploration_steps=100,
             policy_steps=100, learning_starts=50)  # fmt: skip
    return out


@pytest.mark.slow
def test_a_checkpoint_declaring_10_gib_is_refused_before_it_is_decompressed(checkpointed, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(checkpointed, run)
    plant_bomb(run / "checkpoint.npz", "a9999.npy")
    rc, err, rss = run_cli("train", "--resume", str(run))
    refused_in_one_line(rc, err, "checkpoint.npz", "a9999.npy", "10,240.0 MiB", "not read")
    assert rss < GiB


def test_an_exploration_part_declaring_10_gib_is_refused(checkpointed, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(checkpointed, run)
    part = sorted((run / "exploration").glob("part-*.npz"))[0]
    plant_bomb(part, "obs2.npy")
    with pytest.raises(ValueError, match=r"part-00000\.npz.*'obs2\.npy'.*over the"):
        RunDirectory(run).read_exploration()


def test_an_npz_member_whose_header_disagrees_with_its_size_is_refused(tmp_path):
    path = tmp_path / "x.npz"
    np.savez(path, a=np.zeros(10))
    with zipfile.ZipFile(path) as zf:
        data = zf.read("a.npy").replace(b"(10,)", b"(99,)")
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("a.npy", data)
    with pytest.raises(ValueError, match=r"'a\.npy' declares .* but its header's float64"):
        read_npz(path, 1 << 20)
    np.savez(path, a=np.array([object()], dtype=object), allow_pickle=True)
    with pytest.raises(ValueError, match=r"'a\.npy' holds object data"):
        read_npz(path, 1 << 20)
    np.savez(path, b=np.arange(5))
    assert read_npz(path, 1 << 20)["b"].tolist() == [0, 1, 2, 3, 4]


def test_checkpoint_arrays_of_another_shape_or_dtype_are_refused_at_load(checkpointed, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(checkpointed, run)
    arrays = dict(np.load(run / "checkpoint.npz"))
    # The first array of the learner's parameters, widened by one column.
    name = next(k for k, a in arrays.items() if a.ndim == 2 and a.shape[1] == 16)
    arrays[name] = np.zeros((arrays[name].shape[0], 17), arrays[name].dtype)
    np.savez(run / "checkpoint.npz", **arrays)
    with pytest.raises(ValueError, match=r"cannot be restored: .*shape \(\d+, 17\).*\(\d+, 16\)"):
        polyrl.resume(run, progress=False)


# --- SB3 models -----------------------------------------------------------------------


class Payload:
    """Unpickled, it touches ``marker``."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def plant_pickle(model: Path, key: str, marker: Path) -> None:
    """Rewrite ``model``'s data JSON with ``key`` set to a serialized ``Payload``."""
    with zipfile.ZipFile(model) as zf:
        members = {info.filename: zf.read(info) for info in zf.infolist()}
    data = json.loads(members["data"])
    data[key] = {":serialized:": base64.b64encode(pickle.dumps(Payload(marker))).decode()}
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(model, "w") as zf:
        for name, content in members.items():
            zf.writestr(name, content)


@pytest.fixture(scope="module")
def sb3_runs(tmp_path_factory):
    """A finished run of each SB3 agent, tiny."""
    root = tmp_path_factory.mktemp("sb3")
    runs = {}
    for agent in ("sb3-ddpg", "sb3-td3", "sb3-sac", "sb3-trpo"):
        tiny = {} if agent == "sb3-trpo" else {"learning_starts": 50, "random_steps": 50}
        polyrl.train(
            "Pendulum-v1", out=root / agent, agent=agent, preset="fast", steps=100,
            eval_every=100, eval_episodes=1, eval_max_steps=20, batch_size=16,
            hidden_sizes=(8, 8), progress=False, **tiny,
        )  # fmt: skip
        runs[agent] = root / agent
    return runs


@pytest.mark.parametrize("agent", ["sb3-ddpg", "sb3-td3", "sb3-sac", "sb3-trpo"])
def test_a_pickle_planted_in_an_sb3_model_never_runs(sb3_runs, agent, tmp_path, capsys):
    marker = tmp_path / "ran"
    # A new key: refused, naming it.
    run = tmp_path / "new-key"
    shutil.copytree(sb3_runs[agent], run)
    plant_pickle(run / SB3_MODEL, "evil", marker)
    assert main(["evaluate", str(run), "--episodes", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "serialized (pickled) entries" in err and "evil" in err, err
    with pytest.raises(ValueError, match="evil"):
        polyrl.load(run)
    # A key SB3 does write (the observation space): polyrl rebuilds it and never reads it.
    run = tmp_path / "known-key"
    shutil.copytree(sb3_runs[agent], run)
    plant_pickle(run / SB3_MODEL, "observation_space", marker)
    policy = polyrl.load(run)
    assert policy.act(np.zeros(3)).shape == (1,)
    assert not marker.exists()


def test_an_sb3_model_declaring_10_gib_is_refused(sb3_runs, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(sb3_runs["sb3-ddpg"], run)
    plant_bomb(run / SB3_MODEL, "policy.optimizer.pth")
    rc, err, rss = run_cli("evaluate", str(run), "--episodes", "1")
    refused_in_one_line(rc, err, SB3_MODEL, "policy.optimizer.pth", "not read")
    assert rss < GiB
    shutil.copy(sb3_runs["sb3-ddpg"] / SB3_MODEL, run / SB3_MODEL)
    with zipfile.ZipFile(run / SB3_MODEL, "a") as zf:
        zf.writestr("../outside.py", b"print('hi')")
    with pytest.raises(ValueError, match=r"'\.\./outside\.py' which this file never holds"):
        polyrl.load(run)


# --- policy files ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def policy_run(tmp_path_factory, tiny_run):
    out = tmp_path_factory.mktemp("policy") / "run"
    tiny_run(out, explorer="gaussian", steps=200, learning_starts=100, eval_every=200)
    return out


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("hidden_sizes", [0, 0], "hidden_sizes must be an integer >= 1, got 0"),
        ("hidden_sizes", [-5], "hidden_sizes must be an integer >= 1, got -5"),
        ("hidden_sizes", [], "non-empty list"),
        ("hidden_sizes", [200000, 200000], f"policy files hold at most {MAX_PARAMS:,}"),
        ("obs_dim", 10**9, f"policy files hold at most {MAX_PARAMS:,}"),
        ("obs_dim", 3.7, "expected an integer, got 3.7"),
        ("obs_dim", "3", "expected an integer, got '3'"),
        ("action_low", [0.0, 1.0], "action_low must be a list of 1 numbers"),
        ("learner", "ppo", "unknown learner 'ppo'"),
    ],
)
def test_a_policy_json_field_out_of_range_is_refused_in_one_line(
    policy_run, tmp_path, capsys, field, value, message
):
    run = tmp_path / "run"
    shutil.copytree(policy_run, run)
    path = run / "policy-final.json"
    data = json.loads(path.read_text())
    data[field] = value
    path.write_text(json.dumps(data))
    assert main(["evaluate", str(path), "--episodes", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and message in err and "policy-final.json" in err, err


def test_a_policy_msgpack_larger_than_its_network_is_refused_before_it_is_read(
    policy_run, tmp_path
):
    run = tmp_path / "run"
    shutil.copytree(policy_run, run)
    params = run / "policy-final.msgpack"
    with open(params, "r+b") as f:
        f.truncate(10 * GiB)  # sparse: no disk is used
    rc, err, rss = run_cli("evaluate", str(run / "policy-final.json"), "--episodes", "1")
    refused_in_one_line(rc, err, "policy-final.msgpack", "10 GiB", "it is not read")
    assert rss < GiB


# --- what a killed writer leaves --------------------------------------------------------


def test_temporary_files_of_a_killed_writer_go_at_the_next_resume_and_force(
    checkpointed, tmp_path, tiny_run
):
    run = tmp_path / "run"
    shutil.copytree(checkpointed, run)
    left = [
        run / ".checkpoint.npz.0123456789abcdef.tmp",
        run / ".metrics.csv.fedcba9876543210.tmp",
        run / "exploration" / ".part-00009.npz.00112233aabbccdd.tmp",
    ]
    kept = [run / ".notes.tmp", run / "checkpoint.npz.0123456789abcdef.tmp"]  # not ours
    for path in left + kept:
        path.write_bytes(b"x" * 100)
    polyrl.resume(run, progress=False)
    assert [p.exists() for p in left] == [False] * 3 and all(p.exists() for p in kept)
    for path in left:
        path.write_bytes(b"x")
    tiny_run(run, explorer="gaussian", force=True)
    assert [p.exists() for p in left] == [False] * 3 and all(p.exists() for p in kept)


# --- output folders that cannot be ----------------------------------------------------


@pytest.mark.parametrize(
    ("out", "message"),
    [
        # Refused by permission as a user, by the attempt to make a file as root.
        ("/proc/x", "cannot be written"),
        ("/proc", "cannot be written"),
        ("/sys/kernel/x", "cannot be written"),
        ("LONG/run", "has a folder name of 300 bytes; this filesystem takes names of up to 255"),
    ],
)
def test_an_out_where_no_file_can_be_made_is_refused_in_one_line(
    checkpointed, tmp_path, capsys, out, message
):
    out = out.replace("LONG", str(tmp_path / ("a" * 300)))
    for argv in (
        ["report", str(checkpointed), "--out", out],
        ["train", "--env", "Pendulum-v1", "--steps", "10", "--out", out],
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert "\n" not in err and message in err and f"--out {out!r}" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_seed_beyond_int64_is_refused_before_anything_is_written(tmp_path, capsys, tiny_run):
    out = tmp_path / "run"
    for seed in (2**63, 2**64):
        assert main(["train", "--env", "Pendulum-v1", "--seed", str(seed), "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert err == f"polyrl train: error: seed must be an integer in [0, 2**63 - 1], got {seed}"
    assert not out.exists()
    # The largest seed trains to the end, its TensorBoard hyperparameters written.
    assert tiny_run(out, explorer="gaussian", seed=2**63 - 1).env_step == 400


def test_an_out_inside_another_run_directory_is_refused(checkpointed, tmp_path, capsys):
    run = tmp_path / "run"
    shutil.copytree(checkpointed, run)
    before = sorted(p.name for p in run.iterdir())
    inner = run / "tensorboard" / "inner"
    assert main(["train", "--env", "Pendulum-v1", "--steps", "10", "--out", str(inner)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        f"polyrl train: error: --out {str(inner)!r} lies inside the run directory "
        f"{str(run.resolve())!r}; choose a folder outside it"
    )
    assert sorted(p.name for p in run.iterdir()) == before and not inner.exists()


def test_python_dash_m_polyrl_imports_nothing_from_the_folder_it_runs_in(tmp_path):
    (tmp_path / "planted.py").write_text(f"open({str(tmp_path / 'ran')!r}, 'w').close()\n")
    done = subprocess.run(
        [sys.executable, "-m", "polyrl", "train", "--env", "planted:Env-v0", "--out", "o"],
        cwd=tmp_path, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2
    assert "cannot import module 'planted'" in done.stderr
    assert not (tmp_path / "ran").exists()


def test_a_config_file_that_is_not_utf8_is_refused_naming_it(tmp_path, capsys):
    config = tmp_path / "c.toml"
    config.write_bytes(b'env = "Pendulum-v1"\nsteps = 10 # \xff\n')
    assert main(["train", "--config", str(config), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        f"polyrl train: error: config file {str(config)!r} is not UTF-8 text "
        "(byte 33: invalid start byte)"
    )
    assert not (tmp_path / "o").exists()


def test_a_sweep_too_large_to_list_is_refused_with_its_size(tmp_path, capsys):
    path = tmp_path / "huge.toml"
    seeds, starts = list(range(1000)), list(range(100, 1100))
    path.write_text(
        f'[base]\nenv = "Pendulum-v1"\n[grid]\nseed = {seeds}\nlearning_starts = {starts}\n'
    )
    out = tmp_path / "sweep"
    assert main(["sweep", str(path), "--out", str(out), "--dry-run"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "has 1,000,000 points (1000 seed x 1000 learning_starts)" in err
    assert "at most 100,000" in err and not out.exists()


def test_more_evaluation_episodes_than_envs_can_be_built_are_refused(tmp_path, capsys):
    out = tmp_path / "run"
    assert (
        main(["train", "--env", "Pendulum-v1", "--eval-episodes", "100000", "--out", str(out)]) == 2
    )
    err = capsys.readouterr().err.strip()
    assert err == (
        "polyrl train: error: eval_episodes must be <= 1000 (each episode steps an env of its "
        "own, all at once), got 100000"
    )
    assert not out.exists()
