"""Attention: saliency, protoobjects, working memory and O_M on synthetic frames."""

from __future__ import annotations

import numpy as np
from selfdisc_gym.wrappers import Attention, AttentionConfig

H, W = 120, 160


def _frame(
    objs: list[tuple[int, int, int, int, tuple[int, int, int]]], noise: float = 2.0, seed: int = 0
) -> np.ndarray:
    rng = np.random.default_rng(seed)
    img = np.full((H, W, 3), 110.0)
    for x, y, w, h, rgb in objs:
        img[y : y + h, x : x + w] = rgb
    return np.clip(img + rng.normal(0.0, noise, img.shape), 0, 255).astype(np.uint8)


RED = (210, 40, 40)
GREEN = (40, 190, 60)
BLUE = (40, 60, 200)


def test_two_coloured_boxes_become_two_protoobjects_with_their_boxes() -> None:
    att = Attention((H, W))
    out = att.update(_frame([(20, 30, 20, 16, RED), (100, 70, 24, 20, GREEN)]))
    assert out.valid.sum() == 2
    boxes = sorted(tuple(b) for b in out.bbox[out.valid])
    expected = [(20, 30, 20, 16), (100, 70, 24, 20)]
    for got, exp in zip(boxes, expected, strict=True):
        assert np.abs(np.array(got) - np.array(exp)).max() <= 4, (got, exp)
    assert len(set(out.ids[out.valid].tolist())) == 2
    # saliency is high on the objects and zero on the background
    assert out.saliency[35:42, 25:35].mean() > 0.3
    assert out.saliency[5:20, 60:90].max() == 0.0
    for i in np.flatnonzero(out.valid):
        m = out.masks[i]
        assert m.shape == (H, W) and m.dtype == bool and m.sum() > 100


def test_moving_box_keeps_its_id_and_gets_p_moving_while_the_still_one_does_not() -> None:
    att = Attention((H, W))
    ids_red = set()
    for k in range(30):
        out = att.update(_frame([(20 + k, 30, 20, 16, RED), (100, 70, 24, 20, GREEN)], seed=k))
        cx = out.centroid[:, 0]
        red = int(np.flatnonzero(out.valid & (np.abs(out.centroid[:, 1] - 38) < 4))[0])
        ids_red.add(int(out.ids[red]))
    green = int(np.flatnonzero(out.valid & (np.abs(out.centroid[:, 1] - 80) < 4))[0])
    assert len(ids_red) == 1
    assert out.p_moving[red] > 0.9
    assert out.p_moving[green] < 0.1
    assert abs(cx[red] - (20 + 29 + 10)) < 3
    assert out.motion.max() > 0.2  # frame differencing sees the moving edges (1 px per frame)...
    assert out.motion[:, 45:].max() == 0.0  # ...and not the still box or the noise


def test_lost_protoobject_frees_its_slot_and_a_new_one_gets_a_new_id() -> None:
    cfg = AttentionConfig(max_missing=3, ior_frames=5)
    att = Attention((H, W), cfg)
    out = att.update(_frame([(20, 30, 20, 16, RED)]))
    first_id = int(out.ids[out.valid][0])
    for k in range(5):  # red gone
        out = att.update(_frame([], seed=k + 1))
    assert out.valid.sum() == 0
    out = att.update(_frame([(100, 70, 24, 20, BLUE)], seed=9))
    assert out.valid.sum() == 1 and int(out.ids[out.valid][0]) > first_id and out.new[out.valid].all()


def test_inhibition_of_return_delays_reattending_a_freed_place() -> None:
    # re-identification off: a recalled protoobject is exempt from inhibition (test_perception_reidentification)
    cfg = AttentionConfig(max_missing=1, ior_frames=10, recall_frames=0)
    att = Attention((H, W), cfg)
    att.update(_frame([(20, 30, 20, 16, RED)]))
    for k in range(3):
        att.update(_frame([], seed=k + 1))
    out = att.update(_frame([(20, 30, 20, 16, RED)], seed=7))  # back at the inhibited place
    assert out.valid.sum() == 0
    for k in range(12):
        out = att.update(_frame([(20, 30, 20, 16, RED)], seed=10 + k))
    assert out.valid.sum() == 1


