"""endoplan: Jacobian motion planning of non-holonomic robots in the endogenous configuration
space, with the Jacobian pseudoinverse and the dynamically consistent (DC) Jacobian inverse.

The planner is endoplan's Rust core; this package calls it on NumPy arrays:

- ``systems()``: the registered systems (names, coordinates, default problems, watched sets);
- ``defaults()``: every default of ``plan`` and ``sweep`` (the CLI's);
- ``plan(...)``: one problem with every requested run, as ``endoplan --json`` solves it;
- ``sweep(...)``: many problems, as ``endoplan sweep`` solves them, rows ready for pandas;
- ``load_plan(path)``: a plan file's values as their keywords (``plan(plan=path)`` runs it);
- ``Plan.save_rrd(path)``, ``Plan.to_rrd()``, ``Plan.show()`` and the same of ``Sweep``: the
  CLI's Rerun recordings, and Rerun's notebook viewer (with the recorder: ``has_recorder``).

See docs/python.md in the repository for a walk-through.
"""

import functools
import inspect

from . import _endoplan
from ._endoplan import Plan, Run, Sweep, __version__, defaults, has_recorder, systems


def _with_the_declared_defaults(native):
    """`native` with a signature whose defaults are the core's (its parameter declaration,
    ``_endoplan.parameters()``: None where a parameter is unset by default), for ``help()``,
    ``inspect`` and IDEs: the compiled function's own signature shows them as ``...`` (its
    arguments are read by the declaration, which Python cannot print)."""
    declared = {p["python"]: p["default"] for p in _endoplan.parameters() if p["python"]}
    signature = inspect.signature(native)
    parameters = [
        p.replace(default=declared.get(p.name, p.default)) if p.default is Ellipsis else p
        for p in signature.parameters.values()
    ]

    @functools.wraps(native)
    def call(*args, **kwargs):
        return native(*args, **kwargs)

    call.__module__ = __name__
    call.__signature__ = signature.replace(parameters=parameters)
    return call


plan = _with_the_declared_defaults(_endoplan.plan)
sweep = _with_the_declared_defaults(_endoplan.sweep)

# Plan files: `plan(plan="FILE")`, `sweep(plan="FILE")` and `load_plan("FILE")`.
from .plan_files import load_plan, with_plan_file  # noqa: E402

plan = with_plan_file(plan)
sweep = with_plan_file(sweep)

__all__ = ["Plan", "Run", "Sweep", "__version__", "defaults", "has_recorder", "load_plan", "plan", "sweep", "systems"]
