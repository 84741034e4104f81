"""Train a learner on a gymnasium task with an exploration strategy.

--algorithm names the training loop: polyrl-ddpg is the PolyRL paper's Algorithm 1 (an
exploration phase driven by the strategy, then the policy phase, every cycle), off-policy
the plain loop; by default polyrl-ddpg with --explorer polyrl, else off-policy. Settings
come from --preset, then --config FILE.toml (loop settings at the top level, [agent],
[explorer] and [env_kwargs] tables, [[wrapper]] tables), then the options below, each
overriding the one before; a table's name key picks the learner or the strategy. Writes
the run directory --out: config.json, metrics.csv, exploration/, checkpoint.npz,
status.json, and videos/ with --capture-video. --resume DIR continues a killed or
interrupted run exactly from its last checkpoint.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path
from typing import Any

from polyrl.agents import learner_names as jax_learner_names
from polyrl.checks import require_output_dir
from polyrl.cli.env_kwargs import add_env_kwargs
from polyrl.cli.wrappers import add_wrappers
from polyrl.explore import explorer_names
from polyrl.settings import DEFAULT_PRESET, LOOP_FIELDS, PRESETS, LoopConfig, load_toml
from polyrl.settings.learners import declaration, learner_names
from polyrl.settings.schema import (
    agent_fields,
    agent_setting_help,
    explorer_param_help,
    explorer_params,
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    # No argparse choices: get_preset refuses an unknown name with the closest ones.
    p.add_argument(
        "--preset",
        default=DEFAULT_PRESET,
        metavar="NAME",
        help=f"named configuration the other settings override: {', '.join(PRESETS)}",
    )
    p.add_argument("--config", type=Path, metavar="FILE.toml", help="settings file (TOML)")
    # A string, not a Path: argparse would turn "" into "." before it could be refused.
    p.add_argument("--out", metavar="DIR", help="run directory to write")
    p.add_argument(
        "--resume",
        type=Path,
        metavar="DIR",
        help="continue the run in DIR from its last checkpoint (takes no other settings)",
    )
    p.add_argument("--force", action="store_true", help="overwrite the run already in --out")
    p.add_argument(
        "--print-config",
        action="store_true",
        help="print the run's resolved settings as a config file, each with its source (the "
        "paper preset's: the paper's text, the authors' code or ours), and train nothing",
    )
    p.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    _add_tracking(p)
    loop = p.add_argument_group("loop settings (defaults shown per preset)")
    for field in dataclasses.fields(LoopConfig):
        if field.name == "env_kwargs":  # KEY=VALUE items, not one value
            add_env_kwargs(loop, "loop.env_kwargs", argparse.SUPPRESS)
            continue
        if field.name == "wrappers":  # --wrapper NAME, each with its --wrapper-kwargs
            add_wrappers(loop, "loop.wrappers", argparse.SUPPRESS)
            continue
        choices = {"agent": learner_names(), "explorer": explorer_names()}.get(field.name)
        help_text = field.metadata["help"]
        if choices:
            help_text += f": {', '.join(choices)}"
        shown = _preset_values("loop", field.name, field.default)
        _add_setting(loop, "loop", field.name, field.default, help_text, shown, kind=field.type)
    agent = p.add_argument_group("learner settings (defaults: the preset, else the learner's)")
    for name, default in _union(agent_fields(a) for a in _settings_owners()).items():
        _add_setting(
            agent,
            "agent",
            name,
            default,
            agent_setting_help(name),
            _preset_values("agent", name, None) or _learner_defaults(name),
        )
    tables = [
        f"{e}'s {name}"
        for e in explorer_names()
        for name, default in explorer_params(e).items()
        if isinstance(default, dict)
    ]
    explorer = p.add_argument_group(
        "exploration strategy settings (the chosen strategy's)",
        f"Tables of settings ({', '.join(tables)}) are set in the config file's [explorer] table.",
    )
    # A strategy's setting named like a loop or learner setting gets a prefixed flag.
    taken = set(LOOP_FIELDS) | set(_union(agent_fields(a) for a in _settings_owners()))
    for name, default in _union(explorer_params(e) for e in explorer_names()).items():
        if isinstance(default, dict):
            continue  # a table of settings: set in the config file's [explorer] table
        users = [e for e in explorer_names() if name in explorer_params(e)]
        help_text = "; ".join(f"{e}: {explorer_param_help(e)[name]}" for e in users)
        flag = f"explorer_{name}" if name in taken else name
        _add_setting(
            explorer,
            "explorer",
            name,
            default,
            help_text,
            _strategy_defaults(name, users),
            flag=flag,
        )


def run(args: argparse.Namespace) -> int:
    # Imported here, not at the top: `polyrl train --help` must not wait for the layers.
    from polyrl.training.interruption import signals_held

    # From here on a signal is held for the run to take, not raised in whatever start-up
    # code it lands in (JAX's import, say, where a KeyboardInterrupt can be lost).
    with signals_held():
        return _train(args)


def _train(args: argparse.Namespace) -> int:
    from polyrl.api import resume, train_from_layers
    from polyrl.settings.config_file import load_track_table

    values = _given_settings(args)
    if args.print_config:
        return _print_config(args, values)
    if args.resume is not None:
        if values or args.config is not None or args.out is not None or args.force:
            raise ValueError(
                "--resume takes the run's own settings from its config.json; drop "
                f"{', '.join(_given_flags(args)) or 'the other options'}"
            )
        result = resume(args.resume, progress=args.progress, track=_tracking(args, None))
    else:
        if args.out is None:
            raise ValueError("--out DIR is required (or --resume DIR to continue a run)")
        out = require_output_dir("--out", args.out)
        file_values = load_toml(args.config) if args.config is not None else None
        table = load_track_table(args.config) if args.config is not None else None
        where = f"config file {str(args.config)!r}"
        result = train_from_layers(
            args.preset, file_values, values, out=out, force=args.force,
            progress=args.progress, track=_tracking(args, table, where),
        )  # fmt: skip
    summary = f"{result.path}: {result.env_step} env steps"
    if result.last_eval is not None:
        summary += f", last evaluation return {result.last_eval:.2f}"
    if result.sps is not None:
        summary += f", {result.sps:.0f} steps/s"
    print(summary)
    return 0


def _print_config(args: argparse.Namespace, values: dict[str, dict[str, Any]]) -> int:
    """Print the settings a run of these options would have, and their sources."""
    from polyrl.settings import get_preset, resolve_config
    from polyrl.settings.provenance import config_toml

    if args.resume is not None:
        raise ValueError("--print-config shows a new run's settings; drop --resume")
    file_values = load_toml(args.config) if args.config is not None else None
    config = resolve_config(get_preset(args.preset), file_values, values)
    print(config_toml(config, args.preset, file_values, values), end="")
    return 0


# --- tracking --------------------------------------------------------------------------------

_TRACK_OPTIONS = ("project", "entity", "group", "tags")


def _add_tracking(p: argparse.ArgumentParser) -> None:
    group = p.add_argument_group(
        'tracking (Weights & Biases, pip install "polyrl[track]"; WANDB_MODE=offline '
        "needs no account)"
    )
    group.add_argument(
        "--track",
        action="store_true",
        help="log the run to W&B: everything its TensorBoard events hold, as written",
    )
    group.add_argument("--track-project", metavar="NAME", help="W&B project")
    group.add_argument("--track-entity", metavar="NAME", help="W&B user or team")
    group.add_argument("--track-group", metavar="NAME", help="W&B group, e.g. a study's name")
    group.add_argument("--track-tags", metavar="TAG,TAG", help="W&B tags, comma-separated")


def _tracking(args: argparse.Namespace, table: Any, where: str = "") -> Any:
    """The run's ``Tracking``: the config file's ``[track]`` table (``table``, read from
    ``where``) with the --track-* flags over it; None where neither --track nor a table
    asks for it (refusing --track-* then)."""
    from polyrl.integrations.wandb_tracking import Tracking

    given = {k: getattr(args, f"track_{k}") for k in _TRACK_OPTIONS}
    if not args.track and table is None:
        named = [f"--track-{k}" for k, v in given.items() if v is not None]
        if named:
            raise ValueError(f"{', '.join(named)} {'needs' if len(named) == 1 else 'need'} --track")
        return None
    base = Tracking() if table is None else Tracking.from_table(table, where)
    tags = given.pop("tags")
    flags = {k: v for k, v in given.items() if v is not None}
    if tags:
        flags["tags"] = tuple(t.strip() for t in tags.split(","))
    return dataclasses.replace(base, **flags)


# --- building the options from the configs --------------------------------------------------


def _add_setting(
    group: Any,
    section: str,
    name: str,
    default: Any,
    help_text: str,
    shown: str,
    flag: str | None = None,
    kind: Any = None,
) -> None:
    flag = "--" + (flag or name).replace("_", "-")
    # Absent unless given, so that the preset and the file show through.
    kwargs: dict[str, Any] = {"dest": f"{section}.{name}", "default": argparse.SUPPRESS}
    if isinstance(default, bool):
        kwargs["action"] = argparse.BooleanOptionalAction
    else:
        # A setting whose default is None parses as its declared type says (``kind``).
        typed = default
        if default is None and isinstance(kind, str):
            typed = 0 if kind.startswith("int") else "" if kind.startswith("str") else None
        kwargs["type"] = _parser_for(typed)
        kwargs["metavar"] = _metavar(typed)
    text = f"{help_text} [{shown}]" if shown else help_text  # no preset sets some
    group.add_argument(flag, help=text.replace("%", "%%"), **kwargs)


def _parser_for(default: Any) -> Any:
    if isinstance(default, tuple):
        return _int_list
    if isinstance(default, int):
        return _integer
    if isinstance(default, float) or default is None:
        return float
    return str


def _metavar(default: Any) -> str:
    if isinstance(default, tuple):
        return "N,N"
    if isinstance(default, int):
        return "N"
    if isinstance(default, float) or default is None:
        return "X"
    return "NAME"


def _integer(text: str) -> int:
    """An integer, also written as 1e6 or 100_000."""
    try:
        return int(text)
    except ValueError:
        pass
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if not math.isfinite(value) or value != int(value):
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}")
    return int(value)


def _int_list(text: str) -> tuple[int, ...]:
    return tuple(_integer(part) for part in text.split(",") if part.strip())


def _union(dicts: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for d in dicts:
        for k, v in d.items():
            out.setdefault(k, v)
    return out


def _format(value: Any) -> str:
    if isinstance(value, tuple | list):
        return ",".join(str(v) for v in value)
    return f"{value:g}" if isinstance(value, float) else str(value)


def _preset_values(section: str, name: str, default: Any) -> str:
    shown = []
    for preset, values in sorted(PRESETS.items()):
        value = values.get(section, {}).get(name, default)
        if value is not None:
            shown.append(f"{preset}: {_format(value)}")
    return ", ".join(shown)


def _strategy_defaults(name: str, users: list[str]) -> str:
    shown = []
    for strategy in users:
        value = explorer_params(strategy)[name]
        for preset, values in sorted(PRESETS.items()):
            preset_value = values.get("explorer", {}).get(strategy, {}).get(name)
            if preset_value is not None and preset_value != value:
                shown.append(f"{strategy} {preset}: {_format(preset_value)}")
        shown.append(f"{strategy}: {_format(value)}")
    return ", ".join(shown)


def _settings_owners() -> list[str]:
    """The learners whose configs are their own: polyrl's, and the external ones that
    declare settings of their own (the others take a twin's, already listed)."""
    return [*jax_learner_names(), *(a for a in learner_names() if declaration(a).settings)]


def _learner_defaults(name: str) -> str:
    return ", ".join(
        f"{a}: {_format(agent_fields(a)[name])}"
        for a in _settings_owners()
        if name in agent_fields(a)
    )


def _given_settings(args: argparse.Namespace) -> dict[str, dict[str, Any]]:
    values: dict[str, dict[str, Any]] = {}
    for dest, value in vars(args).items():
        if "." in dest:
            section, name = dest.split(".", 1)
            values.setdefault(section, {})[name] = value
    return values


def _given_flags(args: argparse.Namespace) -> list[str]:
    flags = [d for d in vars(args) if "." in d]
    for name in ("config", "out"):
        if getattr(args, name) is not None:
            flags.append(f"--{name}")
    if args.force:
        flags.append("--force")
    return flags
