"""sb3-trpo with VIME's bonus (polyrl.integrations.sb3_vime): the bonus reaches TRPO's
rewards and advantages, the transitions end at the true next state, η = 0 is the plain
TRPO run bit for bit, and any other learner is refused before anything is written.

One tiny BNN for the whole file (its jitted functions are built once per process and
shared by every run of these settings, whatever η): Pendulum's 3 observations and 1
action, 8 hidden units, 2 weight samples, 20 Adam steps a batch.
"""

from __future__ import annotations

import dataclasses
import math

import gymnasium
import jax
import numpy as np
import pytest
import torch
from sb3_contrib import TRPO
from stable_baselines3.common.env_util import make_vec_env
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

import polyrl
from polyrl.agents import vime
from polyrl.cli.main import main
from polyrl.integrations.sb3_vime import VimeBonus, jitted_vime
from polyrl.settings.learners import learner_names
from polyrl.training.run_dir import TIMING_COLUMNS, RunDirectory

TINY = {
    "hidden_units": 8, "weight_samples": 2, "updates_per_batch": 20, "min_pool_size": 16,
    "minibatch_size": 8, "pool_size": 5000,
}  # fmt: skip
ETA = 0.5
N_STEPS = 32  # a rollout
EPISODE = 7  # a TimeLimit this short ends episodes inside every rollout
ROLLOUTS = 3


class Transitions(gymnasium.Wrapper):
    """Records what the env itself saw: each step's state, action, next state, reward."""

    def __init__(self, env: gymnasium.Env) -> None:
        super().__init__(env)
        self.rows: list[tuple[np.ndarray, np.ndarray, np.ndarray, float, bool]] = []
        self._obs: np.ndarray | None = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs = np.array(obs)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        end = terminated or truncated
        self.rows.append((self._obs, np.array(action), np.array(obs), float(reward), end))
        self._obs = np.array(obs)
        return obs, reward, terminated, truncated, info


class Watched(VimeBonus):
    """The bonus, with each rollout's buffer copied right after it (before TRPO's step)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.rollouts: list[dict] = []

    def _on_rollout_end(self) -> None:
        super()._on_rollout_end()
        b = self.model.rollout_buffer
        self.rollouts.append(
            {
                "last": self.last,
                "rewards": b.rewards.copy(),
                "values": b.values.copy(),
                "starts": b.episode_starts.copy(),
                "returns": b.returns.copy(),
                "advantages": b.advantages.copy(),
                "last_value": self.locals["values"].numpy().ravel().copy(),
                "last_done": np.asarray(self.locals["dones"], dtype=np.float32).copy(),
                "metrics": self.metrics(),
                "queue": self.queue,
            }
        )


def _trpo(seed: int = 0) -> tuple[TRPO, Transitions]:
    torch.set_num_threads(1)
    recorded: list[Transitions] = []

    def make() -> gymnasium.Env:
        env = Transitions(gymnasium.wrappers.TimeLimit(gymnasium.make("Pendulum-v1"), EPISODE))
        recorded.append(env)
        return env

    env = make_vec_env(make, n_envs=1, seed=seed)
    model = TRPO(
        "MlpPolicy", env, n_steps=N_STEPS, batch_size=N_STEPS, seed=seed, device="cpu",
        policy_kwargs={"net_arch": [8]},
    )  # fmt: skip
    return model, recorded[0]


@pytest.fixture(scope="module")
def watched():
    model, env = _trpo()
    params = vime.VimeParams(eta=ETA, **TINY)
    bonus = Watched(params, 3, 1, jax.random.key(7))
    model.learn(N_STEPS * ROLLOUTS, callback=bonus)
    return bonus, env.rows, params


def _gae(rewards, values, starts, last_value, last_done, gamma, lam):
    """SB3's GAE, written out: advantages and returns (n_steps, n_envs)."""
    adv = np.zeros_like(rewards)
    running = 0.0
    for t in reversed(range(rewards.shape[0])):
        if t == rewards.shape[0] - 1:
            nonterminal, next_value = 1.0 - last_done, last_value
        else:
            nonterminal, next_value = 1.0 - starts[t + 1], values[t + 1]
        delta = rewards[t] + gamma * next_value * nonterminal - values[t]
        running = delta + gamma * lam * nonterminal * running
        adv[t] = running
    return adv, adv + values


