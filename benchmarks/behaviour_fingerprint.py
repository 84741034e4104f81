"""Fingerprints of fixed-seed runs, to show that a refactoring left behaviour unchanged.

Runs, through the command line, a 3000-step Pendulum-v1 run of each of ddpg+gaussian,
ddpg+polyrl (Algorithm 1), td3+ou, sac+pink and ddpg+polyrl-2021, and a Maze2D
``polyrl explore``. Each run's metrics.csv (less its timing columns) and exploration
arrays are hashed. ``--write FILE`` stores the hashes; ``--check FILE`` compares with
stored ones and exits 1 on any difference, naming it.

    python benchmarks/behaviour_fingerprint.py --write benchmarks/behaviour_fingerprint.json
    python benchmarks/behaviour_fingerprint.py --check benchmarks/behaviour_fingerprint.json

Fingerprints hold on one machine and one set of library versions: XLA's floating point
can differ between CPUs and jax releases.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from polyrl.training.run_dir import RunDirectory, result_cells

# name -> extra polyrl train arguments (fast preset, 3000 steps, seed 0)
RUNS = {
    "ddpg-gaussian": ["--agent", "ddpg", "--explorer", "gaussian"],
    "ddpg-polyrl": ["--agent", "ddpg", "--explorer", "polyrl"],
    "td3-ou": ["--agent", "td3", "--explorer", "ou"],
    "sac-pink": ["--agent", "sac", "--explorer", "pink"],
    "ddpg-polyrl-2021": ["--agent", "ddpg", "--explorer", "polyrl-2021"],
}
COMMON = [
    "--env", "Pendulum-v1", "--preset", "fast", "--steps", "3000", "--seed", "0",
    "--learning-starts", "500", "--exploration-steps", "600", "--policy-steps", "900",
    "--eval-every", "1000", "--eval-episodes", "2", "--log-every", "250",
    "--checkpoint-every", "1000", "--no-progress",
    # No uniform warm-up (TD3's and SAC's reference of 25k and 10k steps would fill these
    # 3000): the learners' own behaviour is what the fingerprints follow.
    "--random-steps", "0",
]  # fmt: skip
EXPLORE = [
    "explore", "--env", "polyrl/Maze2D-v0", "--explorer", "polyrl", "--steps", "5000",
    "--seed", "3", "--no-progress",
]  # fmt: skip


def _digest(*parts: bytes) -> str:
    h = hashlib.sha256()
    for part in parts:
        h.update(part)
    return h.hexdigest()[:16]


def metrics_digest(path: Path) -> str:
    with open(path, newline="") as f:
        rows = [result_cells(row) for row in csv.DictReader(f)]
    return _digest(json.dumps(rows, sort_keys=True).encode())


def exploration_digest(run: Path) -> str:
    data = RunDirectory(run).read_exploration()
    if not data:
        return "absent"
    return _digest(*(k.encode() + np.ascontiguousarray(data[k]).tobytes() for k in sorted(data)))


def polyrl(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "polyrl.cli.main", *args], check=True)


def fingerprints() -> dict[str, dict[str, str]]:
    out: dict[str, dict[str, str]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, extra in RUNS.items():
            run = Path(tmp) / name
            polyrl("train", *COMMON, *extra, "--out", str(run))
            out[name] = {
                "metrics": metrics_digest(run / "metrics.csv"),
                "exploration": exploration_digest(run),
            }
            print(name, out[name], flush=True)
        run = Path(tmp) / "maze-explore"
        polyrl(*EXPLORE, "--out", str(run))
        out["maze-explore"] = {"exploration": exploration_digest(run)}
        print("maze-explore", out["maze-explore"], flush=True)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", type=Path, metavar="FILE", help="store the fingerprints")
    group.add_argument("--check", type=Path, metavar="FILE", help="compare with stored ones")
    args = parser.parse_args()
    found = fingerprints()
    if args.write:
        args.write.write_text(json.dumps(found, indent=2, sort_keys=True) + "\n")
        print(f"wrote {args.write}")
        return 0
    expected = json.loads(args.check.read_text())
    differ = [
        f"{run}.{part}"
        for run in sorted(set(expected) | set(found))
        for part in sorted(set(expected.get(run, {})) | set(found.get(run, {})))
        if expected.get(run, {}).get(part) != found.get(run, {}).get(part)
    ]
    if differ:
        print("DIFFERENT:", ", ".join(differ))
        return 1
    print(f"identical: all {len(found)} fingerprints match {args.check}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
