//! The Rerun recording, read back with rerun's own decoder, compared with the `--json` summary of
//! the same run; and the `--save` file behaviours (bad locations, atomic replacement, viewer sinks
//! that are unavailable).
//!
//! Over 500 lines on purpose: every test here reads a recording back through the same decoding
//! helpers (`read_chunks`, `entity_iterations`, `record`), which a split would have to share.

use std::collections::{BTreeMap, BTreeSet};
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::process::{Command as StdCommand, Stdio};
use std::time::{Duration, Instant};

use assert_cmd::Command;
use rerun::components::{Length, LineStrip3D, Position3D, RotationQuat, TensorData, Text};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{BarChart, LineStrips3D, Points3D, Transform3D};
use serde_json::Value;

fn endoplan() -> Command {
    let mut c = Command::cargo_bin("endoplan").unwrap();
    // No viewer may be spawned by a test, whatever is installed.
    c.env("PATH", empty_path_dir());
    c
}

/// A directory with no executables, used as PATH so that no `rerun` is found.
fn empty_path_dir() -> PathBuf {
    let d = std::env::temp_dir().join("endoplan-test-empty-path");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every data chunk of the recording store (blueprint chunks skipped).
fn read_chunks(path: &Path) -> Vec<Chunk> {
    let file = BufReader::new(std::fs::File::open(path).unwrap());
    let mut chunks = Vec::new();
    for msg in DecoderApp::decode_lazy(file) {
        if let LogMsg::ArrowMsg(store, arrow) = msg.expect("the file decodes") {
            if store.is_blueprint() {
                continue;
            }
            chunks.push(Chunk::from_arrow_msg(&arrow).expect("a valid chunk"));
        }
    }
    chunks
}

/// Distinct `iteration` values of all entities under `/alg/`.
fn iteration_values(chunks: &[Chunk], alg: &str) -> BTreeSet<i64> {
    let prefix = format!("/{alg}/");
    chunks
        .iter()
        .filter(|c| c.entity_path().to_string().starts_with(&prefix))
        .filter_map(|c| c.timelines().get(&"iteration".into()))
        .flat_map(|t| t.times_raw().iter().copied())
        .collect()
}

/// Per `iteration` value, the crossing positions logged at `/alg/crossings`.
fn crossings_by_iteration(chunks: &[Chunk], alg: &str) -> BTreeMap<i64, Vec<[f32; 3]>> {
    let path = format!("/{alg}/crossings");
    let mut out = BTreeMap::new();
    for c in chunks.iter().filter(|c| c.entity_path().to_string() == path) {
        let Some(times) = c.timelines().get(&"iteration".into()) else { continue };
        let positions = c.iter_component::<Position3D>(Points3D::descriptor_positions().component);
        for (t, pos) in times.times_raw().iter().zip(positions) {
            out.insert(*t, pos.iter().map(|p| p.0 .0).collect());
        }
    }
    out
}

fn run_default(dir: &Path) -> (PathBuf, Value) {
    let path = dir.join("out.rrd");
    let out = endoplan().args(["--json", "--save"]).arg(&path).output().unwrap();
    let json: Value = serde_json::from_slice(&out.stdout).expect("stdout is only the JSON document");
    assert!(path.is_file(), "no recording written; stderr: {}", String::from_utf8_lossy(&out.stderr));
    (path, json)
}

fn run_json<'a>(json: &'a Value, alg: &str) -> &'a Value {
    json["runs"].as_array().unwrap().iter().find(|r| r["algorithm"] == alg).unwrap()
}

