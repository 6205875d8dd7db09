"""Writing the demo's overlay video: an H.264 MP4 that browsers play, or an animated GIF on request.

``mp4`` (the default): imageio's FFMPEG backend (the ``imageio-ffmpeg`` package of the ``[video]``
extra, which brings its own ffmpeg) with the ``libx264`` codec, the ``yuv420p`` pixel format and the
index at the front of the file (``+faststart``), which is what browsers and most players accept;
frames of odd width or height are padded to even ones (black right and bottom edge), as yuv420p needs.
``gif``: imageio's Pillow plugin (Pillow comes with imageio). The file is written under a temporary
name in the same folder and renamed when complete, so a video is either whole or absent.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

#: Formats of `resolve_format` (``selfdisc demo --format``).
FORMATS = ("mp4", "gif")
#: The encoder settings of the MP4: H.264, 4:2:0 chroma, index first (plays in browsers).
MP4_CODEC = "libx264"
MP4_PIXEL_FORMAT = "yuv420p"


def resolve_format(fmt: str) -> tuple[str, str]:
    """(extension, backend) for ``fmt``: backend "imageio-ffmpeg" (mp4) or "imageio-pillow" (gif).

    Raises:
        ValueError: ``fmt`` is not one of ``FORMATS``.
        MissingExtra: mp4 without imageio-ffmpeg (the ``[video]`` extra).
    """
    if fmt not in FORMATS:
        raise ValueError(f"video format: expected one of {FORMATS}, got {fmt!r}")
    from selfdisc_gym.agents.extras import require

    if fmt == "mp4":
        require("video", "an MP4 video (or ask for --format gif)", ("imageio", "imageio_ffmpeg"))
        return "mp4", "imageio-ffmpeg"
    require("video", "a GIF video", ("imageio",))
    return "gif", "imageio-pillow"


def even_frame(frame: np.ndarray) -> np.ndarray:
    """``frame`` (H, W, 3) padded with black to an even height and width (yuv420p halves both)."""
    h, w = frame.shape[:2]
    if h % 2 == 0 and w % 2 == 0:
        return frame
    return np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)))


def _partial(path: str) -> str:
    """The temporary name of ``path`` while it is written (same folder and extension, for ffmpeg)."""
    head, tail = os.path.split(path)
    stem, ext = os.path.splitext(tail)
    return os.path.join(head, f".{stem}.partial{ext}")


class VideoWriter:
    """Frames (H, W, 3) uint8 RGB in, one video file out (renamed into place by `close`).

    All frames must have the size of the first. GIF frames are kept until `close`; MP4 frames go to
    ffmpeg as they come.

    Raises:
        ValueError: a non-positive ``fps``, an unknown ``backend``, a frame that is not (H, W, 3) or
            whose size differs from the first's.
    """

    def __init__(self, path: str, backend: str, fps: float) -> None:
        if not fps > 0:
            raise ValueError(f"fps: expected a positive frame rate, got {fps}")
        if backend not in ("imageio-ffmpeg", "imageio-pillow"):
            raise ValueError(f"backend: expected 'imageio-ffmpeg' or 'imageio-pillow', got {backend!r}")
        self.path, self.backend, self.fps = path, backend, float(fps)
        self._tmp = _partial(path)
        self._frames: list[np.ndarray] = []
        self._writer: Any = None
        self._shape: tuple[int, ...] | None = None
        self.n = 0

    @property
    def shape(self) -> tuple[int, ...] | None:
        """(height, width, 3) of the written frames (after padding), None before the first."""
        return self._shape

    def write(self, frame: np.ndarray) -> None:
        frame = np.asarray(frame)
        if frame.ndim != 3 or frame.shape[2] != 3:
            raise ValueError(f"frame: expected an (H, W, 3) RGB image, got shape {frame.shape}")
        frame = np.ascontiguousarray(frame, dtype=np.uint8)
        if self.backend == "imageio-ffmpeg":
            frame = np.ascontiguousarray(even_frame(frame))
        if self._shape is None:
            self._shape = frame.shape
        elif frame.shape != self._shape:
            raise ValueError(f"frame: expected the size of the first frame {self._shape}, got {frame.shape}")
        if self.backend == "imageio-ffmpeg":
            if self._writer is None:
                import imageio.v2 as iio2

                self._writer = iio2.get_writer(
                    self._tmp,
                    format="FFMPEG",
                    fps=self.fps,
                    codec=MP4_CODEC,
                    pixelformat=MP4_PIXEL_FORMAT,
                    macro_block_size=1,  # the frames are already even; no resizing
                    ffmpeg_params=["-movflags", "+faststart"],
                    ffmpeg_log_level="error",
                )
            self._writer.append_data(frame)
        else:
            self._frames.append(frame)
        self.n += 1

    def close(self) -> None:
        """Finish the file and move it into place (nothing is written when no frame came)."""
        if self.backend == "imageio-ffmpeg" and self._writer is not None:
            self._writer.close()
            self._writer = None
            os.replace(self._tmp, self.path)
        elif self._frames:
            import imageio.v3 as iio

            iio.imwrite(self._tmp, np.stack(self._frames), duration=1000.0 / self.fps, loop=0)
            self._frames = []
            os.replace(self._tmp, self.path)


def probe(path: str) -> dict[str, Any]:
    """What ffmpeg reads in the video at ``path``: codec, pixel format, width, height (from ``ffmpeg -i``)."""
    import re
    import subprocess

    import imageio_ffmpeg

    done = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", path], capture_output=True, text=True)
    m = re.search(r"Video: (\w+).*?, (\w+)\(?[^,]*?,.*?(\d{2,5})x(\d{2,5})", done.stderr)
    if m is None:
        raise ValueError(f"video: ffmpeg finds no video stream in {path!r}: {done.stderr[-500:]}")
    return {"codec": m.group(1), "pixel_format": m.group(2), "width": int(m.group(3)), "height": int(m.group(4))}
