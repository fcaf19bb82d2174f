"""Names that moved: old import paths keep working, with a ``DeprecationWarning``.

The results-file readers and writers moved from the analysis modules to :mod:`forcespace.store`
(one module per results group; docs/architecture.md). An analysis module sits *below* the store
in the layers, so it cannot import it; its old names are resolved on first use instead
(:pep:`562` module ``__getattr__``), by module path, so the import graph keeps pointing one way::

    # in forcespace/tiling.py
    __getattr__ = moved(__name__, {"write_tiling": "forcespace.store.tiling", ...})

``from forcespace.tiling import write_tiling`` then returns ``forcespace.store.tiling.write_tiling``
and warns once per name. These aliases go with the next schema version.
"""

from __future__ import annotations

import importlib
import warnings

__all__ = ["moved"]


def moved(module: str, names: dict[str, str]):
    """A module ``__getattr__`` resolving each name of ``names`` (old name → new module path,
    optionally ``"path:new_name"``) with a ``DeprecationWarning``; other names raise
    ``AttributeError`` as usual."""

    def __getattr__(name: str):
        target = names.get(name)
        if target is None:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        path, _, new = target.partition(":")
        new = new or name
        warnings.warn(f"{module}.{name} moved to {path}.{new}", DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(path), new)

    return __getattr__
