"""VIME's core (Houthooft et al., 2016): a Bayesian dynamics model and the information a
transition adds about it, as pure JAX functions.

What is here, after the paper (arXiv 1605.09674) and the defaults of the authors'
released code (openai/vime), with the departures from that code said where they are:

- ``VimeParams``: every setting, declared as a strategy's params are (``explore.params``).
- The BNN dynamics model: a fully factorized Gaussian posterior q(θ; φ), φ = (μ, ρ) and
  σ = softplus(ρ), over every weight and bias of a ReLU MLP that maps the standardized
  (s, a) to the standardized s'; prior N(0, prior_sd²); local reparameterization with
  noise drawn per example; Gaussian likelihood of sd ``likelihood_sd``.
- ``train``: ``updates_per_batch`` Adam steps on the minibatch ELBO in one ``lax.scan``,
  each minibatch drawn in jit from the pool's first ``size`` rows.
- ``information_gain``: IG_t ≈ (λ² / 2) Σ_j g_j² / H_jj per transition (vmapped), with
  g the gradient of the transition's negative log-likelihood and H the diagonal Hessian
  of KL[q(φ') ‖ q(φ)] at φ' = φ; ``exact_information_gain``: KL[q(φ') ‖ q(φ)] after an
  actual update on the transition (the step φ − λ H⁻¹ g, or Adam steps from the model's
  own optimizer state). Both are pure: the state they read is returned to nobody, so the
  posterior and Adam's moments are "restored" by construction.
- ``normalize``: the bonus divided by the mean of the last ``queue_length`` batch
  medians of IG.

Where it lives: in ``agents``, beside the JAX learners, because it is a learned model
trained with the same tools (optax, PRNG keys passed in, ``lax.scan`` of Adam steps),
not in ``explore``, whose strategies are numpy and which, a layer below, could not use
the learners' pieces. Its params (``VimeParams``, re-exported here) are declared in
``explore.vime`` (a layer below ``agents``, without JAX), registered there as strategy
``vime``, so that defaults, bounds, config files and ``--help`` read one declaration, as
every strategy's do. The loop is the integration's work (``integrations.sb3_vime``, with
sb3-contrib's TRPO: the FIFO pool, training once it holds ``min_pool_size`` transitions,
no bonus on the first batch, r + η·IG in the rollout's rewards; ``training.vime_bonus``
in polyrl's plain off-policy loop: the replay buffer as the pool, a bonus column in it).

Units: IG in nats; states and actions as the env gives them (standardized inside).
Keys: any JAX PRNG key, typed (``jax.random.key``) or raw uint32, as the learners keep.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

# VIME's settings are declared without JAX, beside the strategies (explore.vime).
from polyrl.explore.vime import (  # noqa: F401
    AUTO_NOISE,
    EXACT_UPDATES,
    IG_METHODS,
    VIME_AGENTS,
    VimeParams,
)

# Added to a pool's sd before dividing, as the authors' code does: a constant dimension
# (sd 0) standardizes to 0 instead of NaN.
_SD_FLOOR = 1e-8
# Below this relative change of σ the KL's σ part is summed as a series: the closed form
# d + d²/2 - log1p(d) cancels to nothing in float32 for the tiny steps IG is made of.
_SERIES_BELOW = 1e-2


class Posterior(NamedTuple):
    """q(θ; φ): per layer, input to output, ``{"w": (n_in, n_out), "b": (n_out,)}`` of the
    weights' means (``mu``) and of ρ (``rho``), with σ = softplus(ρ)."""

    mu: tuple[dict[str, jax.Array], ...]
    rho: tuple[dict[str, jax.Array], ...]


class Standardizer(NamedTuple):
    """A pool's means and sds: states (obs_dim,), actions (action_dim,), env units."""

    obs_mean: jax.Array
    obs_sd: jax.Array
    action_mean: jax.Array
    action_sd: jax.Array


class Pool(NamedTuple):
    """Transitions, row t of each: s_t (N, obs_dim), a_t (N, action_dim), s_{t+1}
    (N, obs_dim), the true next state (the terminal observation at a reset)."""

    obs: jax.Array
    action: jax.Array
    next_obs: jax.Array


class VimeState(NamedTuple):
    """What VIME learns: the posterior, its Adam state, and the pool's statistics from the
    last training (IG reads them fixed)."""

    posterior: Posterior
    opt_state: Any
    standardizer: Standardizer


