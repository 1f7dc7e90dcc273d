//! The set a system watches along its paths, the model's optional part: the ball's poles
//! (sin q4 = 0), the trailer's jackknife, the arm's singular configurations. The set gives a
//! margin m(q) that vanishes on it; a crossing is a sign change of m along a path, and the pole
//! guard's barrier is log m(q)². A system has one or none, as its type says
//! ([`ControlSystem::watched`](crate::model::ControlSystem::watched) returns
//! `Option<&Self::Watched>`; a system without one names [`Unwatched`], which has no values).
//! The set is statically typed so that the margin, evaluated at every RK4 node of every path,
//! is inlined into the integrator's loops.

use nalgebra::{SMatrix, SVector};

/// A watched singular set of a system with `N` states and `M` controls.
pub trait WatchedSet<const N: usize, const M: usize> {
    /// Its words: what it is, what the margin measures, its two kinds of crossing.
    fn describe(&self) -> Watch;

    /// The margin m(q): zero exactly on the set, and of one sign on each side of it where
    /// crossing it is possible (the ball: sin q4).
    fn margin(&self, q: &SVector<f64, N>) -> f64;

    /// ∇m(q), for the barrier's gradient ∇ log m² = 2∇m/m and for m' = ∇m·q' along paths.
    fn margin_gradient(&self, q: &SVector<f64, N>) -> SVector<f64, N>;

    /// Which of [`Watch::kinds`] a crossing next to `q` is.
    fn crossing_kind(&self, q: &SVector<f64, N>) -> CrossingKind;

    /// A speed hook: m(q) and ∇m(q) when G(q) is known (the integrator has G at every node and
    /// stage, and needs both for crossings and the barrier). Systems override it to take them
    /// from G (an override must give the default's result to rounding). Default:
    /// [`Self::margin`] and [`Self::margin_gradient`].
    #[inline]
    fn margin_given_g(&self, q: &SVector<f64, N>, _g: &SMatrix<f64, N, M>) -> (f64, SVector<f64, N>) {
        (self.margin(q), self.margin_gradient(q))
    }
}

/// The watched set of a system that watches nothing: a type without values, so that
/// `Option<&Unwatched>` is always None and none of its methods can run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unwatched {}

impl<const N: usize, const M: usize> WatchedSet<N, M> for Unwatched {
    fn describe(&self) -> Watch {
        match *self {}
    }
    fn margin(&self, _q: &SVector<f64, N>) -> f64 {
        match *self {}
    }
    fn margin_gradient(&self, _q: &SVector<f64, N>) -> SVector<f64, N> {
        match *self {}
    }
    fn crossing_kind(&self, _q: &SVector<f64, N>) -> CrossingKind {
        match *self {}
    }
}

/// The words of a watched set, for the reports and the recording: what it is, what its margin
/// measures, and its two kinds of crossing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Watch {
    /// What is watched, for people: "pole", "jackknife", "singular arm".
    pub name: &'static str,
    /// How the margin reads in tables and plots: "|sin q4|", "cos β", "σ_min(∂k/∂q)".
    pub margin: &'static str,
    /// The two kinds of crossing (short label, name), e.g. ("N", "North Pole"), ("S", "South Pole").
    pub kinds: [(&'static str, &'static str); 2],
}

/// Which of a watched set's two kinds of crossing (the ball's North and South Pole, the
/// trailer's jackknife to the left and to the right).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "usize", into = "usize"))]
pub enum CrossingKind {
    /// The first of [`Watch::kinds`] (the ball's North Pole).
    First,
    /// The second of [`Watch::kinds`] (the ball's South Pole).
    Second,
}

impl CrossingKind {
    /// 0 for the first kind, 1 for the second (the number the JSON documents write).
    pub fn index(self) -> usize {
        match self {
            CrossingKind::First => 0,
            CrossingKind::Second => 1,
        }
    }

    /// The kind of index 0 or 1 (None for any other number).
    pub fn from_index(i: usize) -> Option<Self> {
        match i {
            0 => Some(CrossingKind::First),
            1 => Some(CrossingKind::Second),
            _ => None,
        }
    }
}

impl From<CrossingKind> for usize {
    fn from(k: CrossingKind) -> usize {
        k.index()
    }
}

/// A crossing kind's number that is neither 0 nor 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("crossing kind {index} is not 0 or 1")]
pub struct NoSuchKind {
    /// The number given.
    pub index: usize,
}

impl TryFrom<usize> for CrossingKind {
    type Error = NoSuchKind;
    fn try_from(i: usize) -> Result<Self, NoSuchKind> {
        CrossingKind::from_index(i).ok_or(NoSuchKind { index: i })
    }
}

impl Watch {
    /// The short label of a crossing of `kind` ("N", "S").
    pub fn label(&self, kind: CrossingKind) -> &'static str {
        self.kinds[kind.index()].0
    }
}
