//! The simulator's parameter table: every parameter of a run written once — its keyword, type,
//! default, allowed range (one rule that both checks a value and says what is allowed), units,
//! one line of description, kind (physics, numerics, recording) and resume rule (fixed on a
//! resume, or free). [`Params::validate`] checks the table's ranges, the packing
//! ([`crate::packing`]) and [`crate::Simulation::new`] check theirs from it, and the binding
//! (`forcespace._core.simulator_parameters`) hands it to Python as data: `forcespace.params`,
//! `forcespace.simulate`, the resume check, the CLI and the TOML configuration read it there.

use crate::error::SimError;
use crate::packing::{N_MAX, PHI_MAX};
use crate::params::{Dashpot, DtRule, Integrator, Params, RotationStresslet, Stiffness};

/// Strain between time-series rows when the caller gives none (a run option of
/// [`crate::Simulation::new`], not of [`Params`]).
pub const RECORD_EVERY_DEFAULT: f64 = 0.01;

/// A parameter's value as a caller gives it (a word borrowed for `'a`; the table's own
/// values, its defaults, are `Value<'static>`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value<'a> {
    /// A real number.
    Float(f64),
    /// A non-negative integer.
    Int(u64),
    /// A switch.
    Bool(bool),
    /// A word: one of those of [`ParamType::Choice`] (a setter refuses any other).
    Text(&'a str),
    /// No value: the parameter is not in force (e.g. `kn_fixed` under the automatic stiffness),
    /// or has no default (required).
    Unset,
}

impl Value<'_> {
    /// The number (an integer as a float), None for the other kinds.
    pub fn number(self) -> Option<f64> {
        match self {
            Value::Float(x) => Some(x),
            Value::Int(k) => Some(k as f64),
            _ => None,
        }
    }
}

/// The type of a parameter's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamType {
    /// A float.
    Float,
    /// A float or None (None: the engine's automatic choice).
    OptionalFloat,
    /// A non-negative integer.
    Int,
    /// A boolean.
    Bool,
    /// One of the listed words.
    Choice(&'static [&'static str]),
}

impl ParamType {
    /// Its name as the binding reports it (`float`, `float or None`, `int`, `bool`, `str`).
    pub fn name(&self) -> &'static str {
        match self {
            ParamType::Float => "float",
            ParamType::OptionalFloat => "float or None",
            ParamType::Int => "int",
            ParamType::Bool => "bool",
            ParamType::Choice(_) => "str",
        }
    }
}

/// What a parameter is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// The system and its physics: the suspension, its contact model, the stiffness rule.
    Physics,
    /// How the engine integrates and when it stops: a different value gives the same physics
    /// to the integrator's accuracy.
    Numerics,
    /// What the run records.
    Recording,
}

impl ParamKind {
    /// `physics`, `numerics` or `recording`.
    pub fn name(&self) -> &'static str {
        match self {
            ParamKind::Physics => "physics",
            ParamKind::Numerics => "numerics",
            ParamKind::Recording => "recording",
        }
    }
}

/// Whether a run resumed from a checkpoint may give a parameter differently.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resume {
    /// Must equal the checkpoint's (the physics of the trajectory being continued).
    Fixed,
    /// May change on a resume.
    Free,
}

impl Resume {
    /// `fixed` or `free`.
    pub fn name(&self) -> &'static str {
        match self {
            Resume::Fixed => "fixed",
            Resume::Free => "free",
        }
    }
}

/// One end of an allowed interval: a number, or a multiple of another parameter's value (a
/// relational rule, e.g. `min_overlap < 0.9 max_overlap`; it holds whenever that parameter is
/// not in force).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Limit {
    /// A constant.
    Value(f64),
    /// `factor` times the value of the parameter `of` (its table name).
    Times {
        /// The multiple.
        factor: f64,
        /// The other parameter's name in the table.
        of: &'static str,
    },
}

/// An end of an interval and whether the end itself is allowed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// Where the interval ends.
    pub limit: Limit,
    /// Whether a value equal to the limit is allowed.
    pub inclusive: bool,
}

/// The allowed values of a number: a finite value in an interval, each end optional. It checks a
/// value ([`Range::contains`]) and says what is allowed ([`Range::text`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// The lower end (None: unbounded below).
    pub lo: Option<Bound>,
    /// The upper end (None: unbounded above).
    pub hi: Option<Bound>,
    /// The words of a range without either end (e.g. "a finite strain, or None (never
    /// frozen)"); None: the interval said as `lo < name <= hi`.
    pub words: Option<&'static str>,
    /// What follows the range in parentheses (units, the meaning of 0), or None.
    pub note: Option<&'static str>,
}

