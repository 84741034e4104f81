"""The action sampler of PolyRL's later form (2021): a chain of projected actions.

Given the previous action A, draw an angle η = |N(λ, σ²)| and a point P uniform in the
box; split P into its part along A, V_p = (P·A / |A|²) A, and the rest V_r = P - V_p; then

    Q = V_p + (|V_p| tan η / |V_r|) V_r,

so that the angle between Q and A is exactly η with a random azimuth. The next action is
Q if P·A > 0, else -Q, clipped to the box. Here the actions themselves are the bonds of
the chain; clipping distorts the angle near the walls.

In d = 1 there is no perpendicular part and the rule above would keep the action's sign
forever (Q = V_p, and ±Q has A's sign), a constant push on any 1-D task. There the angle
can only be 0 or π: the next action is |P| with A's sign, flipped with probability

    q = (1 − E[cos η]) / 2 = (1 − cos λ · exp(−σ²/2)) / 2

a step. The direction's correlation after n steps is then (1 − 2q)^n = E[cos η]^n, what
the chain's is in d > 1 (each step turns it by η about a random axis), so the 1-D chain
keeps its direction as long as the chain in d > 1 keeps its own.
"""

from __future__ import annotations

import math

import numpy as np

from polyrl.chain.bonds import random_unit_vectors
from polyrl.chain.box import Box
from polyrl.chain.persistent import SeedLike
from polyrl.checks import require_int_at_least, require_non_negative

# Below this squared length a vector has no usable direction.
_TINY = 1e-18


class ProjectionChain:
    """B independent 2021-form action chains in the box [low, high]^d.

    Args:
        dim: action dimension d >= 1. In d = 1 there is no perpendicular part, so the
            next action is |P| with the sign of A, flipped with probability
            ``flip_probability`` (see the module docstring).
        low: the box's lower bounds, a scalar or an array of shape (d,).
        high: its upper bounds, likewise.
        angle_mean: λ, radians, in [0, π/2).
        angle_std: σ >= 0, radians (the notes' σ² = 7e-5 gives σ ≈ 0.0084).
        batch_size: number of chains B.
        seed: an int, SeedSequence or Generator.

    Attributes:
        position: current actions, (B, d).
        restarted: after ``step()``, which chains had no usable direction and restarted
            from a uniform point, (B,) bool.
    """

    boundary = "clip"

    def __init__(
        self,
        *,
        dim: int,
        low: float | np.ndarray = -1.0,
        high: float | np.ndarray = 1.0,
        angle_mean: float = 0.035,
        angle_std: float = math.sqrt(7e-5),
        batch_size: int = 1,
        seed: SeedLike = None,
    ) -> None:
        self.dim = require_int_at_least("dim", dim, 1)
        self.batch_size = require_int_at_least("batch_size", batch_size, 1)
        self.angle_mean = require_non_negative("angle_mean", angle_mean)
        if self.angle_mean >= math.pi / 2:
            raise ValueError(f"angle_mean must be in [0, π/2) rad, got {angle_mean!r}")
        self.angle_std = require_non_negative("angle_std", angle_std)
        self.box = Box.make(low, high, self.dim)
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.position = np.zeros((self.batch_size, self.dim))
        self.restarted = np.zeros(self.batch_size, dtype=bool)
        self._block = 256
        self._cursor = self._block
        self.reset()

    @property
    def flip_probability(self) -> float:
        """In d = 1, the chance a step reverses the action's sign (module docstring); 0 in
        d > 1, where it does not apply."""
        if self.dim != 1:
            return 0.0
        # E[cos η] for η = |N(λ, σ²)| is E[cos N(λ, σ²)] (cos is even): cos λ · e^(−σ²/2).
        mean_cos = math.cos(self.angle_mean) * math.exp(-(self.angle_std**2) / 2)
        return (1.0 - mean_cos) / 2

    def reset(self, mask: np.ndarray | None = None) -> np.ndarray:
        """Start new chains from uniform actions; returns a copy of the positions (B, d)."""
        rows = np.arange(self.batch_size) if mask is None else np.flatnonzero(mask)
        if rows.size:
            self.position = self.position.copy()
            self.position[rows] = self.box.uniform(self.rng, rows.size)
        return self.position.copy()

    def step(self) -> np.ndarray:
        """Draw the next action of every chain; returns the new positions, (B, d)."""
        if self._cursor == self._block:
            self._draw_block()
        i = self._cursor
        self._cursor = i + 1
        a, p, tan_eta = self.position, self._points[i], self._tan_eta[i]
        aa = np.einsum("bd,bd->b", a, a)
        d = np.einsum("bd,bd->b", p, a)
        usable = aa > _TINY
        all_usable = bool(usable.all())
        v_p = (d / (aa if all_usable else np.where(usable, aa, 1.0)))[:, None] * a
        v_r = p - v_p
        if self.dim > 1:
            rr = np.einsum("bd,bd->b", v_r, v_r)
            degenerate = rr <= _TINY
            if degenerate.any():
                # P along A leaves no perpendicular part: take a random perpendicular.
                g = random_unit_vectors(self.rng, int(degenerate.sum()), self.dim)
                ad, ok = a[degenerate], usable[degenerate]
                along = np.sum(g * ad, -1) / np.where(ok, aa[degenerate], 1.0)
                v_r[degenerate] = g - along[:, None] * ad
                rr = np.maximum(np.einsum("bd,bd->b", v_r, v_r), _TINY)
            # |V_p| = |P·A| / |A|; the perpendicular part is scaled to |V_p| tan η.
            scale = np.sqrt(d * d / np.where(usable, aa, 1.0) / rr) * tan_eta
            q = v_p + scale[:, None] * v_r
        else:  # the angle is 0 or π: a flip turns the action round (module docstring)
            # A chain restored from a checkpoint before this rule has no flips drawn for
            # its current block: it flips from its next block on.
            flips = getattr(self, "_flips", None)
            q = v_p if flips is None else v_p * np.where(flips[i], -1.0, 1.0)[:, None]
        new = q * np.where(d > 0, 1.0, -1.0)[:, None]
        if not all_usable:
            # A chain at the origin has no direction to persist in: restart it from P.
            new[~usable] = p[~usable]
        np.clip(new, self.box.low, self.box.high, out=new)
        self.restarted = ~usable
        self.position = new
        return new

    def _draw_block(self) -> None:
        """Draw the randomness of the next steps at once: fewer, larger generator calls."""
        self._points = self.rng.uniform(
            self.box.low, self.box.high, size=(self._block, self.batch_size, self.dim)
        )
        eta = np.abs(
            self.rng.normal(self.angle_mean, self.angle_std, (self._block, self.batch_size))
        )
        self._tan_eta = np.tan(eta)
        if self.dim == 1:  # drawn after the rest, so that d > 1 draws as it always did
            self._flips = self.rng.random((self._block, self.batch_size)) < self.flip_probability
        self._cursor = 0
