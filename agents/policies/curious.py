"""``curious``: push the slot the robot expects to learn most from about usability, per expected frame.

It acts in the reach options' space (`reach.ReachOptions`: push the protoobject of slot i, or sweep),
as `systematic` does, and reads only the perception: the object table, the protoobject ids and the
per-slot features of `slot_features` (never ground truth). At every decision (docs/METHOD.md
"Choosing a push: expected information gain"):

1. **Label the last push** by the perception's own reading of it (`push_outcome.label_push`: the
   pushed protoobject's P(usable) passed 0.5, fell to ``stayed_below``, or neither) and refit the
   push-outcome model (`push_outcome.OutcomeModel`) on this episode's pushes, from the weights it
   started with (``agents/models/push_outcome.json``, fitted on proc-train by
   ``scripts/fit_push_outcome.py``).
2. **Score every candidate** (the candidates of `systematic`: outbody, not yet believed usable, not the
   table, fewer than ``max_pushes`` pushes, a retry only right after a sweep): with p its P(usable),
   r = P(read) and d = P(displaced | read) from the model, p1 / p0 the P(usable) Eq. 5 gives after
   ``reading_frames`` frames of a displaced / stayed reading (the perception's own likelihoods,
   `wrappers.usability.usability_update`), H the binary entropy in bits,

       EIG = H(p) - [r (d H(p1) + (1 - d) H(p0)) + (1 - r) H(p)] = r [H(p) - d H(p1) - (1 - d) H(p0)]
       score = (EIG + bonus * (sd_r + sd_d)) / frames

   with sd_r, sd_d the ensembles' spreads (their disagreement) and ``frames`` the frames the push's plan
   takes from where the hand is (`ReachOptions`' own waypoints: travel, push, withdrawal).
3. **Push the best** if its score reaches ``min_gain`` bits per frame (ties: the lowest id), **else
   sweep** (which brings new protoobjects into memory and gives every retry its chance).
"""

from __future__ import annotations

import importlib.resources
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from selfdisc_gym.agents.policies.controllers import DrivenPolicy, Driver, PushMemory
from selfdisc_gym.agents.policies.push_outcome import OutcomeModel, label_push
from selfdisc_gym.agents.policies.reach import ReachConfig, ReachOptions, Unproject
from selfdisc_gym.agents.policies.systematic import SystematicConfig, equally_good
from selfdisc_gym.wrappers.perception import PerceptionConfig
from selfdisc_gym.wrappers.usability import usability_tensor, usability_update
from selfdisc_gym.wrappers.wrapper import OBJECT_COLUMNS

#: the shipped push-outcome model (package resource)
MODEL_FILE = "push_outcome.json"

_P_SELF, _P_USABLE = (OBJECT_COLUMNS.index(c) for c in ("p_self", "p_usable"))


@dataclass(frozen=True)
class CuriousConfig:
    """The explorer's parameters (module docstring)."""

    reading_frames: int = 10  # frames of reading a push's outcome gives Eq. 5 (p1, p0), of the check's 150; chosen
    bonus: float = 0.0  # bits per unit of ensemble spread (the disagreement bonus); chosen on proc-train (0.5 measured)
    min_gain: float = 0.0  # bits per frame below which the sweep is played; chosen on proc-train
    stayed_below: float = 0.075  # P(usable) at or below which a push reads "stayed" (under the prior 0.1); chosen
    max_self: float = 0.5  # as SystematicConfig
    max_area: float = 0.2  # as SystematicConfig
    max_pushes: int = 2  # as SystematicConfig

    def __post_init__(self) -> None:
        if not isinstance(self.reading_frames, int) or self.reading_frames < 1:
            raise ValueError(f"CuriousConfig.reading_frames must be an integer >= 1, got {self.reading_frames!r}")
        for name in ("bonus", "min_gain"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"CuriousConfig.{name} must be a finite number >= 0, got {value!r}")
        if not 0 < self.stayed_below < 0.5:
            raise ValueError(f"CuriousConfig.stayed_below must be in (0, 0.5), got {self.stayed_below}")
        SystematicConfig(self.max_self, self.max_area, self.max_pushes)  # the same checks

    @property
    def candidates(self) -> SystematicConfig:
        return SystematicConfig(self.max_self, self.max_area, self.max_pushes)


def entropy(p: np.ndarray) -> np.ndarray:
    """Binary entropy in bits, 0 at p = 0 and 1."""
    p = np.clip(np.asarray(p, dtype=np.float64), 0.0, 1.0)
    q = 1.0 - p
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -(np.where(p > 0, p * np.log2(p), 0.0) + np.where(q > 0, q * np.log2(q), 0.0))
    return h


def after_reading(
    p: np.ndarray, p_self: np.ndarray, reading: int, frames: int, tensor: np.ndarray, perception: PerceptionConfig
) -> np.ndarray:
    """P(usable) after ``frames`` frames of the interaction check's ``reading`` (1 displaced, 0 stayed):
    Eq. 5 with (B_M = 1, T = 1, O_M = reading), as `wrappers.usability.Usability` takes a reading."""
    out = np.asarray(p, dtype=np.float64)
    o = np.full(out.shape, float(reading))
    for _ in range(frames):
        out = usability_update(out, 1.0, 1.0, o, p_self, tensor, perception.usability)
    return out


