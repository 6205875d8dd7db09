"""The artificial skin: cells with a 3-axis accelerometer, a normal-force sensor and a proximity sensor.

Like the paper's hexagonal skin cells (Sec. I-A, [12]): accelerometers give the proprioceptive cue C_a,
force and proximity the tactile cues C_f and C_p (Sec. III). The cells sit on the four long faces of the
upper arm and the forearm (three rings each) and of the hand (two rings), plus one on the hand's tip.

Per cell, computed for all cells at once from one ``getLinkStates`` query, the step's contact points and
one ``rayTestBatch``:

- accelerometer: the specific force at the cell, in the cell's frame (z = outward normal, x along the
  link): ``R^T (a_com + alpha x r + omega x (omega x r) - g)``, with the link's COM acceleration and
  angular acceleration from the difference of its velocities over the control step and ``r`` the cell's
  offset from the COM; a still arm reads 9.81 m/s^2 along the world's up direction;
- force: the normal force of the contacts inside the cell's patch (same link, contact normal within ~45
  degrees of the cell's normal, nearest cell within ``patch_radius``), averaged over the physics
  substeps of the control step (the impulse over the frame divided by its duration, so a brief knock
  between two frames still registers), newtons, >= 0;
- proximity: one ray of ``proximity_range`` along the cell's normal, cast with a mask that excludes the
  robot's collision group: ``1 - distance / range``, 0 when nothing is in range, 1 on contact (a
  non-zero force during the frame).

Gaussian noise (settable, non-zero by default) is added to each; force is clipped at 0 and proximity to
[0, 1]; proximity noise applies only to in-range readings, so "nothing in range" reads exactly 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class SkinConfig:
    """Sensor ranges and noise of the skin cells."""

    accel_noise: float = 0.05  # m/s^2, std per axis; a MEMS accelerometer's noise at ~30 Hz (~5 mg)
    force_noise: float = 0.02  # N, std; a capacitive force cell's noise floor
    proximity_noise: float = 0.01  # std of the in-range proximity reading (unitless, of 1)
    proximity_range: float = 0.05  # m, the "about 5 cm" optical proximity sensor
    patch_radius: float = 0.10  # m, a contact farther than this from every cell of its face is not felt


# (link name, link length along x, half-width y, half-height z, ring positions along x, tip cell)
_LAYOUT = (
    ("upper_arm", 0.40, 0.045, 0.045, (0.067, 0.20, 0.333), False),
    ("forearm", 0.40, 0.04, 0.04, (0.067, 0.20, 0.333), False),
    ("hand", 0.14, 0.04, 0.025, (0.035, 0.105), True),
)


def _frame(normal: np.ndarray, along: np.ndarray) -> np.ndarray:
    """Rotation whose columns are the cell's x (along the link), y, z (outward normal) in the link frame."""
    y = np.cross(normal, along)
    return np.c_[along, y, normal]


def cell_layout() -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
    """Skin links, and per cell: link slot, position and frame (3x3) in the link frame."""
    links: list[str] = []
    slot, pos, rot = [], [], []
    faces = ((1, 1.0), (1, -1.0), (2, 1.0), (2, -1.0))  # +y, -y, +z, -z
    ex = np.array([1.0, 0.0, 0.0])
    for li, (name, length, hy, hz, rings, tip) in enumerate(_LAYOUT):
        links.append(name)
        for x in rings:
            for axis, sign in faces:
                n = np.zeros(3)
                n[axis] = sign
                p = np.array([x, 0.0, 0.0])
                p[axis] = sign * (hy if axis == 1 else hz)
                slot.append(li)
                pos.append(p)
                rot.append(_frame(n, ex))
        if tip:
            slot.append(li)
            pos.append(np.array([length, 0.0, 0.0]))
            rot.append(_frame(ex, np.array([0.0, 0.0, 1.0])))
    return links, np.array(slot), np.array(pos), np.array(rot)


#: The proximity ray starts this far off the cell's surface (m), so it never starts inside the link.
_RAY_START = 0.001

_EYE = np.eye(3)
# [v]x as a linear map: vec([v]x) = v @ _SKEW_MAP (row-major 3x3)
_SKEW_MAP = np.zeros((3, 9))
for _row, _col, _src, _sign in ((0, 1, 2, -1), (0, 2, 1, 1), (1, 0, 2, 1), (1, 2, 0, -1), (2, 0, 1, -1), (2, 1, 0, 1)):
    _SKEW_MAP[_src, 3 * _row + _col] = _sign


