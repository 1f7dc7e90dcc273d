"""The GIL is released while the core plans, so Python threads plan in parallel.

Two checks. The first holds on any machine: while one thread plans, another runs Python code
(with the GIL held for the whole plan it could not run at all). The second is the issue's: two
threads plan faster than twice one. That needs two free cores, which a shared machine does not
always give one process (Linux's autogroup shares the CPU between sessions, not threads), so it
is calibrated against a workload that is parallel by construction (hashlib releases the GIL),
measured alternately with it (the best of five pairs each), and skipped when even that does not
run in parallel.
"""

import hashlib
import os
import threading
import time

import pytest

import endoplan

PROBLEM = dict(runs=("dc",), steps=1000)  # the paper's DC run: ~1800 iterations
DATA = bytes(64 << 20)


def plan():
    endoplan.plan(**PROBLEM)


def digest():
    hashlib.sha256(DATA).digest()


def ratio_of_two_to_one(work):
    """Wall time of `work` on two threads at once over that of one call."""
    start = time.perf_counter()
    work()
    one = time.perf_counter() - start
    threads = [threading.Thread(target=work) for _ in range(2)]
    start = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return (time.perf_counter() - start) / one


def test_python_runs_while_another_thread_plans():
    worker = threading.Thread(target=plan)
    cpu = time.thread_time()
    start = time.perf_counter()
    worker.start()
    spins = 0
    while worker.is_alive():
        spins += 1
    wall = time.perf_counter() - start
    main_cpu = time.thread_time() - cpu
    # Holding the GIL, the plan would leave this thread at most a switch interval (5 ms).
    assert main_cpu > 0.1 * wall, f"this thread ran {main_cpu:.3f} s of the plan's {wall:.3f} s ({spins} spins)"


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs two cores")
def test_two_threads_plan_faster_than_twice_one():
    plan()  # warm up
    plans, digests = [], []
    for _ in range(5):
        digests.append(ratio_of_two_to_one(digest))
        plans.append(ratio_of_two_to_one(plan))
    # The best of five: other load only makes a pair slower, so one pair at < 1.75× one plan is
    # proof of parallel planning; with the GIL held every pair would take about 2× one.
    calibration, ratio = min(digests), min(plans)
    # hashlib is short and memory-bound: it passes as parallel on a machine where a longer
    # compute-bound plan still shares a core with other load (seen here at 1.49× against the plans'
    # 1.89×), so only a near-free pair of cores (≤ 1.25×) counts.
    if calibration > 1.25:
        pytest.skip(f"no two free cores now: even hashlib's two threads took {calibration:.2f}× one")
    assert ratio < 1.75, f"two plans took {ratio:.2f}× one (hashlib: {calibration:.2f}×): not in parallel"
