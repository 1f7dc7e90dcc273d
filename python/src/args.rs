//! The Python arguments of `plan` and `sweep`, read by the core's parameter declaration.
//!
//! Every keyword is a declared parameter (its `python` name: `runs` is `--algorithm`); its value
//! becomes the core's [`Value`] by the parameter's kind, and the core's `set` reads it into the
//! request or problem set, so a word is parsed by the core type's `FromStr` and a range is
//! checked by the core's validation: a bad value raises `ValueError` with the message the CLI
//! prints for the same flag. A value of the wrong type or shape (a string for a number, a 2-D
//! sequence for a target) raises `TypeError` in one line that names the keyword. The keywords of
//! the signatures are spelled out once ([`planning_keywords!`]); the tests compare them with the
//! declaration (`_endoplan.parameters()`).

use std::fmt::Display;

use endoplan_core::config::params::{params, Kind, Param};
use endoplan_core::config::{ConfigError, ParamId, Request, Scope, Value};
use endoplan_core::sweep::{ProblemSet, SweepError};
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyFloat, PyInt, PyString};

/// A core error as the `ValueError` Python sees.
pub fn value_error(e: impl Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A keyword's argument: the object given, or nothing (the declaration's default).
#[derive(Debug, Default)]
pub struct Arg<'py>(Option<Bound<'py, PyAny>>);

impl Arg<'_> {
    /// No argument: the parameter keeps its default.
    pub fn absent() -> Self {
        Arg(None)
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Arg<'py> {
    type Error = PyErr;
    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        Ok(Arg(Some(obj.to_owned())))
    }
}

/// The signature's keywords as given, by name (`r#box` is `box`).
pub struct Given<'py>(pub Vec<(&'static str, Arg<'py>)>);

/// The Python keyword `name`'s parameter.
fn param_of(name: &str) -> PyResult<&'static Param> {
    let name = name.trim_start_matches("r#");
    params()
        .iter()
        .find(|p| p.python == Some(name))
        .ok_or_else(|| PyTypeError::new_err(format!("'{name}' is not a declared parameter")))
}

/// A short repr of `obj` for a message, on one line.
fn shown(obj: &Bound<'_, PyAny>) -> String {
    let r = obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
    let r = r.split_whitespace().collect::<Vec<_>>().join(" ");
    if r.chars().count() > 60 {
        format!("{}…", r.chars().take(59).collect::<String>())
    } else {
        r
    }
}

/// The `TypeError` of `obj` given for `p`: "invalid value 'x' for gamma: expected a number, got str".
fn wrong_type(p: &Param, obj: &Bound<'_, PyAny>, expected: &str, got: Option<String>) -> PyErr {
    let got = got.unwrap_or_else(|| obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into()));
    let keyword = p.python.unwrap_or(p.name);
    PyTypeError::new_err(format!("invalid value {} for {keyword}: expected {expected}, got {got}", shown(obj)))
}

/// A NumPy shape as Python writes it: `(3, 1)`, `(3,)`.
fn shape(dims: &[usize]) -> String {
    match dims {
        [one] => format!("({one},)"),
        dims => format!("({})", dims.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")),
    }
}

/// Whether `obj` is a number: an int or float (NumPy's scalars too), not a bool or a string.
fn is_number(obj: &Bound<'_, PyAny>) -> bool {
    !obj.is_instance_of::<PyBool>()
        && !obj.is_instance_of::<PyString>()
        && !obj.is_instance_of::<PyBytes>()
        && (obj.is_instance_of::<PyFloat>()
            || obj.is_instance_of::<PyInt>()
            || obj.hasattr("__float__").unwrap_or(false))
        && !obj.hasattr("__len__").unwrap_or(false)
}

/// `obj` as a 1-D sequence of numbers: a 1-D NumPy array of numbers, or a sequence of numbers.
fn numbers(p: &Param, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    const WANT: &str = "a 1-D sequence of numbers";
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
        return Err(wrong_type(p, obj, WANT, None));
    }
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        if a.ndim() != 1 {
            return Err(wrong_type(
                p,
                obj,
                WANT,
                Some(format!("a {}-D array of shape {}", a.ndim(), shape(a.shape()))),
            ));
        }
        return Ok(a.to_vec().unwrap_or_else(|_| a.to_owned_array().iter().copied().collect()));
    }
    if obj.hasattr("ndim")? && obj.hasattr("dtype")? {
        let ndim: usize = obj.getattr("ndim")?.extract()?;
        let kind: String = obj.getattr("dtype")?.getattr("kind")?.extract()?;
        if ndim != 1 || !"biuf".contains(kind.as_str()) {
            let got = format!("a {ndim}-D array of dtype {}", obj.getattr("dtype")?.str()?);
            return Err(wrong_type(p, obj, WANT, Some(got)));
        }
        let floats = obj.call_method1("astype", ("float64",))?;
        return numbers(p, &floats);
    }
    let Ok(items) = obj.try_iter() else { return Err(wrong_type(p, obj, WANT, None)) };
    let mut out = Vec::new();
    for item in items {
        let item = item?;
        if !is_number(&item) {
            let nested = item.hasattr("__len__").unwrap_or(false) && !item.is_instance_of::<PyString>();
            let got =
                if nested { "a nested sequence (2-D)".to_string() } else { format!("an element {}", shown(&item)) };
            return Err(wrong_type(p, obj, WANT, Some(got)));
        }
        out.push(item.extract::<f64>().map_err(|_| wrong_type(p, obj, WANT, None))?);
    }
    Ok(out)
}

