"""Evaluating a loaded policy: N seeded episodes on its task, optionally filmed.

Episode i resets with ``seed + i`` and the policy acts deterministically, so a user's own
loop gives the same returns:

    env = gymnasium.make(policy.env_id, **policy.env_kwargs)  # then policy.wrappers, in order
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        done = False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(policy.act(obs))
            done = terminated or truncated

Episodes end when the env terminates or truncates them: at the env's own time limit, or
at ``max_steps`` where one is given (it replaces the time limit, as
``gymnasium.make(..., max_episode_steps=max_steps)``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import gymnasium
import numpy as np
from tqdm import tqdm

from polyrl.checks import require_int_at_least
from polyrl.envs.making import check_env, make_env
from polyrl.envs.rendering import FRAMES, frame_rate, require_frames, use_offscreen_gl
from polyrl.video import VideoWriter, require_video_encoder, video_file

# Where ``polyrl evaluate`` writes its result, in the run directory.
EVALUATION_FILE = "evaluation.json"
# An evaluation file of 10,000 episodes is some 400 kB; a larger one is not polyrl's.
MAX_RECORD_BYTES = 1 << 20


class ActingPolicy(Protocol):
    """What ``evaluate`` needs of a policy (``polyrl.load`` returns one)."""

    obs_dim: int
    action_dim: int
    action_low: np.ndarray
    action_high: np.ndarray
    env_id: str
    env_kwargs: dict[str, Any]
    wrappers: list[dict[str, Any]]  # polyrl.envs.wrappers, applied in order

    def act(self, obs: Any) -> np.ndarray: ...


@dataclass(frozen=True)
class Evaluation:
    """Returns and lengths of the episodes, in order; episode i reset with seed + i."""

    seed: int
    max_steps: int | None
    returns: tuple[float, ...]  # undiscounted
    lengths: tuple[int, ...]  # env steps
    videos: tuple[Path, ...] = ()  # episode i's mp4, where they were filmed

    @property
    def mean_return(self) -> float:
        return float(np.mean(self.returns))

    @property
    def std_return(self) -> float:
        """Standard deviation of the returns over the episodes (ddof 0)."""
        return float(np.std(self.returns))

    @property
    def mean_length(self) -> float:
        return float(np.mean(self.lengths))

    def to_dict(self) -> dict[str, Any]:
        """The episodes and their statistics (the videos aside), as evaluation.json holds
        them."""
        return {
            "episodes": len(self.returns),
            "seed": self.seed,
            "max_steps": self.max_steps,
            "returns": list(self.returns),
            "lengths": list(self.lengths),
            "mean_return": self.mean_return,
            "std_return": self.std_return,
            "mean_length": self.mean_length,
        }


def last_video(path: Path) -> dict[str, Any] | None:
    """The "video" entry of the evaluation file at ``path``: what the last evaluation that
    filmed wrote, which an evaluation without video keeps. None where the file is missing,
    or is not one polyrl wrote (a JSON object of at most ``MAX_RECORD_BYTES`` whose
    "video" is an object): a file that is not polyrl's is replaced, never trusted."""
    try:
        if path.stat().st_size > MAX_RECORD_BYTES:
            return None
        entry = json.loads(path.read_text(encoding="utf-8")).get("video")
    except (OSError, ValueError, AttributeError):  # missing, unreadable, not an object
        return None
    return entry if isinstance(entry, dict) else None


def check_arguments(episodes: int, seed: int, max_steps: int | None) -> None:
    """Refuse an episode count, seed or step limit ``evaluate`` cannot use."""
    require_int_at_least("episodes", episodes, 1)
    # gymnasium seeds its resets with non-negative integers only.
    require_int_at_least("seed", seed, 0)
    if max_steps is not None:
        require_int_at_least("max_steps", max_steps, 1)


