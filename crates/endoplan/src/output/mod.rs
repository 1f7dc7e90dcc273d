//! Where the results go: files written atomically ([`atomic_file`]), the recording's sinks
//! ([`sinks`]), the Rerun recording of a session and its blueprint ([`recording`]), and how each
//! registered system is shown — curve panels, heading, body ([`presentation`], without Rerun
//! types).

pub mod atomic_file;
pub mod presentation;
pub mod recording;
pub mod sinks;
