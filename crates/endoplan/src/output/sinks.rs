//! Where a recording goes: an `.rrd` file written atomically, a spawned or running Rerun Viewer,
//! standard output, or several of these at once.
//!
//! The CLI flags are Rerun's own (`--save FILE`, `--spawn`, `--connect [URL]`, `--stdout`, from
//! `rerun::clap::RerunArgs`); [`SinkRequest`] is what they ask for, and [`open`] checks everything
//! that can be checked before the planner runs:
//!
//! - `--save FILE`: the parent directory must exist, FILE must not be a directory, and a uniquely
//!   named temporary file `.FILE.XXXXXX.tmp` is created beside it ([`crate::output::atomic_file`], which
//!   proves the location is writable). The recording is written there and synced and renamed
//!   onto FILE by [`Recording::finish`], only after the stream was flushed and closed (the footer
//!   is written when the last stream handle drops). A run that is killed leaves the old FILE (or
//!   nothing) plus, at worst, the temporary file; never a truncated FILE.
//! - `--spawn`: a `rerun` executable must be on PATH.
//! - `--connect [URL]`: something must accept TCP connections at URL's host and port.
//! - no sink flag: spawn the viewer when `rerun` is on PATH, else save to [`DEFAULT_FILE`].
//!
//! When a viewer sink fails and `--save` was given too, the file is still written and the viewer
//! problem becomes a warning.

use std::net::{TcpStream, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Duration;

use rerun::sink::{FileSink, GrpcSink, LogSink};
use rerun::{RecordingStream, RecordingStreamBuilder};
use thiserror::Error;

use crate::output::atomic_file::{AtomicFile, AtomicFileError};

/// The file written when no sink flag is given and no viewer is installed.
pub const DEFAULT_FILE: &str = "endoplan.rrd";
/// Where `--connect` without a URL connects (the viewer's default gRPC address).
pub const DEFAULT_CONNECT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";
/// How to get the official viewer, in one line.
pub const INSTALL_HINT: &str =
    "install the Rerun Viewer with `pip install rerun-sdk==0.36.3` or `cargo install rerun-cli --version 0.36.3 --locked`";

/// What the user asked for on the command line.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SinkRequest {
    /// `--save FILE`.
    pub save: Option<PathBuf>,
    /// `--spawn` given explicitly.
    pub spawn: bool,
    /// `--connect` (with its URL, if one was given).
    pub connect: Option<Option<String>>,
    /// `--stdout`.
    pub stdout: bool,
}

/// A sink that cannot be used.
#[derive(Debug, Error)]
pub enum SinkError {
    /// The directory of the `--save` path does not exist.
    #[error("cannot save the recording to {path}: the directory {dir} does not exist")]
    NoSuchDirectory {
        /// The requested file.
        path: PathBuf,
        /// Its directory.
        dir: PathBuf,
    },
    /// The `--save` path is a directory.
    #[error("cannot save the recording to {path}: it is a directory")]
    IsDirectory {
        /// The requested file.
        path: PathBuf,
    },
    /// The file (or its temporary sibling) cannot be created.
    #[error("cannot save the recording to {path}: {reason}")]
    NotWritable {
        /// The requested file.
        path: PathBuf,
        /// What the system said.
        reason: String,
    },
    /// Renaming the finished temporary file onto the target failed.
    #[error("cannot move the finished recording {tmp} to {path}: {reason}")]
    Rename {
        /// The temporary file (removed again).
        tmp: PathBuf,
        /// The requested file.
        path: PathBuf,
        /// What the system said.
        reason: String,
    },
    /// `--spawn` without a viewer on PATH.
    #[error("--spawn: no `rerun` executable on PATH; {INSTALL_HINT}, or use --save FILE")]
    NoViewer,
    /// The viewer could not be started.
    #[error("--spawn: could not start the Rerun Viewer: {reason}")]
    Spawn {
        /// What went wrong.
        reason: String,
    },
    /// `--connect` to a malformed URL.
    #[error("--connect {url}: not a Rerun gRPC URL (expected e.g. {DEFAULT_CONNECT_URL}): {reason}")]
    BadUrl {
        /// The URL as given.
        url: String,
        /// Why it was rejected.
        reason: String,
    },
    /// `--connect` where nothing listens.
    #[error("--connect: nothing listens at {url}; start a viewer there first (`rerun` listens on port 9876), or use --save FILE")]
    NotListening {
        /// The URL.
        url: String,
    },
    /// `--stdout` together with `--json`, which writes the document there.
    #[error("--stdout: cannot be combined with --json, which also writes to stdout")]
    StdoutTaken,
    /// `--stdout` onto a terminal, or the stdout sink could not be made.
    #[error("--stdout: {reason}")]
    Stdout {
        /// Why not.
        reason: String,
    },
    /// The Rerun SDK refused to create the stream or a sink.
    #[error("cannot create the recording: {reason}")]
    Sdk {
        /// What the SDK said.
        reason: String,
    },
}

