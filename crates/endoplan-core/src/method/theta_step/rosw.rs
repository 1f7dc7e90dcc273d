//! ROS34PW2 (Rang & Angermann 2005), the linearly implicit step across the guarded flow's stiff
//! layer ([`super::stiff`]): a four-stage Rosenbrock-W method of order 3 for any approximation A
//! of the field's Jacobian, with an embedded solution of order 2, L-stable and stiffly accurate
//! (b_i = α_4i + γ_4i). For the flow dλ/dη = f(λ) and a step of Δη = h,
//!
//! (I − γhA) k_i = f(λ_n + h Σ_{j<i} α_ij k_j) + hA Σ_{j<i} γ_ij k_j,  i = 1 … 4,
//! λ_{n+1} = λ_n + h Σ b_i k_i,  error estimate h Σ (b_i − b̂_i) k_i,
//!
//! with the stiff layer's low-rank A ([`Model`], `stiff::StiffMode`), so that every (I − γhA)
//! solve is a Woodbury update and A·v a few dot products. Measured on the capped guarded runs of
//! issue 24 (docs/theta-flow.md): where the flow slides along the pole at |f| ≈ 10²–10³ per
//! unit η, the second-order ROS2 took Δη ≈ 4e-9–1e-5 at RTOL 1e-8, its first-order estimate
//! bound by the fast motion; this step's second-order estimate allows far longer ones.

use nalgebra::DVector;

/// The model A of the field's Jacobian that a Rosenbrock-W step uses.
pub(crate) trait Model {
    /// (I − γhA)⁻¹ b for `gamma_h` = γh.
    fn solve(&self, b: &DVector<f64>, gamma_h: f64) -> DVector<f64>;
    /// A v.
    fn apply(&self, v: &DVector<f64>) -> DVector<f64>;
}

/// γ, the diagonal of ROS34PW2's stage matrix.
pub(crate) const GAMMA: f64 = 4.358_665_215_084_59e-1;
/// α_ij (j < i), the stage points.
const ALPHA: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [8.717_330_430_169_18e-1, 0.0, 0.0],
    [8.445_706_001_536_942e-1, -1.129_906_423_648_418_5e-1, 0.0],
    [0.0, 0.0, 1.0],
];
/// γ_ij (j < i), the Jacobian couplings.
const COUPLING: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [-8.717_330_430_169_18e-1, 0.0, 0.0],
    [-9.033_805_701_304_408e-1, 5.418_067_238_809_533e-2, 0.0],
    [2.421_238_070_609_534_6e-1, -1.223_250_583_904_514_7, 5.452_602_553_351_021e-1],
];
/// b_i, the solution of order 3.
const B: [f64; 4] = [2.421_238_070_609_534_6e-1, -1.223_250_583_904_514_7, 1.545_260_255_335_102, GAMMA];
/// b̂_i, the embedded solution of order 2.
const B_HAT: [f64; 4] = [3.781_090_314_581_937e-1, -9.604_229_221_242_318e-2, 0.5, 2.179_332_607_542_295e-1];
/// The controller's exponent: 1/(q + 1) for the estimate's order q = 2.
pub(crate) const EXPONENT: f64 = 1.0 / 3.0;

