"""A thin facade over one pybullet client: the physics world of one env.

One :class:`BulletClient` per env (never the module-level functions, which talk to client 0), a
guarded ``close()``, and a ``rebuild()`` that goes through ``resetSimulation`` so every episode starts
from the same physics state bit for bit (``resetJointState`` alone keeps contact and warm-start caches;
see the design notes on pybullet). pybullet is imported here, lazily, so ``import selfdisc_gym`` stays
light, and only through :func:`import_pybullet`, which keeps the C extension's banner ("pybullet build
time: ...", printed on import) off stdout and stderr, and the "argv[0]=" line of each connection off stdout.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from types import ModuleType
from typing import Any

#: Collision group of the robot's links; rays are cast with a mask that excludes it.
ROBOT_GROUP = 2
#: Collision group of everything else (table, floor, objects).
WORLD_GROUP = 1


@dataclass(frozen=True)
class PhysicsConfig:
    """Rates of the simulation."""

    control_hz: float = 30.0  # control (observation / action) rate; the paper's camera runs at video rate
    # physics steps per control step: 120 Hz; half the physics cost of 240 Hz, stable for these light pushes
    substeps: int = 4
    gravity: float = 9.81  # m/s^2, along -z
    # constraint solver iterations: ample for light pushes, 1.5x cheaper than the default 50
    solver_iterations: int = 20


def _flush_c_stdio() -> None:
    """Flush the C library's stdio buffers (printf output to a pipe waits there until exit)."""
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):  # pragma: no cover - no POSIX libc (Windows)
        pass


def _flush_python_streams() -> None:
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()


@contextlib.contextmanager
def quiet_output(fds: tuple[int, ...] = (1,)) -> Iterator[None]:
    """Send the file descriptors ``fds`` (1 stdout, 2 stderr) to the null device for the block.

    What C code prints there is dropped. Python's own streams are flushed first and C's stdio buffers
    before the descriptors are restored, so nothing printed inside leaks out later and nothing printed
    before is lost.
    """
    _flush_python_streams()
    saved: list[tuple[int, int]] = []
    for fd in fds:
        with contextlib.suppress(OSError):  # a closed descriptor: nothing to protect
            saved.append((fd, os.dup(fd)))
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd, _ in saved:
            os.dup2(devnull, fd)
        yield
    finally:
        _flush_python_streams()
        _flush_c_stdio()
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


def import_pybullet() -> ModuleType:
    """The ``pybullet`` module; its first import runs with stdout and stderr quiet.

    The extension prints its build time on import (to stdout in older releases, stderr in newer ones).
    """
    if "pybullet" not in sys.modules:
        with quiet_output((1, 2)):
            import pybullet  # noqa: F401  (registered in sys.modules)
    return sys.modules["pybullet"]


def _caching_client_class() -> type:
    """A ``BulletClient`` that keeps the bound calls it hands out (one ``functools.partial`` per name).

    ``BulletClient.__getattr__`` builds a new partial on every attribute access, about 7 microseconds
    each; a step makes a dozen such calls. Cached in the instance's dict, later lookups are plain.
    """
    import_pybullet()
    from pybullet_utils import bullet_client

    class CachingBulletClient(bullet_client.BulletClient):
        def __getattr__(self, name: str) -> Any:
            attribute = super().__getattr__(name)
            if name != "disconnect" and not name.startswith("_"):
                self.__dict__[name] = attribute
            return attribute

    return CachingBulletClient


class World:
    """Owns the pybullet client of one env and resets it to an empty world with gravity."""

    def __init__(self, physics: PhysicsConfig, gui: bool = False) -> None:
        pybullet = import_pybullet()
        if physics.control_hz <= 0 or physics.substeps < 1:
            raise ValueError(
                f"control_hz must be > 0 and substeps >= 1, got {physics.control_hz} and {physics.substeps}"
            )
        self.physics = physics
        self.pb = pybullet
        mode = pybullet.GUI if gui else pybullet.DIRECT
        client_class = _caching_client_class()
        with quiet_output((1,)):  # the server prints "argv[0]=" to stdout on connecting; errors stay visible
            self.client = client_class(connection_mode=mode)
        if gui:
            self.client.configureDebugVisualizer(pybullet.COV_ENABLE_GUI, 0)
        self._closed = False

    @property
    def dt_control(self) -> float:
        """Seconds per control step."""
        return 1.0 / self.physics.control_hz

    @property
    def dt_physics(self) -> float:
        """Seconds per physics substep."""
        return self.dt_control / self.physics.substeps

    def rebuild(self) -> Any:
        """Empty the world (``resetSimulation`` frees shapes and caches) and set its parameters."""
        c = self.client
        c.resetSimulation()
        c.setGravity(0.0, 0.0, -self.physics.gravity)
        c.setPhysicsEngineParameter(
            fixedTimeStep=self.dt_physics,
            numSolverIterations=self.physics.solver_iterations,
            deterministicOverlappingPairs=1,
        )
        return c

    def step(self) -> None:
        """Advance one control step (``substeps`` physics steps)."""
        step = self.client.stepSimulation
        for _ in range(self.physics.substeps):
            step()

    def step_collecting_contacts(self, body: int) -> list[tuple]:
        """Advance one control step and return the contact points of ``body`` (as A) after every substep.

        ``getContactPoints`` reports only the last substep's contacts, so a brief knock between two
        frames would be missed; the skin integrates all substeps instead.
        """
        step, contacts = self.client.stepSimulation, self.client.getContactPoints
        out: list[tuple] = []
        for _ in range(self.physics.substeps):
            step()
            out.extend(contacts(bodyA=body))
        return out

    def is_connected(self) -> bool:
        """Whether the client still talks to its physics server."""
        if self._closed:
            return False
        try:
            return bool(self.client.isConnected())
        except Exception:  # pragma: no cover - a dead server
            return False

    def close(self) -> None:
        """Disconnect; safe to call twice."""
        if self.is_connected():
            self.client.disconnect()
        self._closed = True
