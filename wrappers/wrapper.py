"""Beyond the paper: ``SelfPerception``, the hierarchical perception as a Gymnasium wrapper.

Any environment with a Dict observation holding a camera image and some proprioception can be
wrapped; the default ``sensors`` fit ``SelfDiscover-v0``.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .perception import Percept, PerceptionConfig, PerceptionStack
from .reward import IntrinsicReward
from .sensors import DEFAULT_SENSORS, OPTIONAL_DEFAULTS, SensorReader
from .validation import is_real

#: the usable map shows nothing on a pixel whose top-down P(self) is above this (the arm is never usable)
SELF_READ = 0.5

__all__ = ["SelfPerception", "DEFAULT_SENSORS", "OBJECT_COLUMNS"]

#: The columns of the ``objects`` observation, one row per working-memory slot (class docstring); a
#: column's index is ``OBJECT_COLUMNS.index(name)``.
OBJECT_COLUMNS: tuple[str, ...] = ("valid", "cx", "cy", "w", "h", "p_self", "p_usable", "p_moving")


def _check_image_size(h: int, w: int, config: PerceptionConfig) -> None:
    """Refuse an image the stack cannot work on: each side at least one visual-field node
    (``visual_field.decimation`` pixels), and the attention's working image (``attention.work_width``
    wide at most) at least two of its thinnest segments (``attention.min_thickness``) on each side."""
    d = config.visual_field.decimation
    thin = 2 * config.attention.min_thickness
    ww = min(w, config.attention.work_width)
    wh = round(h * ww / w) if w else 0
    if min(h, w) < d or min(ww, wh) < thin:
        raise ValueError(
            f"sensor 'image' of {w}x{h} pixels is smaller than the perception can use: each side must be at "
            f"least {d} pixels (one visual-field node, visual_field.decimation) and the working image at least "
            f"{thin} pixels (two attention.min_thickness), got a {ww}x{wh} working image"
        )


class SelfPerception(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Self-detection and object discovery from multisensory cues (Lanillos et al.), as a wrapper.

    Each step feeds the wrapped observation through the hierarchical model (``perception.py``):
    CUSUM arm motion P(B_M) (Eq. 1), noisy-OR touch P(T) (Eq. 2), bottom-up attention with a
    K-slot working memory, the velocity-aware self grid (Eqs. 6-8) with the top-down prior
    w P(S) + (1 - w) P(E), protoobject self (Eq. 3) and usability (Eq. 5, Table II).

    ## Arguments
    - ``env``: an env whose observation space is a ``spaces.Dict``.
    - ``sensors``: where each signal is, ``{"image", "motion", "force", "proximity", "ee_uv", "arm_uv",
      "depth"}`` -> an observation key or a callable of the observation (``"motion"`` may be a list of keys
      whose arrays are concatenated). ``None`` means the SelfDiscover-v0 keys (``arm_uv`` and ``depth``
      only if the env has them: ``depth`` with ``gym.make("SelfDiscover-v0", depth=True)``). Missing ``force`` / ``proximity`` means no touch (P(T) = 0); missing ``ee_uv`` means no line
      prior; ``arm_uv`` (n x 2 pixels of the arm's chain from the robot's kinematics) makes the top-down
      prior follow the arm and tells the interaction check (interaction.py) where the arm is; ``depth``
      (H x W metres) lets attention cut what stands on the table from it (``AttentionConfig.elevation``).
    - ``config``: a ``PerceptionConfig`` (frozen); ``None`` means the defaults.
    - ``intrinsic_weight``: returned reward = env reward + intrinsic_weight * intrinsic.
    - ``timings``: add the CPU seconds of this thread per layer (``time.thread_time``) to ``info["perception"]``.

    An image too small for the stack (a side under ``visual_field.decimation`` pixels, 5 by default, or
    a working image under ``2 * attention.min_thickness`` pixels a side) is refused with ``ValueError``
    when the wrapper is made.

    ## Bad observations (checked at every ``reset`` and ``step``, sensors.py)
    Rejected with ``ValueError`` naming the signal: a missing key, a failing sensor callable, a
    non-numeric value, an image that is not H x W x 3 uint8 of the first size, a motion / force /
    proximity array of another length than the first one, an ``ee_uv`` that is not two numbers.
    Tolerated (passed on unchanged, warned once per signal): NaN or infinite motion samples (ignored on
    their channel by the CUSUM, a dropped sample) and force / proximity cells (ignored by Eq. 2, a dead
    cell); a non-finite ``ee_uv`` means no line prior that frame.

    ## Added observation keys (the wrapped ones stay)
    - ``self_map`` float32 (1, Gh, Gw): P(self) per 5x5-pixel node, with top-down.
    - ``objects`` float32 (K, 8): per working-memory slot ``[valid, cx, cy, w, h, p_self, p_usable,
      p_moving]``, positions and sizes as fractions of the image.
    - ``body_moving``, ``touching`` float32 (1,): P(B_M), P(T).

    ## info
    - ``info["perception"]``: ``self_map``, ``self_map_visual`` (Gh, Gw); ``pixel_self``,
      ``pixel_self_visual`` (H, W) float32; ``p_body_moving``, ``p_touch`` floats; ``protoobjects``:
      a list of dicts ``slot, id, mask (H, W) bool, visible, p_self, p_usable, learned_usable, p_moving,
      bbox (x, y, w, h)`` for the valid slots (``visible`` False: remembered, not seen this frame, mask
      all False; ``learned_usable``: what has been learned of the protoobject, its ``p_usable`` or, while
      the slot may be the arm and ``p_usable`` is held at the prior, the P(usable) it had before);
      ``saliency`` (H, W) float32 in [0, 1]; ``usable_map`` (H, W) float32, each pixel the highest
      ``learned_usable`` of the protoobjects covering it, 0 where none does and where ``pixel_self`` > 0.5
      (what has been learned, never shown on the arm); ``v_m`` (Gh, Gw) motion evidence;
      ``reward_terms`` the raw intrinsic terms; with ``timings=True`` also ``timings``, CPU
      seconds per layer (off by default: the same seed and actions then give the same info, as
      Gymnasium's ``check_env`` requires).
    - ``info["intrinsic_reward"]``: the intrinsic part of the returned reward.

    ## Intrinsic reward (``config.reward``, reward.py), with H the binary entropy in bits
    - ``self_info``: mean_n H(P_{k-1}(S_n)) - mean_n H(P_k(S_n)) over the visual-field nodes.
    - ``usable_info``: sum_j H(P_{k-1}(U_j)) - H(P_k(U_j)) over protoobjects keeping their id.
    - ``certain_bonus``: +1 the first time a protoobject id's P(usable) exceeds each of
      ``certain_thresholds`` (0.5, 0.9).
    - ``touch_novelty`` (off by default): 1 / sqrt(1 + n) at the n-th touch onset (P(T) rising
      through 0.5).
    - ``new_knowledge`` (off by default; `selfdisc train`'s default until 0.4): per id, the gain of its
      "usable" certainty 1 - H(P(U)) over the best it had this episode (reward.py, docs/METHOD.md).
    r_int = sum of w_term * term over enabled terms; gains only when ``clip_negative``.

    Beliefs are reset on ``reset``; the wrapper has no randomness, so the same env episode gives the
    same perception bit for bit.
    """

    def __init__(
        self,
        env: gym.Env,
        sensors: dict[str, Any] | None = None,
        config: PerceptionConfig | None = None,
        intrinsic_weight: float = 1.0,
        timings: bool = False,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, sensors=sensors, config=config, intrinsic_weight=intrinsic_weight, timings=timings
        )
        super().__init__(env)
        if config is not None and not isinstance(config, PerceptionConfig):
            raise ValueError(f"config must be a PerceptionConfig, got {type(config).__name__}")
        self.config = config or PerceptionConfig()
        if not is_real(intrinsic_weight) or not math.isfinite(intrinsic_weight):
            raise ValueError(f"intrinsic_weight must be a finite number, got {intrinsic_weight!r}")
        self.intrinsic_weight = float(intrinsic_weight)
        if not isinstance(timings, bool):
            raise ValueError(f"timings must be True or False, got {timings!r}")
        self.timings = timings
        space = env.observation_space
        if not isinstance(space, spaces.Dict):
            raise ValueError(
                f"SelfPerception needs a Dict observation space, got {type(space).__name__}; wrap the env "
                "so that it returns a dict (e.g. gymnasium.wrappers.AddRenderObservation(render_only=False))"
            )
        if sensors is None:  # the SelfDiscover keys; an optional one the env lacks is left out
            sensors = {k: v for k, v in DEFAULT_SENSORS.items() if k not in OPTIONAL_DEFAULTS or v in space.spaces}
        self.reader = SensorReader(dict(sensors), space)
        self.sensors = self.reader.sensors
        self._image_shape = self.reader.image_shape
        self._n_motion = self.reader.n_motion
        h, w = self._image_shape
        _check_image_size(h, w, self.config)
        self.stack: PerceptionStack | None = None
        if self._n_motion is not None:
            self.stack = PerceptionStack((h, w), self._n_motion, self.config)
        d = self.config.visual_field.decimation
        gh, gw = -(-h // d), -(-w // d)
        k = self.config.attention.n_slots
        added = {
            "self_map": spaces.Box(0.0, 1.0, (1, gh, gw), np.float32),
            "objects": spaces.Box(0.0, 1.0, (k, len(OBJECT_COLUMNS)), np.float32),
            "body_moving": spaces.Box(0.0, 1.0, (1,), np.float32),
            "touching": spaces.Box(0.0, 1.0, (1,), np.float32),
        }
        clash = [name for name in added if name in space.spaces]
        if clash:
            raise ValueError(f"observation already has key(s) {clash} that SelfPerception adds")
        self.observation_space = spaces.Dict({**space.spaces, **added})
        self.rewarder = IntrinsicReward(self.config.reward)

    # -- per step ------------------------------------------------------------------------------
    def _perceive(self, obs: dict[str, Any]) -> Percept:
        sig = self.reader.read(obs)
        if self.stack is None:
            self.stack = PerceptionStack(self._image_shape, sig.motion.size, self.config)
        return self.stack.step(sig.image, sig.motion, sig.force, sig.proximity, sig.ee_uv, sig.arm_uv, sig.depth)

    def _augment(self, obs: dict[str, Any], p: Percept) -> dict[str, Any]:
        h, w = self._image_shape
        v = p.valid
        bb = p.bbox
        columns = {
            "valid": v,
            "cx": p.centroid[:, 0] / w,
            "cy": p.centroid[:, 1] / h,
            "w": bb[:, 2] / w,
            "h": bb[:, 3] / h,
            "p_self": p.p_self,
            "p_usable": p.p_usable,
            "p_moving": p.p_moving,
        }
        table = np.stack([np.asarray(columns[name], dtype=np.float64) for name in OBJECT_COLUMNS], axis=1)
        objects = np.where(v[:, None], table, 0.0).astype(np.float32)
        out = dict(obs)
        out["self_map"] = p.self_map.astype(np.float32)[None]
        out["objects"] = np.clip(objects, 0.0, 1.0)
        out["body_moving"] = np.array([p.p_body_moving], dtype=np.float32)
        out["touching"] = np.array([p.p_touch], dtype=np.float32)
        return out

    @staticmethod
    def _info(p: Percept, terms: dict[str, float]) -> dict[str, Any]:
        shape = p.pixel_self.shape
        # A slot remembered but not seen this frame covers no pixel: an all-False (H, W) mask, so every
        # mask has the image's shape as the contract says; ``visible`` tells the two cases apart.
        protos = [
            {
                "slot": int(i),
                "id": int(p.ids[i]),
                "mask": p.masks[i] if p.masks[i].shape == shape else np.zeros(shape, dtype=bool),
                "visible": p.masks[i].shape == shape,
                "p_self": float(p.p_self[i]),
                "p_usable": float(p.p_usable[i]),
                "learned_usable": float(p.learned_usable[i]),
                "p_moving": float(p.p_moving[i]),
                "bbox": tuple(int(x) for x in p.bbox[i]),
            }
            for i in np.flatnonzero(p.valid)
        ]
        # each pixel the highest learned P(usable) of the masks covering it, none on what reads self
        usable = np.zeros(shape, dtype=np.float32)
        for i in np.flatnonzero(p.valid):
            m = p.masks[i]
            if m.shape == shape:
                usable[m] = np.maximum(usable[m], np.float32(p.learned_usable[i]))
        usable[p.pixel_self > SELF_READ] = 0.0
        return {
            "self_map": p.self_map.astype(np.float32),
            "self_map_visual": p.self_map_visual.astype(np.float32),
            "pixel_self": p.pixel_self,
            "pixel_self_visual": p.pixel_self_visual.astype(np.float32),
            "p_body_moving": p.p_body_moving,
            "p_touch": p.p_touch,
            "protoobjects": protos,
            "saliency": p.saliency,
            "usable_map": usable,
            "v_m": p.v_m.astype(np.float32),
            "reward_terms": dict(terms),
        }

    @property
    def protoobject_ids(self) -> np.ndarray:
        """(K,) int64: the id of the protoobject in each working-memory slot (-1: empty), as of the last
        observation; the same ids as ``info["perception"]["protoobjects"]``, kept through occlusions by
        re-identification. An agent can remember what it did to which protoobject by them."""
        if self.stack is None:  # nothing perceived yet
            return np.full(self.config.attention.n_slots, -1, dtype=np.int64)
        att = self.stack.attention
        return np.where(att.valid, att.ids, -1).astype(np.int64)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        if self.stack is not None:
            self.stack.reset()
        self.rewarder.reset()
        p = self._perceive(obs)
        _, terms = self.rewarder(p.self_map_visual, p.ids[p.valid], p.p_usable[p.valid], p.p_touch)
        info = dict(info)
        info["perception"] = self._info(p, terms)
        if self.timings:
            info["perception"]["timings"] = dict(p.timings)
        info["intrinsic_reward"] = 0.0
        return self._augment(obs, p), info

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        p = self._perceive(obs)
        intrinsic, terms = self.rewarder(p.self_map_visual, p.ids[p.valid], p.p_usable[p.valid], p.p_touch)
        info = dict(info)
        info["perception"] = self._info(p, terms)
        if self.timings:
            info["perception"]["timings"] = dict(p.timings)
        info["intrinsic_reward"] = float(intrinsic)
        total = float(reward) + self.intrinsic_weight * float(intrinsic)
        return self._augment(obs, p), total, terminated, truncated, info
