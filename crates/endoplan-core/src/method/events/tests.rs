use super::*;
use crate::watch::crossing::find_crossings;

/// The toy path family of a step: m(t; s) = (t − ½)² − c(s) on 101 nodes of [0, 1], with its
/// rate in t, so that a pair of crossings exists around t = ½ exactly where c(s) > 0.
fn toy_path(c: impl Fn(f64) -> f64, s: f64) -> PathAt {
    let samples: Vec<PathSample> = (0..=100)
        .map(|j| {
            let t = j as f64 / 100.0;
            let m = (t - 0.5) * (t - 0.5) - c(s);
            PathSample { t, value: [m, t, 0.0], rate: [2.0 * (t - 0.5), 1.0, 0.0], kind: CrossingKind::First }
        })
        .collect();
    let crossings = find_crossings(&samples);
    PathAt { samples, crossings, stage_margins: Vec::new() }
}

/// The first s of a grid of `n` points on [0, 1] whose path's class differs from s = 0's: an
/// independent location of the change, by brute force.
fn grid_change(c: &impl Fn(f64) -> f64, n: usize) -> f64 {
    let first = toy_path(c, 0.0).crossings;
    (1..=n).map(|i| i as f64 / n as f64).find(|&s| !same_class(&toy_path(c, s).crossings, &first)).unwrap_or(1.0)
}

#[test]
fn a_crossing_pair_appearing_is_located_at_the_closed_form_theta_and_on_the_fine_grid() {
    // c(s) = 0.2 sin 3s − 0.1 turns positive at s* = asin(½)/3 = π/18: a pair appears there.
    let c = |s: f64| 0.2 * (3.0 * s).sin() - 0.1;
    let exact = std::f64::consts::PI / 18.0;
    for tol in [1e-2, 1e-4, 1e-8] {
        let mut evaluations = 0;
        let l =
            locate_class_change(|s| Some(toy_path(c, s)), toy_path(c, 0.0), toy_path(c, 1.0), tol, &mut evaluations);
        assert_eq!(l.kind, EventKind::CrossingAppears);
        assert!(l.s_hi - l.s_lo <= tol * (1.0 + 1e-12), "width {} at tol {tol}", l.s_hi - l.s_lo);
        assert!(l.s_lo <= exact && exact <= l.s_hi, "[{}, {}] vs {exact}", l.s_lo, l.s_hi);
        assert_eq!(l.far.crossings.len(), 2, "the far side holds the new pair");
        assert!(evaluations <= 40, "{evaluations} evaluations at tol {tol}");
    }
    // And the fine grid's first changed point is inside the bracket at its resolution.
    let grid = grid_change(&c, 100_000);
    let mut evaluations = 0;
    let l = locate_class_change(|s| Some(toy_path(c, s)), toy_path(c, 0.0), toy_path(c, 1.0), 1e-6, &mut evaluations);
    assert!(l.s_lo <= grid && grid <= l.s_hi + 1e-5, "grid {grid} vs [{}, {}]", l.s_lo, l.s_hi);
    // The event's θ* maps the bracket into the step's θ range, and its place is the touch.
    let e = l.event(10.0, 2.0, 7);
    assert!((e.theta - (10.0 + 2.0 * exact)).abs() <= 2.0 * 1e-6, "θ* {}", e.theta);
    assert!((e.t - 0.5).abs() <= 0.01, "t* {}", e.t);
    assert_eq!(e.step, 7);
}

#[test]
fn a_crossing_pair_disappearing_is_located_and_named_so() {
    // c(s) = 0.1 − 0.3 s² turns negative at s* = 1/√3: the pair disappears there.
    let c = |s: f64| 0.1 - 0.3 * s * s;
    let exact = (1.0f64 / 3.0).sqrt();
    let mut evaluations = 0;
    let l = locate_class_change(|s| Some(toy_path(c, s)), toy_path(c, 0.0), toy_path(c, 1.0), 1e-9, &mut evaluations);
    assert_eq!(l.kind, EventKind::CrossingDisappears);
    assert!(l.s_lo <= exact && exact <= l.s_hi, "[{}, {}] vs {exact}", l.s_lo, l.s_hi);
    assert!(l.far.crossings.is_empty());
}

#[test]
fn a_stage_sample_reaching_the_set_is_located_where_its_margin_meets_the_threshold() {
    // Stage margins m_i(s) = 0.3 − s·w_i with w_i = i/10 for 9 samples: the last (w = 0.8)
    // reaches SINGULAR_MARGIN first, at s* = (0.3 − 1e-7)/0.8.
    let path = |s: f64| PathAt {
        samples: Vec::new(),
        crossings: Vec::new(),
        stage_margins: (0..9).map(|i| 0.3 - s * i as f64 / 10.0).collect(),
    };
    let exact = (0.3 - SINGULAR_MARGIN) / 0.8;
    let mut evaluations = 0;
    let l = locate_singular_set(|s| Some(path(s)), &path(0.0), &path(1.0), 1e-10, &mut evaluations)
        .expect("the step reaches the set");
    assert_eq!(l.kind, EventKind::SingularSet);
    assert!(l.s_lo <= exact && exact <= l.s_hi, "[{}, {}] vs {exact}", l.s_lo, l.s_hi);
    assert!(locate_singular_set(|s| Some(path(s)), &path(0.0), &path(0.3), 1e-10, &mut evaluations).is_none());
}

#[test]
fn illinois_locates_a_simple_root_to_the_tolerance_in_few_evaluations() {
    // g(s) = cos(3s) − 0.2 has its root at s* = acos(0.2)/3 in (0, 1).
    let root = 0.2f64.acos() / 3.0;
    for tol in [1e-2, 1e-6, 1e-12] {
        let g = |s: f64| Some((3.0 * s).cos() - 0.2);
        let b = illinois(g, g(0.0).unwrap(), g(1.0).unwrap(), tol, 100);
        assert!(b.hi - b.lo <= tol, "width {}", b.hi - b.lo);
        assert!(b.lo <= root && root <= b.hi, "[{}, {}] vs {root}", b.lo, b.hi);
        assert!(b.evaluations <= 12, "{} evaluations at tol {tol}", b.evaluations);
    }
}

#[test]
fn illinois_keeps_the_earliest_side_of_an_undefined_region() {
    // g undefined on s > 0.6, positive before 0.5 and negative in (0.5, 0.6].
    let g = |s: f64| if s > 0.6 { None } else { Some(0.5 - s) };
    let b = illinois(g, 0.5, -1.0, 1e-9, 200);
    assert!((b.lo - 0.5).abs() < 1e-9 && b.hi - b.lo <= 1e-9, "[{}, {}]", b.lo, b.hi);
}
