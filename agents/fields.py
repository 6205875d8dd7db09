"""Settings fields that carry their command-line option: one declaration for a setting, its help and its parser.

A settings dataclass (``training/settings.py``'s `TrainSettings`, ``evaluation/evaluate.py``'s
`EvalSettings`) declares each field with `option(default, help, ...)`; the command line
(``cli/options.py``) generates its options from the fields, and `command_line` writes the command that
reproduces a settings object. The parsers here raise ValueError with the offending text; the command
line reports it as a usage error.
"""

from __future__ import annotations

import ast
import dataclasses
import shlex
from collections.abc import Callable
from typing import Any


def option(
    default: Any,
    help: str,
    *,
    parse: Callable[[str], Any] | None = None,
    choices: Any = None,
    flag: str | None = None,
    name: str | None = None,
    repeat: bool = False,
    show: Callable[[Any], str] | None = None,
) -> Any:
    """A dataclass field with its command-line option in the metadata.

    Args:
        default: the field's default (immutable).
        help: the option's help (the default is appended).
        parse: text -> value (default: the default's type).
        choices: the accepted values.
        flag: a switch with no value that sets the field to ``not default`` (e.g. ``"--no-progress"``).
        name: the option's name (default: ``--`` and the field's name with dashes).
        repeat: the option may be given several times; each value (``parse``) is one item of the tuple.
        show: value (an item, for ``repeat``) -> text in `command_line` (default: `show_value`).
    """
    meta = {
        "help": help,
        "parse": parse,
        "choices": choices,
        "flag": flag,
        "name": name,
        "repeat": repeat,
        "show": show,
    }
    return dataclasses.field(default=default, metadata=meta)


def option_name(f: dataclasses.Field) -> str:
    """The command-line option of a field: its ``name`` or ``--`` + the field's name with dashes."""
    return f.metadata.get("name") or "--" + f.name.replace("_", "-")


def show_value(value: Any) -> str:
    """A value as command-line text: tuples comma-separated, anything else ``str``."""
    return ",".join(map(str, value)) if isinstance(value, tuple) else str(value)


def command_line(words: list[str], settings: Any) -> str:
    """``words`` followed by the options that reproduce ``settings`` (only those differing from defaults),
    each value quoted for a POSIX shell."""
    cls = type(settings)
    default = cls()
    out = list(words)
    for f in dataclasses.fields(cls):
        if "help" not in f.metadata:
            continue
        value = getattr(settings, f.name)
        if value == getattr(default, f.name):
            continue
        meta = f.metadata
        show = meta.get("show") or show_value
        if meta.get("flag"):
            out.append(meta["flag"])
        elif meta.get("repeat"):
            for item in value:
                out += [option_name(f), shlex.quote(show(item))]
        else:
            out += [option_name(f), shlex.quote(show(value))]
    return " ".join(out)


# ------------------------------------------------------------------------------------------- parsers


def names(text: str) -> tuple[str, ...]:
    """ "a,b" -> ("a", "b"); at least one name."""
    out = tuple(n.strip() for n in text.split(",") if n.strip())
    if not out:
        raise ValueError(f"expected a comma-separated list, got {text!r}")
    return out


def integers(text: str) -> tuple[int, ...]:
    """ "1,2" -> (1, 2)."""
    try:
        return tuple(int(n) for n in names(text))
    except ValueError as error:
        raise ValueError(f"expected comma-separated integers, got {text!r}") from error


def float_pairs(text: str) -> tuple[tuple[str, float], ...]:
    """ "a=1,b=0.5" -> (("a", 1.0), ("b", 0.5))."""
    pairs = []
    for item in names(text):
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"expected name=value pairs separated by commas, got {item!r}")
        try:
            pairs.append((key.strip(), float(value.strip())))
        except ValueError as error:
            raise ValueError(f"bad value in {item!r}: {error}") from error
    return tuple(pairs)


def literal_pair(text: str) -> tuple[str, Any]:
    """ "name=value" -> (name, the Python literal value)."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ValueError(f"expected name=value, got {text!r}")
    try:
        return key.strip(), ast.literal_eval(value.strip())
    except (ValueError, SyntaxError) as error:
        raise ValueError(f"value of {key.strip()!r} is not a Python literal: {value!r}") from error
