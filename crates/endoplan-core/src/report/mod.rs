//! The summary of a planning session: one JSON document (`--json`, [`json`]) for scripts and
//! later tools, and one table per run for people ([`tables()`]).

pub mod json;
pub mod tables;

pub use json::{CrossingJson, Document, EventJson, ProblemJson, ResolutionJson, RunJson, SingleRunJson, ThetaJson};
pub use tables::{resolution_row, status_word, tables, theta_rows};
