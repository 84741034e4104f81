"""VIME's core (polyrl.agents.vime): the Gaussians' KL, the Hessian the second-order IG
divides by, the IG against the exact KL, the ELBO's training, the normalizer and the
params' checks.

The model is tiny (3-dim states, 2-dim actions, one hidden layer of 8) and its jitted
functions are compiled once per module, so the file stays fast on a loaded machine.
Every random draw has a fixed seed; each tolerance says where it comes from.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.flatten_util import ravel_pytree

from polyrl.agents import vime
from polyrl.explore.params import declared, help_line

OBS_DIM, ACTION_DIM, N = 3, 2, 128
PARAMS = vime.VimeParams(
    hidden_units=8,
    weight_samples=2,
    updates_per_batch=400,
    minibatch_size=16,
    pool_size=N,
    min_pool_size=16,
)
# Jitted: one small program per shape compiles faster than its ops run one by one.
KL = jax.jit(vime.kl_diagonal)


def _dataset(seed: int) -> vime.Pool:
    """N transitions of a fixed linear system s' = A s + B a (+ small noise)."""
    rng = np.random.default_rng(seed)
    a_matrix = np.array([[0.9, 0.1, 0.0], [0.0, 0.8, 0.2], [0.1, 0.0, 0.7]])
    b_matrix = np.array([[0.5, 0.0], [0.0, 0.5], [0.3, -0.3]])
    obs = rng.normal(size=(N, OBS_DIM))
    action = rng.normal(size=(N, ACTION_DIM))
    next_obs = obs @ a_matrix.T + action @ b_matrix.T + 0.01 * rng.normal(size=(N, OBS_DIM))
    return vime.Pool(*(jnp.asarray(v, jnp.float32) for v in (obs, action, next_obs)))


@pytest.fixture(scope="module")
def model() -> vime.Vime:
    return vime.make_vime(OBS_DIM, ACTION_DIM, PARAMS)


@pytest.fixture(scope="module")
def pool() -> vime.Pool:
    return _dataset(0)


@pytest.fixture(scope="module")
def trained(model, pool):
    """(the fresh state, the state after one ``train`` call on the pool, its losses)."""
    fresh = model.init(jax.random.key(1))
    state, losses = model.train(fresh, pool, N, jax.random.key(2))
    return fresh, state, losses


def _random_posterior(key: jax.Array, sizes: tuple[int, ...]) -> vime.Posterior:
    # μ from the init, ρ spread around the init's so σ differs leaf by leaf (H_ρ depends on
    # ρ, so a constant ρ would test the formula at one point only).
    post = vime.init_posterior(key, sizes, 0.5)
    leaves, tree = jax.tree.flatten(post.rho)
    keys = jax.random.split(jax.random.fold_in(key, 7), len(leaves))
    rho = [r + 0.7 * jax.random.normal(k, r.shape) for r, k in zip(leaves, keys, strict=True)]
    return post._replace(rho=jax.tree.unflatten(tree, rho))


# ---- the Gaussians' KL -------------------------------------------------------------------


def kl_and_its_monte_carlo() -> tuple[float, float, float]:
    """(closed-form KL, its Monte Carlo estimate, that estimate's standard error) for five
    coordinates of two arbitrary diagonal Gaussians; KL = E_q[log q - log p] from 400,000
    draws of q."""
    rng = np.random.default_rng(3)
    m1, m2 = rng.normal(size=5), rng.normal(size=5)
    s1, s2 = rng.uniform(0.3, 2.0, size=5), rng.uniform(0.3, 2.0, size=5)
    closed = float(KL(*(jnp.asarray(v, jnp.float32) for v in (m1, s1, m2, s2))))
    x = m1 + s1 * rng.normal(size=(400_000, 5))

    def log_density(m: np.ndarray, s: np.ndarray) -> np.ndarray:
        return np.sum(-0.5 * ((x - m) / s) ** 2 - np.log(s) - 0.5 * math.log(2 * math.pi), 1)

    log_ratio = log_density(m1, s1) - log_density(m2, s2)
    return closed, float(log_ratio.mean()), float(log_ratio.std() / math.sqrt(len(log_ratio)))


def test_the_closed_form_kl_matches_a_monte_carlo_estimate():
    # Tolerance: 4 standard errors of the Monte Carlo mean (a 6e-5 chance of a false
    # alarm for a correct formula), the standard error measured from the draws.
    closed, estimate, se = kl_and_its_monte_carlo()
    assert closed > 0.5  # far apart: a KL that MC can tell from 0
    assert abs(closed - estimate) < 4 * se, (closed, estimate, se)


