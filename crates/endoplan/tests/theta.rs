//! The θ-stepping's keys in the single run's JSON document, checked against each other: the
//! counts of an adaptive run add up (accepted, rejected, K and J evaluations), Δθ sums to the θ
//! reached, and every step respects the cap γΔθ ≤ 1.

use std::process::Command;

use assert_cmd::cargo::CommandCargoExt;

#[test]
fn the_json_of_an_adaptive_run_counts_its_steps_and_evaluations() {
    let out = Command::cargo_bin("endoplan")
        .expect("binary built")
        .args(["--no-record", "--json", "--algorithm", "pinv+guard", "--theta-step", "adaptive:1e-2", "--tol", "1e-8"])
        .output()
        .expect("binary runs");
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let r = &doc["runs"][0];
    let n = |k: &str| r[k].as_u64().unwrap_or_else(|| panic!("{k}: {}", r[k]));
    assert_eq!(
        (r["theta_step"].as_str(), r["pair"].as_str(), r["rtol"].as_f64()),
        (Some("adaptive"), Some("heun-euler"), Some(1e-2))
    );
    assert_eq!(n("accepted_steps"), n("iterations"));
    assert_eq!(n("error_rejections") + n("crossing_rejections") + n("undefined_rejections"), n("rejected_steps"));
    // Heun–Euler: one evaluation per attempt, λ0's, and a forward pass only for a crossing.
    assert_eq!(n("k_evaluations"), 1 + n("accepted_steps") + n("rejected_steps"));
    assert_eq!(n("j_evaluations"), n("k_evaluations") - n("crossing_rejections"));
    let dtheta: Vec<f64> = r["delta_theta"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(dtheta.len() as u64, n("accepted_steps"));
    assert!((dtheta.iter().sum::<f64>() - r["theta_reached"].as_f64().unwrap()).abs() < 1e-9);
    let smallest = dtheta.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(r["smallest_delta_theta"].as_f64(), Some(smallest));
    assert!(dtheta.iter().all(|d| 0.02 * d <= 1.0 + 1e-12), "γΔθ ≤ 1");
}

/// A bad `--theta-step`, for the single run and the sweep alike: exit 2, one line on stderr that
/// names the flag or the accepted form, nothing on stdout.
#[test]
fn bad_theta_steps_get_one_line_and_exit_2() {
    for bad in ["adaptive:-1", "adaptive:0", "adaptive:2", "adaptive:nan", "adaptive:", "newton", "adaptive-rk4"] {
        for sweep in [false, true] {
            let mut c = Command::cargo_bin("endoplan").expect("binary built");
            if sweep {
                c.args(["sweep", "--random", "2"]);
            } else {
                c.arg("--no-record");
            }
            let out = c.args(["--theta-step", bad]).output().expect("binary runs");
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{bad} (sweep {sweep}): {stderr}");
            assert_eq!(stderr.trim().lines().count(), 1, "{bad} (sweep {sweep}): {stderr}");
            assert!(stderr.contains("--theta-step") && stderr.contains("adaptive:RTOL"), "{bad}: {stderr}");
            assert!(out.stdout.is_empty(), "{bad} (sweep {sweep})");
        }
    }
}

/// `adaptive` at its default RTOL is Bogacki–Shampine with Newton's tail: once the controller
/// proposes the full step γΔθ = 1 it goes on with Heun–Euler, whose full step is Newton's, so it
/// reaches ‖e‖ ≤ 1e-8 in fewer evaluations than Bogacki–Shampine alone at the same RTOL, with
/// the same steps until then, and its last steps are full ones at one evaluation each.
#[test]
fn the_default_adaptive_step_ends_with_newtons_full_steps() {
    let run = |step: &str| {
        let out = Command::cargo_bin("endoplan")
            .expect("binary built")
            .args(["--no-record", "--json", "--algorithm", "pinv", "--tol", "1e-8", "--theta-step", step])
            .output()
            .expect("binary runs");
        let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        doc["runs"][0].clone()
    };
    let (tail, bs3) = (run("adaptive"), run("adaptive-bs3:0.005"));
    assert_eq!((tail["pair"].as_str(), tail["rtol"].as_f64()), (Some("bogacki-shampine-newton"), Some(5e-3)));
    assert_eq!((tail["status"].as_str(), bs3["status"].as_str()), (Some("converged"), Some("converged")));
    let k = |r: &serde_json::Value| r["k_evaluations"].as_u64().unwrap();
    assert!(k(&tail) < k(&bs3), "with Newton's tail K = {}, Bogacki–Shampine alone {}", k(&tail), k(&bs3));
    let steps = |r: &serde_json::Value| -> Vec<f64> {
        r["delta_theta"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()
    };
    let (a, b) = (steps(&tail), steps(&bs3));
    let first_full = a.iter().position(|&d| 0.02 * d >= 1.0 - 1e-12).expect("a full step");
    assert!(first_full > 0 && a[..first_full] == b[..first_full], "the same steps before the tail");
    assert!(0.02 * a.last().unwrap() >= 1.0 - 1e-12, "the last step is Newton's: {a:?}");
}
