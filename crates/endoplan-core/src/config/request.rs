//! A planning request ([`Request`], what a user asks for, typed), checked against a system into
//! the validated configuration of a session ([`Config`]).

use nalgebra::{DVector, SVector};

use crate::config::damping::check_damping;
use crate::config::defaults::Defaults;
use crate::config::error::ConfigError;
use crate::config::params::id::ParamId;
use crate::config::params::value::{ParamType, Value};
use crate::config::ranges::{check_coordinates, check_list, check_range};
use crate::config::runs::RunList;
use crate::method::algorithm::{DcVariant, PinvVariant, RunSpec};
use crate::method::basis::FourierBasis;
use crate::method::inverse::Damping;
use crate::method::planner::{Problem, Settings};
use crate::method::theta_step::{ThetaStep, RTOL_RANGE};
use crate::model::ControlSystem;
use crate::systems::SystemKey;

/// What a user asks for, before validation (the CLI fills it).
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The runs, as `--algorithm` lists them ("pinv,dc", "pinv,dc,dc+guard", "both").
    pub algorithm: RunList,
    /// `--pole-guard on`: guard every run.
    pub pole_guard: bool,
    /// `--pole-kappa`: the barrier's gain κ.
    pub pole_kappa: f64,
    /// `--damping none|adaptive|MU`.
    pub damping: Damping,
    /// Pseudoinverse metric.
    pub pinv: PinvVariant,
    /// DC variant.
    pub dc: DcVariant,
    /// The system (`--system`).
    pub system: SystemKey,
    /// y_d (default: the system's).
    pub target: Option<Vec<f64>>,
    /// q0 (default: the system's).
    pub q0: Option<Vec<f64>>,
    /// T (default: the system's).
    pub horizon: Option<f64>,
    /// h.
    pub harmonics: usize,
    /// N.
    pub steps: usize,
    /// γ.
    pub gamma: f64,
    /// Tolerance.
    pub tol: f64,
    /// Iteration cap.
    pub max_iter: usize,
    /// λ0, or the paper's (1, 0, …, 0).
    pub lambda0: Option<Vec<f64>>,
    /// `--theta-step fixed|adaptive[:RTOL]`.
    pub theta_step: ThetaStep,
    /// `--check-resolution`: solve every run a second time at a tighter θ-step and compare.
    pub check_resolution: bool,
}

impl Default for Request {
    /// The paper's problem (Section 4): the ball with its defaults.
    fn default() -> Self {
        Self {
            algorithm: Defaults::runs(),
            pole_guard: Defaults::POLE_GUARD,
            pole_kappa: Defaults::POLE_KAPPA,
            damping: Defaults::DAMPING,
            pinv: Defaults::PINV,
            dc: Defaults::DC,
            system: Defaults::SYSTEM,
            target: None,
            q0: None,
            horizon: None,
            harmonics: Defaults::HARMONICS,
            steps: Defaults::STEPS,
            gamma: Defaults::GAMMA,
            tol: Defaults::TOL,
            max_iter: Defaults::MAX_ITER,
            lambda0: None,
            theta_step: Defaults::THETA_STEP,
            check_resolution: Defaults::CHECK_RESOLUTION,
        }
    }
}

/// A validated request for system `S` (n = `N` states, m = `M` controls, r = `R` outputs).
#[derive(Debug, Clone, PartialEq)]
pub struct Config<S, const N: usize, const M: usize, const R: usize> {
    /// The system solved, drawn and measured.
    pub system: S,
    /// The problem.
    pub problem: Problem<N, R>,
    /// γ, tolerance, cap.
    pub settings: Settings,
    /// The runs, in order.
    pub runs: Vec<RunSpec>,
    /// λ0.
    pub lambda0: DVector<f64>,
    /// Whether every run is solved a second time at a tighter θ-step
    /// ([`crate::method::resolution`]).
    pub check_resolution: bool,
}

impl Request {
    /// Checks every value against `system` (the lengths of q0 and y_d, with its defaults for
    /// what is not given) and builds the configuration.
    pub fn validate_for<S, const N: usize, const M: usize, const R: usize>(
        &self,
        system: S,
    ) -> Result<Config<S, N, M, R>, ConfigError>
    where
        S: ControlSystem<N, M, R>,
    {
        let info = system.info();
        let target = self.target.clone().unwrap_or(info.target);
        let q0 = self.q0.clone().unwrap_or(info.q0);
        let horizon = self.horizon.unwrap_or(info.horizon);
        use ParamId as P;
        check_coordinates(P::Target, &target, info.key, info.output)?;
        check_coordinates(P::Q0, &q0, info.key, info.state)?;
        P::Horizon.check_number(horizon)?;
        P::Harmonics.check_count(self.harmonics)?;
        P::Steps.check_count(self.steps)?;
        P::Gamma.check_number(self.gamma)?;
        P::Tol.check_number(self.tol)?;
        P::MaxIter.check_count(self.max_iter)?;
        let basis = FourierBasis::new(M, self.harmonics, horizon);
        let lambda0 = match &self.lambda0 {
            Some(l) => {
                check_list(P::Lambda0, l, basis.len())?;
                DVector::from_column_slice(l)
            }
            None => basis.paper_lambda0(),
        };
        let runs = self.algorithm.resolve(self.pinv, self.dc, self.pole_guard)?;
        P::PoleKappa.check_number(self.pole_kappa)?;
        check_damping(self.damping)?;
        if let Some(rtol) = self.theta_step.rtol() {
            check_range(P::ThetaStep, rtol, RTOL_RANGE.0, RTOL_RANGE.1, false)?;
        }
        let damping = self.damping;
        Ok(Config {
            system,
            problem: Problem {
                q0: SVector::from_column_slice(&q0),
                target: SVector::from_column_slice(&target),
                horizon,
                harmonics: self.harmonics,
                steps: self.steps,
            },
            settings: Settings {
                gamma: self.gamma,
                tol: self.tol,
                max_iter: self.max_iter,
                damping,
                pole_kappa: self.pole_kappa,
                theta_step: self.theta_step,
            },
            runs,
            lambda0,
            check_resolution: self.check_resolution,
        })
    }
}

