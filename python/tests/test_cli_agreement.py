"""endoplan.plan gives the CLI's numbers, bit for bit: the same JSON document (every key, every
float) as `endoplan --json` for the same parameters, on the paper's problem and beyond."""

import math

import numpy as np
import pytest

import endoplan
from conftest import without_times


def test_the_papers_problem_equals_the_cli_json(cli):
    expected = cli.json()
    result = endoplan.plan()
    assert without_times(result.to_dict()) == without_times(expected)
    assert [r.name for r in result] == ["pinv", "dc"]
    for run, want in zip(result, expected["runs"]):
        # λ and the crossings, attribute by attribute, exactly.
        assert isinstance(run.lambda_, np.ndarray)
        assert run.lambda_.tolist() == want["lambda"]
        assert run.crossings == [(c["t"], c["x"], c["y"], c["label"]) for c in want["crossings"]]
        assert run.status == want["status"] and run.iterations == want["iterations"]
        assert run.final_error == want["final_error"]
        assert run.min_margin == want["min_margin"] and run.min_margin_all == want["min_margin_all"]
        assert (run.path_length, run.control_energy) == (want["path_length"], want["control_energy"])
        assert run.rejected_steps == want["rejected_steps"]
        assert run.iterates_crossing == want["iterates_crossing"]
    # The paper's finding: both converge, and both final paths pass a pole.
    assert all(r.converged and r.crossings for r in result)


def test_other_parameters_equal_the_cli_json_too(cli):
    flags = [
        "--system", "ball", "--target", "0.5,0.8,-0.3", "--steps", "300", "--harmonics", "3",
        "--algorithm", "pinv+guard,dc-restricted,pinv-euclidean", "--damping", "adaptive",
        "--gamma", "0.05", "--tol", "1e-6", "--max-iter", "3000", "--pole-kappa", "0.5",
    ]
    expected = cli.json(*flags)
    result = endoplan.plan(
        "ball", target=np.array([0.5, 0.8, -0.3]), steps=300, harmonics=3,
        runs=("pinv+guard", "dc-restricted", "pinv-euclidean"), damping="adaptive", gamma=0.05,
        tol=1e-6, max_iter=3000, pole_kappa=0.5,
    )
    assert without_times(result.to_dict()) == without_times(expected)
    assert result.problem == expected["problem"]


@pytest.mark.parametrize("key", [s["key"] for s in endoplan.systems()])
def test_every_system_plans_its_default_problem_as_the_cli_does(cli, key):
    result = endoplan.plan(key)
    assert result.system == key
    assert without_times(result.to_dict()) == without_times(cli.json("--system", key))
    for run in result:
        assert run.iterations > 0 and run.error_history[0] > run.error_history[-1]
        t, q = run.trajectory()
        assert q.shape == (result.problem["steps"] + 1, len(result.problem["state"]))
        assert t[0] == 0.0 and math.isclose(t[-1], result.problem["horizon"], rel_tol=1e-12)
        assert q[0].tolist() == result.problem["q0"]


def test_the_sweep_equals_the_cli_csv_and_summary(cli, tmp_path):
    grid, steps = "0.5:1.5:3,0.5:1.5:2", "200"
    csv_file, json_file = tmp_path / "rows.csv", tmp_path / "sweep.json"
    cli.run("sweep", "--grid", grid, "--steps", steps, "--quiet", "--csv", csv_file, "--json", json_file)
    pd = pytest.importorskip("pandas")
    expected = pd.read_csv(csv_file, keep_default_na=False, dtype=str)
    result = endoplan.sweep(grid=grid, steps=int(steps))
    rows = result.rows
    assert list(rows) == list(expected.columns)
    assert {len(v) for v in rows.values()} == {6 * 2}, "6 targets × 2 runs"
    assert all(isinstance(v, np.ndarray) for v in rows.values())
    for name, column in rows.items():
        if name == "wall_time_s":
            continue
        for got, text in zip(column.tolist(), expected[name]):
            assert same_cell(got, text), f"{name}: {got!r} vs CSV {text!r}"
    import json

    assert result.summary == json.loads(json_file.read_text())["summary"]
    assert result.problems == 6
    frame = pd.DataFrame(rows)
    assert frame.shape == (12, len(expected.columns))


