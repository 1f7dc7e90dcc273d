//! The reference: J and C·S_F by forward sensitivities, the classic way, kept to check the
//! adjoint ([`super::Integrator`]) against and to measure it by (`cargo bench`).
//!
//! Along with q' = G(q)P(t)λ one RK4 carries
//! - S' = A S + B P,  S(0) = 0: the sensitivity S(t) = ∂q(t)/∂λ, so J(λ) = C(T) S(T) (3.3);
//! - S_F' = A S_F + B F⁻¹ P, S_F(0) = 0, so that S_F(T)ᵀCᵀ = ∫₀ᵀ Pᵀ F⁻¹ Bᵀ Φᵀ(T,t) dt Cᵀ;
//! - W_F = ∫₀ᵀ Pᵀ F(q) P dt on the RK4 stages.
//!
//! S is n × s and rides through every RK4 stage, which is what makes this several times dearer
//! than the adjoint's n × r costate.

use nalgebra::{Const, DMatrix, DVector, Dyn, OMatrix, SMatrix, SVector};

use super::{add_weighted_outer, invert_inertia, symmetrize_from_upper, Extras, IntegrationError};
use crate::method::basis::FourierBasis;
use crate::model::ControlSystem;

type NxS<const N: usize> = OMatrix<f64, Const<N>, Dyn>;

/// Reusable forward-sensitivity RK4 for one system, basis and step count. After
/// [`ForwardSensitivity::evaluate`], the public fields hold the results.
pub struct ForwardSensitivity<const N: usize, const M: usize, const R: usize> {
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
    /// C(T) S_F(T), r × s (only with `Extras::mobility`).
    pub jacobian_f: DMatrix<f64>,
    /// W_F = ∫ Pᵀ F P dt, s × s (only with `Extras::control_metric`).
    pub metric: DMatrix<f64>,
    // RK4 buffers: value, stage value, stage derivative, weighted sum of derivatives.
    s: [NxS<N>; 4],
    sf: [NxS<N>; 4],
    wr_acc: DMatrix<f64>,
    phi: [Vec<f64>; 3],
}

impl<const N: usize, const M: usize, const R: usize> ForwardSensitivity<N, M, R> {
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
        let p = self.basis.per_control();
        let basis = self.basis;
        self.trajectory.clear();
        self.controls.clear();
        for m in self.s.iter_mut().chain(self.sf.iter_mut()) {
            m.fill(0.0);
        }
        self.wr_acc.fill(0.0);
        let mut q = *q0;
        // For W_F: the weighted F of the stages at the current grid node, at the midpoint, and
        // at the next node (see `add_weighted_outer`).
        let mut fw = [SMatrix::<f64, M, M>::zeros(); 3];

