"""The optional parts of selfdisc-gym and the install extra each needs (pyproject.toml's extras).

selfdisc-gym without an extra is the environment and the perception wrapper only (gymnasium, pybullet,
numpy, OpenCV). The agents' commands need more, and say which extra when it is missing:

====================  ===========================================================================
extra                 what it adds
====================  ===========================================================================
``[train]``           torch, Stable-Baselines3, TensorBoard, tqdm, rich, matplotlib: ``selfdisc
                      train``, ``selfdisc eval`` (progress bar, figures), learned policies
``[video]``           imageio, imageio-ffmpeg, matplotlib: ``selfdisc demo`` (MP4 or GIF, summary)
``[ray]``             Ray Tune and RLlib (with ``[train]``): ``selfdisc eval --ray``, ``selfdisc
                      train --seeds`` sweeps, ``examples/rllib_reach.py``
``[zoo]``             rl_zoo3, requests, moviepy (with ``[train,video]``): rl-zoo3's train, enjoy
                      and record_video on ``SelfDiscoverReach-v0`` (``training/zoo.py``)
``[all]``             all of the above
====================  ===========================================================================
"""

from __future__ import annotations

import importlib.util
from collections.abc import Iterable

#: The import names each extra provides (the modules `require` checks).
EXTRAS: dict[str, tuple[str, ...]] = {
    "train": ("torch", "stable_baselines3", "tensorboard", "tqdm", "rich", "matplotlib"),
    "video": ("imageio", "imageio_ffmpeg", "matplotlib"),
    "ray": ("ray", "ray.tune"),
    "zoo": ("rl_zoo3", "requests", "moviepy"),
}


class MissingExtra(ImportError):
    """An optional dependency is not installed; the message names the extra that installs it."""


def _installed(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):  # a parent package missing, or a broken install
        return False


def missing(modules: Iterable[str]) -> list[str]:
    """The ``modules`` (import names) that cannot be imported here."""
    return [m for m in modules if not _installed(m)]


def require(extra: str, purpose: str, modules: Iterable[str] | None = None) -> None:
    """Raise `MissingExtra` naming ``extra`` unless ``modules`` (default: all of ``EXTRAS[extra]``) import.

    Args:
        extra: a key of ``EXTRAS``.
        purpose: what needs them, for the message (e.g. ``"selfdisc demo"``).
        modules: the import names needed; a subset of the extra's.

    Raises:
        ValueError: ``extra`` is not one of ``EXTRAS``.
        MissingExtra: some module is missing.
    """
    if extra not in EXTRAS:
        raise ValueError(f"extra: expected one of {sorted(EXTRAS)}, got {extra!r}")
    absent = missing(EXTRAS[extra] if modules is None else modules)
    if absent:
        raise MissingExtra(
            f"{purpose} needs {', '.join(absent)}, which {'is' if len(absent) == 1 else 'are'} not installed: "
            f"install the [{extra}] extra, pip install 'selfdisc-gym[{extra}]' "
            f"(from a checkout: pip install -e '.[{extra}]')"
        )
