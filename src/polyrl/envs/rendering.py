"""Tasks that render their frames offscreen, for videos.

``make_filmed_env`` is ``make_env`` with ``render_mode="rgb_array"``: the same
construction, seeding and dynamics (a MuJoCo task's step never reads its render mode
unless it is "human"), and frames (H, W, 3) uint8 from ``env.render()``. MuJoCo's default
OpenGL backend (GLFW) needs a display; ``use_offscreen_gl`` picks EGL where there is none
and MUJOCO_GL is unset, before the first frame. Without a GPU, EGL renders through Mesa's
llvmpipe, in software: some 240 ms of CPU a 480x480 Hopper frame, 5-7 frames/s on a
shared 2-core machine (docs/benchmarks.md), which is what filming costs there.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from polyrl.envs.making import make_env
from polyrl.envs.wrappers import Wrapper

FRAMES = "rgb_array"
# Playback speed of a task that does not state its own (gymnasium's metadata "render_fps").
DEFAULT_FPS = 30


def use_offscreen_gl() -> None:
    """Set MUJOCO_GL=egl unless MUJOCO_GL is set or a display is present (for the whole
    process: MuJoCo reads it when its first renderer is made)."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ.setdefault("MUJOCO_GL", "egl")


def make_filmed_env(
    env_id: str,
    env_kwargs: Mapping[str, Any] | None = None,
    wrappers: Sequence[Wrapper] = (),
) -> gym.Env:
    """``make_env(env_id, env_kwargs, wrappers)`` rendering frames, refused (ValueError)
    where the env cannot render them."""
    use_offscreen_gl()
    env = make_env(env_id, {**(env_kwargs or {}), "render_mode": FRAMES}, wrappers)
    require_frames(env, env_id)
    return env


def require_frames(env: gym.Env, env_id: str) -> None:
    """Refuse (ValueError, closing ``env``) an env that does not render rgb_array frames:
    a reset and a frame are tried, so that a renderer that cannot start (a missing
    pygame, no OpenGL) is refused before a run writes anything. Every episode starts
    with a seeded reset, so the reset tried here changes no episode."""
    modes = env.metadata.get("render_modes", [])
    problem = None
    if env.render_mode != FRAMES or FRAMES not in modes:
        problem = f"it renders {', '.join(modes) or 'nothing'}, not {FRAMES} frames"
    else:
        try:
            env.reset(seed=0)
            frame = env.render()
        except Exception as err:  # the env's or its renderer's own code: said in one line
            problem = f"rendering a frame failed, {type(err).__name__}: {err}"
        else:
            shape = getattr(frame, "shape", None)
            if getattr(frame, "dtype", None) != np.uint8 or len(shape or ()) != 3:
                problem = f"its render() gave {type(frame).__name__} {shape}, not (H, W, 3) uint8"
    if problem is not None:
        env.close()
        raise ValueError(f"env {env_id!r} cannot be filmed: {problem}")


def frame_rate(env: gym.Env) -> float:
    """Frames per second at which ``env``'s frames play at its own speed: its
    ``render_fps`` (a MuJoCo task's 1 / dt), else ``DEFAULT_FPS``."""
    return env.metadata.get("render_fps") or DEFAULT_FPS
