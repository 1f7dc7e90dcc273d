"""The Python front end against the core's parameter declaration (``_endoplan.parameters()``):
the signatures of ``plan`` and ``sweep`` take every declared keyword with its default, in the
declaration's order; ``defaults()`` and the stubs say the same; every declared range is the one
Python refuses outside of; and a value of the wrong type or shape raises one line naming the
keyword."""

import inspect
import math
import sys
from pathlib import Path

import pytest

import endoplan

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
import stubs  # noqa: E402

TABLE = endoplan._endoplan.parameters()
PYTHON = [p for p in TABLE if p["python"]]


@pytest.mark.parametrize("function", ["plan", "sweep"])
def test_the_signature_takes_every_declared_keyword_with_its_default(function):
    signature = inspect.signature(getattr(endoplan, function)).parameters
    want = stubs.keywords(TABLE, function)
    assert list(signature) == [p["python"] for p in want], "the keywords, in the declaration's order"
    for p in want:
        assert signature[p["python"]].default == p["default"], p["python"]
    native = inspect.signature(getattr(endoplan._endoplan, function)).parameters
    assert list(native) == [k for k in signature if k != "plan"], "the compiled function's own keywords"
    assert [p.kind for p in native.values()][:2] == [
        inspect.Parameter.POSITIONAL_OR_KEYWORD,
        inspect.Parameter.KEYWORD_ONLY,
    ]


def test_every_python_keyword_of_the_declaration_is_in_a_signature():
    taken = set(inspect.signature(endoplan.plan).parameters) | set(inspect.signature(endoplan.sweep).parameters)
    assert taken - {"plan"} == {p["python"] for p in PYTHON}, "every keyword but the plan file's"


def test_defaults_are_the_declarations():
    want = {p["python"]: p["default"] for p in PYTHON if p["default"] is not None}
    got = endoplan.defaults()
    assert {k: v for k, v in got.items() if k not in ("grid", "box")} == want
    assert got["runs"] == ("pinv", "dc") and got["gamma"] == 0.02
    # The sweep's grid and box are unset by default: the CLI's default grid and box apply.
    assert {p["python"]: p["default"] for p in PYTHON if p["python"] in ("grid", "box")} == {"grid": None, "box": None}


def test_the_stubs_parameter_lists_are_generated_from_the_declaration():
    text = stubs.STUB.read_text()
    assert [name for name, _, _ in stubs.sections(text)] == ["plan", "sweep"]
    assert stubs.generated(text, TABLE) == text, f"the stub is stale: regenerate it with `{stubs.COMMAND}`"


def just_outside(p):
    """Values just outside `p`'s declared range."""
    lo, hi = p["range"]
    if p["kind"] == "count":
        return [int(hi) + 1] + ([int(lo) - 1] if lo > 0 else [])
    below = lo if p["open_lo"] else lo - max(abs(lo), 1e-300)
    return [below, math.nextafter(hi, math.inf), math.nan]


RANGED = [p for p in PYTHON if p["range"] and p["python"] != "seed"]


@pytest.mark.parametrize("p", RANGED, ids=[p["python"] for p in RANGED])
def test_every_declared_range_is_refused_just_outside(p):
    call = endoplan.sweep if p["scope"] == "sweep" else endoplan.plan
    cheap = dict(grid="1:1:1,1:1:1", max_iter=0) if p["scope"] == "sweep" else dict(max_iter=0)
    for v in just_outside(p):
        with pytest.raises(ValueError) as raised:
            call(**{**cheap, p["python"]: v})
        message = str(raised.value)
        assert f"--{p['flag']}" in message and "\n" not in message, message
    lo, hi = p["range"]
    inside = int(lo) if p["kind"] == "count" else (hi if not p["open_lo"] else (lo + hi) / 2)
    if p["python"] not in ("random", "threads", "max_iter", "horizon", "steps"):
        call(**{**cheap, p["python"]: inside})  # accepted


def wrong(p):
    """A value of the wrong type for `p`."""
    return {"list": "1,1,0", "onoff": "on", "switch": 1}.get(p["kind"], object())


@pytest.mark.parametrize("p", PYTHON, ids=[p["python"] for p in PYTHON])
def test_a_value_of_the_wrong_type_names_the_keyword_in_one_line(p):
    call = endoplan.sweep if p["scope"] == "sweep" else endoplan.plan
    with pytest.raises(TypeError) as raised:
        call(**{p["python"]: wrong(p)})
    message = str(raised.value)
    assert f" for {p['python']}: expected " in message and "\n" not in message, message


@pytest.mark.parametrize(
    "target,got",
    [([[1], [1], [0]], "a nested sequence (2-D)"), ("1,1,0", "got str"), ([1, "a", 0], "an element 'a'")],
)
def test_a_target_of_the_wrong_shape_names_target(target, got):
    with pytest.raises(TypeError) as raised:
        endoplan.plan(target=target)
    message = str(raised.value)
    assert message.startswith("invalid value ") and " for target: expected a 1-D sequence of numbers" in message
    assert got in message and "\n" not in message, message


def test_a_2d_array_names_its_shape():
    np = pytest.importorskip("numpy")
    with pytest.raises(TypeError, match=r"for target: expected a 1-D sequence of numbers, got a 2-D array of shape \(3, 1\)"):
        endoplan.plan(target=np.ones((3, 1)))
    with pytest.raises(TypeError, match="for q0: expected a 1-D sequence of numbers, got a 1-D array of dtype <U1"):
        endoplan.plan(q0=np.array(["a", "b"]))
    # Integer arrays and NumPy scalars are numbers.
    a = endoplan.plan(target=np.array([1, 1, 0]), gamma=np.float32(0.5), steps=np.int64(50), max_iter=1)
    assert a.problem["target"] == [1.0, 1.0, 0.0] and a.problem["steps"] == 50
