//! The single run (`endoplan` without a subcommand): one problem of the chosen system, every
//! requested algorithm on it, the Rerun recording of every iteration (unless asked not to) and
//! the summary for people or as JSON. Generic over the system through
//! [`crate::output::presentation::Visit`] (the core's `Visit` with the system's presentation).

use std::sync::atomic::AtomicBool;

use thiserror::Error;

use endoplan_core::config::{Config, ConfigError, RecordEvery, Request};
use endoplan_core::model::SpeedHooks;
use endoplan_core::plan::Plan;
use endoplan_core::session::{self, Recorder};

use crate::cli::exit::{Exit, Failure};
use crate::cli::plan_file;
use crate::cli::progress::Progress;
use crate::output::presentation::{with_system, Presentation, Visit};
use crate::output::record::SessionRecording;
use crate::output::sinks::{self, SinkError, SinkRequest};

/// What the single run is asked, besides the problem.
#[derive(Debug, Clone)]
pub struct SingleRun<'a> {
    /// The problem and the runs (its `system` picks the system).
    pub request: &'a Request,
    /// `--record-every K|auto`.
    pub record_every: RecordEvery,
    /// Whether to record at all (false with `--no-record`, or `--json` without a sink flag).
    pub record: bool,
    /// Where the recording goes.
    pub sinks: SinkRequest,
    /// `--json`: the summary as one JSON document.
    pub json: bool,
    /// `--require-convergence`.
    pub require_convergence: bool,
    /// Progress lines on stderr.
    pub progress: bool,
    /// Ctrl-C's flag.
    pub stop: &'a AtomicBool,
}

/// How the single run ended: the text to print, and the exit code.
#[derive(Debug, Clone)]
pub struct Finished {
    /// The tables or the JSON document.
    pub text: String,
    /// Whether Ctrl-C stopped it.
    pub interrupted: bool,
    /// [`Exit::Done`], or [`Exit::NotConverged`] with `require_convergence` when a run did not
    /// converge.
    pub exit: Exit,
}

/// Why the single run could not run to its end.
#[derive(Debug, Error)]
pub enum SingleRunError {
    /// Bad input.
    #[error(transparent)]
    Config {
        /// The value refused.
        #[from]
        source: ConfigError,
    },
    /// The recording's sink failed.
    #[error(transparent)]
    Sink {
        /// The sink's error.
        #[from]
        source: SinkError,
    },
    /// The JSON document could not be made.
    #[error("the JSON document: {source}")]
    Json {
        /// serde_json's error.
        #[from]
        source: serde_json::Error,
    },
}

impl Failure for SingleRunError {
    fn exit(&self) -> Exit {
        match self {
            SingleRunError::Config { source } => source.exit(),
            SingleRunError::Sink { source } => source.exit(),
            SingleRunError::Json { .. } => Exit::NotWritten,
        }
    }
}

impl SingleRun<'_> {
    /// Runs it for the system its request names.
    pub fn run(self) -> Result<Finished, SingleRunError> {
        with_system(self.request.system, self)
    }
}

impl Visit for SingleRun<'_> {
    type Output = Result<Finished, SingleRunError>;
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: SpeedHooks<N, M, R> + Presentation<N, M, R> + Clone + Send + Sync + 'static,
    {
        let config = self.request.validate_for(sys)?;
        let record_every = self.record_every;
        let plan = Plan::of_request(self.request);
        // The recording's sinks are checked (and a --save file created) before anything is
        // computed.
        let mut recording = if self.record {
            Some(open_recording(&self.sinks, self.json, &config, record_every, &plan)?)
        } else {
            None
        };
        let mut none = session::NoRecording;
        let recorder: &mut dyn Recorder<N, M, R> = match recording.as_mut().and_then(SessionRecording::recorder) {
            Some(r) => r,
            None => &mut none,
        };
        let mut progress = Progress::new(recorder, self.progress);
        let mut guarded = session::Interruptible::new(&mut progress, self.stop);
        let outcome = session::run(&config, &mut guarded);
        let interrupted = guarded.interrupted;
        if let Some(recording) = recording {
            close_recording(recording)?;
        }
        let text = if self.json {
            // The document carries its plan: `endoplan --plan result.json` runs it again.
            let mut doc = serde_json::to_value(outcome.document(&config))?;
            if let Some(o) = doc.as_object_mut() {
                o.insert("plan".into(), plan_file::json(&plan));
            }
            serde_json::to_string_pretty(&doc)? + "\n"
        } else {
            outcome.tables(config.system.watch())
        };
        let exit = if self.require_convergence && !outcome.all_converged() { Exit::NotConverged } else { Exit::Done };
        Ok(Finished { text, interrupted, exit })
    }
}

/// Opens the recording's sinks and its recorder ([`SessionRecording::open`]), printing its warnings.
fn open_recording<S, const N: usize, const M: usize, const R: usize>(
    request: &SinkRequest,
    json: bool,
    config: &Config<S, N, M, R>,
    record_every: RecordEvery,
    plan: &Plan,
) -> Result<SessionRecording<S, N, M, R>, SinkError>
where
    S: Presentation<N, M, R> + Clone + 'static,
{
    let recording = SessionRecording::open(request, json, config, record_every, plan)?;
    for w in &recording.warnings {
        eprintln!("{w}");
    }
    Ok(recording)
}

/// Drops the recorder's stream handle, then flushes, closes and (for files) renames the recording
/// into place, and says where it went on stderr.
fn close_recording<S, const N: usize, const M: usize, const R: usize>(
    recording: SessionRecording<S, N, M, R>,
) -> Result<(), SinkError>
where
    S: Presentation<N, M, R> + Clone + 'static,
{
    let destinations = recording.sinks.destinations.join(" and ");
    let sinks_count = recording.sinks.destinations.len();
    let closed = recording.finish()?;
    for w in &closed.warnings {
        eprintln!("{w}");
    }
    match closed.saved {
        Some((path, true)) => eprintln!(
            "no Rerun Viewer on PATH: saved the recording to {p}; open it with `rerun {p}` ({hint})",
            p = path.display(),
            hint = sinks::INSTALL_HINT
        ),
        Some((path, false)) => eprintln!("saved the recording to {}", path.display()),
        None => eprintln!("sent the recording to {destinations}"),
    }
    if sinks_count > 1 {
        eprintln!("(the recording went to {destinations})");
    }
    Ok(())
}
