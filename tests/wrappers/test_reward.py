"""The intrinsic reward on synthetic belief sequences: new knowledge pays once per id, novelty by push counts."""

from __future__ import annotations

import numpy as np
import pytest
from selfdisc_gym.wrappers.reward import (
    IntrinsicReward,
    PushNovelty,
    RewardConfig,
    binary_entropy,
    usable_knowledge,
)

MAP = np.full((4, 4), 0.5)


def _only(term: str) -> RewardConfig:
    flags = {f"use_{t}": t == term for t in IntrinsicReward.TERMS}
    return RewardConfig(**flags)


def _run(reward: IntrinsicReward, beliefs: list[dict[int, float]]) -> list[float]:
    """The totals of a sequence of frames, each {id: P(usable)}; the first frame starts the episode."""
    out = []
    for frame in beliefs:
        ids = np.array(list(frame), dtype=np.int64)
        pu = np.array(list(frame.values()), dtype=np.float64)
        total, _ = reward(MAP, ids, pu, 0.0)
        out.append(total)
    return out


def _push(j: int, others: dict[int, float], peak: float = 0.95) -> list[dict[int, float]]:
    """A push of id j from the prior to ``peak``, while Eq. 5's touch cue lowers the others to 0.05."""
    low = dict.fromkeys(others, 0.05)
    return [{**low, j: p} for p in (0.3, 0.6, 0.8, peak)]


def test_usable_knowledge_is_zero_up_to_one_half_and_one_minus_entropy_above() -> None:
    p = np.array([0.05, 0.1, 0.5, 0.6, 0.9, 0.99])
    k = usable_knowledge(p)
    assert np.all(k[:3] == 0.0)
    np.testing.assert_allclose(k[3:], 1.0 - binary_entropy(p[3:]))
    assert np.all(np.diff(k[2:]) > 0)


def test_a_repeated_push_pays_nothing_the_second_time() -> None:
    reward = IntrinsicReward(_only("new_knowledge"))
    start = [{0: 0.1, 1: 0.1}]
    first = _push(0, {1: 0.1})
    fall = [{0: 0.3, 1: 0.1}]  # the pushed id's belief falls while the hand pushes elsewhere ...
    second = _push(0, {1: 0.1})  # ... and the same push brings it back to the same peak
    totals = _run(reward, start + first + fall + second)
    paid_first = sum(totals[1:5])
    assert paid_first == pytest.approx(float(usable_knowledge(0.95)), abs=1e-12)
    assert sum(totals[5:]) == 0.0  # the climb back pays nothing
    # the paper's usable_info pays the climb back again (the loop new_knowledge removes)
    info = IntrinsicReward(_only("usable_info"))
    totals = _run(info, start + first + fall + second)
    assert sum(totals[6:]) > 0.5


def test_a_higher_peak_pays_only_the_difference_and_a_new_id_pays_in_full() -> None:
    reward = IntrinsicReward(_only("new_knowledge"))
    totals = _run(reward, [{0: 0.1}] + _push(0, {}, peak=0.8) + [{0: 0.3}] + _push(0, {}, peak=0.95))
    assert sum(totals[6:]) == pytest.approx(float(usable_knowledge(0.95) - usable_knowledge(0.8)), abs=1e-12)
    new = _run(reward, [{0: 0.95, 7: 0.1}] + _push(7, {0: 0.95}))
    assert sum(new) == pytest.approx(float(usable_knowledge(0.95)), abs=1e-12)  # id 7 is new, id 0 known


def test_certainty_about_not_usable_pays_nothing() -> None:
    reward = IntrinsicReward(_only("new_knowledge"))
    totals = _run(reward, [{0: 0.5, 1: 0.5}, {0: 0.05, 1: 0.2}, {0: 0.05, 1: 0.05}])
    assert totals == [0.0, 0.0, 0.0]


def test_reset_forgets_the_records() -> None:
    reward = IntrinsicReward(_only("new_knowledge"))
    once = sum(_run(reward, [{0: 0.1}] + _push(0, {})))
    reward.reset()
    assert sum(_run(reward, [{0: 0.1}] + _push(0, {}))) == pytest.approx(once) and once > 0.5


def test_the_paper_terms_stay_and_new_knowledge_is_off_by_default() -> None:
    config = RewardConfig()
    assert (config.use_self_info, config.use_usable_info, config.use_certain_bonus) == (True, True, True)
    assert not config.use_new_knowledge and not config.use_touch_novelty
    total, terms = IntrinsicReward()(MAP, np.array([0]), np.array([0.95]), 0.0)
    assert set(terms) == {"self_info", "usable_info", "certain_bonus", "touch_novelty", "new_knowledge"}
    assert terms["new_knowledge"] == pytest.approx(float(usable_knowledge(0.95)))  # reported, not paid
    assert total == pytest.approx(2.0)  # certain_bonus: 0.5 and 0.9 crossed; no previous frame for the info terms


def test_push_novelty_decays_with_the_pushes_of_the_same_id_and_resets() -> None:
    novelty = PushNovelty()
    assert [novelty(3), novelty(3), novelty(3)] == pytest.approx([1.0, 1 / np.sqrt(2), 1 / np.sqrt(3)])
    assert novelty(4) == 1.0  # a new id pays in full
    assert novelty(-1) == 0.0 and -1 not in novelty.counts  # an empty slot or a sweep
    novelty.reset()
    assert novelty(3) == 1.0


def test_push_novelty_pays_nothing_for_a_protoobject_already_believed_usable() -> None:
    novelty = PushNovelty()
    assert novelty(7, usable=True) == 0.0  # a discovered object: nothing new to learn by pushing it
    assert novelty.counts == {7: 1}  # but the push is counted
    assert novelty(7) == pytest.approx(1 / np.sqrt(2))  # its belief fell back: a second push


def test_new_knowledge_weight_is_validated() -> None:
    with pytest.raises(ValueError, match="w_new_knowledge"):
        RewardConfig(w_new_knowledge=float("nan"))
