//! endoplan: Jacobian motion planning of non-holonomic systems in the endogenous configuration
//! space, with the Jacobian pseudoinverse and the dynamically consistent (DC) Jacobian inverse.
//!
//! Where things are:
//! - [`atomic_file`]: every output file is written to a temporary sibling, synced and renamed;
//! - [`system`]: the driftless control system with output (3.1), as a trait, with its watched
//!   set and its drawing;
//! - [`ball`]: the rolling ball of Section 4; [`unicycle`], [`car_trailer`], [`arm3`]: the
//!   unicycle, the car with one trailer, the planar 3R arm of Section 2;
//! - [`systems`]: the registry behind `--system`;
//! - [`drawing`]: the bodies' parts, shapes and poses (no Rerun types);
//! - [`basis`]: the truncated Fourier control basis;
//! - [`integration`]: RK4 of the end-point map (3.2) and its discrete adjoint: the Jacobian (3.3),
//!   the mobility matrix (3.10), the barrier gradient; [`integration::forward`] the reference;
//! - [`inverse`]: the weighted right inverse, the pseudoinverse and the DC inverses (2.7, 3.9);
//! - [`planner`]: the Jacobian algorithm (3.4), with step rejection for the pole guard;
//! - [`pole_guard`]: the null-space barrier that keeps paths off the pole (beyond the paper);
//! - [`poles`]: crossings of the watched set (the ball's poles) along paths;
//! - [`report`]: the summary table and the JSON document;
//! - [`orientation`]: the ball's orientation quaternion from (q3, q4, q5);
//! - [`recording`]: the Rerun recording of every iteration, and its blueprint;
//! - [`single`]: the single run of the CLI for the chosen system;
//! - [`sinks`]: where the recording goes (atomic `.rrd` file, viewer, stdout);
//! - [`sweep`]: many problems in parallel, their summary, JSON, CSV and recording.

pub use ball::RollingBall;
pub use planner::{
    solve, Algorithm, Damping, DcVariant, PinvVariant, Problem, Run, RunSpec, Settings, Status, StopReason,
};

pub mod arm3;
mod atomic_file;
pub mod ball;
pub mod basis;
pub mod car_trailer;
pub mod config;
pub mod drawing;
pub mod integration;
pub mod inverse;
mod orientation;
pub mod planner;
mod pole_guard;
pub mod poles;
pub mod recording;
mod report;
pub mod session;
pub mod single;
pub mod sinks;
pub mod sweep;
pub mod system;
pub mod systems;
pub mod unicycle;
