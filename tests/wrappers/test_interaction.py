"""The before/after contact check (wrappers/interaction.py) on synthetic scenes with known outcomes."""

from __future__ import annotations

import numpy as np
import pytest
from selfdisc_gym.wrappers.interaction import DISPLACED, NO_READING, STAYED, InteractionCheck, InteractionConfig

H, W = 30, 40
TABLE = (60.0, 10.0, 20.0)  # Lab
RED = (50.0, 70.0, 50.0)
ARM = (80.0, 0.0, 0.0)


def scene(blocks: list[tuple[int, int, tuple[float, float, float]]], arm: tuple[int, int, int, int] | None = None):
    """Lab image with 6x6 blocks at (row, col) and an optional arm rectangle (r0, r1, c0, c1)."""
    lab = np.empty((H, W, 3), np.float32)
    lab[:] = TABLE
    for r, c, colour in blocks:
        lab[r : r + 6, c : c + 6] = colour
    arm_mask = np.zeros((H, W), bool)
    if arm is not None:
        r0, r1, c0, c1 = arm
        lab[r0:r1, c0:c1] = ARM
        arm_mask[r0:r1, c0:c1] = True
    return lab, arm_mask


def block_mask(r: int, c: int) -> np.ndarray:
    m = np.zeros((H, W), bool)
    m[r : r + 6, c : c + 6] = True
    return m


def run(
    check: InteractionCheck, frames: list[tuple[np.ndarray, np.ndarray, bool, list[np.ndarray]]], p_self: float = 0.05
) -> list[np.ndarray]:
    out = []
    for lab, arm, touching, masks in frames:
        ids = np.arange(len(masks))
        out.append(
            check.update(
                lab,
                check.arm_region(arm.astype(float), None) if arm.any() else arm,
                touching,
                ids,
                masks,
                np.zeros(len(masks)),
                np.full(len(masks), p_self),
            )
        )
    return out


def test_a_reached_block_cut_by_the_image_border_reads_nothing_unless_asked() -> None:
    """Part of it lies out of view, where it may have moved: no stayed reading (``stayed_on_border``)."""
    for on_border, stayed in ((False, 0), (True, 1)):
        check = InteractionCheck((H, W), InteractionConfig(stayed_on_border=on_border))
        lab, no_arm = scene([(0, 10, RED)])  # rows 0-5: the top border
        mask = block_mask(0, 10)
        frames = [(lab, no_arm, False, [mask])] * 3
        covered, arm = scene([], arm=(0, 10, 6, 20))  # the hand over it
        frames += [(covered, arm, True, [np.zeros((H, W), bool)])] * 10
        frames += [(lab, no_arm, False, [mask])] * 8
        assert [r[0] for r in run(check, frames)].count(STAYED) == stayed, on_border


def test_object_hidden_during_its_push_and_displaced_after_reads_displaced() -> None:
    check = InteractionCheck((H, W))
    before, no_arm = scene([(10, 10, RED)])
    frames = [(before, no_arm, False, [block_mask(10, 10)])] * 3
    covered, arm = scene([(10, 14, RED)], arm=(5, 20, 8, 22))  # the arm hides the object while it pushes
    frames += [(covered, arm, True, [np.zeros((H, W), bool)])] * 10
    after, _ = scene([(10, 18, RED)])  # the arm has left; the object stands 8 px further on
    frames += [(after, no_arm, False, [block_mask(10, 18)])] * 8
    readings = run(check, frames)
    assert all(r[0] == NO_READING for r in readings[:13])
    assert readings[-1][0] == DISPLACED


