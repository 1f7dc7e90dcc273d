//! `--theta-step fixed|adaptive[:RTOL]` (also `adaptive-euler|adaptive-heun|adaptive-bs3|adaptive-bs3-newton[:RTOL]`),
//! parsed into [`ThetaStep`] by its `FromStr` and written back by its `Display`.

use std::fmt;
use std::str::FromStr;

use crate::config::defaults::Defaults;
use crate::config::error::ParseError;
use crate::method::theta_step::{Pair, ThetaStep, RTOL_RANGE};

/// The accepted forms of `--theta-step`, in words.
pub fn theta_step_forms() -> String {
    let (lo, hi) = RTOL_RANGE;
    format!(
        "fixed, adaptive, or adaptive:RTOL with RTOL in [{lo:e}, {hi}] (also adaptive-euler, adaptive-heun, adaptive-bs3, adaptive-bs3-newton)"
    )
}

impl FromStr for ThetaStep {
    type Err = ParseError;

    /// `fixed`; `adaptive` (RTOL [`Defaults::THETA_RTOL`], the pair by [`ThetaStep::adaptive`]);
    /// `adaptive:RTOL` with RTOL in [`RTOL_RANGE`]; `adaptive-euler`, `adaptive-heun` and
    /// `adaptive-bs3`, `adaptive-bs3-newton` (each with an optional `:RTOL`) force a pair.
    fn from_str(s: &str) -> Result<Self, ParseError> {
        let t = s.trim();
        let bad =
            || ParseError { problem: format!("'{t}' is not fixed or adaptive[:RTOL]"), expected: theta_step_forms() };
        if t == "fixed" {
            return Ok(ThetaStep::Fixed);
        }
        let (mode, rtol) = match t.split_once(':') {
            Some((m, r)) => (m, Some(r)),
            None => (t, None),
        };
        let forced = Pair::ALL.into_iter().find(|p| p.mode() == mode);
        if forced.is_none() && mode != "adaptive" {
            return Err(bad());
        }
        let (lo, hi) = RTOL_RANGE;
        let rtol = match rtol {
            None => Defaults::THETA_RTOL,
            Some(r) => {
                r.trim().parse::<f64>().ok().filter(|v| v.is_finite() && (lo..=hi).contains(v)).ok_or_else(bad)?
            }
        };
        Ok(match forced {
            Some(pair) => ThetaStep::Adaptive { rtol, pair },
            None => ThetaStep::adaptive(rtol),
        })
    }
}

impl fmt::Display for ThetaStep {
    /// The form `FromStr` reads back: `fixed`, `adaptive:RTOL` where the pair is the one RTOL
    /// picks, else the forcing word (`adaptive-heun:RTOL`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ThetaStep::Fixed => f.write_str("fixed"),
            ThetaStep::Adaptive { rtol, pair } if ThetaStep::adaptive(rtol).pair() == Some(pair) => {
                write!(f, "adaptive:{rtol}")
            }
            ThetaStep::Adaptive { rtol, pair } => write!(f, "{}:{rtol}", pair.mode()),
        }
    }
}
