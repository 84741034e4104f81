"""polyrl.video writes an mp4 frame by frame with ffmpeg, atomically: the file appears
whole once its block ends, and a failed block or a failed ffmpeg leaves what was there."""

from __future__ import annotations

import imageio_ffmpeg
import numpy as np
import pytest

from polyrl.atomic import WriteError
from polyrl.video import video_file


def moving_bar(i: int, height: int = 48, width: int = 64) -> np.ndarray:
    """Frame i: black, with a white bar 8 pixels wide at x = 2i, (height, width, 3) uint8."""
    frame = np.zeros((height, width, 3), np.uint8)
    frame[:, 2 * i : 2 * i + 8] = 255
    return frame


def decoded(path) -> tuple[tuple[int, int], np.ndarray]:
    """The (width, height) and every frame of an mp4, decoded by ffmpeg."""
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    width, height = meta["size"]
    frames = [np.frombuffer(f, np.uint8).reshape(height, width, 3) for f in reader]
    return (width, height), np.stack(frames)


def test_the_frames_read_back_and_the_file_appears_when_the_block_ends(tmp_path):
    path = tmp_path / "videos" / "episode.mp4"  # its folder is made
    with video_file(path, fps=25) as video:
        for i in range(20):
            video.write(moving_bar(i)[::-1])  # a flipped view, as MuJoCo's frames are
        assert not path.exists()  # only the temporary file, beside it
        assert len(list(path.parent.iterdir())) == 1
    assert sorted(p.name for p in path.parent.iterdir()) == ["episode.mp4"]
    size, frames = decoded(path)
    assert size == (64, 48) and len(frames) == 20 and video.frames == 20
    # H.264 is lossy: the bar's columns come back within a few grey levels.
    for i in (0, 10, 19):
        expected = moving_bar(i)[::-1].astype(int)
        assert np.abs(frames[i].astype(int) - expected).mean() < 4
    assert imageio_ffmpeg.count_frames_and_secs(str(path)) == (20, 0.8)  # 20 frames at 25/s


def test_an_odd_frame_size_is_padded_to_even_sides(tmp_path):
    path = tmp_path / "odd.mp4"
    with video_file(path, fps=30) as video:
        for _ in range(3):
            video.write(np.full((47, 63, 3), 200, np.uint8))
    size, frames = decoded(path)
    assert size == (64, 48) and len(frames) == 3  # yuv420p needs even sides
    # The picture at the top left, a black border added; H.264 blurs their seam a little.
    assert np.abs(frames[0][:47, :63].astype(int) - 200).mean() < 1
    assert frames[0][47, :].mean() < 8 and frames[0][:, 63].mean() < 8


def test_a_block_that_raises_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "episode.mp4"
    path.write_bytes(b"the old video")
    with pytest.raises(KeyError), video_file(path, fps=30) as video:
        video.write(moving_bar(0))
        raise KeyError("the episode failed")
    assert path.read_bytes() == b"the old video"
    assert [p.name for p in tmp_path.iterdir()] == ["episode.mp4"]


@pytest.mark.parametrize(
    ("frames", "message"),
    [
        ([np.zeros((48, 64, 3), np.float32)], r"a frame must be \(H, W, 3\) uint8"),
        ([np.zeros((48, 64), np.uint8)], r"a frame must be \(H, W, 3\) uint8"),
        ([moving_bar(0), moving_bar(0, height=50)], r"a frame of 64x50 in a video of \(64, 48\)"),
    ],
)
def test_a_frame_it_cannot_take_is_refused_and_nothing_written(tmp_path, frames, message):
    path = tmp_path / "episode.mp4"
    with pytest.raises(ValueError, match=message), video_file(path, fps=30) as video:
        for frame in frames:
            video.write(frame)
    assert list(tmp_path.iterdir()) == []


def test_a_failing_ffmpeg_or_no_frame_is_a_write_error_naming_the_file(tmp_path):
    path = tmp_path / "episode.mp4"
    # ffmpeg refuses a rate of 0 frames/s: its exit status and message are reported.
    with pytest.raises(WriteError) as failed, video_file(path, fps=0) as video:
        for i in range(3):
            video.write(moving_bar(i))
    message = str(failed.value)
    assert message.startswith(f"cannot write {str(path)!r}: ffmpeg exited with status ")
    assert "\n" not in message
    empty = pytest.raises(WriteError, match="a video needs at least one frame, got none")
    with empty, video_file(path, fps=30):
        pass
    assert list(tmp_path.iterdir()) == []
