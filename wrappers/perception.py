"""The hierarchical model of the paper (Fig. 1) composed from its layers, on plain arrays.

Per frame (METHOD.md "The three layers"):

    motion channels --CUSUM, Eq. 1--> P(B_M)          force, proximity --Eq. 2--> P(T)
    image --attention--> protoobjects (working memory), O_M per protoobject, V_M per grid node
    layer 1  visual field  P(S) per node (Eqs. 6-8) and with top-down w P(S) + (1 - w) P(E)
    layer 2  protoobjects  P(self) per protoobject (Eq. 3, fed by layer 1 under its mask)
    layer 3  object use    P(usable) per protoobject (Eq. 5, Table II)

``PerceptionStack`` owns one instance of each layer; it is deterministic (no randomness at all) and
``reset`` forgets every belief. ``SelfPerception`` (wrapper.py) adapts it to Gymnasium.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import cv2
import numpy as np

from .attention import Attention, AttentionConfig
from .cusum import ArmMotionFilter, MotionConfig
from .protoobject import ProtoobjectConfig, protoobject_self_update
from .reward import RewardConfig
from .touch import TouchConfig, touch_probability
from .usability import UsabilityConfig, usability_gate, usability_tensor, usability_update
from .visual_field import TopDownConfig, VisualField, VisualFieldConfig, combine_top_down

__all__ = ["PerceptionConfig", "PerceptionStack", "Percept", "LAYERS"]

#: Names of the timed stages, in order.
LAYERS = ("motion", "touch", "attention", "visual_field", "protoobject", "top_down", "usability")


@dataclass(frozen=True)
class PerceptionConfig:
    """All parameters of the perception stack, one frozen dataclass per layer."""

    motion: MotionConfig = field(default_factory=MotionConfig)  # Eq. 1, cusum.py
    touch: TouchConfig = field(default_factory=TouchConfig)  # Eq. 2, touch.py
    attention: AttentionConfig = field(default_factory=AttentionConfig)  # section III-B, attention.py
    visual_field: VisualFieldConfig = field(default_factory=VisualFieldConfig)  # Eqs. 6-8
    top_down: TopDownConfig = field(default_factory=TopDownConfig)  # section IV-C, visual_field.py
    protoobject: ProtoobjectConfig = field(default_factory=ProtoobjectConfig)  # Eq. 3, protoobject.py
    usability: UsabilityConfig = field(default_factory=UsabilityConfig)  # Eq. 5, usability.py
    reward: RewardConfig = field(default_factory=RewardConfig)  # intrinsic reward, reward.py


@dataclass
class Percept:
    """The stack's state after one frame."""

    self_map: np.ndarray  # (Gh, Gw) with top-down
    self_map_visual: np.ndarray  # (Gh, Gw) visual field only
    pixel_self: np.ndarray  # (H, W) float32 with top-down
    pixel_self_visual: np.ndarray  # (H, W) float32 visual field only
    p_body_moving: float
    p_touch: float
    valid: np.ndarray  # (K,) bool
    ids: np.ndarray  # (K,) int
    masks: list[np.ndarray]  # K (H, W) bool masks (empty arrays for invalid slots)
    bbox: np.ndarray  # (K, 4) pixels
    centroid: np.ndarray  # (K, 2) pixels
    p_self: np.ndarray  # (K,)
    p_usable: np.ndarray  # (K,)
    p_moving: np.ndarray  # (K,)
    saliency: np.ndarray  # (H, W) float32
    v_m: np.ndarray  # (Gh, Gw) visual motion evidence per node
    timings: dict[str, float]  # seconds per stage (LAYERS)