def test_sticker_under_the_arm_reads_stayed_and_a_far_object_reads_nothing() -> None:
    check = InteractionCheck((H, W))
    lab, no_arm = scene([(10, 10, RED), (10, 30, RED)])
    masks = [block_mask(10, 10), block_mask(10, 30)]
    frames = [(lab, no_arm, False, masks)] * 3
    covered, arm = scene([(10, 30, RED)], arm=(6, 20, 6, 20))  # the hand over the sticker; the far one untouched
    frames += [(covered, arm, True, [np.zeros((H, W), bool), masks[1]])] * 10
    frames += [(lab, no_arm, False, masks)] * 8
    readings = run(check, frames)
    first = [r[0] for r in readings].index(STAYED)  # touched, came back unchanged: read once per contact
    assert all(r[0] == NO_READING for r in readings[first + 1 :])
    assert all(r[1] == NO_READING for r in readings)  # never near the arm: the global touch says nothing about it
    again = InteractionCheck((H, W), InteractionConfig(stayed_once=False))
    assert [r[0] for r in run(again, frames)].count(STAYED) == len(readings) - first  # every frame of the window


def test_no_reading_while_the_arm_is_next_to_the_object_or_before_it_rests() -> None:
    check = InteractionCheck((H, W), InteractionConfig(rest_frames=5))
    before, no_arm = scene([(10, 10, RED)])
    frames = [(before, no_arm, False, [block_mask(10, 10)])] * 3
    covered, arm = scene([], arm=(5, 20, 8, 22))
    frames += [(covered, arm, True, [np.zeros((H, W), bool)])] * 4
    beside, arm2 = scene([(10, 18, RED)], arm=(10, 16, 25, 32))  # the hand rests just beside it
    frames += [(beside, arm2, False, [block_mask(10, 18)])] * 10
    readings = run(check, frames)
    assert all(r[0] == NO_READING for r in readings)


def test_self_protoobjects_and_moving_ones_get_no_reading() -> None:
    before, no_arm = scene([(10, 10, RED)])
    covered, arm = scene([], arm=(5, 20, 8, 22))
    after, _ = scene([(10, 18, RED)])
    frames = (
        [(before, no_arm, False, [block_mask(10, 10)])] * 3
        + [(covered, arm, True, [np.zeros((H, W), bool)])] * 4
        + [(after, no_arm, False, [block_mask(10, 18)])] * 8
    )
    assert all(r[0] == NO_READING for r in run(InteractionCheck((H, W)), frames, p_self=0.9))
    check = InteractionCheck((H, W))
    for lab, arm_m, touching, masks in frames:  # never at rest: its place is not read
        assert check.update(lab, arm_m, touching, np.arange(1), masks, np.ones(1), np.full(1, 0.05))[0] == NO_READING


def test_a_second_touch_within_the_window_is_judged_against_the_scene_before_the_first() -> None:
    check = InteractionCheck((H, W), InteractionConfig(window=100))
    start, no_arm = scene([(10, 10, RED)])
    frames = [(start, no_arm, False, [block_mask(10, 10)])] * 3
    covered, arm = scene([], arm=(5, 20, 8, 22))
    frames += [(covered, arm, True, [np.zeros((H, W), bool)])] * 4
    moved, _ = scene([(10, 18, RED)])
    far_arm_lab, far_arm = scene([(10, 18, RED)], arm=(24, 30, 0, 6))  # the arm is on its way elsewhere
    frames += [(far_arm_lab, far_arm, False, [np.zeros((H, W), bool)])] * 2
    frames += [(far_arm_lab, far_arm, True, [np.zeros((H, W), bool)])] * 4  # touches something else
    frames += [(moved, no_arm, False, [block_mask(10, 18)])] * 8
    assert run(check, frames)[-1][0] == DISPLACED


def test_reset_forgets_the_scene() -> None:
    check = InteractionCheck((H, W))
    lab, no_arm = scene([(10, 10, RED)])
    check.update(lab, no_arm, False, np.arange(1), [block_mask(10, 10)], np.zeros(1), np.zeros(1))
    assert np.isfinite(check.memory).any()
    check.reset()
    assert np.isnan(check.memory).all() and check.before is None and check.window_left == 0
    assert not check.reached.any()


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("change_threshold", float("nan")),
        ("moved_frac", 0.0),
        ("still_frac", 0.5),
        ("arm_self", 1.5),
        ("window", -1),
        ("rest_frames", 2.5),
        ("ring", True),
        ("arm_radius", -0.1),
        ("enabled", 1),
        ("others_cover", "yes"),
    ],
)
def test_bad_config_names_the_field(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=field):
        InteractionConfig(**{field: value})


