"""The house rules of docs/architecture.md, checked on the source: the import graph of the package
has no circles, analysis modules never touch files, only ``io`` and ``store`` touch h5py, no module
is long without saying why, and the compiled core's stub declares everything the core exports."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import forcespace
from forcespace import _core

PACKAGE = Path(forcespace.__file__).resolve().parent

#: Modules that compute and never open files (freud's rule): no import of io, store or h5py.
ANALYSIS = (
    "cell",
    "snapshot",
    "forcebox",
    "averages",
    "trajectory",
    "tiling",
    "correlation",
    "fitting",
    "potential",
    "spinodal",
    "verdict",
    "controlled",
    "theory",
    "vertexgas",
    "freeenergy",
    "boltzmann_inversion",
    "rheology",
    "params",
    "errors",
    "lfdem",  # the LF_DEM reader parses foreign text files; its importer is lfdem_import, a driver
    "deprecation",
    "_progress",
)
#: The only modules that may import h5py.
H5PY_OWNERS = ("io", "store")
#: Longest module without a "Length:" paragraph in its docstring saying why.
MAX_LINES = 500


def _modules() -> dict[str, Path]:
    out = {}
    for p in sorted(PACKAGE.rglob("*.py")):
        rel = p.relative_to(PACKAGE).with_suffix("")
        parts = ("forcespace",) + rel.parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(module: str, path: Path, known: set[str]) -> set[str]:
    """Every forcespace module that ``module`` imports (module level and inside functions)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_package = path.name == "__init__.py"
    out = set()
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(module, is_package, node)
            names = [base] + [f"{base}.{a.name}" for a in node.names]
        for n in names:
            # the longest known prefix: a module, or the package whose attribute is imported
            while n and n not in known:
                n = n.rpartition(".")[0]
            if n.startswith("forcespace") and n != module:
                out.add(n)
    return out


def _graph() -> dict[str, set[str]]:
    mods = _modules()
    known = set(mods)
    # A package's __init__ importing its own submodules is containment, not a back-arrow; a
    # submodule importing its package (``from . import x`` resolving to the __init__) is an edge.
    graph = {m: _imports(m, p, known) for m, p in mods.items()}
    for deps in graph.values():
        deps.discard("forcespace")  # the top-level package re-exports; nothing imports upward through it
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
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


def _package_deps(graph, module):
    """Whether a dependency belongs to the package of ``module`` (its own submodules)."""
    return {d for d in graph[module] if not d.startswith(module + ".")}


def test_the_import_graph_of_the_package_has_no_circles():
    graph = _graph()
    assert len(graph) > 40
    assert _cycles(graph) == []


def test_analysis_modules_never_import_the_results_file_layers():
    graph = _graph()
    for name in ANALYSIS:
        for mod in [m for m in graph if m == f"forcespace.{name}" or m.startswith(f"forcespace.{name}.")]:
            bad = {d for d in graph[mod] if d.split(".")[1] in ("io", "store", "pipeline", "plots", "cli", "simulate")}
            assert not bad, f"{mod} imports {sorted(bad)}"


def test_only_io_and_store_import_h5py():
    for mod, path in _modules().items():
        top = mod.split(".")[1] if "." in mod else ""
        tree = ast.parse(path.read_text(encoding="utf-8"))
        uses = any(
            isinstance(n, ast.Import)
            and any(a.name.split(".")[0] == "h5py" for a in n.names)
            or isinstance(n, ast.ImportFrom)
            and (n.module or "").split(".")[0] == "h5py"
            and n.level == 0
            for n in ast.walk(tree)
        )
        if uses:
            assert top in H5PY_OWNERS, f"{mod} imports h5py"


def test_long_modules_say_why_in_their_docstring():
    for mod, path in _modules().items():
        text = path.read_text(encoding="utf-8")
        n = text.count("\n")
        if n > MAX_LINES:
            doc = ast.get_docstring(ast.parse(text)) or ""
            assert "Length:" in doc, f"{mod} has {n} lines and no 'Length:' paragraph in its docstring"