def test_working_memory_holds_at_most_k_slots() -> None:
    cols = [RED, GREEN, BLUE, (220, 200, 40), (200, 40, 200), (40, 200, 200), (240, 140, 30), (120, 40, 180)]
    objs = [(5 + 19 * i, 20 + 10 * (i % 3), 12, 12, c) for i, c in enumerate(cols)]
    out = Attention((H, W)).update(_frame(objs))
    assert out.valid.sum() == 6 and len(out.masks) == 6


def test_rigid_shift_counts_translation_but_not_one_sided_occlusion() -> None:
    from selfdisc_gym.wrappers.attention import rigid_shift

    past = np.array([[10.0, 10.0, 20.0, 20.0]] * 3)
    now = np.array(
        [
            [13.0, 10.0, 23.0, 20.0],  # translated 3 px right
            [10.0, 10.0, 16.0, 20.0],  # right side covered: one edge moved
            [10.0, 14.0, 20.0, 24.0],
        ]
    )  # translated 4 px down
    np.testing.assert_allclose(rigid_shift(now, past, 80, 60), [3.0, 0.0, 4.0])
    # a box cut by the left border moves with its one free edge, unless one_edge is off
    border_past, border_now = np.array([[0.0, 10.0, 20.0, 20.0]]), np.array([[0.0, 10.0, 25.0, 20.0]])
    assert rigid_shift(border_now, border_past, 80, 60)[0] == 5.0
    assert rigid_shift(border_now, border_past, 80, 60, one_edge=False)[0] == 0.0


def _cut_band(cfg: AttentionConfig) -> list[tuple[int, ...]]:
    att = Attention((H, W), cfg)
    for k in range(60):  # a static blue band across the top for 2 s
        att.update(_frame([(0, 0, 160, 30, BLUE)], seed=k))
    for k in range(3):  # then the red "arm" cuts it, a green object stands below
        out = att.update(_frame([(0, 0, 160, 30, BLUE), (60, 0, 20, 50, RED), (100, 80, 20, 16, GREEN)], seed=99 + k))
    return [tuple(int(x) for x in b) for b in out.bbox[out.valid]]


