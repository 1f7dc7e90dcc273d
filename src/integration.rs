//! The end-point map K(λ) (3.2) and its Jacobian (3.3), by fixed-step RK4 on the state together
//! with its sensitivities.
//!
//! Along with q' = G(q)P(t)λ the integrator carries, as one augmented ODE:
//! - S' = A S + B P,  S(0) = 0: the sensitivity S(t) = ∂q(t)/∂λ, so J(λ) = C(T) S(T) (3.3);
//! - for the DC inverse as printed (3.9)/(3.10), the same linear system driven by F⁻¹ instead of
//!   the identity, S_F' = A S_F + B F⁻¹ P, S_F(0) = 0, so that S_F(T)ᵀ = ∫₀ᵀ Pᵀ F⁻¹ Bᵀ Φᵀ(T,t) dt,
//!   and the Lyapunov equation W' = A W + W Aᵀ + B F⁻¹ Bᵀ, W(0) = 0, whose solution is
//!   W(T) = ∫₀ᵀ Φ(T,t) B F⁻¹ Bᵀ Φᵀ(T,t) dt, so the mobility matrix (3.10) is D = C(T) W(T) Cᵀ(T);
//! - for the DC inverse restricted to the basis, the metric (3.5) on the basis,
//!   W_F = ∫₀ᵀ Pᵀ F(q) P dt.
//!
//! Because the variational equations ride in the same RK4 scheme, J is the exact derivative of
//! the discrete end-point map, and every quadrature uses the RK4 grid and its stage points. The
//! buffers are allocated once per [`Integrator`]; the step loop allocates nothing.

use nalgebra::{Cholesky, Const, DMatrix, DVector, Dyn, OMatrix, SMatrix, SVector};
use thiserror::Error;

use crate::basis::FourierBasis;
use crate::system::ControlSystem;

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
}

/// Which integrals beyond q and S an evaluation must carry.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Extras {
    /// S_F and the Lyapunov solution W, for the DC inverse as printed (3.9)/(3.10).
    pub dc_projected: bool,
    /// W_F = ∫ Pᵀ F P dt, for the DC inverse restricted to the basis (3.5).
    pub dc_restricted: bool,
}

type NxS<const N: usize> = OMatrix<f64, Const<N>, Dyn>;

/// Reusable RK4 integrator of the end-point map and its sensitivities for one system, basis
/// and step count. After [`Integrator::evaluate`], the public fields hold the results.
pub struct Integrator<const N: usize, const M: usize, const R: usize> {
    /// The control basis.
    pub basis: FourierBasis,
    /// Number of RK4 steps on [0, T].
    pub steps: usize,
    /// q(t_j) on the grid t_j = jT/N, j = 0..=N.
    pub trajectory: Vec<SVector<f64, N>>,
    /// u(t_j) on the grid.
    pub controls: Vec<SVector<f64, M>>,
    /// y = k(q(T)), the end point K(λ).
    pub output: SVector<f64, R>,
    /// J(λ) = C(T) S(T), r × s (3.3).
    pub jacobian: DMatrix<f64>,
    /// C(T) S_F(T), r × s (only with `Extras::dc_projected`).
    pub jacobian_f: DMatrix<f64>,
    /// The mobility matrix D = C(T) W(T) Cᵀ(T) (3.10) (only with `Extras::dc_projected`).
    pub mobility: SMatrix<f64, R, R>,
    /// W_F = ∫ Pᵀ F P dt, s × s (only with `Extras::dc_restricted`).
    pub metric: DMatrix<f64>,
    // RK4 buffers: value, stage value, stage derivative, weighted sum of derivatives.
    s: [NxS<N>; 4],
    sf: [NxS<N>; 4],
    wr_acc: DMatrix<f64>,
    phi: [Vec<f64>; 3],
}

