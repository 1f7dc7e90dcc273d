//! The numbers survive refactors (issue 23): the binary is run on the commands of
//! `tests/golden/commands.txt` and every number and label of its JSON is compared with the document
//! saved before the refactor (`tests/golden/NAME.json`, written by main at 5fcc212). Timing keys
//! and keys a newer build adds are ignored; everything else must be equal bit for bit.
//!
//! A change that moves numbers on purpose (for example the adaptive θ-flow's event location)
//! re-saves the documents it moves, says why in its commit, and keeps the fixed-step ones.
//! `paper-adaptive.json` was re-saved so when event location landed (issue 24): the projected DC
//! now ends on the pole (`ends_on_watched_set`), and pinv's K count includes its event passes.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

/// Keys whose values depend on the machine or the build, not on the computation.
const SKIP: [&str; 6] = ["wall_time_s", "timing", "elapsed_s", "format_version", "threads", "problems_per_s"];

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

/// Every difference of `new` from `old` (keys only in `new` are allowed), as `path: what`.
fn differences(old: &Value, new: &Value, path: &str, out: &mut Vec<String>) {
    match (old, new) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, v) in a.iter().filter(|(k, _)| !SKIP.contains(&k.as_str())) {
                match b.get(k) {
                    Some(w) => differences(v, w, &format!("{path}.{k}"), out),
                    None => out.push(format!("{path}.{k}: missing")),
                }
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            for (i, (v, w)) in a.iter().zip(b).enumerate() {
                differences(v, w, &format!("{path}[{i}]"), out);
            }
        }
        (Value::Array(a), Value::Array(b)) => out.push(format!("{path}: length {} -> {}", a.len(), b.len())),
        // Numbers compare as serde_json parses them (its default parser is exact but for rare
        // last-bit cases, the same for both documents).
        _ if old != new => out.push(format!("{path}: {old} -> {new}")),
        _ => {}
    }
}

/// Runs one golden command (`OUT` stands for a file the command writes) and returns its JSON.
fn run(args: &str, scratch: &Path) -> Value {
    let out = scratch.join("o.json");
    let argv: Vec<String> =
        args.split_whitespace().map(|a| if a == "OUT" { out.display().to_string() } else { a.to_string() }).collect();
    let result = Command::new(env!("CARGO_BIN_EXE_endoplan")).args(&argv).output().expect("the binary runs");
    assert!(result.status.success(), "endoplan {args}: {}", String::from_utf8_lossy(&result.stderr));
    let text = if args.contains("OUT") {
        std::fs::read_to_string(&out).expect("the command wrote its JSON")
    } else {
        String::from_utf8(result.stdout).expect("UTF-8")
    };
    serde_json::from_str(&text).expect("valid JSON")
}

#[test]
fn every_golden_document_is_reproduced_bit_for_bit() {
    let commands = std::fs::read_to_string(golden_dir().join("commands.txt")).expect("commands.txt");
    let scratch = std::env::temp_dir().join(format!("endoplan-golden-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).expect("scratch directory");
    let mut failures = Vec::new();
    for line in commands.lines().filter(|l| !l.trim().is_empty()) {
        let (name, args) = line.split_once('|').expect("NAME|ARGS");
        let saved = std::fs::read_to_string(golden_dir().join(format!("{name}.json"))).expect("saved document");
        let saved: Value = serde_json::from_str(&saved).expect("valid saved JSON");
        let mut diffs = Vec::new();
        differences(&saved, &run(args, &scratch), name, &mut diffs);
        if let Some(first) = diffs.first() {
            failures.push(format!("{name}: {} differences, first {first}", diffs.len()));
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_comparison_sees_a_changed_number_a_missing_key_and_a_shorter_list() {
    let old: Value = serde_json::from_str(r#"{"a": 1.0, "b": [1, 2], "c": "x", "timing": 3}"#).unwrap();
    let same: Value = serde_json::from_str(r#"{"a": 1.0, "b": [1, 2], "c": "x", "timing": 9, "new": 0}"#).unwrap();
    let mut d = Vec::new();
    differences(&old, &same, "doc", &mut d);
    assert!(d.is_empty(), "{d:?}");
    let moved: Value = serde_json::from_str(r#"{"a": 1.0000000000000002, "b": [1], "timing": 3}"#).unwrap();
    differences(&old, &moved, "doc", &mut d);
    assert_eq!(d.len(), 3, "{d:?}");
}
