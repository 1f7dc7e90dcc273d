//! Every default of a planning request, in one place ([`Defaults`]): the CLI's flags (clap's
//! `default_value_t`), `Request::default` and [`Settings::default`] read them here.

use crate::config::record::RecordEvery;
use crate::config::runs::{RunList, RunName, RunWord};
use crate::method::algorithm::{Algorithm, DcVariant, PinvVariant};
use crate::method::inverse::Damping;
use crate::method::planner::Settings;
use crate::method::theta_step::ThetaStep;
use crate::systems::SystemKey;

/// The defaults: the paper's problem and algorithm (Section 4: γ = 0.02, tol = 1e-4, h = 2,
/// N = 1000, λ0 = (1, 0, …, 0)), the paper's ball, and this program's own choices.
#[derive(Debug, Clone, Copy)]
pub struct Defaults;

impl Defaults {
    /// The system: the paper's rolling ball.
    pub const SYSTEM: SystemKey = SystemKey::Ball;
    /// The runs: the pseudoinverse and the DC inverse (`pinv,dc`).
    pub const RUNS: &'static [RunWord] =
        &[RunWord { name: RunName::Pinv, guard: false }, RunWord { name: RunName::Dc, guard: false }];
    /// The pole guard for every run: off (the paper's algorithms).
    pub const POLE_GUARD: bool = false;
    /// Gain κ of the pole guard's barrier.
    pub const POLE_KAPPA: f64 = 1.0;
    /// Damping: none (the paper's algorithm).
    pub const DAMPING: Damping = Damping::None;
    /// ε of `--damping adaptive`: damping starts when the smallest singular value of the
    /// equilibrated Γ (unit diagonal, so σ ≤ 1) falls below it.
    pub const ADAPTIVE_EPSILON: f64 = 1e-2;
    /// μ_max of `--damping adaptive`.
    pub const ADAPTIVE_MU_MAX: f64 = 1e-3;
    /// The pseudoinverse's metric: L² (W = G0).
    pub const PINV: PinvVariant = PinvVariant::of(Algorithm::Pinv);
    /// The DC inverse's form: as printed (3.9)/(3.10), projected onto the basis.
    pub const DC: DcVariant = DcVariant::of(Algorithm::Dc);
    /// Highest harmonic h of the Fourier controls (the paper's 2).
    pub const HARMONICS: usize = 2;
    /// RK4 steps N on [0, T].
    pub const STEPS: usize = 1000;
    /// Step γ of the algorithm (3.4) (the paper's 0.02).
    pub const GAMMA: f64 = 0.02;
    /// Stop when ‖e‖ < tol (the paper's 1e-4).
    pub const TOL: f64 = 1e-4;
    /// The iteration cap: enough for the paper's DC run to reach its end.
    pub const MAX_ITER: usize = 20_000;
    /// How θ is stepped: the paper's fixed step γ (`--theta-step fixed`).
    pub const THETA_STEP: ThetaStep = ThetaStep::Fixed;
    /// RTOL of `--theta-step adaptive` without `:RTOL` (with Bogacki–Shampine and Newton's
    /// tail): the loosest that gives the resolved flow's outcome class (RTOL 1e-8) on ≥ 99 % of
    /// 100 random targets × the four inverses, at ≤ 2× the former default's K evaluations
    /// (docs/theta-flow.md, "The default adaptive step").
    pub const THETA_RTOL: f64 = 5e-3;
    /// `--check-resolution`: off (each run is solved once).
    pub const CHECK_RESOLUTION: bool = false;
    /// Which iterates the recording keeps in full.
    pub const RECORD_EVERY: RecordEvery = RecordEvery::Auto;
    /// The seed of a sweep's random targets.
    pub const SEED: u64 = 0;
    /// A sweep's grid without `--grid` and `--random`: the output's first two coordinates (the
    /// ball's x, y) over [0.1, 2] in steps of 0.1, 20 × 20 = 400 targets (the paper's (1, 1)
    /// among them), the rest of `--target`.
    pub const GRID: &'static str = "0.1:2:20,0.1:2:20";
    /// A sweep's box for random targets: the first two output coordinates in [0, 2].
    pub const BOX: &'static str = "0:2,0:2";

    /// The runs, as a list ([`Self::RUNS`]).
    pub fn runs() -> RunList {
        RunList::from(Self::RUNS)
    }
}

impl Default for Settings {
    /// The paper's γ = 0.02, tol = 1e-4, with the default cap, no damping, the default κ and the fixed step.
    fn default() -> Self {
        Self {
            gamma: Defaults::GAMMA,
            tol: Defaults::TOL,
            max_iter: Defaults::MAX_ITER,
            damping: Defaults::DAMPING,
            pole_kappa: Defaults::POLE_KAPPA,
            theta_step: Defaults::THETA_STEP,
        }
    }
}
