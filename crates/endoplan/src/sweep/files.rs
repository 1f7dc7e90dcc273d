//! The sweep's files: `--json FILE` (every problem's row and the summary), `--csv FILE` (one line
//! per problem and algorithm) and `--save FILE.rrd`. Each path is checked before anything is
//! computed, and each file is written atomically ([`crate::output::atomic_file`]: a uniquely named
//! temporary file beside it, synced, then renamed). `-` for `--json` or `--csv` is standard
//! output, written in one piece at the end. `endoplan merge` reads the JSON back.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use endoplan_core::sweep::{ProblemResult, RunRow, Summary};
use endoplan_core::systems::registry;

use crate::output::atomic_file::{self, AtomicFile, AtomicFileError};
use crate::sweep::error::SweepError;
use crate::sweep::results::SweepResults;
use crate::sweep::shard::{Parameters, Shard};
use endoplan_core::method::planner::{Status, StopKind};
use endoplan_core::report::RunJson;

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

/// Whether `path` names standard output (`-`).
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Checks that `path` can be written: a file name, not a directory, in an existing directory
/// where a file can be created (probed with a temporary file, which is removed again).
fn check_path(flag: &'static str, path: &Path) -> Result<(), SweepError> {
    let shown = || path.display().to_string();
    if path.as_os_str().is_empty() || path.file_name().is_none() {
        return Err(SweepError::BadOutput { flag, path: shown(), problem: "not a file name".into() });
    }
    let unwritable = |problem: String| SweepError::Unwritable { flag, path: shown(), problem };
    match AtomicFile::create(path) {
        Ok(_probe) => Ok(()),
        Err(AtomicFileError::NoSuchDirectory { .. }) => Err(unwritable("its directory does not exist".into())),
        Err(AtomicFileError::IsDirectory { .. }) => Err(unwritable("is a directory".into())),
        Err(e) => Err(unwritable(e.to_string())),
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
            if let Some(p) = p.as_ref().filter(|p| !is_stdout(p)) {
                check_path(flag, p)?;
            }
        }
        for (i, (fa, a)) in all.iter().enumerate() {
            for (fb, b) in &all[i + 1..] {
                if let (Some(a), Some(b)) = (a, b) {
                    if a == b {
                        let problem = if is_stdout(b) {
                            format!("standard output already carries --{fa}")
                        } else {
                            format!("the same file as --{fa}")
                        };
                        return Err(SweepError::BadOutput { flag: fb, path: b.display().to_string(), problem });
                    }
                }
            }
        }
        Ok(Self { json, csv, save })
    }

    /// Whether any file is requested.
    pub fn any(&self) -> bool {
        self.json.is_some() || self.csv.is_some() || self.save.is_some()
    }

    /// Whether `--json -` or `--csv -` writes to standard output (the summary table then goes to
    /// standard error).
    pub fn to_stdout(&self) -> bool {
        [&self.json, &self.csv].into_iter().flatten().any(|p| is_stdout(p))
    }

    /// Writes every requested file.
    pub fn write(&self, results: &SweepResults) -> Result<(), SweepError> {
        if let Some(p) = &self.json {
            let mut text = serde_json::to_string_pretty(&document(results))
                .map_err(|e| SweepError::Write { path: p.display().to_string(), detail: e.to_string() })?;
            text.push('\n');
            write_atomically(p, text.as_bytes())?;
        }
        if let Some(p) = &self.csv {
            let names = registry::info(results.meta.parameters.system).output;
            let check = results.meta.parameters.check_resolution;
            let text = csv(&results.problems, names, check)
                .map_err(|e| SweepError::Write { path: p.display().to_string(), detail: e })?;
            write_atomically(p, &text)?;
        }
        if let Some(p) = &self.save {
            crate::sweep::rrd::save(p, results)?;
        }
        Ok(())
    }
}

