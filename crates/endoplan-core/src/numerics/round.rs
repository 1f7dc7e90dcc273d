//! Rounding to an integer without the library call.

/// `x.round() as i64`: x rounded half away from zero, with the saturating conversion (NaN → 0,
/// ±∞ and |x| ≥ 2⁶³ → i64::MAX/MIN). On x86-64's baseline instruction set (no SSE4.1
/// `roundsd`) `f64::round` is a call into libm; the crossing kind of every path sample took one.
/// For |x| < 2⁵², t = trunc(x) is the truncating conversion and x − t is exact (the fraction of
/// x, representable in x's own precision), so the half-way test on it is exact; from 2⁵² on
/// every double is an integer and the conversion alone is `round`'s result.
#[inline]
pub fn round_to_i64(x: f64) -> i64 {
    const TWO_52: f64 = 4_503_599_627_370_496.0;
    if x.abs() < TWO_52 {
        let t = x as i64;
        let f = x - t as f64;
        if f >= 0.5 {
            t + 1
        } else if f <= -0.5 {
            t - 1
        } else {
            t
        }
    } else {
        x as i64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_the_library_round() {
        let mut xs = vec![0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, f64::MAX, f64::MIN, 1e300, -1e19];
        for k in -2000..=2000 {
            let half = k as f64 * 0.5;
            xs.extend([half, half.next_up(), half.next_down(), k as f64 * 0.3183098861837907, k as f64 * 1e12 + 0.5]);
        }
        for e in [51, 52, 53, 62, 63, 64] {
            let p = 2f64.powi(e);
            xs.extend([p, p.next_up(), p.next_down(), p - 0.5, p + 0.5, -p, -p.next_up(), -p.next_down()]);
        }
        for x in xs {
            assert_eq!(round_to_i64(x), x.round() as i64, "x = {x:e}");
        }
    }
}
