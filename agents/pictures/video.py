"""Writing the demo's overlay video with what this environment has, no extra dependency.

``auto``: MP4 through imageio when its FFMPEG backend (``imageio-ffmpeg``) is installed, otherwise an
animated GIF through imageio's Pillow plugin (always there: Pillow comes with matplotlib). ``mp4``:
imageio's FFMPEG backend, or else OpenCV's own MPEG-4 Part 2 (``mp4v``) writer, which plays in VLC and
ffmpeg-based players but not in every browser. ``gif``: always the GIF.
"""

from __future__ import annotations

import importlib.util
from typing import Any

import numpy as np

FORMATS = ("auto", "mp4", "gif")


def has_imageio_ffmpeg() -> bool:
    return importlib.util.find_spec("imageio_ffmpeg") is not None


def resolve_format(fmt: str) -> tuple[str, str]:
    """(extension, backend) for ``fmt``: backend is "imageio-ffmpeg", "opencv" or "imageio-pillow"."""
    if fmt not in FORMATS:
        raise ValueError(f"video format: expected one of {FORMATS}, got {fmt!r}")
    if fmt in ("auto", "mp4") and has_imageio_ffmpeg():
        return "mp4", "imageio-ffmpeg"
    if fmt == "mp4":
        return "mp4", "opencv"
    return "gif", "imageio-pillow"


class VideoWriter:
    """Frames (H, W, 3) uint8 RGB in, one video file out; GIF frames are kept until ``close``."""

    def __init__(self, path: str, backend: str, fps: float) -> None:
        if fps <= 0:
            raise ValueError(f"fps: expected a positive frame rate, got {fps}")
        self.path, self.backend, self.fps = path, backend, fps
        self._frames: list[np.ndarray] = []
        self._writer: Any = None
        self.n = 0

    def write(self, frame: np.ndarray) -> None:
        frame = np.ascontiguousarray(frame, dtype=np.uint8)
        if self.backend == "imageio-ffmpeg":
            if self._writer is None:
                import imageio.v2 as iio2

                self._writer = iio2.get_writer(self.path, fps=self.fps, macro_block_size=1)
            self._writer.append_data(frame)
        elif self.backend == "opencv":
            import cv2

            if self._writer is None:
                h, w = frame.shape[:2]
                fourcc = cv2.VideoWriter_fourcc(*"mp4v")  # type: ignore[attr-defined]  # missing from the stubs
                self._writer = cv2.VideoWriter(self.path, fourcc, self.fps, (w, h))
                if not self._writer.isOpened():
                    raise ValueError(f"video: OpenCV cannot write MP4 here ({self.path}); use --video-format gif")
            self._writer.write(frame[:, :, ::-1])
        else:
            self._frames.append(frame)
        self.n += 1

    def close(self) -> None:
        if self.backend == "imageio-ffmpeg" and self._writer is not None:
            self._writer.close()
        elif self.backend == "opencv" and self._writer is not None:
            self._writer.release()
        elif self._frames:
            import imageio.v3 as iio

            iio.imwrite(self.path, np.stack(self._frames), duration=1000.0 / self.fps, loop=0)
            self._frames = []
