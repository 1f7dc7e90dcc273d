//! What every inverse says ([`Inverse`]): which quantities of the evaluation at λ it reads
//! ([`Quantities`], asked for by [`Extras`]), the matrix J# it gives ([`Sharp`]), how it
//! becomes singular ([`Singular`]), the metric of the pole guard's projector
//! ([`NullSpaceMetric`]), whether it is a right inverse, and its names ([`Info`]).

use std::cell::OnceCell;

use nalgebra::DMatrix;
use thiserror::Error;

use crate::method::integration::{Extras, Integrator};
use crate::method::inverse::machinery::{Damping, RightInverse, Weight};
use crate::numerics::spd::{SingularMatrix, SpdFactor};

/// One direction of the planner (3.4), dλ/dθ = −γ J# e: the matrix J# and what it needs.
///
/// An inverse need not be a right inverse of J ([`Inverse::is_right_inverse`]): the flow is
/// then de/dθ = −γ J J# e instead of −γ e, which still decreases ‖e‖ wherever J J# is positive
/// definite (the Jacobian transpose, J J# = JJᵀ) or close to I (the projected DC inverse).
pub trait Inverse: Sync {
    /// The quantities J# reads beyond J and G0, which the integrator's backward pass must carry.
    fn needs(&self) -> Extras {
        Extras::NONE
    }

    /// J# (s × r) at the evaluated λ, with `damping` where it inverts a matrix; when J# is
    /// undefined there, the typed reason.
    fn sharp(&self, q: &Quantities<'_>, damping: Damping) -> Result<Sharp, Singular>;

    /// The metric W of the pole guard's null-space projector I − J#_W J, with J#_W the exact
    /// weighted right inverse W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹.
    fn null_space_metric(&self) -> NullSpaceMetric;

    /// The reason a singular matrix of this inverse's step — its own Γ, or the guard
    /// projector's JW⁻¹Jᵀ — stops a run with (default: a singular Jacobian).
    fn singular(&self, source: SingularMatrix) -> Singular {
        Singular::Jacobian(source)
    }

    /// Whether J·J# = I, so that a full step removes the error to first order.
    fn is_right_inverse(&self) -> bool;
}

/// An inverse's names: its family and variant (`"algorithm"` and `"variant"` in the JSON
/// documents), its label for people, and its row of `docs/cli.md`'s table of inverses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Info {
    /// The family (`"pinv"`, `"dc"`, …): `"algorithm"` in the JSON, the word that `--pinv` or
    /// `--dc` picks a variant of.
    pub family: &'static str,
    /// The variant within the family (`"l2"`, `"projected"`, …): `"variant"` in the JSON.
    pub variant: &'static str,
    /// The family's name for people ("Jacobian pseudoinverse"), in tables and the viewer.
    pub label: &'static str,
    /// What it is, in one line: the last column of `docs/cli.md`'s table of inverses.
    pub summary: &'static str,
}

/// The metric W of the guard's projector (I − J#_W J)W⁻¹.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NullSpaceMetric {
    /// W = I.
    Identity,
    /// W = G0 = ∫PᵀP.
    Gram,
    /// W = W_F = ∫PᵀFP, the metric (3.5) on the basis.
    ControlMetric,
}

impl NullSpaceMetric {
    /// What the integrator must evaluate for this metric.
    pub fn needs(self) -> Extras {
        match self {
            NullSpaceMetric::ControlMetric => Extras { control_metric: true, ..Extras::NONE },
            NullSpaceMetric::Identity | NullSpaceMetric::Gram => Extras::NONE,
        }
    }
}

/// J# as an inverse gives it, with the conditioning of the matrix it inverted.
#[derive(Debug, Clone)]
pub struct Sharp {
    /// J#, s × r.
    pub matrix: DMatrix<f64>,
    /// The condition number of the (equilibrated) matrix inverted; None when nothing was.
    pub condition: Option<f64>,
    /// The damping μ applied (0 when undamped or when nothing was inverted).
    pub mu: f64,
}

impl From<RightInverse> for Sharp {
    fn from(inv: RightInverse) -> Self {
        Self { matrix: inv.matrix, condition: Some(inv.condition), mu: inv.mu }
    }
}

/// Why J# or the guard's projector is undefined at λ.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Singular {
    /// A matrix built from J (JW⁻¹Jᵀ) is singular.
    #[error("{0}")]
    Jacobian(SingularMatrix),
    /// The mobility matrix D (3.10) is singular.
    #[error("{0}")]
    Mobility(SingularMatrix),
    /// A metric (W_F) could not be factorised.
    #[error("{0}")]
    Metric(SingularMatrix),
}

/// What an inverse reads of the integrator's evaluation at λ: J and G0 always, the other
/// quantities where its [`Inverse::needs`] asked for them (zero otherwise).
pub struct Quantities<'a> {
    /// J(λ), r × s (3.3).
    pub jacobian: &'a DMatrix<f64>,
    /// G0 = ∫PᵀP, factorised.
    pub gram: &'a SpdFactor,
    /// (∫ Pᵀ F⁻¹ Bᵀ Λ dt)ᵀ, r × s ([`Extras::mobility`]).
    pub jacobian_f: &'a DMatrix<f64>,
    /// The mobility matrix D (3.10), r × r ([`Extras::mobility`]).
    pub mobility: DMatrix<f64>,
    /// R with D = RᵀR, where D is too ill-conditioned for its Cholesky factor to be trusted.
    pub mobility_root: Option<&'a DMatrix<f64>>,
    /// W_F = ∫PᵀFP, s × s ([`Extras::control_metric`]).
    metric: &'a DMatrix<f64>,
    /// W_F factorised, on first use.
    metric_factor: OnceCell<Result<SpdFactor, SingularMatrix>>,
}

impl<'a> Quantities<'a> {
    /// The quantities of the integrator's last evaluation, with G0 = `gram`.
    pub fn of<const N: usize, const M: usize, const R: usize>(
        it: &'a Integrator<N, M, R>,
        gram: &'a SpdFactor,
    ) -> Self {
        Self {
            jacobian: &it.jacobian,
            gram,
            jacobian_f: &it.jacobian_f,
            mobility: DMatrix::from_column_slice(R, R, it.mobility.as_slice()),
            mobility_root: it.mobility_root.as_ref(),
            metric: &it.metric,
            metric_factor: OnceCell::new(),
        }
    }

    /// W_F = ∫PᵀFP factorised (once), or [`Singular::Metric`].
    pub fn control_metric(&self) -> Result<&SpdFactor, Singular> {
        let factor = self.metric_factor.get_or_init(|| SpdFactor::new(self.metric, "the DC metric ∫PᵀFP"));
        factor.as_ref().map_err(|e| Singular::Metric(e.clone()))
    }

    /// The metric `m` as the weight of a weighted inverse.
    pub fn weight(&self, m: NullSpaceMetric) -> Result<Weight<'_>, Singular> {
        Ok(match m {
            NullSpaceMetric::Identity => Weight::Identity,
            NullSpaceMetric::Gram => Weight::Matrix(self.gram),
            NullSpaceMetric::ControlMetric => Weight::Matrix(self.control_metric()?),
        })
    }
}
