//! The rows of the kept iterates, which the recorder gathers and sends as one chunk per entity
//! (`output/recording/stream.rs`), read back with rerun's own decoder: one row per kept iterate
//! and entity, at the right `iteration`, across the chunk boundaries (every 500 iterations); the
//! last iterate's rows equal the final solution's, which are logged row by row on `t`; and (on
//! demand) two recordings hold the same rows whatever their chunking.

use std::collections::{BTreeMap, BTreeSet};
use std::io::BufReader;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use rerun::external::arrow::array::{Array, ArrayData};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use serde_json::Value;

/// One row's components: descriptor (as text) and the row's values, sorted by descriptor.
type Components = Vec<(String, ArrayData)>;
/// Every row of a recording: per entity and time point (timeline, value), its rows' components.
type Rows = BTreeMap<(String, Vec<(String, i64)>), Vec<Components>>;

fn endoplan() -> Command {
    let mut c = Command::cargo_bin("endoplan").unwrap();
    // No viewer may be spawned by a test, whatever is installed.
    let empty = std::env::temp_dir().join("endoplan-test-empty-path");
    std::fs::create_dir_all(&empty).unwrap();
    c.env("PATH", empty);
    c
}

fn record(dir: &Path, args: &[&str]) -> (PathBuf, Value) {
    let path = dir.join("out.rrd");
    let out = endoplan().args(args).args(["--json", "--save"]).arg(&path).output().unwrap();
    assert!(path.is_file(), "no recording; stderr: {}", String::from_utf8_lossy(&out.stderr));
    (path, serde_json::from_slice(&out.stdout).expect("the JSON document"))
}

/// Every data chunk of the recording store (blueprint chunks skipped).
fn read_chunks(path: &Path) -> Vec<Chunk> {
    let file = BufReader::new(std::fs::File::open(path).unwrap());
    let mut chunks = Vec::new();
    for msg in DecoderApp::decode_lazy(file) {
        if let LogMsg::ArrowMsg(store, arrow) = msg.expect("the file decodes") {
            if !store.is_blueprint() {
                chunks.push(Chunk::from_arrow_msg(&arrow).expect("a valid chunk"));
            }
        }
    }
    chunks
}

/// The rows of `chunks`, whatever chunk each came in (row ids left out).
fn rows(chunks: &[Chunk]) -> Rows {
    let mut out = Rows::new();
    for c in chunks {
        let entity = c.entity_path().to_string();
        for row in 0..c.num_rows() {
            let mut time: Vec<(String, i64)> =
                c.timelines().iter().map(|(name, col)| (name.to_string(), col.times_raw()[row])).collect();
            time.sort();
            let mut components: Components = c
                .components()
                .values()
                .filter(|col| !col.list_array.is_null(row))
                .map(|col| (col.descriptor.to_string(), col.list_array.value(row).to_data()))
                .collect();
            components.sort_by(|a, b| a.0.cmp(&b.0));
            out.entry((entity.clone(), time)).or_default().push(components);
        }
    }
    for rows in out.values_mut() {
        rows.sort_by_key(|r| format!("{r:?}"));
    }
    out
}

fn iterations(json: &Value, alg: &str) -> i64 {
    let run = json["runs"].as_array().unwrap().iter().find(|r| r["algorithm"] == alg).unwrap();
    run["iterations"].as_i64().unwrap()
}

/// The entities logged at every kept iterate (the ball's body and its curve panels).
fn per_iterate(alg: &str) -> Vec<String> {
    let mut v: Vec<String> = ["path", "ball", "crossings", "crossings/arrows", "crossings/labels"]
        .iter()
        .chain(&["curves/q1", "curves/q2", "curves/q4", "curves/q5", "controls/u1", "controls/u2"])
        .map(|s| format!("/{alg}/{s}"))
        .collect();
    for frame in ["curves/frame/position", "curves/frame/q4", "curves/frame/q5", "controls/frame/controls"] {
        v.push(format!("/{alg}/{frame}"));
        v.push(format!("/{alg}/{frame}/labels"));
    }
    v
}

