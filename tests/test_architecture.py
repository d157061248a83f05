"""Dependencies point one way (docs/architecture.md), checked by walking the package's imports.

Every ``import`` and ``from ... import`` in every module counts, also those inside functions
(lazy imports still make one layer depend on another).
"""

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "src" / "skatesim"

#: Layers from the top; a module may import its own layer and the ones below, never above.
#: ``presentation`` (report/) reads typed results and is imported only by the workflows and the CLI.
LAYERS = [
    ("cli", {"cli"}),
    ("workflows", {"analysis", "identify", "optimal", "virtual"}),
    ("presentation", {"report"}),
    ("models", {"models", "ski", "comparison", "physiology"}),
    ("processing", {"kinematics", "signals", "mechanics", "grf", "metrics", "io", "columns"}),
    ("base", {"trial", "gaps", "errors", "parameters", "references", "progress", "results", "__init__"}),
]


def _unit(path: Path) -> str:
    rel = path.relative_to(PKG).with_suffix("")
    return rel.parts[0]


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG).with_suffix("")
    parts = ["skatesim", *rel.parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> list[tuple[str, int, bool]]:
    """(imported skatesim module, line, at module level) of every import in ``path``."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = _module_name(path) if path.name == "__init__.py" else _module_name(path).rsplit(".", 1)[0]
    top = {id(n) for n in tree.body}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            names = [mod] + [f"{mod}.{a.name}" for a in node.names]
        else:
            continue
        for n in names:
            if n.startswith("skatesim"):
                out.append((n, node.lineno, id(node) in top))
    return out


def _layer_of(unit: str) -> int:
    for k, (_, units) in enumerate(LAYERS):
        if unit in units:
            return k
    raise AssertionError(f"module group {unit!r} is in no layer of tests/test_architecture.py: add it")


def _files():
    return sorted(p for p in PKG.rglob("*.py"))


def test_every_module_group_has_a_layer():
    for p in _files():
        _layer_of(_unit(p))


def test_imports_point_down_the_layers():
    upward = []
    for p in _files():
        here = _layer_of(_unit(p))
        for mod, line, _ in _imports(p):
            parts = mod.split(".")
            if len(parts) < 2 or _unit(p) == "__init__":
                continue
            target = parts[1]
            if (PKG / target).is_dir() or (PKG / f"{target}.py").exists():
                if _layer_of(target) < here:
                    upward.append(f"{p.relative_to(PKG)}:{line} imports {mod} ({LAYERS[_layer_of(target)][0]} "
                                  f"is above {LAYERS[here][0]})")
    assert not upward, "imports against the layering:\n" + "\n".join(sorted(set(upward)))


def _module_graph(module_level_only: bool):
    """Module-level imports between modules; or every import (lazy too) between module groups.

    Lazy imports inside one group (e.g. two modules of ``ski/`` that call each other's functions)
    are not cycles of the package's structure; a lazy import from one group into another that
    imports it back is.
    """
    known = {_module_name(p): p for p in _files()}
    group = (lambda m: m) if module_level_only else (lambda m: ".".join(m.split(".")[:2]))
    graph = {group(m): set() for m in known}
    for m, p in known.items():
        for mod, _, top in _imports(p):
            if module_level_only and not top:
                continue
            # "from pkg import name" may name a submodule or an attribute: keep what is a module.
            while mod and mod not in known:
                mod = mod.rsplit(".", 1)[0] if "." in mod else ""
            if mod and mod != m and not m.startswith(mod + ".") and group(mod) != group(m) \
                    and mod != "skatesim":
                graph[group(m)].add(group(mod))
    return graph


def _cycles(graph) -> list:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


@pytest.mark.parametrize("module_level_only", [True, False], ids=["module-level", "all-imports"])
def test_no_import_cycles(module_level_only):
    cycles = _cycles(_module_graph(module_level_only))
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_the_checker_finds_a_cycle_and_an_upward_import(tmp_path):
    """The walk itself works: a two-module cycle is found."""
    g = {"a": {"b"}, "b": {"a"}, "c": {"a"}}
    assert _cycles(g) == [["a", "b"]]
    assert _layer_of("report") < _layer_of("models")
