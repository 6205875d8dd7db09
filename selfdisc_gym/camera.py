"""The head camera: TinyRenderer RGB and segmentation from one render, and the projection of 3-D points.

The camera sits in front of the robot's head, looks down at the table, and sees the left arm enter the
image from its bottom-left corner (the shoulder is below, behind and to the left of the eye), which is
the geometry the paper's top-down prior assumes (Sec. IV-C: a line from the bottom-left corner to the end
effector). ``project`` uses the very view and projection matrices of the render, so ``ee_uv`` and the
image agree to the pixel.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

#: Eye of the head camera, world frame (m): just in front of the head's face.
EYE = (0.05, 0.0, 1.38)
#: The point the camera looks at: the middle of the objects' area on the table (m).
TARGET = (0.53, 0.10, 0.70)


@dataclass(frozen=True)
class CameraConfig:
    """Intrinsics, pose and image noise of the head camera."""

    width: int = 160  # pixels; the default 160x120
    height: int = 120  # pixels
    fov_deg: float = 38.0  # vertical field of view (deg), narrow enough that a 6 cm object spans ~14 px
    near: float = 0.02  # m, clip plane
    far: float = 3.0  # m, clip plane
    eye: tuple[float, float, float] = EYE  # m, world
    target: tuple[float, float, float] = TARGET  # m, world
    image_noise: float = 2.0  # std of additive Gaussian pixel noise (0-255 levels); mild sensor noise
    light_variation: float = 0.15  # spread of the light direction and strength per episode (0 = fixed)


class Camera:
    """Renders the head camera of one pybullet world."""

    def __init__(self, client: Any, config: CameraConfig, depth: bool = True) -> None:
        if config.width < 8 or config.height < 8:
            raise ValueError(f"image_size must be at least (8, 8), got ({config.width}, {config.height})")
        self.client = client
        self.config = config
        self.view = client.computeViewMatrix(list(config.eye), list(config.target), [0.0, 0.0, 1.0])
        self.proj = client.computeProjectionMatrixFOV(
            config.fov_deg, config.width / config.height, config.near, config.far
        )
        # pybullet's matrices are column-major lists of 16 floats
        self._mvp = np.array(self.proj).reshape(4, 4).T @ np.array(self.view).reshape(4, 4).T
        self._rows = tuple(tuple(float(v) for v in self._mvp[i]) for i in (0, 1, 3))
        self.renderer = client.ER_TINY_RENDERER
        self.light_direction = [0.4, 0.3, 1.0]
        self.light_strength = 1.0
        self._noise_up = np.zeros(0, dtype=np.uint8)
        self._noise_down = np.zeros(0, dtype=np.uint8)
        self.background: np.ndarray | None = None
        self.background_depth: np.ndarray | None = None
        #: whether `render_raw` linearises the depth buffer (the env asks for it only when it observes depth)
        self.with_depth = bool(depth)
        #: the depth (m, along the optical axis, float32 (H, W)) of the last `render_raw` (zeros without it)
        self.depth: np.ndarray = np.zeros((config.height, config.width), dtype=np.float32)

    def randomize(self, rng: np.random.Generator) -> None:
        """Draw this episode's light and image-noise bank from the env's generator."""
        c = self.config
        base = np.array([0.4, 0.3, 1.0])
        self.light_direction = (base + c.light_variation * rng.normal(size=3) * [2, 2, 0.5]).tolist()
        self.light_strength = float(1.0 + c.light_variation * rng.uniform(-0.5, 0.5))
        n = c.width * c.height * 3
        if c.image_noise > 0:
            # a bank of 4 frames of Gaussian noise; each frame reads it at a random offset (a view, no
            # copy), split into its positive and negative parts for two saturating uint8 operations
            bank = np.clip(np.rint(rng.normal(0.0, c.image_noise, size=4 * n)), -255, 255)
            self._noise_up = np.maximum(bank, 0).astype(np.uint8)
            self._noise_down = np.maximum(-bank, 0).astype(np.uint8)
        else:
            self._noise_up = self._noise_down = np.zeros(0, dtype=np.uint8)

    def capture_background(self) -> None:
        """Render the static stage (table, floor) once; later frames composite it where nothing was drawn.

        TinyRenderer's cost follows the drawn pixels, and the table and floor cover most of the image:
        drawing them once per episode instead of once per frame cuts the frame's cost by about 3x. The
        stage is then hidden (alpha 0) from the renderer; only the robot and the objects are drawn per
        frame, and pixels where none of them is (segmentation -1) take the stage's pixel. Exact for
        everything standing on or above the table, which the stage never occludes from the head camera.
        """
        self.background = self.background_depth = None
        self.background, _ = self.render_raw()
        self.background_depth = self.depth

    def render_raw(self) -> tuple[np.ndarray, np.ndarray]:
        """One TinyRenderer call: RGB (H, W, 3) uint8 without noise and the raw body-id segmentation.

        With a captured background, the pixels nobody drew (segmentation -1) show the stage. The render's
        depth buffer, linearised to metres along the optical axis (and composited alike), is left in
        ``depth`` (when ``with_depth``; the render's own work does not change).
        """
        c = self.config
        s = self.light_strength
        _, _, rgba, zbuf, seg = self.client.getCameraImage(
            c.width,
            c.height,
            self.view,
            self.proj,
            shadow=0,
            lightDirection=self.light_direction,
            lightColor=[1.0, 1.0, 1.0],
            lightDistance=2.0,
            lightAmbientCoeff=0.55 * s,
            lightDiffuseCoeff=0.45 * s,
            lightSpecularCoeff=0.05,
            flags=0,
            renderer=self.renderer,
        )
        rgb = cv2.cvtColor(np.asarray(rgba, dtype=np.uint8).reshape(c.height, c.width, 4), cv2.COLOR_RGBA2RGB)
        seg = np.asarray(seg).reshape(c.height, c.width)
        if self.with_depth:  # OpenGL's depth buffer d in [0, 1] -> z = far near / (far - (far - near) d)
            d = np.asarray(zbuf, dtype=np.float32).reshape(c.height, c.width)
            self.depth = np.float32(c.far * c.near) / (np.float32(c.far) - np.float32(c.far - c.near) * d)
        if self.background is not None:
            stage = (seg < 0).view(np.uint8)
            cv2.copyTo(self.background, stage, rgb)
            if self.with_depth and self.background_depth is not None:
                cv2.copyTo(self.background_depth, stage, self.depth)
        return rgb, seg

    def add_noise(self, rgb: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A new uint8 image: ``rgb`` plus this frame's Gaussian noise."""
        n = rgb.size
        if self._noise_up.size == 0:
            return np.array(rgb, dtype=np.uint8, order="C")
        off = int(rng.integers(0, self._noise_up.size - n + 1))
        img = cv2.add(rgb, self._noise_up[off : off + n].reshape(rgb.shape))
        return cv2.subtract(img, self._noise_down[off : off + n].reshape(rgb.shape))

    def project_point(self, point: Any) -> np.ndarray:
        """Pixel (u, v) of one world point as float32 (2,); the per-step fast path of ``project``."""
        px, py, pz = point[0], point[1], point[2]
        (a0, a1, a2, a3), (b0, b1, b2, b3), (d0, d1, d2, d3) = self._rows
        x = a0 * px + a1 * py + a2 * pz + a3
        y = b0 * px + b1 * py + b2 * pz + b3
        w = d0 * px + d1 * py + d2 * pz + d3
        w = w if abs(w) > 1e-9 else 1e-9
        c = self.config
        return np.array([(x / w + 1.0) * 0.5 * c.width, (1.0 - y / w) * 0.5 * c.height], dtype=np.float32)

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel (u, v) of world points (N, 3): u the column, v the row (may fall outside the image)."""
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        clip = pts @ self._mvp[:, :3].T + self._mvp[:, 3]
        w = np.where(np.abs(clip[:, 3]) < 1e-9, 1e-9, clip[:, 3])
        ndc = clip[:, :2] / w[:, None]
        uv = np.empty((len(pts), 2))
        uv[:, 0] = (ndc[:, 0] + 1.0) * 0.5 * self.config.width
        uv[:, 1] = (1.0 - ndc[:, 1]) * 0.5 * self.config.height
        return uv

    def unproject(self, uv: Any, z: float) -> np.ndarray:
        """World (x, y) of the point at height ``z`` (m) that the camera sees at pixel (u, v).

        The inverse of ``project`` on the horizontal plane z: with M the view-projection matrix, the
        pixel fixes the normalised device coordinates (n_x, n_y), and (M_0 - n_x M_3) p = 0 and
        (M_1 - n_y M_3) p = 0 for p = (x, y, z, 1) are two linear equations in x and y. This is the
        robot's knowledge of its own camera (as ``ee_uv`` is), not of the scene."""
        u, v = np.asarray(uv, dtype=np.float64).reshape(-1)[:2]
        c = self.config
        nx, ny = 2.0 * u / c.width - 1.0, 1.0 - 2.0 * v / c.height
        m = self._mvp
        rows = np.stack([m[0] - nx * m[3], m[1] - ny * m[3]])
        a = rows[:, :2]
        b = -(rows[:, 2] * z + rows[:, 3])
        return np.linalg.solve(a, b)
