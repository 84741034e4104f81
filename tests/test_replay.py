"""The replay ring buffer: storage, wrap-around, uniform sampling of the stored part."""

import jax
import numpy as np
import pytest

from polyrl import replay
from polyrl.agents.base import Batch


def _block(rewards, obs_dim=2, action_dim=1, terminated=None):
    rewards = np.asarray(rewards, np.float32)
    n = len(rewards)
    obs = np.tile(rewards[:, None], (1, obs_dim))
    return Batch(
        obs=obs,
        action=np.tile(rewards[:, None], (1, action_dim)) * 0.5,
        reward=rewards,
        next_obs=obs + 1.0,
        terminated=np.zeros(n, np.float32) if terminated is None else terminated,
    )


def test_empty_buffer_has_size_zero_and_preallocated_arrays():
    state = replay.init(7, 3, 2)
    assert replay.size(state) == 0
    assert state.obs.shape == (7, 3) and state.action.shape == (7, 2)
    assert state.reward.shape == (7,) and state.terminated.shape == (7,)


def test_add_stores_every_field_of_each_transition():
    state = replay.add(replay.init(10, 2, 1), _block([1, 2, 3], terminated=np.array([0, 1, 0.0])))
    assert replay.size(state) == 3
    np.testing.assert_array_equal(state.reward[:3], [1, 2, 3])
    np.testing.assert_array_equal(state.obs[:3], [[1, 1], [2, 2], [3, 3]])
    np.testing.assert_array_equal(state.next_obs[:3], [[2, 2], [3, 3], [4, 4]])
    np.testing.assert_array_equal(state.action[:3, 0], [0.5, 1.0, 1.5])
    np.testing.assert_array_equal(state.terminated[:3], [0, 1, 0])


def test_add_wraps_around_overwriting_the_oldest():
    state = replay.init(5, 2, 1)
    state = replay.add(state, _block([1, 2, 3]))
    state = replay.add(state, _block([4, 5, 6]))
    np.testing.assert_array_equal(state.reward, [6, 2, 3, 4, 5])
    assert int(state.cursor) == 1
    assert replay.size(state) == 5


def test_sample_draws_only_from_the_stored_part():
    state = replay.add(replay.init(100, 2, 1), _block([1, 2, 3]))
    batch = replay.sample(state, jax.random.key(0), 500)
    assert set(np.asarray(batch.reward).tolist()) == {1.0, 2.0, 3.0}
    # Fields of a sampled transition stay together.
    np.testing.assert_array_equal(batch.obs[:, 0], batch.reward)
    np.testing.assert_array_equal(batch.next_obs[:, 0], np.asarray(batch.reward) + 1)


def test_sample_is_uniform_over_stored_transitions():
    state = replay.add(replay.init(4, 1, 1), _block([0, 1, 2, 3], obs_dim=1))
    rewards = np.asarray(replay.sample(state, jax.random.key(1), 40_000).reward)
    freq = np.bincount(rewards.astype(int), minlength=4) / rewards.size
    # Each frequency has std sqrt(0.25 * 0.75 / 40000) = 0.0022; 0.01 is 4.6 std.
    np.testing.assert_allclose(freq, 0.25, atol=0.01)


def test_sample_is_reproducible_from_the_key():
    state = replay.add(replay.init(50, 2, 1), _block(np.arange(50)))
    a = replay.sample(state, jax.random.key(3), 16).reward
    b = state.sample(jax.random.key(3), 16).reward
    np.testing.assert_array_equal(a, b)


def test_block_larger_than_capacity_is_refused():
    with pytest.raises(ValueError, match=r"block of 6 transitions .* capacity 5"):
        replay.add(replay.init(5, 2, 1), _block(np.arange(6)))


@pytest.mark.parametrize("capacity", [0, -3, 2.5])
def test_bad_capacity_is_refused_with_its_name(capacity):
    with pytest.raises(ValueError, match=r"capacity must be an integer >= 1"):
        replay.init(capacity, 2, 1)


def test_a_bonus_column_is_kept_apart_and_sampled_into_the_reward():
    state = replay.init(5, 2, 1, bonus=True)
    state = replay.add(state, _block([1, 2, 3]), np.array([0.5, 0.25, 0.0], np.float32))
    state = replay.add(state, _block([4, 5, 6]), np.array([1.0, 2.0, 4.0], np.float32))
    # The extrinsic reward and the bonus wrap round together, each in its own column.
    np.testing.assert_array_equal(state.reward, [6, 2, 3, 4, 5])
    np.testing.assert_array_equal(state.bonus, [4.0, 0.25, 0.0, 1.0, 2.0])
    batch = replay.sample(state, jax.random.key(0), 500)
    # obs[:, 0] is the extrinsic reward of the row: the sampled reward is it plus its bonus.
    bonus_of = {6.0: 4.0, 2.0: 0.25, 3.0: 0.0, 4.0: 1.0, 5.0: 2.0}
    expected = [r + bonus_of[r] for r in np.asarray(batch.obs[:, 0]).tolist()]
    np.testing.assert_array_equal(batch.reward, np.asarray(expected, np.float32))


def test_a_bonus_goes_with_a_block_exactly_where_the_buffer_has_its_column():
    with pytest.raises(ValueError, match="has a bonus column"):
        replay.add(replay.init(5, 2, 1, bonus=True), _block([1, 2]))
    with pytest.raises(ValueError, match="has no bonus column"):
        replay.add(replay.init(5, 2, 1), _block([1, 2]), np.zeros(2, np.float32))
    # A buffer without the column is the buffer of before: no leaf more.
    assert len(jax.tree.leaves(replay.init(5, 2, 1))) == 7
    assert len(jax.tree.leaves(replay.init(5, 2, 1, bonus=True))) == 8
