"""Set up each worker process of the sweep's local Dask cluster (a Dask preload module)."""
import threading


def dask_setup(worker) -> None:
    """Give tqdm a thread lock in the worker. Its default is also a multiprocessing lock:
    in a spawned worker a named semaphore, which the resource tracker watches; a worker
    killed (lost, or stopped mid-task as an interrupted sweep closes its cluster) leaves
    it, and the tracker prints "There appear to be N leaked semaphore objects" when the
    sweep ends. A worker's bars are never shown, and its tasks share no terminal."""
    from tqdm import tqdm

    tqdm.set_lock(threading.RLock())