/// Writes `bytes` to `path` atomically ([`atomic_file::write`]), or to standard output for `-`
/// (a closed pipe, `--json - | head`, is not an error).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    if is_stdout(path) {
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        return match out.write_all(bytes).and_then(|()| out.flush()) {
            Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
                Err(SweepError::Write { path: "standard output".into(), detail: e.to_string() })
            }
            _ => Ok(()),
        };
    }
    atomic_file::write(path, bytes)
        .map_err(|e| SweepError::Write { path: path.display().to_string(), detail: e.to_string() })
}

/// What the `format` field of a sweep document says.
pub const FORMAT: &str = "endoplan sweep";
/// The version of the document's layout: 3 since the parameters hold the θ-step, the rows the
/// θ-stepping's counts and the summary the margins and rejections (2: the summary's keys speak
/// of the watched set, `through_watched_share`, …; 1 said `pole_share`).
pub const FORMAT_VERSION: u32 = 3;

/// One problem's row of the JSON document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProblemJson {
    /// Its index in the full problem list.
    pub index: usize,
    /// y_d.
    pub target: Vec<f64>,
    /// q0.
    pub q0: Vec<f64>,
    /// T.
    pub horizon: f64,
    /// The single run's `--json` run objects, without the pair, RTOL and every Δθ.
    pub runs: Vec<RunJson>,
}

/// How the sweep ran (kept apart: it depends on the machine, not on the problems).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Worker threads.
    pub threads: usize,
    /// Wall time of the whole set.
    pub elapsed_s: f64,
    /// Problems per second.
    pub problems_per_s: f64,
}

/// The `--json` document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Document {
    /// Always [`FORMAT`]: tells a sweep document from any other JSON.
    pub format: String,
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// The parameters shared by every problem.
    pub sweep: Parameters,
    /// The fingerprint of the parameters and the full problem list.
    pub fingerprint: String,
    /// `{"k": K, "n": N}` for a shard, null for the whole sweep (also after `merge`).
    pub shard: Option<Shard>,
    /// Problems in the full list (all shards).
    pub problem_count: usize,
    /// Whether Ctrl-C left problems out.
    pub interrupted: bool,
    /// Every problem solved, in order.
    pub problems: Vec<ProblemJson>,
    /// The summary (recomputed from the rows when a document is read back).
    #[serde(skip_deserializing)]
    pub summary: Summary,
    /// Threads and time.
    pub timing: Timing,
    /// The sweep's plan (`endoplan sweep --plan FILE.json` runs it again); absent in documents
    /// written before plan files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan: Option<toml::Table>,
}

/// The JSON document of `results`.
pub fn document(results: &SweepResults) -> Document {
    let meta = &results.meta;
    Document {
        format: FORMAT.to_string(),
        format_version: FORMAT_VERSION,
        sweep: meta.parameters.clone(),
        fingerprint: meta.fingerprint.clone(),
        shard: meta.shard,
        problem_count: meta.problem_count,
        interrupted: results.interrupted,
        problems: results
            .problems
            .iter()
            .map(|p| ProblemJson {
                index: p.index,
                target: p.target.clone(),
                q0: p.q0.clone(),
                horizon: p.horizon,
                runs: p.runs.iter().map(|r| r.json.clone()).collect(),
            })
            .collect(),
        summary: results.summary.clone(),
        timing: Timing {
            threads: results.threads,
            elapsed_s: results.elapsed.as_secs_f64(),
            problems_per_s: results.problems_per_second(),
        },
        plan: meta.plan.clone(),
    }
}

/// The CSV columns after `problem` and the target's coordinates (named after the system's
/// output, e.g. `x,y,ψ`); `crossing_labels` lists the final path's crossings ("N N S").
pub const CSV_COLUMNS: [&str; 28] = [
    "horizon",
    "algorithm",
    "variant",
    "status",
    "outcome",
    "iterations",
    "final_error",
    "crossings",
    "crossing_labels",
    "min_margin",
    "path_length",
    "control_energy",
    "wall_time_s",
    "reason",
    "name",
    "pole_guard",
    "iterates_crossing",
    "rejected_steps",
    "reason_kind",
    "min_margin_all",
    "theta_step",
    "accepted_steps",
    "error_rejections",
    "crossing_rejections",
    "undefined_rejections",
    "k_evaluations",
    "j_evaluations",
    "theta_reached",
];

