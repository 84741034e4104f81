"""The strategies behind the Explorer protocol: shapes, box, seeding, resets, statistics."""

from __future__ import annotations

import numpy as np
import pytest

from polyrl.explore import Explorer, explorer_names, make_explorer
from polyrl.settings.schema import explorer_params

ALL = ("gaussian", "none", "ou", "pink", "polyrl", "polyrl-2021", "uniform", "warmup")
LOW = np.array([-1.0, -0.5, 0.0])
HIGH = np.array([1.0, 0.5, 2.0])


def _drive(name: str, seed: int, steps: int = 50, batch: int = 3, **params) -> np.ndarray:
    ex = make_explorer(name, low=LOW, high=HIGH, dim=3, batch_size=batch, seed=seed, **params)
    ex.reset()
    rng = np.random.default_rng(123)
    out = []
    for _ in range(steps):
        policy = rng.uniform(LOW, HIGH, size=(batch, 3))
        out.append(ex.act(policy, rng.standard_normal((batch, 5))))
    return np.stack(out)


def test_every_strategy_is_registered():
    assert set(ALL) <= set(explorer_names())


@pytest.mark.parametrize("name", ALL)
def test_strategy_follows_the_protocol_and_stays_in_the_box(name):
    ex = make_explorer(name, low=LOW, high=HIGH, dim=3, batch_size=4, seed=0)
    assert isinstance(ex, Explorer)
    ex.reset()
    for _ in range(30):
        a = ex.act(np.zeros((4, 3)) + 0.25, np.ones((4, 5)))
        assert a.shape == (4, 3)
        assert np.all(np.isfinite(a))
        assert np.all((a >= LOW) & (a <= HIGH))
    ex.end_episode(np.array([True, False, False, True]))
    ex.reset(np.array([True, False, False, True]))
    assert ex.act(np.zeros((4, 3)), np.ones((4, 5))).shape == (4, 3)


