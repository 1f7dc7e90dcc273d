//! The export of a finished plan: the CLI's JSON document (the `--json` schema, with its
//! `plan` and each run's final `lambda`), each run gaining its final path (`path`: t, q(t), u(t))
//! and its per-iteration ‖e‖ and margin (`history`); and the same as two CSV files (the path, the iterations). Written atomically, as the
//! CLI writes its files.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use endoplan::output::atomic_file::{self, AtomicFileError};
use endoplan_core::method::planner::Run;
use serde_json::{json, Value};

/// One iteration of a run: its index, ‖e‖ and the smallest margin along its path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationPoint {
    /// The iteration (0: λ0).
    pub iteration: usize,
    /// ‖e‖ of that iterate.
    pub error_norm: f64,
    /// The smallest margin along its path (None: the system watches nothing).
    pub min_margin: Option<f64>,
}

/// One run's final path, its λ and its iterations.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// The run's name ("pinv", "dc+guard").
    pub run: String,
    /// The time step of the path, t_k = k·dt.
    pub dt: f64,
    /// q(t_k), one row per grid point.
    pub q: Vec<Vec<f64>>,
    /// u(t_k), one row per grid point.
    pub u: Vec<Vec<f64>>,
    /// The final λ.
    pub lambda: Vec<f64>,
    /// Every iteration recorded, in order.
    pub iterations: Vec<IterationPoint>,
}

impl Trace {
    /// The trace of `run` with the iterations seen while it ran.
    pub fn of_run<const N: usize, const M: usize, const R: usize>(
        run: &Run<N, M, R>,
        iterations: Vec<IterationPoint>,
    ) -> Self {
        Self {
            run: run.spec.name.clone(),
            dt: run.dt,
            q: run.trajectory.iter().map(|q| q.iter().copied().collect()).collect(),
            u: run.controls.iter().map(|u| u.iter().copied().collect()).collect(),
            lambda: run.lambda.iter().copied().collect(),
            iterations,
        }
    }
}

/// A finished plan, ready to be written.
#[derive(Debug, Clone, PartialEq)]
pub struct Export {
    /// The CLI's `--json` document of the plan (with its `plan` key).
    pub document: Value,
    /// The names of the state coordinates (the path CSV's q columns).
    pub state: Vec<String>,
    /// The names of the controls (the path CSV's u columns).
    pub controls: Vec<String>,
    /// One trace per run, in the document's order.
    pub traces: Vec<Trace>,
}

/// Why the export could not be written (exit-code table row 1: fix the output location).
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A file could not be written.
    #[error("export {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: AtomicFileError,
    },
}

/// A number for CSV and JSON: non-finite as empty / null.
fn cell(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

impl Export {
    /// The JSON document: the CLI's, each run with `path` {t, q, u} and `history` [{iteration,
    /// error_norm, min_margin}] added (the CLI's keys unchanged).
    pub fn json(&self) -> Value {
        let mut doc = self.document.clone();
        let Some(runs) = doc.get_mut("runs").and_then(Value::as_array_mut) else { return doc };
        for (run, trace) in runs.iter_mut().zip(&self.traces) {
            let Some(o) = run.as_object_mut() else { continue };
            let t: Vec<f64> = (0..trace.q.len().max(trace.u.len())).map(|k| k as f64 * trace.dt).collect();
            o.insert("path".into(), json!({ "t": t, "q": trace.q, "u": trace.u }));
            let its: Vec<Value> = trace
                .iterations
                .iter()
                .map(|p| json!({ "iteration": p.iteration, "error_norm": p.error_norm, "min_margin": p.min_margin }))
                .collect();
            o.insert("history".into(), Value::Array(its));
        }
        doc
    }

    /// The final paths: `run,k,t,q…,u…`, one line per run and grid point.
    pub fn path_csv(&self) -> String {
        let mut out = String::from("run,k,t");
        for name in self.state.iter().map(|s| format!("q_{s}")).chain(self.controls.iter().map(|c| format!("u_{c}"))) {
            let _ = write!(out, ",{name}");
        }
        out.push('\n');
        for tr in &self.traces {
            for k in 0..tr.q.len().max(tr.u.len()) {
                let _ = write!(out, "{},{k},{}", tr.run, cell(k as f64 * tr.dt));
                let pad = |row: Option<&Vec<f64>>, n: usize| -> Vec<String> {
                    (0..n).map(|i| row.and_then(|r| r.get(i)).map_or(String::new(), |v| cell(*v))).collect()
                };
                for v in pad(tr.q.get(k), self.state.len()).into_iter().chain(pad(tr.u.get(k), self.controls.len())) {
                    let _ = write!(out, ",{v}");
                }
                out.push('\n');
            }
        }
        out
    }

    /// The iterations: `run,iteration,error_norm,min_margin`, one line per run and iteration.
    pub fn iterations_csv(&self) -> String {
        let mut out = String::from("run,iteration,error_norm,min_margin\n");
        for tr in &self.traces {
            for p in &tr.iterations {
                let margin = p.min_margin.map_or(String::new(), cell);
                let _ = writeln!(out, "{},{},{},{margin}", tr.run, p.iteration, cell(p.error_norm));
            }
        }
        out
    }

    /// Writes `STEM.json`, `STEM.path.csv` and `STEM.iterations.csv` (each atomically); the
    /// files written.
    pub fn write(&self, stem: &Path) -> Result<Vec<PathBuf>, ExportError> {
        let with = |suffix: &str| {
            let mut name = stem.as_os_str().to_owned();
            name.push(suffix);
            PathBuf::from(name)
        };
        let mut text = serde_json::to_string_pretty(&self.json()).unwrap_or_default();
        text.push('\n');
        let files = [
            (with(".json"), text),
            (with(".path.csv"), self.path_csv()),
            (with(".iterations.csv"), self.iterations_csv()),
        ];
        for (path, text) in &files {
            atomic_file::write(path, text.as_bytes())
                .map_err(|source| ExportError::Write { path: path.clone(), source })?;
        }
        Ok(files.into_iter().map(|(p, _)| p).collect())
    }
}