def test_pieces_of_a_static_background_colour_are_not_attended() -> None:
    boxes = _cut_band(AttentionConfig(background_static_frames=10))
    assert len(boxes) == 2 and {b[0] // 10 for b in boxes} == {6, 10}, boxes  # only the red and green
    without = _cut_band(AttentionConfig(background_static_frames=10, background_colour_dist=0.0))
    assert any(b[1] == 0 and b[2] > 60 for b in without), without  # the band is attended without it


TABLE_BROWN = (146, 121, 95)  # the hue bin of ...
YELLOW = (242, 217, 26)  # ... this saturated yellow (both OpenCV hue 15-29 with 12 bins)


def _brick_on_table(cfg: AttentionConfig) -> tuple[list[tuple[int, ...]], list[np.ndarray]]:
    att = Attention((H, W), cfg)
    out = None
    for k in range(80):  # the table spans the image and stays still: its colour becomes background
        out = att.update(_frame([(0, 0, 160, 120, TABLE_BROWN), (60, 50, 24, 14, YELLOW)], seed=k))
    assert out is not None
    valid = np.flatnonzero(out.valid)
    return [tuple(int(x) for x in out.bbox[i]) for i in valid], [out.masks[i] for i in valid]


def test_object_of_the_tables_hue_bin_is_cut_from_the_table() -> None:
    boxes, masks = _brick_on_table(AttentionConfig(background_static_frames=20))
    assert len(boxes) == 1, boxes
    assert np.abs(np.array(boxes[0]) - np.array((60, 50, 24, 14))).max() <= 4, boxes
    inside = masks[0][50:64, 60:84].sum()
    # all of the brick, and of the table at most a one-pixel rim (the blurred edge)
    assert inside > 0.9 * 24 * 14 and masks[0].sum() - inside < 2 * (24 + 14)
    bare = AttentionConfig(background_static_frames=20, background_bin=False, saturation_edge=0, hue_edge=0)
    without, _ = _brick_on_table(bare)
    assert not without, without  # merged with the table (one image-wide background segment)
    # the brick is far more saturated than the table: the saturation step parts it from the table too
    steps_only, _ = _brick_on_table(AttentionConfig(background_static_frames=20, background_bin=False))
    assert len(steps_only) == 1 and np.abs(np.array(steps_only[0]) - np.array((60, 50, 24, 14))).max() <= 4


def test_the_blurred_rim_of_the_table_is_not_part_of_a_mask() -> None:
    """Traced on proc-train-31 (random-reach, seed 0): the shaded side of an orange cylinder was a small
    segment whose mask was half table, the table pixels beside it carrying its tint after the blur; the
    mask's plurality was then the table, and when the side read usable the table counted as a false
    discovery. A pixel whose own colour is the table's is not kept (``refine_own_colour``)."""
    brick = (200, 90, 30)  # an orange-brown whose blur with the table's brown is neither colour's bin
    for own, rim_ok in ((True, lambda n: n <= 2), (False, lambda n: n > 10)):
        att = Attention((H, W), AttentionConfig(background_static_frames=20, refine_own_colour=own))
        for k in range(80):
            out = att.update(_frame([(0, 0, 160, 120, TABLE_BROWN), (60, 50, 24, 14, brick)], seed=k))
        valid = np.flatnonzero(out.valid)
        assert len(valid) == 1, out.bbox[out.valid]
        mask = out.masks[valid[0]]
        inside = int(mask[50:64, 60:84].sum())
        assert inside > 0.9 * 24 * 14, (own, inside)  # the brick is kept whole either way
        assert rim_ok(int(mask.sum()) - inside), (own, int(mask.sum()) - inside)


def test_a_mask_kept_whole_keeps_no_table_pixels() -> None:
    """A mask that refining would erase keeps its upsampled pixels (next test), but not those that show
    the table themselves: proc-train-31's shaded cylinder side, refined to under ``refine_min_kept``,
    got back a rim of twelve table pixels to its four. Here the brick's segment is made to miss its bin
    (as in the next test) after the table has become background."""
    import cv2

    brick = (200, 90, 30)
    objs = [(0, 0, 160, 120, TABLE_BROWN), (60, 50, 24, 14, brick)]
    for own in (True, False):
        att = Attention((H, W), AttentionConfig(background_static_frames=20, refine_own_colour=own))
        for k in range(80):
            att.update(_frame(objs, seed=k))
        seg = att.segmentation
        img = _frame(objs, seed=200)
        s = seg.update(img)
        full = cv2.resize(s.labels, (W, H), interpolation=cv2.INTER_NEAREST)
        label = int(s.labels[57 // 2, 72 // 2])  # the segment at the brick's centre
        assert label in s.ids
        seg._lab_id[s.labels == label] = 255  # a bin no pixel of the image is in
        mask = seg.refine(img, full, s.ids, s.stats, s.n) == label
        upsampled = full == label
        inside = np.zeros_like(mask)
        inside[50:64, 60:84] = True
        assert (upsampled & ~inside).sum() > 20  # the working segment's rim lies on the table
        assert (mask & inside).sum() > 0.9 * 24 * 14, own  # the brick is kept either way
        assert ((mask & ~inside).sum() == 0) == own, (own, int((mask & ~inside).sum()))


def test_refining_a_mask_trims_it_but_never_erases_it() -> None:
    """Traced on proc-val-13: the shaded side of a slate (robot-grey) cylinder is a thin working segment
    whose full-resolution pixels all fall in other colour bins; refined, its mask was empty, so the
    protoobject could not be seen or scored. A mask that would keep under ``refine_min_kept`` of its
    upsampled pixels keeps them all. Here every full-resolution pixel of the box is made to miss its
    segment's bin (the working bin of the segment is set to one no pixel has)."""
    import cv2

    img = _frame([(60, 50, 16, 12, RED)], noise=0.0)
    for kept, expect_empty in ((0.0, True), (0.25, False)):
        att = Attention((H, W), AttentionConfig(refine_min_kept=kept))
        seg = att.segmentation
        s = seg.update(img)
        full = cv2.resize(s.labels, (W, H), interpolation=cv2.INTER_NEAREST)
        label = int(s.ids[0])
        seg._lab_id[s.labels == label] = 255  # a bin no pixel of the image is in
        refined = seg.refine(img, full, s.ids, s.stats, s.n)
        n = int((refined == label).sum())
        assert (n == 0) == expect_empty, (kept, n)
        if not expect_empty:
            assert n == int((full == label).sum())
