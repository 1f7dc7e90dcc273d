//! `endoplan.plan`: one problem, every requested run on it, exactly as the CLI's single run
//! solves it (the core's `session::run` on the request validated by the core), with the GIL
//! released; the result keeps each run's JSON object (the CLI's `--json`), its histories per
//! iteration and its final path.

use std::ops::ControlFlow;

use endoplan_core::config::Request;
use endoplan_core::method::planner::{IterationRecord, RunSpec, Status};
use endoplan_core::method::trajectory::Trajectory;
use endoplan_core::model::SpeedHooks;
use endoplan_core::report::{Document, RunJson, SingleRunJson, ThetaJson};
use endoplan_core::session::{self, Recorder};
use endoplan_core::systems::{with_system, Visit};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyIndexError, PyKeyError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::args::{self, planning_keywords, value_error, with_keywords, Arg, Given};
use crate::convert::{array1, array2, json, or_nan, word};
use crate::interrupt;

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
    fn push<const N: usize, const M: usize, const R: usize>(&mut self, rec: &IterationRecord<'_, N, M, R>) {
        self.error.push(rec.error_norm);
        self.margin.push(or_nan(rec.min_margin));
        self.sigma_min.push(rec.sigma_min);
        self.step.push(or_nan(rec.step_norm));
        self.crossings.push(i64::try_from(rec.crossings.len()).unwrap_or(i64::MAX));
    }
}

/// The session's recorder: keeps the histories and, on the main thread, checks for signals at
/// every iteration (a signal's exception stops every run; it is raised when the session ends).
struct Collect {
    histories: Vec<History>,
    check_signals: bool,
    raised: Option<PyErr>,
}

