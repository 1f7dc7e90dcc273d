//! `endoplan.sweep`: the CLI's sweep computation (the core's problem set, `solve_all` and
//! summary), with the rows as columns of NumPy arrays: one row per problem and run, with the
//! columns of `endoplan sweep --csv`, read from the core's JSON run objects by their keys.

use std::sync::atomic::AtomicBool;

use endoplan_core::model::SpeedHooks;
use endoplan_core::report::ResolutionJson;
use endoplan_core::sweep::{self as core_sweep, ProblemResult, ProblemSet, Summary};
use endoplan_core::systems::{with_system, Visit};
use numpy::PyArray1;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;

use crate::args::{self, planning_keywords, value_error, with_keywords, Arg, Given};
use crate::convert::{json, word};
use crate::interrupt;
use crate::rrd::SweepRecord;

/// The type of a column.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Int,
    Float,
    Bool,
    Str,
}

/// Where a run column's values come from.
#[derive(Debug, Clone, Copy)]
enum Source {
    /// The run JSON's key.
    Key(&'static str, Kind),
    /// The sweep's outcome class ("converged", "converged-through-watched", …).
    Outcome,
    /// The number of crossings of the final path.
    CrossingCount,
    /// Their labels, space-separated ("N N S").
    CrossingLabels,
}

/// The run columns, in the order of `endoplan sweep --csv` after `problem`, the target's
/// coordinates and `horizon`.
const RUN_COLUMNS: [(&str, Source); 27] = [
    ("algorithm", Source::Key("algorithm", Kind::Str)),
    ("variant", Source::Key("variant", Kind::Str)),
    ("status", Source::Key("status", Kind::Str)),
    ("outcome", Source::Outcome),
    ("iterations", Source::Key("iterations", Kind::Int)),
    ("final_error", Source::Key("final_error", Kind::Float)),
    ("crossings", Source::CrossingCount),
    ("crossing_labels", Source::CrossingLabels),
    ("min_margin", Source::Key("min_margin", Kind::Float)),
    ("path_length", Source::Key("path_length", Kind::Float)),
    ("control_energy", Source::Key("control_energy", Kind::Float)),
    ("wall_time_s", Source::Key("wall_time_s", Kind::Float)),
    ("reason", Source::Key("reason", Kind::Str)),
    ("name", Source::Key("name", Kind::Str)),
    ("pole_guard", Source::Key("pole_guard", Kind::Bool)),
    ("iterates_crossing", Source::Key("iterates_crossing", Kind::Int)),
    ("rejected_steps", Source::Key("rejected_steps", Kind::Int)),
    ("reason_kind", Source::Key("reason_kind", Kind::Str)),
    ("min_margin_all", Source::Key("min_margin_all", Kind::Float)),
    ("theta_step", Source::Key("theta_step", Kind::Str)),
    ("accepted_steps", Source::Key("accepted_steps", Kind::Int)),
    ("error_rejections", Source::Key("error_rejections", Kind::Int)),
    ("crossing_rejections", Source::Key("crossing_rejections", Kind::Int)),
    ("undefined_rejections", Source::Key("undefined_rejections", Kind::Int)),
    ("k_evaluations", Source::Key("k_evaluations", Kind::Int)),
    ("j_evaluations", Source::Key("j_evaluations", Kind::Int)),
    ("theta_reached", Source::Key("theta_reached", Kind::Float)),
];

/// A column's values.
#[derive(Debug, Clone)]
enum Column {
    Int(Vec<i64>),
    Float(Vec<f64>),
    Bool(Vec<bool>),
    Str(Vec<Option<String>>),
}

impl Column {
    fn of(kind: Kind) -> Self {
        match kind {
            Kind::Int => Column::Int(Vec::new()),
            Kind::Float => Column::Float(Vec::new()),
            Kind::Bool => Column::Bool(Vec::new()),
            Kind::Str => Column::Str(Vec::new()),
        }
    }

    /// Appends the JSON value `v` (null: NaN or None); a value of another type is an error.
    fn push(&mut self, key: &str, v: &Value) -> PyResult<()> {
        let ok = match (&mut *self, v) {
            (Column::Float(c), Value::Null) => {
                c.push(f64::NAN);
                true
            }
            (Column::Float(c), v) => v.as_f64().map(|x| c.push(x)).is_some(),
            (Column::Int(c), v) => v.as_i64().map(|x| c.push(x)).is_some(),
            (Column::Bool(c), v) => v.as_bool().map(|x| c.push(x)).is_some(),
            (Column::Str(c), Value::Null) => {
                c.push(None);
                true
            }
            (Column::Str(c), v) => v.as_str().map(|x| c.push(Some(x.to_string()))).is_some(),
        };
        ok.then_some(())
            .ok_or_else(|| PyRuntimeError::new_err(format!("the run JSON's '{key}' is {v}, not a {self:?}")))
    }