impl<const N: usize, const M: usize, const R: usize> Integrator<N, M, R> {
    /// Allocates every buffer for `basis` and `steps` RK4 steps.
    pub fn new(basis: FourierBasis, steps: usize) -> Self {
        let s = basis.len();
        let p = basis.per_control();
        let nxs = || NxS::<N>::zeros(s);
        Self {
            basis,
            steps,
            trajectory: Vec::with_capacity(steps + 1),
            controls: Vec::with_capacity(steps + 1),
            output: SVector::zeros(),
            jacobian: DMatrix::zeros(R, s),
            jacobian_f: DMatrix::zeros(R, s),
            mobility: SMatrix::zeros(),
            metric: DMatrix::zeros(s, s),
            s: [nxs(), nxs(), nxs(), nxs()],
            sf: [nxs(), nxs(), nxs(), nxs()],
            wr_acc: DMatrix::zeros(s, s),
            phi: [vec![0.0; p], vec![0.0; p], vec![0.0; p]],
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

    /// Integrates from `q0` with controls P(t)λ, filling the trajectory, K(λ), J(λ) and the
    /// requested extras.
    pub fn evaluate<S: ControlSystem<N, M, R> + ?Sized>(
        &mut self,
        sys: &S,
        q0: &SVector<f64, N>,
        lambda: &DVector<f64>,
        extras: Extras,
    ) -> Result<(), IntegrationError> {
        let h = self.dt();
        let p = self.basis.per_control();
        let basis = self.basis;
        self.trajectory.clear();
        self.controls.clear();
        for m in self.s.iter_mut().chain(self.sf.iter_mut()) {
            m.fill(0.0);
        }
        self.wr_acc.fill(0.0);
        let mut q = *q0;
        let mut wc = SMatrix::<f64, N, N>::zeros();
        // For W_F: the weighted F of the stages at the current grid node, at the midpoint, and
        // at the next node (see `add_weighted_outer`).
        let (mut fw_node, mut fw_mid, mut fw_next) =
            (SMatrix::<f64, M, M>::zeros(), SMatrix::<f64, M, M>::zeros(), SMatrix::<f64, M, M>::zeros());

        basis.phi_into(0.0, &mut self.phi[0]);
        for j in 0..self.steps {
            let t = j as f64 * h;
            basis.phi_into(t + 0.5 * h, &mut self.phi[1]);
            basis.phi_into(t + h, &mut self.phi[2]);
            let [s, s_stage, s_k, s_acc] = &mut self.s;
            let [f, f_stage, f_k, f_acc] = &mut self.sf;
            s_stage.copy_from(s);
            s_acc.fill(0.0);
            if extras.dc_projected {
                f_stage.copy_from(f);
                f_acc.fill(0.0);
            }
            let mut q_stage = q;
            let mut q_acc = SVector::<f64, N>::zeros();
            let mut wc_stage = wc;
            let mut wc_acc = SMatrix::<f64, N, N>::zeros();

            // Classic RK4: nodes 0, ½, ½, 1 and weights 1, 2, 2, 1 (÷ 6).
            for (stage, (node, weight)) in [(0.0, 1.0), (0.5, 2.0), (0.5, 2.0), (1.0, 1.0)].into_iter().enumerate() {
                let phi = &self.phi[match stage {
                    0 => 0,
                    3 => 2,
                    _ => 1,
                }];
                let ts = t + node * h;
                let u = basis.control_from_phi::<M>(lambda, phi);
                if stage == 0 {
                    self.trajectory.push(q);
                    self.controls.push(u);
                }
                let b = sys.g(&q_stage);
                let a = sys.a(&q_stage, &u);
                let dq = b * u;

                // S' = A S + B P(t)
                s_k.gemm(1.0, &a, s_stage, 0.0);
                add_b_p(s_k, &b, phi, p);

                let f_inv = if extras.dc_projected { Some(invert_inertia(sys, &q_stage, ts)?) } else { None };
                let mut dwc = SMatrix::<f64, N, N>::zeros();
                if let Some(f_inv) = f_inv {
                    // S_F' = A S_F + B F⁻¹ P(t);  W' = A W + W Aᵀ + B F⁻¹ Bᵀ
                    let bf = b * f_inv;
                    f_k.gemm(1.0, &a, f_stage, 0.0);
                    add_b_p(f_k, &bf, phi, p);
                    dwc = a * wc_stage + wc_stage * a.transpose() + bf * b.transpose();
                }
                if extras.dc_restricted {
                    // W_F += w · Pᵀ F P, whose block (i, k) is w F_ik φ φᵀ. Stages sharing a φ
                    // (the two midpoints; the step's end and the next step's start) only add
                    // their weighted F here; the outer products are taken once per node below.
                    let fm = sys.inertia(&q_stage) * (weight * h / 6.0);
                    match stage {
                        0 => fw_node += fm,
                        3 => fw_next = fm,
                        _ => fw_mid += fm,
                    }
                }

                q_acc += weight * dq;
                axpy(s_acc, weight, s_k);
                if extras.dc_projected {
                    axpy(f_acc, weight, f_k);
                    wc_acc += weight * dwc;
                }
                if stage < 3 {
                    let next = [0.5, 0.5, 1.0][stage] * h;
                    q_stage = q + next * dq;
                    s_stage.copy_from(s);
                    axpy(s_stage, next, s_k);
                    if extras.dc_projected {
                        f_stage.copy_from(f);
                        axpy(f_stage, next, f_k);
                        wc_stage = wc + next * dwc;
                    }
                }
            }
            q += (h / 6.0) * q_acc;
            axpy(s, h / 6.0, s_acc);
            if extras.dc_projected {
                axpy(f, h / 6.0, f_acc);
                wc += (h / 6.0) * wc_acc;
            }
            if extras.dc_restricted {
                add_weighted_outer::<M>(&mut self.wr_acc, &fw_node, &self.phi[0], p);
                add_weighted_outer::<M>(&mut self.wr_acc, &fw_mid, &self.phi[1], p);
                fw_node = fw_next;
                fw_mid = SMatrix::zeros();
            }
            if !q.iter().all(|v| v.is_finite()) {
                return Err(IntegrationError::NonFinite { t: t + h });
            }
            self.phi.swap(0, 2);
        }
        if extras.dc_restricted {
            add_weighted_outer::<M>(&mut self.wr_acc, &fw_node, &self.phi[0], p);
        }
        let u_end = basis.control_from_phi::<M>(lambda, &self.phi[0]);
        self.trajectory.push(q);
        self.controls.push(u_end);

        let c = sys.c(&q);
        self.output = sys.k(&q);
        self.jacobian.copy_from(&(c * &self.s[0]));
        if extras.dc_projected {
            // The end point itself must be a sample where F is invertible too.
            invert_inertia(sys, &q, self.basis.horizon)?;
            self.jacobian_f.copy_from(&(c * &self.sf[0]));
            self.mobility = c * wc * c.transpose();
        }
        if extras.dc_restricted {
            // Only the upper triangle was accumulated; W_F is symmetric.
            let n = self.metric.nrows();
            for c in 0..n {
                for r in 0..=c {
                    let v = self.wr_acc[(r, c)];
                    self.metric[(r, c)] = v;
                    self.metric[(c, r)] = v;
                }
            }
        }
        let finite = self.output.iter().all(|v| v.is_finite())
            && self.jacobian.iter().all(|v| v.is_finite())
            && (!extras.dc_projected
                || (self.jacobian_f.iter().all(|v| v.is_finite()) && self.mobility.iter().all(|v| v.is_finite())))
            && (!extras.dc_restricted || self.metric.iter().all(|v| v.is_finite()));
        if !finite {
            return Err(IntegrationError::NonFinite { t: self.basis.horizon });
        }
        Ok(())
    }
}

/// y += a·x for equally shaped matrices (nalgebra's `axpy` is for vectors).
fn axpy<const N: usize>(y: &mut NxS<N>, a: f64, x: &NxS<N>) {
    for (yi, xi) in y.as_mut_slice().iter_mut().zip(x.as_slice()) {
        *yi += a * xi;
    }
}

/// k += B P(t): column i·p + l of B P is b_i φ_l.
fn add_b_p<const N: usize, const M: usize>(k: &mut NxS<N>, b: &SMatrix<f64, N, M>, phi: &[f64], p: usize) {
    for i in 0..M {
        let bi = b.column(i);
        for (l, &f) in phi.iter().enumerate() {
            let mut col = k.column_mut(i * p + l);
            col.axpy(f, &bi, 1.0);
        }
    }
}

/// acc += Pᵀ F_w P at one time point, upper triangle only: block (i, k), i ≤ k, of Pᵀ F_w P is
/// F_w[i, k] φ φᵀ, and in the diagonal blocks only the entries a ≤ b are added. `F_w` is
/// symmetric (a weighted sum of symmetric inertias), so the lower triangle follows by symmetry.
/// Column-major: each inner loop runs down one contiguous column segment.
fn add_weighted_outer<const M: usize>(acc: &mut DMatrix<f64>, fw: &SMatrix<f64, M, M>, phi: &[f64], p: usize) {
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

/// F⁻¹(q) by Cholesky, or an error when F is singular to working precision: not positive
/// definite, or its Cholesky factor's diagonal spans more than 1/ε in square.
pub fn invert_inertia<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    q: &SVector<f64, N>,
    t: f64,
) -> Result<SMatrix<f64, M, M>, IntegrationError>
where
    S: ControlSystem<N, M, R> + ?Sized,
{
    let f = sys.inertia(q);
    let singular = || IntegrationError::SingularInertia { t, detail: sys.describe_singular_inertia(q) };
    let chol = Cholesky::new(f).ok_or_else(singular)?;
    let d = chol.l_dirty().diagonal();
    let (lo, hi) = d.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), &v| (lo.min(v.abs()), hi.max(v.abs())));
    // NaN compares as not greater: a NaN factor is singular too.
    if (lo * lo).partial_cmp(&(f64::EPSILON * hi * hi)) != Some(std::cmp::Ordering::Greater) {
        return Err(singular());
    }
    Ok(chol.inverse())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ball::RollingBall;