/// The CSV columns of a sweep with `--check-resolution`, after [`CSV_COLUMNS`]: the verdict and
/// the second solve's θ-step, status, stop kind, crossing labels and evaluations of K.
pub const CHECK_COLUMNS: [&str; 6] = [
    "resolved",
    "check_theta_step",
    "check_status",
    "check_reason_kind",
    "check_crossing_labels",
    "check_k_evaluations",
];

/// The CSV header: `problem`, the output coordinates `names` spelt in ASCII (ψ as `psi`, for
/// spreadsheets and data frames), then [`CSV_COLUMNS`], and [`CHECK_COLUMNS`] with `check`.
pub fn csv_header(names: &[&str], check: bool) -> Vec<String> {
    let mut header = vec!["problem".to_string()];
    header.extend(names.iter().map(|n| ascii_name(n)));
    header.extend(CSV_COLUMNS.map(String::from));
    if check {
        header.extend(CHECK_COLUMNS.map(String::from));
    }
    header
}

/// The [`CHECK_COLUMNS`] of run `j` (empty fields for a run without a verdict: interrupted).
fn check_record(j: &RunJson) -> [String; 6] {
    let Some(c) = &j.resolution else { return Default::default() };
    [
        j.resolved.map_or(String::new(), |r| r.to_string()),
        c.theta_step.clone(),
        status_word(c.status).to_string(),
        c.reason_kind.map_or("", StopKind::as_str).to_string(),
        c.crossings.join(" "),
        c.k_evaluations.to_string(),
    ]
}

/// A coordinate's name in ASCII: the Greek letters the systems use written out.
fn ascii_name(name: &str) -> String {
    const GREEK: [(char, &str); 6] =
        [('ψ', "psi"), ('φ', "phi"), ('θ', "theta"), ('β', "beta"), ('ω', "omega"), ('γ', "gamma")];
    name.chars().map(|c| GREEK.iter().find(|(g, _)| *g == c).map_or(c.to_string(), |(_, a)| (*a).to_string())).collect()
}

fn opt(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

fn status_word(s: Status) -> &'static str {
    match s {
        Status::Converged => "converged",
        Status::NotConverged => "not_converged",
        Status::Failed => "failed",
    }
}

/// The CSV record of run `r` of problem `p` (with the verdict's columns with `check`).
fn record(p: &ProblemResult, r: &RunRow, check: bool) -> Vec<String> {
    let j = &r.json;
    let labels: Vec<&str> = j.crossings.iter().map(|c| c.label.as_str()).collect();
    let mut out = vec![p.index.to_string()];
    out.extend(p.target.iter().map(f64::to_string));
    out.extend([
        p.horizon.to_string(),
        j.algorithm.to_string(),
        j.variant.to_string(),
        status_word(j.status).to_string(),
        r.outcome.word().to_string(),
        j.iterations.to_string(),
        opt(j.final_error),
        j.crossings.len().to_string(),
        labels.join(" "),
        opt(j.min_margin),
        j.path_length.to_string(),
        j.control_energy.to_string(),
        j.wall_time_s.to_string(),
        j.reason.clone().unwrap_or_default(),
        j.name.clone(),
        j.pole_guard.to_string(),
        j.iterates_crossing.to_string(),
        j.rejected_steps.to_string(),
        j.reason_kind.map_or("", StopKind::as_str).to_string(),
        opt(j.min_margin_all),
        j.theta_step.as_str().to_string(),
        j.accepted_steps.to_string(),
        j.error_rejections.to_string(),
        j.crossing_rejections.to_string(),
        j.undefined_rejections.to_string(),
        j.k_evaluations.to_string(),
        j.j_evaluations.to_string(),
        j.theta_reached.to_string(),
    ]);
    if check {
        out.extend(check_record(j));
    }
    out
}

