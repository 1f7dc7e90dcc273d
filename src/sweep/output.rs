//! The sweep's files: `--json FILE` (every problem's row and the summary), `--csv FILE` (one line
//! per problem and algorithm) and `--save FILE.rrd`. Each path is checked before anything is
//! computed, and each file is written atomically ([`crate::atomic_file`]: a uniquely named
//! temporary file beside it, synced, then renamed).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{ProblemResult, SweepError, SweepResults};
use crate::atomic_file::{self, AtomicFile, AtomicFileError};
use crate::report::RunJson;

/// The validated output paths.
#[derive(Debug, Clone, Default)]
pub struct Outputs {
    /// `--json`.
    pub json: Option<PathBuf>,
    /// `--csv`.
    pub csv: Option<PathBuf>,
    /// `--save`.
    pub save: Option<PathBuf>,
}

/// Checks that `path` can be written: a file name, not a directory, in an existing directory
/// where a file can be created (probed with a temporary file, which is removed again).
fn check_path(flag: &'static str, path: &Path) -> Result<(), SweepError> {
    let bad = |problem: String| SweepError::BadOutput { flag, path: path.display().to_string(), problem };
    if path.as_os_str().is_empty() || path.file_name().is_none() {
        return Err(bad("not a file name".into()));
    }
    match AtomicFile::create(path) {
        Ok(_probe) => Ok(()),
        Err(AtomicFileError::NoSuchDirectory { .. }) => Err(bad("its directory does not exist".into())),
        Err(AtomicFileError::IsDirectory { .. }) => Err(bad("is a directory".into())),
        Err(e) => Err(bad(e.to_string())),
    }
}

impl Outputs {
    /// Checks the three paths: writable, distinct, and `.rrd` for the recording.
    pub fn validate(json: Option<PathBuf>, csv: Option<PathBuf>, save: Option<PathBuf>) -> Result<Self, SweepError> {
        let all = [("json", &json), ("csv", &csv), ("save", &save)];
        if let Some(p) = &save {
            if p.extension().and_then(|e| e.to_str()) != Some("rrd") {
                return Err(SweepError::BadOutput {
                    flag: "save",
                    path: p.display().to_string(),
                    problem: "expected a file name ending in .rrd".into(),
                });
            }
        }
        for (flag, p) in all {
            if let Some(p) = p {
                check_path(flag, p)?;
            }
        }
        for (i, (fa, a)) in all.iter().enumerate() {
            for (fb, b) in &all[i + 1..] {
                if let (Some(a), Some(b)) = (a, b) {
                    if a == b {
                        return Err(SweepError::BadOutput {
                            flag: fb,
                            path: b.display().to_string(),
                            problem: format!("the same file as --{fa}"),
                        });
                    }
                }
            }
        }
        Ok(Self { json, csv, save })
    }

    /// Writes every requested file.
    pub fn write(&self, results: &SweepResults) -> Result<(), SweepError> {
        if let Some(p) = &self.json {
            let text = serde_json::to_string_pretty(&document(results))
                .map_err(|e| SweepError::Write { path: p.display().to_string(), detail: e.to_string() })?;
            write_atomically(p, text.as_bytes())?;
        }
        if let Some(p) = &self.csv {
            write_atomically(p, csv(&results.problems).as_bytes())?;
        }
        if let Some(p) = &self.save {
            super::rrd::save(p, results)?;
        }
        Ok(())
    }
}

/// Writes `bytes` to `path` atomically ([`atomic_file::write`]).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    atomic_file::write(path, bytes)
        .map_err(|e| SweepError::Write { path: path.display().to_string(), detail: e.to_string() })
}

/// One problem's row of the JSON document.
#[derive(Debug, Clone, Serialize)]
pub struct ProblemJson<'a> {
    /// y_d.
    pub target: [f64; 3],
    /// q0.
    pub q0: [f64; 5],
    /// T.
    pub horizon: f64,
    /// The same run objects as the single run's `--json`.
    pub runs: Vec<&'a RunJson>,
}

