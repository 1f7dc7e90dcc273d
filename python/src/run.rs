//! `endoplan.Run`: one run of a plan — the CLI's `--json` run object, its histories per iterate
//! and its final path — as Python attributes (a getter each, as pyo3 wants them).

use endoplan_core::method::planner::IterationRecord;
use endoplan_core::method::planner::Status;
use endoplan_core::method::trajectory::Trajectory;
use endoplan_core::report::{RunJson, SingleRunJson, ThetaJson};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{array1, array2, json, or_nan, word};

/// The times and states of a path, as NumPy arrays.
type TimesAndStates<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// Most samples `Run.trajectory` gives.
const SAMPLES_MAX: i64 = 10_000_000;

/// What a run's observer saw, one entry per iterate λ_0, λ_1, … it was shown.
#[derive(Debug, Clone, Default)]
pub struct History {
    error: Vec<f64>,
    margin: Vec<f64>,
    sigma_min: Vec<f64>,
    step: Vec<f64>,
    crossings: Vec<i64>,
}

impl History {
    pub(crate) fn push<const N: usize, const M: usize, const R: usize>(&mut self, rec: &IterationRecord<'_, N, M, R>) {
        self.error.push(rec.error_norm);
        self.margin.push(or_nan(rec.min_margin));
        self.sigma_min.push(rec.sigma_min);
        self.step.push(or_nan(rec.step_norm));
        self.crossings.push(i64::try_from(rec.crossings.len()).unwrap_or(i64::MAX));
    }
}

/// One run of a plan: how it ended, its final λ and path, and its histories per iteration.
///
/// The scalar attributes are the CLI's `--json` run object's (`to_dict()` gives that object);
/// the histories have one entry per iterate λ_0, λ_1, … the planner evaluated and showed its
/// observer (`iterations + 1` of them for a run that converged or reached the cap).
#[pyclass(frozen, module = "endoplan")]
pub struct Run {
    json: RunJson,
    /// The θ-stepping's keys beyond the counts in `json` (pair, RTOL, every Δθ).
    theta: ThetaJson,
    history: History,
    path: Trajectory,
}

#[pymethods]
impl Run {
    /// The run as `runs` names it ("pinv", "dc+guard", …).
    #[getter]
    fn name(&self) -> &str {
        &self.json.name
    }

    /// "pinv" or "dc".
    #[getter]
    fn algorithm(&self) -> PyResult<String> {
        word(&self.json.algorithm)
    }

    /// "l2", "euclidean", "projected" or "restricted".
    #[getter]
    fn variant(&self) -> PyResult<String> {
        word(&self.json.variant)
    }

    /// Whether the pole guard was on.
    #[getter]
    fn pole_guard(&self) -> bool {
        self.json.pole_guard
    }

    /// "converged", "not_converged" or "failed".
    #[getter]
    fn status(&self) -> PyResult<String> {
        word(&self.json.status)
    }

    /// Whether ‖e‖ < tol was reached.
    #[getter]
    fn converged(&self) -> bool {
        self.json.status == Status::Converged
    }

    /// Why it failed or stopped early, in words (None when it converged).
    #[getter]
    fn reason(&self) -> Option<&str> {
        self.json.reason.as_deref()
    }

