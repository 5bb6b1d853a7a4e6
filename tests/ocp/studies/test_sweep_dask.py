"""Sweeps on Dask distributed: the local backend's table bit for bit, from a LocalCluster of
worker processes, after a worker is killed mid-sweep (and no leaked-semaphore warning at
the end), and across an interruption resumed on the other backend."""
import logging
import os
import signal
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

pytest.importorskip("distributed")

from ocp.studies.backends import DaskBackend  # noqa: E402
from ocp.studies.sweep import run_sweep  # noqa: E402
from tests.ocp.studies.test_sweep import interrupt_after, small  # noqa: E402


@pytest.fixture(scope="module")
def reference():
    return run_sweep(small())


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A 2-worker LocalCluster started from an empty working directory (which it must
    leave empty)."""
    cwd, empty = os.getcwd(), tmp_path_factory.mktemp("cwd")
    level = logging.getLogger("distributed").level
    os.chdir(empty)
    try:
        with DaskBackend(workers=2) as backend:
            yield backend
    finally:
        os.chdir(cwd)
    assert list(empty.iterdir()) == []
    assert logging.getLogger("distributed").level == level  # Dask's logs as they were


def test_dask_gives_the_local_table(cluster, reference):
    assert len(cluster.client.scheduler_info()["workers"]) == 2
    pd.testing.assert_frame_equal(run_sweep(small(), backend=cluster), reference,
                                  check_exact=True)
    pd.testing.assert_frame_equal(run_sweep(small(task_runs=5), backend=cluster), reference,
                                  check_exact=True)


def test_interrupted_on_dask_resumes_locally_to_the_same_table(cluster, reference, tmp_path):
    out = tmp_path / "r.parquet"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(small(), backend=cluster, out=out, on_task=interrupt_after(2, []))
    # the scheduler's CRITICAL lines about the cancelled tasks' messages stay unprinted
    assert not logging.getLogger("distributed.scheduler").isEnabledFor(logging.CRITICAL)
    assert len(list((tmp_path / "r.parquet.parts").glob("task-*.parquet"))) == 2
    pd.testing.assert_frame_equal(run_sweep(small(), out=out), reference, check_exact=True)
    # the cancelled tasks left the cluster usable
    pd.testing.assert_frame_equal(run_sweep(small(), backend=cluster), reference,
                                  check_exact=True)


def test_a_worker_killed_mid_sweep_changes_nothing(tmp_path):
    """SIGKILL the process of a worker that is running a task, after the first task is
    in: Dask runs its tasks again on the other worker (and the nanny starts a new one)."""
    sweep = small(seeds=8, duration=2.0, task_runs=2)  # 48 tasks
    undisturbed = run_sweep(sweep)
    killed = []

    with DaskBackend(workers=2) as backend:
        def kill_a_busy_worker(task, frame):
            if killed:
                return
            busy = {a: keys for a, keys in backend.client.processing().items() if keys}
            for nanny in backend.cluster.workers.values():
                if nanny.worker_address in busy:
                    killed.append((nanny.worker_address, len(busy[nanny.worker_address])))
                    os.kill(nanny.process.process.pid, signal.SIGKILL)
                    return
            raise AssertionError("no worker was running a task after the first one finished")

        table = run_sweep(sweep, backend=backend, out=tmp_path / "r.csv",
                          on_task=kill_a_busy_worker)
        assert killed and killed[0][1] >= 1
        assert killed[0][0] not in backend.client.scheduler_info()["workers"]  # it died
    pd.testing.assert_frame_equal(table, undisturbed, check_exact=True)


_KILL_THE_WORKER = """
import os, signal
from ocp.studies.backends import DaskBackend
from ocp.studies.sweep import run_sweep
from tests.ocp.studies.test_sweep import small
with DaskBackend(workers=1) as backend:
    run_sweep(small(seeds=1), backend=backend)
    for pid in backend.client.run(os.getpid).values():
        os.kill(pid, signal.SIGKILL)
"""


def test_a_killed_worker_leaves_no_leaked_semaphore_warning():
    """A worker lost after running tasks: the process ends without multiprocessing's
    resource tracker reporting semaphores left behind (tqdm's lock was one)."""
    proc = subprocess.run([sys.executable, "-c", _KILL_THE_WORKER], cwd=Path(__file__).parents[3],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "leaked semaphore" not in proc.stderr, proc.stderr