/// `obj` as text: a string, for `runs` also a sequence of strings (joined by commas), for
/// `damping` also a number (as Rust prints it, which reads back exactly).
fn text(p: &Param, obj: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(s.to_string());
    }
    match p.id {
        ParamId::Damping if is_number(obj) => return Ok(obj.extract::<f64>()?.to_string()),
        ParamId::Algorithm if obj.try_iter().is_ok() => {
            let words: PyResult<Vec<String>> = obj
                .try_iter()?
                .map(|w| w?.cast_into::<PyString>().map(|s| s.to_string()).map_err(PyErr::from))
                .collect();
            return words
                .map(|w| w.join(","))
                .map_err(|_| wrong_type(p, obj, "a string or a sequence of strings", None));
        }
        _ => {}
    }
    let expected = match p.id {
        ParamId::Algorithm => "a string or a sequence of strings".to_string(),
        ParamId::Damping => "a string or a number".to_string(),
        _ => match p.kind {
            Kind::Word(words) => format!("a string, one of {}", words.join(", ")),
            _ => "a string".to_string(),
        },
    };
    Err(wrong_type(p, obj, &expected, None))
}

/// The core's value of `obj` given for `p`, by the parameter's kind (`None`: unset, for an
/// optional parameter).
pub fn value_of(p: &Param, obj: &Bound<'_, PyAny>) -> PyResult<Value> {
    if obj.is_none() {
        return if p.id.optional() { Ok(Value::Unset) } else { Err(wrong_type(p, obj, expected(p), None)) };
    }
    match p.kind {
        Kind::OnOff | Kind::Switch => match obj.cast::<PyBool>() {
            Ok(b) => Ok(Value::Bool(b.is_true())),
            Err(_) => Err(wrong_type(p, obj, "True or False", None)),
        },
        Kind::Count(..) => {
            if obj.is_instance_of::<PyBool>() || !(obj.is_instance_of::<PyInt>() || obj.hasattr("__index__")?) {
                return Err(wrong_type(p, obj, "an integer", None));
            }
            // Its decimal text, read as the CLI reads the flag's (a negative or huge value gets its message).
            let digits = obj.call_method0("__index__")?.str()?.to_string();
            p.parse(&digits).map_err(|e| message(p, e))
        }
        Kind::Number(_) if is_number(obj) => Ok(Value::Number(obj.extract::<f64>()?)),
        Kind::Number(_) => Err(wrong_type(p, obj, "a number", None)),
        Kind::List(..) => numbers(p, obj).map(Value::Numbers),
        Kind::Word(_) | Kind::Form(_) => text(p, obj).map(Value::Text),
    }
}

/// What `p` takes, for the message of `None`.
fn expected(p: &Param) -> &'static str {
    match p.kind {
        Kind::OnOff | Kind::Switch => "True or False",
        Kind::Count(..) => "an integer",
        Kind::Number(_) => "a number",
        Kind::List(..) => "a 1-D sequence of numbers",
        Kind::Word(_) | Kind::Form(_) => "a string",
    }
}

/// The `ValueError` of a value the core refused: the CLI's message, and for a word or form that
/// does not parse the CLI's form of it with the Python keyword ("invalid value 'X' for runs: …").
fn message(p: &Param, e: ConfigError) -> PyErr {
    match e {
        ConfigError::Unparsed { value, problem, .. } => {
            PyValueError::new_err(format!("invalid value '{value}' for {}: {problem}", p.python.unwrap_or(p.name)))
        }
        e => value_error(e),
    }
}

