"""The 2021 sampler: projected actions at angle η from the previous action."""

from __future__ import annotations

import numpy as np
import pytest

from polyrl.chain import ProjectionChain


def angles(prev: np.ndarray, new: np.ndarray) -> np.ndarray:
    cos = np.sum(prev * new, axis=1) / np.linalg.norm(prev, axis=1) / np.linalg.norm(new, axis=1)
    return np.arccos(np.clip(cos, -1, 1))


@pytest.mark.parametrize("dim", [2, 3, 6])
def test_angle_between_consecutive_actions_is_eta_away_from_the_walls(dim):
    # A box much larger than the actions' reach keeps clipping out of the picture.
    chain = ProjectionChain(
        dim=dim, low=-1, high=1, angle_mean=0.1, angle_std=0.01, batch_size=256, seed=0
    )
    prev = chain.position
    measured = []
    for _ in range(20):
        new = chain.step()
        inside = np.all(np.abs(new) < 1, axis=1)
        measured.append(angles(prev, new)[inside])
        prev = new
    measured = np.concatenate(measured)
    assert measured.size > 1000
    # η = |N(0.1, 0.01²)|: mean 0.1; the sample mean's standard error is ~3e-4.
    assert measured.mean() == pytest.approx(0.1, abs=0.002)
    assert measured.std() == pytest.approx(0.01, abs=0.002)


def test_actions_stay_in_the_box_and_are_finite():
    chain = ProjectionChain(dim=4, low=-0.4, high=0.4, batch_size=32, seed=1)
    for _ in range(500):
        a = chain.step()
        assert np.all(np.isfinite(a))
        assert np.all(a >= -0.4) and np.all(a <= 0.4)


def test_a_chain_at_the_origin_restarts_without_nan():
    chain = ProjectionChain(dim=3, batch_size=2, seed=0)
    chain.position = np.zeros((2, 3))
    a = chain.step()
    assert np.all(np.isfinite(a)) and chain.restarted.all()


def test_in_one_dimension_the_sign_flips_at_the_rate_that_keeps_the_chains_persistence():
    """In d = 1 a step keeps |P| and flips the sign with q = (1 − cos λ e^(−σ²/2)) / 2, so
    that the sign's correlation after n steps is E[cos η]^n, as in d > 1."""
    lam, sigma = 0.3, 0.05
    chain = ProjectionChain(dim=1, angle_mean=lam, angle_std=sigma, batch_size=500, seed=2)
    q = (1 - np.cos(lam) * np.exp(-(sigma**2) / 2)) / 2
    assert chain.flip_probability == pytest.approx(q) and 0.02 < q < 0.03
    signs = [np.sign(chain.position[:, 0])]
    for _ in range(200):
        signs.append(np.sign(chain.step()[:, 0]))
    signs = np.array(signs)
    flips = (signs[1:] != signs[:-1]).mean()
    # 100,000 steps: the flip rate's standard error is sqrt(q(1-q)/1e5) ~ 5e-4; 4 of them.
    assert flips == pytest.approx(q, abs=0.002)
    # Its correlation after 20 steps is (1 - 2q)^20 ~ 0.38; over 500 chains whose signs
    # stay correlated for ~40 steps the estimate's standard error is ~0.02.
    lag = 20
    assert (signs[lag:] * signs[:-lag]).mean() == pytest.approx((1 - 2 * q) ** lag, abs=0.05)
    # Never at a constant sign, as the projection rule alone would leave it.
    assert (signs[-1] != signs[0]).any()


def test_the_one_dimensional_rule_leaves_the_chain_in_more_dimensions_as_it_was():
    for dim in (2, 3):
        chain = ProjectionChain(dim=dim, batch_size=4, seed=5)
        assert chain.flip_probability == 0.0
    # d > 1 draws no flips: after its first step the chain's generator has drawn the
    # start, a block of 256 points and 256 angles, and nothing more.
    chain = ProjectionChain(dim=2, batch_size=3, seed=7)
    chain.step()
    rng = np.random.default_rng(7)
    rng.uniform(-1, 1, (3, 2))
    rng.uniform(-1, 1, (256, 3, 2))
    rng.normal(chain.angle_mean, chain.angle_std, (256, 3))
    assert chain.rng.random() == rng.random()


def test_same_seed_same_chain():
    a = [ProjectionChain(dim=3, batch_size=4, seed=5).step() for _ in range(2)]
    np.testing.assert_array_equal(a[0], a[1])


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        (dict(angle_mean=2.0), r"angle_mean must be in \[0, π/2\)"),
        (dict(angle_std=-1.0), "angle_std must be >= 0"),
        (dict(dim=0), "dim must be an integer >= 1"),
    ],
)
def test_bad_parameters_are_refused(kw, message):
    params = dict(dim=2)
    params.update(kw)
    with pytest.raises(ValueError, match=message):
        ProjectionChain(**params)