/// `x` as the range texts write it: integers plainly, small numbers in exponent form (`1e-4`).
fn number_text(x: f64) -> String {
    if x == x.trunc() && x.abs() < 1e15 {
        format!("{}", x as i64)
    } else if x.abs() < 1e-3 {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

impl Bound {
    const fn open(x: f64) -> Option<Bound> {
        Some(Bound { limit: Limit::Value(x), inclusive: false })
    }

    const fn closed(x: f64) -> Option<Bound> {
        Some(Bound { limit: Limit::Value(x), inclusive: true })
    }

    /// The limit's value: `other(of)` scaled for a relational one (None when the other
    /// parameter is not in force).
    fn value(&self, other: &dyn Fn(&str) -> Option<f64>) -> Option<f64> {
        match self.limit {
            Limit::Value(x) => Some(x),
            Limit::Times { factor, of } => other(of).map(|v| factor * v),
        }
    }

    fn text(&self) -> String {
        match self.limit {
            Limit::Value(x) => number_text(x),
            Limit::Times { factor: 1.0, of } => of.to_string(),
            Limit::Times { factor, of } => format!("{} {of}", number_text(factor)),
        }
    }
}

impl Range {
    /// Any finite value (checked finite; said as `words`).
    const fn finite(words: &'static str) -> Range {
        Range { lo: None, hi: None, words: Some(words), note: None }
    }

    const fn between(lo: Option<Bound>, hi: Option<Bound>) -> Range {
        Range { lo, hi, words: None, note: None }
    }

    const fn with_note(self, note: &'static str) -> Range {
        Range { note: Some(note), ..self }
    }

    /// Whether `value` is finite and within the range; `other(name)` gives the value of
    /// another parameter for a relational end (None: not in force, the end holds).
    pub fn contains(&self, value: f64, other: &dyn Fn(&str) -> Option<f64>) -> bool {
        if !value.is_finite() {
            return false;
        }
        let lo_ok =
            self.lo.is_none_or(|b| b.value(other).is_none_or(|x| if b.inclusive { value >= x } else { value > x }));
        let hi_ok =
            self.hi.is_none_or(|b| b.value(other).is_none_or(|x| if b.inclusive { value <= x } else { value < x }));
        lo_ok && hi_ok
    }

    /// The allowed range in words, the parameter named `label`: `0 < h_max <= 2`,
    /// `mu_f >= 0`, `0 <= min_overlap < 0.9 max_overlap (0: k_n never softened)`.
    pub fn text(&self, label: &str) -> String {
        let op = |b: &Bound| if b.inclusive { "<=" } else { "<" };
        let core = match (self.words, self.lo, self.hi) {
            (Some(w), _, _) => w.to_string(),
            (None, Some(lo), Some(hi)) => format!("{} {} {label} {} {}", lo.text(), op(&lo), op(&hi), hi.text()),
            (None, Some(lo), None) => format!("{label} {} {}", if lo.inclusive { ">=" } else { ">" }, lo.text()),
            (None, None, Some(hi)) => format!("{label} {} {}", op(&hi), hi.text()),
            (None, None, None) => "finite".to_string(),
        };
        match self.note {
            Some(n) => format!("{core} ({n})"),
            None => core,
        }
    }
}

/// The value of a parameter that is a field of [`Params`] ([`Value::Unset`]: not in force).
pub type Getter = fn(&Params) -> Value<'static>;

/// Sets a parameter that is a field of [`Params`] from a value of the parameter's type; a word
/// that is not one of a choice's is [`SimError::NotAChoice`] (naming the parameter and its
/// words), and leaves the `Params` as they were.
pub type Setter = fn(&mut Params, Value<'_>) -> Result<(), SimError>;

/// Where a parameter lives.
#[derive(Debug, Clone, Copy)]
pub enum Home {
    /// A field of [`Params`] given as a keyword: read from a `Params`, set on one, checked by
    /// [`Params::validate`].
    Field {
        /// Its value in a `Params` ([`Value::Unset`]: not in force there).
        get: Getter,
        /// Sets it ([`Setter`]).
        set: Setter,
    },
    /// [`Params::stress`]: given on its own (no default), checked by [`Params::validate`].
    Stress,
    /// An argument of the random packing ([`crate::packing::random_packing`]), checked there;
    /// no default.
    Packing,
    /// An argument of [`crate::Simulation::new`] beside [`Params`], checked there; its default.
    Simulation(Value<'static>),
}

impl Home {
    /// `params`, `stress`, `packing` or `simulation`.
    pub fn name(&self) -> &'static str {
        match self {
            Home::Field { .. } => "params",
            Home::Stress => "stress",
            Home::Packing => "packing",
            Home::Simulation(_) => "simulation",
        }
    }
}

/// One parameter of the simulator.
#[derive(Debug, Clone, Copy)]
pub struct Param {
    /// Its keyword (`forcespace.simulate`'s).
    pub name: &'static str,
    /// Its name in range messages (the engine's spelling: `lambda` for `lambda_`, `kn` for
    /// both stiffness keywords).
    pub label: &'static str,
    /// The type of its value.
    pub ty: ParamType,
    /// Its allowed values (None: every value of its type).
    pub range: Option<Range>,
    /// Units (docs/conventions.md); "1": dimensionless, "": not a number.
    pub units: &'static str,
    /// One line of description.
    pub doc: &'static str,
    /// What it is about.
    pub kind: ParamKind,
    /// Whether a resume may change it.
    pub resume: Resume,
    /// Where it lives.
    pub home: Home,
}

impl Param {
    /// Its default at the parameters `base` (`Params::new(stress)`; [`Value::Unset`]:
    /// required, or the engine's choice).
    pub fn default_at(&self, base: &Params) -> Value<'static> {
        match self.home {
            Home::Field { get, .. } => get(base),
            Home::Stress | Home::Packing => Value::Unset,
            Home::Simulation(v) => v,
        }
    }

    /// Its allowed range in words, or None when it has none.
    pub fn allowed(&self) -> Option<String> {
        self.range.map(|r| r.text(self.label))
    }

    /// `Ok` when `value` is in the range, else the error naming the parameter and the range;
    /// `other` gives other parameters' values for a relational end (None: not in force).
    pub fn check_number(&self, value: f64, other: &dyn Fn(&str) -> Option<f64>) -> Result<(), SimError> {
        match self.range {
            Some(r) if !r.contains(value, other) => {
                Err(SimError::OutOfRange { name: self.label, value, allowed: r.text(self.label) })
            }
            _ => Ok(()),
        }
    }

    /// [`Param::check_number`] of a parameter without relational ends.
    pub fn check_value(&self, value: f64) -> Result<(), SimError> {
        self.check_number(value, &|_| None)
    }

    /// Its check in `p` (nothing when it is not in force there or not a number).
    fn check_in(&self, p: &Params) -> Result<(), SimError> {
        let value = match self.home {
            Home::Field { get, .. } => get(p),
            Home::Stress => Value::Float(p.stress),
            Home::Packing | Home::Simulation(_) => return Ok(()),
        };
        match value.number() {
            Some(x) => self.check_number(x, &|of| param(of).and_then(|q| q.value_in(p)).and_then(Value::number)),
            None => Ok(()),
        }
    }

    /// Its value in `p` (None: not a field of `Params`).
    fn value_in(&self, p: &Params) -> Option<Value<'static>> {
        match self.home {
            Home::Field { get, .. } => Some(get(p)),
            Home::Stress => Some(Value::Float(p.stress)),
            Home::Packing | Home::Simulation(_) => None,
        }
    }
}

/// The parameter `name` of [`PARAMETERS`].
pub fn param(name: &str) -> Option<&'static Param> {
    PARAMETERS.iter().find(|p| p.name == name)
}

