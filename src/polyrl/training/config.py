"""The configuration of a training run: typed, validated once, resolved from three layers.

A run is described by a ``TrainConfig`` of three parts:

- ``loop``: a ``LoopConfig`` (task, learner and strategy names, budgets, buffers, the two
  phases of Algorithm 1, evaluation, logging);
- ``agent``: the learner's own config dataclass (``polyrl.agents.config_for``);
- ``explorer``: the keyword parameters of the exploration strategy (``make_explorer``).

Values come from a preset, then a TOML file, then the command line, each overriding the
one before (``resolve_config``). In the TOML file the loop's fields sit at the top level
and the other two parts in ``[agent]`` and ``[explorer]`` tables, whose ``name`` key
chooses the learner or the strategy (``split_sections``):

    env = "Hopper-v5"
    steps = 100000
    [agent]
    name = "td3"            # the same as a top-level agent = "td3"
    actor_lr = 0.001
    [explorer]
    name = "polyrl"         # the same as a top-level explorer = "polyrl"
    persistence_length = 0.04
    [explorer.gaussian]     # values for that strategy alone, should the run use it
    sigma = 0.4
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from polyrl.agents.config import config_for, learner_names
from polyrl.checks import (
    require_choice,
    require_int_at_least,
    require_non_negative,
    unknown_name_message,
)
from polyrl.envs.kwargs import check_env_kwargs_values
from polyrl.explore import explorer_names
from polyrl.explore.base import is_strategy_table, make_params, params_class, strategy_values
from polyrl.explore.gsde import GSDE_AGENT, gsde_refusal
from polyrl.explore.params import defaults, help_line
from polyrl.training import external_learners as external
from polyrl.training.random_steps import resolve_random_steps
from polyrl.training.toml_file import read_toml  # also read from here (sweep files)


def _setting(default: Any, help_text: str) -> Any:
    return dataclasses.field(default=default, metadata={"help": help_text})


@dataclass(frozen=True)
class LoopConfig:
    """The training loop's settings. Defaults are the paper's (see ``presets.PAPER``).

    Steps are environment steps; every env step counts, exploration phase included.
    """

    env: str = _setting(
        "Hopper-v5",
        "gymnasium id of the task (its action space a Box), or module:id for an env that "
        "module registers",
    )
    # Not hashed: a dict. Checked against the env's constructor where the env is made.
    env_kwargs: dict[str, Any] = dataclasses.field(
        default_factory=dict,
        hash=False,
        metadata={"help": "keyword arguments of the task, gymnasium.make(env, **env_kwargs)"},
    )
    agent: str = _setting("ddpg", "learner (an sb3-* one takes its JAX twin's settings)")
    explorer: str = _setting("polyrl", "exploration strategy")
    algorithm: str = _setting(
        "auto",
        "training loop: polyrl-ddpg (Algorithm 1: exploration phase, then the policy "
        "phase), off-policy (the plain loop), or auto: polyrl-ddpg for --explorer polyrl, "
        "else off-policy",
    )
    seed: int = _setting(0, "the one seed every random stream of the run is split from")
    steps: int = _setting(1_000_000, "total env steps, every phase included")
    buffer_size: int = _setting(1_000_000, "capacity of the replay buffer (B^d)")
    learning_starts: int = _setting(
        10_000, "a buffer trains the learner once it holds more transitions than this"
    )
    random_steps: int | None = _setting(
        None,
        "the plain loop's first N env steps act uniformly at random; default the learner's "
        "reference (ddpg 0, td3 25000, sac 10000); none in Algorithm 1 or with warmup",
    )
    updates_per_step: int = _setting(1, "gradient updates per env step")
    train_every: int = _setting(
        1, "k: collect k env steps, add them, then run k * updates-per-step updates in one call"
    )
    exploration_steps: int = _setting(20_000, "E: exploration-phase steps per cycle")
    policy_steps: int = _setting(1_000, "T: policy-phase (the paper's DDPG-phase) steps per cycle")
    block_size: int = _setting(1_000, "exploration transitions go to B^e in blocks of this many")
    exploration_buffer_size: int = _setting(1_000_000, "capacity of B^e")
    policy_noise: float = _setting(
        0.1, "σ of the Gaussian noise on the actor in the policy phase, action units (0: none)"
    )
    record_exploration_every: int = _setting(
        1, "keep every n-th exploration step in exploration.npz"
    )
    eval_every: int = _setting(5_000, "env steps between evaluations")
    eval_episodes: int = _setting(10, "K: evaluation episodes of the deterministic actor")
    eval_max_steps: int = _setting(1_000, "steps per evaluation episode, at most")
    log_every: int = _setting(1_000, "env steps between rows of metrics.csv")
    checkpoint_every: int = _setting(
        10_000, "env steps between checkpoints, at least (taken between episodes or cycles)"
    )

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.env, str) or not self.env:
            raise ValueError(f"env must be a non-empty gymnasium id, got {self.env!r}")
        set_(self, "env_kwargs", check_env_kwargs_values(self.env_kwargs))
        set_(self, "agent", require_choice("agent", self.agent, external.agent_names()))
        set_(self, "explorer", require_choice("explorer", self.explorer, explorer_names()))
        if self.explorer == "gsde" and self.agent != GSDE_AGENT:  # it lives in SB3's SAC
            raise ValueError(gsde_refusal(self.agent))
        for name, minimum in _INT_MINIMA.items():
            set_(self, name, require_int_at_least(name, getattr(self, name), minimum))
        algorithm = require_choice("algorithm", self.algorithm, ("auto", *ALGORITHMS))
        if algorithm == "auto":  # SB3's learners run their own plain loop
            algorithm_1 = self.explorer == "polyrl" and not external.is_external(self.agent)
            algorithm = "polyrl-ddpg" if algorithm_1 else "off-policy"
        set_(self, "algorithm", algorithm)
        set_(self, "random_steps", resolve_random_steps(self))
        set_(self, "policy_noise", require_non_negative("policy_noise", self.policy_noise))
        # A block is added to a buffer in one piece, so it must fit.
        pairs = (("train_every", "buffer_size"), ("block_size", "exploration_buffer_size"))
        for block, buffer in pairs:
            if getattr(self, block) > getattr(self, buffer):
                raise ValueError(
                    f"{block} must be <= {buffer} ({getattr(self, buffer)}), "
                    f"got {getattr(self, block)}"
                )
        # A buffer trains once it holds more than learning_starts (polyrl.training.untrained).
        if self.buffer_size <= self.learning_starts:
            raise ValueError(
                f"buffer_size must be > learning_starts ({self.learning_starts}), got "
                f"{self.buffer_size}: the buffer could never hold enough to train the learner"
            )


# The training loops ``algorithm`` names (``polyrl.training.loops``).
ALGORITHMS = ("polyrl-ddpg", "off-policy")
_INT_MINIMA = {
    "seed": 0,
    "steps": 1,
    "buffer_size": 1,
    "learning_starts": 0,
    "updates_per_step": 1,
    "train_every": 1,
    "exploration_steps": 1,
    "policy_steps": 1,
    "block_size": 1,
    "exploration_buffer_size": 1,
    "record_exploration_every": 1,
    "eval_every": 1,
    "eval_episodes": 1,
    "eval_max_steps": 1,
    "log_every": 1,
    "checkpoint_every": 1,
}

LOOP_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(LoopConfig))
# Loop settings renamed since runs were first written; their old names are still read.
RENAMED_LOOP_FIELDS = {"ddpg_steps": "policy_steps", "ddpg_noise": "policy_noise"}


def current_loop_names(values: dict[str, Any]) -> dict[str, Any]:
    """``values`` with loop settings of their old names under their current ones."""
    return {RENAMED_LOOP_FIELDS.get(k, k): v for k, v in values.items()}


@dataclass(frozen=True)
class TrainConfig:
    """A whole run: the loop, the learner's config and the strategy's parameters."""

    loop: LoopConfig
    agent: Any  # the learner's config dataclass, e.g. polyrl.agents.DDPGConfig
    explorer: dict[str, Any]  # keyword parameters of make_explorer(loop.explorer, ...)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able data; ``from_dict`` inverts it."""
        agent = dataclasses.asdict(self.agent)
        agent = {k: list(v) if isinstance(v, tuple) else v for k, v in agent.items()}
        loop = dataclasses.asdict(self.loop)
        if not loop["env_kwargs"]:
            # A run with none keeps the config.json it had before env_kwargs existed, so
            # that those runs resume and compare equal to it.
            del loop["env_kwargs"]
        return {"loop": loop, "agent": agent, "explorer": dict(self.explorer)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        """Rebuild and revalidate a config written by ``to_dict``."""
        return build_config(data.get("loop", {}), data.get("agent", {}), data.get("explorer", {}))


# --- what each learner and strategy accepts -------------------------------------------------


def agent_fields(agent: str) -> dict[str, Any]:
    """Field name -> default of learner ``agent``'s config (an SB3 learner: its twin's)."""
    return dataclasses.asdict(config_for(external.settings_learner(agent)))


def explorer_params(explorer: str) -> dict[str, Any]:
    """Parameter name -> default of strategy ``explorer``, from its declaration."""
    return defaults(params_class(explorer))


def explorer_param_help(explorer: str) -> dict[str, str]:
    """Parameter name -> its help line (unit and allowed values included)."""
    cls = params_class(explorer)
    return {name: help_line(cls, name) for name in explorer_params(explorer)}


# --- building and resolving -----------------------------------------------------------------


def build_config(
    loop: dict[str, Any], agent: dict[str, Any], explorer: dict[str, Any]
) -> TrainConfig:
    """A validated ``TrainConfig`` from the three parts' values (missing ones: defaults).

    Raises ValueError naming the bad value, its allowed range and, for unknown names, the
    closest valid ones.
    """
    loop = current_loop_names(loop)
    for key in loop:
        if key not in LOOP_FIELDS:
            raise ValueError(unknown_name_message("loop setting", key, LOOP_FIELDS))
    loop_config = LoopConfig(**loop)
    agent_config = config_for(external.settings_learner(loop_config.agent), **agent)
    if external.is_external(loop_config.agent):
        external.check_resolved(loop_config, agent_config)
    params = dataclasses.asdict(make_params(loop_config.explorer, **explorer))
    return TrainConfig(loop=loop_config, agent=agent_config, explorer=params)


def resolve_config(
    preset: dict[str, dict[str, Any]],
    file_values: dict[str, dict[str, Any]] | None = None,
    cli_values: dict[str, dict[str, Any]] | None = None,
) -> TrainConfig:
    """Preset < file < command line, each a dict of the three sections.

    A preset's agent values apply where the chosen learner has that field (a preset
    serves every learner), its explorer values are per strategy name; the file's and
    command line's values must exist for the chosen learner and strategy (an SB3 one's
    default: ``external_learners.DEFAULT_EXPLORERS``), except in a table of another
    strategy's own values (``[explorer.gaussian]``, ``explore.base.strategy_values``).
    """
    given = merge_layers({}, file_values, cli_values)
    loop = {**current_loop_names(preset.get("loop", {})), **given["loop"]}
    agent = loop.get("agent", LoopConfig.agent)
    loop.setdefault("explorer", external.default_explorer(agent, LoopConfig.explorer))
    loop_config = LoopConfig(**{k: v for k, v in loop.items() if k in LOOP_FIELDS})
    fields = agent_fields(loop_config.agent)
    params = explorer_params(loop_config.explorer)
    agent = {k: v for k, v in preset.get("agent", {}).items() if k in fields}
    strategy = loop_config.explorer
    preset_explorer = strategy_values(preset.get("explorer", {}), strategy)
    explorer = {k: v for k, v in preset_explorer.items() if k in params}
    # Layer by layer, so that a file's [explorer.NAME] table is overridden by a plain
    # value on the command line (the layer above), as every other value is.
    for layer in (file_values, cli_values):
        explorer.update(strategy_values((layer or {}).get("explorer", {}), strategy))
    return build_config(loop, {**agent, **given["agent"]}, explorer)


def merge_layers(*layers: dict[str, dict[str, Any]] | None) -> dict[str, dict[str, Any]]:
    """The three sections of ``layers`` merged, each layer overriding the ones before
    (preset < file < command line). The one merge of every run, JAX or Stable-Baselines3;
    a preset's per-strategy explorer values are picked by ``resolve_config``."""
    merged: dict[str, dict[str, Any]] = {"loop": {}, "agent": {}, "explorer": {}}
    for layer in layers:
        # The env's keyword arguments merge key by key, as the [agent] table's do.
        kwargs = (layer or {}).get("loop", {}).get("env_kwargs")
        if isinstance(kwargs, dict):
            kwargs = {**merged["loop"].get("env_kwargs", {}), **kwargs}
        for section in merged:
            values = (layer or {}).get(section, {})
            merged[section].update(current_loop_names(values) if section == "loop" else values)
        if isinstance(kwargs, dict):
            merged["loop"]["env_kwargs"] = kwargs
    return merged


def load_toml(path: str | Path) -> dict[str, dict[str, Any]]:
    """Read a config file into the three sections, refusing malformed TOML and unknown keys.

    Loop settings are top-level keys; ``[agent]`` and ``[explorer]`` hold the others, and
    their ``name`` key chooses the learner and the strategy.
    """
    return split_sections(read_toml(path, "config file"), f"config file {str(path)!r}")


def split_sections(data: dict[str, Any], where: str) -> dict[str, dict[str, Any]]:
    """Loop settings (top-level keys) and the ``agent`` and ``explorer`` tables of a
    config's TOML data, refusing unknown keys with the closest valid ones; ``where`` names
    the source in messages.

    A table's ``name`` is the loop's ``agent`` or ``explorer``: TOML cannot hold both a
    top-level ``explorer = "gaussian"`` and an ``[explorer]`` table, so the table names its
    strategy itself. The top-level form stays valid for a file without the table.
    """
    sections: dict[str, dict[str, Any]] = {"loop": {}, "agent": {}, "explorer": {}}
    agent_keys = _all_agent_fields()
    explorer_keys = _all_explorer_params()
    for key, value in data.items():
        if key in ("agent", "explorer") and isinstance(value, dict):
            table = dict(value)
            if "name" in table:
                name = table.pop("name")
                if not isinstance(name, str):
                    raise ValueError(
                        f"{where}: [{key}] name must be a {key} name (a string), got "
                        f"{name!r} ({type(name).__name__})"
                    )
                sections["loop"][key] = name
            sections[key].update(table)
            valid = agent_keys if key == "agent" else explorer_keys
            for sub, sub_value in table.items():
                if key == "explorer" and is_strategy_table(sub, sub_value):
                    _check_strategy_table(sub, sub_value, where)
                elif sub not in valid:
                    raise ValueError(
                        f"{where}: " + unknown_name_message(f"[{key}] key", sub, [*valid, "name"])
                    )
        elif key in LOOP_FIELDS or key in RENAMED_LOOP_FIELDS:
            sections["loop"][RENAMED_LOOP_FIELDS.get(key, key)] = value
        elif key in agent_keys or key in explorer_keys:
            table = "agent" if key in agent_keys else "explorer"
            raise ValueError(f"{where}: {key!r} belongs in the [{table}] table")
        else:
            valid = [*LOOP_FIELDS, "[agent]", "[explorer]"]
            raise ValueError(f"{where}: " + unknown_name_message("key", key, valid))
    return sections


@cache
def _all_agent_fields() -> tuple[str, ...]:
    return tuple(sorted({f for a in learner_names() for f in agent_fields(a)}))


def _check_strategy_table(name: str, table: dict[str, Any], where: str) -> None:
    """Every key of an [explorer.NAME] table is a parameter of strategy ``name``."""
    params = list(explorer_params(name))
    for key in table:
        if key not in params:
            raise ValueError(
                f"{where}: " + unknown_name_message(f"[explorer.{name}] key", key, params)
            )


@cache
def _all_explorer_params() -> tuple[str, ...]:
    return tuple(sorted({p for e in explorer_names() for p in explorer_params(e)}))