        basis.phi_into(0.0, &mut self.phi[0]);
        for j in 0..self.steps {
            q = self.step(sys, j, q, lambda, extras, &mut fw)?;
        }
        if extras.control_metric {
            add_weighted_outer::<M>(&mut self.wr_acc, &fw[0], &self.phi[0], p);
        }
        self.finish(sys, q, lambda, extras)
    }

    /// One RK4 step j from q of the state and its sensitivities; `fw` holds W_F's weighted F at
    /// the step's start node, its midpoint and its end node (see `add_weighted_outer`).
    fn step<S: ControlSystem<N, M, R> + ?Sized>(
        &mut self,
        sys: &S,
        j: usize,
        mut q: SVector<f64, N>,
        lambda: &DVector<f64>,
        extras: Extras,
        fw: &mut [SMatrix<f64, M, M>; 3],
    ) -> Result<SVector<f64, N>, IntegrationError> {
        let h = self.dt();
        let basis = self.basis;
        let t = j as f64 * h;
        basis.phi_into(t + 0.5 * h, &mut self.phi[1]);
        basis.phi_into(t + h, &mut self.phi[2]);
        let [s, s_stage, s_k, s_acc] = &mut self.s;
        let [f, f_stage, f_k, f_acc] = &mut self.sf;
        s_stage.copy_from(s);
        s_acc.fill(0.0);
        if extras.mobility {
            f_stage.copy_from(f);
            f_acc.fill(0.0);
        }
        let mut q_stage = q;
        let mut q_acc = SVector::<f64, N>::zeros();

        // Classic RK4: nodes 0, ½, ½, 1 and weights 1, 2, 2, 1 (÷ 6).
        for (stage, (node, weight)) in [(0.0, 1.0), (0.5, 2.0), (0.5, 2.0), (1.0, 1.0)].into_iter().enumerate() {
            let phi = &self.phi[[0, 1, 1, 2][stage]];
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
            variational(s_k, &a, s_stage, &b, phi);
            if extras.mobility {
                // S_F' = A S_F + B F⁻¹ P(t)
                let bf = b * invert_inertia(sys, &q_stage, ts)?;
                variational(f_k, &a, f_stage, &bf, phi);
            }
            if extras.control_metric {
                // W_F += w·PᵀFP: here only the weighted F of the stages sharing a φ; the outer
                // products (block (i, k) is w F_ik φφᵀ) are taken once per time point below.
                fw[[0, 1, 1, 2][stage]] += sys.inertia(&q_stage) * (weight * h / 6.0);
            }

            q_acc += weight * dq;
            axpy(s_acc, weight, s_k);
            if extras.mobility {
                axpy(f_acc, weight, f_k);
            }
            if stage < 3 {
                let next = [0.5, 0.5, 1.0][stage] * h;
                q_stage = q + next * dq;
                stage_value(s_stage, s, next, s_k);
                if extras.mobility {
                    stage_value(f_stage, f, next, f_k);
                }
            }
        }
        q += (h / 6.0) * q_acc;
        self.end_step(extras, fw);
        if !q.iter().all(|v| v.is_finite()) {
            return Err(IntegrationError::NonFinite { t: t + h });
        }
        Ok(q)
    }

    /// The end of a step: S (and S_F) += (h/6) Σ w_i K_i from their weighted stage sums, W_F's
    /// outer products of the step's start node and midpoint, and φ of the next step's start node
    /// (the end node's).
    fn end_step(&mut self, extras: Extras, fw: &mut [SMatrix<f64, M, M>; 3]) {
        let h = self.dt();
        let p = self.basis.per_control();
        let [s, _, _, s_acc] = &mut self.s;
        axpy(s, h / 6.0, s_acc);
        if extras.mobility {
            let [f, _, _, f_acc] = &mut self.sf;
            axpy(f, h / 6.0, f_acc);
        }
        if extras.control_metric {
            add_weighted_outer::<M>(&mut self.wr_acc, &fw[0], &self.phi[0], p);
            add_weighted_outer::<M>(&mut self.wr_acc, &fw[1], &self.phi[1], p);
            *fw = [fw[2], SMatrix::zeros(), SMatrix::zeros()];
        }
        self.phi.swap(0, 2);
    }

    /// The end point: the last sample, K(λ) = k(q(T)), J = C S(T), C S_F(T) and W_F.
    fn finish<S: ControlSystem<N, M, R> + ?Sized>(
        &mut self,
        sys: &S,
        q: SVector<f64, N>,
        lambda: &DVector<f64>,
        extras: Extras,
    ) -> Result<(), IntegrationError> {
        let u_end = self.basis.control_from_phi::<M>(lambda, &self.phi[0]);
        self.trajectory.push(q);
        self.controls.push(u_end);

        let c = sys.c(&q);
        self.output = sys.k(&q);
        self.jacobian.copy_from(&(c * &self.s[0]));
        if extras.mobility {
            // The end point itself must be a sample where F is invertible too.
            invert_inertia(sys, &q, self.basis.horizon)?;
            self.jacobian_f.copy_from(&(c * &self.sf[0]));
        }
        if extras.control_metric {
            // Only the upper triangle was accumulated; W_F is symmetric.
            self.metric.copy_from(&self.wr_acc);
            symmetrize_from_upper(&mut self.metric);
        }
        let finite = self.output.iter().all(|v| v.is_finite())
            && self.jacobian.iter().all(|v| v.is_finite())
            && (!extras.mobility || self.jacobian_f.iter().all(|v| v.is_finite()))
            && (!extras.control_metric || self.metric.iter().all(|v| v.is_finite()));
        if !finite {
            return Err(IntegrationError::NonFinite { t: self.basis.horizon });
        }
        Ok(())
    }
}

/// k = A S + B P(t), the right-hand side of the variational equation at one stage.
fn variational<const N: usize, const M: usize>(
    k: &mut NxS<N>,
    a: &SMatrix<f64, N, N>,
    s: &NxS<N>,
    b: &SMatrix<f64, N, M>,
    phi: &[f64],
) {
    k.gemm(1.0, a, s, 0.0);
    add_b_p(k, b, phi, phi.len());
}

/// The next stage's value: y = base + c·k.
fn stage_value<const N: usize>(y: &mut NxS<N>, base: &NxS<N>, c: f64, k: &NxS<N>) {
    y.copy_from(base);
    axpy(y, c, k);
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
