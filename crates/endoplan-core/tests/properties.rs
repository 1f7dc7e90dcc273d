//! Property tests over random λ, targets, horizons, harmonics and step counts within the
//! documented ranges: the planner never panics, every step it takes is finite or reported as a
//! failure, every weighted right inverse that is returned satisfies J·J# = I, and crossing
//! detection finds every sign change of sin q4 on the sampled path.

use std::ops::ControlFlow;

use endoplan_core::method::basis::FourierBasis;
use endoplan_core::method::integration::{Extras, Integrator};
use endoplan_core::method::planner::{self, Algorithm, Problem, Settings, Status};
use endoplan_core::method::theta_step::ThetaStep;
use endoplan_core::numerics::spd::SpdFactor;
use endoplan_core::watch;
use endoplan_core::RollingBall;
use nalgebra::{DMatrix, DVector, SVector};
use proptest::prelude::*;

const ALGORITHMS: [Algorithm; 4] = [Algorithm::Pinv, Algorithm::PinvEuclidean, Algorithm::Dc, Algorithm::DcRestricted];

#[derive(Debug, Clone)]
struct Case {
    q0: [f64; 5],
    target: [f64; 3],
    horizon: f64,
    harmonics: usize,
    steps: usize,
    lambda: Vec<f64>,
    algorithm: usize,
}

fn case() -> impl Strategy<Value = Case> {
    (0usize..=3, 10usize..=300, 0.2f64..6.0, 0usize..4).prop_flat_map(|(h, steps, horizon, algorithm)| {
        let s = 2 * (2 * h + 1);
        (
            prop::array::uniform5(-3.0f64..3.0),
            prop::array::uniform3(-3.0f64..3.0),
            prop::collection::vec(-4.0f64..4.0, s),
        )
            .prop_map(move |(q0, target, lambda)| Case {
                q0,
                target,
                horizon,
                harmonics: h,
                steps,
                lambda,
                algorithm,
            })
    })
}

