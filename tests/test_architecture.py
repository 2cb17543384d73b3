"""docs/architecture.md is a map of the code: every source path it names exists, every package of src/tetherflow
is on it, and CONTRIBUTING.md points to it (issue 20 item 6)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAP = ROOT / "docs" / "architecture.md"


def _named_paths() -> list[str]:
    return sorted(set(re.findall(r"`(src/tetherflow/[A-Za-z0-9_./]*)`", MAP.read_text(encoding="utf-8"))))


def test_every_path_the_map_names_exists():
    paths = _named_paths()
    assert len(paths) > 40, paths  # the map names the files, not only the packages
    missing = [p for p in paths if not (ROOT / p).exists()]
    assert not missing, f"docs/architecture.md names files that do not exist: {missing}"


def test_every_package_and_top_level_module_is_on_the_map():
    named = _named_paths()
    pkg = ROOT / "src" / "tetherflow"
    places = [p for p in sorted(pkg.iterdir()) if (p.is_dir() and (p / "__init__.py").exists())
              or (p.suffix == ".py" and p.name not in ("__init__.py", "_version.py"))]
    absent = [p.name for p in places
              if not any(n.rstrip("/") == f"src/tetherflow/{p.name}" or n.startswith(f"src/tetherflow/{p.name}/")
                         for n in named)]
    assert not absent, f"docs/architecture.md does not place: {absent}"


def test_contributing_points_to_the_map():
    assert "docs/architecture.md" in (ROOT / "CONTRIBUTING.md").read_text(encoding="utf-8")


def _import_graph() -> dict[str, set[str]]:
    """Module -> the tetherflow modules it imports, counting imports inside functions (read with ast: nothing is
    imported)."""
    import ast

    src = ROOT / "src"
    mods = {}
    for p in (src / "tetherflow").rglob("*.py"):
        parts = list(p.relative_to(src).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        mods[".".join(parts[:-1] if is_pkg else parts)] = (p, is_pkg)
    graph = {}
    for m, (p, is_pkg) in mods.items():
        out = set()
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                base = m.split(".") if is_pkg else m.split(".")[:-1]
                if node.level:
                    base = base[: len(base) - (node.level - 1)]
                    name = ".".join(base + ([node.module] if node.module else []))
                else:
                    name = node.module or ""
                for a in node.names:
                    out.add(f"{name}.{a.name}" if f"{name}.{a.name}" in mods else name)
            elif isinstance(node, ast.Import):
                out.update(a.name for a in node.names)
        graph[m] = {o for o in out if o in mods and o != m}
    return graph


def _circles(graph) -> list[set[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(comp)

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_import_circles_do_not_grow():
    """Issue 20 wants none; eight remain, of 38 modules (docs/architecture.md, 'What is not yet as it should be'):
    the scenario reader's seam to adhesion/ (item 5) split main's large circle (three circles, 42 modules) into
    the ones it hid. This test keeps them from growing and keeps the ones already opened open: the sweep package,
    the bond kernels and the many-bond file reader are in none, and no circle joins the scenario reader to
    adhesion/."""
    circles = _circles(_import_graph())
    assert len(circles) <= 8, [sorted(c) for c in circles]
    assert sum(map(len, circles)) <= 38, [sorted(c) for c in circles]
    in_circles = set().union(*circles) if circles else set()
    assert "tetherflow.adhesion.file" not in in_circles, sorted(in_circles)
    for c in circles:
        reader = {m for m in c if m.startswith(("tetherflow.files", "tetherflow.scenario_file", "tetherflow.toml"))}
        assert not (reader and any(m.startswith("tetherflow.adhesion") for m in c)), sorted(c)
    assert not {m for m in in_circles if m.startswith("tetherflow.sweep")}, sorted(in_circles)
    assert "tetherflow.bonds.kernels" not in in_circles and "tetherflow.columns" not in in_circles