/// The arguments given, as (parameter, value), planning parameters first (a grid is read over
/// the system's coordinates).
fn values(given: Given<'_>) -> PyResult<Vec<(&'static Param, Value)>> {
    let mut out = Vec::new();
    for (name, arg) in given.0 {
        let p = param_of(name)?;
        if let Some(obj) = arg.0 {
            out.push((p, value_of(p, &obj)?));
        }
    }
    out.sort_by_key(|(p, _)| p.scope != Scope::Plan);
    Ok(out)
}

/// The request of `plan`'s arguments; a `UserWarning` for each one given that changes nothing
/// ([`warn_inert`]).
pub fn request(py: Python<'_>, given: Given<'_>) -> PyResult<Request> {
    let mut r = Request::default();
    let values = values(given)?;
    for (p, v) in &values {
        r.set(p.id, v.clone()).map_err(|e| message(p, e))?;
    }
    warn_inert(py, &r, &values)?;
    Ok(r)
}

/// The problem set of `sweep`'s arguments, with [`request`]'s warnings.
pub fn problem_set(py: Python<'_>, given: Given<'_>) -> PyResult<ProblemSet> {
    let mut set = ProblemSet::default();
    let values = values(given)?;
    for (p, v) in &values {
        set.set(p.id, v.clone()).map_err(|e| match e {
            SweepError::Config { source } => message(p, source),
            e => value_error(e),
        })?;
    }
    warn_inert(py, &set.base, &values)?;
    Ok(set)
}

/// One `UserWarning` for each keyword `given` whose value changes nothing in `r`
/// ([`Request::inert`]: `pole_kappa` with no guarded run, `pinv`/`dc` with no run word `pinv`/`dc`),
/// as the CLI's notes.
fn warn_inert(py: Python<'_>, r: &Request, given: &[(&'static Param, Value)]) -> PyResult<()> {
    for id in r.inert() {
        let Some((p, v)) = given.iter().find(|(p, _)| p.id == id) else { continue };
        let why = match id {
            ParamId::PoleKappa => "no run is guarded (pole_guard=True, or RUN+guard in runs)".to_string(),
            _ => format!("no run in runs is '{}', whose inverse it chooses", p.flag),
        };
        let line = format!("{}={v} has no effect: {why}", p.python.unwrap_or(p.name));
        let line = std::ffi::CString::new(line).unwrap_or_default();
        // stacklevel 3: past the two Python wrappers (plan files, declared defaults), where the
        // keyword was written.
        PyErr::warn(py, py.get_type::<pyo3::exceptions::PyUserWarning>().as_any(), &line, 3)?;
    }
    Ok(())
}

/// Calls `$callback! { $($head)* ; system; <sweep keywords>, <planning keywords> }`: the
/// keywords of `plan` (and, with `sweep`, of `sweep`) in the declaration's order, once for both
/// signatures. A test compares them with `_endoplan.parameters()`.
macro_rules! planning_keywords {
    ($callback:ident { $($head:tt)* } $(, $extra:ident)*) => {
        $callback! {
            $($head)* ; system; $($extra,)* runs, pole_guard, pole_kappa, damping, target, q0, horizon, harmonics,
            steps, gamma, tol, max_iter, pinv, dc, lambda0, theta_step, check_resolution
        }
    };
}

/// A `#[pyfunction]` named `$name` whose signature is `($first=…, *, $kw=…, …)`, every
/// argument an [`Arg`] (absent: the declaration's default), and whose body sees them as
/// [`Given`] `$given`.
macro_rules! with_keywords {
    ($(#[$meta:meta])* fn $name:ident($py:ident, $given:ident) -> $ret:ty $body:block ; $first:ident; $($kw:ident),*) => {
        $(#[$meta])*
        #[pyfunction]
        #[pyo3(signature = ($first = Arg::absent(), *, $($kw = Arg::absent()),*))]
        #[allow(clippy::too_many_arguments)]
        pub fn $name<'py>($py: Python<'py>, $first: Arg<'py>, $($kw: Arg<'py>),*) -> $ret {
            let $given = Given(vec![(stringify!($first), $first), $((stringify!($kw), $kw)),*]);
            $body
        }
    };
}

pub(crate) use {planning_keywords, with_keywords};
