//! Polylines thinned to the points the viewer can tell apart, in one pass: a point is dropped
//! when the chord between the kept points around it passes within a tolerance ε of it, measured
//! at the same parameter u (the curves of a panel: u = the drawn t axis, ε on the drawn value; a
//! path: u = the sample's index, ε/√3 on each coordinate, so within ε in space). Every dropped
//! point therefore lies within ε of the segment that replaces it: the drawn line moves by at most
//! ε (the paths at ε = [`PATH_TOLERANCE`] m, the curve panels at ε = [`CURVE_TOLERANCE`] panel
//! units, a tenth of a pixel or less in the default layout).
//!
//! The pass: from the last kept point a, each further point i allows the chord slopes
//! (v_i ± ε − v_a) / (u_i − u_a) in every coordinate; the chord from a to the next point j is
//! kept while its slopes lie in what all points between a and j allow, else j − 1 is kept and
//! becomes a. O(n) (Ramer–Douglas–Peucker, tried first, cost more CPU time than the smaller
//! recording saved).
//!
//! Why: the curves and paths of the kept iterates were most of the recording's bytes, and their
//! encoding (lz4, Arrow IPC) and gathering a good part of its CPU time; the smooth curves of a
//! plan need a few dozen of their ≤ 301 samples for the same picture (docs/recording.md, "What
//! the recording costs").

/// The tolerance of a run's 3D path (m): half a millimetre.
pub const PATH_TOLERANCE: f32 = 5e-4;

/// The tolerance of a curve in its panel (panel units; a panel is 1.5 × 0.8 of them, about
/// 190 × 100 px in the default layout at 1600 × 1000): 1/1000 of the panel's height.
pub const CURVE_TOLERANCE: f32 = 8e-4;

/// The points of `points` that the pass keeps: point i has parameter `u(i)` (strictly
/// increasing) and values `v(p_i)` (D of them), each to stay within `tol` of the chord at u(i).
fn thin<const P: usize, const D: usize>(
    points: &[[f32; P]],
    tol: f64,
    u: impl Fn(usize) -> f64,
    v: impl Fn(&[f32; P]) -> [f64; D],
) -> Vec<[f32; P]> {
    let n = points.len();
    let mut out = Vec::with_capacity(n);
    out.push(points[0]);
    let (mut lo, mut hi) = ([f64::NEG_INFINITY; D], [f64::INFINITY; D]);
    let (mut ua, mut va) = (u(0), v(&points[0]));
    let mut i = 1;
    while i < n {
        let (per_du, vi) = (1.0 / (u(i) - ua), v(&points[i]));
        let fits = (0..D).all(|c| {
            let s = (vi[c] - va[c]) * per_du;
            lo[c] <= s && s <= hi[c]
        });
        if !fits {
            // The chord from a to i − 1 fitted (i − 1 was checked against a): i − 1 is kept.
            let a = i - 1;
            (ua, va) = (u(a), v(&points[a]));
            out.push(points[a]);
            (lo, hi) = ([f64::NEG_INFINITY; D], [f64::INFINITY; D]);
            continue;
        }
        for c in 0..D {
            let d = vi[c] - va[c];
            lo[c] = lo[c].max((d - tol) * per_du);
            hi[c] = hi[c].min((d + tol) * per_du);
        }
        i += 1;
    }
    out.push(points[n - 1]);
    out
}

/// The points of a curve `points` (x, y) with x strictly increasing that the pass keeps at
/// tolerance `tol` on y: every dropped point is within `tol` (vertically, hence also in the
/// plane) of the segment between the kept points around it. Fewer than three points, a
/// tolerance that is not positive, a non-finite coordinate or an x that does not increase leave
/// the points as they are.
pub fn simplify_curve(points: Vec<[f32; 2]>, tol: f32) -> Vec<[f32; 2]> {
    let finite = points.iter().flatten().all(|x| x.is_finite());
    if points.len() < 3 || !(tol > 0.0) || !finite || points.windows(2).any(|w| w[1][0] <= w[0][0]) {
        return points;
    }
    thin(&points, f64::from(tol), |i| f64::from(points[i][0]), |p| [f64::from(p[1])])
}

