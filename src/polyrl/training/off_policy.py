"""The plain off-policy loop: a learner and an ordinary exploration strategy, no phases.

    for each env step:
        dispatch mu(s)  (not during the first random_steps)
        learn the block of the last k steps, if one is queued: add it to the buffer, and
            once the buffer holds more than the minimum, k * updates_per_step updates on
            minibatches from it (they run while the host steps the env below)
        a = explorer(mu(s))                  # e.g. mu(s) + Gaussian noise
            or a ~ uniform over the box        # the first random_steps steps
        step the env, store (s, a, r, s', terminated); queue the block once it has k steps

The baseline of Algorithm 1 (DDPG with Gaussian noise), and TD3 and SAC, through the same
buffer, update, evaluation and checkpoint code as ``polyrl_ddpg``.

The first ``random_steps`` env steps act uniformly at random, as the reference TD3 and
SAC protocols begin (``polyrl.agents.config.REFERENCE_RANDOM_STEPS``), on their own
stream (``random_actions``); the strategy takes over after them, its episode started
where it first acts. Learning follows ``learning_starts`` alone, so updates may begin
during the random steps where ``learning_starts`` is the smaller (the TD3 reference
updates only after them: set ``learning_starts`` = ``random_steps`` for that). The rows
of those steps have phase ``random``.

With ``--explorer vime`` (``polyrl.training.vime_bonus``) the loop acts with VIME's inner
strategy (``VimeParams.noise``), built as that strategy alone would be, on the same
stream; each block gets its bonus as it enters the buffer, which keeps it in a column of
its own, and the BNN trains on the buffer on its own schedule.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from polyrl.agents import AgentSpec
from polyrl.explore import Explorer, make_params
from polyrl.settings import TrainConfig
from polyrl.training.behaviour import Policy
from polyrl.training.rollout import TransitionBlock, make_strategy
from polyrl.training.run_state import OPTIONAL_PART, CountedBuffer
from polyrl.training.seeding import Streams
from polyrl.training.session import TrainingSession
from polyrl.training.vime_bonus import VimeReward


@dataclass
class OffPolicyState:
    """The plain loop's own state.

    Attributes:
        explorer: the exploration strategy.
        replay: the replay buffer.
        block: the block being filled, kept across episodes and checkpoints, so that
            blocks are always ``train_every`` long but for the last.
        random_actions: the uniform actions of the first ``random_steps`` steps.
        bonus: VIME's reward bonus, whose column the buffer has (``--explorer vime``;
            ``explorer`` is then VIME's inner strategy); None otherwise, and then not in
            the checkpoint.
    """

    explorer: Explorer
    replay: CountedBuffer
    block: TransitionBlock
    random_actions: Explorer
    bonus: VimeReward | None = field(default=None, metadata=OPTIONAL_PART)
    cycle: ClassVar[int] = 0  # the plain loop has no cycles
    exploration_parts: ClassVar[int] = 0  # and records no exploration

    def take_exploration(self) -> None:
        return None


def init(config: TrainConfig, spec: AgentSpec, streams: Streams) -> OffPolicyState:
    """A fresh state: the strategy seeded from the ``explorer`` stream, an empty buffer;
    with VIME, its inner strategy on that stream and its model on the ``vime`` stream."""
    loop = config.loop
    name, params, bonus = loop.explorer, config.explorer, None
    if name == "vime":
        bonus = VimeReward(params, spec.obs_dim, spec.action_dim, streams.jax_key("vime"))
        name = params.inner_strategy(loop.agent)
        params = make_params(name, **params.inner_values(loop.agent))
    explorer = make_strategy(name, params, spec, streams.generator("explorer"))
    return OffPolicyState(
        explorer=explorer,
        replay=CountedBuffer.empty(
            loop.buffer_size, spec.obs_dim, spec.action_dim, bonus=bonus is not None
        ),
        block=TransitionBlock(loop.train_every, spec.obs_dim, spec.action_dim),
        random_actions=make_strategy(
            "uniform", make_params("uniform"), spec, streams.generator("random_actions")
        ),
        bonus=bonus,
    )


def run(session: TrainingSession, state: OffPolicyState, policy: Policy) -> None:
    """Train ``session``'s learner until its step budget is spent."""
    run, runner, train = session.run, session.runner, session.learner.train_in_place
    block = state.block
    no_policy = np.zeros(block.action.shape[1])  # uniform actions ignore the policy
    if block.full:  # restored from a checkpoint taken before its queued learning ran
        session.learn_later(state.replay, block, train)

    while session.steps_left > 0:
        random = run.env_step < session.loop.random_steps
        obs = runner.current_obs()
        mu = no_policy if random else policy(run.learner, obs, run.env_step)
        session.flush()
        step = runner.act_and_step(state.random_actions if random else state.explorer, mu, block)
        if block.full or session.steps_left == 1:
            session.learn_later(state.replay, block, train)
        if session.steps_left == 1:
            session.flush()
        session.after_block(1, "random" if random else "train")
        if step.done:
            session.at_episode_boundary()
