//! The control panel's logic, without any UI: the fields as typed ([`Fields`]), parsed with the
//! CLI's own parsers (the core's `FromStr` types and range checks) and validated through the
//! CLI's path (`Request::validate_for`), and the name of the plan's recording.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use endoplan_core::config::params::{Kind, ParamId};
use endoplan_core::config::{self, ConfigError, Defaults, RecordEvery, Request, RunList, RunName, RunWord};
use endoplan_core::method::inverse::Damping;
use endoplan_core::method::planner::{DcVariant, PinvVariant};
use endoplan_core::method::theta_step::ThetaStep;
use endoplan_core::model::SpeedHooks;
use endoplan_core::sweep::spec::parse_box;
use endoplan_core::systems::{registry, with_system, SystemKey, Visit};

pub mod command;

/// Most runs of one plan (the CLI's `--algorithm` takes 1 to 4).
pub const RUN_SLOTS: usize = config::RUNS_MAX;

/// One of the panel's fields, for its error message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Field {
    /// The runs (`--algorithm`, `--pole-guard`, `--pinv`, `--dc`).
    Runs,
    /// Output coordinate `i` of the target (`--target`).
    Target(usize),
    /// `--q0`.
    Q0,
    /// `--horizon`.
    Horizon,
    /// `--harmonics`.
    Harmonics,
    /// `--steps`.
    Steps,
    /// `--gamma`.
    Gamma,
    /// `--tol`.
    Tol,
    /// `--max-iter`.
    MaxIter,
    /// `--damping`.
    Damping,
    /// `--pole-kappa`.
    Kappa,
    /// `--lambda0`.
    Lambda0,
    /// `--record-every`.
    RecordEvery,
    /// `--theta-step`.
    ThetaStep,
    /// The sweep tab's parameters (`--grid`, `--random`, `--box`, …).
    Sweep,
}

impl Field {
    /// The field that shows parameter `id`'s errors (the target as a whole: coordinate 0). Every
    /// parameter has one: the match is exhaustive, so a new parameter must be placed here.
    pub fn of_param(id: ParamId) -> Field {
        match id {
            ParamId::System | ParamId::Algorithm | ParamId::PoleGuard | ParamId::Pinv | ParamId::Dc => Field::Runs,
            ParamId::Target => Field::Target(0),
            ParamId::Q0 => Field::Q0,
            ParamId::Horizon => Field::Horizon,
            ParamId::Harmonics => Field::Harmonics,
            ParamId::Steps => Field::Steps,
            ParamId::Gamma => Field::Gamma,
            ParamId::Tol => Field::Tol,
            ParamId::MaxIter => Field::MaxIter,
            ParamId::Damping => Field::Damping,
            ParamId::PoleKappa => Field::Kappa,
            ParamId::Lambda0 => Field::Lambda0,
            ParamId::ThetaStep | ParamId::CheckResolution => Field::ThetaStep,
            ParamId::Grid
            | ParamId::Random
            | ParamId::Seed
            | ParamId::Box
            | ParamId::Horizons
            | ParamId::Threads
            | ParamId::Shard => Field::Sweep,
        }
    }
}

/// The explorer's label of parameter `id`: the declaration's (its CLI flag where it has none).
pub fn label(id: ParamId) -> &'static str {
    id.param().label.unwrap_or(id.param().flag)
}

/// The run list's choices: an unused slot, then every inverse of the registry, in its order.
pub fn run_choices() -> Vec<Option<RunName>> {
    std::iter::once(None).chain(RunName::ALL.into_iter().map(Some)).collect()
}

/// One run of the plan: an inverse (none: the slot is unused) and its guard.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RunSlot {
    /// The inverse, or `None` for an unused slot.
    pub name: Option<RunName>,
    /// `+guard`.
    pub guard: bool,
}

