//! Every registered system through the real binary: `endoplan systems` lists them, the single
//! run converges on each system's default problem with pinv and the DC inverses and writes a
//! recording that decodes and draws the system's own parts, the sweep runs on the system's
//! output grid, and the JSON says what is watched.

use std::io::BufReader;
use std::path::Path;

use assert_cmd::Command;
use clap::CommandFactory;
use endoplan::cli::args::Cli;
use endoplan::output::presentation::{with_system, Presentation, Visit};
use endoplan_core::model::SpeedHooks;
use endoplan_core::systems::SystemKey;
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use serde_json::Value;

/// A registered system as the tests see it: its key, the names of its drawn parts, its output
/// length and its margin's name (read from the registry and the drawings, so that a new system
/// is tested without a change here).
struct Facts {
    key: &'static str,
    parts: Vec<&'static str>,
    r: usize,
    margin: Option<&'static str>,
}

struct FactsOf;

impl Visit for FactsOf {
    type Output = Facts;
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Facts
    where
        S: SpeedHooks<N, M, R> + Presentation<N, M, R> + Clone + Send + Sync + 'static,
    {
        let parts = sys.drawing().parts().iter().map(|p| p.name).collect();
        Facts { key: sys.info().key, parts, r: R, margin: sys.watch().map(|w| w.margin) }
    }
}

/// Every registered system, in the registry's order.
fn systems() -> Vec<Facts> {
    SystemKey::ALL.iter().map(|&k| with_system(k, FactsOf)).collect()
}

fn endoplan() -> Command {
    let mut c = Command::cargo_bin("endoplan").unwrap();
    c.env("PATH", std::env::temp_dir()); // no viewer is ever spawned
    c
}

/// The entity paths of every data chunk of the recording.
fn entities(path: &Path) -> Vec<String> {
    let file = BufReader::new(std::fs::File::open(path).unwrap());
    let mut out = Vec::new();
    for msg in DecoderApp::decode_lazy(file) {
        if let LogMsg::ArrowMsg(store, arrow) = msg.expect("the file decodes") {
            if !store.is_blueprint() {
                out.push(Chunk::from_arrow_msg(&arrow).expect("a valid chunk").entity_path().to_string());
            }
        }
    }
    out
}

#[test]
fn systems_lists_every_system_with_its_defaults() {
    let out = endoplan().arg("systems").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for s in systems() {
        assert!(text.lines().any(|l| l.starts_with(&format!("{} — ", s.key))), "{} missing from:\n{text}", s.key);
    }
    assert_eq!(text.matches("defaults --q0").count(), SystemKey::ALL.len(), "{text}");
}

#[test]
fn every_system_plans_records_and_draws_itself() {
    let dir = tempfile::tempdir().unwrap();
    for Facts { key, parts, r, margin } in systems() {
        let rrd = dir.path().join(format!("{key}.rrd"));
        let out = endoplan()
            .args(["--system", key, "--algorithm", "pinv,dc-restricted", "--steps", "300", "--json", "--save"])
            .arg(&rrd)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{key}: {stderr}");
        let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(doc["problem"]["system_key"], key);
        assert_eq!(doc["problem"]["target"].as_array().unwrap().len(), r, "{key}");
        assert_eq!(doc["problem"]["margin"].as_str(), margin, "{key}");
        for run in doc["runs"].as_array().unwrap() {
            assert_eq!(run["status"], "converged", "{key} {}: {run}", run["name"]);
            assert!(run["final_error"].as_f64().unwrap() < 1e-4);
            assert_eq!(run["final_error_vector"].as_array().unwrap().len(), r);
            // A system with a watched set reports its margin; one without reports none.
            assert_eq!(run["min_margin"].is_null(), margin.is_none(), "{key}: {run}");
        }
        let paths = entities(&rrd);
        for alg in ["pinv", "dc-restricted"] {
            for part in &parts {
                let prefix = format!("/{alg}/{part}");
                assert!(paths.iter().any(|p| p == &prefix), "{key}: no pose of {prefix} in {paths:?}");
                assert!(paths.iter().any(|p| p.starts_with(&format!("{prefix}/"))), "{key}: no shape under {prefix}");
            }
            assert!(paths.iter().any(|p| p == &format!("/{alg}/path")), "{key}: no path");
        }
    }
}

#[test]
fn every_system_sweeps_over_its_outputs() {
    let dir = tempfile::tempdir().unwrap();
    for Facts { key, r, .. } in systems() {
        let json = dir.path().join(format!("{key}.json"));
        let csv = dir.path().join(format!("{key}.csv"));
        let rrd = dir.path().join(format!("{key}.rrd"));
        let out = endoplan()
            .args([
                "sweep",
                "--system",
                key,
                "--grid",
                "0.5:1:2,0.5:1:2",
                "--algorithm",
                "pinv",
                "--steps",
                "200",
                "-q",
            ])
            .args(["--max-iter", "3000", "--json"])
            .arg(&json)
            .arg("--csv")
            .arg(&csv)
            .arg("--save")
            .arg(&rrd)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(0), "{key}: {}", String::from_utf8_lossy(&out.stderr));
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(doc["sweep"]["system"], key);
        let problems = doc["problems"].as_array().unwrap();
        assert_eq!(problems.len(), 4, "{key}");
        let targets: Vec<Vec<f64>> = problems
            .iter()
            .map(|p| p["target"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect())
            .collect();
        assert!(targets.iter().all(|t| t.len() == r), "{key}: {targets:?}");
        let firsts: Vec<[f64; 2]> = targets.iter().map(|t| [t[0], t[1]]).collect();
        assert_eq!(firsts, [[0.5, 0.5], [0.5, 1.0], [1.0, 0.5], [1.0, 1.0]], "{key}: the grid is over y1, y2");
        let header = std::fs::read_to_string(&csv).unwrap().lines().next().unwrap().to_string();
        assert_eq!(header.split(',').count(), 1 + r + 28, "{key}: {header}");
        let maps = entities(&rrd);
        assert!(maps.iter().any(|p| p.starts_with("/pinv/")), "{key}: no outcome map in {maps:?}");
    }
}

/// The CLI's list of systems is the registry's: `--system`'s possible values (its help),
/// `endoplan systems --keys` (what `.ci/run` loops over) and the systems' own keys.
#[test]
fn every_registered_system_is_in_the_clis_list() {
    let cli = Cli::command();
    let system = cli.get_arguments().find(|a| a.get_id() == "system").expect("a --system flag");
    let values: Vec<String> = system.get_possible_values().iter().map(|v| v.get_name().to_string()).collect();
    assert_eq!(values, SystemKey::NAMES, "--system's possible values");
    let out = endoplan().args(["systems", "--keys"]).output().unwrap();
    assert!(out.status.success());
    let keys: Vec<String> = String::from_utf8(out.stdout).unwrap().lines().map(str::to_string).collect();
    assert_eq!(keys, SystemKey::NAMES, "endoplan systems --keys");
    let own: Vec<&str> = systems().iter().map(|s| s.key).collect();
    assert_eq!(own, SystemKey::NAMES, "each system's own key is its registry key");
}
