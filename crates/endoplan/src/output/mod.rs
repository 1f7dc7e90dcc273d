//! Where the results go: files written atomically ([`atomic_file`]), the recording's sinks
//! ([`sinks`]), the Rerun recording of a session and its blueprint ([`recording`]), the single
//! run's recording opened on its sinks as `--save` writes it ([`record`]), and how each
//! registered system is shown — curve panels, heading, body ([`presentation`], without Rerun
//! types).

pub mod atomic_file;
pub mod presentation;
pub mod record;
pub mod recording;
pub mod sinks;

/// The entity of a recording (the single run's, the sweep's) that holds its plan, as a text
/// document (the TOML plan document).
pub const PLAN_ENTITY: &str = "plan";
