"""Tuning with Optuna: each part of a tune file (``tune_file``) is one Optuna study, whose
trials train on the sweep's workers.

    TUNE_DIR/tune.db          Optuna's storage (SQLite): every trial, its values and state
    TUNE_DIR/manifest.json    the sweep store of the trials' runs (``store``)
    TUNE_DIR/runs/PART__trial=NNNN__seed=S/   one run directory per trial and tuning seed
    TUNE_DIR/trials.csv       every trial: its part, state, objective and values
    TUNE_DIR/chosen.toml      each part's best trial, as a settings file that a suite takes
                              (``polyrl benchmark SUITE --settings TUNE_DIR/chosen.toml``)

A trial is asked of its part's study (TPE) when a worker is free for it, and trains once on
each tuning seed. As its runs evaluate, the mean over its seeds of each evaluation is
reported to Optuna, whose median pruner may then stop the trial: its runs are asked to
stop (``RunDirectory.request_stop``) and end at their next evaluation, so a pruned trial
frees its workers for the next one. A trial's objective is the mean over its seeds of the
last evaluation's return (``final``) or of every evaluation's (``curve``).

Every part is asked the same number of trials, so every strategy gets the same tuning
budget. The sampler of a part's trial N is seeded from ``sampler_seed``, the part and N,
and samples from what the storage holds, so a tune with one worker run again, or resumed
after a kill, asks the same values as one run whole; with more workers the trials' order
depends on which finishes first, as in any parallel TPE. Killed at any moment (SIGKILL
included), a tune run again continues: the trials in flight resume their runs from their
checkpoints, and the rest are asked as before.
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import io
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tqdm import tqdm

from polyrl import atomic
from polyrl.experiments.backends import make_backend
from polyrl.experiments.runner import POLL_S, Execution, sigterm_as_ctrl_c
from polyrl.experiments.store import SweepStore
from polyrl.experiments.tune_file import TunePart, TuneSpec
from polyrl.training.run_dir import RunDirectory

if TYPE_CHECKING:
    import optuna

TUNE_DB = "tune.db"
TRIALS_CSV = "trials.csv"
CHOSEN = "chosen.toml"
TUNE_EXTRA_HINT = 'pip install "polyrl[tune]"'
# Seeds of the parts' samplers: part p's trial n draws from sampler_seed + p * SEED_STRIDE + n.
SEED_STRIDE = 1_000_003


@dataclass(frozen=True)
class PartResult:
    """What one part's study holds: its trials by state and its best trial (None where no
    trial completed)."""

    name: str
    complete: int
    pruned: int
    failed: int
    best_trial: int | None
    best_value: float | None
    best_params: dict[str, Any]


@dataclass(frozen=True)
class TuneSummary:
    """What ``run_tune`` did: the tune directory, each part's result, and the settings
    file of the chosen values (None where no trial completed)."""

    path: Path
    parts: tuple[PartResult, ...]
    chosen: Path | None


@dataclass
class _Trial:
    """A trial in flight: its runs, their futures, and how far it has been reported."""

    part: int
    trial: optuna.trial.Trial
    runs: list[str]
    futures: list[cf.Future] = field(default_factory=list)
    reported: int = 0  # evaluations reported to Optuna
    stopping: bool = False  # pruned: its runs were asked to stop


def require_optuna() -> Any:
    """Optuna, or a one-line refusal saying how to install it."""
    try:
        import optuna
    except ImportError:
        raise ValueError(
            f"tuning needs Optuna, which is not installed: {TUNE_EXTRA_HINT}"
        ) from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def run_tune(spec: TuneSpec, out: Path, execution: Execution) -> TuneSummary:
    """Run (or continue) the tune ``spec`` in ``out`` as ``execution`` says, until every
    part has had ``spec.trials`` trials; Ctrl-C or SIGTERM stops its runs at a safe point
    and leaves the tune to continue on the next call."""
    optuna = require_optuna()
    out.mkdir(parents=True, exist_ok=True)
    tuner = _Tuner(optuna, spec, out)
    backend = make_backend(
        execution.backend, out, workers=execution.workers, address=execution.address,
        threads=execution.threads,
    )  # fmt: skip
    slots = execution.workers or os.cpu_count() or 1
    capacity = max(1, math.ceil(slots / len(spec.seeds)))  # trials at a time: no idle worker
    bar = tqdm(
        total=spec.trials * len(spec.parts), desc="tune", unit="trial",
        disable=not execution.progress, smoothing=0,
    )  # fmt: skip
    try:
        with sigterm_as_ctrl_c():
            tuner.loop(backend, capacity, bar)
    except KeyboardInterrupt:
        backend.interrupt()  # the runs stop at a safe point; the next call resumes them
        raise
    finally:
        bar.close()
        backend.shutdown()
    return tuner.summary()


class _Tuner:
    """The studies of one tune and the trials in flight."""

    def __init__(self, optuna: Any, spec: TuneSpec, out: Path) -> None:
        self.optuna = optuna
        self.spec = spec
        self.out = out
        self.store = SweepStore(out)
        self.storage = optuna.storages.RDBStorage(f"sqlite:///{(out / TUNE_DB).resolve()}")
        self.in_flight: list[_Trial] = []
        self._readers: dict[int, optuna.Study] = {}

    # --- studies ------------------------------------------------------------------------

    def study(self, part: int, next_trial: int = 0) -> optuna.Study:
        """Part ``part``'s study, its sampler seeded for trial ``next_trial``."""
        spec = self.spec
        sampler = self.optuna.samplers.TPESampler(
            seed=spec.sampler_seed + part * SEED_STRIDE + next_trial,
            n_startup_trials=spec.startup_trials,
        )
        if spec.pruner == "median":
            pruner = self.optuna.pruners.MedianPruner(n_startup_trials=spec.startup_trials)
        else:
            pruner = self.optuna.pruners.NopPruner()
        return self.optuna.create_study(
            storage=self.storage, study_name=spec.parts[part].name, direction="maximize",
            sampler=sampler, pruner=pruner, load_if_exists=True,
        )  # fmt: skip

    def trials(self, part: int) -> list[optuna.trial.FrozenTrial]:
        # One handle per part for reading: each read goes to the storage, so it is fresh.
        if part not in self._readers:
            self._readers[part] = self.study(part)
        return self._readers[part].get_trials(deepcopy=False)

    # --- the loop -----------------------------------------------------------------------

    def loop(self, backend: Any, capacity: int, bar: tqdm) -> None:
        self._resume_running(backend)
        while True:
            while len(self.in_flight) < capacity and (part := self._next_part()) is not None:
                self._ask(part, backend)
            if not self.in_flight:
                return
            futures = [f for t in self.in_flight for f in t.futures if not f.done()]
            done, _ = cf.wait(futures, timeout=POLL_S, return_when=cf.FIRST_COMPLETED)
            for future in done:
                future.result()  # a backend error (not a failed run) stops the tune
            for trial in list(self.in_flight):
                self._advance(trial)
            self._show(bar)

    def _next_part(self) -> int | None:
        """The part with the fewest trials asked, if any has fewer than the tune's."""
        asked = [len(self.trials(p)) for p in range(len(self.spec.parts))]
        fewest = min(range(len(asked)), key=lambda p: asked[p])
        return fewest if asked[fewest] < self.spec.trials else None

    def _ask(self, part: int, backend: Any) -> None:
        study = self.study(part, next_trial=len(self.trials(part)))
        trial = study.ask()
        values = {dim.name: _suggest(trial, dim) for dim in self.spec.parts[part].search}
        self._start(part, trial, values, backend)

    def _resume_running(self, backend: Any) -> None:
        """Take up the trials a killed tune left running: their values are in the storage
        (a value the kill left unsampled is sampled now, by the sampler seeded as when
        the trial was asked), their runs resume from their checkpoints."""
        running_state = (self.optuna.trial.TrialState.RUNNING,)
        for part in range(len(self.spec.parts)):
            for frozen in self.study(part).get_trials(deepcopy=False, states=running_state):
                study = self.study(part, next_trial=frozen.number)
                # Optuna has no public handle on a stored running trial but this constructor.
                trial = self.optuna.trial.Trial(study, frozen._trial_id)
                values = {d.name: _suggest(trial, d) for d in self.spec.parts[part].search}
                reported = len(frozen.intermediate_values)
                self._start(part, trial, values, backend, reported)
                if reported:  # a kill may have cut the decision on its last report short
                    self._check_pruning(self.in_flight[-1])

    def _start(
        self, part: int, trial: Any, values: dict[str, Any], backend: Any, reported: int = 0
    ) -> None:
        runs = self.spec.runs(self.spec.parts[part], trial.number, values)
        self.store.record(runs, self.spec.path)
        state = _Trial(part, trial, [r.name for r in runs], reported=reported)
        for run in runs:
            if self.store.state(run.name).state not in ("completed", "failed"):
                state.futures.append(backend.submit(run.name))
        state.stopping = any(
            RunDirectory(self.store.run_path(n)).stop_requested() for n in state.runs
        )
        self.in_flight.append(state)

    def _advance(self, trial: _Trial) -> None:
        """Report the trial's new evaluations and prune it where the pruner says so; tell
        Optuna its end once its runs have ended.

        The decision to prune is made on the evaluations alone, read in order, whenever
        they are read: a run that trained on before its stop request reached it changes
        the wall time, never the decision nor what Optuna stores (nothing is reported
        after the evaluation that pruned the trial)."""
        self._report(trial)
        if not all(f.done() for f in trial.futures):
            return
        self._report(trial)  # the evaluations written since the first read
        states = [self.store.state(n) for n in trial.runs]
        TrialState = self.optuna.trial.TrialState
        study = self.study(trial.part)
        if trial.stopping:
            study.tell(trial.trial.number, state=TrialState.PRUNED)
        elif any(s.state != "completed" for s in states):
            errors = "; ".join(f"{s.name}: {s.state} {s.error or ''}".strip() for s in states)
            trial.trial.set_user_attr("error", errors[:2000])
            study.tell(trial.trial.number, state=TrialState.FAIL)
        else:
            curves = [_evaluations(RunDirectory(self.store.run_path(n))) for n in trial.runs]
            study.tell(trial.trial.number, self._objective(curves))
        self.in_flight.remove(trial)
        self.write_records()

    def _report(self, trial: _Trial) -> None:
        """Report each evaluation that every seed of the trial has made, in order, and
        prune the trial at the first the pruner refuses."""
        curves = [_evaluations(RunDirectory(self.store.run_path(n))) for n in trial.runs]
        common = min(len(c) for c in curves)
        for k in range(trial.reported, common):
            if trial.stopping:
                return
            trial.trial.report(sum(c[k][1] for c in curves) / len(curves), step=curves[0][k][0])
            trial.reported = k + 1
            self._check_pruning(trial)

    def _check_pruning(self, trial: _Trial) -> None:
        """Prune the trial if its last reported evaluation is past the warm-up and the
        pruner says so."""
        k = trial.reported - 1
        if not trial.stopping and k >= self.spec.warmup_evaluations and trial.trial.should_prune():
            self._prune(trial, k)

    def _prune(self, trial: _Trial, evaluation: int) -> None:
        reason = (
            f"pruned by the tune's median pruner after evaluation {evaluation + 1} "
            f"(trial {trial.trial.number} of part {self.spec.parts[trial.part].name!r})"
        )
        for name in trial.runs:
            run = RunDirectory(self.store.run_path(name))
            if (run.status() or {}).get("state") != "completed":
                run.request_stop(reason)
        trial.stopping = True

    def _objective(self, curves: list[list[tuple[int, float]]]) -> float:
        if self.spec.objective == "final":
            per_seed = [c[-1][1] for c in curves]
        else:
            per_seed = [sum(v for _, v in c) / len(c) for c in curves]
        return sum(per_seed) / len(per_seed)

    def _show(self, bar: tqdm) -> None:
        counts = {"complete": 0, "pruned": 0, "failed": 0}
        for part in range(len(self.spec.parts)):
            for t in self.trials(part):
                key = {"COMPLETE": "complete", "PRUNED": "pruned", "FAIL": "failed"}.get(
                    t.state.name
                )
                if key:
                    counts[key] += 1
        done = sum(counts.values())
        if done != bar.n:
            bar.n = done
            bar.set_postfix(**counts, running=len(self.in_flight), refresh=False)
            bar.refresh()

    # --- records ------------------------------------------------------------------------

    def summary(self) -> TuneSummary:
        self.write_records()
        parts = tuple(self._result(p) for p in range(len(self.spec.parts)))
        chosen = self.out / CHOSEN if any(r.best_trial is not None for r in parts) else None
        return TuneSummary(self.out, parts, chosen)

    def _result(self, part: int) -> PartResult:
        trials = self.trials(part)
        by_state = {
            s: sum(t.state.name == s for t in trials) for s in ("COMPLETE", "PRUNED", "FAIL")
        }
        complete = [t for t in trials if t.state.name == "COMPLETE"]
        # The highest objective; a tie goes to the earlier trial, as Optuna's best_trial.
        best = max(complete, key=lambda t: (t.value, -t.number)) if complete else None
        return PartResult(
            name=self.spec.parts[part].name,
            complete=by_state["COMPLETE"],
            pruned=by_state["PRUNED"],
            failed=by_state["FAIL"],
            best_trial=None if best is None else best.number,
            best_value=None if best is None else best.value,
            best_params={} if best is None else dict(best.params),
        )

    def write_records(self) -> None:
        """trials.csv and chosen.toml from the storage, each written atomically."""
        names = sorted({d.name for p in self.spec.parts for d in p.search})
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(["part", "trial", "state", "objective", "evaluations", *names])
        for part in range(len(self.spec.parts)):
            for t in self.trials(part):
                value = "" if t.value is None else repr(float(t.value))
                row = [self.spec.parts[part].name, t.number, t.state.name.lower(), value]
                writer.writerow(
                    [*row, len(t.intermediate_values), *(t.params.get(n, "") for n in names)]
                )
        atomic.write_text(self.out / TRIALS_CSV, buf.getvalue())
        results = [self._result(p) for p in range(len(self.spec.parts))]
        if any(r.best_trial is not None for r in results):
            atomic.write_text(self.out / CHOSEN, chosen_settings(self.spec, results))


