"""PolyRLActionNoise inside real Stable-Baselines3 TD3 on Pendulum-v1, and its signature."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from stable_baselines3 import TD3
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.vec_env import DummyVecEnv

from polyrl.integrations.sb3 import PolyRLActionNoise, action_noise_for

STEP = 0.01  # b0 of the chains, in SB3's scaled action units


class _ChainLog(BaseCallback):
    """Records every env's chain position after each step, and the dones."""

    def __init__(self, noise: PolyRLActionNoise) -> None:
        super().__init__()
        self.noise = noise
        self.positions: list[np.ndarray] = []
        self.dones: list[np.ndarray] = []

    def _on_step(self) -> bool:
        self.positions.append(self.noise.explorer.chain.position.copy())
        self.dones.append(np.asarray(self.locals["dones"]).copy())
        return True


# Four envs with their own time limits, so that their episodes end at different steps.
LIMITS = (60, 80, 100, 120)


def test_td3_with_four_envs_trains_and_each_chain_restarts_at_its_own_episode_end():
    env = DummyVecEnv(
        [lambda n=n: gymnasium.make("Pendulum-v1", max_episode_steps=n) for n in LIMITS]
    )
    noise = action_noise_for(env, seed=0, step_size=STEP, persistence_length=0.5)
    assert (noise.n_envs, noise.dim) == (4, 1)  # read from the vector env
    model = TD3(
        "MlpPolicy",
        env,
        action_noise=noise,
        learning_starts=400,
        batch_size=64,
        train_freq=(25, "step"),
        gradient_steps=10,
        policy_kwargs={"net_arch": [32, 32]},
        seed=0,
        device="cpu",
    )
    log = _ChainLog(noise)
    model.learn(total_timesteps=1200, callback=log)  # 300 steps of each env
    assert model.num_timesteps == 1200
    assert model.action_noise is noise  # SB3 did not wrap it in per-env deep copies
    assert model.logger.name_to_value["train/critic_loss"] > 0  # it trained

    positions = np.stack(log.positions)  # (300 vector steps, 4 envs, 1)
    dones = np.stack(log.dones)
    moves = np.abs(np.diff(positions[:, :, 0], axis=0))
    for env_index, length in enumerate(LIMITS):
        ends = np.flatnonzero(dones[:, env_index])
        np.testing.assert_array_equal(ends, np.arange(length - 1, 300, length))
        # Across its own episode end the chain jumps to a new start; elsewhere it moves by
        # at most b0 (its 1-D chain reflects at the walls of [-1, 1]).
        restarts = np.flatnonzero(moves[:, env_index] > STEP + 1e-9)
        assert set(restarts) <= set(ends) and len(restarts) >= len(ends) - 1
        # Every other env's chain walks straight on across this env's episode end.
        others = [k for k in range(4) if k != env_index and not dones[ends, k].any()]
        assert np.all(moves[np.ix_(ends[ends < len(moves)], others)] <= STEP + 1e-9)


def test_the_helper_reads_an_sb3_model_and_a_plain_env():
    env = make_vec_env("Pendulum-v1", n_envs=3, seed=0)
    model = TD3("MlpPolicy", env, seed=0, device="cpu", policy_kwargs={"net_arch": [8]})
    noise = action_noise_for(model, seed=1, explorer="ou")
    assert (noise.n_envs, noise.dim, noise.explorer_name) == (3, 1, "ou")
    assert noise().shape == (3, 1)
    single = action_noise_for(gymnasium.make("MountainCarContinuous-v0"), seed=1)
    assert (single.n_envs, single.dim) == (1, 1) and single().shape == (1,)
    with pytest.raises(ValueError, match="Box action space"):
        action_noise_for(gymnasium.make("CartPole-v1"))
    with pytest.raises(ValueError, match="reads n_envs from the env"):
        action_noise_for(env, n_envs=2)


def test_the_chains_of_different_envs_are_different_and_seeded():
    def draws(seed: int) -> np.ndarray:
        noise = PolyRLActionNoise(2, n_envs=3, seed=seed, step_size=0.05)
        return np.stack([noise() for _ in range(20)])

    a, b = draws(1), draws(1)  # an int seed
    np.testing.assert_array_equal(a, b)
    assert a.shape == (20, 3, 2) and a.dtype == np.float32
    assert not np.allclose(a[:, 0], a[:, 1])
    assert not np.array_equal(a, draws(2))


