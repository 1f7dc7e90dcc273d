//! `--record-every K|auto`: which iterations the recording keeps in full.

use std::fmt;
use std::str::FromStr;

use crate::config::error::ParseError;

/// Largest `K` of `--record-every K`.
pub const RECORD_EVERY_MAX: usize = 100_000;

/// Which iterations the recording keeps in full (path, ball, poles, curves); the scalar metrics,
/// the JSON and the tables always cover every iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordEvery {
    /// λ_0, every K-th iterate and the last.
    Every(usize),
    /// Every iterate below 200, every 10th below 2000, every 100th beyond, and the last: at most
    /// 561 of the iterates λ_0..λ_K for K ≤ 20 000 iterations, 1361 up to the largest cap of 100 000.
    Auto,
}

impl RecordEvery {
    /// Whether iterate `k` is kept (the last iterate is kept in any case, by the recorder).
    pub fn keeps(self, k: usize) -> bool {
        match self {
            RecordEvery::Every(n) => k.is_multiple_of(n.max(1)),
            RecordEvery::Auto => k < 200 || (k < 2000 && k.is_multiple_of(10)) || k.is_multiple_of(100),
        }
    }
}

impl FromStr for RecordEvery {
    type Err = ParseError;

    /// `auto` or a whole number K in 1..=[`RECORD_EVERY_MAX`].
    fn from_str(s: &str) -> Result<Self, ParseError> {
        let t = s.trim();
        if t.eq_ignore_ascii_case("auto") {
            return Ok(RecordEvery::Auto);
        }
        let expected = format!("auto or an integer in [1, {RECORD_EVERY_MAX}]");
        match t.parse::<usize>() {
            Ok(k) if (1..=RECORD_EVERY_MAX).contains(&k) => Ok(RecordEvery::Every(k)),
            Ok(_) => Err(ParseError { problem: format!("'{t}' is out of range"), expected }),
            Err(_) => Err(ParseError { problem: format!("'{t}' is not auto or a whole number"), expected }),
        }
    }
}

impl fmt::Display for RecordEvery {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RecordEvery::Every(k) => write!(f, "{k}"),
            RecordEvery::Auto => f.write_str("auto"),
        }
    }
}
