"""polyrl: trajectory-based exploration for continuous-control reinforcement learning.

Exploratory actions follow a locally self-avoiding random walk, a freely-rotating polymer
chain whose persistence length sets how long the walk keeps its direction (PolyRL).

    import polyrl
    run = polyrl.train("Hopper-v5", explorer="polyrl", agent="ddpg", preset="fast",
                       steps=20_000, seed=0, out="runs/h0")
    policy = polyrl.load("runs/h0")

The package's functions are ``polyrl.api``'s; importing them loads neither JAX nor torch.
"""

from __future__ import annotations

from polyrl.envs.registration import register_envs as _register_envs
from polyrl.integrations.sb3_learners import register_sb3_learners as _register_sb3_learners
from polyrl.version import __version__

# Registers the polyrl gymnasium ids (polyrl/Maze2D-v0, polyrl/Sparse*-v0) by entry-point
# strings: this imports gymnasium, but neither MuJoCo nor the environment modules.
_register_envs()
# The Stable-Baselines3 learners join the settings' catalogue (data only: no torch), so
# that every layer that names learners knows them without importing a layer above it.
_register_sb3_learners()

from polyrl.api import benchmark, load, report, resume, sweep, train, tune  # noqa: E402
from polyrl.integrations.wandb_tracking import Tracking  # noqa: E402

__all__ = [
    "Tracking",
    "__version__",
    "benchmark",
    "load",
    "report",
    "resume",
    "sweep",
    "train",
    "tune",
]
