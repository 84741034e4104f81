"""PolyRL's chain as the action noise of a Stable-Baselines3 learner you already use.

    python examples/sb3_drop_in.py --steps 20000

``action_noise_for`` reads the action dimension and the number of envs from SB3's vector
env, one chain per env; the noise is a chain in the unit box, scaled to the action box.
"""

from __future__ import annotations

import argparse

import numpy as np
from stable_baselines3 import TD3
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from polyrl.integrations.sb3 import action_noise_for


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="env steps to train")
    args = parser.parse_args()

    env = make_vec_env("Pendulum-v1", n_envs=1, seed=0)
    noise = action_noise_for(env, seed=0)  # explorer="polyrl"; "ou", "pink", ... also
    model = TD3(
        "MlpPolicy", env, action_noise=noise, learning_starts=min(1000, args.steps // 2),
        policy_kwargs={"net_arch": [64, 64]}, seed=0, verbose=0,
    )  # fmt: skip
    model.learn(total_timesteps=args.steps)
    mean, std = evaluate_policy(model, env, n_eval_episodes=3)
    print(f"TD3 with PolyRL action noise, {args.steps} steps: return {mean:.1f} ± {std:.1f}")
    assert np.isfinite(mean)


if __name__ == "__main__":
    main()
