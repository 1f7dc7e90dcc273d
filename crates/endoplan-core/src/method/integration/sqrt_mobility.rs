//! The square-root form of the mobility matrix (3.10): D = Z Zᵀ, with one block of columns
//! z_i = g_iᵀ B_i L_i / √(h b_i) per RK4 stage (L_i L_iᵀ = F_i⁻¹) — the columns
//! √w_j C Φ(T, t_j) B_j F_j^-½ of the quadrature [`super::Integrator::backward`] sums — and the
//! triangular factor R of a Householder QR of Zᵀ, so that D = RᵀR without D being formed.
//!
//! Forming D rounds each entry to ε‖D‖: where D has a direction of size 1e16 times the others
//! that is not aligned with an axis (equilibration cannot take it out), the small directions
//! are lost. The QR of Zᵀ is backward stable in Z, which perturbs D's small eigenvalues only by
//! about ε√cond(D) relative: at cond(D) = 1e16, 1e-8 (unit test in [`crate::method::inverse::sqrt`]).
//!
//! It is computed only where the equilibrated Cholesky factorisation of D may fail (a cheap
//! bound on its condition number passes [`super::ROOT_CONDITION`], see
//! [`crate::numerics::spd::equilibrated_condition_bound`]), by one more sweep of the costate
//! over the stored forward pass.

use nalgebra::{Cholesky, DMatrix, SMatrix};

use super::{IntegrationError, Integrator, B};
use crate::model::SpeedHooks;

impl<const N: usize, const M: usize, const R: usize> Integrator<N, M, R> {
    /// The upper-triangular R (r × r) with D = RᵀR, from the QR factorisation of Zᵀ, over the last
    /// forward pass (the costate swept again as [`Self::backward`] does, Λ only).
    pub fn compute_mobility_root<S: SpeedHooks<N, M, R> + ?Sized>(
        &self,
        sys: &S,
    ) -> Result<DMatrix<f64>, IntegrationError> {
        let h = self.dt();
        let mut lam = sys.c(&self.trajectory[self.steps]);
        let mut zt = DMatrix::<f64>::zeros(4 * self.steps * M, R);
        let mut row = 0;
        for j in (0..self.steps).rev() {
            let us = [self.controls[j], self.mid_controls[j], self.mid_controls[j], self.controls[j + 1]];
            let next = lam;
            let mut z = SMatrix::<f64, R, N>::zeros();
            for i in (0..4).rev() {
                let w = h * B[i];
                let coupling = [0.5, 0.5, 1.0, 0.0][i] * h;
                let (qi, b) = (&self.stages[j][i], &self.stage_g[j][i]);
                let g = if i == 3 { w * next } else { w * next + coupling * z };
                z = sys.costate_times_a(qi, b, &us[i], &g);
                lam += z;
                let singular = || self.first_singular_inertia(sys, j, i);
                let f_inv = sys.inertia_inverse(qi, b).ok_or_else(singular)?;
                let l = Cholesky::new(f_inv).ok_or_else(singular)?.unpack();
                let block = sys.costate_times_g(b, &g) * l * (1.0 / w.sqrt());
                for c in 0..M {
                    for r in 0..R {
                        zt[(row, r)] = block[(r, c)];
                    }
                    row += 1;
                }
            }
        }
        if !zt.iter().all(|v| v.is_finite()) {
            return Err(IntegrationError::NonFinite { t: 0.0 });
        }
        Ok(zt.qr().r())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::basis::FourierBasis;
    use crate::method::integration::mobility_may_need_root as may_need_root;
    use crate::method::integration::Extras;
    use crate::systems::ball::RollingBall;
    use nalgebra::{DVector, SVector};

    #[test]
    fn the_root_reproduces_the_quadrature_of_d() {
        let basis = FourierBasis::new(2, 2, 2.0);
        let mut it = Integrator::<5, 2, 3>::new(basis, 400);
        let q0 = SVector::<f64, 5>::new(0.0, 0.0, 0.0, 1.1, 0.0);
        let lambda = DVector::from_vec(vec![1.0, 0.2, -0.1, 0.05, 0.1, 0.3, -0.2, 0.1, 0.0, -0.1]);
        let ball = RollingBall::default();
        it.evaluate(&ball, &q0, &lambda, Extras { mobility: true, ..Extras::default() }).unwrap();
        let r = it.compute_mobility_root(&ball).unwrap();
        let d = DMatrix::from_column_slice(3, 3, it.mobility.as_slice());
        let rel = (r.transpose() * &r - &d).norm() / d.norm();
        assert!(rel < 1e-12, "RᵀR vs D: relative difference {rel:e}");
        assert!(!may_need_root(&it.mobility), "a well-conditioned D needs no root");
    }

    #[test]
    fn the_condition_bound_flags_a_misaligned_spike() {
        let v = SVector::<f64, 3>::new(0.48, 0.6, 0.64);
        let a = SMatrix::<f64, 3, 3>::new(2.0, 0.3, -0.2, 0.3, 1.5, 0.1, -0.2, 0.1, 1.0);
        assert!(!may_need_root(&a));
        assert!(may_need_root(&(a + 1e16 * v * v.transpose())));
        assert!(may_need_root(&SMatrix::<f64, 3, 3>::zeros()));
    }
}
