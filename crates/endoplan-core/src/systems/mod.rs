//! The systems and their registry: the paper's rolling ball ([`ball`]), the unicycle
//! ([`unicycle`]), the car with a trailer ([`car_trailer`]) and the planar 3R arm ([`arm3`]),
//! each in its own file, registered by one line of the registry below, which declares its
//! module, gives it its [`SystemKey`] and makes [`with_system`] build it; what `endoplan
//! systems` prints is in [`registry`].
//!
//! Adding a system is one new file in this folder implementing
//! [`ControlSystem`](crate::model::ControlSystem) and [`SpeedHooks`] (if only by an empty
//! impl; with `Default` giving its documented parameters) and one line in the registry
//! ([`for_each_system`](crate::for_each_system)) below: `--system`, `endoplan systems`, the
//! tests and CI read the registry. Everything above the trait (the single run, the sweep, the
//! recording) is generic code instantiated for it.

pub mod registry;

use std::str::FromStr;

use thiserror::Error;

use crate::model::SpeedHooks;

/// Generic work to do with the chosen system: [`with_system`] calls `visit` with the system of
/// the key, so that the work is compiled for each system's state, control and output sizes.
pub trait Visit {
    /// What the work gives.
    type Output;
    /// Does the work with `sys`.
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: SpeedHooks<N, M, R> + Clone + Send + Sync + 'static;
}

/// A name `--system` does not know.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown system '{given}'; expected one of {}", SystemKey::NAMES.join(", "))]
pub struct UnknownSystem {
    /// The name as given.
    pub given: String,
}

/// Generates the systems' module declarations, [`SystemKey`] (one variant per line), its names
/// and [`with_system`].
macro_rules! registry {
    ($($variant:ident => $key:literal, $module:ident :: $ty:ident;)*) => {
        $(pub mod $module;)*

        /// A registered system, as `--system` names it (and the JSON documents spell it).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        pub enum SystemKey {
            $(
                #[doc = concat!("`--system ", $key, "`.")]
                #[cfg_attr(feature = "serde", serde(rename = $key))]
                $variant,
            )*
        }

        impl SystemKey {
            /// Every registered system, in the order `endoplan systems` lists them.
            pub const ALL: &'static [SystemKey] = &[$(SystemKey::$variant),*];
            /// Every key as `--system` spells it, in [`SystemKey::ALL`]'s order.
            pub const NAMES: &'static [&'static str] = &[$($key),*];

            /// The key as `--system` spells it.
            pub fn as_str(self) -> &'static str {
                match self {
                    $(SystemKey::$variant => $key,)*
                }
            }
        }

        /// Runs `v` with the system `key` names (with its default parameters).
        pub fn with_system<V: Visit>(key: SystemKey, v: V) -> V::Output {
            match key {
                $(SystemKey::$variant => v.visit($module::$ty::default()),)*
            }
        }
    };
}

/// The registry: one line per system — its [`SystemKey`] variant, its `--system` key, and its
/// module (a file of this folder) with the type (built by `Default`) — handed to the macro
/// `$callback` as `Variant => "key", module::Type;` lines. This crate builds [`SystemKey`] and
/// [`with_system`] from it; the application builds its own tables from the same lines
/// (`endoplan_core::for_each_system!(its_macro)`), so that a system it has no entry for is a
/// compile error there, not a silent fallback.
#[macro_export]
macro_rules! for_each_system {
    ($callback:ident) => {
        $callback! {
            Ball => "ball", ball::RollingBall;
            Unicycle => "unicycle", unicycle::Unicycle;
            CarTrailer => "car-trailer", car_trailer::CarTrailer;
            Arm3 => "arm3", arm3::Arm3;
        }
    };
}

for_each_system!(registry);

impl FromStr for SystemKey {
    type Err = UnknownSystem;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SystemKey::ALL.iter().copied().find(|k| k.as_str() == s).ok_or_else(|| UnknownSystem { given: s.to_string() })
    }
}

impl std::fmt::Display for SystemKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
