//! The end-point map K(λ) (3.2), its Jacobian (3.3) and the DC inverse's integrals (3.9)/(3.10),
//! by fixed-step RK4 and the *discrete adjoint* (costate) of that RK4 scheme.
//!
//! A **forward pass** integrates q' = G(q)P(t)λ alone and keeps the four stage states of every
//! step. A **backward pass** carries the costate Λ (n × r, Λ(T) = Cᵀ(T)), the discrete analogue
//! of Λ(t) = Φᵀ(T,t)Cᵀ(T), through the transposed RK4 stages. Writing g_i for the adjoint of
//! the stage derivative k_i of a step (so that ∂(C q_N)/∂u_i = g_iᵀ B_i) and b = (1, 2, 2, 1)/6:
//!
//! - J = Σ_steps Σ_i g_iᵀ B_i P(t_i), the exact derivative of the discrete end-point map (3.3);
//! - D = Σ Σ_i (1 / h b_i) · g_iᵀ B_i F_i⁻¹ B_iᵀ g_i, the mobility matrix (3.10) as a quadrature
//!   of Λ̃ᵀ B F⁻¹ Bᵀ Λ̃ with the non-negative weights h b_i, Λ̃_i = g_i / (h b_i): positive
//!   semi-definite by construction wherever F⁻¹ is (a Lyapunov equation integrated by RK4 is
//!   not, next to the pole, where F⁻¹ ∝ 1/sin²q4 spikes within one step);
//! - the projected DC step's integral ∫ Pᵀ F⁻¹ Bᵀ Λ dt = Σ Σ_i P(t_i)ᵀ F_i⁻¹ B_iᵀ g_i, kept as
//!   its transpose [`Integrator::jacobian_f`] (r × s);
//! - for the pole guard, ∇h of h(λ) = Σ Σ_i h b_i log m²(Q_i) (the quadrature of
//!   ∫ log m(q)² dt, m the system's watched margin, sin q4 for the ball) through a second costate μ with that running cost;
//! - for the restricted DC inverse, W_F = Σ Σ_i h b_i P(t_i)ᵀ F_i P(t_i), the metric (3.5).
//!
//! The forward-sensitivity method in [`forward`] computes J and C·S_F the classic way and is
//! kept as the reference for tests and the benchmark. φ(t) is cached per node and midpoint; the
//! passes allocate nothing.

mod backward;
pub mod forward;
pub mod node_gradient;
pub mod sqrt_mobility;

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use thiserror::Error;

use crate::method::basis::FourierBasis;
use crate::model::{ControlSystem, SpeedHooks, WatchedSet};
use crate::numerics::spd::equilibrated_condition_bound;
use crate::watch::crossing::crosses_between;

/// Why an evaluation of the end-point map failed.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum IntegrationError {
    /// F(q) cannot be inverted at a sample, so F⁻¹ in (3.9)/(3.10) is undefined.
    #[error("the non-holonomic inertia F(q) is singular at t = {t:.6}: {detail}")]
    SingularInertia {
        /// Time of the sample.
        t: f64,
        /// The system's description of the singularity.
        detail: String,
    },
    /// The state or its sensitivities stopped being finite.
    #[error("the trajectory became non-finite at t = {t:.6}")]
    NonFinite {
        /// First time at which a non-finite value was seen.
        t: f64,
    },
    /// The barrier log m² is undefined on the watched set itself.
    #[error("the barrier log m² is undefined at t = {t:.6}: the path sits on the watched {what}")]
    OnWatchedSet {
        /// Time of the sample.
        t: f64,
        /// What is watched ("pole").
        what: &'static str,
    },
}

/// Which quantities beyond K and J the backward pass must carry (an inverse's
/// [`crate::method::inverse::Inverse::needs`], and the pole guard's).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Extras {
    /// The mobility matrix D (3.10) with ∫PᵀF⁻¹BᵀΛ dt (the DC inverse as printed, 3.9).
    pub mobility: bool,
    /// The control metric W_F = ∫ Pᵀ F P dt, the metric (3.5) on the basis.
    pub control_metric: bool,
    /// ∇h, the gradient of the barrier h = ∫ log m(q)² dt.
    pub barrier_gradient: bool,
}

