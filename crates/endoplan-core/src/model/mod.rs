//! The model class of Section 3: a driftless control system with output (3.1), as the
//! [`ControlSystem`] trait, with the description of the system ([`SystemInfo`]); its optional
//! part, the set it watches along paths ([`WatchedSet`], described by a [`Watch`]); and the
//! optional speed hooks of the integrator's RK4 stages ([`SpeedHooks`]), whose defaults need
//! only the model.

pub mod hooks;
pub mod system;
pub mod watched;

pub use hooks::SpeedHooks;
pub use system::{ControlSystem, SystemInfo};
pub use watched::{CrossingKind, NoSuchKind, Unwatched, Watch, WatchedSet};

#[cfg(test)]
pub(crate) mod testing;
