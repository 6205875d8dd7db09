"""The suite tests the installed package (editable or not), never the checkout's folders by their names.

The repository keeps ``selfdisc_gym/``, ``wrappers/`` and ``agents/`` side by side; pyproject.toml maps
them to ``selfdisc_gym``, ``selfdisc_gym.wrappers`` and ``selfdisc_gym.agents``. ``python -m pytest``
puts the working directory first on ``sys.path``, where the bare ``selfdisc_gym/`` folder (without its
``wrappers`` and ``agents``) would shadow the installed package; this drops the repository's root from
``sys.path`` before any test imports it (pytest itself imports test files with ``--import-mode=importlib``,
pyproject.toml).
"""

from __future__ import annotations

import os
import sys

_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _ROOT]