@pytest.mark.parametrize("name", [n for n in ALL if n != "none"])
def test_same_seed_same_actions_other_seed_other_actions(name):
    a, b, c = _drive(name, 7), _drive(name, 7), _drive(name, 8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_none_returns_the_policy_action_clipped():
    ex = make_explorer("none", low=-1, high=1, dim=2, seed=0)
    np.testing.assert_array_equal(ex.act(np.array([[0.3, 4.0]]), np.zeros((1, 1))), [[0.3, 1.0]])


def test_gaussian_noise_has_the_requested_sigma():
    ex = make_explorer("gaussian", low=-10, high=10, dim=2, batch_size=1000, seed=0, sigma=0.2)
    noise = np.concatenate([ex.act(np.zeros((1000, 2)), np.zeros((1000, 1))) for _ in range(20)])
    # 40,000 draws: the standard error of the sample std is about 0.2 / sqrt(2 * 40000).
    assert noise.std() == pytest.approx(0.2, rel=0.02)
    assert abs(noise.mean()) < 0.005


def test_uniform_fills_the_box_evenly():
    ex = make_explorer("uniform", low=LOW, high=HIGH, dim=3, batch_size=500, seed=0)
    a = np.concatenate([ex.act(np.zeros((500, 3)), np.zeros((500, 1))) for _ in range(20)])
    # 10,000 uniform draws: the mean is within 4 standard errors of the centre.
    se = (HIGH - LOW) / np.sqrt(12 * len(a))
    assert np.all(np.abs(a.mean(axis=0) - (LOW + HIGH) / 2) < 4 * se)
    assert np.all(a.min(axis=0) < LOW + 0.01) and np.all(a.max(axis=0) > HIGH - 0.01)


def test_ou_matches_the_discrete_process_variance_and_correlation():
    theta, sigma, dt, batch = 1.0, 0.5, 0.1, 400
    ex = make_explorer(
        "ou", low=-50, high=50, dim=1, batch_size=batch, seed=0, theta=theta, sigma=sigma, dt=dt
    )
    xs = np.stack([ex.act(np.zeros((batch, 1)), np.zeros((batch, 1)))[:, 0] for _ in range(300)])
    xs = xs[100:]  # past the start at 0: (1 - θ dt)^100 ≈ 3e-5
    # x' = (1 - θ dt) x + σ √dt ξ: variance σ² dt / (1 - (1 - θ dt)²), lag-1 correlation 1 - θ dt.
    rho = 1 - theta * dt
    var = sigma**2 * dt / (1 - rho**2)
    # 80,000 correlated samples (about 4,000 independent ones): 5% on the variance is
    # over 3 standard errors.
    assert xs.var() == pytest.approx(var, rel=0.05)
    lag1 = np.mean(xs[1:] * xs[:-1]) / np.mean(xs**2)
    assert lag1 == pytest.approx(rho, abs=0.02)


def test_ou_reset_restarts_only_the_masked_envs():
    ex = make_explorer("ou", low=-5, high=5, dim=2, batch_size=2, seed=0)
    for _ in range(10):
        ex.act(np.zeros((2, 2)), np.zeros((2, 1)))
    kept = ex.state[1].copy()
    ex.reset(np.array([True, False]))
    np.testing.assert_array_equal(ex.state[0], 0.0)
    np.testing.assert_array_equal(ex.state[1], kept)


def test_pink_noise_is_more_correlated_than_white():
    def lag1(beta: float) -> float:
        ex = make_explorer(
            "pink",
            low=-50,
            high=50,
            dim=1,
            batch_size=50,
            seed=0,
            beta=beta,
            sigma=1.0,
            sequence_length=500,
        )
        xs = np.stack([ex.act(np.zeros((50, 1)), np.zeros((50, 1)))[:, 0] for _ in range(500)])
        return float(np.mean(xs[1:] * xs[:-1]) / np.mean(xs**2))

    white, pink, red = lag1(0.0), lag1(1.0), lag1(2.0)
    # 25,000 samples each: white noise has |lag-1| < 0.05 with wide margin; 1/f noise over
    # 500 steps has a lag-1 correlation near 0.5 and 1/f² noise near 1.
    assert abs(white) < 0.05
    assert 0.3 < pink < 0.8
    assert red > 0.9


def test_pink_noise_scale_is_sigma():
    ex = make_explorer(
        "pink", low=-50, high=50, dim=2, batch_size=100, seed=1, sigma=0.3, sequence_length=200
    )
    xs = np.stack([ex.act(np.zeros((100, 2)), np.zeros((100, 1))) for _ in range(200)])
    # The package normalises each sequence to unit variance before scaling.
    assert xs.std() == pytest.approx(0.3, rel=0.05)


def test_warmup_hands_over_to_the_policy_after_its_steps():
    ex = make_explorer("warmup", low=-1, high=1, dim=2, seed=0, strategy="uniform", steps=5)
    policy = np.full((1, 2), 0.25)
    actions = [ex.act(policy, np.zeros((1, 3))) for _ in range(8)]
    assert all(not np.array_equal(a, policy) for a in actions[:5])
    assert all(np.array_equal(a, policy) for a in actions[5:])
    assert ex.steps_taken[0] == 8


def test_parameters_are_listed_per_strategy():
    assert sorted(explorer_params("ou")) == ["dt", "sigma", "theta"]
    assert explorer_params("pink")["sequence_length"] == 1000


def test_a_tuning_study_reads_the_chain_on_its_persistence_in_steps_and_its_step():
    from polyrl.explore.base import params_class
    from polyrl.explore.params import axis_unit

    chain, noise = params_class("polyrl"), params_class("gaussian")
    # Lp and b0 varied together: the persistence Lp / b0 in steps, then the step b0, each
    # with its unit.
    axes = chain.tuning_axes({"persistence_length": 0.32, "step_size": 0.064})
    assert axes == {"persistence_steps": 5.0, "step_size": 0.064}
    # The ratio's float rounding does not show: 0.3 / 0.1 is 2.9999999999999996.
    assert (
        chain.tuning_axes({"persistence_length": 0.3, "step_size": 0.1})["persistence_steps"] == 3
    )
    assert list(axes) == ["persistence_steps", "step_size"]  # the step last: a figure's x
    assert axis_unit(chain, "persistence_steps") == "steps"
    assert axis_unit(chain, "step_size") == "action units"
    # Either alone, and any other strategy: each setting as given.
    assert chain.tuning_axes({"step_size": 0.004}) == {"step_size": 0.004}
    assert noise.tuning_axes({"sigma": 0.1}) == {"sigma": 0.1}
    assert axis_unit(noise, "sigma") == "action units"


@pytest.mark.parametrize(
    ("name", "params", "words"),
    [
        ("gausian", {}, ["unknown explorer 'gausian'", "did you mean 'gaussian'", "polyrl-2021"]),
        ("gaussian", {"sigmaa": 0.1}, ["'sigmaa'", "did you mean 'sigma'"]),
        ("gaussian", {"sigma": -0.1}, ["sigma must be >= 0"]),
        ("ou", {"theta": 0.0}, ["theta must be > 0"]),
        ("ou", {"theta": 20.0, "dt": 0.1}, ["theta * dt must be <= 1"]),
        ("pink", {"sequence_length": 1}, ["sequence_length must be an integer >= 2, got 1"]),
        ("pink", {"beta": 7.0}, ["beta must be in [0, 5], got 7.0"]),
        ("polyrl-2021", {"delta": 1.5}, ["delta must be in (0, 1)"]),
        ("polyrl-2021", {"angle_mean": 2.0}, ["angle_mean must be in [0, 1.5708)"]),
        ("warmup", {"strategy": "warmup"}, ["unknown warm-up strategy 'warmup'"]),
        ("polyrl", {"calibrate": "no"}, ["calibrate must be true or false, got 'no' (str)"]),
        ("polyrl", {"step_size": "0.0004"}, ["step_size must be a number, got '0.0004'"]),
        ("pink", {"sequence_length": 10.5}, ["sequence_length must be an integer"]),
        ("polyrl", {"boundary": "wall"}, ["unknown boundary 'wall'"]),
    ],
)
def test_bad_input_is_refused_with_a_clear_message(name, params, words):
    with pytest.raises(ValueError) as err:
        make_explorer(name, low=-1, high=1, dim=2, seed=0, **params)
    for w in words:
        assert w in str(err.value)