    fn paper_q0() -> SVector<f64, 5> {
        SVector::<f64, 5>::new(0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_4, 0.0)
    }

    /// A small deterministic pseudo-random sequence (no RNG dependency in unit tests).
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn variational_jacobian_matches_central_differences() {
        let ball = RollingBall::default();
        let basis = FourierBasis::new(2, 2, 2.0);
        let mut it = Integrator::<5, 2, 3>::new(basis, 400);
        let mut seed = 7;
        for _ in 0..5 {
            let lambda = DVector::from_fn(basis.len(), |_, _| lcg(&mut seed));
            it.evaluate(&ball, &paper_q0(), &lambda, Extras::default()).unwrap();
            let j = it.jacobian.clone();
            let eps = 1e-6;
            let mut fd = DMatrix::zeros(3, basis.len());
            for c in 0..basis.len() {
                let mut lp = lambda.clone();
                lp[c] += eps;
                it.evaluate(&ball, &paper_q0(), &lp, Extras::default()).unwrap();
                let yp = it.output;
                let mut lm = lambda.clone();
                lm[c] -= eps;
                it.evaluate(&ball, &paper_q0(), &lm, Extras::default()).unwrap();
                fd.set_column(c, &((yp - it.output) / (2.0 * eps)));
            }
            let rel = (&j - &fd).norm() / j.norm();
            assert!(rel < 1e-6, "relative J vs FD disagreement {rel:e}");
        }
    }

