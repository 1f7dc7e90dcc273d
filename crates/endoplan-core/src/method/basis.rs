//! The control basis: truncated Fourier series on [0, T] (Section 4),
//!
//! u_i(t) = λ_{i,0} + Σ_{k=1..h} (λ_{i,2k−1} sin kωt + λ_{i,2k} cos kωt),   ω = 2π/T,
//!
//! with λ stacking the controls' blocks (all of u1's 2h+1 coefficients, then u2's, …), so
//! u(t) = P(t) λ with P(t) = blockdiag(φ(t)ᵀ, …, φ(t)ᵀ) and
//! φ(t) = (1, sin ωt, cos ωt, …, sin hωt, cos hωt).

use nalgebra::{DMatrix, DVector, SVector};

/// A truncated Fourier basis for `m` controls with harmonics up to order `h` on [0, T].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FourierBasis {
    /// Number of controls m.
    pub controls: usize,
    /// Highest harmonic h.
    pub harmonics: usize,
    /// Horizon T.
    pub horizon: f64,
}

impl FourierBasis {
    /// A basis for `controls` controls, harmonics up to `harmonics`, on [0, `horizon`].
    pub fn new(controls: usize, harmonics: usize, horizon: f64) -> Self {
        Self { controls, harmonics, horizon }
    }

    /// Functions per control, 2h + 1.
    #[inline]
    pub fn per_control(&self) -> usize {
        2 * self.harmonics + 1
    }

    /// Number of parameters s = m(2h + 1).
    #[inline]
    pub fn len(&self) -> usize {
        self.controls * self.per_control()
    }

    /// Always false: a basis has at least the constant term.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// ω = 2π/T.
    #[inline]
    pub fn omega(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.horizon
    }

    /// Writes φ(t) = (1, sin ωt, cos ωt, …, sin hωt, cos hωt) into `out` (length 2h+1).
    pub fn phi_into(&self, t: f64, out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.per_control());
        out[0] = 1.0;
        let (s1, c1) = (self.omega() * t).sin_cos();
        // sin/cos of kωt by the angle-addition recurrence: no trig calls past k = 1.
        let (mut s, mut c) = (s1, c1);
        for k in 1..=self.harmonics {
            out[2 * k - 1] = s;
            out[2 * k] = c;
            let (sn, cn) = (s * c1 + c * s1, c * c1 - s * s1);
            s = sn;
            c = cn;
        }
    }

    /// u(t) = P(t) λ for `M` controls, with φ(t) already in `phi`.
    #[inline]
    pub fn control_from_phi<const M: usize>(&self, lambda: &DVector<f64>, phi: &[f64]) -> SVector<f64, M> {
        let p = self.per_control();
        let mut u = SVector::<f64, M>::zeros();
        for i in 0..M {
            let block = &lambda.as_slice()[i * p..(i + 1) * p];
            u[i] = block.iter().zip(phi).map(|(l, f)| l * f).sum();
        }
        u
    }

    /// u(t) = P(t) λ.
    pub fn control<const M: usize>(&self, lambda: &DVector<f64>, t: f64) -> SVector<f64, M> {
        let mut phi = vec![0.0; self.per_control()];
        self.phi_into(t, &mut phi);
        self.control_from_phi(lambda, &phi)
    }

    /// The Gram matrix G0 = ∫₀ᵀ Pᵀ(t) P(t) dt by composite Simpson's rule on the RK4 grid of
    /// `steps` steps (the rule RK4 applies to an integrand of t alone), so that projections onto
    /// the basis computed on that grid are consistent with it.
    pub fn gram(&self, steps: usize) -> DMatrix<f64> {
        let p = self.per_control();
        let h = self.horizon / steps as f64;
        let mut g = DMatrix::<f64>::zeros(p, p);
        let mut phi = vec![0.0; p];
        for j in 0..steps {
            let t0 = j as f64 * h;
            for (t, w) in [(t0, 1.0), (t0 + 0.5 * h, 4.0), (t0 + h, 1.0)] {
                self.phi_into(t, &mut phi);
                for a in 0..p {
                    for b in 0..p {
                        g[(a, b)] += w * h / 6.0 * phi[a] * phi[b];
                    }
                }
            }
        }
        let mut full = DMatrix::<f64>::zeros(self.len(), self.len());
        for i in 0..self.controls {
            full.view_mut((i * p, i * p), (p, p)).copy_from(&g);
        }
        full
    }

    /// The paper's initial guess read as (1, 0, …, 0) of the basis' length: u1 ≡ 1, u2 ≡ 0.
    pub fn paper_lambda0(&self) -> DVector<f64> {
        let mut l = DVector::zeros(self.len());
        l[0] = 1.0;
        l
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phi_recurrence_matches_direct_trig() {
        let b = FourierBasis::new(2, 5, 2.0);
        let mut phi = vec![0.0; b.per_control()];
        for &t in &[0.0, 0.13, 0.77, 1.5, 2.0] {
            b.phi_into(t, &mut phi);
            for k in 1..=5 {
                let a = k as f64 * b.omega() * t;
                assert!((phi[2 * k - 1] - a.sin()).abs() < 1e-13);
                assert!((phi[2 * k] - a.cos()).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn gram_is_the_analytic_fourier_gram() {
        // ∫ 1 = T, ∫ sin² = ∫ cos² = T/2, all cross terms vanish on a full period.
        let b = FourierBasis::new(2, 2, 2.0);
        let g = b.gram(200);
        for i in 0..b.len() {
            for j in 0..b.len() {
                let want = if i != j {
                    0.0
                } else if i % b.per_control() == 0 {
                    2.0
                } else {
                    1.0
                };
                assert!((g[(i, j)] - want).abs() < 1e-9, "G0[{i},{j}] = {}", g[(i, j)]);
            }
        }
    }

    #[test]
    fn control_stacks_blocks_per_control() {
        let b = FourierBasis::new(2, 2, 2.0);
        let mut l = DVector::zeros(10);
        l[0] = 1.0; // u1 constant
        l[5 + 1] = 2.0; // u2 = 2 sin ωt
        let u = b.control::<2>(&l, 0.5);
        assert!((u[0] - 1.0).abs() < 1e-15);
        assert!((u[1] - 2.0 * (b.omega() * 0.5).sin()).abs() < 1e-15);
    }
}
