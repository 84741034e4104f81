"""Stepping an env with a strategy, and gathering its transitions into blocks on the host.

Every path that steps an env with an exploration strategy (both training loops and
``polyrl explore``) goes through ``EnvRunner.act_and_step``. Its rule for an episode's
end is the one of every path, Stable-Baselines3's action noise included
(``polyrl.explore.end_episodes``): whether the env terminated or truncated, the strategy
is told and restarts that env's episode, since the env's next state is a fresh reset.
A full block of transitions goes to a replay buffer in one jitted call.

An invalid action (a chain with the paper's ``restart`` boundary stepping out of the box,
``Explorer.invalid``) ends the episode before it is applied, as Algorithm 1 (lines 14-16)
has it: the invalid action never reaches the env, the env resets, and the new chain's
start A_0, which the strategy returned in its place, is the new episode's first action.
The step is counted and stored as it happened: (S_0, A_0, R_1, S_1). The episode that
ended keeps its last transition as stored, not terminal: its state was valid and its
value is that of going on (an invalid action says nothing about the state), so the
critic bootstraps from it, as from a time limit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from polyrl.agents import AgentSpec, Batch
from polyrl.envs import position_xy
from polyrl.explore import Explorer, build_explorer, end_episodes
from polyrl.explore.params import StrategyParams
from polyrl.training.divergence import check_action
from polyrl.training.environment import flat_obs
from polyrl.training.seeding import next_reset_seed

_ONE_ENV = np.array([True])


class TransitionBlock:
    """Up to ``capacity`` transitions in preallocated numpy arrays (float32, the buffers'
    dtype, unless ``dtype`` says otherwise).

    With ``positions``, ``xy`` (capacity, 2) also keeps the task's 2-D position
    (``polyrl.envs.position_xy``) of the state each action was taken in, for
    state-coverage maps.
    """

    def __init__(
        self,
        capacity: int,
        obs_dim: int,
        action_dim: int,
        *,
        positions: bool = False,
        dtype: type = np.float32,
    ) -> None:
        self.capacity = capacity
        self.xy = np.zeros((capacity, 2)) if positions else None
        self.obs = np.zeros((capacity, obs_dim), dtype)
        self.action = np.zeros((capacity, action_dim), dtype)
        self.reward = np.zeros((capacity,), dtype)
        self.next_obs = np.zeros((capacity, obs_dim), dtype)
        self.terminated = np.zeros((capacity,), dtype)
        self.size = 0

    def append(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
    ) -> None:
        i = self.size
        self.obs[i], self.action[i], self.reward[i] = obs, action, reward
        self.next_obs[i], self.terminated[i] = next_obs, terminated
        self.size += 1

    @property
    def full(self) -> bool:
        return self.size == self.capacity

    def take(self) -> Batch:
        """The stored transitions as a Batch (copies, leading axis = size), and empty."""
        n, self.size = self.size, 0
        return Batch(
            obs=self.obs[:n].copy(),
            action=self.action[:n].copy(),
            reward=self.reward[:n].copy(),
            next_obs=self.next_obs[:n].copy(),
            terminated=self.terminated[:n].copy(),
        )


@dataclass
class StepResult:
    """What one env step gave, beyond the transition itself."""

    terminated: bool
    truncated: bool
    restarted: bool = False  # the episode before this step ended at an invalid action

    @property
    def done(self) -> bool:
        return self.terminated or self.truncated


@dataclass
class EnvRunner:
    """The training env, its reset stream and the running episode.

    Between an episode's end and the next step, ``obs`` is None: the next ``step`` resets
    the env with a seed drawn from ``rng``. At that point the runner's whole state is
    ``rng`` and the counters, which is why checkpoints are taken there.
    """

    env: gym.Env
    rng: np.random.Generator
    obs: np.ndarray | None = None
    episode_return: float = 0.0
    episode_length: int = 0
    episodes: int = 0  # episodes that ended (terminated, truncated or at an invalid action)
    invalid_actions: int = 0  # episodes that ended at an invalid action
    steps: int = 0  # env steps taken
    # (env step at its end, return, length) of each episode finished since last taken
    finished: list[tuple[int, float, int]] = field(default_factory=list)

    def reset(self) -> np.ndarray:
        """Start a new episode now, seeded from the stream; returns the first obs."""
        obs, _ = self.env.reset(seed=next_reset_seed(self.rng))
        self.obs = flat_obs(obs)
        self.episode_return, self.episode_length = 0.0, 0
        return self.obs

    def current_obs(self) -> np.ndarray:
        """The observation to act on, resetting first if the last episode ended."""
        return self.reset() if self.obs is None else self.obs

    def act_and_step(
        self, strategy: Explorer, policy_action: Any, block: TransitionBlock
    ) -> StepResult:
        """The strategy's action on the current obs, given the policy's action (action_dim,)
        (a device array still being computed is waited for here), applied and stored in
        ``block``; at an episode's end the strategy restarts that episode. Where the
        strategy's action was invalid, the episode ends first (see the module docstring).
        """
        obs = self.current_obs()
        policy = np.asarray(policy_action, dtype=np.float64)[None]
        action = strategy.act(policy, obs[None])[0]
        restarted = bool(strategy.invalid[0])
        if restarted:
            # The strategy has restarted its chain already; it is told, not reset again.
            self.end_episode()
            self.invalid_actions += 1
            strategy.end_episode(_ONE_ENV)
        step = self.step(action, block)
        if step.done:
            end_episodes(strategy, _ONE_ENV)
        return StepResult(step.terminated, step.truncated, restarted)

    def step(self, action: np.ndarray, block: TransitionBlock) -> StepResult:
        """Apply ``action`` (action_dim,), store the transition in ``block``; a non-finite
        action raises ``DivergedError`` instead."""
        check_action(action, self.steps + 1)
        obs = self.current_obs()
        if block.xy is not None:
            block.xy[block.size] = position_xy(self.env)
        next_obs, reward, terminated, truncated, _ = self.env.step(action)
        next_obs = flat_obs(next_obs)
        # A truncated transition keeps its true next state and bootstraps from it.
        block.append(obs, action, float(reward), next_obs, bool(terminated))
        self.episode_return += float(reward)
        self.episode_length += 1
        self.steps += 1
        if terminated or truncated:
            self.end_episode()
        else:
            self.obs = next_obs
        return StepResult(bool(terminated), bool(truncated))

    def end_episode(self) -> None:
        """The running episode ended (it is reported); the next step resets."""
        self.finished.append((self.steps, self.episode_return, self.episode_length))
        self.episodes += 1
        self.obs = None

    @property
    def has_position(self) -> bool:
        """Whether the task has a 2-D position to record (``polyrl.envs.position_xy``)."""
        try:
            position_xy(self.env)
        except ValueError:
            return False
        return True

    def abandon_episode(self) -> None:
        """Drop the running episode unfinished (its return is not reported)."""
        self.obs = None

    def take_finished(self) -> list[tuple[int, float, int]]:
        """The episodes finished since the last call: (env step at the end, return, length)."""
        finished, self.finished = self.finished, []
        return finished

    def state(self) -> dict[str, Any]:
        """What a checkpoint keeps; valid only between episodes (``obs`` is None)."""
        if self.obs is not None:
            raise RuntimeError("an env runner is checkpointed only between episodes")
        return {
            "rng": self.rng,
            "episodes": self.episodes,
            "steps": self.steps,
            "invalid_actions": self.invalid_actions,
            "finished": [list(e) for e in self.finished],
        }

    def restore(self, state: dict[str, Any]) -> None:
        self.rng, self.episodes, self.steps = state["rng"], state["episodes"], state["steps"]
        self.finished = [(int(s), float(r), int(n)) for s, r, n in state["finished"]]
        # Checkpoints written before invalid actions ended episodes have no count.
        self.invalid_actions = state.get("invalid_actions", 0)
        self.obs, self.episode_return, self.episode_length = None, 0.0, 0


def make_strategy(
    name: str, params: StrategyParams, spec: AgentSpec, rng: np.random.Generator
) -> Explorer:
    """Strategy ``name`` with its validated ``params`` for one env in the task's action
    box, started."""
    strategy = build_explorer(
        name,
        params,
        low=np.asarray(spec.action_low),
        high=np.asarray(spec.action_high),
        dim=spec.action_dim,
        batch_size=1,
        seed=rng,
    )
    strategy.reset()
    return strategy
