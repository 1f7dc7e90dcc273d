//! Bad input and honest outcomes, seen from outside: the real binary, its exit status, its
//! one-line messages, and never a panic.

use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use assert_cmd::cargo::CommandCargoExt;
use serde_json::Value;

fn endoplan() -> Command {
    let mut c = Command::cargo_bin("endoplan").expect("binary built");
    c.arg("--no-record");
    c
}

fn run(args: &[&str]) -> Output {
    endoplan().args(args).output().expect("binary runs")
}

fn json(args: &[&str]) -> (Value, i32) {
    let out = endoplan().arg("--json").args(args).output().expect("binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    (serde_json::from_slice(&out.stdout).expect("one JSON document on stdout"), out.status.code().unwrap_or(-1))
}

/// Every bad value: exit 2, exactly one line on stderr that names `must_name`, no panic, nothing
/// on stdout.
#[test]
fn bad_values_get_one_line_naming_the_problem() {
    let thirteen = vec!["1"; 13].join(",");
    let known_systems = format!("one of {}", endoplan_core::SystemKey::NAMES.join(", "));
    let cases: Vec<(Vec<&str>, &str)> = vec![
        // γ: (0, 1]
        (vec!["--gamma", "nan"], "--gamma"),
        (vec!["--gamma", "inf"], "--gamma"),
        (vec!["--gamma", "-inf"], "--gamma"),
        (vec!["--gamma", "0"], "(0, 1]"),
        (vec!["--gamma", "-0.5"], "--gamma"),
        (vec!["--gamma", "1e308"], "--gamma"),
        (vec!["--gamma", "abc"], "--gamma"),
        // tolerance
        (vec!["--tol", "nan"], "--tol"),
        (vec!["--tol", "0"], "--tol"),
        (vec!["--tol", "-1e-4"], "--tol"),
        (vec!["--tol", "1e9"], "--tol"),
        // horizon
        (vec!["--horizon", "nan"], "--horizon"),
        (vec!["--horizon", "0"], "--horizon"),
        (vec!["--horizon", "-2"], "--horizon"),
        (vec!["--horizon", "inf"], "--horizon"),
        (vec!["--horizon", "1e9"], "--horizon"),
        // counts
        (vec!["--steps", "0"], "[10, 100000]"),
        (vec!["--steps", "-5"], "--steps"),
        (vec!["--steps", "5"], "[10, 100000]"),
        (vec!["--steps", "1e12"], "--steps"),
        (vec!["--steps", "99999999999999999999999"], "[10, 100000]"),
        (vec!["--steps", "many"], "--steps"),
        (vec!["--harmonics", "-1"], "--harmonics"),
        (vec!["--harmonics", "21"], "[0, 20]"),
        (vec!["--harmonics", "1000000000000"], "--harmonics"),
        (vec!["--max-iter", "-1"], "--max-iter"),
        (vec!["--max-iter", "100001"], "[0, 100000]"),
        (vec!["--max-iter", "x"], "--max-iter"),
        // lists
        (vec!["--target", "1,1"], "--target"),
        (vec!["--target", "1,1,1,1"], "--target"),
        (vec!["--target", "nan,1,1"], "--target"),
        (vec!["--target", "1e300,1,1"], "--target"),
        (vec!["--target", ""], "--target"),
        (vec!["--target", "a,b,c"], "--target"),
        (vec!["--q0", "1,2,3"], "--q0"),
        (vec!["--q0", "0,0,0,inf,0"], "--q0"),
        (vec!["--lambda0", "1,2,3"], "--lambda0"),
        (vec!["--lambda0", &thirteen], "needs 10"),
        (vec!["--lambda0", "nan,0,0,0,0,0,0,0,0,0"], "--lambda0"),
        // choices
        (vec!["--algorithm", "newton"], "--algorithm"),
        (vec!["--algorithm", "pinv,newton"], "unknown run 'newton'"),
        (vec!["--algorithm", "pinv,,dc"], "--algorithm"),
        (vec!["--algorithm", ""], "--algorithm"),
        (vec!["--algorithm", "pinv,pinv"], "listed twice"),
        (vec!["--algorithm", "dc+guard+guard"], "--algorithm"),
        (vec!["--algorithm", "pinv,dc,pinv-euclidean,dc-restricted,dc+guard"], "1 to 4 runs"),
        // the pole guard and damping
        (vec!["--pole-guard", "maybe"], "--pole-guard"),
        (vec!["--pole-kappa", "0"], "--pole-kappa"),
        (vec!["--pole-kappa", "-1"], "(0, 1000000]"),
        (vec!["--pole-kappa", "nan"], "--pole-kappa"),
        (vec!["--pole-kappa", "inf"], "--pole-kappa"),
        (vec!["--pole-kappa", "x"], "--pole-kappa"),
        (vec!["--damping", "-0.1"], "--damping"),
        (vec!["--damping", "nan"], "--damping"),
        (vec!["--damping", "inf"], "--damping"),
        (vec!["--damping", "strong"], "adaptive"),
        (vec!["--damping", "adaptive:0:1e-3"], "--damping"),
        (vec!["--damping", "adaptive:1e-2"], "--damping"),
        (vec!["--damping", "adaptive:2:1e-3"], "EPS in (0, 1]"),
        (vec!["--pinv", "l1"], "--pinv"),
        (vec!["--dc", "full"], "--dc"),
        // the system, and the lengths that depend on it
        (vec!["--system", "boat"], known_systems.as_str()),
        (vec!["--system", ""], "--system"),
        (
            vec!["--system", "unicycle", "--q0", "0,0,0,0.7,0"],
            "needs 3 comma-separated numbers for --system unicycle: (x, y, θ)",
        ),
        (vec!["--system", "car-trailer", "--q0", "0,0,0"], "needs 4 comma-separated numbers for --system car-trailer"),
        (
            vec!["--system", "arm3", "--target", "1,1,-0.785"],
            "needs 2 comma-separated numbers for --system arm3: (x, y)",
        ),
        (vec!["--system", "arm3", "--lambda0", "1,0,0,0,0,0,0,0,0,0"], "needs 15"),
        (vec!["--system", "ball", "--target", "1,1"], "needs 3 comma-separated numbers for --system ball: (x, y, ψ)"),
    ];
    for (args, must_name) in &cases {
        let out = run(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: exit status, stderr {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: one line expected, got {stderr}");
        assert!(stderr.contains(must_name), "{args:?}: message should name {must_name:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?}: nothing on stdout");
    }
    eprintln!("{} bad inputs tried", cases.len());
}

#[test]
fn not_converged_is_honest_and_has_its_own_exit_code_on_request() {
    let (doc, code) = json(&["--max-iter", "5"]);
    assert_eq!(code, 0, "a finished exploration exits 0");
    let (doc3, code) = json(&["--max-iter", "5", "--require-convergence"]);
    assert_eq!(code, 3);
    assert_eq!(doc3["runs"].as_array().unwrap().len(), doc["runs"].as_array().unwrap().len());
    for r in doc["runs"].as_array().unwrap() {
        assert_ne!(r["status"], "converged");
        assert!(r["iterations"].as_u64().unwrap() <= 5);
    }
    let pinv = &doc["runs"][0];
    assert_eq!(pinv["status"], "not_converged");
    assert_eq!(pinv["iterations"], 5);
}

#[test]
fn zero_iterations_when_lambda0_already_meets_the_tolerance() {
    // λ0 = (1, 0, …) ends where it ends; make that the target, read back from a first run.
    let (doc, _) = json(&["--algorithm", "pinv", "--max-iter", "0"]);
    let e: Vec<f64> =
        doc["runs"][0]["final_error_vector"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let y = [1.0 + e[0], 1.0 + e[1], -std::f64::consts::FRAC_PI_4 + e[2]];
    let target = format!("{},{},{}", y[0], y[1], y[2]);
    let (doc, code) = json(&["--algorithm", "pinv", "--target", &target]);
    assert_eq!(code, 0);
    assert_eq!(doc["runs"][0]["status"], "converged");
    assert_eq!(doc["runs"][0]["iterations"], 0);
}

#[test]
fn singular_dc_metric_at_the_start_fails_dc_and_keeps_pinv() {
    // On the North Pole (q4 = 0) F is singular; with u2 ≡ 1 the ball rolls off it, so the
    // pseudoinverse has a well-defined Jacobian there.
    let (doc, code) = json(&["--q0", "0,0,0,0,0", "--lambda0", "1,0,0,0,0,1,0,0,0,0", "--require-convergence"]);
    assert_eq!(code, 3);
    let dc = &doc["runs"][1];
    assert_eq!(dc["status"], "failed");
    let reason = dc["reason"].as_str().unwrap();
    assert!(reason.contains("iteration 0") && reason.contains("singular") && reason.contains("q4"), "{reason}");
    let pinv = &doc["runs"][0];
    assert_ne!(pinv["status"], "failed", "{pinv}");
    assert!(pinv["iterations"].as_u64().unwrap() > 0);
}

#[test]
fn rank_deficient_jacobian_is_a_clear_status() {
    // λ0 = 0: no motion, and J only sees the constant terms: rank 2 < 3.
    let (doc, code) = json(&["--lambda0", "0,0,0,0,0,0,0,0,0,0"]);
    assert_eq!(code, 0, "the exploration ran to its end");
    for r in doc["runs"].as_array().unwrap() {
        assert_eq!(r["status"], "failed");
        let reason = r["reason"].as_str().unwrap();
        assert!(reason.contains("singular") && reason.contains("at iteration 0"), "{reason}");
        assert!(r["final_error"].as_f64().unwrap().is_finite());
    }
}

#[test]
fn a_closed_stdout_pipe_is_not_a_panic() {
    let mut child =
        endoplan().args(["--json", "--max-iter", "3"]).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    drop(child.stdout.take()); // the reader goes away at once
    let out = child.wait_with_output().unwrap();
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
}

#[test]
fn ctrl_c_stops_after_the_current_iteration_and_exits_130() {
    // A far target with a tiny step converges slowly: plenty of time to interrupt.
    let child = endoplan()
        .args(["--json", "--target", "3,-2,1", "--gamma", "0.001", "--max-iter", "100000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let t0 = Instant::now();
    let status = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    assert!(t0.elapsed() < Duration::from_secs(20), "stops promptly");
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: Value = serde_json::from_slice(&out.stdout).expect("the partial summary is printed");
    let first = &doc["runs"][0];
    assert_eq!(first["status"], "not_converged");
    assert!(first["reason"].as_str().unwrap().contains("interrupted"));
    assert!(first["iterations"].as_u64().unwrap() > 0);
}

#[test]
fn runs_side_by_side_are_named_as_written() {
    let (doc, code) = json(&["--algorithm", "pinv,dc,dc+guard", "--max-iter", "3"]);
    assert_eq!(code, 0);
    let runs = doc["runs"].as_array().unwrap();
    let names: Vec<&str> = runs.iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["pinv", "dc", "dc+guard"]);
    let guards: Vec<bool> = runs.iter().map(|r| r["pole_guard"].as_bool().unwrap()).collect();
    assert_eq!(guards, [false, false, true]);
    assert_eq!(runs[2]["algorithm"], "dc");
    assert_eq!(runs[2]["variant"], "projected");
    for r in runs {
        assert_eq!(r["reason_kind"], "iteration_cap", "{r}");
        assert!(r["rejected_steps"].is_u64() && r["iterates_crossing"].is_u64());
    }
    // `both` is pinv,dc; --pole-guard on guards every run; the variants come from --pinv/--dc.
    let (both, _) = json(&["--algorithm", "both", "--max-iter", "1"]);
    let names: Vec<&str> = both["runs"].as_array().unwrap().iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["pinv", "dc"]);
    let (guarded, _) = json(&["--pole-guard", "on", "--pinv", "euclidean", "--max-iter", "1"]);
    let runs = guarded["runs"].as_array().unwrap();
    assert!(runs.iter().all(|r| r["pole_guard"] == true));
    assert_eq!(runs[0]["name"], "pinv+guard");
    assert_eq!(runs[0]["variant"], "euclidean");
}

#[test]
fn damping_is_logged_and_zero_damping_is_the_paper_step() {
    // μ = 0 must give exactly the undamped run; a large μ must change it.
    let (plain, _) = json(&["--algorithm", "pinv", "--max-iter", "20"]);
    let (zero, _) = json(&["--algorithm", "pinv", "--max-iter", "20", "--damping", "0"]);
    let (big, _) = json(&["--algorithm", "pinv", "--max-iter", "20", "--damping", "10"]);
    assert_eq!(plain["runs"][0]["lambda"], zero["runs"][0]["lambda"]);
    assert_ne!(plain["runs"][0]["lambda"], big["runs"][0]["lambda"]);
}

/// `sweep --shard` and `merge` bad input: exit 2, one line naming the flag or the file and the
/// problem, nothing on stdout, nothing computed or written.
#[test]
fn bad_shards_and_merge_input_get_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let missing = d.join("part-9.json");
    let missing = missing.to_str().unwrap();
    let dir_arg = d.to_str().unwrap();
    let shard_form = "K/N with whole numbers 1 ≤ K ≤ N ≤ 100000";
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["sweep", "--shard", "0/3"], vec!["--shard '0/3'", "K = 0", shard_form]),
        (vec!["sweep", "--shard", "4/3"], vec!["--shard '4/3'", "K = 4 is not in 1..=3", shard_form]),
        (vec!["sweep", "--shard", "1/0"], vec!["--shard '1/0'", "N = 0", shard_form]),
        (vec!["sweep", "--shard", "a/b"], vec!["--shard 'a/b'", "not a whole number", shard_form]),
        (vec!["sweep", "--shard", "3"], vec!["--shard '3'", shard_form]),
        (vec!["sweep", "--shard", ""], vec!["--shard ''", "empty", shard_form]),
        (vec!["sweep", "--shard", "1/100001"], vec!["--shard", shard_form]),
        (vec!["sweep", "--shard"], vec!["--shard"]),
        (vec!["merge"], vec!["merge: no files given"]),
        (vec!["merge", missing], vec![missing, "no such file"]),
        (vec!["merge", dir_arg], vec![dir_arg, "is a directory"]),
    ];
    for (args, needles) in &cases {
        let out = Command::cargo_bin("endoplan")
            .unwrap()
            .current_dir(d)
            .args(args)
            .args(["--json", "out.json"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        for n in needles {
            assert!(stderr.contains(n), "{args:?}: should name {n:?}: {stderr}");
        }
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?}");
        assert!(!d.join("out.json").exists(), "{args:?}: nothing written");
    }
}

/// Bad plan files (`--plan FILE`): the same one-line errors as bad flags, naming the key; exit 2,
/// nothing on stdout, and nothing written (neither `--save` nor `--write-plan`).
#[test]
fn bad_plan_files_get_one_line_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let v1 = "format_version = 1\n";
    let cases: Vec<(String, Vec<&str>)> = vec![
        (format!("{v1}gama = 0.1"), vec!["unknown key 'gama'", "expected one of format_version, system"]),
        (format!("{v1}[sweep]\ngamma = 0.1"), vec!["unknown key 'sweep.gamma'", "grid"]),
        (format!("{v1}[solver]\ntol = 1"), vec!["unknown key 'solver'"]),
        (format!("{v1}gamma = \"fast\""), vec!["key 'gamma'", "expected a number", "got a string"]),
        (format!("{v1}max_iter = 1.5"), vec!["key 'max_iter'", "expected an integer", "got a float"]),
        (format!("{v1}target = \"1,1,0\""), vec!["key 'target'", "an array of numbers"]),
        (format!("{v1}target = [1, \"x\", 0]"), vec!["key 'target'", "an array of numbers"]),
        (format!("{v1}pole_guard = \"on\""), vec!["key 'pole_guard'", "true or false"]),
        (format!("{v1}sweep = 3"), vec!["key 'sweep'", "a table"]),
        (format!("{v1}gamma = 0"), vec!["key 'gamma' = 0 is out of range", "(0, 1]"]),
        (format!("{v1}gamma = nan"), vec!["key 'gamma' = NaN is out of range"]),
        (format!("{v1}gamma = inf"), vec!["key 'gamma'", "out of range"]),
        (format!("{v1}steps = 5"), vec!["key 'steps' = 5 is out of range", "[10, 100000]"]),
        (format!("{v1}max_iter = -1"), vec!["key 'max_iter' = -1 is out of range"]),
        (format!("{v1}target = [1, 1e300, 0]"), vec!["key 'target'", "out of range"]),
        (format!("{v1}system = \"boat\""), vec!["key 'system'", "unknown system 'boat'"]),
        (format!("{v1}pinv = \"l3\""), vec!["key 'pinv'"]),
        (format!("{v1}algorithm = \"pinv,foo\""), vec!["key 'algorithm'"]),
        (format!("{v1}[sweep]\ngrid = \"1:2\""), vec!["key 'sweep.grid'"]),
        (format!("{v1}[sweep]\nshard = \"4/3\""), vec!["key 'sweep.shard'"]),
        (format!("{v1}system = \"ball\"\ntarget = [1, 1]"), vec!["--target", "needs 3"]),
        ("format_version = 2\ngamma = 0.1".into(), vec!["format_version' = 2", "reads format_version 1", "newer"]),
        ("format_version = \"1\"".into(), vec!["format_version", "reads format_version 1"]),
        ("gamma = 0.1".into(), vec!["key 'format_version' is missing"]),
        (format!("{v1}gamma = "), vec!["not a plan document", "line 2"]),
        ("".into(), vec!["format_version' is missing"]),
        ("{\"runs\": []}".into(), vec!["without a 'plan' key"]),
        ("{\"plan\": {\"format_version\": 1, \"gama\": 1}}".into(), vec!["unknown key 'gama'"]),
        ("RRF2 not really a recording".into(), vec!["recording"]),
    ];
    for (i, (text, needles)) in cases.iter().enumerate() {
        let file = d.join(format!("bad{i}.toml"));
        std::fs::write(&file, text).unwrap();
        for extra in
            [&["--save", "out.rrd"][..], &["--write-plan", "out.toml"][..], &["sweep", "--write-plan", "out.toml"]]
        {
            // A single-run check (the target's length against the system) is made when it runs.
            if needles[0] == "--target" && extra[0] != "--save" {
                continue;
            }
            let (sub, flags) = if extra[0] == "sweep" { (vec!["sweep"], &extra[1..]) } else { (vec![], extra) };
            let out = Command::cargo_bin("endoplan")
                .unwrap()
                .current_dir(d)
                .env("PATH", d)
                .args(&sub)
                .arg("--plan")
                .arg(&file)
                .args(flags)
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&out.stderr);
            let what = format!("{text:?} {extra:?}");
            assert_eq!(out.status.code(), Some(2), "{what}: {stderr}");
            assert_eq!(stderr.trim_end().lines().count(), 1, "{what}: {stderr}");
            for n in needles {
                assert!(stderr.contains(n), "{what}: should name {n:?}: {stderr}");
            }
            assert!(!stderr.contains("panicked"), "{what}: {stderr}");
            assert!(out.stdout.is_empty(), "{what}");
            assert!(!d.join("out.rrd").exists() && !d.join("out.toml").exists(), "{what}: nothing written");
        }
    }
    let missing =
        Command::cargo_bin("endoplan").unwrap().current_dir(d).args(["--plan", "nope.toml"]).output().unwrap();
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("--plan nope.toml: cannot read it"));
}

