"""polyrl train --capture-video films the first episode of the chosen evaluations into
RUN/videos/ as playable mp4s, changes no result (returns, metrics, policies), survives a
stop and a resume, and refuses bad values with nothing written."""

from __future__ import annotations

from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

import polyrl
from polyrl.cli.main import main
from polyrl.training.run_dir import VIDEOS, RunDirectory

MAZE = [
    "train", "--env", "polyrl/Maze2D-v0", "--explorer", "gaussian", "--agent", "ddpg",
    "--preset", "fast", "--steps", "600", "--learning-starts", "100", "--eval-every", "200",
    "--eval-episodes", "2", "--eval-max-steps", "30", "--hidden-sizes", "16,16",
    "--batch-size", "16", "--no-progress",
]  # fmt: skip
# The same maze run from Python: evaluations at env steps 200, 400 and 600.
MAZE_RUN = {
    "explorer": "gaussian", "agent": "ddpg", "preset": "fast", "steps": 600,
    "learning_starts": 100, "eval_every": 200, "eval_episodes": 2, "eval_max_steps": 30,
    "hidden_sizes": (16, 16), "batch_size": 16, "progress": False,
}  # fmt: skip


def decoded(video: Path) -> np.ndarray:
    """Every frame of an mp4, decoded by ffmpeg: (frames, H, W, 3) uint8."""
    reader = imageio_ffmpeg.read_frames(str(video))
    width, height = next(reader)["size"]  # the stream's metadata, then its frames
    return np.stack([np.frombuffer(f, np.uint8).reshape(height, width, 3) for f in reader])


def videos(run: Path) -> list[str]:
    return sorted(p.name for p in (run / VIDEOS).iterdir())


def test_the_chosen_evaluations_are_filmed_as_playable_mp4s(tmp_path, capsys):
    out = tmp_path / "maze"
    assert main([*MAZE, "--capture-video", "--video-every", "2", "--out", str(out)]) == 0
    # Evaluations at 200, 400, 600: the first, every second after it, and the last.
    assert videos(out) == ["eval-step-200-episode-0.mp4", "eval-step-600-episode-0.mp4"]
    # A point in 30 steps never reaches the goal: a frame at the reset and one per step,
    # each the maze as the env renders it.
    size = polyrl.envs.make("polyrl/Maze2D-v0", render_mode="rgb_array")
    size.reset(seed=0)
    first = size.render()
    for name in videos(out):
        frames = decoded(out / VIDEOS / name)
        assert frames.shape == (31, *first.shape)
        # H.264 is lossy: the walls and floor come back within a few grey levels.
        assert np.median(np.abs(frames[0].astype(int) - first)) <= 2
    config = RunDirectory(out).read_config()["loop"]
    assert config["capture_video"] is True and config["video_every"] == 2
    # --force starts over: the old run's videos go with its other files.
    assert main([*MAZE, "--force", "--out", str(out)]) == 0
    assert not (out / VIDEOS).exists()
    assert "capture_video" not in RunDirectory(out).read_config()["loop"]
    capsys.readouterr()


def test_filming_changes_no_return_metric_or_policy(tmp_path, monkeypatch, metrics_rows):
    # Set as polyrl would set it without a display, and restored after the test.
    monkeypatch.setenv("MUJOCO_GL", "egl")
    runs = {}
    for name, capture in (("plain", False), ("filmed", True)):
        events = []
        polyrl.train(
            "Hopper-v5", out=tmp_path / name, preset="fast", explorer="gaussian",
            agent="ddpg", steps=300, learning_starts=100, eval_every=150, eval_episodes=2,
            eval_max_steps=20, log_every=50, hidden_sizes=(16, 16), batch_size=16,
            env_kwargs={"width": 64, "height": 48}, capture_video=capture,
            callback=events.append, progress=False,
        )  # fmt: skip
        runs[name] = [e for e in events if e.kind == "evaluation"]
    plain, filmed = runs["plain"], runs["filmed"]
    assert [e.env_step for e in plain] == [e.env_step for e in filmed] == [150, 300]
    for a, b in zip(plain, filmed, strict=True):
        assert np.array_equal(a.returns, b.returns)  # every episode's, bit for bit
        assert a.video is None and b.video == tmp_path / "filmed" / VIDEOS / b.video.name
    plain_dir, filmed_dir = tmp_path / "plain", tmp_path / "filmed"
    assert metrics_rows(plain_dir, timing=False) == metrics_rows(filmed_dir, timing=False)
    for policy in ("policy-final.msgpack", "policy-best.msgpack"):
        assert (plain_dir / policy).read_bytes() == (filmed_dir / policy).read_bytes()
    assert not (plain_dir / VIDEOS).exists()
    for event in filmed:
        frames = decoded(event.video)
        # A frame at the reset and one per step of episode 0, at the size asked for.
        assert 2 <= len(frames) <= 21 and frames.shape[1:] == (48, 64, 3)