def test_the_transitions_end_at_the_true_next_state(watched):
    bonus, rows, _ = watched
    for k, rollout in enumerate(bonus.rollouts):
        env_rows = rows[k * N_STEPS : (k + 1) * N_STEPS]
        last = rollout["last"]
        np.testing.assert_array_equal(last.obs, np.stack([r[0] for r in env_rows]))
        np.testing.assert_array_equal(last.action, np.stack([r[1] for r in env_rows]))
        np.testing.assert_array_equal(last.next_obs, np.stack([r[2] for r in env_rows]))
        ends = np.flatnonzero([r[4] for r in env_rows])
        assert ends.size >= 4  # episodes of 7 steps in a rollout of 32
        for t in ends[ends < N_STEPS - 1]:
            # The terminal observation, not the next episode's first state.
            assert not np.allclose(last.next_obs[t], last.obs[t + 1])
        inside = [t for t in range(N_STEPS - 1) if t not in set(ends)]
        np.testing.assert_array_equal(last.next_obs[inside], last.obs[np.add(inside, 1)])


def test_the_bonus_reaches_the_rewards_and_the_advantages(watched):
    bonus, rows, params = watched
    model = bonus.model
    jitted = jitted_vime(3, 1, params)
    first, *later = bonus.rollouts
    # No bonus on the first batch: the BNN had not trained.
    assert first["last"].state is None and not first["last"].bonus.any()
    np.testing.assert_array_equal(first["rewards"], first["last"].rewards)
    medians = []
    for k, rollout in enumerate(later, start=1):
        last = rollout["last"]
        env_rows = rows[k * N_STEPS : (k + 1) * N_STEPS]
        # The extrinsic rewards, as the env gave them, where SB3 bootstraps nothing (a
        # time limit adds gamma * V(terminal observation) to the last reward).
        ends = np.array([r[4] for r in env_rows])
        extrinsic = np.array([r[3] for r in env_rows], dtype=np.float32)
        np.testing.assert_array_equal(last.rewards[~ends, 0], extrinsic[~ends])
        # The IG recomputed from the env's own record of the transitions, the state the
        # bonus read and its key (the IG's formulas themselves: tests/test_vime.py; the
        # run's compiled function, an eager one costs 15 s here).
        obs, action, next_obs = (np.stack([r[j] for r in env_rows]) for j in range(3))
        ig = np.asarray(jitted.information_gain(last.state, obs, action, next_obs, last.key))
        np.testing.assert_allclose(last.information_gain[:, 0], ig, rtol=1e-4, atol=1e-12)
        medians.append(np.median(ig))
        normalizer = np.mean(medians[-params.queue_length :])
        assert last.normalizer == pytest.approx(normalizer, rel=1e-4)
        expected = last.rewards[:, 0] + ETA * ig / normalizer
        np.testing.assert_allclose(rollout["rewards"][:, 0], expected, rtol=1e-4, atol=1e-5)
        assert np.abs(rollout["rewards"] - last.rewards).max() > 1e-3  # the bonus is there
        assert rollout["metrics"]["bonus_mean"] == pytest.approx(float(last.bonus.mean()))
        # The env's reward of the same rollout, for the report's bonus share.
        assert rollout["metrics"]["reward_mean"] == pytest.approx(float(last.rewards.mean()))
        # Returns and advantages are GAE's of the new rewards, not of the extrinsic ones.
        args = (
            rollout["values"], rollout["starts"], rollout["last_value"], rollout["last_done"],
            model.gamma, model.gae_lambda,
        )  # fmt: skip
        adv, ret = _gae(rollout["rewards"], *args)
        np.testing.assert_allclose(rollout["advantages"], adv, rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(rollout["returns"], ret, rtol=1e-5, atol=1e-5)
        plain, _ = _gae(last.rewards, *args)
        assert np.abs(rollout["advantages"] - plain).max() > 1e-3
    # The BNN trained after every batch (the pool held 16 transitions after the first).
    assert bonus.model_updates == ROLLOUTS * params.updates_per_batch
    assert bonus.pool_filled == ROLLOUTS * N_STEPS
    assert math.isfinite(bonus.metrics()["model_loss"])


def test_eta_zero_trains_the_plain_trpo_run_bit_for_bit():
    # Directly on SB3's TRPO: rollouts 2 and 3 compute their bonus, add 0 and recompute
    # GAE; the BNN trains after each. Not one of TRPO's weights may move by a bit.
    plain, _ = _trpo()
    plain.learn(N_STEPS * ROLLOUTS)
    model, _ = _trpo()
    zero = VimeBonus(vime.VimeParams(eta=0.0, **TINY), 3, 1, jax.random.key(7))
    model.learn(N_STEPS * ROLLOUTS, callback=zero)
    assert zero.model_updates == ROLLOUTS * TINY["updates_per_batch"]
    a, b = plain.policy.state_dict(), model.policy.state_dict()
    assert a.keys() == b.keys()
    assert all(torch.equal(a[k], b[k]) for k in a)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Plain TRPO and TRPO + VIME with η = 0, one seed, two rollouts of SB3's 2048 steps
    (the second with a bonus), through polyrl's own entry."""
    root = tmp_path_factory.mktemp("trpo-vime")
    common = {
        "agent": "sb3-trpo", "preset": "fast", "steps": 2049, "seed": 3, "eval_every": 2048,
        "eval_episodes": 1, "eval_max_steps": 20, "log_every": 1024, "hidden_sizes": (8,),
        "progress": False,
    }  # fmt: skip
    polyrl.train("Pendulum-v1", out=root / "plain", explorer="none", **common)
    polyrl.train("Pendulum-v1", out=root / "vime", explorer="vime", eta=0.0, **TINY, **common)
    return root / "plain", root / "vime"


BONUS_COLUMNS = ("bonus_mean", "bonus_normalizer", "model_loss", "bonus_seconds", "reward_mean")


def test_eta_zero_through_polyrl_train_is_the_plain_run(runs):
    _, zero = runs
    skip = set(TIMING_COLUMNS) | set(BONUS_COLUMNS) | {"model_updates"}
    rows = [
        [{k: v for k, v in r.items() if k not in skip} for r in RunDirectory(d).read_metrics()]
        for d in runs
    ]
    assert rows[0] == rows[1] and len(rows[0]) == 3
    a, b = (TRPO.load(d / "model.zip", device="cpu").policy.state_dict() for d in runs)
    assert all(torch.equal(a[k], b[k]) for k in a)
    config = RunDirectory(zero).read_config()
    assert config["loop"]["explorer"] == "vime"
    assert config["explorer"]["eta"] == 0.0 and config["explorer"]["hidden_units"] == 8
    assert "VIME" in config["exploration"]


def test_metrics_and_tensorboard_have_the_bonus_columns(runs):
    plain, zero = runs
    last = RunDirectory(zero).read_metrics()[-1]
    assert int(last["env_step"]) == 4096
    assert float(last["bonus_mean"]) == 0.0  # η = 0
    assert float(last["bonus_normalizer"]) > 0 and math.isfinite(float(last["model_loss"]))
    assert 0 < float(last["bonus_seconds"]) < 60
    # Two batches, the BNN trained after each (the pool held 2048 > 16 after the first).
    assert int(last["model_updates"]) == 2 * TINY["updates_per_batch"]
    plain_last = RunDirectory(plain).read_metrics()[-1]
    assert all(plain_last[c] == "" for c in BONUS_COLUMNS) and plain_last["model_updates"] == "0"
    events = EventAccumulator(str(zero / "tensorboard"), size_guidance={"scalars": 0})
    events.Reload()
    assert set(BONUS_COLUMNS) | {"model_updates"} <= set(events.Tags()["scalars"])


# VIME runs with sb3-trpo here and with polyrl's own off-policy learners
# (tests/test_vime_off_policy.py); SB3's off-policy learners have no bonus column.
@pytest.mark.parametrize("agent", [a for a in learner_names() if a not in vime.VIME_AGENTS])
def test_vime_with_any_other_learner_is_refused_and_writes_nothing(tmp_path, capsys, agent):
    out = tmp_path / "run"
    argv = ["train", "--agent", agent, "--explorer", "vime", "--env", "Pendulum-v1"]
    assert main([*argv, "--steps", "100", "--out", str(out), "--no-progress"]) == 2
    assert not out.exists()
    err = capsys.readouterr().err
    assert "sb3-trpo's rollouts or of polyrl's own ddpg, td3 and sac" in err
    assert f"not with {agent}" in err


def test_vime_settings_come_from_a_config_file_and_the_command_line(tmp_path, capsys):
    from polyrl.settings import PRESETS
    from polyrl.settings.resolve import resolve_config

    file_values = {"explorer": {"vime": {"eta": 0.25, "pool_size": 2000}}}
    given = {"loop": {"agent": "sb3-trpo", "explorer": "vime", "env": "Pendulum-v1"},
             "explorer": {"hidden_units": 16}}  # fmt: skip
    config = resolve_config(PRESETS["fast"], file_values, given)
    assert isinstance(config.explorer, vime.VimeParams)
    expected = vime.VimeParams(eta=0.25, pool_size=2000, hidden_units=16)
    assert config.explorer == expected
    assert dataclasses.asdict(config.explorer)["min_pool_size"] == 500
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--eta X" in text and "vime: η" in text and "--updates-per-batch N" in text
