"""Set up each worker process of the sweep's local Dask cluster (a Dask preload module)."""
import signal


def dask_setup(worker) -> None:
    """Ignore SIGINT in the worker: a terminal's Ctrl-C reaches the whole process group,
    and it is the client that stops the sweep (its tasks cancelled, the cluster closed);
    a worker interrupted on its own would only die mid-task with a traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
