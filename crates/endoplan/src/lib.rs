//! endoplan: the application around the planning core ([`endoplan_core`]) — the command line,
//! the Rerun recording of every iteration, the sweep's files and shards.
//!
//! The layers, from the bottom up (a module uses only its own layer and the ones below it, and
//! the core below them all):
//! - [`output`]: files written atomically, the systems' presentation (curve panels, heading,
//!   drawing), the Rerun recording and its
//!   blueprint, the recording's sinks;
//! - [`sweep`]: `endoplan sweep` and `endoplan merge` around the core's sweep: outputs, progress,
//!   shards, files, the recording of the outcomes;
//! - [`cli`]: the flags, the single run, the exit codes.

pub mod cli;
pub mod output;
pub mod sweep;
