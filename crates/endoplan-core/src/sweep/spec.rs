//! The sets of problems a sweep solves: a grid of targets over the system's output coordinates
//! (`--grid A0:A1:NA,B0:B1:NB[,…]`, for the ball (x, y[, ψ])), random targets in a box
//! (`--random N --seed S [--box A0:A1,B0:B1[,…]]`), and the
//! horizons (`--horizons T1,T2,…`). Parsing and drawing are deterministic: the same strings and
//! seed give the same targets in the same order.

use std::fmt;

pub use crate::config::ranges::{BOX_FORM, GRID_AXIS_MAX, GRID_FORM, PROBLEMS_MAX, RANDOM_MAX};
use crate::config::{ParamId, COMPONENT_MAX};
use crate::sweep::error::SweepError;

/// `n` evenly spaced values from `lo` to `hi` inclusive (`n` = 1 gives `lo`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    /// First value.
    pub lo: f64,
    /// Last value.
    pub hi: f64,
    /// Number of values.
    pub n: usize,
}

impl Axis {
    /// Value `i` of the axis: lo + i·(hi − lo)/(n − 1), with the last one exactly `hi`.
    pub fn value(&self, i: usize) -> f64 {
        if self.n <= 1 || i == 0 {
            self.lo
        } else if i + 1 == self.n {
            self.hi
        } else {
            self.lo + (self.hi - self.lo) * (i as f64 / (self.n - 1) as f64)
        }
    }

    /// Every value in order.
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.n).map(|i| self.value(i))
    }

    /// The spacing between neighbours (0 for a single value).
    pub fn spacing(&self) -> f64 {
        if self.n <= 1 {
            0.0
        } else {
            (self.hi - self.lo) / (self.n - 1) as f64
        }
    }
}

/// A grid of targets: `axes[i]` sweeps output coordinate i (the first 2 to r coordinates); the
/// coordinates after them are taken from the base target.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// One axis per swept output coordinate, in order.
    pub axes: Vec<Axis>,
}

/// An interval [lo, hi].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

/// A box of targets for random sampling: `intervals[i]` for output coordinate i (the first 2 to
/// r coordinates); the coordinates after them are taken from the base target.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetBox {
    /// One interval per drawn output coordinate, in order.
    pub intervals: Vec<Interval>,
}

fn bad(flag: ParamId, spec: &str, problem: String, expected: &str) -> SweepError {
    SweepError::BadSpec { flag, spec: spec.to_string(), problem, expected: expected.to_string() }
}

fn number(flag: ParamId, spec: &str, expected: &str, axis: &str, text: &str) -> Result<f64, SweepError> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| bad(flag, spec, format!("'{}' in the {axis} range is not a number", text.trim()), expected))?;
    if !(v.is_finite() && v.abs() <= COMPONENT_MAX) {
        return Err(bad(flag, spec, format!("{v} in the {axis} range is out of range"), expected));
    }
    Ok(v)
}

fn ordered(flag: ParamId, spec: &str, expected: &str, axis: &str, lo: f64, hi: f64) -> Result<(), SweepError> {
    if lo > hi {
        return Err(bad(flag, spec, format!("the {axis} range {lo}:{hi} is reversed"), expected));
    }
    Ok(())
}

/// One parsed range: axis name, LO, HI, and the fields after them.
type Range<'s, 'n> = (&'n str, f64, f64, Vec<&'s str>);