def test_a_stopped_run_resumes_and_keeps_its_videos(tmp_path):
    out = tmp_path / "maze"

    def stop_at_first_evaluation(event):
        return event.kind != "evaluation"

    polyrl.train(
        "polyrl/Maze2D-v0", out=out, capture_video=True, callback=stop_at_first_evaluation,
        **MAZE_RUN,
    )  # fmt: skip
    assert videos(out) == ["eval-step-200-episode-0.mp4"]
    first = (out / VIDEOS / "eval-step-200-episode-0.mp4").read_bytes()
    # What a writer killed mid-video leaves: its temporary file, removed on resume.
    killed = out / VIDEOS / ".eval-step-400-episode-0.mp4.0123456789abcdef.tmp"
    killed.write_bytes(b"half a video")
    polyrl.resume(out, progress=False)
    assert RunDirectory(out).status()["state"] == "completed"
    assert videos(out) == [f"eval-step-{s}-episode-0.mp4" for s in (200, 400, 600)]
    assert (out / VIDEOS / "eval-step-200-episode-0.mp4").read_bytes() == first
    assert not killed.exists()
    for name in videos(out):
        assert len(decoded(out / VIDEOS / name)) == 31


@pytest.mark.slow
def test_an_sb3_run_films_its_evaluations_too(tmp_path):
    out = tmp_path / "sb3"
    polyrl.train(
        "polyrl/Maze2D-v0", out=out, agent="sb3-td3", preset="fast", steps=150,
        eval_every=100, eval_episodes=1, eval_max_steps=10, learning_starts=100,
        random_steps=100, batch_size=16, hidden_sizes=(16, 16), capture_video=True,
        progress=False,
    )  # fmt: skip
    assert videos(out) == ["eval-step-100-episode-0.mp4", "eval-step-150-episode-0.mp4"]
    assert [len(decoded(out / VIDEOS / name)) for name in videos(out)] == [11, 11]


# --- refusals: one line, exit status 2, nothing written ---------------------------------


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--capture-video", "--video-every", "-1"], "video_every must be an integer >= 1, got -1"),
        (["--capture-video", "--video-every", "0"], "video_every must be an integer >= 1, got 0"),
    ],
)
def test_a_bad_video_interval_is_refused(tmp_path, capsys, flags, message):
    out = tmp_path / "run"
    assert main([*MAZE, *flags, "--out", str(out)]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line == f"polyrl train: error: {message}"
    assert not out.exists()


def test_a_config_file_refuses_a_capture_video_that_is_not_a_boolean(tmp_path, capsys):
    config = tmp_path / "run.toml"
    config.write_text('capture_video = "yes"\n')
    out = tmp_path / "run"
    assert main([*MAZE, "--config", str(config), "--out", str(out)]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line == "polyrl train: error: capture_video must be true or false, got 'yes' (str)"
    assert not out.exists()


def test_capture_video_without_the_encoder_is_refused_before_anything_is_written(
    tmp_path, polyrl_without
):
    out = tmp_path / "run"
    done = polyrl_without("imageio_ffmpeg", *MAZE, "--capture-video", "--out", str(out))
    assert done.returncode == 2
    assert done.stderr.strip().splitlines()[-1] == (
        "polyrl train: error: recording video needs imageio-ffmpeg, which is not installed: "
        'pip install "polyrl[video]"'
    )
    assert not out.exists()