/// The CSV text (by the `csv` crate, which quotes fields as needed): a header and one line per
/// problem and algorithm; with `check`, the verdict's columns too.
pub fn csv(problems: &[ProblemResult], names: &[&str], check: bool) -> Result<Vec<u8>, String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(csv_header(names, check)).map_err(|e| e.to_string())?;
    for p in problems {
        for r in &p.runs {
            w.write_record(record(p, r, check)).map_err(|e| e.to_string())?;
        }
    }
    w.into_inner().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use endoplan_core::method::planner::Algorithm;
    use endoplan_core::method::theta_step::ThetaMode;
    use endoplan_core::model::CrossingKind;
    use endoplan_core::report::CrossingJson;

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
        let stdout = PathBuf::from("-");
        let both = Outputs::validate(Some(ok.clone()), Some(stdout.clone()), None).unwrap();
        assert!(both.to_stdout() && !Outputs::validate(Some(ok), None, None).unwrap().to_stdout());
        assert!(!Path::new("-").exists(), "no file named '-' is probed or created");
        let e = Outputs::validate(Some(stdout.clone()), Some(stdout), None).unwrap_err().to_string();
        assert_eq!(e, "--csv -: standard output already carries --json");
    }

    #[test]
    fn csv_quotes_fields_and_keeps_one_record_per_run() {
        let json = RunJson {
            name: "dc+guard".into(),
            pole_guard: true,
            algorithm: Algorithm::Dc.family(),
            variant: Algorithm::Dc.variant(),
            status: Status::Failed,
            reason: Some("singular, \"very\"\nsingular".into()),
            reason_kind: Some(StopKind::SingularMobility),
            iterations: 4,
            final_error: None,
            final_error_vector: vec![None; 3],
            lambda: vec![1.0],
            crossings: vec![CrossingJson { t: 0.5, x: 0.1, y: 0.2, kind: CrossingKind::Second, label: "S".into() }],
            min_margin: Some(0.25),
            rejected_steps: 2,
            iterates_crossing: 3,
            min_margin_all: None,
            path_length: 1.5,
            control_energy: 2.5,
            wall_time_s: 0.125,
            theta_step: ThetaMode::Adaptive,
            accepted_steps: 4,
            error_rejections: 1,
            crossing_rejections: 0,
            undefined_rejections: 1,
            k_evaluations: 7,
            j_evaluations: 6,
            theta_reached: 12.5,
            stiff_steps: 0,
            stiff_probes: 0,
            event_evaluations: 0,
            theta_star: None,
            events: Vec::new(),
            resolved: None,
            resolution: None,
        };
        let row = RunRow { json, outcome: endoplan_core::sweep::Outcome::Failed, ground_path: vec![] };
        let p =
            ProblemResult { index: 7, target: vec![1.0, -0.5, 0.25], q0: vec![0.0; 5], horizon: 2.0, runs: vec![row] };
        let text = String::from_utf8(csv(&[p], &["x", "y", "ψ"], false).unwrap()).unwrap();
        assert!(text.starts_with("problem,x,y,psi,horizon,algorithm"), "{text}");
        assert!(text.contains("\"singular, \"\"very\"\"\nsingular\""), "quoted as RFC 4180 says: {text}");
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let records: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
        assert_eq!(records.len(), 1);
        let f: Vec<&str> = records[0].iter().collect();
        assert_eq!(f.len(), CSV_COLUMNS.len() + 4);
        assert_eq!(&f[..10], ["7", "1", "-0.5", "0.25", "2", "dc", "projected", "failed", "failed", "4"]);
        assert_eq!(&f[10..14], ["", "1", "S", "0.25"], "no error, one crossing, through the South Pole");
        assert_eq!(f[17], "singular, \"very\"\nsingular");
        assert_eq!(&f[18..24], ["dc+guard", "true", "3", "2", "singular_mobility", ""]);
        assert_eq!(&f[24..], ["adaptive", "4", "1", "0", "1", "7", "6", "12.5"]);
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
