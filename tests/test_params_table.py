"""The engine owns the simulator's parameter table (issue 33): the binding hands it over as data
(ranges as rules, relational ends included), and Python names a parameter only where it must."""

from __future__ import annotations

import ast
import pathlib

import pytest

import forcespace as fs
from forcespace import _core, params
from forcespace.cli import flowcurve as flowcurve_cli
from forcespace.cli import simulate as simulate_cli

PACKAGE = pathlib.Path(fs.__file__).parent

#: Where python/forcespace may name an engine keyword as a string literal (docstrings aside), and
#: why. Every other place reads names from the table (forcespace.params). ``stress``, ``phi`` and
#: ``n`` are left out of the search: they are also the coordinates of a point and the size of a
#: system everywhere in the results file, not only the simulator's parameters.
ALLOWED = {
    # the commands' ENGINE_OPTIONS (read from the modules: the list cannot drift from them):
    # which engine parameters each command offers as options (their flags, types and help from
    # the table); simulate's report names the jamming criterion and --kn's help the default
    # max_overlap
    "cli/simulate.py": {*simulate_cli.ENGINE_OPTIONS, "max_overlap", "jam_steps", "jam_eta"},
    "cli/flowcurve.py": set(flowcurve_cli.ENGINE_OPTIONS),
    # [simulation.extra]'s `kn` is kn_fixed; [montecarlo] threads is the Monte Carlo's, a homonym
    "config.py": {"kn_fixed", "threads"},
    # the live check continues a stored run at the snapshot's k_n, on its own threads
    "pipeline/live.py": {"kn_initial", "kn_fixed", "threads"},
    # the user's `kn` is kn_fixed; the stiffness rule frozen at the transient; record_every is
    # the Recording's field; threads cannot change the results (not recorded)
    "run/description.py": {"kn_fixed", "min_overlap", "stiffness_freeze_strain", "record_every", "threads"},
    # the step's inputs the run itself reads: forces it splits, jamming it watches, the message
    # of an unresolved step
    "run/execute.py": {"repulsion", "dashpot", "jam_eta", "jam_steps", "mu_f", "integrator"},
    "run/physics.py": {"kn_fixed"},  # a snapshot's k_n: the fixed one if the run had one
    # FIRST_STIFFNESS_RULE: the values of the rule that was the default until 2026-12-25 (the
    # table holds today's defaults; that rule's runs are reproduced with these)
    "params.py": {"min_overlap", "max_overlap", "integrator"},
    # values of old files written before a parameter existed; the relaxation time not used by
    # the other dashpot
    "run/results.py": {"dashpot", "rotation_stresslet", "min_overlap", "kn_min", "contact_relaxation_time"},
    # a continuation's stiffness: fixed, or the rule's at the snapshot, frozen if it was
    "run/start.py": {"kn_fixed", "kn_initial", "stiffness_freeze_strain"},
    # the summary's accuracy notes read the integrator, disp_max and the dashpot's time;
    # max_overlap there is the time-series column (the measured largest overlap), a homonym
    "run/summary.py": {"integrator", "disp_max", "dashpot", "contact_relaxation_time", "max_overlap"},
    # homonyms: the time-series column max_overlap; force components named repulsion and
    # dashpot; the pair-correlation range h_max
    "trajectory.py": {"max_overlap"},
    "store/reference.py": {"max_overlap"},
    "snapshot.py": {"repulsion"},
    "tiling.py": {"repulsion"},
    "demo.py": {"repulsion"},
    "lfdem.py": {"dashpot", "repulsion"},
    "pipeline/stages.py": {"h_max"},
}


