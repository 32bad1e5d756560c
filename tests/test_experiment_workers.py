"""The experiments' workers: the label-set experiment's pool (experiments.label_sets.Workers),
started once per run and stopped at once when the run is interrupted, and the validation envs
that a refine_margin worker builds once and keeps for its later jobs."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from experiments.label_sets import Workers

_INTERRUPTED = """
import signal, time
# As in a terminal: a shell's background job (CI's, say) starts with SIGINT ignored, which
# its children inherit, and Python installs no KeyboardInterrupt handler then.
signal.signal(signal.SIGINT, signal.default_int_handler)
from experiments.label_sets import Workers
print("started", flush=True)
with Workers(2) as w:
    w.map(time.sleep, [3.0] * 6)
"""


def test_results_come_in_order_from_one_pool_for_every_table():
    with Workers(2) as w:
        first = w.map(abs, [-3, 1, -2])
        pool = w._pool
        second = w.map(abs, [-5])
        assert w._pool is pool  # the second table reuses the workers
    assert (first, second, w._pool) == ([3, 1, 2], [5], None)


@pytest.mark.skipif(sys.platform == "win32", reason="process groups and SIGINT")
def test_ctrl_c_during_a_table_stops_the_run_instead_of_waiting_for_ever():
    proc = subprocess.Popen(
        [sys.executable, "-c", _INTERRUPTED],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, as a terminal's Ctrl-C reaches
    )
    assert proc.stdout.readline().strip() == "started"
    time.sleep(1.5)  # the workers are asleep in their first jobs
    os.killpg(proc.pid, signal.SIGINT)
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        raise AssertionError("the interrupted run was still waiting for its workers") from None
    assert proc.returncode != 0 and "KeyboardInterrupt" in proc.stderr.read()


def test_a_refine_margin_worker_gives_the_same_records_on_the_envs_it_kept():
    """A job on the validation envs that an earlier job built and played (another agent, other
    episodes' states) gives the records of a job on fresh envs: each episode resets with its
    own seed, so keeping the envs saves their building and changes nothing."""
    pytest.importorskip("mujoco")
    from agents.scorer.train import kept_validation
    from experiments import refine_margin

    rows = refine_margin.PAIRED_ROWS
    cache = kept_validation

    def job(i):  # row i of the paired question, 2 smoke episodes of the edge set
        return (rows, i, "edge", 2, 1, True)

    def outcome(records):
        return [(r.seed, r.success, r.valid, r.margin_m, r.action.tolist()) for r in records]

    try:
        cache.cache_clear()
        fresh = refine_margin._records(job(3))
        cache.cache_clear()
        refine_margin._records(job(0))  # the privileged oracle first, on the true outline
        refine_margin._records(job(1))  # the check alone, on the depth view
        kept = refine_margin._records(job(3))
        assert cache.cache_info().misses == 1 and cache.cache_info().hits == 2
        assert outcome(kept) == outcome(fresh)
    finally:
        cache.cache_clear()  # the envs and their GL contexts go with the test
