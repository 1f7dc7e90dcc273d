//! `endoplan merge A.json B.json …`: recombines the JSON documents of `endoplan sweep --shard K/N`
//! into the document one unsharded sweep gives (rows in problem order, the summary recomputed
//! over all rows; only the timing differs). Every file is read and checked before anything is
//! written: each must be a complete sweep document, all must share one fingerprint and one N, no
//! shard may be given twice and none may be missing.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use nalgebra::{DVector, SVector};
use rayon::prelude::*;
use serde_json::error::Category;
use thiserror::Error;

use endoplan_core::method::basis::FourierBasis;
use endoplan_core::method::integration::Integrator;
use endoplan_core::model::SpeedHooks;
use endoplan_core::sweep::{ground_path, summarize, Outcome, ProblemResult, RunRow};
use endoplan_core::systems::{with_system, Visit};

use crate::sweep::error::SweepError;
use crate::sweep::files::{Document, Outputs, ProblemJson, FORMAT, FORMAT_VERSION};
use crate::sweep::results::{SweepMeta, SweepResults};
use crate::sweep::shard::{Parameters, Shard, SHARDS_MAX};

/// Why shards cannot be merged.
#[derive(Debug, Error)]
pub enum MergeError {
    /// No input files.
    #[error("merge: no files given; expected the JSON files of `endoplan sweep --shard K/N --json FILE` (endoplan merge A.json B.json …)")]
    NoFiles,
    /// A file that cannot be used: missing, a directory, unreadable, not JSON, truncated, or not a
    /// complete sweep document.
    #[error("merge: {path}: {problem}")]
    BadFile {
        /// The file.
        path: String,
        /// What is wrong with it.
        problem: String,
    },
    /// Two files were solved with different θ-steps.
    #[error("merge: {path}: --theta-step {found} differs from {first}'s {expected}: shards of different θ-steps do not merge")]
    ThetaStep {
        /// The file.
        path: String,
        /// Its θ-step.
        found: String,
        /// The first file.
        first: String,
        /// The first file's θ-step.
        expected: String,
    },
    /// One file was solved with `--check-resolution` and another without.
    #[error("merge: {path} was solved {found} --check-resolution and {first} {expected}: shards with and without the check do not merge")]
    CheckResolution {
        /// The file.
        path: String,
        /// "with" or "without".
        found: &'static str,
        /// The first file.
        first: String,
        /// "with" or "without".
        expected: &'static str,
    },
    /// Two files come from different sweeps.
    #[error("merge: {path}: fingerprint {found} differs from {first}'s {expected}: the files come from different sweeps (other problems or settings)")]
    Fingerprint {
        /// The file.
        path: String,
        /// Its fingerprint.
        found: String,
        /// The first file.
        first: String,
        /// The first file's fingerprint.
        expected: String,
    },
    /// Two files split the sweep into different numbers of shards.
    #[error("merge: {path}: shard {shard} does not fit {first}, which is one of {n} shards")]
    ShardCount {
        /// The file.
        path: String,
        /// Its shard.
        shard: Shard,
        /// The first file.
        first: String,
        /// The first file's N.
        n: usize,
    },
    /// Two files hold the same shard.
    #[error("merge: {path}: shard {shard} overlaps {other}, which holds the same shard{example}")]
    Overlap {
        /// The file.
        path: String,
        /// Its shard.
        shard: Shard,
        /// The file it overlaps.
        other: String,
        /// " (problem i is in both)", when the shard is not empty.
        example: String,
    },
    /// A shard that stopped early (Ctrl-C) or lost rows.
    #[error("merge: {path}: shard {shard} is incomplete: {got} of its {expected} problems{why}")]
    Incomplete {
        /// The file.
        path: String,
        /// Its shard.
        shard: Shard,
        /// Rows present.
        got: usize,
        /// Rows of a complete shard.
        expected: usize,
        /// " (the sweep was interrupted)" when the document says so.
        why: String,
    },
    /// Shards not given.
    #[error("merge: shard{plural} {ks} of {n} missing: every K in 1..={n} is needed (given: {given})")]
    Missing {
        /// The missing K values, comma-separated.
        ks: String,
        /// "s" for more than one.
        plural: &'static str,
        /// N.
        n: usize,
        /// The files given and their shards.
        given: String,
    },
    /// An output path or a write failed.
    #[error(transparent)]
    Output {
        /// The output's error.
        #[from]
        source: SweepError,
    },
}

/// What `endoplan merge` is asked.
#[derive(Debug, Clone, Default)]
pub struct MergeRequest {
    /// The shards' JSON files.
    pub files: Vec<PathBuf>,
    /// `--json FILE`.
    pub json: Option<PathBuf>,
    /// `--csv FILE`.
    pub csv: Option<PathBuf>,
    /// `--save FILE.rrd`.
    pub save: Option<PathBuf>,
}

fn bad(path: &Path, problem: impl Into<String>) -> MergeError {
    MergeError::BadFile { path: path.display().to_string(), problem: problem.into() }
}

