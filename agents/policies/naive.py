"""Naive preprogrammed motion: the paper's non-goal-directed baseline (Sec. V-B), and random actions.

The paper's robot "has preprogrammed naive motion and it is not goal directed": it moves its arm over
the table, touches and pushes what happens to be there, and rests now and then. :class:`NaiveMotion`
does this with smooth random sweeps of the hand just above the table: a sweep picks a distance from the
shoulder and swings the shoulder pan across the table (a pure joint-space sweep: only the pan joint
turns), or slides the hand towards or away from the body; the sweeps' distances visit the table's
bands in shuffled rounds, so every few sweeps pass over every part of the area; between sweeps the arm sometimes lifts, and
sometimes holds still for a while, so that frames with a static arm exist (about a quarter of the time).
Each segment follows a minimum-jerk profile; the joint targets come from the arm's analytic inverse
kinematics for a hand pointing down (``selfdisc_gym.robot.hand_down_ik``). The policy knows the robot and
the table's geometry, not the objects: it reads only ``obs["joint_pos"]``.

:class:`RandomMotion` draws uniform random actions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from selfdisc_gym.robot import JOINT_LOWER, JOINT_UPPER, N_JOINTS, SHOULDER, VELOCITY_LIMITS, hand_down_ik, hand_tip_fk
from selfdisc_gym.scenes import OBJECT_AREA, TABLE_TOP, table_to_world


def _area_polar() -> tuple[tuple[float, float], tuple[float, float]]:
    """Range of distance from the shoulder axis and of pan angle that covers the objects' area."""
    corners = [table_to_world((x, y)) for x in OBJECT_AREA[0] for y in OBJECT_AREA[1]]
    d = np.array(corners) - SHOULDER[:2]
    r, th = np.hypot(d[:, 0], d[:, 1]), np.arctan2(d[:, 1], d[:, 0])
    return (float(r.min()) - 0.02, min(float(r.max()), 0.73)), (float(th.min()) - 0.1, float(th.max()) + 0.1)


_R_RANGE, _TH_RANGE = _area_polar()


@dataclass(frozen=True)
class NaiveConfig:
    """Parameters of the naive motion."""

    radius: tuple[float, float] = _R_RANGE  # m, hand distance from the shoulder axis during sweeps (the objects' area)
    pan: tuple[float, float] = _TH_RANGE  # rad, pan angles a sweep swings between (the objects' area)
    sweep_height: tuple[float, float] = (0.012, 0.03)  # m, hand tip above the table: below every object's top
    lift_height: tuple[float, float] = (0.08, 0.2)  # m, hand tip above the table when lifted
    pan_speed: tuple[float, float] = (0.35, 0.75)  # rad/s, mean pan speed of a sweep
    hand_speed: float = 0.25  # m/s, mean hand speed of approach, radial and lift moves
    p_still: float = 0.5  # probability of a still phase after a sweep: the arm rests about a quarter of the time
    still_time: tuple[float, float] = (0.8, 1.8)  # s, duration of a still phase
    bands: int = 5  # the radius range is cut into this many bands, visited in shuffled rounds (~7 cm each)
    p_radial: float = 0.25  # probability that a sweep slides radially instead of swinging the pan
    p_lift: float = 0.2  # probability of lifting the hand between sweeps


def _min_jerk(tau: float) -> float:
    tau = min(max(tau, 0.0), 1.0)
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)


