//! The Python arguments of `plan` and `sweep`, parsed into the core's request.
//!
//! Every word (system, runs, damping, pinv, dc, theta_step) is parsed by the core type's own `FromStr` and
//! every number and count is checked by the core's range checks ([`Request::validate_for`],
//! [`config::parse_count`]), so a bad value raises `ValueError` with the message the CLI prints
//! for the same flag. Every default is the core's [`Defaults`] (the `#[pyo3(signature)]`s
//! name them).

use std::fmt::Display;
use std::str::FromStr;

use endoplan_core::config::{self, Defaults, Request, RunList};
use endoplan_core::method::inverse::Damping;
use endoplan_core::method::planner::{DcVariant, PinvVariant};
use endoplan_core::method::theta_step::ThetaStep;
use endoplan_core::systems::SystemKey;
use numpy::{AllowTypeChange, PyArrayLike1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A 1-D array argument: any sequence of numbers or a 1-D NumPy array.
pub type Numbers<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;

/// A core error as the `ValueError` Python sees.
pub fn value_error(e: impl Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A Python parameter and the CLI flag it mirrors, for the messages of words that do not parse.
pub trait Param {
    /// The Python parameter.
    const NAME: &'static str;
}

impl Param for SystemKey {
    const NAME: &'static str = "system";
}
impl Param for PinvVariant {
    const NAME: &'static str = "pinv";
}
impl Param for DcVariant {
    const NAME: &'static str = "dc";
}
impl Param for RunList {
    const NAME: &'static str = "runs";
}
impl Param for Damping {
    const NAME: &'static str = "damping";
}
impl Param for ThetaStep {
    const NAME: &'static str = "theta_step";
}

/// The `ValueError` of `text` that the core's parser of `T` refused, as clap reports it for
/// the flag ("invalid value 'X' for …: <the core's message>").
fn parse<T>(text: &str) -> PyResult<T>
where
    T: FromStr + Param,
    T::Err: Display,
{
    text.parse::<T>().map_err(|e| PyValueError::new_err(format!("invalid value '{text}' for {}: {e}", T::NAME)))
}

/// A word argument (`system="ball"`, `pinv="l2"`, `dc="projected"`), parsed by the core type.
#[derive(Debug, Clone, Copy)]
pub struct Word<T>(pub T);

impl<'a, 'py, T> FromPyObject<'a, 'py> for Word<T>
where
    T: FromStr + Param,
    T::Err: Display,
{
    type Error = PyErr;
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let text: String = obj.extract()?;
        parse(&text).map(Word)
    }
}

/// `runs=("pinv", "dc")` or `runs="pinv,dc"`: the words of `--algorithm`, parsed by
/// [`RunList`].
#[derive(Debug, Clone)]
pub struct Runs(pub RunList);

impl<'a, 'py> FromPyObject<'a, 'py> for Runs {
    type Error = PyErr;
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let text = match obj.extract::<String>() {
            Ok(s) => s,
            Err(_) => {
                let words: PyResult<Vec<String>> = obj.try_iter()?.map(|w| w?.extract::<String>()).collect();
                words?.join(",")
            }
        };
        parse(&text).map(Runs)
    }
}

impl Default for Runs {
    fn default() -> Self {
        Runs(Defaults::runs())
    }
}

/// `damping="none"`, `"adaptive"`, `"adaptive:EPS:MU_MAX"` or a number μ, parsed by
/// [`Damping`]'s `FromStr` (a number as Rust prints it, which reads back exactly).
#[derive(Debug, Clone, Copy)]
pub struct DampingArg(pub Damping);

impl<'a, 'py> FromPyObject<'a, 'py> for DampingArg {
    type Error = PyErr;
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let text = match obj.extract::<String>() {
            Ok(s) => s,
            Err(_) => obj.extract::<f64>()?.to_string(),
        };
        parse(&text).map(DampingArg)
    }
}

/// A count argument as the CLI's count flags parse it: the core's [`config::parse_count`] of
/// its decimal text, so a negative or out-of-range value gets the CLI's message.
pub fn count(flag: &'static str, value: i64, lo: usize, hi: usize) -> PyResult<usize> {
    config::parse_count(flag, &value.to_string(), lo, hi).map_err(value_error)
}

/// A 1-D array argument as a list of numbers (None stays None: the system's default).
pub fn numbers(v: Option<Numbers<'_>>) -> Option<Vec<f64>> {
    v.map(|a| a.as_array().iter().copied().collect())
}

/// The problem and algorithm arguments shared by `plan` and `sweep`, as Python gave them.
pub struct PlanArgs<'py> {
    /// `system`.
    pub system: Word<SystemKey>,
    /// `target` (y_d).
    pub target: Option<Numbers<'py>>,
    /// `q0`.
    pub q0: Option<Numbers<'py>>,
    /// `runs` (`--algorithm`).
    pub runs: Runs,
    /// `horizon` (T).
    pub horizon: Option<f64>,
    /// `harmonics` (h).
    pub harmonics: i64,
    /// `steps` (N).
    pub steps: i64,
    /// `gamma` (γ).
    pub gamma: f64,
    /// `tol`.
    pub tol: f64,
    /// `max_iter`.
    pub max_iter: i64,
    /// `damping`.
    pub damping: DampingArg,
    /// `pole_guard`.
    pub pole_guard: bool,
    /// `pole_kappa` (κ).
    pub pole_kappa: f64,
    /// `pinv`.
    pub pinv: Word<PinvVariant>,
    /// `dc`.
    pub dc: Word<DcVariant>,
    /// `lambda0` (λ0).
    pub lambda0: Option<Numbers<'py>>,
    /// `theta_step` (`--theta-step`).
    pub theta_step: Word<ThetaStep>,
}

impl PlanArgs<'_> {
    /// The core's request of these arguments, with the counts checked as the CLI parses them
    /// (the other values are checked against the system by [`Request::validate_for`]).
    pub fn request(self) -> PyResult<Request> {
        Ok(Request {
            algorithm: self.runs.0,
            pole_guard: self.pole_guard,
            pole_kappa: self.pole_kappa,
            damping: self.damping.0,
            pinv: self.pinv.0,
            dc: self.dc.0,
            system: self.system.0,
            target: numbers(self.target),
            q0: numbers(self.q0),
            horizon: self.horizon,
            harmonics: count("harmonics", self.harmonics, 0, config::HARMONICS_MAX)?,
            steps: count("steps", self.steps, config::STEPS_RANGE.0, config::STEPS_RANGE.1)?,
            gamma: self.gamma,
            tol: self.tol,
            max_iter: count("max-iter", self.max_iter, 0, config::MAX_ITER_MAX)?,
            lambda0: numbers(self.lambda0),
            theta_step: self.theta_step.0,
        })
    }
}
