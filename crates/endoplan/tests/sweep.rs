//! `endoplan sweep` through the binary: determinism across thread counts, agreement with the
//! single run, the summary against a recomputation from the rows, the output files, and one-line
//! errors for bad problem-set specifications.

use std::path::Path;

use rerun::components::{Color, Position3D};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::Points3D;
use serde_json::Value;

mod common;
use common::{endoplan, read_json, strip_timing};

fn sweep_json(dir: &Path, name: &str, args: &[&str]) -> Value {
    let out = dir.join(name);
    endoplan().arg("sweep").args(args).args(["--quiet", "--json"]).arg(&out).assert().success();
    read_json(&out)
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let set =
        ["--grid", "0.5:1:2,0.5:1.5:3", "--random", "3", "--seed", "11", "--max-iter", "80", "--dc", "restricted"];
    let one = sweep_json(dir.path(), "one.json", &[&set[..], &["--threads", "1"]].concat());
    let two = sweep_json(dir.path(), "two.json", &[&set[..], &["--threads", "2"]].concat());
    assert_eq!(one["timing"]["threads"], 1);
    assert_eq!(two["timing"]["threads"], 2);
    assert_eq!(strip_timing(&one), strip_timing(&two));

    // The grid comes first, x slowest, then the random targets inside the default box [0, 2]².
    let problems = one["problems"].as_array().unwrap();
    assert_eq!(problems.len(), 9);
    let psi = -std::f64::consts::FRAC_PI_4;
    let expected = [[0.5, 0.5], [0.5, 1.0], [0.5, 1.5], [1.0, 0.5], [1.0, 1.0], [1.0, 1.5]];
    for (p, xy) in problems.iter().zip(expected) {
        let t: Vec<f64> = p["target"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert_eq!(t, vec![xy[0], xy[1], psi]);
        assert_eq!(p["runs"].as_array().unwrap().len(), 2);
    }
    for p in &problems[6..] {
        let t: Vec<f64> = p["target"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert!((0.0..2.0).contains(&t[0]) && (0.0..2.0).contains(&t[1]) && t[2] == psi, "{t:?}");
    }
    // A different seed draws different targets.
    let other = sweep_json(dir.path(), "other.json", &[&set[..4], &["--seed", "12", "--max-iter", "0"]].concat());
    assert_ne!(other["problems"][6]["target"], one["problems"][6]["target"]);
}

#[test]
fn the_papers_target_in_a_sweep_equals_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = sweep_json(dir.path(), "paper.json", &["--grid", "1:1:1,1:1:1"]);
    let single = endoplan().arg("--json").output().unwrap();
    let single: Value = serde_json::from_slice(&single.stdout).unwrap();
    let row = &sweep["problems"][0];
    assert_eq!(row["target"], single["problem"]["target"]);
    assert_eq!(row["q0"], single["problem"]["q0"]);
    assert_eq!(row["horizon"], single["problem"]["horizon"]);
    // The sweep's rows hold the run objects; the single run adds the θ-stepping's keys.
    let rows = strip_timing(&row["runs"]);
    let mut singles = strip_timing(&single["runs"]);
    for (r, s) in rows.as_array().unwrap().iter().zip(singles.as_array_mut().unwrap()) {
        s.as_object_mut().unwrap().retain(|k, _| r.get(k).is_some());
    }
    assert_eq!(rows, singles);
    // And the outcome the single run is known for: the pseudoinverse converges.
    assert_eq!(row["runs"][0]["status"], "converged");
}

/// Positions and colours of the points logged at `/alg/targets`.
fn targets_in_recording(path: &Path, alg: &str) -> (Vec<[f32; 3]>, Vec<Color>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let entity = format!("/{alg}/targets");
    let (mut positions, mut colours) = (Vec::new(), Vec::new());
    for msg in DecoderApp::decode_lazy(file) {
        if let LogMsg::ArrowMsg(store, arrow) = msg.expect("the file decodes") {
            if store.is_blueprint() {
                continue;
            }
            let chunk = Chunk::from_arrow_msg(&arrow).expect("a valid chunk");
            if chunk.entity_path().to_string() != entity {
                continue;
            }
            for p in chunk.iter_component::<Position3D>(Points3D::descriptor_positions().component) {
                positions.extend(p.iter().map(|p| p.0 .0));
            }
            for c in chunk.iter_component::<Color>(Points3D::descriptor_colors().component) {
                colours.extend(c.iter().copied());
            }
        }
    }
    (positions, colours)
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    (n > 0).then(|| if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 })
}