#[test]
fn the_recording_matches_the_json_summary() {
    let dir = tempfile::tempdir().unwrap();
    let (path, json) = run_default(dir.path());
    let chunks = read_chunks(&path);
    let entities: BTreeSet<String> = chunks.iter().map(|c| c.entity_path().to_string()).collect();
    for alg in ["pinv", "dc"] {
        for sub in [
            "path",
            "ball",
            "ball/mesh",
            "crossings",
            "start",
            "target",
            "curves/q1",
            "curves/q2",
            "curves/q4",
            "curves/q5",
            "controls/u1",
            "controls/u2",
            "metrics/error_norm",
            "metrics/log10_error",
            "metrics/min_margin",
            "metrics/sigma_min",
        ] {
            let p = format!("/{alg}/{sub}");
            assert!(entities.contains(&p), "missing entity {p}; have {entities:?}");
        }
        // The iteration timeline has K + 1 values 0..=K, K = the summary's iterations.
        let run = run_json(&json, alg);
        let k = run["iterations"].as_i64().unwrap();
        let values = iteration_values(&chunks, alg);
        assert_eq!(values, (0..=k).collect::<BTreeSet<_>>(), "{alg}: iteration values vs K = {k}");
        // The last iteration's crossings are the summary's crossings.
        let poles = crossings_by_iteration(&chunks, alg);
        let (&last, points) = poles.iter().next_back().unwrap();
        let crossings = run["crossings"].as_array().unwrap();
        assert_eq!(last, k, "{alg}: poles logged up to the last iteration");
        assert_eq!(points.len(), crossings.len(), "{alg}: crossings at the last iteration");
        for (p, c) in points.iter().zip(crossings) {
            assert!((p[0] as f64 - c["x"].as_f64().unwrap()).abs() < 1e-5);
            assert!((p[1] as f64 - c["y"].as_f64().unwrap()).abs() < 1e-5);
        }
    }
    entities.contains("/summary").then_some(()).expect("the summary document");
    // The paper's observation: the pseudoinverse's final path passes through a pole.
    assert!(!run_json(&json, "pinv")["crossings"].as_array().unwrap().is_empty());
}

#[test]
fn every_quaternion_is_unit_norm() {
    let dir = tempfile::tempdir().unwrap();
    let (path, json) = run_default(dir.path());
    let chunks = read_chunks(&path);
    for alg in ["pinv", "dc"] {
        let mut n = 0;
        for c in chunks.iter().filter(|c| c.entity_path().to_string() == format!("/{alg}/ball")) {
            for batch in c.iter_component::<RotationQuat>(Transform3D::descriptor_quaternion().component) {
                for q in batch.iter() {
                    let [x, y, z, w] = q.0 .0;
                    let norm = (x * x + y * y + z * z + w * w).sqrt();
                    assert!((norm - 1.0).abs() < 1e-5, "{alg}: |q| = {norm}");
                    n += 1;
                }
            }
        }
        // One per kept iterate (`--record-every auto`: every iterate below 200, every 10th
        // below 2000, and the last) plus the frames of the final animation on `t`.
        let k = run_json(&json, alg)["iterations"].as_u64().unwrap() as usize;
        let kept = (0..=k).filter(|&i| i < 200 || i % 10 == 0 || i == k).count();
        assert!(n > kept + 100, "{alg}: only {n} quaternions for {kept} kept iterates of {k}");
    }
}

#[test]
fn the_final_solution_is_animated_on_a_duration_timeline() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = run_default(dir.path());
    let chunks = read_chunks(&path);
    let times: BTreeSet<i64> = chunks
        .iter()
        .filter(|c| c.entity_path().to_string() == "/pinv/ball")
        .filter_map(|c| c.timelines().get(&"t".into()))
        .flat_map(|t| t.times_raw().iter().copied())
        .collect();
    assert!(times.len() > 100, "{} frames", times.len());
    assert_eq!(times.first(), Some(&0));
    assert_eq!(times.last(), Some(&2_000_000_000), "the last frame is at T = 2 s (in ns)");
}

fn assert_clean_failure(out: &std::process::Output, names: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "must fail: {err}");
    assert!(err.contains(names), "message must name {names}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(out.stdout.is_empty(), "failed before computing: nothing on stdout");
}

#[test]
fn save_into_a_missing_directory_fails_before_computing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no/such/dir/out.rrd");
    let out = endoplan().args(["--max-iter", "100000", "--save"]).arg(&path).output().unwrap();
    assert_clean_failure(&out, &path.display().to_string());
    assert!(!path.exists());
}