def test_the_stub_declares_every_name_of_the_compiled_core():
    stub = ast.parse((PACKAGE / "_core.pyi").read_text(encoding="utf-8"))
    declared = set()
    for node in stub.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            declared.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            declared.add(node.target.id)
        elif isinstance(node, ast.Assign):
            declared.update(t.id for t in node.targets if isinstance(t, ast.Name))
    exported = {n for n in dir(_core) if not n.startswith("_")}
    assert exported - declared == set()
    for cls in (n for n in exported if isinstance(getattr(_core, n), type)):
        node = next(c for c in stub.body if isinstance(c, ast.ClassDef) and c.name == cls)
        members = {f.name for f in node.body if isinstance(f, ast.FunctionDef)}
        runtime = {m for m in vars(getattr(_core, cls)) if not m.startswith("_")}
        assert runtime - members == set(), cls


@pytest.mark.parametrize(
    "old, new",
    [
        ("forcespace.tiling:write_tiling", "forcespace.store.tiling:write_tiling"),
        ("forcespace.correlation:read_g2", "forcespace.store.g2:read_g2"),
        ("forcespace.fitting:write_fit", "forcespace.store.fit:write_fit"),
        ("forcespace.potential:write_potential", "forcespace.store.potential:write_potential"),
        (
            "forcespace.potential:iterative_boltzmann_inversion",
            "forcespace.boltzmann_inversion:iterative_boltzmann_inversion",
        ),
        ("forcespace.freeenergy:write_theory", "forcespace.store.theory:write_free_energy"),
        ("forcespace.io:write_snapshot", "forcespace.store.snapshot:write_snapshot"),
        ("forcespace.io:describe", "forcespace.store.describe:describe"),
        ("forcespace.lfdem:import_lfdem", "forcespace.lfdem_import:import_lfdem"),
    ],
)
def test_moved_names_still_resolve_with_a_deprecation_warning(old, new):
    import importlib

    om, on = old.split(":")
    nm, nn = new.split(":")
    with pytest.warns(DeprecationWarning, match="moved to"):
        got = getattr(importlib.import_module(om), on)
    assert got is getattr(importlib.import_module(nm), nn)
    with pytest.raises(AttributeError):
        _ = importlib.import_module(om).no_such_name


def _diagram_row(label: str) -> set[str]:
    """The module names in the layer ``label`` of docs/architecture.md's diagram (its rows up to
    the next rule; parenthesised notes dropped, a package's trailing ``/`` too)."""
    import re

    lines = (PACKAGE.parents[1] / "docs" / "architecture.md").read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if label in line and "│" in line)
    names = set()
    for line in lines[start:]:
        if line.strip().startswith(("├", "└")):
            break
        inner = line[line.index("│") + 1 : line.rindex("│")]
        for _ in range(3):  # nested notes, innermost first: "(Γ(μ), A(μ))"
            inner = re.sub(r"\([^()]*\)", " ", inner)
        inner = re.sub(r"\([^)]*$|^[^(]*\)", " ", inner)  # a note that goes on to the next row
        names.update(w.rstrip("/").removesuffix(".py") for w in inner.split())
    return names


def test_the_diagrams_analysis_and_foundation_layers_are_the_layer_tests_list():
    analysis, foundations = _diagram_row("analysis objects"), _diagram_row("foundations")
    assert "lfdem" in analysis
    assert analysis | foundations == set(ANALYSIS) - {"boltzmann_inversion"}, (
        "docs/architecture.md's analysis and foundation layers and ANALYSIS differ"
    )
    # boltzmann_inversion obeys the analysis rule although the diagram draws it a floor higher;
    # the LF_DEM importer writes a results file and is a driver
    assert "boltzmann_inversion" in _diagram_row("drivers of one") and "lfdem_import" in _diagram_row("drivers of one")
    assert "lfdem_import" not in ANALYSIS and "forcespace.store" in _graph()["forcespace.lfdem_import"]
