"""The figures behind VIME's checks: what each test of tests/test_vime.py measures, printed.

The tests assert a bound; a reviewer also wants the number that met it. This script runs
the same measurements on the same tiny model, data and seeds as the tests (it imports
their fixtures' builders) and prints one line per check:

    python scripts/vime_check_figures.py
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from jax.flatten_util import ravel_pytree

from polyrl.agents import vime

_spec = importlib.util.spec_from_file_location(
    "test_vime", Path(__file__).parents[1] / "tests" / "test_vime.py"
)
checks = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(checks)


def main() -> None:
    params, n = checks.PARAMS, checks.N
    model = vime.make_vime(checks.OBS_DIM, checks.ACTION_DIM, params)
    pool = checks._dataset(0)
    fresh = model.init(jax.random.key(1))
    state, _ = model.train(fresh, pool, n, jax.random.key(2))

    # The closed-form KL against Monte Carlo (400,000 draws), as the test draws them.
    rng = np.random.default_rng(3)
    m1, m2 = rng.normal(size=5), rng.normal(size=5)
    s1, s2 = rng.uniform(0.3, 2.0, size=5), rng.uniform(0.3, 2.0, size=5)
    closed = float(checks.KL(*(jnp.asarray(v, jnp.float32) for v in (m1, s1, m2, s2))))
    x = m1 + s1 * rng.normal(size=(400_000, 5))

    def log_density(m: np.ndarray, s: np.ndarray) -> np.ndarray:
        return np.sum(-0.5 * ((x - m) / s) ** 2 - np.log(s) - 0.5 * math.log(2 * math.pi), 1)

    ratio = log_density(m1, s1) - log_density(m2, s2)
    se = ratio.std() / math.sqrt(len(ratio))
    print(
        f"KL, closed form {closed:.5f} against Monte Carlo {ratio.mean():.5f} "
        f"(standard error {se:.5f}: {abs(closed - ratio.mean()) / se:.2f} of them apart)"
    )

    # The diagonal Hessian against jax.hessian on a BNN of widths (2, 3, 2).
    old = checks._random_posterior(jax.random.key(5), (2, 3, 2))
    flat, unravel = ravel_pytree(old)
    hessian = np.asarray(jax.hessian(lambda v: vime.kl_posteriors(unravel(v), old))(flat))
    formula = np.asarray(ravel_pytree(vime.kl_hessian_diagonal(old))[0])
    diagonal = np.diag(hessian)
    off = np.abs(hessian - np.diag(diagonal)).max() / formula.max()
    print(
        f"Hessian diagonal, {formula.size} parameters: largest relative difference "
        f"{np.max(np.abs(diagonal - formula) / formula):.2e}; largest off-diagonal entry "
        f"{off:.1e} of the largest diagonal one"
    )

    # The second-order IG against the exact KL after the step φ - λ H⁻¹ g.
    x_std, y_std = vime.standardize(
        state.standardizer, pool.obs[0], pool.action[0], pool.next_obs[0]
    )
    grad = vime.transition_gradient(fresh.posterior, x_std, y_std, jax.random.key(6), params)
    errors = []
    for lam in (10.0, 3.0, 1.0, 0.01):
        approx = float(vime.second_order_gain(fresh.posterior, grad, jnp.float32(lam)))
        step = vime.newton_step(fresh.posterior, grad, jnp.float32(lam))
        exact = float(vime.kl_posteriors(step, fresh.posterior))
        errors.append(f"λ = {lam:g}: {exact / approx:.6f}")
    print("exact KL / second-order IG, fresh model: " + ", ".join(errors))

    # The ELBO's fall on the fixed data set, its likelihood constant taken off.
    framed = fresh._replace(standardizer=state.standardizer)
    key = jax.random.key(8)
    floor = n * checks.OBS_DIM * (math.log(params.likelihood_sd) + 0.5 * math.log(2 * math.pi))
    before = float(model.elbo(framed, pool.obs, pool.action, pool.next_obs, key)) - floor
    after = float(model.elbo(state, pool.obs, pool.action, pool.next_obs, key)) - floor
    print(
        f"ELBO loss above its constant, before and after {params.updates_per_batch} "
        f"updates: {before:.1f} -> {after:.1f} ({after / before:.3f} of it)"
    )

    # A transition trained on against one 4 pool-sds out.
    key = jax.random.key(9)
    seen = np.asarray(
        model.second_order(state, pool.obs[:8], pool.action[:8], pool.next_obs[:8], key)
    )
    far = checks._dataset(10)
    obs = far.obs[:8] + 4.0 * jnp.sign(far.obs[:8]) * state.standardizer.obs_sd
    new = np.asarray(model.second_order(state, obs, far.action[:8], far.next_obs[:8], key))
    print(
        f"IG, median of 8 trained-on transitions {np.median(seen):.3g} against 8 new ones "
        f"{np.median(new):.3g} ({np.median(new) / np.median(seen):.0f}x; largest seen "
        f"{seen.max():.3g} < smallest new {new.min():.3g})"
    )

    # Scaling every raw IG leaves the normalized bonus as it was.
    rng = np.random.default_rng(12)
    batches = [jnp.asarray(rng.lognormal(-6, 2, size=32), jnp.float32) for _ in range(15)]

    def bonuses(scale: float) -> np.ndarray:
        queue, out = model.normalizer(), []
        for ig in batches:
            bonus, queue = model.normalize(queue, scale * ig)
            out.append(np.asarray(bonus))
        return np.stack(out)

    plain = bonuses(1.0)
    worst = max(float(np.max(np.abs(bonuses(c) / plain - 1))) for c in (1e-3, 37.0))
    print(f"normalized bonus, every IG times 1e-3 or 37: largest relative change {worst:.1e}")


if __name__ == "__main__":
    main()