class Skin:
    """All skin cells of the robot; turns one step's link states, contacts and rays into readings.

    Per-link quantities are computed for the three skin links, then mapped to the 33 cells with one
    batched matrix product each; nothing loops over cells in Python.
    """

    def __init__(self, config: SkinConfig, gravity: float, dt: float) -> None:
        if min(config.accel_noise, config.force_noise, config.proximity_noise) < 0:
            raise ValueError(f"skin noise levels must be >= 0, got {config}")
        if config.proximity_range <= 0:
            raise ValueError(f"proximity_range must be > 0 m, got {config.proximity_range}")
        self.config = config
        self.links, self.slot, self.pos, self.rot = cell_layout()
        self.n_cells = len(self.slot)
        self._rot_t = np.ascontiguousarray(np.transpose(self.rot, (0, 2, 1)))
        normal = self.rot[:, :, 2]
        # ray start (1 mm off the surface) and end, in the link frame; both rows share the cell's link
        self._ray_local = np.vstack([self.pos + _RAY_START * normal, self.pos + config.proximity_range * normal])
        self._ray_slot = np.r_[self.slot, self.slot]
        # the same points grouped per link, padded to equal counts, for one batched product per step
        counts = np.bincount(self._ray_slot)
        self._ray_block = np.zeros((len(counts), 3, counts.max()))
        self._ray_take = np.empty(len(self._ray_slot), dtype=int)
        for link in range(len(counts)):
            rows = np.flatnonzero(self._ray_slot == link)
            self._ray_block[link, :, : len(rows)] = self._ray_local[rows].T
            self._ray_take[rows] = link * counts.max() + np.arange(len(rows))
        # reading_i = Rt_i (b_l + M_l p_i): coefficients of each link's (b, vec(M)) in each cell's reading
        n_links = len(self.links)
        self._accel_map = np.zeros((3 * self.n_cells, 12 * n_links))
        for i, (link, p, rt) in enumerate(zip(self.slot, self.pos, self._rot_t, strict=True)):
            cell = slice(3 * i, 3 * i + 3)
            self._accel_map[cell, 12 * link : 12 * link + 3] = rt
            self._accel_map[cell, 12 * link + 3 : 12 * link + 12] = np.einsum("cj,k->cjk", rt, p).reshape(3, 9)
        self.gravity = np.array([0.0, 0.0, -gravity])
        self.dt = dt
        self.link_ids = np.zeros(len(self.links), dtype=int)
        self._lin_prev = np.zeros((len(self.links), 3))
        self._ang_prev = np.zeros((len(self.links), 3))

    def attach(self, link_index: dict[str, int]) -> None:
        """Bind the skin links to the loaded robot's link indices."""
        self.link_ids = np.array([link_index[n] for n in self.links])
        self._slot_of = {int(link): i for i, link in enumerate(self.link_ids)}

    def reset(self, lin_vel: np.ndarray, ang_vel: np.ndarray) -> None:
        """Start the velocity differences from the links' current COM velocities."""
        self._lin_prev = np.array(lin_vel, dtype=float)
        self._ang_prev = np.array(ang_vel, dtype=float)

    def cell_positions(self, link_pos: np.ndarray, link_rot: np.ndarray) -> np.ndarray:
        """World positions (n, 3) of the cells."""
        return link_pos[self.slot] + np.einsum("nij,nj->ni", link_rot[self.slot], self.pos)

    def accelerometer(
        self, link_pos: np.ndarray, link_rot: np.ndarray, com: np.ndarray, lin: np.ndarray, ang: np.ndarray
    ) -> np.ndarray:
        """Specific force at each cell in its own frame (m/s^2), noise-free; advances the difference.

        For a point ``x`` on a rigid link, ``a(x) = a_com + A (x - com)`` with
        ``A = [alpha]x + [omega]x [omega]x = [alpha]x + omega omega^T - |omega|^2 I``. In the link frame,
        for the cell at offset ``p`` from the link's origin: ``R^T (a(x) - g) = b + M p`` with
        ``M = R^T A R`` and ``b = R^T (a_com - g + A (origin - com))``. The cells' readings are linear in
        the links' (b, M), so all of them come from one product with a fixed matrix (``_accel_map``).
        """
        n = len(lin)
        vec = np.empty((n, 4, 3))
        vec[:, 0] = (lin - self._lin_prev) / self.dt - self.gravity  # a_com - g
        vec[:, 1] = (ang - self._ang_prev) / self.dt  # alpha
        vec[:, 2] = ang  # omega
        vec[:, 3] = link_pos - com  # origin - com
        self._lin_prev, self._ang_prev = lin, ang
        loc = vec @ link_rot  # rows R^T v: everything in the link frame
        w = loc[:, 2]
        feats = np.empty((n, 12))
        big_a = feats[:, 3:].reshape(n, 3, 3)  # M = R^T A R, built in place
        np.multiply(w[:, :, None], w[:, None, :], out=big_a)
        big_a -= (w * w).sum(axis=1)[:, None, None] * _EYE
        big_a += (loc[:, 1] @ _SKEW_MAP).reshape(n, 3, 3)  # + [alpha]x
        feats[:, :3] = loc[:, 0] + (big_a @ loc[:, 3, :, None])[:, :, 0]  # b
        return (self._accel_map @ feats.reshape(-1)).reshape(self.n_cells, 3)

    def ray_endpoints(self, link_pos: np.ndarray, link_rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Start (1 mm off the surface) and end of each cell's proximity ray, world frame."""
        block = link_rot @ self._ray_block + link_pos[:, :, None]  # (links, 3, points per link)
        world = block.transpose(0, 2, 1).reshape(-1, 3)[self._ray_take]
        return world[: self.n_cells], world[self.n_cells :]

    def contact_force(self, contacts: list[Any], link_pos: np.ndarray, link_rot: np.ndarray) -> np.ndarray:
        """Normal force per cell (N) from pybullet contact points with the robot as body A."""
        force = np.zeros(self.n_cells)
        if not contacts:
            return force
        slot_of = self._slot_of
        rows = [(slot_of[c[3]], c[5], c[7], c[9]) for c in contacts if c[3] in slot_of and c[9] > 0]
        if not rows:
            return force
        cslot = np.array([r[0] for r in rows])
        p_world = np.array([r[1] for r in rows])
        n_out = -np.array([r[2] for r in rows])  # normal on B points to A (the robot); outward is minus
        f = np.array([r[3] for r in rows])
        rot_t = np.transpose(link_rot[cslot], (0, 2, 1))
        p_loc = np.einsum("cij,cj->ci", rot_t, p_world - link_pos[cslot])
        n_loc = np.einsum("cij,cj->ci", rot_t, n_out)
        dist = np.linalg.norm(p_loc[:, None, :] - self.pos[None, :, :], axis=2)
        align = n_loc @ self.rot[:, :, 2].T
        ok = (cslot[:, None] == self.slot[None, :]) & (align > 0.7) & (dist <= self.config.patch_radius)
        dist = np.where(ok, dist, np.inf)
        best = np.argmin(dist, axis=1)
        felt = np.isfinite(dist[np.arange(len(rows)), best])
        np.add.at(force, best[felt], f[felt])
        return force

    def proximity(self, rays: Any, force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Proximity per cell, ``1 - distance / range``, from the ray results; and what was in range."""
        frac = np.array([r[2] if r[0] >= 0 else 1.0 for r in rays])
        in_range = frac < 1.0
        reach = self.config.proximity_range
        prox = 1.0 - (_RAY_START + frac * (reach - _RAY_START)) / reach
        touching = force > 0
        prox[touching] = 1.0
        return prox, in_range | touching

    def add_noise(
        self, accel: np.ndarray, force: np.ndarray, prox: np.ndarray, in_range: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Noisy float32 readings (accel (n, 3), force (n,), proximity (n,)) from one normal draw."""
        c = self.config
        z = rng.standard_normal((5, self.n_cells))
        accel = (accel + c.accel_noise * z[:3].T).astype(np.float32)
        force = np.maximum(force + c.force_noise * z[3], 0.0).astype(np.float32)
        noisy = in_range & (prox < 1.0)
        prox = np.where(noisy, np.clip(prox + c.proximity_noise * z[4], 0.0, 1.0), prox).astype(np.float32)
        return accel, force, prox