def _make_env(policy: ActingPolicy, max_steps: int | None, render: bool) -> gymnasium.Env:
    """The policy's task, refused unless its spaces are those the policy was trained on."""
    check_env(policy.env_id, policy.env_kwargs, policy.wrappers)
    registered = gymnasium.spec(policy.env_id.rpartition(":")[2])  # module: imported by now
    limit = policy.env_kwargs.get("max_episode_steps", registered.max_episode_steps)
    if max_steps is None and limit is None:
        raise ValueError(
            f"env {policy.env_id!r} has no time limit of its own; give max_steps "
            "(--max-steps) so that episodes end"
        )
    kwargs: dict[str, Any] = dict(policy.env_kwargs)
    if max_steps is not None:
        kwargs["max_episode_steps"] = max_steps
    if render:
        kwargs["render_mode"] = FRAMES
    env = make_env(policy.env_id, kwargs, policy.wrappers)  # as trained
    if render:
        require_frames(env, policy.env_id)
    obs_dim = int(np.prod(env.observation_space.shape))
    action_space = env.action_space
    action_dim = int(np.prod(action_space.shape))
    problem = None
    if obs_dim != policy.obs_dim or action_dim != policy.action_dim:
        problem = (
            f"the policy takes {policy.obs_dim}-dim observations and gives {policy.action_dim}"
            f"-dim actions, but env {policy.env_id!r} has {obs_dim}-dim observations and "
            f"{action_dim}-dim actions"
        )
    elif not (
        np.array_equal(np.ravel(action_space.low).astype(np.float32), policy.action_low)
        and np.array_equal(np.ravel(action_space.high).astype(np.float32), policy.action_high)
    ):
        problem = (
            f"the policy acts in the box [{policy.action_low}, {policy.action_high}], but env "
            f"{policy.env_id!r} has [{np.ravel(action_space.low)}, {np.ravel(action_space.high)}]"
        )
    if problem is not None:
        env.close()
        raise ValueError(f"{problem}; was the policy file edited or made for another task?")
    return env


def evaluate(
    policy: ActingPolicy,
    *,
    episodes: int,
    seed: int = 0,
    max_steps: int | None = None,
    video_dir: str | Path | None = None,
    video_prefix: str = "policy",
    progress: bool = False,
) -> Evaluation:
    """Run ``episodes`` episodes of ``policy.act`` on ``gymnasium.make(policy.env_id,
    **policy.env_kwargs)``.

    Args:
        policy: a loaded policy (``polyrl.load``).
        episodes: N >= 1.
        seed: episode i resets with ``seed + i``; >= 0.
        max_steps: steps per episode at most, >= 1, replacing the env's own time limit;
            None keeps the env's limit.
        video_dir: where to write one mp4 per episode, ``{video_prefix}-episode-{i}.mp4``
            (render_mode "rgb_array": a frame at the reset and one after each step, each
            file written atomically as it is rendered, ``polyrl.video``); None records
            nothing. MuJoCo tasks render offscreen, with EGL where no display is present
            and MUJOCO_GL is unset (``polyrl.envs.rendering.use_offscreen_gl``).
        video_prefix: the start of the video files' names.
        progress: draw a progress bar of the env steps on stderr (frames, when filming).

    Raises:
        ValueError: on bad arguments, a missing video encoder (with video), or an env
            whose spaces differ from the policy's; nothing is written then.
    """
    check_arguments(episodes, seed, max_steps)
    if video_dir is not None:
        require_video_encoder()
        use_offscreen_gl()
    env = _make_env(policy, max_steps, render=video_dir is not None)
    limit = env.spec.max_episode_steps if env.spec is not None else None
    bar = tqdm(
        total=None if limit is None else episodes * limit,
        unit="frame" if video_dir is not None else "step",
        desc=f"{policy.env_id} episode 1/{episodes}",
        disable=not progress,
        dynamic_ncols=True,
    )
    returns: list[float] = []
    lengths: list[int] = []
    videos: list[Path] = []
    try:
        for i in range(episodes):
            if video_dir is None:
                total, steps = _episode(policy, env, seed + i, None, bar)
            else:
                path = Path(video_dir) / f"{video_prefix}-episode-{i}.mp4"
                with video_file(path, frame_rate(env)) as video:
                    total, steps = _episode(policy, env, seed + i, video, bar)
                videos.append(path)
            returns.append(total)
            lengths.append(steps)
            if limit is not None:  # the episodes left, at their longest
                bar.total = bar.n + (episodes - i - 1) * limit
            bar.set_description(f"{policy.env_id} episode {min(i + 2, episodes)}/{episodes}")
            bar.set_postfix(last_return=f"{total:.4g}")
    finally:
        bar.close()
        env.close()
    return Evaluation(seed, max_steps, tuple(returns), tuple(lengths), tuple(videos))


def _episode(
    policy: ActingPolicy, env: gymnasium.Env, seed: int, video: VideoWriter | None, bar: tqdm
) -> tuple[float, int]:
    """One episode reset with ``seed``: its return and its length in env steps; each frame
    to ``video`` where one is given (a frame at the reset, one after each step)."""
    obs, _ = env.reset(seed=seed)
    if video is not None:
        video.write(env.render())
    total, steps, done = 0.0, 0, False
    while not done:
        action = policy.act(np.ravel(obs)).reshape(env.action_space.shape)
        obs, reward, terminated, truncated, _ = env.step(action)
        if video is not None:
            video.write(env.render())
        total += float(reward)
        steps += 1
        done = terminated or truncated
        bar.update()
    return total, steps