/// The panel's fields, as the user typed them (one per single-run CLI flag).
#[derive(Debug, Clone, PartialEq)]
pub struct Fields {
    /// `--system`.
    pub system: SystemKey,
    /// `--algorithm`: up to four runs.
    pub runs: [RunSlot; RUN_SLOTS],
    /// `--pole-guard on`: guard every run.
    pub pole_guard: bool,
    /// `--pinv`.
    pub pinv: PinvVariant,
    /// `--dc`.
    pub dc: DcVariant,
    /// `--target`, one text per output coordinate.
    pub target: Vec<String>,
    /// `--q0`, comma-separated.
    pub q0: String,
    /// `--horizon`.
    pub horizon: String,
    /// `--harmonics`.
    pub harmonics: String,
    /// `--steps`.
    pub steps: String,
    /// `--gamma`.
    pub gamma: String,
    /// `--tol`.
    pub tol: String,
    /// `--max-iter`.
    pub max_iter: String,
    /// `--damping`.
    pub damping: String,
    /// `--pole-kappa`.
    pub kappa: String,
    /// `--lambda0`, comma-separated; empty: the paper's (1, 0, …, 0).
    pub lambda0: String,
    /// `--record-every`.
    pub record_every: String,
    /// `--theta-step fixed|adaptive[:RTOL]`.
    pub theta_step: String,
    /// `--check-resolution`.
    pub check_resolution: bool,
}

/// What is wrong with the fields: one message per bad field, in the CLI's words.
pub type FieldErrors = BTreeMap<Field, String>;

/// A request that passed validation, and the name of its recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Checked {
    /// The request, valid for its system.
    pub request: Request,
    /// `--record-every`.
    pub record_every: RecordEvery,
    /// The recording's name: what this plan is ("ball · target (1.00, 1.00, -0.79) · pinv, dc").
    pub name: String,
}

/// A comma-separated list of numbers.
fn list(values: &[f64]) -> String {
    values.iter().map(|v| format!("{v}")).collect::<Vec<_>>().join(",")
}

impl Default for Fields {
    /// The paper's problem: the CLI's defaults.
    fn default() -> Self {
        Self::from_request(&Request::default(), Defaults::RECORD_EVERY)
    }
}

impl Fields {
    /// The fields of `request` (what it leaves out: its system's defaults).
    pub fn from_request(request: &Request, record_every: RecordEvery) -> Self {
        let info = registry::info(request.system);
        let target = request.target.clone().unwrap_or(info.target);
        let mut runs = [RunSlot::default(); RUN_SLOTS];
        for (slot, w) in runs.iter_mut().zip(&request.algorithm.0) {
            *slot = RunSlot { name: Some(w.name), guard: w.guard };
        }
        Self {
            system: request.system,
            runs,
            pole_guard: request.pole_guard,
            pinv: request.pinv,
            dc: request.dc,
            target: target.iter().map(|v| format!("{v}")).collect(),
            q0: list(&request.q0.clone().unwrap_or(info.q0)),
            horizon: format!("{}", request.horizon.unwrap_or(info.horizon)),
            harmonics: request.harmonics.to_string(),
            steps: request.steps.to_string(),
            gamma: format!("{}", request.gamma),
            tol: format!("{:e}", request.tol),
            max_iter: request.max_iter.to_string(),
            damping: request.damping.to_string(),
            kappa: format!("{}", request.pole_kappa),
            lambda0: request.lambda0.as_deref().map(list).unwrap_or_default(),
            record_every: record_every.to_string(),
            theta_step: request.theta_step.to_string(),
            check_resolution: request.check_resolution,
        }
    }

    /// The defaults for `system`, keeping the runs and the algorithm's settings: a new system
    /// brings its own target, q0 and horizon (and λ0 goes back to the paper's).
    pub fn with_system(&self, system: SystemKey) -> Self {
        let info = registry::info(system);
        Self {
            system,
            target: info.target.iter().map(|v| format!("{v}")).collect(),
            q0: list(&info.q0),
            horizon: format!("{}", info.horizon),
            lambda0: String::new(),
            ..self.clone()
        }
    }

    /// The text field of parameter `id`, for the parameters shown as one text field (the target
    /// has one field per coordinate, the runs and variants are choices: `None`).
    pub fn text_mut(&mut self, id: ParamId) -> Option<&mut String> {
        Some(match id {
            ParamId::Q0 => &mut self.q0,
            ParamId::Horizon => &mut self.horizon,
            ParamId::Harmonics => &mut self.harmonics,
            ParamId::Steps => &mut self.steps,
            ParamId::Gamma => &mut self.gamma,
            ParamId::Tol => &mut self.tol,
            ParamId::MaxIter => &mut self.max_iter,
            ParamId::Damping => &mut self.damping,
            ParamId::PoleKappa => &mut self.kappa,
            ParamId::Lambda0 => &mut self.lambda0,
            ParamId::ThetaStep => &mut self.theta_step,
            _ => return None,
        })
    }

