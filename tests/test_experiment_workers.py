"""The label-set experiment's worker pool (experiments.label_sets.Workers): started once per
run, and stopped at once when the run is interrupted."""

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
