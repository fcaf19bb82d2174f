"""``forcespace plot FILE``: the paper's figures (supplement Figs. 1–15) from a results file.

Each figure is drawn when its data exist in the file, and skipped with the reason otherwise:

=======  ==========================================================  ==========================
Fig.     content                                                      data
=======  ==========================================================  ==========================
1        η vs μ with the Eq. 1 fit                                    /rheology/flow, eq1
2        the (φ, σ) DST phase diagram: simulation, theory, W–C         /rheology/phase_diagram
3, 4, 5  𝒫, 𝒩1, ρ_v = N_v/A of the tilings vs σ per φ                 <point>/tiling summaries
6        μ vs σ per φ (simulation, theory lines)                      /rheology/flow, theory
7        g2(h) radial with the Eq. 18 fit (φ = 0.76, σ = 10σ0 or the   <point>/g2, fit
         point nearest to it)
8, 9, 10 ξ, H, I of the Eq. 18 fits vs σ per φ                        <point>/fit
11       g2(h_x, h_y) (the "butterfly") at one point                  <point>/g2
12       lobe angles θ1, θ2 vs σ per φ (error < 10° only)             <point>/g2
13       η(σ) from Eq. 1 driven by the theory's μ(φ, σ)               /rheology/theory
14, 15   ε(μ, N_v) scaling collapse; ε series and convergence         <point>/montecarlo
flow     simulated flow curves η(σ), γ̇(σ) with the Wyart–Cates fit   /rheology/flow
verdict  per point μ_sim, μ_null, the paper's and the controlled       /verdict
         route's μ (or undefined), ρ_v·B with the spinodal at 1
=======  ==========================================================  ==========================

Figs. 14 and 15 come from :func:`forcespace.plots.montecarlo.figure`; Figs. 7 and 11 are drawn
here from ``<point>/g2`` and ``<point>/fit``. Per-point scalars (Figs. 3–5, 8–10, 12) are drawn
from the stage summaries named in :data:`SCALAR_FIGURES`; Fig. 12 draws only the lobe angles
whose jackknife error is below :data:`LOBE_ANGLE_MAX_ERR` (10°) and writes in the figure how
many it left out. Everything is read through :mod:`forcespace.store`.

Length: one module holds every paper figure drawn from results files, from one file
(:func:`write_figures`) or several labelled ones (:func:`write_size_figures`: both system sizes
on one figure), because the two share each figure's reader and drawing (``_scalar_figure``,
``_g2_figure``, ``_phase_diagram``); the per-kind drawing lives in the sibling modules
(:mod:`.rheology`, :mod:`.montecarlo`, :mod:`.simulation`, :mod:`.protocols`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import io as fio
from .. import store
from ..rheology.study import Z_FRICTIONAL
from . import save_png

__all__ = [
    "write_figures",
    "write_simulation_figures",
    "figure_directory",
    "SCALAR_FIGURES",
    "FIGURE_NAMES",
    "LOBE_ANGLE_MAX_ERR",
    "SIZE_FIGURES",
    "write_size_figures",
]

#: Output file stem of each figure.
FIGURE_NAMES = {
    1: "fig01_eta_vs_mu",
    2: "fig02_phase_diagram",
    3: "fig03_P",
    4: "fig04_N1",
    5: "fig05_rho_v",
    6: "fig06_mu",
    7: "fig07_g2_fit",
    8: "fig08_xi",
    9: "fig09_H",
    10: "fig10_I",
    11: "fig11_g2_2d",
    12: "fig12_lobe_angles",
    13: "fig13_theory_viscosity",
    14: "fig14_epsilon_collapse",
    15: "fig15_epsilon_convergence",
    "flow": "flow_curves",
    "verdict": "theory_verdict",
}

#: Per-point scalar figures: number → (stage group, [(attribute, label)], y label). The value is
#: read from the stage's summary (:data:`_SUMMARY_READERS`), its error from ``<attribute>_err``
#: when present.
SCALAR_FIGURES = {
    3: ("tiling", [("P", r"$\mathcal{P}$")], r"$\mathcal{P}$ (mean edge force)"),
    4: ("tiling", [("N1", r"$\mathcal{N}_1$")], r"$\mathcal{N}_1$ (mean edge force)"),
    5: ("tiling", [("rho_v", "ρ_v")], "ρ_v = N_v / A"),
    8: ("fit", [("xi", "ξ")], "ξ (Eq. 20)"),
    9: ("fit", [("H", "H")], "H (Eq. 19)"),
    10: ("fit", [("I", "I")], "I (Eq. 21)"),
    12: ("g2", [("theta1", "θ1"), ("theta2", "θ2")], "lobe angle (degrees)"),
}


#: Fig. 12 draws a lobe angle (θ1 or θ2 of a point) only when its jackknife error is below this
#: many degrees (issue 21: where g2 has one lobe pair, or the second pair is within the noise, the
#: lobe finder still returns two angles, with errors up to ±100°). Angles with a larger or an
#: unknown (NaN: one snapshot) error are left out and counted in the figure.
LOBE_ANGLE_MAX_ERR = 10.0

#: Per-figure error threshold of :func:`_scalar_figure`: a value is drawn only if its error is
#: below the threshold (the number left out is written in the figure).
_MAX_ERR = {12: LOBE_ANGLE_MAX_ERR}

#: Figures drawn on a logarithmic y axis: the Eq. 18 parameters span one to two decades over the
#: grid (H ≈ 1–500, ξ ≈ 0.03–0.25, I ≈ 0.5–10).
_LOG_Y = {8, 9, 10}

#: The store's reader of each stage summary used by :data:`SCALAR_FIGURES`.
_SUMMARY_READERS = {"tiling": store.read_tiling_summary, "fit": store.read_fit_summary, "g2": store.read_g2_summary}


def _scalar_series(f, stage: str, key: str):
    rows = []
    for phi, sig in fio.list_points(f):
        g = fio.point_group(f, phi, sig)
        if stage not in g:
            continue
        a = _SUMMARY_READERS[stage](g[stage])
        if key in a:
            try:
                v = float(a[key])
            except (TypeError, ValueError):
                continue
            e = a.get(f"{key}_err", np.nan)
            try:
                e = float(e)
            except (TypeError, ValueError):
                e = np.nan
            rows.append((phi, sig, v, e))
    return np.array(rows, dtype=float).reshape(-1, 4)


#: How a results file's height unit (its tilings' ``unit_name``) is written on an axis.
_UNIT_LABELS = {"mean": "mean edge force", "supplement": "supplement's unit σ_xy·L₂₀₀₀/15", "F0": "F0"}


def _labelled(files) -> list:
    """``files`` as a list of (label, open results file): one file is ``[("", f)]``."""
    return list(files) if isinstance(files, (list, tuple)) else [("", files)]


def _height_unit(files) -> str:
    """The axis name of the heights' unit of ``files`` (the first tiling summary's ``unit_name``;
    the mean edge force for records written before it was stored); several units are joined."""
    names = []
    for _, f in _labelled(files):
        for phi, sig in fio.list_points(f):
            g = fio.point_group(f, phi, sig)
            if "tiling" in g:
                name = str(store.read_tiling_summary(g["tiling"]).get("unit_name", "mean"))
                names.append(_UNIT_LABELS.get(name, name))
                break
    names = list(dict.fromkeys(names)) or [_UNIT_LABELS["mean"]]
    return " / ".join(names)


#: Line style and marker fill of the k-th labelled file of a comparison figure (N = 500 solid
#: and filled, N = 2000 dashed and open).
_FILE_STYLES = (("-", "full"), ("--", "none"), (":", "left"))


def _scalar_figure(files, number: int):
    """A per-point scalar figure of :data:`SCALAR_FIGURES` vs σ per φ, from one results file or
    from several labelled ones (``[(label, f), ...]``: one line style each, the label in the
    legend). For the figures of :data:`_MAX_ERR` (Fig. 12: :data:`LOBE_ANGLE_MAX_ERR` = 10° by
    default) only the values whose error is below the threshold are drawn; how many of each
    series were left out is written in the figure. Heights (Figs. 3, 4) are labelled in the
    files' unit."""
    import matplotlib.pyplot as plt

    from .rheology import phi_colors

    stage, keys, ylabel = SCALAR_FIGURES[number]
    files = _labelled(files)
    if number in (3, 4):
        ylabel = ylabel.replace("mean edge force", _height_unit(files))
    series = [(flab, lab, _scalar_series(f, stage, k)) for flab, f in files for k, lab in keys]
    if not any(s.size for _, _, s in series):
        return None, f"no {stage}/ attributes {', '.join(k for k, _ in keys)} in the file"
    limit = _MAX_ERR.get(number)
    note = ""
    if limit is not None:
        dropped = []
        for i, (flab, lab, s) in enumerate(series):
            ok = s[:, 3] < limit  # NaN (unknown error) is not below the limit
            dropped.append(f"{lab}{' ' + flab if flab else ''} {int((~ok).sum())} of {len(s)}")
            series[i] = (flab, lab, s[ok])
        note = f"not drawn (error ≥ {limit:g}° or unknown): " + (", " if len(files) == 1 else ",\n").join(dropped)
    fig, ax = plt.subplots(figsize=(5.2 if len(files) == 1 else 7.6, 4.0), constrained_layout=True)
    markers = "os^v"
    cols = phi_colors(np.concatenate([s[:, 0] for _, _, s in series if s.size]))
    flabels = [flab for flab, _ in files]
    for m, (flab, lab, s) in enumerate(series):
        if not s.size:
            continue
        ls, fill = _FILE_STYLES[flabels.index(flab) % len(_FILE_STYLES)]
        for p in sorted(set(s[:, 0])):
            sel = s[:, 0] == p
            o = np.argsort(s[sel, 1])
            ax.errorbar(
                s[sel, 1][o],
                s[sel, 2][o],
                yerr=s[sel, 3][o],
                fmt=markers[(m % len(keys)) % 4] + ls,
                color=cols[p],
                fillstyle=fill,
                ms=5,
                lw=0.8,
                capsize=2,
                label=f"{lab}, φ = {p:.3f}" + (f", {flab}" if flab else ""),
            )
    ax.set_xscale("log")
    if number in _LOG_Y and all((s[:, 2] > 0).all() for _, _, s in series if s.size):
        ax.set_yscale("log")
    ax.set_xlabel("σ_xy / σ0")
    ax.set_ylabel(ylabel)
    ax.set_title(f"Fig. {number}" + (f" ({', '.join(flabels)})" if any(flabels) else ""))
    if note:
        ax.text(0.02, 0.02, note, transform=ax.transAxes, fontsize=7, va="bottom", gid="left-out")
    if ax.get_legend_handles_labels()[0]:
        if len(files) == 1:
            ax.legend(fontsize=7)
        else:  # beside the axes: with several sizes the legend would cover the points
            ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig, ""


