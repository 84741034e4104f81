"""Config files: TOML read into the three sections of a run's settings, refusing
malformed TOML and unknown keys with the closest valid names.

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
    [[wrapper]]             # a gymnasium wrapper of the task; the tables apply in order
    name = "gymnasium.wrappers:TimeLimit"
    kwargs = { max_episode_steps = 100 }
    [track]                 # log the run to W&B, as --track does
    project = "polyrl"
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from polyrl.checks import unknown_name_message
from polyrl.explore.base import is_strategy_table
from polyrl.settings.loop import LOOP_FIELDS, RENAMED_LOOP_FIELDS
from polyrl.settings.schema import all_agent_fields, all_explorer_params, explorer_params
from polyrl.settings.toml_file import read_toml

Sections = dict[str, dict[str, Any]]
TRACK_TABLE = "track"  # W&B tracking of the run (integrations.wandb_tracking), not a setting
WRAPPER_TABLES = "wrapper"  # [[wrapper]]: the loop's wrappers, one table each, in order


def load_toml(path: str | Path) -> Sections:
    """Read a config file into the three sections, refusing malformed TOML and unknown keys.

    Loop settings are top-level keys; ``[agent]`` and ``[explorer]`` hold the others, and
    their ``name`` key chooses the learner and the strategy. A ``[track]`` table is not a
    setting of the run but where it is tracked: ``load_track_table`` reads it.
    """
    data = read_toml(path, "config file")
    data.pop(TRACK_TABLE, None)
    return split_sections(data, f"config file {str(path)!r}")


def load_track_table(path: str | Path) -> Any:
    """The config file's ``[track]`` table as written (checked by
    ``polyrl.integrations.wandb_tracking.Tracking.from_table``), None where it has none."""
    return read_toml(path, "config file").get(TRACK_TABLE)


def split_sections(data: dict[str, Any], where: str) -> Sections:
    """Loop settings (top-level keys) and the ``agent`` and ``explorer`` tables of a
    config's TOML data, refusing unknown keys with the closest valid ones; ``where`` names
    the source in messages.

    A table's ``name`` is the loop's ``agent`` or ``explorer``: TOML cannot hold both a
    top-level ``explorer = "gaussian"`` and an ``[explorer]`` table, so the table names its
    strategy itself. The top-level form stays valid for a file without the table.
    """
    sections: Sections = {"loop": {}, "agent": {}, "explorer": {}}
    agent_keys = all_agent_fields()
    explorer_keys = all_explorer_params()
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
        elif key == WRAPPER_TABLES:
            sections["loop"]["wrappers"] = value
        elif key in LOOP_FIELDS or key in RENAMED_LOOP_FIELDS:
            sections["loop"][RENAMED_LOOP_FIELDS.get(key, key)] = value
        elif key in agent_keys or key in explorer_keys:
            table = "agent" if key in agent_keys else "explorer"
            raise ValueError(f"{where}: {key!r} belongs in the [{table}] table")
        else:
            valid = [*LOOP_FIELDS, "[agent]", "[explorer]", f"[[{WRAPPER_TABLES}]]"]
            raise ValueError(f"{where}: " + unknown_name_message("key", key, valid))
    return sections


def _check_strategy_table(name: str, table: dict[str, Any], where: str) -> None:
    """Every key of an [explorer.NAME] table is a parameter of strategy ``name``."""
    params = list(explorer_params(name))
    for key in table:
        if key not in params:
            raise ValueError(
                f"{where}: " + unknown_name_message(f"[explorer.{name}] key", key, params)
            )
