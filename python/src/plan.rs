//! `endoplan.plan`: one problem, every requested run on it, exactly as the CLI's single run
//! solves it (the core's `session::run` on the request validated by the core), with the GIL
//! released; the result keeps each run's JSON object (the CLI's `--json`), its histories per
//! iteration and its final path.

use std::ops::ControlFlow;

use endoplan_core::config::Request;
use endoplan_core::method::planner::{IterationRecord, RunSpec};
use endoplan_core::method::trajectory::Trajectory;
use endoplan_core::model::SpeedHooks;
use endoplan_core::report::{Document, SingleRunJson};
use endoplan_core::session::{self, Recorder};
use endoplan_core::systems::{with_system, Visit};
use pyo3::exceptions::{PyIndexError, PyKeyError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::args::{self, planning_keywords, value_error, with_keywords, Arg, Given};
use crate::convert::json;
use crate::interrupt;
use crate::run::{History, Run};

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
            .map(|(json, history, path)| Py::new(py, Run::new(json.run, json.theta, history, path)))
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
        crate::rrd::show(py, (width, height), || self.to_rrd(py))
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
        match self.runs.iter().find(|r| r.get().run_name() == name) {
            Some(r) => Ok(r.clone_ref(py)),
            None => {
                let names: Vec<&str> = self.runs.iter().map(|r| r.get().run_name()).collect();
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
        let request = args::request(py, given)?;
        let check_signals = interrupt::on_main_thread(py)?;
        let planned = py.detach(|| with_system(request.system, PlanJob { request: &request, check_signals }))?;
        Plan::new(py, planned, request)
    }
});
