"""Fig. 1: the hierarchical model composed from its layers on plain arrays, ``PerceptionStack``.

Per frame (docs/METHOD.md "The three layers"):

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
from dataclasses import dataclass, field, fields

import cv2
import numpy as np

from .attention import Attention, AttentionConfig, AttentionOutput, visual_motion
from .cusum import ArmMotionFilter, MotionConfig
from .interaction import InteractionCheck, InteractionConfig
from .protoobject import ProtoobjectConfig, ProtoobjectSelf, mean_under_labels
from .reward import RewardConfig
from .top_down import TopDown, TopDownConfig
from .touch import TouchConfig, touch_probability
from .usability import Usability, UsabilityConfig
from .visual_field import NodeGrid, VisualField, VisualFieldConfig

__all__ = ["PerceptionConfig", "PerceptionStack", "Percept", "BeliefStore", "LAYERS"]

#: Names of the timed stages, in order.
LAYERS = ("motion", "touch", "attention", "visual_field", "protoobject", "top_down", "usability")


@dataclass(frozen=True)
class PerceptionConfig:
    """All parameters of the perception stack, one frozen dataclass per layer."""

    motion: MotionConfig = field(default_factory=MotionConfig)  # Eq. 1, cusum.py
    touch: TouchConfig = field(default_factory=TouchConfig)  # Eq. 2, touch.py
    attention: AttentionConfig = field(default_factory=AttentionConfig)  # section III-B, attention.py
    visual_field: VisualFieldConfig = field(default_factory=VisualFieldConfig)  # Eqs. 6-8
    top_down: TopDownConfig = field(default_factory=TopDownConfig)  # section IV-C, top_down.py
    protoobject: ProtoobjectConfig = field(default_factory=ProtoobjectConfig)  # Eq. 3, protoobject.py
    usability: UsabilityConfig = field(default_factory=UsabilityConfig)  # Eq. 5, usability.py
    interaction: InteractionConfig = field(default_factory=InteractionConfig)  # Eq. 5's O_M, interaction.py
    reward: RewardConfig = field(default_factory=RewardConfig)  # intrinsic reward, reward.py

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            want = f.default_factory  # the layer's config class
            if not isinstance(value, want):  # type: ignore[arg-type]
                raise ValueError(f"PerceptionConfig.{f.name} must be a {want.__name__}, got {value!r}")  # type: ignore[union-attr]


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
    learned_usable: np.ndarray  # (K,) what each slot has learned: p_usable, or the P(U) set aside while armlike
    p_moving: np.ndarray  # (K,)
    saliency: np.ndarray  # (H, W) float32
    v_m: np.ndarray  # (Gh, Gw) visual motion evidence per node
    timings: dict[str, float]  # CPU seconds of this thread per stage (LAYERS; time.thread_time)


class BeliefStore:
    """Beliefs of each protoobject id last seen in working memory: (P(self), P(usable), outbody
    frames, self-motion score), for a re-identified protoobject to take back.

    Bounded: only the ids that can still come back are kept, those in working memory and those it
    remembers for re-identification (``recall_frames``, or without end for a known protoobject); any
    other id can never be restored, so dropping it changes no output, and the store never holds more
    than the slots plus the remembered protoobjects (the known ones at most one per discovery)."""

    def __init__(self) -> None:
        self._beliefs: dict[int, tuple[float, float, int, float]] = {}

    def __len__(self) -> int:
        return len(self._beliefs)

    def __contains__(self, pid: object) -> bool:
        return pid in self._beliefs

    def clear(self) -> None:
        self._beliefs.clear()

    def __getitem__(self, pid: int) -> tuple[float, float, int, float]:
        return self._beliefs[pid]

    def remember(
        self,
        ids: np.ndarray,
        valid: np.ndarray,
        p_self: np.ndarray,
        p_usable: np.ndarray,
        outbody_frames: np.ndarray,
        self_motion: np.ndarray,
        recallable: list[int],
    ) -> None:
        """Store the beliefs of the valid slots (tolist: the Python numbers of float() / int(), at once)
        and forget every id that is neither in a valid slot nor in ``recallable``."""
        ids_l, ps, pu = ids.tolist(), p_self.tolist(), p_usable.tolist()
        out, sm = outbody_frames.tolist(), self_motion.tolist()
        slots = np.flatnonzero(valid).tolist()
        for i in slots:
            self._beliefs[ids_l[i]] = (ps[i], pu[i], out[i], sm[i])
        keep = {ids_l[i] for i in slots}.union(recallable)
        if len(self._beliefs) > len(keep):
            self._beliefs = {pid: b for pid, b in self._beliefs.items() if pid in keep}

    def known(self, threshold: float) -> list[int]:
        """The ids whose P(usable) is above ``threshold``: the protoobjects discovered usable."""
        return [pid for pid, b in self._beliefs.items() if b[1] > threshold]


def _lab_at(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """CIE Lab (float32, L in 0-100) of an 8-bit RGB image area-averaged to ``size`` = (rows, cols): the
    working image of the contact check, or one mean colour per visual-field node (an image already of
    that size is its own average)."""
    small = image if image.shape[:2] == size else cv2.resize(image, (size[1], size[0]), interpolation=cv2.INTER_AREA)
    rgb = small.astype(np.float32)
    rgb *= np.float32(1.0 / 255.0)  # in place: the product of small.astype(np.float32) * (1 / 255)
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2Lab)


class PerceptionStack:
    """The paper's three-layer model with its signal front ends for one image size."""

    def __init__(self, image_shape: tuple[int, int], n_motion: int, config: PerceptionConfig | None = None) -> None:
        self.config = cfg = config or PerceptionConfig()
        self.h, self.w = int(image_shape[0]), int(image_shape[1])
        self.grid = NodeGrid((self.h, self.w), cfg.visual_field.decimation)
        self.grid_shape = self.grid.shape
        k = cfg.attention.n_slots
        self.motion = ArmMotionFilter(n_motion, cfg.motion) if n_motion > 0 else None
        self.attention = Attention((self.h, self.w), cfg.attention)
        self.field = VisualField(self.grid_shape, cfg.visual_field)
        self.top_down = TopDown(self.grid, cfg.top_down)
        self.protoobject = ProtoobjectSelf(k, cfg.protoobject)
        po = cfg.protoobject
        self.usability = Usability(k, cfg.usability, (po.p_move_self_body_still, po.p_move_self_body_moving))
        self.beliefs = BeliefStore()
        self.interaction: InteractionCheck | None = None  # at the working size, built on the first frame
        self.reset()

    def reset(self) -> None:
        """Forget every belief (a new episode)."""
        if self.motion is not None:
            self.motion.reset()
        self.attention.reset()
        self.field.reset()
        self.protoobject.reset()
        self.usability.reset()
        self.p_body_moving = float(self.config.motion.prior) if self.motion is not None else 0.0
        self._touch_hist = np.zeros(self.config.touch.hold_frames)
        self.beliefs.clear()
        if self.interaction is not None:
            self.interaction.reset()

    @property
    def p_self(self) -> np.ndarray:
        """(K,) P(self) of the working-memory slots."""
        return self.protoobject.p

    @property
    def p_usable(self) -> np.ndarray:
        """(K,) P(usable) of the working-memory slots."""
        return self.usability.p

    # -- per frame -------------------------------------------------------------------------------
    def _touch(self, force: np.ndarray | None, proximity: np.ndarray | None) -> tuple[float, float]:
        """Eq. 2: (P(T) this frame, the largest P(T) of the touch episode, ``hold_frames`` long)."""
        p_touch = (
            touch_probability(force, proximity, self.config.touch)
            if (force is not None or proximity is not None)
            else 0.0
        )
        self._touch_hist[1:] = self._touch_hist[:-1].copy()  # newest first
        self._touch_hist[0] = p_touch
        return p_touch, float(self._touch_hist.max())

    def _protoobjects(
        self, att: AttentionOutput, seen: np.ndarray, n_lab: int, p_s: np.ndarray, p_touch: float
    ) -> np.ndarray:
        """Layer 2 (Eq. 3), low-level evidence = mean visual-field P(S) under each mask (``seen``: att.seen,
        ``n_lab``: the number of working labels); returns the slots re-identified this frame."""
        cfg = self.config
        labels = att.labels_work
        mean_s = mean_under_labels(labels, self.grid.upsample(p_s, labels.shape), n_lab)
        p_vis = np.where(seen, mean_s[att.segment], 0.5)
        self.protoobject.start(att.new, p_vis)
        self.usability.start(att.new)
        back = np.flatnonzero(att.restored) if len(att.restored) else np.zeros(0, dtype=np.int64)
        every, known = cfg.attention.recall_beliefs, cfg.attention.recall_known
        for i in back:  # a re-identified protoobject takes back its beliefs: all, or a known one's
            p_self, p_usable = self.beliefs[int(att.ids[i])][:2]
            if every or p_usable > known:
                self.protoobject.p[i], self.usability.p[i] = p_self, p_usable
        self.protoobject.update(seen, att.valid, att.p_moving, self.p_body_moving, p_touch, p_vis)
        return back

    def _check(self, shape: tuple[int, int]) -> InteractionCheck:
        if self.interaction is None or self.interaction.shape != shape:
            self.interaction = InteractionCheck(shape, self.config.interaction)
        return self.interaction

    def _readings(
        self,
        att: AttentionOutput,
        pix_td: np.ndarray,
        ee_uv: np.ndarray | None,
        arm_uv: np.ndarray | None,
        p_touch: float,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Each slot's before/after contact reading (interaction.py), its mask's share in the arm region
        at the working size, whether it was seen moving on its own clear of the arm's chain, and its
        mask's share where the robot believes itself (the arm region without the chain's band)."""
        labels = att.labels_work
        hw, ww = labels.shape
        check = self._check((hw, ww))
        lab = _lab_at(self.attention.segmentation.work_image, (hw, ww))  # this frame's working image, as resized
        # the arm is where the robot believes itself, and near its chain (or the line prior's core without it)
        p_self = cv2.resize(pix_td, (ww, hw), interpolation=cv2.INTER_AREA)
        chain = None
        if arm_uv is not None:
            chain = np.asarray(arm_uv, float) * (ww / self.w, hw / self.h)
            arm = check.arm_region(p_self, None, chain)
        else:
            line = self.grid.upsample(self.top_down.line(ee_uv), (hw, ww)) if ee_uv is not None else None
            arm = check.arm_region(p_self, line)
        # (Python ints compare with the int32 labels as int32, without a cast of the image)
        segment, seen = att.segment.tolist(), att.seen.tolist()
        masks = [labels == s if ok else np.zeros(0, dtype=bool) for s, ok in zip(segment, seen, strict=True)]
        on_arm = np.array([np.count_nonzero(m & arm) / (np.count_nonzero(m) or 1) if m.size else 0.0 for m in masks])
        # the share of each mask that the robot believes itself (top-down P(self), widened), the band aside
        body = check.arm_region(p_self, None)
        on_self = np.array([np.count_nonzero(m & body) / (np.count_nonzero(m) or 1) if m.size else 0.0 for m in masks])
        ids = np.where(att.valid, att.ids, -1)
        readings = check.update(lab, arm, p_touch > 0.5, ids, masks, att.p_moving, self.p_self, chain)
        # a protoobject seen moving on its own clear of the arm's chain is no part of the arm (interaction.py)
        # and its share in the arm region is its share near the chain alone (the visual field's P(self)
        # follows it as it moves while the body moves)
        moved = check.moved_clear
        free = np.array([pid in moved for pid in ids.tolist()], dtype=bool)  # np.isin, without its overhead
        for i in np.flatnonzero(free):
            m = masks[i]
            on_arm[i] = np.count_nonzero(m & check.body_mask()) / (np.count_nonzero(m) or 1) if m.size else 0.0
        return readings, on_arm, free, on_self

    def step(
        self,
        image: np.ndarray,
        motion: np.ndarray | None,
        force: np.ndarray | None,
        proximity: np.ndarray | None,
        ee_uv: np.ndarray | None,
        arm_uv: np.ndarray | None = None,
        depth: np.ndarray | None = None,
    ) -> Percept:
        """One frame through every layer (``arm_uv``: the arm's chain in pixels, optional; ``depth``: the
        camera's depth image in metres, optional, used with ``AttentionConfig.elevation`` > 0)."""
        tm: dict[str, float] = {}
        t0 = time.thread_time()
        if self.motion is not None and motion is not None:
            self.p_body_moving = self.motion.update(motion)  # Eq. 1
        t1 = time.thread_time()
        tm["motion"] = t1 - t0
        p_touch, p_touch_held = self._touch(force, proximity)
        t2 = time.thread_time()
        tm["touch"] = t2 - t1

        att = self.attention.update(image, depth)
        v_m = self.grid.pool(visual_motion(att))
        t3 = time.thread_time()
        tm["attention"] = t3 - t2

        colour = _lab_at(image, self.grid_shape) if self.config.visual_field.background_match else None
        p_s = self.field.update(v_m, self.p_body_moving, colour)
        pix_vis = self.grid.upsample(p_s, (self.h, self.w))
        t4 = time.thread_time()
        tm["visual_field"] = t4 - t3

        seen = att.seen
        n_lab = int(att.labels_work.max()) + 1
        back = self._protoobjects(att, seen, n_lab, p_s, p_touch_held)
        t5 = time.thread_time()
        tm["protoobject"] = t5 - t4

        self_seg = seen & (self.p_self > self.config.top_down.kappa)
        p_e = self.top_down.prior(ee_uv, att.labels, att.segment[self_seg], n_lab, arm_uv)
        pix_td, self_map = self.top_down.combine(pix_vis, p_e)
        t6 = time.thread_time()
        tm["top_down"] = t6 - t5

        recalled = [(int(i), *self.beliefs[int(att.ids[i])][2:]) for i in back]
        readings = on_arm = free = on_self = None
        if self.config.interaction.enabled:
            readings, on_arm, free, on_self = self._readings(att, pix_td, ee_uv, arm_uv, p_touch_held)
        self.usability.update(
            seen,
            att.valid,
            att.new | ~att.valid,
            att.age,
            att.p_moving,
            self.p_self,
            self.p_body_moving,
            p_touch_held,
            recalled,
            readings,
            on_arm,
            free,
            on_self,
        )
        gate = self.usability.gate
        memory = self.attention.memory
        self.beliefs.remember(
            att.ids,
            att.valid,
            self.p_self,
            self.usability.belief,
            gate.outbody_frames,
            gate.self_motion,
            memory.remembered_ids(),
        )
        if self.config.attention.recall_known < 1.0:
            memory.hold(self.beliefs.known(self.config.attention.recall_known))
        tm["usability"] = time.thread_time() - t6

        return Percept(
            self_map=self_map,
            self_map_visual=p_s.copy(),
            pixel_self=pix_td,
            pixel_self_visual=pix_vis,
            p_body_moving=float(self.p_body_moving),
            p_touch=float(p_touch),
            valid=att.valid,
            ids=att.ids,
            masks=att.masks,
            bbox=att.bbox,
            centroid=att.centroid,
            p_self=self.p_self.copy(),
            p_usable=self.p_usable.copy(),
            learned_usable=self.usability.belief,
            p_moving=att.p_moving.copy(),
            saliency=att.saliency,
            v_m=v_m,
            timings=tm,
        )
