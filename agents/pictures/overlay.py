"""Overlay pictures in the paper's colours (Figs. 4-6), shared by ``selfdisc demo`` and ``selfdisc eval``.

Self magenta, outbody yellow, unknown grey (the camera image in greyscale), usable green. The
visual-field overlay classifies pixels by P(self) with the thresholds of ``metrics.MetricsConfig``;
the protoobject overlay colours each working-memory mask by its P(usable) (green above 0.5) or else
its P(self). Only the frames that are saved are drawn; nothing here runs per step in the evaluation.

`OverlayRender` is the render of a perception-wrapped env: `frame_panel` of its last frame, and with
``video`` every frame's panel written to a file as the env is stepped (``SelfDiscoverReach-v0``'s
``render_mode`` and ``video``, ``agents/training/zoo.py``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any, SupportsFloat

import cv2
import gymnasium as gym
import numpy as np
from selfdisc_gym.agents.evaluation.metrics import DEFAULT, OUT, SELF, UNKNOWN, MetricsConfig, classify

#: RGB colours of the paper's figures
MAGENTA = (255, 0, 255)  # self
YELLOW = (255, 220, 0)  # outbody
GREY = (150, 150, 150)  # unknown
GREEN = (0, 210, 0)  # usable
WHITE = (255, 255, 255)


def grey(image: np.ndarray) -> np.ndarray:
    """The image in greyscale, still (H, W, 3) uint8."""
    g = cv2.cvtColor(np.ascontiguousarray(image, dtype=np.uint8), cv2.COLOR_RGB2GRAY)
    return np.repeat(g[:, :, None], 3, axis=2)


def upscale(image: np.ndarray, scale: int) -> np.ndarray:
    """Nearest-neighbour enlargement by an integer factor (keeps masks crisp)."""
    if scale == 1:
        return image
    return cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)


def field_overlay(
    image: np.ndarray, p_self: np.ndarray, config: MetricsConfig = DEFAULT, alpha: float = 0.6
) -> np.ndarray:
    """Fig. 5(d): self magenta, outbody yellow, unknown left in greyscale."""
    base = grey(image).astype(np.float32)
    codes = classify(p_self, config)
    lut = np.zeros((3, 3), np.float32)
    lut[SELF], lut[OUT], lut[UNKNOWN] = MAGENTA, YELLOW, (0, 0, 0)
    a = np.where(codes == UNKNOWN, 0.0, alpha).astype(np.float32)[:, :, None]
    return (a * lut[codes] + (1.0 - a) * base).astype(np.uint8)


def probability_image(p: np.ndarray) -> np.ndarray:
    """Fig. 5(c): a probability map as a greyscale picture (white = 1)."""
    g = (np.clip(np.asarray(p, np.float32), 0.0, 1.0) * 255).astype(np.uint8)
    return np.repeat(g[:, :, None], 3, axis=2)


def protoobject_colour(po: Mapping[str, Any], config: MetricsConfig = DEFAULT) -> tuple[int, int, int]:
    """Green if usable, else magenta (self) / yellow (outbody) / grey (unknown) by P(self)."""
    if float(po["p_usable"]) > config.usable_threshold:
        return GREEN
    p = float(po["p_self"])
    return MAGENTA if p > config.self_threshold else YELLOW if p < config.out_threshold else GREY


def protoobject_overlay(
    image: np.ndarray,
    protoobjects: Sequence[Mapping[str, Any]],
    config: MetricsConfig = DEFAULT,
    scale: int = 1,
    alpha: float = 0.65,
) -> np.ndarray:
    """Figs. 4 and 6: the working memory's masks over the dimmed image, with slot numbers."""
    out = upscale((grey(image) * 0.6).astype(np.uint8), scale).astype(np.float32)
    protoobjects = [po for po in protoobjects if np.size(po["mask"]) > 0]  # zero-size: not seen this frame
    for po in sorted(protoobjects, key=lambda q: int(q["slot"]), reverse=True):
        mask = upscale(np.asarray(po["mask"], np.uint8), scale).astype(bool)
        out[mask] = alpha * np.asarray(protoobject_colour(po, config), np.float32) + (1 - alpha) * out[mask]
    img = out.astype(np.uint8)
    for po in protoobjects:
        x, y, w, h = (int(round(v * scale)) for v in po["bbox"])
        colour = protoobject_colour(po, config)
        cv2.rectangle(img, (x, y), (x + max(w - 1, 0), y + max(h - 1, 0)), colour, 1)
        cv2.putText(
            img,
            str(int(po["slot"])),
            (x + 2, y + 10 * max(scale // 2, 1)),
            cv2.FONT_HERSHEY_PLAIN,
            0.6 * max(scale // 2, 1),
            WHITE,
            1,
            cv2.LINE_AA,
        )
    return img


def label(image: np.ndarray, text: str, height: int = 14) -> np.ndarray:
    """A caption strip above an image."""
    strip = np.zeros((height, image.shape[1], 3), np.uint8)
    cv2.putText(strip, text, (3, height - 4), cv2.FONT_HERSHEY_PLAIN, height / 16.0, WHITE, 1, cv2.LINE_AA)
    return np.concatenate([strip, image], axis=0)


def frame_panel(
    image: np.ndarray,
    perception: Mapping[str, Any],
    caption: str = "",
    config: MetricsConfig = DEFAULT,
    scale: int = 2,
) -> np.ndarray:
    """One video frame: camera | visual field (no top-down) | with top-down | protoobjects."""
    views = [
        ("camera", upscale(np.asarray(image, np.uint8), scale)),
        ("visual field", upscale(field_overlay(image, perception["pixel_self_visual"], config), scale)),
        ("with top-down", upscale(field_overlay(image, perception["pixel_self"], config), scale)),
        ("protoobjects", protoobject_overlay(image, perception["protoobjects"], config, scale=scale)),
    ]
    row = np.concatenate([label(v, name) for name, v in views], axis=1)
    return label(row, caption, height=18) if caption else row


#: The render modes of `OverlayRender` ("human": the frames go to ``video`` only, no window).
RENDER_MODES = ("rgb_array", "human")
#: Video formats of `OverlayRender`, by the file's extension.
VIDEO_EXTENSIONS = (".mp4", ".gif")


def check_render(render_mode: Any, video: Any) -> None:
    """Refuse a ``render_mode`` or ``video`` that `OverlayRender` cannot honour (the message names the field).

    Raises:
        ValueError: ``render_mode`` is not None or one of ``RENDER_MODES``; ``video`` is not None or a
            path ending in one of ``VIDEO_EXTENSIONS``; ``"human"`` without ``video``.
    """
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode: expected None or one of {list(RENDER_MODES)}, got {render_mode!r}")
    if video is not None and (not isinstance(video, str) or os.path.splitext(video)[1] not in VIDEO_EXTENSIONS):
        raise ValueError(f"video: expected a file name ending in {' or '.join(VIDEO_EXTENSIONS)}, got {video!r}")
    if render_mode == "human" and video is None:
        raise ValueError(
            "render_mode: 'human' writes every frame's overlay to a video file and opens no window; "
            "expected video=PATH (.mp4 or .gif) with it, got none"
        )


class OverlayRender(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Render a `SelfPerception` env as the overlay panel of its last frame (`frame_panel`, scale ``scale``).

    It sits directly on `SelfPerception` and keeps each frame's ``image`` and ``info["perception"]``;
    observations, rewards and infos pass unchanged.

    Args:
        env: a `SelfPerception`-wrapped env (its observation has ``image``, its info ``perception``).
        render_mode: None, ``"rgb_array"`` (`render` returns the panel (H, W, 3) uint8 of the last frame)
            or ``"human"`` (`render` returns None; the panels go to ``video``, no display needed).
        video: a file name ending in ``.mp4`` (the ``[video]`` extra's ffmpeg) or ``.gif``: every frame's
            panel from the first reset on, at the env's ``render_fps``, finished by `close` (written under
            a temporary name and renamed, so the file is whole or absent). One env per file.
        scale: the panels' enlargement of the camera image.

    Raises:
        ValueError: see `check_render`; ``scale`` not a positive integer.
    """

    def __init__(self, env: gym.Env, render_mode: str | None = "rgb_array", video: str | None = None, scale: int = 2):
        gym.utils.RecordConstructorArgs.__init__(self, render_mode=render_mode, video=video, scale=scale)
        super().__init__(env)
        check_render(render_mode, video)
        if not isinstance(scale, int) or isinstance(scale, bool) or scale < 1:
            raise ValueError(f"scale: expected a positive integer, got {scale!r}")
        self._render_mode, self.video, self.scale = render_mode, video, scale
        modes = ["rgb_array", "human"] if video is not None else ["rgb_array"]
        self.metadata = {**env.metadata, "render_modes": modes}
        self._writer: Any = None
        if video is not None:
            from selfdisc_gym.agents.pictures.video import VideoWriter, resolve_format

            _, backend = resolve_format(os.path.splitext(video)[1][1:])
            self._writer = VideoWriter(video, backend, fps=float(env.metadata.get("render_fps", 30)))
        self._last: tuple[np.ndarray, Mapping[str, Any]] | None = None
        self._frame = 0

    @property
    def render_mode(self) -> str | None:  # type: ignore[override]
        return self._render_mode

    def _keep(self, obs: Any, info: dict) -> None:
        if "perception" not in info or "image" not in obs:
            raise ValueError("OverlayRender: expected SelfPerception's obs['image'] and info['perception'] below it")
        self._last = (np.asarray(obs["image"]), info["perception"])
        if self._writer is not None:
            self._writer.write(self._panel())

    def _panel(self) -> np.ndarray:
        assert self._last is not None
        image, perception = self._last
        return frame_panel(image, perception, f"frame {self._frame}", scale=self.scale)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._frame = 0
        self._keep(obs, info)
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._frame += 1
        self._keep(obs, info)
        return obs, reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """The panel of the last frame in ``"rgb_array"`` mode, else None."""
        if self._render_mode != "rgb_array":
            return None
        if self._last is None:
            raise RuntimeError("OverlayRender: call reset() before render()")
        return self._panel()

    def close(self) -> None:
        """Finish the video (if any), then close the env."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        super().close()
