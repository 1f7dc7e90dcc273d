//! The registry of systems: `--system KEY` picks one, and everything above the trait (the single
//! run, the sweep, the recording, `endoplan systems`) is generic code instantiated for it.
//!
//! Adding a system is one new file implementing [`ControlSystem`] (with `Default` giving its
//! documented parameters) and one line in [`registry!`] below.

use crate::config::ConfigError;
use crate::system::{ControlSystem, SystemInfo};

/// Generic work to do with the chosen system: [`with_system`] calls `visit` with the system of
/// the key, so that the work is compiled for each system's state, control and output sizes.
pub trait Visit {
    /// What the work gives.
    type Output;
    /// Does the work with `sys`.
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: ControlSystem<N, M, R> + Clone + Send + Sync + 'static;
}

macro_rules! registry {
    ($($key:literal => $ty:ty,)*) => {
        /// Every `--system` key, in the order `endoplan systems` lists them.
        pub const KEYS: &[&str] = &[$($key),*];

        /// Runs `v` with the system `key` names (with its default parameters).
        pub fn with_system<V: Visit>(key: &str, v: V) -> Result<V::Output, ConfigError> {
            match key {
                $($key => Ok(v.visit(<$ty>::default())),)*
                other => Err(ConfigError::BadValue {
                    flag: "system",
                    value: other.to_string(),
                    problem: "unknown system".into(),
                    expected: format!("one of {}", KEYS.join(", ")),
                }),
            }
        }
    };
}

// The registry: one line per system.
registry! {
    "ball" => crate::ball::RollingBall,
    "unicycle" => crate::unicycle::Unicycle,
    "car-trailer" => crate::car_trailer::CarTrailer,
    "arm3" => crate::arm3::Arm3,
}

/// The key of the system the CLI plans for without `--system`: the paper's ball.
pub const DEFAULT_SYSTEM: &str = "ball";

struct InfoOf;

impl Visit for InfoOf {
    type Output = SystemInfo;
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> SystemInfo
    where
        S: ControlSystem<N, M, R> + Clone + Send + Sync + 'static,
    {
        sys.info()
    }
}

/// What `key` names (its state, controls, output and defaults).
pub fn info(key: &str) -> Result<SystemInfo, ConfigError> {
    with_system(key, InfoOf)
}

/// Every system's description, in [`KEYS`] order.
pub fn all() -> Vec<SystemInfo> {
    KEYS.iter().filter_map(|k| info(k).ok()).collect()
}

/// The table `endoplan systems` prints: each system with its state, controls, output, watched
/// set and default problem.
pub fn table() -> String {
    use std::fmt::Write as _;
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", ");
    let mut s = String::new();
    for i in all() {
        let _ = writeln!(s, "{} — {}", i.key, i.name);
        let _ = writeln!(s, "  state    q = ({})", i.state.join(", "));
        let _ = writeln!(s, "  controls u = ({})", i.controls.join(", "));
        let _ = writeln!(s, "  output   y = ({})", i.output.join(", "));
        let _ = writeln!(s, "  watched  {}", i.watched);
        let _ = writeln!(s, "  defaults --q0 {} --target {} --horizon {}", list(&i.q0), list(&i.target), i.horizon);
        let _ = writeln!(s, "  source   {}", i.source);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_names_the_system_that_says_so_with_consistent_defaults() {
        for key in KEYS {
            let i = info(key).unwrap();
            assert_eq!(i.key, *key, "registry key vs the system's own key");
            assert_eq!(i.q0.len(), i.state.len(), "{key}: q0 has n entries");
            assert_eq!(i.target.len(), i.output.len(), "{key}: the target has r entries");
            assert!((1..=3).contains(&i.panels.len()), "{key}: 1 to 3 curve panels");
            for p in i.panels {
                assert!((1..=3).contains(&p.coordinates.len()) && p.coordinates.iter().all(|&c| c < i.state.len()));
            }
        }
        assert!(info("nope").unwrap_err().to_string().contains("one of ball"));
    }
}
