"""polyrl evaluate: a trained policy's seeded episodes on its task, printed, written to
evaluation.json and filmed; bad input refused with nothing written."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium
import imageio_ffmpeg
import jax
import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

import polyrl
from polyrl.agents import AgentSpec, config_for, get_learner
from polyrl.agents.policy_file import save_policy
from polyrl.cli.main import main
from polyrl.integrations import SB3_MODEL
from polyrl.integrations.policy_evaluation import EVALUATION_FILE
from polyrl.integrations.sb3_models import AGENTS
from polyrl.integrations.sb3_policy import SB3Policy
from polyrl.training.run_dir import RunDirectory

SRC = Path(polyrl.__file__).resolve().parents[1]


def trained_like_state(learner: str, env: gymnasium.Env, seed: int):
    """A learner state for ``env`` whose actor is moved off its initial weights."""
    spec = AgentSpec.from_spaces(env.observation_space, env.action_space)
    state = get_learner(learner).init(jax.random.PRNGKey(0), spec, config_for(learner))
    leaves, tree = jax.tree.flatten(state.actor_params)
    keys = jax.random.split(jax.random.PRNGKey(seed), len(leaves))
    moved = [p + 0.05 * jax.random.normal(k, p.shape) for p, k in zip(leaves, keys, strict=True)]
    return state.replace(actor_params=jax.tree.unflatten(tree, moved))


def make_run(path: Path, env_id: str, *, best: bool = True, env_kwargs=None) -> Path:
    """A run directory as a finished polyrl run leaves it: config.json and its policies."""
    env = gymnasium.make(env_id)
    RunDirectory(path).write_config({"loop": {"env": env_id, "agent": "td3"}})
    kwargs = env_kwargs or {}
    save_policy(
        path, "policy-final", trained_like_state("td3", env, 1), env_id=env_id, env_kwargs=kwargs
    )
    if best:
        save_policy(
            path, "policy-best", trained_like_state("td3", env, 2), env_id=env_id, env_kwargs=kwargs
        )
    env.close()
    return path


def own_loop_returns(policy, episodes: int, seed: int, max_steps: int | None = None):
    """The loop the help text promises reproduces polyrl evaluate's returns."""
    extra = {} if max_steps is None else {"max_episode_steps": max_steps}
    env = gymnasium.make(policy.env_id, **policy.env_kwargs, **extra)
    returns, lengths = [], []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        total, steps, done = 0.0, 0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(policy.act(obs))
            total, steps, done = total + float(reward), steps + 1, terminated or truncated
        returns.append(total)
        lengths.append(steps)
    env.close()
    return returns, lengths


@pytest.fixture
def pendulum_run(tmp_path) -> Path:
    return make_run(tmp_path / "run", "Pendulum-v1")


def read_evaluation(run: Path) -> dict:
    return json.loads((run / EVALUATION_FILE).read_text())


def test_returns_are_those_of_the_users_own_seeded_loop(pendulum_run, capsys):
    assert main(["evaluate", str(pendulum_run), "--episodes", "3", "--seed", "7"]) == 0
    result = read_evaluation(pendulum_run)
    returns, lengths = own_loop_returns(polyrl.load(pendulum_run), 3, seed=7)
    assert result["returns"] == returns and result["lengths"] == lengths
    # The env's own time limit (Pendulum: 200 steps) ends the episodes; seeds 7, 8, 9
    # start them from different states.
    assert lengths == [200, 200, 200] and len(set(returns)) == 3
    assert result["mean_return"] == pytest.approx(np.mean(returns))
    assert result["std_return"] == pytest.approx(np.std(returns))
    assert result["seed"] == 7 and result["episodes"] == 3 and result["env_id"] == "Pendulum-v1"
    assert result["policy"].endswith("policy-final.json")
    out = capsys.readouterr().out
    assert f"return {np.mean(returns):.6g} ± {np.std(returns):.6g}" in out
    assert "episode length 200 (mean)" in out and "seeds 7..9" in out


def test_max_steps_and_policy_best(pendulum_run):
    argv = ["evaluate", str(pendulum_run), "--episodes", "2", "--max-steps", "30"]
    assert main([*argv, "--policy", "best"]) == 0
    best = read_evaluation(pendulum_run)
    assert best["policy"].endswith("policy-best.json") and best["lengths"] == [30, 30]
    best_policy = polyrl.load(pendulum_run, policy="best")
    assert best["returns"] == own_loop_returns(best_policy, 2, seed=0, max_steps=30)[0]
    assert main(argv) == 0
    assert read_evaluation(pendulum_run)["returns"] != best["returns"]


def test_a_policy_file_is_evaluated_and_its_result_written_beside_it(pendulum_run):
    assert main(["evaluate", str(pendulum_run / "policy-best.msgpack"), "--episodes", "1"]) == 0
    assert read_evaluation(pendulum_run)["policy"].endswith("policy-best.json")


