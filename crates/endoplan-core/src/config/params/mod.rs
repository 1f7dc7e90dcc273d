//! Every parameter a user can set, declared once ([`table`]): for each its id ([`ParamId`]),
//! name, type and range ([`Kind`]), CLI flag, Python keyword, explorer label and help text. The
//! front ends derive from this declaration: the CLI's flags and help, the explorer's fields, the
//! Python signature's keywords and `defaults()`, the docs' flag table ([`text`]). Values cross
//! the front ends as one small type ([`Value`]), read from and written into a
//! [`Request`](crate::config::Request) (and the sweep's problem set) by id with `get` and `set`.
//!
//! The default of a parameter is the core's [`Defaults`](crate::config::Defaults), as
//! `Request::default()` holds it ([`ParamId::default_value`]); its range is [`config::ranges`]'s
//! (crate::config::ranges), which the table names.

pub mod decl;
pub mod id;
pub mod table;
pub mod text;
pub mod value;

use std::fmt;

use crate::config::defaults::Defaults;
use crate::config::error::ConfigError;
use crate::config::ranges::{check_count, check_range};
use crate::config::request::Request;

pub use decl::{Bounds, Kind, Length, Param, Scope};
pub use id::ParamId;
pub use value::{Mismatch, ParamType, Value};

impl ParamId {
    /// Its declaration.
    pub fn param(self) -> &'static Param {
        &table::PARAMS[self as usize]
    }

    /// The parameter of the CLI flag `flag` (without dashes).
    pub fn of_flag(flag: &str) -> Option<ParamId> {
        table::PARAMS.iter().find(|p| p.flag == flag).map(|p| p.id)
    }

    /// The parameter named `name` (as [`Param::name`] spells it).
    pub fn of_name(name: &str) -> Option<ParamId> {
        table::PARAMS.iter().find(|p| p.name == name).map(|p| p.id)
    }

    /// The parameters of `scope`, in declaration order.
    pub fn of_scope(scope: Scope) -> impl Iterator<Item = ParamId> {
        table::PARAMS.iter().filter(move |p| p.scope == scope).map(|p| p.id)
    }

    /// Its default: what `Request::default()` holds (the core's [`Defaults`]), and for the sweep's
    /// parameters the seed [`Defaults::SEED`], the others unset.
    pub fn default_value(self) -> Value {
        match self.param().scope {
            Scope::Plan => Request::default().get(self).unwrap_or(Value::Unset),
            Scope::Sweep if self == ParamId::Seed => Defaults::SEED.to_value(),
            Scope::Sweep => Value::Unset,
        }
    }

    /// Whether `Value::Unset` is accepted (an optional parameter: its default is unset).
    pub fn optional(self) -> bool {
        self.default_value() == Value::Unset
    }

    /// `v` against a number parameter's declared range (one line naming the flag and the range).
    pub fn check_number(self, v: f64) -> Result<(), ConfigError> {
        match self.param().kind {
            Kind::Number(b) => check_range(self, v, b.lo, b.hi, b.open_lo),
            _ => Ok(()),
        }
    }

    /// `v` against a count parameter's declared range.
    pub fn check_count(self, v: usize) -> Result<(), ConfigError> {
        match self.param().kind {
            Kind::Count(lo, hi) => {
                let clamp = |x: u64| usize::try_from(x).unwrap_or(usize::MAX);
                check_count(self, v, clamp(lo), clamp(hi))
            }
            _ => Ok(()),
        }
    }
}

impl fmt::Display for ParamId {
    /// The CLI flag without its dashes (`max-iter`): the messages write `--{id}`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.param().flag)
    }
}

/// Every declared parameter, in declaration order (the CLI's help order).
pub fn params() -> &'static [Param] {
    &table::PARAMS
}

#[cfg(test)]
mod tests;
