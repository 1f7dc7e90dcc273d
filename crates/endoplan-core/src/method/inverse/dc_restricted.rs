//! The DC inverse restricted to the basis (`dc-restricted`, `--dc restricted`): the dynamically
//! consistent inverse (2.7) of the λ-Jacobian in the metric (3.5) on the basis, the weighted
//! right inverse with W = W_F = ∫PᵀFP. Undefined where W_F cannot be factorised (a singular
//! metric) or where JW_F⁻¹Jᵀ is singular (a singular Jacobian).

use crate::method::integration::Extras;
use crate::method::inverse::interface::{Info, Inverse, NullSpaceMetric, Quantities, Sharp, Singular};
use crate::method::inverse::machinery::{weighted_right_inverse, Damping, Weight};

/// The restricted DC inverse, W = W_F.
#[derive(Debug, Clone, Copy, Default)]
pub struct DcRestricted;

impl DcRestricted {
    /// Its names.
    pub const INFO: Info = Info {
        family: "dc",
        variant: "restricted",
        label: "dynamically consistent inverse",
        summary: "the DC inverse of the λ-Jacobian in the metric (3.5) restricted to the basis, W = W_F = ∫PᵀFP",
    };
}

impl Inverse for DcRestricted {
    fn needs(&self) -> Extras {
        Extras { control_metric: true, ..Extras::NONE }
    }

    fn sharp(&self, q: &Quantities<'_>, damping: Damping) -> Result<Sharp, Singular> {
        let w = q.control_metric()?;
        weighted_right_inverse(q.jacobian, &Weight::Matrix(w), damping).map(Sharp::from).map_err(Singular::Jacobian)
    }

    /// Its own metric, W_F.
    fn null_space_metric(&self) -> NullSpaceMetric {
        NullSpaceMetric::ControlMetric
    }

    fn is_right_inverse(&self) -> bool {
        true
    }
}
