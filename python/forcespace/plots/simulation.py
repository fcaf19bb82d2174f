"""One simulation's figures: its time series and its snapshots (``forcespace plot FILE`` of a
results file written by ``forcespace simulate`` or ``forcespace import-lfdem``).

* :func:`plot_timeseries` — the steady-state observables against the run's clock (strain, or
  under a shear protocol the protocol strain or cycles), one panel each where
  the column exists: η_r = σ/γ̇ [η0], γ̇ [F0/(6πη0a²)], μ = σ_xy/P [1] (or the pressure P
  [σ0]), the contact number Z [1]; the transient (excluded from the summary) shaded.
* :func:`plot_snapshot` — the particles (disks of their radii in the Lees–Edwards box, units of
  a) and the pair forces as segments between the centres (minimum image), line width ∝ |f| of
  the contact forces (normal + tangential, force of i on j; all kinds when there are no
  contacts), lubricated pairs thin and grey.

Both take objects (a column dict, a :class:`forcespace.Snapshot`) and return a Figure; they
never open files (:mod:`forcespace.plots.figures` does).
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_timeseries", "plot_snapshot", "TIMESERIES_PANELS", "CLOCKS"]

#: Panels of :func:`plot_timeseries`: (column candidates, y label, log scale).
TIMESERIES_PANELS = (
    (("viscosity",), "η_r = σ/γ̇ (η0)", True),
    (("shear_rate",), "γ̇ (F0/(6πη0a²))", True),
    (("mu",), "μ = σ_xy / P", False),
    (("particle_pressure",), "P (σ0)", False),
    (("contact_number",), "Z (contacts per particle)", False),
)


#: The clock a time series is drawn against: (column, axis label), the first present. Under a
#: shear protocol the cell's strain γ goes back and forth (a reversal, an oscillation) and the
#: curves would fold; the protocol's clock keeps growing, and ``transient`` counts it.
CLOCKS = (("cycle", "cycles ω(t − t0)/2π"), ("protocol_strain", "protocol strain Γ"), ("strain", "strain γ"))


def plot_timeseries(timeseries: dict, *, transient: float | None = None, title: str = ""):
    """A Figure of the time series (module docstring) against its clock (:data:`CLOCKS`: cycles
    of an oscillation, the protocol strain Γ under another protocol, else the strain γ), with
    the ``transient`` (on that clock) shaded; None when it has no clock column or none of the
    panels' columns."""
    import matplotlib.pyplot as plt

    clock = next(((c, lab) for c, lab in CLOCKS if c in timeseries), None)
    if clock is None:
        return None
    x = np.asarray(timeseries[clock[0]], dtype=float)
    panels = []
    for names, label, log in TIMESERIES_PANELS:
        col = next((timeseries[n] for n in names if n in timeseries), None)
        if col is not None and np.isfinite(np.asarray(col, dtype=float)).any():
            panels.append((np.asarray(col, dtype=float), label, log))
    if not panels:
        return None
    fig, axes = plt.subplots(len(panels), 1, figsize=(7.0, 1.9 * len(panels) + 0.8), sharex=True, squeeze=False)
    for ax, (y, label, log) in zip(axes[:, 0], panels):
        ok = np.isfinite(y) & ((y > 0) if log else True)
        ax.plot(x[ok], y[ok], lw=0.9)
        if log and ok.any():
            ax.set_yscale("log")
        ax.set_ylabel(label, fontsize=8)
        if transient is not None and transient > x.min():
            ax.axvspan(x.min(), min(transient, x.max()), color="0.9", zorder=0)
    axes[-1, 0].set_xlabel(clock[1])
    axes[0, 0].set_title(title + (" (shaded: transient)" if transient is not None else ""), fontsize=9)
    fig.tight_layout()
    return fig


def plot_snapshot(snapshot, *, title: str = "", linewidth: float = 3.0):
    """A Figure of one snapshot's particles and pair forces (module docstring)."""
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle

    cell = snapshot.cell
    pos, _ = cell.wrap(snapshot.positions, domain="box")
    rad = np.asarray(snapshot.radii)
    fig, ax = plt.subplots(figsize=(6.4, 6.4))
    small = rad <= np.median(rad)
    disks = [Circle(p, r) for p, r in zip(pos, rad)]
    ax.add_collection(
        PatchCollection(disks, facecolor=np.where(small, "#c6dbef", "#fdd0a2"), edgecolor="0.5", lw=0.3, zorder=1)
    )
    contact_kinds = [k for k in ("contact_normal", "contact_tangential") if k in snapshot.forces]
    state = np.asarray(snapshot.contact_state)
    in_contact = state > 0
    if contact_kinds and in_contact.any():
        f = snapshot.total_force(contact_kinds)
        strong = in_contact
    else:
        f = snapshot.total_force()
        strong = np.ones(len(f), dtype=bool)
    d = snapshot.pair_vectors()
    i = np.asarray(snapshot.pairs)[:, 0]
    segs = np.stack([pos[i], pos[i] + d], axis=1)
    mag = np.hypot(f[:, 0], f[:, 1])
    top = np.max(mag[strong]) if strong.any() and np.max(mag[strong]) > 0 else 1.0
    if (~strong).any():
        ax.add_collection(LineCollection(segs[~strong], colors="0.6", linewidths=0.3, zorder=2))
    if strong.any():
        ax.add_collection(
            LineCollection(segs[strong], colors="#b2182b", linewidths=0.2 + linewidth * mag[strong] / top, zorder=3)
        )
    corners = np.array([[0, 0], cell.matrix[:, 0], cell.matrix[:, 0] + cell.matrix[:, 1], cell.matrix[:, 1], [0, 0]])
    ax.plot(corners[:, 0], corners[:, 1], color="k", lw=0.8)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (a)")
    ax.set_ylabel("y (a)")
    what = "contact forces" if contact_kinds and in_contact.any() else "pair forces"
    ax.set_title(
        f"{title}strain {snapshot.strain:.4g}: {snapshot.n_particles} particles, {int(strong.sum())} {what} "
        f"(width ∝ |f|, max {top:.3g} F0)",
        fontsize=8,
    )
    fig.tight_layout()
    return fig