    fn into_py<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match self {
            Column::Int(v) => PyArray1::from_vec(py, v).into_any(),
            Column::Float(v) => PyArray1::from_vec(py, v).into_any(),
            Column::Bool(v) => PyArray1::from_vec(py, v).into_any(),
            Column::Str(v) => {
                let list = PyList::new(py, v)?;
                let kwargs = PyDict::new(py);
                kwargs.set_item("dtype", "object")?;
                py.import("numpy")?.getattr("array")?.call((list,), Some(&kwargs))?
            }
        })
    }
}

/// A coordinate's name in ASCII, as the CSV header spells it (ψ as `psi`).
fn ascii_name(name: &str) -> String {
    const GREEK: [(char, &str); 6] =
        [('ψ', "psi"), ('φ', "phi"), ('θ', "theta"), ('β', "beta"), ('ω', "omega"), ('γ', "gamma")];
    name.chars().map(|c| GREEK.iter().find(|(g, _)| *g == c).map_or(c.to_string(), |(_, a)| (*a).to_string())).collect()
}

/// The rows of `problems` as named columns: `problem`, the output coordinates `names`, then
/// `horizon` and [`RUN_COLUMNS`], as in the CSV.
fn columns(problems: &[ProblemResult], names: &[&str]) -> PyResult<Vec<(String, Column)>> {
    let mut cols: Vec<(String, Column)> = vec![("problem".into(), Column::Int(Vec::new()))];
    cols.extend(names.iter().map(|n| (ascii_name(n), Column::Float(Vec::new()))));
    cols.push(("horizon".into(), Column::Float(Vec::new())));
    cols.extend(RUN_COLUMNS.iter().map(|&(name, source)| {
        let kind = match source {
            Source::Key(_, k) => k,
            Source::CrossingCount => Kind::Int,
            Source::Outcome | Source::CrossingLabels => Kind::Str,
        };
        (name.to_string(), Column::of(kind))
    }));
    for p in problems {
        for row in &p.runs {
            let run = serde_json::to_value(&row.json).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
            let crossings = run.get("crossings").and_then(Value::as_array).cloned().unwrap_or_default();
            let mut values = vec![Value::from(p.index)];
            values.extend(p.target.iter().map(|&x| Value::from(x)));
            values.push(Value::from(p.horizon));
            for &(name, source) in &RUN_COLUMNS {
                values.push(match source {
                    Source::Key(key, _) => run
                        .get(key)
                        .cloned()
                        .ok_or_else(|| PyRuntimeError::new_err(format!("the run JSON has no key '{key}' ({name})")))?,
                    Source::Outcome => Value::from(row.outcome.word()),
                    Source::CrossingCount => Value::from(crossings.len()),
                    Source::CrossingLabels => {
                        let labels: Vec<&str> = crossings.iter().filter_map(|c| c.get("label")?.as_str()).collect();
                        Value::from(labels.join(" "))
                    }
                });
            }
            for ((name, col), v) in cols.iter_mut().zip(&values) {
                col.push(name, v)?;
            }
        }
    }
    Ok(cols)
}

/// The columns of `check_resolution=True`, as the CSV's: `resolved` and the second solve's
/// θ-step, status, stop kind, crossing labels and evaluations of K.
fn check_columns(problems: &[ProblemResult]) -> Vec<(String, Column)> {
    let rows: Vec<_> =
        problems.iter().flat_map(|p| &p.runs).map(|r| (r.json.resolved, r.json.resolution.as_ref())).collect();
    let text =
        |f: &dyn Fn(&ResolutionJson) -> Option<String>| Column::Str(rows.iter().map(|(_, c)| c.and_then(f)).collect());
    vec![
        ("resolved".into(), Column::Bool(rows.iter().map(|(r, _)| r.unwrap_or(false)).collect())),
        ("check_theta_step".into(), text(&|c| Some(c.theta_step.clone()))),
        ("check_status".into(), text(&|c| word(&c.status).ok())),
        ("check_reason_kind".into(), text(&|c| c.reason_kind.map(|k| k.as_str().to_string()))),
        ("check_crossing_labels".into(), text(&|c| Some(c.crossings.join(" ")))),
        (
            "check_k_evaluations".into(),
            Column::Int(rows.iter().map(|(_, c)| c.map_or(-1, |c| c.k_evaluations as i64)).collect()),
        ),
    ]
}

/// A solved sweep, before it meets Python.
struct Swept {
    columns: Vec<(String, Column)>,
    summary: Summary,
    threads: usize,
    elapsed_s: f64,
    problems: usize,
    /// The solved problems, for the recording.
    solved: Vec<ProblemResult>,
    elapsed: std::time::Duration,
}

/// The sweep of `set` for its system, on its threads, stopped when `stop` is raised.
struct SweepJob<'a> {
    set: &'a ProblemSet,
    stop: &'a AtomicBool,
}

