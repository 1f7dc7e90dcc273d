//! The `endoplan` command line: the flags and subcommands ([`args`]; the parameters' flags from
//! the core's declaration, [`params`]; plan files, [`plan_file`]), the single run ([`single`]) with its progress line
//! ([`progress`]), running a parsed command ([`run`]), and the exit codes ([`exit`]) with each
//! error's row ([`failures`]).

pub mod args;
pub mod exit;
pub mod failures;
pub mod params;
pub mod plan_file;
pub mod progress;
pub mod run;
pub mod single;

pub use run::main;
