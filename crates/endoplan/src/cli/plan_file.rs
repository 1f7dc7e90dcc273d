//! Plan files on the command line: `--plan FILE` reads a plan (a TOML plan document, or the
//! plan a `--json` document or an `.rrd` recording carries) and `--write-plan FILE` writes the
//! effective plan of the command line. The document itself is the core's
//! [`endoplan_core::plan`].

use std::io::BufReader;
use std::path::{Path, PathBuf};

use clap::ArgMatches;
use endoplan_core::config::{Request, Scope};
use endoplan_core::plan::{Plan, PlanError};
use endoplan_core::sweep::ProblemSet;
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use thiserror::Error;

use crate::cli::exit::{Exit, Failure};
use crate::cli::params::given;
use crate::sweep::files::{is_stdout, write_atomically};

pub use crate::output::PLAN_ENTITY;

/// Why a plan file could not be read or written.
#[derive(Debug, Error)]
pub enum PlanFileError {
    /// The file could not be read.
    #[error("--plan {path}: cannot read it ({source})")]
    Read {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The plan in it is refused.
    #[error("--plan {path}: {source}")]
    Plan {
        /// The file.
        path: PathBuf,
        /// The key and what is wrong with it.
        source: PlanError,
    },
    /// A JSON document or recording without a plan (or one that does not decode).
    #[error("--plan {path}: {problem}")]
    NoPlan {
        /// The file.
        path: PathBuf,
        /// What was found instead.
        problem: String,
    },
    /// A flag beside `--plan` refused on top of its values (a grid over another system's output).
    #[error("{problem}")]
    Flag {
        /// The flag's message.
        problem: String,
    },
    /// `--write-plan` could not write its file.
    #[error("--write-plan {path}: {problem}")]
    Write {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        problem: String,
    },
}

impl Failure for PlanFileError {
    fn exit(&self) -> Exit {
        match self {
            PlanFileError::Write { .. } => Exit::NotWritten,
            _ => Exit::BadInput,
        }
    }
}

/// The plan in `path`: a recording's (an `.rrd`, by its magic bytes), a JSON document's `plan`,
/// or a TOML plan document.
pub fn read(path: &Path) -> Result<Plan, PlanFileError> {
    let bytes = std::fs::read(path).map_err(|source| PlanFileError::Read { path: path.into(), source })?;
    let plan_error = |source| PlanFileError::Plan { path: path.into(), source };
    let no_plan = |problem: String| PlanFileError::NoPlan { path: path.into(), problem };
    if bytes.starts_with(b"RRF") || bytes.starts_with(b"RRIS") {
        let text = plan_of_recording(&bytes).map_err(no_plan)?;
        return Plan::from_toml(&text).map_err(plan_error);
    }
    let text = String::from_utf8(bytes).map_err(|_| no_plan("not UTF-8 text (a plan is TOML)".into()))?;
    if text.trim_start().starts_with('{') {
        let doc: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| no_plan(format!("not a JSON document ({e})")))?;
        let Some(plan) = doc.get("plan") else {
            return Err(no_plan("a JSON document without a 'plan' key (written before plan files?)".into()));
        };
        let table: toml::Table =
            serde::Deserialize::deserialize(plan).map_err(|e| no_plan(format!("its 'plan' is not a table ({e})")))?;
        return Plan::from_table(&table).map_err(plan_error);
    }
    Plan::from_toml(&text).map_err(plan_error)
}

/// The TOML text of the recording's `plan` entity (a text document), decoded with rerun's own
/// decoder.
fn plan_of_recording(bytes: &[u8]) -> Result<String, String> {
    let text_field = rerun::TextDocument::descriptor_text().component;
    for msg in DecoderApp::decode_lazy(BufReader::new(bytes)) {
        let msg = msg.map_err(|e| format!("the recording does not decode ({e})"))?;
        let LogMsg::ArrowMsg(store, arrow) = msg else { continue };
        if store.is_blueprint() {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow).map_err(|e| format!("a chunk does not decode ({e})"))?;
        if chunk.entity_path().to_string() != format!("/{PLAN_ENTITY}") {
            continue;
        }
        let text = chunk.iter_component::<rerun::components::Text>(text_field).flat_map(|t| t.to_vec()).next();
        if let Some(t) = text {
            return Ok(t.as_str().to_string());
        }
    }
    Err(format!("a recording without a '{PLAN_ENTITY}' entity (written before plan files?)"))
}

/// The single run's request: the plan's values, then the flags given beside it on top.
pub fn request(plan: &Plan, m: &ArgMatches) -> Result<Request, PlanFileError> {
    let mut r = Request::default();
    plan.apply_to_request(&mut r).map_err(|e| PlanFileError::Flag { problem: e.to_string() })?;
    for (id, v) in given(m, Scope::Plan) {
        r.set(id, v).map_err(|e| PlanFileError::Flag { problem: e.to_string() })?;
    }
    Ok(r)
}

/// The sweep's problem set: the plan's values (its problem and its `[sweep]` table), then the
/// flags given beside it on top, the planning ones first.
pub fn problems(plan: &Plan, m: &ArgMatches) -> Result<ProblemSet, PlanFileError> {
    let mut set = ProblemSet::default();
    plan.apply_to_problems(&mut set).map_err(|e| PlanFileError::Flag { problem: e.to_string() })?;
    for (id, v) in given(m, Scope::Plan).into_iter().chain(given(m, Scope::Sweep)) {
        set.set(id, v).map_err(|e| PlanFileError::Flag { problem: e.to_string() })?;
    }
    Ok(set)
}

/// Writes `plan` as TOML to `path` (atomically; `-`: standard output).
pub fn write(path: &Path, plan: &Plan) -> Result<(), PlanFileError> {
    write_atomically(path, plan.to_toml().as_bytes())
        .map_err(|e| PlanFileError::Write { path: path.into(), problem: e.to_string() })?;
    if !is_stdout(path) {
        eprintln!("wrote the plan to {}", path.display());
    }
    Ok(())
}

/// The JSON form of `plan` (the `plan` key of every `--json` document).
pub fn json(plan: &Plan) -> serde_json::Value {
    serde_json::to_value(plan.to_table()).unwrap_or(serde_json::Value::Null)
}
