//! The events of one step of a run, located on the paths of the step's dense output: the
//! evaluations (forward passes) go to a separate integrator, so the run's own keeps the
//! evaluation of λ_{n+1} it steps on from.

use nalgebra::{DVector, SVector};

use crate::method::events::{self, Located, PathAt};
use crate::method::integration::Integrator;
use crate::method::step::{samples_of, Iterate};
use crate::model::SpeedHooks;
use crate::watch::crossing;

/// Where a step's events are looked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Watching {
    /// Changes of the final path's crossing class.
    ClassChanges,
    /// The first path sample reaching the watched set (for a run whose field is undefined there,
    /// where it ends the flow).
    SingularSet,
}

/// Locates the event of the step from λ_n = `x` to λ_{n+1} = `next` on its dense output λ(s) =
/// `at(s)` (s ∈ [0, 1]) to a bracket of width ≤ `tol` in s, evaluating paths with `locator`
/// (allocated on first use like `template`): None when the step has none. Returns it with the
/// forward passes spent.
#[allow(clippy::too_many_arguments)]
pub(crate) fn locate<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    q0: &SVector<f64, N>,
    (locator, template): (&mut Option<Integrator<N, M, R>>, &Integrator<N, M, R>),
    x: &Iterate<N, M, R>,
    next: &Iterate<N, M, R>,
    at: impl Fn(f64) -> DVector<f64>,
    tol: f64,
    watching: Watching,
) -> (Option<Located>, usize)
where
    S: SpeedHooks<N, M, R> + ?Sized,
{
    let mut evaluations = 0;
    if watching == Watching::ClassChanges && events::same_class(&x.crossings, &next.crossings) {
        return (None, 0);
    }
    let (Some(s0), Some(s1)) = (&x.samples, &next.samples) else { return (None, 0) };
    let locator = locator.get_or_insert_with(|| Integrator::new(template.basis, template.steps));
    let stages = watching == Watching::SingularSet;
    let mut path_at = |s: f64| -> Option<PathAt> {
        locator.forward(sys, q0, &at(s)).ok()?;
        let samples = samples_of(sys, locator)?;
        let crossings = crossing::find_crossings(&samples);
        let stage_margins = if stages { locator.stage_margins(sys) } else { Vec::new() };
        Some(PathAt { samples, crossings, stage_margins })
    };
    let path = |x: &Iterate<N, M, R>, s: &[crate::watch::crossing::PathSample]| PathAt {
        samples: s.to_vec(),
        crossings: x.crossings.clone(),
        stage_margins: if stages { x.stage_margins.clone() } else { Vec::new() },
    };
    let (p0, p1) = (path(x, s0), path(next, s1));
    let located = match watching {
        Watching::SingularSet => events::locate_singular_set(&mut path_at, &p0, &p1, tol, &mut evaluations),
        Watching::ClassChanges => Some(events::locate_class_change(&mut path_at, p0, p1, tol, &mut evaluations)),
    };
    (located, evaluations)
}
