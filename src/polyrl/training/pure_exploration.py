"""Pure exploration: one env driven by a strategy alone, through the training loops' own
env runner (``polyrl.training.rollout``), so that ``polyrl explore`` and the coverage
benchmark measure the strategy exactly as training runs it.

There is no policy, so the policy's action is zero: noise strategies act as their noise
around zero, chain strategies as their chain.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from polyrl.checks import require_int_at_least
from polyrl.explore import Explorer
from polyrl.explore.trace import ExplorationTrace
from polyrl.training.rollout import EnvRunner, TransitionBlock


def explore_env(
    env: gym.Env,
    explorer: Explorer,
    steps: int,
    *,
    rng: np.random.Generator,
    progress: bool = True,
) -> ExplorationTrace:
    """Take ``steps`` steps in ``env`` with ``explorer`` (built for B = 1 and the env's box).

    Args:
        env: a gymnasium environment with a Box action space and a 2-D position
            (``polyrl.envs.position_xy``).
        explorer: the strategy, started (``reset``).
        steps: number of env steps, >= 1.
        rng: the stream every episode's reset is seeded from (a run's ``env`` stream).
        progress: show a tqdm progress bar.
    """
    n = require_int_at_least("steps", steps, 1)
    runner = EnvRunner(env, rng)
    obs_dim = int(np.prod(env.observation_space.shape))
    dim = int(np.prod(env.action_space.shape))
    # float64, the strategies' own arithmetic: a chain's bonds of b0 = 0.0004 stay exact.
    block = TransitionBlock(n, obs_dim, dim, positions=True, dtype=np.float64)
    starts = np.zeros(n, dtype=bool)
    zero = np.zeros(dim)
    for t in tqdm(range(n), desc=f"exploring with {explorer.name}", disable=not progress):
        starts[t] = runner.obs is None
        # An invalid action ends the episode within the step: it starts a new one too.
        starts[t] |= runner.act_and_step(explorer, zero, block).restarted
    return ExplorationTrace(block.action, block.obs, block.xy, starts)
