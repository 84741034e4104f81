"""The figures behind VIME's checks: what each test of tests/test_vime.py measures, printed.

The tests assert a bound; a reviewer also wants the number that met it. This script calls
the tests' own measurements (tests/test_vime.py's functions, on the same tiny model, data
and seeds) and prints one line per check:

    python scripts/vime_check_figures.py
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import jax
import numpy as np

from polyrl.agents import vime

_spec = importlib.util.spec_from_file_location(
    "test_vime", Path(__file__).parents[1] / "tests" / "test_vime.py"
)
checks = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(checks)


def main() -> None:
    model = vime.make_vime(checks.OBS_DIM, checks.ACTION_DIM, checks.PARAMS)
    pool = checks._dataset(0)
    fresh = model.init(jax.random.key(1))
    trained = (fresh, *model.train(fresh, pool, checks.N, jax.random.key(2)))

    closed, estimate, se = checks.kl_and_its_monte_carlo()
    print(
        f"KL, closed form {closed:.5f} against Monte Carlo {estimate:.5f} "
        f"(standard error {se:.5f}: {abs(closed - estimate) / se:.2f} of them apart)"
    )
    hessian, formula, _ = checks.hessian_and_its_formula()
    diagonal = np.diag(hessian)
    off = np.abs(hessian - np.diag(diagonal)).max() / formula.max()
    print(
        f"Hessian diagonal, {formula.size} parameters: largest relative difference "
        f"{np.max(np.abs(diagonal - formula) / formula):.2e}; largest off-diagonal entry "
        f"{off:.1e} of the largest diagonal one"
    )
    steps = (10.0, 3.0, 1.0, 0.01)
    ratios = [exact / approx for approx, exact in checks.gains_at_steps(trained, pool, steps)]
    print(
        "exact KL / second-order IG, fresh model: "
        + ", ".join(f"λ = {lam:g}: {r:.6f}" for lam, r in zip(steps, ratios, strict=True))
    )
    before, after = checks.elbo_above_its_constant(model, trained, pool)
    print(
        f"ELBO loss above its constant, before and after {checks.PARAMS.updates_per_batch} "
        f"updates: {before:.1f} -> {after:.1f} ({after / before:.3f} of it)"
    )
    seen, new = checks.gains_seen_and_new(model, trained, pool)
    print(
        f"IG, median of 8 trained-on transitions {np.median(seen):.3g} against 8 new ones "
        f"{np.median(new):.3g} ({np.median(new) / np.median(seen):.0f}x; largest seen "
        f"{seen.max():.3g} < smallest new {new.min():.3g})"
    )
    plain = checks.scaled_bonuses(model, 1.0)
    worst = max(
        float(np.max(np.abs(checks.scaled_bonuses(model, c) / plain - 1))) for c in (1e-3, 37.0)
    )
    print(f"normalized bonus, every IG times 1e-3 or 37: largest relative change {worst:.1e}")


if __name__ == "__main__":
    main()
