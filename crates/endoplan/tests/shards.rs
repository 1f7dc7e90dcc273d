//! `endoplan sweep --shard K/N` and `endoplan merge`, through the binary: shards merged give the
//! document (and CSV and recording) of one unsharded run, shards run as concurrent processes give
//! the same, and every set of files that cannot be merged is refused with one line, exit 2 and
//! nothing written.

use std::path::{Path, PathBuf};
use std::process::Output;

use rerun::components::{Color, LineStrip3D, Position3D};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{LineStrips3D, Points3D};
use serde_json::Value;

mod common;
use common::{endoplan, read_json, strip_timing};

/// A small sweep: 9 targets, two inverses, a coarse grid and a large step so that it is quick.
const SET: [&str; 11] = [
    "--grid",
    "0.8:1.2:3,0.8:1.2:3",
    "--algorithm",
    "pinv,dc",
    "--steps",
    "200",
    "--gamma",
    "0.3",
    "--max-iter",
    "60",
    "--quiet",
];

/// Runs the small sweep with `extra` and `--json dir/name`, and returns the file.
fn sweep(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let o = endoplan().arg("sweep").args(SET).args(extra).arg("--json").arg(&out).output().unwrap();
    assert!(o.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&o.stderr));
    out
}

/// The three shards of the small sweep, as files `part-K.json` in `dir`.
fn shards(dir: &Path, prefix: &str, extra: &[&str]) -> Vec<PathBuf> {
    (1..=3)
        .map(|k| sweep(dir, &format!("{prefix}-{k}.json"), &[extra, &["--shard", &format!("{k}/3")]].concat()))
        .collect()
}

fn merge(files: &[PathBuf], outputs: &[&str], dir: &Path) -> Output {
    endoplan().current_dir(dir).arg("merge").args(files).args(outputs).output().unwrap()
}

/// The CSV records without the wall-time column.
fn csv_without_wall_time(p: &Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(p).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    let wall = header.iter().position(|h| h == "wall_time_s").unwrap();
    let mut rows = vec![header];
    for rec in r.records() {
        let rec = rec.unwrap();
        assert_eq!(rec.len(), rows[0].len(), "{rec:?}");
        rows.push(rec.iter().map(str::to_string).collect());
    }
    rows.iter_mut().for_each(|row| {
        row.remove(wall);
    });
    rows
}

/// Positions and colours of `/alg/targets` and the strips of `/alg/paths` in a recording.
type Drawn = (Vec<[f32; 3]>, Vec<Color>, Vec<Vec<[f32; 3]>>);

fn drawn(path: &Path, alg: &str) -> Drawn {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let (mut positions, mut colours, mut strips) = (Vec::new(), Vec::new(), Vec::new());
    for msg in DecoderApp::decode_lazy(file) {
        let LogMsg::ArrowMsg(store, arrow) = msg.expect("the file decodes") else { continue };
        if store.is_blueprint() {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow).expect("a valid chunk");
        let entity = chunk.entity_path().to_string();
        if entity == format!("/{alg}/targets") {
            for p in chunk.iter_component::<Position3D>(Points3D::descriptor_positions().component) {
                positions.extend(p.iter().map(|p| p.0 .0));
            }
            for c in chunk.iter_component::<Color>(Points3D::descriptor_colors().component) {
                colours.extend(c.iter().copied());
            }
        } else if entity == format!("/{alg}/paths") {
            for s in chunk.iter_component::<LineStrip3D>(LineStrips3D::descriptor_strips().component) {
                strips.extend(s.iter().map(|s| s.0.iter().map(|v| v.0).collect::<Vec<[f32; 3]>>()));
            }
        }
    }
    (positions, colours, strips)
}