/// A `--save` target and its temporary sibling.
#[derive(Debug)]
struct SaveFile {
    file: AtomicFile,
    /// True when the file is the default (no sink flag), to print how to open it.
    default: bool,
}

impl SaveFile {
    /// Checks the target and creates the temporary file beside it.
    fn prepare(path: &Path, default: bool) -> Result<Self, SinkError> {
        let file = AtomicFile::create(path).map_err(|e| match e {
            AtomicFileError::NoSuchDirectory { dir } => SinkError::NoSuchDirectory { path: path.to_path_buf(), dir },
            AtomicFileError::IsDirectory { .. } => SinkError::IsDirectory { path: path.to_path_buf() },
            other => SinkError::NotWritable { path: path.to_path_buf(), reason: other.to_string() },
        })?;
        Ok(Self { file, default })
    }

    fn path(&self) -> PathBuf {
        self.file.path().to_path_buf()
    }
}

/// An open recording stream and what must happen when it is closed.
pub struct Recording {
    stream: Option<RecordingStream>,
    file: Option<SaveFile>,
    /// Whether a viewer is among the sinks.
    live: bool,
    /// Lines for stderr about sinks that were dropped (viewer problems when `--save` was given).
    pub warnings: Vec<String>,
    /// Where the data goes, in words (for one line on stderr).
    pub destinations: Vec<String>,
}

impl Recording {
    /// The stream to log to.
    pub fn stream(&self) -> Option<&RecordingStream> {
        self.stream.as_ref()
    }

    /// Flushes and closes the stream (which writes the file's footer), then renames the
    /// temporary file onto the target. Returns the saved path, if a file was written, and
    /// whether it was the default file.
    pub fn finish(mut self) -> Result<Option<(PathBuf, bool)>, SinkError> {
        if let Some(stream) = self.stream.take() {
            // Dropping the last handle flushes the batcher and closes the sinks, waiting for
            // them (a file sink writes its footer and ends its thread), so files need nothing
            // more; a viewer's gRPC sink is only waited for by a flush. Errors here concern
            // viewer connections that went away; the file sink's own flush cannot fail short of
            // I/O errors, which the size check below catches.
            if self.live {
                let _ = stream.flush_blocking();
            }
            drop(stream);
        }
        let Some(SaveFile { file, default }) = self.file.take() else { return Ok(None) };
        let path = file.path().to_path_buf();
        if file.written() == 0 {
            return Err(SinkError::NotWritable { path, reason: "nothing was written".into() });
        }
        file.commit().map_err(|e| match e {
            AtomicFileError::Persist { tmp, path, source } => {
                SinkError::Rename { tmp, path, reason: source.to_string() }
            }
            other => SinkError::NotWritable { path: path.clone(), reason: other.to_string() },
        })?;
        Ok(Some((path, default)))
    }
}

impl Drop for Recording {
    /// A recording dropped without [`Recording::finish`] (an error path) leaves no temporary file
    /// (dropping the [`AtomicFile`] removes it).
    fn drop(&mut self) {
        if let Some(stream) = self.stream.take() {
            drop(stream);
        }
        self.file.take();
    }
}

/// Is an executable named `name` on PATH?
pub fn on_path(name: &str) -> bool {
    let Some(path) = std::env::var_os("PATH") else { return false };
    std::env::split_paths(&path).any(|dir| {
        let candidate = dir.join(name);
        candidate.is_file() && is_executable(&candidate)
    })
}

#[cfg(unix)]
fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    p.metadata().map(|m| m.permissions().mode() & 0o111 != 0).unwrap_or(false)
}

#[cfg(not(unix))]
fn is_executable(_: &Path) -> bool {
    true
}

/// The gRPC sink of a viewer that must already listen at `url`.
fn connect(url: &str) -> Result<GrpcSink, SinkError> {
    let uri = rerun::external::re_uri::ProxyUri::from_str(url)
        .map_err(|e| SinkError::BadUrl { url: url.to_string(), reason: e.to_string() })?;
    let host = uri.origin.host.to_string();
    let host = host.trim_start_matches('[').trim_end_matches(']').to_string();
    let addrs: Vec<_> = (host.as_str(), uri.origin.port)
        .to_socket_addrs()
        .map_err(|e| SinkError::BadUrl { url: url.to_string(), reason: e.to_string() })?
        .collect();
    let listening = addrs.iter().any(|a| TcpStream::connect_timeout(a, Duration::from_secs(2)).is_ok());
    if !listening {
        return Err(SinkError::NotListening { url: url.to_string() });
    }
    Ok(GrpcSink::new(uri))
}