fn problem(c: &Case) -> Problem<5, 3> {
    Problem {
        q0: SVector::from_column_slice(&c.q0),
        target: SVector::from_column_slice(&c.target),
        horizon: c.horizon,
        harmonics: c.harmonics,
        steps: c.steps,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn planner_steps_are_finite_or_reported(c in case(), gamma in 0.01f64..1.0, adaptive in prop::option::of(-6.0f64..-1.0)) {
        let alg = ALGORITHMS[c.algorithm];
        let theta_step = adaptive.map_or(ThetaStep::Fixed, |r| ThetaStep::adaptive(10f64.powf(r)));
        let settings = Settings { gamma, tol: 1e-4, max_iter: 6, theta_step, ..Settings::default() };
        let lambda0 = DVector::from_vec(c.lambda.clone());
        let mut seen = 0;
        let run = planner::solve(&RollingBall::default(), &problem(&c), &settings, alg, &lambda0, |rec| {
            seen += 1;
            assert!(rec.error_norm.is_finite(), "error at iteration {}", rec.index);
            assert!(rec.lambda.iter().all(|v| v.is_finite()));
            if let Some(step) = rec.step_norm {
                assert!(step.is_finite());
            }
            ControlFlow::Continue(())
        });
        prop_assert!(run.lambda.iter().all(|v| v.is_finite()));
        match run.status {
            Status::Failed => prop_assert!(run.reason.as_ref().is_some_and(|r| r.to_string().contains("iteration"))),
            Status::NotConverged => prop_assert_eq!(run.iterations, settings.max_iter),
            Status::Converged => prop_assert!(run.error_norm < settings.tol),
        }
        // One record per evaluated state: the updates plus the state that ended the run, unless
        // the run failed before evaluating it.
        prop_assert!(seen == run.iterations + 1 || (run.status == Status::Failed && seen == run.iterations));
    }

    #[test]
    fn returned_right_inverses_are_right_inverses(c in case()) {
        let basis = FourierBasis::new(2, c.harmonics, c.horizon);
        let mut it = Integrator::<5, 2, 3>::new(basis, c.steps);
        let lambda = DVector::from_vec(c.lambda.clone());
        let ok = it.evaluate(&RollingBall::default(), &problem(&c).q0, &lambda, Extras { control_metric: true, ..Extras::default() });
        prop_assume!(ok.is_ok());
        let gram = SpdFactor::new(&basis.gram(c.steps), "G0").unwrap();
        for alg in Algorithm::ALL.into_iter().filter(|a| a.inverse().is_right_inverse()) {
            if let Ok(inv) = planner::right_inverse(alg, &it, &gram) {
                let err = (&it.jacobian * &inv.matrix - DMatrix::<f64>::identity(3, 3)).abs().max();
                let cond = inv.condition.unwrap_or(1.0);
                prop_assert!(err <= 1e-9 + 1e-13 * cond, "{alg:?}: ‖J J# − I‖ = {err:e}, cond {cond:e}");
            }
        }
    }

    #[test]
    fn every_sign_change_of_sin_q4_is_found(c in case()) {
        let basis = FourierBasis::new(2, c.harmonics, c.horizon);
        let mut it = Integrator::<5, 2, 3>::new(basis, c.steps);
        let lambda = DVector::from_vec(c.lambda.clone());
        let ball = RollingBall::default();
        prop_assume!(it.evaluate(&ball, &problem(&c).q0, &lambda, Extras::default()).is_ok());
        let samples = watch::path_samples(&ball, it.dt(), &it.trajectory, &it.controls).unwrap();
        let found = watch::find_crossings(&samples);
        let s: Vec<f64> = it.trajectory.iter().map(|q| q[3].sin()).collect();
        let mut expected = Vec::new();
        for j in 0..s.len() {
            let starts_zero = s[j] == 0.0 && (j == 0 || s[j - 1] != 0.0);
            if starts_zero {
                expected.push((j, j));
            } else if j > 0 && s[j - 1] * s[j] < 0.0 {
                expected.push((j - 1, j));
            }
        }
        prop_assert_eq!(found.len(), expected.len());
        for (cr, (a, b)) in found.iter().zip(&expected) {
            prop_assert!(cr.t >= it.time(*a) - 1e-12 && cr.t <= it.time(*b) + 1e-12, "t* {} outside [{}, {}]", cr.t, it.time(*a), it.time(*b));
        }
    }
}

/// A pole-free start: q4 of q0 well inside (0, π), small controls.
fn guarded_case() -> impl Strategy<Value = (Case, f64)> {
    (0usize..4, 100usize..=300, 0.5f64..4.0, 0.3f64..2.8, 0.1f64..1.0).prop_flat_map(
        |(algorithm, steps, horizon, q4, gamma)| {
            (prop::array::uniform3(-1.5f64..1.5), prop::collection::vec(-0.3f64..0.3, 10)).prop_map(
                move |(target, mut lambda)| {
                    lambda[0] += 1.0;
                    let case =
                        Case { q0: [0.0, 0.0, 0.0, q4, 0.0], target, horizon, harmonics: 2, steps, lambda, algorithm };
                    (case, gamma)
                },
            )
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// With the pole guard, once an iterate's path is pole-free no accepted iterate crosses a
    /// pole, whatever the inverse, target, horizon, grid and step, with the fixed step or the
    /// adaptive flow (at RTOL from 1e-4 to 0.1).
    #[test]
    fn the_pole_guard_never_accepts_a_crossing((c, gamma) in guarded_case(), adaptive in prop::option::of(-4.0f64..-1.0)) {
        let spec = planner::RunSpec { name: "guarded".into(), algorithm: ALGORITHMS[c.algorithm], pole_guard: true };
        let theta_step = adaptive.map_or(ThetaStep::Fixed, |r| ThetaStep::adaptive(10f64.powf(r)));
        let settings = Settings { gamma, tol: 1e-6, max_iter: 15, theta_step, ..Settings::default() };
        let lambda0 = DVector::from_vec(c.lambda.clone());
        let mut free_from = None;
        let mut violations = Vec::new();
        let run = planner::solve(&RollingBall::default(), &problem(&c), &settings, spec, &lambda0, |rec| {
            match (free_from, rec.crossings.is_empty()) {
                (None, true) => free_from = Some(rec.index),
                (Some(_), false) => violations.push(rec.index),
                _ => {}
            }
            ControlFlow::Continue(())
        });
        prop_assert!(violations.is_empty(), "iterates {violations:?} cross after a pole-free one ({:?})", run.reason);
        if free_from == Some(0) {
            prop_assert_eq!(run.iterates_crossing, 0);
        }
    }
}
