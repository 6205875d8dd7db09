"""Beyond the paper: the checks of every configuration field, run when a config is constructed.

Each layer's frozen config dataclass declares one ``Rule`` per field in its ``RULES`` class attribute
and calls ``validate`` from ``__post_init__``: a value of the wrong type, NaN, an infinity where a finite
number is needed, or a number outside its range raises ``ValueError`` naming the class, the field, the
value and what was expected (``MotionConfig.p_switch must be a number in [0, 1], got 2.0``), before any
state is built from it. Relations between fields (``p_min <= p_max``, a low threshold below its high
one) are checked by ``ordered``. A config without a rule for one of its fields is a programming error
(``TypeError``), so no field goes unchecked.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

__all__ = [
    "Rule",
    "Real",
    "Int",
    "Flag",
    "Custom",
    "validate",
    "ordered",
    "is_real",
    "is_int",
    "PROBABILITY",
    "OPEN_PROBABILITY",
    "FINITE",
    "NON_NEGATIVE",
    "POSITIVE",
    "FLAG",
    "FRAMES",
]


def is_real(value: Any) -> bool:
    """A real number that is not a bool (numpy scalars included)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def is_int(value: Any) -> bool:
    """An integer that is not a bool (numpy integers included)."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


class Rule:
    """What one field accepts: ``accepts(value)`` and the words of ``expected``."""

    expected: str = "a valid value"

    def accepts(self, value: Any) -> bool:  # pragma: no cover - every rule overrides it
        raise NotImplementedError


@dataclass(frozen=True)
class Real(Rule):
    """A real number in [lo, hi] (``lo_open`` / ``hi_open``: the bound excluded); NaN never, an
    infinity only when it is inside the range (``hi=math.inf`` without ``hi_open``)."""

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False

    @property
    def expected(self) -> str:  # type: ignore[override]
        if self.lo == -math.inf and self.hi == math.inf:
            return "a finite number" if self.lo_open or self.hi_open else "a number (not NaN)"
        left = "(" if self.lo_open else "["
        right = ")" if self.hi_open else "]"
        return f"a number in {left}{_fmt(self.lo)}, {_fmt(self.hi)}{right}"

    def accepts(self, value: Any) -> bool:
        if not is_real(value) or math.isnan(float(value)):
            return False
        v = float(value)  # (an open infinite bound excludes that infinity)
        above = v > self.lo if self.lo_open else v >= self.lo
        below = v < self.hi if self.hi_open else v <= self.hi
        return above and below


@dataclass(frozen=True)
class Int(Rule):
    """An integer (not a bool, not a float) in [lo, hi]."""

    lo: int
    hi: int

    @property
    def expected(self) -> str:  # type: ignore[override]
        return f"an integer in [{self.lo}, {self.hi}]"

    def accepts(self, value: Any) -> bool:
        return is_int(value) and self.lo <= int(value) <= self.hi


@dataclass(frozen=True)
class Flag(Rule):
    """True or False."""

    @property
    def expected(self) -> str:  # type: ignore[override]
        return "True or False"

    def accepts(self, value: Any) -> bool:
        return isinstance(value, bool)


@dataclass(frozen=True)
class Custom(Rule):
    """Any test, with its own words."""

    test: Callable[[Any], bool]
    words: str

    @property
    def expected(self) -> str:  # type: ignore[override]
        return self.words

    def accepts(self, value: Any) -> bool:
        try:
            return bool(self.test(value))
        except (TypeError, ValueError):
            return False


def _fmt(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(int(x)) if float(x).is_integer() else repr(x)


def validate(config: Any, rules: Mapping[str, Rule], order: Iterable[tuple[str, str, bool]] = ()) -> None:
    """Check every field of the dataclass instance ``config`` against its rule, then each
    (low, high, strict) of ``order``."""
    name = type(config).__name__
    fields = [f.name for f in dataclasses.fields(config)]
    missing = [f for f in fields if f not in rules]
    if missing:
        raise TypeError(f"{name} has no validation rule for field(s) {missing}")
    for f in fields:
        value = getattr(config, f)
        rule = rules[f]
        if not rule.accepts(value):
            raise ValueError(f"{name}.{f} must be {rule.expected}, got {value!r}")
    for low, high, strict in order:
        ordered(config, low, high, strict)


def ordered(config: Any, low: str, high: str, strict: bool = False) -> None:
    """``config.low <= config.high`` (``<`` when ``strict``), after both passed their rules."""
    a, b = getattr(config, low), getattr(config, high)
    if (a >= b) if strict else (a > b):
        rel = "<" if strict else "<="
        raise ValueError(f"{type(config).__name__}: {low} {rel} {high} is required, got {low}={a!r}, {high}={b!r}")


#: Common rules.
PROBABILITY = Real(0.0, 1.0)
OPEN_PROBABILITY = Real(0.0, 1.0, lo_open=True, hi_open=True)
FINITE = Real(lo_open=True, hi_open=True)
NON_NEGATIVE = Real(0.0, math.inf, hi_open=True)
POSITIVE = Real(0.0, math.inf, lo_open=True, hi_open=True)
FLAG = Flag()
FRAMES = Int(0, 10**6)  # a count of frames (over nine hours at 30 Hz)
