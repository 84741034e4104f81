"""The paper preset runs the paper's chain: its θ̄ rule, and an invalid action ends the
episode (Algorithm 1, lines 14-16)."""

from __future__ import annotations

from dataclasses import asdict

import gymnasium as gym
import numpy as np
import pytest

from polyrl.cli.main import main
from polyrl.explore import make_explorer
from polyrl.settings import get_preset, resolve_config
from polyrl.training.rollout import EnvRunner, TransitionBlock
from polyrl.training.run_dir import RunDirectory

PENDULUM_TIME_LIMIT = 200  # Pendulum-v1 never terminates; it truncates at 200 steps


def test_paper_preset_is_the_papers_chain_and_polyrl_preset_corrects_it():
    paper = resolve_config(get_preset("paper"), {"loop": {"explorer": "polyrl"}}).explorer
    corrected = resolve_config(get_preset("polyrl"), {"loop": {"explorer": "polyrl"}}).explorer
    fast = resolve_config(get_preset("fast"), {"loop": {"explorer": "polyrl"}}).explorer
    assert (paper.calibrate, paper.boundary) == (False, "restart")
    assert (corrected.calibrate, corrected.boundary) == (True, "reflect")
    assert (fast.calibrate, fast.boundary) == (True, "reflect")
    # The paper's Lp and b0 in both; σ of the bond angle, on which the paper is silent, is
    # the authors' code's 0.1 rad in paper and polyrl's 0.05 rad in polyrl and fast.
    assert (paper.angle_std, corrected.angle_std, fast.angle_std) == (0.1, 0.05, 0.05)
    chains = [
        {k: v for k, v in asdict(c).items() if k not in ("calibrate", "boundary", "angle_std")}
        for c in (paper, corrected, fast)
    ]
    assert chains[0] == chains[1] == chains[2]
    assert (paper.persistence_length, paper.step_size) == (0.08, 0.0004)


def test_an_invalid_action_ends_the_episode_before_it_is_applied():
    env = gym.make("Pendulum-v1")
    runner = EnvRunner(env, np.random.default_rng(0))
    # Steps of 0.3 in [-2, 2]: the chain leaves the box within a few dozen steps.
    chain = make_explorer(
        "polyrl", low=-2.0, high=2.0, dim=1, seed=1, step_size=0.3, persistence_length=3.0,
        boundary="restart", calibrate=False,
    )  # fmt: skip
    chain.reset()
    block = TransitionBlock(150, 3, 1, dtype=np.float64)
    restarted = [runner.act_and_step(chain, np.zeros(1), block).restarted for _ in range(150)]
    walls = np.flatnonzero(restarted)
    assert walls.size >= 2 and runner.invalid_actions == walls.size
    # No stored action ever left the box: the invalid one was never applied.
    assert np.all(np.abs(block.action[:150]) <= 2.0)
    # Each wall hit ended an episode (no time limit within 150 steps) ...
    assert runner.episodes == walls.size and len(runner.finished) == walls.size
    for t in walls:
        # ... whose last stored transition stays non-terminal (bootstrapped from) ...
        assert block.terminated[t - 1] == 0.0
        # ... and the step taken is the new episode's first, from a fresh reset: its
        # state is not where the last step left the env.
        assert not np.allclose(block.obs[t], block.next_obs[t - 1])
        # The chain restarted: a jump to a new A_0, not a bond of 0.3.
        assert not np.isclose(abs(block.action[t, 0] - block.action[t - 1, 0]), 0.3)
    inside = np.setdiff1d(np.arange(1, 150), walls)
    np.testing.assert_allclose(block.obs[inside], block.next_obs[inside - 1])
    env.close()


def test_paper_run_ends_exploration_episodes_at_walls_and_time_limits(tmp_path, metrics_rows):
    out = tmp_path / "paper"
    args = [
        "train", "--preset", "paper", "--explorer", "polyrl", "--boundary", "restart",
        "--step-size", "0.05", "--env", "Pendulum-v1", "--steps", "2000", "--seed", "2",
        "--exploration-steps", "2000", "--block-size", "500", "--buffer-size", "5000",
        "--exploration-buffer-size", "5000", "--learning-starts", "4999",
        "--record-exploration-every", "1", "--eval-every", "2000", "--eval-episodes", "1",
        "--log-every", "500", "--no-progress", "--out", str(out),
    ]  # fmt: skip
    assert main(args) == 0
    rows = metrics_rows(out)
    assert {r["phase"] for r in rows} == {"explore"}  # the whole run is one exploration phase
    last = rows[-1]
    exploration = RunDirectory(out).read_exploration()
    invalid = exploration["invalid"]
    assert invalid.shape == (2000,) and np.array_equal(exploration["env_step"], np.arange(2000))
    # Count the episode ends the rule implies: a wall hit ends the episode before the step
    # (which starts the next), a time limit after the 200th step of an episode.
    walls = time_limits = length = 0
    for wall in invalid:
        if wall:
            walls += 1
            length = 0
        length += 1
        if length == PENDULUM_TIME_LIMIT:
            time_limits += 1
            length = 0
    assert walls > 0 and time_limits > 0
    assert int(last["episode"]) == walls + time_limits
    assert int(last["invalid_actions"]) == walls
    assert RunDirectory(out).status()["invalid_actions"] == walls


@pytest.mark.parametrize("preset", ["papr", "Paper"])
def test_an_unknown_preset_is_refused_and_nothing_written(tmp_path, capsys, preset):
    out = tmp_path / "never"
    code = main(["train", "--preset", preset, "--env", "Pendulum-v1", "--out", str(out)])
    assert code == 2
    assert "did you mean 'paper'" in capsys.readouterr().err
    assert not out.exists()
