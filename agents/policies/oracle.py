"""The oracle explorer (``--policy oracle``): pushes every object of the scene, a movable one until it moved, read from ground truth.

The upper bound of exploration. Where the reach options (``reach.py``) aim at what the perception
believes is an object, the oracle aims at what the simulator says is one: it reads the ground-truth
objects (``info["objects"]``: label, kind, shape, size, current ``xyz``) and pushes every one of them,
usable or not, fixed objects and printed stickers included. What the perception then makes of the pushes
is measured apart from whether the exploration reached everything.

Ground truth reaches the oracle through one explicit channel and never through its observation: a
policy that declares `ReadsGroundTruth` (a method ``observe_ground_truth(info)``) is handed the env's
``info`` by the evaluation (``evaluation/episode.py``'s ``run_episode``) after the reset and after every
step, before it acts. The perception never sees it: the wrapper's observation and ``info["perception"]``
are the same with or without the oracle.

The pushes (`OraclePushes`, a `Controller` of ``controllers.py`` built on `reach.ReachOptions`' frame
by frame waypoint following, stall detection included):

- order: nearest first, by the distance of the object's place at reset to the hand's resting point
  (``ReachConfig.rest``), so that the arm reaches over pushed objects less often;
- direction: sideways in the camera's view, away from the shoulder (-y) as the reach options push, so
  the arm stays on the object's far side from the camera; an object beyond ``ReachConfig.back_y``, or
  whose -y push start the hand cannot reach, is pushed towards +y instead; a push whose arm would come
  down on a fixed object (the forearm on a tall post between the shoulder and the object: `arm_gap`, from
  the ground-truth poses and sizes) goes the next way, then along +x or -x (`plan_push`);
- one push: lift, travel above the start (``clearance`` before the hand meets the object's bounding
  circle), lower to ``push_height`` (a sticker: ``rub_height``, the hand's tip on the print), push on
  until the object has been moved ``shift`` (a sticker: rub across it; a fixed object: the push stalls
  and ends there), lift, withdraw the arm out of the camera's view (``ReachConfig.rest``) and hold it
  still ``settle_frames`` frames so the camera sees what the push did;
- a movable object that stands less than ``min_moved`` from where its push began (the hand grazed it, or
  it turned in place) is pushed again from where it now stands; a fixed object or sticker whose push did
  not touch it (``info["touching"]`` during the push: e.g. wedged between others, where the hand met a
  neighbour) is followed by a press from above at its centre (the hand lowers until it stalls on it); up
  to ``attempts`` decisions per object. When every object is done the arm stays at rest, still.

Nothing in it is random: the same scene gives the same pushes for any seed (the seed only reseeds the
unused generator of `reach.ReachOptions`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from gymnasium import spaces
from selfdisc_gym.agents.policies.controllers import DrivenPolicy, Driver
from selfdisc_gym.agents.policies.reach import ReachConfig, ReachOptions

from selfdisc_gym.robot import hand_down_ik, hand_tip_fk
from selfdisc_gym.scene_checks import HAND_RADIUS, ik_reaches
from selfdisc_gym.scene_geometry import arm_points, segment_distance
from selfdisc_gym.scenes import TABLE_CENTER, TABLE_TOP

__all__ = [
    "ARM_HALF_WIDTH",
    "HOLD",
    "OracleConfig",
    "OracleExplorer",
    "OraclePushes",
    "Push",
    "ReadsGroundTruth",
    "arm_gap",
    "plan_push",
    "reads_ground_truth",
]


@runtime_checkable
class ReadsGroundTruth(Protocol):
    """A policy that is handed the env's ground-truth ``info`` (the module docstring's channel)."""

    def observe_ground_truth(self, info: Mapping[str, Any]) -> None: ...


def reads_ground_truth(policy: Any) -> bool:
    """Whether the evaluation hands ``policy`` the env's ``info`` (it declares `ReadsGroundTruth`)."""
    return isinstance(policy, ReadsGroundTruth)