#[test]
fn save_onto_a_directory_fails() {
    let dir = tempfile::tempdir().unwrap();
    let out = endoplan().arg("--save").arg(dir.path()).output().unwrap();
    assert_clean_failure(&out, &dir.path().display().to_string());
    assert!(dir.path().is_dir());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "nothing left behind");
}

#[test]
fn save_into_a_read_only_location_fails() {
    let dir = tempfile::tempdir().unwrap();
    let ro = dir.path().join("ro");
    std::fs::create_dir(&ro).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    }
    // Root ignores directory permissions: then use a location no one can create files in.
    let probe = ro.join("probe");
    let target = if std::fs::write(&probe, b"").is_ok() {
        std::fs::remove_file(&probe).unwrap();
        PathBuf::from("/proc/endoplan-test.rrd")
    } else {
        ro.join("out.rrd")
    };
    let out = endoplan().arg("--save").arg(&target).output().unwrap();
    assert_clean_failure(&out, &target.display().to_string());
    assert!(!target.exists());
    if target.starts_with(&ro) {
        assert_eq!(std::fs::read_dir(&ro).unwrap().count(), 0);
    }
}

/// A run that is killed mid-write leaves the previous file untouched (or no file at all), never
/// a truncated one. The slow target and tiny γ keep the planner iterating for minutes.
#[test]
fn a_killed_run_leaves_the_old_file_or_nothing() {
    let bin = assert_cmd::cargo::cargo_bin("endoplan");
    for keep_old in [true, false] {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.rrd");
        if keep_old {
            std::fs::write(&path, b"the old recording").unwrap();
        }
        let mut child = StdCommand::new(&bin)
            .args(["--algorithm", "pinv", "--gamma", "0.0001", "--tol", "1e-13", "--max-iter", "100000", "--save"])
            .arg(&path)
            .env("PATH", empty_path_dir())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Wait until the temporary file holds data, i.e. the recording is being written.
        let start = Instant::now();
        let tmp_size = || {
            std::fs::read_dir(dir.path())
                .unwrap()
                .filter_map(|e| e.ok())
                .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
                .map(|e| e.metadata().map(|m| m.len()).unwrap_or(0))
                .max()
                .unwrap_or(0)
        };
        while tmp_size() < 200_000 && start.elapsed() < Duration::from_secs(60) {
            std::thread::sleep(Duration::from_millis(50));
        }
        assert!(child.try_wait().unwrap().is_none(), "the run must still be going");
        assert!(tmp_size() >= 200_000, "the recording was being written");
        child.kill().unwrap();
        child.wait().unwrap();
        if keep_old {
            assert_eq!(std::fs::read(&path).unwrap(), b"the old recording");
        } else {
            assert!(!path.exists(), "no truncated file at the target");
        }
        // The killed run's temporary file stays (SIGKILL cannot be caught), but a later run, which
        // picks a new temporary name, is not disturbed by it and leaves it alone.
        let leftovers = tmp_names(dir.path());
        assert_eq!(leftovers.len(), 1, "{leftovers:?}");
        endoplan().args(["--algorithm", "pinv", "--max-iter", "2", "--save"]).arg(&path).assert().code(0);
        assert!(!read_chunks(&path).is_empty(), "the later run wrote a complete recording");
        assert_eq!(tmp_names(dir.path()), leftovers);
    }
}

/// Names of the temporary files in `dir`.
fn tmp_names(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

#[test]
fn a_finished_run_replaces_the_old_file_and_leaves_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.rrd");
    std::fs::write(&path, b"the old recording").unwrap();
    endoplan().args(["--max-iter", "5", "--save"]).arg(&path).assert().code(0);
    let names: Vec<String> =
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names, vec!["out.rrd".to_string()]);
    assert!(!read_chunks(&path).is_empty(), "the new file is a complete recording");
}

#[test]
fn spawn_without_a_viewer_says_what_to_install() {
    let out = endoplan().args(["--spawn", "--max-iter", "5"]).output().unwrap();
    assert_clean_failure(&out, "pip install rerun-sdk==0.36.3");
}

