"""Videos written frame by frame as mp4 files, atomically.

    with video_file(path, fps=125) as video:
        for frame in frames:        # (H, W, 3) uint8, every frame of one size
            video.write(frame)
    # path now holds the whole video; where the block raised, path is as it was

The frames go to ffmpeg (imageio-ffmpeg's binary: H.264 in yuv420p, which browsers and
players play) as they come. Filming an episode holds one frame at a time, not the 0.7 GB
of a 1000-step episode's 480x480 frames, and ffmpeg encodes in its own process while the
next frames are rendered. ffmpeg writes under ``polyrl.atomic``'s temporary name beside
``path``, and the video is renamed onto ``path`` once ffmpeg has exited with success.

imageio-ffmpeg is an optional dependency (``pip install "polyrl[video]"``), imported
when a video is written; ``require_video_encoder`` refuses its absence before anything is
made or written.
"""

from __future__ import annotations

import contextlib
import errno
import subprocess
from collections.abc import Iterator
from fractions import Fraction
from pathlib import Path

import numpy as np

from polyrl import atomic

VIDEO_EXTRA_HINT = 'pip install "polyrl[video]"'


def require_video_encoder() -> None:
    """Refuse video recording where imageio-ffmpeg, which brings ffmpeg, is missing."""
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise ValueError(
            f"recording video needs imageio-ffmpeg, which is not installed: {VIDEO_EXTRA_HINT}"
        ) from None


@contextlib.contextmanager
def video_file(path: str | Path, fps: float) -> Iterator[VideoWriter]:
    """A ``VideoWriter`` for the block, whose video becomes ``path`` once the block ends
    (its folder made if missing); where the block raises, ``path`` is left as it was.

    Args:
        path: the mp4 file.
        fps: frames per second of playback (a MuJoCo task's ``render_fps``: 1 / its dt).

    Raises:
        polyrl.atomic.WriteError: where the file cannot be written: ffmpeg failed (its
            message said), or the block wrote no frame.
    """
    with atomic.replacing(path) as tmp:
        video = VideoWriter(tmp, fps)
        try:
            yield video
        finally:
            video.close()
        video.check_complete()


class VideoWriter:
    """ffmpeg encoding the frames it is given into the mp4 file ``path``, started at the
    first frame, whose size every frame must have.

    ffmpeg runs in a session of its own, so that Ctrl-C reaches the run (which stops at a
    safe point, its video finished) and not the encoder; its exit status is checked.
    """

    def __init__(self, path: Path, fps: float) -> None:
        self.path = path
        self.fps = fps
        self.frames = 0  # written so far
        self._size: tuple[int, int] | None = None  # (width, height)
        self._ffmpeg: subprocess.Popen[bytes] | None = None

    def write(self, frame: np.ndarray) -> None:
        """Add ``frame``, (H, W, 3) uint8 RGB."""
        if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
            raise ValueError(f"a frame must be (H, W, 3) uint8, got {frame.shape} {frame.dtype}")
        height, width, _ = frame.shape
        if self._ffmpeg is None:
            self._size = (width, height)
            self._ffmpeg = subprocess.Popen(
                self._command(width, height),
                stdin=subprocess.PIPE,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE,  # its errors alone (-loglevel error): a line or two
                start_new_session=True,
            )
        elif (width, height) != self._size:
            raise ValueError(f"a frame of {width}x{height} in a video of {self._size}")
        assert self._ffmpeg.stdin is not None
        try:
            # A rendered frame is often a flipped view; ffmpeg reads contiguous bytes.
            self._ffmpeg.stdin.write(np.ascontiguousarray(frame).tobytes())
        except BrokenPipeError:
            self.close()  # raises, with ffmpeg's own message
            raise
        self.frames += 1

    def close(self) -> None:
        """Let ffmpeg finish the file and exit; OSError, with ffmpeg's message, where it
        failed."""
        if self._ffmpeg is None:
            return
        ffmpeg, self._ffmpeg = self._ffmpeg, None
        _, errors = ffmpeg.communicate()  # closes its input: the end of the video
        if ffmpeg.returncode != 0:
            message = errors.decode(errors="replace").strip().splitlines()
            raise OSError(
                errno.EIO,
                f"ffmpeg exited with status {ffmpeg.returncode}"
                + (f": {message[-1]}" if message else ""),
            )

    def check_complete(self) -> None:
        """Raise OSError where no frame was written: an mp4 needs one."""
        if self.frames == 0:
            raise OSError(errno.EIO, "a video needs at least one frame, got none")

    def _command(self, width: int, height: int) -> list[str]:
        import imageio_ffmpeg

        rate = Fraction(self.fps).limit_denominator(1001)
        return [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-loglevel", "error", "-nostdin", "-y",
            "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}", "-r", str(rate),
            "-i", "pipe:0",
            # H.264 in yuv420p plays everywhere; yuv420p needs even sides, so an odd side
            # gets a black pixel's border. veryfast: see docs/benchmarks.md.
            "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2",
            "-c:v", "libx264", "-preset", "veryfast", "-pix_fmt", "yuv420p",
            "-movflags", "+faststart",
            "-f", "mp4", str(self.path),  # the temporary name has no .mp4 to go by
        ]  # fmt: skip