class PerceptionStack:
    """The paper's three-layer model with its signal front ends for one image size."""

    def __init__(self, image_shape: tuple[int, int], n_motion: int,
                 config: PerceptionConfig | None = None) -> None:
        self.config = config or PerceptionConfig()
        self.h, self.w = int(image_shape[0]), int(image_shape[1])
        d = self.config.visual_field.decimation
        self.grid_shape = (-(-self.h // d), -(-self.w // d))
        self._pad = (self.grid_shape[0] * d - self.h, self.grid_shape[1] * d - self.w)
        self.motion = ArmMotionFilter(n_motion, self.config.motion) if n_motion > 0 else None
        self.attention = Attention((self.h, self.w), self.config.attention)
        self.field = VisualField(self.grid_shape, self.config.visual_field)
        po = self.config.protoobject
        self._u_tensor = usability_tensor(
            self.config.usability, (po.p_move_self_body_still, po.p_move_self_body_moving))
        vv, uu = np.mgrid[0 : self.grid_shape[0], 0 : self.grid_shape[1]].astype(np.float64)
        self._uu, self._vv = (uu + 0.5) * d, (vv + 0.5) * d  # node centres in pixels
        td = self.config.top_down
        self._line_start = (td.line_start[0] * self.w, td.line_start[1] * self.h)
        # node centres relative to the line start (the prior of _line reads them every frame)
        self._uu0, self._vv0 = self._uu - self._line_start[0], self._vv - self._line_start[1]
        self._sigma_px = td.sigma * self.w
        self.reset()

    def reset(self) -> None:
        k = self.config.attention.n_slots
        if self.motion is not None:
            self.motion.reset()
        self.attention.reset()
        self.field.reset()
        self.p_self = np.full(k, self.config.protoobject.prior)
        self.p_usable = np.full(k, self.config.usability.prior)
        self.p_body_moving = float(self.config.motion.prior) if self.motion is not None else 0.0
        self._touch_hist = np.zeros(self.config.touch.hold_frames)
        self._out_frames = np.zeros(k, dtype=np.int64)
        self._self_motion = np.zeros(k)
        # beliefs of each protoobject id last seen: p_self, p_usable, outbody frames, self motion
        self._beliefs: dict[int, tuple[float, float, int, float]] = {}

    # -- helpers ---------------------------------------------------------------------------------
    def _pool(self, pix: np.ndarray) -> np.ndarray:
        gh, gw = self.grid_shape
        pooled = cv2.resize(pix.astype(np.float32, copy=False), (gw, gh), interpolation=cv2.INTER_AREA)
        return pooled.astype(np.float64)

    def _upsample(self, grid: np.ndarray, size: tuple[int, int]) -> np.ndarray:
        d = self.config.visual_field.decimation
        gh, gw = self.grid_shape
        h, w = size
        up = cv2.resize(grid.astype(np.float32), (round(gw * d * w / self.w), round(gh * d * h / self.h)),
                        interpolation=cv2.INTER_LINEAR)
        return up[:h, :w]

    def _line(self, ee_uv: np.ndarray | None) -> np.ndarray:
        """Gaussian of the distance of each grid node centre to the base-to-end-effector segment."""
        if ee_uv is None or not np.all(np.isfinite(ee_uv)):
            return np.zeros(self.grid_shape)
        u0, v0 = self._line_start
        du, dv = float(ee_uv[0]) - u0, float(ee_uv[1]) - v0
        seg2 = du * du + dv * dv
        if seg2 > 0:
            t = np.clip((self._uu0 * du + self._vv0 * dv) / seg2, 0.0, 1.0)
        else:
            t = np.zeros_like(self._uu)
        d2 = (self._uu0 - t * du) ** 2 + (self._vv0 - t * dv) ** 2
        return np.exp(-d2 / (2.0 * self._sigma_px ** 2))

    # -- per frame -------------------------------------------------------------------------------
    def step(self, image: np.ndarray, motion: np.ndarray | None, force: np.ndarray | None,
             proximity: np.ndarray | None, ee_uv: np.ndarray | None) -> Percept:
        cfg = self.config
        tm: dict[str, float] = {}
        t0 = time.perf_counter()
        if self.motion is not None and motion is not None:
            self.p_body_moving = self.motion.update(motion)
        t1 = time.perf_counter()
        tm["motion"] = t1 - t0
        p_touch = touch_probability(force, proximity, cfg.touch) if (
            force is not None or proximity is not None) else 0.0
        self._touch_hist[1:] = self._touch_hist[:-1].copy()  # newest first
        self._touch_hist[0] = p_touch
        p_touch_held = float(self._touch_hist.max())
        t2 = time.perf_counter()
        tm["touch"] = t2 - t1

        att = self.attention.update(image)
        labels = att.labels_work
        n_lab = int(labels.max()) + 1
        om_label = att.segment_moving[:n_lab].astype(np.float32)  # a copy
        seen = att.valid & (att.segment > 0)
        om_label[att.segment[seen]] = np.maximum(om_label[att.segment[seen]], att.p_moving[seen])
        v_pix = np.maximum(att.motion, om_label.take(labels))  # take: a faster gather
        v_m = self._pool(v_pix)
        t3 = time.perf_counter()
        tm["attention"] = t3 - t2

        p_s = self.field.update(v_m, self.p_body_moving)
        pix_vis = self._upsample(p_s, (self.h, self.w))
        work_vis = self._upsample(p_s, labels.shape)
        t4 = time.perf_counter()
        tm["visual_field"] = t4 - t3

        # layer 2: Eq. 3, low-level evidence = mean visual-field P(S) under each mask
        flat = labels.ravel()
        cnt = np.bincount(flat, minlength=n_lab)
        mean_s = np.bincount(flat, weights=work_vis.ravel().astype(np.float64), minlength=n_lab)
        mean_s = mean_s / np.maximum(cnt, 1)
        p_vis = np.where(seen, mean_s[att.segment], 0.5)
        po_cfg = cfg.protoobject
        start = p_vis if po_cfg.start_from_visual_field else np.full_like(p_vis, po_cfg.prior)
        self.p_self[att.new] = np.clip(start[att.new], po_cfg.p_min, po_cfg.p_max)
        self.p_usable[att.new] = cfg.usability.prior
        back = np.flatnonzero(att.restored) if len(att.restored) else np.zeros(0, dtype=np.int64)
        if cfg.attention.recall_beliefs:
            for i in back:  # a re-identified protoobject takes back its beliefs
                self.p_self[i], self.p_usable[i] = self._beliefs[int(att.ids[i])][:2]
        upd = protoobject_self_update(self.p_self, att.p_moving, self.p_body_moving, p_touch_held, p_vis,
                                      cfg.protoobject)
        self.p_self = np.where(seen, upd, self.p_self)
        self.p_self[~att.valid] = cfg.protoobject.prior
        t5 = time.perf_counter()
        tm["protoobject"] = t5 - t4

        # top-down P(E): line prior and self protoobject masks (section IV-C)
        td = cfg.top_down
        p_e = td.floor + (td.line_peak - td.floor) * self._line(ee_uv)
        p_e = self._upsample(p_e, (self.h, self.w))
        self_seg = seen & (self.p_self > td.kappa)
        if self_seg.any():
            lut = np.zeros(n_lab, dtype=np.float32)
            lut[att.segment[self_seg]] = td.mask_peak
            p_e = np.maximum(p_e, lut.take(att.labels))
        pix_td = combine_top_down(pix_vis, p_e, td).astype(np.float32, copy=False)
        self_map = self._pool(pix_td)
        t6 = time.perf_counter()
        tm["top_down"] = t6 - t5

        # layer 3: Eq. 5
        upd_u = usability_update(self.p_usable, self.p_body_moving, p_touch_held, att.p_moving, self.p_self,
                                 self._u_tensor, cfg.usability)
        # outbody by its own cue: still (and untouched) while the arm moved, frames counted per slot
        fresh = att.new | ~att.valid
        self._out_frames[fresh] = 0
        self._self_motion[fresh] = 0.0
        for i in back:
            self._out_frames[i], self._self_motion[i] = self._beliefs[int(att.ids[i])][2:]
        quiet = seen & (att.p_moving < 0.5) & (self.p_body_moving > 0.5) & (p_touch_held < 0.5)
        self._out_frames += quiet
        # moved with the arm while it touched nothing: the self cue of Eq. 3, not a push
        with_arm = np.where(seen, att.p_moving, 0.0) * self.p_body_moving * (1.0 - p_touch_held)
        self._self_motion = cfg.usability.self_motion_decay * self._self_motion + with_arm
        gated = usability_gate(self.p_usable, upd_u, att.age, self._out_frames, self._self_motion,
                               cfg.usability)
        self.p_usable = np.where(seen, gated, self.p_usable)
        self.p_usable[~att.valid] = cfg.usability.prior
        # K slots, kept for re-identification (tolist: the Python numbers of float() / int(), at once)
        ids, ps, pu = att.ids.tolist(), self.p_self.tolist(), self.p_usable.tolist()
        out, sm = self._out_frames.tolist(), self._self_motion.tolist()
        for i in np.flatnonzero(att.valid).tolist():
            self._beliefs[ids[i]] = (ps[i], pu[i], out[i], sm[i])
        tm["usability"] = time.perf_counter() - t6

        return Percept(
            self_map=self_map, self_map_visual=p_s.copy(), pixel_self=pix_td,
            pixel_self_visual=pix_vis, p_body_moving=float(self.p_body_moving), p_touch=float(p_touch),
            valid=att.valid, ids=att.ids, masks=att.masks, bbox=att.bbox, centroid=att.centroid,
            p_self=self.p_self.copy(), p_usable=self.p_usable.copy(), p_moving=att.p_moving.copy(),
            saliency=att.saliency, v_m=v_m, timings=tm,
        )
