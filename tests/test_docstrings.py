"""The API reference is complete: every public name of ``forcespace`` and of the submodules the
site documents (docs/api.md) has a docstring, and every parameter of a public function or class
is named in its docstring (numpydoc's "Parameters" section, or the prose around it).

Public: the names in a module's ``__all__``. Functions: their own docstring. Classes: their own
docstring (a dataclass's generated ``Name(field, ...)`` line does not count); the parameters of
the constructor may be named in the class's docstring or in ``__init__``'s; the public methods and
properties defined in the class need a docstring too (their parameters named the same way); a
dataclass's fields are named in its docstring or carry a ``#:`` comment (autodoc shows both).
Constants (numbers, tuples, dicts): a ``#:`` comment above the assignment or a string below it,
the two forms Sphinx's autodoc reads. Submodules in an ``__all__``: a module docstring.

A parameter counts as named when it appears as a word in the docstring (``phi``, ``*args``);
``self``, ``cls`` and the bare ``*`` do not need one.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import importlib
import inspect
import re
import types
from pathlib import Path

import pytest

import forcespace

PACKAGE = Path(forcespace.__file__).resolve().parent

#: The modules whose ``__all__`` the API reference lists (docs/api.md's autosummary tables).
DOCUMENTED = (
    "forcespace",
    "forcespace.reference",
    "forcespace.simulate",
    "forcespace.run",
    "forcespace.trajectory",
    "forcespace.params",
    "forcespace.protocols",
    "forcespace.lfdem",
    "forcespace.lfdem_import",
    "forcespace.cell",
    "forcespace.snapshot",
    "forcespace.tiling",
    "forcespace.correlation",
    "forcespace.fitting",
    "forcespace.potential",
    "forcespace.forcebox",
    "forcespace.vertexgas",
    "forcespace.freeenergy",
    "forcespace.controlled",
    "forcespace.theory",
    "forcespace.spinodal",
    "forcespace.verdict",
    "forcespace.averages",
    "forcespace.rheology",
    "forcespace.store",
    "forcespace.io",
    "forcespace.config",
    "forcespace.pipeline",
    "forcespace.errors",
)


def _own_doc(obj) -> str:
    """The docstring ``obj`` defines itself (not inherited, not a dataclass's generated one)."""
    if isinstance(obj, type):
        doc = obj.__dict__.get("__doc__") or ""
        if dataclasses.is_dataclass(obj) and re.fullmatch(rf"{re.escape(obj.__name__)}\(.*\)", doc.strip(), re.S):
            return ""
        return doc
    return getattr(obj, "__doc__", None) or ""


def _named(param: str, doc: str) -> bool:
    return re.search(rf"(?<![\w.]){re.escape(param)}(?!\w)", doc) is not None


def _undocumented_params(func, doc: str) -> list[str]:
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):  # a compiled callable without a text signature
        return []
    missing = []
    for p in sig.parameters.values():
        if p.name in ("self", "cls") or p.name.startswith("_"):
            continue
        if not _named(p.name, doc):
            missing.append(p.name)
    return missing


def _documented_assignments(body: list, lines: list[str], prefix: str = "") -> set[str]:
    """The names assigned in ``body`` with a ``#:`` comment above or a string below (autodoc's
    attribute documentation), each as ``prefix + name``."""
    out = set()
    for i, node in enumerate(body):
        if isinstance(node, ast.Assign):
            targets = [t.id for t in node.targets if isinstance(t, ast.Name)]
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            targets = [node.target.id]
        else:
            continue
        above = lines[node.lineno - 2].strip() if node.lineno >= 2 else ""
        below = body[i + 1] if i + 1 < len(body) else None
        string_below = (
            isinstance(below, ast.Expr) and isinstance(below.value, ast.Constant) and isinstance(below.value.value, str)
        )
        if above.startswith("#:") or string_below:
            out.update(prefix + t for t in targets)
    return out


@functools.cache
def _attribute_docs() -> frozenset[str]:
    """Every module-level name of the package, and every ``Class.field``, that carries a ``#:``
    comment or a docstring below it."""
    out = set()
    for path in PACKAGE.rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        lines = text.splitlines()
        tree = ast.parse(text)
        out |= _documented_assignments(tree.body, lines)
        for node in tree.body:
            if isinstance(node, ast.ClassDef):
                out |= _documented_assignments(node.body, lines, prefix=f"{node.name}.")
    return frozenset(out)


