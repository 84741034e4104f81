"""A run's settings: typed, validated once where they enter, resolved from three layers.

A run is described by a ``TrainConfig`` of three parts:

- ``loop``: a ``LoopConfig`` (task, learner and strategy names, budgets, buffers, the two
  phases of Algorithm 1, evaluation, logging), its choices made by ``choice.choose``;
- ``agent``: the learner's own config dataclass (``polyrl.agents.config_for``);
- ``explorer``: the strategy's validated parameters (``polyrl.explore.make_params``).

Values come from a preset (``presets``), then a TOML file (``config_file``), then the
given values (flags, keyword arguments, a sweep point), each overriding the one before:
``resolve_config`` merges them once (``merge``) and validates each value once.

    config = resolve_config(get_preset("fast"), given={"loop": {"env": "Hopper-v5"}})
"""

from polyrl.settings.config_file import load_toml, split_sections
from polyrl.settings.learners import learner_names
from polyrl.settings.loop import LOOP_FIELDS, LoopConfig
from polyrl.settings.presets import DEFAULT_PRESET, PRESETS, get_preset
from polyrl.settings.resolve import resolve_config, resolve_sweep_point
from polyrl.settings.train_config import TrainConfig

__all__ = [
    "DEFAULT_PRESET",
    "LOOP_FIELDS",
    "PRESETS",
    "LoopConfig",
    "TrainConfig",
    "get_preset",
    "learner_names",
    "load_toml",
    "resolve_config",
    "resolve_sweep_point",
    "split_sections",
]
