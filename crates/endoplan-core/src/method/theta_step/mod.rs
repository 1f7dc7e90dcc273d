//! How the planner steps in θ (`--theta-step fixed|adaptive[:RTOL]`): the modes ([`ThetaStep`]),
//! the embedded pairs ([`Pair`]) and what a run's stepping did ([`ThetaStats`]); what a stepper
//! is ([`stepper`]: one accepted step, under the one driver [`crate::method::planner::solve`]),
//! and the two steppers, [`fixed`] and [`adaptive`].
//!
//! `fixed` is the paper's algorithm (3.4): Euler steps of Δθ = 1 of the flow
//!
//! dλ/dθ = −γ d(λ),  d = J#(λ) e(λ) − κ ρ (I − J#_W J) W⁻¹∇h  (the push only with the guard),
//!
//! with ρ the push's fade ([`crate::method::guard::push_fade`]).
//!
//! `adaptive` integrates the same flow with an embedded explicit Runge–Kutta pair in the variable
//! η = γθ, with error control on λ in one mixed absolute/relative norm of the whole vector,
//! ‖est‖₂ ≤ RTOL · (1 + max(‖λ_n‖₂, ‖λ_{n+1}‖₂)) (absolute part RTOL in units of λ; a norm per
//! component would be far too strict, several entries of λ sit near zero). A PI controller picks
//! the next step, capped at Δη = γΔθ ≤ 1: a full step of the unguarded flow is the minimum-norm
//! Newton step λ − J#e, so where the flow is nearly linear its tail becomes Newton's method and
//! converges quadratically. With the pole guard a candidate λ_{n+1} whose path crosses the
//! watched set while λ_n's does not is rejected and the step halved; a candidate at which the
//! step is undefined (non-finite path, singular matrix) is rejected and the step quartered.
//!
//! Every evaluation of a stage is a forward pass (K) and a backward pass (J and the extras); a
//! crossing rejection costs the forward pass only. The pairs are FSAL: the last stage is
//! evaluated at λ_{n+1} and is the next step's first.

pub mod adaptive;
pub mod fixed;
pub(crate) mod newton;
pub(crate) mod rosw;
pub mod stepper;
pub(crate) mod stiff;

/// The range `adaptive:RTOL` accepts.
pub const RTOL_RANGE: (f64, f64) = (1e-13, 1.0);
/// The largest step Δη = γΔθ: the full (Newton) step.
pub const MAX_STEP: f64 = 1.0;
/// The smallest step Δη = γΔθ tried before a run gives up.
pub const MIN_STEP: f64 = 1e-12;
/// RTOL from which `adaptive:RTOL` takes Heun–Euler (below it, Bogacki–Shampine 3(2)).
pub const HEUN_EULER_FROM: f64 = 1e-2;
/// RTOL below which `adaptive:RTOL` takes Bogacki–Shampine 3(2) throughout; from it up to
/// [`HEUN_EULER_FROM`], with Newton's tail ([`Pair::BogackiShampineNewton`]).
pub const BS3_BELOW: f64 = 1e-3;

/// How θ is stepped (`--theta-step`; parsed and written by its `FromStr` and `Display` in
/// [`crate::config`], default [`crate::config::Defaults::THETA_STEP`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ThetaStep {
    /// The paper's λ ← λ − γ d: Euler steps of Δθ = 1.
    #[default]
    Fixed,
    /// The flow integrated with error control.
    Adaptive {
        /// The relative (and, in units of λ, absolute) tolerance on λ per step.
        rtol: f64,
        /// The embedded pair.
        pair: Pair,
    },
}

/// The mode of a [`ThetaStep`], without its parameters (`"theta_step"` in the JSON).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum ThetaMode {
    /// [`ThetaStep::Fixed`].
    Fixed,
    /// [`ThetaStep::Adaptive`].
    Adaptive,
}

impl ThetaMode {
    /// "fixed" or "adaptive" (as in the JSON).
    pub fn as_str(self) -> &'static str {
        match self {
            ThetaMode::Fixed => "fixed",
            ThetaMode::Adaptive => "adaptive",
        }
    }
}

