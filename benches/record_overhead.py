#!/usr/bin/env python3
"""The recording's overhead on the default job (issue 25, item 6), side by side in one run.

Runs the same `endoplan` command line without a recording (`--no-record`), recording to a file
(`--save`, `--record-every auto`) and recording every iterate (`--save --record-every 1`), in
turn (A B C A B C ...), and prints per setting the median whole-process wall time and the median
of the per-round ratios to `--no-record` (the ratio of one round's runs, taken together, is what
a drifting machine leaves meaningful). Only the standard library; wall time from
`time.perf_counter` around the child process, start-up included.

    python3 benches/record_overhead.py                       # REPS = 7, the default job
    REPS=11 python3 benches/record_overhead.py -- --algorithm pinv,pinv+guard --theta-step adaptive
    ENDOPLAN_BIN=target/release/endoplan python3 benches/record_overhead.py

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


def timed(cmd: list[str]) -> float:
    start = time.perf_counter()
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"record_overhead: `{' '.join(cmd)}` exited {done.returncode}")
    return wall


def main() -> None:
    reps = int(os.environ.get("REPS", "7"))
    extra = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    exe = binary()
    with tempfile.TemporaryDirectory() as tmp:
        rrd = str(Path(tmp) / "out.rrd")
        settings = {
            "--no-record": [exe, *extra, "--no-record"],
            "--save (auto)": [exe, *extra, "--save", rrd],
            "--save --record-every 1": [exe, *extra, "--save", rrd, "--record-every", "1"],
        }
        timed(settings["--save (auto)"])  # warm-up: page cache, not counted
        walls: dict[str, list[float]] = {name: [] for name in settings}
        for _ in range(reps):
            for name, cmd in settings.items():
                walls[name].append(timed(cmd))
        size = Path(rrd).stat().st_size
    base = walls["--no-record"]
    print(f"endoplan {' '.join(extra) or '(the default job)'}: {reps} rounds, whole-process wall time")
    print(f"{'setting':<26} {'median s':>9} {'min s':>7} {'max s':>7} {'median ratio':>13}")
    for name, w in walls.items():
        ratio = statistics.median(a / b for a, b in zip(w, base))
        print(f"{name:<26} {statistics.median(w):>9.3f} {min(w):>7.3f} {max(w):>7.3f} {ratio:>12.2f}×")
    print(f"(the last --record-every 1 recording: {size} bytes)")


if __name__ == "__main__":
    main()
