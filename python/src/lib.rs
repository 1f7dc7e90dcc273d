//! endoplan's Python package (`import endoplan`): the planning core on NumPy arrays.
//!
//! `systems()` and `defaults()` describe the registry and the defaults; `plan(...)` solves one
//! problem with every requested run, exactly as the CLI's single run (`endoplan --json`) does;
//! `sweep(...)` solves many, exactly as `endoplan sweep` does; with the cargo feature `rrd`,
//! both write the CLI's Rerun recordings (`save_rrd`, `to_rrd`, `show`). Every value is validated by the
//! core (a bad one raises `ValueError` with the CLI's message), the GIL is released while the
//! core computes, and Ctrl-C raises `KeyboardInterrupt`.

mod args;
mod convert;
mod interrupt;
mod plan;
mod plan_file;
mod rrd;
mod run;
mod sweep;
mod systems;

use pyo3::prelude::*;

/// The extension module `endoplan._endoplan` (the package `endoplan` re-exports it).
#[pymodule]
fn _endoplan(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(systems::systems, m)?)?;
    m.add_function(wrap_pyfunction!(systems::defaults, m)?)?;
    m.add_function(wrap_pyfunction!(systems::parameters, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan_file::load_plan, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_class::<plan::Plan>()?;
    m.add_class::<run::Run>()?;
    m.add_class::<sweep::Sweep>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // Whether `save_rrd`, `to_rrd` and `show` work in this build (the cargo feature `rrd`).
    m.add("has_recorder", cfg!(feature = "rrd"))?;
    Ok(())
}