impl ThetaStep {
    /// Its mode.
    pub fn mode(self) -> ThetaMode {
        match self {
            ThetaStep::Fixed => ThetaMode::Fixed,
            ThetaStep::Adaptive { .. } => ThetaMode::Adaptive,
        }
    }

    /// `adaptive:RTOL`: the pair chosen by RTOL: Heun–Euler (advancing with Euler) from
    /// [`HEUN_EULER_FROM`], Bogacki–Shampine 3(2) with Newton's tail from [`BS3_BELOW`] up to it
    /// (the default RTOL's band), Bogacki–Shampine 3(2) below. Measured (docs/theta-flow.md):
    /// Heun–Euler needs the fewest evaluations at RTOL 1e-2 on the paper's problem (96 against
    /// 157), but gives the resolved flow's outcome class on 100 random targets only 73–94 % of the
    /// time; Bogacki–Shampine at 5e-3 gives it on 397 of 400 unguarded runs at ≤ 2× the K
    /// evaluations; at 1e-4 it needs 412 evaluations against Heun–Euler's 798, and 5× fewer at 1e-6.
    pub fn adaptive(rtol: f64) -> ThetaStep {
        let pair = if rtol >= HEUN_EULER_FROM {
            Pair::HeunEuler
        } else if rtol >= BS3_BELOW {
            Pair::BogackiShampineNewton
        } else {
            Pair::BogackiShampine
        };
        ThetaStep::Adaptive { rtol, pair }
    }

    /// "fixed" or "adaptive".
    pub fn name(self) -> &'static str {
        self.mode().as_str()
    }

    /// The adaptive mode's pair.
    pub fn pair(self) -> Option<Pair> {
        match self {
            ThetaStep::Fixed => None,
            ThetaStep::Adaptive { pair, .. } => Some(pair),
        }
    }

    /// RTOL of the adaptive modes.
    pub fn rtol(self) -> Option<f64> {
        match self {
            ThetaStep::Fixed => None,
            ThetaStep::Adaptive { rtol, .. } => Some(rtol),
        }
    }
}

/// The embedded explicit Runge–Kutta pairs, each FSAL.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pair {
    /// Heun–Euler 2(1), advancing with Euler: one new evaluation per step, and the full step
    /// Δη = 1 is Newton's (`adaptive-euler`, and `adaptive:RTOL` for RTOL ≥ [`HEUN_EULER_FROM`]).
    HeunEuler,
    /// Heun–Euler 2(1), advancing with Heun (local extrapolation): two per step
    /// (`adaptive-heun`).
    Heun,
    /// Bogacki–Shampine 3(2), advancing with the third order: three per step (`adaptive-bs3`,
    /// and `adaptive:RTOL` for RTOL < [`BS3_BELOW`]).
    BogackiShampine,
    /// Bogacki–Shampine 3(2) until the controller first proposes the full step Δη = 1, or (for
    /// an unguarded right inverse) a trial full step passes the destination test of
    /// `theta_step::newton`, then Heun–Euler, whose full step is the minimum-norm Newton step λ − J#e:
    /// where the flow has become nearly linear, its tail converges quadratically at one
    /// evaluation per step, as Heun–Euler's does (`adaptive-bs3-newton`, and `adaptive` at its
    /// default RTOL).
    BogackiShampineNewton,
}

/// The coefficients of a pair in the variable η: stage i + 1 is at λ − Δη Σ_j a[i][j] d_j, the
/// last at λ_{n+1} = λ − Δη Σ b_j d_j (FSAL), the error estimate Δη Σ e_j d_j.
pub(crate) struct Tableau {
    pub(crate) a: &'static [&'static [f64]],
    pub(crate) e: &'static [f64],
    /// 1 / (q + 1) for an estimate of order q.
    pub(crate) exponent: f64,
}

impl Pair {
    /// Every pair.
    pub const ALL: [Pair; 4] = [Pair::HeunEuler, Pair::Heun, Pair::BogackiShampine, Pair::BogackiShampineNewton];

