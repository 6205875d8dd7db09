"""Protoobject self (Eq. 3, protoobject.py)."""

from __future__ import annotations

import numpy as np
from selfdisc_gym.wrappers import ProtoobjectConfig, ProtoobjectSelf
from selfdisc_gym.wrappers.protoobject import mean_under_labels, protoobject_self_update


def _run_s(frames: list[tuple[float, float, float, float]], cfg: ProtoobjectConfig | None = None) -> np.ndarray:
    cfg = cfg or ProtoobjectConfig()
    p = np.array([cfg.prior])
    out = []
    for bm, t, om, vis in frames:
        p = protoobject_self_update(p, np.array([om]), bm, t, np.array([vis]), cfg)
        out.append(p[0])
    return np.array(out)


def test_eq3_object_moving_with_the_arm_becomes_self() -> None:
    assert _run_s([(0.99, 0.01, 0.95, 0.5)] * 30)[-1] > 0.9


def test_eq3_object_still_while_the_arm_moves_becomes_out() -> None:
    assert _run_s([(0.99, 0.01, 0.02, 0.5)] * 30)[-1] < 0.1


def test_eq3_motion_while_touching_is_no_evidence() -> None:
    p = _run_s([(0.99, 1.0, 0.95, 0.5)] * 30)
    np.testing.assert_allclose(p, 0.5)


def test_eq3_low_level_field_pulls_the_prior() -> None:
    p = _run_s([(0.01, 0.01, 0.0, 0.95)] * 60)  # no motion cue at all; visual field says self
    assert p[-1] > 0.85


def test_mean_under_labels_averages_each_label() -> None:
    labels = np.array([[0, 1, 1], [2, 2, 2]])
    values = np.array([[9.0, 0.2, 0.4], [0.1, 0.2, 0.3]])
    np.testing.assert_allclose(mean_under_labels(labels, values, 4), [9.0, 0.3, 0.2, 0.0])


def test_slots_start_from_the_visual_field_and_empty_slots_return_to_the_prior() -> None:
    cfg = ProtoobjectConfig()
    layer = ProtoobjectSelf(3, cfg)
    layer.start(np.array([True, True, False]), np.array([0.995, 0.3, 0.9]))
    np.testing.assert_allclose(layer.p, [cfg.p_max, 0.3, cfg.prior])  # clamped start, untouched slot
    p = layer.update(
        np.array([True, False, False]),
        np.array([True, True, False]),
        np.array([0.9, 0.9, 0.9]),
        0.99,
        0.0,
        np.array([0.5, 0.5, 0.5]),
    )
    assert p[0] > 0.9 and p[1] == 0.3 and p[2] == cfg.prior  # seen / remembered, unseen / empty
    layer.reset()
    np.testing.assert_array_equal(layer.p, cfg.prior)
