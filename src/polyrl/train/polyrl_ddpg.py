"""Algorithm 1 of the PolyRL paper: a pure exploration phase, then DDPG, each cycle.

    initialise critic Q, actor mu, their targets, and two replay buffers B^e and B^d
    for cycle = 1, 2, ... (the paper's "episode"):
        exploration phase: E steps
            S_0 ~ rho (env reset), A_0 ~ rho (uniform in the box), then the chain
            act A_e, observe S_(e+1), R_(e+1); store in B^e (in blocks)
            if S_(e+1) is terminal: reset the env and restart the chain
            once B^e holds more than the minimum: update Q from minibatches of B^e
        DDPG phase: T steps, from the last exploration state
            act mu(s_t) (+ Gaussian noise); store in B^d
            update Q and mu from minibatches of B^d; soft-update the targets

The critic trained in the exploration phase is the critic the DDPG phase starts with: it
is the same learner state, trained only in its critic there (``train_critic``).

With TD3 or SAC as the learner the same two phases run with that learner's updates (and,
for SAC, its sampled actions plus the noise in the DDPG phase).

Two choices the paper leaves open: a time-limit truncation during exploration resets the
env but keeps the chain going (the paper restarts the chain only at invalid states, and a
chain of b0 = 0.0004 needs more than one 1000-step episode to travel); and the DDPG
phase's unfinished episode is dropped when the next cycle resets the env.
"""

from __future__ import annotations

import numpy as np

from polyrl.train.behaviour import Policy, on_host
from polyrl.train.environment import agent_spec
from polyrl.train.rollout import TransitionBlock
from polyrl.train.session import TrainingSession


def run_polyrl_ddpg(session: TrainingSession, policy: Policy) -> None:
    """Train ``session``'s learner by Algorithm 1 until its step budget is spent.

    ``session.state.explorers`` holds ``chain`` (the PolyRL strategy) and ``ddpg_noise``
    (the Gaussian noise of the DDPG phase); ``buffers`` holds ``exploration`` (B^e) and
    ``replay`` (B^d).
    """
    loop, state, runner, learner = session.loop, session.state, session.runner, session.learner
    chain, noise = state.explorers["chain"], state.explorers["ddpg_noise"]
    spec = agent_spec(runner.env)
    obs_dim, action_dim = spec.obs_dim, spec.action_dim
    no_policy = np.zeros((1, action_dim))  # the chain ignores the policy
    positions = runner.has_position  # recorded for state-coverage maps where the task has one

    while session.steps_left > 0:
        # PolyRL pure exploration phase: the chain alone drives the env.
        runner.reset()  # S_0 ~ rho
        chain.reset()  # A_0 ~ rho, then H_1 of length b0
        e = 0
        while e < loop.exploration_steps and session.steps_left > 0:
            n = min(loop.block_size, loop.exploration_steps - e, session.steps_left)
            block = TransitionBlock(n, obs_dim, action_dim, positions=positions)
            for _ in range(n):
                obs = runner.current_obs()
                action = chain.act(no_policy, obs[None])[0]
                step = runner.step(action, block)
                if step.done:
                    chain.end_episode(np.array([True]))
                if step.terminated:  # invalid state: end the episode, restart the chain
                    chain.reset()
            session.record_exploration(block)
            session.store_and_learn("exploration", block, learner.train_critic)
            e += n
            session.after_block(n, "explore")

        # DDPG phase, from the last exploration state, with the critic trained above. A
        # block is learned from once the next block's first action is dispatched, so
        # that its updates run while the env steps (polyrl.train.behaviour); the phase's
        # last block right after it is collected, so that none is left over at the
        # cycle's checkpoint.
        t, collected = 0, None
        while t < loop.ddpg_steps and session.steps_left > 0:
            n = min(loop.train_every, loop.ddpg_steps - t, session.steps_left)
            block = TransitionBlock(n, obs_dim, action_dim)
            for i in range(n):
                obs = runner.current_obs()
                mu = policy(state.learner, obs, state.env_step + i)
                if collected is not None:
                    session.store_and_learn("replay", collected, learner.train)
                    collected = None
                action = noise.act(on_host(mu)[None], obs[None])[0]
                if runner.step(action, block).done:
                    noise.end_episode(np.array([True]))
                    noise.reset()
            t += n
            if t >= loop.ddpg_steps or session.steps_left == n:
                session.store_and_learn("replay", block, learner.train)
            else:
                collected = block
            session.after_block(n, "ddpg")

        state.cycle += 1
        runner.abandon_episode()  # the next cycle starts from S_0 ~ rho
        session.at_episode_boundary()