/// Splits `spec` into 2 to `names.len()` comma-separated ranges (one per output coordinate, in
/// order), each `LO:HI` followed by `extra` more `:`-fields; checks LO ≤ HI. Returns, per range,
/// its coordinate's name, LO, HI and the extra fields. `shape` names the range's form in
/// messages ("LO:HI:N").
fn split_ranges<'s, 'n>(
    flag: ParamId,
    spec: &'s str,
    names: &[&'n str],
    form: &str,
    shape: &str,
    extra: usize,
) -> Result<Vec<Range<'s, 'n>>, SweepError> {
    let parts: Vec<&str> = spec.split(',').collect();
    if !(2..=names.len().max(2)).contains(&parts.len()) {
        let form = format!("{form}, 2 to {} ranges over ({})", names.len(), names.join(", "));
        return Err(bad(flag, spec, format!("got {} comma-separated range(s)", parts.len()), &form));
    }
    let mut out = Vec::with_capacity(parts.len());
    for (part, axis) in parts.iter().zip(names.iter().copied()) {
        let f: Vec<&str> = part.split(':').collect();
        if f.len() != 2 + extra {
            return Err(bad(flag, spec, format!("the {axis} range '{part}' is not {shape}"), form));
        }
        let lo = number(flag, spec, form, axis, f[0])?;
        let hi = number(flag, spec, form, axis, f[1])?;
        ordered(flag, spec, form, axis, lo, hi)?;
        out.push((axis, lo, hi, f[2..].to_vec()));
    }
    Ok(out)
}

/// Parses `--grid A0:A1:NA,B0:B1:NB[,…]` over the output coordinates `names`.
pub fn parse_grid(spec: &str, names: &[&str]) -> Result<Grid, SweepError> {
    let flag = ParamId::Grid;
    let mut axes = Vec::with_capacity(names.len());
    for (axis, lo, hi, rest) in split_ranges(flag, spec, names, GRID_FORM, "LO:HI:N", 1)? {
        let count = rest[0].trim();
        let n: usize = count
            .parse()
            .map_err(|_| bad(flag, spec, format!("the {axis} count '{count}' is not a whole number"), GRID_FORM))?;
        if !(1..=GRID_AXIS_MAX).contains(&n) {
            return Err(bad(flag, spec, format!("the {axis} count {n} is out of range"), GRID_FORM));
        }
        axes.push(Axis { lo, hi, n });
    }
    Ok(Grid { axes })
}

/// Parses `--box A0:A1,B0:B1[,…]` over the output coordinates `names`.
pub fn parse_box(spec: &str, names: &[&str]) -> Result<TargetBox, SweepError> {
    let intervals = split_ranges(ParamId::Box, spec, names, BOX_FORM, "LO:HI", 0)?
        .into_iter()
        .map(|(_, lo, hi, _)| Interval { lo, hi })
        .collect();
    Ok(TargetBox { intervals })
}

impl Grid {
    /// Number of targets.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.n).product()
    }

    /// Always false: every axis has at least one value.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The targets: `base` with its first coordinates swept, the first axis slowest.
    pub fn targets(&self, base: &[f64]) -> Vec<Vec<f64>> {
        let mut out = vec![base.to_vec()];
        for (i, axis) in self.axes.iter().enumerate() {
            out = out
                .into_iter()
                .flat_map(|t| {
                    axis.values().map(move |v| {
                        let mut t = t.clone();
                        t[i] = v;
                        t
                    })
                })
                .collect();
        }
        out
    }
}

impl fmt::Display for Grid {
    /// The form `--grid` reads back to the same grid: `A0:A1:NA,B0:B1:NB`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ranges: Vec<String> = self.axes.iter().map(|a| format!("{}:{}:{}", a.lo, a.hi, a.n)).collect();
        f.write_str(&ranges.join(","))
    }
}

impl fmt::Display for TargetBox {
    /// The form `--box` reads back to the same box: `A0:A1,B0:B1`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ranges: Vec<String> = self.intervals.iter().map(|i| format!("{}:{}", i.lo, i.hi)).collect();
        f.write_str(&ranges.join(","))
    }
}

/// SplitMix64 (Steele, Lea, Flood 2014): a tiny, fixed, portable generator, so the drawn targets
/// depend on the seed only.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// The generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in [0, 1) with 53 random bits.
    pub fn next_unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform number in [lo, hi) (lo when the interval is a point).
    pub fn uniform(&mut self, iv: Interval) -> f64 {
        iv.lo + (iv.hi - iv.lo) * self.next_unit()
    }
}