def test_a_generator_seed_draws_as_its_int_seed_does_and_none_draws_fresh():
    def draws(seed) -> np.ndarray:
        noise = PolyRLActionNoise(2, n_envs=2, seed=seed, explorer="gaussian", sigma=0.3)
        return np.stack([noise() for _ in range(5)])

    np.testing.assert_array_equal(draws(np.random.default_rng(4)), draws(np.random.default_rng(4)))
    assert not np.array_equal(draws(None), draws(None))


def test_single_env_noise_has_sb3_shape_and_is_an_action_noise():
    noise = PolyRLActionNoise(3, seed=0, explorer="ou")
    assert isinstance(noise, ActionNoise)
    assert noise().shape == (3,)
    noise.reset()
    assert "ou" in repr(noise)


def test_a_reset_of_an_env_outside_the_noise_is_refused():
    noise = PolyRLActionNoise(2, n_envs=2, seed=0)
    noise.reset([1])
    with pytest.raises(ValueError, match=r"reset index 2 is outside this noise's 2 env\(s\)"):
        noise.reset([2])  # SB3 with a 3-env vec env, say, at env 2's episode end


def test_the_old_signature_is_refused_with_the_new_call():
    with pytest.raises(TypeError, match=r"PolyRLActionNoise\(3, n_envs=4, seed=rng, \.\.\.\)"):
        PolyRLActionNoise(4, 3, rng=np.random.default_rng(0))
    with pytest.raises(TypeError, match=r"PolyRLActionNoise\(3, seed=rng"):
        PolyRLActionNoise(3, rng=np.random.default_rng(0))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"explorer": "polyrl-2021"}, "cannot be SB3 action noise"),
        ({"explorer": "gsde"}, "cannot be SB3 action noise"),
        ({"explorer": "gausian"}, "did you mean 'gaussian'"),
        ({"scale": 0.0}, "scale must be > 0"),
        ({"seed": -1}, "seed must be an integer >= 0"),
        ({"seed": 1.5}, "seed must be an integer >= 0"),
        ({"n_envs": 0}, "n_envs must be an integer >= 1"),
    ],
)
def test_bad_noise_settings_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        PolyRLActionNoise(1, **{"seed": 0, **kwargs})


def test_the_drop_in_chain_takes_its_time_scale_from_the_tuning_study():
    """At its defaults the chain persists 20 steps with a step of 0.2% of the box's width
    (the suites' tuned b0 = 0.004 at Lp = 0.08 in [-1, 1]); the paper's values walk so
    little in a 200-step episode that the noise is nearly a constant offset."""
    noise = PolyRLActionNoise(2, seed=0)
    assert noise.explorer.params.step_size == pytest.approx(0.004)
    assert noise.explorer.params.persistence_length == pytest.approx(0.08)
    drop_in = np.array([noise() for _ in range(200)])
    paper = PolyRLActionNoise(2, seed=0, persistence_length=0.08, step_size=0.0004)
    walked = np.array([paper() for _ in range(200)])
    # Seeded: these ranges are 0.26-0.34 and 0.03-0.06 per dimension; the bounds leave
    # room on both sides while telling the two time scales apart.
    assert (np.ptp(drop_in, axis=0) > 0.15).all()
    assert (np.ptp(walked, axis=0) < 0.1).all()


def test_the_chain_s_own_terms_scale_with_its_box_and_replace_one_another():
    # The box is [-scale * half_width, scale * half_width] = [-1.5, 1.5]: width 3.
    noise = PolyRLActionNoise(1, seed=0, scale=0.5, half_width=3.0, persistence_steps=10,
                              relative_step=0.01)  # fmt: skip
    assert noise.explorer.params.step_size == pytest.approx(0.03)
    assert noise.explorer.params.persistence_length == pytest.approx(0.3)
    given = PolyRLActionNoise(1, seed=0, step_size=0.01)  # persistence: 20 of its steps
    assert given.explorer.params.persistence_length == pytest.approx(0.2)
    with pytest.raises(ValueError, match="give step_size or relative_step, not both"):
        PolyRLActionNoise(1, seed=0, step_size=0.01, relative_step=0.01)
    with pytest.raises(ValueError, match="persistence_steps must be > 0"):
        PolyRLActionNoise(1, seed=0, persistence_steps=0)
