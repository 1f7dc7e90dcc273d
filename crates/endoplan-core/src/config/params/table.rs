//! The declaration: one entry per parameter ([`ParamId`]), in the order the CLI's help lists them. The
//! planning parameters first ([`Scope::Plan`]: held by [`crate::config::Request`]), then the
//! sweep's ([`Scope::Sweep`]: held by the sweep's problem set).
//!
//! Adding a parameter: its id in [`super::id`], an entry here (its names, kind with the range
//! from [`crate::config::ranges`], help; the table's length is the ids' count), its field in the
//! value that holds it with its default from [`crate::config::Defaults`], and its arms in that
//! value's `get` and `set` (the compiler points at them). CONTRIBUTING's recipe has the list.

use crate::config::damping::damping_forms;
use crate::config::params::decl::{Bounds, Kind, Length, Param, Scope};
use crate::config::params::id::ParamId;
use crate::config::ranges::*;
use crate::config::runs::RUN_NAMES;
use crate::config::theta_step::theta_step_forms;
use crate::method::algorithm::{DcVariant, PinvVariant};
use crate::systems::SystemKey;

/// Each coordinate of q0, y_d and λ0: finite, at most [`COMPONENT_MAX`] in magnitude.
const COMPONENT: Bounds = Bounds::closed((-COMPONENT_MAX, COMPONENT_MAX));