def expected_gain(
    p: np.ndarray, p_read: np.ndarray, p_displaced: np.ndarray, p1: np.ndarray, p0: np.ndarray
) -> np.ndarray:
    """EIG in bits of a push (module docstring): r [H(p) - d H(p1) - (1 - d) H(p0)]."""
    r, d = np.asarray(p_read, float), np.asarray(p_displaced, float)
    return r * (entropy(p) - d * entropy(p1) - (1.0 - d) * entropy(p0))


def shipped_outcome_model(seed: int | None = 0) -> OutcomeModel:
    """The push-outcome model shipped in the package's ``models/`` (a fresh one if it is absent)."""
    path = importlib.resources.files("selfdisc_gym.agents") / "models" / MODEL_FILE
    if not path.is_file():
        return OutcomeModel.fresh(seed=seed)
    return OutcomeModel.load(str(path), seed=seed)


class CuriousReach(DrivenPolicy):
    """The explorer of the module docstring as ``obs -> joint velocities`` (`DrivenPolicy`).

    Args:
        unproject, n_slots, reach_config, dt: the reach options' (`ReachOptions`).
        ids: the perception's protoobject ids getter (`controllers.perception_ids(env)`).
        slots: the per-slot features of the perception (`slot_features.PerceptionSlots`).
        perception: the perception's parameters (Eq. 5's likelihoods and the prior).
        model: the push-outcome model to start each episode from (`shipped_outcome_model` by default).
        seed: seeds the sweeps' depths and the model's resampling.
        config: the explorer's parameters.

    ``log`` holds this episode's labelled pushes (feature row, label), for fitting the model offline;
    ``scores`` the last decision's score per slot (NaN: not a candidate).
    """

    def __init__(
        self,
        unproject: Unproject,
        n_slots: int,
        ids: Any,
        slots: Any,
        perception: PerceptionConfig,
        model: OutcomeModel | None = None,
        seed: int | None = None,
        config: CuriousConfig | None = None,
        reach_config: ReachConfig | None = None,
        *,
        dt: float,
    ) -> None:
        super().__init__(Driver(ReachOptions(unproject, n_slots, reach_config, seed, dt=dt), PushMemory(), ids))
        self.config = config or CuriousConfig()
        if not isinstance(perception, PerceptionConfig):
            raise ValueError(f"curious: perception must be a PerceptionConfig, got {type(perception).__name__}")
        self.slots = slots
        self.perception = perception
        po = perception.protoobject
        self.tensor = usability_tensor(perception.usability, (po.p_move_self_body_still, po.p_move_self_body_moving))
        self.model = model or shipped_outcome_model(seed)
        # a scratch controller: the frames of each option's plan, without touching the real one's state
        self._planner = ReachOptions(unproject, n_slots, reach_config, 0, dt=dt)
        self.log: list[tuple[np.ndarray, int]] = []
        self.scores = np.full(n_slots, np.nan)
        self._last: tuple[int, np.ndarray] | None = None  # (id, feature row) of the last push

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.model.reset(seed)
        self.log = []
        self._last = None
        self.scores = np.full(self.scores.shape, np.nan)

    def plan_frames(self, option: int, obs: dict[str, Any]) -> int:
        """Frames the option's plan takes from the hand's current place (its waypoints' distances over
        their speeds, without the slack)."""
        planner = self._planner
        planner.begin(option, obs["objects"], np.shape(obs["image"])[:2], obs["joint_pos"])
        frames = sum(budget - planner.config.slack_frames for _, _, budget in planner._plan) + planner._wait
        planner.reset()
        return max(int(frames), 1)

    def _label_last(self, obs: dict[str, Any], ids: np.ndarray) -> None:
        if self._last is None:
            return
        pid, row = self._last
        self._last = None
        where = np.flatnonzero(ids == pid)
        p_after = float(obs["objects"][where[0], _P_USABLE]) if len(where) else None
        label = label_push(p_after, self.perception.usability.prior, self.config.stayed_below)
        self.log.append((row, label))
        self.model.observe(row, label)

    def decide(self, obs: dict[str, Any]) -> int:
        memory = self.driver.memory
        assert memory is not None and self.driver.ids is not None
        ids = np.asarray(self.driver.ids())
        self._label_last(obs, ids)
        k = len(ids)
        self.scores = np.full(k, np.nan)
        options = equally_good(obs["objects"], ids, memory.counts, memory.swept, self.config.candidates)
        if options == [k]:
            return k
        features = self.slots(obs, memory.counts)
        rows = np.asarray(obs["objects"], dtype=np.float64)
        pred = self.model.predict(features[options])
        p = rows[options, _P_USABLE]
        p_self = rows[options, _P_SELF]
        c = self.config
        p1 = after_reading(p, p_self, 1, c.reading_frames, self.tensor, self.perception)
        p0 = after_reading(p, p_self, 0, c.reading_frames, self.tensor, self.perception)
        gain = expected_gain(p, pred["p_read"], pred["p_displaced"], p1, p0)
        gain = gain + c.bonus * (pred["read_sd"] + pred["displaced_sd"])
        frames = np.array([self.plan_frames(s, obs) for s in options], dtype=np.float64)
        score = gain / frames
        self.scores[options] = score
        best = int(np.argmax(score))  # options are in id order: ties go to the lowest id
        if not score[best] >= c.min_gain:
            return k
        slot = int(options[best])
        self._last = (int(ids[slot]), features[slot].copy())
        return slot
