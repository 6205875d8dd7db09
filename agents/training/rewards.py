"""Switch and weight the intrinsic reward terms of `SelfPerception` from the command line (the ablation).

The terms and their equations live in ``wrappers/reward.py`` (`RewardConfig`, `IntrinsicReward.TERMS`):
each term ``t`` has a switch ``use_t`` and a weight ``w_t``. `apply_reward_overrides` returns a new
`PerceptionConfig` whose ``reward`` has the named terms on (all others off) and the given weights; the
rest of the perception is left at its defaults, so a policy trained with overrides is still evaluated
with the same perception as the naive motion.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from typing import Any


def reward_term_names() -> tuple[str, ...]:
    """The intrinsic reward's term names (``IntrinsicReward.TERMS``)."""
    from selfdisc_gym.wrappers import IntrinsicReward

    return tuple(IntrinsicReward.TERMS)


def apply_reward_overrides(
    config: Any,
    terms: Iterable[str] | None,
    weights: Mapping[str, float],
    thresholds: Iterable[float] | None = None,
) -> Any:
    """``config`` with ``reward`` switched to exactly ``terms`` (None: unchanged) and re-weighted.

    Args:
        config: a `PerceptionConfig`.
        terms: names of the terms to switch on; every other term is switched off. None keeps the switches.
        weights: term name -> weight (``w_<name>``).
        thresholds: ``certain_bonus``'s P(usable) levels (``certain_thresholds``); None keeps them.

    Raises:
        ValueError: an unknown term name, a weight that is not a finite number, or a threshold outside (0, 1).
    """
    known = reward_term_names()
    changes: dict[str, Any] = {}
    if terms is not None:
        terms = tuple(terms)
        unknown = [t for t in terms if t not in known]
        if unknown:
            raise ValueError(f"reward terms {unknown} unknown; expected some of {list(known)}")
        changes.update({f"use_{t}": t in terms for t in known})
    for name, weight in weights.items():
        if name not in known:
            raise ValueError(f"reward weight for {name!r}: unknown term; expected one of {list(known)}")
        weight = float(weight)
        if weight != weight or weight in (float("inf"), float("-inf")):
            raise ValueError(f"reward weight for {name!r} must be finite, got {weight}")
        changes[f"w_{name}"] = weight
    if thresholds is not None:
        levels = tuple(float(t) for t in thresholds)
        if not levels or not all(0.0 < t < 1.0 for t in levels):
            raise ValueError(f"reward thresholds: expected P(usable) levels in (0, 1), got {list(levels)}")
        changes["certain_thresholds"] = levels
    return dataclasses.replace(config, reward=dataclasses.replace(config.reward, **changes))


def perception_with_reward(
    env: Any,
    terms: Iterable[str] | None = None,
    weights: Mapping[str, float] | None = None,
    intrinsic_weight: float = 1.0,
) -> Any:
    """`SelfPerception` around ``env`` with the reward terms switched and weighted (default perception).

    A plain function of the env and keyword arguments, so that an rl-zoo3 ``env_wrapper`` list can name it
    with its options.
    """
    from selfdisc_gym.wrappers import PerceptionConfig, SelfPerception

    config = apply_reward_overrides(PerceptionConfig(), terms, dict(weights or {}))
    return SelfPerception(env, config=config, intrinsic_weight=intrinsic_weight)
