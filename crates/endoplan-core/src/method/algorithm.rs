//! The runs a session can make and their names, all read from the registry of inverses
//! ([`crate::method::inverse`]): a run is an [`Algorithm`] with the pole guard on or off
//! ([`RunSpec`]); an inverse's JSON names are its [`Family`] and [`Variant`]; `--pinv` and
//! `--dc` choose which member of their family the run words `pinv` and `dc` mean
//! ([`FamilyChoice`]: [`PinvVariant`], [`DcVariant`]).

use std::marker::PhantomData;
use std::sync::LazyLock;

use thiserror::Error;

use crate::method::integration::Extras;
pub use crate::method::inverse::Algorithm;

/// A word that names none of a choice's values (`--pinv l1`, `--dc full`).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("'{given}' is not one of {}", .expected.join(", "))]
pub struct UnknownChoice {
    /// The word as given.
    pub given: String,
    /// The accepted words.
    pub expected: &'static [&'static str],
}

/// Whether two strings are equal, in a constant expression.
const fn same(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The number of registered inverses.
const COUNT: usize = Algorithm::ALL.len();

/// The registry's run words, in its order.
const WORDS: [&str; COUNT] = {
    let mut w = [""; COUNT];
    let mut i = 0;
    while i < COUNT {
        w[i] = Algorithm::ALL[i].as_str();
        i += 1;
    }
    w
};

/// The registry's variant words, in its order.
const VARIANTS: [&str; COUNT] = {
    let mut w = [""; COUNT];
    let mut i = 0;
    while i < COUNT {
        w[i] = Algorithm::ALL[i].info().variant;
        i += 1;
    }
    w
};

/// Where the members of `family` stand in the registry: [start, end). A family must be
/// registered, its members side by side (a compile-time error otherwise, where it is used).
const fn family_range(family: &str) -> (usize, usize) {
    let mut start = 0;
    while start < COUNT && !same(Algorithm::ALL[start].info().family, family) {
        start += 1;
    }
    assert!(start < COUNT, "a family of --pinv/--dc without a registered inverse");
    let mut end = start;
    while end < COUNT && same(Algorithm::ALL[end].info().family, family) {
        end += 1;
    }
    let mut rest = end;
    while rest < COUNT {
        assert!(!same(Algorithm::ALL[rest].info().family, family), "a family's inverses must stand together");
        rest += 1;
    }
    (start, end)
}

/// The distinct words of `of`, in registry order.
fn distinct(of: fn(&Algorithm) -> &'static str) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for w in Algorithm::ALL.iter().map(of) {
        if !out.contains(&w) {
            out.push(w);
        }
    }
    out
}

static FAMILIES: LazyLock<Vec<&'static str>> = LazyLock::new(|| distinct(|a| a.info().family));
static VARIANT_NAMES: LazyLock<Vec<&'static str>> = LazyLock::new(|| distinct(|a| a.info().variant));

/// Generates a JSON name of the registry's inverses: a word of the registry, serialised as
/// itself and read back only if registered.
macro_rules! json_name {
    ($(#[$doc:meta])* $name:ident, $list:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub struct $name(&'static str);

        impl $name {
            /// The word.
            pub fn as_str(self) -> &'static str {
                self.0
            }

            /// Every registered word, in the registry's order.
            pub fn all() -> &'static [&'static str] {
                $list.as_slice()
            }

            /// The registered word `s`, if it is one.
            pub fn named(s: &str) -> Option<Self> {
                $list.iter().find(|w| **w == s).map(|w| $name(*w))
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.0)
            }
        }

        #[cfg(feature = "serde")]
        impl serde::Serialize for $name {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(self.0)
            }
        }

        #[cfg(feature = "serde")]
        impl<'de> serde::Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let s = <std::borrow::Cow<'de, str> as serde::Deserialize>::deserialize(d)?;
                $name::named(&s).ok_or_else(|| serde::de::Error::unknown_variant(&s, $name::all()))
            }
        }
    };
}

json_name!(
    /// An inverse's family (`"algorithm"` in the JSON): "pinv", "dc", … as registered.
    Family,
    FAMILIES
);

json_name!(
    /// An inverse's variant within its family (`"variant"` in the JSON): "l2", "euclidean",
    /// "projected", "restricted", … as registered.
    Variant,
    VARIANT_NAMES
);

impl Algorithm {
    /// Its family's word ("pinv", "dc", …): also the entity path prefix in recordings.
    pub fn key(self) -> &'static str {
        self.info().family
    }

    /// Its family (`"algorithm"` in the JSON).
    pub fn family(self) -> Family {
        Family(self.info().family)
    }

    /// Its variant within the family (`"variant"` in the JSON).
    pub fn variant(self) -> Variant {
        Variant(self.info().variant)
    }

    /// Its family's name for people, for tables.
    pub fn label(self) -> &'static str {
        self.info().label
    }

    /// Its run word ([`Algorithm::as_str`]).
    pub fn run_name(self) -> &'static str {
        self.as_str()
    }

    /// The registered inverse of `family` and `variant` (the JSON's names read back).
    pub fn of_names(family: Family, variant: Variant) -> Option<Algorithm> {
        Algorithm::ALL.into_iter().find(|a| a.family() == family && a.variant() == variant)
    }

    /// The inverse the run word of `self` means when `choices` pick their families' variants:
    /// a word that is its family's name (`pinv`, `dc`) means the choice for that family, any
    /// other word (`pinv-euclidean`, `dc-restricted`) its own inverse.
    pub fn resolve(self, choices: &[Algorithm]) -> Algorithm {
        if self.as_str() != self.key() {
            return self;
        }
        choices.iter().copied().find(|c| c.key() == self.key()).unwrap_or(self)
    }

    /// Its row of the table of inverses in `docs/cli.md`: run word, JSON names, whether it is a
    /// right inverse, and what it is.
    pub fn cli_row(self) -> String {
        let info = self.info();
        let right = if self.inverse().is_right_inverse() { "yes" } else { "no" };
        format!("| `{}` | `{}` / `{}` | {right} | {} |", self.as_str(), info.family, info.variant, info.summary)
    }
}