impl Extras {
    /// J alone.
    pub const NONE: Extras = Extras { mobility: false, control_metric: false, barrier_gradient: false };
    /// Every quantity.
    pub const ALL: Extras = Extras { mobility: true, control_metric: true, barrier_gradient: true };

    /// The quantities of `self` and of `other`.
    pub const fn with(self, other: Extras) -> Extras {
        Extras {
            mobility: self.mobility || other.mobility,
            control_metric: self.control_metric || other.control_metric,
            barrier_gradient: self.barrier_gradient || other.barrier_gradient,
        }
    }
}

/// Condition number of the equilibrated D past which its square root is computed as well (the
/// equilibrated Cholesky factorisation refuses past [`crate::numerics::spd::MAX_CONDITION`]).
pub const ROOT_CONDITION: f64 = 1e12;

/// Whether D's equilibrated condition number may pass [`ROOT_CONDITION`] (by the bound
/// [`equilibrated_condition_bound`]), so that its square-root form is computed as well
/// ([`sqrt_mobility`]). True also when D is not positive definite.
pub fn mobility_may_need_root<const R: usize>(d: &SMatrix<f64, R, R>) -> bool {
    equilibrated_condition_bound(d) > ROOT_CONDITION
}

/// RK4 weights b_i.
const B: [f64; 4] = [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0];

/// Reusable RK4 integrator of the end-point map and its adjoint for one system, basis and step
/// count. After [`Integrator::forward`] the trajectory, controls and output are set; after
/// [`Integrator::backward`] also J and the requested extras.
pub struct Integrator<const N: usize, const M: usize, const R: usize> {
    /// The control basis.
    pub basis: FourierBasis,
    /// Number of RK4 steps on [0, T].
    pub steps: usize,
    /// q(t_j) on the grid t_j = jT/N, j = 0..=N.
    pub trajectory: Vec<SVector<f64, N>>,
    /// u(t_j) on the grid.
    pub controls: Vec<SVector<f64, M>>,
    /// q'(t_j) = G(q(t_j)) u(t_j) on the grid (for crossing detection).
    pub rates: Vec<SVector<f64, N>>,
    /// y = k(q(T)), the end point K(λ).
    pub output: SVector<f64, R>,
    /// J(λ), r × s (3.3).
    pub jacobian: DMatrix<f64>,
    /// (∫ Pᵀ F⁻¹ Bᵀ Λ dt)ᵀ, r × s (only with `Extras::mobility`).
    pub jacobian_f: DMatrix<f64>,
    /// The mobility matrix D (3.10) (only with `Extras::mobility`).
    pub mobility: SMatrix<f64, R, R>,
    /// R with D = RᵀR from the square-root form of D, where D is too ill-conditioned for the
    /// equilibrated Cholesky factorisation to be trusted (see [`sqrt_mobility`]); else None.
    pub mobility_root: Option<DMatrix<f64>>,
    /// W_F = ∫ Pᵀ F P dt, s × s (only with `Extras::control_metric`).
    pub metric: DMatrix<f64>,
    /// ∇h (only with `Extras::barrier_gradient`).
    pub barrier_gradient: DVector<f64>,
    /// Stage states Q_1..Q_4 of every step (of the last forward pass up to where it stopped).
    stages: Vec<[SVector<f64, N>; 4]>,
    /// G(Q_1)..G(Q_4) of every step.
    stage_g: Vec<[SMatrix<f64, N, M>; 4]>,
    /// u at every step's midpoint.
    mid_controls: Vec<SVector<f64, M>>,
    /// φ(t_j), j = 0..=N, then φ(t_j + h/2), j = 0..N, each `per_control` long.
    phi_nodes: Vec<f64>,
    phi_mid: Vec<f64>,
    /// The backward pass's sums per basis function.
    sums: Vec<BasisSums<M, R>>,
    /// G(q(T)).
    g_end: SMatrix<f64, N, M>,
}