#[test]
fn summary_agrees_with_the_rows_and_every_output_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let (json, csv, rrd) = (dir.path().join("s.json"), dir.path().join("s.csv"), dir.path().join("s.rrd"));
    let out = endoplan()
        .args(["sweep", "--grid", "0.6:1.4:3,0.6:1.4:2", "--max-iter", "600", "--quiet", "--json"])
        .arg(&json)
        .arg("--csv")
        .arg(&csv)
        .arg("--save")
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("pinv (l2)") && table.contains("dc (projected)"), "{table}");

    let doc = read_json(&json);
    let problems = doc["problems"].as_array().unwrap();
    assert_eq!(problems.len(), 6);
    for (a, s) in doc["summary"]["algorithms"].as_array().unwrap().iter().enumerate() {
        let runs: Vec<&Value> = problems.iter().map(|p| &p["runs"][a]).collect();
        let conv: Vec<&&Value> = runs.iter().filter(|r| r["status"] == "converged").collect();
        let rate = conv.len() as f64 / runs.len() as f64;
        assert!((s["success_rate"].as_f64().unwrap() - rate).abs() < 1e-12);
        assert_eq!(s["failed"].as_u64().unwrap() as usize, runs.iter().filter(|r| r["status"] == "failed").count());
        let iters = median(conv.iter().map(|r| r["iterations"].as_f64().unwrap()).collect());
        assert_eq!(s["median_iterations"].as_f64(), iters);
        let poles = conv.iter().filter(|r| !r["crossings"].as_array().unwrap().is_empty()).count();
        if !conv.is_empty() {
            assert!((s["through_watched_share"].as_f64().unwrap() - poles as f64 / conv.len() as f64).abs() < 1e-12);
        }
    }

    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + 6 * 2);
    assert!(lines[0].starts_with("problem,x,y,psi,horizon,algorithm"));
    assert!(lines[1].starts_with("0,0.6,0.6,"), "{}", lines[1]);
    // The recording: per algorithm, one target point per problem, coloured by its JSON outcome.
    for (a, alg) in ["pinv", "dc"].into_iter().enumerate() {
        let (positions, colours) = targets_in_recording(&rrd, alg);
        assert_eq!(positions.len(), 6, "{alg}");
        for ((pos, colour), p) in positions.iter().zip(&colours).zip(problems) {
            let t: Vec<f32> = p["target"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap() as f32).collect();
            assert_eq!([pos[0], pos[1]], [t[0], t[1]], "{alg}");
            let r = &p["runs"][a];
            let through_pole = !r["crossings"].as_array().unwrap().is_empty();
            let expected = match (r["status"].as_str().unwrap(), through_pole) {
                ("converged", false) => Color::from_rgb(40, 180, 60),
                ("converged", true) => Color::from_rgb(255, 150, 0),
                ("failed", _) => Color::from_rgb(230, 30, 30),
                _ => Color::from_rgb(140, 20, 40),
            };
            assert_eq!(*colour, expected, "{alg} at {t:?}");
        }
    }
    // Atomic writes leave no temporary files behind.
    let names: Vec<String> =
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names.len(), 3, "{names:?}");
}

