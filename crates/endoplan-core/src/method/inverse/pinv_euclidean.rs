//! The Euclidean Jacobian pseudoinverse (`pinv-euclidean`, `--pinv euclidean`): Jᵀ(JJᵀ)⁻¹, the
//! weighted right inverse with W = I in λ. Singular where JJᵀ is.

use crate::method::inverse::interface::{Info, Inverse, NullSpaceMetric, Quantities, Sharp, Singular};
use crate::method::inverse::machinery::{weighted_right_inverse, Damping, Weight};

/// The Euclidean pseudoinverse, W = I.
#[derive(Debug, Clone, Copy, Default)]
pub struct PinvEuclidean;

impl PinvEuclidean {
    /// Its names.
    pub const INFO: Info = Info {
        family: "pinv",
        variant: "euclidean",
        label: "Jacobian pseudoinverse",
        summary: "the Euclidean pseudoinverse of the λ-Jacobian, Jᵀ(JJᵀ)⁻¹ (W = I)",
    };
}

impl Inverse for PinvEuclidean {
    fn sharp(&self, q: &Quantities<'_>, damping: Damping) -> Result<Sharp, Singular> {
        weighted_right_inverse(q.jacobian, &Weight::Identity, damping).map(Sharp::from).map_err(Singular::Jacobian)
    }

    /// Its own metric, I.
    fn null_space_metric(&self) -> NullSpaceMetric {
        NullSpaceMetric::Identity
    }

    fn is_right_inverse(&self) -> bool {
        true
    }
}
