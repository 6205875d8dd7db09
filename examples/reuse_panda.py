"""SelfPerception on panda-gym's PandaPush-v3: a Franka arm, a cube and a table it was not built for.

    python examples/reuse_panda.py [--seeds 0 1 2] [--without ee_uv arm_uv force proximity depth] [--short]
        [--default-prior] [--verbose]

panda-gym (a test dependency: ``pip install panda-gym``) renders its scene with ``render_mode="rgb_array"``
at 160x120; ``PandaCamera`` puts that frame beside panda-gym's own observation, with the depth image of
the same render (one ``getCameraImage`` call with the arguments of panda-gym's ``PyBullet.render``, so the
frame is the one ``env.render()`` returns). The camera (``CAMERA``, panda-gym's render settings) looks
down on the arm from its right at 50 degrees. The perception reads (``run``; the signals panda-gym does
not observe come from its pybullet client, in ``PandaSignals``):

- ``image``: the rendered frame;
- ``motion``: the end effector's velocity, ``observation[3:6]`` (three CUSUM channels, Eq. 1);
- ``ee_uv``: the end effector's position ``observation[:3]`` projected through the view and projection
  matrices of panda-gym's own ``PyBullet.render``, rebuilt from the env's render settings;
- ``arm_uv``: the same projection of six link frames of the Panda (base to end effector);
- ``force``: per finger, the summed normal force of pybullet's contact points with the cube;
- ``proximity``: per finger, 1 - d / 5 cm with d its closest distance to the cube (pybullet's closest
  points). Contact points exist only at the last of panda-gym's 20 physics substeps of a step; a push
  knocks the cube ahead and the finger catches up, so most frames of a push show none, and force alone
  missed every contact of the short episode;
- ``depth``: the render's depth buffer linearised to metres with the projection's clip planes (0.1 and
  100 m), the same formula as the project's own camera.

The scripted motion (``scripted_path``) loops the end effector above the robot's side of the table
(panda-gym places the cube and its target marker within 15 cm of x = y = 0 along each axis, the table's
far half; the arm moves clear of them before it reaches for one), rests, pushes the cube along the table
to the image's right (the hand beside the cube in the camera's view: pushed along the view, the hand
hides the cube from this camera), backs off along the push line, withdraws above the robot's side of the
table and rests there. The withdrawal leaves the pushed cube outside the arm region of the before/after
contact check (19 pixels of this image around the arm's chain, ``InteractionConfig.arm_radius``, and its
margin): an object inside it is never read, and a hand resting above the table's centre kept seed 0's
cube there.
Ground truth, for the score only: the render's segmentation mask, the Panda's pixels self, the cube
usable, the table and panda-gym's target marker not.

The example's settings (``CAMERA``, ``CONFIG``; every other value is the project's default):

- a camera steep enough that the arm is seen against the dark floor and the table, not the white sky
  (seen from 25 degrees its upper links fall into one lightness bin with the sky, the sky's segment moves
  with the arm and the visual field reads it as self: self IoU 0.10);
- the CUSUM's per-channel likelihoods and variance floor (three noiseless velocity channels instead of a
  skin's 99 accelerometer axes);
- segmentation at the full 160 pixels and the smallest segment 0.0004 of the image (7.7 pixels): the
  cube is about 5 pixels wide, and its segment is its pixels less an outline mixed with the table's
  colour (seed 0: 19 pixels, a segment of 13-14, under the default's 15.4 in every frame, so never
  attended; nor at the default half width, in seed 0's short episode);
- the body prior P(E) 1 on the arm's chain and 0.1 far from it (``TopDownConfig.line_peak``,
  ``floor``; the defaults are 0.9 and 0.3): the chain is pybullet's own link frames through the render's
  own matrices. The top-down map is 0.2 P(S) + 0.8 P(E), so at the default floor every outbody pixel
  reads 0.24 and each frame the hand spends beside the cube lifts the cube's mean over 0.3 (0.36, 0.30,
  0.35 on seeds 0-2 with ``--default-prior``). Chosen on seeds 0-2; on seeds 3-5 (``--seeds 3 4 5``,
  held out) self IoU 0.55, P(self) on the cube 0.19-0.24 and on the table 0.14-0.15, the cube
  discovered, no false discovery;
- the line prior from the shoulder's pixel.

Measured (``python examples/reuse_panda.py``, seeds 0, 1, 2, 320 frames; visual field / top-down level):

| seed | self IoU while moving | P(self) cube | P(self) table | cube discovered | false discoveries |
|---|---|---|---|---|---|
| 0 | 0.21 / 0.55 | 0.02 / 0.26 | 0.02 / 0.13 | step 250 | none |
| 1 | 0.21 / 0.55 | 0.02 / 0.17 | 0.02 / 0.15 | step 245 | none |
| 2 | 0.21 / 0.55 | 0.02 / 0.24 | 0.02 / 0.14 | step 249 | none |

An episode takes about 24 s of CPU time (70-73 s for the three with the imports; 23-25 s of wall time
each, one episode at a time on a shared two-core machine), the perception's layers 1.7-2.0 s of it (7-8 %
of the wall time); panda-gym's render (TinyRenderer with shadows, about 60 ms a frame, one per frame)
takes most of the rest.

What is not reached: the self IoU of the visual field alone, 0.21, against the issue's 0.5 (met at the
top-down level, which adds the body prior): the white arm over the white table shows frame differences
mostly on its outline.
During the push itself the cube's P(self) at the top-down level is that of the arm: the body prior is a
distance to the chain, and the cube beside the hand lies as near the chain as the arm's own pixels, so
no width of the band tells them apart; the episode's mean is under 0.3 because the hand is near the cube
only while it pushes. Depth cuts the table, the arm and the cube from the floor, not the arm from the
table: the floor is the largest plane in view (about half the image, the table a quarter to a third), so
the support plane fitted is the floor's and the table stands on it as a whole; with it the arm's pieces
stand out from the floor (self IoU 0.18-0.19 / 0.54 without it, docs/USAGE.md).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field, replace
from typing import Any

import gymnasium as gym
import numpy as np
import panda_gym  # noqa: F401  (registers PandaPush-v3)
import pybullet
from selfdisc_gym.agents.evaluation.metrics import (
    DiscoveryTracker,
    classify,
    confusion_counts,
    match_label,
    matching_e,
)
from selfdisc_gym.wrappers import AttentionConfig, MotionConfig, PerceptionConfig, SelfPerception, TopDownConfig

WIDTH, HEIGHT = 160, 120
#: panda-gym's render settings: the camera looks down on the arm from its right at 50 degrees, steep enough
#: that the arm is seen against the dark floor and the table, never against the white sky above the
#: horizon, close enough that the cube's 4 cm are about 5 pixels wide
CAMERA: dict[str, Any] = {
    "render_target_position": np.array([-0.25, 0.0, 0.25]),
    "render_distance": 0.95,
    "render_yaw": 20.0,
    "render_pitch": -50.0,
}
#: the example's perception settings (every other value is the project's default)
CONFIG = PerceptionConfig(
    # three velocity channels instead of a skin's 99 accelerometer axes: each alarm must say more
    motion=MotionConfig(p_change_moving=0.3, p_change_still=0.01, hold=3, min_variance=1e-6),
    # the cube is about 5 pixels wide: segmented at the image's full width, not at the default half width,
    # and the smallest segment 0.0004 of the image (7.7 pixels), not the default 0.0008 (15.4): the cube's
    # segment is its pixels less its outline, mixed with the table's colour (seed 0: 19 pixels, a segment
    # of 13-14, dropped in every frame at the default)
    attention=AttentionConfig(work_width=WIDTH, min_area_frac=0.0004),
    # the body prior 1 on the arm's chain (pybullet's link frames through the render's own matrices, exact)
    # and 0.1 far from it, not the defaults 0.9 and 0.3: with those every outbody pixel reads 0.24 at the
    # top-down level, and each frame the hand spends beside the cube lifts the cube's mean above 0.3
    top_down=TopDownConfig(line_peak=1.0, floor=0.1),
)
#: what the perception reads; the signals panda-gym lacks are derived by PandaSignals
OPTIONAL = ("ee_uv", "arm_uv", "force", "proximity", "depth")
#: metres: the clip planes of panda-gym's projection (its PyBullet.render), with which the depth buffer is linearised
NEAR, FAR = 0.1, 100.0
#: metres: a finger's proximity cell reads 0 at this distance from the cube and 1 in contact
PROXIMITY_RANGE = 0.05
#: the Panda's links whose frames make its chain in arm_uv (panda-gym's ee_link is 11)
CHAIN_LINKS = (0, 1, 3, 5, 7, 11)

#: ground-truth labels of the score (metrics.py's convention: 0 the background, 1 the robot)
ROBOT, TABLE, CUBE, TARGET = 1, 2, 3, 4
OBJECTS = [
    {"label": TABLE, "name": "table", "kind": "fixed", "usable": False},
    {"label": CUBE, "name": "cube", "kind": "movable", "usable": True},
    {"label": TARGET, "name": "target marker", "kind": "marker", "usable": False},
]


class PandaSignals:
    """The signals panda-gym's observation lacks, read from its pybullet client after each step."""

    def __init__(self, env: gym.Env) -> None:
        u: Any = env.unwrapped
        self.client = pc = u.sim.physics_client
        ids = u.sim._bodies_idx  # panda-gym's body ids by name
        self.panda, self.cube = ids["panda"], ids["object"]
        self.fingers = [int(i) for i in u.robot.fingers_indices]
        # the matrices of panda-gym's own PyBullet.render, from the env's render settings
        self.view = pc.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=u.render_target_position,
            distance=u.render_distance,
            yaw=u.render_yaw,
            pitch=u.render_pitch,
            roll=u.render_roll,
            upAxisIndex=2,
        )
        self.proj = pc.computeProjectionMatrixFOV(fov=60, aspect=WIDTH / HEIGHT, nearVal=NEAR, farVal=FAR)
        # pybullet's matrices are column-major
        self._clip = np.reshape(self.proj, (4, 4)).T @ np.reshape(self.view, (4, 4)).T
        #: the score's label of each body id + 1 (0: a pixel of no body or of the floor)
        self.labels = np.zeros(max(ids.values()) + 2, dtype=np.int64)
        for name, label in (("panda", ROBOT), ("table", TABLE), ("object", CUBE), ("target", TARGET)):
            self.labels[ids[name] + 1] = label

    def pixel(self, xyz: np.ndarray) -> np.ndarray:
        """(u, v): a world point's pixel in the camera image."""
        x, y, _, w = self._clip @ np.append(np.asarray(xyz, dtype=np.float64), 1.0)
        return np.array([(1.0 + x / w) * 0.5 * WIDTH, (1.0 - y / w) * 0.5 * HEIGHT])

    def image_right(self) -> np.ndarray:
        """The unit vector along the table (z = 0) that points to the camera image's right."""
        right = np.reshape(self.view, (4, 4))[:3, 0] * [1.0, 1.0, 0.0]  # the view matrix's first row
        return right / np.linalg.norm(right)

    def shoulder_uv(self) -> np.ndarray:
        """The pixel of the arm's shoulder (its second joint), where the arm enters the image."""
        return self.pixel(self.client.getLinkState(self.panda, 1)[4])

    def arm_uv(self, obs: dict[str, Any]) -> np.ndarray:
        """(6, 2): the pixels of the arm's chain (base, shoulder, elbow, forearm, wrist, end effector) from
        pybullet's link frames."""
        return np.array([self.pixel(self.client.getLinkState(self.panda, link)[4]) for link in CHAIN_LINKS])

    def ee_uv(self, obs: dict[str, Any]) -> np.ndarray:
        """The end effector's pixel (its position is the observation's first three numbers)."""
        return self.pixel(obs["observation"][:3])

    def _contacts(self) -> list[list[Any]]:
        return [self.client.getContactPoints(bodyA=self.panda, bodyB=self.cube, linkIndexA=f) for f in self.fingers]

    def force(self, obs: dict[str, Any]) -> np.ndarray:
        """One cell per finger: the summed normal force (N) of its contact points with the cube."""
        return np.array([sum(c[9] for c in points) for points in self._contacts()])

    def proximity(self, obs: dict[str, Any]) -> np.ndarray:
        """One cell per finger: 1 - d / 5 cm, with d its closest distance to the cube (0 when farther)."""
        near = [self.client.getClosestPoints(self.panda, self.cube, PROXIMITY_RANGE, f) for f in self.fingers]
        d = np.array([min((c[8] for c in points), default=PROXIMITY_RANGE) for points in near])
        return np.clip(1.0 - d / PROXIMITY_RANGE, 0.0, 1.0)


