"""The demo's video (agents/pictures/video.py, demo.py): a browser-playable H.264 MP4, a GIF on request."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from selfdisc_gym.agents import cli
from selfdisc_gym.agents.pictures.demo import legend
from selfdisc_gym.agents.pictures.overlay import GREEN, GREY, MAGENTA, YELLOW
from selfdisc_gym.agents.pictures.video import VideoWriter, even_frame, probe, resolve_format

pytest.importorskip("imageio_ffmpeg", reason="the [video] extra")


def _frames(n: int, h: int, w: int) -> list[np.ndarray]:
    """Smooth pictures that differ from frame to frame (a gradient and a moving square)."""
    y, x = np.mgrid[0:h, 0:w]
    out = []
    for i in range(n):
        f = np.stack([x * 255 // w, y * 255 // h, np.full_like(x, 20 * i % 256)], axis=2).astype(np.uint8)
        f[(y // 10 == i % (h // 10)) & (x < w // 2)] = 255
        out.append(f)
    return out


def _read(path: Path) -> list[np.ndarray]:
    import imageio.v2 as iio2

    reader: Any = iio2.get_reader(str(path))
    try:
        return [np.asarray(f) for f in reader]
    finally:
        reader.close()


def test_mp4_is_h264_yuv420p_even_sized_and_indexed_first(tmp_path: Path) -> None:
    path = tmp_path / "v.mp4"
    writer = VideoWriter(str(path), *resolve_format("mp4")[1:], fps=30)
    frames = _frames(12, 121, 163)  # odd both ways
    for f in frames:
        writer.write(f)
    assert not path.exists()  # written under a temporary name until closed
    writer.close()
    assert probe(str(path)) == {"codec": "h264", "pixel_format": "yuv420p", "width": 164, "height": 122}
    data = path.read_bytes()
    assert data.index(b"moov") < data.index(b"mdat")  # +faststart: a browser can start before the end
    back = _read(path)
    assert len(back) == 12 and back[0].shape == (122, 164, 3)
    # lossy, but each frame is the one written, in its place
    err = [np.abs(back[5][:121, :163].astype(int) - f.astype(int)).mean() for f in frames]
    assert int(np.argmin(err)) == 5 and err[5] < 3.0
    assert [p.name for p in tmp_path.iterdir()] == ["v.mp4"]


def test_gif_keeps_every_frame_at_its_size(tmp_path: Path) -> None:
    path = tmp_path / "v.gif"
    ext, backend = resolve_format("gif")
    assert ext == "gif"
    writer = VideoWriter(str(path), backend, fps=10)
    for f in _frames(4, 31, 41):
        writer.write(f)
    writer.close()
    back = _read(path)
    assert len(back) == 4 and back[0].shape[:2] == (31, 41)


def test_bad_video_input_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="video format: expected one of .*'avi'"):
        resolve_format("avi")
    with pytest.raises(ValueError, match="fps"):
        VideoWriter(str(tmp_path / "x.mp4"), "imageio-ffmpeg", fps=0)
    with pytest.raises(ValueError, match="backend"):
        VideoWriter(str(tmp_path / "x.mp4"), "opencv", fps=30)
    writer = VideoWriter(str(tmp_path / "x.gif"), "imageio-pillow", fps=10)
    with pytest.raises(ValueError, match=r"frame: expected an \(H, W, 3\)"):
        writer.write(np.zeros((4, 4), np.uint8))
    writer.write(np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(ValueError, match="size of the first frame"):
        writer.write(np.zeros((4, 6, 3), np.uint8))
    assert even_frame(np.zeros((3, 5, 3), np.uint8)).shape == (4, 6, 3)


def test_legend_shows_the_four_colours() -> None:
    strip = legend(640, scale=2)
    assert strip.shape == (24, 640, 3)
    colours = {tuple(int(v) for v in c) for c in strip.reshape(-1, 3)}
    assert {MAGENTA, YELLOW, GREY, GREEN} <= colours


def test_demo_writes_a_2x_mp4_with_the_legend_and_a_gif_on_request(tmp_path: Path) -> None:
    steps = 30
    assert cli.main(["demo", "--steps", str(steps), "--out", str(tmp_path / "mp4")]) == 0
    video = tmp_path / "mp4" / "demo.mp4"
    info = probe(str(video))
    # four panels of 2 x 160 px; 2 x 120 px panels, two caption strips and the legend, even
    assert (info["codec"], info["pixel_format"], info["width"]) == ("h264", "yuv420p", 4 * 2 * 160)
    assert info["height"] % 2 == 0 and info["height"] > 2 * 120 + 24
    frames = _read(video)
    assert len(frames) == steps
    bottom = frames[-1][-24:].reshape(-1, 3).astype(int)
    magenta = np.abs(bottom - np.array(MAGENTA)).max(axis=1) < 40  # the legend's swatch, through H.264
    assert magenta.sum() >= 50
    assert cli.main(["demo", "--steps", "9", "--out", str(tmp_path / "gif"), "--format", "gif"]) == 0
    gif = _read(tmp_path / "gif" / "demo.gif")
    assert len(gif) == 3 and gif[0].shape[1] == 4 * 160  # every third step, at the camera's size
