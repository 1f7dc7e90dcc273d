//! Events of the θ-flow (3.4): the θ* inside an accepted step where the final path's crossing
//! class changes (a crossing appears or disappears) or the path reaches the set where the run's
//! vector field is undefined, located on the step's dense output λ(s), s ∈ [0, 1].
//!
//! As in the root finders of ODE solvers (SUNDIALS' CVODE, scipy's `solve_ivp(events=…)`,
//! DifferentialEquations.jl's `ContinuousCallback`): an event function g(λ) of one sign before
//! the event and of the other after it is bracketed by the step's two ends and refined by the
//! Illinois-modified secant method on g(λ(s)) to a bracket [s_lo, s_hi] of width ≤ tol.
//!
//! The event function is the path's margin at the samples where the change happens, signed so
//! that it is positive on the side without the change: for a pair of crossings appearing or
//! disappearing (the path touches the watched set) σ·min σ·m(t_j) over the nodes t_j of a window
//! around the pair; for a crossing entering or leaving through the end t = T, σ·m(T); for a
//! sample reaching the watched set (a crossing point passing a node), σ·m(t_j) at that node.
//! Crossings are sign changes of m between nodes ([`crate::watch::crossing`]), so these node
//! margins change sign exactly where the crossing class does.

pub(crate) mod step;

use crate::model::CrossingKind;
use crate::watch::crossing::{Crossing, PathSample};

/// What happened at an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum EventKind {
    /// The path came to rest on the pole guard's floor: from θ* the guarded flow slides along
    /// the watched set with the margin held (adaptive, with the guard).
    Touch,
    /// Crossings appeared: a pair where the path touched the watched set, or one through the
    /// path's end t = T.
    CrossingAppears,
    /// Crossings disappeared: a pair where the path left the watched set, or one through t = T.
    CrossingDisappears,
    /// A sample of the path reached the watched set, where the run's vector field is undefined
    /// (the projected DC inverse needs F⁻¹ at every sample).
    SingularSet,
}

impl EventKind {
    /// The kind's snake_case name (as in the JSON).
    pub fn as_str(self) -> &'static str {
        match self {
            EventKind::Touch => "touch",
            EventKind::CrossingAppears => "crossing_appears",
            EventKind::CrossingDisappears => "crossing_disappears",
            EventKind::SingularSet => "singular_set",
        }
    }
}

/// A located event of a run's θ-flow.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// θ* (the end of the bracket on the event's far side).
    pub theta: f64,
    /// The width of the bracket in θ: θ* is located to within it.
    pub theta_tolerance: f64,
    /// What happened.
    pub kind: EventKind,
    /// Where on the path, at θ*: the time of the touching point, of the crossing, or of the
    /// sample.
    pub t: f64,
    /// Ground position x there.
    pub x: f64,
    /// Ground position y there.
    pub y: f64,
    /// Which of the watched set's kinds (the ball's North or South Pole).
    pub watched: CrossingKind,
    /// The event function at θ*: the signed margin that changed sign (near 0).
    pub margin: f64,
    /// The crossings of the path at θ*, in order.
    pub crossings: Vec<CrossingKind>,
    /// The accepted step (0-based) the event lies in.
    pub step: usize,
}

/// The event function of one change: which node margins, with which sign.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum EventFunction {
    /// σ·min σ·m(t_j) over the nodes j in `nodes` (a pair of crossings, at a touch).
    Window { nodes: std::ops::Range<usize>, sign: f64, appears: bool },
    /// σ·m(T) (one crossing through the path's end).
    End { sign: f64, appears: bool },
    /// min σ_i·m_i − [`SINGULAR_MARGIN`] over the RK4 stage samples i (4j + k for stage k of
    /// step j, 4N for the end) with σ_i ≠ 0 (the side each was on; 0 for those already on the
    /// set): a sample reaching the watched set.
    Samples { signs: Vec<f64> },
}

