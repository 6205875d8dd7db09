"""The package's imports point down (docs/ARCHITECTURE.md, "Layers and dependencies").

The graph is built from the sources with ``ast``: every ``import`` and ``from ... import`` of one of the
package's own modules, at module level or inside a function (a function-level import hides a cycle from
the interpreter, not from this test), relative imports resolved. A module importing a submodule's name
(``from selfdisc_gym.agents import checks``) depends on that submodule. The parent package that Python
imports first is not an edge (it is not an import the module asked for).
"""

from __future__ import annotations

import ast
import importlib.util
from collections.abc import Iterable
from pathlib import Path

#: The package's source folders (pyproject.toml maps three folders into one namespace).
ROOTS = {"selfdisc_gym": False, "selfdisc_gym.wrappers": True, "selfdisc_gym.agents": True}  # name -> recursive

#: Edges allowed to point up, each with its reason. ``wrappers/jit.py``'s ``warm_up`` compiles every kernel
#: by running the whole stack once (``make test`` calls it before the suite); the import sits inside the
#: function, so importing ``jit`` never imports the stack.
ALLOWED_UP = {("selfdisc_gym.wrappers.jit", "selfdisc_gym.wrappers.perception")}


def _modules() -> dict[str, Path]:
    found: dict[str, Path] = {}
    for package, recursive in ROOTS.items():
        spec = importlib.util.find_spec(package)
        assert spec is not None and spec.submodule_search_locations, package
        root = Path(next(iter(spec.submodule_search_locations)))
        for path in sorted(root.rglob("*.py") if recursive else root.glob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join([package, *parts])] = path
    return found


def _imported(name: str, path: Path, known: Iterable[str]) -> dict[str, bool]:
    """The package's modules that ``name`` imports -> whether only inside functions."""
    known = set(known)
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    top_level = {id(node) for node in tree.body}
    top_level |= {
        id(n)
        for node in tree.body
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
        for n in ast.walk(node)
    }
    out: dict[str, bool] = {}
    for node in ast.walk(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(here[: len(here) - node.level + 1] + ([node.module] if node.module else []))
            targets = [base] + [f"{base}.{alias.name}" for alias in node.names]
        for target in targets:
            while target and target not in known:
                target = target.rpartition(".")[0]
            if target and target != name:
                out[target] = out.get(target, True) and id(node) not in top_level
    return out


MODULES = _modules()
GRAPH = {name: _imported(name, path, MODULES) for name, path in MODULES.items()}


def _reach(start: str, edges: dict[str, set[str]]) -> set[str]:
    seen: set[str] = set()
    todo = [start]
    while todo:
        for nxt in edges[todo.pop()] - seen:
            seen.add(nxt)
            todo.append(nxt)
    return seen


def _edges() -> dict[str, set[str]]:
    return {a: {b for b in targets if (a, b) not in ALLOWED_UP} for a, targets in GRAPH.items()}


def test_the_graph_is_the_package() -> None:
    for name in ("selfdisc_gym.specs", "selfdisc_gym.scenes", "selfdisc_gym.wrappers.wrapper",
                 "selfdisc_gym.agents.evaluation.evaluate", "selfdisc_gym.agents.training.train"):  # fmt: skip
        assert name in MODULES, name
    assert "selfdisc_gym.specs" in GRAPH["selfdisc_gym.scenes"]
    assert "selfdisc_gym.agents.evaluation.eval_env" in GRAPH["selfdisc_gym.agents.evaluation.parallel"]


def test_there_is_no_import_cycle() -> None:
    edges = _edges()
    cycles = sorted(a for a in edges if a in _reach(a, edges))
    assert not cycles, f"modules on an import cycle: {cycles}"


def test_the_allowed_upward_edges_are_function_level_and_still_there() -> None:
    for a, b in sorted(ALLOWED_UP):
        assert GRAPH[a].get(b) is True, (a, b, "gone, or imported at module level: update ALLOWED_UP")


def test_the_cycle_check_finds_a_cycle() -> None:
    edges = _edges()
    edges["selfdisc_gym.specs"] = edges["selfdisc_gym.specs"] | {"selfdisc_gym.scenes"}
    assert "selfdisc_gym.specs" in _reach("selfdisc_gym.specs", edges)


def _below(prefix: str) -> set[str]:
    edges = _edges()
    return set().union(*(_reach(m, edges) for m in MODULES if m == prefix or m.startswith(prefix + ".")))


def _inside(names: set[str], *prefixes: str) -> list[str]:
    return sorted(n for n in names if any(n == p or n.startswith(p + ".") for p in prefixes))


def test_evaluation_imports_nothing_of_training_or_pictures() -> None:
    reached = _below("selfdisc_gym.agents.evaluation")
    assert not _inside(reached, "selfdisc_gym.agents.training", "selfdisc_gym.agents.pictures")


def test_the_environment_imports_neither_the_wrappers_nor_the_agents() -> None:
    env = [m for m in MODULES if m.count(".") == 1 and m not in ROOTS and m != "selfdisc_gym.__main__"]
    edges = _edges()
    reached = set().union(*(_reach(m, edges) for m in env))
    assert not _inside(reached, "selfdisc_gym.wrappers", "selfdisc_gym.agents")


def test_the_wrappers_import_neither_the_environment_nor_the_agents() -> None:
    reached = _below("selfdisc_gym.wrappers")
    assert not [n for n in reached if not n.startswith("selfdisc_gym.wrappers")]


def test_the_scene_vocabulary_imports_nothing_of_the_catalogue() -> None:
    reached = _reach("selfdisc_gym.specs", _edges())
    catalogue = ("scenes", "procedural", "scene_checks", "objects", "scene_files")
    assert not _inside(reached, *(f"selfdisc_gym.{m}" for m in catalogue))
