"""What a policy can observe about each working-memory slot beyond the object table, from the perception only.

Before its first push every slot of `SelfPerception`'s object table reads P(usable) = prior and differs
only in its box. The perception knows more about each slot: whether it stands on the table, how salient
it is, how it differs from its surround, its shape, whether it touches a neighbour, how far the hand is.
`slot_features` puts these in one (K, F) table, every column in [0, 1] (``FEATURES`` names them, in
order; an empty slot's row is all 0):

=================  ==========================================================================================
``valid``          1 when the slot holds a protoobject (the object table's ``valid``)
``height``         what the slot rises above the support plane (the table), as a share of the camera's own
                   height above it: ``1 - z / z_plane`` (a point at height h on the ray of a pixel whose ray
                   meets the plane at depth ``z_plane`` lies at depth ``z = z_plane (1 - h / H)``, H the
                   camera's height above the plane), the median over the central half of the slot's box,
                   clipped to [0, 1]; 0 without a depth image or a plane (a flat print reads ~0)
``saliency``       the slot's saliency (the working memory's score of its segment) over the largest of the
                   valid slots' (0 when none is above 0)
``saliency_rank``  1 for the most salient valid slot down to 0 for the least (1 when alone)
``attention_rank`` 1 for the first attended (lowest protoobject id) down to 0 for the last (1 when alone)
``contrast``       the distance in CIE Lab (L in [0, 100]) between the mean colour of the box's central half
                   and that of the ring around the box (``ring`` of the box's size on each side), over 100,
                   clipped to [0, 1]
``fill``           the segment's pixels over its box's (the mask's fill), clipped to [0, 1]
``squareness``     the box's shorter side over its longer (1: as wide as high)
``neighbours``     the other valid slots whose boxes, widened by ``contact`` of the image's width, meet this
                   one's (a chain of touching things), ``min(n, 3) / 3``
``hand_distance``  the image distance from the hand's pixel (``ee_uv``) to the slot's centroid over the
                   image's diagonal, clipped to [0, 1]
``pushed``         the slot's protoobject's pushes so far, ``min(n, 3) / 3`` (`controllers.PushMemory`)
``unseen``         frames since the slot's segment was last found over the frames a slot survives unseen
                   (``AttentionConfig.max_missing``), clipped to [0, 1]
``area``           the box's area as a share of the image (the object table's w * h)
``p_self``         P(self) (Eq. 3)
``p_usable``       P(usable) (Eq. 5)
``p_moving``       P(O_M)
=================  ==========================================================================================

`slot_features` is a pure function of arrays (tested on synthetic inputs with known answers);
`PerceptionSlots` gathers its inputs from the wrapped observation and the `SelfPerception` inside the env
(its working memory's saliency, segment areas and frames unseen, and its support plane), never from the
ground truth.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import cv2
import numpy as np
from selfdisc_gym.wrappers.wrapper import OBJECT_COLUMNS

FEATURES = (
    "valid",
    "height",
    "saliency",
    "saliency_rank",
    "attention_rank",
    "contrast",
    "fill",
    "squareness",
    "neighbours",
    "hand_distance",
    "pushed",
    "unseen",
    "area",
    "p_self",
    "p_usable",
    "p_moving",
)
#: column index of each feature
COLUMN = {name: i for i, name in enumerate(FEATURES)}
#: neighbours and pushes are counted up to this many
COUNT_CAP = 3

_VALID, _CX, _CY, _W, _H, _P_SELF, _P_USABLE, _P_MOVING = (
    OBJECT_COLUMNS.index(c) for c in ("valid", "cx", "cy", "w", "h", "p_self", "p_usable", "p_moving")
)


def _ranks(values: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(K,) 1 for the largest of ``values`` among the valid slots down to 0 for the smallest (ties by slot
    order, stable); 1 for a slot alone, 0 for invalid slots."""
    out = np.zeros(len(values))
    idx = np.flatnonzero(valid)
    if len(idx) == 1:
        out[idx] = 1.0
    elif len(idx) > 1:
        order = idx[np.argsort(-values[idx], kind="stable")]
        out[order] = 1.0 - np.arange(len(idx)) / (len(idx) - 1)
    return out


def _lab_mean(lab: np.ndarray, mask: np.ndarray) -> np.ndarray | None:
    n = int(np.count_nonzero(mask))
    return None if n == 0 else lab[mask].mean(axis=0)


