//! The method: the control basis ([`basis`]), the end-point map and its derivatives by RK4 and
//! its discrete adjoint ([`integration`]), the inverses of the Jacobian, one file each behind a
//! trait and registered by one line each ([`inverse`]), the runs and their names
//! ([`algorithm`]), a run's public types ([`run`]) and the pieces of an iteration ([`step`]),
//! the one driver of the Jacobian motion planning algorithm ([`planner`]) with its θ-steppers
//! ([`theta_step`]: the paper's fixed step, or the flow (3.4) with error control; the events of the flow located inside its steps, [`events`]), the pole
//! guard's null-space barrier ([`guard`]), the resolution verdict ([`resolution`]: a run solved again
//! at a tighter θ-step), and a run's path sampled at any times
//! ([`trajectory`]).

pub mod algorithm;
pub mod basis;
pub mod events;
pub mod guard;
pub mod integration;
pub mod inverse;
pub mod planner;
pub mod resolution;
pub mod run;
pub mod step;
pub mod theta_step;
pub mod trajectory;