/// The parameter `name` of [`PARAMETERS`], which the engine's own code names (a typo there is a
/// bug: this panics).
pub(crate) fn known(name: &str) -> &'static Param {
    param(name).unwrap_or_else(|| panic!("{name} is not in the parameter table"))
}

/// Checks every range of [`PARAMETERS`] that lives in `p`, in the table's order; the first
/// failure names the parameter and its range ([`Params::validate`]).
pub(crate) fn validate(p: &Params) -> Result<(), SimError> {
    PARAMETERS.iter().try_for_each(|q| q.check_in(p))
}

const DASHPOTS: &[&str] = &["relaxation", "lubrication"];

fn float(v: Value) -> f64 {
    match v {
        Value::Float(x) => x,
        _ => unreachable!("checked by the parameter's type"),
    }
}

fn int(v: Value) -> u64 {
    match v {
        Value::Int(x) => x,
        _ => unreachable!("checked by the parameter's type"),
    }
}

/// Stores `x` in `field`: the set of a plain field.
fn put<T>(field: &mut T, x: T) -> Result<(), SimError> {
    *field = x;
    Ok(())
}

/// The error of choice `name` (words `choices`) given `v`.
fn not_a_choice(name: &'static str, choices: &'static [&'static str], v: Value) -> SimError {
    let got = match v {
        Value::Text(t) => t.to_string(),
        other => format!("{other:?}"),
    };
    SimError::NotAChoice { name, got, choices }
}

fn auto_fields(p: &mut Params) -> Option<(&mut f64, &mut f64, &mut u64)> {
    match &mut p.stiffness {
        Stiffness::Auto { kn, max_overlap, window } => Some((kn, max_overlap, window)),
        Stiffness::Fixed(_) => None,
    }
}

const POSITIVE: Range = Range::between(Bound::open(0.0), None);
const NON_NEGATIVE: Range = Range::between(Bound::closed(0.0), None);
const AT_LEAST_ONE: Range = Range::between(Bound::closed(1.0), None);

/// A physics parameter fixed on a resume.
const fn physics(
    name: &'static str,
    ty: ParamType,
    range: Option<Range>,
    units: &'static str,
    doc: &'static str,
    get: Getter,
    set: Setter,
) -> Param {
    Param {
        name,
        label: name,
        ty,
        range,
        units,
        doc,
        kind: ParamKind::Physics,
        resume: Resume::Fixed,
        home: Home::Field { get, set },
    }
}

/// A numerics parameter (free on a resume).
const fn numerics(
    name: &'static str,
    ty: ParamType,
    range: Option<Range>,
    units: &'static str,
    doc: &'static str,
    get: Getter,
    set: Setter,
) -> Param {
    Param {
        name,
        label: name,
        ty,
        range,
        units,
        doc,
        kind: ParamKind::Numerics,
        resume: Resume::Free,
        home: Home::Field { get, set },
    }
}

/// The entry of an enum-valued parameter: `choice!(numerics, "integrator", "doc",
/// integrator { "pc" => Integrator::PredictorCorrector, ... })` is `numerics` (or `physics`) of a
/// [`ParamType::Choice`] of the words, whose get says the word of the field's variant and whose
/// set stores the variant of a word (any other is [`SimError::NotAChoice`], naming the
/// parameter and the words). Each word is written once with its variant. (The dashpot is
/// written out: its variants carry data, and its set keeps a relaxation time.)
macro_rules! choice {
    ($kind:ident, $name:literal, $doc:expr, $field:ident { $($word:literal => $variant:path),+ $(,)? }) => {
        $kind(
            $name,
            ParamType::Choice(&[$($word),+]),
            None,
            "",
            $doc,
            |p| Value::Text(match p.$field {
                $($variant => $word,)+
            }),
            |p, v| {
                p.$field = match v {
                    $(Value::Text($word) => $variant,)+
                    other => return Err(not_a_choice($name, &[$($word),+], other)),
                };
                Ok(())
            },
        )
    };
}

/// Every parameter of a run: first the system's (`stress`, `phi`, `n`), then the keywords of
/// [`Params`] in the order they are applied (`kn_fixed` after the automatic stiffness's: it
/// replaces it), last `record_every`. The order of the keywords is the order of the engine's
/// keywords in Python (`forcespace.params.ENGINE_KEYWORDS`) and of [`Params::validate`]'s checks.
pub static PARAMETERS: &[Param] = &[
    Param {
        name: "stress",
        label: "stress",
        ty: ParamType::Float,
        range: Some(POSITIVE.with_note("units of sigma0")),
        units: "sigma0",
        doc: "imposed shear stress σ_xy",
        kind: ParamKind::Physics,
        resume: Resume::Fixed,
        home: Home::Stress,
    },
    Param {
        name: "phi",
        label: "phi",
        ty: ParamType::Float,
        range: Some(Range::between(Bound::open(0.0), Bound::closed(PHI_MAX))),
        units: "1",
        doc: "area fraction of the random packing",
        kind: ParamKind::Physics,
        resume: Resume::Fixed,
        home: Home::Packing,
    },
    Param {
        name: "n",
        label: "n",
        ty: ParamType::Int,
        range: Some(
            Range::between(Bound::closed(2.0), Bound::closed(N_MAX as f64))
                .with_note("about 10 KB of memory per particle"),
        ),
        units: "1",
        doc: "number of particles",
        kind: ParamKind::Physics,
        resume: Resume::Fixed,
        home: Home::Packing,
    },
    physics(
        "delta",
        ParamType::Float,
        Some(Range::between(Bound::open(0.0), Bound::open(1.0))),
        "1",
        "lubrication regularization δ of the reduced gap",
        |p| Value::Float(p.delta),
        |p, v| put(&mut p.delta, float(v)),
    ),
    physics(
        "h_max",
        ParamType::Float,
        Some(Range::between(Bound::open(0.0), Bound::closed(2.0))),
        "1",
        "lubrication range: pairs with reduced gap h <= h_max",
        |p| Value::Float(p.h_max),
        |p, v| put(&mut p.h_max, float(v)),
    ),
    physics(
        "repulsion",
        ParamType::Bool,
        None,
        "",
        "electrostatic (exponential) repulsion on/off",
        |p| Value::Bool(p.repulsion),
        |p, v| {
            if let Value::Bool(b) = v {
                p.repulsion = b
            }
            Ok(())
        },
    ),
    Param {
        label: "lambda",
        ..physics(
            "lambda_",
            ParamType::Float,
            Some(POSITIVE),
            "a",
            "Debye length λ of the repulsion",
            |p| Value::Float(p.lambda),
            |p, v| put(&mut p.lambda, float(v)),
        )
    },
    physics(
        "mu_f",
        ParamType::Float,
        Some(NON_NEGATIVE),
        "1",
        "friction coefficient (0: frictionless, no tangential springs)",
        |p| Value::Float(p.mu_f),
        |p, v| put(&mut p.mu_f, float(v)),
    ),
    physics(
        "kt_ratio",
        ParamType::Float,
        Some(NON_NEGATIVE),
        "1",
        "tangential over normal stiffness k_t/k_n",
        |p| Value::Float(p.kt_ratio),
        |p, v| put(&mut p.kt_ratio, float(v)),
    ),
    Param {
        label: "kn",
        // the checkpoint carries the current k_n: the starting one has no effect on a resume
        resume: Resume::Free,
        ..physics(
            "kn_initial",
            ParamType::OptionalFloat,
            Some(POSITIVE),
            "F0/a",
            "starting normal stiffness k_n of the automatic stiffness control",
            |p| match p.stiffness {
                Stiffness::Auto { kn, .. } => Value::Float(kn),
                Stiffness::Fixed(_) => Value::Unset,
            },
            |p, v| {
                if let (Value::Float(x), Some((kn, _, _))) = (v, auto_fields(p)) {
                    *kn = x
                }
                Ok(())
            },
        )
    },
    physics(
        "max_overlap",
        ParamType::Float,
        Some(Range::between(Bound::open(0.0), Bound::open(1.0))),
        "1",
        "largest overlap (reduced, -h) the automatic stiffness allows",
        |p| match p.stiffness {
            Stiffness::Auto { max_overlap, .. } => Value::Float(max_overlap),
            Stiffness::Fixed(_) => Value::Unset,
        },
        |p, v| {
            if let Some((_, m, _)) = auto_fields(p) {
                *m = float(v)
            }
            Ok(())
        },
    ),
    physics(
        "stiffness_window",
        ParamType::Int,
        Some(AT_LEAST_ONE),
        "steps",
        "steps between checks of the automatic stiffness",
        |p| match p.stiffness {
            Stiffness::Auto { window, .. } => Value::Int(window),
            Stiffness::Fixed(_) => Value::Unset,
        },
        |p, v| {
            if let Some((_, _, w)) = auto_fields(p) {
                *w = int(v)
            }
            Ok(())
        },
    ),
    physics(
        "min_overlap",
        ParamType::Float,
        Some(
            Range::between(
                Bound::closed(0.0),
                Some(Bound { limit: Limit::Times { factor: 0.9, of: "max_overlap" }, inclusive: false }),
            )
            .with_note("0: k_n never softened"),
        ),
        "1",
        "lower end of the automatic stiffness's overlap band: k_n is softened while the largest overlap stays \
         below it (0: never softened)",
        |p| Value::Float(p.min_overlap),
        |p, v| put(&mut p.min_overlap, float(v)),
    ),
    physics(
        "kn_min",
        ParamType::Float,
        Some(
            Range::between(
                Bound::closed(0.0),
                Some(Bound { limit: Limit::Times { factor: 1.0, of: "kn_initial" }, inclusive: true }),
            )
            .with_note("F0/a; 0: no floor"),
        ),
        "F0/a",
        "floor of the automatic stiffness: softening never takes k_n below it (0: no floor)",
        |p| Value::Float(p.kn_min),
        |p, v| put(&mut p.kn_min, float(v)),
    ),
    Param {
        // its default is the run's transient: a resume to a longer strain moves it with the
        // statistics window (forcespace.run.results)
        resume: Resume::Free,
        ..physics(
            "stiffness_freeze_strain",
            ParamType::OptionalFloat,
            Some(Range::finite("a finite strain, or None (never frozen)")),
            "1",
            "strain from which the automatic stiffness stops adapting (None: never)",
            |p| p.stiffness_freeze_strain.map_or(Value::Unset, Value::Float),
            |p, v| {
                if let Value::Float(x) = v {
                    p.stiffness_freeze_strain = Some(x)
                }
                Ok(())
            },
        )
    },
    Param {
        label: "kn",
        ..physics(
            "kn_fixed",
            ParamType::OptionalFloat,
            Some(POSITIVE),
            "F0/a",
            "fixed normal stiffness k_n for the whole run (None: automatic)",
            |p| match p.stiffness {
                Stiffness::Fixed(kn) => Value::Float(kn),
                Stiffness::Auto { .. } => Value::Unset,
            },
            |p, v| {
                if let Value::Float(x) = v {
                    p.stiffness = Stiffness::Fixed(x)
                }
                Ok(())
            },
        )
    },
    choice!(
        numerics,
        "integrator",
        "time integrator: euler (explicit), pc (predictor-corrector) or implicit (backward Euler for the contact \
         springs)",
        integrator {
            "pc" => Integrator::PredictorCorrector,
            "euler" => Integrator::Euler,
            "implicit" => Integrator::Implicit,
        }
    ),
    numerics(
        "disp_max",
        ParamType::Float,
        Some(Range::between(Bound::open(0.0), Bound::closed(0.1))),
        "a",
        "largest non-affine displacement and strain per step",
        |p| Value::Float(p.disp_max),
        |p, v| put(&mut p.disp_max, float(v)),
    ),
    numerics(
        "dt_max",
        ParamType::Float,
        Some(POSITIVE),
        "6*pi*eta0*a^2/F0",
        "largest time step",
        |p| Value::Float(p.dt_max),
        |p, v| put(&mut p.dt_max, float(v)),
    ),
    numerics(
        "skin",
        ParamType::Float,
        Some(Range::between(Bound::closed(0.0), Bound::closed(1.0))),
        "a",
        "Verlet skin of the matrix pattern",
        |p| Value::Float(p.skin),
        |p, v| put(&mut p.skin, float(v)),
    ),
    numerics(
        "jam_eta",
        ParamType::Float,
        Some(Range::between(Bound::open(1.0), None)),
        "eta0",
        "shear jamming: viscosity above which a step counts as jammed",
        |p| Value::Float(p.jam_eta),
        |p, v| put(&mut p.jam_eta, float(v)),
    ),
    numerics(
        "jam_steps",
        ParamType::Int,
        Some(AT_LEAST_ONE),
        "steps",
        "shear jamming: consecutive jammed steps that end the run",
        |p| Value::Int(p.jam_steps),
        |p, v| put(&mut p.jam_steps, int(v)),
    ),
    physics(
        "dashpot",
        ParamType::Choice(DASHPOTS),
        None,
        "",
        "contact dashpot: relaxation (LF_DEM's contact relaxation time) or lubrication (frozen at contact)",
        |p| {
            Value::Text(match p.dashpot {
                Dashpot::Relaxation { .. } => "relaxation",
                Dashpot::Lubrication => "lubrication",
            })
        },
        |p, v| {
            p.dashpot = match (v, p.dashpot) {
                (Value::Text("lubrication"), _) => Dashpot::Lubrication,
                (Value::Text("relaxation"), Dashpot::Relaxation { time }) => Dashpot::Relaxation { time },
                // back to the relaxation dashpot: the engine's default time
                (Value::Text("relaxation"), Dashpot::Lubrication) => Params::new(p.stress).dashpot,
                (other, _) => return Err(not_a_choice("dashpot", DASHPOTS, other)),
            };
            Ok(())
        },
    ),
    physics(
        "contact_relaxation_time",
        ParamType::Float,
        Some(Range::between(Bound::open(0.0), Bound::closed(1.0)).with_note("6*pi*eta0*a^2/F0")),
        "6*pi*eta0*a^2/F0",
        "contact relaxation time t_r of the relaxation dashpot",
        |p| match p.dashpot {
            Dashpot::Relaxation { time } => Value::Float(time),
            Dashpot::Lubrication => Value::Unset,
        },
        |p, v| {
            if let Dashpot::Relaxation { time } = &mut p.dashpot {
                *time = float(v)
            }
            Ok(())
        },
    ),
    choice!(
        numerics,
        "dt_rule",
        "time-step rule: lfdem (non-affine and sliding speeds), rim (rim speeds too) or lfdem-lagged (the sliding \
         speed of the previous step, as LF_DEM's code)",
        dt_rule {
            "lfdem" => DtRule::Lfdem,
            "rim" => DtRule::RimSpeed,
            "lfdem-lagged" => DtRule::LfdemLagged,
        }
    ),
    choice!(
        physics,
        "rotation_stresslet",
        "rotation term of the lubrication stresslet: yh (reciprocal theorem) or ym (LF_DEM's)",
        rotation_stresslet {
            "yh" => RotationStresslet::Yh,
            "ym" => RotationStresslet::Ym,
        }
    ),
    numerics(
        "min_shear_rate",
        ParamType::Float,
        Some(NON_NEGATIVE.with_note("0: off")),
        "F0/(6*pi*eta0*a^2)",
        "a run whose shear rate stays below this for jam_steps steps ends as stalled (0: off)",
        |p| Value::Float(p.min_shear_rate),
        |p, v| put(&mut p.min_shear_rate, float(v)),
    ),
    numerics(
        "threads",
        ParamType::Int,
        Some(Range::between(Bound::closed(1.0), Bound::closed(256.0))),
        "",
        "threads of the per-pair work and the factorization (results bitwise identical for any count)",
        |p| Value::Int(p.threads as u64),
        |p, v| put(&mut p.threads, int(v) as usize),
    ),
    numerics(
        "factor_reuse_tol",
        ParamType::Float,
        Some(Range::between(Bound::closed(0.0), Bound::closed(1e-4)).with_note("0: off; a relative residual")),
        "1",
        "factorization reuse: conjugate gradients preconditioned with the last factorization, to this relative \
         residual per solve (0: off, a factorization every evaluation)",
        |p| Value::Float(p.factor_reuse_tol),
        |p, v| put(&mut p.factor_reuse_tol, float(v)),
    ),
    numerics(
        "factor_reuse_max_iter",
        ParamType::Int,
        Some(Range::between(Bound::closed(1.0), Bound::closed(1000.0))),
        "iterations",
        "factorization reuse: iterations before a solve is redone by a factorization",
        |p| Value::Int(p.factor_reuse_max_iter),
        |p, v| put(&mut p.factor_reuse_max_iter, int(v)),
    ),
    numerics(
        "factor_reuse_refactor_iter",
        ParamType::Int,
        Some(Range::between(
            Bound::closed(1.0),
            Some(Bound { limit: Limit::Times { factor: 1.0, of: "factor_reuse_max_iter" }, inclusive: true }),
        )),
        "iterations",
        "factorization reuse: a solve that took more iterations refactorizes at the next evaluation",
        |p| Value::Int(p.factor_reuse_refactor_iter),
        |p, v| put(&mut p.factor_reuse_refactor_iter, int(v)),
    ),
    Param {
        name: "record_every",
        label: "record_every",
        ty: ParamType::Float,
        range: Some(POSITIVE),
        units: "1",
        doc: "strain between time-series rows",
        kind: ParamKind::Recording,
        resume: Resume::Free,
        home: Home::Simulation(Value::Float(RECORD_EVERY_DEFAULT)),
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    fn none(_: &str) -> Option<f64> {
        None
    }

    #[test]
    fn intervals_check_their_ends_and_say_them() {
        let r = Range::between(Bound::open(0.0), Bound::closed(2.0));
        assert!(!r.contains(0.0, &none) && r.contains(1e-12, &none) && r.contains(2.0, &none));
        assert!(!r.contains(2.0 + 1e-12, &none) && !r.contains(f64::NAN, &none) && !r.contains(f64::INFINITY, &none));
        assert_eq!(r.text("h_max"), "0 < h_max <= 2");
        let r = Range::between(Bound::closed(0.0), Bound::open(1.0));
        assert!(r.contains(0.0, &none) && !r.contains(1.0, &none) && !r.contains(-1e-300, &none));
        assert_eq!(r.text("x"), "0 <= x < 1");
    }

    #[test]
    fn half_lines_say_the_lower_end_after_the_name() {
        assert_eq!(POSITIVE.text("dt_max"), "dt_max > 0");
        assert!(!POSITIVE.contains(0.0, &none) && POSITIVE.contains(f64::MIN_POSITIVE, &none));
        assert_eq!(NON_NEGATIVE.with_note("0: off").text("min_shear_rate"), "min_shear_rate >= 0 (0: off)");
        assert!(NON_NEGATIVE.contains(0.0, &none) && !NON_NEGATIVE.contains(-1e-300, &none));
        assert_eq!(AT_LEAST_ONE.text("jam_steps"), "jam_steps >= 1");
        assert!(!POSITIVE.contains(f64::INFINITY, &none));
    }

    #[test]
    fn numbers_are_written_as_the_messages_always_wrote_them() {
        assert_eq!(number_text(0.0), "0");
        assert_eq!(number_text(256.0), "256");
        assert_eq!(number_text(0.1), "0.1");
        assert_eq!(number_text(0.83), "0.83");
        assert_eq!(number_text(1e-4), "1e-4");
        assert_eq!(number_text(1e6), "1000000");
    }

    #[test]
    fn a_relational_end_scales_the_other_parameter_and_holds_when_it_is_not_in_force() {
        let r = known("min_overlap").range.unwrap();
        let max_overlap = |v: f64| move |of: &str| (of == "max_overlap").then_some(v);
        assert!(r.contains(0.026, &max_overlap(0.03)) && !r.contains(0.027, &max_overlap(0.03)));
        assert!(r.contains(0.08, &max_overlap(0.1)));
        assert!(r.contains(0.95, &none), "no automatic stiffness: no upper end");
        assert!(!r.contains(-0.01, &none));
        assert_eq!(r.text("min_overlap"), "0 <= min_overlap < 0.9 max_overlap (0: k_n never softened)");
        let r = known("kn_min").range.unwrap();
        assert_eq!(r.text("kn_min"), "0 <= kn_min <= kn_initial (F0/a; 0: no floor)");
        let kn = |of: &str| (of == "kn_initial").then_some(100.0);
        assert!(r.contains(100.0, &kn) && !r.contains(100.0 + 1e-12, &kn));
    }

    #[test]
    fn every_message_is_the_one_validate_always_gave() {
        let want = [
            ("stress", "stress > 0 (units of sigma0)"),
            ("phi", "0 < phi <= 0.83"),
            ("n", "2 <= n <= 1000000 (about 10 KB of memory per particle)"),
            ("delta", "0 < delta < 1"),
            ("h_max", "0 < h_max <= 2"),
            ("lambda_", "lambda > 0"),
            ("mu_f", "mu_f >= 0"),
            ("kt_ratio", "kt_ratio >= 0"),
            ("kn_initial", "kn > 0"),
            ("max_overlap", "0 < max_overlap < 1"),
            ("stiffness_window", "stiffness_window >= 1"),
            ("stiffness_freeze_strain", "a finite strain, or None (never frozen)"),
            ("kn_fixed", "kn > 0"),
            ("disp_max", "0 < disp_max <= 0.1"),
            ("dt_max", "dt_max > 0"),
            ("skin", "0 <= skin <= 1"),
            ("jam_eta", "jam_eta > 1"),
            ("jam_steps", "jam_steps >= 1"),
            ("contact_relaxation_time", "0 < contact_relaxation_time <= 1 (6*pi*eta0*a^2/F0)"),
            ("threads", "1 <= threads <= 256"),
            ("factor_reuse_tol", "0 <= factor_reuse_tol <= 1e-4 (0: off; a relative residual)"),
            ("factor_reuse_max_iter", "1 <= factor_reuse_max_iter <= 1000"),
            ("factor_reuse_refactor_iter", "1 <= factor_reuse_refactor_iter <= factor_reuse_max_iter"),
            ("record_every", "record_every > 0"),
        ];
        for (name, text) in want {
            assert_eq!(known(name).allowed().as_deref(), Some(text), "{name}");
        }
        for name in ["repulsion", "integrator", "dashpot", "dt_rule", "rotation_stresslet"] {
            assert_eq!(known(name).allowed(), None, "{name}");
        }
    }

    #[test]
    fn validate_names_the_parameter_with_the_tables_message() {
        let base = Params::new(1.0);
        assert!(base.validate().is_ok());
        let bad = |f: fn(&mut Params), name: &str, allowed: &str| {
            let mut p = base.clone();
            f(&mut p);
            match p.validate() {
                Err(SimError::OutOfRange { name: got, allowed: a, .. }) => {
                    assert_eq!((got, a.as_str()), (name, allowed))
                }
                other => panic!("{name}: {other:?}"),
            }
        };
        bad(|p| p.stress = 0.0, "stress", "stress > 0 (units of sigma0)");
        bad(|p| p.lambda = f64::NAN, "lambda", "lambda > 0");
        bad(|p| p.min_overlap = 0.027, "min_overlap", "0 <= min_overlap < 0.9 max_overlap (0: k_n never softened)");
        bad(|p| p.kn_min = 1000.5, "kn_min", "0 <= kn_min <= kn_initial (F0/a; 0: no floor)");
        bad(
            |p| p.stiffness_freeze_strain = Some(f64::INFINITY),
            "stiffness_freeze_strain",
            "a finite strain, or None (never frozen)",
        );
        bad(|p| p.stiffness = Stiffness::Fixed(0.0), "kn", "kn > 0");
        bad(|p| p.threads = 0, "threads", "1 <= threads <= 256");
        bad(
            |p| p.factor_reuse_refactor_iter = 9,
            "factor_reuse_refactor_iter",
            "1 <= factor_reuse_refactor_iter <= factor_reuse_max_iter",
        );
        // relational ends hold when the other parameter is not in force (a fixed stiffness)
        let mut p = base.clone();
        p.stiffness = Stiffness::Fixed(100.0);
        p.min_overlap = 0.5;
        p.kn_min = 1e9;
        assert!(p.validate().is_ok());
        // not in force: not checked (the lubrication dashpot has no relaxation time)
        let mut p = base.clone();
        p.dashpot = Dashpot::Lubrication;
        assert!(p.validate().is_ok());
    }

    #[test]
    fn names_are_unique_and_relational_ends_name_parameters_of_the_table() {
        for (k, p) in PARAMETERS.iter().enumerate() {
            assert!(PARAMETERS[..k].iter().all(|q| q.name != p.name), "{} twice", p.name);
            for b in p.range.iter().flat_map(|r| [r.lo, r.hi]).flatten() {
                if let Limit::Times { of, .. } = b.limit {
                    assert!(matches!(known(of).home, Home::Field { .. }), "{}: {of}", p.name);
                }
            }
        }
    }

    #[test]
    fn a_choice_takes_each_of_its_words_and_refuses_any_other_naming_itself_and_its_words() {
        let mut choices = 0;
        for q in PARAMETERS {
            let (ParamType::Choice(words), Home::Field { get, set }) = (q.ty, q.home) else { continue };
            choices += 1;
            let base = Params::new(1.0);
            let mut p = base.clone();
            for &w in words.iter().chain(words.iter().rev()) {
                set(&mut p, Value::Text(w)).unwrap();
                assert_eq!(get(&p), Value::Text(w), "{}", q.name);
            }
            // back at the default's word, the parameters are the defaults again (the dashpot's
            // relaxation time included)
            set(&mut p, get(&base)).unwrap();
            assert_eq!(p, base, "{}", q.name);
            for bad in [Value::Text("bogus"), Value::Text(""), Value::Float(1.0)] {
                let err = set(&mut p, bad).unwrap_err();
                assert!(matches!(err, SimError::NotAChoice { name, choices: c, .. } if name == q.name && c == words));
                assert_eq!(p, base, "{}: changed by a refused value", q.name);
            }
        }
        assert_eq!(choices, 4, "integrator, dashpot, dt_rule, rotation_stresslet");
        let Home::Field { set, .. } = known("integrator").home else { unreachable!("a field") };
        let err = set(&mut Params::new(1.0), Value::Text("rk4")).unwrap_err();
        assert_eq!(err.to_string(), "integrator must be one of pc, euler, implicit, got \"rk4\"");
    }

    #[test]
    fn defaults_are_those_of_params_new() {
        let p = Params::new(10.0);
        assert_eq!(known("kn_initial").default_at(&p), Value::Float(1e4));
        assert_eq!(known("kn_fixed").default_at(&p), Value::Unset);
        assert_eq!(known("integrator").default_at(&p), Value::Text("implicit"));
        assert_eq!(known("max_overlap").default_at(&p), Value::Float(0.01));
        assert_eq!(known("min_overlap").default_at(&p), Value::Float(0.005));
        assert_eq!(known("stiffness_window").default_at(&p), Value::Int(200));
        assert_eq!(known("record_every").default_at(&p), Value::Float(RECORD_EVERY_DEFAULT));
        assert_eq!(known("stress").default_at(&p), Value::Unset);
    }
}
