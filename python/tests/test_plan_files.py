"""Plan files from Python: `plan(plan=FILE)` equals the CLI's JSON of the same plan, and
`load_plan` reads a file's values and refuses a bad one naming the key."""

import json
import warnings

import pytest

import endoplan
from conftest import run_cli

FLAGS = ["--target", "0.5,0.25,0.1", "--harmonics", "1", "--steps", "200", "--gamma", "0.05", "--tol", "1e-3"]


def without_times(v):
    if isinstance(v, dict):
        return {k: without_times(x) for k, x in v.items() if k not in ("wall_time_s", "timing", "plan")}
    if isinstance(v, list):
        return [without_times(x) for x in v]
    return v


@pytest.fixture
def plan_file(tmp_path):
    path = tmp_path / "p.toml"
    run_cli(*FLAGS, "--write-plan", path)
    return path


def test_load_plan_reads_the_keywords(plan_file):
    values = endoplan.load_plan(plan_file)
    assert values["gamma"] == 0.05 and values["target"] == [0.5, 0.25, 0.1] and values["harmonics"] == 1
    assert "runs" in values and "algorithm" not in values


def test_plan_of_a_file_equals_the_clis_json(plan_file):
    cli = json.loads(run_cli("--plan", plan_file, "--json", "--no-record").stdout)
    py = endoplan.plan(plan=str(plan_file))
    assert without_times(py.to_dict()) == without_times(cli)
    assert [r.name for r in py] == ["pinv", "dc"]


def test_keywords_beside_a_plan_file_override_it(plan_file):
    over = endoplan.plan(plan=str(plan_file), gamma=0.04)
    direct = endoplan.plan(**{**endoplan.load_plan(plan_file), "gamma": 0.04})
    assert without_times(over.to_dict()) == without_times(direct.to_dict())
    assert without_times(over.to_dict()) != without_times(endoplan.plan(plan=str(plan_file)).to_dict())


def test_a_json_document_is_a_plan_file(tmp_path):
    doc = tmp_path / "result.json"
    doc.write_text(run_cli(*FLAGS, "--json", "--no-record").stdout)
    assert endoplan.load_plan(doc)["gamma"] == 0.05


@pytest.mark.parametrize(
    "body, key",
    [
        ("format_version = 1\ngama = 0.1", "unknown key 'gama'"),
        ("format_version = 1\ngamma = 0", "key 'gamma' = 0 is out of range"),
        ("format_version = 1\ngamma = 'x'", "key 'gamma'"),
        ("format_version = 2", "newer"),
    ],
)
def test_a_bad_file_raises_naming_the_key(tmp_path, body, key):
    path = tmp_path / "bad.toml"
    path.write_text(body)
    with pytest.raises(ValueError, match=key.replace("(", r"\(")):
        endoplan.load_plan(path)


def test_keywords_that_change_nothing_warn_and_change_nothing(plan_file):
    # As the CLI's notes: a keyword given that changes nothing warns (UserWarning naming it), and
    # the run is the one without it; a plan file's own values (it holds every setting) do not.
    small = dict(harmonics=1, steps=200, tol=1e-3, max_iter=5)
    with pytest.warns(UserWarning, match=r"^pole_kappa=5 has no effect: no run is guarded"):
        warned = endoplan.plan(pole_kappa=5, **small)
    assert without_times(warned.to_dict()) == without_times(endoplan.plan(**small).to_dict())
    with pytest.warns(UserWarning, match=r"^pinv=euclidean has no effect"):
        endoplan.plan(runs="dc", pinv="euclidean", **small)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        guarded = endoplan.plan(runs="pinv+guard", pole_kappa=5, **small)
        assert without_times(guarded.to_dict()) != without_times(endoplan.plan(runs="pinv+guard", **small).to_dict())
        endoplan.plan(plan=str(plan_file))
    with pytest.warns(UserWarning, match=r"^pole_kappa=3 has no effect"):
        endoplan.plan(plan=str(plan_file), pole_kappa=3)