def frames(video: Path) -> tuple[int, tuple[int, int]]:
    """The frames an mp4 holds, each decoded, and its (width, height)."""
    reader = imageio_ffmpeg.read_frames(str(video))
    size = tuple(next(reader)["size"])  # the stream's metadata, then its frames
    width, height = size
    decoded = [np.frombuffer(f, np.uint8).reshape(height, width, 3) for f in reader]
    return len(decoded), size


def films_the_episode(video: Path, steps: int, size: tuple[int, int]) -> bool:
    """Whether ``video`` shows an episode of ``steps`` steps at ``size``: a frame at the
    reset and one after each step."""
    return frames(video) == (steps + 1, size)


def test_video_films_each_maze_episode(tmp_path, monkeypatch):
    # Set as evaluate would set it without a display, and restored after the test.
    monkeypatch.setenv("MUJOCO_GL", "egl")
    run = make_run(tmp_path / "maze", "polyrl/Maze2D-v0", best=False)
    videos = tmp_path / "videos"
    argv = ["evaluate", str(run), "--episodes", "2", "--max-steps", "25", "--video", str(videos)]
    assert main(argv) == 0
    assert sorted(p.name for p in videos.iterdir()) == [
        "policy-final-episode-0.mp4",
        "policy-final-episode-1.mp4",
    ]
    env = gymnasium.make("polyrl/Maze2D-v0", render_mode="rgb_array")
    env.reset(seed=0)
    height, width, _ = env.render().shape
    for video in sorted(videos.iterdir()):
        assert films_the_episode(video, 25, (width, height))
    assert read_evaluation(run)["video"] == {
        "dir": str(videos),
        "files": ["policy-final-episode-0.mp4", "policy-final-episode-1.mp4"],
        "policy": str(run / "policy-final.json"),
        "seed": 0,
        "episodes": 2,
        "max_steps": 25,
    }


def test_an_evaluation_without_video_keeps_the_last_filmed_ones_entry(tmp_path, capsys):
    run = make_run(tmp_path / "maze", "polyrl/Maze2D-v0")
    videos = tmp_path / "videos"
    argv = ["evaluate", str(run), "--episodes", "1", "--max-steps", "5", "--no-progress"]
    assert main([*argv, "--video", str(videos)]) == 0
    filmed = read_evaluation(run)
    # Another policy and seed, no video: the file describes this evaluation, and still
    # the videos of the one before, with the policy and seed they show.
    assert main([*argv, "--policy", "best", "--seed", "3"]) == 0
    later = read_evaluation(run)
    assert later["policy"].endswith("policy-best.json") and later["seed"] == 3
    assert later["video"] == filmed["video"]
    assert filmed["video"]["policy"].endswith("policy-final.json")
    assert filmed["video"]["seed"] == 0 and filmed["video"]["files"] == [
        "policy-final-episode-0.mp4"
    ]
    # A file polyrl did not write is replaced, and none of it is kept.
    (run / EVALUATION_FILE).write_text('["not", "an evaluation"]')
    assert main(argv) == 0
    assert read_evaluation(run)["video"] is None
    capsys.readouterr()


def test_progress_counts_the_frames_on_stderr(tmp_path, capsys):
    run = make_run(tmp_path / "maze", "polyrl/Maze2D-v0", best=False)
    argv = ["evaluate", str(run), "--episodes", "2", "--max-steps", "5"]
    assert main([*argv, "--video", str(tmp_path / "videos")]) == 0
    err = capsys.readouterr().err
    assert "polyrl/Maze2D-v0 episode 2/2" in err and "10/10" in err and "frame/s" in err
    assert main([*argv, "--no-progress"]) == 0
    assert capsys.readouterr().err == ""


def test_video_renders_a_mujoco_task_offscreen(tmp_path):
    # Hopper at 64x48 pixels; width and height reach gymnasium.make from the policy's JSON.
    run = make_run(
        tmp_path / "hopper", "Hopper-v5", best=False, env_kwargs={"width": 64, "height": 48}
    )
    videos = tmp_path / "videos"
    # A fresh process with no display and no MUJOCO_GL: evaluate picks EGL itself.
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("MUJOCO_GL", "DISPLAY", "PYOPENGL_PLATFORM")
    }
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")])
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "polyrl.cli.main",
            "evaluate",
            str(run),
            "--episodes",
            "1",
            "--max-steps",
            "10",
            "--video",
            str(videos),
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    length = read_evaluation(run)["lengths"][0]
    assert 1 <= length <= 10
    assert films_the_episode(videos / "policy-final-episode-0.mp4", length, (64, 48))


# Small networks; the off-policy learners train from step 100 on, one update per step.
SB3_TINY = {"learning_starts": 100, "random_steps": 100, "train_every": 1}


