"""Algorithm 1 of the PolyRL paper: a pure exploration phase, then DDPG, each cycle.

    initialise critic Q, actor mu, their targets, and two replay buffers B^e and B^d
    for cycle = 1, 2, ... (the paper's "episode"):
        exploration phase: E steps
            S_0 ~ rho (env reset), A_0 ~ rho (uniform in the box), then the chain
            act A_e, observe S_(e+1), R_(e+1); store in B^e (in blocks)
            if the episode ends: reset the env and restart the chain
            if A_e is invalid (outside the box, boundary restart): end the episode
            once B^e holds more than the minimum: update Q from minibatches of B^e
        policy phase (the paper's DDPG phase): T steps, from the last exploration state
            act mu(s_t) (+ Gaussian noise); store in B^d
            update Q and mu from minibatches of B^d; soft-update the targets

The critic trained in the exploration phase is the critic the policy phase starts with:
it is the same learner state, trained only in its critic there (``train_critic``).

With TD3 or SAC as the learner the same two phases run with that learner's updates (and,
for SAC, its sampled actions plus the noise in the policy phase).

Choices the paper leaves open: an episode that ends by its time limit restarts the chain
as a terminal state does (the rule of every path, ``polyrl.training.rollout``: the env's
next state is a fresh reset); the policy phase's unfinished episode is dropped when the
next cycle resets the env. An invalid action (lines 14-16) is never applied: the episode
ends, the env resets and the new chain's A_0 is the step taken, counted towards E as
Section 3 counts "the total length of the exploratory steps"; the ended episode's last
transition stays non-terminal (``polyrl.training.rollout`` says why). exploration/ marks
those steps (``invalid``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from polyrl.agents import AgentSpec
from polyrl.explore import Explorer, make_params
from polyrl.settings import TrainConfig
from polyrl.training.behaviour import Policy
from polyrl.training.environment import agent_spec
from polyrl.training.rollout import TransitionBlock, make_strategy
from polyrl.training.run_state import CountedBuffer
from polyrl.training.seeding import Streams
from polyrl.training.session import TrainingSession


@dataclass
class PolyRLDDPGState:
    """Algorithm 1's own state.

    Attributes:
        chain: the exploration phase's strategy (the PolyRL chain).
        policy_noise: the Gaussian noise on the actor in the policy phase.
        exploration: B^e, the exploration phase's transitions.
        replay: B^d, the policy phase's transitions.
        cycle: cycles (exploration + policy phase) completed.
        exploration_steps: exploration-phase steps so far.
        recorded: kept (action, obs, env_step, cycle, invalid[, position]) arrays of
            exploration blocks not yet written to exploration/; ``invalid`` marks the steps
            whose chain had stepped out of the box (the episode before them ended there).
        exploration_parts: parts of exploration/ written.
    """

    chain: Explorer
    policy_noise: Explorer
    exploration: CountedBuffer
    replay: CountedBuffer
    cycle: int = 0
    exploration_steps: int = 0
    recorded: list[dict[str, np.ndarray]] = field(default_factory=list)
    exploration_parts: int = 0

    def take_exploration(self) -> dict[str, np.ndarray] | None:
        if not self.recorded:
            return None
        blocks, self.recorded = self.recorded, []
        return {k: np.concatenate([b[k] for b in blocks]) for k in sorted(blocks[0])}


def init(config: TrainConfig, spec: AgentSpec, streams: Streams) -> PolyRLDDPGState:
    """A fresh state: the chain and the policy-phase noise on their streams, empty buffers."""
    loop = config.loop
    noise = make_params("gaussian", sigma=loop.policy_noise)
    obs_dim, action_dim = spec.obs_dim, spec.action_dim
    return PolyRLDDPGState(
        chain=make_strategy(loop.explorer, config.explorer, spec, streams.generator("explorer")),
        policy_noise=make_strategy("gaussian", noise, spec, streams.generator("policy_noise")),
        exploration=CountedBuffer.empty(loop.exploration_buffer_size, obs_dim, action_dim),
        replay=CountedBuffer.empty(loop.buffer_size, obs_dim, action_dim),
    )


def run(session: TrainingSession, state: PolyRLDDPGState, policy: Policy) -> None:
    """Train ``session``'s learner by Algorithm 1 until its step budget is spent."""
    loop, run, runner, learner = session.loop, session.run, session.runner, session.learner
    spec = agent_spec(runner.env)
    obs_dim, action_dim = spec.obs_dim, spec.action_dim
    no_policy = np.zeros(action_dim)  # the chain ignores the policy
    positions = runner.has_position  # recorded for state-coverage maps where the task has one

    while session.steps_left > 0:
        # Pure exploration phase: the chain alone drives the env.
        runner.reset()  # S_0 ~ rho
        state.chain.reset()  # A_0 ~ rho, then H_1 of length b0
        e = 0
        while e < loop.exploration_steps and session.steps_left > 0:
            n = min(loop.block_size, loop.exploration_steps - e, session.steps_left)
            block = TransitionBlock(n, obs_dim, action_dim, positions=positions)
            invalid = np.zeros(n, dtype=bool)
            for i in range(n):
                step = runner.act_and_step(state.chain, no_policy, block)  # store in B^e
                invalid[i] = step.restarted
            record_exploration(state, block, run.env_step, loop.record_exploration_every, invalid)
            session.store_and_learn(state.exploration, block, learner.train_critic_in_place)
            e += n
            session.after_block(n, "explore")

        # Policy phase, from the last exploration state, with the critic trained above.
        block = TransitionBlock(loop.train_every, obs_dim, action_dim)
        t = 0
        while t < loop.policy_steps and session.steps_left > 0:
            n = min(loop.train_every, loop.policy_steps - t, session.steps_left)
            for i in range(n):
                obs = runner.current_obs()
                mu = policy(run.learner, obs, run.env_step + i)  # a_t = mu(s_t) + noise
                session.flush()  # the last block learns while the env steps
                runner.act_and_step(state.policy_noise, mu, block)  # store in B^d
            t += n
            # Update Q, mu and the targets from B^d; the phase's last block at once, so
            # that none is left over at the cycle's checkpoint.
            session.learn_later(state.replay, block, learner.train_in_place)
            if t >= loop.policy_steps or session.steps_left == n:
                session.flush()
            session.after_block(n, "policy")

        state.cycle += 1
        runner.abandon_episode()  # the next cycle starts from S_0 ~ rho
        session.at_episode_boundary()


def record_exploration(
    state: PolyRLDDPGState,
    block: TransitionBlock,
    env_step: int,
    every: int,
    invalid: np.ndarray,
) -> None:
    """Keep every ``every``-th exploration step of ``block`` (before it is taken) for
    exploration/; ``env_step`` is the env step of its first transition, ``invalid``
    (n,) bool marks its steps taken after an invalid action."""
    n = block.size
    index = np.arange(state.exploration_steps, state.exploration_steps + n)
    keep = index % every == 0
    if keep.any():
        record = {
            "action": block.action[:n][keep].copy(),
            "obs": block.obs[:n][keep].copy(),
            "env_step": (env_step + np.arange(n))[keep],
            "cycle": np.full(int(keep.sum()), state.cycle),
            "invalid": invalid[keep],
        }
        if block.xy is not None:
            record["position"] = block.xy[:n][keep].copy()
        state.recorded.append(record)
    state.exploration_steps += n