impl<const N: usize, const M: usize, const R: usize> Recorder<N, M, R> for Collect {
    fn iteration(&mut self, index: usize, _: &RunSpec, rec: &IterationRecord<'_, N, M, R>) -> ControlFlow<()> {
        if self.raised.is_some() {
            return ControlFlow::Break(());
        }
        if let Some(h) = self.histories.get_mut(index) {
            h.push(rec);
        }
        if self.check_signals {
            if let Err(e) = interrupt::check_signals() {
                self.raised = Some(e);
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    }
}

/// A planned session, before it meets Python.
struct Planned {
    document: Document,
    tables: String,
    runs: Vec<(SingleRunJson, History, Trajectory)>,
}

/// The session of `request` for its system.
struct PlanJob<'a> {
    request: &'a Request,
    check_signals: bool,
}

impl Visit for PlanJob<'_> {
    type Output = PyResult<Planned>;
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: SpeedHooks<N, M, R> + Clone + Send + Sync + 'static,
    {
        let config = self.request.validate_for(sys).map_err(value_error)?;
        let histories = vec![History::default(); config.runs.len()];
        let mut recorder = Collect { histories, check_signals: self.check_signals, raised: None };
        let outcome = session::run(&config, &mut recorder);
        if let Some(e) = recorder.raised {
            return Err(e);
        }
        let document = outcome.document(&config);
        let tables = outcome.tables(config.system.watch());
        let runs = outcome
            .runs
            .iter()
            .zip(document.runs.iter().cloned())
            .zip(recorder.histories)
            .map(|((run, json), history)| (json, history, Trajectory::of_run(&config.system, run)))
            .collect();
        Ok(Planned { document, tables, runs })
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

    fn __repr__(&self) -> String {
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

/// The result of `endoplan.plan`: the problem and one `Run` per requested run, in order.
/// Index it by position or by run name (`result["dc"]`); `to_dict()` is the CLI's `--json`
/// document and `table()` the CLI's tables.
#[pyclass(frozen, module = "endoplan")]
pub struct Plan {
    document: Document,
    tables: String,
    runs: Vec<Py<Run>>,
    /// The request it solved (its recording solves it again).
    request: Request,
}

impl Plan {
    fn new(py: Python<'_>, planned: Planned, request: Request) -> PyResult<Self> {
        let runs = planned
            .runs
            .into_iter()
            .map(|(json, history, path)| Py::new(py, Run { json: json.run, theta: json.theta, history, path }))
            .collect::<PyResult<_>>()?;
        Ok(Self { document: planned.document, tables: planned.tables, runs, request })
    }
}

#[pymethods]
impl Plan {
    /// The runs, in the order of `runs`.
    #[getter]
    fn runs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.runs.iter().map(|r| r.clone_ref(py)))
    }

    /// The problem's parameters as the CLI's `--json` writes them (system, state and output
    /// names, q0, target, horizon, harmonics, parameters, steps, gamma, tol, max_iter, lambda0).
    #[getter]
    fn problem<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &self.document.problem)
    }

    /// The system's key ("ball", …).
    #[getter]
    #[allow(clippy::misnamed_getters)] // the key, not the system's name for people
    fn system(&self) -> &'static str {
        self.document.problem.system_key
    }

    /// The whole result as the CLI's `--json` document: {"problem": …, "runs": [...]}.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &self.document)
    }

    /// The CLI's tables for people, one per run.
    fn table(&self) -> &str {
        &self.tables
    }

    /// Writes the Rerun recording of every iteration of every run to `path`, exactly as
    /// `endoplan --save path` with the same flags writes it (entities, blueprint, summary, plan;
    /// the iterates `--record-every auto` keeps): the plan is solved again with the recorder
    /// attached, which gives the same numbers. The file is written atomically. Needs the recorder
    /// (the cargo feature `rrd`); `OSError` if `path` cannot be written.
    fn save_rrd(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        crate::rrd::save_plan(py, &self.request, &self.document, &path)
    }

    /// The recording `save_rrd` writes, as bytes (for `rerun_notebook.Viewer.send_rrd`).
    fn to_rrd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
        let bytes = crate::rrd::plan_bytes(py, &self.request, &self.document)?;
        Ok(pyo3::types::PyBytes::new(py, &bytes))
    }

    /// Shows the recording inline in a Jupyter notebook with Rerun's notebook viewer
    /// (`rerun_notebook`, from `pip install "rerun-sdk[notebook]==0.36.3"`): `width` and `height`
    /// in pixels (or "auto"). Without the viewer, `ModuleNotFoundError` in one line saying what to
    /// install, before anything is solved.
    #[pyo3(signature = (width = None, height = None))]
    fn show<'py>(
        &self,
        py: Python<'py>,
        width: Option<Bound<'py, PyAny>>,
        height: Option<Bound<'py, PyAny>>,
    ) -> PyResult<()> {
        // The viewer first: without it, one line says what to install, before anything is solved.
        let notebook = py.import("endoplan.notebook")?;
        let viewer = notebook.call_method1("viewer", (width, height))?;
        notebook.call_method1("show", (viewer, self.to_rrd(py)?))?;
        Ok(())
    }

    fn __len__(&self) -> usize {
        self.runs.len()
    }

    fn __getitem__(&self, py: Python<'_>, key: &Bound<'_, PyAny>) -> PyResult<Py<Run>> {
        if let Ok(i) = key.extract::<isize>() {
            let n = self.runs.len() as isize;
            let j = if i < 0 { i + n } else { i };
            return match usize::try_from(j).ok().and_then(|j| self.runs.get(j)) {
                Some(r) => Ok(r.clone_ref(py)),
                None => Err(PyIndexError::new_err(format!("run {i} of {n}"))),
            };
        }
        let Ok(name) = key.extract::<String>() else {
            return Err(PyTypeError::new_err("a run is indexed by its position or its name"));
        };
        match self.runs.iter().find(|r| r.get().json.name == name) {
            Some(r) => Ok(r.clone_ref(py)),
            None => {
                let names: Vec<&str> = self.runs.iter().map(|r| r.get().json.name.as_str()).collect();
                Err(PyKeyError::new_err(format!("no run '{name}'; the runs are {}", names.join(", "))))
            }
        }
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(self.runs(py)?.try_iter()?.into_any())
    }

    fn __repr__(&self) -> String {
        let runs: Vec<String> = self.runs.iter().map(|r| r.get().__repr__()).collect();
        format!("<Plan {}: {}>", self.document.problem.system_key, runs.join(", "))
    }
}

planning_keywords!(with_keywords {
    /// Plans a motion: solves one problem with every requested run, exactly as the CLI's single
    /// run does (`endoplan --json` with the same flags gives the same numbers), with the GIL
    /// released.
    ///
    /// Parameters mirror the CLI's flags (`runs` is `--algorithm`, `max_iter` is `--max-iter`, …)
    /// and default to the same values (`endoplan.defaults()`); `target`, `q0` and `horizon` default
    /// to the system's (`endoplan.systems()`). `target`, `q0` and `lambda0` take any 1-D sequence
    /// of numbers. `damping` is "none", "adaptive", "adaptive:EPS:MU_MAX" or a number μ;
    /// `theta_step` is "fixed" (the paper's step γ), "adaptive" or "adaptive:RTOL" (the flow (3.4)
    /// with error control on λ; "adaptive-euler", "adaptive-heun", "adaptive-bs3", "adaptive-bs3-newton" force the pair).
    /// A bad value raises `ValueError` with the CLI's message (which names the flag), a value
    /// of the wrong type or shape `TypeError` naming the keyword. Ctrl-C on the main thread raises
    /// `KeyboardInterrupt` after the current iteration.
    ///
    /// Returns a `Plan`: one `Run` per entry of `runs`.
    fn plan(py, given) -> PyResult<Plan> {
        let request = args::request(given)?;
        let check_signals = interrupt::on_main_thread(py)?;
        let planned = py.detach(|| with_system(request.system, PlanJob { request: &request, check_signals }))?;
        Plan::new(py, planned, request)
    }
});