#[test]
fn three_shards_merged_equal_the_unsharded_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let full_rrd = d.join("full.rrd");
    let full_csv = d.join("full.csv");
    let full = sweep(d, "full.json", &["--csv", full_csv.to_str().unwrap(), "--save", full_rrd.to_str().unwrap()]);
    let full = read_json(&full);
    assert_eq!(full["shard"], Value::Null);
    assert_eq!(full["problem_count"], 9);
    let parts = shards(d, "part", &[]);

    // Each shard holds exactly the problems i with i mod 3 = K − 1, as the unsharded run solved
    // them, and the fingerprint of the whole sweep.
    for (k, part) in parts.iter().enumerate() {
        let doc = read_json(part);
        assert_eq!(doc["shard"], serde_json::json!({"k": k + 1, "n": 3}));
        assert_eq!(doc["fingerprint"], full["fingerprint"]);
        assert_eq!(doc["fingerprint"].as_str().unwrap().len(), 32);
        let rows = doc["problems"].as_array().unwrap();
        let indices: Vec<u64> = rows.iter().map(|r| r["index"].as_u64().unwrap()).collect();
        assert_eq!(indices, (k as u64..9).step_by(3).collect::<Vec<_>>());
        for r in rows {
            let i = r["index"].as_u64().unwrap() as usize;
            assert_eq!(strip_timing(r), strip_timing(&full["problems"][i]), "problem {i}");
        }
    }

    // Given in any order, the merge is the unsharded document apart from wall times.
    let files = [parts[2].clone(), parts[0].clone(), parts[1].clone()];
    let out = merge(&files, &["--json", "merged.json", "--csv", "merged.csv", "--save", "merged.rrd"], d);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let merged = read_json(&d.join("merged.json"));
    assert_eq!(strip_timing(&merged), strip_timing(&full));
    assert!(String::from_utf8_lossy(&out.stdout).contains("pinv (l2)"), "prints the summary");
    assert_eq!(csv_without_wall_time(&d.join("merged.csv")), csv_without_wall_time(&full_csv));
    for alg in ["pinv", "dc"] {
        let (a, b) = (drawn(&d.join("merged.rrd"), alg), drawn(&full_rrd, alg));
        assert_eq!(a.0.len(), 9, "{alg}");
        assert_eq!(a, b, "{alg}: targets, colours and re-integrated paths");
        assert!(b.2.iter().any(|s| s.len() > 10), "{alg}: real paths compared");
    }
}

