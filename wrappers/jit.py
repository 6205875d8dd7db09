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
