"""Train DDPG with PolyRL's chain on Pendulum, then load the trained policy without its
training code and run it for one episode.

    python examples/train_and_load.py --steps 20000 --out runs/pendulum-polyrl
"""

from __future__ import annotations

import argparse

import gymnasium

import polyrl


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="env steps to train")
    parser.add_argument("--out", default="runs/pendulum-polyrl", help="the run directory")
    args = parser.parse_args()

    run = polyrl.train(
        "Pendulum-v1", out=args.out, preset="fast", explorer="polyrl", agent="ddpg",
        steps=args.steps, learning_starts=min(1000, args.steps // 2), seed=0, force=True,
    )  # fmt: skip
    print(f"trained {run.env_step} env steps; last evaluation return {run.last_eval:.1f}")

    policy = polyrl.load(args.out)  # the final policy: a .json and a .msgpack, no pickle
    env = gymnasium.make(policy.env_id, **policy.env_kwargs)
    obs, _ = env.reset(seed=1)
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(policy.act(obs))
        total, done = total + float(reward), terminated or truncated
    env.close()
    print(f"one episode of the loaded policy: return {total:.1f}")


if __name__ == "__main__":
    main()
