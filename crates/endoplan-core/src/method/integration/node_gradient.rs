//! The watched margin at every RK4 stage sample, and the gradient of the watched margin at one node of the path, ∂m(q(t_j))/∂λ, by the discrete
//! adjoint of the forward pass from node j back to t = 0: the costate starts at ∇m(q_j)ᵀ and is
//! carried through the transposed RK4 stages of steps j − 1, …, 0 as [`super::Integrator::backward`]
//! carries Λ, and each stage's share g_iᵀB_i is spread over the basis functions of its time
//! point. It is the exact derivative of the discrete m(q_j(λ)) (unit test against central
//! differences). The pole guard's sliding flow needs it for the margin it holds
//! ([`crate::method::theta_step::adaptive`]).

use nalgebra::{DVector, SMatrix};

use super::{Integrator, B};
use crate::model::{SpeedHooks, WatchedSet};

impl<const N: usize, const M: usize, const R: usize> Integrator<N, M, R> {
    /// The watched margin at every RK4 stage sample of the last forward pass: stage i of step j
    /// at index 4j + i, the end point at 4N (empty for a system without a watched set). These are
    /// the samples where the backward pass takes F⁻¹ and log m².
    pub fn stage_margins<S: SpeedHooks<N, M, R> + ?Sized>(&self, sys: &S) -> Vec<f64> {
        let mut out = Vec::new();
        self.stage_margins_into(sys, &mut out);
        out
    }

    /// [`Self::stage_margins`] written into `out` (cleared first, its capacity reused).
    pub fn stage_margins_into<S: SpeedHooks<N, M, R> + ?Sized>(&self, sys: &S, out: &mut Vec<f64>) {
        out.clear();
        let Some(w) = sys.watched() else { return };
        if self.trajectory.len() != self.steps + 1 {
            return;
        }
        out.reserve(4 * self.steps + 1);
        for (qs, gs) in self.stages.iter().zip(&self.stage_g).take(self.steps) {
            for i in 0..4 {
                out.push(w.margin_given_g(&qs[i], &gs[i]).0);
            }
        }
        out.push(w.margin_given_g(&self.trajectory[self.steps], &self.g_end).0);
    }

    /// ∂m(q(t_j))/∂λ over the last forward pass (None for a system without a watched set or a
    /// node past the path's end).
    pub fn node_margin_gradient<S: SpeedHooks<N, M, R> + ?Sized>(&self, sys: &S, j: usize) -> Option<DVector<f64>> {
        let w = sys.watched()?;
        let q = self.trajectory.get(j)?;
        let h = self.dt();
        let p = self.basis.per_control();
        let mut lam: SMatrix<f64, 1, N> = w.margin_given_g(q, self.node_g(j)).1.transpose();
        let mut grad: DVector<f64> = DVector::zeros(self.basis.len());
        // grad[c·p + l] += gb_c φ_l, walking control c's block of p entries (no indexing).
        let mut spread = |gb: SMatrix<f64, 1, M>, phi: &[f64]| {
            for (gc, block) in gb.iter().zip(grad.as_mut_slice().chunks_exact_mut(p)) {
                for (x, f) in block.iter_mut().zip(phi) {
                    *x += gc * f;
                }
            }
        };
        for jj in (0..j).rev() {
            let us = [self.controls[jj], self.mid_controls[jj], self.mid_controls[jj], self.controls[jj + 1]];
            let next = lam;
            let mut z = SMatrix::<f64, 1, N>::zeros();
            for i in (0..4).rev() {
                let w = h * B[i];
                let coupling = [0.5, 0.5, 1.0, 0.0][i] * h;
                let (qi, b) = (&self.stages[jj][i], &self.stage_g[jj][i]);
                let g = if i == 3 { w * next } else { w * next + coupling * z };
                z = sys.costate_times_a(qi, b, &us[i], &g);
                lam += z;
                let phi = match i {
                    0 => self.phi_node(jj),
                    3 => self.phi_node(jj + 1),
                    _ => self.phi_midpoint(jj),
                };
                spread(sys.costate_times_g(b, &g), phi);
            }
        }
        grad.iter().all(|v: &f64| v.is_finite()).then_some(grad)
    }
}
