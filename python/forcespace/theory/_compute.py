"""The base of the theory's compute objects (freud's style): ``compute`` stores its results in
``_results``; a result read before ``compute`` has run raises ``AttributeError`` saying so."""

from __future__ import annotations

__all__: list[str] = []


class Compute:
    """Base of the compute objects: ``_results`` holds what ``compute`` found; reading a result
    before ``compute`` raises ``AttributeError`` saying so."""

    _results: dict | None = None

    def _get(self, name: str):
        if self._results is None:
            raise AttributeError(f"{type(self).__name__}.{name}: call compute() first")
        return self._results[name]


def result(name: str, doc: str) -> property:
    """A read-only property returning the result ``name`` (``AttributeError`` before
    ``compute``), documented by ``doc``."""
    return property(lambda self: self._get(name), doc=doc)
