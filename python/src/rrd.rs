//! Recordings from Python: `Plan.save_rrd(path)`, `Plan.to_rrd()` and `Sweep.save_rrd(path)`
//! write what `endoplan --save FILE` and `endoplan sweep --save FILE.rrd` write, with the
//! application's recorders (`endoplan::output::record`, `endoplan::sweep::rrd`): the same entity
//! layout, blueprint, summary and plan entity, the file written atomically.
//!
//! A plan's recording holds every iteration (the iterates `--record-every auto` keeps), which the
//! `Plan` does not: `save_rrd` solves the plan's request again with the recorder attached. The
//! planner is deterministic, so the runs are the same; the recording is refused (and no file is
//! left) if any run's numbers differ from the `Plan`'s, wall times aside.
//!
//! The recorder compiles Rerun into the extension; it is the cargo feature `rrd`, on by default
//! (docs/python.md has the install times and the commands). A build without it
//! (`--no-default-features`) raises `RuntimeError` in each of these, saying how to build it.

use std::time::Duration;

use endoplan_core::sweep::{ProblemResult, ProblemSet, Summary};

/// What a sweep's recording is made of: the request, the solved problems and their summary.
#[cfg_attr(not(feature = "rrd"), allow(dead_code))]
pub struct SweepRecord {
    /// The problem set the sweep solved.
    pub set: ProblemSet,
    /// One per problem, in problem order.
    pub problems: Vec<ProblemResult>,
    /// Their summary.
    pub summary: Summary,
    /// Threads that solved them.
    pub threads: usize,
    /// Time for the whole set.
    pub elapsed: Duration,
}

/// Shows the recording `rrd` makes inline in Jupyter with Rerun's notebook viewer
/// (`endoplan.notebook`), `width` and `height` in pixels or "auto". The viewer is made first:
/// without it, one line says what to install, before `rrd` solves anything.
pub fn show<'py>(
    py: pyo3::Python<'py>,
    (width, height): (Option<pyo3::Bound<'py, pyo3::PyAny>>, Option<pyo3::Bound<'py, pyo3::PyAny>>),
    rrd: impl FnOnce() -> pyo3::PyResult<pyo3::Bound<'py, pyo3::types::PyBytes>>,
) -> pyo3::PyResult<()> {
    use pyo3::types::PyAnyMethods as _;
    let notebook = py.import("endoplan.notebook")?;
    let viewer = notebook.call_method1("viewer", (width, height))?;
    notebook.call_method1("show", (viewer, rrd()?))?;
    Ok(())
}

#[cfg(feature = "rrd")]
pub use with_recorder::{plan_bytes, save_plan, save_sweep, sweep_bytes};
#[cfg(not(feature = "rrd"))]
pub use without_recorder::{plan_bytes, save_plan, save_sweep, sweep_bytes};

#[cfg(not(feature = "rrd"))]
mod without_recorder {
    use std::path::Path;

    use endoplan_core::config::Request;
    use endoplan_core::report::Document;
    use pyo3::exceptions::PyRuntimeError;
    use pyo3::prelude::*;

    use crate::rrd::SweepRecord;

    /// The one line a build without the recorder answers.
    const NO_RECORDER: &str = "this build of endoplan has no recorder (built without the default cargo feature \
                               rrd): reinstall it with `pip install ./python` (see docs/python.md)";

    /// Refuses: no recorder in this build.
    pub fn save_plan(_: Python<'_>, _: &Request, _: &Document, _: &Path) -> PyResult<()> {
        Err(PyRuntimeError::new_err(NO_RECORDER))
    }

    /// Refuses: no recorder in this build.
    pub fn plan_bytes(_: Python<'_>, _: &Request, _: &Document) -> PyResult<Vec<u8>> {
        Err(PyRuntimeError::new_err(NO_RECORDER))
    }

    /// Refuses: no recorder in this build.
    pub fn save_sweep(_: Python<'_>, _: &SweepRecord, _: &Path) -> PyResult<()> {
        Err(PyRuntimeError::new_err(NO_RECORDER))
    }

    /// Refuses: no recorder in this build.
    pub fn sweep_bytes(_: Python<'_>, _: &SweepRecord) -> PyResult<Vec<u8>> {
        Err(PyRuntimeError::new_err(NO_RECORDER))
    }
}

#[cfg(feature = "rrd")]
mod with_recorder {
    use std::path::Path;
    use std::sync::atomic::AtomicBool;

    use endoplan::output::presentation::{with_system, Presentation, Visit};
    use endoplan::output::record::SessionRecording;
    use endoplan::sweep::driver::SweepRequest;
    use endoplan::sweep::results::SweepResults;
    use endoplan_core::config::{Defaults, Request};
    use endoplan_core::model::SpeedHooks;
    use endoplan_core::plan::Plan;
    use endoplan_core::report::Document;
    use endoplan_core::session::{self, Interruptible, NoRecording, Recorder};
    use pyo3::exceptions::{PyOSError, PyRuntimeError, PyRuntimeWarning};
    use pyo3::prelude::*;
    use serde_json::Value;

    use crate::args::value_error;
    use crate::interrupt;
    use crate::rrd::SweepRecord;