#[test]
fn spawn_without_a_viewer_still_saves_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.rrd");
    let out = endoplan().args(["--spawn", "--max-iter", "5", "--save"]).arg(&path).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "the session's own exit code: {err}");
    assert!(err.contains("pip install rerun-sdk"), "{err}");
    assert!(!read_chunks(&path).is_empty());
}

/// A local port where nothing listens (bound, then released).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

#[test]
fn connect_where_nothing_listens_says_to_start_a_viewer() {
    let url = format!("rerun+http://127.0.0.1:{}/proxy", free_port());
    let out = endoplan().args(["--max-iter", "5", "--connect", &url]).output().unwrap();
    assert_clean_failure(&out, &url);
    assert!(String::from_utf8_lossy(&out.stderr).contains("start a viewer"));
}

#[test]
fn connect_where_nothing_listens_still_saves_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.rrd");
    let url = format!("rerun+http://127.0.0.1:{}/proxy", free_port());
    let out = endoplan().args(["--max-iter", "5", "--connect", &url, "--save"]).arg(&path).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!read_chunks(&path).is_empty());
}

#[test]
fn stdout_sink_and_json_together_are_refused() {
    let out = endoplan().args(["--stdout", "--json", "--max-iter", "5"]).output().unwrap();
    assert_clean_failure(&out, "--json");
}

