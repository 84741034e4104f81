"""The plain off-policy loop: a learner and an ordinary exploration strategy, no phases.

    for each env step:
        dispatch mu(s)
        if the last k steps filled a block: add it to the buffer, and once the buffer
            holds more than the minimum, dispatch k * updates_per_step updates on
            minibatches from it (they run while the host steps the env below)
        a = explorer(mu(s))                  # e.g. mu(s) + Gaussian noise
        step the env, store (s, a, r, s', terminated)

The baseline of Algorithm 1 (DDPG with Gaussian noise), and TD3 and SAC, through the same
buffer, update, evaluation and checkpoint code as ``polyrl_ddpg``.
"""

from __future__ import annotations

import numpy as np

from polyrl.train.behaviour import Policy, on_host
from polyrl.train.session import TrainingSession


def run_off_policy(session: TrainingSession, policy: Policy) -> None:
    """Train ``session``'s learner until its step budget is spent.

    ``session.state.explorers["behaviour"]`` is the strategy; ``buffers["replay"]`` the
    buffer; ``state.pending`` the block being filled (kept across episodes and
    checkpoints, so blocks are always ``train_every`` long but for the last). A full
    block is learned from at the start of the next step, after that step's action is
    dispatched (``polyrl.train.behaviour``), and the last block once the budget is spent.
    """
    state, runner, learner = session.state, session.runner, session.learner
    explorer = state.explorers["behaviour"]
    block = state.pending
    done = np.array([True])

    while session.steps_left > 0:
        obs = runner.current_obs()
        mu = policy(state.learner, obs, state.env_step)
        if block.full:
            session.store_and_learn("replay", block, learner.train)
        action = explorer.act(on_host(mu)[None], obs[None])[0]
        step = runner.step(action, block)
        if session.steps_left == 1:
            session.store_and_learn("replay", block, learner.train)
        session.after_block(1, "train")
        if step.done:
            explorer.end_episode(done)
            explorer.reset(done)
            session.at_episode_boundary()
