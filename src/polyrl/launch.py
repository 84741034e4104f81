"""Starting and resuming any run, polyrl's learners or another library's: the one entry.

``start_run`` trains a resolved config into a new run directory, ``resume_run``
continues one from its last checkpoint, and ``run_sweep_point`` does what a sweep's run
needs (resume it where it can, else start it over; a coverage run's pure exploration).
The API, the sweep worker and the benchmark start every run here. Each holds the run
directory's lock for the whole run (``polyrl.training.run_lock``), so a second process
is refused, naming the first; then the run's family (``TrainConfig.family``, chosen by
``polyrl.settings.choice``) trains it: polyrl's JAX learners
(``polyrl.training.jax_run``) or Stable-Baselines3's
(``polyrl.integrations.sb3_baselines``, imported only for its runs, so that JAX runs
never load torch). Both write the same run directory through the same lifecycle
(``polyrl.training.lifecycle``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from polyrl.integrations.sb3_learners import SB3
from polyrl.integrations.wandb_tracking import Tracking, tracked
from polyrl.settings import TrainConfig
from polyrl.settings.explore_config import ExploreConfig
from polyrl.settings.learners import JAX, declaration
from polyrl.training.exploration_run import run_exploration
from polyrl.training.idle import warn_if_idle
from polyrl.training.interruption import signals_held
from polyrl.training.lifecycle import RunResult
from polyrl.training.run_dir import CONFIG, RunDirectory
from polyrl.training.run_lock import held
from polyrl.video import require_video_encoder


def _start_jax(config: TrainConfig, run_dir: RunDirectory, **kwargs: Any) -> RunResult:
    from polyrl.training import jax_run  # imported when used: it imports JAX

    return jax_run.start(config, run_dir, **kwargs)


def _resume_jax(config: TrainConfig, run_dir: RunDirectory, **kwargs: Any) -> RunResult:
    from polyrl.training import jax_run

    return jax_run.resume(config, run_dir, **kwargs)


def _start_sb3(config: TrainConfig, run_dir: RunDirectory, **kwargs: Any) -> RunResult:
    if kwargs.pop("callback", None) is not None:
        agent = config.loop.agent
        raise ValueError(f"{agent} runs Stable-Baselines3's own loop and takes no callback")
    from polyrl.integrations.sb3_baselines import train_sb3  # torch, for these runs only

    return train_sb3(config, run_dir, **kwargs)


@dataclass(frozen=True)
class Family:
    """How the runs of one family of learners start, and resume (None: they keep no
    checkpoint and start over)."""

    start: Callable[..., RunResult]
    resume: Callable[..., RunResult] | None


FAMILIES: dict[str, Family] = {JAX: Family(_start_jax, _resume_jax), SB3: Family(_start_sb3, None)}


def start_run(
    config: TrainConfig,
    out: str | Path,
    *,
    force: bool = False,
    progress: bool = True,
    callback: Any = None,
    track: Tracking | None = None,
) -> RunResult:
    """Train ``config`` into the new run directory ``out`` (tracked in W&B where ``track``
    says where: ``polyrl.integrations.wandb_tracking``).

    Refused (ValueError, nothing written) where ``out`` already holds a run, unless
    ``force``, which removes that run's files first; and (``RunBusyError``) where another
    process is training in ``out``. ``callback`` (polyrl's learners only) is told of every
    evaluation and checkpoint (``polyrl.training.session.RunEvent``); returning False
    stops the run cleanly: status completed, with ``stopped`` saying why, and resumable.
    A run that will never train its learner or never use its strategy is warned of
    (``polyrl.training.idle``).
    """
    run_dir = RunDirectory(out)
    _refuse_nested(run_dir.path)
    _require_tools(config)
    with held(run_dir.path, "--out"):  # a live run is refused before its files are read
        if run_dir.holds_run_files() and not force:
            raise ValueError(_occupied(run_dir))
        family = FAMILIES[config.family]
        # any family: a run that never trains, never explores or never gets VIME's bonus
        warn_if_idle(config.loop, config.explorer)
        with signals_held(), tracked(track, run_dir.path, config.to_dict()):
            # from its first file on, a signal interrupts the run cleanly
            return family.start(config, run_dir, force=force, progress=progress, callback=callback)


def resume_run(
    out: str | Path, *, progress: bool = True, callback: Any = None, track: Tracking | None = None
) -> RunResult:
    """Continue the run in ``out`` from its last checkpoint (from the start if it has none).

    Refused (ValueError, nothing written) where ``out`` is not a run directory, its config
    is invalid, its family keeps no checkpoint, or its checkpoint is corrupt or belongs to
    another config; and (``RunBusyError``) where another process is training it.
    """
    run_dir = RunDirectory(out)
    if not run_dir.path.is_dir():
        raise ValueError(f"--resume {str(run_dir.path)!r}: no such run directory")
    with held(run_dir.path, "--resume"):
        config_dict = run_dir.read_config()
        config = TrainConfig.from_dict(config_dict)
        resume = FAMILIES[config.family].resume
        if resume is None:
            library = declaration(config.loop.agent).library
            raise ValueError(
                f"--resume {str(run_dir.path)!r} is a {library} run ({config.loop.agent}), "
                "which keeps no checkpoint and does not resume: train it again with --force"
            )
        if config.to_dict() != config_dict:
            raise ValueError(f"{run_dir.file(CONFIG)} does not hold a resolved config")
        _require_tools(config)
        with signals_held(), tracked(track, run_dir.path, config_dict):
            return resume(config, run_dir, progress=progress, callback=callback)


def run_sweep_point(
    config: TrainConfig | ExploreConfig,
    out: str | Path,
    *,
    callback: Any = None,
    track: Tracking | None = None,
) -> Any:
    """A sweep's run, whose lock the caller holds: resumed where it began and its family
    resumes, else trained from the start (over whatever a failed start left); a
    pure-exploration run (a study's coverage run) is taken whole. ``callback`` reaches
    the runs of families that resume (polyrl's own learners), which can stop cleanly;
    ``track`` tracks a training run in W&B."""
    if isinstance(config, ExploreConfig):
        return run_exploration(config, RunDirectory(out), force=True, progress=False)
    if FAMILIES[config.family].resume is None:
        return start_run(config, out, force=True, progress=False, track=track)
    if (Path(out) / CONFIG).exists():
        return resume_run(out, progress=False, callback=callback, track=track)
    return start_run(config, out, force=True, progress=False, callback=callback, track=track)


def _require_tools(config: TrainConfig) -> None:
    """Refuse a run whose settings need an optional package that is missing (the video
    encoder, for capture_video) before its directory is made."""
    if config.loop.capture_video:
        require_video_encoder()


def _refuse_nested(path: Path) -> None:
    """Refuse a run directory inside another run's: clearing or resuming either would
    touch the other's files."""
    for parent in path.resolve().parents:
        if (parent / CONFIG).is_file() and RunDirectory(parent).holds_run_files():
            raise ValueError(
                f"--out {str(path)!r} lies inside the run directory {str(parent)!r}; "
                "choose a folder outside it"
            )


def _occupied(run_dir: RunDirectory) -> str:
    """Why ``run_dir``, which holds a run not live (this process holds its lock), is
    refused as a new run's directory."""
    status = run_dir.status() or {}
    if status.get("state") == "completed":
        return (
            f"--out {str(run_dir.path)!r} holds a completed run; choose another "
            "directory or pass --force to overwrite it"
        )
    state = status.get("state", "no status").replace("running", "its process died")
    return (
        f"--out {str(run_dir.path)!r} holds an unfinished run ({state}); continue it "
        f"with --resume {str(run_dir.path)!r}, or pass --force to start it over"
    )
