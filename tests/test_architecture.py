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


def _modules() -> dict:
    """Module name -> (its file, whether it is a package's __init__), for every module of src/tetherflow."""
    src = ROOT / "src"
    mods = {}
    for p in (src / "tetherflow").rglob("*.py"):
        parts = list(p.relative_to(src).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        mods[".".join(parts[:-1] if is_pkg else parts)] = (p, is_pkg)
    return mods


def _import_graph() -> dict[str, set[str]]:
    """Module -> the tetherflow modules it imports, counting imports inside functions (read with ast: nothing is
    imported)."""
    import ast

    mods = _modules()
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


#: how many import circles remain (function-level imports counted); issue 20 wants 0.
MAX_CIRCLES = 1


def test_import_circles_do_not_grow():
    """Issue 20 wants none. This test keeps the circles that remain (docs/architecture.md, 'What is not yet as it
    should be') from growing and keeps the ones already opened open: the sweep, inference and command-line packages,
    the data-set figures, the bond kernels and the many-bond file reader are in none, and no circle joins the
    scenario reader to adhesion/."""
    circles = _circles(_import_graph())
    assert len(circles) <= MAX_CIRCLES, [sorted(c) for c in circles]
    in_circles = set().union(*circles) if circles else set()
    opened = ("tetherflow.sweep", "tetherflow.inference", "tetherflow.cli")
    assert not {m for m in in_circles if m.startswith(opened)}, sorted(in_circles)
    assert not in_circles & {"tetherflow.datasets.figures", "tetherflow.datasets.refit"}, sorted(in_circles)
    assert "tetherflow.adhesion.file" not in in_circles, sorted(in_circles)
    for c in circles:
        reader = {m for m in c if m.startswith(("tetherflow.files", "tetherflow.scenario_file", "tetherflow.toml"))}
        assert not (reader and any(m.startswith("tetherflow.adhesion") for m in c)), sorted(c)
    assert "tetherflow.bonds.kernels" not in in_circles and "tetherflow.columns" not in in_circles


def _private_imports() -> list[str]:
    """``from <module of another package> import _name``: a private name taken across packages (read with ast;
    a private module such as ``tetherflow._io`` is shared by design and does not count, its names do)."""
    import ast

    mods = _modules()

    def package(m):
        return m if mods[m][1] else m.rsplit(".", 1)[0]

    out = []
    for m, (p, is_pkg) in mods.items():
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.ImportFrom):
                continue
            base = m.split(".") if is_pkg else m.split(".")[:-1]
            name = (".".join(base[: len(base) - (node.level - 1)] + ([node.module] if node.module else []))
                    if node.level else node.module or "")
            if name not in mods:
                continue
            for a in node.names:
                private = a.name.startswith("_") and not a.name.startswith("__")
                if private and f"{name}.{a.name}" not in mods and package(name) != package(m):
                    out.append(f"{m} <- {name}.{a.name}")
    return sorted(out)


def test_no_private_names_imported_across_packages():
    """Issue 20: no private names imported across packages (a private module such as ``tetherflow._io`` is shared
    by design; its underscored names are not)."""
    assert _private_imports() == []


#: The floors of docs/architecture.md, as module-name prefixes (the longest matching prefix wins; package faces
#: ``__init__`` are the package's floor).
FLOORS = {
    "constants": 1, "_codes": 1, "validation": 1, "_jit": 1, "_cache": 1, "_steprule": 1, "columns": 1, "_util": 1,
    "_version": 1, "_rng": 1, "units": 2, "_io": 2, "_progress": 2, "hydro": 3, "bonds": 3, "tethers": 3, "scenario": 4,
    "presets": 4, "channel": 4, "flows": 4, "engine": 5, "adhesion": 5, "brownian": 5, "result": 6, "run": 6,
    "adhesion.result": 6, "scenario_file": 7, "adhesion.file": 7, "sweep.file": 7, "inference.fitfile": 7,
    "inference.quantities": 7, "analysis": 8, "sweep": 8, "inference": 8, "tracks": 8, "datasets": 8,
    "reproduce": 8, "plotting": 8, "adhesion.plotting": 8, "cli": 9,
}


def _floor(module: str):
    rel = module[len("tetherflow."):]
    hits = [p for p in FLOORS if rel == p or rel.startswith(p + ".")]
    return FLOORS[max(hits, key=len)] if hits else None


def test_upward_arrows_do_not_grow():
    """Issue 20 wants no module importing one on a higher floor (function-level imports counted). These remain
    (docs/architecture.md, 'What is not yet as it should be'); none may be added."""
    graph = _import_graph()
    up = {f"{m} -> {t}" for m, ts in graph.items() for t in ts
          if _floor(m) is not None and _floor(t) is not None and _floor(t) > _floor(m)}
    remaining = {
        "tetherflow.adhesion -> tetherflow.adhesion.file", "tetherflow.adhesion -> tetherflow.adhesion.plotting",
        "tetherflow.adhesion -> tetherflow.adhesion.result", "tetherflow.adhesion.engine -> tetherflow.adhesion.result",
        "tetherflow.bonds.presets -> tetherflow.datasets.fitted", "tetherflow.engine.driver -> tetherflow.result",
        "tetherflow.engine.validity -> tetherflow.result",
        "tetherflow.inference.fitfile -> tetherflow.inference._engine",
        "tetherflow.run -> tetherflow.datasets.fitted", "tetherflow.run -> tetherflow.scenario_file",
        "tetherflow.sweep.file -> tetherflow.sweep.axes",
    }
    assert up <= remaining, sorted(up - remaining)
