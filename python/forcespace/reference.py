"""The reference studies shipped with the package: N = 500 steady states over a (φ, σ) grid, with
their time series and steady-state snapshots (docs/reference-study.md), and the N = 2000 study of
the DST region (``reference_study("n2000")``, docs/study-n2000.md).

    import forcespace as fs
    ref = fs.reference_study()
    ref.points                      # [(φ, σ), ...]
    ref.summary(0.76, 10.0)         # η_r, μ, P, N1, Z, ... with block-averaging errors
    ref.timeseries(0.76, 10.0)      # the series every 0.05 strain (column → array)
    ref.snapshots(0.76, 10.0)       # forcespace.Snapshot list (strain ≥ the transient)
    ref.table()                     # one dict per point: the summary with φ and σ

The file is a results file in the package's layout (``forcespace.store``), so every stage of the
pipeline can start from it: ``[input] file = "reference"`` in a configuration (the ``quick``
preset does). Units as everywhere: stresses in σ0, rates in F0/(6πη0a²), viscosities in η0.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from . import io, store
from .errors import ParameterError
from .snapshot import Snapshot

__all__ = ["reference_study", "reference_study_path", "ReferenceStudy", "REFERENCE_FILE", "STUDIES"]

#: The studies shipped inside ``forcespace/data``, by name: ``"n500"`` the N = 500 reference
#: study (the default; docs/reference-study.md), ``"n2000"`` the N = 2000 study of the DST region
#: (docs/study-n2000.md; the points that have landed, ≤ 4 snapshots each).
STUDIES = {"n500": "reference-n500.h5", "n2000": "reference-n2000.h5"}

#: File name of the default shipped study (N = 500) inside ``forcespace/data``.
REFERENCE_FILE = STUDIES["n500"]

_ASSEMBLE = {
    "n500": "`python studies/reference_study.py assemble --max-snapshots 10` (docs/reference-study.md)",
    "n2000": "`python studies/reference_study.py --preset reference-n2000 assemble` (docs/study-n2000.md)",
}


def reference_study_path(name: str = "n500") -> Path:
    """Path of a shipped study file: ``name`` one of :data:`STUDIES` (``"n500"``:
    ``forcespace/data/reference-n500.h5``; ``"n2000"``: ``forcespace/data/reference-n2000.h5``).
    Raises ``FileNotFoundError`` saying how to assemble it where this copy has none."""
    if name not in STUDIES:
        raise ParameterError(f"study name {name!r}: expected one of {', '.join(map(repr, STUDIES))} (or a file's path)")
    p = Path(str(resources.files("forcespace") / "data" / STUDIES[name]))
    if not p.exists():
        raise FileNotFoundError(
            f"{p}: the {name} study is not installed with this copy of forcespace "
            f"(in a source checkout, assemble it from its points: {_ASSEMBLE[name]})"
        )
    return p


@dataclass(frozen=True)
class ReferenceStudy:
    """Read access to the study file at ``path`` (a results file in the package's layout; by
    default the shipped one, :func:`reference_study`). Every method opens the file for the call
    (no handle is kept open). A point is named by its area fraction ``phi`` and its imposed shear
    stress ``sigma`` (σ0), matched to the stored values within :attr:`MATCH_RTOL` (relative); a
    pair that is not a point raises a :class:`~forcespace.errors.ParameterError` listing the points."""

    path: Path

    @property
    def info(self) -> dict:
        """The study's grid, seed, simulation settings and the command that regenerates it."""
        with io.open_results(self.path, "r") as f:
            return store.reference.study_info(f)

    @property
    def points(self) -> list[tuple[float, float]]:
        """The (φ, σ) points, sorted."""
        with io.open_results(self.path, "r") as f:
            return sorted(io.list_points(f))

    #: Relative tolerance of :meth:`_point`'s match of (φ, σ): a float32 φ = 0.76 is
    #: 0.7599999904632568, 1.3e-8 away; neighbouring points of the grid are ≥ 1e-3 apart.
    MATCH_RTOL = 1e-6

    def _point(self, f, phi: float, sigma: float):
        """The point group whose stored (φ, σ) equal ``phi``, ``sigma`` within
        :attr:`MATCH_RTOL` (relative; any real number type: a numpy float32 too); a
        :class:`~forcespace.errors.ParameterError` listing the points otherwise."""
        try:
            p, s = float(phi), float(sigma)
        except (TypeError, ValueError):
            raise ParameterError(f"phi and sigma must be numbers, got {phi!r}, {sigma!r}") from None
        points = sorted(io.list_points(f))
        tol = self.MATCH_RTOL
        for q, t in points:
            if abs(q - p) <= tol * abs(q) and abs(t - s) <= tol * abs(t):
                return io.point_group(f, q, t)
        have = ", ".join(f"({q:g}, {t:g})" for q, t in points)
        raise ParameterError(
            f"phi = {p:g}, sigma = {s:g} sigma0 is not a point of the reference study {self.path.name} "
            f"(no point within a relative {tol:g}); its points (phi, sigma/sigma0): {have}"
        )

    def summary(self, phi: float, sigma: float) -> dict:
        """The steady-state summary of the point (``phi``, ``sigma`` in σ0): means and
        block-averaging errors (``<key>`` and ``<key>_err``) of the viscosity and its parts, γ̇,
        μ, P, N1, Z, the frictional fraction; ``transient``, ``outcome``, ``final_strain``,
        ``cost_s`` (one core), snapshot counts."""
        with io.open_results(self.path, "r") as f:
            return store.read_summary(self._point(f, phi, sigma))

    def timeseries(self, phi: float, sigma: float) -> dict:
        """The time series of the point (``phi``, ``sigma`` in σ0): column → array, one row per
        record (units in ``forcespace.trajectory.TIMESERIES_UNITS``)."""
        with io.open_results(self.path, "r") as f:
            return store.read_timeseries(self._point(f, phi, sigma))

    def snapshots(self, phi: float, sigma: float) -> list[Snapshot]:
        """The steady-state snapshots of the point (``phi``, ``sigma`` in σ0: those at strain ≥
        its summary's ``transient``, in order), each with the physics of the run that took them
        (``meta["physics"]``: :func:`forcespace.continue_from` keeps its k_n and contact model)."""
        from .run.physics import with_physics

        with io.open_results(self.path, "r") as f:
            pt = self._point(f, phi, sigma)
            tr = float(store.read_summary(pt).get("transient", 0.0))
            return with_physics(pt, [s for _, s in store.steady_snapshots(pt, tr)])

    def table(self) -> list[dict]:
        """One row per point: ``phi``, ``sigma`` and the summary."""
        with io.open_results(self.path, "r") as f:
            return [
                dict(phi=p, sigma=s, **store.read_summary(io.point_group(f, p, s)))
                for p, s in sorted(io.list_points(f))
            ]


def reference_study(path=None) -> ReferenceStudy:
    """Open a study file: ``None`` the shipped N = 500 reference study, a name of :data:`STUDIES`
    (``"n500"``, ``"n2000"``: the shipped N = 2000 study), or a study file's path (a path that
    reads like a name is taken as the name: write ``./n2000`` for a file of that name)."""
    if path is None or (isinstance(path, str) and path in STUDIES):
        return ReferenceStudy(reference_study_path(path or "n500"))
    return ReferenceStudy(Path(path))
