#!/usr/bin/env python3
"""Speed peer: endoplan's `pinv-euclidean` run written the way a CasADi user would write it.

It computes the Jacobian planner (3.4) with the Euclidean pseudoinverse on the paper's rolling
ball, λ ← λ − γ·Jᵀ(JJᵀ)⁻¹(K(λ) − y_d) from λ0 = (1, 0, …, 0) until ‖K(λ) − y_d‖ < tol, and prints
its wall time per iteration, to be compared with endoplan's `wall_time_s / iterations` of
`endoplan --no-record --json --algorithm pinv-euclidean --steps N` in the same run
(`benches/vs_casadi.sh`).

How it matches endoplan: the problem, the basis (endoplan's recurrence, tabulated on endoplan's
grid), the kinematics and the RK4 scheme come from `rolling_ball.py`, which mirrors
`crates/endoplan-core/src/method/basis.rs`, `.../method/integration/mod.rs` and
`.../systems/ball/mod.rs`. J is CasADi's AD of that discrete map, the exact derivative of the
same map endoplan differentiates by its discrete adjoint. The step solves JJᵀ equilibrated by
Cholesky, as endoplan's `weighted_right_inverse` with W = I does. The count printed is, like
endoplan's `iterations`, the number of steps applied before ‖e‖ < tol; with the same map and step
the two agree (480 at N = 1000), and the bench script prints both.

CasADi's part: one SX function for an RK4 step, rolled over the N steps by `mapaccum`, K and J by
`ca.jacobian`, and the step Jᵀ(JJᵀ)⁻¹e, all in one Function, evaluated by CasADi's virtual machine
(`--mode vm`) or compiled by its JIT at -O3 (`--mode jit`); the loop and the stop test in Python.
Graph building and JIT compilation are timed apart (`build_s`), not in `solve_s`.

Usage: casadi_pinv.py [--N 500] [--mode vm|jit] [--maxit 20000] [--target X,Y,PSI]
Prints one JSON object (one line).
"""
import argparse
import json
import math
import time

import casadi as ca
import numpy as np

import rolling_ball as ball


def equilibrated_cholesky_solve(gamma, b):
    """Γ⁻¹b for a small SPD SX matrix Γ as S(SΓS)⁻¹Sb, S = diag(Γ)^-½, by a written-out Cholesky
    (endoplan's `SpdFactor`; r = 3 here)."""
    r = gamma.shape[0]
    scale = [1.0 / ca.sqrt(gamma[i, i]) for i in range(r)]
    a = [[scale[i] * gamma[i, j] * scale[j] for j in range(r)] for i in range(r)]
    low = [[0.0] * r for _ in range(r)]
    for i in range(r):
        for j in range(i + 1):
            acc = a[i][j] - sum(low[i][k] * low[j][k] for k in range(j))
            low[i][j] = ca.sqrt(acc) if i == j else acc / low[j][j]
    z = [None] * r  # L z = S b
    for i in range(r):
        z[i] = (scale[i] * b[i] - sum(low[i][k] * z[k] for k in range(i))) / low[i][i]
    x = [None] * r  # Lᵀ x = z
    for i in reversed(range(r)):
        x[i] = (z[i] - sum(low[k][i] * x[k] for k in range(i + 1, r))) / low[i][i]
    return ca.vertcat(*[scale[i] * x[i] for i in range(r)])


def step_function(steps, target, jit):
    """λ ↦ (e = K(λ) − y_d, Δλ = Jᵀ(JJᵀ)⁻¹e)."""
    s = ball.parameters()
    r = len(ball.OUTPUT)
    lam = ca.MX.sym("lam", s)
    path = ball.path_mx(lam, steps)
    e = path[list(ball.OUTPUT), -1] - ca.DM(list(target))
    jac = ca.jacobian(e, lam)
    js, es = ca.SX.sym("J", r, s), ca.SX.sym("e", r)
    solve = ca.Function("euclidean_step", [js, es], [ca.mtimes(js.T, equilibrated_cholesky_solve(ca.mtimes(js, js.T), es))])
    return ca.Function("pinv_euclidean", [lam], [e, solve(jac, e)], ball.jit_options() if jit else {})


def solve(fun, gamma, tol, maxit):
    """The fixed-step flow (3.4); returns (iterations, status, e, λ, seconds in `fun`)."""
    lam = ball.lambda0()
    t_eval = 0.0
    status = "not converged"
    for k in range(maxit + 1):
        t0 = time.perf_counter()
        e, d = fun(lam)
        t_eval += time.perf_counter() - t0
        e = np.asarray(e).ravel()
        if math.sqrt(float(e @ e)) < tol:
            status = "converged"
            break
        if k == maxit:
            break
        d = np.asarray(d).ravel()
        if not np.all(np.isfinite(d)):
            status = "failed: the step is not finite"
            break
        lam = lam - gamma * d
    return k, status, e, lam, t_eval


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--N", type=int, default=500, help="RK4 steps on [0, T]")
    ap.add_argument("--mode", choices=["vm", "jit"], default="vm")
    ap.add_argument("--maxit", type=int, default=20000)
    ap.add_argument("--target", default=",".join(repr(v) for v in ball.TARGET))
    a = ap.parse_args()
    if a.N < 1:
        ap.error(f"--N must be at least 1, got {a.N}")
    target = [float(v) for v in a.target.split(",")]
    t0 = time.perf_counter()
    with ball.scratch_dir():
        fun = step_function(a.N, target, a.mode == "jit")
        fun(ball.lambda0())  # the first call allocates (and, with a JIT, has compiled already)
    build_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    its, status, e, lam, t_eval = solve(fun, ball.GAMMA, ball.TOL, a.maxit)
    solve_s = time.perf_counter() - t1
    print(json.dumps({
        "peer": "casadi-pinv-euclidean", "N": a.N, "mode": a.mode, "casadi": ca.__version__,
        "iterations": its, "status": status,
        "final_error": math.sqrt(float(e @ e)), "final_error_vector": e.tolist(), "lambda": lam.tolist(),
        "build_s": build_s, "solve_s": solve_s,
        "per_iteration_ms": 1e3 * solve_s / max(its, 1),  # endoplan's definition: wall time / iterations
        "eval_ms": 1e3 * t_eval / (its + 1),  # one evaluation of e and Δλ
    }))


if __name__ == "__main__":
    main()
