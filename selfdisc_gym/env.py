"""``SelfDiscover-v0``: a humanoid torso with a skinned left arm and a head camera at a table of objects."""

from __future__ import annotations

import math
from typing import Any

import cv2
import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from selfdisc_gym import robot as robot_mod
from selfdisc_gym import validation as check
from selfdisc_gym.camera import Camera, CameraConfig
from selfdisc_gym.meshes import MeshUploader
from selfdisc_gym.objects import build_object, build_stage
from selfdisc_gym.robot import ARM_POINTS, N_JOINTS, VELOCITY_LIMITS, Robot
from selfdisc_gym.scenes import ObjectSpec, is_scene_name, resolve_scene, unknown_scene_message, validate_scene
from selfdisc_gym.skin import Skin, SkinConfig
from selfdisc_gym.world import ROBOT_GROUP, WORLD_GROUP, PhysicsConfig, World

#: A joint moving faster than this (rad/s) counts as the arm moving (``info["arm_moving"]``).
_MOVING_SPEED = 0.05
#: An object that got this far (m) from where it started counts as moved (``info["objects"][i]["moved"]``).
_MOVED_DISTANCE = 0.01
#: Sensor ranges: accelerometer full scale (m/s^2, +-16 g as MEMS parts), force full scale (N),
#: joint speed bound of the observation (rad/s), pixel bound of ee_uv (in image widths/heights).
_ACCEL_RANGE = 16 * 9.81
_FORCE_RANGE = 200.0
_JOINT_SPEED_RANGE = 20.0
_UV_RANGE = 10.0
#: Upper bound of each noise argument and why.
#: The depth observation's resolution (m): the render's depth, quantised as a depth camera's.
DEPTH_STEP = 0.001

_NOISE_LIMITS = {
    "accel_noise": (_ACCEL_RANGE, "std in m/s^2, at most the accelerometer's full scale"),
    "force_noise": (_FORCE_RANGE, "std in N, at most the force sensor's full scale"),
    "proximity_noise": (1.0, "std, at most the proximity reading's range"),
    "image_noise": (255.0, "std in grey levels, at most the pixel range"),
    "light_variation": (1.0, "at 1 the light strength varies by +-50%"),
}
_HOME_JITTER = 0.05  # half-width of the uniform jitter of the initial joint angles around the home pose (rad)


