//! Driftless control systems with output, the model class of Section 3 (eq. 3.1):
//!
//! q' = G(q) u,  y = k(q),   q ∈ Rⁿ, u ∈ Rᵐ, y ∈ Rʳ.
//!
//! The planner, the integrator and the inverses only see this trait, so a new system (unicycle,
//! car, manipulator) is a new implementation of it; nothing outside the ball's own module knows
//! the ball. The set a system watches along its paths is its optional part
//! ([`ControlSystem::watched`], [`crate::model::watched`]). How a system is shown (curve panels,
//! headings, drawings) is the application's business, not the model's.

use nalgebra::{SMatrix, SVector};

use crate::model::watched::{Watch, WatchedSet};

/// What a system is, for `endoplan systems`, the CLI's defaults and the reports.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemInfo {
    /// The name `--system` takes ("ball", "unicycle", …).
    pub key: &'static str,
    /// A name for people ("rolling ball").
    pub name: &'static str,
    /// The state coordinates' names, n of them.
    pub state: &'static [&'static str],
    /// The controls' names, m of them.
    pub controls: &'static [&'static str],
    /// The output coordinates' names, r of them.
    pub output: &'static [&'static str],
    /// The default initial state q0.
    pub q0: Vec<f64>,
    /// The default target y_d.
    pub target: Vec<f64>,
    /// The default horizon T.
    pub horizon: f64,
    /// What is watched along paths, in words ("the poles sin q4 = 0", "nothing").
    pub watched: &'static str,
    /// Where the equations come from (one line).
    pub source: &'static str,
}

/// A driftless control system with output (3.1), of state dimension `N`, `M` controls and
/// `R` outputs.
pub trait ControlSystem<const N: usize, const M: usize, const R: usize>: Sync {
    /// The type of the watched set ([`Self::watched`]): [`Unwatched`](crate::model::Unwatched) for a system that watches
    /// nothing, often `Self` for one that does (its margin needs the system's parameters).
    type Watched: WatchedSet<N, M>;

    /// A short name for reports ("rolling ball").
    fn name(&self) -> &'static str {
        self.info().name
    }

    /// The control matrix G(q) (its columns are the vector fields g_i of 3.1).
    fn g(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, M>;

    /// The output map y = k(q) of (3.1).
    fn k(&self, q: &SVector<f64, N>) -> SVector<f64, R>;

    /// A(q, u) = ∂(G(q)u)/∂q, the state matrix of the linear approximation (Section 3).
    fn a(&self, q: &SVector<f64, N>, u: &SVector<f64, M>) -> SMatrix<f64, N, N>;

    /// C(q) = ∂k(q)/∂q, the output matrix of the linear approximation (Section 3).
    fn c(&self, q: &SVector<f64, N>) -> SMatrix<f64, R, N>;

    /// The non-holonomic inertia matrix F(q) = Gᵀ(q) M(q) G(q) (Section 3, before 3.5).
    fn inertia(&self, q: &SVector<f64, N>) -> SMatrix<f64, M, M>;

    /// One line explaining why F(q) is singular at `q` (e.g. "sin q4 = 0 (q4 = 3.1416)").
    fn describe_singular_inertia(&self, q: &SVector<f64, N>) -> String {
        format!("F(q) is singular at q = {:?}", q.as_slice())
    }

    /// Where the system is on the ground plane (x, y), for path lengths, drawings and maps: the
    /// ball's contact point, the arm's end effector.
    fn ground_position(&self, q: &SVector<f64, N>) -> [f64; 2];

    /// Where a target y_d is on the ground plane, for the target marker and the sweep's maps:
    /// by default its first two coordinates (every system here has y = (x, y, …)).
    fn target_position(&self, y: &SVector<f64, R>) -> [f64; 2] {
        [y.get(0).copied().unwrap_or(0.0), y.get(1).copied().unwrap_or(0.0)]
    }

    /// What the system is, with its defaults.
    fn info(&self) -> SystemInfo;

    /// The set this system watches along its paths (the ball's poles), or None: a system
    /// without one names [`Unwatched`](crate::model::Unwatched) as [`Self::Watched`] and returns None, and the guard has
    /// nothing to push from and rejects nothing. Mark implementations `#[inline]`: the
    /// integrator asks at every RK4 stage of the barrier's pass, and a call that is not inlined
    /// across the crate boundary costs about 1 % of a guarded run's instructions.
    fn watched(&self) -> Option<&Self::Watched>;

    /// The description of [`Self::watched`] (derived from it; not meant to be overridden).
    fn watch(&self) -> Option<Watch> {
        self.watched().map(WatchedSet::describe)
    }
}
