"""The tune file: a TOML description of a hyperparameter search with Optuna.

    description = "each strategy's scale on the sparse Hopper"
    preset = "fast"                 # as a sweep file's (default: settings.DEFAULT_PRESET)
    trials = 8                      # per part: every strategy gets the same number
    seeds = [100, 101]              # tuning seeds, each trial trains once on each; >= 100,
                                    # so that they never meet the seeds suites report
    objective = "final"             # "final": the last evaluation's mean return;
                                    # "curve": the mean over every evaluation (its area)
    sampler_seed = 0                # TPE's seed (a part's is sampler_seed + its index)
    startup_trials = 3              # random trials before TPE models the results, and
                                    # complete trials before the pruner prunes
    pruner = "median"               # "median" (Optuna's MedianPruner) or "none"
    warmup_evaluations = 1          # evaluations of a trial before it may be pruned

    [base]                          # as a sweep file's [base]: shared by every trial
    env = "polyrl/SparseHopper-v0"
    steps = 30_000
    eval_every = 5_000

    [[part]]                        # one Optuna study: a strategy and a learner
    name = "polyrl"
    explorer = "polyrl"
    agent = "ddpg"
    [part.search]                   # setting -> its range (or a list: a choice)
    "explorer.persistence_length" = { low = 0.02, high = 2.0, log = true }
    "explorer.step_size" = { low = 0.0004, high = 0.04, log = true }

A setting is ``explorer.PARAM``, ``agent.FIELD`` or a loop setting, as a sweep's axes are;
each must apply to the part's strategy or learner, and both ends of its range must be
valid values of it (the same checks as any config's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from polyrl.checks import unknown_name_message
from polyrl.experiments.grid import RunPoint, expand
from polyrl.experiments.sweep_file import SweepSpec, check_axis_name, parse_preset_and_base
from polyrl.settings.toml_file import read_toml
from polyrl.training.idle import idle_reasons

TOP_KEYS = (
    "description", "preset", "trials", "seeds", "objective", "sampler_seed", "startup_trials",
    "pruner", "warmup_evaluations", "base", "part",
)  # fmt: skip
PART_KEYS = ("name", "explorer", "agent", "search")
RANGE_KEYS = ("low", "high", "log")
OBJECTIVES = ("final", "curve")
PRUNERS = ("median", "none")
# Suites report seeds first_seed .. first_seed + seeds - 1 with first_seed 0: tuning on
# seeds from 100 keeps the tuning runs disjoint from every reported run of up to 100 seeds.
FIRST_TUNING_SEED = 100
MAX_TRIALS = 10_000


@dataclass(frozen=True)
class SearchDim:
    """One searched setting: a float or integer range, or a list of choices."""

    name: str  # the setting, as a sweep axis: explorer.sigma, agent.actor_lr, steps, ...
    low: float | None = None
    high: float | None = None
    log: bool = False
    integer: bool = False  # both ends integers: the setting takes integers
    choices: tuple[Any, ...] | None = None

    def describe(self) -> str:
        if self.choices is not None:
            return f"{self.name} in {list(self.choices)}"
        return f"{self.name} in [{self.low:g}, {self.high:g}]" + (" (log)" if self.log else "")


@dataclass(frozen=True)
class TunePart:
    """One Optuna study of the tune: a strategy and learner, and the settings it searches."""

    name: str
    explorer: str
    agent: str
    search: tuple[SearchDim, ...]


@dataclass(frozen=True)
class TuneSpec:
    """A parsed, checked tune file."""

    path: Path
    description: str
    preset: str
    base: dict[str, dict[str, Any]]  # sections loop / agent / explorer
    trials: int
    seeds: tuple[int, ...]
    objective: str
    sampler_seed: int
    startup_trials: int
    pruner: str
    warmup_evaluations: int
    parts: tuple[TunePart, ...]

    def runs(self, part: TunePart, trial: int, values: dict[str, Any]) -> list[RunPoint]:
        """The runs of trial ``trial`` of ``part`` at the sampled ``values`` (setting ->
        value): one per tuning seed, each named ``PART__trial=NNNN__seed=S``."""
        axes = {"explorer": [part.explorer], "agent": [part.agent], "seed": list(self.seeds)}
        axes |= {name: [value] for name, value in values.items()}
        runs = expand(SweepSpec(self.path, self.preset, self.base, axes))
        return [
            RunPoint(
                name=f"{part.name}__trial={trial:04d}__seed={r.point['seed']}",
                point={**r.point, "trial": trial},
                config=r.config,
            )
            for r in runs
        ]


def load_tune(path: str | Path) -> TuneSpec:
    """Read and check a tune file; every problem is a ValueError that names it."""
    path = Path(path)
    return parse_tune(read_toml(path, "tune file"), path)


def parse_tune(data: dict[str, Any], path: Path) -> TuneSpec:
    """Check a tune file's parsed TOML ``data``; errors name the file and the key."""
    where = f"tune file {str(path)!r}"
    preset, base = parse_preset_and_base(data, TOP_KEYS, where)
    for key in ("explorer", "agent", "seed"):
        if key in base["loop"]:
            raise ValueError(f"{where}: [base] sets {key!r}, which each part or trial sets")
    objective = _choice(data, "objective", "final", OBJECTIVES, where)
    pruner = _choice(data, "pruner", "median", PRUNERS, where)
    spec = TuneSpec(
        path=path,
        description=str(data.get("description", "")),
        preset=preset,
        base=base,
        trials=_int(data, "trials", None, 1, MAX_TRIALS, where),
        seeds=_seeds(data.get("seeds", [FIRST_TUNING_SEED, FIRST_TUNING_SEED + 1]), where),
        objective=objective,
        sampler_seed=_int(data, "sampler_seed", 0, 0, 2**32 - 1, where),
        startup_trials=_int(data, "startup_trials", 5, 0, MAX_TRIALS, where),
        pruner=pruner,
        warmup_evaluations=_int(data, "warmup_evaluations", 1, 0, 10**6, where),
        parts=(),
    )
    parts = data.get("part")
    if not isinstance(parts, list) or not parts:
        raise ValueError(f"{where}: no [[part]]; give at least one (a strategy and a learner)")
    checked = tuple(_part(spec, p, i, where) for i, p in enumerate(parts))
    names = [p.name for p in checked]
    if len(set(names)) != len(names):
        raise ValueError(f"{where}: part names must differ, got {names}")
    return TuneSpec(**{**spec.__dict__, "parts": checked})