def _nearest_point_with(f, stage: str, record: str, target=(0.76, 10.0)):
    best = None
    for phi, sig in fio.list_points(f):
        g = fio.point_group(f, phi, sig)
        if stage in g and record in g[stage]:
            d = abs(phi - target[0]) / 0.01 + abs(np.log10(sig / target[1]))
            if best is None or d < best[0]:
                best = (d, phi, sig)
    return None if best is None else best[1:]


def _g2_figure(files, number: int):
    """Fig. 7 (radial g2 with the Eq. 18 fit, at the point nearest to φ = 0.76, σ = 10σ0; from
    several labelled files ``[(label, f), ...]`` each file's point, overlaid) or Fig. 11
    (g2(h_x, h_y) at the point nearest to (0.77, 1σ0), the first file's): the supplement's example
    points. Heights in the files' unit."""
    import matplotlib.pyplot as plt

    files = _labelled(files)
    unit = _height_unit(files)
    if number == 7:
        found = [(lab, f, _nearest_point_with(f, "g2", "radial")) for lab, f in files]
        found = [(lab, f, pt) for lab, f, pt in found if pt is not None]
        if not found:
            return None, "no <point>/g2/radial in the file"
        from ..fitting import g2_peak

        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.5, 3.8), constrained_layout=True)
        for k, (lab, f, pt) in enumerate(found):
            g = fio.point_group(f, *pt)
            rad = store.read_g2(g["g2"]["radial"])
            h = rad.centers[0]
            tag = f"{lab}: " if lab else ""
            colour = f"C{k}"
            for ax in (a1, a2):
                ax.errorbar(
                    h, rad.g2[:, 0], yerr=rad.err[:, 0], fmt=".", ms=4, color=colour, label=f"{tag}g2 (tilings)"
                )
            if "fit" in g and "eq18" in g["fit"]:
                fit = store.read_fit(g["fit"]["eq18"])
                summ = store.read_fit_summary(g["fit"])
                hf = np.linspace(max(h[0], 1e-3), h[-1], 400)
                text = f"C = {fit.c:.3g}, a = {fit.a:.3g}, b = {fit.b:.3g}"
                if len(found) > 1 and all(q in summ for q in ("H", "xi", "I")):
                    text = f"H = {summ['H']:.3g}, ξ = {summ['xi']:.3g}, I = {summ['I']:.3g}"
                for ax in (a1, a2):
                    ax.plot(hf, g2_peak(hf, fit.c, fit.a, fit.b), "-", color=colour, lw=1, label=f"{tag}Eq. 18: {text}")
        a2.set_xscale("log")
        a2.set_yscale("log")
        for ax in (a1, a2):
            ax.set_xlabel(f"|h| ({unit})")
            ax.set_ylabel("g2(|h|)")
        where = {pt for _, _, pt in found}
        title = ", ".join(f"φ = {p:.3f}, σ = {s:g}σ0" for p, s in sorted(where))
        a1.set_title(f"Fig. 7: {title}")
        a1.legend(fontsize=7)
        return fig, ""
    f = files[0][1]
    pt = _nearest_point_with(f, "g2", "cartesian", (0.77, 1.0))
    if pt is None:
        return None, "no <point>/g2/cartesian in the file"
    cart = store.read_g2(fio.point_group(f, *pt)["g2"]["cartesian"])
    fig, ax = plt.subplots(figsize=(5.2, 4.4), constrained_layout=True)
    m = ax.pcolormesh(
        cart.edges[0],
        cart.edges[1],
        cart.g2.T,
        shading="flat",
        cmap="magma",
        vmin=0,
        vmax=max(2.0, float(np.percentile(cart.g2, 99))),
    )
    fig.colorbar(m, ax=ax, label="g2")
    ax.set_aspect("equal")
    ax.set_xlabel(f"h_x ({unit})")
    ax.set_ylabel("h_y")
    ax.set_title(f"Fig. 11: g2(h) at φ = {pt[0]:.3f}, σ = {pt[1]:g}σ0")
    return fig, ""


