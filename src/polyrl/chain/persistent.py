"""The persistent action chain of PolyRL (first form): Algorithm 1, lines 5-13.

A_0 ~ ρ (uniform over the box), H_1 a random direction of length b0, then
A_e = A_(e-1) + R(θ_e) H_(e-1) with θ_e ~ ±N(θ̄, σ²): a freely-rotating chain whose
persistence length Lp = -b0 / ln E[cos θ] sets how long the walk keeps its direction.
"""

from __future__ import annotations

import math

import numpy as np

from polyrl.chain.bonds import (
    block_length,
    flip_bonds,
    freely_rotating_bonds,
    random_unit_vectors,
    reflect,
    unit,
)
from polyrl.chain.box import Box, check_boundary
from polyrl.chain.calibration import expected_bond_correlation, mean_bond_angle
from polyrl.checks import (
    require_int_at_least,
    require_non_negative,
    require_positive,
)

SeedLike = int | np.random.Generator | np.random.SeedSequence | None


class PersistentChain:
    """B independent freely-rotating chains in the box [low, high]^d, advanced together.

    Positions are actions: ``step()`` returns A_e for every chain, shape (B, d), in the
    units of the box. After construction or ``reset()``, the next ``step()`` returns the
    start A_0 of the new chains. Randomness comes from one numpy Generator, so the same seed gives
    the same chains. Bonds are generated in blocks (see ``polyrl.chain.bonds``), which
    keeps a step at about a microsecond for small B and d; time and memory per step grow as
    O(B d) (above d = 64 bonds are grown one by one, see ``polyrl.chain.bonds``).

    Args:
        dim: action dimension d >= 1.
        persistence_length: Lp > 0, in action units.
        step_size: bond length b0 > 0, in action units; smaller than every box width.
        angle_std: σ >= 0 of the bond angle, in radians.
        low: the box's lower bounds, a scalar or an array of shape (d,).
        high: its upper bounds, likewise.
        boundary: ``reflect`` (default), ``restart`` (the paper's rule), ``clip`` or
            ``none``; see ``polyrl.chain.box``.
        calibrate: choose θ̄ so that E[cos θ] = exp(-b0 / Lp) exactly (default), or use
            the paper's θ̄ = arccos(exp(-b0 / Lp)), which is shorter whenever σ > 0.
        batch_size: number of chains B.
        seed: an int, SeedSequence or Generator.
        block_size: bonds generated per block; a tuning knob, not a statistical one.
            Above d = 64 it is lowered so that a block holds about 2^20 numbers.

    Attributes:
        position: current actions, (B, d).
        restarted: after ``step()``, which chains were restarted at a wall, (B,) bool.
        mean_angle: θ̄ in radians.
        bond_correlation: E[cos θ], the one-step bond correlation.
    """

    def __init__(
        self,
        *,
        dim: int,
        persistence_length: float,
        step_size: float,
        angle_std: float,
        low: float | np.ndarray = -1.0,
        high: float | np.ndarray = 1.0,
        boundary: str = "reflect",
        calibrate: bool = True,
        batch_size: int = 1,
        seed: SeedLike = None,
        block_size: int = 1024,
    ) -> None:
        self.dim = require_int_at_least("dim", dim, 1)
        self.persistence_length = require_positive("persistence_length", persistence_length)
        self.step_size = require_positive("step_size", step_size)
        self.angle_std = require_non_negative("angle_std", angle_std)
        self.batch_size = require_int_at_least("batch_size", batch_size, 1)
        self.block_size = block_length(
            require_int_at_least("block_size", block_size, 2), self.batch_size, self.dim
        )
        self.boundary = check_boundary(boundary)
        self.box = Box.make(low, high, self.dim)
        min_width = float(self.box.width.min())
        if self.step_size >= min_width:
            raise ValueError(
                f"step_size must be smaller than the box (< {min_width:.6g}, its narrowest "
                f"width), got {step_size!r}"
            )
        self.calibrate = bool(calibrate)
        self.mean_angle = mean_bond_angle(
            self.step_size, self.persistence_length, self.angle_std, calibrate=self.calibrate
        )
        self.bond_correlation = expected_bond_correlation(self.mean_angle, self.angle_std)
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.position = np.zeros((self.batch_size, self.dim))
        self._no_restarts = np.zeros(self.batch_size, dtype=bool)
        self._no_restarts.flags.writeable = False
        self.restarted = self._no_restarts
        self._safe_steps = 0
        self._held = np.zeros(self.batch_size, dtype=bool)
        self._any_held = False  # a Python flag: the common step checks it for free
        # Future bonds of length b0, (B, block, d); bond [:, cursor] is the next to apply.
        self._bonds = self.step_size * self._generate(
            random_unit_vectors(self.rng, self.batch_size, self.dim), self.block_size
        )
        self._cursor = 0
        self.reset()

    @property
    def effective_persistence_length(self) -> float:
        """-b0 / ln E[cos θ]: the persistence length this chain has, in action units."""
        c = self.bond_correlation
        return math.inf if c >= 1.0 else -self.step_size / math.log(c)

    def reset(self, mask: np.ndarray | None = None) -> np.ndarray:
        """Start new chains: A_0 ~ uniform, handed out by the next ``step()``; then a fresh H_1.

        Args:
            mask: (B,) bool, which chains to restart; all when None.

        Returns:
            A copy of the positions, (B, d).
        """
        rows = np.arange(self.batch_size) if mask is None else np.flatnonzero(mask)
        if rows.size:
            self._ensure_ahead(2)
            # A new array: positions handed out by step() stay as they were.
            self.position = self.position.copy()
            self.position[rows] = self.box.uniform(self.rng, rows.size)
            # The next step() hands out A_0 itself and passes over bond [cursor]; the bond
            # after it, turned to a fresh direction, is H_1.
            self._held[rows] = True
            self._any_held = True
            self._fresh_direction(rows, self._cursor + 1)
            self._update_safe_steps()
        return self.position.copy()

    def step(self) -> np.ndarray:
        """Advance every chain by one bond; returns the new positions, (B, d).

        The returned array is never modified by the chain afterwards.
        """
        self._ensure_ahead(2)
        c = self._cursor
        new = self.position + self._bonds[:, c]
        self._cursor = c + 1
        if self._any_held:
            held = self._held
            new[held] = self.position[held]
            self._held = np.zeros(self.batch_size, dtype=bool)
            self._any_held = False
        if self._safe_steps > 0 or self.boundary == "none":
            # No coordinate moves more than b0 a step, so the walk cannot reach a wall yet.
            self._safe_steps -= 1
            self.restarted = self._no_restarts
            self.position = new
            return new
        self.restarted = self._no_restarts
        if self.boundary == "reflect":
            over, under = new > self.box.high, new < self.box.low
            hit = over | under
            if hit.any():
                new = np.where(over, 2.0 * self.box.high - new, new)
                new = np.where(under, 2.0 * self.box.low - new, new)
                rows = np.flatnonzero(hit.any(axis=1))
                # The mirrored bond carries the walk on: flip it and every bond after it.
                self._bonds[rows, c:] *= np.where(hit[rows], -1.0, 1.0)[:, None, :]
        elif self.boundary == "clip":
            np.clip(new, self.box.low, self.box.high, out=new)
        elif self.boundary == "restart":
            bad = self.box.outside(new)
            if bad.any():
                self.restarted = bad
                rows = np.flatnonzero(bad)
                new[rows] = self.box.uniform(self.rng, rows.size)
                self._fresh_direction(rows, c + 1)
        self.position = new
        self._update_safe_steps()
        return new

    def walk(self, n_steps: int) -> np.ndarray:
        """Positions of ``n_steps`` further steps, shape (n_steps, B, d)."""
        n = require_int_at_least("n_steps", n_steps, 0)
        out = np.empty((n, self.batch_size, self.dim))
        for i in range(n):
            out[i] = self.step()
        return out

    # -- internals ---------------------------------------------------------------------

    def _update_safe_steps(self) -> None:
        """How many steps every chain can take before it could touch a wall."""
        gap = min(
            float((self.position - self.box.low).min()),
            float((self.box.high - self.position).min()),
        )
        self._safe_steps = max(0, int(gap / self.step_size) - 1)

    def _generate(self, start: np.ndarray, n: int) -> np.ndarray:
        if self.dim == 1:
            return flip_bonds(self.rng, start, n, (1.0 + self.bond_correlation) / 2.0)
        return freely_rotating_bonds(self.rng, start, n, self.mean_angle, self.angle_std)

    def _ensure_ahead(self, n: int) -> None:
        """Make sure bonds [cursor, cursor + n) exist, growing a new block if needed."""
        if self._cursor + n <= self.block_size:
            return
        tail = self._bonds[:, self._cursor :]
        more = self._generate(unit(tail[:, -1]), self.block_size - tail.shape[1])
        self._bonds = np.concatenate([tail, self.step_size * more], axis=1)
        self._cursor = 0

    def _fresh_direction(self, rows: np.ndarray, at: int) -> None:
        """Turn the future of chains ``rows`` so that bond ``at`` is a fresh random one.

        One orthogonal map takes bond ``at`` to a new uniform direction and is applied to
        every later bond too; by the chain's rotational symmetry the future then has the
        law of a new chain started in that direction.
        """
        future = self._bonds[rows, at:]
        first = unit(future[:, 0])
        fresh = random_unit_vectors(self.rng, rows.size, self.dim)
        self._bonds[rows, at:] = reflect(future, first, fresh)


def persistent_walk(
    n_steps: int,
    *,
    dim: int,
    persistence_length: float,
    step_size: float,
    angle_std: float,
    low: float | np.ndarray = -1.0,
    high: float | np.ndarray = 1.0,
    boundary: str = "reflect",
    calibrate: bool = True,
    seed: SeedLike = None,
) -> np.ndarray:
    """One persistent chain: the positions A_0..A_n, shape (n_steps + 1, dim).

    See ``PersistentChain`` for the parameters; units are those of the box.
    """
    n = require_int_at_least("n_steps", n_steps, 0)
    chain = PersistentChain(
        dim=dim,
        persistence_length=persistence_length,
        step_size=step_size,
        angle_std=angle_std,
        low=low,
        high=high,
        boundary=boundary,
        calibrate=calibrate,
        seed=seed,
    )
    # A new chain's first step hands out its start A_0.
    return chain.walk(n + 1)[:, 0]
