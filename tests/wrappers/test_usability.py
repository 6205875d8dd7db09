"""Usability (Eq. 5, Table II, usability.py) and its gate, including the paper's Fig. 3."""

from __future__ import annotations

import numpy as np
import pytest
from selfdisc_gym.wrappers import TABLE_II, UsabilityConfig
from selfdisc_gym.wrappers.usability import (
    P_S_GIVEN_U,
    table_ii,
    usability_gate,
    usability_tensor,
    usability_update,
)

PU, PO = 1 / 8, 0.15
#: docs/METHOD.md "Layer 3", row by row: (B_M, T, O_M, P(O_M|..,U=1), P(O_M|..,U=0))
METHOD_TABLE = [
    (0, 0, 0, PU, PU),
    (0, 1, 0, 0.08, PU),
    (1, 0, 0, PU, PU),
    (1, 1, 0, PO, 1 - PO),
    (0, 0, 1, PU, PU),
    (0, 1, 1, PU, PU),
    (1, 0, 1, PU, PU),
    (1, 1, 1, 1 - PO, PO),
]


@pytest.mark.parametrize("b, t, o, p1, p0", METHOD_TABLE)
def test_table_ii_entry_matches_method(b: int, t: int, o: int, p1: float, p0: float) -> None:
    assert table_ii(b, t, o, 1) == pytest.approx(p1)
    assert table_ii(b, t, o, 0) == pytest.approx(p0)
    assert TABLE_II[(b, t, o)] == pytest.approx((p1, p0))


def test_table_ii_has_exactly_eight_entries_and_the_touching_moving_pair_is_a_distribution() -> None:
    assert len(TABLE_II) == 8
    for u in (0, 1):
        assert table_ii(1, 1, 0, u) + table_ii(1, 1, 1, u) == pytest.approx(1.0)


def test_p_s_given_u_is_table_ii() -> None:
    np.testing.assert_allclose(P_S_GIVEN_U, [[0.5, 0.5], [0.53, 0.47]])


def test_exact_form_tensor_is_table_times_p_s_given_u() -> None:
    cfg = UsabilityConfig(s_term_needs_touch=False, self_motion_is_body=False)
    k = usability_tensor(cfg)
    for (b, t, o), (p1, p0) in TABLE_II.items():
        for s in (0, 1):
            assert k[1, b, t, o, s] == pytest.approx(p1 * P_S_GIVEN_U[1, s])
            assert k[0, b, t, o, s] == pytest.approx(p0 * P_S_GIVEN_U[0, s])


def _run_u(cfg: UsabilityConfig, frames: list[tuple[float, float, float, float]]) -> np.ndarray:
    k = usability_tensor(cfg)
    p = np.array([cfg.prior])
    out = []
    for bm, t, om, s in frames:
        p = usability_update(p, bm, t, np.array([om]), np.array([s]), k, cfg)
        out.append(p[0])
    return np.array(out)


def test_fig3_usable_rises_only_with_touch_and_arm_then_object_moving() -> None:
    cfg = UsabilityConfig()
    frames = (
        [(0.99, 0.01, 0.02, 0.02)] * 60  # arm moves, no touch, object still (outbody)
        + [(0.01, 0.01, 0.95, 0.02)] * 30  # object moves by itself, arm still, no touch
        + [(0.99, 0.01, 0.95, 0.02)] * 30  # arm and object move, no touch
        + [(0.99, 0.95, 0.95, 0.02)] * 10  # arm moves, touches, object moves: the causal pattern
    )
    p = _run_u(cfg, frames)
    assert p[:90].max() <= cfg.prior + 1e-9  # no joint motion: nothing but evidence against
    assert p[:120].max() < 0.25  # arm and object move without touch: only the 1 % touch leaks in
    assert p[-1] > 0.9


def test_fig3_usable_falls_when_touched_object_does_not_move_or_is_self() -> None:
    cfg = UsabilityConfig()
    up = [(0.99, 0.95, 0.95, 0.02)] * 10
    still = [(0.99, 0.95, 0.02, 0.02)] * 10  # arm moves and touches, object stays still
    p = _run_u(cfg, up + still)
    assert p[9] > 0.9 and p[-1] < 0.1
    selfish = [(0.99, 0.95, 0.95, 0.98)] * 40  # the "object" moves with the arm: it is self
    p = _run_u(cfg, up + selfish)
    assert p[-1] < p[9] and np.all(np.diff(p[10:]) <= 1e-12)


def test_untouched_outbody_region_never_becomes_usable_but_would_under_the_printed_s_term() -> None:
    frames = [(0.99, 0.01, 0.02, 0.02)] * 450 + [(0.01, 0.01, 0.0, 0.02)] * 450
    assert _run_u(UsabilityConfig(), frames).max() < 0.5
    printed = UsabilityConfig(s_term_needs_touch=False)
    assert _run_u(printed, frames).max() > 0.5  # why the S term needs touch (usability.py docstring)


def test_arm_touching_its_own_moving_part_is_not_usable() -> None:
    frames = [(0.99, 0.95, 0.95, 0.95)] * 100
    assert _run_u(UsabilityConfig(), frames).max() < 0.5
    assert _run_u(UsabilityConfig(self_motion_is_body=False), frames).max() > 0.5