def _choice(data: dict[str, Any], key: str, default: str, allowed: tuple[str, ...], where: str):
    value = data.get(key, default)
    if value not in allowed:
        raise ValueError(f"{where}: " + unknown_name_message(key, str(value), allowed))
    return value


def _int(data: dict[str, Any], key: str, default: int | None, low: int, high: int, where: str):
    if key not in data and default is None:
        raise ValueError(f"{where}: {key!r} is missing; give an integer in [{low}, {high}]")
    value = data.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ValueError(f"{where}: {key} must be an integer in [{low}, {high}], got {value!r}")
    return value


def _seeds(value: Any, where: str) -> tuple[int, ...]:
    ok = isinstance(value, list) and value and all(type(s) is int for s in value)
    if not ok or len(set(value)) != len(value):
        raise ValueError(f"{where}: seeds must be a list of distinct integers, got {value!r}")
    low = [s for s in value if s < FIRST_TUNING_SEED]
    if low:
        raise ValueError(
            f"{where}: tuning seeds must be >= {FIRST_TUNING_SEED}, got {low}: seeds 0-"
            f"{FIRST_TUNING_SEED - 1} are those suites report, and tuning on them would "
            "report the runs the choice was made on"
        )
    return tuple(value)


def _part(spec: TuneSpec, part: Any, index: int, where: str) -> TunePart:
    if not isinstance(part, dict):
        raise ValueError(f"{where}: each [[part]] must be a table, got {part!r}")
    for key in part:
        if key not in PART_KEYS:
            raise ValueError(f"{where}: " + unknown_name_message("part key", key, PART_KEYS))
    name = part.get("name", f"part{index}")
    where = f"{where} part {name!r}"
    for key in ("explorer", "agent"):
        if not isinstance(part.get(key), str):
            raise ValueError(f"{where}: {key!r} must name one {key}, got {part.get(key)!r}")
    search = part.get("search")
    if not isinstance(search, dict) or not search:
        raise ValueError(f"{where}: [part.search] is missing or empty; give at least one setting")
    if spec.pruner != "none" and part["agent"].startswith("sb3-"):
        raise ValueError(
            f"{where}: agent {part['agent']!r} runs Stable-Baselines3's own loop, which a "
            'pruner cannot stop early; set pruner = "none"'
        )
    dims = tuple(_dim(name_, value, f"{where} search") for name_, value in search.items())
    checked = TunePart(str(name), part["explorer"], part["agent"], dims)
    _check_applies(spec, checked, where)
    return checked