impl EventFunction {
    /// Its value on a path (None when its samples are too few for it).
    pub(crate) fn value(&self, path: &PathAt) -> Option<f64> {
        let samples = &path.samples;
        match *self {
            EventFunction::Window { ref nodes, sign, .. } => {
                samples.get(nodes.clone())?.iter().map(|p| sign * p.value[0]).reduce(f64::min)
            }
            EventFunction::End { sign, .. } => samples.last().map(|p| sign * p.value[0]),
            EventFunction::Samples { ref signs } => {
                let m = &path.stage_margins;
                (m.len() == signs.len()).then_some(())?;
                let min = m.iter().zip(signs).filter(|(_, s)| **s != 0.0).map(|(m, s)| s * m).reduce(f64::min)?;
                Some(min - SINGULAR_MARGIN)
            }
        }
    }

    /// The event's kind.
    pub(crate) fn kind(&self) -> EventKind {
        match *self {
            EventFunction::Window { appears: true, .. } | EventFunction::End { appears: true, .. } => {
                EventKind::CrossingAppears
            }
            EventFunction::Window { .. } | EventFunction::End { .. } => EventKind::CrossingDisappears,
            EventFunction::Samples { .. } => EventKind::SingularSet,
        }
    }

    /// Where on the path `samples` the event sits: the node of the window's extremum, the end,
    /// or the node; its time, ground position and kind.
    pub(crate) fn place(&self, path: &PathAt) -> Option<(f64, f64, f64, CrossingKind)> {
        let samples = &path.samples;
        let p = match *self {
            EventFunction::Window { ref nodes, sign, .. } => {
                samples.get(nodes.clone())?.iter().min_by(|a, b| (sign * a.value[0]).total_cmp(&(sign * b.value[0])))?
            }
            EventFunction::End { .. } => samples.last()?,
            EventFunction::Samples { ref signs } => {
                // The sample nearest to the set; stage i of step j sits at t_j + c_i h
                // (c = 0, ½, ½, 1), and is placed at its node.
                let (index, _) = path
                    .stage_margins
                    .iter()
                    .zip(signs)
                    .enumerate()
                    .filter(|(_, (_, s))| **s != 0.0)
                    .min_by(|a, b| (a.1 .1 * a.1 .0).total_cmp(&(b.1 .1 * b.1 .0)))?;
                let (j, i) = (index / 4, index % 4);
                let dt = samples.get(1).map_or(0.0, |q| q.t) - samples.first().map_or(0.0, |q| q.t);
                let node = samples.get(if i == 3 { j + 1 } else { j })?;
                let t = (j as f64 + [0.0, 0.5, 0.5, 1.0][i]) * dt;
                return Some((t, node.value[1], node.value[2], node.kind));
            }
        };
        Some((p.t, p.value[1], p.value[2], p.kind))
    }
}

/// The sign of the margin on the clean side of a window: the sign of m at the node nearest to
/// the time `t` (1 for a margin exactly 0).
fn sign_at(samples: &[PathSample], t: f64) -> Option<f64> {
    let p = samples.iter().min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))?;
    Some(if p.value[0] < 0.0 { -1.0 } else { 1.0 })
}

/// The index of the first node at or after time `t`.
fn node_at_or_after(samples: &[PathSample], t: f64) -> usize {
    samples.partition_point(|p| p.t < t)
}

/// Whether two crossing lists are of the same class: the same kinds in the same order.
pub(crate) fn same_class(a: &[Crossing], b: &[Crossing]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.kind == y.kind)
}