def chosen_settings(spec: TuneSpec, results: list[PartResult]) -> str:
    """The settings file (TOML) of each part's best trial: a strategy's values under
    ``[explorer.NAME]``, a learner's under ``[agent]``, loop settings at the top."""
    loop: dict[str, Any] = {}
    agent: dict[str, Any] = {}
    explorer: dict[str, dict[str, Any]] = {}
    lines = [
        f"# The values polyrl tune chose from {spec.path}: each part's best trial by its "
        f"{spec.objective!r} objective,",
        f"# the mean over tuning seeds {list(spec.seeds)} ({spec.trials} trials per part).",
        "# A suite takes them with `polyrl benchmark SUITE --settings THIS_FILE`.",
    ]
    for part, result in zip(spec.parts, results, strict=True):
        if result.best_trial is None:
            lines.append(f"# part {part.name!r}: no trial completed, nothing chosen")
            continue
        lines.append(
            f"# part {part.name!r} ({part.explorer} + {part.agent}): trial {result.best_trial}, "
            f"objective {result.best_value!r}"
        )
        for name, value in result.best_params.items():
            section, _, key = name.rpartition(".")
            if section == "explorer":
                explorer.setdefault(part.explorer, {})[key] = value
            elif section == "agent":
                agent[key] = value
            else:
                loop[name] = value
    lines += [f"{k} = {_toml(v)}" for k, v in sorted(loop.items())]
    if agent:
        lines += ["[agent]", *(f"{k} = {_toml(v)}" for k, v in sorted(agent.items()))]
    for name, values in sorted(explorer.items()):
        lines += [f"[explorer.{name}]", *(f"{k} = {_toml(v)}" for k, v in sorted(values.items()))]
    return "\n".join(lines) + "\n"


def _toml(value: Any) -> str:
    """A TOML literal of a sampled value: a boolean, a number (floats at full precision) or
    a string."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    return json.dumps(str(value))  # a JSON string is a TOML basic string


def _suggest(trial: Any, dim: Any) -> Any:
    if dim.choices is not None:
        return trial.suggest_categorical(dim.name, list(dim.choices))
    if dim.integer:
        return trial.suggest_int(dim.name, int(dim.low), int(dim.high), log=dim.log)
    return trial.suggest_float(dim.name, dim.low, dim.high, log=dim.log)


def _evaluations(run: RunDirectory) -> list[tuple[int, float]]:
    """The run's evaluations so far, (env step, mean return), from its metrics.csv."""
    try:
        rows = run.read_metrics()
    except ValueError:
        return []  # being rewritten or damaged: read again at the next poll
    out = []
    for row in rows:
        cell = row.get("eval_return") or ""
        if cell:
            out.append((int(row["env_step"]), float(cell)))
    return out


def describe_part(part: TunePart) -> str:
    """One line of a part: its strategy, learner and search space."""
    dims = "; ".join(d.describe() for d in part.search)
    return f"{part.name}: {part.explorer} + {part.agent}, searching {dims}"