def _dim(name: str, value: Any, where: str) -> SearchDim:
    check_axis_name(name, where)
    if name in ("explorer", "agent", "seed", "env"):
        raise ValueError(f"{where}: {name!r} is not searched: a part names its own {name}")
    if isinstance(value, list):
        if not value or not all(isinstance(v, bool | int | float | str) for v in value):
            raise ValueError(
                f"{where}: {name!r} as a list must hold choices that are numbers, strings or "
                f"booleans (Optuna's categorical values), got {value!r}"
            )
        return SearchDim(name, choices=tuple(value))
    if (
        not isinstance(value, dict)
        or set(value) - set(RANGE_KEYS)
        or not {"low", "high"} <= set(value)
    ):
        raise ValueError(
            f"{where}: {name!r} must be a range {{ low = A, high = B, log = false }} or a list "
            f"of choices, got {value!r}"
        )
    low, high, log = value["low"], value["high"], value.get("log", False)
    numbers = all(isinstance(v, int | float) and not isinstance(v, bool) for v in (low, high))
    if not numbers or not (math.isfinite(low) and math.isfinite(high)) or not low < high:
        raise ValueError(f"{where}: {name!r} needs finite numbers low < high, got {value!r}")
    if not isinstance(log, bool) or (log and low <= 0):
        raise ValueError(f"{where}: {name!r}: log must be true or false, and needs low > 0")
    integer = isinstance(low, int) and isinstance(high, int)
    return SearchDim(name, float(low), float(high), log, integer)


def _check_applies(spec: TuneSpec, part: TunePart, where: str) -> None:
    """Every searched setting applies to the part's runs, and its range's ends are valid:
    a trial would otherwise fail (or search a setting no run uses) after others trained."""
    for end in ("low", "high"):
        values = {d.name: _end(d, end) for d in part.search}
        try:
            runs = spec.runs(part, 0, values)
        except ValueError as err:
            raise ValueError(f"{where}: at the {end} end of its search: {err}") from None
        ignored = sorted(set(values) - set(runs[0].point))
        if ignored:
            raise ValueError(
                f"{where}: {', '.join(ignored)} does not apply to explorer "
                f"{part.explorer!r} with agent {part.agent!r}; search the settings its runs take"
            )
        loop = runs[0].config.loop
        idle = idle_reasons(loop)
        if idle:  # every trial would score the same untrained policy
            raise ValueError(f"{where}: at the {end} end of its search, {idle[0]}")
        if loop.eval_every % loop.log_every:
            raise ValueError(
                f"{where}: eval_every ({loop.eval_every}) must be a multiple of log_every "
                f"({loop.log_every}): the tuner reads each evaluation from metrics.csv, "
                "whose rows come every log_every steps"
            )


def _end(dim: SearchDim, end: str) -> Any:
    if dim.choices is not None:
        return dim.choices[0] if end == "low" else dim.choices[-1]
    value = dim.low if end == "low" else dim.high
    return int(value) if dim.integer else value