class NormalizerState(NamedTuple):
    """The last batch medians of IG: ``medians`` (queue_length,), a ring filled from 0,
    and ``count`` () the batches seen."""

    medians: jax.Array
    count: jax.Array


# ---- Gaussians ---------------------------------------------------------------------------


def softplus_inverse(sd: float) -> float:
    """ρ with softplus(ρ) = ``sd`` (> 0)."""
    return math.log(math.expm1(sd))


def _sigma_part(d: jax.Array) -> jax.Array:
    """-log r + r²/2 - 1/2 with r = 1 + d, the KL's σ term (d > -1)."""
    small = jnp.abs(d) < _SERIES_BELOW
    ds = jnp.where(small, d, 0.0)  # keeps the series finite where it is not used
    series = ds**2 - ds**3 / 3 + ds**4 / 4 - ds**5 / 5 + ds**6 / 6
    dd = jnp.where(small, _SERIES_BELOW, d)
    direct = dd + dd**2 / 2 - jnp.log1p(dd)
    return jnp.where(small, series, direct)


def kl_diagonal(mu1: Any, sd1: Any, mu2: Any, sd2: Any) -> jax.Array:
    """KL[N(mu1, sd1²) ‖ N(mu2, sd2²)] of fully factorized Gaussians, summed over every
    leaf of the pytrees (any shapes, matching; ``mu2``/``sd2`` leaves may broadcast), nats.

    Each coordinate is log(s2/s1) + (s1² + (m1 - m2)²) / (2 s2²) - 1/2, written as
    (m1 - m2)² / (2 s2²) + f((s1 - s2) / s2) so that nearby Gaussians lose nothing to
    cancellation.
    """

    def leaf(m1: jax.Array, s1: jax.Array, m2: jax.Array, s2: jax.Array) -> jax.Array:
        return jnp.sum((m1 - m2) ** 2 / (2 * s2**2) + _sigma_part((s1 - s2) / s2))

    return sum(jax.tree.leaves(jax.tree.map(leaf, mu1, sd1, mu2, sd2)), jnp.zeros(()))


def posterior_sd(posterior: Posterior) -> Any:
    """σ = softplus(ρ), leaf by leaf."""
    return jax.tree.map(jax.nn.softplus, posterior.rho)


def kl_posteriors(new: Posterior, old: Posterior) -> jax.Array:
    """KL[q(θ; new) ‖ q(θ; old)] (), nats."""
    return kl_diagonal(new.mu, posterior_sd(new), old.mu, posterior_sd(old))


def kl_to_prior(posterior: Posterior, prior_sd: float) -> jax.Array:
    """KL[q(θ; φ) ‖ N(0, prior_sd²)] (), nats."""
    zeros = jax.tree.map(jnp.zeros_like, posterior.mu)
    prior = jax.tree.map(lambda m: jnp.full_like(m, prior_sd), posterior.mu)
    return kl_diagonal(posterior.mu, posterior_sd(posterior), zeros, prior)


def kl_hessian_diagonal(posterior: Posterior) -> Posterior:
    """The diagonal of the Hessian of KL[q(φ') ‖ q(φ)] in φ' at φ' = φ, shaped as φ:
    H_μ = 1 / σ², H_ρ = 2 e^(2ρ) / ((1 + e^ρ)² σ²) = 2 sigmoid(ρ)² / σ². The Hessian has
    no other entries there (the terms of different coordinates are separate, and μ' and
    ρ' meet only in (μ' - μ)² / σ², whose σ is the old one)."""
    sd = posterior_sd(posterior)
    h_mu = jax.tree.map(lambda s: 1.0 / s**2, sd)
    h_rho = jax.tree.map(lambda r, s: 2.0 * jax.nn.sigmoid(r) ** 2 / s**2, posterior.rho, sd)
    return Posterior(mu=h_mu, rho=h_rho)


# ---- the BNN -----------------------------------------------------------------------------


def init_posterior(key: jax.Array, sizes: tuple[int, ...], prior_sd: float) -> Posterior:
    """A fresh posterior for layer widths ``sizes`` (input, hidden..., output): every μ
    drawn from N(0, 1), as the authors initialize, every σ = ``prior_sd``."""
    keys = jax.random.split(key, len(sizes) - 1)
    mu, rho = [], []
    for k, n_in, n_out in zip(keys, sizes[:-1], sizes[1:], strict=True):
        kw, kb = jax.random.split(k)
        mu.append({"w": jax.random.normal(kw, (n_in, n_out)), "b": jax.random.normal(kb, (n_out,))})
        rho.append(
            {
                "w": jnp.full((n_in, n_out), softplus_inverse(prior_sd)),
                "b": jnp.full((n_out,), softplus_inverse(prior_sd)),
            }
        )
    return Posterior(mu=tuple(mu), rho=tuple(rho))