def test_the_kl_of_nearby_gaussians_keeps_its_digits():
    # The IG is the KL between a posterior and its slightly moved self: in float32 the
    # textbook form loses it to cancellation. Against the float64 textbook form, σ moved
    # by 1e-4 of itself and μ by 1e-4 σ (KL ≈ 1e-8 per coordinate): 1e-3 relative, which
    # the textbook form in float32 misses by orders of magnitude.
    rng = np.random.default_rng(4)
    s2 = rng.uniform(0.3, 2.0, size=50)
    m2 = rng.normal(size=50)
    s1 = s2 * (1 + 1e-4 * rng.choice([-1.0, 1.0], size=50))
    m1 = m2 + 1e-4 * s2
    truth = np.sum(np.log(s2 / s1) + (s1**2 + (m1 - m2) ** 2) / (2 * s2**2) - 0.5)
    got = float(KL(*(jnp.asarray(v, jnp.float32) for v in (m1, s1, m2, s2))))
    assert got == pytest.approx(truth, rel=1e-3)


# ---- the Hessian and the second-order IG --------------------------------------------------


def hessian_and_its_formula() -> tuple[np.ndarray, np.ndarray, int]:
    """(jax.hessian of KL[q(φ') ‖ q(φ)] in φ' at φ' = φ, the diagonal formula's values, the
    number of μ entries) on a BNN of widths (2, 3, 2): 34 parameters."""
    old = _random_posterior(jax.random.key(5), (2, 3, 2))
    flat, unravel = ravel_pytree(old)
    hessian = jax.jit(jax.hessian(lambda v: vime.kl_posteriors(unravel(v), old)))(flat)
    formula, _ = ravel_pytree(vime.kl_hessian_diagonal(old))
    return np.asarray(hessian), np.asarray(formula), ravel_pytree(old.mu)[0].size


def test_the_diagonal_hessian_matches_jax_hessian_of_the_kl():
    # Tolerance: float32 second derivatives, 1e-4 relative on the diagonal; every
    # off-diagonal entry below 1e-6 of the largest diagonal one (it is 0 exactly).
    hessian, formula, n_mu = hessian_and_its_formula()
    np.testing.assert_allclose(np.diag(hessian), formula, rtol=1e-4)
    off = hessian - np.diag(np.diag(hessian))
    assert np.abs(off).max() <= 1e-6 * formula.max()
    # Both kinds of entry are there and differ: H_ρ is not H_μ.
    assert not np.allclose(formula[:n_mu], formula[n_mu:])


def gains_at_steps(trained, pool, steps: tuple[float, ...]) -> list[tuple[float, float]]:
    """(second-order IG, exact KL after the step φ - λ H⁻¹ g) of the pool's first
    transition on the fresh model, for each λ of ``steps``."""
    fresh, state, _ = trained
    post = fresh.posterior

    @jax.jit  # one program for every λ (g is recomputed, the same key each time)
    def both(lam: jax.Array) -> tuple[jax.Array, jax.Array]:
        x, y = vime.standardize(state.standardizer, pool.obs[0], pool.action[0], pool.next_obs[0])
        grad = vime.transition_gradient(post, x, y, jax.random.key(6), PARAMS)
        exact = vime.kl_posteriors(vime.newton_step(post, grad, lam), post)
        return vime.second_order_gain(post, grad, lam), exact

    return [tuple(float(v) for v in both(jnp.float32(lam))) for lam in steps]


def test_the_second_order_ig_tends_to_the_exact_kl_as_the_step_shrinks(trained, pool):
    # The exact KL after the step φ - λ H⁻¹ g against (λ² / 2) Σ g² / H, on the fresh
    # model (a large gradient). The KL is exactly quadratic in μ and cubic terms come from
    # ρ alone, so the ratio is 1 + O(λ) with a small constant: |ratio - 1| must fall with
    # λ about in proportion (each within a factor 2 of error / λ at the largest step) and
    # be below 1e-4 at λ = 1. Smaller steps reach float32's floor (~1e-5 relative, the
    # softplus difference of two nearby ρ), so the sequence stops there. A wrong H would
    # leave the ratio at a constant away from 1.
    steps = (10.0, 3.0, 1.0)
    errors = []
    for approx, exact in gains_at_steps(trained, pool, steps):
        assert approx > 0 and exact > 0
        errors.append(abs(exact / approx - 1))
    assert errors[-1] < 1e-4, errors
    slope = errors[0] / steps[0]
    for lam, error in zip(steps, errors, strict=True):
        assert 0.5 * slope * lam < error < 2 * slope * lam, (steps, errors)