def _literals(path: pathlib.Path, names: set[str]) -> set[str]:
    """The string constants of ``path`` that are one of ``names``, docstrings left out."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    docs = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                docs.add(id(first.value))
    return {
        n.value
        for n in ast.walk(tree)
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and n.value in names and id(n) not in docs
    }


def test_no_parameter_name_is_written_outside_the_table_and_the_listed_places():
    names = set(params.ENGINE_KEYWORDS)
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        lits = _literals(path, names)
        if lits:
            found[path.relative_to(PACKAGE).as_posix()] = lits
    extra = {f: sorted(v - ALLOWED.get(f, set())) for f, v in found.items() if v - ALLOWED.get(f, set())}
    assert not extra, f"parameter names written as literals (read them from forcespace.params): {extra}"
    stale = {f: sorted(v - found.get(f, set())) for f, v in ALLOWED.items() if v - found.get(f, set())}
    assert not stale, f"allowed literals no longer there (shrink ALLOWED): {stale}"


def test_the_search_finds_a_literal(tmp_path):
    # the test above can fail: a name as a dict key is found, the same words in a docstring are not
    src = tmp_path / "probe.py"
    src.write_text('"""delta and skin."""\nX = {"skin": 1}\n', encoding="utf-8")
    assert _literals(src, {"skin", "delta"}) == {"skin"}


def test_min_overlap_max_is_relational_to_max_overlap():
    row = _core.simulator_parameters()["min_overlap"]
    assert (row["max"], row["max_of"], row["max_factor"], row["max_inclusive"]) == (None, "max_overlap", 0.9, False)
    assert (row["min"], row["min_inclusive"], row["min_of"]) == (0.0, True, None)
    assert row["allowed"] == "0 <= min_overlap < 0.9 max_overlap (0: k_n never softened)"
    p = params.PARAMETERS["min_overlap"]
    assert p.max is None and p.max_of == "max_overlap" and p.max_factor == 0.9
    # the other relational ends, and constant ones
    kn_min = params.PARAMETERS["kn_min"]
    assert (kn_min.max_of, kn_min.max_factor, kn_min.max_inclusive) == ("kn_initial", 1.0, True)
    refactor = params.PARAMETERS["factor_reuse_refactor_iter"]
    assert (refactor.min, refactor.max_of) == (1.0, "factor_reuse_max_iter")
    assert params.PARAMETERS["h_max"].max_of is None and params.PARAMETERS["h_max"].max == 2.0


def test_the_engine_checks_the_relational_end_with_the_other_parameter_in_force():
    # 0.9 · 0.01 (the default max_overlap) = 0.009: refused before anything runs, with the
    # engine's message; 0.9 · 0.03 = 0.027 with max_overlap = 0.03 (0.009 itself is allowed in
    # floating point: 0.9 · 0.01 = 0.009000000000000001)
    kw = dict(phi=0.78, stress=10.0, n=40, strain=0.01, progress=False, check_only=True)
    assert params.PARAMETERS["max_overlap"].default == 0.01
    with pytest.raises(
        fs.ParameterError, match=r"min_overlap = 0.0091 is out of range: 0 <= min_overlap < 0.9 max_overlap"
    ):
        fs.simulate(min_overlap=0.0091, **kw)
    fs.simulate(min_overlap=0.0089, **kw)
    with pytest.raises(fs.ParameterError, match=r"min_overlap = 0.027 is out of range"):
        fs.simulate(min_overlap=0.027, max_overlap=0.03, **kw)
    fs.simulate(min_overlap=0.026, max_overlap=0.03, **kw)
    fs.simulate(min_overlap=0.05, max_overlap=0.1, **kw)  # the end follows max_overlap
    fs.simulate(min_overlap=0.5, kn=100.0, **kw)  # a fixed stiffness: no overlap band


def test_every_row_has_a_kind_a_resume_rule_and_a_home():
    for name, p in params.PARAMETERS.items():
        assert p.kind in ("physics", "numerics", "recording"), name
        assert p.resume in ("fixed", "free"), name
        assert p.home in ("params", "simulation", "stress", "packing"), name
        assert p.doc and p.units is not None, name
        if p.resume == "free":
            assert p.kind != "physics" or name in ("kn_initial", "stiffness_freeze_strain"), name
    assert params.keywords_of("recording") == ("record_every",)
    assert set(params.keywords_of("physics")) | set(params.keywords_of("numerics")) | {"record_every"} == set(
        params.ENGINE_KEYWORDS
    )
    with pytest.raises(fs.ParameterError, match="unknown kind"):
        params.keywords_of("protocol")
