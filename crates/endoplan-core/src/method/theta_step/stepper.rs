//! What a θ-stepper is (`ThetaStepper`): one accepted step of the flow (3.4) from an accepted
//! iterate, on what every step reads and writes (`Flow`). The one driver around the steppers
//! — setup, stop test, observer, the guard's push fade, finish — is
//! [`crate::method::planner::solve`].

use nalgebra::{DVector, SVector};

use crate::method::algorithm::RunSpec;
use crate::method::guard;
use crate::method::integration::{IntegrationError, Integrator};
use crate::method::run::{Problem, Settings, StopReason};
use crate::method::step::{path_crosses, step_direction, Iterate, PathBuffers, Step, Tally};
use crate::model::SpeedHooks;
use crate::numerics::norm::scaled_norm;
use crate::numerics::spd::SpdFactor;

/// One way of stepping θ: from λ_n, accepted and evaluated, to λ_{n+1}, accepted and evaluated.
///
/// The driver sees both ends of every accepted step (their paths and crossings) and may bound
/// a step's Δθ: event location (locating inside an accepted step the θ* where the path's
/// crossing class changes) is built on these two, in the driver.
pub(crate) trait ThetaStepper {
    /// c of the pole guard's push fade ρ = min(1, ‖e‖ / (c‖e0‖)) ([`guard::push_fade`]): the
    /// fraction of ‖e0‖ below which this stepping's push fades.
    fn push_fade_onset(&self) -> f64;

    /// Sees λ0 and its step direction (None when there is none) before its record is made.
    fn begin<const N: usize, const M: usize, const R: usize>(&mut self, _x0: &Iterate<N, M, R>, _d: Option<&Step>) {}

    /// The γ of the next step as the observer's record shows it (its length is γ‖d‖).
    fn gamma(&self, settings: &Settings) -> f64;

    /// Whether the stepper locates the events inside its accepted steps itself (on its dense
    /// output, ending a step at θ* where the flow cannot go on). If not, the driver reports the
    /// events of each accepted step on its chord λ_n + s(λ_{n+1} − λ_n), leaving the step as it is.
    fn locates_events(&self) -> bool {
        false
    }

    /// One accepted step from λ_n (`x`, evaluated in `flow.it`, with its direction `d`) of at
    /// most Δθ = `max_delta_theta`, counted in `flow.tally`; after it `flow.it` holds the
    /// evaluation of λ_{n+1}.
    fn step<S, const N: usize, const M: usize, const R: usize>(
        &mut self,
        flow: &mut Flow<'_, S, N, M, R>,
        x: &Iterate<N, M, R>,
        d: &Step,
        k: usize,
        max_delta_theta: f64,
    ) -> Result<Accepted<N, M, R>, Failure>
    where
        S: crate::model::SpeedHooks<N, M, R> + ?Sized;
}

/// An accepted step.
pub(crate) struct Accepted<const N: usize, const M: usize, const R: usize> {
    /// λ_{n+1}, evaluated: K and J with the run's extras are in the integrator.
    pub(crate) next: Iterate<N, M, R>,
    /// Its step direction, where the stepper has computed it (an FSAL pair's last stage); else
    /// the driver computes it after the stop test.
    pub(crate) direction: Option<Step>,
    /// Set when the step ended at an event θ* where the flow cannot be continued: `next` is the
    /// last point where it is defined, and the run ends there for this reason.
    pub(crate) end: Option<StopReason>,
}

/// A step that could not be taken.
pub(crate) struct Failure {
    /// Why.
    pub(crate) reason: StopReason,
    /// Whether the update counts as applied: λ_{n+1} was taken, but its evaluation failed.
    pub(crate) applied: bool,
}

impl Failure {
    /// A step that was not taken.
    pub(crate) fn before(reason: StopReason) -> Self {
        Self { reason, applied: false }
    }
}

