//! What a declared parameter is ([`Param`]): its names, its type and range ([`Kind`]), which
//! value holds it ([`Scope`]) and its help. The declaration itself is [`super::table`].

use crate::config::params::id::ParamId;

/// Which value holds a parameter: the single plan's request, or the sweep's problem set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Scope {
    /// A planning parameter ([`Request`]): the single run, the sweep's base problem, the
    /// explorer's plan, Python's `plan` and `sweep`.
    Plan,
    /// A sweep parameter (the sweep's problem set): which problems are solved, and on how many
    /// threads.
    Sweep,
}

/// An interval of numbers: [lo, hi], or (lo, hi] with `open_lo`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// The lower end.
    pub lo: f64,
    /// The upper end.
    pub hi: f64,
    /// Whether `lo` itself is excluded.
    pub open_lo: bool,
}

impl Bounds {
    /// [lo, hi].
    pub const fn closed((lo, hi): (f64, f64)) -> Self {
        Self { lo, hi, open_lo: false }
    }

    /// (lo, hi].
    pub const fn open_lo((lo, hi): (f64, f64)) -> Self {
        Self { lo, hi, open_lo: true }
    }

    /// Whether `v` is finite and inside.
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite() && (if self.open_lo { v > self.lo } else { v >= self.lo }) && v <= self.hi
    }

    /// "(0, 1]", "[1e-13, 1000]" (a magnitude below 1e-3 in exponent form).
    pub fn interval(&self) -> String {
        let short = |x: f64| if x != 0.0 && x.abs() < 1e-3 { format!("{x:e}") } else { x.to_string() };
        let (lo, hi) = (short(self.lo), short(self.hi));
        if self.open_lo {
            format!("({lo}, {hi}]")
        } else {
            format!("[{lo}, {hi}]")
        }
    }
}

/// How many numbers a list parameter takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Length {
    /// r: the system's output.
    Output,
    /// n: the system's state.
    State,
    /// s = m(2h + 1): the controls' coefficients.
    Lambda,
    /// `lo` to `hi` numbers.
    Between(usize, usize),
}

/// A parameter's type and accepted values.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    /// One of a fixed set of words (a core enum's `FromStr`).
    Word(&'static [&'static str]),
    /// A text parsed by the core type's `FromStr`; the accepted forms in words.
    Form(fn() -> String),
    /// `on` or `off` on the command line, a boolean elsewhere.
    OnOff,
    /// A flag without a value on the command line (given: true), a boolean elsewhere.
    Switch,
    /// A whole number in [lo, hi].
    Count(u64, u64),
    /// A number.
    Number(Bounds),
    /// Comma-separated numbers on the command line, a sequence elsewhere; each inside `each`.
    List(Length, Bounds),
}

/// One declared parameter.
#[derive(Debug, Clone, Copy)]
pub struct Param {
    /// Its id.
    pub id: ParamId,
    /// Its name as documents (and plan files) spell it: `max_iter`, `algorithm`.
    pub name: &'static str,
    /// The CLI flag without its dashes: `max-iter`.
    pub flag: &'static str,
    /// The Python keyword (`runs` for `--algorithm`), or `None` where Python does not take it.
    pub python: Option<&'static str>,
    /// The explorer's label, or `None` where the explorer does not show it.
    pub label: Option<&'static str>,
    /// Which value holds it.
    pub scope: Scope,
    /// Its type and range.
    pub kind: Kind,
    /// The placeholder of its value in the CLI's help (`N`, `Y1,...,Yr`).
    pub value_name: &'static str,
    /// What it is, in one sentence without its range or default (the front ends add those).
    pub help: &'static str,
    /// What an unset value means (the default of an optional parameter: "the system's"), or ""
    /// where the parameter always has a value.
    pub unset: &'static str,
}
