//! Benchmarks (`cargo bench`): one full solve of the paper's problem per inverse, and one
//! evaluation of the end-point map with its Jacobian at N = 1000, h = 2 — by the adjoint method
//! (what the planner uses) and by the forward-sensitivity reference side by side, plain and with
//! each inverse's extra integrals. After criterion's own report, a short table gives each median,
//! the cost per RK4 step (median / N) and the adjoint's speed-up over the forward method.

use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::Duration;

use criterion::Criterion;
use endoplan::ball::RollingBall;
use endoplan::config::Request;
use endoplan::integration::forward::ForwardSensitivity;
use endoplan::integration::{Extras, Integrator};
use endoplan::planner::{self, Algorithm, DcVariant, PinvVariant};

const STEPS: usize = 1000;

fn solves(c: &mut Criterion) {
    let config = match Request::default().validate_for(endoplan::RollingBall::default()) {
        Ok(c) => c,
        Err(e) => panic!("the paper's problem must be valid: {e}"),
    };
    let ball = RollingBall::default();
    let mut g = c.benchmark_group("solve");
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(4));
    for (id, alg) in [
        ("pinv_l2", Algorithm::Pinv(PinvVariant::L2)),
        ("dc_projected", Algorithm::Dc(DcVariant::Projected)),
        ("dc_restricted", Algorithm::Dc(DcVariant::Restricted)),
    ] {
        g.bench_function(id, |b| {
            b.iter(|| {
                let run = planner::solve(&ball, &config.problem, &config.settings, alg, &config.lambda0, |_| {
                    ControlFlow::Continue(())
                });
                black_box(run.iterations)
            })
        });
    }
    g.finish();
}

fn evaluations(c: &mut Criterion) {
    let config = match Request::default().validate_for(endoplan::RollingBall::default()) {
        Ok(c) => c,
        Err(e) => panic!("the paper's problem must be valid: {e}"),
    };
    let ball = RollingBall::default();
    let basis = endoplan::basis::FourierBasis::new(2, 2, 2.0);
    let mut adjoint = Integrator::<5, 2, 3>::new(basis, STEPS);
    let mut forward = ForwardSensitivity::<5, 2, 3>::new(basis, STEPS);
    let mut g = c.benchmark_group("evaluate_N1000_h2");
    g.sample_size(50).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    let q0 = config.problem.q0;
    let lambda0 = &config.lambda0;
    for (id, extras) in EXTRAS {
        g.bench_function(format!("adjoint_{id}"), |b| {
            b.iter(|| {
                let r = adjoint.evaluate(&ball, &q0, black_box(lambda0), extras);
                black_box((r.is_ok(), adjoint.output[0]))
            })
        });
        if extras.barrier {
            continue; // the forward reference has no barrier gradient
        }
        g.bench_function(format!("forward_{id}"), |b| {
            b.iter(|| {
                let r = forward.evaluate(&ball, &q0, black_box(lambda0), extras);
                black_box((r.is_ok(), forward.output[0]))
            })
        });
    }
    g.finish();
}

/// The evaluations measured: plain (J), the projected DC's (∫PᵀF⁻¹BᵀΛ and D; the forward
/// reference computes C·S_F but not D, so its figure is a lower bound), the restricted DC's (W_F)
/// and the pole guard's barrier gradient (adjoint only).
const EXTRAS: [(&str, Extras); 4] = [
    ("plain", Extras { dc_projected: false, dc_restricted: false, barrier: false }),
    ("dc_projected", Extras { dc_projected: true, dc_restricted: false, barrier: false }),
    ("dc_restricted", Extras { dc_projected: false, dc_restricted: true, barrier: false }),
    ("guard", Extras { dc_projected: false, dc_restricted: false, barrier: true }),
];

/// The median (ns) criterion stored for `group/id`, from target/criterion/…/new/estimates.json.
fn stored_median(group: &str, id: &str) -> Option<f64> {
    let dir = std::env::var_os("CARGO_TARGET_DIR").map(std::path::PathBuf::from).unwrap_or_else(|| "target".into());
    let text = std::fs::read_to_string(dir.join("criterion").join(group).join(id).join("new/estimates.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["median"]["point_estimate"].as_f64()
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    solves(&mut c);
    evaluations(&mut c);
    c.final_summary();
    println!("\nmedians:");
    for id in ["pinv_l2", "dc_projected", "dc_restricted"] {
        if let Some(ns) = stored_median("solve", id) {
            println!("  solve/{id:<28} {:>10.3} ms", ns / 1e6);
        }
    }
    for (id, _) in EXTRAS {
        let adj = stored_median("evaluate_N1000_h2", &format!("adjoint_{id}"));
        let fwd = stored_median("evaluate_N1000_h2", &format!("forward_{id}"));
        if let Some(ns) = adj {
            print!("  evaluate/adjoint_{id:<14} {:>8.3} ms  {:>7.1} ns per RK4 step", ns / 1e6, ns / STEPS as f64);
            match fwd {
                Some(f) => println!("   forward {:>8.3} ms  → adjoint {:.2}× faster", f / 1e6, f / ns),
                None => println!(),
            }
        }
    }
}
