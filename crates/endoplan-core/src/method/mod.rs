//! The method: the runs' inverses and names ([`algorithm`]), the control basis ([`basis`]), the
//! end-point map and its derivatives by RK4 and its discrete adjoint ([`integration`]), the
//! right inverses of the Jacobian with damping ([`inverse`], and from the square-root form of D
//! [`inverse_sqrt`]), a run's types and shared pieces ([`run`]), the Jacobian motion planning
//! algorithm ([`planner`]) with its θ-steppings ([`theta_step`]: the paper's fixed step, or the
//! flow (3.4) with error control), the events of the flow located inside its steps ([`events`]),
//! the pole guard's null-space barrier ([`guard`]), and a run's path sampled at any times
//! ([`trajectory`]).

pub mod algorithm;
pub mod basis;
pub mod events;
pub mod guard;
pub mod integration;
pub mod inverse;
pub mod inverse_sqrt;
pub mod planner;
pub mod run;
pub mod theta_step;
pub mod trajectory;
