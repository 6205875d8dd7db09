"""Reach-and-push options: the policy chooses *which* protoobject to investigate; a controller pushes it.

The paper's robot explores by a preprogrammed, non-goal-directed motion (Sec. V-B). A curious agent
can do better by choosing what to touch: the attention layer already holds, in its working memory, the
protoobjects worth a look, with their belief of being self (Eq. 3) and usable (Eq. 5). This action
space makes that choice the agent's whole decision. With K working-memory slots the action is one of
K + 1 options:

- ``i < K``, **push protoobject i**: the slot's centroid pixel (``objects[i, 1:3]`` of
  `SelfPerception`'s observation) is turned into a point on the table through the robot's own camera
  model (`selfdisc_gym.camera.Camera.unproject`, at ``object_height`` above the table: there the ray of
  an object's centroid pixel passes within 2 cm rms of its centre, tested on random scenes); the hand lifts,
  travels above the point's side, lowers, pushes through the point sideways away from the shoulder
  (the arm then stays behind the object as the camera sees it, instead of hiding it), lifts, and
  withdraws the arm out of the camera's view (``rest``), so that the working memory fills with the scene
  rather than with pieces of the arm, and the camera sees what the push did. A push that stalls against
  something fixed lifts and goes on ``hop`` further. An empty slot holds the arm still ``wait_frames``
  frames (a wasted decision).
  With ``ReachConfig.end_on_reading`` (off by default) a push ends as soon as the perception has read
  its outcome, instead of after the withdrawal: once the hand has lowered to the push start, the first
  frame at which the pushed slot's P(usable) has passed 0.5 (read displaced; it was not above 0.5 when
  the push began) or fallen to ``reading_stayed`` or under (read stayed; it was above) drops the rest of
  the plan, and the policy decides again from where the hand is (the next option lifts from there).
  The slot is watched by index: a slot whose protoobject is replaced during the push is read as its
  new one.
- ``i = K``, **sweep**: one lateral sweep of the hand just above the table, across the whole objects'
  area at a random depth (the option's own generator), as the naive motion's sweeps, then the same
  withdrawal; it finds objects that are not in the working memory yet.

Every frame the current waypoint becomes joint velocities through `hand.velocity_towards` (the
same hand-down inverse kinematics as the naive motion's). The controller knows the robot (kinematics,
its camera) and the table's extent, never the objects: the target comes from the perception's
protoobject, which may be the arm itself or a printed sticker, and the policy has to learn to pick.

`ReachOptions` is the `Controller` (``policies/controllers.py``), used frame by frame: the controller
wrapper of ``training/envs.py`` runs one whole option per training `step`, and `RandomReach` and
`LearnedPolicy` (``policies/learned.py``) drive the same options at evaluation time, so `selfdisc eval`
still sends the env's six joint velocities every frame. Its speeds are in m/s: the frames per move
follow the env's control period ``dt``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from selfdisc_gym.agents.policies.controllers import PUSHED, DrivenPolicy, Driver, PushMemory, camera_model
from selfdisc_gym.agents.policies.hand import velocity_towards
from selfdisc_gym.wrappers.wrapper import OBJECT_COLUMNS

from selfdisc_gym.robot import N_JOINTS, hand_tip_fk
from selfdisc_gym.scenes import TABLE_CENTER, TABLE_TOP, object_area_world

__all__ = ["PUSHED", "PushMemory", "RandomReach", "ReachConfig", "ReachOptions", "camera_unproject"]
#: the object table's column of P(usable) (`OBJECT_COLUMNS`)
_P_USABLE = OBJECT_COLUMNS.index("p_usable")
#: Pixel (u, v) and a height (m) to world (x, y): the robot's model of its head camera.
Unproject = Callable[[np.ndarray, float], np.ndarray]


@dataclass(frozen=True)
class ReachConfig:
    """Geometry and speeds of the reach-and-push and sweep options."""

    object_height: float = 0.04  # m above the table where a centroid pixel is unprojected; fit, tested (module doc)
    approach: float = 0.08  # m, the push starts this far before the object's centre; chosen (hand 8 cm wide)
    through: float = 0.06  # m, the push ends this far past the centre; chosen (pushes 6-12 cm)
    push_height: float = 0.015  # m, hand tip above the table while pushing: below every object's top; naive.py
    travel_height: float = (
        0.16  # m, hand tip above the table while travelling: clears every object (the tallest, 12 cm); scenes.py
    )
    travel_speed: float = 0.4  # m/s, lifted moves (the naive sweeps reach about 0.37 m/s); chosen
    push_speed: float = 0.25  # m/s, the push itself (the naive motion's hand speed); naive.py
    tolerance: float = 0.01  # m, a waypoint within this distance of the tip is reached; chosen
    slack_frames: int = 10  # frames a waypoint may take beyond its distance / speed before it is skipped; chosen
    back_y: float = (
        -0.24
    )  # m, table frame: an object beyond this y is pushed back towards +y (stays in view to -0.35); measured
    margin: float = 0.06  # m, targets are clipped to the objects' area widened by this (reachable); policies/hand.py
    wait_frames: int = 10  # frames an empty slot's option holds the arm still; chosen
    max_frames: int = 180  # frames an option may last at most (6 s), then the policy decides again; chosen
    stall_frames: int = 6  # frames over which a pushing hand must advance ... ; chosen
    stall_distance: float = 0.005  # m ... or it is stalled against something fixed and hops over it; chosen
    hop: float = 0.18  # m, a stalled push lifts and lowers this far on: an 8 cm block plus the 8 cm hand; chosen
    rest: tuple[float, float, float] = (
        0.30,
        0.45,
        0.90,
    )  # m, world: the hand out of the camera's view (0 arm pixels); measured
    roll: float = 0.0  # rad, wrist 3 during the options; chosen (the roll made little difference to trial pushes)
    end_on_reading: bool = False  # end a push once its outcome is read (module docstring); off: 0.15's pushes
    reading_stayed: float = 0.075  # P(usable) at or below which a push reads "stayed"; curious.py's stayed_below

    def __post_init__(self) -> None:
        if min(self.approach, self.through, self.travel_speed, self.push_speed, self.tolerance) <= 0:
            raise ValueError("ReachConfig: approach, through, speeds and tolerance must be positive")
        if not 0 < self.push_height < self.travel_height:
            raise ValueError("ReachConfig: 0 < push_height < travel_height is required")
        if self.wait_frames < 1 or self.slack_frames < 0 or self.max_frames < 1 or self.stall_frames < 1:
            raise ValueError(
                "ReachConfig: wait_frames, max_frames and stall_frames >= 1 and slack_frames >= 0 are required"
            )
        if self.hop <= 0 or self.stall_distance < 0:
            raise ValueError("ReachConfig: hop > 0 and stall_distance >= 0 are required")
        if not 0 < self.reading_stayed < 0.5:
            raise ValueError(f"ReachConfig: reading_stayed must be in (0, 0.5), got {self.reading_stayed}")


class ReachOptions:
    """Frame-by-frame controller of the K + 1 options (see the module docstring).

    A `Controller` (``policies/controllers.py``): a decision is an option's index.

    Args:
        unproject: pixel (u, v) and height (m) -> world (x, y); `Camera.unproject` of the env's camera.
        n_slots: K, the working memory's size (rows of ``objects``).
        config: the options' geometry.
        seed: seeds the sweep's depth (`reset` reseeds).
        dt: the env's control period (s), `controllers.control_period(env)`: the frame budgets of the
            moves and the speed per frame follow it.
    """

    def __init__(
        self,
        unproject: Unproject,
        n_slots: int,
        config: ReachConfig | None = None,
        seed: int | None = None,
        *,
        dt: float,
    ) -> None:
        if n_slots < 1:
            raise ValueError(f"ReachOptions: n_slots must be >= 1, got {n_slots}")
        if not dt > 0:
            raise ValueError(f"ReachOptions: dt must be > 0 s, got {dt}")
        self.dt = float(dt)
        self.unproject = unproject
        self.n_slots = int(n_slots)
        self.config = config or ReachConfig()
        self.rng = np.random.default_rng(seed)
        self._plan: list[tuple[np.ndarray, float, int]] = []  # (goal x, y, z, roll), speed, frame budget
        self._wait = 0
        self._frames = 0  # frames spent on the current waypoint
        self._elapsed = 0  # frames spent on the current option
        self._tips: list[np.ndarray] = []  # tip positions on the current waypoint (stall detection)
        self._watch: int | None = None  # the pushed slot whose reading ends the push (end_on_reading)
        self._p_start = 0.0  # its P(usable) when the push began
        self._approach = 0  # waypoints left before the hand is down at the push start

    @property
    def n_options(self) -> int:
        return self.n_slots + 1

    @property
    def decision_space(self) -> spaces.Space:
        return spaces.Discrete(self.n_options)

    @property
    def done(self) -> bool:
        """The current option has finished (or none was begun): the policy decides again."""
        return (not self._plan and self._wait == 0) or self._elapsed >= self.config.max_frames

    def reset(self, seed: int | None = None) -> None:
        """Drop the current option (a new episode); reseed when ``seed`` is given."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self._plan, self._wait, self._frames, self._elapsed, self._tips = [], 0, 0, 0, []
        self._watch, self._approach = None, 0

    def start(self, option: Any, obs: Mapping[str, Any]) -> int:
        """`begin` from `SelfPerception`'s observation (its ``objects``, ``image`` and ``joint_pos``)."""
        return self.begin(option, obs["objects"], np.shape(obs["image"])[:2], obs["joint_pos"])

    def begin(self, option: Any, objects: np.ndarray, image_shape: tuple[int, int], joint_pos: np.ndarray) -> int:
        """Plan option ``option`` from the current object table (K, 8) and the image's (H, W); return
        the option's index (validated)."""
        k = _option_index(option, self.n_options)
        rows = np.asarray(objects, dtype=np.float64)
        if rows.ndim != 2 or rows.shape[0] != self.n_slots or rows.shape[1] < 3:
            raise ValueError(
                f"ReachOptions: objects must be ({self.n_slots}, 8) rows [valid, cx, cy, ...], got shape {rows.shape}"
            )
        if not np.isfinite(rows[:, :3]).all():
            raise ValueError("ReachOptions: objects must be finite (valid, cx, cy are NaN or inf)")
        c = self.config
        tip = hand_tip_fk(np.asarray(joint_pos, dtype=np.float64))
        self._plan, self._wait, self._frames, self._elapsed, self._tips = [], 0, 0, 0, []
        self._watch, self._approach = None, 0
        (ax0, ax1), (ay0, ay1) = object_area_world()
        mid_y = TABLE_CENTER[1]
        if k == self.n_slots:  # sweep across the area at a random depth, from the side the hand is nearer
            x = float(self.rng.uniform(ax0, ax1))
            ys = (ay1 + c.margin, ay0 - c.margin) if tip[1] >= mid_y else (ay0 - c.margin, ay1 + c.margin)
            start, end = np.array([x, ys[0]]), np.array([x, ys[1]])
        elif rows[k, 0] < 0.5:  # an empty slot: nothing to reach
            self._wait = c.wait_frames
            return k
        else:
            h, w = image_shape
            uv = np.array([rows[k, 1] * w, rows[k, 2] * h])
            p = np.asarray(self.unproject(uv, TABLE_TOP + c.object_height), dtype=np.float64)
            p = np.clip(p, [ax0 - c.margin, ay0 - c.margin], [ax1 + c.margin, ay1 + c.margin])
            # push away from the shoulder (-y): the arm then stays on the object's far side from the camera and
            # does not hide it; an object already pushed far to -y is pushed back (+y) instead
            side = 1.0 if p[1] < TABLE_CENTER[1] + c.back_y else -1.0
            start, end = p - [0.0, side * c.approach], p + [0.0, side * c.through]
            if c.end_on_reading and rows.shape[1] > _P_USABLE:
                self._watch, self._p_start = k, float(rows[k, _P_USABLE])
        self._plan_push(tip, start, end, c.push_height)
        self._approach = 3  # lift, travel, lower
        return k

    def _plan_push(self, tip: np.ndarray, start: np.ndarray, end: np.ndarray, height: float) -> None:
        """The waypoints of one push from the hand's tip: lift, travel above ``start``, lower to ``height``
        above the table, push to ``end``, lift, withdraw to ``rest``."""
        c = self.config
        up, low = TABLE_TOP + c.travel_height, TABLE_TOP + height
        lifted = np.r_[tip[:2], max(tip[2], up)]
        self._add(tip, lifted, c.travel_speed)
        self._add(lifted, np.r_[start, up], c.travel_speed)
        self._add(np.r_[start, up], np.r_[start, low], c.travel_speed)
        self._add(np.r_[start, low], np.r_[end, low], c.push_speed)
        self._add(np.r_[end, low], np.r_[end, up], c.travel_speed)
        self._add(np.r_[end, up], np.asarray(c.rest), c.travel_speed)

    def _add(self, a: np.ndarray, b: np.ndarray, speed: float) -> None:
        self._plan.append(self._waypoint(a, b, speed))

    def _waypoint(self, a: np.ndarray, b: np.ndarray, speed: float) -> tuple[np.ndarray, float, int]:
        """A move from ``a`` to ``b`` (x, y, z): its goal with the roll, its speed and its frame budget."""
        c = self.config
        budget = int(np.ceil(np.linalg.norm(b - a) / speed / self.dt)) + c.slack_frames
        return np.r_[b, c.roll], speed, budget

    def _next(self) -> None:
        """Drop the current waypoint."""
        self._plan.pop(0)
        self._frames, self._tips = 0, []
        self._approach = max(0, self._approach - 1)

    def _read(self, obs: Mapping[str, Any]) -> bool:
        """The watched slot's outcome is read in ``obs`` (module docstring, ``end_on_reading``)."""
        if self._watch is None or self._approach > 0 or "objects" not in obs:
            return False
        row = np.asarray(obs["objects"], dtype=np.float64)[self._watch]
        p = float(row[_P_USABLE])
        if row[0] < 0.5 or not np.isfinite(p):
            return False
        c = self.config
        return (p > 0.5 >= self._p_start) or (p <= c.reading_stayed < self._p_start)

    def act(self, obs: Mapping[str, Any]) -> np.ndarray:
        """The env's joint velocity action for this frame from ``obs["joint_pos"]`` (zeros when the option
        is done)."""
        self._elapsed += 1
        if self._wait > 0:
            self._wait -= 1
            return np.zeros(N_JOINTS, dtype=np.float32)
        if self._plan and self._read(obs):  # the outcome is read: the push is over
            self._plan, self._watch = [], None
            return np.zeros(N_JOINTS, dtype=np.float32)
        q = np.asarray(obs["joint_pos"], dtype=np.float64)
        c = self.config
        tip = hand_tip_fk(q)
        while self._plan:
            goal, speed, budget = self._plan[0]
            if self._frames >= budget or np.linalg.norm(tip - goal[:3]) < c.tolerance:
                self._next()
                continue
            if self._stalled(tip, goal):
                self._next()
                if np.linalg.norm(goal[:2] - tip[:2]) >= c.tolerance:  # a push (a lowering just stays above)
                    self._hop(tip, goal, speed)
                continue
            self._frames += 1
            self._tips.append(tip)
            return velocity_towards(q, goal, speed, self.dt)
        return np.zeros(N_JOINTS, dtype=np.float32)

    def _stalled(self, tip: np.ndarray, goal: np.ndarray) -> bool:
        """A low (pushing or lowering) move whose tip has not advanced ``stall_distance`` over
        ``stall_frames`` frames: the hand is pressed against something that does not give (a fixed
        object). A stalled lowering ends where it is; a stalled push hops (`_hop`)."""
        c = self.config
        low = goal[2] < TABLE_TOP + 0.5 * (c.push_height + c.travel_height)
        if not low or len(self._tips) < c.stall_frames:
            return False
        return float(np.linalg.norm(tip - self._tips[-c.stall_frames])) < c.stall_distance

    def _hop(self, tip: np.ndarray, goal: np.ndarray, speed: float) -> None:
        """In place of a stalled push: lift, pass ``hop`` further towards the goal, lower, go on."""
        c = self.config
        ahead = goal[:2] - tip[:2]
        dist = float(np.linalg.norm(ahead))
        over = goal[:2] if dist <= c.hop else tip[:2] + ahead * (c.hop / dist)
        up = TABLE_TOP + c.travel_height
        points = [
            (np.r_[tip[:2], up], c.travel_speed),
            (np.r_[over, up], c.travel_speed),
            (np.r_[over, goal[2]], c.travel_speed),
        ]
        if dist > c.hop:
            points.append((goal[:3], speed))
        starts = [tip] + [p for p, _ in points[:-1]]
        self._plan[:0] = [self._waypoint(a, b, v) for a, (b, v) in zip(starts, points, strict=True)]


