"""The training loops by the name of their algorithm (``LoopConfig.algorithm``).

Each loop module owns a typed state (a dataclass), ``init(config, spec, streams)`` that
makes it fresh, and ``run(session, state, policy)`` that trains until the budget is spent.
"""

from __future__ import annotations

from types import ModuleType

from polyrl.training import off_policy, polyrl_ddpg

LOOPS: dict[str, ModuleType] = {"polyrl-ddpg": polyrl_ddpg, "off-policy": off_policy}
LOOP_STATES: dict[str, type] = {
    "polyrl-ddpg": polyrl_ddpg.PolyRLDDPGState,
    "off-policy": off_policy.OffPolicyState,
}
