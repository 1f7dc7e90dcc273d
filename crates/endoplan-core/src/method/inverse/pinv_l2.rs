//! The Jacobian pseudoinverse in L² (`pinv`, `--pinv l2`, the default): the Moore–Penrose
//! inverse of the control-to-output map restricted to the basis, the weighted right inverse
//! J#_W = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ with W = G0 = ∫PᵀP. Singular where JG0⁻¹Jᵀ is.

use crate::method::inverse::interface::{Info, Inverse, NullSpaceMetric, Quantities, Sharp, Singular};
use crate::method::inverse::machinery::{weighted_right_inverse, Damping, Weight};

/// The L² pseudoinverse, W = G0.
#[derive(Debug, Clone, Copy, Default)]
pub struct PinvL2;

impl PinvL2 {
    /// Its names.
    pub const INFO: Info = Info {
        family: "pinv",
        variant: "l2",
        label: "Jacobian pseudoinverse",
        summary: "the Moore–Penrose inverse in L² restricted to the basis, W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ with W = G0 = ∫PᵀP",
    };
}

impl Inverse for PinvL2 {
    fn sharp(&self, q: &Quantities<'_>, damping: Damping) -> Result<Sharp, Singular> {
        weighted_right_inverse(q.jacobian, &Weight::Matrix(q.gram), damping).map(Sharp::from).map_err(Singular::Jacobian)
    }

    /// Its own metric, G0.
    fn null_space_metric(&self) -> NullSpaceMetric {
        NullSpaceMetric::Gram
    }

    fn is_right_inverse(&self) -> bool {
        true
    }
}
