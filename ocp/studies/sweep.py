"""Run a sweep (:class:`~ocp.studies.sweep_plan.Sweep`) on a backend into one tidy table.

:func:`run_sweep` cuts the sweep into tasks (a configuration × at most ``task_runs`` of its
roads), skips those kept, and verified, from an interrupted run of the same sweep
(:class:`~ocp.studies.sweep_store.PartStore`), runs the rest on the local backend or on
Dask (:mod:`ocp.studies.backends`), keeps each task's frame as soon as it arrives, and
returns the table: one row per run, sorted by the scenario columns. The same sweep gives
the same table bit for bit whatever the backend, the number of workers, the task size,
a worker lost on the way or an interruption resumed.
"""
from __future__ import annotations

import contextlib
from functools import partial

import pandas as pd
from tqdm import tqdm

from ocp.studies.backends import open_backend
from ocp.studies.sweep_plan import Sweep, combine, run_task, warm_configuration
from ocp.studies.sweep_store import PartStore

__all__ = ["run_sweep"]


def _configuration_of(task):
    return task.configuration


def run_sweep(sweep: Sweep, *, backend="local", out=None, workers: int | None = None,
              scheduler: str | None = None, progress: bool = False, on_task=None,
              cache_dir=None) -> pd.DataFrame:
    """Run every configuration of ``sweep`` over every road and tabulate the runs.

    Parameters
    ----------
    sweep : Sweep
        What to run.
    backend : {"local", "dask"} or an open backend
        ``"local"``: this process, every task on all its cores; ``"dask"``: a
        ``LocalCluster`` of ``workers`` processes, or the scheduler at ``scheduler``; an
        open :class:`~ocp.studies.backends.LocalBackend` / ``DaskBackend`` is used as it
        is (and left open).
    out : path, optional
        The table's file (``.parquet`` or ``.csv``). Finished tasks are kept in
        ``<out>.parts/`` as they arrive; the same sweep run again skips those that
        verify (a damaged part is run again, with a
        :class:`~ocp.studies.sweep_store.DamagedPartWarning` naming it); at the end they
        are combined into ``out`` and removed. Without ``out`` nothing is written.
    workers : int, optional
        Threads of the local backend, or worker processes of the local Dask cluster.
    scheduler : str, optional
        A Dask scheduler's address (backend ``"dask"``).
    progress : bool
        A progress bar over the runs (on a terminal).
    on_task : callable, optional
        ``on_task(task, frame)`` after each task's frame is kept (an exception it raises,
        a ``KeyboardInterrupt`` included, stops the sweep; what is kept stays).
    cache_dir : path, optional
        Compiled-code cache (default ``$SEMIACTIVE_CACHE`` or the user cache).

    Returns
    -------
    pandas.DataFrame
        One row per run: the scenario columns (vehicle, damper, controller, each grid
        field, road_class, speed [m/s], seed, duration [s], dt [s]) and every metric (SI),
        sorted by the scenario columns.

    Raises
    ------
    ValueError
        Bad input: an unknown backend, a file that cannot be written, parts of another
        sweep in ``<out>.parts/``, another sweep writing there, everything the runs
        refuse.
    """
    tasks = sweep.tasks()
    store = PartStore(out, sweep.to_dict()) if out is not None else None
    with store if store is not None else contextlib.nullcontext():
        frames = store.open(tasks) if store is not None else {}
        pending = [t for t in tasks if t.index not in frames]
        bar = tqdm(total=sweep.runs, initial=sum(len(f) for f in frames.values()), unit="run",
                   desc="sweep", leave=False, disable=None if progress else True)
        try:
            if pending:
                with open_backend(backend, workers=workers, scheduler=scheduler) as runner:
                    fn = partial(run_task, sweep, threads=runner.threads, cache_dir=cache_dir)
                    warm = partial(warm_configuration, sweep, cache_dir=cache_dir)
                    finished = runner.imap(fn, pending, setup=(warm, _configuration_of))
                    with contextlib.closing(finished):
                        for task, frame in finished:
                            if store is not None:
                                store.write(task, frame)
                            frames[task.index] = frame
                            bar.update(len(frame))
                            if on_task is not None:
                                on_task(task, frame)
        finally:
            bar.close()
        table = combine(sweep, (frames[i] for i in sorted(frames)))
        if store is not None:
            store.finish(table)
    return table
