"""Checks that the CasADi peers solve endoplan's problem, by computations independent of them.

- the CasADi graph's K(λ) is a plain NumPy loop of the same RK4 scheme, and its J that loop's
  finite differences;
- the written-out equilibrated Cholesky solves what NumPy's solver solves;
- K(λ0) is endoplan's (`endoplan --json --max-iter 0`), and the per-iteration peer takes as many
  iterations as endoplan's `pinv-euclidean` run to the same λ;
- IPOPT's solutions meet K(λ) = y_d to 1e-8 and, pole-free, keep ε ≤ q4 ≤ π − ε at every node,
  both by the NumPy loop.

The endoplan checks need the binary: ENDOPLAN_BIN, else target/debug/endoplan (or
$CARGO_TARGET_DIR/debug/endoplan); they are skipped without it. About 30 s with casadi==3.8.2
(`benches/peers/requirements.txt`):

    .venv-casadi/bin/python -m pytest benches/peers
"""
import json
import math
import os
import pathlib
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import casadi_pinv  # noqa: E402
import rolling_ball as ball  # noqa: E402

ROOT = HERE.parent.parent


def endoplan_bin():
    if os.environ.get("ENDOPLAN_BIN"):
        return pathlib.Path(os.environ["ENDOPLAN_BIN"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "debug" / "endoplan"


def endoplan(*args):
    exe = endoplan_bin()
    if not exe.is_file():
        pytest.skip(f"no endoplan binary at {exe} (cargo build -p endoplan, or set ENDOPLAN_BIN)")
    out = subprocess.run([str(exe), "--no-record", "--json", *args], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)["runs"][0]


def peer(script, *args):
    out = subprocess.run([sys.executable, str(HERE / script), *args], check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def random_lambda(seed):
    return np.random.default_rng(seed).uniform(-1.5, 1.5, ball.parameters())


def casadi_endpoint(steps):
    lam = ca.MX.sym("lam", ball.parameters())
    y = ball.path_mx(lam, steps)[list(ball.OUTPUT), -1]
    return ca.Function("K", [lam], [y, ca.jacobian(y, lam)])


def test_basis_recurrence_is_the_fourier_basis():
    for t in [0.0, 0.13, 0.77, 1.5, 2.0]:
        w = 2 * math.pi / ball.HORIZON
        want = [1.0] + [f(k * w * t) for k in (1, 2) for f in (math.sin, math.cos)]
        assert np.allclose(ball.phi(t), want, rtol=0, atol=1e-14)


def test_casadi_graph_is_the_numpy_rk4_and_its_jacobian_the_derivative():
    steps = 150
    fun = casadi_endpoint(steps)
    for seed in range(3):
        lam = random_lambda(seed)
        y, jac = (np.asarray(v) for v in fun(lam))
        assert np.abs(y.ravel() - ball.endpoint_numpy(lam, steps)).max() < 1e-12
        fd = np.empty_like(jac)
        for i in range(lam.size):
            d = np.zeros_like(lam)
            d[i] = 1e-6
            fd[:, i] = (ball.endpoint_numpy(lam + d, steps) - ball.endpoint_numpy(lam - d, steps)) / 2e-6
        assert np.abs(jac - fd).max() < 1e-6 * max(1.0, np.abs(jac).max())


def test_equilibrated_cholesky_solves_like_numpy():
    rng = np.random.default_rng(3)
    a = ca.SX.sym("a", 3, 3)
    b = ca.SX.sym("b", 3)
    f = ca.Function("f", [a, b], [casadi_pinv.equilibrated_cholesky_solve(a, b)])
    for _ in range(5):
        m = rng.normal(size=(3, 10)) * np.array([[1e-3], [1.0], [1e3]])
        gamma, rhs = m @ m.T, rng.normal(size=3)
        got = np.asarray(f(gamma, rhs)).ravel()
        want = np.linalg.solve(gamma, rhs)
        assert np.abs(got - want).max() <= 1e-9 * np.abs(want).max()


def test_endpoint_at_lambda0_is_endoplans():
    steps = 200
    run = endoplan("--algorithm", "pinv-euclidean", "--steps", str(steps), "--max-iter", "0")
    theirs = np.array(run["final_error_vector"]) + np.array(ball.TARGET)
    lam = ca.MX.sym("lam", ball.parameters())
    ours = np.asarray(ca.Function("K", [lam], [ball.path_mx(lam, steps)[list(ball.OUTPUT), -1]])(ball.lambda0())).ravel()
    assert np.abs(ours - theirs).max() < 1e-13, (ours, theirs)


@pytest.mark.parametrize("steps", [100, 300])
def test_iterations_and_solution_agree_with_endoplans_pinv_euclidean(steps):
    run = endoplan("--algorithm", "pinv-euclidean", "--steps", str(steps))
    ours = peer("casadi_pinv.py", "--N", str(steps), "--mode", "vm")
    assert run["status"] == "converged" and ours["status"] == "converged"
    assert ours["iterations"] == run["iterations"]
    assert np.abs(np.array(ours["lambda"]) - np.array(run["lambda"])).max() < 1e-8


@pytest.mark.parametrize("pole_free", [False, True])
def test_ipopt_solution_meets_the_target(pole_free):
    steps, eps = 200, 0.05
    args = ["--N", str(steps), "--lbfgs", "--eps", str(eps)] + (["--pole-free"] if pole_free else [])
    d = peer("casadi_ipopt.py", *args)
    assert d["success"], d["status"]
    path = ball.path_numpy(d["lambda"], steps)
    assert np.abs(path[-1, list(ball.OUTPUT)] - np.array(ball.TARGET)).max() < 1e-8
    assert abs(d["final_error"] - np.linalg.norm(path[-1, list(ball.OUTPUT)] - np.array(ball.TARGET))) < 1e-10
    assert d["crossings"] == ball.crossings(path[:, 3])
    if pole_free:
        assert d["crossings"] == 0
        # IPOPT relaxes its bounds by bound_relax_factor = 1e-8 (relative).
        slack = 1e-8 * math.pi + 1e-12
        assert path[1:, 3].min() >= eps - slack and path[1:, 3].max() <= math.pi - eps + slack