def test_usability_posterior_stays_clamped() -> None:
    cfg = UsabilityConfig()
    p = _run_u(cfg, [(0.99, 0.95, 0.95, 0.02)] * 50 + [(0.99, 0.95, 0.02, 0.02)] * 50)
    assert p.max() <= cfg.p_max + 1e-12 and p.min() >= cfg.p_min - 1e-12


def test_gate_function_entry_by_entry() -> None:
    cfg = UsabilityConfig(min_age=30, min_outbody_frames=5, self_motion_veto=1.0)
    prev = np.full(5, 0.2)
    new = np.array([0.6, 0.6, 0.6, 0.6, 0.1])
    age = np.array([30, 29, 40, 40, 40])
    quiet = np.array([5, 5, 4, 5, 5])
    score = np.array([0.0, 0.0, 0.0, 1.5, 1.5])
    out = usability_gate(prev, new, age, quiet, score, cfg)
    # ready and not vetoed -> new; too young -> prev; too few quiet frames -> prev;
    # vetoed -> no rise; vetoed but falling -> falls
    np.testing.assert_allclose(out, [0.6, 0.2, 0.2, 0.2, 0.1])


def test_free_slot_is_outbody_but_a_free_slot_lying_on_the_arm_is_held_at_the_prior() -> None:
    """``free``: seen moving on its own clear of the arm's chain (interaction.py). Such a slot's displaced
    reading raises P(U) though the visual field believes it self; once its segment lies mostly on the arm
    (it merged with the hand coming back) it is held at the prior like any arm-like slot."""
    from selfdisc_gym.wrappers.usability import Usability

    one = np.ones(1, dtype=bool)
    u = Usability(1)
    u.start(one)
    args = dict(seen=one, valid=one, new=~one, age=np.full(1, 50), p_moving=np.ones(1), p_self=np.full(1, 0.95),
                p_body_moving=0.9, p_touch=0.0, recalled=[], readings=np.ones(1, dtype=np.int64))  # fmt: skip
    held = Usability(1)
    held.start(one)
    for _ in range(5):
        p_free = u.update(**args, on_arm=np.zeros(1), free=one)[0]
        p_held = held.update(**args, on_arm=np.zeros(1), free=~one)[0]
    assert p_free > 0.9 and p_held == pytest.approx(u.config.prior)
    assert u.update(**args, on_arm=np.full(1, 0.8), free=one)[0] == pytest.approx(u.config.prior)


def test_an_armlike_slot_shows_the_prior_and_takes_back_its_belief_when_clear_of_the_arm() -> None:
    """A slot lying mostly in the arm region (``on_arm`` > 0.5) holds no usable object while it does; with
    ``hold_armlike`` what it had learned is set aside (`belief`) and comes back once it is clear."""
    from selfdisc_gym.wrappers.usability import Usability

    one = np.ones(1, dtype=bool)
    args = dict(seen=one, valid=one, new=~one, age=np.full(1, 50), p_moving=np.zeros(1), p_self=np.full(1, 0.05),
                p_body_moving=0.9, p_touch=0.0, recalled=[], readings=np.full(1, -1, dtype=np.int64))  # fmt: skip
    for hold, back in ((True, 0.9), (False, None)):
        u = Usability(1, UsabilityConfig(hold_armlike=hold))
        u.p[:] = 0.9
        for _ in range(3):  # the arm over it
            assert u.update(**args, on_arm=np.full(1, 0.8), free=~one)[0] == pytest.approx(u.config.prior)
        assert u.belief[0] == pytest.approx(0.9 if hold else u.config.prior)
        got = u.update(**args, on_arm=np.zeros(1), free=~one)[0]  # clear again
        assert got == pytest.approx(u.config.prior if back is None else back), hold
    u = Usability(1)
    u.p[:] = 0.9
    u.update(**args, on_arm=np.full(1, 0.8), free=~one)
    u.start(one)  # another protoobject in the slot: nothing set aside comes back to it
    assert u.update(**args, on_arm=np.zeros(1), free=~one)[0] == pytest.approx(u.config.prior)


def test_a_discovered_slot_beside_the_arm_is_shown_unless_its_mask_holds_what_the_robot_believes_itself() -> None:
    """In the chain's band (``on_arm`` > 0.5) a discovered slot keeps showing its P(U) while at most
    ``known_self_share`` of its mask is believed self; more (the hand merged with it), and it is hidden."""
    from selfdisc_gym.wrappers.usability import Usability

    one = np.ones(1, dtype=bool)
    args = dict(seen=one, valid=one, new=~one, age=np.full(1, 50), p_moving=np.zeros(1), p_self=np.full(1, 0.05),
                p_body_moving=0.9, p_touch=0.0, recalled=[], readings=np.full(1, -1, dtype=np.int64),
                on_arm=np.full(1, 0.8), free=~one)  # fmt: skip
    for p0, on_self, share, shown in ((0.9, 0.1, 0.25, True), (0.9, 0.4, 0.25, False), (0.4, 0.1, 0.25, False),
                                      (0.9, 0.1, 1.0, False)):  # fmt: skip
        u = Usability(1, UsabilityConfig(known_self_share=share))
        u.p[:] = p0
        got = u.update(**args, on_self=np.full(1, on_self))[0]
        assert got == pytest.approx(p0 if shown else u.config.prior), (p0, on_self, share)