impl Request {
    /// The parameters whose values change nothing in this request: κ when no run is guarded,
    /// `pinv` and `dc` (the variants) when no run word is that family's own name. A front end
    /// may say so of the ones a user set.
    pub fn inert(&self) -> Vec<ParamId> {
        let mut inert = Vec::new();
        if !self.algorithm.any_guarded(self.pole_guard) {
            inert.push(ParamId::PoleKappa);
        }
        for (id, family) in [(ParamId::Pinv, "pinv"), (ParamId::Dc, "dc")] {
            if !self.algorithm.names_family(family) {
                inert.push(id);
            }
        }
        inert
    }

    /// The value of parameter `id` (`None` for a parameter a single plan does not hold: the
    /// sweep's).
    pub fn get(&self, id: ParamId) -> Option<Value> {
        use ParamId as P;
        Some(match id {
            P::System => self.system.to_value(),
            P::Algorithm => self.algorithm.to_value(),
            P::PoleGuard => self.pole_guard.to_value(),
            P::PoleKappa => self.pole_kappa.to_value(),
            P::Damping => self.damping.to_value(),
            P::Target => self.target.to_value(),
            P::Q0 => self.q0.to_value(),
            P::Horizon => self.horizon.to_value(),
            P::Harmonics => self.harmonics.to_value(),
            P::Steps => self.steps.to_value(),
            P::Gamma => self.gamma.to_value(),
            P::Tol => self.tol.to_value(),
            P::MaxIter => self.max_iter.to_value(),
            P::Pinv => self.pinv.to_value(),
            P::Dc => self.dc.to_value(),
            P::Lambda0 => self.lambda0.to_value(),
            P::ThetaStep => self.theta_step.to_value(),
            P::CheckResolution => self.check_resolution.to_value(),
            P::Grid | P::Random | P::Seed | P::Box | P::Horizons | P::Threads | P::Shard => return None,
        })
    }

    /// Sets parameter `id` to `value`: a value of the right shape, a word or form its type reads
    /// (ranges are checked by [`Request::validate_for`], against the system).
    pub fn set(&mut self, id: ParamId, value: Value) -> Result<(), ConfigError> {
        fn put<T: ParamType>(field: &mut T, id: ParamId, value: &Value) -> Result<(), ConfigError> {
            *field = T::from_value(value).map_err(|m| m.error(id, value))?;
            Ok(())
        }
        use ParamId as P;
        let v = &value;
        match id {
            P::System => put(&mut self.system, id, v),
            P::Algorithm => put(&mut self.algorithm, id, v),
            P::PoleGuard => put(&mut self.pole_guard, id, v),
            P::PoleKappa => put(&mut self.pole_kappa, id, v),
            P::Damping => put(&mut self.damping, id, v),
            P::Target => put(&mut self.target, id, v),
            P::Q0 => put(&mut self.q0, id, v),
            P::Horizon => put(&mut self.horizon, id, v),
            P::Harmonics => put(&mut self.harmonics, id, v),
            P::Steps => put(&mut self.steps, id, v),
            P::Gamma => put(&mut self.gamma, id, v),
            P::Tol => put(&mut self.tol, id, v),
            P::MaxIter => put(&mut self.max_iter, id, v),
            P::Pinv => put(&mut self.pinv, id, v),
            P::Dc => put(&mut self.dc, id, v),
            P::Lambda0 => put(&mut self.lambda0, id, v),
            P::ThetaStep => put(&mut self.theta_step, id, v),
            P::CheckResolution => put(&mut self.check_resolution, id, v),
            P::Grid | P::Random | P::Seed | P::Box | P::Horizons | P::Threads | P::Shard => {
                Err(ConfigError::NotHeld { flag: id, holder: "a single plan" })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::systems::ball::RollingBall;

    #[test]
    fn defaults_are_the_papers_problem_and_valid() {
        let c = Request::default().validate_for(RollingBall::default()).unwrap();
        assert_eq!(c.lambda0.len(), 10);
        assert_eq!(c.lambda0[0], 1.0);
        assert_eq!(c.lambda0.iter().filter(|&&v| v != 0.0).count(), 1);
        assert_eq!(c.runs.len(), 2);
        assert_eq!((c.runs[0].name.as_str(), c.runs[1].name.as_str()), ("pinv", "dc"));
    }

    #[test]
    fn bad_values_name_the_flag_and_range() {
        let bad = |f: fn(&mut Request)| {
            let mut r = Request::default();
            f(&mut r);
            r.validate_for(RollingBall::default()).unwrap_err().to_string()
        };
        assert!(bad(|r| r.gamma = f64::NAN).contains("--gamma"));
        assert!(bad(|r| r.gamma = 0.0).contains("(0, 1]"));
        assert!(bad(|r| r.horizon = Some(-1.0)).contains("--horizon"));
        assert!(bad(|r| r.steps = 1).contains("[10, 100000]"));
        assert!(bad(|r| r.target = Some(vec![1.0, 1.0]))
            .contains("needs 3 comma-separated numbers for --system ball: (x, y, ψ)"));
        assert!(bad(|r| r.q0 = Some(vec![0.0, 0.0, f64::INFINITY, 0.0, 0.0])).contains("--q0"));
        assert!(bad(|r| r.lambda0 = Some(vec![1.0; 13])).contains("needs 10"));
    }
}
