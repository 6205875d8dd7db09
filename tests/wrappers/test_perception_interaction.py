"""Regression tests of the before/after contact check in the whole stack (interaction.py, usability.py).

Synthetic frames at 30 Hz seen by ``PerceptionStack``; P(B_M) is scripted, touch comes from a force
cell, and ``arm_uv`` (the arm's chain, which the robot knows from its kinematics) runs along the grey
arm drawn into the image. The failures these guard against were traced in simulated episodes: an object
hidden by the hand during its push was never discovered, and printed stickers and arm fragments became
"usable" from motion seen where the arm covered them.
"""

from __future__ import annotations

import numpy as np
from selfdisc_gym.wrappers import PerceptionConfig, PerceptionStack
from selfdisc_gym.wrappers.interaction import InteractionConfig

H, W = 120, 160
TABLE = (146, 121, 95)
ARM = (90, 90, 100)
RED, ORANGE = (200, 35, 27), (230, 140, 20)
OFF_VIEW = np.array([[-400.0, -400.0], [-390.0, -390.0]])  # the arm's chain far outside the image


class _ScriptedMotion:
    """Stands in for ArmMotionFilter: P(B_M) read from the script."""

    def reset(self) -> None:
        pass

    def update(self, x: np.ndarray) -> float:
        return float(x[0])


def _frame(box: tuple[int, int, tuple[int, int, int]] | None, arm_to: tuple[int, int] | None) -> np.ndarray:
    img = np.empty((H, W, 3), dtype=np.uint8)
    img[:] = TABLE
    if box is not None:
        x, y, colour = box
        img[y : y + 16, x : x + 16] = colour
    if arm_to is not None:  # a thick straight arm from the bottom-left corner to arm_to (its hand)
        u1, v1 = arm_to
        for t in np.linspace(0.0, 1.0, 200):
            u, v = int(round(t * u1)), int(round(H - 1 + t * (v1 - H + 1)))
            img[max(v - 9, 0) : v + 10, max(u - 9, 0) : u + 10] = ARM
    return img


def _chain(arm_to: tuple[int, int] | None) -> np.ndarray:
    return OFF_VIEW if arm_to is None else np.array([[0.0, H - 1.0], [float(arm_to[0]), float(arm_to[1])]])


def _run(config: PerceptionConfig, script: list[tuple]) -> tuple[float, float]:
    """(largest P(usable), largest P(self)) of the protoobject nearest the box's centre over the frames
    after the arm left; ``script`` rows are (box, arm_to, touching, body_moving)."""
    stack = PerceptionStack((H, W), 1, config)
    stack.motion = _ScriptedMotion()
    best_u, best_s = 0.0, 0.0
    for box, arm_to, touching, moving in script:
        force = np.array([3.0 if touching else 0.0, 0.0])
        p = stack.step(_frame(box, arm_to), np.array([moving]), force, None, None, _chain(arm_to))
        if arm_to is None and box is not None:
            d = np.linalg.norm(p.centroid - np.array([box[0] + 8, box[1] + 8]), axis=1)
            d[~p.valid] = np.inf
            i = int(np.argmin(d))
            if d[i] < 6:
                best_u, best_s = max(best_u, float(p.p_usable[i])), max(best_s, float(p.p_self[i]))
    return best_u, best_s


def _push_under_the_hand(colour: tuple[int, int, int], moves: bool) -> list[tuple]:
    script: list[tuple] = [((60, 40, colour), None, False, 0.99)] * 40  # seen still, the arm moving elsewhere
    x = 60
    for k in range(20):  # the hand covers the object and touches; it moves (or not) under the hand
        x = 60 + (k + 1) if moves else 60
        script.append(((x, 40, colour), (x + 8, 48), True, 0.99))
    script += [((x, 40, colour), None, False, 0.99)] * 40  # the arm has left: the object stands where it is
    return script


def test_object_hidden_during_its_push_and_displaced_after_it_is_discovered() -> None:
    usable, _ = _run(PerceptionConfig(), _push_under_the_hand(RED, moves=True))
    assert usable > 0.5


def test_the_papers_per_frame_reading_misses_the_hidden_push() -> None:
    per_frame = PerceptionConfig(interaction=InteractionConfig(enabled=False))
    usable, _ = _run(per_frame, _push_under_the_hand(RED, moves=True))
    assert usable < 0.5  # it never saw the object move: what the before/after check fixes


def test_sticker_under_the_arm_stays_not_usable() -> None:
    cfg = PerceptionConfig()
    usable, _ = _run(cfg, _push_under_the_hand(ORANGE, moves=False))
    assert usable <= cfg.usability.prior + 1e-9


def test_arm_fragment_stays_not_usable() -> None:
    """An orange piece of the hand moves with the arm, touches something, and rests with the arm in view."""
    cfg = PerceptionConfig()
    stack = PerceptionStack((H, W), 1, cfg)
    stack.motion = _ScriptedMotion()
    worst = 0.0
    for k in range(120):
        hand = (40 + min(k, 60), 50)  # moves for 60 frames, then rests in view
        img = _frame((hand[0] - 8, hand[1] - 8, ORANGE), hand)
        img[hand[1] - 8 : hand[1] + 8, hand[0] - 8 : hand[0] + 8] = ORANGE  # the fragment on the hand
        touching = 50 <= k < 70
        force = np.array([3.0 if touching else 0.0, 0.0])
        p = stack.step(img, np.array([0.99 if k < 60 else 0.01]), force, None, None, _chain(hand))
        worst = max(worst, float(p.p_usable[p.valid].max()) if p.valid.any() else 0.0)
    assert worst <= cfg.usability.prior + 1e-9


def test_ball_rolling_out_of_view_after_its_push_is_discovered() -> None:
    """Traced in proc-train-15: the hand pushes a ball, which rolls on and out of the image while the arm
    withdraws. The visual field takes it for self (it moves while the body moves) and it never rests in
    view, so 0.2 never read it; seen moving clear of the arm's chain, it is displaced and usable."""
    script: list[tuple] = [((60, 40, RED), None, False, 0.99)] * 40
    script += [((60 + k, 40, RED), (68 + k, 48), True, 0.99) for k in range(1, 11)]  # pushed under the hand
    script += [((70 + 3 * k, 40, RED), None, False, 0.99) for k in range(1, 30)]  # rolls off to the right
    stack = PerceptionStack((H, W), 1, PerceptionConfig())
    stack.motion = _ScriptedMotion()
    best = 0.0
    for box, arm_to, touching, moving in script:
        force = np.array([3.0 if touching else 0.0, 0.0])
        p = stack.step(_frame(box, arm_to), np.array([moving]), force, None, None, _chain(arm_to))
        if arm_to is None and p.valid.any():
            d = np.linalg.norm(p.centroid - np.array([box[0] + 8, box[1] + 8]), axis=1)
            near = p.valid & (d < 8)
            best = max(best, float(p.p_usable[near].max()) if near.any() else 0.0)
    assert best > 0.5
