"""polyrl from Python: train, resume, sweep, benchmark, tune, report and load, each in one
call.

    import polyrl
    run = polyrl.train("Hopper-v5", explorer="polyrl", agent="ddpg", preset="fast",
                       steps=20_000, seed=0, out="runs/h0")
    agent = run.agent                      # or polyrl.load("runs/h0")
    action, _ = agent.predict(obs, deterministic=True)

Every setting of ``polyrl train`` is a keyword argument of ``train``, named as its flag
(``learning_starts=1000``, ``hidden_sizes=(64, 64)``, ``persistence_length=0.04``) and
validated the same way; a strategy's setting named like a loop setting takes the
prefix ``explorer_`` (``explorer_steps``), as its flag does. The command line calls these
same functions. Importing this module loads neither JAX nor torch: each function imports
what it runs when it is called.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from polyrl.checks import require_output_dir
from polyrl.integrations.wandb_tracking import Tracking
from polyrl.settings import DEFAULT_PRESET, get_preset, load_toml, resolve_config
from polyrl.settings.config_file import load_track_table
from polyrl.settings.keywords import split_keywords
from polyrl.settings.merge import Sections


@dataclass(frozen=True)
class Run:
    """A finished (or stopped) run.

    Attributes:
        path: its run directory.
        env_step: env steps it took.
        last_eval: its last mean evaluation return (None where it never evaluated).
        sps: env steps per second over its last interval (None for SB3 runs).
    """

    path: Path
    env_step: int
    last_eval: float | None
    sps: float | None

    @property
    def agent(self) -> Any:
        """The trained policy (``polyrl.load(path)``): ``act(obs)`` and ``predict(obs)``."""
        return load(self.path)


def train(
    env: str,
    *,
    out: str | os.PathLike,
    preset: str = DEFAULT_PRESET,
    config: str | os.PathLike | None = None,
    force: bool = False,
    progress: bool = True,
    callback: Callable[[Any], Any] | None = None,
    track: Tracking | bool | None = None,
    **settings: Any,
) -> Run:
    """Train on ``env`` into the run directory ``out``.

    Args:
        env: a gymnasium id with a Box action space.
        out: the run directory; refused where it holds a run already, unless ``force``.
        preset: the named configuration the other settings override (``paper``, ``fast``).
        config: a TOML settings file, between the preset and ``settings``.
        force: overwrite the run already in ``out``.
        progress: draw a progress bar on stderr.
        callback: for polyrl's own learners, called at each evaluation and checkpoint
            with a ``polyrl.training.session.RunEvent``; returning False stops the run.
        track: log the run to Weights & Biases, everything its TensorBoard events hold
            (True: W&B's default project; a ``Tracking`` names project, entity, group and
            tags; None: as ``config``'s ``[track]`` table says, else not); wandb's
            ``WANDB_MODE=offline`` needs no account.
        **settings: any setting of ``polyrl train`` (``explorer``, ``agent``, ``steps``,
            ``seed``, ``env_kwargs`` (a dict of the task's keyword arguments),
            ``wrappers`` (a list of ``{"name": "module:Class", "kwargs": {...}}``, applied
            in order), learner and strategy settings, ...).

    Raises:
        ValueError: for any bad setting, before anything is written.
    """
    out = require_output_dir("out", out)
    file_values = load_toml(config) if config is not None else None
    given = split_keywords({"env": env, **settings})
    tracking = _tracking(track)
    table = load_track_table(config) if config is not None and track is None else None
    if table is not None:  # the file's [track] table, where track= says nothing
        tracking = Tracking.from_table(table, f"config file {str(config)!r}")
    return train_from_layers(
        preset, file_values, given, out=out, force=force, progress=progress, callback=callback,
        track=tracking,
    )  # fmt: skip


def _tracking(track: Tracking | bool | None) -> Tracking | None:
    if track is None or isinstance(track, Tracking):
        return track
    if isinstance(track, bool):
        return Tracking() if track else None
    raise ValueError(f"track must be True, False, None or a polyrl.Tracking, got {track!r}")


def train_from_layers(
    preset: str,
    file_values: Sections | None,
    given: Sections,
    *,
    out: str | os.PathLike,
    force: bool = False,
    progress: bool = True,
    callback: Callable[[Any], Any] | None = None,
    track: Tracking | None = None,
) -> Run:
    """Train from the three layers (preset < file < given), polyrl's learners or SB3's."""
    config = resolve_config(get_preset(preset), file_values, given)
    from polyrl.launch import start_run  # imported once the settings are valid

    result = start_run(config, out, force=force, progress=progress, callback=callback, track=track)
    return Run(result.path, result.env_step, result.last_eval, result.sps)


def resume(
    out: str | os.PathLike,
    *,
    progress: bool = True,
    callback: Any = None,
    track: Tracking | bool | None = None,
) -> Run:
    """Continue the run in ``out`` from its last checkpoint (``polyrl train --resume``);
    ``track`` as for ``train``, continuing the same W&B run."""
    from polyrl.launch import resume_run

    result = resume_run(out, progress=progress, callback=callback, track=_tracking(track))
    return Run(result.path, result.env_step, result.last_eval, result.sps)


def sweep(
    file: str | os.PathLike,
    *,
    out: str | os.PathLike | None = None,
    backend: str = "local",
    workers: int | None = None,
    threads: int = 1,
    address: str | None = None,
    retry_failed: bool = False,
    progress: bool = True,
) -> Any:
    """Run the grid of sweep file ``file`` (``polyrl sweep``) into ``out`` (default
    ``sweeps/<file name>``); returns its summary (``polyrl.experiments.runner.SweepSummary``:
    total, completed, failed, skipped). Rerunning skips what is done and resumes what was
    interrupted."""
    from polyrl.experiments.grid import expand
    from polyrl.experiments.runner import Execution, run_grid
    from polyrl.experiments.sweep_file import load_sweep

    file = Path(file)
    spec = load_sweep(file)
    runs = expand(spec)
    where = require_output_dir("out", Path("sweeps") / file.stem if out is None else out)
    execution = Execution(backend, workers, threads, address, retry_failed, progress)
    return run_grid(where, runs, file, execution, track=spec.track)


@dataclass(frozen=True)
class StudyResult:
    """What ``benchmark`` did.

    Attributes:
        path: the study directory.
        summary: the sweep's (total, completed, failed, skipped runs).
        report: the report written into ``path/report`` (its ``html`` and ``markdown``);
            None where no run completed.
    """

    path: Path
    summary: Any
    report: Any


def benchmark(
    suite: str,
    *,
    budget: str = "small",
    seeds: int | None = None,
    steps: int | None = None,
    only: list[str] | None = None,
    tasks: list[str] | None = None,
    settings: Sequence[str | os.PathLike] = (),
    out: str | os.PathLike | None = None,
    backend: str = "local",
    workers: int | None = None,
    threads: int = 1,
    address: str | None = None,
    retry_failed: bool = False,
    progress: bool = True,
) -> StudyResult:
    """Run the benchmark suite ``suite`` at ``budget`` (``polyrl benchmark``) into ``out``
    (default ``studies/SUITE-BUDGET``), then write its report into ``out/report``.

    ``seeds`` and ``steps`` replace the budget's; ``tasks`` keeps the suite's runs on those
    tasks alone, and its report reads those runs alone (``--task``); ``only`` trains those
    runs of the suite alone (the names its runs.csv lists); ``settings`` are settings
    files laid over the budget's tuned values (a tune's ``chosen.toml``, ``polyrl.tune``).
    Rerunning skips what is done and resumes what was interrupted; the report is written
    again from every run in ``out``, read as the suite file's ``[report]`` says (a run's
    final score, the primary comparison, the tasks reported apart;
    ``polyrl.experiments.suites``).
    """
    from polyrl.experiments.runner import Execution
    from polyrl.experiments.store import SweepStore
    from polyrl.experiments.study import reproduce_commands, run_suite_study, study_run_names
    from polyrl.experiments.suites import load_suite, select_runs, select_tasks

    execution = Execution(backend, workers, threads, address, retry_failed, progress)
    whole = load_suite(
        suite, budget, seeds=seeds, steps=steps, settings=[Path(f) for f in settings]
    )
    if tasks:
        whole = select_tasks(whole, tasks)
    chosen = whole if only is None else select_runs(whole, only)
    default_out = Path("studies") / f"{whole.name}-{whole.budget}"
    where = require_output_dir("out", default_out if out is None else out)
    summary = run_suite_study(chosen, where, execution)
    if summary.completed == 0:
        return StudyResult(where, summary, None)
    from polyrl.reporting.build import build_report
    from polyrl.reporting.study_page import suite_page

    page = suite_page(chosen, reproduce_commands(whole, steps), steps)
    # A study of some of the suite's tasks reports on their runs alone, though the study
    # directory may hold the others' too.
    store = SweepStore(where)
    paths = [store.run_path(n) for n in study_run_names(whole)] if tasks else [where]
    paths = [p for p in paths if p.exists()]
    built = build_report(
        paths, where / "report", study=page,
        final_evaluations=whole.report.final_evaluations, primary=whole.report.primary,
        apart=whole.report.apart,
    )  # fmt: skip
    return StudyResult(where, summary, built)


def tune(
    file: str | os.PathLike,
    *,
    out: str | os.PathLike | None = None,
    backend: str = "local",
    workers: int | None = None,
    threads: int = 1,
    address: str | None = None,
    progress: bool = True,
) -> Any:
    """Search the settings of tune file ``file`` with Optuna (``polyrl tune``) into
    ``out`` (default ``tunes/<file name>``), its trials on the sweep's workers; returns its
    summary (``polyrl.experiments.tuning.TuneSummary``: each part's trials by state and
    best values, and ``chosen``, the settings file a suite takes with ``settings=``).
    Rerunning continues the tune, after a kill too. Needs Optuna (``polyrl[tune]``)."""
    from polyrl.experiments.runner import Execution
    from polyrl.experiments.tune_file import load_tune
    from polyrl.experiments.tuning import run_tune

    file = Path(file)
    spec = load_tune(file)
    where = require_output_dir("out", Path("tunes") / file.stem if out is None else out)
    execution = Execution(backend, workers, threads, address, False, progress)
    return run_tune(spec, where, execution)


def report(
    *paths: str | os.PathLike,
    out: str | os.PathLike = "report",
    success_thresholds: dict[str, float] | None = None,
    final_evaluations: int = 1,
) -> Any:
    """Figures, tables and statistics of run and sweep directories (``polyrl report``);
    returns what it wrote (``html`` and ``markdown`` paths) and the runs it left out or
    flagged (``polyrl.reporting.build.BuiltReport``). ``success_thresholds`` (task ->
    return) gives tasks the success threshold the report counts seeds against, over
    polyrl's own (``polyrl.reporting.success``). A run's final score is the mean of its
    last ``final_evaluations`` evaluations (1: the last alone)."""
    from polyrl.reporting.build import build_report

    return build_report(
        [Path(p) for p in paths], Path(out), success_thresholds=success_thresholds,
        final_evaluations=final_evaluations,
    )  # fmt: skip


def load(path: str | os.PathLike, policy: str = "final") -> Any:
    """A trained policy, ready to act: ``polyrl.load("runs/hopper").act(obs)``.

    ``path`` is a run directory (its ``policy-final``, or ``policy-best`` with
    ``policy="best"``; an SB3 run's model.zip) or a policy file. Returns a
    ``polyrl.agents.policy_file.Policy`` or a ``polyrl.integrations.sb3_policy.SB3Policy``
    (see ``polyrl.integrations.loading.load``).
    """
    # Imported here so that `import polyrl` loads neither JAX nor torch.
    from polyrl.integrations.loading import load as load_any

    return load_any(path, policy=policy)
