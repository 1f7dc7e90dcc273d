//! The single run's recording as `endoplan --save FILE` writes it, for the CLI and for the other
//! callers of the library (the Python package's `Plan.save_rrd`): the sinks of [`sinks::open`]
//! with the session's blueprint sent first, the plan entity (`endoplan --plan out.rrd` runs it
//! again), and the [`RerunRecorder`] of every iteration, its static entities and its summary.
//! Whoever writes a recording through here writes the same entity layout, blueprint and summary.

use std::path::{Path, PathBuf};

use endoplan_core::config::{Config, RecordEvery};
use endoplan_core::plan::Plan;
use endoplan_core::session::Recorder;

use crate::output::presentation::Presentation;
use crate::output::recording::{blueprint, RerunRecorder};
use crate::output::sinks::{self, SinkError, SinkRequest};
use crate::output::PLAN_ENTITY;

/// An open single-run recording: its sinks and the recorder that logs to them (None when the
/// sinks give no stream), and the lines for stderr the opening gave (viewer problems when a file
/// is saved too, a plan that could not be logged).
pub struct SessionRecording<S, const N: usize, const M: usize, const R: usize> {
    /// The sinks (closed by [`SessionRecording::finish`]).
    pub sinks: sinks::Recording,
    /// The recorder of the session's iterations and runs.
    pub recorder: Option<RerunRecorder<S, N, M, R>>,
    /// Warnings, one line each.
    pub warnings: Vec<String>,
}

/// What closing a [`SessionRecording`] gave: the saved file (and whether it was the default
/// file), or None when it went to a viewer or stdout only; and warnings, one line each.
#[derive(Debug)]
pub struct Closed {
    /// The file written, and whether it is [`sinks::DEFAULT_FILE`] (no sink flag was given).
    pub saved: Option<(PathBuf, bool)>,
    /// Lines for stderr (a recording that may be incomplete).
    pub warnings: Vec<String>,
}

impl<S, const N: usize, const M: usize, const R: usize> SessionRecording<S, N, M, R>
where
    S: Presentation<N, M, R> + Clone + 'static,
{
    /// Opens the sinks `request` asks for (checked, and a `--save` file created, before anything
    /// is computed), sends `config`'s blueprint, logs `plan` and starts the recorder, which keeps
    /// the iterates `record_every` selects. `json`: stdout is taken by the `--json` document.
    pub fn open(
        request: &SinkRequest,
        json: bool,
        config: &Config<S, N, M, R>,
        record_every: RecordEvery,
        plan: &Plan,
    ) -> Result<Self, SinkError> {
        let sinks = sinks::open(request, json, blueprint::default_blueprint(config))?;
        let mut warnings = sinks.warnings.clone();
        let recorder = sinks.stream().cloned().map(|stream| {
            if let Err(e) = stream.log_static(PLAN_ENTITY, &rerun::TextDocument::new(plan.to_toml())) {
                warnings.push(format!("warning: the recording may lack its plan: {e}"));
            }
            RerunRecorder::new(stream, config, record_every)
        });
        Ok(Self { sinks, recorder, warnings })
    }

    /// The recording `endoplan --save path` writes (the file alone, no viewer).
    pub fn save(
        path: &Path,
        config: &Config<S, N, M, R>,
        record_every: RecordEvery,
        plan: &Plan,
    ) -> Result<Self, SinkError> {
        let request = SinkRequest { save: Some(path.to_path_buf()), ..SinkRequest::default() };
        Self::open(&request, false, config, record_every, plan)
    }

    /// The recorder to hand the session (None: record nothing).
    pub fn recorder(&mut self) -> Option<&mut dyn Recorder<N, M, R>> {
        self.recorder.as_mut().map(|r| r as &mut dyn Recorder<N, M, R>)
    }

    /// Drops the recorder's stream handle, then flushes, closes and (for files) renames the
    /// recording into place ([`sinks::Recording::finish`]).
    pub fn finish(self) -> Result<Closed, SinkError> {
        let mut warnings = Vec::new();
        if let Some(e) = self.recorder.and_then(RerunRecorder::into_error) {
            warnings.push(format!("warning: the recording may be incomplete: {e}"));
        }
        let saved = self.sinks.finish()?;
        Ok(Closed { saved, warnings })
    }
}
