"""random_steps: uniform random actions first, by default as each learner's reference."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env

from polyrl.integrations.sb3_models import DDPGRandomStart
from polyrl.settings import LoopConfig
from polyrl.training.jax_run import restore_run
from polyrl.training.seeding import Streams


@pytest.mark.parametrize(
    ("agent", "explorer", "expected"),
    [
        ("ddpg", "gaussian", 0),  # DDPG acts with its noisy actor from the start
        ("td3", "gaussian", 25_000),  # sfujim/TD3: start_timesteps = 25e3
        ("sac", "none", 10_000),  # start_steps = 10k
        ("sb3-td3", "gaussian", 25_000),  # an SB3 learner takes its twin's reference
        ("td3", "polyrl", 0),  # Algorithm 1 has an exploration phase instead
        ("sac", "warmup", 0),  # the warm-up strategy replaces the uniform warm-up
    ],
)
def test_the_default_is_the_learners_reference(agent, explorer, expected):
    assert LoopConfig(agent=agent, explorer=explorer).random_steps == expected


def test_a_given_value_overrides_the_reference():
    assert LoopConfig(agent="td3", explorer="gaussian", random_steps=7).random_steps == 7
    assert LoopConfig(agent="td3", explorer="gaussian", random_steps=0).random_steps == 0


def test_random_steps_are_refused_where_they_cannot_apply():
    with pytest.raises(ValueError, match="random_steps must be 0 for algorithm polyrl-ddpg"):
        LoopConfig(explorer="polyrl", random_steps=100)
    with pytest.raises(ValueError, match="random_steps must be an integer >= 0"):
        LoopConfig(explorer="gaussian", random_steps=-1)


def test_the_first_steps_are_uniform_draws_of_their_own_stream_in_jax_and_in_sb3(
    tmp_path, tiny_run
):
    seed, random_steps = 4, 200
    tiny_run(
        tmp_path / "jax", agent="td3", explorer="gaussian", seed=seed, steps=300,
        random_steps=random_steps, train_every=50, buffer_size=1000, eval_every=300,
    )  # fmt: skip
    # The checkpoint holds the replay buffer.
    replay = restore_run(tmp_path / "jax").loop.replay
    actions = np.asarray(replay.data.action)[:300, 0]
    draws = Streams(seed).generator("random_actions").uniform(-2.0, 2.0, size=(300, 1))[:, 0]
    np.testing.assert_array_equal(actions[:random_steps], draws[:random_steps].astype(np.float32))
    # Then TD3's actor plus noise acts: not the stream's next draws.
    assert not np.allclose(actions[random_steps:], draws[random_steps:], atol=1e-3)

    # SB3 draws its first actions from the same stream: the same actions, in SB3's units.
    model = DDPGRandomStart(
        "MlpPolicy", make_vec_env("Pendulum-v1", n_envs=1, seed=0), learning_starts=100,
        batch_size=32, policy_kwargs={"net_arch": [16, 16]}, seed=0, device="cpu",
        random_steps=random_steps, random_rng=Streams(seed).generator("random_actions"),
    )  # fmt: skip
    model.learn(total_timesteps=300)
    stored = model.replay_buffer.actions[:300, 0, 0] * 2.0  # [-1, 1] back to [-2, 2]
    # SB3 scales to [-1, 1] in float32: equal to its rounding.
    np.testing.assert_allclose(stored[:random_steps], actions[:random_steps], atol=1e-6)
    assert not np.allclose(stored[random_steps:], draws[random_steps:], atol=1e-3)
