//! `endoplan.systems()` and `endoplan.defaults()`: the registry and every default, from the core.

use endoplan_core::config::Defaults;
use endoplan_core::model::{SpeedHooks, SystemInfo, Watch};
use endoplan_core::systems::{with_system, SystemKey, Visit};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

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

/// Every default of `plan` and `sweep`, from the core's one source of defaults (the CLI's
/// flags read the same): `system`, `runs`, `harmonics`, `steps`, `gamma`, `tol`, `max_iter`,
/// `damping`, `pole_guard`, `pole_kappa`, `pinv`, `dc`, `theta_step`, and the sweep's `seed`,
/// `grid` (used without `grid` and `random`) and `box` (for `random` without `box`). The
/// system's own `target`, `q0` and `horizon` are in `systems()`.
#[pyfunction]
pub fn defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("system", Defaults::SYSTEM.as_str())?;
    let runs: Vec<String> = Defaults::runs().to_string().split(',').map(String::from).collect();
    d.set_item("runs", pyo3::types::PyTuple::new(py, runs)?)?;
    d.set_item("harmonics", Defaults::HARMONICS)?;
    d.set_item("steps", Defaults::STEPS)?;
    d.set_item("gamma", Defaults::GAMMA)?;
    d.set_item("tol", Defaults::TOL)?;
    d.set_item("max_iter", Defaults::MAX_ITER)?;
    d.set_item("damping", Defaults::DAMPING.to_string())?;
    d.set_item("pole_guard", Defaults::POLE_GUARD)?;
    d.set_item("pole_kappa", Defaults::POLE_KAPPA)?;
    d.set_item("pinv", Defaults::PINV.as_str())?;
    d.set_item("dc", Defaults::DC.as_str())?;
    d.set_item("theta_step", Defaults::THETA_STEP.to_string())?;
    d.set_item("seed", Defaults::SEED)?;
    d.set_item("grid", Defaults::GRID)?;
    d.set_item("box", Defaults::BOX)?;
    Ok(d)
}