def _montecarlo_figure(number: int, f):
    from . import montecarlo

    fig = montecarlo.figure(number, f)
    return fig, "" if fig is not None else f"no free-energy route in any <point>/theory for Fig. {number}"


#: Snapshots drawn per point by :func:`write_simulation_figures` (evenly spread over the run).
MAX_SNAPSHOT_FIGURES = 12


def figure_directory(out_dir) -> Path:
    """``out_dir`` created if needed and checked writable (a file is created and removed in it);
    one line naming it otherwise (:class:`forcespace.io.ResultsWriteError`), before any figure is
    drawn."""
    import os
    import tempfile

    out = Path(out_dir)
    above = next((d for d in (out, *out.parents) if d.exists() or d.is_symlink()), None)
    if above is not None and not above.is_dir():
        raise fio.ResultsWriteError(f"{out}: cannot write the figures there: {above} is a file, not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".forcespace-", suffix=".png", dir=out)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise fio.ResultsWriteError(f"{out}: cannot write the figures there: {e.strerror or e}") from None
    return out


def _protocol_figure(point, timeseries: dict, stem: Path, dpi: int):
    """The figure of a shear protocol's own results (``simulation/protocol/``), or None:
    ``<stem>_lissajous.png`` (oscillation: the Lissajous curves with G′, G″), ``<stem>_reversal.png``
    (η_r and Z against the strain since each reversal), ``<stem>_ramp.png`` (the ramp's
    hysteresis)."""
    from . import protocols as pp

    res = store.read_protocol(point)
    desc = res.get("description") or {}
    kind = desc.get("kind")
    if kind == "oscillation" and isinstance(res.get("lissajous"), dict) and "G_prime" in res:
        return pp.plot_oscillation(timeseries, res, Path(f"{stem}_lissajous.png"), dpi=dpi)
    if kind == "reversal" and desc.get("at") and "protocol_strain" in timeseries:
        return pp.plot_reversal(timeseries, desc["at"], Path(f"{stem}_reversal.png"), dpi=dpi)
    if kind == "ramp" and isinstance(res.get("steps"), dict):
        return pp.plot_ramp(res["steps"], Path(f"{stem}_ramp.png"), dpi=dpi)
    return None


def write_simulation_figures(results_file, out_dir, *, dpi: int = 120, log: Callable[[str], None] | None = None):
    """Per point with a ``simulation/`` group: its time series
    (``sim_<point>_timeseries.png``, :func:`forcespace.plots.simulation.plot_timeseries`) and
    its snapshots (``sim_<point>_snapshot_<NNNN>.png``, at most :data:`MAX_SNAPSHOT_FIGURES`).
    What ``forcespace plot`` draws for a results file of one simulation (no ``/rheology``)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from . import simulation as ps

    log = log or (lambda s: None)
    out = figure_directory(out_dir)
    written = []
    with fio.open_results(results_file, "r") as f:
        for phi, sig in fio.list_points(f):
            g = fio.point_group(f, phi, sig)
            if "simulation" not in g:
                continue
            name = fio.point_name(phi, sig)
            summ = store.read_summary(g)
            fig = ps.plot_timeseries(
                store.read_timeseries(g), transient=summ.get("transient"), title=f"φ = {phi:.4g}, σ = {sig:g} σ0"
            )
            if fig is not None:
                written.append(save_png(fig, out / f"sim_{name}_timeseries.png", dpi))
                log(f"time series of {name}: {written[-1]}")
            path = _protocol_figure(g, store.read_timeseries(g), out / f"sim_{name}", dpi)
            if path is not None:
                written.append(path)
                log(f"protocol of {name}: {path}")
            sim = g["simulation"]
            names = store.list_snapshots(sim["snapshots"]) if "snapshots" in sim else []
            if len(names) > MAX_SNAPSHOT_FIGURES:
                keep = np.unique(np.linspace(0, len(names) - 1, MAX_SNAPSHOT_FIGURES).round().astype(int))
                log(f"{name}: {len(keep)} of its {len(names)} snapshots drawn")
                names = [names[k] for k in keep]
            for k in names:
                snap = store.read_snapshot(sim["snapshots"][k])
                fig = ps.plot_snapshot(snap, title=f"φ = {phi:.4g}, σ = {sig:g} σ0, snapshot {k}, ")
                written.append(save_png(fig, out / f"sim_{name}_snapshot_{k}.png", dpi))
                log(f"snapshot {k} of {name}: {written[-1]}")
    return written


def write_figures(
    results_file, out_dir, *, figures=None, dpi: int = 120, log: Callable[[str], None] | None = None
) -> list[Path]:
    """Write the figures whose data exist as PNG files ``out_dir/<FIGURE_NAMES[n]>.png``.

    ``figures``: which (numbers 1–15, "flow" and/or "sim"); default all the paper's figures,
    and for a file without ``/rheology`` (one simulation, an import) the simulation figures of
    :func:`write_simulation_figures` ("sim"), with the flow curve ("flow") of a ``forcespace
    flowcurve`` file. Returns the written paths; each skipped figure is
    logged with its reason.
    """
    wanted_sim = figures is not None and "sim" in figures
    if figures is None:
        with fio.open_results(results_file, "r") as f:
            wanted_sim = "rheology" not in f
            flow_curve = "flowcurve" in f
        if wanted_sim:
            written = write_simulation_figures(results_file, out_dir, dpi=dpi, log=log)
            if flow_curve:  # a forcespace flowcurve file: its flow curve, the figure it is for
                written += _write_paper_figures(results_file, out_dir, figures=["flow"], dpi=dpi, log=log)
            return written
    figures = None if figures is None else [x for x in figures if x != "sim"]
    written = write_simulation_figures(results_file, out_dir, dpi=dpi, log=log) if wanted_sim else []
    if figures == []:
        return written
    return written + _write_paper_figures(results_file, out_dir, figures=figures, dpi=dpi, log=log)


def _phase_diagram(r: dict, ax=None, phi_range=None, sigma_range=None):
    """Fig. 2 from the rheology record ``r`` (:func:`forcespace.store.read_rheology`): the
    simulated diagram, the theory's and Wyart–Cates', the simulated points, on σ from a fifth of
    the lowest to five times the highest stress (or ``sigma_range``). Returns (figure, "") or
    (None, why)."""
    from . import rheology as pr

    d, flow = r["diagrams"], r["flow"]
    if not d:
        return None, "no phase diagram in /rheology"
    allsig = [flow["sigma"]] if flow is not None else []
    if r["theory"] is not None:
        allsig.append(r["theory"].sigma)
    srange = (1e-2, 1e3)
    if allsig:
        s = np.concatenate(allsig)
        srange = (s.min() / 5, s.max() * 5)
    srange = srange if sigma_range is None else sigma_range
    pts = None if flow is None else (flow["phi"], flow["sigma"], flow["jammed"] > 0)
    ax = pr.plot_phase_diagram(
        d.get("simulation"),
        d.get("theory"),
        r["wyart_cates"],
        sigma_range=srange,
        points=pts,
        ax=ax,
        phi_range=phi_range,
    )
    return ax.figure, ""


def _write_paper_figures(
    results_file, out_dir, *, figures=None, dpi: int = 120, log: Callable[[str], None] | None = None
) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg", force=False)

    from . import rheology as pr

    log = log or (lambda s: None)
    out = figure_directory(out_dir)
    wanted = list(FIGURE_NAMES) if figures is None else list(figures)
    for w in wanted:
        if w not in FIGURE_NAMES:
            raise ValueError(f"unknown figure {w!r}; allowed: 1–15, 'flow' and 'verdict'")
    with fio.open_results(results_file, "r") as f:
        r = store.read_rheology(f)
        flow = r["flow"]
        written = []
        for n in wanted:
            fig, why = None, ""
            if n == 1:
                if flow is not None and (r["eq1"] is not None or r.get("eq1_free") is not None):
                    fig = pr.plot_eq1(
                        flow["phi"],
                        flow["mu"],
                        flow["eta"],
                        eta_err=flow["eta_err"],
                        fits=[r["eq1"], r.get("eq1_free")],
                        z=flow.get("contact_number"),
                        z_min=Z_FRICTIONAL,
                    ).figure
                else:
                    why = "no Eq. 1 fit in /rheology (needs ≥ 2 flowing points on the frictional branch)"
            elif n == 2:
                fig, why = _phase_diagram(r)
            elif n == 6:
                if flow is not None and np.isfinite(flow["mu"]).any():
                    fig = pr.plot_mu(flow["phi"], flow["sigma"], flow["mu"], flow["mu_err"], theory=r["theory"]).figure
                else:
                    why = "no simulated μ in /rheology/flow"
            elif n == 13:
                if r["theory"] is not None:
                    fig = pr.plot_theory_viscosity(r["theory"]).figure
                else:
                    v = store.read_verdict(f)
                    why = "no /rheology/theory (needs μ_theory at every point of the grid)" + (
                        f": {v[1]}" if v is not None and v[1] else ""
                    )
            elif n == "flow":
                if flow is not None and flow["phi"].size:
                    fig = pr.plot_flow_curves(
                        flow["phi"], flow["sigma"], flow["eta"], flow["eta_err"], wyart_cates=r["wyart_cates"]
                    )
                elif "flowcurve" in f:  # a forcespace flowcurve file: its figure, with the DST criterion
                    from ..flowcurve import flowcurve_of
                    from .protocols import plot_flowcurve

                    path = plot_flowcurve(flowcurve_of(f), out / f"{FIGURE_NAMES[n]}.png")
                    written.append(path)
                    log(f"Fig. {n}: {path} (forcespace flowcurve's table)")
                    continue
                else:
                    why = "no /rheology/flow nor /flowcurve"
            elif n == "verdict":
                v = store.read_verdict(f)
                if v is not None and v[0]:
                    from .verdict import plot_verdict

                    fig = plot_verdict(v[0], v[1])
                else:
                    why = "no /verdict (the study stage's theory verdict)"
            elif n in SCALAR_FIGURES:
                fig, why = _scalar_figure(f, n)
            elif n in (7, 11):
                fig, why = _g2_figure(f, n)
            elif n in (14, 15):
                fig, why = _montecarlo_figure(n, f)
            if fig is None:
                log(f"Fig. {n}: skipped ({why})")
                continue
            path = out / f"{FIGURE_NAMES[n]}.png"
            save_png(fig, path, dpi)
            written.append(path)
            log(f"Fig. {n}: {path}")
    return written


#: The figures :func:`write_size_figures` draws from several results files.
SIZE_FIGURES = (2, 7, 8, 9, 10, 12)


def write_size_figures(results: dict, out_dir, *, figures=SIZE_FIGURES, dpi: int = 120, log=None) -> list[Path]:
    """Figs. 7–10 and 12 with several results files on each figure (issue 31: both system sizes
    in the supplement's unit): ``results`` maps a legend label (e.g. ``"N = 500"``) to a results
    file; one line style per file (the first solid and filled, the second dashed and open).
    Fig. 2: one panel per file, one above the other, on the same φ range (issue 30, item 5).
    Written as ``out_dir/<FIGURE_NAMES[n]>_sizes.png``; returns the written paths, each skipped
    figure logged with its reason."""
    import contextlib

    import matplotlib

    matplotlib.use("Agg", force=False)
    log = log or (lambda s: None)
    bad = [n for n in figures if n not in SIZE_FIGURES]
    if bad:
        raise ValueError(f"figures: {bad} not drawn from several files; allowed {list(SIZE_FIGURES)}")
    out = figure_directory(out_dir)
    written = []
    with contextlib.ExitStack() as stack:
        files = [(label, stack.enter_context(fio.open_results(path, "r"))) for label, path in results.items()]
        for n in figures:
            if n == 2:
                fig, why = _stacked_phase_diagrams(files)
            else:
                fig, why = _g2_figure(files, n) if n == 7 else _scalar_figure(files, n)
            if fig is None:
                log(f"Fig. {n}: skipped ({why})")
                continue
            written.append(save_png(fig, out / f"{FIGURE_NAMES[n]}_sizes.png", dpi))
            log(f"Fig. {n}: {written[-1]}")
    return written


def _stacked_phase_diagrams(files):
    """Fig. 2 of each labelled file, one panel each, on a common φ range; (None, why) when no
    file has a phase diagram."""
    import matplotlib.pyplot as plt

    recs = [(lab, store.read_rheology(f)) for lab, f in files]
    recs = [(lab, r) for lab, r in recs if r["diagrams"]]
    if not recs:
        return None, "no phase diagram in /rheology of any file"
    phis = np.concatenate([r["flow"]["phi"] for _, r in recs if r["flow"] is not None] or [np.array([0.70, 0.80])])
    phi_range = (min(phis.min(), 0.74) - 0.005, max(phis.max() + 0.005, 0.805))
    sigs = np.concatenate([r["flow"]["sigma"] for _, r in recs if r["flow"] is not None] or [np.array([1.0])])
    sigma_range = (sigs.min() / 5, sigs.max() * 5)
    fig, axes = plt.subplots(len(recs), 1, figsize=(7.8, 4.0 * len(recs)), constrained_layout=True, squeeze=False)
    for ax, (lab, r) in zip(axes[:, 0], recs):
        _phase_diagram(r, ax=ax, phi_range=phi_range, sigma_range=sigma_range)
        ax.set_title(f"Fig. 2, {lab}: " + ax.get_title().removeprefix("Fig. 2: "), fontsize=8)
    return fig, ""