class PandaCamera(gym.ObservationWrapper):
    """panda-gym's camera frame beside its observation (``pixels``), with the same render's depth image
    (``depth``, metres along the optical axis) and, for the score only, its segmentation mask (``truth``).

    One ``getCameraImage`` call per observation with the arguments of panda-gym's own ``PyBullet.render``
    (its view and projection matrices, shadows, its renderer), so ``pixels`` is the frame
    ``env.render()`` returns, as ``AddRenderObservation`` would add it; the depth buffer d is linearised
    with the projection's clip planes, z = far near / (far - (far - near) d)."""

    def __init__(self, env: gym.Env, signals: PandaSignals) -> None:
        super().__init__(env)
        self.signals = signals
        self.observation_space = gym.spaces.Dict(
            {
                **env.observation_space.spaces,  # type: ignore[attr-defined]
                "pixels": gym.spaces.Box(0, 255, (HEIGHT, WIDTH, 3), np.uint8),
                "depth": gym.spaces.Box(0.0, np.inf, (HEIGHT, WIDTH), np.float32),
            }
        )
        self.seg = np.zeros((HEIGHT, WIDTH), dtype=np.int64)  # the last render's body id per pixel (-1: none)

    def observation(self, observation: dict[str, Any]) -> dict[str, Any]:
        s = self.signals
        _, _, rgba, zbuf, seg = s.client.getCameraImage(
            WIDTH, HEIGHT, s.view, s.proj, shadow=True, renderer=pybullet.ER_BULLET_HARDWARE_OPENGL
        )
        d = np.reshape(np.asarray(zbuf, dtype=np.float32), (HEIGHT, WIDTH))
        self.seg = np.reshape(np.asarray(seg), (HEIGHT, WIDTH)).astype(np.int64)
        return {
            **observation,
            "pixels": np.reshape(np.asarray(rgba, dtype=np.uint8), (HEIGHT, WIDTH, 4))[..., :3],
            "depth": np.float32(FAR * NEAR) / (np.float32(FAR) - np.float32(FAR - NEAR) * d),
        }

    def truth(self) -> np.ndarray:
        """(H, W) labels of the last frame's pixels from its segmentation mask (for the score only)."""
        return self.signals.labels[self.seg + 1]


