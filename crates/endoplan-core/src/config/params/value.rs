//! A parameter's value as it crosses the front ends ([`Value`]), the conversions between it and
//! the core's typed fields ([`ParamType`]), and a parameter's value read from text and written
//! back ([`Param::parse`], [`Param::show`]): the CLI's flags, the explorer's fields.

use std::fmt;
use std::str::FromStr;

use crate::config::error::ConfigError;
use crate::config::params::decl::{Kind, Param};
use crate::config::params::id::ParamId;
use crate::config::ranges::parse_count;
use crate::config::runs::RunList;
use crate::method::algorithm::{DcVariant, PinvVariant};
use crate::method::inverse::Damping;
use crate::method::theta_step::ThetaStep;
use crate::systems::SystemKey;

/// A parameter's value, in the few shapes every front end has (a plan file's TOML too).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// No value: the parameter's default for an optional one (the system's target, the paper's
    /// λ0, no grid).
    Unset,
    /// A boolean.
    Bool(bool),
    /// A whole number.
    Int(u64),
    /// A number.
    Number(f64),
    /// A sequence of numbers.
    Numbers(Vec<f64>),
    /// A word or form, as the core type's `FromStr` reads it (`pinv,dc`, `adaptive:1e-3`).
    Text(String),
}

impl Value {
    /// What shape it is, in words ("a number").
    pub fn shape(&self) -> &'static str {
        match self {
            Value::Unset => "no value",
            Value::Bool(_) => "a boolean",
            Value::Int(_) => "a whole number",
            Value::Number(_) => "a number",
            Value::Numbers(_) => "a list of numbers",
            Value::Text(_) => "a text",
        }
    }
}

/// Why a [`Value`] is not a field's value.
#[derive(Debug, Clone, PartialEq)]
pub enum Mismatch {
    /// It has the wrong shape; `expected` says the right one ("a number").
    Shape {
        /// The shape the field takes.
        expected: &'static str,
    },
    /// Its text does not parse; the type's message.
    Parse(String),
}

impl Mismatch {
    /// The error of `value` given for `flag`.
    pub fn error(self, flag: ParamId, value: &Value) -> ConfigError {
        match self {
            Mismatch::Shape { expected } => ConfigError::WrongType { flag, expected, got: value.shape() },
            Mismatch::Parse(problem) => ConfigError::Unparsed { flag, value: flag.param().show(value), problem },
        }
    }
}

/// A core type a parameter's field has, with its [`Value`].
pub trait ParamType: Sized {
    /// The value of `self`.
    fn to_value(&self) -> Value;
    /// `value` as this type.
    fn from_value(value: &Value) -> Result<Self, Mismatch>;
}

impl ParamType for bool {
    fn to_value(&self) -> Value {
        Value::Bool(*self)
    }
    fn from_value(value: &Value) -> Result<Self, Mismatch> {
        match value {
            Value::Bool(b) => Ok(*b),
            _ => Err(Mismatch::Shape { expected: "true or false" }),
        }
    }
}

impl ParamType for u64 {
    fn to_value(&self) -> Value {
        Value::Int(*self)
    }
    fn from_value(value: &Value) -> Result<Self, Mismatch> {
        match value {
            Value::Int(v) => Ok(*v),
            _ => Err(Mismatch::Shape { expected: "a whole number" }),
        }
    }
}

impl ParamType for usize {
    fn to_value(&self) -> Value {
        Value::Int(*self as u64)
    }
    fn from_value(value: &Value) -> Result<Self, Mismatch> {
        let v = u64::from_value(value)?;
        usize::try_from(v).map_err(|_| Mismatch::Parse(format!("{v} is too large for this machine")))
    }
}

impl ParamType for f64 {
    fn to_value(&self) -> Value {
        Value::Number(*self)
    }
    /// A number; a whole number too (a plan file's `horizon = 2`).
    fn from_value(value: &Value) -> Result<Self, Mismatch> {
        match value {
            Value::Number(v) => Ok(*v),
            Value::Int(v) => Ok(*v as f64),
            _ => Err(Mismatch::Shape { expected: "a number" }),
        }
    }
}

impl ParamType for Vec<f64> {
    fn to_value(&self) -> Value {
        Value::Numbers(self.clone())
    }
    fn from_value(value: &Value) -> Result<Self, Mismatch> {
        match value {
            Value::Numbers(v) => Ok(v.clone()),
            _ => Err(Mismatch::Shape { expected: "a list of numbers" }),
        }
    }
}

