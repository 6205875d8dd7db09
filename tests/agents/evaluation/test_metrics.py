"""Metrics on hand-made masks with answers worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest
from selfdisc_gym.agents.evaluation.metrics import (
    OUT,
    SELF,
    UNATTENDED,
    UNKNOWN,
    DiscoveryTracker,
    MetricsConfig,
    PersistenceTracker,
    audc,
    classify,
    confusion_counts,
    confusion_rows,
    match_label,
    matching_e,
    object_traces_step,
    protoobject_prediction,
    usable_map,
)


def _po(slot: int, mask: np.ndarray, p_self: float, p_usable: float = 0.1, pid: int | None = None) -> dict:
    return {
        "slot": slot,
        "id": slot if pid is None else pid,
        "mask": mask,
        "p_self": p_self,
        "p_usable": p_usable,
        "p_moving": 0.0,
        "bbox": (0, 0, 1, 1),
    }


def test_classify_uses_strict_thresholds_point6_and_point4() -> None:
    p = np.array([[0.0, 0.39, 0.4, 0.5], [0.6, 0.61, 1.0, 0.45]], np.float32)
    expected = np.array([[OUT, OUT, UNKNOWN, UNKNOWN], [UNKNOWN, SELF, SELF, UNKNOWN]], np.int8)
    np.testing.assert_array_equal(classify(p), expected)


def test_classify_rejects_nan_and_bad_thresholds() -> None:
    with pytest.raises(ValueError, match="p_self"):
        classify(np.array([[np.nan]]))
    with pytest.raises(ValueError, match="out_threshold"):
        MetricsConfig(self_threshold=0.3, out_threshold=0.4)


def test_confusion_rows_and_e_on_a_4x5_scene() -> None:
    # truth: the left 2 columns are the robot (8 self pixels), 12 out pixels
    true_self = np.zeros((4, 5), bool)
    true_self[:, :2] = True
    p = np.full((4, 5), 0.1, np.float32)  # everything out ...
    p[:, 0] = 0.9  # 4 self pixels right
    p[0, 1] = 0.5  # 1 self pixel unknown (rest of column 1 stays out: 3 self pixels called out)
    p[0, 4] = 0.8  # 1 out pixel called self
    p[1, 4] = 0.55  # 1 out pixel unknown
    counts = confusion_counts(classify(p), true_self)
    np.testing.assert_array_equal(counts, [[4, 3, 1], [1, 10, 1]])
    rows = confusion_rows(counts)
    assert rows["self"] == pytest.approx({"self": 50.0, "out": 37.5, "unknown": 12.5})
    assert rows["out"] == pytest.approx({"out": 100 * 10 / 12, "self": 100 / 12, "unknown": 100 / 12})
    # E = tp / (tp + fp + fn), unknown self pixel counted as a miss: 4 / (4 + 1 + 4)
    assert matching_e(counts) == pytest.approx(4 / 9)


def test_e_is_none_without_true_or_detected_self_and_rows_none_for_empty_class() -> None:
    counts = confusion_counts(classify(np.full((3, 3), 0.1)), np.zeros((3, 3), bool))
    assert matching_e(counts) is None
    assert confusion_rows(counts)["self"]["self"] is None
    assert confusion_rows(counts)["out"]["out"] == pytest.approx(100.0)
    # one false self pixel and no true self: E = 0, not undefined
    p = np.full((3, 3), 0.1)
    p[1, 1] = 0.9
    assert matching_e(confusion_counts(classify(p), np.zeros((3, 3), bool))) == 0.0


def test_protoobject_level_scores_only_attended_pixels_and_lowest_slot_wins() -> None:
    shape = (4, 4)
    a = np.zeros(shape, bool)
    a[:2, :2] = True  # slot 2, self
    b = np.zeros(shape, bool)
    b[1:3, 1:3] = True  # slot 0, out, overlaps a at (1, 1)
    c = np.zeros(shape, bool)
    c[3, 3] = True  # slot 5, unknown
    pred = protoobject_prediction([_po(2, a, 0.9), _po(0, b, 0.2), _po(5, c, 0.5)], shape)
    expected = np.full(shape, UNATTENDED, np.int8)
    expected[:2, :2] = SELF
    expected[1:3, 1:3] = OUT
    expected[3, 3] = UNKNOWN
    np.testing.assert_array_equal(pred, expected)
    true_self = np.zeros(shape, bool)
    true_self[0, :] = True  # (0,0),(0,1) attended self -> SELF; (0,2),(0,3) unattended
    counts = confusion_counts(pred, true_self)
    # self row: 2 self; out row: (1,0) self, (1,1),(1,2),(2,1),(2,2) out, (3,3) unknown
    np.testing.assert_array_equal(counts, [[2, 0, 0], [1, 4, 1]])


def test_protoobject_mask_of_wrong_shape_is_rejected_and_zero_size_covers_nothing() -> None:
    with pytest.raises(ValueError, match="protoobject mask"):
        protoobject_prediction([_po(0, np.ones((3, 3), bool), 0.9)], (4, 4))
    with pytest.raises(ValueError, match="protoobject mask"):
        match_label(np.ones((3, 3), bool), np.zeros((4, 4), np.int32))
    pred = protoobject_prediction([_po(0, np.zeros((0, 0), bool), 0.9)], (4, 4))
    assert (pred == UNATTENDED).all()
    assert match_label(np.zeros((0, 0), bool), np.zeros((4, 4), np.int32)) is None


def test_match_label_takes_plurality_and_background_wins_ties() -> None:
    seg = np.array([[0, 0, 3, 3], [1, 3, 3, 0]], np.int32)
    m = np.ones_like(seg, bool)
    assert match_label(m, seg) == 3  # 4 of 8
    two_bg = np.array([[1, 1, 1, 0], [0, 0, 0, 0]], bool)  # labels 0, 0, 3: background by 2 to 1
    assert match_label(two_bg, seg) == 0
    tie2 = np.array([[1, 0, 1, 0], [0, 0, 0, 0]], bool)  # one 0, one 3 -> tie -> 0
    assert match_label(tie2, seg) == 0
    assert match_label(np.zeros_like(m), seg) is None


def test_discovery_counts_first_step_and_false_once_per_label() -> None:
    seg = np.zeros((6, 6), np.int32)
    seg[0:2, 0:2] = 2  # movable
    seg[0:2, 4:6] = 3  # movable
    seg[4:6, 0:2] = 4  # sticker
    seg[4:6, 4:6] = 1  # robot
    objects = [
        {"label": 2, "name": "box", "kind": "movable", "usable": True},
        {"label": 3, "name": "can", "kind": "movable", "usable": True},
        {"label": 4, "name": "sticker", "kind": "sticker", "usable": False},
    ]
    tr = DiscoveryTracker(objects)

    def mask(lbl: int) -> np.ndarray:
        return seg == lbl

    assert tr.update(1, [_po(0, mask(2), 0.1, 0.4), _po(1, mask(4), 0.1, 0.3)], seg) == []
    assert tr.update(2, [_po(0, mask(2), 0.1, 0.7, pid=10)], seg) == [("discovered", 2, 10)]
    # a second pass on the same object is not a new event
    assert tr.update(3, [_po(0, mask(2), 0.1, 0.9, pid=10)], seg) == []
    ev = tr.update(4, [_po(1, mask(4), 0.1, 0.51, pid=11), _po(2, mask(1), 0.9, 0.6, pid=12)], seg)
    assert ev == [("false", 4, 11), ("false", 1, 12)]
    assert tr.update(5, [_po(1, mask(4), 0.1, 0.8, pid=13)], seg) == []  # same label: counted once
    assert tr.false_ids == {11, 12, 13}
    assert tr.steps_to_all is None
    tr.update(7, [_po(3, mask(3), 0.2, 0.95, pid=14)], seg)
    assert tr.discovered == {2: (2, 10), 3: (7, 14)}
    assert tr.steps_to_all == 7
    assert sorted(tr.false) == [1, 4]
    assert tr.describe(4) == "sticker (sticker)" and tr.describe(1) == "the robot"


def test_discovery_needs_the_mask_to_be_mostly_the_object() -> None:
    seg = np.zeros((4, 4), np.int32)
    seg[0, 0] = 2
    m = np.zeros((4, 4), bool)
    m[0, :3] = True  # one pixel of the object, two of background: matched to background
    tr = DiscoveryTracker([{"label": 2, "name": "box", "kind": "movable", "usable": True}])
    assert tr.update(1, [_po(0, m, 0.1, 0.9, pid=3)], seg) == [("false", 0, 3)]
    assert tr.discovered == {}


def test_usable_map_takes_the_highest_belief_of_the_masks_covering_a_pixel() -> None:
    a = np.zeros((3, 4), bool)
    a[0, :3] = True
    b = np.zeros((3, 4), bool)
    b[0, 2:] = True
    got, attended = usable_map([_po(0, a, 0.1, 0.3), _po(1, b, 0.1, 0.8), _po(2, np.zeros(0, bool), 0.1, 0.9)], (3, 4))
    want = np.zeros((3, 4), np.float32)
    want[0] = [0.3, 0.3, 0.8, 0.8]
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(attended, want > 0)


def test_usable_map_shows_what_was_learned_and_nothing_on_what_reads_self() -> None:
    """A slot held at the prior (p_usable 0.1) that had learned 0.9 shows 0.9, but not on the pixel the
    top-down level reads self (the hand over the object)."""
    a = np.zeros((2, 3), bool)
    a[0] = True
    po = {**_po(0, a, 0.1, 0.1), "learned_usable": 0.9}
    pixel_self = np.zeros((2, 3), np.float32)
    pixel_self[0, 2] = 0.7
    got, attended = usable_map([po], (2, 3), pixel_self)
    np.testing.assert_array_equal(got[0], np.array([0.9, 0.9, 0.0], np.float32))
    assert attended[0].all() and not attended[1].any()


def test_persistence_reads_half_the_attended_pixels_of_an_object_in_view_after_discovery() -> None:
    seg = np.zeros((10, 10), np.int32)
    seg[:5, :5] = 2  # 25 pixels: counted (>= 20)
    seg[8:, 8:] = 3  # 4 pixels: too few to count
    found = {2: (2, 7), 3: (2, 8)}
    tr = PersistenceTracker(MetricsConfig(persistence_min_pixels=20))
    usable = np.zeros((10, 10), np.float32)
    attended = np.zeros((10, 10), bool)
    tr.update(seg, usable, attended, {}, 1)  # nothing discovered yet
    tr.update(seg, usable, attended, found, 2)  # the discovery step itself does not count
    assert (tr.frames, tr.read) == (0, 0)
    tr.update(seg, usable, attended, found, 3)  # in view, unattended: counted, not read
    attended[:2, :5] = True  # one face attended (10 pixels), 6 of them read usable: read
    usable[:2, :3] = 0.9
    usable[:2, 3:] = 0.1
    tr.update(seg, usable, attended, found, 4)
    usable[1, :3] = 0.5  # 3 of 10 above 0.5 (0.5 is not above): not read
    tr.update(seg, usable, attended, found, 5)
    assert (tr.frames, tr.read) == (3, 1)
    assert tr.per_label == {2: [3, 1]}
    tr.update(np.zeros((10, 10), np.int32), usable, attended, found, 6)  # out of view: not counted
    assert tr.frames == 3
    with pytest.raises(ValueError, match="persistence_min_share"):
        MetricsConfig(persistence_min_share=1.5)


def test_persistence_counts_a_frame_only_while_the_object_shows_half_the_most_it_has_shown() -> None:
    seg = np.zeros((4, 10), np.int32)
    seg[:, :10] = 2  # 40 pixels
    usable = np.full((4, 10), 0.9, np.float32)
    attended = np.ones((4, 10), bool)
    tr = PersistenceTracker(MetricsConfig(persistence_min_pixels=5))
    tr.update(seg, usable, attended, {2: (1, 0)}, 1)  # the discovery step: the most it showed is 40
    covered = seg.copy()
    covered[:, :6] = 1  # the arm over 24 of its 40 pixels: 16 < 20, not in view
    tr.update(covered, usable, attended, {2: (1, 0)}, 2)
    assert tr.frames == 0
    covered[:, 5] = 2  # 20 of 40: in view, and read
    tr.update(covered, usable, attended, {2: (1, 0)}, 3)
    assert (tr.frames, tr.read) == (1, 1)


def test_object_traces_pick_the_matched_protoobject_with_highest_usability() -> None:
    seg = np.zeros((4, 4), np.int32)
    seg[:2, :2] = 2
    m1 = seg == 2
    m2 = np.zeros((4, 4), bool)
    m2[0, 0] = True
    tr = object_traces_step([_po(0, m1, 0.2, 0.3), _po(1, m2, 0.4, 0.6)], seg, [2, 5])
    assert tr[2] == pytest.approx((0.4, 0.6, 0.0))
    assert all(np.isnan(v) for v in tr[5])


def test_audc_is_the_mean_over_steps_of_the_share_discovered_so_far() -> None:
    # 4 steps, 2 usable, one found at step 1, one at step 3: shares 1/2, 1/2, 1, 1 -> mean 3/4
    assert audc([1, 3], 4, 2) == 0.75
    curve = [np.mean([d <= t for d in (2, 5)] + [False]) for t in range(1, 11)]  # 3 usable, 10 steps
    assert audc([2, None, 5], 10, 3) == pytest.approx(float(np.mean(curve)))  # (9 + 6) / 30
    assert audc([4], 4, 1) == 0.25  # found at the last step: one step of it
    assert audc([None, None], 4, 2) == 0.0
    assert audc([], 4, 0) is None  # nothing to discover


def test_audc_refuses_steps_outside_the_episode_and_more_discoveries_than_usable() -> None:
    with pytest.raises(ValueError, match=r"discovered_steps: expected steps in 1..4"):
        audc([5], 4, 1)
    with pytest.raises(ValueError, match=r"discovered_steps: expected steps in 1..4"):
        audc([0], 4, 1)
    with pytest.raises(ValueError, match="more than the 1 usable"):
        audc([1, 2], 4, 1)
    with pytest.raises(ValueError, match="n_steps: expected"):
        audc([], 0, 1)
    with pytest.raises(ValueError, match="usable: expected"):
        audc([], 4, -1)
