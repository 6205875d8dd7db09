"""Command-line options generated from a settings dataclass whose fields are declared with ``fields.option``."""

from __future__ import annotations

import argparse
import dataclasses
import functools
from collections.abc import Callable
from typing import Any, TypeVar

from selfdisc_gym.agents.fields import option_name, show_value

T = TypeVar("T")


def _usage_errors(parse: Callable[[str], Any], text: str) -> Any:
    """``parse(text)``, a ValueError turned into argparse's usage error (which shows its message)."""
    try:
        return parse(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from error


def _default_text(value: Any) -> str:
    if value is None:
        return "none"
    if isinstance(value, tuple) and value and isinstance(value[0], tuple):
        return ",".join(f"{k}={v}" for k, v in value)
    return show_value(value).replace("%", "%%") if not isinstance(value, tuple) or value else "none"


def add_options(parser: argparse.ArgumentParser, cls: type) -> None:
    """One option per field of ``cls`` that declares one (``fields.option``), in field order."""
    defaults = cls()
    for f in dataclasses.fields(cls):
        meta = f.metadata
        if "help" not in meta:
            continue
        default = getattr(defaults, f.name)
        if meta.get("flag") or isinstance(default, bool):
            action = "store_false" if default else "store_true"
            parser.add_argument(meta.get("flag") or option_name(f), dest=f.name, action=action, help=meta["help"])
            continue
        parse = meta.get("parse") or type(default)
        kwargs: dict[str, Any] = {"dest": f.name, "type": functools.partial(_usage_errors, parse)}
        if meta.get("choices") is not None:
            kwargs["choices"] = meta["choices"]
            kwargs["type"] = parse  # the choices are checked on parsed values
        if meta.get("repeat"):
            kwargs.update(action="append", default=[], help=meta["help"])
        else:
            kwargs.update(default=default, help=f"{meta['help']} (default: {_default_text(default)})")
        parser.add_argument(option_name(f), **kwargs)


def settings_from(cls: type[T], args: argparse.Namespace) -> T:
    """An instance of ``cls`` from parsed options (`add_options`); repeated options become tuples."""
    values = {}
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        if "help" in f.metadata and hasattr(args, f.name):
            value = getattr(args, f.name)
            values[f.name] = tuple(value) if f.metadata.get("repeat") else value
    return cls(**values)
