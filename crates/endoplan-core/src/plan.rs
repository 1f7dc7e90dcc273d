//! The plan document ([`Plan`]): the serialised form of the parameter declaration, a TOML file a
//! person edits. Every planning parameter is a top-level key named as [`Param::name`] spells it
//! (`system`, `algorithm`, `target`, `max_iter`, …); the sweep's parameters sit in a `[sweep]`
//! table; `format_version` says which version of the format the file is. An unset optional
//! parameter (the system's target, the paper's λ0) is a key left out.
//!
//! Reading a plan checks every key as the CLI checks its flag: an unknown key, a wrong type, a
//! value out of range and a newer `format_version` are refused with one line naming the key.

use thiserror::Error;

use crate::config::params::{params, Bounds, Kind, Param};
use crate::config::{ParamId, Request, Scope, Value};
use crate::sweep::ProblemSet;

/// The version of the plan format this build writes and reads.
pub const FORMAT_VERSION: i64 = 1;

/// The key of the format's version.
pub const VERSION_KEY: &str = "format_version";

/// The table of the sweep's parameters.
pub const SWEEP_KEY: &str = "sweep";

/// Why a plan document is refused: one line naming the key.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum PlanError {
    /// Not TOML (or not a table).
    #[error("not a plan document: {problem}")]
    Syntax {
        /// The parser's message, on one line.
        problem: String,
    },
    /// A key the format does not have.
    #[error("unknown key '{key}'; expected one of {expected}")]
    UnknownKey {
        /// The key, with its table (`sweep.grid`).
        key: String,
        /// The keys accepted there.
        expected: String,
    },
    /// A value of the wrong TOML type.
    #[error("key '{key}': expected {expected}, got {got}")]
    WrongType {
        /// The key.
        key: String,
        /// What it takes.
        expected: String,
        /// The TOML type given.
        got: &'static str,
    },
    /// A value outside its range.
    #[error("key '{key}' = {value} is out of range: expected {expected}")]
    OutOfRange {
        /// The key.
        key: String,
        /// The value as given.
        value: String,
        /// What it takes.
        expected: String,
    },
    /// A value its type refuses (a word, a form, a grid).
    #[error("key '{key}': {problem}")]
    Refused {
        /// The key.
        key: String,
        /// The type's message.
        problem: String,
    },
    /// No `format_version`.
    #[error("key '{VERSION_KEY}' is missing; expected {VERSION_KEY} = {FORMAT_VERSION}")]
    NoVersion,
    /// A version this build does not read.
    #[error("key '{VERSION_KEY}' = {found}: this build reads format_version {FORMAT_VERSION}{hint}")]
    Version {
        /// The version given.
        found: String,
        /// ", written by a newer endoplan" for a newer version.
        hint: &'static str,
    },
}

/// A plan: the value of every parameter it sets, in declaration order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Plan {
    /// The values (never [`Value::Unset`], nor a [`Kind::Switch`] that is off), the planning ones
    /// and the sweep's.
    pub values: Vec<(ParamId, Value)>,
}

/// Whether `(id, v)` goes into a plan: a value that is set, and a switch only when given (as on
/// the command line: a plan without `check_resolution` is the plan of a run without the flag).
fn kept((id, v): &(ParamId, Value)) -> bool {
    *v != Value::Unset && !(matches!(id.param().kind, Kind::Switch) && *v == Value::Bool(false))
}

impl Plan {
    /// The plan of a single run: every planning parameter of `request` that has a value.
    pub fn of_request(request: &Request) -> Self {
        let values = ParamId::of_scope(Scope::Plan).filter_map(|id| request.get(id).map(|v| (id, v)));
        Self { values: values.filter(kept).collect() }
    }

    /// The plan of a sweep: its base request's and its problem set's parameters.
    pub fn of_problems(set: &ProblemSet) -> Self {
        let values = params().iter().map(|p| (p.id, set.get(p.id))).filter(kept);
        Self { values: values.collect() }
    }