#[test]
fn bad_problem_sets_get_a_one_line_error_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("never.json");
    let json = json.to_str().unwrap();
    for (args, needle) in [
        (vec!["--grid", "1:2"], "--grid"),
        (vec!["--grid", "a:1:2,0:1:2"], "'a' in the x range is not a number"),
        (vec!["--grid", "0:1:0,0:1:2"], "[1, 1000]"),
        (vec!["--grid", "1:0:2,0:1:2"], "reversed"),
        (vec!["--grid", "0:1:1000,0:1:1000"], "at most 100000"),
        (vec!["--random", "0"], "--random 0 is out of range"),
        (vec!["--random", "-3"], "--random"),
        (vec!["--random", "2", "--box", "0:1"], "--box"),
        (vec!["--box", "0:1,0:1"], "--random N"),
        (vec!["--threads", "0"], "[1, 256]"),
        (vec!["--horizons", "2,-1"], "--horizons"),
        (vec!["--gamma", "2"], "--gamma"),
        (vec!["--save", "out.txt"], ".rrd"),
        (vec!["--shard", "0/3"], "--shard '0/3'"),
        (vec!["--shard", "4/3"], "K = 4 is not in 1..=3"),
        (vec!["--shard", "1/0"], "--shard '1/0'"),
        (vec!["--shard", "a/b"], "1 ≤ K ≤ N ≤ 100000"),
    ] {
        let out = endoplan().arg("sweep").args(&args).args(["--quiet", "--json", json]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
        assert!(!Path::new(json).exists(), "{args:?} computed before validating");
    }
}

/// Outputs that cannot be written where they are asked for: exit 1, as the single run's `--save`
/// into a missing directory; one line naming the flag and the path; nothing computed.
#[test]
fn outputs_into_a_missing_directory_exit_1_before_computing() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no/such/dir");
    for flag in ["--json", "--csv", "--save"] {
        let path = missing.join(if flag == "--save" { "x.rrd" } else { "x.out" });
        let out = endoplan().args(["sweep", "--grid", "1:1:1,1:1:1", "--quiet", flag]).arg(&path).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{flag}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{flag}: {err}");
        assert!(err.contains(flag) && err.contains("does not exist"), "{flag}: {err}");
        assert!(out.stdout.is_empty(), "{flag}: computed before checking the output");
    }
}

/// `-` is standard output for `--json` and `--csv` of `sweep` and `merge`: the document (or the
/// CSV) alone on stdout, the same as the file, the summary table on stderr, and no file named
/// `-`; both on stdout at once is refused.
#[test]
fn a_dash_writes_the_json_or_the_csv_to_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let set = ["sweep", "--grid", "1:1.2:2,1:1:1", "--max-iter", "3", "--quiet"];
    let file = |flag: &str, name: &str| {
        endoplan().current_dir(d).args(set).args([flag, name]).assert().success();
        std::fs::read(d.join(name)).unwrap()
    };
    let (json_file, csv_file) = (file("--json", "a.json"), file("--csv", "a.csv"));
    for (flag, in_file) in [("--json", &json_file), ("--csv", &csv_file)] {
        let out = endoplan().current_dir(d).args(set).args([flag, "-"]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{flag}: {err}");
        assert!(err.contains("pinv") && err.contains("converged"), "{flag}: the summary goes to stderr: {err}");
        if flag == "--json" {
            let (a, b): (Value, Value) =
                (serde_json::from_slice(&out.stdout).unwrap(), serde_json::from_slice(in_file).unwrap());
            assert_eq!(strip_timing(&a), strip_timing(&b));
        } else {
            let cut = |t: &[u8]| {
                String::from_utf8_lossy(t)
                    .lines()
                    .map(|l| l.split(',').take(9).collect::<Vec<_>>().join(","))
                    .collect::<Vec<_>>()
            };
            assert_eq!(cut(&out.stdout), cut(in_file), "the CSV on stdout is the file's (up to the times)");
        }
        assert!(!d.join("-").exists(), "{flag}: no file named '-'");
    }
    // merge: the shards' document on stdout.
    let shards: Vec<_> = (1..=2)
        .map(|k| {
            let name = format!("part-{k}.json");
            endoplan()
                .current_dir(d)
                .args(set)
                .args(["--shard", &format!("{k}/2"), "--json", &name])
                .assert()
                .success();
            name
        })
        .collect();
    let out = endoplan().current_dir(d).arg("merge").args(&shards).args(["--json", "-"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let merged: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(strip_timing(&merged), strip_timing(&serde_json::from_slice(&json_file).unwrap()));
    // Both on stdout: one line, exit 2, nothing computed.
    let out = endoplan().current_dir(d).args(set).args(["--json", "-", "--csv", "-"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim(), "error: --csv -: standard output already carries --json");
    assert!(out.stdout.is_empty());
}

#[test]
fn ctrl_c_keeps_the_finished_problems_and_exits_130() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("partial.json");
    // 400 problems of ~0.5 s each on at most 2 threads: far from done after 2.5 s.
    let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("endoplan"))
        .args(["sweep", "--grid", "0.5:1.5:20,0.5:1.5:20", "--algorithm", "pinv", "--threads", "2", "--json"])
        .arg(&json)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(2500));
    let t0 = std::time::Instant::now();
    let kill = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    assert!(t0.elapsed() < std::time::Duration::from_secs(20), "stops promptly");
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("interrupted: partial"));
    let doc = read_json(&json);
    let problems = doc["problems"].as_array().unwrap();
    assert!(!problems.is_empty() && problems.len() < 400, "{} problems", problems.len());
    // Only finished problems are kept: none of them carries an interrupted run.
    for p in problems {
        assert_eq!(p["runs"][0]["status"], "converged", "{}", p["target"]);
    }
}