def _rolling_frames() -> list[tuple[np.ndarray, np.ndarray, bool, list[np.ndarray]]]:
    """A block seen still, pushed under the hand, then rolling away (2 px a frame) as the arm withdraws."""
    before, no_arm = scene([(10, 4, RED)])
    frames = [(before, no_arm, False, [block_mask(10, 4)])] * 3
    covered, arm = scene([], arm=(5, 20, 0, 12))
    frames += [(covered, arm, True, [np.zeros((H, W), bool)])] * 4
    for k in range(1, 8):
        lab, _ = scene([(10, 8 + 2 * k, RED)])
        frames.append((lab, no_arm, False, [block_mask(10, 8 + 2 * k)]))
    return frames


def test_an_object_rolling_away_clear_of_the_arms_chain_reads_displaced_whatever_its_p_self() -> None:
    """A ball set rolling by a push is taken for self by the visual field (it moves while the body moves)
    and never rests in view; with the arm's chain (``chain``) far from it, it is read at once."""
    far_chain = np.array([[0.0, H - 1.0], [1.0, H - 1.0]])  # the arm's chain, withdrawn to the bottom-left corner
    check = InteractionCheck((H, W))
    readings = [
        check.update(lab, arm, touching, np.arange(1), masks, np.ones(1), np.full(1, 0.95), far_chain)
        for lab, arm, touching, masks in _rolling_frames()
    ]
    assert readings[-1][0] == DISPLACED and 0 in check.moved_clear
    # without the chain, or with the chain beside it, it waits for a rest it never reaches
    check = InteractionCheck((H, W))
    assert all(
        check.update(lab, arm, touching, np.arange(1), masks, np.ones(1), np.full(1, 0.95))[0] == NO_READING
        for lab, arm, touching, masks in _rolling_frames()
    )
    near_chain = np.array([[6.0, 13.0], [W - 1.0, 13.0]])  # the chain along the block's path
    check = InteractionCheck((H, W))
    assert all(
        check.update(lab, arm, touching, np.arange(1), masks, np.ones(1), np.full(1, 0.95), near_chain)[0] == NO_READING
        for lab, arm, touching, masks in _rolling_frames()
    )


def test_a_long_object_pushed_a_third_of_its_length_reads_displaced() -> None:
    """A 16 px long object moved 6 px (a truck pushed 2 cm): under half of its widened mask changes."""

    def long_scene(c: int):
        lab = np.empty((H, W, 3), np.float32)
        lab[:] = TABLE
        lab[10:16, c : c + 16] = RED
        mask = np.zeros((H, W), bool)
        mask[10:16, c : c + 16] = True
        return lab, mask

    check = InteractionCheck((H, W))
    no_arm = np.zeros((H, W), bool)
    lab0, m0 = long_scene(6)
    covered, arm = scene([], arm=(5, 20, 0, 26))
    lab1, m1 = long_scene(12)
    frames = [(lab0, no_arm, False, [m0])] * 3 + [(covered, arm, True, [np.zeros((H, W), bool)])] * 4
    frames += [(lab1, no_arm, False, [m1])] * 8
    assert run(check, frames)[-1][0] == DISPLACED
    assert 0.25 <= check.last_frac[0] < 0.5  # 0.2's threshold (half the mask) missed such pushes


STICKER = (40.0, -20.0, 40.0)  # Lab of a printed sticker