/// What every step of one run reads and writes.
pub(crate) struct Flow<'a, S: ?Sized, const N: usize, const M: usize, const R: usize> {
    /// The system.
    pub(crate) sys: &'a S,
    /// The problem.
    pub(crate) problem: &'a Problem<N, R>,
    /// The settings.
    pub(crate) settings: &'a Settings,
    /// The run: its inverse and guard.
    pub(crate) spec: &'a RunSpec,
    /// G0, factorised.
    pub(crate) gram: &'a SpdFactor,
    /// The integrator, holding the last evaluation.
    pub(crate) it: &'a mut Integrator<N, M, R>,
    /// The run's tallies.
    pub(crate) tally: &'a mut Tally,
    /// ‖e0‖, the reference of the push's fade.
    pub(crate) initial_error: f64,
    /// The integrator that evaluates paths inside a step to locate its events (so that `it`
    /// keeps λ_{n+1}'s evaluation); allocated on first use.
    pub(crate) locator: Option<Integrator<N, M, R>>,
    /// Path buffers of retired iterates, for the next candidates ([`Flow::candidate`]).
    pub(crate) spare: Vec<PathBuffers<N, M>>,
}

/// Retired iterates' buffers a flow keeps: a step holds λ_n and at most one candidate at a time.
const SPARE_BUFFERS: usize = 2;

impl<S: SpeedHooks<N, M, R> + ?Sized, const N: usize, const M: usize, const R: usize> Flow<'_, S, N, M, R> {
    /// The forward pass at `lambda` into `self.it`: Ok(true) with the whole pass, or Ok(false)
    /// when `guard` and the path crosses the watched set, which the guarded steps reject. Where
    /// the pass cannot fail ([`Integrator::finite_by_bound`]) a crossing stops it at the first
    /// crossing node ([`Integrator::forward_to_crossing`]); else the whole pass comes first (its
    /// failure is the step's reason) and the crossing is checked on its node margins
    /// ([`path_crosses`]).
    pub(crate) fn forward_candidate(&mut self, lambda: &DVector<f64>, guard: bool) -> Result<bool, IntegrationError> {
        let (sys, q0) = (self.sys, &self.problem.q0);
        if !guard {
            return self.it.forward(sys, q0, lambda).map(|()| true);
        }
        if sys.watched().is_some() && self.it.finite_by_bound(sys, q0, lambda) {
            return self.it.forward_to_crossing(sys, q0, lambda).map(|crossed| !crossed);
        }
        self.it.forward(sys, q0, lambda)?;
        Ok(!path_crosses(sys, self.it))
    }

    /// The candidate λ_{n+1} = `lambda` of a step, whose whole forward pass `self.it` holds, as
    /// an iterate (in a retired iterate's buffers).
    pub(crate) fn candidate(&mut self, lambda: &DVector<f64>) -> Iterate<N, M, R> {
        let buffers = self.spare.pop().unwrap_or_default();
        Iterate::of_in(self.sys, self.it, lambda, &self.problem.target, buffers)
    }

    /// Keeps the buffers of an iterate the flow no longer needs, for the next candidate.
    pub(crate) fn retire(&mut self, x: Iterate<N, M, R>) {
        if self.spare.len() < SPARE_BUFFERS {
            self.spare.push(x.into_buffers());
        }
    }
}

impl<S: ?Sized, const N: usize, const M: usize, const R: usize> Flow<'_, S, N, M, R> {
    /// The step direction at the integrator's last evaluation, whose error is `error`, at
    /// iteration `k`, with the guard's push faded from `onset` (see [`guard::push_fade`]).
    pub(crate) fn direction(&self, error: &SVector<f64, R>, k: usize, onset: f64) -> Result<Step, StopReason> {
        let fade = guard::push_fade(scaled_norm(error.as_slice()), self.initial_error, onset);
        step_direction(self.spec, self.settings, self.it, self.gram, error, k, fade)
    }
}

/// How one attempted step ended.
pub(crate) enum Attempt<const N: usize, const M: usize, const R: usize> {
    /// Accepted: λ_{n+1}, its step and the error ratio.
    Accepted(Box<Iterate<N, M, R>>, Step, f64),
    /// The error test failed with this ratio.
    Error(f64),
    /// λ_{n+1}'s path crosses the watched set.
    Crossing,
    /// The step is undefined at a stage.
    Undefined(StopReason),
}