@pytest.mark.parametrize(
    ("agent", "hyperparams", "explorer"),
    [
        ("sb3-td3", SB3_TINY, None),
        ("sb3-ddpg", SB3_TINY, "polyrl"),
        # SAC with a polyrl warm-up: the model is saved without the strategy.
        ("sb3-sac", SB3_TINY, "polyrl-2021"),
        ("sb3-trpo", {}, None),  # on-policy: it ends on a whole rollout of 2048 steps
    ],
)
def test_an_sb3_runs_model_is_evaluated_as_sb3_evaluates_it(tmp_path, agent, hyperparams, explorer):
    out = tmp_path / agent
    chosen = {"explorer": explorer} if explorer else {}
    polyrl.train(
        "Pendulum-v1", out=out, agent=agent, preset="fast", steps=150, seed=0, eval_every=150,
        eval_episodes=1, batch_size=32, hidden_sizes=(16, 16), progress=False, **chosen,
        **hyperparams,
    )  # fmt: skip
    assert (out / SB3_MODEL).is_file()
    policy = polyrl.load(out)
    assert isinstance(policy, SB3Policy) and policy.learner == agent
    assert (policy.obs_dim, policy.action_dim, policy.env_id) == (3, 1, "Pendulum-v1")
    assert policy.act(np.zeros(3)).shape == (1,) and policy.act(np.zeros((4, 3))).shape == (4, 1)
    with pytest.raises(ValueError, match=r"obs must have shape \(3,\)"):
        policy.act(np.zeros(2))
    # The model saved is the one trained to the end (TRPO ends on a whole rollout).
    assert policy.model.num_timesteps == RunDirectory(out).status()["env_step"] >= 150
    assert main(["evaluate", str(out), "--episodes", "2", "--seed", "11"]) == 0
    # SB3's own evaluation of its own load of model.zip: a vec env seeded with 11 resets
    # its first episode with seed 11, as evaluate does.
    sb3_returns, _ = evaluate_policy(
        AGENTS[agent].load(out / SB3_MODEL, device="cpu"),
        make_vec_env("Pendulum-v1", n_envs=1, seed=11),
        n_eval_episodes=1,
        deterministic=True,
        return_episode_rewards=True,
    )
    # SB3 sums the rewards rounded to float32; evaluate sums them in float64.
    assert read_evaluation(out)["returns"][0] == pytest.approx(sb3_returns[0], rel=1e-6)
    with pytest.raises(ValueError, match="SB3 run: it keeps its final model"):
        polyrl.load(out, policy="best")


# --- refusals: a clear one-line error, exit status 2, nothing written ------------------


def refused(argv: list[str], capsys, *message: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("polyrl evaluate: error: ") and "\n" not in err
    for part in message:
        assert part in err


def test_a_path_that_is_not_a_run_is_refused(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    refused(["evaluate", str(empty)], capsys, str(empty), "is neither a run nor a policy file")
    assert list(empty.iterdir()) == []
    missing = tmp_path / "missing"
    refused(["evaluate", str(missing)], capsys, str(missing), "does not exist")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty"]


def test_a_policy_for_another_task_is_refused(pendulum_run, capsys):
    # Pendulum (3-dim observations, 1-dim actions) edited to say it was trained on the maze.
    meta_path = pendulum_run / "policy-final.json"
    meta_path.write_text(
        json.dumps({**json.loads(meta_path.read_text()), "env_id": "polyrl/Maze2D-v0"})
    )
    refused(
        ["evaluate", str(pendulum_run)],
        capsys,
        "gives 1-dim actions",
        "2-dim actions",
        "'polyrl/Maze2D-v0'",
    )
    assert not (pendulum_run / EVALUATION_FILE).exists()


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--episodes", "0"], "episodes must be an integer >= 1, got 0"),
        (["--max-steps", "0"], "max_steps must be an integer >= 1, got 0"),
        (["--seed", "-1"], "seed must be an integer >= 0, got -1"),
    ],
)
def test_bad_counts_are_refused(pendulum_run, capsys, flags, message):
    videos = pendulum_run.parent / "videos"
    refused(["evaluate", str(pendulum_run), *flags, "--video", str(videos)], capsys, message)
    assert not (pendulum_run / EVALUATION_FILE).exists() and not videos.exists()


def test_a_missing_best_policy_is_refused_naming_what_there_is(tmp_path, capsys):
    run = make_run(tmp_path / "run", "Pendulum-v1", best=False)
    refused(
        ["evaluate", str(run), "--policy", "best"],
        capsys,
        "no policy-best.json",
        "policy-final",
        "'final'",
    )
    assert not (run / EVALUATION_FILE).exists()


def test_video_without_the_encoder_names_the_extra_and_writes_nothing(pendulum_run, polyrl_without):
    videos = pendulum_run.parent / "videos"
    done = polyrl_without("imageio_ffmpeg", "evaluate", str(pendulum_run), "--video", str(videos))
    assert done.returncode == 2
    error = done.stderr.strip().splitlines()[-1]
    assert error == (
        "polyrl evaluate: error: recording video needs imageio-ffmpeg, which is not "
        'installed: pip install "polyrl[video]"'
    )
    assert not videos.exists() and not (pendulum_run / EVALUATION_FILE).exists()