/// Reads one sweep document and checks it on its own (format, shard, row indices, runs).
pub fn read_document(path: &Path) -> Result<Document, MergeError> {
    match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(bad(path, "no such file")),
        Err(e) => return Err(bad(path, format!("cannot read it ({e})"))),
        Ok(m) if m.is_dir() => return Err(bad(path, "is a directory, not a sweep JSON file")),
        Ok(_) => {}
    }
    let bytes = std::fs::read(path).map_err(|e| bad(path, format!("cannot read it ({e})")))?;
    let value: serde_json::Value = serde_json::from_slice(&bytes).map_err(|e| match e.classify() {
        Category::Eof => bad(path, format!("truncated or empty: the JSON ends early ({e})")),
        _ => bad(path, format!("corrupt: not valid JSON ({e})")),
    })?;
    let format = value.get("format").and_then(|f| f.as_str());
    if format != Some(FORMAT) {
        return Err(bad(path, "not an endoplan sweep document (no \"format\": \"endoplan sweep\"; write it with `endoplan sweep --json FILE`)"));
    }
    let version = value.get("format_version").and_then(serde_json::Value::as_u64);
    if version != Some(u64::from(FORMAT_VERSION)) {
        return Err(bad(
            path,
            format!(
                "format version {} is not {FORMAT_VERSION}, the one this endoplan reads",
                version.map_or_else(|| "(missing)".to_string(), |v| v.to_string())
            ),
        ));
    }
    let doc: Document = serde_json::from_value(value)
        .map_err(|e| bad(path, format!("corrupt: not a complete endoplan sweep document ({e})")))?;
    check_document(path, &doc)?;
    Ok(doc)
}

/// The checks one document must pass on its own.
fn check_document(path: &Path, doc: &Document) -> Result<(), MergeError> {
    let shard = shard_of(doc);
    if shard.k == 0 || shard.k > shard.n || shard.n > SHARDS_MAX {
        return Err(bad(path, format!("corrupt: shard {shard} is not K/N with 1 ≤ K ≤ N ≤ {SHARDS_MAX}")));
    }
    let mut last: Option<usize> = None;
    for p in &doc.problems {
        if p.index >= doc.problem_count || !shard.contains(p.index) {
            return Err(bad(
                path,
                format!("corrupt: problem {} is not in shard {shard} of {} problems", p.index, doc.problem_count),
            ));
        }
        if last.is_some_and(|l| l >= p.index) {
            return Err(bad(path, format!("corrupt: problem {} is out of order or given twice", p.index)));
        }
        last = Some(p.index);
        if p.runs.len() != doc.sweep.runs.len() {
            return Err(bad(
                path,
                format!("corrupt: problem {} has {} runs, the sweep {}", p.index, p.runs.len(), doc.sweep.runs.len()),
            ));
        }
    }
    Ok(())
}

/// The shard of a document (1/1 for an unsharded sweep).
fn shard_of(doc: &Document) -> Shard {
    doc.shard.unwrap_or(Shard { k: 1, n: 1 })
}

/// The checks between documents: one sweep, one N, every shard once and complete.
pub fn check_shards(docs: &[(PathBuf, Document)]) -> Result<(), MergeError> {
    let Some((first_path, first)) = docs.first() else { return Err(MergeError::NoFiles) };
    let name = |p: &Path| p.display().to_string();
    let n = shard_of(first).n;
    let mut seen: BTreeMap<usize, &Path> = BTreeMap::new();
    for (path, doc) in docs {
        if doc.sweep.theta_step != first.sweep.theta_step {
            return Err(MergeError::ThetaStep {
                path: name(path),
                found: doc.sweep.theta_step.clone(),
                first: name(first_path),
                expected: first.sweep.theta_step.clone(),
            });
        }
        if doc.sweep.check_resolution != first.sweep.check_resolution {
            let with = |c: bool| if c { "with" } else { "without" };
            return Err(MergeError::CheckResolution {
                path: name(path),
                found: with(doc.sweep.check_resolution),
                first: name(first_path),
                expected: with(first.sweep.check_resolution),
            });
        }
        if doc.fingerprint != first.fingerprint {
            return Err(MergeError::Fingerprint {
                path: name(path),
                found: doc.fingerprint.clone(),
                first: name(first_path),
                expected: first.fingerprint.clone(),
            });
        }
        if doc.problem_count != first.problem_count || doc.sweep != first.sweep {
            return Err(bad(path, format!("corrupt: same fingerprint as {} but other parameters", name(first_path))));
        }
        let shard = shard_of(doc);
        if shard.n != n {
            return Err(MergeError::ShardCount { path: name(path), shard, first: name(first_path), n });
        }
        if let Some(other) = seen.get(&shard.k) {
            let example = doc.problems.first().map_or(String::new(), |p| format!(" (problem {} is in both)", p.index));
            return Err(MergeError::Overlap { path: name(path), shard, other: name(other), example });
        }
        seen.insert(shard.k, path);
        let expected = shard.size(doc.problem_count);
        if doc.interrupted || doc.problems.len() != expected {
            let why = if doc.interrupted { " (the sweep was interrupted)".to_string() } else { String::new() };
            return Err(MergeError::Incomplete { path: name(path), shard, got: doc.problems.len(), expected, why });
        }
    }
    let missing: Vec<String> = (1..=n).filter(|k| !seen.contains_key(k)).map(|k| k.to_string()).collect();
    if !missing.is_empty() {
        let given: Vec<String> = docs.iter().map(|(p, d)| format!("{} = {}", name(p), shard_of(d))).collect();
        return Err(MergeError::Missing {
            plural: if missing.len() == 1 { "" } else { "s" },
            ks: missing.join(", "),
            n,
            given: given.join(", "),
        });
    }
    Ok(())
}