def test_the_bundles_second_order_and_exact_ig_agree_at_the_default_step(model, trained, pool):
    # λ = 0.01 on the trained model: the same g (same key), the exact KL and its
    # quadratic form within 2 % (the O(λ) gap of the test above at λ = 1e-2, with room).
    _, state, _ = trained
    args = (state, pool.obs[:8], pool.action[:8], pool.next_obs[:8], jax.random.key(7))
    approx, exact = np.asarray(model.second_order(*args)), np.asarray(model.exact(*args))
    assert approx.shape == (8,) and np.all(approx > 0)
    np.testing.assert_allclose(exact, approx, rtol=2e-2)
    assert model.information_gain is model.second_order


# ---- training ----------------------------------------------------------------------------


def elbo_above_its_constant(model, trained, pool) -> tuple[float, float]:
    """The loss on the whole data set above the likelihood's constant, before and after
    the training call, in the same frame (the pool's statistics) and noise key."""
    fresh, state, _ = trained
    framed = fresh._replace(standardizer=state.standardizer)
    key = jax.random.key(8)
    floor = N * OBS_DIM * (math.log(PARAMS.likelihood_sd) + 0.5 * math.log(2 * math.pi))
    before = float(model.elbo(framed, pool.obs, pool.action, pool.next_obs, key)) - floor
    after = float(model.elbo(state, pool.obs, pool.action, pool.next_obs, key)) - floor
    return before, after


def test_the_elbo_falls_on_a_fixed_data_set(model, trained, pool):
    # The loss on the whole data set, before and after 400 Adam steps, in the same frame
    # (the pool's statistics) and with the same noise key. Most of it is the likelihood's
    # constant N · obs_dim · (log sd + ½ log 2π), which no fit can lower; a working fit
    # more than halves the rest (the KL to the prior of the N(0, 1) init and the misfit);
    # a broken gradient or a lost update leaves it where it was.
    _, state, losses = trained
    before, after = elbo_above_its_constant(model, trained, pool)
    assert 0 < after < 0.5 * before, (before, after)
    assert losses.shape == (PARAMS.updates_per_batch,)
    assert float(losses[-50:].mean()) < float(losses[:50].mean())
    # The pool's frame: standardized states have mean 0 and sd 1 (float32 sums: 1e-5).
    np.testing.assert_allclose(state.standardizer.obs_mean, pool.obs.mean(0), atol=1e-5)
    np.testing.assert_allclose(state.standardizer.obs_sd, pool.obs.std(0), rtol=1e-5)


def gains_seen_and_new(model, trained, pool) -> tuple[np.ndarray, np.ndarray]:
    """The IG of 8 transitions of the training set and of 8 from states 4 pool-sds out,
    where the model has seen nothing."""
    _, state, _ = trained
    key = jax.random.key(9)
    seen = np.asarray(
        model.second_order(state, pool.obs[:8], pool.action[:8], pool.next_obs[:8], key)
    )
    far = _dataset(10)
    obs = far.obs[:8] + 4.0 * jnp.sign(far.obs[:8]) * state.standardizer.obs_sd
    return seen, np.asarray(model.second_order(state, obs, far.action[:8], far.next_obs[:8], key))


def test_a_transition_trained_on_gains_less_than_a_new_one(model, trained, pool):
    # 8 transitions of the training set against 8 from states 4 pool-sds out, where
    # the model has seen nothing: every new one gains more than every trained one (IG
    # scales with the input's size and the misfit, so the margin is wide; the medians
    # differ by far more than the factor of 3 asked).
    seen, new = gains_seen_and_new(model, trained, pool)
    assert seen.max() < new.min(), (seen, new)
    assert np.median(new) > 3 * np.median(seen)


def test_the_exact_ig_with_adam_leaves_the_state_as_it_was(trained, pool):
    # The Adam form steps from the model's own moments; the state read must be unchanged
    # (bit for bit) and usable again, and a new transition still gains more than a seen
    # one (as above, a margin of orders of magnitude).
    _, state, _ = trained
    params = vime.VimeParams(
        hidden_units=8,
        weight_samples=2,
        pool_size=N,
        min_pool_size=16,
        exact_update="adam",
        exact_steps=2,
    )
    adam = vime.make_vime(OBS_DIM, ACTION_DIM, params)
    before = [np.asarray(v).copy() for v in jax.tree.leaves(state)]
    seen_args = (pool.obs[:4], pool.action[:4], pool.next_obs[:4])
    new_args = (pool.obs[:4] + 4.0, pool.action[:4], pool.next_obs[:4])
    seen = np.asarray(adam.information_gain(state, *seen_args, jax.random.key(11)))
    new = np.asarray(adam.information_gain(state, *new_args, jax.random.key(11)))
    for a, b in zip(before, jax.tree.leaves(state), strict=True):
        np.testing.assert_array_equal(a, np.asarray(b))
    assert np.all(seen > 0) and seen.max() < new.min(), (seen, new)