def sticker_and_truck(sticker_end: int, truck_col: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """A sticker printed over rows 8-19, columns 10 .. sticker_end - 1, and an 8 px wide truck (RED) at
    ``truck_col`` standing on it or beside it: the Lab image and the masks [sticker's visible part, truck]."""
    lab = np.empty((H, W, 3), np.float32)
    lab[:] = TABLE
    lab[8:20, 10:sticker_end] = STICKER
    lab[8:20, truck_col : truck_col + 8] = RED
    m_sticker = np.zeros((H, W), bool)
    m_sticker[8:20, 10:sticker_end] = True
    m_sticker[8:20, truck_col : truck_col + 8] = False
    m_truck = np.zeros((H, W), bool)
    m_truck[8:20, truck_col : truck_col + 8] = True
    return lab, [m_sticker, m_truck]


def test_sticker_uncovered_by_an_object_pushed_off_it_is_not_displaced_but_the_object_is() -> None:
    """The illusion scene, traced (naive motion, seed 1): a truck stands on part of a printed sticker and
    is pushed off it. Under the sticker's mask 45 % changed (what was truck is now print), above the 25 %
    threshold; but the sticker left no place of its own colour behind, the truck did."""
    no_arm = np.zeros((H, W), bool)
    lab0, masks0 = sticker_and_truck(22, 16)  # the truck covers the sticker's right half
    covered, arm = scene([], arm=(4, 24, 12, 34))
    lab1, masks1 = sticker_and_truck(22, 26)  # pushed 10 px to the right, off the sticker
    frames = [(lab0, no_arm, False, masks0)] * 3 + [(covered, arm, True, [np.zeros((H, W), bool)] * 2)] * 4
    frames += [(lab1, no_arm, False, masks1)] * 8
    check = InteractionCheck((H, W))
    last = run(check, frames)[-1]
    assert check.last_frac[0] >= 0.25  # its place changed as much as a pushed object's would
    assert last[0] != DISPLACED and last[1] == DISPLACED


def _contact(check: InteractionCheck, chain: np.ndarray) -> None:
    """Three frames of the bare table, then four of a touch on the left (the window of readings opens)."""
    before, no_arm = scene([])
    covered, arm = scene([], arm=(5, 20, 0, 12))
    frames = [(before, no_arm, False, [np.zeros((H, W), bool)])] * 3
    frames += [(covered, arm, True, [np.zeros((H, W), bool)])] * 4
    for lab, arm_m, touching, masks in frames:
        check.update(lab, arm_m, touching, np.arange(1), masks, np.ones(1), np.full(1, 0.95), chain)


def test_a_moving_region_where_the_arm_enters_the_view_is_not_read_as_rolling_away() -> None:
    """Traced on paper-2 (naive, seed 2): the upper arm, close to the camera and wider in the image than
    the chain's band, moved along the bottom edge beside the band where the chain leaves the view, and
    was read as rolling away. The border within ``entry_radius`` of the band's own border pixels is the
    arm's entry (`entry_zone`); a region touching it is not read as moving clear."""
    chain = np.array([[-8.0, H + 12.0], [14.0, 8.0]])  # the shoulder below the image, the hand at the top left
    check = InteractionCheck((H, W))
    _contact(check, chain)
    no_arm = np.zeros((H, W), bool)
    band, entry = check.body_mask(), check.entry_zone()
    assert band[H - 1].any() and entry[H - 1].sum() > band[H - 1].sum()  # the entry reaches past the band
    for k in range(6):  # a strip of arm colour along the bottom edge beside the band, shrinking as it leaves
        lab, _ = scene([])
        strip = np.zeros((H, W), bool)
        strip[H - 2 :, 13 : 20 - k] = True
        lab[strip] = ARM
        assert not (strip & band).any() and (strip & entry).any()  # clear of the band, on the arm's entry
        reading = check.update(lab, no_arm, False, np.arange(1), [strip], np.ones(1), np.full(1, 0.95), chain)
        assert reading[0] == NO_READING
    assert not check.moved_clear


def test_a_ball_leaving_the_view_far_from_the_arms_entry_reads_displaced() -> None:
    """Traced on paper-7 and paper-3 (naive, seed 0): a ball set rolling by the sweep cleared the arm's
    band only as it reached the image's right edge, and any region on the border was not read, so it
    left the view with one reading (P(usable) 0.40) and was missed. Far from where the arm enters the
    view, a region on the border is read like any other."""
    chain = np.array([[-8.0, H + 12.0], [10.0, H - 8.0]])  # the arm withdrawn to the bottom-left corner
    check = InteractionCheck((H, W))
    _contact(check, chain)
    no_arm = np.zeros((H, W), bool)
    readings = []
    for k in range(5):  # the block slides out through the right edge, 1 px a frame
        lab, _ = scene([])
        m = np.zeros((H, W), bool)
        m[4:10, W - 6 + k :] = True
        lab[m] = RED
        assert m[:, -1].any() and not (m & check.entry_zone()).any()
        readings.append(check.update(lab, no_arm, False, np.arange(1), [m], np.ones(1), np.full(1, 0.95), chain)[0])
    assert readings[:2] == [NO_READING, NO_READING]  # it must have moved for moving_frames (3) frames
    assert DISPLACED in readings[2:] and 0 in check.moved_clear


def test_the_chains_region_is_drawn_for_each_frames_chain_even_from_a_reused_array() -> None:
    """`arm_region` and `update` share one drawing of the chain per frame; a caller that refills one
    array in place each frame still gets that frame's region."""
    lab, no_arm = scene([])
    chain = np.array([[0.0, H - 1.0], [5.0, H - 1.0]])
    check = InteractionCheck((H, W))
    arm = check.arm_region(np.zeros((H, W)), None, chain)
    assert np.array_equal(arm, check.body_mask()) and arm[H - 1, 0] and not arm[0, W - 1]
    check.update(lab, arm, False, np.arange(0), [], np.zeros(0), np.zeros(0), chain)
    chain[:] = [[W - 6.0, 0.0], [W - 1.0, 0.0]]  # the next frame's chain, in the same array
    check.update(lab, no_arm, False, np.arange(0), [], np.zeros(0), np.zeros(0), chain)
    assert check.body_mask()[0, W - 1] and not check.body_mask()[H - 1, 0]


def test_sticker_an_object_was_pushed_onto_is_not_displaced_but_the_object_is() -> None:
    """Traced on proc-train-17 (systematic): a pushed truck comes to stand over part of a printed sticker.
    The ring of the sticker's visible part now lies under the truck: those pixels changed and were of the
    sticker's colour before, so without ``others_cover`` the sticker reads displaced (it changed where the
    truck stands now and 'left' a place of its colour, the part the truck covers)."""
    no_arm = np.zeros((H, W), bool)
    lab0, masks0 = sticker_and_truck(16, 20)  # the truck beside the sticker
    covered, arm = scene([], arm=(4, 24, 18, 34))
    lab1, masks1 = sticker_and_truck(16, 11)  # pushed 9 px to the left, onto all of the sticker but its left column
    frames = [(lab0, no_arm, False, masks0)] * 3 + [(covered, arm, True, [np.zeros((H, W), bool)] * 2)] * 4
    frames += [(lab1, no_arm, False, masks1)] * 8
    readings = {}
    for flag in (True, False):
        check = InteractionCheck((H, W), InteractionConfig(others_cover=flag))
        readings[flag] = (run(check, frames)[-1], check.last_frac[0])
    (covered_reading, covered_frac), (plain_reading, plain_frac) = readings[True], readings[False]
    assert plain_reading[0] == DISPLACED and plain_frac >= 0.25  # the failure traced
    assert covered_reading[0] != DISPLACED and covered_frac < 0.25
    assert covered_reading[1] == DISPLACED and plain_reading[1] == DISPLACED  # the truck moved either way