/// The final ground path of `lambda` on problem `p` of `system`, re-integrated exactly as the
/// planner did (the same RK4 forward pass, so the same samples), for the recording; empty when
/// the run had no evaluated path.
fn recompute_path<S, const N: usize, const M: usize, const R: usize>(
    system: &S,
    params: &Parameters,
    p: &ProblemJson,
    lambda: &[f64],
) -> Vec<[f32; 2]>
where
    S: SpeedHooks<N, M, R>,
{
    let basis = FourierBasis::new(M, params.harmonics, p.horizon);
    if lambda.len() != basis.len() || p.q0.len() != N {
        return Vec::new();
    }
    let mut it = Integrator::<N, M, R>::new(basis, params.steps);
    let q0 = SVector::<f64, N>::from_column_slice(&p.q0);
    match it.forward(system, &q0, &DVector::from_column_slice(lambda)) {
        Ok(()) => ground_path(system, &it.trajectory),
        Err(_) => Vec::new(),
    }
}

/// The sweep's result rows of document rows, with the final paths re-integrated for the system
/// of the sweep when `paths` (its default parameters: those of the sweep, which cannot be set).
struct ResultRows<'a> {
    params: &'a Parameters,
    rows: Vec<ProblemJson>,
    paths: bool,
}

impl Visit for ResultRows<'_> {
    type Output = Vec<ProblemResult>;
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Vec<ProblemResult>
    where
        S: SpeedHooks<N, M, R> + Clone + Send + Sync + 'static,
    {
        let (params, paths) = (self.params, self.paths);
        self.rows
            .into_par_iter()
            .map(|p| {
                let runs = p
                    .runs
                    .iter()
                    .map(|j| RunRow {
                        outcome: Outcome::of(j.status, j.crossings.len()),
                        ground_path: if paths && j.final_error.is_some() {
                            recompute_path(&sys, params, &p, &j.lambda)
                        } else {
                            Vec::new()
                        },
                        json: j.clone(),
                    })
                    .collect();
                ProblemResult { index: p.index, target: p.target.clone(), q0: p.q0.clone(), horizon: p.horizon, runs }
            })
            .collect()
    }
}

/// Merges checked documents into the results of the whole sweep; `paths` re-integrates the
/// final paths (needed only for the recording). Timing: the largest thread count, the sum of
/// the shards' wall times.
pub fn merge_documents(docs: Vec<(PathBuf, Document)>, paths: bool) -> Result<SweepResults, MergeError> {
    check_shards(&docs)?;
    let Some((_, first)) = docs.first() else { return Err(MergeError::NoFiles) };
    let parameters = first.sweep.clone();
    let meta = SweepMeta {
        parameters: parameters.clone(),
        fingerprint: first.fingerprint.clone(),
        shard: None,
        problem_count: first.problem_count,
        // The shards' plan without its shard: the plan of the unsharded sweep.
        plan: first.plan.clone().map(|mut p| {
            if let Some(toml::Value::Table(sweep)) = p.get_mut("sweep") {
                sweep.remove("shard");
            }
            p
        }),
    };
    let threads = docs.iter().map(|(_, d)| d.timing.threads).max().unwrap_or(1);
    let elapsed: f64 = docs.iter().map(|(_, d)| d.timing.elapsed_s).filter(|t| t.is_finite() && *t >= 0.0).sum();
    let mut rows: Vec<ProblemJson> = docs.into_iter().flat_map(|(_, d)| d.problems).collect();
    rows.sort_by_key(|p| p.index);
    let problems = with_system(parameters.system, ResultRows { params: &parameters, rows, paths });
    let summary = summarize(&problems);
    Ok(SweepResults {
        problems,
        summary,
        threads,
        elapsed: Duration::try_from_secs_f64(elapsed).unwrap_or_default(),
        interrupted: false,
        meta,
    })
}

impl MergeRequest {
    /// Checks the output paths, reads and checks every file, and merges them; nothing is written
    /// (the caller writes the returned outputs).
    pub fn run(&self) -> Result<(SweepResults, Outputs), MergeError> {
        if self.files.is_empty() {
            return Err(MergeError::NoFiles);
        }
        let outputs = Outputs::validate(self.json.clone(), self.csv.clone(), self.save.clone())?;
        let docs =
            self.files.iter().map(|p| read_document(p).map(|d| (p.clone(), d))).collect::<Result<Vec<_>, _>>()?;
        let results = merge_documents(docs, outputs.save.is_some())?;
        Ok((results, outputs))
    }
}