# ---- the normalizer ----------------------------------------------------------------------


def scaled_bonuses(model, scale: float) -> np.ndarray:
    """The normalized bonuses (15, 32) of fifteen batches of lognormal IG (more than the
    queue's 10, so old medians leave it), every IG times ``scale``."""
    rng = np.random.default_rng(12)
    batches = [jnp.asarray(rng.lognormal(-6, 2, size=32), jnp.float32) for _ in range(15)]
    queue, out = model.normalizer(), []
    for ig in batches:
        bonus, queue = model.normalize(queue, scale * ig)
        out.append(np.asarray(bonus))
    return np.stack(out)


def test_scaling_every_ig_leaves_the_normalized_bonus_unchanged(model):
    # Fifteen batches (more than the queue's 10, so old medians leave it) of lognormal IG;
    # every IG times c, for a small and a large c. Tolerance: float32 rounding, 1e-5.
    plain = scaled_bonuses(model, 1.0)
    assert np.median(plain[0]) == pytest.approx(1.0, rel=1e-6)  # first batch: its own median
    for c in (1e-3, 37.0):
        np.testing.assert_allclose(scaled_bonuses(model, c), plain, rtol=1e-5)


def test_the_normalizer_divides_by_the_mean_of_the_last_medians():
    # Queue of 3; batch k is all k. Batch 5 is divided by the mean of the medians 3, 4, 5
    # (1 and 2 have left the queue): 5 / 4 exactly. An empty signal gives 0, not NaN.
    normalize = jax.jit(vime.normalize)
    queue = vime.normalizer_init(3)
    for k in range(1, 6):
        bonus, queue = normalize(queue, jnp.full(4, float(k)))
    np.testing.assert_allclose(np.asarray(bonus), 5 / 4, rtol=1e-6)
    zero, _ = normalize(vime.normalizer_init(3), jnp.zeros(4))
    np.testing.assert_array_equal(np.asarray(zero), 0.0)
    np.testing.assert_allclose(np.asarray(vime.with_bonus(jnp.ones(2), zero[:2] + 2, 0.1)), 1.2)


# ---- the params --------------------------------------------------------------------------


def test_the_params_defaults_are_the_notes():
    p = vime.VimeParams()
    assert (p.prior_sd, p.likelihood_sd, p.step_size, p.queue_length) == (0.5, 5.0, 0.01, 10)
    assert (p.hidden_sizes, p.weight_samples, p.kl_batches) == ((32,), 10, 5)
    assert (p.pool_size, p.min_pool_size, p.updates_per_batch, p.minibatch_size) == (
        100_000,
        500,
        500,
        10,
    )
    assert (p.learning_rate, p.ig_clip, p.information_gain) == (1e-3, 1000.0, "second_order")
    for name, s in declared(vime.VimeParams).items():
        assert s.help and help_line(vime.VimeParams, name)


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"prior_sd": 0.0}, "prior_sd must be > 0, got 0.0"),
        ({"likelihood_sd": -5.0}, "likelihood_sd must be > 0, got -5.0"),
        ({"learning_rate": 2.0}, "learning_rate must be in (0, 1], got 2.0"),
        ({"step_size": 0}, "step_size must be > 0, got 0"),
        ({"eta": -1e-3}, "eta must be >= 0, got -0.001"),
        ({"hidden_layers": 0}, "hidden_layers must be an integer >= 1, got 0"),
        ({"hidden_units": 5000}, "hidden_units must be an integer <= 4096, got 5000"),
        ({"queue_length": 2.5}, "queue_length must be an integer, got 2.5"),
        ({"minibatch_size": 20, "pool_size": 10}, "minibatch_size must be <= pool_size=10"),
        ({"information_gain": "exakt"}, "unknown information_gain 'exakt'"),
        ({"ig_clip": float("inf")}, "ig_clip must be finite, got inf"),
    ],
)
def test_the_params_refuse_values_out_of_range(values, message):
    with pytest.raises(ValueError, match="^" + message.replace("(", r"\(").replace("]", r"\]")):
        vime.VimeParams(**values)