/// The event function of the change from the path (`s0`, `c0`) to the path (`s1`, `c1`) when it
/// is one simple change — a pair of adjacent crossings of one kind added or removed, or one
/// crossing added or removed at the end — else None (several changes in one step: the caller
/// splits the step). The window of a pair reaches halfway to the neighbouring crossings of the
/// list without the pair, so no other crossing enters it while the pair moves.
pub(crate) fn event_function(
    s0: &[PathSample],
    c0: &[Crossing],
    s1: &[PathSample],
    c1: &[Crossing],
) -> Option<EventFunction> {
    let (appears, fewer, more, clean) = match c1.len().checked_sub(c0.len()) {
        Some(_) if c1.len() > c0.len() => (true, c0, c1, s0),
        _ => (false, c1, c0, s1),
    };
    match more.len() - fewer.len() {
        1 if same_class(fewer, &more[..fewer.len()]) => {
            let sign = sign_at(clean, clean.last()?.t)?;
            Some(EventFunction::End { sign, appears })
        }
        2 => {
            // The pair (i, i + 1) whose removal leaves `fewer`, nearest together if several do.
            let i = (0..more.len() - 1)
                .filter(|&i| more[i].kind == more[i + 1].kind)
                .filter(|&i| {
                    let rest: Vec<Crossing> = more[..i].iter().chain(&more[i + 2..]).copied().collect::<Vec<_>>();
                    same_class(&rest, fewer)
                })
                .min_by(|&a, &b| (more[a + 1].t - more[a].t).total_cmp(&(more[b + 1].t - more[b].t)))?;
            let (ta, tb) = (more[i].t, more[i + 1].t);
            // Halfway to the neighbours in `fewer` (the crossings before and after the pair).
            let before = i.checked_sub(1).map(|k| fewer[k].t);
            let after = fewer.get(i).map(|c| c.t);
            let lo = before.map_or(0.0, |t| 0.5 * (t + ta));
            let hi = after.map_or(f64::INFINITY, |t| 0.5 * (t + tb));
            let nodes = node_at_or_after(clean, lo)..node_at_or_after(clean, hi).max(node_at_or_after(clean, lo) + 1);
            let sign = sign_at(clean, 0.5 * (ta + tb))?;
            Some(EventFunction::Window { nodes, sign, appears })
        }
        _ => None,
    }
}

/// The margin |m| at a stage sample from which on the flow of a run whose field is undefined on
/// the watched set counts as having reached it: a little above where the systems' F⁻¹ is refused
/// (the ball's at sin²q4 ≤ ε, |m| ≤ 1.5e-8), so that a step is caught arriving there rather than
/// rejected as undefined again and again in front of it.
pub const SINGULAR_MARGIN: f64 = 1e-7;

/// The event function of a path sample reaching the watched set between two paths of the same
/// grid with stage margins `m0` and `m1`, if one does: σ_i the side of each sample on the first
/// path (0 where it is within [`SINGULAR_MARGIN`] of the set already).
pub(crate) fn samples_reaching(m0: &[f64], m1: &[f64]) -> Option<EventFunction> {
    let signs: Vec<f64> = m0.iter().map(|&a| if a.abs() <= SINGULAR_MARGIN { 0.0 } else { a.signum() }).collect();
    let f = EventFunction::Samples { signs };
    let p = |m: &[f64]| PathAt { samples: Vec::new(), crossings: Vec::new(), stage_margins: m.to_vec() };
    (m0.len() == m1.len() && f.value(&p(m1))? <= 0.0).then_some(f)
}

/// A path evaluated at a point s of a step's dense output: its node samples, its crossings, and
/// the margins at every RK4 stage sample (where the DC inverse needs F⁻¹).
#[derive(Debug, Clone)]
pub(crate) struct PathAt {
    pub(crate) samples: Vec<PathSample>,
    pub(crate) crossings: Vec<Crossing>,
    pub(crate) stage_margins: Vec<f64>,
}

/// An event located in a step: its bracket [s_lo, s_hi] in the step's fraction s, the path at
/// s_hi (the event's far side), the event function and its value there.
#[derive(Debug, Clone)]
pub(crate) struct Located {
    pub(crate) s_lo: f64,
    pub(crate) s_hi: f64,
    pub(crate) kind: EventKind,
    pub(crate) far: PathAt,
    pub(crate) function: Option<EventFunction>,
    pub(crate) margin: f64,
}