def slot_features(
    objects: np.ndarray,
    ids: np.ndarray,
    *,
    image: np.ndarray,
    saliency: np.ndarray,
    area_px: np.ndarray,
    unseen_frames: np.ndarray,
    max_unseen: int,
    pushes: Mapping[int, int] | None = None,
    ee_uv: np.ndarray | None = None,
    depth: np.ndarray | None = None,
    plane_inv_depth: np.ndarray | None = None,
    boxes: np.ndarray | None = None,
    ring: float = 0.25,
    contact: float = 0.02,
) -> np.ndarray:
    """The (K, len(FEATURES)) float64 table of the module docstring, every entry in [0, 1].

    Args:
        objects: (K, 8) `SelfPerception` rows (`OBJECT_COLUMNS`).
        ids: (K,) protoobject ids (-1: empty).
        image: (H, W, 3) uint8 RGB frame.
        saliency: (K,) the working memory's saliency of each slot (>= 0).
        area_px: (K,) each slot's segment's pixels, in full-resolution pixels.
        unseen_frames: (K,) frames since each slot's segment was last found.
        max_unseen: frames a slot survives unseen (``AttentionConfig.max_missing``, >= 1).
        pushes: pushes so far by protoobject id.
        ee_uv: the hand's pixel (u, v), or None (``hand_distance`` 0).
        depth: (H, W) depth image in metres, or None (``height`` 0).
        plane_inv_depth: (H, W) the support plane's inverse depth per pixel (1/m; <= 0: no plane there), or None.
        boxes: (K, 4) each slot's box (x, y, w, h) in pixels, or None: the object table's w, h about its
            centroid.
        ring: the surround's width as a share of the box's size on each side (> 0).
        contact: the widening of each box for ``neighbours``, a share of the image's width (>= 0).

    Raises:
        ValueError: an input of the wrong shape, or a parameter out of its range (named).
    """
    rows = np.asarray(objects, dtype=np.float64)
    if rows.ndim != 2 or rows.shape[1] != len(OBJECT_COLUMNS):
        raise ValueError(f"slot_features: objects must be (K, {len(OBJECT_COLUMNS)}), got shape {rows.shape}")
    k = rows.shape[0]
    ids = np.asarray(ids).reshape(-1)
    for name, arr in (("ids", ids), ("saliency", saliency), ("area_px", area_px), ("unseen_frames", unseen_frames)):
        if np.shape(arr) != (k,):
            raise ValueError(f"slot_features: {name} must have one entry per slot ({k},), got shape {np.shape(arr)}")
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise ValueError(f"slot_features: image must be (H, W, 3) uint8, got {img.dtype} of shape {img.shape}")
    h, w = img.shape[:2]
    for name, maybe in (("depth", depth), ("plane_inv_depth", plane_inv_depth)):
        if maybe is not None and np.shape(maybe) != (h, w):
            raise ValueError(f"slot_features: {name} must be the image's (H, W) = ({h}, {w}), got {np.shape(maybe)}")
    if not isinstance(max_unseen, (int, np.integer)) or max_unseen < 1:
        raise ValueError(f"slot_features: max_unseen must be an integer >= 1, got {max_unseen!r}")
    if not ring > 0:
        raise ValueError(f"slot_features: ring must be > 0, got {ring}")
    if not contact >= 0:
        raise ValueError(f"slot_features: contact must be >= 0, got {contact}")
    pushes = pushes or {}
    valid = (rows[:, _VALID] >= 0.5) & (ids >= 0)
    sal = np.where(valid, np.maximum(np.asarray(saliency, dtype=np.float64), 0.0), 0.0)
    out = np.zeros((k, len(FEATURES)))
    if not valid.any():
        return out
    col = COLUMN
    out[:, col["valid"]] = valid
    top = sal.max()
    out[:, col["saliency"]] = sal / top if top > 0 else 0.0
    out[:, col["saliency_rank"]] = _ranks(sal, valid)
    out[:, col["attention_rank"]] = _ranks(-ids.astype(np.float64), valid)
    # boxes in pixels (x0, y0, x1, y1)
    cx, cy = rows[:, _CX] * w, rows[:, _CY] * h
    if boxes is None:
        bw, bh = rows[:, _W] * w, rows[:, _H] * h
        x0, y0 = cx - bw / 2, cy - bh / 2
    else:
        bb = np.asarray(boxes, dtype=np.float64)
        if bb.shape != (k, 4):
            raise ValueError(f"slot_features: boxes must be ({k}, 4) x, y, w, h, got shape {bb.shape}")
        x0, y0, bw, bh = bb.T
    x1, y1 = x0 + bw, y0 + bh
    box_px = bw * bh
    out[:, col["fill"]] = np.where(box_px > 0, np.asarray(area_px, float) / np.maximum(box_px, 1e-9), 0.0)
    out[:, col["squareness"]] = np.where(
        np.maximum(bw, bh) > 0, np.minimum(bw, bh) / np.maximum(np.maximum(bw, bh), 1e-9), 0.0
    )
    out[:, col["area"]] = rows[:, _W] * rows[:, _H]
    m = contact * w
    for i in np.flatnonzero(valid):
        meet = valid & (x0 - m <= x1[i] + m) & (x1 + m >= x0[i] - m) & (y0 - m <= y1[i] + m) & (y1 + m >= y0[i] - m)
        meet[i] = False
        out[i, col["neighbours"]] = min(int(meet.sum()), COUNT_CAP) / COUNT_CAP
    if ee_uv is not None and np.all(np.isfinite(ee_uv)):
        u, v = float(ee_uv[0]), float(ee_uv[1])
        out[:, col["hand_distance"]] = np.hypot(cx - u, cy - v) / np.hypot(w, h)
    out[:, col["pushed"]] = [min(pushes.get(int(j), 0), COUNT_CAP) / COUNT_CAP for j in ids]
    out[:, col["unseen"]] = np.asarray(unseen_frames, dtype=np.float64) / max_unseen
    out[:, col["p_self"]] = rows[:, _P_SELF]
    out[:, col["p_usable"]] = rows[:, _P_USABLE]
    out[:, col["p_moving"]] = rows[:, _P_MOVING]
    lab = cv2.cvtColor(img.astype(np.float32) / np.float32(255.0), cv2.COLOR_RGB2LAB)
    for i in np.flatnonzero(valid):
        inner = _box(x0[i] + bw[i] / 4, y0[i] + bh[i] / 4, x1[i] - bw[i] / 4, y1[i] - bh[i] / 4, w, h)
        box = _box(x0[i], y0[i], x1[i], y1[i], w, h)
        wide = _box(x0[i] - ring * bw[i] - 1, y0[i] - ring * bh[i] - 1, x1[i] + ring * bw[i] + 1,
                    y1[i] + ring * bh[i] + 1, w, h)  # fmt: skip
        centre = np.zeros((h, w), dtype=bool)
        centre[inner] = True
        surround = np.zeros((h, w), dtype=bool)
        surround[wide] = True
        surround[box] = False
        a, b = _lab_mean(lab, centre), _lab_mean(lab, surround)
        if a is not None and b is not None:
            out[i, col["contrast"]] = float(np.linalg.norm(a - b)) / 100.0
        if depth is not None and plane_inv_depth is not None:
            z = np.asarray(depth, dtype=np.float64)[inner]
            plane = np.asarray(plane_inv_depth, dtype=np.float64)[inner]
            ok = np.isfinite(z) & (z > 0) & np.isfinite(plane) & (plane > 0)
            if ok.any():
                out[i, col["height"]] = float(np.median(1.0 - plane[ok] * z[ok]))  # 1 - z / z_plane
    out[~valid] = 0.0
    return np.clip(out, 0.0, 1.0)


