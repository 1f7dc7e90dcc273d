"""The parameter lists of ``plan`` and ``sweep`` in ``endoplan/__init__.pyi``, generated from the
core's parameter declaration (``endoplan._endoplan.parameters()``).

    python python/tools/stubs.py          # rewrite the generated sections of the stub
    python python/tools/stubs.py --check  # exit 1 if they differ (the tests do the same)

Needs the package installed (``pip install ./python``): the declaration comes from the extension.
"""

import json
import sys
from pathlib import Path

STUB = Path(__file__).resolve().parents[1] / "endoplan" / "__init__.pyi"
COMMAND = "python python/tools/stubs.py"
BEGIN = f"    # BEGIN generated from the parameter declaration: {COMMAND}"
END = "    # END generated"

# The Python type of each kind; `runs` and `damping` take more than a string.
TYPES = {"word": "str", "form": "str", "onoff": "bool", "switch": "bool", "count": "int", "number": "float",
         "list": "ArrayLike1"}
SPECIAL = {"runs": "Runs", "damping": "Damping"}


def literal(value):
    """`value` as a Python literal (strings in double quotes)."""
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, tuple):
        items = ", ".join(literal(v) for v in value)
        return f"({items},)" if len(value) == 1 else f"({items})"
    return repr(value)


def keywords(table, function):
    """The keywords of `function` ("plan" or "sweep") in order: `system`, then the sweep's own
    (for `sweep`), then the other planning parameters, each in declaration order."""
    python = [p for p in table if p["python"]]
    first = [p for p in python if p["python"] == "system"]
    own = [p for p in python if p["scope"] == "sweep"] if function == "sweep" else []
    rest = [p for p in python if p["scope"] == "plan" and p["python"] != "system"]
    return first + own + rest + [PLAN_FILE]


# `plan=FILE` (endoplan.plan_files): a plan file to start from, not a parameter of its own.
PLAN_FILE = {"python": "plan", "kind": "word", "optional": True, "default": None, "scope": "file"}


def render(table, function):
    """The generated lines of `function`'s parameter list."""
    lines = []
    for i, p in enumerate(keywords(table, function)):
        kind = SPECIAL.get(p["python"], TYPES[p["kind"]])
        if p["optional"]:
            kind = f"Optional[{kind}]"
        lines.append(f"    {p['python']}: {kind} = {literal(p['default'])},")
        if i == 0:
            lines.append("    *,")
    return lines


def sections(text):
    """The (start, end) line indices of each generated section, in order (`plan`, then `sweep`)."""
    lines = text.splitlines()
    found = []
    for i, line in enumerate(lines):
        if line == BEGIN:
            end = lines.index(END, i)
            name = lines[i - 1].strip().removeprefix("def ").removesuffix("(")
            found.append((name, i + 1, end))
    return found


def generated(text, table):
    """`text` with its generated sections rewritten from `table`."""
    lines = text.splitlines()
    for name, start, end in reversed(sections(text)):
        lines[start:end] = render(table, name)
    return "\n".join(lines) + "\n"


def main(argv):
    import endoplan

    text = STUB.read_text()
    want = generated(text, endoplan._endoplan.parameters())
    if "--check" in argv:
        return 0 if want == text else 1
    STUB.write_text(want)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
