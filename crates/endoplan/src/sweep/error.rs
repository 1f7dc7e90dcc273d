//! Why a sweep (or a merge) could not be set up or its results not written.

use endoplan_core::config::ConfigError;
use thiserror::Error;

/// Why a sweep could not be set up or its results not written.
#[derive(Debug, Error)]
pub enum SweepError {
    /// The problem set is not valid, or could not be solved.
    #[error(transparent)]
    Problems {
        /// The core's error.
        #[from]
        source: endoplan_core::sweep::SweepError,
    },
    /// An output path is not acceptable (not a file name, not `.rrd` for the recording, the same
    /// file for two outputs).
    #[error("--{flag} {path}: {problem}")]
    BadOutput {
        /// The flag.
        flag: &'static str,
        /// The path as given.
        path: String,
        /// What is wrong with it.
        problem: String,
    },
    /// An output cannot be written where it is asked for (its directory does not exist, it is a
    /// directory, no file can be created there).
    #[error("--{flag} {path}: {problem}")]
    Unwritable {
        /// The flag.
        flag: &'static str,
        /// The path as given.
        path: String,
        /// What is wrong with it.
        problem: String,
    },
    /// Writing an output failed.
    #[error("cannot write {path}: {detail}")]
    Write {
        /// The file.
        path: String,
        /// The cause.
        detail: String,
    },
}

impl From<ConfigError> for SweepError {
    fn from(e: ConfigError) -> Self {
        SweepError::Problems { source: e.into() }
    }
}
