//! Pole crossings: the times t* ∈ [0, T] where a path passes through the representation
//! singularity sin q_a = 0 (for the ball, q4 = kπ: the North Pole for even k, the South Pole for
//! odd k), found from sign changes of sin q_a between samples and refined by bisection on the
//! cubic Hermite interpolant of the samples and their derivatives.

use serde::{Deserialize, Serialize};

/// Which pole a crossing goes through.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Pole {
    /// q_a = 2kπ.
    North,
    /// q_a = (2k+1)π.
    South,
}

impl Pole {
    /// "N" or "S".
    pub fn letter(self) -> &'static str {
        match self {
            Pole::North => "N",
            Pole::South => "S",
        }
    }

    /// The pole at angle `a` (nearest multiple of π).
    pub fn at_angle(a: f64) -> Self {
        if ((a / std::f64::consts::PI).round() as i64).rem_euclid(2) == 0 {
            Pole::North
        } else {
            Pole::South
        }
    }
}

/// A pass through a pole.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Crossing {
    /// Time t* of the crossing.
    pub t: f64,
    /// Ground position x at t*.
    pub x: f64,
    /// Ground position y at t*.
    pub y: f64,
    /// The pole passed.
    pub pole: Pole,
}

/// One sample of a path: time, the watched angle, ground position, and their rates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSample {
    /// Time.
    pub t: f64,
    /// [angle, x, y].
    pub value: [f64; 3],
    /// d/dt of [angle, x, y].
    pub rate: [f64; 3],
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

/// Every crossing of sin(angle) = 0 on the sampled path: one per interval with a strict sign
/// change, and one per stretch of consecutive samples where sin(angle) is exactly 0 (a path that
/// rests on a pole touches it once, at the stretch's first sample).
pub fn find_crossings(samples: &[PathSample]) -> Vec<Crossing> {
    let mut out = Vec::new();
    let at = |p: &PathSample| Crossing { t: p.t, x: p.value[1], y: p.value[2], pole: Pole::at_angle(p.value[0]) };
    if let Some(first) = samples.first() {
        if first.value[0].sin() == 0.0 {
            out.push(at(first));
        }
    }
    for w in samples.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let (sa, sb) = (a.value[0].sin(), b.value[0].sin());
        if sb == 0.0 {
            if sa != 0.0 {
                out.push(at(b));
            }
        } else if sa * sb < 0.0 {
            // Bisection on sin(Hermite(angle)); the bracket holds by the sign change at the ends.
            let f = |s: f64| hermite(a, b, s, 0).sin();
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
            out.push(Crossing {
                t: a.t + s * (b.t - a.t),
                x: hermite(a, b, s, 1),
                y: hermite(a, b, s, 2),
                pole: Pole::at_angle(hermite(a, b, s, 0)),
            });
        }
    }
    out
}

/// The smallest |sin(angle)| over the samples, which shows near misses of a pole.
pub fn min_abs_sin(samples: &[PathSample]) -> f64 {
    samples.iter().map(|p| p.value[0].sin().abs()).fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// angle(t) = a0 + w t with exactly known zeros of sin at t = (kπ − a0)/w.
    fn linear_path(a0: f64, w: f64, n: usize, t_end: f64) -> Vec<PathSample> {
        (0..=n)
            .map(|j| {
                let t = t_end * j as f64 / n as f64;
                PathSample { t, value: [a0 + w * t, 2.0 * t, -t], rate: [w, 2.0, -1.0] }
            })
            .collect()
    }

    #[test]
    fn finds_every_known_zero_with_its_pole() {
        // angle from 0.3 to 0.3 + 10 = 10.3 crosses π, 2π, 3π: S, N, S.
        let path = linear_path(0.3, 5.0, 137, 2.0);
        let c = find_crossings(&path);
        assert_eq!(c.len(), 3);
        for (k, (cr, pole)) in c.iter().zip([Pole::South, Pole::North, Pole::South]).enumerate() {
            let t_true = ((k + 1) as f64 * PI - 0.3) / 5.0;
            assert!((cr.t - t_true).abs() < 1e-12, "t* {} vs {}", cr.t, t_true);
            assert!((cr.x - 2.0 * t_true).abs() < 1e-12 && (cr.y + t_true).abs() < 1e-12);
            assert_eq!(cr.pole, pole);
        }
    }

    #[test]
    fn refines_a_curved_zero_beyond_linear_interpolation() {
        // angle(t) = 1 − t² (sin = 0 at t = 1, the North Pole), on a coarse grid.
        let path: Vec<_> = (0..=7)
            .map(|j| {
                let t = 2.0 * j as f64 / 7.0;
                PathSample { t, value: [1.0 - t * t, t, 0.0], rate: [-2.0 * t, 1.0, 0.0] }
            })
            .collect();
        let c = find_crossings(&path);
        assert_eq!(c.len(), 1);
        assert!((c[0].t - 1.0).abs() < 1e-12, "{}", c[0].t);
        assert_eq!(c[0].pole, Pole::North);
    }

    #[test]
    fn no_crossing_and_near_miss() {
        // angle = π/2 + 1.4 sin t stays in (0, π): no crossing, closest approach sin(π/2 − 1.4).
        let path: Vec<_> = (0..=1000)
            .map(|j| {
                let t = 2.0 * PI * j as f64 / 1000.0;
                PathSample { t, value: [PI / 2.0 + 1.4 * t.sin(), 0.0, 0.0], rate: [1.4 * t.cos(), 0.0, 0.0] }
            })
            .collect();
        assert!(find_crossings(&path).is_empty());
        assert!((min_abs_sin(&path) - (PI / 2.0 - 1.4).sin()).abs() < 1e-5);
    }

    #[test]
    fn resting_on_the_pole_counts_once() {
        let path = linear_path(0.0, 0.0, 50, 2.0); // angle ≡ 0
        assert_eq!(find_crossings(&path).len(), 1);
    }

    #[test]
    fn a_sample_exactly_on_the_pole_counts_once() {
        let path = linear_path(-1.0, 1.0, 2, 2.0); // samples at angle −1, 0, 1
        let c = find_crossings(&path);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].t, 1.0);
    }
}
