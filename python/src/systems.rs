//! `endoplan.systems()`, `endoplan.defaults()` and `endoplan._endoplan.parameters()`: the
//! registry, every default and the parameter declaration, from the core.

use endoplan_core::config::params::{params, Kind, Param};
use endoplan_core::config::{Defaults, ParamId, Scope, Value};
use endoplan_core::model::{SpeedHooks, SystemInfo, Watch};
use endoplan_core::systems::{with_system, SystemKey, Visit};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyTuple};

/// A system's description and its watched set.
struct Described;

impl Visit for Described {
    type Output = (SystemInfo, Option<Watch>);
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: SpeedHooks<N, M, R> + Clone + Send + Sync + 'static,
    {
        (sys.info(), sys.watch())
    }
}

/// The dict of one system.
fn system<'py>(py: Python<'py>, key: SystemKey) -> PyResult<Bound<'py, PyDict>> {
    let (info, watch) = with_system(key, Described);
    let d = PyDict::new(py);
    d.set_item("key", info.key)?;
    d.set_item("name", info.name)?;
    d.set_item("state", info.state.to_vec())?;
    d.set_item("controls", info.controls.to_vec())?;
    d.set_item("output", info.output.to_vec())?;
    d.set_item("q0", info.q0)?;
    d.set_item("target", info.target)?;
    d.set_item("horizon", info.horizon)?;
    d.set_item("watched", info.watched)?;
    let watch = match watch {
        Some(w) => {
            let wd = PyDict::new(py);
            wd.set_item("name", w.name)?;
            wd.set_item("margin", w.margin)?;
            wd.set_item("kinds", w.kinds.to_vec())?;
            Some(wd)
        }
        None => None,
    };
    d.set_item("watch", watch)?;
    d.set_item("source", info.source)?;
    Ok(d)
}

/// The registered systems, in the order `endoplan systems` lists them: for each a dict with its
/// `key` (the `system=` word), `name`, the names of its `state`, `controls` and `output`
/// coordinates, its default problem (`q0`, `target`, `horizon`), what it watches (`watched` in
/// words; `watch`: the set's `name`, what its `margin` measures and its two crossing `kinds` as
/// (label, name), or None) and the `source` of its equations.
#[pyfunction]
pub fn systems(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let list = PyList::empty(py);
    for &key in SystemKey::ALL {
        list.append(system(py, key)?)?;
    }
    Ok(list)
}

/// The Python value of `v` given for `p` (`None` for unset; `runs` as a tuple of words).
pub(crate) fn py_value<'py>(py: Python<'py>, p: &Param, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Unset => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Int(i) => i.into_pyobject(py)?.into_any(),
        Value::Number(x) => x.into_pyobject(py)?.into_any(),
        Value::Numbers(x) => PyList::new(py, x)?.into_any(),
        Value::Text(t) if p.id == ParamId::Algorithm => PyTuple::new(py, t.split(',').collect::<Vec<_>>())?.into_any(),
        Value::Text(t) => t.into_pyobject(py)?.into_any(),
    })
}

/// Every default of `plan` and `sweep`, from the core's declaration (the CLI's flags read the
/// same): each keyword whose default is a value (`system`, `runs`, `harmonics`, `steps`,
/// `gamma`, `tol`, `max_iter`, `damping`, `pole_guard`, `pole_kappa`, `pinv`, `dc`,
/// `theta_step`, the sweep's `seed`), and the sweep's `grid` (used without `grid` and `random`)
/// and `box` (for `random` without `box`). The system's own `target`, `q0` and `horizon` are in
/// `systems()`.
#[pyfunction]
pub fn defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for p in params() {
        let (Some(keyword), value) = (p.python, p.id.default_value()) else { continue };
        if value != Value::Unset {
            d.set_item(keyword, py_value(py, p, &value)?)?;
        }
    }
    d.set_item("grid", Defaults::GRID)?;
    d.set_item("box", Defaults::BOX)?;
    Ok(d)
}

/// The core's parameter declaration, one dict per parameter in declaration order: its `name`,
/// CLI `flag`, Python keyword `python` (None where Python does not take it), explorer `label`,
/// `scope` ("plan" or "sweep"), `kind` ("word", "form", "onoff", "switch", "count", "number",
/// "list"), `choices` (of a word), `range` ((lo, hi) of a count or number, with `open_lo`),
/// `default` (the Python value, None for unset), `optional`, `accepted` and `help` in words.
/// The tests compare the signatures, `defaults()` and the stubs with it.
#[pyfunction]
pub fn parameters(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let list = PyList::empty(py);
    for p in params() {
        let d = PyDict::new(py);
        d.set_item("name", p.name)?;
        d.set_item("flag", p.flag)?;
        d.set_item("python", p.python)?;
        d.set_item("label", p.label)?;
        d.set_item(
            "scope",
            match p.scope {
                Scope::Plan => "plan",
                Scope::Sweep => "sweep",
            },
        )?;
        let (kind, range): (&str, Option<(f64, f64)>) = match p.kind {
            Kind::Word(words) => {
                d.set_item("choices", words.to_vec())?;
                ("word", None)
            }
            Kind::Form(_) => ("form", None),
            Kind::OnOff => ("onoff", None),
            Kind::Switch => ("switch", None),
            Kind::Count(lo, hi) => ("count", Some((lo as f64, hi as f64))),
            Kind::Number(b) => {
                d.set_item("open_lo", b.open_lo)?;
                ("number", Some((b.lo, b.hi)))
            }
            Kind::List(..) => ("list", None),
        };
        d.set_item("kind", kind)?;
        d.set_item("range", range)?;
        d.set_item("default", py_value(py, p, &p.id.default_value())?)?;
        d.set_item("optional", p.id.optional())?;
        d.set_item("accepted", p.accepted())?;
        d.set_item("help", p.help)?;
        list.append(d)?;
    }
    Ok(list)
}