    /// The values of `scope`.
    pub fn of_scope(&self, scope: Scope) -> impl Iterator<Item = (ParamId, Value)> + '_ {
        self.values.iter().filter(move |(id, _)| id.param().scope == scope).cloned()
    }

    /// Sets the plan's planning parameters in `request` (its sweep parameters are not a single
    /// run's and are left out).
    pub fn apply_to_request(&self, request: &mut Request) -> Result<(), PlanError> {
        for (id, v) in self.of_scope(Scope::Plan) {
            request.set(id, v).map_err(|e| refused(id, e))?;
        }
        Ok(())
    }

    /// Sets every parameter of the plan in `set`, the planning ones first (a grid is read over
    /// the system's coordinates).
    pub fn apply_to_problems(&self, set: &mut ProblemSet) -> Result<(), PlanError> {
        for (id, v) in self.of_scope(Scope::Plan).chain(self.of_scope(Scope::Sweep)) {
            set.set(id, v).map_err(|e| refused(id, e))?;
        }
        Ok(())
    }

    /// The plan as a TOML table (`format_version` first, then the keys, then `[sweep]`).
    pub fn to_table(&self) -> toml::Table {
        let mut table = toml::Table::new();
        table.insert(VERSION_KEY.into(), toml::Value::Integer(FORMAT_VERSION));
        let mut sweep = toml::Table::new();
        for (id, v) in &self.values {
            let Some(t) = to_toml(v) else { continue };
            match id.param().scope {
                Scope::Plan => table.insert(id.param().name.into(), t),
                Scope::Sweep => sweep.insert(id.param().name.into(), t),
            };
        }
        if !sweep.is_empty() {
            table.insert(SWEEP_KEY.into(), toml::Value::Table(sweep));
        }
        table
    }

    /// The plan as a TOML document, with a first comment line saying what it is.
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(&self.to_table()).unwrap_or_default();
        format!("# endoplan plan (keys: docs/cli.md, \"Plan files\"); run it with `endoplan --plan FILE`\n{body}")
    }

    /// The plan of a TOML document, every key checked.
    pub fn from_toml(text: &str) -> Result<Self, PlanError> {
        let table: toml::Table =
            text.parse().map_err(|e: toml::de::Error| PlanError::Syntax { problem: syntax_line(text, &e) })?;
        Self::from_table(&table)
    }

    /// The plan of a table (a TOML document's, or a JSON document's `plan`), every key checked.
    pub fn from_table(table: &toml::Table) -> Result<Self, PlanError> {
        check_version(table.get(VERSION_KEY))?;
        let mut values = Vec::new();
        for (key, v) in table {
            match key.as_str() {
                VERSION_KEY => {}
                SWEEP_KEY => {
                    let toml::Value::Table(sweep) = v else {
                        return Err(wrong_type(SWEEP_KEY, "a table of the sweep's parameters".into(), v));
                    };
                    for (k, v) in sweep {
                        let id = known(k, Scope::Sweep, &format!("{SWEEP_KEY}.{k}"))?;
                        values.push((id, value_of(id.param(), &format!("{SWEEP_KEY}.{k}"), v)?));
                    }
                }
                k => {
                    let id = known(k, Scope::Plan, k)?;
                    values.push((id, value_of(id.param(), k, v)?));
                }
            }
        }
        values.sort_by_key(|(id, _)| *id);
        let plan = Self { values };
        // The types' own checks (words, forms, grids), as the flags get them.
        plan.apply_to_problems(&mut ProblemSet::default())?;
        Ok(plan)
    }
}

/// The error of `id`'s value refused by its type: one line naming the key.
fn refused(id: ParamId, e: impl std::fmt::Display) -> PlanError {
    let key = match id.param().scope {
        Scope::Plan => id.param().name.to_string(),
        Scope::Sweep => format!("{SWEEP_KEY}.{}", id.param().name),
    };
    PlanError::Refused { key, problem: e.to_string() }
}

