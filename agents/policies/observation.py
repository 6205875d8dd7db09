"""What a learned policy sees: the perception outputs and proprioception, never raw pixels.

`PolicyObservation` is the one place that decides the policy's input. It keeps, from the observation of
`SelfPerception` (see ``docs/ARCHITECTURE.md``, "Contract: the wrapper"):

- ``self_map`` (1, Gh, Gw): P(self) per grid node with top-down (the paper's Eqs. 6-8 plus section IV-C),
- ``objects`` (K, 8): the working memory's rows ``[valid, cx, cy, w, h, p_self, p_usable, p_moving]``
  (Eqs. 3 and 5),
- ``body_moving`` (1,) and ``touching`` (1,): P(B_M) (Eq. 1) and P(T) (Eq. 2),
- ``joint_pos`` and ``joint_vel`` (n_joints,), and ``ee_uv`` (2,): the robot's own kinematics.

The self map is average-pooled over ``map_pool`` x ``map_pool`` nodes (default 2: (1, 12, 16) at
160x120), which keeps the policy network and the shipped model small. Joint positions and velocities
are rescaled from their Box bounds to [-1, 1] when the bounds are finite,
and the end effector's pixel becomes a fraction of the image (the unit of the object table's ``cx``,
``cy``), clipped to [-1, 2] because it may lie outside the image. Everything is float32, so
Stable-Baselines3's ``MultiInputPolicy`` flattens each key into its MLP (``CombinedExtractor``; float
maps are not treated as images). Ground truth from ``info`` never enters.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

#: Keys the policy observes by default, in this order.
POLICY_KEYS: tuple[str, ...] = (
    "self_map",
    "objects",
    "body_moving",
    "touching",
    "joint_pos",
    "joint_vel",
    "ee_uv",
)
#: Keys rescaled from their finite Box bounds to [-1, 1].
_BOUNDED_KEYS = ("joint_pos", "joint_vel")
#: Range of the end effector's pixel as a fraction of the image (it may be out of view).
_EE_RANGE = (-1.0, 2.0)
#: Default pooling of the self map (nodes per side averaged into one policy input).
MAP_POOL = 2


class ObservationMap:
    """The policy's input from one `SelfPerception` observation: the keys kept, pooled and rescaled.

    Built from an observation space alone (no env), so that a loaded policy maps observations without
    a wrapper; `PolicyObservation` is the same map as a gymnasium wrapper (see it for the arguments).
    """

    def __init__(
        self, space: spaces.Space, keys: tuple[str, ...] | list[str] = POLICY_KEYS, map_pool: int = MAP_POOL
    ) -> None:
        if not isinstance(map_pool, int) or map_pool < 1:
            raise ValueError(f"PolicyObservation: map_pool must be a positive integer, got {map_pool!r}")
        self.map_pool = map_pool
        if not isinstance(space, spaces.Dict):
            raise ValueError(f"PolicyObservation: observation_space must be a Dict, got {type(space).__name__}")
        keys = tuple(keys)
        if not keys:
            raise ValueError("PolicyObservation: keys must name at least one observation key")
        missing = [k for k in keys if k not in space.spaces]
        if missing:
            raise ValueError(
                f"PolicyObservation: observation keys {missing} missing; expected the SelfPerception keys "
                f"{list(POLICY_KEYS)}, got {list(space.spaces)}"
            )
        self.keys = keys
        self._scale: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        out: dict[str, spaces.Space] = {}
        for key in keys:
            sub = space.spaces[key]
            if not isinstance(sub, spaces.Box):
                raise ValueError(f"PolicyObservation: observation key {key!r} must be a Box, got {type(sub).__name__}")
            if key == "image":
                out[key] = sub  # uint8 image, left to SB3's NatureCNN
            elif key == "self_map" and map_pool > 1:
                c, gh, gw = sub.shape
                if gh % map_pool or gw % map_pool:
                    raise ValueError(
                        f"PolicyObservation: map_pool={map_pool} must divide the self map's {gh}x{gw} nodes"
                    )
                out[key] = spaces.Box(0.0, 1.0, (c, gh // map_pool, gw // map_pool), np.float32)
            elif key == "ee_uv":
                height, width = self._image_size(space)
                self._scale[key] = (np.zeros(2, np.float32), np.array([width, height], np.float32))
                out[key] = spaces.Box(*_EE_RANGE, shape=sub.shape, dtype=np.float32)
            elif key in _BOUNDED_KEYS and np.all(np.isfinite(sub.low)) and np.all(np.isfinite(sub.high)):
                centre = ((sub.high + sub.low) / 2).astype(np.float32)
                half = np.maximum((sub.high - sub.low) / 2, 1e-6).astype(np.float32)
                self._scale[key] = (centre, half)
                out[key] = spaces.Box(-1.0, 1.0, shape=sub.shape, dtype=np.float32)
            else:
                out[key] = spaces.Box(
                    sub.low.astype(np.float32), sub.high.astype(np.float32), shape=sub.shape, dtype=np.float32
                )
        self.observation_space = spaces.Dict(out)

    @staticmethod
    def _image_size(space: spaces.Dict) -> tuple[int, int]:
        """(height, width) of the camera image, from the ``image`` key (the unit of ``ee_uv``)."""
        image = space.spaces.get("image")
        shape = None if image is None else image.shape
        if shape is None or len(shape) != 3:
            raise ValueError("PolicyObservation: 'ee_uv' needs an 'image' key of shape (H, W, 3) to scale it")
        return int(shape[0]), int(shape[1])

    def observation(self, observation: dict[str, Any]) -> dict[str, np.ndarray]:
        """The policy's input for one observation of the wrapped env (fresh arrays, float32)."""
        out: dict[str, np.ndarray] = {}
        for key in self.keys:
            value = np.asarray(observation[key])
            if key == "image":
                out[key] = value.copy()
                continue
            value = value.astype(np.float32, copy=True)
            if key == "self_map" and self.map_pool > 1:
                c, gh, gw = value.shape
                k = self.map_pool
                value = value.reshape(c, gh // k, k, gw // k, k).mean(axis=(2, 4))
            if key in self._scale:
                offset, scale = self._scale[key]
                value = (value - offset) / scale
            box = self.observation_space.spaces[key]
            assert isinstance(box, spaces.Box)
            out[key] = np.clip(value, box.low, box.high).astype(np.float32)
        return out


class PolicyObservation(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Reduce the `SelfPerception` observation to the policy's input (a Dict of float32 Boxes).

    Args:
        env: an env whose observation is the `SelfPerception` Dict (it must hold every key of ``keys``).
        keys: the observation keys to keep (default: ``POLICY_KEYS``); ``"image"`` is accepted for a pixel
            policy, and ``"pushed"`` (added by a driver with a push memory, ``controllers.py``) for
            `SlotPolicy`, but neither is a default.
        map_pool: the self map's pooling factor (1: none); the map's sides must be divisible by it.

    Raises:
        ValueError: the observation space is not a Dict, a key is missing or not a Box, or ``map_pool``
            does not divide the self map.
    """

    def __init__(self, env: gym.Env, keys: tuple[str, ...] | list[str] = POLICY_KEYS, map_pool: int = MAP_POOL) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, keys=keys, map_pool=map_pool)
        super().__init__(env)
        self.map = ObservationMap(env.observation_space, keys, map_pool)
        self.keys, self.map_pool = self.map.keys, self.map.map_pool
        self.observation_space = self.map.observation_space

    def observation(self, observation: dict[str, Any]) -> dict[str, np.ndarray]:
        """The policy's input for one observation of the wrapped env (fresh arrays, float32)."""
        return self.map.observation(observation)