def predict(posterior: Posterior, x: jax.Array, key: jax.Array) -> jax.Array:
    """One sample of the network's output (B, out) at standardized inputs ``x`` (B, in).

    Local reparameterization: each layer's pre-activation is drawn from its Gaussian,
    x μ_W + μ_b + sqrt(x² σ_W² + σ_b²) ⊙ ε, with ε drawn for every example (the authors'
    code shares it across the batch, which correlates the examples' noise)."""
    sd = posterior_sd(posterior)
    keys = jax.random.split(key, len(posterior.mu))
    h = x
    for i, (k, m, s) in enumerate(zip(keys, posterior.mu, sd, strict=True)):
        mean = h @ m["w"] + m["b"]
        var = (h**2) @ (s["w"] ** 2) + s["b"] ** 2
        h = mean + jnp.sqrt(var) * jax.random.normal(k, mean.shape)
        if i < len(posterior.mu) - 1:
            h = jax.nn.relu(h)
    return h


def log_likelihood(
    posterior: Posterior, x: jax.Array, y: jax.Array, key: jax.Array, params: VimeParams
) -> jax.Array:
    """E_q log p(y | x, θ) per example (B,), nats: the mean over ``weight_samples`` draws of
    the Gaussian log-density (sd ``likelihood_sd``) summed over y's dimensions; ``x``
    (B, in) and ``y`` (B, out) standardized."""
    sd = params.likelihood_sd

    def one_draw(k: jax.Array) -> jax.Array:
        z = (y - predict(posterior, x, k)) / sd
        return jnp.sum(-0.5 * z**2 - math.log(sd) - 0.5 * math.log(2 * math.pi), axis=-1)

    return jnp.mean(jax.vmap(one_draw)(jax.random.split(key, params.weight_samples)), axis=0)


def elbo_loss(
    posterior: Posterior, x: jax.Array, y: jax.Array, key: jax.Array, params: VimeParams
) -> jax.Array:
    """The minibatch loss (), nats: KL[q ‖ p] / kl_batches - Σ_batch E_q log p(y | x, θ),
    the negative ELBO with the prior's share spread over ``kl_batches`` minibatches."""
    kl = kl_to_prior(posterior, params.prior_sd) / params.kl_batches
    return kl - jnp.sum(log_likelihood(posterior, x, y, key, params))


def layer_sizes(obs_dim: int, action_dim: int, params: VimeParams) -> tuple[int, ...]:
    """The BNN's widths: (s, a) in, hidden layers, s' out."""
    return (obs_dim + action_dim, *params.hidden_sizes, obs_dim)


# ---- standardization ---------------------------------------------------------------------


def pool_standardizer(pool: Pool, size: jax.Array | int) -> Standardizer:
    """Means and sds of the pool's first ``size`` rows (≥ 1) of states and actions."""
    rows = jnp.arange(pool.obs.shape[0]) < size
    n = jnp.maximum(jnp.asarray(size, jnp.float32), 1.0)

    def moments(a: jax.Array) -> tuple[jax.Array, jax.Array]:
        w = rows[:, None].astype(a.dtype)
        mean = jnp.sum(w * a, axis=0) / n
        return mean, jnp.sqrt(jnp.sum(w * (a - mean) ** 2, axis=0) / n)

    obs_mean, obs_sd = moments(pool.obs)
    action_mean, action_sd = moments(pool.action)
    return Standardizer(obs_mean, obs_sd, action_mean, action_sd)


