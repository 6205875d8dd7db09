"""Beyond the paper: where each signal is in an observation, and its checks at construction and per step.

``SensorReader`` maps the seven signals of the stack (``image``, ``motion``, ``force``, ``proximity``,
``ee_uv``, ``arm_uv``, ``depth``) to observation keys or callables and reads them from each observation. What it does with a
bad observation, per signal (the rule of ``SelfPerception``'s docstring):

| signal | rejected with ``ValueError`` | tolerated |
|---|---|---|
| every one | a missing key, a callable that fails, a value that is not numeric | an optional signal left out of ``sensors`` |
| image | not H x W x 3 uint8, or a size other than the first one | |
| motion | a length other than the first one | a NaN / infinite sample: ignored on its channel (a dropped sample; warned once) |
| force, proximity | a length other than the first one | a NaN / infinite cell: ignored (a dead cell, q = 1 in Eq. 2; warned once) |
| ee_uv | not two numbers | NaN / infinity: no line prior this frame (the end effector's pixel is unknown) |
| arm_uv | not n x 2 numbers (n >= 2) | NaN / infinity in a point: the segments through it are left out |
| depth | not H x W numbers (the image's size) | NaN / infinity / <= 0: that pixel's depth is unknown (never elevated) |

"The first one" is the size of the observation space's entry, or of the first observation for a
callable. Nothing is modified: tolerated values are passed on and the layers ignore them.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

__all__ = ["SensorReader", "Signals", "DEFAULT_SENSORS", "KNOWN", "OPTIONAL_DEFAULTS"]

Sensor = str | Callable[[dict[str, Any]], np.ndarray]

#: Where each signal is in SelfDiscover-v0's observation.
DEFAULT_SENSORS: dict[str, Any] = {
    "image": "image",
    "motion": "accel",
    "force": "force",
    "proximity": "proximity",
    "ee_uv": "ee_uv",
    "arm_uv": "arm_uv",
    "depth": "depth",
}
KNOWN = ("image", "motion", "force", "proximity", "ee_uv", "arm_uv", "depth")
#: Signals a default sensor may miss from the observation (then left out, as if not given).
OPTIONAL_DEFAULTS = ("arm_uv", "depth")


@dataclass
class Signals:
    """One observation's signals, checked."""

    image: np.ndarray  # (H, W, 3) uint8
    motion: np.ndarray  # (n,) float64
    force: np.ndarray | None
    proximity: np.ndarray | None
    ee_uv: np.ndarray | None  # (2,) float64
    arm_uv: np.ndarray | None = None  # (n, 2) float64, the arm's chain from the robot's kinematics
    depth: np.ndarray | None = None  # (H, W) float32 metres along the optical axis (NaN: unknown)


def _many(name: str, src: Any) -> bool:
    return name == "motion" and isinstance(src, Sequence) and not isinstance(src, str)


