"""The run of a :class:`~forcespace.run.RunDescription` (HOOMD-blue's *operations* on the
state): :class:`Run` starts the engine (``forcespace._core.Suspension``) from the start state or
from the checkpoint of the results file (resume, with its record grid), steps it with snapshots
and checkpoints, and ends with the summary and the results written
(:class:`~forcespace.run.results.ResultsWriter`). Ctrl-C (or SIGTERM under the command line)
stops it cleanly, keeping and writing what was computed (``outcome = "interrupted"``).
"""

from __future__ import annotations

import math
import time as _time

import numpy as np

from .. import _core
from ..snapshot import Snapshot
from ..trajectory import TIMING_PARTS, SimulationResult
from .jamwindow import WindowedJam
from .physics import snapshot_physics
from .results import ResultsWriter, beyond_the_end, read_resume, stored_run
from .size import announce_size
from .summary import CONTACT_RESOLUTION_MIN, contact_resolution, contacts_unresolved, run_summary

__all__ = ["Run"]


def _snapshot_from(d: dict, stress: float, mu_f: float, repulsion: bool) -> Snapshot:
    forces = {"contact_normal": d["contact_normal"], "lubrication": d["lubrication"]}
    if mu_f > 0:
        forces["contact_tangential"] = d["contact_tangential"]
    if repulsion:
        forces["repulsion"] = d["repulsion"]
    return Snapshot.from_arrays(
        d["positions"],
        d["radii"],
        d["cell"],
        d["pairs"],
        forces,
        d["contact_state"],
        velocities=d["velocities"],
        angular_velocities=d["angular_velocities"],
        contact_dashpot=d["dashpot"],
        strain=d["strain"],
        shear_rate=d["shear_rate"],
        stress=stress,
        meta={"source": "forcespace.simulate"},
    )


class _RecordGrid:
    """The engine's record rule (``RecordGrid`` in rust/suspension/src/writer/records.rs): a row is
    the state at the start of the first step whose strain is at or past the next multiple, which
    then moves past that strain by whole ``every``. The engine starts its grid at the strain it
    is constructed at; a resumed run must go on with the grid of its stored rows instead (else it
    records the resumed state, off the grid, next to the last row, and every row after it is
    shifted): :meth:`after` replays the rule over the stored rows, and the engine is constructed
    with the next multiple (``next_record``)."""

    def __init__(self, next_record: float, every: float):
        self.next = float(next_record)
        self.every = float(every)

    def _take(self, s0: float) -> bool:
        if s0 < self.next - 1e-12:
            return False
        if self.next <= s0 + 1e-12:
            self.next += (math.floor((s0 + 1e-12 - self.next) / self.every) + 1.0) * self.every
        return True

    @classmethod
    def after(cls, strains, every: float) -> _RecordGrid:
        """The grid after the stored rows ``strains`` (the first row is the run's start)."""
        grid = cls(strains[0], every)
        for s0 in strains:
            grid._take(float(s0))
        return grid


def _concat(a: dict, b: dict) -> dict:
    if not a:
        return {k: np.asarray(v) for k, v in b.items()}
    return {k: np.concatenate([np.asarray(a[k]), np.asarray(b[k])]) for k in a}


def _snapshot_clock(snap) -> float:
    """The protocol clock a snapshot was taken at (its strain for a steady run)."""
    return float(snap.meta.get("clock", snap.strain)) if isinstance(snap.meta, dict) else float(snap.strain)


