//! `load_plan(path)`: a plan file (a TOML plan document, or the `plan` of a `--json` document of
//! the CLI) as the keywords of `plan` (or `sweep`), read and checked by the core
//! ([`endoplan_core::plan`]): a bad file raises `ValueError` with the CLI's one-line
//! message naming the key.

use endoplan_core::plan::Plan;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args::value_error;
use crate::systems::py_value;

/// The plan in the text of `path`.
fn read(path: &str) -> Result<Plan, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: cannot read it ({e})"))?;
    let plan = if text.trim_start().starts_with('{') {
        let doc: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("{path}: not JSON ({e})"))?;
        let table: toml::Table = doc
            .get("plan")
            .map(serde::Deserialize::deserialize)
            .ok_or_else(|| format!("{path}: a JSON document without a 'plan' key"))?
            .map_err(|e| format!("{path}: its 'plan' is not a table ({e})"))?;
        Plan::from_table(&table)
    } else {
        Plan::from_toml(&text)
    };
    plan.map_err(|e| format!("{path}: {e}"))
}

/// Reads the plan file `path` (a TOML plan document or a `--json` document of the CLI) and
/// returns its values as a dict of `plan`'s keywords (`runs` for `algorithm`), the sweep's
/// keywords too when the plan has a `[sweep]` table: `endoplan.plan(**load_plan(path))` is
/// `endoplan --plan path`. Keys the file leaves out keep their defaults. A bad file raises
/// `ValueError` naming the key.
#[pyfunction]
pub fn load_plan<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let plan = read(&path.to_string_lossy()).map_err(value_error)?;
    let dict = PyDict::new(py);
    for (id, v) in &plan.values {
        let p = id.param();
        if let Some(keyword) = p.python {
            dict.set_item(keyword, py_value(py, p, v)?)?;
        }
    }
    Ok(dict)
}
