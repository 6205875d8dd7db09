"""The README's equation-to-module table is the one generated from the modules (equations.py)."""

from __future__ import annotations

import pkgutil
from pathlib import Path

import pytest
import selfdisc_gym.wrappers as wrappers_pkg
from selfdisc_gym.wrappers.equations import BEGIN, END, MODULES, equation_table, module_summary

README = Path(__file__).resolve().parents[2] / "README.md"


def test_every_module_of_the_stack_is_in_the_table_once() -> None:
    found = {m.name for m in pkgutil.iter_modules(wrappers_pkg.__path__)}
    assert sorted(MODULES) == sorted(found)
    assert len(set(MODULES)) == len(MODULES)


def test_each_module_names_its_place_in_the_paper() -> None:
    allowed = ("Eq. ", "Eqs. ", "Section ", "Fig. ", "Beyond the paper")
    for name in MODULES:
        where, what = module_summary(name)
        assert where.startswith(allowed), (name, where)
        assert what and "|" not in what, (name, what)


@pytest.mark.skipif(not README.is_file(), reason="README.md is not beside the tests (installed package)")
def test_readme_table_equals_the_generated_one() -> None:
    text = README.read_text(encoding="utf-8")
    assert text.count(BEGIN) == 1 and text.count(END) == 1
    start = text.index(BEGIN)
    shown = text[start : text.index(END) + len(END)] + "\n"
    assert shown == equation_table()
