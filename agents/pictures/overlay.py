"""Overlay pictures in the paper's colours (Figs. 4-6), shared by ``selfdisc demo`` and ``selfdisc eval``.

Self magenta, outbody yellow, unknown grey (the camera image in greyscale), usable green. The
visual-field overlay classifies pixels by P(self) with the thresholds of ``metrics.MetricsConfig``;
the protoobject overlay colours each working-memory mask by its P(usable) (green above 0.5) or else
its P(self). Only the frames that are saved are drawn; nothing here runs per step in the evaluation.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import cv2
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
