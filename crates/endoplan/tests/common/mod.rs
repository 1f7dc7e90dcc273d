//! Helpers shared by the sweep and shard tests (compiled into each test binary that declares
//! `mod common;`).

use std::path::Path;

use assert_cmd::Command;
use serde_json::Value;

/// The endoplan binary of this build.
pub fn endoplan() -> Command {
    Command::cargo_bin("endoplan").unwrap()
}

/// `v` without the keys that depend on the machine: every "wall_time_s", the "timing" block and
/// the worker count a plan records ("threads": the results do not depend on it).
#[allow(dead_code)] // not every test binary that declares `mod common;` compares documents
pub fn strip_timing(v: &Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| !matches!(k.as_str(), "wall_time_s" | "timing" | "threads"))
                .map(|(k, v)| (k.clone(), strip_timing(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(strip_timing).collect()),
        other => other.clone(),
    }
}

/// The JSON document in file `p`.
pub fn read_json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}