def standardize(
    st: Standardizer, obs: jax.Array, action: jax.Array, next_obs: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """The BNN's input x = (s, a) (B, obs_dim + action_dim) and target y = s' (B, obs_dim),
    each standardized; s' with the states' statistics, as the authors do, so that x and y
    share one frame."""
    s = (obs - st.obs_mean) / (st.obs_sd + _SD_FLOOR)
    a = (action - st.action_mean) / (st.action_sd + _SD_FLOOR)
    y = (next_obs - st.obs_mean) / (st.obs_sd + _SD_FLOOR)
    return jnp.concatenate([s, a], axis=-1), y


# ---- training ----------------------------------------------------------------------------


def init(key: jax.Array, obs_dim: int, action_dim: int, params: VimeParams) -> VimeState:
    """A fresh model: posterior from ``key``, zero Adam moments, identity statistics."""
    posterior = init_posterior(key, layer_sizes(obs_dim, action_dim, params), params.prior_sd)
    standardizer = Standardizer(
        jnp.zeros(obs_dim), jnp.ones(obs_dim), jnp.zeros(action_dim), jnp.ones(action_dim)
    )
    return VimeState(posterior, optax.adam(params.learning_rate).init(posterior), standardizer)


def train(
    state: VimeState, pool: Pool, size: jax.Array | int, key: jax.Array, params: VimeParams
) -> tuple[VimeState, jax.Array]:
    """``updates_per_batch`` Adam steps on the ELBO, each on ``minibatch_size`` rows drawn
    uniformly (with replacement) from the pool's first ``size`` rows (1 ≤ size ≤ N).

    The pool's statistics are taken afresh first and kept in the state, so IG reads the
    frame the model was trained in. Returns (the new state, each step's loss
    (updates_per_batch,), nats)."""
    standardizer = pool_standardizer(pool, size)
    optimizer = optax.adam(params.learning_rate)

    def step(carry: tuple[Posterior, Any], k: jax.Array) -> tuple[tuple[Posterior, Any], Any]:
        posterior, opt_state = carry
        k_rows, k_noise = jax.random.split(k)
        rows = jax.random.randint(k_rows, (params.minibatch_size,), 0, size)
        x, y = standardize(standardizer, pool.obs[rows], pool.action[rows], pool.next_obs[rows])
        loss, grads = jax.value_and_grad(elbo_loss)(posterior, x, y, k_noise, params)
        updates, opt_state = optimizer.update(grads, opt_state)
        return (optax.apply_updates(posterior, updates), opt_state), loss

    keys = jax.random.split(key, params.updates_per_batch)
    (posterior, opt_state), losses = jax.lax.scan(step, (state.posterior, state.opt_state), keys)
    return VimeState(posterior, opt_state, standardizer), losses


# ---- information gain --------------------------------------------------------------------


def transition_gradient(
    posterior: Posterior, x: jax.Array, y: jax.Array, key: jax.Array, params: VimeParams
) -> Posterior:
    """g = -∇_φ E_q log p(y | x, θ) of one transition, x (in,) and y (out,) standardized;
    shaped as φ. The prior is not in it: it is already in the posterior."""

    def nll(p: Posterior) -> jax.Array:
        return -log_likelihood(p, x[None], y[None], key, params)[0]

    return jax.grad(nll)(posterior)


def second_order_gain(posterior: Posterior, grad: Posterior, step_size: float) -> jax.Array:
    """(λ² / 2) Σ_j g_j² / H_jj (), nats: the quadratic form of KL[q(φ') ‖ q(φ)] at the
    step φ' = φ - λ H⁻¹ g, with H from ``kl_hessian_diagonal``."""
    h = kl_hessian_diagonal(posterior)
    terms = jax.tree.map(lambda g, hh: jnp.sum(g**2 / hh), grad, h)
    return 0.5 * step_size**2 * sum(jax.tree.leaves(terms), jnp.zeros(()))


def newton_step(posterior: Posterior, grad: Posterior, step_size: float) -> Posterior:
    """φ - λ H⁻¹ g, the update whose KL ``second_order_gain`` approximates."""
    h = kl_hessian_diagonal(posterior)
    return jax.tree.map(lambda p, g, hh: p - step_size * g / hh, posterior, grad, h)


def _per_transition(
    gain: Callable[[jax.Array, jax.Array, jax.Array], jax.Array],
    state: VimeState,
    obs: jax.Array,
    action: jax.Array,
    next_obs: jax.Array,
    key: jax.Array,
    params: VimeParams,
) -> jax.Array:
    x, y = standardize(state.standardizer, obs, action, next_obs)
    keys = jax.random.split(key, x.shape[0])
    return jnp.clip(jax.vmap(gain)(x, y, keys), 0.0, params.ig_clip)


def information_gain(
    state: VimeState,
    obs: jax.Array,
    action: jax.Array,
    next_obs: jax.Array,
    key: jax.Array,
    params: VimeParams,
) -> jax.Array:
    """The second-order IG of each transition (B,), nats, clipped to [0, ig_clip]: s_t
    (B, obs_dim), a_t (B, action_dim), s_{t+1} (B, obs_dim) in env units; the posterior
    and the pool's statistics as ``state`` holds them."""
    p = state.posterior

    def gain(x: jax.Array, y: jax.Array, k: jax.Array) -> jax.Array:
        return second_order_gain(p, transition_gradient(p, x, y, k, params), params.step_size)

    return _per_transition(gain, state, obs, action, next_obs, key, params)


def exact_information_gain(
    state: VimeState,
    obs: jax.Array,
    action: jax.Array,
    next_obs: jax.Array,
    key: jax.Array,
    params: VimeParams,
) -> jax.Array:
    """KL[q(φ') ‖ q(φ)] of each transition (B,), nats, clipped to [0, ig_clip], with φ'
    the posterior after learning from that transition alone; arguments as for
    ``information_gain``.

    ``exact_update`` "newton": φ' = φ - λ H⁻¹ g, the step the second-order form
    approximates. "adam": ``exact_steps`` Adam steps on the transition's negative
    log-likelihood from the model's own Adam moments (the authors step on the ELBO with
    its prior term and keep the moments; neither belongs to the transition). Each
    transition starts from ``state``, which is left as it was."""
    p = state.posterior
    optimizer = optax.adam(params.learning_rate)

    def newton(x: jax.Array, y: jax.Array, k: jax.Array) -> jax.Array:
        g = transition_gradient(p, x, y, k, params)
        return kl_posteriors(newton_step(p, g, params.step_size), p)

    def adam(x: jax.Array, y: jax.Array, k: jax.Array) -> jax.Array:
        def step(carry: tuple[Posterior, Any], kk: jax.Array) -> tuple[tuple[Posterior, Any], None]:
            q, opt_state = carry
            updates, opt_state = optimizer.update(
                transition_gradient(q, x, y, kk, params), opt_state
            )
            return (optax.apply_updates(q, updates), opt_state), None

        keys = jax.random.split(k, params.exact_steps)
        (q, _), _ = jax.lax.scan(step, (p, state.opt_state), keys)
        return kl_posteriors(q, p)

    gain = newton if params.exact_update == "newton" else adam
    return _per_transition(gain, state, obs, action, next_obs, key, params)


# ---- the bonus ---------------------------------------------------------------------------


def normalizer_init(queue_length: int) -> NormalizerState:
    """An empty queue of ``queue_length`` batch medians."""
    return NormalizerState(jnp.zeros(queue_length), jnp.zeros((), jnp.int32))


def normalize(state: NormalizerState, ig: jax.Array) -> tuple[jax.Array, NormalizerState]:
    """A batch's IG (B,) divided by the mean of the queue's medians, this batch's median
    pushed in first (the oldest dropped once the queue is full): (the normalized IG (B,),
    dimensionless, the new queue). A queue whose mean is 0 (no information anywhere)
    gives 0. Scaling every IG by c > 0 scales every median by c: the bonus is unchanged,
    so λ and the ½ of the second-order form do not matter to it."""
    length = state.medians.shape[0]
    medians = state.medians.at[state.count % length].set(jnp.median(ig))
    count = state.count + 1
    filled = jnp.minimum(count, length)
    mean = jnp.sum(jnp.where(jnp.arange(length) < filled, medians, 0.0)) / filled
    safe = jnp.where(mean > 0, mean, 1.0)
    return jnp.where(mean > 0, ig / safe, 0.0), NormalizerState(medians, count)


def with_bonus(reward: jax.Array, normalized_ig: jax.Array, eta: float) -> jax.Array:
    """r + η · IG, both (B,)."""
    return reward + eta * normalized_ig


# ---- one bundle of jitted functions ------------------------------------------------------


@dataclass(frozen=True)
class Vime:
    """VIME's functions for one model, jitted, its params bound:

    state = vime.init(key)
    state, losses = vime.train(state, pool, size, key)
    ig = vime.information_gain(state, obs, action, next_obs, key)   # (B,), by params
    ig = vime.second_order(state, obs, action, next_obs, key)       # (B,)
    ig = vime.exact(state, obs, action, next_obs, key)              # (B,)
    bonus, queue = vime.normalize(queue, ig)
    bonus, queue = vime.normalized_gain(state, queue, obs, action, next_obs, key)  # both
    """

    params: VimeParams
    obs_dim: int
    action_dim: int
    init: Callable[[jax.Array], VimeState]
    train: Callable[..., tuple[VimeState, jax.Array]]
    elbo: Callable[..., jax.Array]
    second_order: Callable[..., jax.Array]
    exact: Callable[..., jax.Array]
    normalize: Callable[[NormalizerState, jax.Array], tuple[jax.Array, NormalizerState]]
    normalized_gain: Callable[..., tuple[jax.Array, NormalizerState]]

    @property
    def information_gain(self) -> Callable[..., jax.Array]:
        """The IG ``params.information_gain`` names."""
        return self.second_order if self.params.information_gain == "second_order" else self.exact

    def normalizer(self) -> NormalizerState:
        """An empty queue of ``params.queue_length`` medians."""
        return normalizer_init(self.params.queue_length)


def make_vime(obs_dim: int, action_dim: int, params: VimeParams) -> Vime:
    """The jitted functions of a model for states of ``obs_dim`` and actions of
    ``action_dim`` dimensions."""
    if not isinstance(params, VimeParams):
        raise ValueError(f"params must be a VimeParams, got {type(params).__name__}")
    for name, dim in (("obs_dim", obs_dim), ("action_dim", action_dim)):
        if not isinstance(dim, int) or dim < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {dim!r}")

    def elbo(
        state: VimeState, obs: jax.Array, action: jax.Array, next_obs: jax.Array, key: jax.Array
    ) -> jax.Array:
        # The minibatch loss on these transitions, in the frame the state was trained in.
        x, y = standardize(state.standardizer, obs, action, next_obs)
        return elbo_loss(state.posterior, x, y, key, params)

    gain = information_gain if params.information_gain == "second_order" else exact_information_gain

    def normalized_gain(
        state: VimeState,
        queue: NormalizerState,
        obs: jax.Array,
        action: jax.Array,
        next_obs: jax.Array,
        key: jax.Array,
    ) -> tuple[jax.Array, NormalizerState]:
        # One batch's IG (by params) and its normalization in one call: the bonus / η.
        return normalize(queue, gain(state, obs, action, next_obs, key, params))

    return Vime(
        params=params,
        obs_dim=obs_dim,
        action_dim=action_dim,
        init=jax.jit(partial(init, obs_dim=obs_dim, action_dim=action_dim, params=params)),
        train=jax.jit(partial(train, params=params)),
        elbo=jax.jit(elbo),
        second_order=jax.jit(partial(information_gain, params=params)),
        exact=jax.jit(partial(exact_information_gain, params=params)),
        normalize=jax.jit(normalize),
        normalized_gain=jax.jit(normalized_gain),
    )


# The settings of the loops around the core (the bonus's weight, the BNN's schedule, the
# inner strategy): no input of its functions, so runs that differ in them alone share
# one compilation. Each is set to one value in the key of the shared bundle.
_LOOP_SETTINGS = {"eta": 0.0, "model_every": 1, "noise": AUTO_NOISE, "noise_params": {}}
_SHARED: dict[tuple[int, int, str], Vime] = {}


def jitted_vime(obs_dim: int, action_dim: int, params: VimeParams) -> Vime:
    """VIME's jitted functions for these sizes and settings, built once per process: two
    runs of one process (a test's, a sweep worker's) share their compilations, and so do
    runs that differ only in the loop's settings (η among them: the loops read η from
    their own params)."""
    core = dataclasses.replace(params, **_LOOP_SETTINGS)
    key = (obs_dim, action_dim, repr(core))  # params hold a table, so are not hashable
    if key not in _SHARED:
        _SHARED[key] = make_vime(obs_dim, action_dim, core)
    return _SHARED[key]


# The share of a training call's BNN updates whose mean minibatch loss is recorded as the
# model's loss (the last tenth: one minibatch of 10 is too noisy alone).
_LOSS_TAIL = 0.1


def recorded_loss(losses: np.ndarray) -> float:
    """The model's loss after a training call (nats): the mean of the last tenth of its
    updates' minibatch losses ``losses`` (updates_per_batch,), at least the last one."""
    tail = max(1, math.ceil(_LOSS_TAIL * losses.shape[0]))
    return float(losses[-tail:].mean())


def queue_mean(queue: NormalizerState) -> float:
    """The mean of the queued medians the last batch's IG was divided by (nats); NaN
    before the first batch (a host read of the queue)."""
    medians = np.asarray(queue.medians)
    filled = min(int(queue.count), medians.shape[0])
    return float(medians[:filled].mean()) if filled else math.nan
