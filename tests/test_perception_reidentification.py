"""Re-identification: a forgotten protoobject that reappears near its place with its colour takes back
its id, tracking age and beliefs (attention.py ``recall_frames``/``recall_dist``/``recall_over_ior``;
perception.py). The mechanism is off by default (``recall_frames = 0``); these tests switch it on."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from selfdisc_gym.wrappers import Attention, AttentionConfig, PerceptionConfig, PerceptionStack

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
    first_id, _, new_id, new_age, restored = _hide_and_show(AttentionConfig(), (40, 40, RED))  # default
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
    cfg = PerceptionConfig()
    with_recall = _push_after_hiding(replace(cfg, attention=replace(cfg.attention, recall_frames=150)))
    assert np.isfinite(with_recall[84])  # re-attended before the push
    assert np.nanmax(with_recall[:85]) < 0.5 and np.nanmax(with_recall[85:]) > 0.5
    # without re-identification it restarts its 1 s of tracking and the push comes too soon
    no_recall = _push_after_hiding(cfg)  # default: off
    assert np.isfinite(no_recall[84])
    assert np.nanmax(no_recall) <= cfg.usability.prior + 1e-9
