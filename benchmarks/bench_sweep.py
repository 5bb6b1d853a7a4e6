"""Ten thousand runs as one sweep: the local backend against Dask distributed (1 and 2
workers).

Scenario (``--vehicle quarter-car``, the default): continuous skyhook with ``c_sky`` ∈
{1000, 1750, 2500, 3250, 4000} N·s/m × ISO 8608 classes A–E at 20 m/s × seeds 0–399 =
10 000 runs of 10 s at dt = 1 ms (harmonic roads, 2 000 cosines), every run's metrics in
one table (``ocp.studies.run_sweep``), tasks of 256 runs. ``--seeds 40 --vehicle
full-car`` makes it 1 000 full-car runs.

Timed, medians of ``--repeats`` interleaved (so a burst of load from other users of the
machine hits them alike):

* local: ``run_sweep(sweep)`` in this process — the tasks one after the other, each
  ``simulate_batch`` on every core (W threads); also on 1 thread for context;
* Dask: the same sweep on an in-process ``LocalCluster`` of 1 and of 2 single-threaded
  worker processes, already started (its start, once, is reported apart), tasks submitted
  as futures, results gathered as they complete.

Before timing, one untimed run of a one-seed sweep per backend compiles the five loops (the
disk cache) and loads them into the workers. Checks: the three tables are equal bit for bit
(``assert_frame_equal(check_exact=True)``). Goals: local ≤ 15 s on this 2-core machine;
Dask (2 workers) within 1.3× of local; 2 workers faster than 1.

Run: ``python benchmarks/bench_sweep.py [--vehicle quarter-car] [--seeds 400]
[--repeats 3] [--json FILE]`` (about 3 minutes here). Writes nothing except the optional
``--json`` file (the clusters' scratch space is a temporary folder, removed).
"""
from __future__ import annotations

import sys

sys.dont_write_bytecode = True  # write nothing into the checkout (no __pycache__)

import argparse  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402

import pandas as pd  # noqa: E402

from _common import interleaved, log, machine_facts, table, write_json  # noqa: E402
from ocp.codegen.kernel import available_cpus  # noqa: E402
from ocp.studies import DaskBackend, LocalBackend, Sweep, run_sweep  # noqa: E402

C_SKY = (1000.0, 1750.0, 2500.0, 3250.0, 4000.0)
CLASSES = ("A", "B", "C", "D", "E")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vehicle", default="quarter-car")
    ap.add_argument("--seeds", type=int, default=400, help="seeds per class and gain "
                                                            "(default 400: 10 000 runs)")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats (median; default 3)")
    ap.add_argument("--json", metavar="FILE", help="write all results to FILE as JSON")
    args = ap.parse_args(argv)
    wall = time.perf_counter()
    sweep = Sweep(vehicle=args.vehicle, controllers=("skyhook-continuous",),
                  grid={"c_sky": C_SKY}, road_classes=CLASSES, speeds=(20.0,),
                  seeds=args.seeds, duration=10.0, dt=1e-3)
    cpus = available_cpus()
    R = sweep.runs
    log(f"{R} runs in {len(sweep.tasks())} tasks; {cpus} CPUs")
    starts = {}
    backends = {f"local, {cpus} threads": LocalBackend(cpus), "local, 1 thread": LocalBackend(1)}
    try:
        for n in (1, 2):
            t0 = time.perf_counter()
            backends[f"dask, {n} worker(s)"] = DaskBackend(workers=n)
            starts[n] = time.perf_counter() - t0
            log(f"LocalCluster of {n} worker(s) started in {starts[n]:.2f} s")
        warm = replace(sweep, seeds=1)
        for name, backend in backends.items():
            t0 = time.perf_counter()
            run_sweep(warm, backend=backend)
            log(f"warm-up ({warm.runs} runs: compile / load the loops) on {name}: "
                f"{time.perf_counter() - t0:.2f} s")
        tasks = {name: (lambda b=b: run_sweep(sweep, backend=b)) for name, b in backends.items()}
        log(f"timing {len(tasks)} backends x {args.repeats} repeats …")
        res = interleaved(tasks, args.repeats)
    finally:
        for backend in backends.values():
            backend.close()

    tables = {k: v[2] for k, v in res.items()}
    first = next(iter(tables.values()))
    same = {}
    for name, t in tables.items():
        try:
            pd.testing.assert_frame_equal(t, first, check_exact=True)
            same[name] = True
        except AssertionError:
            same[name] = False
    med = {k: v[0] for k, v in res.items()}
    local, d1, d2 = med[f"local, {cpus} threads"], med["dask, 1 worker(s)"], \
        med["dask, 2 worker(s)"]
    facts = machine_facts()
    print(f"\n{R} runs of 10 s (dt 1 ms) on the {args.vehicle}: skyhook-continuous x c_sky "
          f"{len(C_SKY)} values x ISO classes A-E x {args.seeds} seeds at 20 m/s, tasks of "
          f"{sweep.task_runs} runs; medians of {args.repeats}, interleaved")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in facts.items()))
    rows = [(name, f"{m:.2f}", f"{m / R * 1e3:.3f}", f"{m / local:.2f}",
             " ".join(f"{t:.2f}" for t in res[name][1]), same[name]) for name, m in med.items()]
    table(("backend", "median [s]", "per run [ms]", "/ local", "times [s]", "same table"), rows)
    print(f"LocalCluster start (once, not in the times above): 1 worker {starts[1]:.2f} s, "
          f"2 workers {starts[2]:.2f} s")
    print(f"=> local {local:.2f} s (goal <= 15 s: {'met' if local <= 15 else 'NOT met'}); "
          f"dask 2 workers / local = {d2 / local:.2f} (goal <= 1.3: "
          f"{'met' if d2 <= 1.3 * local else 'NOT met'}); dask 1 -> 2 workers: "
          f"{d1 / d2:.2f}x faster; all tables equal: {all(same.values())}")
    total = time.perf_counter() - wall
    print(f"\ntotal wall time {total:.0f} s")
    if args.json:
        write_json(args.json, {"machine": facts, "runs": R, "repeats": args.repeats,
                               "cluster_start_s": starts, "same_table": same,
                               "timings": {k: {"median_s": v[0], "times_s": v[1]}
                                           for k, v in res.items()}, "total_s": total})
    return 0 if all(same.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