/// The basis sums of one basis function φ_l: Σ_t coef_t φ_l(t) for J, ∫PᵀF⁻¹BᵀΛ and ∇h.
#[derive(Clone, Copy)]
struct BasisSums<const M: usize, const R: usize> {
    j: SMatrix<f64, R, M>,
    jf: SMatrix<f64, R, M>,
    barrier: SMatrix<f64, 1, M>,
}

impl<const M: usize, const R: usize> BasisSums<M, R> {
    fn zero() -> Self {
        Self { j: SMatrix::zeros(), jf: SMatrix::zeros(), barrier: SMatrix::zeros() }
    }
}

impl<const N: usize, const M: usize, const R: usize> Integrator<N, M, R> {
    /// Allocates every buffer for `basis` and `steps` RK4 steps, and tabulates φ on the grid.
    pub fn new(basis: FourierBasis, steps: usize) -> Self {
        let s = basis.len();
        let p = basis.per_control();
        let h = basis.horizon / steps as f64;
        let mut phi_nodes = vec![0.0; (steps + 1) * p];
        let mut phi_mid = vec![0.0; steps * p];
        for j in 0..=steps {
            basis.phi_into(j as f64 * h, &mut phi_nodes[j * p..(j + 1) * p]);
            if j < steps {
                basis.phi_into((j as f64 + 0.5) * h, &mut phi_mid[j * p..(j + 1) * p]);
            }
        }
        Self {
            basis,
            steps,
            trajectory: Vec::with_capacity(steps + 1),
            controls: Vec::with_capacity(steps + 1),
            rates: Vec::with_capacity(steps + 1),
            output: SVector::zeros(),
            jacobian: DMatrix::zeros(R, s),
            jacobian_f: DMatrix::zeros(R, s),
            mobility: SMatrix::zeros(),
            mobility_root: None,
            metric: DMatrix::zeros(s, s),
            barrier_gradient: DVector::zeros(s),
            stages: vec![[SVector::zeros(); 4]; steps],
            stage_g: vec![[SMatrix::zeros(); 4]; steps],
            mid_controls: Vec::with_capacity(steps),
            phi_nodes,
            phi_mid,
            sums: vec![BasisSums::zero(); p],
            g_end: SMatrix::zeros(),
        }
    }

    /// Step length T/N.
    pub fn dt(&self) -> f64 {
        self.basis.horizon / self.steps as f64
    }

    /// Time of grid sample j.
    pub fn time(&self, j: usize) -> f64 {
        j as f64 * self.dt()
    }

    /// G(q(t_j)) of the last forward pass, j = 0..=N (j ≤ the step where it stopped).
    pub fn node_g(&self, j: usize) -> &SMatrix<f64, N, M> {
        if j == self.steps {
            &self.g_end
        } else {
            &self.stage_g[j][0]
        }
    }

    #[inline]
    fn phi_node(&self, j: usize) -> &[f64] {
        let p = self.basis.per_control();
        &self.phi_nodes[j * p..(j + 1) * p]
    }

    #[inline]
    fn phi_midpoint(&self, j: usize) -> &[f64] {
        let p = self.basis.per_control();
        &self.phi_mid[j * p..(j + 1) * p]
    }

    /// Forward and backward pass: K(λ), J(λ) and the requested extras.
    pub fn evaluate<S: SpeedHooks<N, M, R> + ?Sized>(
        &mut self,
        sys: &S,
        q0: &SVector<f64, N>,
        lambda: &DVector<f64>,
        extras: Extras,
    ) -> Result<(), IntegrationError> {
        self.forward(sys, q0, lambda)?;
        self.backward(sys, extras)
    }