/// How the sweep ran (kept apart: it depends on the machine, not on the problems).
#[derive(Debug, Clone, Serialize)]
pub struct Timing {
    /// Worker threads.
    pub threads: usize,
    /// Wall time of the whole set.
    pub elapsed_s: f64,
    /// Problems per second.
    pub problems_per_s: f64,
}

/// The `--json` document.
#[derive(Debug, Clone, Serialize)]
pub struct Document<'a> {
    /// Every problem in order.
    pub problems: Vec<ProblemJson<'a>>,
    /// The summary.
    pub summary: &'a super::Summary,
    /// Threads and time.
    pub timing: Timing,
}

/// The JSON document of `results`.
pub fn document(results: &SweepResults) -> Document<'_> {
    Document {
        problems: results
            .problems
            .iter()
            .map(|p| ProblemJson {
                target: p.target,
                q0: p.q0,
                horizon: p.horizon,
                runs: p.runs.iter().map(|r| &r.json).collect(),
            })
            .collect(),
        summary: &results.summary,
        timing: Timing {
            threads: results.threads,
            elapsed_s: results.elapsed.as_secs_f64(),
            problems_per_s: results.problems_per_second(),
        },
    }
}

/// The CSV header.
pub const CSV_HEADER: &str = "problem,x,y,psi,horizon,algorithm,variant,status,outcome,iterations,final_error,\
crossings,north,south,min_abs_sin_q4,path_length,control_energy,wall_time_s,reason";

fn opt(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// A CSV field, quoted when it holds a comma, quote or line break.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The CSV text: a header and one line per problem and algorithm.
pub fn csv(problems: &[ProblemResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{CSV_HEADER}");
    for (i, p) in problems.iter().enumerate() {
        for r in &p.runs {
            let j = &r.json;
            let north = j.crossings.iter().filter(|c| c.pole == crate::poles::Pole::North).count();
            let status = match j.status {
                crate::planner::Status::Converged => "converged",
                crate::planner::Status::NotConverged => "not_converged",
                crate::planner::Status::Failed => "failed",
            };
            let _ = writeln!(
                s,
                "{i},{},{},{},{},{},{},{status},{},{},{},{},{north},{},{},{},{},{},{}",
                p.target[0],
                p.target[1],
                p.target[2],
                p.horizon,
                j.algorithm,
                j.variant,
                r.outcome.word(),
                j.iterations,
                opt(j.final_error),
                j.crossings.len(),
                j.crossings.len() - north,
                opt(j.min_abs_sin_q4),
                j.path_length,
                j.control_energy,
                j.wall_time_s,
                field(j.reason.as_deref().unwrap_or("")),
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_with_commas_or_quotes_are_quoted() {
        assert_eq!(field("plain"), "plain");
        assert_eq!(field("a, b"), "\"a, b\"");
        assert_eq!(field("say \"x\""), "\"say \"\"x\"\"\"");
    }

    #[test]
    fn output_paths_are_checked_before_use() {
        let dir = tempfile::tempdir().unwrap();
        let ok = dir.path().join("a.json");
        assert!(Outputs::validate(Some(ok.clone()), None, None).is_ok());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "the probe must be removed");
        let e = Outputs::validate(Some(dir.path().to_path_buf()), None, None).unwrap_err().to_string();
        assert!(e.contains("is a directory"), "{e}");
        let e = Outputs::validate(None, Some(dir.path().join("no/such/x.csv")), None).unwrap_err().to_string();
        assert!(e.contains("--csv") && e.contains("does not exist"), "{e}");
        let e = Outputs::validate(None, None, Some(dir.path().join("x.json"))).unwrap_err().to_string();
        assert!(e.contains(".rrd"), "{e}");
        let e = Outputs::validate(Some(ok.clone()), Some(ok.clone()), None).unwrap_err().to_string();
        assert!(e.contains("the same file as --json"), "{e}");
    }

    #[test]
    fn atomic_write_replaces_the_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.csv");
        std::fs::write(&p, "old").unwrap();
        write_atomically(&p, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
