//! Benchmarks (`cargo bench`): one full solve of the paper's problem per inverse, and one
//! evaluation of the end-point map with its Jacobian at N = 1000, h = 2 — by the adjoint method
//! (what the planner uses) and by the forward-sensitivity reference side by side, plain and with
//! each inverse's extra integrals — and one planner iteration (evaluation and step J#e) both ways
//! for the pseudoinverse and the projected DC. After criterion's own report, a short table gives each median,
//! the cost per RK4 step (median / N) and the adjoint's speed-up over the forward method.

use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::Duration;

use criterion::Criterion;
use endoplan_core::config::Request;
use endoplan_core::method::basis::FourierBasis;
use endoplan_core::method::integration::forward::ForwardSensitivity;
use endoplan_core::method::integration::{Extras, Integrator};
use endoplan_core::method::inverse::{self, Damping, Weight};
use endoplan_core::method::planner::{self, Algorithm};
use endoplan_core::numerics::spd::SpdFactor;
use endoplan_core::RollingBall;
use nalgebra::DMatrix;

const STEPS: usize = 1000;

fn solves(c: &mut Criterion) {
    let config = match Request::default().validate_for(RollingBall::default()) {
        Ok(c) => c,
        Err(e) => panic!("the paper's problem must be valid: {e}"),
    };
    let ball = RollingBall::default();
    let mut g = c.benchmark_group("solve");
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(4));
    for (id, alg) in
        [("pinv_l2", Algorithm::Pinv), ("dc_projected", Algorithm::Dc), ("dc_restricted", Algorithm::DcRestricted)]
    {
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
    let config = match Request::default().validate_for(RollingBall::default()) {
        Ok(c) => c,
        Err(e) => panic!("the paper's problem must be valid: {e}"),
    };
    let ball = RollingBall::default();
    let basis = FourierBasis::new(2, 2, 2.0);
    let mut adjoint = Integrator::<5, 2, 3>::new(basis, STEPS);
    let mut forward = ForwardSensitivity::<5, 2, 3>::new(basis, STEPS);
    let mut g = c.benchmark_group("evaluate_N1000_h2");
    g.sample_size(50).warm_up_time(Duration::from_secs(2)).measurement_time(Duration::from_secs(3));
    let q0 = config.problem.q0;
    let lambda0 = &config.lambda0;
    for (id, extras) in EXTRAS {
        g.bench_function(format!("adjoint_{id}"), |b| {
            b.iter(|| {
                let r = adjoint.evaluate(&ball, &q0, black_box(lambda0), extras);
                black_box((r.is_ok(), adjoint.output[0]))
            })
        });
        if extras.barrier_gradient {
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

/// One planner iteration at N = 1000 without the path bookkeeping: the evaluation at λ and the
/// step J#(λ)e, by the adjoint (what the planner does) and with the forward reference's J
/// (pinv) or C·S_F (projected DC). The forward reference has no D, so its DC iteration borrows
/// the adjoint's D, computed once outside the timing: a lower bound on its cost.
fn iterations(c: &mut Criterion) {
    let config = match Request::default().validate_for(RollingBall::default()) {
        Ok(c) => c,
        Err(e) => panic!("the paper's problem must be valid: {e}"),
    };
    let ball = RollingBall::default();
    let basis = FourierBasis::new(2, 2, 2.0);
    let gram = match SpdFactor::new(&basis.gram(STEPS), "G0") {
        Ok(g) => g,
        Err(e) => panic!("G0 must factorise: {e}"),
    };
    let mut adjoint = Integrator::<5, 2, 3>::new(basis, STEPS);
    let mut forward = ForwardSensitivity::<5, 2, 3>::new(basis, STEPS);
    let (q0, lambda0, target) = (config.problem.q0, &config.lambda0, config.problem.target);
    let dc = Extras { mobility: true, ..Extras::default() };
    let (pinv, dc_alg) = (Algorithm::Pinv, Algorithm::Dc);
    if let Err(e) = adjoint.evaluate(&ball, &q0, lambda0, dc) {
        panic!("λ0 must evaluate: {e}");
    }
    let mobility = DMatrix::from_column_slice(3, 3, adjoint.mobility.as_slice());
    let error = |y: &nalgebra::SVector<f64, 3>| DMatrix::from_column_slice(3, 1, (y - target).as_slice());
    let mut g = c.benchmark_group("iteration_N1000_h2");
    g.sample_size(50).warm_up_time(Duration::from_secs(2)).measurement_time(Duration::from_secs(3));
    for (id, extras, alg) in [("pinv", Extras::default(), pinv), ("dc_projected", dc, dc_alg)] {
        g.bench_function(format!("adjoint_{id}"), |b| {
            b.iter(|| {
                let ok = adjoint.evaluate(&ball, &q0, black_box(lambda0), extras).is_ok();
                let step = planner::right_inverse(alg, &adjoint, &gram).map(|inv| inv.matrix * error(&adjoint.output));
                black_box((ok, step.map(|s| s[0]).ok()))
            })
        });
        g.bench_function(format!("forward_{id}"), |b| {
            b.iter(|| {
                let ok = forward.evaluate(&ball, &q0, black_box(lambda0), extras).is_ok();
                let inv = match alg {
                    Algorithm::Dc => {
                        inverse::projected_dc_inverse(&gram, &forward.jacobian_f, &mobility, Damping::None)
                    }
                    _ => inverse::weighted_right_inverse(&forward.jacobian, &Weight::Matrix(&gram), Damping::None),
                };
                let step = inv.map(|inv| inv.matrix * error(&forward.output));
                black_box((ok, step.map(|s| s[0]).ok()))
            })
        });
    }
    g.finish();
}

/// The evaluations measured: plain (J), the projected DC's (∫PᵀF⁻¹BᵀΛ and D; the forward
/// reference computes C·S_F but not D, so its figure is a lower bound), the restricted DC's (W_F)
/// and the pole guard's barrier gradient (adjoint only).
const EXTRAS: [(&str, Extras); 4] = [
    ("plain", Extras { mobility: false, control_metric: false, barrier_gradient: false }),
    ("dc_projected", Extras { mobility: true, control_metric: false, barrier_gradient: false }),
    ("dc_restricted", Extras { mobility: false, control_metric: true, barrier_gradient: false }),
    ("guard", Extras { mobility: false, control_metric: false, barrier_gradient: true }),
];

/// The median (ns) criterion stored for `group/id`, from target/criterion/…/new/estimates.json.
fn stored_median(group: &str, id: &str) -> Option<f64> {
    // Criterion writes under the workspace's target directory (CARGO_TARGET_DIR if set).
    let workspace_target = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target");
    let dir = std::env::var_os("CARGO_TARGET_DIR").map(std::path::PathBuf::from).unwrap_or(workspace_target);
    let text = std::fs::read_to_string(dir.join("criterion").join(group).join(id).join("new/estimates.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["median"]["point_estimate"].as_f64()
}

/// "  <label> <adjoint> ms  <per step> ns per RK4 step   forward <forward> ms  → adjoint <ratio>× faster".
fn print_pair(group: &str, id: &str, label: &str) {
    let adj = stored_median(group, &format!("adjoint_{id}"));
    let fwd = stored_median(group, &format!("forward_{id}"));
    if let Some(ns) = adj {
        print!("  {label:<32} {:>8.3} ms  {:>7.1} ns per RK4 step", ns / 1e6, ns / STEPS as f64);
        match fwd {
            Some(f) => println!("   forward {:>8.3} ms  → adjoint {:.2}× faster", f / 1e6, f / ns),
            None => println!(),
        }
    }
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    solves(&mut c);
    evaluations(&mut c);
    iterations(&mut c);
    c.final_summary();
    println!("\nmedians:");
    for id in ["pinv_l2", "dc_projected", "dc_restricted"] {
        if let Some(ns) = stored_median("solve", id) {
            println!("  solve/{id:<28} {:>10.3} ms", ns / 1e6);
        }
    }
    for (id, _) in EXTRAS {
        print_pair("evaluate_N1000_h2", id, &format!("evaluate/adjoint_{id}"));
    }
    for id in ["pinv", "dc_projected"] {
        print_pair("iteration_N1000_h2", id, &format!("iteration/adjoint_{id}"));
    }
}
