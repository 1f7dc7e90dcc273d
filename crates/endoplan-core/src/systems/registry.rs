//! What the registered systems are ([`info`], [`all`]) and the table `endoplan systems` prints
//! ([`table`]).

use crate::model::{SpeedHooks, SystemInfo};
use crate::systems::{with_system, SystemKey, Visit};

struct InfoOf;

impl Visit for InfoOf {
    type Output = SystemInfo;
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> SystemInfo
    where
        S: SpeedHooks<N, M, R> + Clone + Send + Sync + 'static,
    {
        sys.info()
    }
}

/// What `key` names (its state, controls, output and defaults).
pub fn info(key: SystemKey) -> SystemInfo {
    with_system(key, InfoOf)
}

/// Every system's description, in [`SystemKey::ALL`] order.
pub fn all() -> Vec<SystemInfo> {
    SystemKey::ALL.iter().map(|&k| info(k)).collect()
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
        for &key in SystemKey::ALL {
            let i = info(key);
            assert_eq!(i.key, key.as_str(), "registry key vs the system's own key");
            assert_eq!(i.q0.len(), i.state.len(), "{key}: q0 has n entries");
            assert_eq!(i.target.len(), i.output.len(), "{key}: the target has r entries");
        }
        assert!("nope".parse::<SystemKey>().unwrap_err().to_string().contains("one of ball"));
        for &key in SystemKey::ALL {
            assert_eq!(key.as_str().parse::<SystemKey>(), Ok(key));
        }
    }

    /// A system that says it watches something has a watched set, and one that says "nothing"
    /// has none; the set's margin vanishes nowhere near the default q0 (every default problem
    /// starts off its set).
    #[test]
    fn the_watched_set_is_there_exactly_when_the_system_says_so() {
        use crate::model::WatchedSet;
        struct Watched;
        impl Visit for Watched {
            type Output = (bool, Option<f64>);
            fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
            where
                S: SpeedHooks<N, M, R> + Clone + Send + Sync + 'static,
            {
                let q0 = nalgebra::SVector::<f64, N>::from_column_slice(&sys.info().q0);
                (sys.info().watched.starts_with("nothing"), sys.watched().map(|w| w.margin(&q0)))
            }
        }
        for &key in SystemKey::ALL {
            let (says_nothing, margin) = with_system(key, Watched);
            assert_eq!(says_nothing, margin.is_none(), "{key}");
            assert!(margin.is_none_or(|m| m.abs() > 0.1), "{key}: q0 is off the watched set ({margin:?})");
        }
    }
}
