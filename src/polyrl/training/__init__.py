"""Training loops: Algorithm 1 (PolyRL on DDPG) and the plain off-policy loop.

config = resolve_config(get_preset("fast"), cli_values={"loop": {"env": "Hopper-v5"}})
result = start_run(config, "runs/hopper-polyrl-0")
result = resume_run("runs/hopper-polyrl-0")       # after a kill, from its checkpoint
"""

from typing import TYPE_CHECKING, Any

from polyrl.training.config import LoopConfig, TrainConfig, load_toml, resolve_config
from polyrl.training.presets import DEFAULT_PRESET, PRESETS, get_preset
from polyrl.training.run_dir import METRICS_COLUMNS, TIMING_COLUMNS, RunDirectory

if TYPE_CHECKING:
    from polyrl.training.launch import RunResult, resume_run, start_run

# Imported when first used: the loops import JAX, the configs and presets do not, so that
# the command line's help and config checks stay light.
_LAUNCH_NAMES = ("RunResult", "resume_run", "start_run")

__all__ = [
    "DEFAULT_PRESET",
    "METRICS_COLUMNS",
    "PRESETS",
    "TIMING_COLUMNS",
    "LoopConfig",
    "RunDirectory",
    "RunResult",
    "TrainConfig",
    "get_preset",
    "load_toml",
    "resolve_config",
    "resume_run",
    "start_run",
]


def __getattr__(name: str) -> Any:
    if name in _LAUNCH_NAMES:
        from polyrl.training import launch

        return getattr(launch, name)
    raise AttributeError(f"module 'polyrl.training' has no attribute {name!r}")

