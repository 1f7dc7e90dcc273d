//! `--shard K/N`: the problems whose index i in the full, deterministic problem list has
//! i mod N = K − 1 ([`Shard`]).

use std::fmt;
use std::str::FromStr;

use crate::config::ranges::{SHARDS_MAX, SHARD_FORM};
use crate::config::ParseError;

/// Shard K of N.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Shard {
    /// K, 1-based.
    pub k: usize,
    /// N.
    pub n: usize,
}

impl Shard {
    /// Whether problem `index` (0-based, in the full list) belongs to this shard.
    pub fn contains(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }

    /// How many of `total` problems belong to this shard.
    pub fn size(&self, total: usize) -> usize {
        if total < self.k {
            0
        } else {
            (total - self.k) / self.n + 1
        }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

crate::config::params::value::text_param!(Shard);

impl FromStr for Shard {
    type Err = ParseError;

    /// `K/N` with whole numbers 1 ≤ K ≤ N ≤ [`SHARDS_MAX`].
    fn from_str(spec: &str) -> Result<Self, ParseError> {
        let bad = |problem: String| ParseError { problem, expected: SHARD_FORM.to_string() };
        let t = spec.trim();
        if t.is_empty() {
            return Err(bad("empty".into()));
        }
        let Some((k, n)) = t.split_once('/') else { return Err(bad("no '/' between K and N".into())) };
        let whole = |name: &str, s: &str| -> Result<usize, ParseError> {
            s.trim().parse::<usize>().map_err(|_| bad(format!("{name} '{}' is not a whole number", s.trim())))
        };
        let (k, n) = (whole("K", k)?, whole("N", n)?);
        if !(1..=SHARDS_MAX).contains(&n) {
            return Err(bad(format!("N = {n} is out of range")));
        }
        if !(1..=n).contains(&k) {
            return Err(bad(format!("K = {k} is not in 1..={n}")));
        }
        Ok(Shard { k, n })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_read_back_and_bad_ones_say_the_form() {
        assert_eq!("2/3".parse(), Ok(Shard { k: 2, n: 3 }));
        assert_eq!(" 1 / 1 ".parse(), Ok(Shard { k: 1, n: 1 }));
        assert_eq!("100000/100000".parse(), Ok(Shard { k: 100_000, n: 100_000 }));
        assert_eq!(Shard { k: 7, n: 9 }.to_string().parse(), Ok(Shard { k: 7, n: 9 }));
        for (spec, needle) in [
            ("0/3", "K = 0"),
            ("4/3", "K = 4 is not in 1..=3"),
            ("1/0", "N = 0"),
            ("1/100001", "N = 100001"),
            ("a/b", "K 'a' is not a whole number"),
            ("1/b", "N 'b'"),
            ("-1/3", "K '-1'"),
            ("3", "no '/'"),
            ("", "empty"),
            ("1/2/3", "N '2/3'"),
        ] {
            let e = spec.parse::<Shard>().unwrap_err().to_string();
            assert!(e.contains(needle) && e.contains(SHARD_FORM), "{spec}: {e}");
            assert!(!e.contains('\n'));
        }
    }

    #[test]
    fn shards_partition_the_indices() {
        let (n, total) = (4, 10);
        let mut seen = vec![0; total];
        for k in 1..=n {
            let s = Shard { k, n };
            let mine: Vec<usize> = (0..total).filter(|&i| s.contains(i)).collect();
            assert_eq!(mine.len(), s.size(total));
            for i in mine {
                seen[i] += 1;
            }
        }
        assert!(seen.iter().all(|&c| c == 1));
        assert_eq!(Shard { k: 3, n: 4 }.size(2), 0);
    }
}