/// The p-th percentile by nearest rank: the smallest value with at least p % at or below it.
fn nearest_rank(mut v: Vec<f64>, p: f64) -> Option<f64> {
    v.sort_by(f64::total_cmp);
    let rank = ((p / 100.0) * v.len() as f64).ceil() as usize;
    (!v.is_empty()).then(|| v[rank.clamp(1, v.len()) - 1])
}

#[test]
fn an_adaptive_sweep_reports_its_theta_step_margins_and_rejections_as_its_rows_say() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("s.csv");
    let set = ["--grid", "0.6:1.4:3,0.6:1.4:2", "--algorithm", "pinv+guard,dc+guard", "--steps", "200"];
    let extra = ["--theta-step", "adaptive", "--max-iter", "400", "--csv", csv.to_str().unwrap()];
    let doc = sweep_json(dir.path(), "s.json", &[&set[..], &extra[..]].concat());
    assert_eq!(doc["format_version"], 3);
    assert_eq!(doc["sweep"]["theta_step"], "adaptive:0.005", "the default RTOL, written back");
    let problems = doc["problems"].as_array().unwrap();
    for (a, s) in doc["summary"]["algorithms"].as_array().unwrap().iter().enumerate() {
        let runs: Vec<&Value> = problems.iter().map(|p| &p["runs"][a]).collect();
        let margins: Vec<f64> = runs.iter().filter_map(|r| r["min_margin_all"].as_f64()).collect();
        assert_eq!(margins.len(), runs.len(), "the ball has a watched set: every run has a margin");
        let rejected: Vec<f64> = runs.iter().map(|r| r["rejected_steps"].as_f64().unwrap()).collect();
        assert_eq!(s["median_min_margin_all"].as_f64(), median(margins.clone()));
        assert_eq!(s["p10_min_margin_all"].as_f64(), nearest_rank(margins, 10.0));
        assert_eq!(s["median_rejected_steps"].as_f64(), median(rejected));
        for r in &runs {
            let n = |k: &str| r[k].as_u64().unwrap_or_else(|| panic!("{k}: {}", r[k]));
            assert_eq!(r["theta_step"], "adaptive");
            assert_eq!(n("accepted_steps"), n("iterations"));
            assert_eq!(
                n("error_rejections") + n("crossing_rejections") + n("undefined_rejections"),
                n("rejected_steps")
            );
            assert!(n("k_evaluations") > n("accepted_steps") && n("j_evaluations") <= n("k_evaluations"));
            assert!(r["theta_reached"].as_f64().unwrap() > 0.0);
        }
    }
    // The CSV holds the same θ keys as the rows, in row order.
    let mut reader = csv::Reader::from_path(&csv).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let keys =
        ["theta_step", "accepted_steps", "error_rejections", "crossing_rejections", "k_evaluations", "theta_reached"];
    let rows: Vec<&Value> = problems.iter().flat_map(|p| p["runs"].as_array().unwrap()).collect();
    for (record, row) in reader.records().map(Result::unwrap).zip(&rows) {
        for key in keys {
            let column = header.iter().position(|h| h == key).unwrap_or_else(|| panic!("no CSV column {key}"));
            let want = row[key].as_str().map_or_else(|| row[key].to_string(), String::from);
            assert_eq!(record[column], want, "{key}");
        }
    }
}
