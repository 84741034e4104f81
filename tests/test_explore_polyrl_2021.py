"""PolyRL 2021: the Rg² exit rule against simulated chains, the ε schedule, numerics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from polyrl.chain import PersistentChain
from polyrl.explore import make_explorer
from polyrl.explore.polyrl_2021 import PolyRL2021Explorer, StateChainStats


def _explorer(seed: int = 0, **params) -> PolyRL2021Explorer:
    ex = make_explorer("polyrl-2021", low=-1, high=1, dim=2, seed=seed, **params)
    ex.reset()
    return ex


def _state_chain(seed: int, steps: int, bonds_per_lp: float, dim: int = 3) -> np.ndarray:
    """States along an unbounded freely-rotating chain: bond 0.01, Lp = bonds_per_lp bonds."""
    chain = PersistentChain(
        dim=dim,
        persistence_length=bonds_per_lp * 0.01,
        step_size=0.01,
        angle_std=0.02,
        boundary="none",
        low=-1e6,
        high=1e6,
        seed=seed,
    )
    return chain.walk(steps)[:, 0]


def _first_exit(
    ex: PolyRL2021Explorer, states: np.ndarray, policy: np.ndarray | None = None
) -> int | None:
    """The step at which the chain is stopped, driving it through ``states``."""
    for t, s in enumerate(states):
        ex.act(np.zeros((1, 2)) if policy is None else policy, s[None])
        if not ex.exploring[0]:
            return t
    return None


@pytest.mark.parametrize("bonds_per_lp", [20.0, 200.0])
def test_a_chain_that_spreads_as_theory_says_keeps_exploring(bonds_per_lp):
    judged = exits = 0
    for seed in range(10):
        ex = _explorer(seed)
        for s in _state_chain(seed, 600, bonds_per_lp):
            ex.act(np.zeros((1, 2)), s[None])
        judged += 600 - ex.min_bonds
        exits += int(ex.exits[0])
    # Chebyshev bounds a persistent chain's exits at δ = 5% of the judged steps; the bound
    # is loose, and in practice such a chain is never stopped.
    assert exits <= 0.05 * judged
    assert exits == 0


def test_its_persistence_length_is_measured_from_the_states():
    ex = _explorer(0)
    for s in _state_chain(0, 2000, 20.0):
        ex.act(np.zeros((1, 2)), s[None])
    # -1 / ln C_θ over 2000 bonds of a chain with Lp = 20 bonds; 10% covers the estimate's
    # spread at this length.
    assert ex.persistence_length[0] == pytest.approx(20.0, rel=0.1)


@pytest.mark.parametrize("bonds_per_lp", [20.0, 200.0])
def test_a_chain_stuck_in_place_exits_at_the_first_stalled_step(bonds_per_lp):
    for seed in range(5):
        moving = _state_chain(seed, 100, bonds_per_lp)
        states = np.concatenate([moving, np.repeat(moving[-1:], 10, axis=0)])
        assert _first_exit(_explorer(seed), states) == 100


def test_a_stall_hidden_from_rg2_by_varied_bond_lengths_still_exits():
    rng = np.random.default_rng(0)
    # A persistent direction with bond lengths uniform in [0.001, 0.02]: ΔRg²'s band is wide.
    steps = rng.uniform(0.001, 0.02, size=(80, 1)) * np.array([[1.0, 0.0, 0.0]])
    moving = np.cumsum(steps, axis=0)
    states = np.concatenate([moving, np.repeat(moving[-1:], 5, axis=0)])
    assert _first_exit(_explorer(0), states) == 80


def test_a_chain_that_never_moves_exits_once_judged():
    ex = _explorer(0)
    # State t brings bond t; the state after min_bonds bonds is the first one judged.
    assert _first_exit(ex, np.ones((20, 4))) == ex.min_bonds + 1


def test_jittering_states_without_persistence_exit():
    rng = np.random.default_rng(1)
    # Independent states around a point: their bonds anticorrelate, C_θ ≈ -1/2.
    assert _first_exit(_explorer(0), rng.normal(size=(100, 6))) is not None


def test_rg2_recursion_matches_the_direct_radius_of_gyration():
    rng = np.random.default_rng(2)
    x = rng.normal(size=(50, 3))
    stats = StateChainStats(1, 3)
    for row in x:
        stats.add(np.array([0]), row[None])
    direct = np.mean(np.sum((x - x.mean(axis=0)) ** 2, axis=1))
    assert stats.rg2[0] == pytest.approx(direct, rel=1e-12)
    np.testing.assert_allclose(stats.centre[0], x.mean(axis=0), rtol=1e-12)


def test_epsilon_follows_its_schedule():
    ex = _explorer(0, beta=0.01)
    assert ex.epsilon == 0.0
    ex.end_episode(np.array([True]))
    for _ in range(9):
        ex.end_episode(np.array([True]))
    assert ex.epsilon == pytest.approx(1 - math.exp(-0.1), rel=1e-12)


def _stopped(beta: float, episodes: int) -> PolyRL2021Explorer:
    """An explorer after ``episodes`` episodes whose chain has just been stopped (its
    states never moved); on stopping it took the policy's action (0.5, 0.5)."""
    ex = _explorer(0, beta=beta)
    for _ in range(episodes):
        ex.end_episode(np.array([True]))
    assert _first_exit(ex, np.ones((20, 4)), policy=np.full((1, 2), 0.5)) is not None
    return ex


