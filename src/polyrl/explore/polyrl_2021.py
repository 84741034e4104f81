r"""PolyRL, later form (2021): projected action chains, judged by the states they visit.

The behaviour switches between two phases per env.

*Exploring*: actions come from the ``ProjectionChain`` sampler (angle η ~ |N(λ, σ²)|
between consecutive actions). Each new state s is judged against what a persistent chain
of states would do next; when it is not, or when the states have lost all persistence
(C_θ <= 0), the env hands over to the target policy.

*Exploiting*: at each step the target policy's action is kept with probability ε, else
the chain resumes from the previous action (with fresh state statistics). ε grows with
training, ε = 1 - exp(-β · episodes).

The exit rule (derived in docs/polyrl-2021-exit-rule.md). Adding a state x_(n+1) to a
chain of m states changes Rg² by ΔRg² = α Y - β Rg²_n, Y = |x_(n+1) - C_n|², α = m/(m+1)²,
β = 1/(m+1). Modelling the next bond as a freely-rotating chain's, with moments estimated
from the chain's own bonds, bounds E[Y] and Var Y; Chebyshev then gives a band [L, U]
that a persistent chain's ΔRg² leaves with probability at most δ. A chain exits when ΔRg²
leaves the band, when C_θ <= 0, or when its new bond is shorter than ``stall_fraction``
of its mean bond (a stall). No division or log can produce NaN from any finite input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from polyrl.chain import ProjectionChain
from polyrl.explore.base import Strategy, episode_rows, register
from polyrl.explore.params import StrategyParams, setting

# Bonds shorter than this (squared, in observation units) have no usable direction.
_TINY = 1e-24
# Larger states could overflow ℓ⁴ (a float64 holds up to about 1.8e308).
_LARGEST_STATE = 1e60


def every_row(rows: np.ndarray, batch_size: int) -> np.ndarray | slice:
    """``rows`` (sorted, without repeats) as the slice of every row where it names them all.

    Reading through a slice gives views where an index array gives copies: the same
    numbers in the same layout, so every result is the same to the last bit, at a
    fraction of the cost of the copies for the one-env batch every training run has.
    """
    return slice(None) if rows.size == batch_size else rows


class StateChainStats:
    """Running statistics of the state trajectory of B chains (see the module docstring).

    Attributes (B is the batch, s the observation size):
        count: states seen, m, (B,) int.
        centre: centre of mass C, (B, s).
        rg2: squared radius of gyration Rg², (B,).
        last: last state x_n, (B, s).
        direction: unit direction u of the last bond of non-zero length, (B, s).
        bonds: bonds seen, (B,) int; ``turns``: bond pairs seen, (B,) int.
        b1, b2, b4: running means of ℓ, ℓ², ℓ⁴, (B,).
        cos1, cos2: running means C_θ and C2 of cos θ and cos² θ, (B,).
    """

    def __init__(self, batch_size: int, obs_dim: int) -> None:
        self.count = np.zeros(batch_size, dtype=np.int64)
        self.centre = np.zeros((batch_size, obs_dim))
        self.rg2 = np.zeros(batch_size)
        self.last = np.zeros((batch_size, obs_dim))
        self.direction = np.zeros((batch_size, obs_dim))
        self.has_direction = np.zeros(batch_size, dtype=bool)
        self.bonds = np.zeros(batch_size, dtype=np.int64)
        self.turns = np.zeros(batch_size, dtype=np.int64)
        self.b1 = np.zeros(batch_size)
        self.b2 = np.zeros(batch_size)
        self.b4 = np.zeros(batch_size)
        self.cos1 = np.zeros(batch_size)
        self.cos2 = np.zeros(batch_size)

    def clear(self, rows: np.ndarray) -> None:
        """Forget the trajectories of the chains ``rows``."""
        for name in ("count", "rg2", "bonds", "turns", "b1", "b2", "b4", "cos1", "cos2"):
            getattr(self, name)[rows] = 0
        self.has_direction[rows] = False

    def bounds(self, rows: np.ndarray, x: np.ndarray, delta: float) -> tuple[np.ndarray, ...]:
        """(ΔRg², L, U) for the new states ``x`` (len(rows), s) of chains ``rows``.

        Uses the statistics before ``x`` arrives; see the module docstring.
        """
        rows = every_row(rows, self.count.size)
        m = self.count[rows].astype(np.float64)
        alpha = m / (m + 1.0) ** 2
        beta = 1.0 / (m + 1.0)
        centre, rg2 = self.centre[rows], self.rg2[rows]
        d = self.last[rows] - centre
        y = np.sum((x - centre) ** 2, axis=1)
        delta_rg2 = alpha * y - beta * rg2
        b1, b2, b4 = self.b1[rows], self.b2[rows], self.b4[rows]
        c1, c2 = self.cos1[rows], self.cos2[rows]
        p = np.sum(self.direction[rows] * d, axis=1)
        perp2 = np.maximum(np.sum(d * d, axis=1) - p * p, 0.0)
        mean_y = np.sum(d * d, axis=1) + b2 + 2.0 * c1 * b1 * p
        var_a = np.maximum(b4 - b2 * b2, 0.0)
        var_b = 4.0 * p * p * np.maximum(b2 * c2 - (b1 * c1) ** 2, 0.0)
        var_g = 4.0 * b2 * np.maximum(1.0 - c2, 0.0) * perp2
        half = np.sqrt(((np.sqrt(var_a) + np.sqrt(var_b)) ** 2 + var_g) / delta)
        lower = alpha * (mean_y - half) - beta * rg2
        upper = alpha * (mean_y + half) - beta * rg2
        return delta_rg2, lower, upper

    def add(self, rows: np.ndarray, x: np.ndarray) -> None:
        """Take in the new states ``x`` (len(rows), s) of chains ``rows``."""
        first = self.count[rows] == 0
        if first.any():
            r = rows[first]
            self.centre[r] = x[first]
            self.last[r] = x[first]
            self.rg2[r] = 0.0
            self.count[r] = 1
        more = ~first
        if not more.any():
            return
        r, xs = (every_row(rows, self.count.size), x) if more.all() else (rows[more], x[more])
        m = self.count[r].astype(np.float64)
        gap = xs - self.centre[r]
        # The running update of mean and variance (Welford), exact for every m >= 1.
        self.rg2[r] = m / (m + 1.0) * self.rg2[r] + m / (m + 1.0) ** 2 * np.sum(gap**2, axis=1)
        self.centre[r] += gap / (m + 1.0)[:, None]
        self.count[r] += 1

        w = xs - self.last[r]
        ll = np.sum(w * w, axis=1)
        length = np.sqrt(ll)
        k = self.bonds[r].astype(np.float64) + 1.0
        self.b1[r] += (length - self.b1[r]) / k
        self.b2[r] += (ll - self.b2[r]) / k
        self.b4[r] += (ll * ll - self.b4[r]) / k
        self.bonds[r] += 1
        moved = ll > _TINY
        unit = w / np.where(moved, length, 1.0)[:, None]
        had = self.has_direction[r]
        cos = np.where(moved & had, np.sum(unit * self.direction[r], axis=1), 0.0)
        cos = np.clip(cos, -1.0, 1.0)
        # Every bond after the first is a turn; one without a direction on either side (a
        # stall) counts as cos θ = 0, so a chain that never moves has C_θ = 0.
        turned = self.bonds[r] >= 2
        t = self.turns[r].astype(np.float64) + 1.0
        self.cos1[r] = np.where(turned, self.cos1[r] + (cos - self.cos1[r]) / t, self.cos1[r])
        self.cos2[r] = np.where(turned, self.cos2[r] + (cos**2 - self.cos2[r]) / t, self.cos2[r])
        self.turns[r] += turned
        self.direction[r] = np.where(moved[:, None], unit, self.direction[r])
        self.has_direction[r] = had | moved
        self.last[r] = xs


@dataclass(frozen=True)
class PolyRL2021Params(StrategyParams):
    angle_mean: float = setting(
        0.035, "λ of the angle η ~ |N(λ, σ²)| between consecutive actions", unit="radians",
        low=0.0, high=math.pi / 2, high_open=True,
    )  # fmt: skip
    angle_std: float = setting(math.sqrt(7e-5), "σ of η", unit="radians", low=0.0)
    delta: float = setting(
        0.05, "exit rule's confidence: a persistent chain is stopped with probability <= δ "
        "per step", low=0.0, high=1.0, low_open=True, high_open=True,
    )  # fmt: skip
    beta: float = setting(
        1e-4, "growth rate of ε = 1 - exp(-β · episodes)", unit="per episode", low=0.0
    )
    min_bonds: int = setting(5, "state bonds a chain must have before it is judged", low=2)
    stall_fraction: float = setting(
        1e-3, "a new bond shorter than this fraction of the mean bond is a stall, which "
        "ends the chain", low=0.0, high=1.0, high_open=True,
    )  # fmt: skip


@register("polyrl-2021", PolyRL2021Params)
class PolyRL2021Explorer(Strategy):
    """The 2021 form of PolyRL for B envs: projected action chains with the Rg² exit rule.

    The observation size is taken from the first observation.

    Attributes:
        exploring: after ``act``, which envs took a chain action, (B,) bool.
        episodes: episodes ended so far, over all envs.
        exits: how many times each env's chain was stopped by the rule, (B,) int.
        chain_steps: env steps, over all envs, in which the chain acted (the others: the
            policy), for the run's accounting.
    """

    name = "polyrl-2021"

    def __init__(self, **kw) -> None:
        super().__init__(**kw)
        params = self.params
        self.delta, self.beta = params.delta, params.beta
        self.min_bonds, self.stall_fraction = params.min_bonds, params.stall_fraction
        self.chain = ProjectionChain(
            dim=self.low.shape[0],
            low=self.low,
            high=self.high,
            angle_mean=params.angle_mean,
            angle_std=params.angle_std,
            batch_size=self.batch_size,
            seed=self.rng,
        )
        # Sized by the first observation; made now, so that a saved strategy restores
        # into a fresh one of the same class.
        self.stats = StateChainStats(self.batch_size, 0)
        self.episodes = 0
        self.exits = np.zeros(self.batch_size, dtype=np.int64)
        self.chain_steps = 0
        self.exploring = np.ones(self.batch_size, dtype=bool)
        # Envs whose chain was just (re)started hand out its uniform start A_0 first.
        self._fresh = np.ones(self.batch_size, dtype=bool)

    @property
    def epsilon(self) -> float:
        """ε = 1 - exp(-β · episodes): the probability of keeping the policy when exploiting."""
        return float(-math.expm1(-self.beta * self.episodes))

    @property
    def persistence_length(self) -> np.ndarray:
        """-1 / ln C_θ of each env's current state chain, in steps, (B,).

        0 where C_θ <= 0 (no persistence), inf where C_θ >= 1 (straight) or no data yet.
        """
        c = self.stats.cos1
        has = self.stats.turns > 0
        inside = has & (c > 0.0) & (c < 1.0)
        safe = np.where(inside, c, 0.5)
        lp = -1.0 / np.log(safe)
        return np.where(inside, lp, np.where(has & (c <= 0.0), 0.0, np.inf))

    def reset(self, mask: np.ndarray | None = None) -> None:
        rows = episode_rows(mask, self.batch_size)
        if rows.size == 0:
            return
        full = np.zeros(self.batch_size, dtype=bool)
        full[rows] = True
        self.chain.reset(full)
        self.exploring[rows] = True
        self._fresh[rows] = True
        self.stats.clear(rows)

    def end_episode(self, mask: np.ndarray) -> None:
        self.episodes += int(np.count_nonzero(mask))

    def act(self, policy_action: np.ndarray, obs: np.ndarray) -> np.ndarray:
        x = np.asarray(obs, dtype=np.float64).reshape(self.batch_size, -1)
        if not np.abs(x).max() <= _LARGEST_STATE:  # NaN compares False: refused too
            raise ValueError(
                f"obs must be finite and within ±{_LARGEST_STATE:g} (the fourth powers of "
                f"state bonds must not overflow), got values up to {np.max(np.abs(x))!r}"
            )
        policy = np.clip(
            np.asarray(policy_action, dtype=np.float64).reshape(self.batch_size, -1),
            self.low,
            self.high,
        )
        if self.stats.centre.shape[1] != x.shape[1]:
            self.stats = StateChainStats(self.batch_size, x.shape[1])
        stats = self.stats
        all_rows = np.arange(self.batch_size)

        # 1. Judge the new state of every exploring chain that has enough history.
        judged = self.exploring & (stats.bonds >= self.min_bonds)
        stop = np.zeros(self.batch_size, dtype=bool)
        if judged.any():
            judged_rows = np.flatnonzero(judged)
            rows = every_row(judged_rows, self.batch_size)
            delta_rg2, lower, upper = stats.bounds(judged_rows, x[rows], self.delta)
            bond = np.linalg.norm(x[rows] - stats.last[rows], axis=1)
            stalled = bond <= self.stall_fraction * stats.b1[rows]
            outside = (delta_rg2 < lower) | (delta_rg2 > upper) | (stats.cos1[rows] <= 0.0)
            stop[rows] = outside | stalled
        everyone = self.exploring.all()
        stats.add(all_rows[self.exploring], x if everyone else x[self.exploring])
        if stop.any():
            self.exits += stop
            self.exploring &= ~stop
            stats.clear(np.flatnonzero(stop))

        # 2. Exploiting envs (not just stopped) resume the chain with probability 1 - ε.
        waiting = ~self.exploring & ~stop
        if waiting.any():
            resume = waiting & (self.rng.random(self.batch_size) >= self.epsilon)
            if resume.any():
                self.exploring |= resume
                # Fresh statistics start from the state the chain resumes in.
                stats.add(np.flatnonzero(resume), x[resume])

        # 3. Chain actions for exploring envs, the policy's for the others. The chain
        # position follows the action taken, so a resumed chain starts from it.
        start = self.chain.position.copy()
        stepped = self.chain.step()
        chain_action = np.where(self._fresh[:, None], start, stepped)
        action = np.where(self.exploring[:, None], chain_action, policy)
        self._fresh &= ~self.exploring
        self.chain.position = action.copy()
        if hasattr(self, "chain_steps"):  # restored from a checkpoint before the count: none
            self.chain_steps += int(np.count_nonzero(self.exploring))
        return action
