"""The persistence length each preset's chain has: ``paper`` (the authors' code's θ̄ and
σ, the paper's restart at the walls) against ``polyrl`` (calibrated θ̄, reflected at the
walls).

Walks the chain of each preset's ``polyrl`` values (b0 = 0.0004, Lp = 0.08; σ = 0.1 rad in
``paper``, the authors' code's, and 0.05 in ``polyrl``) in Hopper's action box [-1, 1]^3
for one exploration phase (E = 20000 steps), over 10 seeds, and measures Lp with
``polyrl.diagnostics.persistence_length`` on the stretches between wall restarts (a
restart's jump to a new A_0 is no bond of the chain). The unbounded calibrated chain is
shown for reference. Figures are quoted in README.md.

    python benchmarks/preset_chains.py
"""

from __future__ import annotations

import numpy as np

from polyrl.chain import PersistentChain
from polyrl.diagnostics import persistence_length
from polyrl.settings import get_preset

STEPS, SEEDS, DIM = 20_000, 10, 3


def walk(params: dict, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Positions (STEPS + 1, DIM) and, per step, whether the chain restarted at a wall."""
    chain = PersistentChain(dim=DIM, seed=seed, **params)
    positions, restarted = np.empty((STEPS + 1, DIM)), np.zeros(STEPS + 1, dtype=bool)
    for t in range(STEPS + 1):
        positions[t] = chain.step()[0]
        restarted[t] = chain.restarted[0]
    return positions, restarted


def measured(params: dict) -> tuple[float, float, int, float]:
    """Mean and standard error of the measured Lp over the seeds, the wall restarts, and
    the Lp the chain's θ̄ and σ imply."""
    estimates, restarts = [], 0
    for seed in range(SEEDS):
        positions, restarted = walk(params, seed)
        restarts += int(restarted.sum())
        stretches = [s for s in np.split(positions, np.flatnonzero(restarted)) if len(s) > 200]
        weights = np.array([len(s) for s in stretches], dtype=float)
        lengths = np.array([persistence_length(s) for s in stretches])
        estimates.append(float(np.sum(weights * lengths) / weights.sum()))
    implied = PersistentChain(dim=DIM, **params).effective_persistence_length
    error = float(np.std(estimates, ddof=1) / np.sqrt(SEEDS))
    return float(np.mean(estimates)), error, restarts, implied


def main() -> None:
    presets = {name: get_preset(name)["explorer"]["polyrl"] for name in ("paper", "polyrl")}
    presets["polyrl, unbounded"] = {**presets["polyrl"], "boundary": "none"}
    for name, params in presets.items():
        mean, error, restarts, implied = measured(params)
        print(
            f"{name}: calibrate={params['calibrate']}, boundary={params['boundary']}: "
            f"measured Lp = {mean:.4f} ± {error:.4f} (implied by θ̄ and σ: {implied:.4f}), "
            f"{restarts} wall restarts in {SEEDS} walks of {STEPS} steps"
        )


if __name__ == "__main__":
    main()
