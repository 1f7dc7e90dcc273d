"""The paper's rolling-ball problem exactly as endoplan poses it, for the CasADi peers beside this file.

What it holds, each piece written after the endoplan source it mirrors:

- the problem (`crates/endoplan-core/src/systems/ball/mod.rs`, `info()`): q = (x, y, φ, θ, ψ),
  q0 = (0, 0, 0, π/4, 0), output k(q) = (q1, q2, q5), target y_d = (1, 1, −π/4), T = 2, h = 2
  harmonics, λ0 = (1, 0, …, 0) of the basis' length, γ = 0.02, tol 1e-4;
- the kinematics q' = G(q)u with the ball's G (`g_trig`, R = 0.1):
      G = [[R s4 s5, R c5], [−R s4 c5, R s5], [1, 0], [0, 1], [−c4, 0]],  s_i = sin q_i, c_i = cos q_i;
  the mass and inertia enter only F(q), which the Euclidean pseudoinverse and IPOPT never use;
- the basis (`crates/endoplan-core/src/method/basis.rs`): per control
  φ(t) = (1, sin ωt, cos ωt, sin 2ωt, cos 2ωt), ω = 2π/T, sin/cos of kωt by the same angle-addition
  recurrence from sin ωt and cos ωt, λ stacking u1's five coefficients, then u2's;
- the grid (`crates/endoplan-core/src/method/integration/mod.rs`, `Integrator::new`/`forward`):
  N classic RK4 steps of length T/N, nodes t_j = j·(T/N), midpoints (j + 0.5)·(T/N), φ tabulated
  there once (as endoplan caches it), stages k1 = G(q)u(t_j), k2 = G(q + h/2·k1)u(t_j + h/2),
  k3 = G(q + h/2·k2)u(t_j + h/2), k4 = G(q + h·k3)u(t_{j+1}), q ← q + h/6·(k1 + 2k2 + 2k3 + k4).

The CasADi graph rolls that step with `mapaccum`; `path_numpy` is an independent plain-NumPy RK4 of
the same scheme for the tests (`test_peers.py`), sharing only the tabulated basis with the graph.
"""
import atexit
import contextlib
import math
import os
import shutil
import tempfile

import numpy as np

RADIUS = 0.1
Q0 = (0.0, 0.0, 0.0, math.pi / 4, 0.0)
TARGET = (1.0, 1.0, -math.pi / 4)
HORIZON = 2.0
HARMONICS = 2
CONTROLS = 2
GAMMA = 0.02
TOL = 1e-4
OUTPUT = (0, 1, 4)  # k(q) = (q1, q2, q5)
STATES = 5


def per_control(harmonics=HARMONICS):
    """2h + 1 basis functions per control."""
    return 2 * harmonics + 1


def parameters(harmonics=HARMONICS):
    """s = m(2h + 1)."""
    return CONTROLS * per_control(harmonics)


def lambda0(harmonics=HARMONICS):
    """The paper's initial guess read as (1, 0, …, 0) of the basis' length: u1 ≡ 1, u2 ≡ 0."""
    lam = np.zeros(parameters(harmonics))
    lam[0] = 1.0
    return lam


def phi(t, horizon=HORIZON, harmonics=HARMONICS):
    """φ(t) = (1, sin ωt, cos ωt, …, sin hωt, cos hωt) by basis.rs's recurrence (`phi_into`)."""
    omega = 2.0 * math.pi / horizon
    a = omega * t
    s1, c1 = math.sin(a), math.cos(a)
    out = [1.0]
    s, c = s1, c1
    for _ in range(harmonics):
        out += [s, c]
        s, c = s * c1 + c * s1, c * c1 - s * s1
    return out


def basis_table(steps, horizon=HORIZON, harmonics=HARMONICS):
    """(3p × N) array: column j stacks φ(t_j), φ(t_j + h/2) and φ(t_{j+1}), on endoplan's grid."""
    dt = horizon / steps
    nodes = [phi(j * dt, horizon, harmonics) for j in range(steps + 1)]
    mids = [phi((j + 0.5) * dt, horizon, harmonics) for j in range(steps)]
    return np.array([nodes[j] + mids[j] + nodes[j + 1] for j in range(steps)]).T


def crossings(q4_nodes):
    """Strict sign changes of sin q4 between consecutive nodes, plus stretches resting on a pole
    (the node form of endoplan's `find_crossings`, without its refinement between nodes)."""
    m = np.sin(np.asarray(q4_nodes, float))
    count = int(m[0] == 0.0)
    for a, b in zip(m[:-1], m[1:]):
        count += int((a < 0.0 < b) or (b < 0.0 < a) or (b == 0.0 and a != 0.0))
    return count


# ---------------------------------------------------------------------------------------------
# The CasADi graph.


