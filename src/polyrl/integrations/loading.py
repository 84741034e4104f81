"""``load``: a trained policy from a run directory or a policy file, whichever learner
trained it.

    load("runs/hopper")                    # the run's policy-final (polyrl's JAX learners)
    load("runs/hopper", policy="best")     # its policy-best, kept at the best evaluation
    load("runs/hopper/policy-best.json")   # a policy file itself (.json, .msgpack or stem)
    load("runs/hopper-sb3-td3")            # an SB3 run: its model.zip

A run directory is recognised by its config.json with a policy-*.json beside it, or, for
an SB3 run, with model.zip. Every policy returned has ``act``, ``predict``, ``obs_dim``,
``action_dim``, ``action_low``, ``action_high``, ``env_id``, ``env_kwargs``, ``wrappers``
(the run's gymnasium wrappers, in order), ``learner`` and ``path``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from polyrl.agents.policy_file import RUN_POLICIES, Policy, load_policy, policy_stem
from polyrl.checks import require_choice
from polyrl.integrations import SB3_MODEL
from polyrl.training.run_dir import CONFIG

if TYPE_CHECKING:
    from polyrl.integrations.sb3_policy import SB3Policy


def load(path: str | os.PathLike, policy: str = "final") -> Policy | SB3Policy:
    """The policy at ``path``, ready to act.

    Args:
        path: a run directory, or a policy file (its ``.json``, ``.msgpack`` or stem).
        policy: for a run directory of polyrl's own learners, ``final`` (the end of
            training) or ``best`` (the best evaluation); an SB3 run has ``final`` only.
            Ignored for a policy file.

    Raises:
        ValueError: where ``path`` is neither a run directory with a policy nor a policy
            file, or the run lacks the policy asked for.
    """
    require_choice("policy", policy, RUN_POLICIES)
    path = Path(path)
    if not path.is_dir():
        stem = policy_stem(path)
        if stem.with_name(stem.name + ".json").is_file():
            return load_policy(path)
        raise ValueError(_not_a_policy(path))
    if not (path / CONFIG).is_file():
        raise ValueError(_not_a_policy(path))
    name = RUN_POLICIES[policy]
    if (path / f"{name}.json").is_file():
        return load_policy(path / name)
    if (path / SB3_MODEL).is_file():
        if policy != "final":
            raise ValueError(
                f"{path} is an SB3 run: it keeps its final model ({SB3_MODEL}) only, so "
                f"policy must be 'final', got {policy!r}"
            )
        # Imported here: SB3 and torch are an optional extra that polyrl's own policies
        # do not need.
        from polyrl.integrations.sb3_policy import load_sb3_policy

        return load_sb3_policy(path)
    present = sorted(p.stem for p in path.glob("policy-*.json"))
    if present:
        raise ValueError(
            f"run {path} has no {name}.json (policy={policy!r}); it has "
            f"{', '.join(present)}: choose policy "
            + " or ".join(repr(k) for k, v in RUN_POLICIES.items() if v in present)
        )
    raise ValueError(
        f"run {path} holds no trained policy: neither {name}.json nor {SB3_MODEL} (the "
        "run has not finished, or was made before runs saved their policy)"
    )


def _not_a_policy(path: Path) -> str:
    what = "does not exist" if not path.exists() else "is neither a run nor a policy file"
    return (
        f"{str(path)!r} {what}: expected a run directory (config.json with policy-final.json, "
        f"policy-best.json or {SB3_MODEL}) or a policy file (.json/.msgpack)"
    )