/// One ROS34PW2 step of Δη = `h` from `y` (where the field is `f0`) with the model `mode`:
/// (λ_{n+1}, the error estimate). `field` evaluates f at the stage points 2 … 4; its error ends
/// the step.
pub(crate) fn step<E>(
    y: &DVector<f64>,
    f0: DVector<f64>,
    h: f64,
    mode: &impl Model,
    mut field: impl FnMut(&DVector<f64>) -> Result<DVector<f64>, E>,
) -> Result<(DVector<f64>, DVector<f64>), E> {
    let mut k: Vec<DVector<f64>> = Vec::with_capacity(4);
    for i in 0..4 {
        let f = if i == 0 {
            f0.clone()
        } else {
            let mut point = y.clone();
            for (a, kj) in ALPHA[i].iter().zip(&k) {
                if *a != 0.0 {
                    point.axpy(h * a, kj, 1.0);
                }
            }
            field(&point)?
        };
        let mut coupled = DVector::zeros(y.len());
        for (c, kj) in COUPLING[i].iter().zip(&k) {
            coupled.axpy(*c, kj, 1.0);
        }
        let rhs = f + mode.apply(&coupled) * h;
        k.push(mode.solve(&rhs, GAMMA * h));
    }
    let mut next = y.clone();
    let mut estimate = DVector::zeros(y.len());
    for (i, ki) in k.iter().enumerate() {
        next.axpy(h * B[i], ki, 1.0);
        estimate.axpy(h * (B[i] - B_HAT[i]), ki, 1.0);
    }
    Ok((next, estimate))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A = −μ n ĝᵀ with ĝᵀn = 1, solved by Sherman–Morrison.
    struct RankOne {
        n: DVector<f64>,
        g_hat: DVector<f64>,
        mu: f64,
    }

    impl Model for RankOne {
        fn solve(&self, b: &DVector<f64>, gamma_h: f64) -> DVector<f64> {
            let a = gamma_h * self.mu;
            b - &self.n * (a / (1.0 + a) * self.g_hat.dot(b))
        }
        fn apply(&self, v: &DVector<f64>) -> DVector<f64> {
            &self.n * (-self.mu * self.g_hat.dot(v))
        }
    }

    /// γ of ROS2 (Verwer, Spee, Blom & Hundsdorfer 1999), the stiff layer's step before this one.
    const ROS2_GAMMA: f64 = 1.0 + std::f64::consts::FRAC_1_SQRT_2;

    #[derive(Clone, Copy)]
    enum Method {
        Ros34pw2,
        Ros2,
    }

    /// The coefficients against the order conditions of a Rosenbrock-W method (Hairer & Wanner
    /// IV.7, with α_i = Σ_j α_ij, β'_i = Σ_j (α_ij + γ_ij)): Σb = 1, Σbα = 1/2, Σbβ' = 1/2 − γ,
    /// Σbα² = 1/3, Σ_ij b_i α_ij α_j = 1/6; b̂ of order 2; stiffly accurate b_i = α_4i + γ_4i.
    #[test]
    fn the_coefficients_satisfy_the_order_conditions() {
        let alpha = |i: usize| ALPHA[i].iter().sum::<f64>();
        let beta = |i: usize| alpha(i) + COUPLING[i].iter().sum::<f64>();
        let dot = |w: &[f64; 4], g: &dyn Fn(usize) -> f64| (0..4).map(|i| w[i] * g(i)).sum::<f64>();
        for (w, third) in [(&B, true), (&B_HAT, false)] {
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            assert!((dot(w, &alpha) - 0.5).abs() < 1e-14);
            assert!((dot(w, &beta) - (0.5 - GAMMA)).abs() < 1e-14);
            let o3a = dot(w, &|i| alpha(i) * alpha(i)) - 1.0 / 3.0;
            let o3w = dot(w, &|i| (0..3).map(|j| ALPHA[i][j] * alpha(j)).sum::<f64>()) - 1.0 / 6.0;
            assert_eq!(o3a.abs() < 1e-14 && o3w.abs() < 1e-14, third);
        }
        for j in 0..3 {
            assert!((B[j] - (ALPHA[3][j] + COUPLING[3][j])).abs() < 1e-15);
        }
        assert!((B[3] - GAMMA).abs() < 1e-16);
    }

    /// The toy flow y₁' = −μ(y₁ − sin y₂) + cos y₂, y₂' = 1, whose solution from
    /// y₁ = sin y₂ is y₁ = sin y₂ for every μ (Prothero & Robinson's test, made autonomous),
    /// integrated over η ∈ [0, 1] in `n` steps: the error |y₁ − sin y₂| at the end. The model
    /// is the Jacobian's stiff row, A = −μ e₁ ĝᵀ with ĝ = (1, −cos y₂ + sin y₂/μ) (exact), or
    /// A = 0 (`exact` false), by `method`.
    fn toy_error(method: Method, mu: f64, n: usize, exact: bool) -> f64 {
        let f = |y: &DVector<f64>| DVector::from_vec(vec![-mu * (y[0] - y[1].sin()) + y[1].cos(), 1.0]);
        let mut y = DVector::from_vec(vec![0.3_f64.sin(), 0.3]);
        let h = 1.0 / n as f64;
        for _ in 0..n {
            let g = DVector::from_vec(vec![1.0, -y[1].cos() + y[1].sin() / mu]);
            let e1 = DVector::from_vec(vec![1.0, 0.0]);
            let mode = RankOne { n: e1, g_hat: g, mu: if exact { mu } else { 0.0 } };
            let f0 = f(&y);
            y = match method {
                Method::Ros34pw2 => step(&y, f0, h, &mode, |p| Ok::<_, ()>(f(p))).expect("no error").0,
                Method::Ros2 => {
                    // ROS2 with the same model: (I − γhA)k₁ = f(y), (I − γhA)k₂ = f(y + hk₁) − 2k₁,
                    // y + h(3k₁ + k₂)/2.
                    let k1 = mode.solve(&f0, ROS2_GAMMA * h);
                    let k2 = mode.solve(&(f(&(&y + &k1 * h)) - &k1 * 2.0), ROS2_GAMMA * h);
                    &y + (&k1 * 1.5 + &k2 * 0.5) * h
                }
            };
        }
        (y[0] - y[1].sin()).abs()
    }

    #[test]
    fn it_is_third_order_with_any_jacobian_model() {
        // Non-stiff (μ = 1): halving the step divides the error by 8, with the exact Jacobian
        // and with A = 0 (the W-method's property: the order does not need the Jacobian).
        for exact in [true, false] {
            let e: Vec<f64> = [10, 20, 40, 80].iter().map(|&n| toy_error(Method::Ros34pw2, 1.0, n, exact)).collect();
            for w in e.windows(2) {
                let ratio = w[0] / w[1];
                assert!((7.0..9.0).contains(&ratio), "exact {exact}: errors {e:?}");
            }
        }
    }

    #[test]
    fn it_follows_the_slow_manifold_where_the_flow_is_stiff() {
        // μ = 1e8 and Δη = 0.1 … 0.025 (Δημ ≥ 2.5e6): ROS34PW2 stays within 1e-11 of the
        // manifold y₁ = sin y₂; the second-order ROS2 with the same model errs by about 1e-4 to
        // 3e-3 (its error falls like Δη²), which is what bound its steps in the layer.
        for n in [10, 20, 40] {
            let e = toy_error(Method::Ros34pw2, 1e8, n, true);
            let ros2 = toy_error(Method::Ros2, 1e8, n, true);
            assert!(e < 1e-11, "n = {n}: error {e:e}");
            assert!(ros2 > 1e-4, "n = {n}: ROS2 error {ros2:e}");
        }
    }

    #[test]
    fn it_is_l_stable_in_the_stiff_mode() {
        // y' = −μy with the exact model: the amplification R(z), z = Δημ, is below 1 for every
        // z > 0, tends to 0 as z → ∞ (L-stability), and is exp(−z) + O(z⁴) for small z.
        let amplification = |z: f64| {
            let mode = RankOne { n: DVector::from_element(1, 1.0), g_hat: DVector::from_element(1, 1.0), mu: 1.0 };
            let y = DVector::from_element(1, 1.0);
            let (next, _) = step(&y, -&y, z, &mode, |p| Ok::<_, ()>(-p)).expect("no error");
            next[0]
        };
        for z in [1e-1, 1.0, 10.0, 1e3, 1e6] {
            assert!(amplification(z).abs() < 1.0, "z = {z}");
        }
        assert!(amplification(1e8).abs() < 1e-6);
        let error = |z: f64| (amplification(z) - (-z).exp()).abs();
        for z in [0.05_f64, 0.025, 0.0125] {
            let ratio = error(z) / error(z / 2.0);
            assert!((15.0..17.0).contains(&ratio), "z = {z}: ratio {ratio}");
        }
    }
}
