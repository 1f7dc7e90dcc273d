//! Why a sweep's problem set cannot be built or solved.

use thiserror::Error;

use crate::config::{ConfigError, ParamId};

/// Why a sweep's problem set cannot be built or solved.
#[derive(Debug, Error)]
pub enum SweepError {
    /// A malformed or out-of-range problem-set specification.
    #[error("--{flag} '{spec}': {problem}; expected {expected}")]
    BadSpec {
        /// The flag.
        flag: ParamId,
        /// The value as given.
        spec: String,
        /// What is wrong with it.
        problem: String,
        /// The accepted form and ranges.
        expected: String,
    },
    /// A count outside its range.
    #[error("--{flag} {value} is out of range: expected {range}")]
    OutOfRange {
        /// The flag.
        flag: ParamId,
        /// The value as given.
        value: String,
        /// The accepted range.
        range: String,
    },
    /// The whole set is too large.
    #[error("the sweep has {count} problems ({targets} targets × {horizons} horizons): at most {max} are accepted")]
    TooMany {
        /// Targets × horizons.
        count: usize,
        /// Number of targets.
        targets: usize,
        /// Number of horizons.
        horizons: usize,
        /// The limit.
        max: usize,
    },
    /// A problem flag is out of range.
    #[error(transparent)]
    Config {
        /// The value refused.
        #[from]
        source: ConfigError,
    },
    /// The worker pool could not be started.
    #[error("cannot start {threads} worker threads: {detail}")]
    Threads {
        /// Threads asked for.
        threads: usize,
        /// The cause.
        detail: String,
    },
}
