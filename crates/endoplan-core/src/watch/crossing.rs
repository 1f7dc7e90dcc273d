//! Crossings of a system's watched singular set: the times t* ∈ [0, T] where the margin m(q)
//! (see [`crate::model::Watch`]; for the ball m = sin q4, whose zeros are the North Pole for
//! q4 ≡ 0 and the South Pole for q4 ≡ π) changes sign between samples, refined by bisection on
//! the cubic Hermite interpolant of the samples of m and their derivatives m' = ∇m·q'.

use crate::model::CrossingKind;

/// A pass through the watched set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// Time t* of the crossing.
    pub t: f64,
    /// Ground position x at t*.
    pub x: f64,
    /// Ground position y at t*.
    pub y: f64,
    /// Which of the watch's two kinds (the ball's North or South Pole); its label is the
    /// watch's ([`crate::model::Watch::label`]).
    pub kind: CrossingKind,
}

/// One sample of a path: time, the margin and the ground position, their rates, and the kind of
/// crossing the system would call one next to this sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSample {
    /// Time.
    pub t: f64,
    /// [m, x, y].
    pub value: [f64; 3],
    /// d/dt of [m, x, y].
    pub rate: [f64; 3],
    /// The system's crossing kind at this sample.
    pub kind: CrossingKind,
}

/// Cubic Hermite interpolation on [a, b] at fraction s ∈ [0, 1].
fn hermite(a: &PathSample, b: &PathSample, s: f64, i: usize) -> f64 {
    let h = b.t - a.t;
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * a.value[i]
        + (s3 - 2.0 * s2 + s) * h * a.rate[i]
        + (-2.0 * s3 + 3.0 * s2) * b.value[i]
        + (s3 - s2) * h * b.rate[i]
}

/// Every crossing of m = 0 on the sampled path: one per interval with a strict sign change, and
/// one per stretch of consecutive samples where m is exactly 0 (a path that rests on a pole
/// touches it once, at the stretch's first sample).
pub fn find_crossings(samples: &[PathSample]) -> Vec<Crossing> {
    let mut out = Vec::new();
    let crossing = |t, x, y, kind| Crossing { t, x, y, kind };
    let at = |p: &PathSample| crossing(p.t, p.value[1], p.value[2], p.kind);
    if let Some(first) = samples.first() {
        if first.value[0] == 0.0 {
            out.push(at(first));
        }
    }
    for w in samples.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let (sa, sb) = (a.value[0], b.value[0]);
        if !crosses_between(sa, sb) {
            continue;
        }
        if sb == 0.0 {
            out.push(at(b));
        } else {
            // Bisection on the Hermite interpolant of m; the bracket holds by the sign change at
            // the ends.
            let f = |s: f64| hermite(a, b, s, 0);
            let (mut lo, mut hi, mut flo) = (0.0_f64, 1.0_f64, sa);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                let fm = f(mid);
                if (fm < 0.0) == (flo < 0.0) && fm != 0.0 {
                    lo = mid;
                    flo = fm;
                } else {
                    hi = mid;
                }
            }
            let s = 0.5 * (lo + hi);
            let kind = if s < 0.5 { a.kind } else { b.kind };
            out.push(crossing(a.t + s * (b.t - a.t), hermite(a, b, s, 1), hermite(a, b, s, 2), kind));
        }
    }
    out
}

/// Whether [`find_crossings`] finds a crossing on samples whose margins are `margins`, from the
/// margins alone: the first is 0, or an interval ends on 0 from a non-zero margin, or its ends'
/// margins have strictly opposite signs (m_{j−1}·m_j < 0). A guarded step rejects a candidate
/// whose path crosses before anything else of the path is gathered.
pub fn any_crossing(margins: impl IntoIterator<Item = f64>) -> bool {
    let mut prev = f64::NAN; // before the first sample (see crosses_between)
    for m in margins {
        if crosses_between(prev, m) {
            return true;
        }
        prev = m;
    }
    false
}

/// Whether [`find_crossings`] finds a crossing in the interval between two samples with margins
/// `prev` and `m`: it ends on 0 from a non-zero margin, or m_{j−1}·m_j < 0. With `prev` = NaN
/// (no sample before) it is whether the first sample lies on the set (m = 0).
#[inline]
pub fn crosses_between(prev: f64, m: f64) -> bool {
    (m == 0.0 && prev != 0.0) || prev * m < 0.0
}