def _g_sx(ca, q):
    s4, c4, s5, c5 = ca.sin(q[3]), ca.cos(q[3]), ca.sin(q[4]), ca.cos(q[4])
    r = RADIUS
    return ca.vertcat(
        ca.horzcat(r * s4 * s5, r * c5),
        ca.horzcat(-r * s4 * c5, r * s5),
        ca.horzcat(1, 0),
        ca.horzcat(0, 1),
        ca.horzcat(-c4, 0),
    )


def rk4_step_function(steps, horizon=HORIZON, harmonics=HARMONICS):
    """The SX function (q, [φ(t_j); φ(t_j + h/2); φ(t_{j+1})], λ) ↦ q after one RK4 step."""
    import casadi as ca

    p = per_control(harmonics)
    dt = horizon / steps
    q = ca.SX.sym("q", STATES)
    phis = ca.SX.sym("phi", 3 * p)
    lam = ca.SX.sym("lam", CONTROLS * p)

    def u(k):  # u = P(t) λ at the k-th tabulated time of the step
        f = phis[k * p:(k + 1) * p]
        return ca.vertcat(*[ca.dot(lam[i * p:(i + 1) * p], f) for i in range(CONTROLS)])

    u0, um, u1 = u(0), u(1), u(2)
    k1 = ca.mtimes(_g_sx(ca, q), u0)
    k2 = ca.mtimes(_g_sx(ca, q + (0.5 * dt) * k1), um)
    k3 = ca.mtimes(_g_sx(ca, q + (0.5 * dt) * k2), um)
    k4 = ca.mtimes(_g_sx(ca, q + dt * k3), u1)
    q_next = q + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return ca.Function("rk4_step", [q, phis, lam], [q_next])


def path_mx(lam, steps, q0=Q0, horizon=HORIZON, harmonics=HARMONICS):
    """The MX states q(t_1) … q(t_N) (5 × N) of the RK4 path of the MX parameter vector `lam`."""
    import casadi as ca

    step = rk4_step_function(steps, horizon, harmonics)
    roll = step.mapaccum("rk4_path", steps)
    table = ca.DM(basis_table(steps, horizon, harmonics))
    return roll(ca.DM(list(q0)), table, ca.repmat(lam, 1, steps))


def jit_options():
    """CasADi's JIT: the generated C compiled by the system compiler at -O3, in the scratch directory
    of `scratch_dir`, which removes the files (CasADi's own clean-up would run at exit, after it)."""
    return {
        "jit": True, "compiler": "shell", "jit_cleanup": False,
        "jit_options": {"flags": ["-O3"], "verbose": False, "cleanup": False},
    }


@contextlib.contextmanager
def scratch_dir():
    """Runs the block in a temporary directory, removed at the process's exit: CasADi's JIT writes
    its C and object files into the current directory while it compiles."""
    here = os.getcwd()
    tmp = tempfile.mkdtemp(prefix="endoplan-casadi-")
    atexit.register(shutil.rmtree, tmp, True)
    os.chdir(tmp)
    try:
        yield
    finally:
        os.chdir(here)


# ---------------------------------------------------------------------------------------------
# An independent reference in plain NumPy (for the tests).


def _g_np(q):
    s4, c4, s5, c5 = math.sin(q[3]), math.cos(q[3]), math.sin(q[4]), math.cos(q[4])
    r = RADIUS
    return np.array([[r * s4 * s5, r * c5], [-r * s4 * c5, r * s5], [1.0, 0.0], [0.0, 1.0], [-c4, 0.0]])


def path_numpy(lam, steps, q0=Q0, horizon=HORIZON, harmonics=HARMONICS):
    """q(t_0) … q(t_N) ((N + 1) × 5) by a plain loop of the same RK4 scheme."""
    p = per_control(harmonics)
    lam = np.asarray(lam, float).reshape(CONTROLS, p)
    dt = horizon / steps
    q = np.array(q0, float)
    out = [q.copy()]
    u_next = lam @ np.array(phi(0.0, horizon, harmonics))
    for j in range(steps):
        u0 = u_next
        um = lam @ np.array(phi((j + 0.5) * dt, horizon, harmonics))
        u_next = lam @ np.array(phi((j + 1) * dt, horizon, harmonics))
        k1 = _g_np(q) @ u0
        k2 = _g_np(q + 0.5 * dt * k1) @ um
        k3 = _g_np(q + 0.5 * dt * k2) @ um
        k4 = _g_np(q + dt * k3) @ u_next
        q = q + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out.append(q.copy())
    return np.array(out)


def endpoint_numpy(lam, steps, **kw):
    """K(λ) = k(q(T)) by the NumPy reference."""
    return path_numpy(lam, steps, **kw)[-1, list(OUTPUT)]
