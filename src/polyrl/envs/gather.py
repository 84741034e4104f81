"""Gather tasks: a robot in an open plane collects apples and avoids bombs.

``polyrl/SwimmerGather-v0`` and ``polyrl/AntGather-v0`` follow rllab's GatherEnv, the
hierarchical-exploration task of VIME and of the SNN4HRL and PolyRL papers. At reset,
``n_apples`` apples and then ``n_bombs`` bombs are placed one by one at x = 2i, y = 2j, with
i and j integers drawn uniformly from [-activity_range/2, activity_range/2) (the even
integers -6, -4, ..., 4 with the default 6), each draw repeated while its spot is already
taken or lies within ``robot_object_spacing`` of the origin, the robot's start
(x² + y² < spacing²). After every step each object with (ox - x)² + (oy - y)² <
catch_range² around the torso's (x, y) is caught and removed: +1 for an apple, -1 for a
bomb. That is the whole reward: the robot's own reward (forward speed, control cost) is
left out, and given in ``info["inner_reward"]``.

Observation: the robot's own observation, then ``n_bins`` apple readings, then ``n_bins``
bomb readings, float64 ((robot dim) + 2·n_bins,). The sensor looks ahead over the angles
[-sensor_span/2, sensor_span/2] around the torso's heading, split into ``n_bins`` equal
bins; an object at distance d ≤ ``sensor_range`` whose angle a from the heading lies in
that span falls into bin floor((a + span/2) / (span/n_bins)) and reads 1 - d/sensor_range
there; a bin holds the largest reading of its objects (the nearest), 0 where it has none.

An episode ends where the robot's own rule ends it (Swimmer never terminates; Ant when
its torso leaves the healthy height range) and is truncated at 500 steps, the path
length of VIME's SwimmerGather runs (AntGather takes the same).

What differs from rllab:

- the robot is gymnasium's v5 Swimmer or Ant, in its own world: rllab's swimmer gather
  rescales the swimmer's model, rllab's robots observe other things, and no walls bound
  the plane (rllab's gather scene draws walls around the activity range; here the robot
  may leave it);
- no dying cost (rllab pays -10 on a step where the robot's own rule ends the episode,
  without catching) and no end when every object is gone (rllab ends the episode then;
  here it goes on, unrewarded, to its step limit); objects are caught on every step,
  the last included;
- the objects are neither rendered nor in the MuJoCo model: a rendered frame shows the
  robot alone;
- a reading at the span's edge, a = +span/2, is put in the last bin.

The objects come from the env's own ``np_random`` (``reset(seed=...)``), after the
robot's reset noise, so a seed fixes the objects and the trajectory.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
from gymnasium.envs.mujoco.ant_v5 import AntEnv
from gymnasium.envs.mujoco.swimmer_v5 import SwimmerEnv
from gymnasium.utils import EzPickle

from polyrl.checks import (
    require_in_range,
    require_int_at_least,
    require_non_negative,
    require_positive,
)


def grid_spots(activity_range: float, robot_object_spacing: float) -> np.ndarray:
    """Every spot an object may take: (2i, 2j) for integers i, j in
    [-activity_range/2, activity_range/2), outside ``robot_object_spacing`` of the
    origin; float64 array (N, 2), metres."""
    low, high = math.ceil(-activity_range / 2), math.ceil(activity_range / 2)
    ks = np.arange(low, high, dtype=np.float64) * 2.0
    xs, ys = np.meshgrid(ks, ks, indexing="ij")
    spots = np.stack([xs.ravel(), ys.ravel()], axis=1)
    return spots[spots[:, 0] ** 2 + spots[:, 1] ** 2 >= robot_object_spacing**2]


class GatherTask:
    """Mixin over a gymnasium v5 MuJoCo robot whose ``qpos[0:2]`` is its torso's world
    (x, y): the objects, the catches, the sensor and the observation of a gather task.

    A mixin over the robot's class, as polyrl's sparse tasks are, and not a
    ``gymnasium.Wrapper``: the gather env is then itself a MuJoCo env, so
    ``env.unwrapped`` is the gather task (gymnasium's env checker, ``set_state``, the
    catalog and ``position_xy``, which reads the robot's torso, all see it as it is),
    and ``gymnasium.make`` takes the robot's own kwargs beside the gather ones.

    Args:
        n_apples: apples placed at reset, an integer >= 0.
        n_bombs: bombs placed at reset, an integer >= 0.
        activity_range: objects lie at (2i, 2j) for integers i, j in
            [-activity_range/2, activity_range/2), metres, > 0.
        robot_object_spacing: no object lies within this distance of the origin, the
            robot's start, metres, >= 0.
        catch_range: an object closer than this to the torso's (x, y) is caught,
            metres, > 0.
        n_bins: sensor bins per object kind, an integer >= 1.
        sensor_range: the sensor's reach, metres, > 0.
        sensor_span: the angle the sensor sees, centred on the heading, radians, in
            (0, 2π].
        **kwargs: passed to the v5 robot (``frame_skip``, ``reset_noise_scale``, ...).

    Raises:
        ValueError: for a value out of its range, naming it, or where the grid has fewer
            free spots than ``n_apples + n_bombs``.
    """

    def __init__(
        self,
        n_apples: int = 8,
        n_bombs: int = 8,
        activity_range: float = 6.0,
        robot_object_spacing: float = 2.0,
        catch_range: float = 1.0,
        n_bins: int = 10,
        sensor_range: float = 6.0,
        sensor_span: float = math.pi,
        **kwargs: Any,
    ) -> None:
        self.n_apples = require_int_at_least("n_apples", n_apples, 0)
        self.n_bombs = require_int_at_least("n_bombs", n_bombs, 0)
        self.activity_range = require_positive("activity_range", activity_range)
        self.robot_object_spacing = require_non_negative(
            "robot_object_spacing", robot_object_spacing
        )
        self.catch_range = require_positive("catch_range", catch_range)
        self.n_bins = require_int_at_least("n_bins", n_bins, 1)
        self.sensor_range = require_positive("sensor_range", sensor_range)
        self.sensor_span = require_in_range(
            "sensor_span", sensor_span, 0.0, 2 * math.pi, low_open=True
        )
        free = len(grid_spots(self.activity_range, self.robot_object_spacing))
        wanted = self.n_apples + self.n_bombs
        if wanted > free:
            raise ValueError(
                f"n_apples + n_bombs = {wanted} objects do not fit: activity_range="
                f"{activity_range!r} with robot_object_spacing={robot_object_spacing!r} "
                f"leaves {free} free spots on the grid; place at most {free} objects or "
                "widen activity_range"
            )
        super().__init__(**kwargs)
        # The v5 robot records its own constructor arguments for pickling and copying;
        # record ours as well, so that a copy is the same gather task.
        gather = dict(
            n_apples=self.n_apples, n_bombs=self.n_bombs, activity_range=self.activity_range,
            robot_object_spacing=self.robot_object_spacing, catch_range=self.catch_range,
            n_bins=self.n_bins, sensor_range=self.sensor_range, sensor_span=self.sensor_span,
        )  # fmt: skip
        EzPickle.__init__(self, **gather, **kwargs)
        robot_space = self.observation_space
        assert isinstance(robot_space, gymnasium.spaces.Box)
        self.robot_observation_dim = int(robot_space.shape[0])
        readings = 2 * self.n_bins
        self.observation_space = gymnasium.spaces.Box(
            low=np.concatenate([robot_space.low, np.zeros(readings)]),
            high=np.concatenate([robot_space.high, np.ones(readings)]),
            dtype=np.float64,
        )
        self._apples = np.empty((0, 2))
        self._bombs = np.empty((0, 2))

    # -- the robot -------------------------------------------------------------------

    def torso_xy(self) -> np.ndarray:
        """The torso's world (x, y), metres: float64 array (2,), a copy of qpos[0:2]."""
        return np.array(self.data.qpos[0:2], dtype=np.float64)

    def heading(self) -> float:
        """The torso's heading in the ground plane, radians from +x, counter-clockwise."""
        raise NotImplementedError

    # -- the objects -----------------------------------------------------------------

    @property
    def apples(self) -> np.ndarray:
        """The apples not caught yet, float64 array (N, 2) of (x, y) in metres, a copy."""
        return self._apples.copy()

    @property
    def bombs(self) -> np.ndarray:
        """The bombs not caught yet, float64 array (N, 2) of (x, y) in metres, a copy."""
        return self._bombs.copy()

    def set_objects(self, apples: Any, bombs: Any) -> None:
        """Put the apples and bombs at the given (x, y) (arrays (N, 2), metres, any N),
        in place of the current ones, until the next reset."""
        self._apples = _points("apples", apples)
        self._bombs = _points("bombs", bombs)

    def _place_objects(self) -> None:
        rng = self.np_random
        low, high = math.ceil(-self.activity_range / 2), math.ceil(self.activity_range / 2)
        spacing2 = self.robot_object_spacing**2
        taken: set[tuple[int, int]] = set()
        placed: list[tuple[int, int]] = []
        # One object at a time, as rllab does: draw x, then y, again while the spot is
        # taken or too near the start (grid_spots, checked at construction, says enough
        # spots are free for this to end).
        while len(placed) < self.n_apples + self.n_bombs:
            x = 2 * int(rng.integers(low, high))
            y = 2 * int(rng.integers(low, high))
            if x * x + y * y < spacing2 or (x, y) in taken:
                continue
            taken.add((x, y))
            placed.append((x, y))
        spots = np.array(placed, dtype=np.float64).reshape(-1, 2)
        self._apples, self._bombs = spots[: self.n_apples], spots[self.n_apples :]

    # -- the sensor ------------------------------------------------------------------

    def sensor_readings(self) -> tuple[np.ndarray, np.ndarray]:
        """The apple and the bomb readings from where the torso is now (see the module
        docstring): two float64 arrays (n_bins,) in [0, 1]."""
        xy, heading = self.torso_xy(), self.heading()
        return self._readings(self._apples, xy, heading), self._readings(self._bombs, xy, heading)

    def _readings(self, objects: np.ndarray, xy: np.ndarray, heading: float) -> np.ndarray:
        out = np.zeros(self.n_bins)
        if len(objects) == 0:
            return out
        delta = objects - xy
        dist = np.hypot(delta[:, 0], delta[:, 1])
        # The angle from the heading, wrapped into [-π, π).
        angle = np.mod(np.arctan2(delta[:, 1], delta[:, 0]) - heading + math.pi, 2 * math.pi)
        angle -= math.pi
        half = self.sensor_span / 2
        seen = (dist <= self.sensor_range) & (np.abs(angle) <= half)
        if not seen.any():
            return out
        bins = np.floor((angle[seen] + half) / (self.sensor_span / self.n_bins)).astype(int)
        bins = np.clip(bins, 0, self.n_bins - 1)  # a = +span/2 lands in the last bin
        np.maximum.at(out, bins, 1.0 - dist[seen] / self.sensor_range)
        return out

    def _observe(self, robot_obs: np.ndarray) -> np.ndarray:
        apples, bombs = self.sensor_readings()
        return np.concatenate([np.asarray(robot_obs, dtype=np.float64), apples, bombs])

    # -- the episode -----------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        robot_obs, info = super().reset(seed=seed, options=options)
        self._place_objects()
        return self._observe(robot_obs), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        robot_obs, inner_reward, terminated, truncated, info = super().step(action)
        xy, reach2 = self.torso_xy(), self.catch_range**2
        caught_apples = _near(self._apples, xy, reach2)
        caught_bombs = _near(self._bombs, xy, reach2)
        self._apples = self._apples[~caught_apples]
        self._bombs = self._bombs[~caught_bombs]
        apples, bombs = int(caught_apples.sum()), int(caught_bombs.sum())
        info = {
            **info,
            "inner_reward": float(inner_reward),
            "apples_caught": apples,
            "bombs_caught": bombs,
            "apples_left": len(self._apples),
            "bombs_left": len(self._bombs),
        }
        reward = float(apples - bombs)
        return self._observe(robot_obs), reward, terminated, truncated, info


def _near(objects: np.ndarray, xy: np.ndarray, reach2: float) -> np.ndarray:
    """Which of ``objects`` (N, 2) lie strictly within sqrt(reach2) of ``xy``: bool (N,)."""
    delta = objects - xy
    return delta[:, 0] ** 2 + delta[:, 1] ** 2 < reach2


def _points(name: str, value: Any) -> np.ndarray:
    points = np.array(value, dtype=np.float64)
    if points.size == 0:
        return np.empty((0, 2))
    if points.ndim != 2 or points.shape[1] != 2 or not np.isfinite(points).all():
        raise ValueError(f"{name} must be a finite array (N, 2) of (x, y), got {value!r}")
    return points


class SwimmerGatherEnv(GatherTask, SwimmerEnv):
    """``polyrl/SwimmerGather-v0``: the gather task with gymnasium's Swimmer-v5.

    The torso (x, y) is qpos[0:2] (Swimmer-v5's slide joints, world axes; its torso body
    sits at the origin and qpos0 is 0) and the heading is qpos[2], the rotation of its
    free body about z: at 0 its head points along +x. Observation (8 + 2·n_bins,).
    """

    def heading(self) -> float:
        return float(self.data.qpos[2])


class AntGatherEnv(GatherTask, AntEnv):
    """``polyrl/AntGather-v0``: the gather task with gymnasium's Ant-v5.

    The torso (x, y) is qpos[0:2] (the free joint's position) and the heading is the yaw
    of the torso's x axis, from its quaternion qpos[3:7] (w, x, y, z). The episode
    ends, as Ant-v5's, when the torso's height leaves [0.2, 1.0] m. Observation
    (105 + 2·n_bins,) with Ant-v5's default observation.
    """

    def heading(self) -> float:
        w, x, y, z = (float(v) for v in self.data.qpos[3:7])
        # The rotated x axis's ground-plane part; w² + x² - y² - z² rather than
        # 1 - 2(y² + z²), so that a quaternion not of unit length (MuJoCo normalizes
        # it) gives the same angle.
        return math.atan2(2.0 * (x * y + w * z), w * w + x * x - y * y - z * z)
