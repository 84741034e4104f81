"""Frames per second of ``polyrl evaluate --video`` against a plain render loop and
against encoding alone, on Hopper-v5 at its default 480x480 frames.

    python benchmarks/video_speed.py [--episodes 2] [--repeats 2]

Times, in the same process, on the same policy and episodes (an untrained TD3 actor,
episode i reset with seed i; its Hopper falls after some 110-130 steps):

- the plain loop a user would write, the baseline: ``gymnasium.make("Hopper-v5",
  render_mode="rgb_array")``, then ``env.step(policy.act(obs))`` and ``env.render()``
  each step, a frame at each reset too;
- ``polyrl.integrations.policy_evaluation.evaluate(..., video_dir=...)``, the path of
  ``polyrl evaluate --video``: the same frames, each written to its episode's mp4;
- encoding alone: the plain loop's frames, held in memory, through ``polyrl.video``
  (left out where the polyrl imported has no ``polyrl.video``, as before it had one);

and prints each one's frames per second of wall time and its CPU milliseconds per frame
(this process's threads and its finished children, ffmpeg: what load from other work on
a shared machine changes least), each with its ratio to the baseline, best of
``--repeats`` rounds taken in turn, with the load average before each round. MuJoCo
renders through EGL (MUJOCO_GL=egl unless set): without a GPU, Mesa's llvmpipe, in
software.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before MuJoCo makes its first renderer

import gymnasium
import jax
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import polyrl
from _machine import describe
from polyrl.agents import AgentSpec, config_for, get_learner
from polyrl.agents.policy_file import save_policy
from polyrl.integrations.policy_evaluation import evaluate

ENV = "Hopper-v5"


def untrained_policy(folder: Path):
    """A TD3 actor at its initial weights, saved as a run's policy and loaded back."""
    env = gymnasium.make(ENV)
    spec = AgentSpec.from_spaces(env.observation_space, env.action_space)
    state = get_learner("td3").init(jax.random.PRNGKey(0), spec, config_for("td3"))
    save_policy(folder, "policy-final", state, env_id=ENV, env_kwargs={})
    env.close()
    return polyrl.load(folder / "policy-final.json")


def cpu_seconds() -> float:
    """CPU time of this process (all its threads: llvmpipe renders on several) and of its
    finished children (ffmpeg), in seconds."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


class Timing:
    """Frames and the wall and CPU seconds they took."""

    def __init__(self) -> None:
        self.frames, self.wall, self.cpu = 0, time.perf_counter(), cpu_seconds()

    def stop(self, frames: int) -> Timing:
        self.frames = frames
        self.wall, self.cpu = time.perf_counter() - self.wall, cpu_seconds() - self.cpu
        return self


def plain_loop(policy, episodes: int) -> tuple[Timing, list[np.ndarray]]:
    """The user's own loop, and the frames of its first episode; the env's making and its
    renderer's start (an EGL context) are timed too, as evaluate's are."""
    timing = Timing()
    env = gymnasium.make(ENV, render_mode="rgb_array")
    frames, first = 0, []
    for i in range(episodes):
        obs, _ = env.reset(seed=i)
        frame, frames, done = env.render(), frames + 1, False
        if i == 0:
            first.append(frame)
        while not done:
            obs, _, terminated, truncated, _ = env.step(policy.act(obs))
            frame, frames, done = env.render(), frames + 1, terminated or truncated
            if i == 0:
                first.append(frame)
    env.close()
    return timing.stop(frames), first


def evaluate_path(policy, episodes: int) -> Timing:
    """``polyrl evaluate --video``'s path, the env's making and its renderer's start
    included (a command pays them once)."""
    with tempfile.TemporaryDirectory() as folder:
        timing = Timing()
        result = evaluate(policy, episodes=episodes, video_dir=folder)
        return timing.stop(sum(result.lengths) + episodes)


def encoding(frames: list[np.ndarray], fps: float) -> Timing | None:
    """``polyrl.video`` encoding ``frames`` (None where polyrl has no polyrl.video)."""
    try:
        from polyrl.video import video_file
    except ImportError:
        return None
    with tempfile.TemporaryDirectory() as folder:
        timing = Timing()
        with video_file(Path(folder) / "episode.mp4", fps) as video:
            for frame in frames:
                video.write(frame)
        return timing.stop(len(frames))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=2, help="episodes per timing")
    parser.add_argument("--repeats", type=int, default=3, help="rounds; the best kept")
    args = parser.parse_args()
    print(describe(("polyrl", "gymnasium", "mujoco", "imageio-ffmpeg")))
    print(f"MUJOCO_GL={os.environ['MUJOCO_GL']}, {args.episodes} episodes per timing")
    with tempfile.TemporaryDirectory() as folder:
        policy = untrained_policy(Path(folder))
    fps = gymnasium.make(ENV).metadata["render_fps"]
    evaluate(policy, episodes=1, max_steps=2)  # jit compilation, outside the timings
    timings: dict[str, list[Timing]] = {}
    for round_ in range(args.repeats):  # in turn, so that load on the machine hits all
        print(f"round {round_ + 1}: load average {os.getloadavg()[0]:.2f}")
        plain, frames = plain_loop(policy, args.episodes)
        cases = {
            "plain render loop (baseline)": plain,
            "polyrl evaluate --video": evaluate_path(policy, args.episodes),
            "encoding alone (polyrl.video)": encoding(frames, fps),
        }
        for name, timing in cases.items():
            if timing is not None:
                timings.setdefault(name, []).append(timing)
    # The best of the rounds: the one least slowed by other work on the machine.
    wall = {name: max(t.frames / t.wall for t in ts) for name, ts in timings.items()}
    cpu = {name: min(1000 * t.cpu / t.frames for t in ts) for name, ts in timings.items()}
    base = "plain render loop (baseline)"
    print(f"{'case':<31} {'frames/s':>9} {'x base':>7} {'CPU ms/frame':>13} {'x base':>7}")
    for name in timings:
        print(
            f"{name:<31} {wall[name]:>9.2f} {wall[name] / wall[base]:>7.2f} "
            f"{cpu[name]:>13.1f} {cpu[name] / cpu[base]:>7.2f}"
        )


if __name__ == "__main__":
    main()