def _box(x0: float, y0: float, x1: float, y1: float, w: int, h: int) -> tuple[slice, slice]:
    """The pixels whose centres lie in [x0, x1) x [y0, y1), clipped to the image (at least one pixel)."""
    c0 = int(np.clip(np.floor(x0 + 0.5), 0, w - 1))
    r0 = int(np.clip(np.floor(y0 + 0.5), 0, h - 1))
    c1 = int(np.clip(np.floor(x1 + 0.5), c0 + 1, w))
    r1 = int(np.clip(np.floor(y1 + 0.5), r0 + 1, h))
    return slice(r0, r1), slice(c0, c1)


def plane_inverse_depth(coef: np.ndarray, image_shape: tuple[int, int], work_shape: tuple[int, int]) -> np.ndarray:
    """(H, W) the support plane's inverse depth at each full-resolution pixel, from its coefficients
    ``1/z = a u + b v + c`` in working pixels (`wrappers.support_plane.SupportPlane.coef`, pixel centres),
    as `SupportPlane.standing_full` evaluates it."""
    h, w = image_shape
    wh, ww = work_shape
    a, b, c = (float(x) for x in np.asarray(coef, dtype=np.float64).reshape(3))
    u = (np.arange(w, dtype=np.float64) + 0.5) * (ww / w) - 0.5
    v = ((np.arange(h, dtype=np.float64) + 0.5) * (wh / h) - 0.5)[:, None]
    return a * u + b * v + c


class PerceptionSlots:
    """`slot_features` of the `SelfPerception` inside ``env``: its inputs from the wrapped observation
    (``objects``, ``image``, ``ee_uv``, ``depth``) and the perception's own state (the working memory's
    saliency, segment areas and frames unseen; the support plane), read after each step."""

    def __init__(self, env: Any, ids: Any) -> None:
        try:
            env.get_wrapper_attr("stack")
        except AttributeError as error:
            raise ValueError("slot features need the env wrapped in SelfPerception (its perception stack)") from error
        self.env = env
        self.ids = ids

    def __call__(self, obs: Mapping[str, Any], pushes: Mapping[int, int] | None = None) -> np.ndarray:
        stack = self.env.get_wrapper_attr("stack")
        image = np.asarray(obs["image"])
        k = np.shape(obs["objects"])[0]
        if stack is None:
            return np.zeros((k, len(FEATURES)))
        seg = stack.attention.segmentation
        memory = stack.attention.memory
        sx, sy = seg.to_full
        depth = obs.get("depth")
        plane = None
        if depth is not None and np.any(seg.support.coef):
            plane = plane_inverse_depth(seg.support.coef, image.shape[:2], (seg.wh, seg.ww))
        return slot_features(
            obs["objects"],
            self.ids(),
            image=image,
            saliency=memory.sal,
            area_px=memory.area * sx * sy,
            unseen_frames=memory.missing,
            max_unseen=int(stack.config.attention.max_missing),
            pushes=pushes,
            ee_uv=obs.get("ee_uv"),
            depth=None if depth is None else np.asarray(depth),
            plane_inv_depth=plane,
            boxes=memory.bbox * np.array([sx, sy, sx, sy]),
        )