    /// The forward pass: classic RK4 of q' = G(q) P(t) λ from `q0`, keeping the stage states;
    /// sets the trajectory, the controls and K(λ).
    pub fn forward<S: SpeedHooks<N, M, R> + ?Sized>(
        &mut self,
        sys: &S,
        q0: &SVector<f64, N>,
        lambda: &DVector<f64>,
    ) -> Result<(), IntegrationError> {
        self.forward_watching::<S, false>(sys, q0, lambda).map(|_| ())
    }

    /// The forward pass up to the first node where the path crosses the watched set, as
    /// [`crate::watch::crossing::find_crossings`] finds crossings on the node samples (the
    /// margin from each node's G): Ok(true) when it crossed, the pass stopped there (the
    /// trajectory and the rest incomplete); else Ok(false) and the whole pass of
    /// [`Self::forward`], the same numbers. A guarded step rejects a crossing candidate whatever
    /// the rest of its path is, unless that rest fails to be finite, which
    /// [`Self::finite_by_bound`] rules out before this is taken.
    pub fn forward_to_crossing<S: SpeedHooks<N, M, R> + ?Sized>(
        &mut self,
        sys: &S,
        q0: &SVector<f64, N>,
        lambda: &DVector<f64>,
    ) -> Result<bool, IntegrationError> {
        self.forward_watching::<S, true>(sys, q0, lambda)
    }

    /// Whether a forward pass from `q0` at `lambda` cannot fail (give a non-finite state or
    /// output), by the system's bound b ≥ |G_ij| ([`SpeedHooks::rate_bound`]): the controls obey
    /// Σ_i |u_i(t)| ≤ Σ|λ| (|φ_l| ≤ 1 for the Fourier basis), so every RK4 stage derivative has
    /// |k| ≤ b·Σ|λ| and every state |q| ≤ |q0| + T·b·Σ|λ| (the stage and step weights are at most
    /// one and sum to one); with both below 1e300 (a margin of 1e8 for the rounding of φ's
    /// recurrence, the sums and the weights 2 and 6 of RK4) nothing overflows, and G and k of
    /// finite states are finite (the hook's requirement).
    pub fn finite_by_bound<S: SpeedHooks<N, M, R> + ?Sized>(
        &self,
        sys: &S,
        q0: &SVector<f64, N>,
        lambda: &DVector<f64>,
    ) -> bool {
        let Some(b) = sys.rate_bound() else { return false };
        let rate = 2.0 * b * lambda.iter().map(|l| l.abs()).sum::<f64>();
        let reach = q0.amax() + self.basis.horizon.abs() * rate;
        all_finite(q0.as_slice()) && rate <= 1e300 && reach <= 1e300
    }