/// The smallest |m| over the samples, which shows near misses of the watched set.
pub fn min_abs_margin(samples: &[PathSample]) -> f64 {
    samples.iter().map(|p| p.value[0].abs()).fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A sample of a ball-like path with watched angle a and rate a': m = sin a, m' = cos a · a',
    /// kind North (0) next to even multiples of π.
    fn sample(t: f64, a: f64, da: f64, x: [f64; 2], dx: [f64; 2]) -> PathSample {
        let kind =
            if ((a / PI).round() as i64).rem_euclid(2) == 0 { CrossingKind::First } else { CrossingKind::Second };
        PathSample { t, value: [a.sin(), x[0], x[1]], rate: [a.cos() * da, dx[0], dx[1]], kind }
    }

    /// angle(t) = a0 + w t with exactly known zeros of sin at t = (kπ − a0)/w.
    fn linear_path(a0: f64, w: f64, n: usize, t_end: f64) -> Vec<PathSample> {
        (0..=n)
            .map(|j| {
                let t = t_end * j as f64 / n as f64;
                sample(t, a0 + w * t, w, [2.0 * t, -t], [2.0, -1.0])
            })
            .collect()
    }

    #[test]
    fn finds_every_known_zero_with_its_pole() {
        // angle from 0.3 to 0.3 + 10 = 10.3 crosses π, 2π, 3π: S, N, S.
        let path = linear_path(0.3, 5.0, 137, 2.0);
        let c = find_crossings(&path);
        assert_eq!(c.len(), 3);
        for (k, (cr, kind)) in
            c.iter().zip([CrossingKind::Second, CrossingKind::First, CrossingKind::Second]).enumerate()
        {
            let t_true = ((k + 1) as f64 * PI - 0.3) / 5.0;
            assert!((cr.t - t_true).abs() < 1e-9, "t* {} vs {}", cr.t, t_true);
            assert!((cr.x - 2.0 * t_true).abs() < 1e-9 && (cr.y + t_true).abs() < 1e-9);
            assert_eq!(cr.kind, kind);
        }
    }

    #[test]
    fn refines_a_curved_zero_beyond_linear_interpolation() {
        // m(t) = 1 − t² (zero at t = 1), on a coarse grid: the cubic Hermite interpolant of a
        // quadratic is exact, linear interpolation would miss by about 0.03.
        let path: Vec<_> = (0..=7)
            .map(|j| {
                let t = 2.0 * j as f64 / 7.0;
                PathSample { t, value: [1.0 - t * t, t, 0.0], rate: [-2.0 * t, 1.0, 0.0], kind: CrossingKind::First }
            })
            .collect();
        let c = find_crossings(&path);
        assert_eq!(c.len(), 1);
        assert!((c[0].t - 1.0).abs() < 1e-12, "{}", c[0].t);
        assert_eq!(c[0].kind, CrossingKind::First);
    }

    #[test]
    fn no_crossing_and_near_miss() {
        // angle = π/2 + 1.4 sin t stays in (0, π): no crossing, closest approach sin(π/2 − 1.4).
        let path: Vec<_> = (0..=1000)
            .map(|j| {
                let t = 2.0 * PI * j as f64 / 1000.0;
                sample(t, PI / 2.0 + 1.4 * t.sin(), 1.4 * t.cos(), [0.0; 2], [0.0; 2])
            })
            .collect();
        assert!(find_crossings(&path).is_empty());
        assert!((min_abs_margin(&path) - (PI / 2.0 - 1.4).sin()).abs() < 1e-5);
    }

    #[test]
    fn any_crossing_is_whether_find_crossings_finds_one() {
        // Every sequence of up to 5 margins from a set with both zeros, tiny values and NaN.
        let values = [-1.0, -1e-300, -0.0, 0.0, 2e-310, 0.5, f64::NAN];
        let n = values.len();
        for len in 0..=5u32 {
            for code in 0..n.pow(len) {
                let margins: Vec<f64> = (0..len).map(|i| values[code / n.pow(i) % n]).collect();
                let path: Vec<PathSample> = margins
                    .iter()
                    .enumerate()
                    .map(|(j, &m)| PathSample {
                        t: j as f64,
                        value: [m, 0.0, 0.0],
                        rate: [0.0; 3],
                        kind: CrossingKind::First,
                    })
                    .collect();
                assert_eq!(any_crossing(margins.iter().copied()), !find_crossings(&path).is_empty(), "{margins:?}");
            }
        }
    }

    #[test]
    fn resting_on_the_pole_counts_once() {
        let path = linear_path(0.0, 0.0, 50, 2.0); // angle ≡ 0
        assert_eq!(find_crossings(&path).len(), 1);
    }

    #[test]
    fn a_sample_exactly_on_the_pole_counts_once() {
        // m at the samples: −1, 0, 1.
        let path: Vec<_> = (0..3)
            .map(|j| PathSample {
                t: j as f64,
                value: [j as f64 - 1.0, 0.0, 0.0],
                rate: [1.0, 0.0, 0.0],
                kind: CrossingKind::Second,
            })
            .collect();
        let c = find_crossings(&path);
        assert_eq!(c.len(), 1);
        assert_eq!((c[0].t, c[0].kind), (1.0, CrossingKind::Second));
    }
}
