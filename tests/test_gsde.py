"""gSDE as a baseline: ``--agent sb3-sac --explorer gsde`` runs SB3's SAC with
``use_sde=True`` and its ``sde_sample_freq``, reports as "gsde + sb3-sac", and is refused
wherever polyrl would have to drive it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import polyrl
from polyrl.cli.main import main
from polyrl.experiments.grid import expand
from polyrl.experiments.sweep_file import load_sweep
from polyrl.reporting.methods import group_by_method
from polyrl.reporting.run_records import RunRecord

TINY = [
    "--env", "Pendulum-v1", "--steps", "300", "--eval-every", "150", "--eval-episodes", "1",
    "--batch-size", "32", "--hidden-sizes", "32,32", "--learning-starts", "100",
    "--random-steps", "50", "--no-progress",
]  # fmt: skip


def test_sb3_sac_with_gsde_trains_with_its_sample_freq_and_reports_as_its_own_method(tmp_path):
    gsde, own = tmp_path / "gsde", tmp_path / "sac"
    args = ["train", "--agent", "sb3-sac", *TINY]
    assert main([*args, "--explorer", "gsde", "--sde-sample-freq", "8", "--out", str(gsde)]) == 0
    assert main([*args, "--out", str(own)]) == 0

    config = json.loads((gsde / "config.json").read_text())["config"]
    assert config["loop"]["explorer"] == "gsde" and config["explorer"] == {"sde_sample_freq": 8}
    model = polyrl.load(gsde).model  # the trained SAC itself
    assert model.use_sde and model.sde_sample_freq == 8 and model.use_sde_at_warmup
    assert not polyrl.load(own).model.use_sde

    assert main(["report", str(gsde), str(own), "--out", str(tmp_path / "report")]) == 0
    text = (tmp_path / "report" / "report.md").read_text()
    # SAC's own exploration (uniform random_steps, then its samples) is "none", as the
    # JAX sac with no strategy.
    assert "gsde + sb3-sac" in text and "none + sb3-sac" in text


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["train", "--agent", "ddpg", "--explorer", "gsde"], "runs with agent sb3-sac only"),
        (["train", "--agent", "sb3-td3", "--explorer", "gsde"], "not with sb3-td3"),
        (["train", "--agent", "sb3-sac", "--explorer", "gsde", "--sde-sample-freq", "0"], ">= 1"),
        (["explore", "--explorer", "gsde", "--env", "Swimmer-v5"], "not with a strategy polyrl"),
    ],
)
def test_gsde_is_refused_where_polyrl_would_drive_it_and_nothing_is_written(
    args, message, tmp_path, capsys
):
    out = tmp_path / "never"
    assert main([*args, *TINY[:2], "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_a_sweep_refuses_gsde_with_polyrls_own_learners(tmp_path):
    # Sweeps run polyrl's learners only, so far; with them gSDE cannot run.
    path = tmp_path / "sweep.toml"
    path.write_text('[grid]\nenv = ["Pendulum-v1"]\nexplorer = ["gsde"]\nagent = ["sac"]\n')
    with pytest.raises(ValueError, match="runs with agent sb3-sac only, not with sac"):
        expand(load_sweep(path))


def test_runs_differing_in_an_env_kwarg_are_methods_named_by_it():
    def run(threshold: float, seed: int) -> RunRecord:
        loop = {
            "env": "polyrl/SparseHopper-v0",
            "seed": seed,
            "env_kwargs": {"threshold": threshold},
        }
        return RunRecord(
            path=Path(f"r{threshold}{seed}"), env=loop["env"], explorer="gsde", agent="sb3-sac",
            seed=seed, config={"loop": loop}, eval_steps=np.array([1]),
            eval_returns=np.array([0.0]), results=f"{threshold}{seed}",
        )  # fmt: skip

    methods = group_by_method([run(0.5, 0), run(0.5, 1), run(1.0, 0)])
    assert {k: len(v) for k, v in methods.items()} == {
        "gsde + sb3-sac (threshold=0.5)": 2,
        "gsde + sb3-sac (threshold=1.0)": 1,
    }