impl Visit for SweepJob<'_> {
    type Output = PyResult<Swept>;
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: SpeedHooks<N, M, R> + Clone + Send + Sync + 'static,
    {
        // The CLI's order: the base problem's flags, then the sweep's own (`build` checks both).
        let names = sys.info().output;
        let problems = self.set.build(sys).map_err(value_error)?;
        let solved = core_sweep::solve_all(&problems.problems, self.set.threads, Some(self.stop), &|| {})
            .map_err(value_error)?;
        let summary = core_sweep::summarize(&solved.problems);
        let mut columns = columns(&solved.problems, names)?;
        if self.set.base.check_resolution {
            columns.extend(check_columns(&solved.problems));
        }
        Ok(Swept {
            columns,
            summary,
            threads: solved.threads,
            elapsed_s: solved.elapsed.as_secs_f64(),
            problems: solved.problems.len(),
            solved: solved.problems,
            elapsed: solved.elapsed,
        })
    }
}

/// The result of `endoplan.sweep`: `rows`, a dict of equal-length NumPy arrays (one entry per
/// problem and run, the columns of `endoplan sweep --csv`: `pandas.DataFrame(result.rows)`),
/// and `summary`, the CLI's JSON summary per run (success rate, crossings, medians,
/// disagreements).
#[pyclass(frozen, module = "endoplan")]
pub struct Sweep {
    /// The rows, column by column.
    #[pyo3(get)]
    rows: Py<PyDict>,
    /// The summary, as the CLI's sweep JSON writes it.
    #[pyo3(get)]
    summary: Py<PyAny>,
    /// Problems solved.
    #[pyo3(get)]
    problems: usize,
    /// Worker threads that solved them.
    #[pyo3(get)]
    threads: usize,
    /// Wall time of the whole set in seconds.
    #[pyo3(get)]
    elapsed_s: f64,
    table: String,
    /// What its recording is made of.
    record: SweepRecord,
}

#[pymethods]
impl Sweep {
    /// The CLI's summary table.
    fn table(&self) -> &str {
        &self.table
    }

    /// Writes the sweep's Rerun recording to `path`, exactly as `endoplan sweep --save path` with
    /// the same flags writes it (a map of the targets per run coloured by outcome, the final
    /// paths, iterations per problem, histograms, the summary, the plan), atomically. Needs the
    /// recorder (the cargo feature `rrd`); `OSError` if `path` cannot be written.
    fn save_rrd(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        crate::rrd::save_sweep(py, &self.record, &path)
    }

    /// The recording `save_rrd` writes, as bytes.
    fn to_rrd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
        Ok(pyo3::types::PyBytes::new(py, &crate::rrd::sweep_bytes(py, &self.record)?))
    }

    /// Shows the recording inline in a Jupyter notebook with Rerun's notebook viewer, as
    /// `Plan.show` does.
    #[pyo3(signature = (width = None, height = None))]
    fn show<'py>(
        &self,
        py: Python<'py>,
        width: Option<Bound<'py, PyAny>>,
        height: Option<Bound<'py, PyAny>>,
    ) -> PyResult<()> {
        crate::rrd::show(py, (width, height), || self.to_rrd(py))
    }

    fn __repr__(&self) -> String {
        format!("<Sweep: {} problems, {} threads, {:.1} s>", self.problems, self.threads, self.elapsed_s)
    }
}

planning_keywords!(with_keywords {
    /// Solves many problems, exactly as `endoplan sweep` does: a grid of targets (`grid`,
    /// "A0:A1:NA,B0:B1:NB[,…]" over the output's coordinates in order) and/or `random` targets
    /// drawn from `box` ("A0:A1,B0:B1[,…]") with `seed`, each for every horizon of `horizons`,
    /// every problem with every run of `runs`, in parallel on `threads` workers (default:
    /// RAYON_NUM_THREADS, else one per core), with the GIL released. Without `grid` and `random`,
    /// the CLI's default grid. The problem parameters are `plan`'s, with the same defaults; a bad
    /// value raises `ValueError` with the CLI's message. Ctrl-C on the main thread raises
    /// `KeyboardInterrupt` (the problems being solved finish their current iteration).
    ///
    /// Returns a `Sweep`: `rows` (a dict of equal-length arrays for `pandas.DataFrame`) and the
    /// `summary`.
    fn sweep(py, given) -> PyResult<Sweep> {
        let set = args::problem_set(py, given)?;
        let key = set.base.system;
        let swept = interrupt::detached(py, |stop| with_system(key, SweepJob { set: &set, stop }))??;
        let record = SweepRecord {
            set,
            problems: swept.solved,
            summary: swept.summary.clone(),
            threads: swept.threads,
            elapsed: swept.elapsed,
        };
        let rows = PyDict::new(py);
        for (name, col) in swept.columns {
            rows.set_item(name, col.into_py(py)?)?;
        }
        Ok(Sweep {
            rows: rows.unbind(),
            summary: json(py, &swept.summary)?.unbind(),
            problems: swept.problems,
            threads: swept.threads,
            elapsed_s: swept.elapsed_s,
            table: swept.summary.table(),
            record,
        })
    }
}, grid, random, seed, r#box, horizons, threads);
