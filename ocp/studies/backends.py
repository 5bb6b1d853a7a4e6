"""Where a sweep's tasks run: this process on all its cores, or a Dask cluster.

Both backends are context managers with the same small interface:
``imap(fn, items, setup=None)`` yields ``(item, fn(item))`` as tasks finish, and
``threads`` is the number of threads one task should use.

* :class:`LocalBackend` runs the tasks one after the other in this process, each on every
  core (``simulate_batch``'s threads: ctypes releases the GIL).
* :class:`DaskBackend` submits them to Dask distributed: an in-process ``LocalCluster``
  of ``workers`` single-threaded worker processes by default (logs silenced, its scratch
  space in a temporary folder removed on close, glibc's malloc left to its defaults), or
  the scheduler at an address, or a given ``Client``. Each task runs on one thread.
  A terminal's Ctrl-C, which reaches the whole process group, is the client's alone: the
  local cluster starts and closes with SIGINT held (:func:`_interrupt_held`), so its
  worker processes are born with it blocked and the client raises it once the cluster is
  whole (the client then cancels the tasks and closes the cluster).
  ``setup = (prepare, key)`` runs ``prepare(key(item))`` once per distinct key as a task
  of its own, and the items of that key wait for it: the sweep compiles each
  configuration's loop once (into the disk cache the workers of a machine share) before
  its tasks load it, once per worker process. A worker lost while tasks run is replaced
  and its tasks run again elsewhere (Dask's scheduler); tasks are pure, so the results
  are the same.
"""
from __future__ import annotations

import contextlib
import logging
import os
import shutil
import signal
import tempfile
import threading
import warnings
from multiprocessing import resource_tracker

from ocp.codegen.kernel import available_cpus

__all__ = ["LocalBackend", "DaskBackend", "open_backend", "BACKENDS"]

BACKENDS = ("local", "dask")
#: seconds to wait for a scheduler given by address
CONNECT_TIMEOUT = 10.0
_TRIM = "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_"
#: what each local worker process runs first (:mod:`ocp.studies._dask_worker`)
_WORKER_SETUP = "ocp.studies._dask_worker"


class LocalBackend:
    """Tasks in this process, one at a time, each on ``workers`` threads (default: every
    CPU this process may use)."""

    name = "local"

    def __init__(self, workers: int | None = None):
        self.threads = int(workers) if workers is not None else available_cpus()
        if self.threads < 1:
            raise ValueError(f"workers must be a positive integer, got {workers!r}")

    def imap(self, fn, items, setup=None):
        """``(item, fn(item))`` for each item, in order (``setup`` is not needed here: a
        task compiles what it lacks, once per process)."""
        for item in items:
            yield item, fn(item)

    def close(self) -> None:
        """Nothing to release."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


@contextlib.contextmanager
def _interrupt_held():
    """Hold Ctrl-C (SIGINT) in the block and raise it after, in the main thread.

    A terminal's Ctrl-C reaches the whole process group. Interrupted while it starts, a
    local cluster's worker processes die importing the sweep's modules, each with a
    traceback, and the client's half-built ``LocalCluster`` is left to Dask's exit hook,
    which fails on it with another. With SIGINT blocked in this thread, the threads Dask
    starts here inherit the mask, and the worker processes they spawn keep it for life
    (the client stops the sweep) — if multiprocessing's resource tracker runs already:
    starting it unblocks SIGINT in the thread that does. A Ctrl-C that arrives meanwhile
    is kept and raised once the block is done.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pressed = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: pressed.append(signum))
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a pending Ctrl-C lands in pressed
        signal.signal(signal.SIGINT, previous)
    if pressed:
        signal.raise_signal(signal.SIGINT)  # as if it came now: KeyboardInterrupt by default


def _after(fn, item, _ready):
    """``fn(item)`` once ``_ready`` (a setup task's result) exists."""
    return fn(item)


