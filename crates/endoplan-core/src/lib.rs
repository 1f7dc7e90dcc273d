//! endoplan-core: Jacobian motion planning of non-holonomic systems in the endogenous
//! configuration space, with the Jacobian pseudoinverse and the dynamically consistent (DC)
//! Jacobian inverse — the planner without the viewer, the CLI or the files.
//!
//! The layers, from the bottom up (a module uses only its own layer and the ones below it):
//! - [`numerics`]: general kernels (fast sine and cosine, SPD factorisations, norms);
//! - [`model`]: the driftless control system with output (3.1) as a trait, with its watched set;
//! - [`watch`]: the watched set along paths: margin samples and crossings;
//! - [`method`]: the truncated Fourier basis, RK4 of the end-point map (3.2) and its discrete
//!   adjoint (the Jacobian 3.3, the mobility matrix 3.10), the right inverses (2.7, 3.9) with
//!   damping (and from the square-root form of D), the Jacobian algorithm (3.4) with its
//!   θ-steppings (the paper's fixed step, or the flow with error control) and the pole guard's
//!   null-space barrier;
//! - [`systems`]: the rolling ball of Section 4, the unicycle, the car with one trailer, the
//!   planar 3R arm of Section 2, and the registry behind `--system`;
//! - [`config`]: a validated planning request and every default and range;
//! - [`report`]: the JSON document types and the tables for people;
//! - [`session`]: every requested run on one problem, with an observer per iteration;
//! - [`sweep`]: many problems, solved in parallel, and their summary.

#![warn(missing_docs)]

pub mod config;
pub mod method;
pub mod model;
pub mod numerics;
#[cfg(feature = "plan")]
pub mod plan;
pub mod report;
pub mod session;
pub mod sweep;
pub mod systems;
pub mod watch;

pub use method::inverse::Damping;
pub use method::planner::{
    solve, Algorithm, DcVariant, PinvVariant, Problem, Run, RunSpec, Settings, Status, StopReason,
};
pub use method::theta_step::ThetaStep;
pub use model::ControlSystem;
pub use systems::ball::RollingBall;
pub use systems::SystemKey;
