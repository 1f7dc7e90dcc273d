//! The runs of `--algorithm`: a list of 1 to [`RUNS_MAX`] run words — the registered inverses'
//! ([`crate::method::inverse`]), each optionally `+guard`; `both` = `pinv,dc` — parsed by
//! [`RunList`]'s `FromStr` and resolved into the session's runs by [`RunList::resolve`] with the
//! variants of `--pinv` and `--dc` and `--pole-guard`.

use std::fmt;
use std::str::FromStr;
use std::sync::LazyLock;

use crate::config::error::{ConfigError, ParseError};
use crate::config::params::id::ParamId;
use crate::config::ranges::RUNS_MAX;
use crate::method::algorithm::{Algorithm, DcVariant, PinvVariant, RunSpec};

/// The accepted run names of `--algorithm`, in words (the registry's run words).
pub static RUN_NAMES: LazyLock<String> = LazyLock::new(|| {
    let words: Vec<&str> = Algorithm::ALL.iter().map(|a| a.as_str()).collect();
    format!(
        "a comma-separated list of 1 to {RUNS_MAX} runs from {}, each optionally with +guard (or both = pinv,dc)",
        words.join(", ")
    )
});

/// A run's inverse as `--algorithm` names it: a registered inverse by its run word. The words
/// that are their family's name (`pinv`, `dc`) mean the variant `--pinv` or `--dc` chooses.
pub type RunName = Algorithm;

/// One word of `--algorithm`: a run's inverse, and whether it is guarded (`+guard`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RunWord {
    /// The inverse.
    pub name: RunName,
    /// `+guard`: the pole guard on for this run.
    pub guard: bool,
}

/// The runs of `--algorithm`, as written (distinct words, 1 to [`RUNS_MAX`] of them).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct RunList(pub Vec<RunWord>);

impl RunList {
    /// The runs of the session: each word's inverse (`pinv` and `dc` with the variants `pinv`
    /// and `dc`), guarded when it says `+guard` or `guard_all`, named as written (`dc+guard`).
    /// 1 to [`RUNS_MAX`] distinct runs.
    pub fn resolve(&self, pinv: PinvVariant, dc: DcVariant, guard_all: bool) -> Result<Vec<RunSpec>, ConfigError> {
        let bad = |problem: String| ConfigError::BadValue {
            flag: ParamId::Algorithm,
            value: self.to_string(),
            problem,
            expected: RUN_NAMES.to_string(),
        };
        let mut runs: Vec<RunSpec> = Vec::new();
        for w in &self.0 {
            let pole_guard = w.guard || guard_all;
            let base = w.name.as_str();
            let name = if pole_guard { format!("{base}+guard") } else { base.to_string() };
            if runs.iter().any(|r| r.name == name) {
                return Err(bad(format!("'{name}' is listed twice")));
            }
            let algorithm = w.name.resolve(&[pinv.algorithm(), dc.algorithm()]);
            runs.push(RunSpec { name, algorithm, pole_guard });
        }
        if runs.is_empty() || runs.len() > RUNS_MAX {
            return Err(bad(format!("{} runs", runs.len())));
        }
        Ok(runs)
    }

    /// Whether a run is guarded: a word with `+guard`, or every word when `guard_all`.
    pub fn any_guarded(&self, guard_all: bool) -> bool {
        guard_all || self.0.iter().any(|w| w.guard)
    }

    /// Whether a word is `family`'s own name (`pinv`, `dc`), whose inverse `--pinv` or `--dc`
    /// chooses ([`Algorithm::resolve`]).
    pub fn names_family(&self, family: &str) -> bool {
        self.0.iter().any(|w| w.name.as_str() == family && w.name.key() == family)
    }
}

impl From<&[RunWord]> for RunList {
    fn from(words: &[RunWord]) -> Self {
        RunList(words.to_vec())
    }
}

impl FromStr for RunList {
    type Err = ParseError;

    /// `pinv,dc,dc+guard`, `both`, …: the words in order, each known, none empty, none twice,
    /// at most [`RUNS_MAX`].
    fn from_str(list: &str) -> Result<Self, ParseError> {
        let bad = |problem: String| ParseError { problem, expected: RUN_NAMES.to_string() };
        let words: Vec<&str> = list.split(',').map(str::trim).collect();
        let words = if words == ["both"] { vec!["pinv", "dc"] } else { words };
        let mut out: Vec<RunWord> = Vec::new();
        for word in words {
            let (base, guard) = match word.strip_suffix("+guard") {
                Some(base) => (base, true),
                None => (word, false),
            };
            if base.is_empty() {
                return Err(bad("an empty run name".into()));
            }
            let Ok(name) = base.parse::<RunName>() else {
                return Err(bad(format!("unknown run '{base}'")));
            };
            let w = RunWord { name, guard };
            if out.contains(&w) {
                return Err(bad(format!("'{word}' is listed twice")));
            }
            out.push(w);
        }
        if out.len() > RUNS_MAX {
            return Err(bad(format!("{} runs", out.len())));
        }
        Ok(RunList(out))
    }
}

impl fmt::Display for RunList {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, w) in self.0.iter().enumerate() {
            let sep = if i == 0 { "" } else { "," };
            let guard = if w.guard { "+guard" } else { "" };
            write!(f, "{sep}{}{guard}", w.name.as_str())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_lists_round_trip_and_resolve_with_the_variants() {
        let l: RunList = "pinv, dc+guard,pinv-euclidean".parse().unwrap();
        assert_eq!(l.to_string(), "pinv,dc+guard,pinv-euclidean");
        assert_eq!(l.to_string().parse::<RunList>(), Ok(l.clone()));
        let (euclidean, restricted) =
            (PinvVariant::of(Algorithm::PinvEuclidean), DcVariant::of(Algorithm::DcRestricted));
        let runs = l.resolve(euclidean, restricted, false).unwrap();
        let names: Vec<&str> = runs.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, ["pinv", "dc+guard", "pinv-euclidean"]);
        assert_eq!(runs[1].algorithm, Algorithm::DcRestricted);
        assert_eq!(runs[2].algorithm, Algorithm::PinvEuclidean);
        assert!(runs[1].pole_guard && !runs[0].pole_guard);
        assert_eq!("both".parse::<RunList>().unwrap().to_string(), "pinv,dc");
        // Guarding every run can make two runs one: refused at resolution.
        let (l2, projected) = (PinvVariant::of(Algorithm::Pinv), DcVariant::of(Algorithm::Dc));
        let twice = "pinv,pinv+guard".parse::<RunList>().unwrap().resolve(l2, projected, true);
        assert!(twice.unwrap_err().to_string().contains("'pinv+guard' is listed twice"));
    }

    #[test]
    fn bad_run_lists_say_what_is_wrong() {
        for (list, needle) in [
            ("newton", "unknown run 'newton'"),
            ("pinv,,dc", "an empty run name"),
            ("", "an empty run name"),
            ("pinv,pinv", "'pinv' is listed twice"),
            ("dc+guard+guard", "unknown run 'dc+guard'"),
            ("pinv,dc,pinv-euclidean,dc-restricted,dc+guard", "5 runs"),
        ] {
            let e = list.parse::<RunList>().unwrap_err().to_string();
            assert!(e.contains(needle) && e.contains("1 to 4 runs"), "{list}: {e}");
        }
    }
}