    /// The run list as `--algorithm` writes it (unused slots left out).
    pub fn run_list(&self) -> RunList {
        RunList(self.runs.iter().filter_map(|s| s.name.map(|name| RunWord { name, guard: s.guard })).collect())
    }

    /// The slider range of target coordinate `i`: the system's sweep box (the default
    /// `--box` of `endoplan sweep`) for the coordinates it covers (widened to hold the system's
    /// default target), else ±π around the default.
    pub fn target_range(&self, i: usize) -> (f64, f64) {
        let info = registry::info(self.system);
        let boxed = parse_box(Defaults::BOX, info.output).ok().and_then(|b| b.intervals.get(i).map(|v| (v.lo, v.hi)));
        let centre = info.target.get(i).copied().unwrap_or(0.0);
        match boxed {
            // A default outside the box (the arm's x = -0.6) widens it to hold the default.
            Some((lo, hi)) if centre < lo || centre > hi => (lo.min(centre - 0.5), hi.max(centre + 0.5)),
            Some(range) => range,
            None => (centre - std::f64::consts::PI, centre + std::f64::consts::PI),
        }
    }

    /// Checks every field; the request and its recording name, or one message per bad field.
    pub fn check(&self) -> Result<Checked, FieldErrors> {
        let mut errors = FieldErrors::new();
        let request = self.parse(&mut errors);
        let record_every = match self.record_every.parse::<RecordEvery>() {
            Ok(r) => Some(r),
            Err(e) => {
                errors.insert(Field::RecordEvery, format!("--record-every '{}': {e}", self.record_every.trim()));
                None
            }
        };
        let (Some(request), Some(record_every), true) = (request, record_every, errors.is_empty()) else {
            return Err(errors);
        };
        if let Err(e) = validate(&request) {
            errors.insert(Field::of_param(e.flag()), e.to_string());
            return Err(errors);
        }
        let name = self.recording_name(&request);
        Ok(Checked { request, record_every, name })
    }

    /// Parses every field into a request, noting each one that does not parse.
    fn parse(&self, errors: &mut FieldErrors) -> Option<Request> {
        let mut e = Note(errors);
        let target: Vec<Option<f64>> =
            self.target.iter().enumerate().map(|(i, t)| e.number(Field::Target(i), "target", t)).collect();
        let q0 = e.numbers(Field::Q0, "q0", &self.q0);
        let horizon = e.number(Field::Horizon, "horizon", &self.horizon);
        let harmonics = e.count(Field::Harmonics, ParamId::Harmonics, &self.harmonics);
        let steps = e.count(Field::Steps, ParamId::Steps, &self.steps);
        let gamma = e.number(Field::Gamma, "gamma", &self.gamma);
        let tol = e.number(Field::Tol, "tol", &self.tol);
        let max_iter = e.count(Field::MaxIter, ParamId::MaxIter, &self.max_iter);
        let damping = e.parsed::<Damping>(Field::Damping, "damping", &self.damping);
        let kappa = e.number(Field::Kappa, "pole-kappa", &self.kappa);
        let theta_step = e.parsed::<ThetaStep>(Field::ThetaStep, "theta-step", &self.theta_step);
        let lambda0 = if self.lambda0.trim().is_empty() {
            Some(None)
        } else {
            e.numbers(Field::Lambda0, "lambda0", &self.lambda0).map(Some)
        };
        let target: Option<Vec<f64>> = target.into_iter().collect();
        Some(Request {
            algorithm: self.run_list(),
            pole_guard: self.pole_guard,
            pole_kappa: kappa?,
            damping: damping?,
            pinv: self.pinv,
            dc: self.dc,
            system: self.system,
            target: Some(target?),
            q0: Some(q0?),
            horizon: Some(horizon?),
            harmonics: harmonics?,
            steps: steps?,
            gamma: gamma?,
            tol: tol?,
            max_iter: max_iter?,
            lambda0: lambda0?,
            theta_step: theta_step?,
            check_resolution: self.check_resolution,
        })
    }