    /// The reason's kind ("iteration_cap", "ends_on_watched_set", …; None when it converged).
    #[getter]
    fn reason_kind(&self) -> Option<&'static str> {
        self.json.reason_kind.map(|k| k.as_str())
    }

    /// θ* where the flow ended on the watched set (`reason_kind` "ends_on_watched_set"), else None.
    #[getter]
    fn theta_star(&self) -> Option<f64> {
        self.json.theta_star
    }

    /// The events of the flow located in its steps, in θ order: dicts as in the CLI's `--json`.
    #[getter]
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &self.json.events)
    }

    /// `check_resolution=True`: whether the run solved again at a tighter θ-step has its class.
    #[getter]
    fn resolved(&self) -> Option<bool> {
        self.json.resolved
    }

    /// `check_resolution=True`: the second solve's outcome, as the CLI JSON's `resolution` dict.
    #[getter]
    fn resolution<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &self.json.resolution)
    }

    /// Updates applied.
    #[getter]
    fn iterations(&self) -> usize {
        self.json.iterations
    }

    /// ‖e‖ at the last evaluated λ (None if none was evaluated).
    #[getter]
    fn final_error(&self) -> Option<f64> {
        self.json.final_error
    }

    /// e = K(λ) − y_d at the last evaluated λ (NaN where not finite).
    #[getter]
    fn final_error_vector<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let e: Vec<f64> = self.json.final_error_vector.iter().map(|&v| or_nan(v)).collect();
        array1(py, &e)
    }

    /// The last evaluated λ (s = m(2h + 1) numbers).
    #[getter(lambda_)]
    fn lambda<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.json.lambda)
    }

    /// ‖e_k‖ per iterate.
    #[getter]
    fn error_history<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.history.error)
    }

    /// The smallest |m| of the watched margin along each iterate's path (|sin q4| for the
    /// ball; NaN for a system that watches nothing).
    #[getter]
    fn margin_history<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.history.margin)
    }

    /// The smallest singular value of J(λ_k) per iterate.
    #[getter]
    fn sigma_min_history<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.history.sigma_min)
    }

    /// ‖λ_{k+1} − λ_k‖ per iterate (NaN where no step was taken: the last).
    #[getter]
    fn step_history<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.history.step)
    }

    /// The number of crossings of the watched set on each iterate's path.
    #[getter]
    fn crossings_history<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_slice(py, &self.history.crossings)
    }

    /// The crossings of the watched set along the final path, as (t, x, y, label) with the
    /// ground position (x, y) at t and the watch's label ("N", "S" for the ball's poles).
    #[getter]
    fn crossings(&self) -> Vec<(f64, f64, f64, String)> {
        self.json.crossings.iter().map(|c| (c.t, c.x, c.y, c.label.clone())).collect()
    }

    /// Smallest |m| along the final path (None for a system that watches nothing).
    #[getter]
    fn min_margin(&self) -> Option<f64> {
        self.json.min_margin
    }

    /// Smallest |m| over every iterate's path.
    #[getter]
    fn min_margin_all(&self) -> Option<f64> {
        self.json.min_margin_all
    }

    /// How many iterates had a path that crossed the watched set.
    #[getter]
    fn iterates_crossing(&self) -> usize {
        self.json.iterates_crossing
    }

    /// Candidate steps the pole guard rejected.
    #[getter]
    fn rejected_steps(&self) -> usize {
        self.json.rejected_steps
    }

    /// How θ was stepped: "fixed" or "adaptive".
    #[getter]
    fn theta_step(&self) -> &'static str {
        self.json.theta_step.as_str()
    }

    /// Accepted θ-steps (= iterations).
    #[getter]
    fn accepted_steps(&self) -> usize {
        self.json.accepted_steps
    }

    /// Candidates rejected by the adaptive step's error test.
    #[getter]
    fn error_rejections(&self) -> usize {
        self.json.error_rejections
    }

    /// Candidates rejected because their path crossed the watched set (pole guard).
    #[getter]
    fn crossing_rejections(&self) -> usize {
        self.json.crossing_rejections
    }

    /// Candidates rejected because the step was undefined there.
    #[getter]
    fn undefined_rejections(&self) -> usize {
        self.json.undefined_rejections
    }

    /// Evaluations of K (forward passes), λ0's included.
    #[getter]
    fn k_evaluations(&self) -> usize {
        self.json.k_evaluations
    }

    /// Evaluations of J (backward passes), λ0's included.
    #[getter]
    fn j_evaluations(&self) -> usize {
        self.json.j_evaluations
    }

    /// θ reached: the sum of the accepted steps' Δθ.
    #[getter]
    fn theta_reached(&self) -> f64 {
        self.json.theta_reached
    }

    /// Δθ of every accepted step (step k leaves λ_k).
    #[getter]
    fn delta_theta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.theta.delta_theta)
    }

    /// Length of the final ground path.
    #[getter]
    fn path_length(&self) -> f64 {
        self.json.path_length
    }

    /// ∫|u|² dt of the final controls.
    #[getter]
    fn control_energy(&self) -> f64 {
        self.json.control_energy
    }

    /// Planning time in seconds.
    #[getter]
    fn wall_time_s(&self) -> f64 {
        self.json.wall_time_s
    }

    /// The final path: times `t` (shape (K,)) and states `q` (shape (K, n)). Without `samples`,
    /// the planner's own RK4 nodes t_j = j·T/N (K = N + 1); with `samples`, K evenly spaced
    /// times from 0 to T, cubic Hermite between the nodes (exact on them). Empty for a run
    /// that could not evaluate λ0.
    #[pyo3(signature = (samples = None))]
    fn trajectory<'py>(&self, py: Python<'py>, samples: Option<i64>) -> PyResult<TimesAndStates<'py>> {
        let (t, q) = match samples {
            None => (self.path.node_times(), self.path.node_states().to_vec()),
            Some(k) if (1..=SAMPLES_MAX).contains(&k) => self.path.sample(k as usize),
            Some(k) => {
                let e = format!("samples {k} is out of range: expected an integer in [1, {SAMPLES_MAX}]");
                return Err(PyValueError::new_err(e));
            }
        };
        Ok((array1(py, &t), array2(py, q, self.path.dim())?))
    }

    /// The run as the CLI's `--json` writes it (the same keys and numbers).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &SingleRunJson { run: self.json.clone(), theta: self.theta.clone() })
    }

    pub(crate) fn __repr__(&self) -> String {
        let error = self.json.final_error.map_or("n/a".to_string(), |e| format!("{e:.3e}"));
        let status = word(&self.json.status).unwrap_or_default();
        format!(
            "<Run {}: {} after {} iterations, ‖e‖ = {}, {} crossing(s)>",
            self.json.name,
            status,
            self.json.iterations,
            error,
            self.json.crossings.len()
        )
    }
}

impl Run {
    /// Its name, as `runs` gives it.
    pub(crate) fn run_name(&self) -> &str {
        &self.json.name
    }

    /// The run of `json` (its θ-stepping keys in `theta`), with its histories and final path.
    pub(crate) fn new(json: RunJson, theta: ThetaJson, history: History, path: Trajectory) -> Self {
        Self { json, theta, history, path }
    }
}