    /// Writes the recording of `request`'s session to `path`, as `endoplan --save path` does;
    /// `expected` is the `Plan`'s document, which the session solved again must reproduce.
    pub fn save_plan(py: Python<'_>, request: &Request, expected: &Document, path: &Path) -> PyResult<()> {
        let warnings =
            interrupt::detached(py, |stop| with_system(request.system, RecordPlan { request, expected, path, stop }))??;
        for w in warnings {
            let line = std::ffi::CString::new(w).unwrap_or_default();
            PyErr::warn(py, py.get_type::<PyRuntimeWarning>().as_any(), &line, 1)?;
        }
        Ok(())
    }

    /// The bytes of the recording [`save_plan`] writes (through a file in a temporary folder).
    pub fn plan_bytes(py: Python<'_>, request: &Request, expected: &Document) -> PyResult<Vec<u8>> {
        through_file(|path| save_plan(py, request, expected, path))
    }

    /// The bytes of the recording [`save_sweep`] writes (through a file in a temporary folder).
    pub fn sweep_bytes(py: Python<'_>, record: &SweepRecord) -> PyResult<Vec<u8>> {
        through_file(|path| save_sweep(py, record, path))
    }

    /// What `save` writes to a file in a new temporary folder, read back (the folder is removed).
    fn through_file(save: impl FnOnce(&Path) -> PyResult<()>) -> PyResult<Vec<u8>> {
        let dir = tempfile::tempdir().map_err(|e| PyOSError::new_err(format!("a temporary folder: {e}")))?;
        let path = dir.path().join("recording.rrd");
        save(&path)?;
        std::fs::read(&path).map_err(|e| PyOSError::new_err(format!("reading {}: {e}", path.display())))
    }

    /// Writes the sweep's recording to `path`, as `endoplan sweep --save path` does.
    pub fn save_sweep(py: Python<'_>, record: &SweepRecord, path: &Path) -> PyResult<()> {
        py.detach(|| with_system(record.set.base.system, RecordSweep { record, path }))
    }

    /// The session of `request` solved again with the recorder attached.
    struct RecordPlan<'a> {
        request: &'a Request,
        expected: &'a Document,
        path: &'a Path,
        stop: &'a AtomicBool,
    }

    impl Visit for RecordPlan<'_> {
        type Output = PyResult<Vec<String>>;
        fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
        where
            S: SpeedHooks<N, M, R> + Presentation<N, M, R> + Clone + Send + Sync + 'static,
        {
            let config = self.request.validate_for(sys).map_err(value_error)?;
            let plan = Plan::of_request(self.request);
            let os_error = |e: endoplan::output::sinks::SinkError| PyOSError::new_err(e.to_string());
            let mut recording =
                SessionRecording::save(self.path, &config, Defaults::RECORD_EVERY, &plan).map_err(os_error)?;
            let mut none = NoRecording;
            let inner: &mut dyn Recorder<N, M, R> = match recording.recorder() {
                Some(r) => r,
                None => &mut none,
            };
            let mut guarded = Interruptible::new(inner, self.stop);
            let outcome = session::run(&config, &mut guarded);
            if guarded.interrupted {
                // Dropping the recording removes its temporary file; the caller raises the
                // signal's exception.
                return Ok(Vec::new());
            }
            let again = outcome.document(&config);
            if !same_numbers(&again, self.expected) {
                return Err(PyRuntimeError::new_err(
                    "the plan solved again gave other numbers than the Plan's: no recording was written",
                ));
            }
            let mut warnings = recording.warnings.clone();
            warnings.extend(recording.finish().map_err(os_error)?.warnings);
            Ok(warnings)
        }
    }

    /// Whether two documents hold the same numbers, wall times aside.
    fn same_numbers(a: &Document, b: &Document) -> bool {
        fn without_times(mut v: Value) -> Value {
            if let Some(runs) = v.get_mut("runs").and_then(Value::as_array_mut) {
                for run in runs.iter_mut().filter_map(Value::as_object_mut) {
                    run.remove("wall_time_s");
                }
            }
            v
        }
        match (serde_json::to_value(a), serde_json::to_value(b)) {
            (Ok(a), Ok(b)) => without_times(a) == without_times(b),
            _ => false,
        }
    }

    /// A solved sweep's recording.
    struct RecordSweep<'a> {
        record: &'a SweepRecord,
        path: &'a Path,
    }

    impl Visit for RecordSweep<'_> {
        type Output = PyResult<()>;
        fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
        where
            S: SpeedHooks<N, M, R> + Presentation<N, M, R> + Clone + Send + Sync + 'static,
        {
            // What identifies the sweep (parameters, fingerprint, plan), as the CLI computes it.
            let request = SweepRequest { problems: self.record.set.clone(), ..SweepRequest::default() };
            let meta = request.validate_for(sys).map_err(value_error)?.meta;
            let results = SweepResults {
                problems: self.record.problems.clone(),
                summary: self.record.summary.clone(),
                threads: self.record.threads,
                elapsed: self.record.elapsed,
                interrupted: false,
                meta,
            };
            endoplan::sweep::rrd::save(self.path, &results).map_err(|e| PyOSError::new_err(e.to_string()))
        }
    }
}