#[test]
fn without_a_sink_flag_or_viewer_the_default_file_is_saved() {
    let dir = tempfile::tempdir().unwrap();
    let out = endoplan().current_dir(dir.path()).args(["--max-iter", "5"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("rerun endoplan.rrd"), "says how to open it: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!read_chunks(&dir.path().join("endoplan.rrd")).is_empty());
}

#[test]
fn json_without_a_sink_flag_prints_json_only() {
    let dir = tempfile::tempdir().unwrap();
    let out = endoplan().current_dir(dir.path()).args(["--max-iter", "5", "--json"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.is_empty(), "nothing but the JSON: {err}");
    serde_json::from_slice::<Value>(&out.stdout).expect("stdout is the JSON document");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "no file written");
}

#[test]
fn no_record_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = endoplan().current_dir(dir.path()).args(["--max-iter", "5", "--no-record"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// Distinct `iteration` values of one entity.
fn entity_iterations(chunks: &[Chunk], entity: &str) -> BTreeSet<i64> {
    chunks
        .iter()
        .filter(|c| c.entity_path().to_string() == entity)
        .filter_map(|c| c.timelines().get(&"iteration".into()))
        .flat_map(|t| t.times_raw().iter().copied())
        .collect()
}

/// Per `iteration` value, the points of the (single) strip logged at `entity`.
fn strips_by_iteration(chunks: &[Chunk], entity: &str) -> BTreeMap<i64, Vec<[f32; 3]>> {
    let mut out = BTreeMap::new();
    for c in chunks.iter().filter(|c| c.entity_path().to_string() == entity) {
        let Some(times) = c.timelines().get(&"iteration".into()) else { continue };
        let strips = c.iter_component::<LineStrip3D>(LineStrips3D::descriptor_strips().component);
        for (t, s) in times.times_raw().iter().zip(strips) {
            out.insert(*t, s.iter().flat_map(|strip| strip.0.iter().map(|p| p.0)).collect());
        }
    }
    out
}

/// Per `iteration` value, the labels logged at `entity`.
fn labels_by_iteration(chunks: &[Chunk], entity: &str) -> BTreeMap<i64, Vec<String>> {
    let mut out = BTreeMap::new();
    for c in chunks.iter().filter(|c| c.entity_path().to_string() == entity) {
        let Some(times) = c.timelines().get(&"iteration".into()) else { continue };
        let labels = c.iter_component::<Text>(Points3D::descriptor_labels().component);
        for (t, l) in times.times_raw().iter().zip(labels) {
            out.insert(*t, l.iter().map(|s| s.as_str().to_string()).collect());
        }
    }
    out
}

fn record(dir: &Path, name: &str, args: &[&str]) -> (PathBuf, Value) {
    let path = dir.join(name);
    let out = endoplan().args(args).args(["--json", "--save"]).arg(&path).output().unwrap();
    assert!(path.is_file(), "no recording; stderr: {}", String::from_utf8_lossy(&out.stderr));
    (path, serde_json::from_slice(&out.stdout).expect("the JSON document"))
}

#[test]
fn record_every_keeps_lambda0_every_kth_iterate_and_the_last() {
    let dir = tempfile::tempdir().unwrap();
    let (path, json) = record(dir.path(), "k10.rrd", &["--algorithm", "pinv", "--record-every", "10"]);
    let k = run_json(&json, "pinv")["iterations"].as_i64().unwrap();
    assert!(k > 100 && k % 10 != 0, "the paper's pinv run (K = {k}) ends off the stride");
    let chunks = read_chunks(&path);
    let mut expected: BTreeSet<i64> = (0..=k).step_by(10).collect();
    expected.insert(k);
    for sub in ["path", "ball", "crossings", "curves/q1", "curves/q4", "controls/u2"] {
        assert_eq!(entity_iterations(&chunks, &format!("/pinv/{sub}")), expected, "/pinv/{sub}");
    }
    // The metrics (and the JSON) still cover every iterate.
    assert_eq!(entity_iterations(&chunks, "/pinv/metrics/error_norm"), (0..=k).collect::<BTreeSet<_>>());
}

#[test]
fn record_every_10_makes_a_2000_iteration_file_three_times_smaller() {
    let dir = tempfile::tempdir().unwrap();
    let run = ["--algorithm", "pinv", "--gamma", "0.01", "--tol", "1e-13", "--max-iter", "2000"];
    let (full, json) = record(dir.path(), "k1.rrd", &[&run[..], &["--record-every", "1"]].concat());
    assert_eq!(run_json(&json, "pinv")["iterations"], 2000, "the run goes to the cap");
    let (thin, _) = record(dir.path(), "k10.rrd", &[&run[..], &["--record-every", "10"]].concat());
    let (a, b) = (std::fs::metadata(&full).unwrap().len(), std::fs::metadata(&thin).unwrap().len());
    // Measured: 3.6× (4 934 977 / 1 384 139 bytes) since the paths and curves are simplified
    // (docs/recording.md; 5.4× before, when a full iterate was larger against the metrics of
    // every iteration). 3× still fails if thinning breaks (then about 1×).
    assert!(a >= 3 * b, "--record-every 1: {a} bytes, 10: {b} bytes");
    assert_eq!(entity_iterations(&read_chunks(&thin), "/pinv/path").len(), 201);
}

#[test]
fn record_every_out_of_range_is_one_line_naming_the_flag() {
    // A number outside [1, 100000] is out of range; a word or a negative number is not a number
    // of that kind at all, and saying "out of range" of it would mislead.
    let cases = [
        ("0", "is out of range"),
        ("100001", "is out of range"),
        ("-3", "is not auto or a whole number"),
        ("often", "is not auto or a whole number"),
    ];
    for (bad, problem) in cases {
        let out = endoplan().args(["--record-every", bad, "--no-record"]).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "--record-every {bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--record-every") && err.contains("[1, 100000]"), "{err}");
        assert!(err.contains(&format!("'{bad}' {problem}")), "--record-every {bad}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn pole_markers_sit_on_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let (path, json) = record(dir.path(), "poles.rrd", &["--algorithm", "pinv", "--record-every", "25"]);
    let chunks = read_chunks(&path);
    let paths = strips_by_iteration(&chunks, "/pinv/path");
    let poles = crossings_by_iteration(&chunks, "pinv");
    // The ball's radius of the paper's Section 4: the centre path runs at z = R = 0.1.
    let r = 0.1f32;
    let mut checked = 0;
    for (it, markers) in &poles {
        let strip = &paths[it];
        assert!(strip.iter().all(|p| (p[2] - r).abs() < 1e-6), "iteration {it}: path at z = R");
        for m in markers {
            assert!((m[2] - r).abs() < 1e-6, "iteration {it}: marker at z = {} instead of the path's {r}", m[2]);
            // On the drawn path: within 1 cm of one of its segments.
            let d = strip
                .windows(2)
                .map(|w| segment_distance([m[0], m[1]], [w[0][0], w[0][1]], [w[1][0], w[1][1]]))
                .fold(f32::INFINITY, f32::min);
            assert!(d < 0.01, "iteration {it}: marker {m:?} is {d} m from the path");
            checked += 1;
        }
    }
    let last = run_json(&json, "pinv")["crossings"].as_array().unwrap().len();
    assert!(
        checked >= last && last > 0,
        "checked {checked} markers, {last} crossings at the end; {:?}",
        poles.iter().map(|(k, v)| (*k, v.len())).collect::<Vec<_>>()
    );
}

fn segment_distance(p: [f32; 2], a: [f32; 2], b: [f32; 2]) -> f32 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 { (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    ((p[0] - a[0] - s * dx).powi(2) + (p[1] - a[1] - s * dy).powi(2)).sqrt()
}

#[test]
fn a_capped_or_failed_run_is_labelled_on_its_ball() {
    let dir = tempfile::tempdir().unwrap();
    let (path, json) = record(dir.path(), "cap.rrd", &["--algorithm", "dc", "--max-iter", "5"]);
    assert_eq!(run_json(&json, "dc")["status"], "not_converged");
    let labels = labels_by_iteration(&read_chunks(&path), "/dc/outcome");
    assert_eq!(labels.get(&5), Some(&vec!["dc: cap 5".to_string()]));
    let (path, json) = record(dir.path(), "fail.rrd", &["--q0", "0,0,0,0,0", "--lambda0", "1,0,0,0,0,1,0,0,0,0"]);
    let dc = run_json(&json, "dc");
    assert_eq!(dc["status"], "failed");
    assert_eq!(dc["reason_kind"], "inertia_singular");
    let labels = labels_by_iteration(&read_chunks(&path), "/dc/outcome");
    assert_eq!(labels.get(&0), Some(&vec!["dc: failed at 0: singular F(q)".to_string()]));
}

#[test]
fn sweep_histograms_have_bar_widths_and_count_the_converged_runs() {
    let dir = tempfile::tempdir().unwrap();
    let (json, rrd) = (dir.path().join("s.json"), dir.path().join("s.rrd"));
    let out = endoplan()
        .args(["sweep", "--grid", "0.6:1.4:3,0.6:1.4:2", "--max-iter", "600", "--quiet", "--json"])
        .arg(&json)
        .arg("--save")
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let chunks = read_chunks(&rrd);
    for (a, alg) in ["pinv", "dc"].iter().enumerate() {
        let converged: Vec<f64> = doc["problems"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| &p["runs"][a])
            .filter(|r| r["status"] == "converged")
            .map(|r| r["iterations"].as_f64().unwrap())
            .collect();
        let entity = format!("/histograms/{alg}");
        let c = chunks.iter().find(|c| c.entity_path().to_string() == entity);
        let Some(c) = c else {
            assert!(converged.is_empty(), "{alg}: no histogram although runs converged");
            continue;
        };
        let widths: Vec<f32> = c
            .iter_component::<Length>(BarChart::descriptor_widths().component)
            .flat_map(|w| w.iter().map(|l| l.0 .0).collect::<Vec<_>>())
            .collect();
        let tensor = |d: rerun::ComponentDescriptor| -> Vec<f64> {
            c.iter_component::<TensorData>(d.component)
                .flat_map(|t| t.iter().map(|t| tensor_values(&t.0)).collect::<Vec<_>>())
                .flatten()
                .collect()
        };
        let (starts, counts) = (tensor(BarChart::descriptor_abscissa()), tensor(BarChart::descriptor_values()));
        assert_eq!(widths.len(), counts.len(), "{alg}: one width per bar");
        assert!(widths.iter().all(|&w| w >= 1.0), "{alg}: widths {widths:?}");
        for (w, pair) in widths.iter().zip(starts.windows(2)) {
            assert!((f64::from(*w) - (pair[1] - pair[0])).abs() < 1e-9, "{alg}: bars fill their bins");
        }
        // Each converged run in the bar whose bin holds its iteration count.
        let w = f64::from(widths[0]);
        for (i, s) in starts.iter().enumerate() {
            let n = converged.iter().filter(|&&k| k >= *s && k < s + w).count();
            assert_eq!(counts[i] as usize, n, "{alg}: bin [{s}, {})", s + w);
        }
        assert_eq!(counts.iter().sum::<f64>() as usize, converged.len());
    }
}

fn tensor_values(t: &rerun::datatypes::TensorData) -> Vec<f64> {
    use rerun::datatypes::TensorBuffer;
    match &t.buffer {
        TensorBuffer::I64(b) => b.iter().map(|&v| v as f64).collect(),
        TensorBuffer::F64(b) => b.iter().copied().collect(),
        TensorBuffer::U64(b) => b.iter().map(|&v| v as f64).collect(),
        TensorBuffer::F32(b) => b.iter().map(|&v| f64::from(v)).collect(),
        other => panic!("unexpected tensor buffer {other:?}"),
    }
}

/// Per `iteration` value, the scalar logged at `entity`.
fn scalars_by_iteration(chunks: &[Chunk], entity: &str) -> BTreeMap<i64, f64> {
    let mut out = BTreeMap::new();
    for c in chunks.iter().filter(|c| c.entity_path().to_string() == entity) {
        let Some(times) = c.timelines().get(&"iteration".into()) else { continue };
        let values = c.iter_component::<rerun::components::Scalar>(rerun::Scalars::descriptor_scalars().component);
        for (t, v) in times.times_raw().iter().zip(values) {
            if let Some(v) = v.first() {
                out.insert(*t, v.0 .0);
            }
        }
    }
    out
}

#[test]
fn every_accepted_steps_delta_theta_is_a_metric_series() {
    // The adaptive run's Δθ at iteration k is the JSON's k-th Δθ (the step leaving λ_k), one per
    // accepted step; its log10 alongside.
    let dir = tempfile::tempdir().unwrap();
    let (path, json) = record(dir.path(), "adaptive.rrd", &["--algorithm", "pinv", "--theta-step", "adaptive"]);
    let run = run_json(&json, "pinv");
    let want: Vec<f64> = run["delta_theta"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(want.len() as u64, run["accepted_steps"].as_u64().unwrap());
    let chunks = read_chunks(&path);
    let got = scalars_by_iteration(&chunks, "/pinv/metrics/delta_theta");
    assert_eq!(got.keys().copied().collect::<Vec<_>>(), (0..want.len() as i64).collect::<Vec<_>>());
    assert_eq!(got.values().copied().collect::<Vec<_>>(), want);
    let logs = scalars_by_iteration(&chunks, "/pinv/metrics/log10_delta_theta");
    for (k, d) in &got {
        assert!((logs[k] - d.log10()).abs() < 1e-12, "iteration {k}");
    }
    // The summary's θ-stepping row holds the JSON's counts.
    let summary: Vec<String> = chunks
        .iter()
        .filter(|c| c.entity_path().to_string() == "/summary")
        .flat_map(|c| c.iter_component::<Text>(rerun::TextDocument::descriptor_text().component).collect::<Vec<_>>())
        .flat_map(|t| t.iter().map(|s| s.as_str().to_string()).collect::<Vec<_>>())
        .collect();
    let n = |k: &str| run[k].as_u64().unwrap();
    let row = format!(
        "| pinv | adaptive | {} | {} / {} / {} | {} / {} |",
        n("accepted_steps"),
        n("error_rejections"),
        n("crossing_rejections"),
        n("undefined_rejections"),
        n("k_evaluations"),
        n("j_evaluations")
    );
    assert!(summary.last().is_some_and(|s| s.contains(&row)), "{row} not in {summary:?}");
}