class SelfDiscoverEnv(gym.Env, EzPickle):
    """
    ## Description

    The simulated set-up of *Multisensory Object Discovery via Self-detection and Artificial Attention*
    (Lanillos, Dean-Leon and Cheng): a humanoid torso (fixed base) sits at a table; it has a head camera
    and a left arm of six revolute joints in UR5-like proportions (0.4 m upper arm and forearm, a paddle
    hand) covered with an artificial skin of 33 cells, each with a 3-axis accelerometer, a normal-force
    sensor and a proximity sensor. Objects stand on the table: movable ones that the arm pushes, fixed
    ones that do not move, flat printed stickers. The robot has no task: it is the test bed for
    self-detection and object discovery from the sensory consequences of moving (the paper's Sec. I).

    World frame: x forward (away from the robot, towards the table), y to the robot's left, z up, origin
    on the floor under the torso. The table's top is at z = 0.70 m, centred at (0.53, 0.12); objects stand
    within +-0.13 m (x) and +-0.19 m (y) of its centre, inside the arm's reach. The head camera's eye is at
    (0.05, 0, 1.38) looking at (0.53, 0.10, 0.70), vertical field of view 38 degrees; the shoulder is
    below, behind and left of the eye, so the left arm enters the image across its bottom-left corner
    (as the paper's top-down prior assumes, Sec. IV-C). Rendering: pybullet's TinyRenderer, DIRECT mode;
    the static stage is drawn once per episode, composited under each frame's robot and objects.

    ## Action Space

    `Box(-1, 1, (6,), float32)`: joint velocity commands for shoulder pan, shoulder lift, elbow, wrist 1,
    wrist 2, wrist 3, each scaled by the joint's velocity limit (1.5, 1.5, 2.0, 2.5, 2.5, 2.5 rad/s).
    Finite values outside [-1, 1] are clipped to [-1, 1]; NaN or infinite values, values that are not
    real numbers (text, complex numbers, booleans, objects), or a wrong shape, raise ValueError. A command that would carry a joint past its limit within one control step is cut at the
    limit. The motors' torque limits (60, 60, 40, 10, 10, 10 N m) let obstacles stop the arm.

    ## Observation Space

    A `Dict`:

    | key | shape, dtype | meaning |
    |---|---|---|
    | `image` | (H, W, 3) uint8 | head camera RGB, default 120x160 (`image_size=(160, 120)`) |
    | `accel` | (33, 3) float32 | each skin cell's accelerometer in its own frame (z = outward normal), gravity included: a still arm reads 9.81 m/s^2 along the world's up; full scale +-16 g |
    | `force` | (33,) float32 | normal force on each cell (N) averaged over the step's physics substeps, in [0, 200] |
    | `proximity` | (33,) float32 | in [0, 1]: 1 - distance / 5 cm along the cell's normal, 1 on contact, 0 when nothing is in range |
    | `joint_pos` | (6,) float32 | joint angles (rad) |
    | `joint_vel` | (6,) float32 | joint speeds (rad/s), within +-20 |
    | `ee_uv` | (2,) float32 | the end effector's pixel (u column, v row) from the robot's kinematics and the camera's own matrices; may lie outside the image (bounded to 10 image sizes beyond it) |
    | `arm_uv` | (4, 2) float32 | the pixels of the arm's chain, shoulder, elbow, wrist and hand tip (the last is `ee_uv`), from the same kinematics and camera model; bounded as `ee_uv` |
    | `depth` | (H, W) float32 | only with `depth=True`: the head camera's depth (m along its optical axis, in [0.02, 3]) from the same render, in 1 mm steps |

    Cells 0-11 are on the upper arm, 12-23 on the forearm, 24-32 on the hand (32 is the hand's tip).

    ## Info

    Ground truth for evaluation only: `seg` int32 (H, W) from the same render (0 background including
    table and floor, 1 the robot, k >= 2 the object labelled k); `objects`, a list of dicts with `label`,
    `name`, `kind` ("movable", "fixed", "sticker"), `usable` (True for movable), and also `shape`, `size`
    (the spec's), `xyz` (world position now, m), `moved` (more than 1 cm from its start this episode);
    `arm_moving` (some joint faster than 0.05 rad/s); `touching` (objects pressing on the robot this step).

    ## Rewards

    Always 0.0: curiosity-driven agents add an intrinsic reward through the `SelfPerception` wrapper.

    ## Starting State

    The arm rests in a home pose with the hand pointing down 18 cm above the table, each joint jittered
    uniformly by +-0.05 rad; the scene's objects stand at their places; the light direction and strength
    and the image noise are drawn from the env's generator. Every reset rebuilds the world through
    `resetSimulation`, so equal seeds give bit-identical episodes.

    ## Episode End

    No termination; registered with a time limit of 900 steps (30 s at 30 Hz). An object whose state
    turns non-finite (the physics lost it) ends the episode with a ValueError naming the scene and the
    object; `step` then refuses until the next `reset`.

    ## Arguments

    `gym.make("SelfDiscover-v0", render_mode=None, scene="paper-1", image_size=(160, 120), ...)`:

    - `render_mode`: None, "rgb_array" (`render()` returns the last camera frame) or "human" (the
      pybullet GUI window). "human" needs a display: without one (`DISPLAY` unset) it is refused with
      a ValueError, and an instance's `metadata["render_modes"]` lists only the modes that can run here
      (headless: ["rgb_array"]; the class attribute lists both). An instance's `metadata["render_fps"]`
      is its `control_hz`, so recorded videos play in robot time.
    - `scene`: the default scene: a name (below) or a list of object specs (`selfdisc_gym.scenes`).
      `reset(options={"scene": X})` switches scene for this and later resets (`options`: None or a
      dict with only that key).
    - `image_size`: (width, height) of the camera image, two integers in [16, 1024].
    - `accel_noise` (0.05 m/s^2, at most 16 g), `force_noise` (0.02 N, at most 200), `proximity_noise`
      (0.01, at most 1): std of the skin's Gaussian noise; `image_noise` (2.0 grey levels, at most 255)
      and `light_variation` (0.15, at most 1): camera noise. All finite and >= 0.
    - `control_hz` (30.0, a real number in [1, 240]) and `substeps` (4, an integer in [1, 100], so
      physics at 120 Hz); the physics rate `control_hz * substeps` must be at least 60 Hz.
    - `depth` (False): also observe `depth`, float32 (H, W), the head camera's depth in metres along its
      optical axis (the render's depth buffer, linearised, in 1 mm steps; no sensor noise is modelled),
      as a depth camera beside the colour one would give it. `SelfPerception` uses it when present
      (`AttentionConfig.elevation`).

    Every argument is checked before pybullet is touched (`selfdisc_gym.validation`): a wrong type
    raises TypeError, a value out of range ValueError, naming the argument and what it expects.

    One env is one pybullet physics server and is not thread-safe: use each env from one thread (one
    env per thread or process, as a vector env does). After `close()`, `reset` and `step` raise
    RuntimeError.

    Read-only properties for agents (through wrappers: `env.get_wrapper_attr(name)`): `dt`, the control
    period (1 / `control_hz` s); `camera_model`, the robot's own camera model (`camera.Camera`:
    `project(points)` world to pixel, `unproject(uv, z)` pixel to the world point at height z).

    Scenes: the ten `paper-N` experiments share one layout (13 movable objects; `paper-8` is the chain
    push of the paper's Fig. 4; `paper-1`, `-3`, `-5`, `-9` add a fixed distractor); `illusion`, a flat
    cube sticker beside a toy truck; `random`, 1 to 5 objects from the seed; the procedural suites
    `proc-train-<i>`, `proc-val-<i>`, `proc-test-<i>` (`selfdisc_gym/procedural.py`: 2-5 objects over the
    reach area, one fixed layout per name; proc-test is never tuned or trained on).

    ## Version History

    - v0: initial version.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 30}

    def __init__(
        self,
        render_mode: str | None = None,
        scene: str | list[dict[str, Any]] = "paper-1",
        image_size: tuple[int, int] = (160, 120),
        accel_noise: float = SkinConfig.accel_noise,
        force_noise: float = SkinConfig.force_noise,
        proximity_noise: float = SkinConfig.proximity_noise,
        image_noise: float = CameraConfig.image_noise,
        light_variation: float = CameraConfig.light_variation,
        control_hz: float = PhysicsConfig.control_hz,
        substeps: int = PhysicsConfig.substeps,
        depth: bool = False,
    ) -> None:
        EzPickle.__init__(
            self, render_mode, scene, image_size, accel_noise, force_noise, proximity_noise,
            image_noise, light_variation, control_hz, substeps, depth,
        )  # fmt: skip
        self.render_mode = check.render_mode(render_mode, type(self).metadata["render_modes"])
        width, height = check.image_size(image_size)
        check.scene_type("scene", scene)
        if isinstance(scene, str):
            if not is_scene_name(scene):
                raise ValueError(unknown_scene_message(scene))
        else:
            validate_scene(scene)
        given = locals()
        noise = {name: check.noise(name, given[name], *limit) for name, limit in _NOISE_LIMITS.items()}
        hz = check.real("control_hz", control_hz, *check.CONTROL_HZ_RANGE, "Hz")
        n_sub = check.integer("substeps", substeps, *check.SUBSTEPS_RANGE, "physics steps per control step")
        check.physics_rate(hz, n_sub)
        self.depth = check.flag("depth", depth)
        # per instance: the frame rate follows control_hz; "human" is listed only where a display exists
        modes = [m for m in type(self).metadata["render_modes"] if m != "human" or check.display_available()]
        self.metadata = {**type(self).metadata, "render_modes": modes, "render_fps": hz}
        self._scene: str | list[dict[str, Any]] = scene
        self.physics = PhysicsConfig(control_hz=hz, substeps=n_sub)
        self.camera_config = CameraConfig(
            width=width, height=height, image_noise=noise["image_noise"], light_variation=noise["light_variation"]
        )
        self.skin_config = SkinConfig(
            accel_noise=noise["accel_noise"], force_noise=noise["force_noise"], proximity_noise=noise["proximity_noise"]
        )
        self.world = World(self.physics, gui=render_mode == "human")
        self.skin = Skin(self.skin_config, self.physics.gravity, self.world.dt_control)
        self.camera = Camera(self.world.client, self.camera_config, depth=self.depth)
        n, n_arm = self.skin.n_cells, len(ARM_POINTS)
        self.n_cells = n
        self.action_space = spaces.Box(-1.0, 1.0, (N_JOINTS,), np.float32)
        uv_lo = np.array([-_UV_RANGE * width, -_UV_RANGE * height], dtype=np.float32)
        self._uv_lo, self._uv_hi = uv_lo, np.array([(1 + _UV_RANGE) * width, (1 + _UV_RANGE) * height], np.float32)
        self.observation_space = spaces.Dict(
            {
                "image": spaces.Box(0, 255, (height, width, 3), np.uint8),
                "accel": spaces.Box(-_ACCEL_RANGE, _ACCEL_RANGE, (n, 3), np.float32),
                "force": spaces.Box(0.0, _FORCE_RANGE, (n,), np.float32),
                "proximity": spaces.Box(0.0, 1.0, (n,), np.float32),
                "joint_pos": spaces.Box(-2 * np.pi, 2 * np.pi, (N_JOINTS,), np.float32),
                "joint_vel": spaces.Box(-_JOINT_SPEED_RANGE, _JOINT_SPEED_RANGE, (N_JOINTS,), np.float32),
                "ee_uv": spaces.Box(self._uv_lo, self._uv_hi, (2,), np.float32),
                "arm_uv": spaces.Box(
                    np.tile(self._uv_lo, (n_arm, 1)), np.tile(self._uv_hi, (n_arm, 1)), dtype=np.float32
                ),
            }
            | (
                {"depth": spaces.Box(self.camera_config.near, self.camera_config.far, (height, width), np.float32)}
                if self.depth
                else {}
            )
        )
        self.robot: Robot | None = None
        self.specs: list[ObjectSpec] = []
        self.object_uids: list[int] = []
        self._objects_info: list[dict[str, Any]] = []
        self._start_xyz: list[tuple[float, float, float]] = []
        self._moved: list[bool] = []
        self._seg_lut = np.zeros(256, dtype=np.uint8)
        self._query_links: list[int] = []
        self._q = np.zeros(N_JOINTS)
        self._label_of: dict[int, int] = {}
        self._last_image: np.ndarray | None = None
        self._mesh_uploader = MeshUploader()  # reused lists for pybullet's mesh visuals (see meshes.py)

    # ------------------------------------------------------------------ building
    def _build(self, specs: list[ObjectSpec]) -> None:
        c = self.world.rebuild()
        stage = build_stage(c, WORLD_GROUP, -1)
        if self.render_mode == "human":
            self.camera.background = None  # keep the stage visible in the GUI; draw it every frame
        else:
            self.camera.capture_background()
            for uid in stage:
                c.changeVisualShape(uid, -1, rgbaColor=[0.0, 0.0, 0.0, 0.0])
        self.robot = Robot(c, ROBOT_GROUP, WORLD_GROUP)
        c.setCollisionFilterPair(self.robot.uid, stage[0], -1, -1, 0)  # the pedestal stands on the floor
        eye = np.array(self.camera_config.eye)
        self.specs = specs
        self.object_uids = [build_object(c, s, eye, WORLD_GROUP, -1, self._mesh_uploader) for s in specs]
        self._objects_info = [
            dict(label=2 + i, name=s.name, kind=s.kind, usable=s.kind == "movable", shape=s.shape, size=s.size)
            for i, s in enumerate(specs)
        ]
        if max([self.robot.uid, *self.object_uids]) > 254:
            raise ValueError("a scene holds at most 250 bodies")
        lut = np.zeros(256, dtype=np.uint8)  # entry 255 is the background (-1)
        lut[self.robot.uid] = 1
        for i, uid in enumerate(self.object_uids):
            lut[uid] = 2 + i
        self._seg_lut = lut
        self.skin.attach(self.robot.link_index)
        self._query_links = [*self.skin.link_ids.tolist(), self.robot.ee_link]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        if not self.world.is_connected():
            raise RuntimeError("reset() after close(): this env is closed; make a new one")
        seed = check.seed(seed)
        options = check.reset_options(options, ("scene",))
        saved = self._np_random, self._np_random_seed
        super().reset(seed=seed)
        rng = self.np_random
        try:
            specs = resolve_scene(options.get("scene", self._scene), rng)
        except BaseException:
            self._np_random, self._np_random_seed = saved  # a refused scene leaves the env as it was
            raise
        if "scene" in options:
            self._scene = options["scene"]
        q0 = robot_mod.HOME + rng.uniform(-_HOME_JITTER, _HOME_JITTER, N_JOINTS)
        self.camera.randomize(rng)
        self._build(specs)
        assert self.robot is not None
        self.robot.reset(q0)
        c = self.world.client
        c.performCollisionDetection()
        self._start_xyz = [tuple(c.getBasePositionAndOrientation(u)[0]) for u in self.object_uids]
        self._moved = [False] * len(self.specs)
        self._label_of = {uid: 2 + i for i, uid in enumerate(self.object_uids)}
        states = c.getLinkStates(self.robot.uid, self._query_links, computeLinkVelocity=1, computeForwardKinematics=1)
        n = len(self.skin.links)
        self.skin.reset(np.array([s[6] for s in states[:n]]), np.array([s[7] for s in states[:n]]))
        return self._observe(states, list(c.getContactPoints(bodyA=self.robot.uid)), 1)

    # ------------------------------------------------------------------ stepping
    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        if self.robot is None:
            if not self.world.is_connected():
                raise RuntimeError("step() after close(): this env is closed; make a new one")
            raise RuntimeError("call reset() before step()")
        try:
            raw = np.asarray(action)
            if raw.dtype.kind not in "iuf":  # text, complex, bool and objects are no joint velocities
                raise TypeError
            a = raw.astype(np.float64)
        except (TypeError, ValueError):
            shown = " ".join(str(action).split())[:80]
            raise ValueError(
                f"action must be an array of {N_JOINTS} real numbers, got {shown} ({type(action).__name__})"
            ) from None
        if a.shape != (N_JOINTS,):
            raise ValueError(f"action must have shape ({N_JOINTS},), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite (no NaN or inf), got {a.tolist()}")
        a = np.minimum(np.maximum(a, -1.0), 1.0)
        self.robot.command(a * VELOCITY_LIMITS, self._q, self.world.dt_control)
        contacts = self.world.step_collecting_contacts(self.robot.uid)
        obs, info = self._observe(None, contacts, self.physics.substeps)
        return obs, 0.0, False, False, info

    def _observe(
        self, states: Any, contacts: list[tuple], n_substeps: int
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Observation and info now; ``contacts`` are the robot's contact points over ``n_substeps``."""
        assert self.robot is not None
        c = self.world.client
        rng = self.np_random
        q, qd = self.robot.joint_state()
        self._q = q
        if states is None:
            states = c.getLinkStates(
                self.robot.uid, self._query_links, computeLinkVelocity=1, computeForwardKinematics=1
            )
        n = len(self.skin.links)
        # one array of (COM position, link position, COM velocity, angular velocity) per skin link
        flat = np.array([s[0] + s[4] + s[6] + s[7] for s in states[:n]])
        com, link_pos, lin, ang = flat[:, 0:3], flat[:, 3:6], flat[:, 6:9], flat[:, 9:12]
        to_matrix = c.getMatrixFromQuaternion
        link_rot = np.array([to_matrix(s[5]) for s in states[:n]]).reshape(n, 3, 3)
        ee = states[n][4]
        accel = self.skin.accelerometer(link_pos, link_rot, com, lin, ang)
        force = self.skin.contact_force(contacts, link_pos, link_rot) / n_substeps
        start, end = self.skin.ray_endpoints(link_pos, link_rot)
        rays = c.rayTestBatch(start.tolist(), end.tolist(), collisionFilterMask=WORLD_GROUP)
        prox, in_range = self.skin.proximity(rays, force)
        accel, force, prox = self.skin.add_noise(accel, force, prox, in_range, rng)

        rgb, seg_raw = self.camera.render_raw()
        image = self.camera.add_noise(rgb, rng)
        self._last_image = image
        # body id -> label through a 256-entry table (background -1 wraps to entry 255, label 0)
        seg = cv2.LUT(seg_raw.astype(np.uint8), self._seg_lut).astype(np.int32)

        get_pose = c.getBasePositionAndOrientation
        objects = []
        for i, (uid, o, (x0, y0, z0)) in enumerate(
            zip(self.object_uids, self._objects_info, self._start_xyz, strict=True)
        ):
            x, y, z = get_pose(uid)[0]
            if not math.isfinite(x + y + z):
                self._lost(i, (x, y, z))
            if not self._moved[i] and (x - x0) ** 2 + (y - y0) ** 2 + (z - z0) ** 2 > _MOVED_DISTANCE**2:
                self._moved[i] = True
            objects.append({**o, "xyz": [x, y, z], "moved": self._moved[i]})
        label_of = self._label_of
        touching = sorted({label_of[ct[2]] for ct in contacts if ct[9] > 0 and ct[2] in label_of})
        # saturate at the sensors' ranges (ufuncs in place: np.clip's wrapper costs more than the work)
        np.minimum(np.maximum(accel, -_ACCEL_RANGE, out=accel), _ACCEL_RANGE, out=accel)
        np.minimum(force, _FORCE_RANGE, out=force)
        joint_vel = qd.astype(np.float32)
        np.minimum(np.maximum(joint_vel, -_JOINT_SPEED_RANGE, out=joint_vel), _JOINT_SPEED_RANGE, out=joint_vel)
        ee_uv = self.camera.project_point(ee)
        np.minimum(np.maximum(ee_uv, self._uv_lo, out=ee_uv), self._uv_hi, out=ee_uv)
        # the arm's chain through the camera: the skin links' frames (shoulder, elbow, wrist) and the tip
        arm_uv = np.array([self.camera.project_point(states[i][4]) for i in range(n)] + [ee_uv], np.float32)
        np.minimum(np.maximum(arm_uv, self._uv_lo, out=arm_uv), self._uv_hi, out=arm_uv)
        obs = {
            "image": image,
            "accel": accel,
            "force": force,
            "proximity": prox,
            "joint_pos": q.astype(np.float32),
            "joint_vel": joint_vel,
            "ee_uv": ee_uv,
            "arm_uv": arm_uv,
        }
        if self.depth:  # metres along the optical axis, in steps of DEPTH_STEP (the render's, noise-free)
            obs["depth"] = np.round(self.camera.depth / DEPTH_STEP).astype(np.float32) * np.float32(DEPTH_STEP)
        info = {
            "seg": seg,
            "objects": objects,
            "arm_moving": bool(np.max(np.abs(qd)) > _MOVING_SPEED),
            "touching": touching,
        }
        return obs, info

    def _lost(self, index: int, xyz: tuple[float, float, float]) -> None:
        """End the episode: object ``index`` has left the simulation (its position is not finite)."""
        scene = repr(self._scene) if isinstance(self._scene, str) else "of the given object specs"
        spec = self.specs[index]
        self.robot = None  # step() refuses until the next reset()
        raise ValueError(
            f"scene {scene}: object {index} ({spec.name!r}, {spec.kind}, mass {spec.mass} kg) left the simulation: "
            f"its position is {list(xyz)}; the episode ends (reset to go on)"
        )

    # ------------------------------------------------------------------ agents' view of the robot
    @property
    def dt(self) -> float:
        """The control period in seconds: 1 / ``control_hz`` (one `step`)."""
        return self.world.dt_control

    @property
    def camera_model(self) -> Camera:
        """The robot's own model of its head camera (``project`` world to pixel, ``unproject`` back)."""
        return self.camera

    # ------------------------------------------------------------------ rendering, lifetime
    def render(self) -> np.ndarray | None:  # type: ignore[override, unused-ignore]  # gymnasium < 1.3 types it a TypeVar
        """The last camera frame (a copy) in "rgb_array" mode; None in "human" (the GUI shows the world)."""
        if self.render_mode == "rgb_array":
            if self._last_image is None:
                raise RuntimeError("call reset() before render()")
            return self._last_image.copy()
        return None

    def close(self) -> None:
        """Disconnect from the physics server; safe to call twice."""
        self.world.close()
        self.robot = None
        super().close()