impl<T: ParamType> ParamType for Option<T> {
    /// `None` is [`Value::Unset`].
    fn to_value(&self) -> Value {
        self.as_ref().map_or(Value::Unset, T::to_value)
    }
    fn from_value(value: &Value) -> Result<Self, Mismatch> {
        match value {
            Value::Unset => Ok(None),
            v => T::from_value(v).map(Some),
        }
    }
}

/// `value` as a text read by `T`'s `FromStr`: the [`ParamType::from_value`] of a word or form.
pub fn from_text<T>(value: &Value) -> Result<T, Mismatch>
where
    T: FromStr,
    T::Err: fmt::Display,
{
    match value {
        Value::Text(t) => t.parse::<T>().map_err(|e| Mismatch::Parse(e.to_string())),
        _ => Err(Mismatch::Shape { expected: "a text" }),
    }
}

/// [`ParamType`] of types read from text by their `FromStr` and written back by `Display`.
macro_rules! text_param {
    ($($ty:ty),*) => {$(
        impl $crate::config::params::value::ParamType for $ty {
            fn to_value(&self) -> $crate::config::params::value::Value {
                $crate::config::params::value::Value::Text(self.to_string())
            }
            fn from_value(value: &$crate::config::params::value::Value) -> Result<Self, $crate::config::params::value::Mismatch> {
                $crate::config::params::value::from_text(value)
            }
        }
    )*};
}

pub(crate) use text_param;

text_param!(SystemKey, RunList, Damping, PinvVariant, DcVariant, ThetaStep, String);

/// `text` as a number for `flag` (the range is checked with the others, by validation).
fn parse_number(flag: ParamId, text: &str, expected: String) -> Result<Value, ConfigError> {
    let t = text.trim();
    t.parse::<f64>().map(Value::Number).map_err(|_| ConfigError::BadValue {
        flag,
        value: t.to_string(),
        problem: "not a number".into(),
        expected,
    })
}

/// Comma-separated numbers for `flag`.
fn parse_numbers(flag: ParamId, text: &str) -> Result<Value, ConfigError> {
    text.split(',')
        .map(|p| {
            p.trim().parse::<f64>().map_err(|_| ConfigError::BadValue {
                flag,
                value: text.to_string(),
                problem: format!("'{}' is not a number", p.trim()),
                expected: "comma-separated numbers".into(),
            })
        })
        .collect::<Result<Vec<f64>, _>>()
        .map(Value::Numbers)
}

impl Param {
    /// The value of `text` as the CLI's flag and the explorer's field read it: counts with
    /// their range checked ([`parse_count`]), numbers and lists as numbers (their ranges are
    /// checked by validation, against the system), `on`/`off`, and words and forms as text
    /// (their type's `FromStr` reads them when they are set).
    pub fn parse(&self, text: &str) -> Result<Value, ConfigError> {
        let flag = self.id;
        match self.kind {
            Kind::Count(lo, hi) => parse_count(flag, text, lo, hi).map(Value::Int),
            Kind::Number(b) => parse_number(flag, text, format!("a number in {}", b.interval())),
            Kind::List(..) => parse_numbers(flag, text),
            Kind::OnOff | Kind::Switch => match text.trim() {
                "on" | "true" => Ok(Value::Bool(true)),
                "off" | "false" => Ok(Value::Bool(false)),
                t => Err(ConfigError::BadValue {
                    flag,
                    value: t.to_string(),
                    problem: "not on or off".into(),
                    expected: self.accepted(),
                }),
            },
            Kind::Word(_) | Kind::Form(_) => Ok(Value::Text(text.to_string())),
        }
    }

    /// `value` as text that [`Param::parse`] reads back to the same value ("" for unset).
    pub fn show(&self, value: &Value) -> String {
        match value {
            Value::Unset => String::new(),
            Value::Bool(b) => match (self.kind, b) {
                (Kind::OnOff, true) => "on".into(),
                (Kind::OnOff, false) => "off".into(),
                (_, b) => b.to_string(),
            },
            Value::Int(v) => v.to_string(),
            Value::Number(v) => v.to_string(),
            Value::Numbers(v) => v.iter().map(f64::to_string).collect::<Vec<_>>().join(","),
            Value::Text(t) => t.clone(),
        }
    }
}

impl fmt::Display for Value {
    /// The value as text (a list comma-separated, unset as "unset").
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Unset => f.write_str("unset"),
            Value::Bool(b) => write!(f, "{b}"),
            Value::Int(v) => write!(f, "{v}"),
            Value::Number(v) => write!(f, "{v}"),
            Value::Numbers(v) => f.write_str(&v.iter().map(f64::to_string).collect::<Vec<_>>().join(",")),
            Value::Text(t) => f.write_str(t),
        }
    }
}
