"""Stack-level usability gating (usability.py docstring, ``usability_gate``) on synthetic frames.

These tests read Eq. 5 the paper's way, with this frame's O_M (``InteractionConfig(enabled=False)``);
the default before/after contact reading has its own tests (test_interaction.py).

Two boxes on a uniform table seen by ``PerceptionStack``. P(B_M) is scripted (a stub in place of the
CUSUM filter, which has its own tests) and touch comes from the force cells (Eq. 2). Script, 30 Hz:

* frames 0-44: the arm moves, touches nothing; the red box stays still, the blue box moves along
  (as an arm fragment merged with a still object does);
* frames 45-79: the arm moves, touches nothing, both boxes still;
* frames 80-109: the arm moves and touches; both boxes move (pushed).

Expected: the red box is discovered (P(U) > 0.5); the blue box, seen moving with the untouched arm,
is not, although without the veto it would be (its P(self) has fallen back to outbody by then).
Without 1 s of tracking before the push, or never seen still while the arm moved, nothing is usable.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from selfdisc_gym.wrappers import BeliefStore, PerceptionConfig, PerceptionStack
from selfdisc_gym.wrappers.interaction import InteractionConfig

H, W = 120, 160
TABLE = (146, 121, 95)
RED, BLUE = (200, 35, 27), (30, 60, 200)
N_CELLS = 8
#: the paper's per-frame reading of Eq. 5's O_M, which these tests are about
PER_FRAME = PerceptionConfig(interaction=InteractionConfig(enabled=False))


class _ScriptedMotion:
    """Stands in for ArmMotionFilter: P(B_M) read from the script."""

    def __init__(self) -> None:
        self.value = 0.01

    def reset(self) -> None:
        self.value = 0.01

    def update(self, x: np.ndarray) -> float:
        return float(x[0])


def _frame(red_x: float, blue_x: float) -> np.ndarray:
    img = np.empty((H, W, 3), dtype=np.uint8)
    img[:] = TABLE
    rx, bx = int(round(red_x)), int(round(blue_x))
    img[40:56, rx : rx + 16] = RED
    img[75:91, bx : bx + 16] = BLUE
    return img


def _run(config: PerceptionConfig, arm_moves_early: bool = True) -> dict[str, np.ndarray]:
    stack = PerceptionStack((H, W), 1, config)
    stack.motion = _ScriptedMotion()
    red_x, blue_x = 40.0, 20.0
    traces: dict[str, list[float]] = {"red": [], "blue": [], "red_self": [], "blue_self": []}
    for k in range(110):
        moving = 0.99 if (arm_moves_early or k >= 80) else 0.01
        touching = k >= 80
        if k < 45:
            blue_x += 1.0
        if touching:
            red_x += 1.5
            blue_x += 1.5
        force = np.zeros(N_CELLS)
        if touching:
            force[0] = 3.0
        p = stack.step(_frame(red_x, blue_x), np.array([moving]), force, None, None)
        for name, (x, y) in (("red", (red_x + 8, 48)), ("blue", (blue_x + 8, 83))):
            d = np.linalg.norm(p.centroid - np.array([x, y]), axis=1)
            d[~p.valid] = np.inf
            i = int(np.argmin(d))
            found = np.isfinite(d[i]) and d[i] < 6
            traces[name].append(float(p.p_usable[i]) if found else np.nan)
            traces[name + "_self"].append(float(p.p_self[i]) if found else np.nan)
    return {key: np.array(v) for key, v in traces.items()}


@pytest.fixture(scope="module")
def default_run() -> dict[str, np.ndarray]:
    return _run(PER_FRAME)


def test_both_boxes_are_tracked_throughout(default_run) -> None:
    assert np.isfinite(default_run["red"][5:]).all()
    assert np.isfinite(default_run["blue"][5:]).all()


def test_pushed_box_that_stayed_still_while_the_arm_moved_is_discovered(default_run) -> None:
    assert np.nanmax(default_run["red"][:80]) < 0.5  # nothing before the push
    assert np.nanmax(default_run["red"][80:]) > 0.5


def test_box_that_moved_with_the_untouched_arm_is_not_discovered(default_run) -> None:
    blue = default_run["blue"]
    assert np.nanmax(blue) < 0.5
    assert np.nanmax(blue[80:]) <= PER_FRAME.usability.prior + 1e-9  # the veto: no rise at all


def test_without_the_veto_the_same_box_would_be_discovered() -> None:
    cfg = PER_FRAME
    cfg = replace(cfg, usability=replace(cfg.usability, self_motion_veto=float("inf")))
    run = _run(cfg)
    assert np.nanmax(run["blue_self"][70:80]) < 0.2  # outbody again before the push
    assert np.nanmax(run["blue"][80:]) > 0.5


def test_push_within_the_first_second_of_tracking_gains_nothing() -> None:
    cfg = PER_FRAME
    cfg = replace(cfg, usability=replace(cfg.usability, min_age=200))  # tracked < min_age at the push
    run = _run(cfg)
    assert np.nanmax(run["red"]) <= cfg.usability.prior + 1e-9


def test_object_never_seen_still_while_the_arm_moved_gains_nothing() -> None:
    run = _run(PER_FRAME, arm_moves_early=False)  # the arm starts moving with the push
    # the push runs 30 frames; the first min_outbody_frames frames of it have touch, so no quiet frame
    assert np.nanmax(run["red"]) <= PER_FRAME.usability.prior + 1e-9


@pytest.mark.slow
def test_belief_store_stays_bounded_over_a_1500_frame_episode() -> None:
    """Boxes of many colours come and go at random places (some come back where they were): 1500 frames
    issue more protoobject ids than the store may hold, but the store keeps only the ids that can still be
    re-identified (in a slot, or remembered by the working memory)."""
    h, w = 60, 80
    rng = np.random.default_rng(7)
    hues = [(200, 35, 27), (30, 60, 200), (40, 180, 70), (220, 200, 40), (180, 40, 180), (30, 190, 200)]
    places = [(int(x), int(y)) for x, y in rng.integers(4, 60, (12, 2))]
    stack = PerceptionStack((h, w), 0, PerceptionConfig())
    shown: list[list[int]] = []  # [x, y, colour index, frames left]
    peak, remembering = 0, 0
    for _ in range(1500):
        if len(shown) < 4 and rng.random() < 0.12:
            x, y = places[int(rng.integers(len(places)))]
            shown.append([x, y, int(rng.integers(len(hues))), int(rng.integers(6, 30))])
        img = np.full((h, w, 3), (146, 121, 95), np.uint8)
        for x, y, c, _ in shown:
            img[y : y + 8, x : x + 8] = hues[c]
        shown = [[x, y, c, n - 1] for x, y, c, n in shown if n > 1]
        stack.step(img, None, None, None, None)
        mem = stack.attention.memory
        remembering += bool(mem.remembered_ids())
        live = set(mem.ids[mem.valid].tolist()) | set(mem.remembered_ids())
        assert all(pid in stack.beliefs for pid in mem.ids[mem.valid].tolist())
        assert len(stack.beliefs) <= len(live)
        peak = max(peak, len(stack.beliefs))
    issued = stack.attention.memory._next_id
    assert issued > 60, issued  # an unbounded store would hold every one of them
    assert peak <= 30, peak  # (six slots and the protoobjects remembered for 150 frames)
    assert remembering > 750  # forgotten protoobjects were remembered (and their beliefs kept) most of the time


def test_belief_store_keeps_only_the_ids_that_can_come_back() -> None:
    store = BeliefStore()
    zeros = np.zeros(3)
    store.remember(
        np.array([3, 5, -1]),
        np.array([True, True, False]),
        np.array([0.1, 0.2, 0.5]),
        np.array([0.3, 0.4, 0.1]),
        np.array([1, 2, 0]),
        np.array([0.0, 0.5, 0.0]),
        [],
    )
    assert len(store) == 2 and store[5] == (0.2, 0.4, 2, 0.5)
    # 3 left memory but is remembered for re-identification; 5 is gone for good; 7 is new
    store.remember(np.array([7, -1, -1]), np.array([True, False, False]), zeros, zeros, zeros.astype(int), zeros, [3])
    assert 3 in store and 7 in store and 5 not in store and len(store) == 2
    assert store[3] == (0.1, 0.3, 1, 0.0)