/// The points of a path `points` (its samples in order, equally spaced in time) that the pass
/// keeps at tolerance `tol`: every dropped point is within `tol` of the point of the segment
/// between the kept points around it at the same fraction of the samples between them. Fewer
/// than three points, a tolerance that is not positive or a non-finite coordinate leave the
/// points as they are.
pub fn simplify_path<const D: usize>(points: Vec<[f32; D]>, tol: f32) -> Vec<[f32; D]> {
    if points.len() < 3 || !(tol > 0.0) || !points.iter().flatten().all(|x| x.is_finite()) {
        return points;
    }
    let per_coordinate = f64::from(tol) / (D as f64).sqrt();
    thin(&points, per_coordinate, |i| i as f64, |p| p.map(f64::from))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance of `p` from the segment `a`–`b`.
    fn segment_distance<const D: usize>(p: &[f32; D], a: &[f32; D], b: &[f32; D]) -> f64 {
        let f = |x: &[f32; D], i: usize| f64::from(x[i]);
        let ab2: f64 = (0..D).map(|i| (f(b, i) - f(a, i)).powi(2)).sum();
        let dot: f64 = (0..D).map(|i| (f(p, i) - f(a, i)) * (f(b, i) - f(a, i))).sum();
        let s = if ab2 > 0.0 { (dot / ab2).clamp(0.0, 1.0) } else { 0.0 };
        (0..D).map(|i| (f(p, i) - f(a, i) - s * (f(b, i) - f(a, i))).powi(2)).sum::<f64>().sqrt()
    }

    /// Checks that `thin` is a subsequence of `line` with its ends, and that every point of
    /// `line` between two kept points lies within `tol` of the segment between them.
    fn check<const D: usize>(line: &[[f32; D]], thin: &[[f32; D]], tol: f32) {
        assert_eq!((thin[0], thin[thin.len() - 1]), (line[0], line[line.len() - 1]));
        let mut at = Vec::new();
        let mut from = 0;
        for p in thin {
            let i = (from..line.len()).find(|&i| line[i] == *p).expect("a subsequence");
            at.push(i);
            from = i + 1;
        }
        for w in at.windows(2) {
            for p in &line[w[0]..=w[1]] {
                let d = segment_distance(p, &line[w[0]], &line[w[1]]);
                assert!(d <= f64::from(tol) + 1e-6, "tol {tol}: a point {d} from its segment");
            }
        }
    }

    fn wiggly(n: usize) -> Vec<[f32; 2]> {
        (0..n)
            .map(|i| {
                let t = i as f32 / (n - 1) as f32;
                [1.5 * t, 0.4 + 0.3 * (7.0 * t).sin() + 0.05 * (40.0 * t).cos()]
            })
            .collect()
    }

    fn helix(n: usize) -> Vec<[f32; 3]> {
        (0..n)
            .map(|i| {
                let t = i as f32 / (n - 1) as f32;
                [(2.0 * t).cos() + 3.0 * t * t, (2.0 * t).sin(), 0.5 + 0.1 * t]
            })
            .collect()
    }

    /// Every point of a smooth curve and of a path lies within the tolerance of the thinned
    /// line, which keeps the ends, is a subsequence of the original, and is shorter.
    #[test]
    fn every_dropped_point_is_within_the_tolerance() {
        for tol in [1e-4, 8e-4, 1e-2] {
            let line = wiggly(301);
            let thin = simplify_curve(line.clone(), tol);
            assert!(thin.len() < line.len(), "tol {tol}: {} of {}", thin.len(), line.len());
            check(&line, &thin, tol);
            let path = helix(251);
            let thin = simplify_path(path.clone(), tol);
            assert!(thin.len() < path.len(), "tol {tol}: {} of {}", thin.len(), path.len());
            check(&path, &thin, tol);
        }
    }

    /// A straight line becomes its two ends; a spike is kept with its corners; a path that turns
    /// back keeps its turn.
    #[test]
    fn corners_are_kept() {
        let straight: Vec<[f32; 2]> = (0..50).map(|i| [i as f32, 2.0 * i as f32 + 1.0]).collect();
        assert_eq!(simplify_curve(straight.clone(), 1e-3), vec![[0.0, 1.0], [49.0, 99.0]]);
        let line: Vec<[f32; 3]> = straight.iter().map(|p| [p[0], p[1], 0.5]).collect();
        assert_eq!(simplify_path(line, 1e-3), vec![[0.0, 1.0, 0.5], [49.0, 99.0, 0.5]]);
        let mut spike: Vec<[f32; 2]> = (0..21).map(|i| [i as f32 / 10.0, 0.0]).collect();
        spike[13][1] = 0.01;
        let want = vec![[0.0, 0.0], [1.2, 0.0], [1.3, 0.01], [1.4, 0.0], [2.0, 0.0]];
        assert_eq!(simplify_curve(spike, 1e-3), want);
        let back = vec![[0.0, 0.0, 0.5], [1.0, 0.0, 0.5], [2.0, 0.0, 0.5], [1.5, 0.0, 0.5], [1.0, 0.0, 0.5]];
        let thin = simplify_path(back.clone(), 1e-3);
        assert_eq!(thin, vec![[0.0, 0.0, 0.5], [2.0, 0.0, 0.5], [1.0, 0.0, 0.5]]);
        check(&back, &thin, 1e-3);
    }

    /// Short lines, no tolerance, non-finite coordinates and a curve whose x does not increase
    /// are left untouched.
    #[test]
    fn what_is_left_alone() {
        let two = vec![[0.0f32, 0.0], [1.0, 1.0]];
        assert_eq!(simplify_curve(two.clone(), 1.0), two);
        let line = wiggly(20);
        assert_eq!(simplify_curve(line.clone(), 0.0), line);
        let mut bad = wiggly(20);
        bad[5][1] = f32::NAN;
        assert_eq!(simplify_curve(bad.clone(), 1.0).len(), 20);
        let mut back = wiggly(20);
        back[7][0] = back[6][0];
        assert_eq!(simplify_curve(back.clone(), 1.0), back);
        let mut path = helix(20);
        path[3][2] = f32::INFINITY;
        assert_eq!(simplify_path(path.clone(), 1.0).len(), 20);
    }
}