#[test]
fn shards_run_as_concurrent_processes_give_the_same_result() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let bin = assert_cmd::cargo::cargo_bin("endoplan");
    // All three write into the same directory at the same time.
    let children: Vec<_> = (1..=3)
        .map(|k| {
            std::process::Command::new(&bin)
                .arg("sweep")
                .args(SET)
                .args(["--threads", "1", "--shard", &format!("{k}/3"), "--json", &format!("part-{k}.json")])
                .current_dir(d)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for c in children {
        let out = c.wait_with_output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let full = read_json(&sweep(d, "full.json", &["--threads", "2"]));
    let parts: Vec<PathBuf> = (1..=3).map(|k| d.join(format!("part-{k}.json"))).collect();
    let out = merge(&parts, &["--json", "merged.json"], d);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(strip_timing(&read_json(&d.join("merged.json"))), strip_timing(&full));
    let left: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "no temporary files left: {left:?}");
}

/// Merge must refuse: exit 2, one line on stderr naming `names` and `problem`, nothing written.
fn assert_refused(d: &Path, files: &[PathBuf], names: &str, problem: &str) {
    let out = merge(files, &["--json", "out.json", "--csv", "out.csv"], d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{files:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{files:?}: {err}");
    assert!(err.contains(names) && err.contains(problem), "{files:?}: expected {names:?} and {problem:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.stdout.is_empty(), "{files:?}");
    assert!(!d.join("out.json").exists() && !d.join("out.csv").exists(), "{files:?}: nothing written");
    let tmp =
        std::fs::read_dir(d).unwrap().filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().ends_with(".tmp"));
    assert_eq!(tmp.count(), 0);
}

#[test]
fn merge_refuses_files_that_are_not_every_shard_of_one_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let p = shards(d, "part", &[]);
    let write = |name: &str, bytes: &[u8]| {
        let path = d.join(name);
        std::fs::write(&path, bytes).unwrap();
        path
    };
    let text = std::fs::read(&p[1]).unwrap();

    // Another sweep (a different tolerance): same shard layout, different fingerprint.
    let other = sweep(d, "other-2.json", &["--tol", "2e-4", "--shard", "2/3"]);
    assert_refused(d, &[p[0].clone(), other, p[2].clone()], "other-2.json", "fingerprint");
    // The same shard twice.
    let copy = write("copy-of-2.json", &text);
    assert_refused(
        d,
        &[p[0].clone(), p[1].clone(), copy, p[2].clone()],
        "copy-of-2.json",
        "part-2.json, which holds the same shard (problem 1 is in both)",
    );
    // Shards missing: the line lists which K.
    assert_refused(d, &[p[0].clone(), p[2].clone()], "shard 2 of 3 missing", "part-1.json = 1/3");
    assert_refused(d, &[p[1].clone()], "shards 1, 3 of 3 missing", "part-2.json = 2/3");
    // A shard of another split of the same sweep.
    let half = sweep(d, "half-1.json", &["--shard", "1/2"]);
    assert_refused(d, &[p[0].clone(), half, p[2].clone()], "half-1.json", "shard 1/2 does not fit");
    // Not a sweep document: the single run's JSON, and some other JSON.
    let single = endoplan().args(["--json", "--no-record", "--max-iter", "1"]).output().unwrap();
    let single = write("single.json", &single.stdout);
    assert_refused(d, &[single, p[1].clone(), p[2].clone()], "single.json", "not an endoplan sweep document");
    let other_json = write("other.json", br#"{"format": "something else", "problems": []}"#);
    assert_refused(d, &[p[0].clone(), other_json], "other.json", "not an endoplan sweep document");
    // Truncated, empty, corrupt.
    let truncated = write("truncated.json", &text[..text.len() / 2]);
    assert_refused(d, &[p[0].clone(), truncated, p[2].clone()], "truncated.json", "truncated");
    let empty = write("empty.json", b"");
    assert_refused(d, &[empty], "empty.json", "truncated or empty");
    let corrupt = write("corrupt.json", b"{\"format\": \"endoplan sweep\", ]]]");
    assert_refused(d, &[corrupt], "corrupt.json", "corrupt");
    let binary = write("binary.json", &[0xff, 0xfe, 0x00, 0x12]);
    assert_refused(d, &[binary], "binary.json", "corrupt");
    // A sweep document with a field of the wrong type.
    let mut v: Value = serde_json::from_slice(&text).unwrap();
    v["problems"][0]["runs"][0]["iterations"] = Value::from("many");
    let wrong = write("wrong-type.json", &serde_json::to_vec(&v).unwrap());
    assert_refused(d, &[p[0].clone(), wrong, p[2].clone()], "wrong-type.json", "corrupt");
    // Documents of older layouts (format_version 1 spoke of poles in the summary's keys, 2 had
    // no θ-step).
    for version in [1, 2] {
        let mut v: Value = serde_json::from_slice(&text).unwrap();
        v["format_version"] = Value::from(version);
        let old = write("old-version.json", &serde_json::to_vec(&v).unwrap());
        assert_refused(
            d,
            &[p[0].clone(), old, p[2].clone()],
            "merge: ",
            &format!("old-version.json: format version {version} is not 3, the one this endoplan reads"),
        );
    }
    // An interrupted shard (Ctrl-C keeps the finished problems only).
    let mut v: Value = serde_json::from_slice(&text).unwrap();
    v["interrupted"] = Value::Bool(true);
    v["problems"].as_array_mut().unwrap().pop();
    let partial = write("partial-2.json", &serde_json::to_vec(&v).unwrap());
    assert_refused(d, &[p[0].clone(), partial, p[2].clone()], "partial-2.json", "incomplete: 2 of its 3 problems");
    // No files, a missing file, a directory.
    assert_refused(d, &[], "merge", "no files given");
    assert_refused(d, &[p[0].clone(), d.join("no-such.json")], "no-such.json", "no such file");
    let sub = d.join("a-directory");
    std::fs::create_dir(&sub).unwrap();
    assert_refused(d, &[p[0].clone(), sub], "a-directory", "is a directory");

    // And the good set still merges (the files above were not touched).
    let out = merge(&p, &["--json", "out.json"], d);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn merge_refuses_shards_of_different_theta_steps() {
    // Shards of the same problems solved with another θ-step: the line names both θ-steps (the
    // fingerprint differs too, but the θ-step is what to fix).
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fixed = sweep(d, "part-1.json", &["--shard", "1/3"]);
    let adaptive = sweep(d, "adaptive-2.json", &["--theta-step", "adaptive", "--shard", "2/3"]);
    let part3 = sweep(d, "part-3.json", &["--shard", "3/3"]);
    assert_refused(
        d,
        &[fixed, adaptive, part3],
        "adaptive-2.json: --theta-step adaptive:0.005",
        "part-1.json's fixed: shards of different θ-steps do not merge",
    );
}

#[test]
fn merge_without_output_flags_prints_the_summary_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let p = shards(d, "part", &[]);
    let before = std::fs::read_dir(d).unwrap().count();
    let out = merge(&p, &[], d);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("sweep: 9 problems") && table.contains("dc (projected)"), "{table}");
    assert_eq!(std::fs::read_dir(d).unwrap().count(), before);
    // A shard's own table says which shard it is.
    let out = endoplan().arg("sweep").args(SET).args(["--shard", "2/3"]).output().unwrap();
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.starts_with("sweep: 3 problems (shard 2/3 of 9 problems) × 2 algorithms"), "{table}");
}
