//! The projected DC inverse from the square-root form of D (see
//! [`crate::method::integration::sqrt_mobility`]): J#_DC = X D⁻¹ = X R⁻¹R⁻ᵀ with D = RᵀR, two
//! triangular solves, D never formed. Used where the equilibrated Cholesky factorisation of D
//! refuses it (condition past [`crate::numerics::spd::MAX_CONDITION`]).

use nalgebra::DMatrix;

use crate::method::inverse::machinery::RightInverse;
use crate::numerics::spd::{SingularMatrix, SpdFactor};

/// Largest condition number of the factor R accepted (that of D is its square).
pub const MAX_ROOT_CONDITION: f64 = 1e12;

/// D⁻¹B from R with D = RᵀR, or singular when R's condition number passes
/// [`MAX_ROOT_CONDITION`]; also that condition number squared (D's).
pub fn solve_with_root(root: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<(DMatrix<f64>, f64), SingularMatrix> {
    let what = "the mobility matrix D (square-root form)";
    let sv = root.clone().singular_values();
    let (lo, hi) = sv.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let condition = if lo > 0.0 { hi / lo } else { f64::INFINITY };
    let singular = |c: f64| SingularMatrix { what, condition: c * c, limit: MAX_ROOT_CONDITION * MAX_ROOT_CONDITION };
    if condition.is_nan() || condition > MAX_ROOT_CONDITION {
        return Err(singular(condition));
    }
    let y = root.tr_solve_upper_triangular(b).ok_or(singular(f64::INFINITY))?;
    let x = root.solve_upper_triangular(&y).ok_or(singular(f64::INFINITY))?;
    Ok((x, condition * condition))
}

/// The projected DC inverse G0⁻¹ (∫PᵀF⁻¹BᵀΛ dt) D⁻¹ with D = RᵀR (undamped).
pub fn projected_dc_inverse_root(
    gram: &SpdFactor,
    jacobian_f: &DMatrix<f64>,
    root: &DMatrix<f64>,
) -> Result<RightInverse, SingularMatrix> {
    let x = gram.solve(&jacobian_f.transpose());
    // X D⁻¹ = (D⁻¹ Xᵀ)ᵀ, D symmetric.
    let (xt, condition) = solve_with_root(root, &x.transpose())?;
    Ok(RightInverse { matrix: xt.transpose(), condition, mu: 0.0 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    #[test]
    fn a_misaligned_rank_one_spike_of_1e16_is_solved_to_1e_8_from_its_root() {
        // D = A + σ v vᵀ with σ = 1e16 and v = (0.48, 0.6, 0.64), far from every axis: the
        // equilibrated D keeps the condition ≈ 1e16 and the Cholesky path refuses it. From its
        // columns Z = [L_A, √σ v] (D = ZZᵀ, never formed) the QR factor solves it.
        let a = DMatrix::from_row_slice(3, 3, &[2.0, 0.3, -0.2, 0.3, 1.5, 0.1, -0.2, 0.1, 1.0]);
        let v = DVector::from_vec(vec![0.48, 0.6, 0.64]);
        let sigma: f64 = 1e16;
        let l_a = a.clone().cholesky().unwrap().unpack();
        let mut z = DMatrix::<f64>::zeros(3, 4);
        z.columns_mut(0, 3).copy_from(&l_a);
        z.set_column(3, &(&v * sigma.sqrt()));
        let root = z.transpose().qr().r();
        let formed = &a + sigma * &v * v.transpose();
        assert!(SpdFactor::new(&formed, "D").is_err(), "the Cholesky path must refuse this D");
        // Independent: Sherman–Morrison, D⁻¹b = A⁻¹r with r = b⊥ + v (b_v − σ vᵀA⁻¹b⊥)/(1 + σ vᵀA⁻¹v),
        // b = b_v v + b⊥, arranged so that nothing of size O(1) cancels against O(σ).
        let a_inv = a.clone().try_inverse().unwrap();
        let c = v.dot(&(&a_inv * &v));
        let known = |b: &DVector<f64>| {
            let b_v = b.dot(&v);
            let b_perp = b - b_v * &v;
            &a_inv * (&b_perp + &v * ((b_v - sigma * v.dot(&(&a_inv * &b_perp))) / (1.0 + sigma * c)))
        };
        // A generic right-hand side is solved to 1e-8 relative. One along the spike, whose solution
        // is 1e16 times smaller, is solved to 1e-8 of ‖D⁻¹‖‖b‖ (the normwise bound: no backward
        // stable method does better in relative terms on the stiff direction).
        let d_inv_norm = 1.0 / a.symmetric_eigenvalues().min();
        for (b, generic) in [
            (DVector::from_vec(vec![1.0, -2.0, 0.5]), true),
            (DVector::from_vec(vec![0.0, 0.0, 1.0]), true),
            (v.clone(), false),
        ] {
            let (x, condition) = solve_with_root(&root, &DMatrix::from_column_slice(3, 1, b.as_slice())).unwrap();
            let want = known(&b);
            let err = (DVector::from_column_slice(x.as_slice()) - &want).norm();
            let rel = if generic { err / want.norm() } else { err / (d_inv_norm * b.norm()) };
            eprintln!("b = {:?}: relative error {rel:e} (cond(D) {condition:e})", b.as_slice());
            assert!(rel < 1e-8, "b = {:?}: relative error {rel:e} (cond(D) {condition:e})", b.as_slice());
            assert!(condition > 1e15 && condition < 1e17, "cond(D) = {condition:e}");
        }
    }
}
