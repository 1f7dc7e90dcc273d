"""Checks an installed endoplan wheel (issue 26.6), run by the fresh virtual environment's Python:

    w/bin/python python/tools/check_wheel.py WHEEL CLI

- the wheel's file name carries the stable-ABI tag `cp39-abi3` (one wheel for CPython >= 3.9);
- `import endoplan` loads the package from that environment's site-packages, not from the source
  tree (the script runs from a scratch directory), and its extension module is the wheel's;
- `endoplan.plan()` gives the paper's problem as the CLI `CLI --json` does, number for number
  (the planning times and the CLI's `plan` key aside);
- with the recorder (`endoplan.has_recorder`) `save_rrd` writes a file; without it
  (`--no-default-features`) it raises `RuntimeError` in one line naming `pip install ./python`.

Exits 1 with one line per failed check.
"""

import json
import os
import subprocess
import sys
import sysconfig
import tempfile


def without_times(document):
    doc = json.loads(json.dumps(document))
    doc.pop("plan", None)
    for run in doc["runs"]:
        run.pop("wall_time_s", None)
    return doc


def check_recorder(endoplan):
    """A wheel with the recorder writes a recording; one without it (`--no-default-features`)
    refuses in one line that says how to get it, and writes nothing."""
    path = os.path.join(tempfile.mkdtemp(), "p.rrd")
    result = endoplan.plan(steps=100, max_iter=50)
    if endoplan.has_recorder:
        result.save_rrd(path)
        return [] if os.path.getsize(path) > 0 else [f"save_rrd wrote an empty {path}"]
    try:
        result.save_rrd(path)
    except RuntimeError as e:
        message = str(e)
        if "\n" in message or "pip install ./python" not in message:
            return [f"save_rrd without the recorder: {message!r} is not one line naming pip install ./python"]
        return [f"save_rrd without the recorder wrote {path}"] if os.path.exists(path) else []
    return ["save_rrd without the recorder did not raise RuntimeError"]


def main(wheel, cli):
    failures = []
    name = os.path.basename(wheel)
    if "-cp39-abi3-" not in name:
        failures.append(f"{name}: not tagged cp39-abi3")
    os.chdir(tempfile.mkdtemp())  # away from python/, whose endoplan/ would shadow the wheel
    import endoplan
    from endoplan import _endoplan

    site = os.path.realpath(sysconfig.get_paths()["purelib"])
    for module in (endoplan, _endoplan):
        where = os.path.realpath(module.__file__)
        if not where.startswith(site + os.sep):
            failures.append(f"{module.__name__} loaded from {where}, not from {site}")
    out = subprocess.run([cli, "--no-record", "--json"], check=True, capture_output=True, text=True)
    expected = json.loads(out.stdout)
    got = endoplan.plan().to_dict()
    if without_times(got) != without_times(expected):
        failures.append("endoplan.plan() differs from the CLI's --json on the paper's problem")
    failures.extend(check_recorder(endoplan))
    for line in failures:
        print(f"check_wheel: {line}", file=sys.stderr)
    if not failures:
        runs = ", ".join(f"{r.name} {r.status} in {r.iterations}" for r in endoplan.plan())
        print(f"check_wheel: {name} installed from the file alone; plan() = the CLI's ({runs})")
    return 1 if failures else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: check_wheel.py WHEEL CLI")
    sys.exit(main(sys.argv[1], sys.argv[2]))