    /// [`Self::forward`], stopping at the first crossing of the watched set when `STOP` (see
    /// [`Self::forward_to_crossing`]): Ok(true) when it stopped there.
    #[inline(always)]
    fn forward_watching<S: SpeedHooks<N, M, R> + ?Sized, const STOP: bool>(
        &mut self,
        sys: &S,
        q0: &SVector<f64, N>,
        lambda: &DVector<f64>,
    ) -> Result<bool, IntegrationError> {
        let h = self.dt();
        let basis = self.basis;
        self.trajectory.clear();
        self.controls.clear();
        self.rates.clear();
        self.mid_controls.clear();
        let watched = if STOP { sys.watched() } else { None };
        let mut margin = f64::NAN; // m at the last node (none yet: crosses_between then asks m = 0)
        let mut q = *q0;
        let p = basis.per_control();
        let mut u0 = basis.control_from_phi::<M>(lambda, &self.phi_nodes[..p]);
        // Step j reads φ at its midpoint and at node j + 1 and writes its stages: walked in
        // step, without indexing (no bounds or overflow checks in the loop).
        let phis = self.phi_mid.chunks_exact(p).zip(self.phi_nodes[p..].chunks_exact(p));
        let stage_buffers = self.stages.iter_mut().zip(self.stage_g.iter_mut());
        for (j, ((phi_m, phi_1), (qs, gs))) in phis.zip(stage_buffers).take(self.steps).enumerate() {
            let um = basis.control_from_phi::<M>(lambda, phi_m);
            let u1 = basis.control_from_phi::<M>(lambda, phi_1);
            sys.rk4_stages(&q, h, &[u0, um, u1], qs, gs);
            if let Some(w) = watched {
                let m = w.margin_given_g(&q, &gs[0]).0;
                if crosses_between(margin, m) {
                    return Ok(true);
                }
                margin = m;
            }
            let k1 = gs[0] * u0;
            let (k2, k3, k4) = (gs[1] * um, gs[2] * um, gs[3] * u1);
            self.trajectory.push(q);
            self.controls.push(u0);
            self.rates.push(k1);
            self.mid_controls.push(um);
            q += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            if !all_finite(q.as_slice()) {
                return Err(IntegrationError::NonFinite { t: (j + 1) as f64 * h });
            }
            u0 = u1;
        }
        self.trajectory.push(q);
        self.controls.push(u0);
        self.g_end = sys.g(&q);
        self.rates.push(self.g_end * u0);
        self.output = sys.k(&q);
        if !self.output.iter().all(|v| v.is_finite()) {
            return Err(IntegrationError::NonFinite { t: self.basis.horizon });
        }
        if let Some(w) = watched {
            let m = w.margin_given_g(&q, &self.g_end).0;
            if crosses_between(margin, m) {
                return Ok(true);
            }
        }
        Ok(false)
    }
}

/// Whether every entry is finite, without a branch per entry (the step loops check every step).
#[inline(always)]
fn all_finite(v: &[f64]) -> bool {
    v.iter().fold(true, |ok, x| ok & x.is_finite())
}

/// Copies the upper triangle of a square matrix onto its lower one.
pub(crate) fn symmetrize_from_upper(m: &mut DMatrix<f64>) {
    let n = m.nrows();
    for c in 0..n {
        for r in 0..c {
            m[(c, r)] = m[(r, c)];
        }
    }
}

/// acc += Pᵀ F_w P at one time point, upper triangle only: block (i, k), i ≤ k, of Pᵀ F_w P is
/// F_w[i, k] φ φᵀ, and in the diagonal blocks only the entries a ≤ b are added. `F_w` is
/// symmetric (a weighted sum of symmetric inertias), so the lower triangle follows by symmetry.
/// Column-major: each inner loop runs down one contiguous column segment.
pub(crate) fn add_weighted_outer<const M: usize>(
    acc: &mut DMatrix<f64>,
    fw: &SMatrix<f64, M, M>,
    phi: &[f64],
    p: usize,
) {
    let s = acc.nrows();
    let data = acc.as_mut_slice();
    for k in 0..M {
        for i in 0..=k {
            let f = fw[(i, k)];
            if f == 0.0 {
                continue;
            }
            for (b, &phb) in phi.iter().enumerate() {
                let fb = f * phb;
                let rows = if i == k { b + 1 } else { p };
                let start = (k * p + b) * s + i * p;
                for (x, &pha) in data[start..start + rows].iter_mut().zip(phi) {
                    *x += fb * pha;
                }
            }
        }
    }
}

/// F⁻¹(q) by Cholesky of [`ControlSystem::inertia`], or an error when F is singular to working
/// precision (see [`crate::numerics::spd::cholesky_inverse`]): what the forward reference uses.
pub fn invert_inertia<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    q: &SVector<f64, N>,
    t: f64,
) -> Result<SMatrix<f64, M, M>, IntegrationError>
where
    S: ControlSystem<N, M, R> + ?Sized,
{
    crate::numerics::spd::cholesky_inverse(sys.inertia(q))
        .ok_or_else(|| IntegrationError::SingularInertia { t, detail: sys.describe_singular_inertia(q) })
}

#[cfg(test)]
mod tests;