    #[test]
    fn rk4_converges_at_fourth_order() {
        // Halving the step must shrink the end-point error ~16×, against a fine reference.
        let ball = RollingBall::default();
        let basis = FourierBasis::new(2, 2, 2.0);
        let lambda = DVector::from_vec(vec![1.0, 0.3, -0.2, 0.1, 0.0, 0.5, 0.0, 0.4, -0.3, 0.2]);
        let end = |n| {
            let mut it = Integrator::<5, 2, 3>::new(basis, n);
            it.evaluate(&ball, &paper_q0(), &lambda, Extras::default()).unwrap();
            it.trajectory[n]
        };
        let reference = end(4000);
        let e1 = (end(50) - reference).norm();
        let e2 = (end(100) - reference).norm();
        let ratio = e1 / e2;
        assert!(ratio > 12.0 && ratio < 20.0, "RK4 error ratio {ratio}");
    }

    #[test]
    fn restricted_metric_is_the_integral_of_pt_f_p() {
        // Against an independent quadrature: the trapezoid rule over the grid samples of
        // Pᵀ F(q(t)) P, built entry by entry, at a fine step; and exactly symmetric.
        let ball = RollingBall::default();
        let basis = FourierBasis::new(2, 2, 2.0);
        let n = 4000;
        let lambda = DVector::from_vec(vec![1.0, 0.3, -0.2, 0.1, 0.0, 0.5, 0.0, 0.4, -0.3, 0.2]);
        let mut it = Integrator::<5, 2, 3>::new(basis, n);
        it.evaluate(&ball, &paper_q0(), &lambda, Extras { dc_projected: false, dc_restricted: true }).unwrap();
        let (s, p) = (basis.len(), basis.per_control());
        let mut reference = DMatrix::<f64>::zeros(s, s);
        let mut phi = vec![0.0; p];
        for (j, q) in it.trajectory.iter().enumerate() {
            let w = if j == 0 || j == n { 0.5 } else { 1.0 } * it.dt();
            basis.phi_into(it.time(j), &mut phi);
            let f = ball.inertia(q);
            for r in 0..s {
                for c in 0..s {
                    reference[(r, c)] += w * f[(r / p, c / p)] * phi[r % p] * phi[c % p];
                }
            }
        }
        let rel = (&it.metric - &reference).norm() / reference.norm();
        assert!(rel < 1e-6, "W_F vs trapezoid: relative difference {rel:e}");
        assert_eq!(it.metric, it.metric.transpose());
    }

    #[test]
    fn singular_inertia_is_an_error_not_a_nan() {
        let ball = RollingBall::default();
        let basis = FourierBasis::new(2, 2, 2.0);
        let mut it = Integrator::<5, 2, 3>::new(basis, 100);
        let q0 = SVector::<f64, 5>::zeros(); // q4 = 0: on the North Pole
        let err = it
            .evaluate(&ball, &q0, &basis.paper_lambda0(), Extras { dc_projected: true, dc_restricted: false })
            .unwrap_err();
        assert!(matches!(err, IntegrationError::SingularInertia { t, .. } if t == 0.0), "{err}");
        // The plain Jacobian needs no F⁻¹ and still works there.
        it.evaluate(&ball, &q0, &basis.paper_lambda0(), Extras::default()).unwrap();
    }
}