class DaskBackend:
    """Tasks on Dask distributed.

    Parameters
    ----------
    workers : int, optional
        Worker processes of the in-process ``LocalCluster`` (one thread each; default:
        every CPU this process may use).
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:8786``) instead of a local cluster.
    client : distributed.Client, optional
        A client to use as it is (not closed here).

    Raises
    ------
    ValueError
        ``workers`` with a scheduler or a client, a scheduler that cannot be reached, or
        Dask distributed not installed (the ``dask`` extra).
    """

    name = "dask"
    threads = 1

    def __init__(self, workers: int | None = None, scheduler: str | None = None,
                 client=None):
        try:
            import dask
            from distributed import Client, LocalCluster
        except ImportError:
            raise ValueError("the dask backend needs Dask distributed: pip install "
                             "'semiactive[dask]' (or dask[distributed])") from None

        if workers is not None and (scheduler or client):
            raise ValueError("--workers sizes the local cluster; a scheduler's cluster has "
                             "its own workers")
        self.cluster, self._scratch, self._own = None, None, client is None
        self._level = None  # the "distributed" logger's level while hushed (_hush)
        if client is not None:
            self.client = client
        elif scheduler:
            try:
                self.client = Client(scheduler, timeout=CONNECT_TIMEOUT)
            except (OSError, TimeoutError) as exc:
                raise ValueError(f"cannot reach the Dask scheduler at {scheduler}: "
                                 f"{exc}") from None
        else:
            n = int(workers) if workers is not None else available_cpus()
            if n < 1:
                raise ValueError(f"workers must be a positive integer, got {workers!r}")
            self._scratch = tempfile.mkdtemp(prefix="semiactive-dask-")
            self._environ = dict(os.environ)  # the nannies set theirs in ours to spawn
            try:
                # glibc's trim threshold fixed (Dask's default) makes every large numpy
                # temporary a fresh mmap: a task of 256 runs took 35 % longer; the
                # scheduler's HTTP routes on a free local port (8787 may be taken); logs
                # silenced (a task's failure reaches the client as its exception; an
                # interrupted sweep's shutdown makes workers log transfers cut short)
                resource_tracker.ensure_running()  # here, not in Dask's thread: _interrupt_held
                with _interrupt_held(), dask.config.set({_TRIM: None}):
                    self.cluster = LocalCluster(
                        n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                        local_directory=self._scratch, dashboard_address=":0",
                        scheduler_kwargs={"dashboard": False}, silence_logs=logging.CRITICAL,
                        preload=[_WORKER_SETUP])
                    self.client = Client(self.cluster)
            except BaseException:
                self.close()
                raise

    def imap(self, fn, items, setup=None):
        """``(item, fn(item))`` as the tasks finish; closing the generator early (an
        error, an interrupt) cancels the tasks still queued or running."""
        from distributed import as_completed

        ready, futures = {}, {}
        try:
            for item in items:
                dep = None
                if setup is not None:
                    prepare, key_of = setup
                    key = key_of(item)
                    if key not in ready:
                        ready[key] = self.client.submit(prepare, key, pure=False)
                    dep = ready[key]
                futures[self.client.submit(_after, fn, item, dep, pure=False)] = item
            for future in as_completed(list(futures)):
                item = futures.pop(future)
                yield item, future.result()
                future.release()
        finally:
            pending = list(futures) + list(ready.values())
            if pending:
                self._hush()
                self.client.cancel(pending)

    def _hush(self) -> None:
        """Silence Dask's logs until :meth:`close` ends: its scheduler logs at CRITICAL,
        with a traceback, a message to a client that is closing (an interrupted sweep's
        cancelled tasks, a setup task finishing as the cluster closes)."""
        if self._level is None:
            quiet = logging.getLogger("distributed")
            self._level = quiet.level
            quiet.setLevel(logging.CRITICAL + 1)

    def close(self) -> None:
        """Close the client and the local cluster this backend started (a Ctrl-C meanwhile
        is raised once they are closed); remove its scratch folder."""
        self._hush()  # the cluster's closing chatter (the silence of its logs ends)
        try:
            with _interrupt_held(), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                if self._own and getattr(self, "client", None) is not None:
                    self.client.close()
                if self.cluster is not None:
                    self.cluster.close()
        finally:
            logging.getLogger("distributed").setLevel(self._level)
            self._level = None
        if self._scratch is not None:
            shutil.rmtree(self._scratch, ignore_errors=True)
            os.environ.clear()
            os.environ.update(self._environ)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def open_backend(backend="local", *, workers: int | None = None,
                 scheduler: str | None = None):
    """A context manager giving a backend: a new one by name (``"local"`` or ``"dask"``),
    closed on exit, or ``backend`` itself if it is one already (left open; then
    ``workers`` and ``scheduler`` must be None)."""
    if not isinstance(backend, str):
        if workers is not None or scheduler is not None:
            raise ValueError("workers and scheduler size a backend opened here, not a given one")
        return contextlib.nullcontext(backend)
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose from {', '.join(BACKENDS)}")
    if backend == "local":
        if scheduler is not None:
            raise ValueError("a scheduler address applies to the dask backend")
        return LocalBackend(workers)
    return DaskBackend(workers, scheduler)
