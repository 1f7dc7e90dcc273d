//! The resolution verdict (`--check-resolution`): a run is solved a second time at a tighter
//! θ-step ([`tighter`]) and the two outcome classes ([`OutcomeClass`]: the status, the stop's
//! kind and the final path's crossing labels) are compared. The same class says the outcome
//! belongs to the algorithm, i.e. to the flow dλ/dθ = −γJ#e of (3.4) ("resolved"); another class
//! says it belongs to the step size.
//!
//! The tighter setting was chosen by measurement (docs/theta-flow.md, "The resolution verdict"):
//! for the fixed step the flow itself at [`FIXED_CHECK_RTOL`] (γ/10 costs 10× the iterations
//! and is still not the flow where the fixed step's path crosses the pole), for `adaptive:RTOL`
//! the flow at RTOL / [`ADAPTIVE_CHECK_FACTOR`] (no tighter than [`RTOL_RANGE`]'s floor).

use std::ops::ControlFlow;

use nalgebra::DVector;

use crate::method::algorithm::RunSpec;
use crate::method::planner::{self, IterationRecord};
pub use crate::method::run::{OutcomeClass, Resolution};
use crate::method::run::{Problem, Run, Settings};
use crate::method::theta_step::{ThetaStep, RTOL_RANGE};
use crate::model::SpeedHooks;

/// RTOL of the flow a fixed-step run is checked against.
pub const FIXED_CHECK_RTOL: f64 = 1e-4;
/// An adaptive run at RTOL is checked against the flow at RTOL / this.
pub const ADAPTIVE_CHECK_FACTOR: f64 = 100.0;

/// The tighter θ-step a run of `step` is checked against: the flow at [`FIXED_CHECK_RTOL`] for
/// the fixed step, at RTOL / [`ADAPTIVE_CHECK_FACTOR`] for an adaptive one (the pair RTOL picks,
/// [`ThetaStep::adaptive`]; RTOL no lower than the range's floor).
pub fn tighter(step: ThetaStep) -> ThetaStep {
    match step {
        ThetaStep::Fixed => ThetaStep::adaptive(FIXED_CHECK_RTOL),
        ThetaStep::Adaptive { rtol, .. } => ThetaStep::adaptive((rtol / ADAPTIVE_CHECK_FACTOR).max(RTOL_RANGE.0)),
    }
}

/// Solves `first`'s run again with `settings` at the [`tighter`] θ-step, calling `observer` per
/// iteration (it may stop the solve: then None), and compares the classes.
pub fn check<S, F, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    problem: &Problem<N, R>,
    settings: &Settings,
    first: &Run<N, M, R>,
    lambda0: &DVector<f64>,
    mut observer: F,
) -> Option<Resolution>
where
    S: SpeedHooks<N, M, R> + ?Sized,
    F: FnMut(&IterationRecord<'_, N, M, R>) -> ControlFlow<()>,
{
    let setting = tighter(settings.theta_step);
    let tight = Settings { theta_step: setting, ..*settings };
    let spec: RunSpec = first.spec.clone();
    let mut stopped = false;
    let second = planner::solve(sys, problem, &tight, spec, lambda0, |rec| {
        let flow = observer(rec);
        stopped |= flow.is_break();
        flow
    });
    if stopped {
        return None;
    }
    let class = OutcomeClass::of(&second);
    Some(Resolution {
        setting,
        resolved: class == OutcomeClass::of(first),
        class,
        theta_star: second.theta_star(),
        k_evaluations: second.theta.k_evaluations,
        iterations: second.iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::algorithm::Algorithm;
    use crate::systems::ball::RollingBall;
    use nalgebra::SVector;

    #[test]
    fn the_tighter_step_is_the_flow_at_a_smaller_rtol() {
        assert_eq!(tighter(ThetaStep::Fixed), ThetaStep::adaptive(FIXED_CHECK_RTOL));
        let rtol = |s: ThetaStep| s.rtol().unwrap();
        for r in [1.0, 1e-2, 1e-5] {
            let t = tighter(ThetaStep::adaptive(r));
            assert!((rtol(t) - r / ADAPTIVE_CHECK_FACTOR).abs() <= 1e-15 * r, "{r}: {t:?}");
            assert_eq!(t, ThetaStep::adaptive(rtol(t)), "the pair RTOL picks");
        }
        assert_eq!(rtol(tighter(ThetaStep::adaptive(RTOL_RANGE.0))), RTOL_RANGE.0, "never below the range");
    }

    #[test]
    fn the_check_is_an_independent_solve_at_the_tighter_step() {
        let sys = RollingBall::default();
        let problem = Problem {
            q0: SVector::from([0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_4, 0.0]),
            target: SVector::from([0.4, 0.3, 0.0]),
            horizon: 2.0,
            harmonics: 2,
            steps: 200,
        };
        let settings = Settings { gamma: 0.2, ..Settings::default() };
        let mut lambda0 = DVector::zeros(10);
        lambda0[0] = 1.0;
        let go = |_: &IterationRecord<'_, 5, 2, 3>| ControlFlow::Continue(());
        let first = planner::solve(&sys, &problem, &settings, Algorithm::Pinv, &lambda0, go);
        let r = check(&sys, &problem, &settings, &first, &lambda0, go).expect("not stopped");
        let tight = Settings { theta_step: r.setting, ..settings };
        let second = planner::solve(&sys, &problem, &tight, Algorithm::Pinv, &lambda0, go);
        assert_eq!(r.class, OutcomeClass::of(&second));
        assert_eq!((r.k_evaluations, r.iterations), (second.theta.k_evaluations, second.iterations));
        assert_eq!(r.resolved, OutcomeClass::of(&first) == OutcomeClass::of(&second));
        // An observer that stops the second solve leaves the run without a verdict.
        let stop = |_: &IterationRecord<'_, 5, 2, 3>| ControlFlow::Break(());
        assert!(check(&sys, &problem, &settings, &first, &lambda0, stop).is_none());
    }
}
