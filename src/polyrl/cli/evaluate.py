"""Evaluate a trained policy: N seeded episodes on its task, optionally filmed.

RUN is a run directory (its policy-final, or policy-best with --policy best; an SB3 run's
model.zip) or a policy file (.json, .msgpack or their stem). The task is the one the
policy was trained on, gymnasium.make(env_id, **env_kwargs) from its JSON, wrapped by its
wrappers in order. Episode i
of N resets with seed S + i (--seed S): a loop of your own that resets episode i with
env.reset(seed=S + i) and steps the env with policy.act(obs), where policy =
polyrl.load(RUN), until it terminates or truncates, gives the same returns. Prints the
mean ± std return and the mean episode length, and writes evaluation.json into the run
directory (beside the policy file, for a file): this evaluation, and under "video" the
videos of the last evaluation that filmed (its folder, files, policy, seed and episodes),
which an evaluation without --video keeps. --video DIR writes one mp4 per episode, a frame
at the reset and one per step (needs imageio-ffmpeg: pip install "polyrl[video]"); MuJoCo
tasks render offscreen, with MUJOCO_GL=egl unless MUJOCO_GL is set or a display is
present. Without a GPU, EGL renders in software: some 240 ms of CPU a 480x480 Hopper
frame, 5-7 frames/s on a shared 2-core machine, nearly all of what filming costs. A
progress bar on stderr counts the steps (frames, with --video) and their rate.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from polyrl import atomic


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("run", type=Path, metavar="RUN", help="run directory or policy file")
    p.add_argument("--episodes", type=int, default=10, metavar="N", help="episodes, >= 1")
    p.add_argument(
        "--seed", type=int, default=0, metavar="S", help="episode i resets with seed S + i, S >= 0"
    )
    p.add_argument(
        "--policy",
        choices=("final", "best"),
        default="final",
        help="a run's policy at the end of training, or at its best evaluation",
    )
    p.add_argument(
        "--max-steps",
        type=int,
        default=None,
        help="steps per episode at most, replacing the env's time limit (None: the env's own)",
    )
    p.add_argument(
        "--video",
        type=Path,
        default=None,
        metavar="DIR",
        help="write one mp4 per episode here (None: no video)",
    )
    p.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    # Imported here so that `polyrl --help` and the other commands stay light.
    from polyrl.integrations.loading import load
    from polyrl.integrations.policy_evaluation import (
        EVALUATION_FILE,
        check_arguments,
        evaluate,
        last_video,
    )
    from polyrl.video import require_video_encoder

    # Every argument is checked before the policy (JAX, maybe torch) is loaded.
    check_arguments(args.episodes, args.seed, args.max_steps)
    if args.video is not None:
        require_video_encoder()
    policy = load(args.run, policy=args.policy)
    print(
        f"polyrl evaluate: {policy.path} ({policy.learner}) on {policy.env_id}, "
        f"{args.episodes} episodes, seeds {args.seed}..{args.seed + args.episodes - 1}"
    )
    result = evaluate(
        policy,
        episodes=args.episodes,
        seed=args.seed,
        max_steps=args.max_steps,
        video_dir=args.video,
        video_prefix=Path(policy.path).stem,
        progress=args.progress,
    )
    print(
        f"return {result.mean_return:.6g} ± {result.std_return:.6g} (mean ± std over "
        f"{args.episodes} episodes), episode length {result.mean_length:.6g} (mean)"
    )
    out = (args.run if args.run.is_dir() else args.run.parent) / EVALUATION_FILE
    video = last_video(out)
    if result.videos:
        video = {
            "dir": str(args.video),
            "files": [p.name for p in result.videos],
            "policy": str(policy.path),
            "seed": args.seed,
            "episodes": args.episodes,
            "max_steps": args.max_steps,
        }
    atomic.write_json(
        out,
        {
            "policy": str(policy.path),
            "learner": policy.learner,
            "env_id": policy.env_id,
            "env_kwargs": policy.env_kwargs,
            **({"wrappers": policy.wrappers} if policy.wrappers else {}),
            "video": video,
            **result.to_dict(),
        },
    )
    print(f"wrote {out}" + ("" if args.video is None else f"; videos in {args.video}"))
    return 0