def test_while_exploiting_the_policy_is_kept_with_probability_epsilon():
    policy = np.array([[0.3, -0.2]])
    # ε ≈ 1 (β · episodes = 50): the policy's action is kept at every step.
    ex = _stopped(beta=1.0, episodes=50)
    for _ in range(50):
        np.testing.assert_array_equal(ex.act(policy, np.ones((1, 4))), policy)
    # ε = 0 (β = 0): the chain resumes at once, from the previous action.
    ex = _stopped(beta=0.0, episodes=0)
    previous = ex.chain.position.copy()
    np.testing.assert_array_equal(previous, [[0.5, 0.5]])
    a = ex.act(policy, np.ones((1, 4)) * 2)
    assert ex.exploring[0] and not np.array_equal(a, policy)
    cos = float(np.sum(a * previous) / (np.linalg.norm(a) * np.linalg.norm(previous)))
    assert cos > math.cos(0.2)  # η ≈ 0.035 rad from the previous action, before clipping


def test_epsilon_mixing_matches_epsilon_in_frequency():
    ex = _stopped(beta=1e-2, episodes=70)  # ε = 1 - e^-0.7 ≈ 0.503
    kept = 0
    policy = np.array([[0.3, -0.2]])
    for _ in range(4000):
        a = ex.act(policy, np.ones((1, 4)))
        if np.array_equal(a, policy):
            kept += 1
        else:
            # Stop the resumed chain at once (its states never move) to count again.
            ex.exploring[:] = False
            ex.stats.clear(np.array([0]))
    # Kept steps among exploiting draws; 4000 draws: 3 standard errors ≈ 0.024.
    assert kept / 4000 == pytest.approx(ex.epsilon, abs=0.03)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.lists(st.floats(-1e12, 1e12, allow_nan=False), min_size=3, max_size=3),
        min_size=1,
        max_size=60,
    ),
    st.integers(0, 3),
)
def test_no_nan_from_any_finite_states(rows, repeat):
    ex = _explorer(0)
    states = np.repeat(np.array(rows), repeat + 1, axis=0)
    for s in states:
        a = ex.act(np.zeros((1, 2)), s[None])
        assert np.all(np.isfinite(a)) and np.all(np.abs(a) <= 1.0)
    assert not np.any(np.isnan(ex.persistence_length))
    for name in ("rg2", "b1", "b2", "b4", "cos1", "cos2"):
        assert np.all(np.isfinite(getattr(ex.stats, name)))


@pytest.mark.parametrize("bad", [np.nan, np.inf, 1e61])
def test_non_finite_or_huge_states_are_refused(bad):
    ex = _explorer(0)
    with pytest.raises(ValueError, match="obs must be finite and within"):
        ex.act(np.zeros((1, 2)), np.array([[0.0, bad]]))


def test_each_env_has_its_own_chain_and_reset():
    ex = make_explorer("polyrl-2021", low=-1, high=1, dim=2, batch_size=2, seed=0)
    ex.reset()
    states = _state_chain(0, 30, 50.0)
    for s in states:
        ex.act(np.zeros((2, 2)), np.stack([s, s]))
    before = ex.stats.count.copy()
    ex.reset(np.array([True, False]))
    assert ex.stats.count[0] == 0 and ex.stats.count[1] == before[1]


def test_it_counts_the_steps_its_chain_acts_and_its_exits():
    """chain_steps counts, over the envs, the steps whose action was the chain's; exits the
    rule's hand-overs; on a state path that stalls, the chain exits and the policy acts."""
    ex = make_explorer("polyrl-2021", low=-1, high=1, dim=2, seed=0, batch_size=2, beta=0.5)
    ex.reset()
    rng = np.random.default_rng(0)
    chain, policy = 0, 0
    for t in range(200):
        obs = np.zeros((2, 3)) if t % 2 else rng.normal(size=(2, 3))  # jitter: no persistence
        ex.act(np.zeros((2, 2)), obs)
        chain += int(ex.exploring.sum())
        policy += int((~ex.exploring).sum())
        if t % 50 == 49:
            ex.end_episode(np.ones(2, dtype=bool))  # ε grows with the episodes
    assert ex.chain_steps == chain and chain + policy == 400
    assert ex.exits.sum() > 0 and 0 < policy < 400  # it did hand over, and came back
