"""Section III-B: the visual cues together, protoobjects with O_M and V_M per pixel (``visual_motion``).

``Attention`` runs ``segmentation.py`` (segments, saliency, frame-difference motion, masks) and
``working_memory.py`` (``n_slots`` protoobjects, association, inhibition of return,
re-identification, O_M) on each frame and reports both at full resolution (``AttentionOutput``).
``visual_motion`` assembles **V_M** per pixel of the working resolution: the frame-difference motion,
raised to each salient segment's two-frame rigid shift on its pixels (salient by contrast and colour
bias alone, so the table cut into pieces by the arm does not count) and to each protoobject's P(O_M)
on its mask (the saliency map with motion is the visual input of the self grid; a uniform arm shows
frame differences only on its outline). ``PerceptionStack`` pools it to the visual-field grid.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from .attention_config import AttentionConfig
from .segmentation import Segmentation, Segments, rigid_shift
from .working_memory import WorkingMemory

__all__ = ["AttentionConfig", "Attention", "AttentionOutput", "visual_motion", "rigid_shift"]


@dataclass
class AttentionOutput:
    """What attention reports for one frame."""

    saliency: np.ndarray  # (H, W) float32 in [0, 1]
    motion: np.ndarray  # (h, w) float32 frame-difference motion in [0, 1], working resolution
    # (H, W) int32 segment label per pixel (0: none); with refine_masks (at a reduced working
    # resolution) only the attended segments' refined pixels carry their label
    labels: np.ndarray
    labels_work: np.ndarray  # (h, w) int32 segment labels at the working resolution
    segment_moving: np.ndarray  # (n_labels,) rigid-shift motion of every segment in [0, 1]
    valid: np.ndarray  # (K,) bool
    ids: np.ndarray  # (K,) int64 protoobject id (-1 when empty)
    new: np.ndarray  # (K,) bool, slot got a new protoobject this frame
    segment: np.ndarray  # (K,) int segment label of each slot this frame (0 when not seen)
    bbox: np.ndarray  # (K, 4) float x, y, w, h pixels
    centroid: np.ndarray  # (K, 2) float u, v pixels
    area: np.ndarray  # (K,) float pixels
    colour: np.ndarray  # (K, 3) float mean Lab
    slot_saliency: np.ndarray  # (K,) float
    p_moving: np.ndarray  # (K,) float P(O_M)
    age: np.ndarray  # (K,) frames each slot's protoobject has been in memory
    masks: list[np.ndarray] = field(default_factory=list)  # K (H, W) bool masks (empty when invalid)
    # (K,) bool, the new slot took back a forgotten protoobject's id and age (re-identification)
    restored: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))

    @property
    def seen(self) -> np.ndarray:
        """(K,) bool: the slot holds a protoobject whose segment was found this frame."""
        return self.valid & (self.segment > 0)


class Attention:
    """Saliency, protoobject segmentation and a K-slot working memory on (H, W, 3) uint8 frames."""

    def __init__(self, image_shape: tuple[int, int], config: AttentionConfig | None = None) -> None:
        self.config = config or AttentionConfig()
        self.segmentation = Segmentation(image_shape, self.config)
        seg = self.segmentation
        self.h, self.w, self.wh, self.ww = seg.h, seg.w, seg.wh, seg.ww
        self.memory = WorkingMemory((seg.wh, seg.ww), self.config)

    def reset(self) -> None:
        self.segmentation.reset()
        self.memory.reset()

    # the working memory's slots, read by PerceptionStack and SelfPerception.protoobject_ids
    @property
    def valid(self) -> np.ndarray:
        return self.memory.valid

    @property
    def ids(self) -> np.ndarray:
        return self.memory.ids

    @property
    def age(self) -> np.ndarray:
        return self.memory.age

    def update(self, image: np.ndarray, depth: np.ndarray | None = None) -> AttentionOutput:
        """Segment the frame (with its ``depth`` image when given), update the working memory and report
        both at full resolution."""
        segs = self.segmentation.update(image, depth)
        assigned, new, restored, p_moving = self.memory.update(segs)
        mem = self.memory
        seg_ids = segs.ids
        segment = np.where(assigned >= 0, seg_ids[np.maximum(assigned, 0)] if len(seg_ids) else 0, 0)
        segment = np.where(mem.valid, segment, 0)
        full, saliency = self._full_resolution(image, segs, segment)
        # (a Python int compares with the int32 labels as int32, without a cast of the image)
        masks = [
            full == int(segment[i]) if (mem.valid[i] and segment[i] > 0) else np.zeros((0, 0), bool)
            for i in range(self.config.n_slots)
        ]
        sx, sy = self.segmentation.to_full
        scale4 = np.array([sx, sy, sx, sy])
        return AttentionOutput(
            saliency=saliency,
            motion=segs.motion,
            labels=full,
            labels_work=segs.labels,
            segment_moving=segs.segment_moving,
            valid=mem.valid.copy(),
            ids=mem.ids.copy(),
            new=new,
            segment=segment,
            bbox=mem.bbox * scale4,
            centroid=mem.centroid * scale4[:2],
            area=mem.area * sx * sy,
            colour=mem.colour.copy(),
            slot_saliency=mem.sal.copy(),
            p_moving=p_moving,
            age=mem.age.copy(),
            masks=masks,
            restored=restored,
        )

    def _full_resolution(self, image: np.ndarray, segs: Segments, segment: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Labels (refined masks of the attended segments) and saliency map at the image's size."""
        labels = segs.labels
        full: np.ndarray = (
            labels if self.ww == self.w else cv2.resize(labels, (self.w, self.h), interpolation=cv2.INTER_NEAREST)
        )
        # each pixel's segment score, gathered through the upsampled labels (the nearest-neighbour upsampled
        # working map; take: a faster gather)
        saliency = segs.score.clip(0.0, 1.0).astype(np.float32).take(full)
        if self.config.refine_masks and self.ww != self.w:
            full = self.segmentation.refine(image, full, segment[segment > 0], segs.stats, segs.n)
        return full, saliency


def visual_motion(att: AttentionOutput) -> np.ndarray:
    """V_M per working pixel (h, w) float32: the frame-difference motion, raised to each salient
    segment's rigid shift and to each seen protoobject's P(O_M) on its segment."""
    labels = att.labels_work
    n_lab = int(labels.max()) + 1
    om_label = att.segment_moving[:n_lab].astype(np.float32)  # a copy
    seen = att.seen
    om_label[att.segment[seen]] = np.maximum(om_label[att.segment[seen]], att.p_moving[seen])
    return np.maximum(att.motion, om_label.take(labels))  # take: a faster gather