impl std::str::FromStr for Algorithm {
    type Err = UnknownChoice;

    /// A run word of the registry.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Algorithm::ALL
            .into_iter()
            .find(|a| a.as_str() == s)
            .ok_or_else(|| UnknownChoice { given: s.to_string(), expected: &WORDS })
    }
}

impl std::fmt::Display for Algorithm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A family whose run word's variant a flag chooses (`--pinv`, `--dc`): a marker type.
pub trait FamilyName: Copy + Eq + std::hash::Hash + std::fmt::Debug {
    /// The family's word, as its inverses' [`crate::method::inverse::Info::family`] says it.
    const NAME: &'static str;
}

/// The family of pseudoinverses: `--pinv`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PinvFamily;

impl FamilyName for PinvFamily {
    const NAME: &'static str = "pinv";
}

/// The family of DC inverses: `--dc`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct DcFamily;

impl FamilyName for DcFamily {
    const NAME: &'static str = "dc";
}

/// A registered member of the family `F`, as its flag names it by its variant word.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FamilyChoice<F>(Algorithm, PhantomData<F>);

/// Which pseudoinverse the run word `pinv` means (`--pinv l2|euclidean`).
pub type PinvVariant = FamilyChoice<PinvFamily>;

/// Which DC inverse the run word `dc` means (`--dc projected|restricted`).
pub type DcVariant = FamilyChoice<DcFamily>;

impl<F: FamilyName> FamilyChoice<F> {
    const RANGE: (usize, usize) = family_range(F::NAME);

    /// The words the flag takes: the family's variants, in the registry's order.
    pub const NAMES: &'static [&'static str] = {
        let all: &'static [&'static str] = &VARIANTS;
        all.split_at(Self::RANGE.1).0.split_at(Self::RANGE.0).1
    };

    /// The choice of `algorithm`, which must be of the family (a compile-time error in a
    /// constant, a panic otherwise).
    pub const fn of(algorithm: Algorithm) -> Self {
        assert!(same(algorithm.info().family, F::NAME), "the inverse is not of this family");
        Self(algorithm, PhantomData)
    }

    /// Every member of the family, in the registry's order.
    pub fn all() -> Vec<Self> {
        Algorithm::ALL[Self::RANGE.0..Self::RANGE.1].iter().map(|a| Self(*a, PhantomData)).collect()
    }

    /// The inverse chosen.
    pub fn algorithm(self) -> Algorithm {
        self.0
    }

    /// Its variant word ("l2", "projected", …).
    pub fn as_str(self) -> &'static str {
        self.0.info().variant
    }
}

impl<F: FamilyName> std::str::FromStr for FamilyChoice<F> {
    type Err = UnknownChoice;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::all()
            .into_iter()
            .find(|c| c.as_str() == s)
            .ok_or_else(|| UnknownChoice { given: s.to_string(), expected: Self::NAMES })
    }
}

impl<F: FamilyName> std::fmt::Display for FamilyChoice<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(feature = "serde")]
impl<F: FamilyName> serde::Serialize for FamilyChoice<F> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

/// One run of a session: an inverse, with or without the pole guard, under the name the user
/// wrote in `--algorithm` (a run word, optionally with `+guard`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunSpec {
    /// The run as written, e.g. "dc+guard".
    pub name: String,
    /// The inverse.
    pub algorithm: Algorithm,
    /// Whether the pole guard (null-space barrier and step rejection) is on.
    pub pole_guard: bool,
}

impl RunSpec {
    /// The entity path segment of the run in recordings: the name with `+` written as `-`
    /// (`dc+guard` → `dc-guard`), since `+` is not a plain entity path character.
    pub fn key(&self) -> String {
        self.name.replace('+', "-")
    }

    /// The integrals a run needs beyond K and J: its inverse's, and with the guard the
    /// barrier's gradient and what the metric of its null-space projector needs.
    pub(crate) fn extras(&self) -> Extras {
        let inverse = self.algorithm.inverse();
        let e = inverse.needs();
        match self.pole_guard {
            true => e.with(Extras { barrier_gradient: true, ..Extras::NONE }).with(inverse.null_space_metric().needs()),
            false => e,
        }
    }
}

impl From<Algorithm> for RunSpec {
    /// The unguarded run of `algorithm`, named by [`Algorithm::key`] (its family: "pinv", "dc").
    fn from(algorithm: Algorithm) -> Self {
        Self { name: algorithm.key().to_string(), algorithm, pole_guard: false }
    }
}