def _option_index(option: Any, n: int) -> int:
    a = np.asarray(option)
    if (
        a.size != 1
        or not np.issubdtype(a.dtype, np.integer)
        and not (np.issubdtype(a.dtype, np.floating) and float(a.reshape(-1)[0]).is_integer())
    ):
        raise ValueError(f"reach option must be one integer in [0, {n - 1}], got {option!r}")
    k = int(a.reshape(-1)[0])
    if not 0 <= k < n:
        raise ValueError(f"reach option must be in [0, {n - 1}], got {k}")
    return k


class RandomReach(DrivenPolicy):
    """Seeded callable ``obs -> action``: reach options chosen uniformly at random (the learned policy's
    control: the same options without the learned choice). ``obs`` is `SelfPerception`'s observation."""

    def __init__(
        self,
        unproject: Unproject,
        n_slots: int,
        seed: int | None = None,
        config: ReachConfig | None = None,
        *,
        dt: float,
    ) -> None:
        super().__init__(Driver(ReachOptions(unproject, n_slots, config, seed, dt=dt)))
        self.options = self.driver.controller
        self.rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> None:
        """A new episode: drop the current option; reseed both generators when ``seed`` is given."""
        super().reset(seed)
        if seed is not None:
            self.rng = np.random.default_rng(seed)

    def decide(self, obs: dict[str, Any]) -> int:
        return int(self.rng.integers(0, self.options.n_options))


def camera_unproject(env: gym.Env) -> Unproject:
    """The env's own camera model as a pixel-to-table function (SelfDiscover-v0's ``camera_model``)."""
    return camera_model(env).unproject
