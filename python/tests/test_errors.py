"""Bad input raises ValueError with the CLI's own message for the same flag: each case is given
to endoplan.plan (or sweep) and to the CLI, and the CLI's error must contain the Python
message (for a word that does not parse, the core's part after "invalid value 'X' for NAME: ",
which clap wraps in its own words)."""

import math

import pytest

import endoplan

PLAN_CASES = [
    (dict(gamma=0.0), ["--gamma", "0"]),
    (dict(gamma=math.nan), ["--gamma", "NaN"]),
    (dict(tol=-1.0), ["--tol", "-1"]),
    (dict(horizon=-1.0), ["--horizon", "-1"]),
    (dict(steps=1), ["--steps", "1"]),
    (dict(harmonics=-1), ["--harmonics", "-1"]),
    (dict(harmonics=21), ["--harmonics", "21"]),
    (dict(max_iter=200000), ["--max-iter", "200000"]),
    (dict(target=[1.0, 1.0]), ["--target", "1,1"]),
    (dict(q0=[0, 0, math.inf, 0, 0]), ["--q0", "0,0,inf,0,0"]),
    (dict(lambda0=[1.0] * 13), ["--lambda0", ",".join(["1"] * 13)]),
    (dict(runs=("newton",)), ["--algorithm", "newton"]),
    (dict(runs="pinv,pinv"), ["--algorithm", "pinv,pinv"]),
    (dict(runs=()), ["--algorithm", ""]),
    (dict(runs=("pinv", "pinv+guard"), pole_guard=True), ["--algorithm", "pinv,pinv+guard", "--pole-guard", "on"]),
    (dict(damping="strong"), ["--damping", "strong"]),
    (dict(damping=-0.1), ["--damping", "-0.1"]),
    (dict(damping="adaptive:2:1e-3"), ["--damping", "adaptive:2:1e-3"]),
    (dict(pole_kappa=0.0), ["--pole-kappa", "0"]),
    (dict(system="nope"), ["--system", "nope"]),
    (dict(pinv="foo"), ["--pinv", "foo"]),
    (dict(dc="bar"), ["--dc", "bar"]),
    (dict(system="arm3", target=[1, 2, 3]), ["--system", "arm3", "--target", "1,2,3"]),
    (dict(theta_step="adaptive:0"), ["--theta-step", "adaptive:0"]),
    (dict(theta_step="newton"), ["--theta-step", "newton"]),
    (dict(theta_step="adaptive-rk4:1e-3"), ["--theta-step", "adaptive-rk4:1e-3"]),
]

SWEEP_CASES = [
    (dict(grid="1:2:3"), ["--grid", "1:2:3"]),
    (dict(grid="0:1:3,0:1:1001"), ["--grid", "0:1:3,0:1:1001"]),
    (dict(box="0:1,0:1"), ["--box", "0:1,0:1"]),
    (dict(random=0), ["--random", "0"]),
    (dict(threads=0), ["--threads", "0"]),
    (dict(horizons=[5000.0]), ["--horizons", "5000"]),
    (dict(random=3, box="0:2"), ["--random", "3", "--box", "0:2"]),
    (dict(gamma=2.0, threads=0), ["--gamma", "2", "--threads", "0"]),
    (dict(theta_step="adaptive:2"), ["--theta-step", "adaptive:2"]),
]


def core_part(message):
    """The part of a Python message that the CLI prints word for word."""
    if message.startswith("invalid value "):
        return message.split(": ", 1)[1]
    return message


def check(call, kwargs, cli, flags):
    with pytest.raises(ValueError) as raised:
        call(**kwargs)
    message = str(raised.value)
    assert "\n" not in message
    proc = cli.run(*flags, check=False)
    assert proc.returncode == 2, proc.stderr
    assert core_part(message) in proc.stderr, f"python: {message}\ncli: {proc.stderr}"
    return message


@pytest.mark.parametrize("kwargs,flags", PLAN_CASES, ids=[" ".join(f) for _, f in PLAN_CASES])
def test_plan_refuses_what_the_cli_refuses_with_its_message(cli, kwargs, flags):
    message = check(endoplan.plan, kwargs, cli, ["--json", "--no-record", *flags])
    if message.startswith("invalid value "):
        assert message.split(": ", 1)[0].split(" for ")[1] in kwargs, "names the Python parameter"


@pytest.mark.parametrize("kwargs,flags", SWEEP_CASES, ids=[" ".join(f) for _, f in SWEEP_CASES])
def test_sweep_refuses_what_the_cli_refuses_with_its_message(cli, kwargs, flags):
    check(endoplan.sweep, kwargs, cli, ["sweep", "--quiet", *flags])


def test_wrong_types_raise_type_error():
    for kwargs in (dict(steps=1.5), dict(pole_guard="on"), dict(gamma="0.1"), dict(runs=[1, 2])):
        with pytest.raises(TypeError):
            endoplan.plan(**kwargs)


def test_trajectory_samples_out_of_range():
    run = endoplan.plan(runs="pinv", steps=50, max_iter=1)[0]
    with pytest.raises(ValueError, match=r"samples 0 is out of range: expected an integer in \[1, "):
        run.trajectory(samples=0)
