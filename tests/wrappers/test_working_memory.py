"""Re-identification: a forgotten protoobject that reappears near its place with its colour takes back
its id and tracking age, and (``recall_beliefs``, or when known) its beliefs (attention.py ``recall_frames``/
``recall_dist``/``recall_over_ior``/``recall_beliefs``; perception.py). It is on by default
(``recall_frames = 150``, beliefs restored for a known protoobject only); ``recall_frames = 0`` turns it
off."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from selfdisc_gym.wrappers import Attention, AttentionConfig, PerceptionConfig, PerceptionStack
from selfdisc_gym.wrappers.interaction import InteractionConfig

#: the tests of re-identification with the usability gate read Eq. 5 the paper's way (this frame's O_M)
PER_FRAME = PerceptionConfig(interaction=InteractionConfig(enabled=False))

H, W = 120, 160
TABLE = (146, 121, 95)
RED, BLUE = (200, 35, 27), (30, 60, 200)


def _frame(boxes: list[tuple[float, int, tuple[int, int, int]]]) -> np.ndarray:
    img = np.empty((H, W, 3), dtype=np.uint8)
    img[:] = TABLE
    for x, y, rgb in boxes:
        xi = int(round(x))
        img[y : y + 16, xi : xi + 16] = rgb
    return img


def _hide_and_show(cfg: AttentionConfig, back: tuple[float, int, tuple[int, int, int]]):
    """Red box seen 40 frames, hidden 15 (forgotten after max_missing), then ``back`` shown 40 frames."""
    att = Attention((H, W), cfg)
    for _ in range(40):
        out = att.update(_frame([(40, 40, RED)]))
    first_id, first_age = int(out.ids[out.valid][0]), int(out.age[out.valid][0])
    for _ in range(15):
        out = att.update(_frame([]))
    assert out.valid.sum() == 0
    restored = False
    for _ in range(40):
        out = att.update(_frame([back]))
        restored |= bool(out.restored.any())
    assert out.valid.sum() == 1
    return first_id, first_age, int(out.ids[out.valid][0]), int(out.age[out.valid][0]), restored


RECALL = AttentionConfig(recall_frames=150)


def test_reappearing_protoobject_keeps_its_id_and_tracking_age() -> None:
    first_id, first_age, new_id, new_age, restored = _hide_and_show(RECALL, (42, 41, RED))
    assert first_age >= 39
    assert restored and new_id == first_id
    assert new_age > first_age  # counted on from where it stopped, not from 0


def test_reappearing_protoobject_of_another_colour_or_place_is_new() -> None:
    for back in ((40, 40, BLUE), (110, 90, RED)):
        first_id, _, new_id, new_age, restored = _hide_and_show(RECALL, back)
        assert not restored and new_id > first_id and new_age < 40


def test_without_recall_the_reappearing_protoobject_is_new() -> None:
    assert AttentionConfig().recall_frames > 0  # on by default
    first_id, _, new_id, new_age, restored = _hide_and_show(AttentionConfig(recall_frames=0), (40, 40, RED))
    assert not restored and new_id > first_id and new_age < 40


def test_reidentified_protoobject_is_not_held_back_by_inhibition_of_return() -> None:
    for over_ior, expect in ((True, 1), (False, 0)):
        att = Attention((H, W), replace(RECALL, max_missing=1, ior_frames=10, recall_over_ior=over_ior))
        first = att.update(_frame([(40, 40, RED)]))
        for _ in range(3):
            att.update(_frame([]))
        out = att.update(_frame([(40, 40, RED)]))  # back at the inhibited place
        assert out.valid.sum() == expect
        if expect:
            assert out.restored[out.valid].all() and out.ids[out.valid][0] == first.ids[first.valid][0]


def _box_frame(x: int, y: int, w: int, h: int, rgb: tuple[int, int, int] = RED) -> np.ndarray:
    img = np.empty((H, W, 3), dtype=np.uint8)
    img[:] = TABLE
    img[y : y + h, x : x + w] = rgb
    return img


def test_a_segment_many_times_the_forgotten_protoobjects_size_does_not_take_its_id() -> None:
    """A 16x16 box forgotten, then a box of its colour 4x its area over its place (the arm or the table
    covering it): a new protoobject at recall_max_growth = 3, the old id at inf (the rule off)."""
    for growth, same in ((3.0, False), (np.inf, True)):
        att = Attention((H, W), replace(RECALL, recall_max_growth=growth))
        for _ in range(20):
            out = att.update(_box_frame(40, 40, 16, 16))
        first = int(out.ids[out.valid][0])
        for _ in range(15):
            out = att.update(_frame([]))
        for _ in range(40):  # past inhibition of return at its place
            out = att.update(_box_frame(32, 32, 32, 32))
        assert out.valid.sum() == 1
        assert (int(out.ids[out.valid][0]) == first) is same


def test_a_known_protoobjects_slot_grown_onto_its_surroundings_starts_another() -> None:
    """The same box, held as known, then one frame later 4x its area of its colour around it: its slot
    takes another id; a box not known keeps its id (the arm entering the view grows and stays itself)."""
    for known in (True, False):
        att = Attention((H, W), RECALL)
        for _ in range(20):
            out = att.update(_box_frame(40, 40, 16, 16))
        first = int(out.ids[out.valid][0])
        att.memory.hold([first] if known else [])
        out = att.update(_box_frame(40, 40, 16, 16))
        out = att.update(_box_frame(32, 32, 32, 32))
        assert out.valid.sum() == 1
        assert (int(out.ids[out.valid][0]) != first) is known


class _ScriptedMotion:
    """Stands in for ArmMotionFilter: P(B_M) read from the script."""

    def reset(self) -> None:
        pass

    def update(self, x: np.ndarray) -> float:
        return float(x[0])


def _push_after_hiding(config: PerceptionConfig) -> np.ndarray:
    """Arm moves throughout; red box still 0-39, hidden by the arm 40-54, still again, pushed (touch)
    from frame 85 to 104. P(U) of the protoobject at the box per frame (nan when not attended)."""
    stack = PerceptionStack((H, W), 1, config)
    stack.motion = _ScriptedMotion()
    x, trace = 40.0, []
    for k in range(105):
        touching = k >= 85
        if touching:
            x += 1.5
        force = np.zeros(8)
        if touching:
            force[0] = 3.0
        p = stack.step(_frame([] if 40 <= k < 55 else [(x, 40, RED)]), np.array([0.99]), force, None, None)
        d = np.linalg.norm(p.centroid - np.array([x + 8, 48]), axis=1)
        d[~p.valid] = np.inf
        i = int(np.argmin(d))
        trace.append(float(p.p_usable[i]) if d[i] < 6 else np.nan)
    return np.array(trace)


def test_reidentified_protoobject_is_discovered_by_a_push_soon_after_it_reappears() -> None:
    cfg = PER_FRAME
    with_recall = _push_after_hiding(cfg)  # default: on
    assert np.isfinite(with_recall[84])  # re-attended before the push
    assert np.nanmax(with_recall[:85]) < 0.5 and np.nanmax(with_recall[85:]) > 0.5
    # without re-identification it restarts its 1 s of tracking and the push comes too soon
    no_recall = _push_after_hiding(replace(cfg, attention=replace(cfg.attention, recall_frames=0)))
    assert np.isfinite(no_recall[84])
    assert np.nanmax(no_recall) <= cfg.usability.prior + 1e-9


def _usable_then_hidden(hidden: int = 15, attention: dict[str, object] | None = None) -> tuple[float, float, int, int]:
    """Arm moves throughout; red box still 0-39, pushed (touch) 40-59, hidden for ``hidden`` frames
    (forgotten), shown still again. P(U) of the box's protoobject before hiding and when it is attended
    again, and its age then (``attention``: AttentionConfig fields to set)."""
    cfg = PER_FRAME
    stack = PerceptionStack((H, W), 1, replace(cfg, attention=replace(cfg.attention, **(attention or {}))))
    stack.motion = _ScriptedMotion()
    x = 40.0
    before = after = np.nan
    age_before = age_after = -1
    back = 60 + hidden
    for k in range(back + 60):
        touching = 40 <= k < 60
        x += 1.5 if touching else 0.0
        force = np.zeros(8)
        force[0] = 3.0 if touching else 0.0
        p = stack.step(_frame([] if 60 <= k < back else [(x, 40, RED)]), np.array([0.99]), force, None, None)
        ages = stack.attention.age
        if k == 59:
            before, age_before = float(p.p_usable[p.valid][0]), int(ages[p.valid][0])
        if k >= back and age_after < 0 and p.valid.any():  # attended again (a new one after inhibition of return)
            assert p.valid.sum() == 1
            after, age_after = float(p.p_usable[p.valid][0]), int(ages[p.valid][0])
    return before, after, age_before, age_after


def test_a_reidentified_protoobject_keeps_its_history_and_its_beliefs_when_known_or_asked() -> None:
    before, after, age_before, age_after = _usable_then_hidden(
        attention={"recall_known": 1.0}
    )  # neither known nor asked
    assert before > 0.9  # discovered by the push
    assert age_after > age_before  # its tracking history is back ...
    # ... its P(usable) starts afresh: the prior (0.1) after one frame's update, not the 0.9+ it had
    assert abs(after - PER_FRAME.usability.prior) < 0.02
    attentions: list[dict[str, object]] = [{"recall_known": 1.0, "recall_beliefs": True}, {}]  # asked; known
    for attention in attentions:
        before, after, _, _ = _usable_then_hidden(attention=attention)
        assert after > 0.9 and abs(after - before) < 0.02, attention  # the belief it had when forgotten


def test_a_known_protoobject_is_remembered_past_recall_frames_and_another_is_not() -> None:
    """Hidden 25 frames with recall_frames = 5: the discovered box comes back with its id's beliefs
    (known, held without end); with recall_known = 1 it is a new protoobject at the prior."""
    before, after, age_before, age_after = _usable_then_hidden(25, {"recall_frames": 5})
    assert before > 0.9 and after > 0.9 and age_after > age_before
    before, after, age_before, age_after = _usable_then_hidden(25, {"recall_frames": 5, "recall_known": 1.0})
    assert before > 0.9 and abs(after - PER_FRAME.usability.prior) < 0.02 and age_after <= 1


def test_a_slot_drifting_back_onto_a_remembered_protoobject_takes_back_its_id() -> None:
    """The arm sliding over a still red box: the slot follows the box's colour as it darkens (a colour
    drift: another protoobject), then as the arm leaves, back to red: the red box is the one it held."""
    dark = (60, 50, 45)
    ramp: list[tuple[int, int, int]] = [
        (
            round(RED[0] + (dark[0] - RED[0]) * t / 12),
            round(RED[1] + (dark[1] - RED[1]) * t / 12),
            round(RED[2] + (dark[2] - RED[2]) * t / 12),
        )
        for t in range(13)
    ]
    att = Attention((H, W), RECALL)
    ids = []
    for rgb in [RED] * 30 + ramp + [dark] * 10 + ramp[::-1] + [RED] * 20:
        out = att.update(_frame([(40, 40, rgb)]))
        assert out.valid.sum() == 1  # one slot follows the box throughout
        ids.append(int(out.ids[out.valid][0]))
    down, back = ids[: 30 + 13 + 10], ids[30 + 13 + 10 :]
    assert len(set(down)) >= 2  # the drift made other protoobjects of the darkening box ...
    assert set(back) <= set(down)  # ... and on the way back the slot takes back the remembered ones,
    assert ids[-1] == ids[0]  # down to the red box's own id


def test_every_restored_slot_holds_an_id_remembered_the_frame_before() -> None:
    """Random boxes that drift in colour, vanish and come back: whatever the order of drifts, losses and
    replacements within a frame, a slot marked restored holds an id that was remembered or attended the
    frame before (what the perception's BeliefStore keeps; else it has no beliefs to hand back)."""
    rng = np.random.default_rng(3)
    att = Attention((H, W), replace(RECALL, n_slots=3, min_age=2, replace_margin=1.0))
    places = [(float(rng.uniform(0, 140)), int(rng.integers(0, 100))) for _ in range(6)]
    colours = [RED] * len(places)
    remembered: set[int] = set()
    for _ in range(400):
        for n, c in enumerate(colours):
            if rng.random() < 0.2:  # a colour step: darken, brighten or change hue a little
                r, g, b = (int(np.clip(v + rng.integers(-40, 41), 0, 255)) for v in c)
                colours[n] = (r, g, b)
        shown = [(x, y, c) for (x, y), c in zip(places, colours, strict=True) if rng.random() < 0.85]
        out = att.update(_frame(shown))
        for i in np.flatnonzero(out.restored):
            assert int(out.ids[i]) in remembered
        remembered = set(att.memory.remembered_ids()) | {int(j) for j in out.ids[out.valid]}