/// The entries, in [`ParamId::ALL`]'s order.
#[rustfmt::skip] // a table: a few fields a line
pub(crate) static PARAMS: [Param; ParamId::ALL.len()] = [
    Param {
        id: ParamId::System,
        name: "system", flag: "system", python: Some("system"), label: Some("system"), scope: Scope::Plan,
        kind: Kind::Word(SystemKey::NAMES), value_name: "NAME", unset: "",
        help: "The system (ball: the paper's rolling ball); `endoplan systems` lists them with their state, controls, \
            output and defaults",
    },
    Param {
        id: ParamId::Algorithm,
        name: "algorithm", flag: "algorithm", python: Some("runs"), label: Some("run"), scope: Scope::Plan,
        kind: Kind::Form(|| RUN_NAMES.to_string()), value_name: "RUN,...", unset: "",
        help: "The runs side by side: pinv and dc (their variants from --pinv and --dc), pinv-euclidean, \
            dc-restricted, each optionally +guard (the pole guard on for that run)",
    },
    Param {
        id: ParamId::PoleGuard,
        name: "pole_guard", flag: "pole-guard", python: Some("pole_guard"), label: Some("guard every run"),
        scope: Scope::Plan, kind: Kind::OnOff, value_name: "on|off", unset: "",
        help: "The pole guard for every run: a null-space barrier away from the system's watched set (the ball's \
            poles sin q4 = 0) and rejection of steps whose path crosses it (off: the paper's algorithms)",
    },
    Param {
        id: ParamId::PoleKappa,
        name: "pole_kappa", flag: "pole-kappa", python: Some("pole_kappa"), label: Some("kappa κ"), scope: Scope::Plan,
        kind: Kind::Number(Bounds::open_lo(KAPPA_RANGE)), value_name: "K", unset: "",
        help: "Gain κ of the pole guard's barrier",
    },
    Param {
        id: ParamId::Damping,
        name: "damping", flag: "damping", python: Some("damping"), label: Some("damping"), scope: Scope::Plan,
        kind: Kind::Form(damping_forms), value_name: "none|adaptive[:EPS:MU_MAX]|MU", unset: "",
        help: "Damped least squares for every inverse: none (the paper's), adaptive (μ from the smallest singular \
            value of the equilibrated Γ, with ε and μ_max), or a fixed μ",
    },
    Param {
        id: ParamId::Target,
        name: "target", flag: "target", python: Some("target"), label: Some("target"), scope: Scope::Plan,
        kind: Kind::List(Length::Output, COMPONENT), value_name: "Y1,...,Yr",
        unset: "the system's (the ball's is the paper's (x, y, ψ) = (1, 1, −π/4))",
        help: "Desired output y_d at T",
    },
    Param {
        id: ParamId::Q0,
        name: "q0", flag: "q0", python: Some("q0"), label: Some("q0"), scope: Scope::Plan,
        kind: Kind::List(Length::State, COMPONENT), value_name: "Q1,...,Qn",
        unset: "the system's (the ball's is (0, 0, 0, π/4, 0))",
        help: "Initial state q0",
    },
    Param {
        id: ParamId::Horizon,
        name: "horizon", flag: "horizon", python: Some("horizon"), label: Some("horizon T"), scope: Scope::Plan,
        kind: Kind::Number(Bounds::closed(HORIZON_RANGE)), value_name: "T", unset: "the system's (the ball's is 2)",
        help: "Horizon T",
    },
    Param {
        id: ParamId::Harmonics,
        name: "harmonics", flag: "harmonics", python: Some("harmonics"), label: Some("harmonics h"), scope: Scope::Plan,
        kind: Kind::Count(0, HARMONICS_MAX as u64), value_name: "H", unset: "",
        help: "Highest harmonic h of the Fourier controls (s = m(2h+1) parameters)",
    },
    Param {
        id: ParamId::Steps,
        name: "steps", flag: "steps", python: Some("steps"), label: Some("steps N"), scope: Scope::Plan,
        kind: Kind::Count(STEPS_RANGE.0 as u64, STEPS_RANGE.1 as u64), value_name: "N", unset: "",
        help: "RK4 steps N on [0, T]",
    },
    Param {
        id: ParamId::Gamma,
        name: "gamma", flag: "gamma", python: Some("gamma"), label: Some("gamma γ"), scope: Scope::Plan,
        kind: Kind::Number(Bounds::open_lo(GAMMA_RANGE)), value_name: "G", unset: "",
        help: "Step γ of the algorithm (3.4)",
    },
    Param {
        id: ParamId::Tol,
        name: "tol", flag: "tol", python: Some("tol"), label: Some("tol"), scope: Scope::Plan,
        kind: Kind::Number(Bounds::closed(TOL_RANGE)), value_name: "E", unset: "",
        help: "Stop when ‖K(λ) − y_d‖ < tol",
    },
    Param {
        id: ParamId::MaxIter,
        name: "max_iter", flag: "max-iter", python: Some("max_iter"), label: Some("max-iter"), scope: Scope::Plan,
        kind: Kind::Count(0, MAX_ITER_MAX as u64), value_name: "K", unset: "",
        help: "Most updates per run",
    },
    Param {
        id: ParamId::Pinv,
        name: "pinv", flag: "pinv", python: Some("pinv"), label: Some("pinv metric"), scope: Scope::Plan,
        kind: Kind::Word(PinvVariant::NAMES), value_name: "l2|euclidean", unset: "",
        help: "Metric of the pseudoinverse: l2 (W = G0 = ∫PᵀP, the Moore–Penrose inverse in L² restricted to the \
            basis) or euclidean (W = I)",
    },
    Param {
        id: ParamId::Dc,
        name: "dc", flag: "dc", python: Some("dc"), label: Some("dc form"), scope: Scope::Plan,
        kind: Kind::Word(DcVariant::NAMES), value_name: "projected|restricted", unset: "",
        help: "Form of the DC inverse: projected ((3.9)/(3.10) in function space, projected onto the basis) or \
            restricted (W = ∫PᵀFP)",
    },
    Param {
        id: ParamId::Lambda0,
        name: "lambda0", flag: "lambda0", python: Some("lambda0"), label: Some("lambda0"), scope: Scope::Plan,
        kind: Kind::List(Length::Lambda, COMPONENT), value_name: "L1,...,Ls",
        unset: "the paper's (1, 0, …, 0): u1 ≡ 1, the other controls ≡ 0",
        help: "Initial λ0",
    },
    Param {
        id: ParamId::ThetaStep,
        name: "theta_step", flag: "theta-step", python: Some("theta_step"), label: Some("theta-step"),
        scope: Scope::Plan,
        kind: Kind::Form(theta_step_forms), value_name: "fixed|adaptive[:RTOL]", unset: "",
        help: "How θ is stepped: fixed (the paper's λ ← λ − γJ#e) or adaptive (the flow dλ/dθ = −γJ#e integrated with \
            error control on λ, RTOL 5e-3 unless given, steps γΔθ ≤ 1; adaptive-euler, adaptive-heun, \
            adaptive-bs3 and adaptive-bs3-newton force the pair)",
    },
    Param {
        id: ParamId::CheckResolution,
        name: "check_resolution", flag: "check-resolution", python: Some("check_resolution"),
        label: Some("check resolution"), scope: Scope::Plan, kind: Kind::Switch, value_name: "", unset: "",
        help: "Solve every run a second time at a tighter θ-step (the fixed step: the flow at adaptive:1e-4; \
            adaptive:RTOL: RTOL/100) and say whether its outcome class (status, stop kind, the final path's \
            crossings) is the same: resolved, or owed to the step size",
    },
    Param {
        id: ParamId::Grid,
        name: "grid", flag: "grid", python: Some("grid"), label: Some("grid"), scope: Scope::Sweep,
        kind: Kind::Form(|| GRID_FORM.to_string()), value_name: "A0:A1:NA,B0:B1:NB[,...]",
        unset: "without --grid and --random: 0.1:2:20,0.1:2:20",
        help: "Grid of targets over the output's coordinates in order (the ball's x, y[, ψ]): NA values from A0 to A1 \
            for the first, NB from B0 to B1 for the second, optionally more; the others from --target",
    },
    Param {
        id: ParamId::Random,
        name: "random", flag: "random", python: Some("random"), label: Some("random"), scope: Scope::Sweep,
        kind: Kind::Count(1, RANDOM_MAX as u64), value_name: "N", unset: "none",
        help: "N random targets drawn uniformly from --box (SplitMix64 seeded with --seed)",
    },
    Param {
        id: ParamId::Seed,
        name: "seed", flag: "seed", python: Some("seed"), label: None, scope: Scope::Sweep,
        kind: Kind::Count(0, u64::MAX), value_name: "S", unset: "",
        help: "Seed of the random targets",
    },
    Param {
        id: ParamId::Box,
        name: "box", flag: "box", python: Some("box"), label: Some("box"), scope: Scope::Sweep,
        kind: Kind::Form(|| BOX_FORM.to_string()), value_name: "A0:A1,B0:B1[,...]", unset: "0:2,0:2",
        help: "Box of the random targets over the output's coordinates in order (the others from --target)",
    },
    Param {
        id: ParamId::Horizons,
        name: "horizons", flag: "horizons", python: Some("horizons"), label: None, scope: Scope::Sweep,
        kind: Kind::List(Length::Between(1, HORIZONS_MAX), Bounds::closed(HORIZON_RANGE)), value_name: "T1,T2,...",
        unset: "--horizon",
        help: "Solve every target for each of these horizons",
    },
    Param {
        id: ParamId::Threads,
        name: "threads", flag: "threads", python: Some("threads"), label: None, scope: Scope::Sweep,
        kind: Kind::Count(1, THREADS_MAX as u64), value_name: "N", unset: "RAYON_NUM_THREADS, else one per core",
        help: "Worker threads",
    },
    Param {
        id: ParamId::Shard,
        name: "shard", flag: "shard", python: None, label: None, scope: Scope::Sweep,
        kind: Kind::Form(|| SHARD_FORM.to_string()), value_name: "K/N", unset: "the whole sweep",
        help: "Solve only shard K of N: the problems whose index i (0-based, in the order of the full list) has i mod \
            N = K − 1; recombine the shards with `endoplan merge`",
    },
];
