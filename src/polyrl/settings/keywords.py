"""Flat keyword settings (``polyrl.train(env, steps=..., sigma=...)``) into the three
sections of a layer, by name."""

from __future__ import annotations

from typing import Any

from polyrl.checks import unknown_name_message
from polyrl.settings.loop import LOOP_FIELDS, RENAMED_LOOP_FIELDS
from polyrl.settings.merge import Sections
from polyrl.settings.schema import all_agent_fields, all_explorer_params

# A strategy's setting named like a loop setting takes this prefix (``explorer_steps``).
EXPLORER_PREFIX = "explorer_"


def split_keywords(settings: dict[str, Any]) -> Sections:
    """Each setting into its section: a loop setting, a learner's setting, or a strategy's
    (``explorer_X`` for a strategy setting ``X`` named like a loop setting). Whether the
    run's learner and strategy take it is checked where the run is resolved.

    Raises ValueError for a name no loop, learner or strategy has, naming the closest.
    """
    agent_keys, explorer_keys = all_agent_fields(), all_explorer_params()
    sections: Sections = {"loop": {}, "agent": {}, "explorer": {}}
    for key, value in settings.items():
        prefixed = key.removeprefix(EXPLORER_PREFIX)
        if key in LOOP_FIELDS or key in RENAMED_LOOP_FIELDS:
            sections["loop"][key] = value
        elif key in agent_keys:
            sections["agent"][key] = value
        elif key in explorer_keys:
            sections["explorer"][key] = value
        elif prefixed != key and prefixed in explorer_keys:
            sections["explorer"][prefixed] = value
        else:
            valid = [*LOOP_FIELDS, *agent_keys, *explorer_keys]
            raise ValueError(unknown_name_message("setting", key, valid))
    return sections