class SensorReader:
    """Reads and checks the stack's signals from observations of one Dict observation space."""

    def __init__(self, sensors: dict[str, Any], space: spaces.Dict) -> None:
        self.sensors = self._check_sensors(sensors, space)
        self.image_shape = self._image_size(space)
        self.n_motion = self._motion_size(space)
        self._lengths: dict[str, int] = {} if self.n_motion is None else {"motion": self.n_motion}
        for name in ("force", "proximity"):
            src = self.sensors.get(name)
            sub = space.spaces[src] if isinstance(src, str) else None
            if isinstance(sub, spaces.Box):
                self._lengths[name] = int(np.prod(sub.shape))
        self._warned: set[str] = set()

    # -- construction ----------------------------------------------------------------------------
    @staticmethod
    def _check_sensors(sensors: dict[str, Any], space: spaces.Dict) -> dict[str, Any]:
        unknown = [k for k in sensors if k not in KNOWN]
        if unknown:
            raise ValueError(f"unknown sensors {unknown}; expected keys among {list(KNOWN)}")
        if "image" not in sensors or "motion" not in sensors:
            raise ValueError("sensors must give 'image' (HxWx3 uint8) and 'motion' (float arrays)")
        for name, src in sensors.items():
            for s in src if _many(name, src) else [src]:
                if callable(s):
                    continue
                if not isinstance(s, str):
                    raise ValueError(f"sensors[{name!r}] must be an observation key or a callable, got {s!r}")
                if s not in space.spaces:
                    raise ValueError(
                        f"sensors[{name!r}] = {s!r} is not a key of the observation (keys: {sorted(space.spaces)})"
                    )
        return sensors

    def _image_size(self, space: spaces.Dict) -> tuple[int, int]:
        src = self.sensors["image"]
        if callable(src):  # checked on a sample of the space
            shape = check_image(np.asarray(src(space.sample()))).shape
            return int(shape[0]), int(shape[1])
        sub = space.spaces[src]
        if not isinstance(sub, spaces.Box) or len(sub.shape) != 3 or sub.shape[2] != 3 or sub.dtype != np.uint8:
            raise ValueError(
                f"sensor 'image' = observation[{src!r}] must be an HxWx3 uint8 image, got "
                f"{getattr(sub, 'shape', None)} {getattr(sub, 'dtype', None)}"
            )
        return int(sub.shape[0]), int(sub.shape[1])

    def _motion_size(self, space: spaces.Dict) -> int | None:
        src = self.sensors["motion"]
        n = 0
        for s in src if _many("motion", src) else [src]:
            if callable(s):
                return None  # sized on the first observation
            sub = space.spaces[s]
            if not isinstance(sub, spaces.Box) or not np.issubdtype(sub.dtype, np.floating):
                raise ValueError(f"observation[{s!r}] (sensor 'motion') must be a float Box, got {sub}")
            n += int(np.prod(sub.shape))
        if n == 0:
            raise ValueError("sensor 'motion' has no channels")
        return n

    # -- per observation -------------------------------------------------------------------------
    def _get(self, obs: dict[str, Any], name: str, src: Any) -> Any:
        if callable(src):
            try:
                return src(obs)
            except Exception as error:  # a sensor's own failure, named
                raise ValueError(f"sensor {name!r}: its callable failed on this observation: {error!r}") from error
        if src not in obs:
            raise ValueError(f"observation has no key {src!r} (sensor {name!r}); its keys: {sorted(obs)}")
        return obs[src]

    def _numbers(self, name: str, value: Any) -> np.ndarray:
        arr = np.asarray(value)
        if not (np.issubdtype(arr.dtype, np.number) or arr.dtype == np.bool_):
            raise ValueError(f"sensor {name!r} must give numbers, got {arr.dtype} {value!r:.80}")
        return arr

    def _warn_non_finite(self, name: str, arr: np.ndarray, what: str) -> None:
        if name not in self._warned and not np.all(np.isfinite(arr)):
            self._warned.add(name)
            warnings.warn(f"sensor {name!r} gave non-finite values; {what} (warned once)", RuntimeWarning, stacklevel=4)

    def _sized(self, name: str, arr: np.ndarray) -> np.ndarray:
        n = self._lengths.setdefault(name, arr.size)
        if arr.size != n:
            raise ValueError(f"sensor {name!r} must give {n} values (as before), got {arr.size} (shape {arr.shape})")
        return arr

    def read(self, obs: dict[str, Any]) -> Signals:
        """The checked signals of one observation (see the module docstring for what is rejected)."""
        if not isinstance(obs, dict):
            raise ValueError(f"SelfPerception needs a dict observation, got {type(obs).__name__}")
        img = check_image(np.asarray(self._get(obs, "image", self.sensors["image"])))
        if img.shape[:2] != self.image_shape:
            raise ValueError(f"sensor 'image' changed size: expected {self.image_shape}, got {img.shape[:2]}")
        src = self.sensors["motion"]
        parts = [self._numbers("motion", self._get(obs, "motion", s)) for s in (src if _many("motion", src) else [src])]
        motion = np.concatenate([np.asarray(p, dtype=np.float64).reshape(-1) for p in parts])
        if motion.size == 0:
            raise ValueError("sensor 'motion' returned no channels")
        self._sized("motion", motion)
        self._warn_non_finite("motion", motion, "those samples are ignored on their channels")
        return Signals(
            img,
            motion,
            self._cells(obs, "force"),
            self._cells(obs, "proximity"),
            self._ee_uv(obs),
            self._arm_uv(obs),
            self._depth(obs),
        )

    def _optional(self, obs: dict[str, Any], name: str) -> Any:
        """The raw value of an optional signal, or None when it is not among the sensors (or gives None)."""
        src = self.sensors.get(name)
        return None if src is None else self._get(obs, name, src)

    def _cells(self, obs: dict[str, Any], name: str) -> np.ndarray | None:
        val = self._optional(obs, name)
        if val is None:
            return None
        arr = self._sized(name, self._numbers(name, val))
        self._warn_non_finite(name, arr, "those cells are ignored (no touch evidence)")
        return arr

    def _ee_uv(self, obs: dict[str, Any]) -> np.ndarray | None:
        val = self._optional(obs, "ee_uv")
        if val is None:
            return None
        ee = np.asarray(self._numbers("ee_uv", val), dtype=np.float64).reshape(-1)
        if ee.shape != (2,):
            raise ValueError(f"sensor 'ee_uv' must give 2 numbers (u, v), got shape {ee.shape}")
        return ee

    def _arm_uv(self, obs: dict[str, Any]) -> np.ndarray | None:
        val = self._optional(obs, "arm_uv")
        if val is None:
            return None
        arm = np.asarray(self._numbers("arm_uv", val), dtype=np.float64)
        if arm.ndim != 2 or arm.shape[1] != 2 or arm.shape[0] < 2:
            raise ValueError(f"sensor 'arm_uv' must give n x 2 numbers (n >= 2 points u, v), got shape {arm.shape}")
        return arm

    def _depth(self, obs: dict[str, Any]) -> np.ndarray | None:
        val = self._optional(obs, "depth")
        if val is None:
            return None
        depth = np.asarray(self._numbers("depth", val), dtype=np.float32)
        if depth.shape != self.image_shape:
            raise ValueError(f"sensor 'depth' must give the image's {self.image_shape} depths, got shape {depth.shape}")
        if not (np.isfinite(depth) & (depth > 0)).all():  # unknown pixels (a sensor's holes): NaN, never elevated
            depth = np.where(np.isfinite(depth) & (depth > 0), depth, np.float32(np.nan))
        return depth


def check_image(img: np.ndarray) -> np.ndarray:
    """``img`` if it is an H x W x 3 uint8 image, else ValueError."""
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise ValueError(f"sensor 'image' must be an HxWx3 uint8 image, got shape {img.shape} dtype {img.dtype}")
    return img
