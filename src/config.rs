//! A validated planning request: the problem, the algorithm's settings, which inverses to run,
//! and λ0. Every value a user can set is checked here, with the accepted range in the error.

use nalgebra::{DVector, SVector};
use thiserror::Error;

use crate::ball;
use crate::basis::FourierBasis;
use crate::planner::{Algorithm, DcVariant, PinvVariant, Problem, Settings};

/// Accepted range of the horizon T.
pub const HORIZON_RANGE: (f64, f64) = (1e-3, 1e3);
/// Accepted range of the harmonics h.
pub const HARMONICS_MAX: usize = 20;
/// Accepted range of the RK4 step count N.
pub const STEPS_RANGE: (usize, usize) = (10, 100_000);
/// Accepted range of γ.
pub const GAMMA_RANGE: (f64, f64) = (0.0, 1.0);
/// Accepted range of the tolerance.
pub const TOL_RANGE: (f64, f64) = (1e-13, 1e3);
/// Largest iteration cap.
pub const MAX_ITER_MAX: usize = 100_000;
/// Largest magnitude accepted for a component of q0, y_d and λ0.
pub const COMPONENT_MAX: f64 = 1e6;

/// A value the user gave is not acceptable.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum ConfigError {
    /// A number outside its range (or not finite).
    #[error("--{flag} {value} is out of range: expected {range}")]
    OutOfRange {
        /// The flag's name.
        flag: &'static str,
        /// The value as given.
        value: String,
        /// The accepted range in words.
        range: String,
    },
    /// A list of the wrong length.
    #[error("--{flag} needs {expected} comma-separated numbers, got {got}")]
    WrongLength {
        /// The flag's name.
        flag: &'static str,
        /// How many were given.
        got: usize,
        /// How many are needed.
        expected: usize,
    },
}

/// Which algorithms to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    /// The pseudoinverse only.
    Pinv,
    /// The DC inverse only.
    Dc,
    /// Both, pseudoinverse first.
    Both,
}

/// What a user asks for, before validation (the CLI fills it).
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// Which algorithms.
    pub which: Which,
    /// Pseudoinverse metric.
    pub pinv: PinvVariant,
    /// DC variant.
    pub dc: DcVariant,
    /// y_d.
    pub target: Vec<f64>,
    /// q0.
    pub q0: Vec<f64>,
    /// T.
    pub horizon: f64,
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
}

impl Default for Request {
    /// The paper's problem (Section 4).
    fn default() -> Self {
        Self {
            which: Which::Both,
            pinv: PinvVariant::L2,
            dc: DcVariant::Projected,
            target: vec![1.0, 1.0, -std::f64::consts::FRAC_PI_4],
            q0: vec![0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_4, 0.0],
            horizon: 2.0,
            harmonics: 2,
            steps: 1000,
            gamma: 0.02,
            tol: 1e-4,
            max_iter: 2000,
            lambda0: None,
        }
    }
}

/// A validated request for the rolling ball.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// The problem.
    pub problem: Problem<{ ball::N }, { ball::R }>,
    /// γ, tolerance, cap.
    pub settings: Settings,
    /// The algorithms to run, in order.
    pub algorithms: Vec<Algorithm>,
    /// λ0.
    pub lambda0: DVector<f64>,
}

fn check_range(flag: &'static str, v: f64, lo: f64, hi: f64, open_lo: bool) -> Result<(), ConfigError> {
    let ok = v.is_finite() && (if open_lo { v > lo } else { v >= lo }) && v <= hi;
    if ok {
        Ok(())
    } else {
        let range = if open_lo { format!("a number in ({lo}, {hi}]") } else { format!("a number in [{lo}, {hi}]") };
        Err(ConfigError::OutOfRange { flag, value: v.to_string(), range })
    }
}

fn check_list(flag: &'static str, v: &[f64], expected: usize) -> Result<(), ConfigError> {
    if v.len() != expected {
        return Err(ConfigError::WrongLength { flag, got: v.len(), expected });
    }
    for &x in v {
        if !(x.is_finite() && x.abs() <= COMPONENT_MAX) {
            return Err(ConfigError::OutOfRange {
                flag,
                value: x.to_string(),
                range: format!("finite components with |value| ≤ {COMPONENT_MAX:e}"),
            });
        }
    }
    Ok(())
}

fn check_count(flag: &'static str, v: usize, lo: usize, hi: usize) -> Result<(), ConfigError> {
    if v < lo || v > hi {
        return Err(ConfigError::OutOfRange {
            flag,
            value: v.to_string(),
            range: format!("an integer in [{lo}, {hi}]"),
        });
    }
    Ok(())
}

impl Request {
    /// Checks every value and builds the configuration.
    pub fn validate(&self) -> Result<Config, ConfigError> {
        check_list("target", &self.target, ball::R)?;
        check_list("q0", &self.q0, ball::N)?;
        check_range("horizon", self.horizon, HORIZON_RANGE.0, HORIZON_RANGE.1, false)?;
        check_count("harmonics", self.harmonics, 0, HARMONICS_MAX)?;
        check_count("steps", self.steps, STEPS_RANGE.0, STEPS_RANGE.1)?;
        check_range("gamma", self.gamma, GAMMA_RANGE.0, GAMMA_RANGE.1, true)?;
        check_range("tol", self.tol, TOL_RANGE.0, TOL_RANGE.1, false)?;
        check_count("max-iter", self.max_iter, 0, MAX_ITER_MAX)?;
        let basis = FourierBasis::new(ball::M, self.harmonics, self.horizon);
        let lambda0 = match &self.lambda0 {
            Some(l) => {
                check_list("lambda0", l, basis.len())?;
                DVector::from_column_slice(l)
            }
            None => basis.paper_lambda0(),
        };
        let algorithms = match self.which {
            Which::Pinv => vec![Algorithm::Pinv(self.pinv)],
            Which::Dc => vec![Algorithm::Dc(self.dc)],
            Which::Both => vec![Algorithm::Pinv(self.pinv), Algorithm::Dc(self.dc)],
        };
        Ok(Config {
            problem: Problem {
                q0: SVector::from_column_slice(&self.q0),
                target: SVector::from_column_slice(&self.target),
                horizon: self.horizon,
                harmonics: self.harmonics,
                steps: self.steps,
            },
            settings: Settings { gamma: self.gamma, tol: self.tol, max_iter: self.max_iter },
            algorithms,
            lambda0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_problem_and_valid() {
        let c = Request::default().validate().unwrap();
        assert_eq!(c.lambda0.len(), 10);
        assert_eq!(c.lambda0[0], 1.0);
        assert_eq!(c.lambda0.iter().filter(|&&v| v != 0.0).count(), 1);
        assert_eq!(c.algorithms.len(), 2);
    }

    #[test]
    fn bad_values_name_the_flag_and_range() {
        let bad = |f: fn(&mut Request)| {
            let mut r = Request::default();
            f(&mut r);
            r.validate().unwrap_err().to_string()
        };
        assert!(bad(|r| r.gamma = f64::NAN).contains("--gamma"));
        assert!(bad(|r| r.gamma = 0.0).contains("(0, 1]"));
        assert!(bad(|r| r.horizon = -1.0).contains("--horizon"));
        assert!(bad(|r| r.steps = 1).contains("[10, 100000]"));
        assert!(bad(|r| r.target = vec![1.0, 1.0]).contains("needs 3"));
        assert!(bad(|r| r.q0 = vec![0.0, 0.0, f64::INFINITY, 0.0, 0.0]).contains("--q0"));
        assert!(bad(|r| r.lambda0 = Some(vec![1.0; 13])).contains("needs 10"));
    }
}