    /// The `--theta-step` word that forces this pair.
    pub fn mode(self) -> &'static str {
        match self {
            Pair::HeunEuler => "adaptive-euler",
            Pair::Heun => "adaptive-heun",
            Pair::BogackiShampine => "adaptive-bs3",
            Pair::BogackiShampineNewton => "adaptive-bs3-newton",
        }
    }

    /// Its name in the JSON ("heun-euler", "heun", "bogacki-shampine", "bogacki-shampine-newton").
    pub fn name(self) -> &'static str {
        match self {
            Pair::HeunEuler => "heun-euler",
            Pair::Heun => "heun",
            Pair::BogackiShampine => "bogacki-shampine",
            Pair::BogackiShampineNewton => "bogacki-shampine-newton",
        }
    }

    /// Whether the pair goes on with Heun–Euler once the controller proposes the full step (or a
    /// trial full step passes the destination test, for an unguarded right inverse).
    pub(crate) fn newton_tail(self) -> bool {
        self == Pair::BogackiShampineNewton
    }

    pub(crate) fn tableau(self) -> Tableau {
        match self {
            Pair::HeunEuler => Tableau { a: &[&[1.0]], e: &[0.5, -0.5], exponent: 0.5 },
            Pair::Heun => Tableau { a: &[&[1.0], &[0.5, 0.5]], e: &[0.5, -0.5, 0.0], exponent: 0.5 },
            Pair::BogackiShampine | Pair::BogackiShampineNewton => Tableau {
                a: &[&[0.5], &[0.0, 0.75], &[2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0]],
                e: &[-5.0 / 72.0, 1.0 / 12.0, 1.0 / 9.0, -1.0 / 8.0],
                exponent: 1.0 / 3.0,
            },
        }
    }
}

/// What a run's θ-stepping did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ThetaStats {
    /// How θ was stepped.
    pub mode: ThetaStep,
    /// Accepted steps (the run's iterations).
    pub accepted: usize,
    /// Candidates rejected by the error test.
    pub error_rejections: usize,
    /// Candidates rejected because their path crossed the watched set (pole guard).
    pub crossing_rejections: usize,
    /// Candidates rejected because the step was undefined there (non-finite path, singular
    /// matrix, F singular, path on the watched set).
    pub undefined_rejections: usize,
    /// Evaluations of K (forward passes), λ0's included.
    pub k_evaluations: usize,
    /// Evaluations of J (backward passes, with the run's extras), λ0's included.
    pub j_evaluations: usize,
    /// Forward passes spent locating events (adaptive: included in `k_evaluations`; fixed: not,
    /// the fixed step's iterates and counts are those without event location).
    pub event_evaluations: usize,
    /// Accepted steps taken by the linearly implicit ROS34PW2 step across the guarded flow's stiff
    /// layer next to the watched set (adaptive only; [`stiff`]).
    pub stiff_steps: usize,
    /// Costate sweeps (one node's margin gradient each) the explicit adaptive stepper spent
    /// watching for the stiff layer next to the watched set: not in `j_evaluations`.
    pub stiff_probes: usize,
    /// θ reached: Σ Δθ over the accepted steps.
    pub theta: f64,
    /// Δθ of every accepted step (fixed: 1 for a full step, the share of the correction taken
    /// for a step the guard shortened).
    pub delta_theta: Vec<f64>,
}

impl ThetaStats {
    /// Counts one forward pass (`k`) and/or one backward pass (`j`).
    pub(crate) fn count_evaluation(&mut self, k: bool, j: bool) {
        self.k_evaluations += usize::from(k);
        self.j_evaluations += usize::from(j);
    }

    /// Counts an accepted step of `delta_theta`.
    pub(crate) fn accept(&mut self, delta_theta: f64) {
        self.accepted += 1;
        self.theta += delta_theta;
        self.delta_theta.push(delta_theta);
    }

    /// The smallest accepted Δθ: (its step index, Δθ, θ at the start of that step).
    pub fn smallest_step(&self) -> Option<(usize, f64, f64)> {
        let (i, &dt) = self.delta_theta.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1))?;
        Some((i, dt, self.delta_theta[..i].iter().sum()))
    }

    /// Every rejected candidate: error, crossing and undefined rejections.
    pub fn rejections(&self) -> usize {
        self.error_rejections + self.crossing_rejections + self.undefined_rejections
    }
}

#[cfg(test)]
mod tests;