class Run:
    """Executes the run ``desc`` (a :class:`~forcespace.run.RunDescription`) once:
    :meth:`execute` returns its :class:`~forcespace.trajectory.SimulationResult`. The
    description is not changed; what the run finds (a checkpoint to resume, the protocol's
    start) lives here."""

    def __init__(self, desc):
        self.desc = desc
        self.params = desc.params()
        self.opts = desc.engine_options()
        self.timeseries: dict = {}
        self.snapshots: list = []
        self.state = None
        self.proto = desc.protocol
        self.writer = None
        self.sim = None
        self.jam_criterion = ""  # the rule that ended a jammed run: "consecutive steps" or "window mean"

    def execute(self) -> SimulationResult:
        """Start (or resume), step to the end, summarise and write."""
        early = self._start()
        if early is not None:
            return early
        outcome, wall, step0 = self._advance()
        return self._finish(outcome, wall, step0)

    def _start(self) -> SimulationResult | None:
        """The engine at the start state, or at the checkpoint of a resumed run (its rows,
        snapshots and record grid; its protocol). Returns the stored result instead when the
        checkpoint is already past the end asked for (nothing is run)."""
        d, rec = self.desc, self.desc.recording
        stored_strain = stored_protocol = None
        if rec.progress:
            announce_size(d.n)  # a large run's memory and time, before it starts
        if rec.results is not None:
            from .. import io

            io.check_writable(rec.results)  # before the run, not after it
        if rec.resume:
            if rec.results is None:
                from ..errors import ParameterError

                raise ParameterError("resume=True needs results (the path of the results file holding the checkpoint)")
            self.timeseries, self.state, self.snapshots, stored_strain, stored_protocol = read_resume(
                rec.results, d.phi, d.stress, self.params, d.protocol
            )
        replace = self.state is None  # a new run replaces whatever the point held (one run per group)
        if replace and rec.results is not None and not rec.fresh:
            _refuse_replacing(rec.results, d.phi, d.stress)
        # A resumed steady run keeps the record grid of the rows already stored (see _RecordGrid); a
        # protocol's engine adds its own rows (ramp steps, reversal), so its grid restarts there.
        grid = (
            None
            if self.state is None or not self.timeseries or not d.default_path
            else _RecordGrid.after(self.timeseries["strain"], rec.record_every)
        )
        if self.state is None:
            self.state = d.start.state(rec.progress)
        state = self.state
        self.proto = stored_protocol or d.protocol.resolved(float(state["time"]), float(state["strain"]))
        proto_kw = {}
        if not d.default_path:
            self.params["protocol"] = self.proto.describe()
            proto_kw = dict(protocol=self.proto.engine(stress=d.stress), protocol_strain=state.get("protocol_strain"))
        if rec.results is not None:
            self.writer = ResultsWriter(rec.results, d.phi, d.stress, self.params, replace=replace)
        self.sim = _core.Suspension(
            d.stress,
            state["positions"],
            state["radii"],
            state["lx"],
            state["ly"],
            strain=state["strain"],
            time=state["time"],
            step=int(state["step"]),
            kn=state["kn"],
            contact_pairs=state["contact_pairs"],
            contact_stretch=state["contact_stretch"],
            carry=state.get("carry"),
            pattern_pairs=state.get("pattern_pairs"),
            pattern_disp=state.get("pattern_disp"),
            pattern_strain=state.get("pattern_strain"),
            next_record=None if grid is None else grid.next,
            **proto_kw,
            **self.opts,
        )
        contact_forces = getattr(d.start, "contact_forces", None)
        if contact_forces is not None and int(state["step"]) == 0 and state["contact_stretch"] is None:
            d.start.set_stretch(self.sim)
        # Asked for less than the stored run was (its last step always passes its own end a little:
        # a rerun with the same strain goes on as before, recomputing the summary).
        end = self.proto.end(d.strain)
        clock0 = self.sim.clock  # = the strain of a steady run
        stored_end = self.proto.end(float(stored_strain)) if stored_strain is not None else end
        tol = 1e-9 * max(1.0, abs(end))
        if not replace and clock0 > end + tol and end < stored_end - tol:
            return beyond_the_end(rec.results, d.phi, d.stress, clock0, end, self.proto)
        return None

    def _state(self) -> dict:
        """The checkpoint state; under a protocol with its protocol strain Γ."""
        st = self.sim.state()
        if not self.desc.default_path:
            st["protocol_strain"] = float(self.sim.protocol_strain)
        return st

    def _progress_bar(self, clock0: float, end: float):
        if not self.desc.recording.progress:
            return None
        try:
            from tqdm.auto import tqdm
        except ImportError:  # pragma: no cover
            return None
        return tqdm(
            total=round(end, 6),
            initial=round(min(clock0, end), 6),
            desc=f"phi={self.desc.phi:.3f} sigma={self.desc.stress:g}",
            bar_format="{desc}: {percentage:3.0f}%|{bar}| "
            + ("cycle" if self.proto.clock_column() == "cycle" else "strain")
            + " {n:.3f}/{total:.3f} [{elapsed}<{remaining}{postfix}]",
            leave=True,
        )

    def _advance(self) -> tuple[str, float, int]:
        """Step to the end (or a jam, a stall, the wall limit, an interrupt), taking the
        snapshots and writing checkpoints on the way; returns ``(outcome, wall seconds, the
        step it started at)``."""
        d, sim = self.desc, self.sim
        rec, num = d.recording, d.numerics
        end = self.proto.end(d.strain)
        clock0 = sim.clock
        snap_at = [
            s
            for s in rec.snapshot_strains
            if s >= clock0 - 1e-12 and not any(abs(_snapshot_clock(x) - s) < rec.record_every for x in self.snapshots)
        ]
        bar = self._progress_bar(clock0, end)
        outcome = "finished"
        t0 = _time.perf_counter()
        step0 = int(self.state["step"])
        next_ckpt = clock0 + rec.checkpoint_every
        # the window-mean jam rule (run/jamwindow.py) beside the engine's consecutive one, on a
        # stress-controlled steady run (a protocol's engine has its own ends)
        window = WindowedJam(d.stress, self.opts["jam_eta"], self.opts["jam_steps"]) if d.default_path else None
        if window is not None:
            window.feed(sim.step, sim.time, sim.clock)
        try:
            while True:
                cur = sim.clock
                if cur >= end:
                    break
                target = min([end, next_ckpt] + [s for s in snap_at if s > cur - 1e-15])
                out = sim.advance(target, num.chunk_steps)
                self.timeseries = _concat(self.timeseries, sim.take_records())
                while snap_at and sim.clock >= snap_at[0]:
                    snap = _snapshot_from(sim.snapshot(), d.stress, self.opts["mu_f"], self.opts["repulsion"])
                    # the run's physics and k_n at the snapshot: a continuation from it keeps them
                    snap.meta["physics"] = snapshot_physics(self.params, sim.state()["kn"])
                    if not d.default_path:
                        snap.meta["clock"] = float(sim.clock)
                    self.snapshots.append(snap)
                    snap_at.pop(0)
                if bar is not None:  # the clock shown never passes the end (tqdm would warn)
                    el = _time.perf_counter() - t0
                    # the postfix first, without a refresh: one display per update (a bar written to a
                    # file showed every update twice); at the end the bar's close shows it, once
                    bar.set_postfix(steps_per_s=f"{(sim.state()['step'] - step0) / max(el, 1e-9):.0f}", refresh=False)
                    if sim.clock >= end:
                        bar.n = round(end, 6)
                    else:
                        bar.update(max(0.0, min(sim.clock, end) - bar.n))
                if out in ("jammed", "stalled"):
                    outcome = out
                    self.jam_criterion = "consecutive steps" if out == "jammed" else ""
                    break
                if window is not None and sim.clock < end and window.feed(sim.step, sim.time, sim.clock):
                    outcome, self.jam_criterion = "jammed", "window mean"
                    break
                if num.max_wall_s is not None and _time.perf_counter() - t0 >= num.max_wall_s:
                    outcome = "wall_limit"
                    break
                if sim.clock >= next_ckpt:  # a checkpoint is due (written only with a results file)
                    if self.writer is not None:
                        self.writer.checkpoint(self.timeseries, self._state(), self.snapshots)
                    next_ckpt = sim.clock + rec.checkpoint_every
        except KeyboardInterrupt:
            outcome = "interrupted"
            self.timeseries = _concat(self.timeseries, sim.take_records())
        finally:
            if bar is not None:
                bar.close()
        return outcome, _time.perf_counter() - t0, step0

    def _nothing_computed(self, summary: dict, outcome: str) -> SimulationResult | None:
        """A resumed run that took no step (its checkpoint was at the end asked for): the run
        that ran keeps its record. Its speed, parameters (integrator, disp_max, …) and, when
        nothing else changed, the whole file stay as they are: returns the stored result
        (``meta["unchanged"]``) when ``summary`` — recomputed from the stored rows — and
        ``outcome`` say nothing new; else None, with ``summary`` and the parameters to write set
        to the stored run's (a new ``transient`` rewrites the summary, nothing else)."""
        from .. import io

        stored = stored_run(self.desc.recording.results, self.desc.phi, self.desc.stress)
        if stored is None:  # no summary yet (killed before its last write): this call writes it
            return None
        summary["steps_per_second"] = float(stored.summary.get("steps_per_second", float("nan")))
        if stored.params:
            self.params = self.writer.params = stored.params
            for key in ("contact_resolution", "contact_step_ratio"):  # of the parameters that ran
                summary.pop(key, None)
            summary.update(contact_resolution(self.params, summary, self.timeseries))
        if outcome == stored.outcome and io.to_json(summary) == io.to_json(stored.summary):
            stored.meta["unchanged"] = True
            stored.meta["why_unchanged"] = "already at the end asked for"
            return stored
        return None

    def _finish(self, outcome: str, wall: float, step0: int) -> SimulationResult:
        """The summary and the result, written to the results file."""
        d, sim = self.desc, self.sim
        ckpt = self._state()
        sps = (int(ckpt["step"]) - step0) / wall if wall > 0 else float("nan")
        summary, proto_results = run_summary(d, self.proto, self.timeseries, ckpt, outcome, sps, sim)
        summary.update(contact_resolution(self.params, summary, self.timeseries))
        if outcome == "jammed":
            summary["jam_criterion"] = self.jam_criterion
        if int(ckpt["step"]) == step0 and self.writer is not None and not self.writer.replace:
            kept = self._nothing_computed(summary, outcome)
            if kept is not None:
                return kept
            sps = summary["steps_per_second"]
        window = float(summary.get("final_strain", 0.0)) - float(summary.get("transient", 0.0))
        if contacts_unresolved(summary) and window >= 1.0:  # a steady state's values
            import warnings

            warnings.warn(
                f"the explicit step ({self.params['integrator']}) does not resolve the contacts at this "
                f"stiffness: its time step is {summary.get('contact_step_ratio', float('nan')):.2g} x the contact "
                f"relaxation time (it overshoots above 1) and the largest overlap {summary['contact_resolution']:.2g} x disp_max "
                f"(below {CONTACT_RESOLUTION_MIN:g}), so contacts chatter and Z, the contact stress and eta_r "
                "may be wrong: use integrator='implicit', a smaller disp_max, or the stiffness rule's softer "
                "springs (docs/simulator.md, 'The rigid limit where friction sets in')",
                RuntimeWarning,
                stacklevel=2,
            )
        res = SimulationResult(
            self.timeseries,
            summary,
            self.snapshots,
            outcome,
            ckpt,
            self.params,
            sps,
            wall,
            meta={
                "timings_s": dict(zip(TIMING_PARTS, sim.timings()[0])),
                "symbolic_analyses": sim.timings()[1],
                "solve_counts": dict(sim.solve_counts()),
            },
        )
        if not d.default_path:
            res.protocol = {"description": self.proto.describe(), **proto_results}
        if self.writer is not None:
            self.writer.final(
                self.timeseries,
                ckpt,
                self.snapshots,
                summary,
                outcome,
                protocol=None if d.default_path else res.protocol,
            )
        return res


def _refuse_replacing(path, phi, stress) -> None:
    """The one rule (:mod:`forcespace.store.lineage`) for a new run without ``fresh``: a point of
    ``path`` that holds a run is not replaced (ParameterError naming it and the two options)."""
    import os

    from .. import io, store

    if not os.path.exists(path):
        return
    with io.open_results(path, "r") as f:
        try:
            point = io.point_group(f, phi, stress)
        except KeyError:
            return
        store.check_replace(
            point,
            fresh=False,
            how="pass resume=True to continue its run, or fresh=True (forcespace simulate --fresh) to replace it",
        )
