"""Beyond the paper: the compiled kernels' decorator (numba's ``njit`` with the project's settings).

Every kernel of the perception is a plain loop over the pixels (or nodes) of one frame, compiled once and
cached on disk (``cache=True``: numba writes the machine code beside the module, in ``__pycache__``, or in
``NUMBA_CACHE_DIR``; a second process loads it instead of compiling). No ``fastmath``: a kernel computes the
same IEEE numbers, in the same order, as the numpy / OpenCV expression it replaces (each kernel says which),
so the perception's outputs do not depend on whether a step is compiled. There is one implementation of
each kernel, beside the layer that uses it; no pure-numpy copy is kept in step with it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import numba

__all__ = ["kernel"]

F = TypeVar("F", bound=Callable[..., Any])


def kernel(fn: F) -> F:
    """``numba.njit(cache=True, nogil=True)``: compiled on its first call (per argument types), cached on disk.

    Cached only when the module is imported under its own name (``selfdisc_gym.wrappers.<module>``): a
    cache entry names the module that wrote it, so a checkout's ``wrappers`` imported under another name
    (``benchmarks/perception_speed.py --against``) compiles in memory and leaves the cache alone."""
    cache = fn.__module__.startswith("selfdisc_gym.")
    return numba.njit(cache=cache, nogil=True)(fn)  # type: ignore[return-value]


def warm_up(frames: int = 80) -> float:
    """Compile every kernel the perception uses (or load it from the cache) by stepping a
    ``PerceptionStack`` over a synthetic scene (boxes on a table, one of them pushed, with depth); returns
    the CPU seconds it took. ``make test`` runs it first, so that the suite's processes find the cache
    filled instead of compiling side by side."""
    import time

    import numpy as np

    from .perception import PerceptionStack

    t0 = time.process_time()
    h, w = 120, 160
    stack = PerceptionStack((h, w), 99)
    rng = np.random.default_rng(0)
    for t in range(frames):
        image = np.full((h, w, 3), (146, 121, 95), np.uint8)
        depth = np.linspace(0.6, 1.2, h, dtype=np.float32)[:, None].repeat(w, axis=1)
        for (x, y), colour in (
            ((30 + t // 4, 60), (200, 35, 27)),
            ((100, 50), (30, 60, 200)),
            ((70, 90), (40, 180, 70)),
        ):
            image[y : y + 14, x : x + 14] = colour
            depth[y : y + 14, x : x + 14] -= 0.05
        image[:, : 10 + t // 2] = (90, 90, 95)  # an arm sweeping in from the left
        depth[:, : 10 + t // 2] -= 0.2
        noise = rng.integers(0, 3, image.shape, dtype=np.uint8)
        stack.step(
            image + noise,
            rng.normal(size=99),
            np.zeros(33),
            np.zeros(33),
            np.array([10.0 + t // 2, 60.0]),
            np.array([[0.0, 60.0], [10.0 + t // 2, 60.0]]),
            depth=depth,
        )
    return time.process_time() - t0
