"""The loops' pipelined order: a step's action is dispatched before the updates of the
block collected just before it, so that those updates run while the host steps the env.

The real loops run on Pendulum-v1; the policy and ``store_and_learn`` are wrapped only to
write down, in order, which step each was called at and which learner state they saw.
"""

from __future__ import annotations

import pytest

import polyrl.training.jax_run as launch
from polyrl.training.session import TrainingSession


@pytest.fixture
def calls(monkeypatch) -> list[tuple]:
    """The loop's policy calls ("act", env step, learner id) and learning calls ("learn",
    buffer, block size, env step, learner id before, learner id after), in order."""
    log: list[tuple] = []
    make_policy = launch.behaviour_policy

    def recording_policy(learner, key):
        policy = make_policy(learner, key)

        def act(state, obs, step):
            log.append(("act", step, id(state)))
            return policy(state, obs, step)

        return act

    learn = TrainingSession.store_and_learn

    def recording_learn(self, buffer, block, train):
        before, size = id(self.run.learner), block.size
        learn(self, buffer, block, train)
        name = "replay" if buffer is self.loop_state.replay else "exploration"
        log.append(("learn", name, size, self.run.env_step, before, id(self.run.learner)))

    monkeypatch.setattr(launch, "behaviour_policy", recording_policy)
    monkeypatch.setattr(TrainingSession, "store_and_learn", recording_learn)
    return log


# Tiny runs (tests/conftest.py) of a few steps that train from the second step on.
PIPELINED = {
    "agent": "ddpg", "learning_starts": 2, "eval_every": 1000, "eval_max_steps": 5,
    "hidden_sizes": (8,), "batch_size": 4,
}  # fmt: skip


@pytest.mark.parametrize("k", [1, 3])
def test_each_block_is_learned_right_after_the_next_steps_action_is_dispatched(
    tmp_path, tiny_run, calls, k
) -> None:
    tiny_run(tmp_path / "run", explorer="gaussian", steps=10, train_every=k, **PIPELINED)
    acts = [c for c in calls if c[0] == "act"]
    assert [c[1] for c in acts] == list(range(10))
    learns = [c for c in calls if c[0] == "learn"]
    # A full block of k steps goes to the buffer at the step after it, once that step's
    # action is out; the last (partial) block once the budget is spent.
    full_blocks = [("learn", "replay", k, t) for t in range(k, 10, k)]
    assert [c[:4] for c in learns] == [*full_blocks, ("learn", "replay", 10 % k or k, 9)]
    for learned in learns[:-1]:
        step = learned[3]
        index = calls.index(learned)
        assert calls[index - 1][:2] == ("act", step)
        # The action was taken by the learner the updates then started from ...
        assert calls[index - 1][2] == learned[4]
        # ... and the next step acts with what the updates returned.
        trained = learned[4] != learned[5]  # the buffer was past learning_starts
        if trained and step + 1 < 10:
            assert calls[index + 1][:3] == ("act", step + 1, learned[5])


def test_algorithm_1_learns_each_ddpg_block_after_the_next_action_and_the_last_at_once(
    tmp_path, tiny_run, calls
) -> None:
    tiny_run(
        tmp_path / "run", explorer="polyrl", steps=16, exploration_steps=4, block_size=4,
        policy_steps=4, train_every=2, **PIPELINED,
    )  # fmt: skip
    ddpg = [c[:4] for c in calls if c[0] == "learn" and c[1] == "replay"]
    # Two cycles of 4 exploration then 4 DDPG steps (env steps 4-7 and 12-15), blocks of 2.
    assert ddpg == [("learn", "replay", 2, t) for t in (6, 6, 14, 14)]
    # The first block of a phase is learned once the second block's first action is
    # out; the phase's last block right after its last step, so that none is left over
    # when the next cycle (and its checkpoint) comes.
    index = [i for i, c in enumerate(calls) if c[0] == "learn" and c[1] == "replay"]
    assert [calls[i - 1][:2] for i in index] == [("act", t) for t in (6, 7, 14, 15)]
