//! Every accepted range, and the one range check of every number, count and list flag.

use crate::config::error::ConfigError;
use crate::config::params::decl::Bounds;
use crate::config::params::id::ParamId;

/// Accepted range of the horizon T.
pub const HORIZON_RANGE: (f64, f64) = (1e-3, 1e3);
/// Accepted range of the harmonics h.
pub const HARMONICS_MAX: usize = 20;
/// Accepted range of the RK4 step count N.
pub const STEPS_RANGE: (usize, usize) = (10, 100_000);
/// Accepted range of γ.
pub const GAMMA_RANGE: (f64, f64) = (0.0, 1.0);
/// Accepted range of the tolerance.
pub const TOL_RANGE: (f64, f64) = (1e-13, 1e3);
/// Largest iteration cap.
pub const MAX_ITER_MAX: usize = 100_000;
/// Largest magnitude accepted for a component of q0, y_d and λ0.
pub const COMPONENT_MAX: f64 = 1e6;
/// Most runs side by side in one session.
pub const RUNS_MAX: usize = 4;
/// Most horizons of a sweep's `--horizons`.
pub const HORIZONS_MAX: usize = 100;
/// Most points along one axis of a sweep's grid.
pub const GRID_AXIS_MAX: usize = 1000;
/// Most problems in one sweep (targets × horizons).
pub const PROBLEMS_MAX: usize = 100_000;
/// Most random targets of a sweep.
pub const RANDOM_MAX: usize = PROBLEMS_MAX;
/// Most worker threads of a sweep.
pub const THREADS_MAX: usize = 256;
/// Most shards a sweep can be split into.
pub const SHARDS_MAX: usize = 100_000;
/// The accepted form of `--grid`, for messages.
pub const GRID_FORM: &str =
    "A0:A1:NA,B0:B1:NB[,…], one range per output coordinate in order, with finite A0 ≤ A1 (|value| ≤ 1e6) and NA in [1, 1000]";
/// The accepted form of `--box`, for messages.
pub const BOX_FORM: &str =
    "A0:A1,B0:B1[,…], one range per output coordinate in order, with finite A0 ≤ A1 (|value| ≤ 1e6)";
/// The accepted form of `--shard`, for messages.
pub const SHARD_FORM: &str = "K/N with whole numbers 1 ≤ K ≤ N ≤ 100000 (e.g. 2/8)";
/// Accepted range of the pole guard's gain κ.
pub const KAPPA_RANGE: (f64, f64) = (0.0, 1e6);
/// Largest fixed damping μ.
pub const DAMPING_MAX: f64 = 1e6;
/// v in [lo, hi] (or (lo, hi] with `open_lo`), finite: the one range check of every number flag.
pub fn check_range(flag: ParamId, v: f64, lo: f64, hi: f64, open_lo: bool) -> Result<(), ConfigError> {
    let bounds = Bounds { lo, hi, open_lo };
    if bounds.contains(v) {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange { flag, value: v.to_string(), range: format!("a number in {}", bounds.interval()) })
    }
}

/// `v` has `expected` finite components of magnitude at most [`COMPONENT_MAX`].
pub fn check_list(flag: ParamId, v: &[f64], expected: usize) -> Result<(), ConfigError> {
    check_list_of(flag, v, expected, String::new())
}

/// [`check_list`] of a system's coordinates: the error names the system and the coordinates.
pub fn check_coordinates(flag: ParamId, v: &[f64], system: &str, names: &[&str]) -> Result<(), ConfigError> {
    check_list_of(flag, v, names.len(), format!(" for --system {system}: ({})", names.join(", ")))
}

fn check_list_of(flag: ParamId, v: &[f64], expected: usize, what: String) -> Result<(), ConfigError> {
    if v.len() != expected {
        return Err(ConfigError::WrongLength { flag, what, got: v.len(), expected });
    }
    for &x in v {
        if !(x.is_finite() && x.abs() <= COMPONENT_MAX) {
            return Err(ConfigError::OutOfRange {
                flag,
                value: x.to_string(),
                range: format!("finite components with |value| ≤ {COMPONENT_MAX:e}"),
            });
        }
    }
    Ok(())
}

/// v in [lo, hi]: the one range check of every count flag.
pub fn check_count(flag: ParamId, v: usize, lo: usize, hi: usize) -> Result<(), ConfigError> {
    if v < lo || v > hi {
        return Err(count_out_of_range(flag, &v.to_string(), lo as u64, hi as u64));
    }
    Ok(())
}

/// The error of a count flag whose value (as typed) is outside [lo, hi].
pub fn count_out_of_range(flag: ParamId, value: &str, lo: u64, hi: u64) -> ConfigError {
    ConfigError::OutOfRange { flag, value: value.to_string(), range: format!("an integer in [{lo}, {hi}]") }
}

/// `text` as a count for `flag` in [lo, hi]: the parse of the CLI's count flags, so that a
/// value too large for the machine is reported like any other out-of-range value.
pub fn parse_count(flag: ParamId, text: &str, lo: u64, hi: u64) -> Result<u64, ConfigError> {
    let t = text.trim();
    if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
        return Err(ConfigError::BadValue {
            flag,
            value: t.to_string(),
            problem: "not a whole number".into(),
            expected: format!("an integer in [{lo}, {hi}]"),
        });
    }
    let v = t.parse::<u64>().map_err(|_| count_out_of_range(flag, t, lo, hi))?;
    if v < lo || v > hi {
        return Err(count_out_of_range(flag, t, lo, hi));
    }
    Ok(v)
}