#: metres, panda-gym's world frame (the robot's base at x = -0.6, the table's centre at x = -0.3; the cube
#: and the target marker are placed within 15 cm of x = y = 0 along each axis): the centre of the sweep's
#: loops, over the robot's side of the table, so the arm moves clear of the objects before it reaches for one
SWEEP_CENTRE = np.array([-0.3, 0.0, 0.3])
#: metres: where the hand withdraws to after the push, above the robot's base side of the table, far enough
#: back that the pushed cube lies outside the arm region (``InteractionConfig.arm_radius``, 19 pixels of
#: this image around the arm's chain) and its place can be read
WITHDRAWN = np.array([-0.4, 0.0, 0.35])
#: metres: the push starts this far behind the cube's centre; after it the hand backs off this far along
#: the push line, rising this much, before it withdraws (straight up, the hand stays over the cube in this
#: camera's view)
APPROACH, BACK_OFF, LIFT = 0.07, 0.12, 0.03


def _ease(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    s = 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, n + 1)[1:])
    return a + (b - a) * s[:, None]


def scripted_path(
    ee: np.ndarray, cube: np.ndarray, d: np.ndarray, sweep: int, rest: int, move: int, settle: int
) -> tuple[np.ndarray, list[str]]:
    """The end effector's target per frame and each frame's phase: loops around ``SWEEP_CENTRE`` (``sweep``
    frames), a rest, a push of the cube along the table in the direction ``d`` (a unit vector), the hand
    travelling 12 cm from ``APPROACH`` behind the cube's centre, then backing off ``BACK_OFF`` along the
    push line ``LIFT`` above the table (each leg of the push and of the withdrawal about ``move`` frames),
    a withdrawal to ``WITHDRAWN`` and a rest there."""
    home = SWEEP_CENTRE
    t = np.arange(sweep) / 50.0 * 2.0 * np.pi  # one loop in 2 s, mostly in the robot's x-z plane
    swept = home + np.stack([0.15 * np.sin(t), 0.05 * np.sin(t / 2), 0.1 * (1.0 - np.cos(t))], axis=1)
    above, behind, end = cube - APPROACH * d + [0, 0, 0.12], cube - APPROACH * d, cube + 0.05 * d
    lifted, away = end - BACK_OFF * d + [0, 0, LIFT], WITHDRAWN
    parts = [
        ("sweep", _ease(ee, swept[0], 10)),
        ("sweep", swept),
        ("rest", np.repeat(swept[-1:], rest, axis=0)),
        ("push", _ease(swept[-1], above, move)),
        ("push", _ease(above, behind, move * 4 // 5)),
        ("push", _ease(behind, end, move * 6 // 5)),
        ("withdraw", _ease(end, lifted, move * 4 // 5)),
        ("withdraw", _ease(lifted, away, move)),
        ("settle", np.repeat(away[None], settle, axis=0)),
    ]
    return np.concatenate([p for _, p in parts]), [name for name, p in parts for _ in range(len(p))]


def towards(obs: dict[str, Any], target: np.ndarray) -> np.ndarray:
    """The action that moves the end effector towards ``target`` (panda-gym moves it 5 cm per unit)."""
    ee = np.asarray(obs["observation"][:3], dtype=np.float64)
    return np.clip((target - ee) / 0.05, -1.0, 1.0).astype(np.float32)


@dataclass
class Result:
    """One episode's figures against the segmentation mask."""

    seed: int
    frames: int = 0
    counts: dict[str, np.ndarray] = field(default_factory=dict)  # level -> (2, 3) counts on moving frames
    p_on: dict[str, dict[int, list[float]]] = field(default_factory=dict)  # level -> label -> mean P(self)
    discovered: int | None = None  # step the cube was discovered
    false: dict[str, int] = field(default_factory=dict)  # what was falsely discovered -> step
    cube_moved: float = 0.0  # metres
    wall: float = 0.0  # seconds, the whole episode
    perception: float = 0.0  # seconds in the perception's layers
    phases: list[str] = field(default_factory=list)  # per frame
    p_body_moving: list[float] = field(default_factory=list)  # per frame
    p_touch: list[float] = field(default_factory=list)  # per frame
    ee_on_robot: list[bool] = field(default_factory=list)  # per scored frame: ee_uv within 2 px of the Panda
    cube_attended: list[bool] = field(
        default_factory=list
    )  # per frame: a protoobject matched to the cube (match_label)

    def iou(self, level: str) -> float:
        e = matching_e(self.counts[level])
        return float("nan") if e is None else e

    def mean_p(self, level: str, label: int) -> float:
        values = self.p_on[level][label]
        return float(np.mean(values)) if values else float("nan")


LEVELS = ("pixel_self_visual", "pixel_self")


def run(
    seed: int,
    *,
    sweep: int = 100,  # FULL's numbers
    rest: int = 30,
    move: int = 25,
    settle: int = 60,
    without: tuple[str, ...] = (),
    config: PerceptionConfig = CONFIG,
    verbose: bool = False,
) -> Result:
    """One scored episode, every frame against the segmentation mask of its own render."""
    t_start = time.perf_counter()
    panda = gym.make(
        "PandaPush-v3",
        render_mode="rgb_array",
        render_width=WIDTH,
        render_height=HEIGHT,
        max_episode_steps=None,
        **CAMERA,
    )
    signals = PandaSignals(panda)
    start = tuple(float(x) for x in np.clip(signals.shoulder_uv() / (WIDTH, HEIGHT), 0.0, 1.0))
    config = replace(config, top_down=replace(config.top_down, line_start=start))  # the line prior from the shoulder
    sensors: dict[str, Any] = {
        "image": "pixels",
        "motion": lambda obs: obs["observation"][3:6],  # the end effector's velocity (m/s)
        "ee_uv": signals.ee_uv,
        "arm_uv": signals.arm_uv,
        "force": signals.force,
        "proximity": signals.proximity,
        "depth": "depth",
    }
    env = SelfPerception(
        camera := PandaCamera(panda, signals),
        sensors={k: v for k, v in sensors.items() if k not in without},
        config=config,
        timings=True,
    )
    obs, info = env.reset(seed=seed)
    cube0 = np.asarray(obs["observation"][6:9], dtype=np.float64)
    # the push goes to the image's right: the hand is beside the cube in the camera's view, not over it
    ee0 = np.asarray(obs["observation"][:3], dtype=np.float64)
    path, phases = scripted_path(ee0, cube0, signals.image_right(), sweep, rest, move, settle)
    res = Result(seed)
    res.counts = {lv: np.zeros((2, 3), dtype=np.int64) for lv in LEVELS}
    res.p_on = {lv: {CUBE: [], TABLE: []} for lv in LEVELS}
    tracker = DiscoveryTracker(OBJECTS)
    for step, (target, phase) in enumerate(zip(path, phases, strict=True), 1):
        obs, _, _, _, info = env.step(towards(obs, target))
        p = info["perception"]
        res.perception += sum(p["timings"].values())
        res.phases.append(phase)
        res.p_body_moving.append(p["p_body_moving"])
        res.p_touch.append(p["p_touch"])
        res.frames = step
        seg = camera.truth()
        u, v = np.clip(np.round(signals.ee_uv(obs)).astype(int), 0, (WIDTH - 1, HEIGHT - 1))
        res.ee_on_robot.append(bool((seg[max(v - 2, 0) : v + 3, max(u - 2, 0) : u + 3] == ROBOT).any()))
        moving = float(np.linalg.norm(obs["observation"][3:6])) > 0.02
        for lv in LEVELS:
            if moving:
                res.counts[lv] += confusion_counts(classify(p[lv]), seg == ROBOT)
            for label in (CUBE, TABLE):
                on = seg == label
                if on.any():
                    res.p_on[lv][label].append(float(p[lv][on].mean()))
        res.cube_attended.append(any(match_label(po["mask"], seg) == CUBE for po in p["protoobjects"]))
        for kind, label, pid in tracker.update(step, p["protoobjects"], seg):
            if verbose:
                print(f"step {step} ({phase}): {kind} {tracker.describe(label)}, protoobject {pid}")
        if verbose and step % 10 == 0:
            protos = [(po["id"], round(po["p_self"], 2), round(po["p_usable"], 2)) for po in p["protoobjects"]]
            print(f"{step:4d} {phase:8s} P(B_M)={p['p_body_moving']:.2f} P(T)={p['p_touch']:.2f} {protos}")
    env.close()
    res.discovered = tracker.discovered[CUBE][0] if CUBE in tracker.discovered else None
    res.false = {tracker.describe(label): s for label, (s, _) in tracker.false.items()}
    res.cube_moved = float(np.linalg.norm(np.asarray(obs["observation"][6:8]) - cube0[:2]))
    res.wall = time.perf_counter() - t_start
    return res


#: the example's episode (``run``'s defaults, 320 frames)
FULL: dict[str, int] = {"sweep": 100, "rest": 30, "move": 25, "settle": 60}
#: the test's short episode: part of a loop, a quicker push, a short rest after it (100 frames)
SHORT: dict[str, int] = {"sweep": 30, "rest": 15, "move": 8, "settle": 8}


def report(r: Result) -> str:
    """One line of an episode's figures."""
    vis, td = "pixel_self_visual", "pixel_self"
    return (
        f"seed {r.seed}: self IoU while moving {r.iou(vis):.2f} (visual field) / {r.iou(td):.2f} (top-down); "
        f"P(self) on the cube {r.mean_p(vis, CUBE):.2f} / {r.mean_p(td, CUBE):.2f}, on the table "
        f"{r.mean_p(vis, TABLE):.2f} / {r.mean_p(td, TABLE):.2f}; cube (moved {100 * r.cube_moved:.0f} cm) "
        f"discovered at step {r.discovered}; false discoveries {r.false or 'none'}; {r.frames} frames in "
        f"{r.wall:.1f} s, perception {r.perception:.1f} s ({100 * r.perception / r.wall:.0f} %)"
    )


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--without", nargs="+", default=[], choices=OPTIONAL, help="leave these sensors out")
    ap.add_argument("--short", action="store_true", help="the test's short episode")
    ap.add_argument(
        "--default-prior", action="store_true", help="the project's default body prior (TopDownConfig()), not CONFIG's"
    )
    ap.add_argument("--verbose", action="store_true", help="beliefs every 10 frames and each discovery")
    args = ap.parse_args(argv)
    config = replace(CONFIG, top_down=TopDownConfig()) if args.default_prior else CONFIG
    for seed in args.seeds:
        r = run(seed, without=tuple(args.without), config=config, verbose=args.verbose, **(SHORT if args.short else {}))
        print(report(r), flush=True)


if __name__ == "__main__":
    main()