impl Located {
    /// The event at θ* = `theta0` + s_hi·`delta_theta` of accepted step `step`.
    pub(crate) fn event(&self, theta0: f64, delta_theta: f64, step: usize) -> Event {
        let crossings = &self.far.crossings;
        let place = self.function.as_ref().and_then(|f| f.place(&self.far));
        let place = place.or_else(|| {
            // Located by the class alone: the crossing of the far side nearest to where the
            // class differs (its first crossing).
            crossings.first().map(|c| (c.t, c.x, c.y, c.kind))
        });
        let (t, x, y, watched) = place.unwrap_or((f64::NAN, f64::NAN, f64::NAN, CrossingKind::First));
        Event {
            theta: theta0 + self.s_hi * delta_theta,
            theta_tolerance: (self.s_hi - self.s_lo) * delta_theta,
            kind: self.kind,
            t,
            x,
            y,
            watched,
            margin: self.margin,
            crossings: crossings.iter().map(|c| c.kind).collect(),
            step,
        }
    }
}

/// The kind of a change of class from `before` to `after` crossings.
fn change_kind(before: &[Crossing], after: &[Crossing]) -> EventKind {
    if after.len() >= before.len() {
        EventKind::CrossingAppears
    } else {
        EventKind::CrossingDisappears
    }
}

/// Locates the first change of the crossing class in a step from the path `p0` at s = 0 to the
/// path `p1` at s = 1 (of different classes), evaluating the path at points of the step with
/// `path_at` (None where it cannot be evaluated): to a bracket of width ≤ `tol` in s, by the
/// Illinois method on the change's event function ([`event_function`]), and where one step holds
/// several changes, by bisection on the class until the bracket holds one. `evaluations` counts
/// the calls of `path_at`.
pub(crate) fn locate_class_change(
    mut path_at: impl FnMut(f64) -> Option<PathAt>,
    p0: PathAt,
    p1: PathAt,
    tol: f64,
    evaluations: &mut usize,
) -> Located {
    let (mut lo, mut hi) = ((0.0, p0), (1.0, p1));
    loop {
        if let Some(f) = event_function(&lo.1.samples, &lo.1.crossings, &hi.1.samples, &hi.1.crossings) {
            let orient = if matches!(f.kind(), EventKind::CrossingAppears) { 1.0 } else { -1.0 };
            let (g0, g1) = (f.value(&lo.1), f.value(&hi.1));
            if let (Some(g0), Some(g1)) = (g0, g1) {
                if orient * g0 > 0.0 && orient * g1 <= 0.0 {
                    let (a, w) = (lo.0, hi.0 - lo.0);
                    let mut far = None;
                    let b = illinois(
                        |s| {
                            *evaluations += 1;
                            let p = path_at(a + s * w)?;
                            let v = orient * f.value(&p)?;
                            if v <= 0.0 {
                                far = Some(p);
                            }
                            Some(v)
                        },
                        orient * g0,
                        orient * g1,
                        tol / w,
                        60,
                    );
                    let far = far.unwrap_or(hi.1);
                    let kind = change_kind(&lo.1.crossings, &far.crossings);
                    let margin = orient * b.g_hi;
                    return Located { s_lo: a + b.lo * w, s_hi: a + b.hi * w, kind, far, function: Some(f), margin };
                }
            }
        }
        // Several changes in the bracket, or an event function that does not bracket: halve it
        // on the class and keep the half where the class first differs.
        let mid = 0.5 * (lo.0 + hi.0);
        if hi.0 - lo.0 <= tol {
            let kind = change_kind(&lo.1.crossings, &hi.1.crossings);
            return Located { s_lo: lo.0, s_hi: hi.0, kind, far: hi.1, function: None, margin: f64::NAN };
        }
        *evaluations += 1;
        match path_at(mid) {
            Some(p) if same_class(&p.crossings, &lo.1.crossings) => lo = (mid, p),
            Some(p) => hi = (mid, p),
            // Undefined in between: the change is no later than there.
            None => hi = (mid, hi.1),
        }
    }
}