#[test]
fn every_kept_iterate_is_one_row_per_entity_across_the_chunks() {
    // The dc run goes to 1804 iterations: its rows are sent at 500, 1000, 1500 and at the end.
    let dir = tempfile::tempdir().unwrap();
    let (path, json) = record(dir.path(), &[]);
    let rows = rows(&read_chunks(&path));
    for alg in ["pinv", "dc"] {
        let k = iterations(&json, alg);
        // `--record-every auto`: every iterate below 200, every 10th below 2000, and the last.
        let kept: Vec<i64> = (0..=k).filter(|&i| i < 200 || i % 10 == 0 || i == k).collect();
        for entity in per_iterate(alg) {
            let got: Vec<(i64, usize)> = rows
                .iter()
                .filter(|((e, t), _)| *e == entity && t.len() == 1 && t[0].0 == "iteration")
                .map(|((_, t), r)| (t[0].1, r.len()))
                .collect();
            let want: Vec<(i64, usize)> = kept.iter().map(|&i| (i, 1)).collect();
            assert_eq!(got, want, "{entity}: (iteration, rows) against the kept iterates of K = {k}");
        }
    }
}

#[test]
fn the_last_gathered_iterate_equals_the_final_solution_logged_on_t() {
    let dir = tempfile::tempdir().unwrap();
    let (path, json) = record(dir.path(), &["--record-every", "7"]);
    let rows = rows(&read_chunks(&path));
    let at = |entity: &str, timeline: &str, value: i64| -> Option<&Vec<Components>> {
        rows.get(&(entity.to_string(), vec![(timeline.to_string(), value)]))
    };
    for alg in ["pinv", "dc"] {
        let k = iterations(&json, alg);
        for entity in per_iterate(alg).iter().filter(|e| !e.ends_with("/ball")) {
            let gathered = at(entity, "iteration", k).unwrap_or_else(|| panic!("{entity}: no row at K = {k}"));
            let direct = at(entity, "t", 0).unwrap_or_else(|| panic!("{entity}: no row at t = 0"));
            assert_eq!(gathered, direct, "{entity}: iteration K = {k} against t = 0");
        }
        // The body at K is the last frame of the animation (which holds only the pose).
        let pose = |r: &Vec<Components>| -> Components {
            r[0].iter().filter(|(d, _)| d.contains("translation") || d.contains("quaternion")).cloned().collect()
        };
        let body = format!("/{alg}/ball");
        let gathered = at(&body, "iteration", k).expect("the ball at K");
        let last = at(&body, "t", 2_000_000_000).expect("the ball at t = T");
        assert_eq!(pose(gathered).len(), 2, "{body}: translation and quaternion");
        assert_eq!(pose(gathered), pose(last), "{body}: iteration K = {k} against t = T");
    }
}

/// `ENDOPLAN_RRD_A=a.rrd ENDOPLAN_RRD_B=b.rrd cargo test -p endoplan --test recording_rows --
/// --ignored`: the two recordings hold the same rows (the summary, with its wall times, and the
/// recording's properties left out), however their rows are grouped into chunks. Used to compare
/// a recording of main's binary with one of a change to the recorder (docs/recording.md).
#[test]
#[ignore = "compares two given recordings"]
fn two_recordings_hold_the_same_rows() {
    let (Ok(a), Ok(b)) = (std::env::var("ENDOPLAN_RRD_A"), std::env::var("ENDOPLAN_RRD_B")) else {
        panic!("set ENDOPLAN_RRD_A and ENDOPLAN_RRD_B to the two .rrd files");
    };
    let keep = |rows: Rows| -> Rows {
        rows.into_iter().filter(|((e, _), _)| e != "/summary" && !e.starts_with("/__properties")).collect()
    };
    let (a, b) = (keep(rows(&read_chunks(Path::new(&a)))), keep(rows(&read_chunks(Path::new(&b)))));
    let keys = |r: &Rows| r.keys().cloned().collect::<BTreeSet<_>>();
    let (ka, kb) = (keys(&a), keys(&b));
    assert_eq!(ka.difference(&kb).next(), None, "(entity, time) only in A");
    assert_eq!(kb.difference(&ka).next(), None, "(entity, time) only in B");
    for (key, rows_a) in &a {
        assert_eq!(rows_a, &b[key], "{key:?}");
    }
    eprintln!("{} (entity, time) keys, {} rows: the same", a.len(), a.values().map(Vec::len).sum::<usize>());
}
