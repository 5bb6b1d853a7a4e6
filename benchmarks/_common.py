"""Helpers shared by the benchmark scripts: progress logging, timing, machine facts."""
from __future__ import annotations

import gc
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from datetime import date

import casadi as ca
import numpy as np
import scipy

from ocp.codegen import find_compiler

__all__ = ["log", "timed", "interleaved", "machine_facts", "add_repeat_arguments",
           "scipy_repeats", "write_json", "table", "record_gap", "metric_gap"]


def log(msg: str) -> None:
    """Progress to stderr (the report goes to stdout)."""
    print(msg, file=sys.stderr, flush=True)


def timed(fn, repeats: int, *, collect: bool = True):
    """Median wall time [s] of ``repeats`` calls of ``fn`` (gc collected before each, or,
    with ``collect=False``, the collector off: see :func:`interleaved`), all the times,
    and the last result."""
    return interleaved({"fn": fn}, repeats, collect=collect)["fn"]


def interleaved(tasks: dict, repeats: int, done: dict | None = None, *,
                collect: bool = True, clock=time.perf_counter) -> dict:
    """Time every task ``repeats`` times, round robin (so a burst of machine load hits
    them alike): ``{key: (median [s], times, last result)}``. ``done`` holds times
    already measured (they count as repeats). ``collect``: a ``gc.collect()`` before each
    call (as :func:`timed`); ``False`` keeps the collector off during the rounds instead
    (as ``timeit``) — for calls of a millisecond or less, which a collection's walk over
    the heap leaves with cold caches (1.5–2× slower here). ``clock``: wall time by
    default; ``time.process_time`` to set a call beside C timed by ``clock()``."""
    times = {k: list((done or {}).get(k, [])) for k in tasks}
    last = {}
    enabled = gc.isenabled()
    if not collect:
        gc.collect()
        gc.disable()
    try:
        for _ in range(repeats):
            for key, fn in tasks.items():
                if len(times[key]) >= repeats:
                    continue
                if collect:
                    gc.collect()
                start = clock()
                last[key] = fn()
                times[key].append(clock() - start)
    finally:
        if enabled:
            gc.enable()
    return {k: (statistics.median(times[k]), times[k], last.get(k)) for k in tasks}


def record_gap(a: np.ndarray, b: np.ndarray) -> float:
    """Worst ``max_k |a − b| / max_k |b|`` over the columns of two records (n, m); a
    column of ``b`` that is all zero is compared absolutely."""
    scale = np.max(np.abs(b), axis=0)
    gap = np.max(np.abs(a - b), axis=0)
    return float(np.max(np.where(scale > 0, gap / np.where(scale > 0, scale, 1.0), gap)))


def metric_gap(a: dict, b: dict) -> float:
    """Worst ``|a − b| / |b|`` over the metrics of ``b`` (dicts by name)."""
    return max(abs(float(a[k]) - float(b[k])) / abs(float(b[k])) if b[k] else
               abs(float(a[k])) for k in b)


def table(head, rows, out=print) -> None:
    """A plain left-aligned text table."""
    rows = [[str(c) for c in r] for r in rows]
    widths = [max(len(str(r[i])) for r in [head, *rows]) for i in range(len(head))]
    out("  ".join(str(c).ljust(w) for c, w in zip(head, widths)).rstrip())
    out("  ".join("-" * w for w in widths))
    for r in rows:
        out("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())


def machine_facts() -> dict:
    """CPU, load, versions and compiler of this run."""
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")),
                       cpu)
    except OSError:
        pass
    cc = find_compiler()
    cc_version = ""
    if cc:
        out = subprocess.run([cc, "--version"], capture_output=True, text=True, check=False)
        cc_version = out.stdout.splitlines()[0] if out.stdout else ""
    return {
        "date": date.today().isoformat(),
        "cpu": cpu,
        "cpu_count": os.cpu_count(),
        "cpus_usable": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "load_average": [round(v, 2) for v in os.getloadavg()] if hasattr(os, "getloadavg")
        else None,
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "casadi": ca.__version__,
        "compiler": f"{cc} ({cc_version})" if cc else "none (VM fallback)",
    }


def add_repeat_arguments(ap, what: str) -> None:
    """The ``--repeats``, ``--scipy-repeats`` and ``--json`` options of the scipy benchmarks."""
    ap.add_argument("--repeats", type=int, default=5,
                    help=f"timed repeats of {what} (median reported; default 5)")
    ap.add_argument("--scipy-repeats", type=int, default=None,
                    help="timed runs of each matched scipy configuration (default "
                         "min(repeats, 3); the sweep run is the first)")
    ap.add_argument("--json", metavar="FILE", help="write all results to FILE as JSON")


def scipy_repeats(ap, args) -> int:
    """Validated repeat counts; returns the scipy one."""
    if args.repeats < 1:
        ap.error("--repeats must be >= 1")
    n = args.scipy_repeats or min(args.repeats, 3)
    if n < 1:
        ap.error("--scipy-repeats must be >= 1")
    return n


def write_json(path, data) -> None:
    """Write a benchmark's numbers to ``path`` (numpy scalars as floats) and say so."""
    with open(path, "w") as fh:
        json.dump(data, fh, indent=2, default=float)
    log(f"wrote {path}")
