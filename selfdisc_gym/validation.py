"""Checks of the arguments of ``SelfDiscoverEnv`` (constructor, ``reset``), run before pybullet is touched.

Each check returns the value in its canonical type or raises: ``TypeError`` for a value of the wrong
type, ``ValueError`` for one of the right type outside its range. Every message names the argument,
shows the value and says what was expected. Booleans are refused where a number is expected (``True``
is an ``int`` to Python, never a rate or a size here). Scene names and object specs are checked by
``selfdisc_gym.scenes``; these checks see only the scene argument's type.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

#: Bounds of ``image_size`` (pixels, each side): below 16 the objects vanish, above 1024 one frame's
#: buffers (RGB, segmentation, the noise bank of four frames) pass 50 MB and rendering takes seconds.
IMAGE_SIDE_RANGE = (16, 1024)
#: Bounds of ``control_hz``: one decision a second up to the 240 Hz of pybullet's default physics step.
CONTROL_HZ_RANGE = (1.0, 240.0)
#: Bounds of ``substeps`` (physics steps per control step); the upper one keeps a step under ~1 s.
SUBSTEPS_RANGE = (1, 100)
#: Slowest physics rate (control_hz * substeps, Hz) that keeps objects on the table: at 10 Hz a box
#: falls through the 4 cm table top within a step.
MIN_PHYSICS_HZ = 60.0


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def real(name: str, value: Any, lo: float, hi: float, why: str = "") -> float:
    """A finite real number in [lo, hi] as a float; ``why`` explains the bounds in the message."""
    reason = f" ({why})" if why else ""
    if not _is_real(value):
        raise TypeError(f"{name} must be a real number in [{lo:g}, {hi:g}]{reason}, got {_show(value)}")
    v = float(value)
    if not math.isfinite(v) or not lo <= v <= hi:
        raise ValueError(f"{name} must be a finite number in [{lo:g}, {hi:g}]{reason}, got {_show(value)}")
    return v


def integer(name: str, value: Any, lo: int, hi: int, why: str = "") -> int:
    """An integer in [lo, hi] as an int; floats are refused (2.7 is not truncated to 2)."""
    reason = f" ({why})" if why else ""
    if not isinstance(value, numbers.Integral) or isinstance(value, bool):
        raise TypeError(f"{name} must be an integer in [{lo}, {hi}]{reason}, got {_show(value)}")
    v = int(value)
    if not lo <= v <= hi:
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}]{reason}, got {v}")
    return v


def flag(name: str, value: Any) -> bool:
    """A bool (numpy's included), or TypeError."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False, got {_show(value)}")
    return bool(value)


def noise(name: str, value: Any, upper: float, why: str) -> float:
    """A noise level (standard deviation or spread): finite, >= 0 and at most ``upper``."""
    return real(name, value, 0.0, upper, why)


def image_size(value: Any) -> tuple[int, int]:
    """``(width, height)``: two integers, each in :data:`IMAGE_SIDE_RANGE`."""
    lo, hi = IMAGE_SIDE_RANGE
    expected = f"(width, height), two integers in [{lo}, {hi}]"
    if type(value).__name__ == "ndarray" and getattr(value, "ndim", 0) == 1:
        value = value.tolist()  # a numpy pair: its elements as Python numbers (floats stay floats)
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != 2:
        raise TypeError(f"image_size must be {expected}, got {_show(value)}")
    if not all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in value):
        raise TypeError(f"image_size must be {expected}, got {_show(value)}")
    width, height = int(value[0]), int(value[1])
    if not (lo <= width <= hi and lo <= height <= hi):
        raise ValueError(f"image_size must be {expected}, got {_show(value)}")
    return width, height


def physics_rate(control_hz: float, substeps: int) -> None:
    """``control_hz * substeps`` must reach :data:`MIN_PHYSICS_HZ`."""
    if control_hz * substeps < MIN_PHYSICS_HZ:
        raise ValueError(
            f"control_hz * substeps (the physics rate) must be >= {MIN_PHYSICS_HZ:g} Hz so objects stay on the "
            f"table, got control_hz={control_hz:g} and substeps={substeps} ({control_hz * substeps:g} Hz); "
            f"raise substeps to at least {math.ceil(MIN_PHYSICS_HZ / control_hz)}"
        )


def display_available() -> bool:
    """Whether pybullet's GUI can open a window here (an X display is named by ``DISPLAY``)."""
    return bool(os.environ.get("DISPLAY"))


def render_mode(value: Any, modes: Sequence[str]) -> str | None:
    """None or one of ``modes``; "human" also needs a display (pybullet's GUI window)."""
    if value is not None and not isinstance(value, str):
        raise TypeError(f"render_mode must be None or one of {list(modes)}, got {_show(value)}")
    if value is not None and value not in modes:
        raise ValueError(f"render_mode must be None or one of {list(modes)}, got {_show(value)}")
    if value == "human" and not display_available():
        raise ValueError(
            "render_mode='human' opens the pybullet GUI and needs a display (DISPLAY is not set); "
            "use render_mode='rgb_array' to get the camera frames headless"
        )
    return value


def scene_type(name: str, value: Any) -> None:
    """A scene is a name (str) or a list/tuple of object specs; its content is checked by specs.py."""
    if not isinstance(value, (str, list, tuple)):
        raise TypeError(
            f"{name} must be a scene name (str) or a list of object spec dicts, got {type(value).__name__}: "
            f"{_show(value)}"
        )


def seed(value: Any) -> int | None:
    """None or a non-negative integer (numpy integers accepted) as an int."""
    if value is None:
        return None
    if not isinstance(value, numbers.Integral) or isinstance(value, bool):
        raise TypeError(f"seed must be None or a non-negative integer, got {_show(value)}")
    if int(value) < 0:
        raise ValueError(f"seed must be None or a non-negative integer, got {int(value)}")
    return int(value)


def reset_options(options: Any, known: Sequence[str]) -> dict[str, Any]:
    """``reset``'s options: None or a mapping with only the ``known`` keys; returns a plain dict copy."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise TypeError(
            f"options must be None or a dict with the key(s) {list(known)}, got {type(options).__name__}: "
            f"{_show(options)}"
        )
    unknown = [k for k in options if k not in known]
    if unknown:
        raise ValueError(f"unknown reset option(s) {sorted(map(str, unknown))}; the only option(s): {list(known)}")
    if "scene" in options:
        scene_type("options['scene']", options["scene"])
    return dict(options)