/// Starts a viewer (or finds one on the default port) and returns its gRPC sink.
fn spawn() -> Result<GrpcSink, SinkError> {
    let opts = rerun::SpawnOptions::default();
    if TcpStream::connect_timeout(&opts.connect_addr(), Duration::from_millis(500)).is_err() && !on_path("rerun") {
        return Err(SinkError::NoViewer);
    }
    let info = rerun::spawn(&opts).map_err(|e| match e {
        rerun::SpawnError::ExecutableNotFoundInPath { .. } | rerun::SpawnError::ExecutableNotFound { .. } => {
            SinkError::NoViewer
        }
        other => SinkError::Spawn { reason: other.to_string().lines().next().unwrap_or_default().to_string() },
    })?;
    let url = format!("rerun+http://127.0.0.1:{}/proxy", info.port);
    connect(&url).map_err(|_| SinkError::Spawn { reason: format!("the viewer did not start listening at {url}") })
}

/// The chunk batcher's settings, for the rows the recorder logs one by one (the text log, the
/// final solution on `t`, the static entities; the kept iterates and the metrics bypass the
/// batcher as columns, every 500 iterations). Writing only files (`--save`, `--stdout`): a chunk
/// per 4096 rows and no timer, so the chunks do not depend on how fast or busy the machine is.
/// With a viewer attached (`--spawn`, `--connect`, the explorer's sink): also a chunk at least
/// every 200 ms (the SDK's default), so the viewer shows the run live. (Until 2026-12-21 the
/// CLI's own sinks did not pass these settings and ran with the SDK's default, the 200 ms timer.)
pub fn batcher_config(live: bool) -> rerun::log::ChunkBatcherConfig {
    let tick = if live { std::time::Duration::from_millis(200) } else { std::time::Duration::from_secs(24 * 3600) };
    rerun::log::ChunkBatcherConfig { flush_tick: tick, flush_num_rows: 4096, ..rerun::log::ChunkBatcherConfig::DEFAULT }
}

/// Opens the sinks `request` asks for (see the module docs for the checks and the default), with
/// `blueprint` sent first. `json` tells whether stdout is taken by the `--json` document.
pub fn open(
    request: &SinkRequest,
    json: bool,
    blueprint: crate::output::recording::view_props::BlueprintWithProperties,
) -> Result<Recording, SinkError> {
    let mut sinks: Vec<Box<dyn LogSink>> = Vec::new();
    let mut warnings = Vec::new();
    let mut destinations = Vec::new();
    let none_given = request.save.is_none() && !request.spawn && request.connect.is_none() && !request.stdout;

    if request.stdout {
        if json {
            return Err(SinkError::StdoutTaken);
        }
        if std::io::IsTerminal::is_terminal(&std::io::stdout()) {
            return Err(SinkError::Stdout { reason: "stdout is a terminal; pipe it into `rerun -`".into() });
        }
    }

    // The file is checked first: it must fail before anything else happens.
    let mut file = match &request.save {
        Some(path) => Some(SaveFile::prepare(path, false)?),
        None => None,
    };

    // Viewer sinks: with --save as well, a failure is a warning and the file is still written.
    let mut viewers = 0usize;
    let mut viewer = |result: Result<GrpcSink, SinkError>, what: String| -> Result<(), SinkError> {
        match result {
            Ok(sink) => {
                sinks.push(Box::new(sink));
                destinations.push(what);
                viewers += 1;
                Ok(())
            }
            Err(e) if request.save.is_some() => {
                warnings.push(format!("warning: {e}; the recording is still saved"));
                Ok(())
            }
            Err(e) => Err(e),
        }
    };
    let spawned_by_default = none_given && on_path("rerun");
    if request.spawn || spawned_by_default {
        viewer(spawn(), "the Rerun Viewer".into())?;
    }
    if let Some(url) = &request.connect {
        let url = url.clone().unwrap_or_else(|| DEFAULT_CONNECT_URL.to_string());
        viewer(connect(&url), format!("the viewer at {url}"))?;
    }
    if none_given && !spawned_by_default {
        file = Some(SaveFile::prepare(Path::new(DEFAULT_FILE), true)?);
    }
    if let Some(f) = &file {
        let sink = FileSink::new(f.file.temp_path())
            .map_err(|e| SinkError::NotWritable { path: f.path(), reason: e.to_string() })?;
        sinks.push(Box::new(sink));
        destinations.push(f.path().display().to_string());
    }
    if request.stdout {
        let sink = FileSink::stdout().map_err(|e| SinkError::Stdout { reason: e.to_string() })?;
        sinks.push(Box::new(sink));
        destinations.push("stdout".into());
    }

    let live = viewers > 0;
    let stream = RecordingStreamBuilder::new("endoplan")
        .batcher_config(batcher_config(live))
        .set_sinks(sinks)
        .map_err(|e| SinkError::Sdk { reason: e.to_string() })?;
    crate::output::recording::view_props::send(&stream, "endoplan", &blueprint)
        .map_err(|reason| SinkError::Sdk { reason })?;
    stream.set_log_time_enabled(false);
    stream.set_log_tick_enabled(false);
    Ok(Recording { stream: Some(stream), file, live, warnings, destinations })
}
