#!/usr/bin/env python3
"""Time-to-solution peer: the planning problem posed the way an optimisation user would, CasADi + IPOPT.

It solves, on the paper's rolling ball,

    min ½|λ|²  subject to  K(λ) = y_d                       (the minimum-norm plan)

and with `--pole-free` also ε ≤ q4(t_j) ≤ π − ε at every RK4 node t_1 … t_N (the path never reaches
a pole: the peer of endoplan's pole guard; ε = 0.05 by default), from λ0 = (1, 0, …, 0), with
IPOPT's exact Hessian (CasADi's second-order AD) or its limited-memory one (`--lbfgs`), the
CasADi functions evaluated by the virtual machine or compiled by the JIT at -O3 (`--jit`). It
prints the solve's wall time, to be compared with endoplan's `wall_time_s` at `--tol 1e-8` in the
same run (`benches/vs_ipopt.sh`); graph building and JIT compilation (done when the solver is
created) are timed apart (`build_s`).

How it matches endoplan: K(λ) is the same discrete map, built by `rolling_ball.py` from
endoplan's problem, basis (its recurrence, tabulated on its grid), kinematics and RK4 scheme
(`crates/endoplan-core/src/method/basis.rs`, `.../method/integration/mod.rs`,
`.../systems/ball/mod.rs`) and rolled with `mapaccum`. IPOPT solves to its tolerance 1e-10 (the
end point's error comes out at about 1e-14; `final_error` reports it, evaluated at the solution).
`crossings` counts sign changes of sin q4 between consecutive nodes t_0 … t_N of the final path.

Usage: casadi_ipopt.py [--N 1000] [--jit] [--lbfgs] [--pole-free] [--eps 0.05] [--target X,Y,PSI]
Prints one JSON object as the last line of its output.
"""
import argparse
import json
import math
import time

import casadi as ca
import numpy as np

import rolling_ball as ball


def build(steps, target, pole_free, eps, lbfgs, jit):
    """IPOPT's solver for the NLP, the bounds of its constraints, and λ ↦ the path q(t_1..t_N)."""
    lam = ca.MX.sym("lam", ball.parameters())
    path = ball.path_mx(lam, steps)
    g = [path[list(ball.OUTPUT), -1] - ca.DM(list(target))]
    lbg, ubg = [0.0] * len(ball.OUTPUT), [0.0] * len(ball.OUTPUT)
    if pole_free:
        g.append(path[3, :].T)
        lbg += [eps] * steps
        ubg += [math.pi - eps] * steps
    opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.tol": 1e-10, "ipopt.max_iter": 3000}
    if lbfgs:
        opts["ipopt.hessian_approximation"] = "limited-memory"
    if jit:
        opts.update(ball.jit_options())
    nlp = {"x": lam, "f": 0.5 * ca.dot(lam, lam), "g": ca.vertcat(*g)}
    solver = ca.nlpsol("ball", "ipopt", nlp, opts)
    return solver, ca.DM(lbg), ca.DM(ubg), ca.Function("path", [lam], [path])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--N", type=int, default=1000, help="RK4 steps on [0, T]")
    ap.add_argument("--jit", action="store_true", help="compile CasADi's functions at -O3")
    ap.add_argument("--lbfgs", action="store_true", help="limited-memory Hessian instead of the exact one")
    ap.add_argument("--pole-free", action="store_true", help="add eps <= q4(t_j) <= pi - eps at every node")
    ap.add_argument("--eps", type=float, default=0.05)
    ap.add_argument("--target", default=",".join(repr(v) for v in ball.TARGET))
    a = ap.parse_args()
    if a.N < 1:
        ap.error(f"--N must be at least 1, got {a.N}")
    if not 0.0 < a.eps < math.pi / 2:
        ap.error(f"--eps must lie in (0, pi/2), got {a.eps}")
    target = np.array([float(v) for v in a.target.split(",")])
    t0 = time.perf_counter()
    with ball.scratch_dir():
        solver, lbg, ubg, path = build(a.N, target, a.pole_free, a.eps, a.lbfgs, a.jit)
    build_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    sol = solver(x0=ball.lambda0(), lbg=lbg, ubg=ubg)
    solve_s = time.perf_counter() - t1
    stats = solver.stats()
    lam = np.asarray(sol["x"]).ravel()
    q = np.asarray(path(lam))
    e = q[list(ball.OUTPUT), -1] - target
    q4 = np.r_[ball.Q0[3], q[3, :]]
    print(json.dumps({
        "peer": "casadi-ipopt", "N": a.N, "casadi": ca.__version__, "jit": a.jit, "lbfgs": a.lbfgs,
        "pole_free": a.pole_free, "eps": a.eps,
        "status": stats.get("return_status"), "success": bool(stats.get("success")),
        "build_s": build_s, "solve_s": solve_s, "ipopt_iterations": stats.get("iter_count"),
        "final_error": float(np.linalg.norm(e)), "final_error_vector": e.tolist(),
        "min_abs_sin_q4": float(np.abs(np.sin(q4)).min()), "crossings": ball.crossings(q4),
        "lambda": lam.tolist(), "lambda_norm": float(np.linalg.norm(lam)),
    }))


if __name__ == "__main__":
    main()