impl TargetBox {
    /// `n` targets drawn uniformly from the box with SplitMix64 seeded by `seed`: `base` with
    /// its first coordinates drawn in order for each target in turn.
    pub fn draw(&self, n: usize, seed: u64, base: &[f64]) -> Vec<Vec<f64>> {
        let mut rng = SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                let mut t = base.to_vec();
                for (v, iv) in t.iter_mut().zip(&self.intervals) {
                    *v = rng.uniform(*iv);
                }
                t
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BALL: [&str; 3] = ["x", "y", "ψ"];

    #[test]
    fn grid_values_are_evenly_spaced_and_end_exactly() {
        let g = parse_grid("-1:2:4,0.5:0.5:1,-3.5:0:8", &BALL).unwrap();
        assert_eq!(g.axes[0].values().collect::<Vec<_>>(), vec![-1.0, 0.0, 1.0, 2.0]);
        assert_eq!(g.axes[1].values().collect::<Vec<_>>(), vec![0.5]);
        let psi: Vec<f64> = g.axes[2].values().collect();
        assert_eq!(psi.len(), 8);
        assert_eq!(psi[0], -3.5);
        assert_eq!(psi[7], 0.0);
        assert_eq!(g.len(), 32);
        let t = g.targets(&[9.0, 9.0, 9.0]);
        assert_eq!(t.len(), 32);
        assert_eq!(t[0], [-1.0, 0.5, -3.5]);
        assert_eq!(t[8], [0.0, 0.5, -3.5]);
        let g2 = parse_grid("0:1:2,0:1:3", &BALL).unwrap();
        assert_eq!(
            g2.targets(&[7.0, 7.0, -0.5]),
            vec![
                [0.0, 0.0, -0.5],
                [0.0, 0.5, -0.5],
                [0.0, 1.0, -0.5],
                [1.0, 0.0, -0.5],
                [1.0, 0.5, -0.5],
                [1.0, 1.0, -0.5]
            ]
        );
    }

    #[test]
    fn bad_grids_say_what_is_wrong_and_the_accepted_form() {
        for (spec, needle) in [
            ("1:2:3", "got 1 comma-separated range(s)"),
            ("1:2:3,1:2:3,1:2:3,1:2:3", "got 4 comma-separated"),
            ("1:2,1:2:3", "the x range '1:2' is not LO:HI:N"),
            ("a:2:3,1:2:3", "'a' in the x range is not a number"),
            ("0:1:3,0:nan:3", "NaN in the y range is out of range"),
            ("0:1:3,0:1e7:3", "in the y range is out of range"),
            ("2:1:3,0:1:3", "the x range 2:1 is reversed"),
            ("0:1:0,0:1:3", "the x count 0 is out of range"),
            ("0:1:3,0:1:1001", "the y count 1001 is out of range"),
            ("0:1:3,0:1:-2", "the y count '-2' is not a whole number"),
            ("0:1:3,0:1:3,0:1:2.5", "the ψ count '2.5'"),
        ] {
            let e = parse_grid(spec, &BALL).unwrap_err().to_string();
            assert!(e.contains(needle), "{spec}: {e}");
            assert!(e.starts_with("--grid "), "{e}");
            assert!(e.contains("[1, 1000]"), "{e}");
            assert!(!e.contains('\n'), "{e}");
        }
    }

    #[test]
    fn grids_and_boxes_read_back_from_their_text() {
        for spec in ["-1:2:4,0.5:0.5:1,-3.5:0:8", "0.1:2:20,0.1:2:20", "1e-3:0.30000000000000004:7,0:1:1"] {
            let g = parse_grid(spec, &BALL).unwrap();
            assert_eq!(parse_grid(&g.to_string(), &BALL).unwrap(), g, "{spec}");
        }
        let b = parse_box("-0.5:2,0:1e-9,-3:3", &BALL).unwrap();
        assert_eq!(parse_box(&b.to_string(), &BALL).unwrap(), b);
    }

    #[test]
    fn boxes_parse_and_reject_bad_input() {
        let b = parse_box("0:2,-1:1", &BALL).unwrap();
        assert_eq!(b.intervals, vec![Interval { lo: 0.0, hi: 2.0 }, Interval { lo: -1.0, hi: 1.0 }]);
        let e = parse_box("0:2:3,0:1", &BALL).unwrap_err().to_string();
        assert!(e.contains("is not LO:HI") && e.contains("--box"), "{e}");
        let e = parse_box("0:2", &BALL).unwrap_err().to_string();
        assert!(e.contains("got 1 comma-separated"), "{e}");
        // A two-output system takes two ranges at most, and the message says over what.
        let e = parse_box("0:1,0:1,0:1", &["x", "y"]).unwrap_err().to_string();
        assert!(e.contains("got 3 comma-separated") && e.contains("2 to 2 ranges over (x, y)"), "{e}");
    }

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        // Reference values of SplitMix64 seeded with 1234567 (from the published C code).
        let mut r = SplitMix64::new(1234567);
        let expected: [u64; 5] =
            [6457827717110365317, 3203168211198807973, 9817491932198370423, 4593380528125082431, 16408922859458223821];
        for e in expected {
            assert_eq!(r.next_u64(), e);
        }
    }

    #[test]
    fn random_targets_stay_in_the_box_and_depend_on_the_seed_only() {
        let b = parse_box("0:2,-1:1,-3:3", &BALL).unwrap();
        let a = b.draw(500, 42, &[0.0; 3]);
        assert_eq!(a, b.draw(500, 42, &[0.0; 3]));
        assert_ne!(a, b.draw(500, 43, &[0.0; 3]));
        assert!(a
            .iter()
            .all(|t| (0.0..2.0).contains(&t[0]) && (-1.0..1.0).contains(&t[1]) && (-3.0..3.0).contains(&t[2])));
        // Roughly uniform: the mean of x is near 1.
        let mean = a.iter().map(|t| t[0]).sum::<f64>() / a.len() as f64;
        assert!((mean - 1.0).abs() < 0.1, "{mean}");
        let fixed = parse_box("0:1,0:1", &BALL).unwrap().draw(3, 1, &[5.0, 5.0, -0.25]);
        assert!(fixed.iter().all(|t| t[2] == -0.25));
    }
}
