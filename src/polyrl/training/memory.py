"""The memory a run needs, estimated before anything is allocated.

A run whose buffers or networks do not fit would fail deep inside JAX
(RESOURCE_EXHAUSTED), or be killed by the system minutes or hours in, at its first
checkpoint; ``require_memory`` refuses it first, with the estimate. What it counts:

- replay buffers, allocated at full capacity: capacity × (2 obs_dim + action_dim + 2) ×
  4 bytes (float32 obs, next_obs, action, reward, terminated; ``polyrl.replay``; one more
  float32 with VIME's bonus column), B^d and,
  for Algorithm 1, B^e;
- the learner's state: parameters, Adam moments and target networks, sized from the
  learner's own ``init`` by ``jax.eval_shape`` (which allocates nothing);
- Algorithm 1's kept exploration steps (exploration.npz), (obs_dim + action_dim) × 4 + 32
  bytes each (the task's position counted always), twice at a checkpoint (kept, joined);
- a checkpoint's copies on the host: the .npz built in memory and its bytes, 2 × (the
  buffers' filled part + the learner's state);
- one update's batch: its sampled transitions and the activations of its forward and
  backward passes, batch_size × (a buffer row + 8 × the hidden widths' sum × 4 bytes),
  8 for the actor, the critics (twin for TD3 and SAC) and their targets, each with its
  gradient: an upper estimate, which a batch of 10^8 exceeds any memory by.

Compared with the memory of the machine (``os.sysconf``: SC_PHYS_PAGES × SC_PAGE_SIZE);
on an accelerator the buffers and the learner's state are compared with its own memory
as well.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import numpy as np

from polyrl.agents import AgentSpec, get_learner
from polyrl.checks import format_bytes, machine_memory
from polyrl.settings import TrainConfig
from polyrl.training.idle import phase_steps

_FLOAT32 = 4


@dataclass(frozen=True)
class MemoryEstimate:
    """Bytes a run needs: ``device`` where its arrays live, ``host`` in the machine's RAM
    besides (on a CPU the two are one memory); ``parts`` names each term."""

    device: int
    host: int
    parts: dict[str, int]


def estimate(config: TrainConfig, spec: AgentSpec) -> MemoryEstimate:
    """What a run of ``config`` on a task of ``spec`` needs."""
    loop = config.loop
    # VIME's bonus is a column of the plain loop's buffer (polyrl.replay.ReplayState.bonus).
    bonus = 1 if loop.explorer == "vime" else 0
    row = (2 * spec.obs_dim + spec.action_dim + 2 + bonus) * _FLOAT32
    explore_steps, policy_steps = phase_steps(loop)
    buffers = loop.buffer_size * row
    filled = min(loop.buffer_size, policy_steps) * row
    record = 0
    if loop.algorithm == "polyrl-ddpg":
        buffers += loop.exploration_buffer_size * row
        filled = (
            min(loop.buffer_size, policy_steps) + min(loop.exploration_buffer_size, explore_steps)
        ) * row
        kept = -(-explore_steps // loop.record_exploration_every)
        per_step = (spec.obs_dim + spec.action_dim) * _FLOAT32 + 32
        record = 2 * kept * per_step
    learner = learner_state_bytes(config, spec)
    batch = config.agent.batch_size * (row + 8 * sum(config.agent.hidden_sizes) * _FLOAT32)
    parts = {
        "replay buffers": buffers,
        "learner state": learner,
        "update batch": batch,
        "exploration record": record,
        "checkpoint copies": 2 * (filled + learner),
    }
    host = parts["exploration record"] + parts["checkpoint copies"]
    return MemoryEstimate(device=buffers + learner + batch, host=host, parts=parts)


def learner_state_bytes(config: TrainConfig, spec: AgentSpec) -> int:
    """Bytes of the learner's state (networks, optimiser moments, targets), unallocated."""
    learner = get_learner(config.loop.agent)
    shapes = jax.eval_shape(lambda key: learner.init(key, spec, config.agent), jax.random.key(0))
    return sum(
        int(np.prod(leaf.shape)) * np.dtype(leaf.dtype).itemsize
        for leaf in jax.tree.leaves(shapes)
        if hasattr(leaf, "shape")
    )


def device_memory() -> int | None:
    """Bytes of memory of JAX's default device where it has its own (None on a CPU)."""
    device = jax.devices()[0]
    if device.platform == "cpu":
        return None
    stats = device.memory_stats() or {}
    return stats.get("bytes_limit")


def require_memory(config: TrainConfig, spec: AgentSpec) -> None:
    """Refuse (ValueError) a run that cannot fit in this machine's memory, with the estimate."""
    need = estimate(config, spec)
    on_device = device_memory()
    if on_device is not None and need.device > on_device:
        _refuse(config, need, need.device, on_device, "the accelerator's memory")
    total = need.host if on_device is not None else need.host + need.device
    have = machine_memory()
    if total > have:
        _refuse(config, need, total, have, "this machine's memory")


def _refuse(config: TrainConfig, need: MemoryEstimate, total: int, have: int, where: str) -> None:
    parts = ", ".join(f"{name} {format_bytes(size)}" for name, size in need.parts.items() if size)
    loop = config.loop
    hidden = ",".join(str(h) for h in config.agent.hidden_sizes)
    # The hint names the settings of the largest part.
    hints = {
        "replay buffers": f"buffer_size {loop.buffer_size}"
        + (
            f" or exploration_buffer_size {loop.exploration_buffer_size}"
            if loop.algorithm == "polyrl-ddpg"
            else ""
        ),
        "learner state": f"hidden_sizes {hidden}",
        "update batch": f"batch_size {config.agent.batch_size} or hidden_sizes {hidden}",
        "exploration record": f"steps {loop.steps} or exploration_steps "
        f"{loop.exploration_steps}, or raise record_exploration_every "
        f"{loop.record_exploration_every}",
        "checkpoint copies": f"buffer_size {loop.buffer_size} or hidden_sizes {hidden}",
    }
    largest = max(need.parts, key=lambda name: need.parts[name])
    raise ValueError(
        f"this run needs about {format_bytes(total)} ({parts}) but {where} is "
        f"{format_bytes(have)}: lower {hints[largest]}"
    )
