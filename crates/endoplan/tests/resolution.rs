//! `--check-resolution`, through the binary: the verdict's JSON keys exist only with the flag; the
//! verdict is the comparison with an independent run at the tighter θ-step; it flips where it
//! should (a fixed-step run whose crossings the flow does not have, and one the flow confirms);
//! a sweep with the check has its columns and its shards merge, and `merge` refuses to combine
//! shards made with and without it.

use std::path::{Path, PathBuf};

use serde_json::Value;

mod common;
use common::{endoplan, read_json};

/// The single run's JSON document of `args`.
fn single(args: &[&str]) -> Value {
    let o = endoplan().args(["--no-record", "--json"]).args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The outcome class of a run object: status, reason_kind and the crossing labels.
fn class(run: &Value) -> (Value, Value, Vec<String>) {
    let labels = run["crossings"].as_array().unwrap().iter().map(|c| c["label"].as_str().unwrap().to_string());
    (run["status"].clone(), run["reason_kind"].clone(), labels.collect())
}

/// The second solve's class, as the `resolution` object gives it.
fn check_class(run: &Value) -> (Value, Value, Vec<String>) {
    let c = &run["resolution"];
    let labels = c["crossings"].as_array().unwrap().iter().map(|l| l.as_str().unwrap().to_string());
    (c["status"].clone(), c["reason_kind"].clone(), labels.collect())
}

/// A quick problem: the paper's ball to a near target on a coarse grid, at the paper's γ.
const QUICK: [&str; 8] = ["--algorithm", "pinv", "--target", "0.2,0.1,0", "--steps", "200", "--gamma", "0.02"];

#[test]
fn the_verdicts_keys_exist_only_with_the_flag() {
    let without = single(&QUICK);
    let run = &without["runs"][0];
    assert!(run.get("resolved").is_none() && run.get("resolution").is_none(), "{run}");
    let with = single(&[&QUICK[..], &["--check-resolution"]].concat());
    let run = &with["runs"][0];
    assert!(run["resolved"].is_boolean(), "{run}");
    for key in ["theta_step", "status", "reason_kind", "crossings", "theta_star", "k_evaluations", "iterations"] {
        assert!(run["resolution"].get(key).is_some(), "resolution.{key}: {run}");
    }
    // The first solve is the run without the check, unchanged.
    for key in ["status", "iterations", "final_error", "lambda", "crossings", "k_evaluations"] {
        assert_eq!(run[key], without["runs"][0][key], "{key}");
    }
}

/// The verdict of `args` (without `--theta-step`) at θ-step `step` with the check, against an
/// independent run at the setting it reports.
fn verdict(args: &[&str], step: &str) -> bool {
    let doc = single(&[args, &["--theta-step", step, "--check-resolution"]].concat());
    let run = &doc["runs"][0];
    let setting = run["resolution"]["theta_step"].as_str().unwrap().to_string();
    let tight = single(&[args, &["--theta-step", &setting]].concat());
    let second = &tight["runs"][0];
    assert_eq!(check_class(run), class(second), "the second solve is the run at {setting}");
    assert_eq!(run["resolution"]["k_evaluations"], second["k_evaluations"]);
    let resolved = run["resolved"].as_bool().unwrap();
    assert_eq!(resolved, class(run) == class(second), "the verdict compares the classes");
    resolved
}

#[test]
fn the_papers_fixed_step_pinv_is_unresolved_and_its_flow_resolved() {
    // The paper's pinv at γ = 0.02: its path crosses N N S, the flow's N N (docs/theta-flow.md).
    assert!(!verdict(&["--algorithm", "pinv"], "fixed"), "the fixed step's S crossing is the step's");
    // The quick problem: at γ = 0.02 the fixed step and the flow agree (no crossing); at γ = 0.05
    // the fixed step's path crosses N N, the flow's does not: the verdict flips with the step.
    assert!(verdict(&QUICK, "fixed"), "a run the flow confirms");
    let coarse = [&QUICK[..6], &["--gamma", "0.05"]].concat();
    assert!(!verdict(&coarse, "fixed"), "the same problem at a larger step");
    // The default adaptive step on the quick problem is resolved (RTOL/100 confirms it).
    assert!(verdict(&QUICK, "adaptive"));
}

/// A small sweep with `extra`, as the JSON file `name` in `dir` (and its CSV beside it).
fn sweep(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let csv = out.with_extension("csv");
    let o = endoplan()
        .args(["sweep", "--grid", "0.3:0.6:2,0.3:0.6:2", "--algorithm", "pinv,dc"])
        .args(["--steps", "200", "--gamma", "0.3", "--max-iter", "60", "--quiet"])
        .args(extra)
        .arg("--json")
        .arg(&out)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(o.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&o.stderr));
    out
}

#[test]
fn a_checked_sweep_has_its_columns_and_its_shards_merge() {
    let dir = tempfile::tempdir().unwrap();
    let whole = sweep(dir.path(), "whole.json", &["--check-resolution"]);
    let mut r = csv::Reader::from_path(whole.with_extension("csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    let col = header.iter().position(|h| h == "resolved").expect("a resolved column");
    assert!(r.records().all(|rec| matches!(&rec.unwrap()[col], "true" | "false")));
    let doc = read_json(&whole);
    for a in doc["summary"]["algorithms"].as_array().unwrap() {
        assert!(a["resolved_share"].as_f64().is_some_and(|s| (0.0..=1.0).contains(&s)), "{a}");
    }
    let parts: Vec<PathBuf> = (1..=2)
        .map(|k| sweep(dir.path(), &format!("p{k}.json"), &["--check-resolution", "--shard", &format!("{k}/2")]))
        .collect();
    let merged = dir.path().join("merged.json");
    let o = endoplan().arg("merge").args(&parts).arg("--json").arg(&merged).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let merged = read_json(&merged);
    let verdicts = |d: &Value| -> Vec<Value> {
        d["problems"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|p| p["runs"].as_array().unwrap().clone())
            .map(|r| r["resolved"].clone())
            .collect()
    };
    assert_eq!(verdicts(&merged), verdicts(&doc));
    assert_eq!(merged["summary"]["algorithms"], doc["summary"]["algorithms"]);
    // Without the check: no column.
    let plain = sweep(dir.path(), "plain.json", &[]);
    let mut r = csv::Reader::from_path(plain.with_extension("csv")).unwrap();
    assert!(!r.headers().unwrap().iter().any(|h| h == "resolved"));
}

#[test]
fn merge_refuses_shards_made_with_and_without_the_check() {
    let dir = tempfile::tempdir().unwrap();
    let a = sweep(dir.path(), "a.json", &["--check-resolution", "--shard", "1/2"]);
    let b = sweep(dir.path(), "b.json", &["--shard", "2/2"]);
    let out = dir.path().join("merged.json");
    let o = endoplan().arg("merge").arg(&a).arg(&b).arg("--json").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("--check-resolution"), "{err}");
    assert!(!out.exists(), "nothing written");
}