/// The parser's error on one line, with its line number.
fn syntax_line(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().lines().map(str::trim).collect::<Vec<_>>().join(" ");
    match e.span() {
        Some(span) => format!("line {}: {message}", text[..span.start.min(text.len())].matches('\n').count() + 1),
        None => message,
    }
}

/// `format_version`: present, a whole number, at most this build's.
fn check_version(v: Option<&toml::Value>) -> Result<(), PlanError> {
    match v {
        None => Err(PlanError::NoVersion),
        Some(toml::Value::Integer(n)) if *n == FORMAT_VERSION => Ok(()),
        Some(toml::Value::Integer(n)) if *n > FORMAT_VERSION => {
            Err(PlanError::Version { found: n.to_string(), hint: ", written by a newer endoplan" })
        }
        Some(v) => Err(PlanError::Version { found: v.to_string(), hint: "" }),
    }
}

/// The parameter of `key` in `scope`.
fn known(key: &str, scope: Scope, full: &str) -> Result<ParamId, PlanError> {
    ParamId::of_name(key).filter(|id| id.param().scope == scope).ok_or_else(|| {
        let mut names: Vec<&str> = ParamId::of_scope(scope).map(|id| id.param().name).collect();
        if scope == Scope::Plan {
            names.insert(0, VERSION_KEY);
            names.push(SWEEP_KEY);
        }
        PlanError::UnknownKey { key: full.to_string(), expected: names.join(", ") }
    })
}

/// A TOML value's type in words.
fn toml_type(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a float",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

fn wrong_type(key: &str, expected: String, v: &toml::Value) -> PlanError {
    PlanError::WrongType { key: key.to_string(), expected, got: toml_type(v) }
}

/// A TOML number as f64 (an integer too: `horizon = 2`).
fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(n) => Some(*n as f64),
        _ => None,
    }
}

/// The value of `key` for parameter `p`: its TOML type and its range checked.
fn value_of(p: &Param, key: &str, v: &toml::Value) -> Result<Value, PlanError> {
    let out_of_range = |value: String| PlanError::OutOfRange { key: key.into(), value, expected: p.accepted() };
    let in_range = |b: &Bounds, x: f64| if b.contains(x) { Ok(()) } else { Err(out_of_range(x.to_string())) };
    let expected = match p.kind {
        Kind::Word(_) | Kind::Form(_) => format!("a string: {}", p.accepted()),
        Kind::OnOff | Kind::Switch => "true or false".into(),
        Kind::Count(..) => format!("an integer: {}", p.accepted()),
        Kind::Number(_) => format!("a number: {}", p.accepted()),
        Kind::List(..) => format!("an array of numbers: {}", p.accepted()),
    };
    let wrong = || wrong_type(key, expected.clone(), v);
    match (p.kind, v) {
        (Kind::Word(_) | Kind::Form(_), toml::Value::String(s)) => Ok(Value::Text(s.clone())),
        (Kind::OnOff | Kind::Switch, toml::Value::Boolean(b)) => Ok(Value::Bool(*b)),
        (Kind::Count(lo, hi), toml::Value::Integer(n)) => match u64::try_from(*n) {
            Ok(n) if (lo..=hi).contains(&n) => Ok(Value::Int(n)),
            _ => Err(out_of_range(n.to_string())),
        },
        (Kind::Number(b), v) => {
            let x = number(v).ok_or_else(wrong)?;
            in_range(&b, x)?;
            Ok(Value::Number(x))
        }
        (Kind::List(_, each), toml::Value::Array(items)) => {
            let xs = items.iter().map(|i| number(i).ok_or_else(wrong)).collect::<Result<Vec<f64>, _>>()?;
            xs.iter().try_for_each(|x| in_range(&each, *x))?;
            Ok(Value::Numbers(xs))
        }
        _ => Err(wrong()),
    }
}

