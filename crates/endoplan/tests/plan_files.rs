//! Plan files seen from outside (the real binary): a command line's plan written with
//! `--write-plan` runs to the same JSON with `--plan`, and so do the plans that a `--json`
//! document and an `.rrd` recording carry; flags beside `--plan` override it; `sweep --plan`.

mod common;

use std::path::Path;

use common::{endoplan, read_json, strip_timing};
use serde_json::Value;

/// A quick problem that is not the default one in any value (so nothing comes from defaults).
const FLAGS: &[&str] = &[
    "--target",
    "0.5,0.25,0.1",
    "--harmonics",
    "1",
    "--steps",
    "200",
    "--gamma",
    "0.05",
    "--tol",
    "1e-3",
    "--algorithm",
    "pinv,dc",
];

/// The JSON document of `endoplan ARGS --json` (no recording), timings stripped.
fn json_of(args: &[&str], dir: &Path) -> Value {
    let out = endoplan().current_dir(dir).args(args).args(["--json", "--no-record"]).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    strip_timing(&serde_json::from_slice(&out.stdout).expect("one JSON document"))
}

/// `v` without its `plan` key (the numbers a plan reproduces).
fn numbers(v: &Value) -> Value {
    let mut v = v.clone();
    v.as_object_mut().unwrap().remove("plan");
    v
}

fn write_plan(args: &[&str], dir: &Path, file: &str) {
    let out = endoplan().current_dir(dir).args(args).args(["--write-plan", file]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stdout.is_empty(), "--write-plan FILE runs nothing: {}", String::from_utf8_lossy(&out.stdout));
}

#[test]
fn flags_to_write_plan_to_plan_give_the_same_json() {
    let dir = tempfile::tempdir().unwrap();
    let direct = json_of(FLAGS, dir.path());
    write_plan(FLAGS, dir.path(), "p.toml");
    let text = std::fs::read_to_string(dir.path().join("p.toml")).unwrap();
    assert!(text.contains("format_version = 1") && text.contains("gamma = 0.05"), "{text}");
    let replayed = json_of(&["--plan", "p.toml"], dir.path());
    assert_eq!(replayed, direct);
    assert_ne!(numbers(&direct), numbers(&json_of(&[], dir.path())), "the flags change the numbers");
}

#[test]
fn flags_beside_a_plan_override_its_values() {
    let dir = tempfile::tempdir().unwrap();
    write_plan(FLAGS, dir.path(), "p.toml");
    let over = json_of(&["--plan", "p.toml", "--gamma", "0.04", "--algorithm", "dc"], dir.path());
    let flags: Vec<&str> = FLAGS
        .iter()
        .map(|f| match *f {
            "0.05" => "0.04",
            "pinv,dc" => "dc",
            f => f,
        })
        .collect();
    assert_eq!(over, json_of(&flags, dir.path()));
    assert_eq!(over["plan"]["gamma"], 0.04);
}

#[test]
fn a_json_document_carries_its_plan_and_reproduces_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let out = endoplan().current_dir(dir.path()).args(FLAGS).args(["--json", "--no-record"]).output().unwrap();
    std::fs::write(dir.path().join("result.json"), &out.stdout).unwrap();
    let first = strip_timing(&read_json(&dir.path().join("result.json")));
    assert_eq!(first["plan"]["target"], serde_json::json!([0.5, 0.25, 0.1]));
    assert_eq!(json_of(&["--plan", "result.json"], dir.path()), first);
}

#[test]
fn a_recording_carries_its_plan_and_reproduces_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let out = endoplan()
        .current_dir(dir.path())
        .env("PATH", dir.path())
        .args(FLAGS)
        .args(["--json", "--save", "out.rrd"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let recorded = strip_timing(&serde_json::from_slice(&out.stdout).unwrap());
    assert_eq!(json_of(&["--plan", "out.rrd"], dir.path()), recorded);
}

#[test]
fn sweep_takes_its_problem_and_runs_from_a_plan() {
    let dir = tempfile::tempdir().unwrap();
    let flags = ["sweep", "--grid", "0.5:1:2,0.5:1:2", "--harmonics", "1", "--steps", "200", "--tol", "1e-3", "-q"];
    let sweep = |args: &[&str], out: &str| {
        let o = endoplan().current_dir(dir.path()).args(args).args(["--json", out]).output().unwrap();
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        strip_timing(&read_json(&dir.path().join(out)))
    };
    let direct = sweep(&flags, "a.json");
    assert_eq!(direct["plan"]["sweep"]["grid"], "0.5:1:2,0.5:1:2");
    write_plan(&flags, dir.path(), "s.toml");
    assert_eq!(sweep(&["sweep", "--plan", "s.toml", "-q"], "b.json"), direct);
    assert_eq!(sweep(&["sweep", "--plan", "a.json", "-q"], "c.json"), direct);
    // A single run's plan gives a sweep its problem: the sweep's own flags beside it.
    write_plan(&flags[1..flags.len() - 1][2..], dir.path(), "single.toml");
    assert_eq!(sweep(&["sweep", "--plan", "single.toml", "--grid", "0.5:1:2,0.5:1:2", "-q"], "d.json"), direct);
}

#[test]
fn the_docs_example_plan_is_what_write_plan_writes_and_runs() {
    let docs = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/cli.md")).unwrap();
    let section = &docs[docs.find("## Plan files").expect("docs/cli.md has a Plan files section")..];
    let start = section.find("```toml\n").expect("an example plan") + "```toml\n".len();
    let example = &section[start..start + section[start..].find("```").unwrap()];
    let dir = tempfile::tempdir().unwrap();
    write_plan(&["--pole-guard", "on", "--target", "1,1,-0.785"], dir.path(), "guarded.toml");
    assert_eq!(std::fs::read_to_string(dir.path().join("guarded.toml")).unwrap(), example);
}