/// Locates the first path sample reaching the watched set in a step from `p0` (s = 0) to `p1`
/// (s = 1) (None if none does by s = 1): the Illinois method on [`samples_reaching`]'s event
/// function, the minimum over the samples.
pub(crate) fn locate_singular_set(
    mut path_at: impl FnMut(f64) -> Option<PathAt>,
    p0: &PathAt,
    p1: &PathAt,
    tol: f64,
    evaluations: &mut usize,
) -> Option<Located> {
    let f = samples_reaching(&p0.stage_margins, &p1.stage_margins)?;
    let (g0, g1) = (f.value(p0)?, f.value(p1)?);
    if g0 <= 0.0 {
        return None;
    }
    let mut far = None;
    let b = illinois(
        |s| {
            *evaluations += 1;
            let p = path_at(s)?;
            let v = f.value(&p)?;
            if v <= 0.0 {
                far = Some(p);
            }
            Some(v)
        },
        g0,
        g1,
        tol,
        60,
    );
    let far = far.unwrap_or_else(|| p1.clone());
    // The flow ends here whatever the class does: the kind says so (the far side's crossings
    // are in the event).
    Some(Located { s_lo: b.lo, s_hi: b.hi, kind: EventKind::SingularSet, far, function: Some(f), margin: b.g_hi })
}

/// A bracket [lo, hi] of a root of g with g(lo) > 0 ≥ g(hi) (in the orientation given).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bracket {
    /// The end on the side where g > 0.
    pub lo: f64,
    /// g(lo).
    pub g_lo: f64,
    /// The end on the side where g ≤ 0.
    pub hi: f64,
    /// g(hi).
    pub g_hi: f64,
    /// Evaluations of g spent.
    pub evaluations: usize,
}

/// Refines the root of g on [0, 1] from g(0) = `g0` > 0 ≥ g(1) = `g1` by the Illinois-modified
/// secant method (the method of CVODE's rootfinding): each new point is the secant point of the
/// bracket, the end kept twice in a row has its value halved, and a point within tol/2 of an end
/// is moved tol/2 inside it, so the bracket shrinks to width ≤ `tol`. `g` returns None where it
/// cannot be evaluated; that point is then treated as the far side (g ≤ 0), which keeps the
/// earliest root. At most `max_evaluations` evaluations (then the bracket reached so far).
pub fn illinois(mut g: impl FnMut(f64) -> Option<f64>, g0: f64, g1: f64, tol: f64, max_evaluations: usize) -> Bracket {
    let mut b = Bracket { lo: 0.0, g_lo: g0, hi: 1.0, g_hi: g1.min(0.0), evaluations: 0 };
    // Which end was kept last: -1 lo, +1 hi, 0 none yet.
    let mut kept = 0;
    while b.hi - b.lo > tol && b.evaluations < max_evaluations {
        let width = b.hi - b.lo;
        let mut s = if b.g_lo - b.g_hi > 0.0 { b.lo + width * b.g_lo / (b.g_lo - b.g_hi) } else { b.lo + 0.5 * width };
        if !s.is_finite() {
            s = b.lo + 0.5 * width;
        }
        let margin = 0.5 * tol;
        s = s.clamp(b.lo + margin.min(0.5 * width), b.hi - margin.min(0.5 * width));
        b.evaluations += 1;
        match g(s) {
            Some(v) if v > 0.0 => {
                b.lo = s;
                b.g_lo = v;
                if kept == 1 {
                    b.g_hi *= 0.5;
                }
                kept = 1;
            }
            v => {
                b.hi = s;
                // An undefined point counts as the far side with a value that keeps the secant
                // from jumping past it.
                b.g_hi = v.unwrap_or(-b.g_lo).min(0.0);
                if kept == -1 {
                    b.g_lo *= 0.5;
                }
                kept = -1;
            }
        }
    }
    b
}

#[cfg(test)]
mod tests;