/// A value as TOML (`None` for unset).
fn to_toml(v: &Value) -> Option<toml::Value> {
    Some(match v {
        Value::Unset => return None,
        Value::Bool(b) => toml::Value::Boolean(*b),
        Value::Int(n) => toml::Value::Integer(i64::try_from(*n).unwrap_or(i64::MAX)),
        Value::Number(x) => toml::Value::Float(*x),
        Value::Numbers(xs) => toml::Value::Array(xs.iter().map(|x| toml::Value::Float(*x)).collect()),
        Value::Text(t) => toml::Value::String(t.clone()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::systems::SystemKey;

    fn odd_request() -> Request {
        let mut r = Request::default();
        r.set(ParamId::System, Value::Text("unicycle".into())).unwrap();
        r.set(ParamId::Gamma, Value::Number(0.1 + 0.2)).unwrap();
        r.set(ParamId::Target, Value::Numbers(vec![1.0 / 3.0, -2e-17, 7.0])).unwrap();
        r.set(ParamId::PoleGuard, Value::Bool(true)).unwrap();
        r.set(ParamId::Algorithm, Value::Text("pinv,dc,transpose".into())).unwrap();
        r
    }

    #[test]
    fn a_request_reads_back_from_its_toml_bit_for_bit() {
        for r in [Request::default(), odd_request()] {
            let text = Plan::of_request(&r).to_toml();
            let mut back = Request::default();
            Plan::from_toml(&text).unwrap().apply_to_request(&mut back).unwrap();
            assert_eq!(back, r, "{text}");
        }
        assert_eq!(odd_request().system, SystemKey::Unicycle);
    }

    #[test]
    fn a_problem_set_reads_back_with_its_sweep_table() {
        let mut set = ProblemSet::default();
        set.set(ParamId::Grid, Value::Text("-1:1:3,0:1:2".into())).unwrap();
        set.set(ParamId::Horizons, Value::Numbers(vec![1.5, 2.0])).unwrap();
        let text = Plan::of_problems(&set).to_toml();
        assert!(text.contains("[sweep]"), "{text}");
        let mut back = ProblemSet::default();
        Plan::from_toml(&text).unwrap().apply_to_problems(&mut back).unwrap();
        assert_eq!(back, set);
    }

    fn refusal(body: &str) -> String {
        Plan::from_toml(&format!("format_version = 1\n{body}")).unwrap_err().to_string()
    }

    #[test]
    fn bad_keys_are_refused_naming_the_key() {
        assert!(refusal("gama = 0.1").contains("unknown key 'gama'"));
        assert!(refusal("[sweep]\ngamma = 0.1").contains("unknown key 'sweep.gamma'"));
        assert!(refusal("gamma = \"fast\"").contains("key 'gamma': expected a number"));
        assert!(refusal("gamma = 0").contains("key 'gamma' = 0 is out of range: expected a number in (0, 1]"));
        assert!(refusal("max_iter = -3").contains("key 'max_iter' = -3 is out of range"));
        assert!(refusal("target = [1, \"a\"]").contains("key 'target': expected an array of numbers"));
        assert!(refusal("pinv = \"l3\"").contains("key 'pinv'"));
        assert!(refusal("pole_guard = \"on\"").contains("key 'pole_guard': expected true or false"));
        let newer = Plan::from_toml("format_version = 2").unwrap_err().to_string();
        assert!(newer.contains("format_version") && newer.contains("newer"), "{newer}");
        assert_eq!(Plan::from_toml("gamma = 0.1"), Err(PlanError::NoVersion));
        assert!(Plan::from_toml("format_version = 1\ngamma = ").unwrap_err().to_string().contains("line 2"));
    }

    #[test]
    fn every_message_is_one_line() {
        for body in ["gama = 1", "gamma = 0", "x = [", "target = [1, \"a\"]", "[sweep]\ngrid = \"q\""] {
            let m = refusal(body);
            assert!(!m.contains('\n'), "{m:?}");
        }
    }
}