@dataclass(frozen=True)
class OracleConfig:
    """The oracle's pushes (lengths in m); the moves themselves follow ``reach`` (speeds, heights, rest)."""

    reach: ReachConfig = ReachConfig(max_frames=300)  # a push and its settling may take 10 s; chosen
    clearance: float = 0.03  # the push starts this far before the hand meets the object's bounding circle; chosen
    shift: float = 0.05  # how far a movable object is pushed; chosen (the reach options push 6-12 cm)
    rub_height: float = 0.0  # the hand's tip above the table when rubbing a sticker (a 1 mm plate); chosen
    settle_frames: int = 15  # frames the arm holds still out of view after a push (0.5 s at 30 Hz); chosen
    hold_frames: int = 30  # frames of one "stay still" decision once every object is done; chosen
    attempts: int = 3  # decisions at most per object: pushes of a movable one until it moved, else a push, then presses
    min_moved: float = (
        0.03  # a movable object is done once it stands this far (m) from where its last push began; chosen
    )

    def __post_init__(self) -> None:
        for name in ("clearance", "shift", "min_moved"):
            if not getattr(self, name) > 0:
                raise ValueError(f"OracleConfig.{name}: expected > 0 m, got {getattr(self, name)}")
        if not 0 <= self.rub_height < self.reach.push_height:
            raise ValueError(
                f"OracleConfig.rub_height: expected 0 <= rub_height < reach.push_height "
                f"({self.reach.push_height}), got {self.rub_height}"
            )
        for name in ("settle_frames", "hold_frames", "attempts"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < (0 if name == "settle_frames" else 1):
                raise ValueError(f"OracleConfig.{name}: expected an integer >= 1 (settle_frames >= 0), got {value!r}")


@dataclass(frozen=True)
class Push:
    """One push decision: the hand's centre from ``start`` to ``end`` (world x, y) at ``height`` above the table."""

    start: tuple[float, float]
    end: tuple[float, float]
    height: float


#: The decision "stay still where the arm is" (the hand at rest, out of view).
HOLD = "hold"


def _bounding_radius(obj: Mapping[str, Any]) -> float:
    """Radius (m) of the circle around an object's footprint at any yaw, from its ground-truth shape and size."""
    size = [float(v) for v in obj["size"]]
    if obj["shape"] in ("box", "truck"):
        return math.hypot(size[0], size[1])
    return size[0] / math.cos(math.pi / 16)  # the footprint polygon's vertices (scene_geometry.footprint)


def _height(obj: Mapping[str, Any]) -> float:
    """Height (m) of a solid object's top above the table, from its ground-truth shape and size (``ObjectSpec.height``)."""
    size = [float(v) for v in obj["size"]]
    if obj["shape"] == "cylinder":
        return size[1]
    if obj["shape"] == "sphere":
        return 2 * size[0]
    return 2 * size[2]


#: m, a push start keeps the hand's disc this far from the other solid objects' bounding circles
START_GAP = 0.005
#: m, the upper arm's and the forearm's half-thickness (9 and 8 cm square links) plus a margin
ARM_HALF_WIDTH = 0.045


def arm_gap(tip: Sequence[float] | np.ndarray, height: float, obstacles: Sequence[Mapping[str, Any]]) -> float:
    """Least gap (m) between the upper arm and forearm and ``obstacles`` with the hand's tip at ``tip`` (x, y).

    The arm is in its hand-down posture (``robot.hand_down_ik``) with the tip ``height`` above the table, each
    link a capsule of radius ``ARM_HALF_WIDTH`` around its axis (``scene_geometry.arm_points``); an obstacle
    (a ground-truth object) is a vertical capsule of its bounding radius from the table to its top. The hand
    is left out (the push start's clearance is its own check). Inf without obstacles; < 0 where they meet.
    """
    x, y = float(tip[0]), float(tip[1])
    points = arm_points(hand_down_ik(x, y, TABLE_TOP + height))
    gap = math.inf
    for obj in obstacles:
        ox, oy = (float(v) for v in obj["xyz"][:2])
        foot, top = (ox, oy, TABLE_TOP), (ox, oy, TABLE_TOP + _height(obj))
        for a, b in zip(points[:2], points[1:3], strict=True):
            gap = min(gap, segment_distance(a, b, foot, top) - _bounding_radius(obj) - ARM_HALF_WIDTH)
    return gap


class OraclePushes(ReachOptions):
    """The `Controller` of the oracle: a decision is a `Push` (or `HOLD`); the frames follow `ReachOptions`.

    Args:
        config: the pushes' geometry.
        dt: the env's control period (s).
    """

    def __init__(self, config: OracleConfig | None = None, *, dt: float) -> None:
        self.oracle = config or OracleConfig()
        super().__init__(lambda uv, z: np.zeros(2), 1, self.oracle.reach, None, dt=dt)
        self._settle = 0  # frames to hold still once the current push's plan has ended

    @property
    def decision_space(self) -> spaces.Space:
        """A push as (start x, start y, end x, end y, height), world metres (`HOLD` is also accepted)."""
        return spaces.Box(-np.inf, np.inf, (5,), np.float64)

    def start(self, decision: Any, obs: Mapping[str, Any]) -> Any:
        """Plan ``decision`` (a `Push` or `HOLD`) from the arm's pose (``obs["joint_pos"]``); return it."""
        self.reset()
        self._settle = 0
        if isinstance(decision, str) and decision == HOLD:
            self._wait = self.oracle.hold_frames
            return decision
        if not isinstance(decision, Push):
            raise ValueError(f"OraclePushes: a decision must be a Push or {HOLD!r}, got {decision!r}")
        tip = hand_tip_fk(np.asarray(obs["joint_pos"], dtype=np.float64))
        start, end = np.asarray(decision.start, np.float64), np.asarray(decision.end, np.float64)
        self._plan_push(tip, start, end, decision.height)
        self._settle = self.oracle.settle_frames
        return decision

    def act(self, obs: Mapping[str, Any]) -> np.ndarray:
        action = super().act(obs)
        if not self._plan and self._wait == 0 and self._settle > 0:
            self._wait, self._settle = self._settle, 0  # at rest: hold still so the camera sees the result
        return action

    def _hop(self, tip: np.ndarray, goal: np.ndarray, speed: float) -> None:
        """A stalled push has met something fixed: it is touched, the push ends there (no hop)."""


class OracleExplorer(DrivenPolicy):
    """``--policy oracle``: every ground-truth object pushed, a movable one until it moved (see the module docstring).

    A `DrivenPolicy` and `ReadsGroundTruth`: call ``observe_ground_truth(info)`` after the reset and after
    every step; ``reset(seed)`` before each episode.
    """

    def __init__(self, config: OracleConfig | None = None, *, dt: float) -> None:
        self.config = config or OracleConfig()
        super().__init__(Driver(OraclePushes(self.config, dt=dt)))
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self._objects: list[dict[str, Any]] = []
        self._order: list[int] = []
        self._attempts: dict[int, int] = {}
        self._done: set[int] = set()
        self._target: int | None = None
        self._target_xy = np.zeros(2)  # where the target stood when its push began
        self._touched_now: set[int] = set()
        #: (label, step of the decision) of every push started this episode, in order
        self.pushes: list[tuple[int, int]] = []
        self._step = 0

    def observe_ground_truth(self, info: Mapping[str, Any]) -> None:
        """The env's ground truth after a reset or a step: the objects (``label``, ``kind``, ``shape``,
        ``size``, ``xyz``) and ``touching``."""
        objects = info.get("objects")
        if not isinstance(objects, Sequence) or any(
            not all(k in o for k in ("label", "kind", "shape", "size", "xyz")) for o in objects
        ):
            raise ValueError(
                "OracleExplorer: info['objects'] must be the env's list of dicts with label, kind, shape, size, xyz"
            )
        self._objects = [dict(o) for o in objects]
        if not self._order:
            rest = np.asarray(self.config.reach.rest[:2])
            by_label = {int(o["label"]): o for o in self._objects}
            self._order = sorted(by_label, key=lambda lbl: (float(np.hypot(*(by_label[lbl]["xyz"][:2] - rest))), lbl))
            self._attempts = {lbl: 0 for lbl in self._order}
        self._touched_now.update(int(t) for t in info.get("touching", []))

    def _by_label(self, label: int) -> dict[str, Any]:
        return next(o for o in self._objects if int(o["label"]) == label)

    def decide(self, obs: dict[str, Any]) -> Any:
        if self._target is not None:
            obj = self._by_label(self._target)
            if obj["kind"] == "movable":  # done once it has moved (a push may only graze it)
                moved = float(np.hypot(*(np.asarray(obj["xyz"][:2], np.float64) - self._target_xy)))
                if moved >= self.config.min_moved:
                    self._done.add(self._target)
            elif self._target in self._touched_now:
                self._done.add(self._target)
        self._target = None
        self._touched_now = set()
        for label in self._order:
            if label not in self._done and self._attempts[label] < self.config.attempts:
                obj = self._by_label(label)
                self._attempts[label] += 1
                self._target = label
                self._target_xy = np.asarray(obj["xyz"][:2], np.float64)
                self.pushes.append((label, self._step))
                again = self._attempts[label] > 1 and obj["kind"] != "movable"
                return self._press(obj) if again else self._push(obj)
        return HOLD

    def __call__(self, obs: dict[str, Any]) -> np.ndarray:
        if not self._order:
            raise ValueError("OracleExplorer: no ground truth yet; call observe_ground_truth(info) after the reset")
        self._step += 1
        return super().__call__(obs)

    def _press(self, obj: Mapping[str, Any]) -> Push:
        """A press from above at ``obj``'s centre (start = end): the hand lowers until it stalls on the object."""
        x, y = (float(v) for v in obj["xyz"][:2])
        height = self.config.rub_height if obj["kind"] == "sticker" else self.config.reach.push_height
        return Push((x, y), (x, y), height)

    def _push(self, obj: Mapping[str, Any]) -> Push:
        return plan_push(obj, self._objects, self.config)


def plan_push(obj: Mapping[str, Any], objects: Sequence[Mapping[str, Any]], config: OracleConfig) -> Push:
    """The push of ``obj`` from its current place among ``objects`` (ground truth): sideways where it can.

    The directions, in order: sideways in the camera's view, away from the shoulder (-y; +y first for an
    object beyond ``ReachConfig.back_y``), then the other way, then +x and -x. The push goes the first way
    whose start the hand reaches, whose start keeps the hand ``START_GAP`` clear of the other solid
    objects, and along which the upper arm and forearm stay clear of the other fixed objects (`arm_gap` > 0
    at the push's start and where the push has done its work: a movable object moved ``min_moved``, else
    the hand at the object; a tall post between the shoulder and the object otherwise holds the forearm
    up, and the hand never gets there); failing that, the first whose start is reached and clear; failing
    that, the first reached.
    """
    c = config
    r = c.reach
    label = int(obj["label"])
    p = np.asarray(obj["xyz"][:2], dtype=np.float64)
    reach = _bounding_radius(obj)
    contact = reach + HAND_RADIUS  # the hand's centre where it meets the bounding circle
    ahead = contact + c.clearance
    height = c.rub_height if obj["kind"] == "sticker" else r.push_height
    sideways = [(0.0, -1.0), (0.0, 1.0)] if p[1] >= TABLE_CENTER[1] + r.back_y else [(0.0, 1.0), (0.0, -1.0)]
    directions = [np.array(d) for d in (*sideways, (1.0, 0.0), (-1.0, 0.0))]
    others = [
        (np.asarray(o["xyz"][:2], dtype=np.float64), _bounding_radius(o))
        for o in objects
        if int(o["label"]) != label and o["kind"] != "sticker"
    ]
    fixed = [o for o in objects if int(o["label"]) != label and o["kind"] == "fixed"]

    def end_of(d: np.ndarray) -> np.ndarray:
        if obj["kind"] == "sticker":
            return p + d * reach  # rub across the whole print
        if obj["kind"] == "fixed":
            return p  # the push stalls at the contact and ends there
        return p - d * contact + d * c.shift

    def reachable(d: np.ndarray) -> bool:
        return ik_reaches(np.r_[p - d * ahead, TABLE_TOP + r.push_height])

    def clear(d: np.ndarray) -> bool:
        start = p - d * ahead
        return all(float(np.hypot(*(start - q))) > HAND_RADIUS + rq + START_GAP for q, rq in others)

    def arm_clear(d: np.ndarray) -> bool:
        done = p - d * (contact - (c.min_moved if obj["kind"] == "movable" else 0.0))
        return min(arm_gap(p - d * ahead, height, fixed), arm_gap(done, height, fixed)) > 0

    d = next((d for d in directions if reachable(d) and clear(d) and arm_clear(d)), None)
    if d is None:
        d = next((d for d in directions if reachable(d) and clear(d)), None)
    if d is None:
        d = next((d for d in directions if reachable(d)), directions[0])
    start, end = p - d * ahead, end_of(d)
    return Push((float(start[0]), float(start[1])), (float(end[0]), float(end[1])), height)