def _problems(modname: str) -> list[str]:
    mod = importlib.import_module(modname)
    out = []
    if not (mod.__doc__ or "").strip():
        out.append(f"{modname}: no module docstring")
    names = getattr(mod, "__all__", None)
    if names is None:
        return out + [f"{modname}: no __all__"]
    for name in names:
        where = f"{modname}.{name}"
        if name == "__version__":
            continue
        obj = getattr(mod, name)
        if isinstance(obj, types.ModuleType):
            if not (obj.__doc__ or "").strip():
                out.append(f"{where}: no module docstring")
        elif isinstance(obj, type):
            out.extend(_class_problems(where, obj))
        elif callable(obj):
            doc = _own_doc(obj)
            if not doc.strip():
                out.append(f"{where}: no docstring")
            else:
                out.extend(f"{where}: parameter {p!r} not in the docstring" for p in _undocumented_params(obj, doc))
        elif name not in _attribute_docs():
            out.append(f"{where}: constant without a '#:' comment or a docstring below it")
    return out


def _class_problems(where: str, cls: type) -> list[str]:
    doc = _own_doc(cls)
    if not doc.strip():
        return [f"{where}: no docstring"]
    out = []
    if issubclass(cls, BaseException):
        return out
    init = cls.__dict__.get("__init__")
    if dataclasses.is_dataclass(cls):
        fields = [f.name for f in dataclasses.fields(cls) if f.init and not f.name.startswith("_")]
        commented = _attribute_docs()
        out.extend(
            f"{where}: field {f!r} neither in the docstring nor with a '#:' comment"
            for f in fields
            if not _named(f, doc) and f"{cls.__name__}.{f}" not in commented
        )
    elif inspect.isfunction(init):
        both = doc + (init.__doc__ or "")
        out.extend(f"{where}: parameter {p!r} not in the docstring" for p in _undocumented_params(init, both))
    for attr, member in cls.__dict__.items():
        if attr.startswith("_"):
            continue
        func = member.__func__ if isinstance(member, (staticmethod, classmethod)) else member
        if isinstance(func, property):
            if not (func.__doc__ or "").strip():
                out.append(f"{where}.{attr}: property without a docstring")
        elif inspect.isfunction(func):
            mdoc = func.__doc__ or ""
            if not mdoc.strip():
                out.append(f"{where}.{attr}: no docstring")
            else:
                out.extend(
                    f"{where}.{attr}: parameter {p!r} not in the docstring" for p in _undocumented_params(func, mdoc)
                )
    return out


#: The gaps found when this test was written (docstrings of submodule names that do not yet name
#: every parameter or field), one per line. A ratchet: a gap not listed fails, and so does a listed
#: gap that has been fixed (delete its line). ``forcespace.__all__`` itself has none.
KNOWN_GAPS_FILE = Path(__file__).with_name("docstring_gaps.txt")


def _known_gaps() -> set[str]:
    lines = KNOWN_GAPS_FILE.read_text(encoding="utf-8").splitlines()
    return {line for line in lines if line.strip() and not line.startswith("#")}


@pytest.mark.parametrize("modname", DOCUMENTED)
def test_public_names_documented(modname):
    problems = _problems(modname)
    known = set() if modname == "forcespace" else _known_gaps()
    new = [p for p in problems if p not in known]
    assert not new, f"{len(new)} undocumented in {modname}:\n" + "\n".join(new)


def test_known_gaps_are_still_gaps():
    """A gap fixed is deleted from tests/docstring_gaps.txt (so the list only shrinks)."""
    found = {p for m in DOCUMENTED for p in _problems(m)}
    stale = sorted(_known_gaps() - found)
    assert not stale, f"fixed: delete these lines from {KNOWN_GAPS_FILE.name}:\n" + "\n".join(stale)


def test_documented_modules_are_in_the_api_reference():
    """docs/api.md lists each documented module (so a module added here shows on the site)."""
    api = (PACKAGE.parents[1] / "docs" / "api.md").read_text(encoding="utf-8")
    missing = [m for m in DOCUMENTED if m != "forcespace" and m not in api]
    assert not missing, f"not in docs/api.md: {missing}"


def test_citation_version_is_the_package_version():
    """The version lives in Cargo.toml's workspace (maturin stamps the package); CITATION.cff
    repeats it and must agree."""
    cff = (PACKAGE.parents[1] / "CITATION.cff").read_text(encoding="utf-8")
    found = re.search(r"^version:\s*(\S+)", cff, re.M)
    assert found and found.group(1) == forcespace.__version__, (found and found.group(1), forcespace.__version__)