def same_cell(got, text):
    """Whether the Python value `got` is the CSV field `text` (numbers exactly)."""
    if got is None:
        return text == ""
    if isinstance(got, bool):
        return text == str(got).lower()
    if isinstance(got, (int, float)):
        if isinstance(got, float) and math.isnan(got):
            return text == ""
        return float(text) == got
    return text == got


@pytest.mark.parametrize("key", [s["key"] for s in endoplan.systems()])
def test_every_systems_sweep_columns_are_the_cli_csv_header(cli, tmp_path, key):
    csv_file = tmp_path / "rows.csv"
    cli.run("sweep", "--system", key, "--random", "1", "--steps", "50", "--max-iter", "20", "--quiet",
            "--csv", csv_file)
    header = csv_file.read_text().splitlines()[0].split(",")
    result = endoplan.sweep(key, random=1, steps=50, max_iter=20)
    assert list(result.rows) == header


@pytest.mark.parametrize("theta_step", ["adaptive", "adaptive-bs3:1e-4"])
def test_an_adaptive_theta_step_equals_the_cli_json(cli, theta_step):
    flags = ["--algorithm", "pinv,pinv+guard", "--steps", "200", "--theta-step", theta_step]
    result = endoplan.plan(runs="pinv,pinv+guard", steps=200, theta_step=theta_step)
    expected = cli.json(*flags)
    assert without_times(result.to_dict()) == without_times(expected)
    for run, want in zip(result, expected["runs"]):
        assert run.theta_step == "adaptive" and run.accepted_steps == run.iterations == want["iterations"]
        assert run.delta_theta.tolist() == want["delta_theta"]
        assert (run.k_evaluations, run.j_evaluations) == (want["k_evaluations"], want["j_evaluations"])


def test_check_resolution_gives_the_clis_verdict_and_the_typed_outcome(cli, tmp_path):
    flags = ["--algorithm", "pinv,dc", "--steps", "200", "--gamma", "0.2", "--target", "0.4,0.3,0"]
    kw = dict(runs="pinv,dc", steps=200, gamma=0.2, target=[0.4, 0.3, 0.0])
    plain = endoplan.plan(**kw)
    assert all(r.resolved is None and r.resolution is None for r in plain)
    result = endoplan.plan(check_resolution=True, **kw)
    expected = cli.json(*flags, "--check-resolution")
    assert without_times(result.to_dict()) == without_times(expected)
    for run, want in zip(result, expected["runs"]):
        assert run.resolved is want["resolved"]
        assert run.resolution == want["resolution"]
        assert run.reason_kind == want["reason_kind"] and run.theta_star == want["theta_star"]
        assert run.events == want["events"]
        # The verdict is the comparison of the two classes.
        mine = (run.status, run.reason_kind, [c[3] for c in run.crossings])
        second = (run.resolution["status"], run.resolution["reason_kind"], run.resolution["crossings"])
        assert run.resolved == (mine == second)
    # The sweep's frame gets the CLI's columns.
    csv_file = tmp_path / "rows.csv"
    cli.run("sweep", "--random", "2", "--steps", "50", "--max-iter", "20", "--quiet", "--check-resolution",
            "--csv", csv_file)
    header = csv_file.read_text().splitlines()[0].split(",")
    swept = endoplan.sweep(random=2, steps=50, max_iter=20, check_resolution=True)
    assert list(swept.rows) == header and "resolved" in header
    assert swept.rows["resolved"].dtype == bool
    assert "resolved" not in endoplan.sweep(random=2, steps=50, max_iter=20).rows