    /// The recording's name: the system, the target, the runs, and every setting that differs
    /// from the CLI's defaults ("ball · target (1.00, 1.00, -0.79) · pinv, dc+guard · γ 0.05").
    pub fn recording_name(&self, r: &Request) -> String {
        let coords: Vec<String> = r.target.iter().flatten().map(|v| format!("{v:.2}")).collect();
        let runs: Vec<String> = r
            .algorithm
            .0
            .iter()
            .map(|w| format!("{}{}", w.name.as_str(), if w.guard { "+guard" } else { "" }))
            .collect();
        let mut name = format!("{} · target ({}) · {}", r.system, coords.join(", "), runs.join(", "));
        let d = Request::default();
        let info = registry::info(r.system);
        let mut differs = |what: &str, shown: String, same: bool| {
            if !same {
                let _ = write!(name, " · {what} {shown}");
            }
        };
        differs("guard all", String::new(), r.pole_guard == d.pole_guard);
        differs("κ", format!("{}", r.pole_kappa), r.pole_kappa == d.pole_kappa);
        differs("damping", r.damping.to_string(), r.damping == d.damping);
        differs("θ-step", r.theta_step.to_string(), r.theta_step == d.theta_step);
        differs("check resolution", String::new(), r.check_resolution == d.check_resolution);
        differs("pinv", r.pinv.to_string(), r.pinv == d.pinv);
        differs("dc", r.dc.to_string(), r.dc == d.dc);
        differs("q0", list(r.q0.as_deref().unwrap_or_default()), r.q0.as_deref() == Some(&info.q0[..]));
        differs("T", format!("{}", r.horizon.unwrap_or(info.horizon)), r.horizon == Some(info.horizon));
        differs("h", r.harmonics.to_string(), r.harmonics == d.harmonics);
        differs("N", r.steps.to_string(), r.steps == d.steps);
        differs("γ", format!("{}", r.gamma), r.gamma == d.gamma);
        differs("tol", format!("{:e}", r.tol), r.tol == d.tol);
        differs("max-iter", r.max_iter.to_string(), r.max_iter == d.max_iter);
        differs("λ0", list(r.lambda0.as_deref().unwrap_or_default()), r.lambda0.is_none());
        name
    }
}

/// Collects the parse errors of the fields.
struct Note<'a>(&'a mut FieldErrors);

impl Note<'_> {
    fn fail<T>(&mut self, field: Field, message: String) -> Option<T> {
        self.0.entry(field).or_insert(message);
        None
    }

    /// A number, as clap parses an `f64` flag (non-finite values are left to the range checks).
    fn number(&mut self, field: Field, flag: &str, text: &str) -> Option<f64> {
        match text.trim().parse::<f64>() {
            Ok(v) => Some(v),
            Err(_) => self.fail(field, format!("--{flag} '{}' is not a number", text.trim())),
        }
    }

    /// A comma-separated list of numbers, as the CLI's list flags.
    fn numbers(&mut self, field: Field, flag: &str, text: &str) -> Option<Vec<f64>> {
        let parsed: Result<Vec<f64>, String> = text
            .split(',')
            .map(|p| p.trim().parse::<f64>().map_err(|_| format!("--{flag}: '{}' is not a number", p.trim())))
            .collect();
        parsed.map_or_else(|m| self.fail(field, m), Some)
    }

    /// A count, with the declared range (the CLI's `parse_count`).
    fn count(&mut self, field: Field, id: ParamId, text: &str) -> Option<usize> {
        let Kind::Count(lo, hi) = id.param().kind else {
            return self.fail(field, format!("--{id} is not declared as a count"));
        };
        let parsed = config::parse_count(id, text.trim(), lo, hi).map(usize::try_from);
        match parsed {
            Ok(Ok(v)) => Some(v),
            Ok(Err(_)) => self.fail(field, format!("--{id} '{}' is too large", text.trim())),
            Err(e) => self.fail(field, e.to_string()),
        }
    }

    /// A word parsed by the core's `FromStr` (the CLI parses the flag the same way).
    fn parsed<T: std::str::FromStr>(&mut self, field: Field, flag: &str, text: &str) -> Option<T>
    where
        T::Err: std::fmt::Display,
    {
        text.trim().parse::<T>().map_or_else(|e| self.fail(field, format!("--{flag} '{}': {e}", text.trim())), Some)
    }
}

/// Validates `request` for its system, as the CLI does (`validate_for`): the error names the
/// parameter in the CLI's words.
pub fn validate(request: &Request) -> Result<(), ConfigError> {
    with_system(request.system, Validate(request))
}

/// Validates a request for its system (the CLI's `validate_for`).
struct Validate<'a>(&'a Request);

impl Visit for Validate<'_> {
    type Output = Result<(), ConfigError>;
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: SpeedHooks<N, M, R> + Clone + Send + Sync + 'static,
    {
        self.0.validate_for(sys).map(|_| ())
    }
}

#[cfg(test)]
mod tests;
