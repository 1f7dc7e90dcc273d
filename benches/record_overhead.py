#!/usr/bin/env python3
"""The recording's overhead on the default job (issue 25, item 6), side by side in one run.

Runs the same `endoplan` command line without a recording (`--no-record`), recording to a file
(`--save`, `--record-every auto`) and recording every iterate (`--save --record-every 1`), in
turn (A B C A B C ...), and prints per setting the median whole-process wall time and the median
of the per-round ratios to `--no-record` (the ratio of one round's runs, taken together, is what
a drifting machine leaves meaningful), and the same for the CPU time (user + system of the child,
all its threads: on a loaded machine the wall time follows it). Only the standard library; wall
time from `time.perf_counter` around the child process, start-up included.

With `ENDOPLAN_BIN_BEFORE` set to a second binary (e.g. main's, copied aside before a change),
each round runs both binaries' settings interleaved (before A, after A, before B, after B, ...),
and each binary's ratios are taken to its own `--no-record` run of the same round.

    python3 benches/record_overhead.py                       # REPS = 7, the default job
    REPS=11 python3 benches/record_overhead.py -- --algorithm pinv,pinv+guard --theta-step adaptive
    ENDOPLAN_BIN=target/release/endoplan python3 benches/record_overhead.py
    ENDOPLAN_BIN_BEFORE=/tmp/endoplan-main ENDOPLAN_BIN=target/debug/endoplan python3 benches/record_overhead.py

Goals (issue 25): `auto` ≤ 1.2×, `--record-every 1` ≤ 1.5× the `--no-record` time.
"""

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def binary() -> str:
    if os.environ.get("ENDOPLAN_BIN"):
        return os.environ["ENDOPLAN_BIN"]
    subprocess.run(["cargo", "build", "--quiet", "-p", "endoplan"], cwd=ROOT, check=True)
    target = os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target"))
    return str(Path(target) / "debug" / "endoplan")


def timed(cmd: list[str]) -> tuple[float, float]:
    """Wall time and CPU time (user + system, all threads) of one run of `cmd`."""
    start = time.perf_counter()
    child = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - start
    code = os.waitstatus_to_exitcode(status)
    if code != 0:
        sys.exit(f"record_overhead: `{' '.join(cmd)}` exited {code}")
    return wall, usage.ru_utime + usage.ru_stime


def settings(exe: str, extra: list[str], rrd: str) -> dict[str, list[str]]:
    return {
        "--no-record": [exe, *extra, "--no-record"],
        "--save (auto)": [exe, *extra, "--save", rrd],
        "--save --record-every 1": [exe, *extra, "--save", rrd, "--record-every", "1"],
    }


def report(label: str, walls: dict[str, list[float]], cpus: dict[str, list[float]]) -> None:
    base, base_cpu = walls["--no-record"], cpus["--no-record"]
    print(label)
    print(f"{'setting':<26} {'median s':>9} {'min s':>7} {'max s':>7} {'median ratio':>13} {'CPU s':>7} {'CPU ratio':>10}")
    for name, w in walls.items():
        ratio = statistics.median(a / b for a, b in zip(w, base))
        cpu_ratio = statistics.median(a / b for a, b in zip(cpus[name], base_cpu))
        print(
            f"{name:<26} {statistics.median(w):>9.3f} {min(w):>7.3f} {max(w):>7.3f} {ratio:>12.2f}× "
            f"{statistics.median(cpus[name]):>7.3f} {cpu_ratio:>9.2f}×"
        )


def main() -> None:
    reps = int(os.environ.get("REPS", "7"))
    extra = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    binaries = {"after": binary()}
    if os.environ.get("ENDOPLAN_BIN_BEFORE"):
        binaries = {"before": os.environ["ENDOPLAN_BIN_BEFORE"], **binaries}
    with tempfile.TemporaryDirectory() as tmp:
        rrd = str(Path(tmp) / "out.rrd")
        runs = {label: settings(exe, extra, rrd) for label, exe in binaries.items()}
        for cmds in runs.values():
            timed(cmds["--save (auto)"])  # warm-up: page cache, not counted
        walls = {label: {name: [] for name in cmds} for label, cmds in runs.items()}
        cpus = {label: {name: [] for name in cmds} for label, cmds in runs.items()}
        names = list(next(iter(runs.values())))
        for _ in range(reps):
            for name in names:
                for label, cmds in runs.items():
                    wall, cpu = timed(cmds[name])
                    walls[label][name].append(wall)
                    cpus[label][name].append(cpu)
        size = Path(rrd).stat().st_size
    what = " ".join(extra) or "(the default job)"
    print(f"endoplan {what}: {reps} rounds, whole-process wall and CPU times, medians")
    for label, exe in binaries.items():
        report(f"{label}: {exe}" if len(binaries) > 1 else exe, walls[label], cpus[label])
    print(f"(the last --record-every 1 recording: {size} bytes)")


if __name__ == "__main__":
    main()