/// A flag that changes nothing in its command line gets a one-line note on stderr (and the run
/// goes on): κ without a guarded run, `--pinv`/`--dc` without the run word they choose for,
/// `--record-every` with nothing recorded. The note's claim is checked: the numbers are those of
/// the same command without the flag; where the flag acts, no note and other numbers.
#[test]
fn flags_that_change_nothing_say_so_and_change_nothing() {
    let lambda = |args: &[&str]| {
        let out = endoplan().args(["--json", "--max-iter", "5"]).args(args).output().expect("binary runs");
        assert_eq!(out.status.code(), Some(0), "{args:?}");
        let doc: Value = serde_json::from_slice(&out.stdout).expect("one JSON document");
        let lambdas: Vec<Value> = doc["runs"].as_array().expect("runs").iter().map(|r| r["lambda"].clone()).collect();
        (lambdas, String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let cases: [(&[&str], &[&str], &str); 4] = [
        (&["--algorithm", "pinv,dc"], &["--pole-kappa", "5"], "note: --pole-kappa 5 has no effect: no run is guarded"),
        (
            &["--algorithm", "dc"],
            &["--pinv", "euclidean"],
            "note: --pinv euclidean has no effect: no run of --algorithm is 'pinv'",
        ),
        (&["--algorithm", "pinv,dc-restricted"], &["--dc", "restricted"], "note: --dc restricted has no effect"),
        (
            &["--algorithm", "pinv"],
            &["--record-every", "3"],
            "note: --record-every 3 has no effect: nothing is recorded",
        ),
    ];
    for (base, flag, note) in cases {
        let (plain, quiet) = lambda(base);
        assert!(quiet.is_empty(), "{base:?}: {quiet}");
        let (with, said) = lambda(&[base, flag].concat());
        assert!(said.starts_with(note) && said.trim().lines().count() == 1, "{flag:?}: {said}");
        assert_eq!(with, plain, "{flag:?} is said to change nothing");
    }
    // Where they act: no note, and other numbers.
    for (base, flag) in [
        (&["--algorithm", "pinv+guard"][..], &["--pole-kappa", "5"][..]),
        (&["--algorithm", "pinv"], &["--pinv", "euclidean"]),
    ] {
        let (plain, _) = lambda(base);
        let (with, said) = lambda(&[base, flag].concat());
        assert!(said.is_empty(), "{flag:?}: {said}");
        assert_ne!(with, plain, "{flag:?} acts on {base:?}");
    }
}
