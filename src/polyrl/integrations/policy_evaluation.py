"""Evaluating a loaded policy: N seeded episodes on its task, optionally filmed.

Episode i resets with ``seed + i`` and the policy acts deterministically, so a user's own
loop gives the same returns:

    env = gymnasium.make(policy.env_id, **policy.env_kwargs)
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

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import gymnasium
import numpy as np

from polyrl.checks import require_int_at_least
from polyrl.envs.making import check_env

# Where ``polyrl evaluate`` writes its result, in the run directory.
EVALUATION_FILE = "evaluation.json"

VIDEO_EXTRA_HINT = 'pip install "polyrl[video]"'


class ActingPolicy(Protocol):
    """What ``evaluate`` needs of a policy (``polyrl.load`` returns one)."""

    obs_dim: int
    action_dim: int
    action_low: np.ndarray
    action_high: np.ndarray
    env_id: str
    env_kwargs: dict[str, Any]

    def act(self, obs: Any) -> np.ndarray: ...


@dataclass(frozen=True)
class Evaluation:
    """Returns and lengths of the episodes, in order; episode i reset with seed + i."""

    seed: int
    max_steps: int | None
    returns: tuple[float, ...]  # undiscounted
    lengths: tuple[int, ...]  # env steps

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


def require_moviepy() -> None:
    """Refuse video recording where moviepy, which gymnasium's RecordVideo needs, is
    missing; checked before anything is made or written."""
    try:
        import moviepy  # noqa: F401
    except ImportError:
        raise ValueError(
            f"recording video needs moviepy, which is not installed: {VIDEO_EXTRA_HINT}"
        ) from None


def check_arguments(episodes: int, seed: int, max_steps: int | None) -> None:
    """Refuse an episode count, seed or step limit ``evaluate`` cannot use."""
    require_int_at_least("episodes", episodes, 1)
    # gymnasium seeds its resets with non-negative integers only.
    require_int_at_least("seed", seed, 0)
    if max_steps is not None:
        require_int_at_least("max_steps", max_steps, 1)


def _make_env(policy: ActingPolicy, max_steps: int | None, render: bool) -> gymnasium.Env:
    """The policy's task, refused unless its spaces are those the policy was trained on."""
    check_env(policy.env_id, policy.env_kwargs)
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
        kwargs["render_mode"] = "rgb_array"
    env = gymnasium.make(policy.env_id, **kwargs)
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
            (gymnasium's RecordVideo, render_mode "rgb_array"); None records nothing.
            MuJoCo tasks render offscreen with MUJOCO_GL=egl or osmesa.
        video_prefix: the start of the video files' names.

    Raises:
        ValueError: on bad arguments, a missing moviepy (with video), or an env whose
            spaces differ from the policy's; nothing is written then.
    """
    check_arguments(episodes, seed, max_steps)
    if video_dir is not None:
        require_moviepy()
    env = _make_env(policy, max_steps, render=video_dir is not None)
    if video_dir is not None:
        env = gymnasium.wrappers.RecordVideo(
            env, str(video_dir), episode_trigger=lambda _: True, name_prefix=video_prefix
        )
    returns: list[float] = []
    lengths: list[int] = []
    try:
        for i in range(episodes):
            obs, _ = env.reset(seed=seed + i)
            total, steps, done = 0.0, 0, False
            while not done:
                action = policy.act(np.ravel(obs)).reshape(env.action_space.shape)
                obs, reward, terminated, truncated, _ = env.step(action)
                total += float(reward)
                steps += 1
                done = terminated or truncated
            returns.append(total)
            lengths.append(steps)
    finally:
        # RecordVideo writes the last episode's file on close.
        env.close()
    return Evaluation(
        seed=seed, max_steps=max_steps, returns=tuple(returns), lengths=tuple(lengths)
    )
