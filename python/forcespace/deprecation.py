"""Names that moved: old import paths keep working, with a ``DeprecationWarning``.

The results-file readers and writers moved from the analysis modules to :mod:`forcespace.store`
(one module per results group; docs/architecture.md). An analysis module sits *below* the store
in the layers, so it cannot import it; its old names are resolved on first use instead
(:pep:`562` module ``__getattr__``), by module path, so the import graph keeps pointing one way::

    # in forcespace/tiling.py
    __getattr__ = moved(__name__, {"write_tiling": "forcespace.store.tiling", ...})

``from forcespace.tiling import write_tiling`` then returns ``forcespace.store.tiling.write_tiling``
and warns once per name. These aliases go with the next schema version.

Names that were renamed (issue 33, "the public face") keep their old spelling for one release:
:func:`alias` makes a deprecated second name for a function, :func:`moved` with a target in the
module itself one for a class (``moved(__name__, {"Eq18Fit": f"{__name__}:G2PeakFit"})``: the
old name is the class itself, so ``isinstance`` still works), :func:`renamed_keyword` accepts a
keyword's old name (``sigma`` of the vertex-gas box, now ``sigma_box``) with a warning;
:class:`DictAccess` lets a frozen dataclass that replaced a returned dict answer ``r["key"]``
for one release, with a warning.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import warnings

__all__ = ["moved", "alias", "renamed_keyword", "DictAccess"]


def moved(module: str, names: dict[str, str]):
    """A module ``__getattr__`` resolving each name of ``names`` (old name → new module path,
    optionally ``"path:new_name"``) with a ``DeprecationWarning``; other names raise
    ``AttributeError`` as usual. The warning says ``"<module>.<old> moved to <path>.<new>"``, or,
    when ``path`` is ``module`` itself (a rename in place), ``"<module>.<old> is deprecated, use
    <module>.<new>"``."""

    def __getattr__(name: str):
        target = names.get(name)
        if target is None:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        path, _, new = target.partition(":")
        new = new or name
        how = "is deprecated, use" if path == module else "moved to"
        warnings.warn(f"{module}.{name} {how} {path}.{new}", DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(path), new)

    return __getattr__


def alias(func, old: str, new: str | None = None):
    """A deprecated second name ``old`` for ``func``: calling it warns (``DeprecationWarning``
    naming ``new``, by default ``func``'s module and name) and returns ``func``'s result.
    ``func`` is any callable; ``old`` the name the alias had; ``new`` the name to use instead."""
    new = new or f"{func.__module__}.{func.__name__}"

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        warnings.warn(f"{old} is deprecated, use {new}", DeprecationWarning, stacklevel=2)
        return func(*args, **kwargs)

    wrapper.__name__ = wrapper.__qualname__ = old
    wrapper.__doc__ = f"Deprecated alias of :func:`{new}` (one release)."
    return wrapper


def renamed_keyword(old: str, new: str):
    """A decorator: the function accepts its keyword ``new`` under its old name ``old`` too,
    with a ``DeprecationWarning``; giving both raises ``TypeError``. ``old``, ``new``: the
    keyword's old and new names."""

    def decorate(func):
        name = func.__qualname__.removesuffix(".__init__")  # a class: its name

        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            if old in kwargs:
                if new in kwargs:
                    raise TypeError(f"{name}() got both {new!r} and its deprecated name {old!r}")
                warnings.warn(f"{name}({old}=...) is deprecated, use {new}=...", DeprecationWarning, stacklevel=2)
                kwargs[new] = kwargs.pop(old)
            return func(*args, **kwargs)

        return wrapper

    return decorate


class DictAccess:
    """A mixin for a frozen dataclass that replaced a returned dict: ``r["key"]``, ``r.get(key,
    default)``, ``key in r`` and ``r.keys()`` read the fields whose value is not None (a field
    that is None was a key the dict did not have), each with a ``DeprecationWarning``;
    :meth:`as_dict` gives that dict without a warning."""

    def as_dict(self) -> dict:
        """The fields that are not None, in field order (the dict the function used to return)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if getattr(self, f.name) is not None}

    def _warn(self):
        name = type(self).__name__
        warnings.warn(f"{name}: dict access is deprecated, use its attributes", DeprecationWarning, stacklevel=3)

    def __getitem__(self, key):
        self._warn()
        return self.as_dict()[key]

    def get(self, key, default=None):
        """``as_dict().get(key, default)``, with a ``DeprecationWarning``."""
        self._warn()
        return self.as_dict().get(key, default)

    def __contains__(self, key):
        self._warn()
        return key in self.as_dict()

    def keys(self):
        """``as_dict().keys()``, with a ``DeprecationWarning``."""
        self._warn()
        return self.as_dict().keys()
