"""``systematic``: the strongest simple scripted explorer on the reach options (a baseline for learned ones).

It acts in the same action space as a learned reach policy (`reach.ReachOptions`: push the protoobject
of working-memory slot i, or sweep) and reads the same observation (`SelfPerception`'s object table and
the protoobject ids), never ground truth. Rule, at every decision:

1. **Push what was never pushed**: among the valid slots whose protoobject is a candidate (P(self) <
   ``max_self``: not the arm; P(usable) <= 0.5: not discovered yet; box area < ``max_area`` of the
   image: not the table or the background), push the one whose protoobject id was pushed least often,
   first attended first (lowest id) among equals, as long as it has had fewer than ``max_pushes``
   pushes, and only ids with no push at all before any second push.
2. **Otherwise sweep**, which brings objects not yet attended into the working memory and moves
   whatever lies on the sweep's line; after a sweep, the candidates pushed fewer than ``max_pushes``
   times get their next push (a push can miss: the centroid pixel unprojected beside the object).
3. Never two retries in a row without a sweep between them; with no candidate at all, sweep.

The order depends on what the slots hold (ids, beliefs), never on the slot's index. Pushes are
remembered by protoobject id (`controllers.PushMemory`), as the learned policies' are.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from selfdisc_gym.agents.policies.controllers import DrivenPolicy, Driver, PushMemory
from selfdisc_gym.agents.policies.reach import ReachConfig, ReachOptions, Unproject
from selfdisc_gym.wrappers.wrapper import OBJECT_COLUMNS

#: the object table's columns the rule reads (`OBJECT_COLUMNS`)
_VALID, _W, _H, _P_SELF, _P_USABLE = (OBJECT_COLUMNS.index(c) for c in ("valid", "w", "h", "p_self", "p_usable"))


@dataclass(frozen=True)
class SystematicConfig:
    """The rule's thresholds (module docstring)."""

    max_self: float = 0.5  # P(self) at or above which a protoobject is taken for the arm; chosen
    max_area: float = 0.2  # box area (fraction of the image) at or above which it is the table or background; chosen
    max_pushes: int = 2  # pushes of one protoobject id at most; chosen (a second push catches a missed one)

    def __post_init__(self) -> None:
        if not 0 < self.max_self <= 1:
            raise ValueError(f"SystematicConfig.max_self must be in (0, 1], got {self.max_self}")
        if not 0 < self.max_area <= 1:
            raise ValueError(f"SystematicConfig.max_area must be in (0, 1], got {self.max_area}")
        if not isinstance(self.max_pushes, int) or self.max_pushes < 1:
            raise ValueError(f"SystematicConfig.max_pushes must be an integer >= 1, got {self.max_pushes!r}")


def choose(
    objects: np.ndarray, ids: np.ndarray, counts: dict[int, int], last_was_sweep: bool, config: SystematicConfig
) -> int:
    """The rule of the module docstring: the option to play (a slot index, or K for the sweep).

    Args:
        objects: (K, 8) `SelfPerception` rows (`OBJECT_COLUMNS`: valid, cx, cy, w, h, p_self, p_usable, p_moving).
        ids: (K,) the slots' protoobject ids (-1: empty).
        counts: pushes so far per protoobject id.
        last_was_sweep: the previous decision was a sweep (or there was none yet).
    """
    return equally_good(objects, ids, counts, last_was_sweep, config)[0]


def equally_good(
    objects: np.ndarray, ids: np.ndarray, counts: dict[int, int], last_was_sweep: bool, config: SystematicConfig
) -> list[int]:
    """The options the rule ranks first, `choose`'s first: the candidates with the fewest pushes (in the
    order of their ids), or the sweep alone. The order among them (first attended first) only makes
    the rule deterministic; any of them follows it (`imitation` clones the set)."""
    rows = np.asarray(objects, dtype=np.float64)
    ids = np.asarray(ids).reshape(-1)
    k = rows.shape[0]
    if ids.shape != (k,):
        raise ValueError(f"systematic: ids must have one entry per slot ({k},), got shape {ids.shape}")
    candidates: list[tuple[int, int, int]] = []  # (pushes, id, slot)
    for slot in range(k):
        j = int(ids[slot])
        valid, w, h, p_self, p_usable = rows[slot, [_VALID, _W, _H, _P_SELF, _P_USABLE]]
        if j < 0 or valid < 0.5 or p_self >= config.max_self or p_usable > 0.5 or w * h >= config.max_area:
            continue
        n = counts.get(j, 0)
        if n < config.max_pushes:
            candidates.append((n, j, slot))
    if not candidates:
        return [k]
    fewest = min(n for n, _, _ in candidates)
    if fewest > 0 and not last_was_sweep:  # a retry waits for a sweep
        return [k]
    return [slot for n, _, slot in sorted(candidates) if n == fewest]


class SystematicReach(DrivenPolicy):
    """The scripted explorer of the module docstring as ``obs -> joint velocities`` (`DrivenPolicy`).

    Args:
        unproject, n_slots, reach_config, dt: the reach options' (`ReachOptions`).
        ids: the perception's protoobject ids getter (`controllers.perception_ids(env)`).
        seed: seeds the sweeps' depths.
        config: the rule's thresholds.
    """

    def __init__(
        self,
        unproject: Unproject,
        n_slots: int,
        ids: Any,
        seed: int | None = None,
        config: SystematicConfig | None = None,
        reach_config: ReachConfig | None = None,
        *,
        dt: float,
    ) -> None:
        super().__init__(Driver(ReachOptions(unproject, n_slots, reach_config, seed, dt=dt), PushMemory(), ids))
        self.config = config or SystematicConfig()

    def decide(self, obs: dict[str, Any]) -> int:
        memory = self.driver.memory
        assert memory is not None and self.driver.ids is not None
        return choose(obs["objects"], self.driver.ids(), memory.counts, memory.swept, self.config)
