//! A validated planning request: the problem, the algorithm's settings, which inverses to run,
//! and λ0. Every parameter a user can set is declared once ([`params`]: its id, names, type,
//! range, flag, Python keyword, explorer label and help), every value is typed ([`Request`]: the
//! system, the runs, the damping and the θ-step parse into the core's types), every default is
//! in one place ([`Defaults`]), and every value is checked here, with the accepted range in the
//! error ([`ranges`]).

pub mod damping;
pub mod defaults;
pub mod error;
pub mod params;
pub mod ranges;
pub mod record;
pub mod request;
pub mod runs;
pub mod theta_step;

pub use damping::check_damping;
pub use defaults::Defaults;
pub use error::{ConfigError, ParseError};
pub use params::{Param, ParamId, Scope, Value};
pub use ranges::*;
pub use record::{RecordEvery, RECORD_EVERY_MAX};
pub use request::{Config, Request};
pub use runs::{RunList, RunName, RunWord, RUN_NAMES};