class NaiveMotion:
    """Seeded callable ``obs -> action``: smooth random sweeps over the table with still phases.

    ``dt`` is the env's control period (s), `controllers.control_period(env)`: the motion's speeds and
    durations are in seconds, so a faster control rate takes more, smaller steps.
    """

    def __init__(self, seed: int | None = None, config: NaiveConfig | None = None, *, dt: float) -> None:
        if not dt > 0:
            raise ValueError(f"NaiveMotion: dt must be > 0 s, got {dt}")
        self.dt = float(dt)
        self.config = config or NaiveConfig()
        self.rng = np.random.default_rng(seed)
        self._segment: tuple[np.ndarray, np.ndarray, int] | None = None  # start pose, goal pose, steps
        self._t = 0
        self._still = 0
        self._pose: np.ndarray | None = None  # (x, y, z, roll, wrist_2) of the hand, last planned
        self._queue: list[tuple[str, np.ndarray | int]] = []
        self._bands: list[int] = []
        self._offset = np.zeros(N_JOINTS)

    def reset(self, seed: int | None = None) -> None:
        """Forget the current plan (a new episode); reseed when ``seed`` is given."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self._segment, self._t, self._still, self._pose, self._queue, self._bands = None, 0, 0, None, [], []

    def _radius(self) -> float:
        """A sweep radius: uniform within the next band of a shuffled round, so a round covers the area."""
        c = self.config
        if not self._bands:
            self._bands = self.rng.permutation(c.bands).tolist()
        band = self._bands.pop()
        lo, hi = c.radius
        width = (hi - lo) / c.bands
        return lo + width * (band + self.rng.uniform())

    # poses are (x, y, z, roll, wrist_2) of the hand's tip, world frame
    def _polar_pose(self, r: float, th: float, z: float, roll: float, w2: float) -> np.ndarray:
        return np.array([SHOULDER[0] + r * np.cos(th), SHOULDER[1] + r * np.sin(th), z, roll, w2])

    def _plan(self) -> None:
        """Queue the next sweep: approach its start, sweep, maybe lift, maybe rest."""
        c, rng = self.config, self.rng
        z = TABLE_TOP + rng.uniform(*c.sweep_height)
        roll = rng.uniform(-1.2, 1.2)
        w2 = rng.uniform(-0.25, 0.25)
        if rng.random() < c.p_radial:
            th = rng.uniform(*c.pan)
            r0, r1 = rng.permutation(np.array(c.radius))
            start, end = self._polar_pose(r0, th, z, roll, w2), self._polar_pose(r1, th, z, roll, w2)
        else:
            r = self._radius()
            th0, th1 = rng.permutation(np.array(c.pan))
            start, end = self._polar_pose(r, th0, z, roll, w2), self._polar_pose(r, th1, z, roll, w2)
        self._queue.append(("move", start))
        self._queue.append(("sweep", end))
        if rng.random() < c.p_lift:
            up = end.copy()
            up[2] = TABLE_TOP + rng.uniform(*c.lift_height)
            self._queue.append(("move", up))
        if rng.random() < c.p_still:
            self._queue.append(("still", int(rng.uniform(*c.still_time) / self.dt)))

    def _duration(self, kind: str, a: np.ndarray, b: np.ndarray) -> int:
        c = self.config
        if kind == "sweep" and abs(a[2] - b[2]) < 1e-9:
            da = np.arctan2(a[1] - SHOULDER[1], a[0] - SHOULDER[0])
            db = np.arctan2(b[1] - SHOULDER[1], b[0] - SHOULDER[0])
            if abs(da - db) > 1e-6:
                seconds = abs(da - db) / self.rng.uniform(*c.pan_speed)
                return max(int(seconds / self.dt), 5)
        seconds = np.linalg.norm(a[:3] - b[:3]) / c.hand_speed + 0.2 * np.linalg.norm(a[3:] - b[3:])
        return max(int(seconds / self.dt), 5)

    def _target(self, pose: np.ndarray) -> np.ndarray:
        q = hand_down_ik(pose[0], pose[1], pose[2], roll=pose[3])
        q[4] = pose[4]
        return q

    def _polar_interp(self, a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
        """Blend two poses in shoulder-polar coordinates, so a pan sweep keeps its distance."""
        da, db = a[:2] - SHOULDER[:2], b[:2] - SHOULDER[:2]
        ra, rb = np.hypot(*da), np.hypot(*db)
        ta, tb = np.arctan2(da[1], da[0]), np.arctan2(db[1], db[0])
        r, th = ra + s * (rb - ra), ta + s * (tb - ta)
        rest = a[2:] + s * (b[2:] - a[2:])
        return np.r_[SHOULDER[0] + r * np.cos(th), SHOULDER[1] + r * np.sin(th), rest]

    def __call__(self, obs: dict[str, Any]) -> np.ndarray:
        q = np.asarray(obs["joint_pos"], dtype=np.float64)
        if self._pose is None:
            tip = hand_tip_fk(q)
            self._pose = np.r_[tip, q[5], q[4]]
        while self._segment is None and self._still == 0:
            if not self._queue:
                self._plan()
            kind, goal = self._queue.pop(0)
            if kind == "still":
                self._still = int(goal)
            else:
                goal = np.asarray(goal)
                self._segment = (self._pose.copy(), goal, self._duration(kind, self._pose, goal))
                self._t = 0
                # where the arm is, against where the plan thinks it is: blended out over the segment
                self._offset = q - self._target(self._pose)
        if self._still > 0:
            self._still -= 1
            return np.zeros(N_JOINTS, dtype=np.float32)
        assert self._segment is not None
        start, goal, steps = self._segment
        self._t += 1
        s = _min_jerk(self._t / steps)
        pose = self._polar_interp(start, goal, s)
        q_next = np.clip(self._target(pose) + (1.0 - s) * self._offset, JOINT_LOWER, JOINT_UPPER)
        if self._t >= steps:
            self._pose = goal.copy()
            self._segment = None
        # the velocity that reaches the next target in one control step (feed-forward plus the error)
        action = (q_next - q) / self.dt / VELOCITY_LIMITS
        return np.clip(action, -1.0, 1.0).astype(np.float32)


class RandomMotion:
    """Seeded callable ``obs -> action``: uniform random actions in [-1, 1]."""

    def __init__(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> None:
        """Reseed when ``seed`` is given."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)

    def __call__(self, obs: dict[str, Any]) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, N_JOINTS).astype(np.float32)
