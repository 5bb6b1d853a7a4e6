"""A thousand runs: ``simulate_batch`` vs numba ``prange``, road generation and metrics
included.

Scenario: the thesis quarter car (``QuarterCar()``, default actuator), 1 000 runs of 10 s
at dt = 1 ms on ISO 8608 class C roads at 20 m/s, seeds 0–999 (harmonic, 2 000
cosines), each run's metrics kept (no time series), for the three controllers of
``bench_controlled_loop.py`` (continuous skyhook c_sky 2500, clipped ``OutputLQR``, the
fuzzy smooth surface).

Ours: ``simulate_batch(roads, car, controller, duration=10, workers=W)`` end to end — the
roads sampled a chunk at a time by the batched chirp-z transform
(``models.roads.sample_roads``), the generated C loop run on W threads (ctypes releases
the GIL) with the metrics accumulated inside it; its ``info`` splits road sampling and
runs.

The peer, like for like: the SAME road samples from ``sample_roads(chunk, dt, n, W)``
(timed apart: the road generation both pay), then a numba ``@njit(parallel=True)``
``prange`` over the chunk's runs of the written-out quarter-car loop with the metrics as
running sums (``benchmarks/_loops.py``: the peer of ``bench_controlled_loop.py`` (b)),
on ``numba.set_num_threads(W)``, in chunks of ``simulate_batch``'s 256 runs as ours (the
roads of all 1 000 at once are 80 MB); the start states ``x0 = e·w_0`` and the metrics'
finish are included in its runs. For context, what the usual FFT recipe costs for the
roads: ``irfft`` of random-phase amplitudes on the 10 s record's own DFT grid (same PSD,
but a different, 10 s-periodic road with ~570 harmonics in the band: not the same
samples).

Checks: ours equals one-at-a-time ``simulate`` bit for bit (``--spot`` runs: every metric,
and the final state against ``run_loop`` of the loop ``simulate`` uses); numba's metrics
vs ours, the worst ``|a − b| / |b|`` over all runs and metrics.

W = 2 (all cores here) is the comparison; W = 1 for context. Medians of ``--repeats``,
interleaved, of the wall time and of the process's CPU time (all threads: on a machine
shared with other jobs the steadier figure; CPU / W is the wall time W idle cores would
take). Run: ``python benchmarks/bench_batch.py [--runs 1000] [--repeats 5]
[--controllers skyhook lqr fuzzy] [--json FILE]`` (about 1 minute). Writes nothing except
the optional ``--json`` file.
"""
from __future__ import annotations

import sys

sys.dont_write_bytecode = True  # write nothing into the checkout (no __pycache__)

import argparse  # noqa: E402
import time  # noqa: E402

import numba  # noqa: E402
import numpy as np  # noqa: E402
import scipy.fft as sfft  # noqa: E402

from _common import interleaved, log, machine_facts, metric_gap, table, write_json  # noqa: E402
from _loops import (FUZZY, LQR, SKYHOOK, LoopModel, finish_metrics, law_params,  # noqa: E402
                    numba_batch_metrics)
from controllers import OutputLQR, Skyhook  # noqa: E402
from controllers.fuzzy import FuzzyController  # noqa: E402
from models.roads import ISO8608Road, sample_roads  # noqa: E402
from models.roads.iso8608 import displacement_psd  # noqa: E402
from models.vehicles import QuarterCar  # noqa: E402
from ocp import simulate, simulate_batch  # noqa: E402
from ocp.integrators import get_integrator  # noqa: E402
from ocp.sim.batch import DEFAULT_CHUNK as CHUNK  # noqa: E402
from ocp.sim.engine import compiled_loop, run_loop  # noqa: E402

DURATION, DT = 10.0, 1e-3
CONTROLLERS = {"skyhook": ("skyhook (continuous, c_sky 2500)",
                           lambda: Skyhook("continuous", c_sky=2500.0), SKYHOOK),
               "lqr": ("clipped LQR (OutputLQR)", OutputLQR, LQR),
               "fuzzy": ("fuzzy (smooth surface)", FuzzyController, FUZZY)}


def fft_roads(roads, dt: float, n: int, workers: int) -> np.ndarray:
    """The FFT recipe (context only): ``Σ_k A_k cos(2π f_k t + φ_k)`` on the record's DFT
    grid ``f_k = k / ((n + 1) dt)`` within the ISO band, ``A_k = √(2 G_d(f_k/V) Δn)``,
    ``φ_k`` uniform from each road's seed, by one batched ``irfft``: (B, n + 1)."""
    m = n + 1
    r0 = roads[0]
    f = np.arange(m // 2 + 1) / (m * dt)
    band = (f / r0.speed >= r0.n_min) & (f / r0.speed <= r0.n_max)
    dn = 1.0 / (m * dt * r0.speed)
    amp = np.zeros(f.size)
    amp[band] = np.sqrt(2.0 * displacement_psd(f[band] / r0.speed, r0.gd0) * dn)
    spec = np.empty((len(roads), f.size), dtype=complex)
    for b, road in enumerate(roads):
        phase = np.random.default_rng(road.seed).uniform(0.0, 2.0 * np.pi, f.size)
        spec[b] = 0.5 * m * amp * np.exp(1j * phase)
    return sfft.irfft(spec, n=m, axis=1, workers=workers)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=1000, help="runs (road seeds 0 … runs-1)")
    ap.add_argument("--repeats", type=int, default=5, help="timed repeats (default 5)")
    ap.add_argument("--controllers", nargs="+", default=list(CONTROLLERS),
                    choices=list(CONTROLLERS))
    ap.add_argument("--spot", type=int, nargs="+", default=[0, 1, 500, 998, 999],
                    help="runs checked bit for bit against simulate()")
    ap.add_argument("--json", metavar="FILE", help="write every number to FILE as JSON")
    args = ap.parse_args(argv)
    if args.runs < 1 or args.repeats < 1:
        ap.error("--runs and --repeats must be >= 1")
    spot = sorted({b for b in args.spot if 0 <= b < args.runs})
    wall = time.perf_counter()
    car = QuarterCar()
    acts = car.default_actuators()
    n = int(round(DURATION / DT))
    model = LoopModel(car, acts[0], DT)
    e = np.asarray(car.road_equilibrium, dtype=float)
    roads = [ISO8608Road("C", speed=20.0, seed=s) for s in range(args.runs)]
    workers = (2, 1)

    log("numba: compiling the prange batch (first call) …")
    t0 = time.perf_counter()
    W2 = sample_roads(roads[:2], DT, n)
    numba_batch_metrics(model, SKYHOOK, np.array([1.0]), np.outer(W2[:, 0], e), W2)
    jit = time.perf_counter() - t0

    def numba_runs(kind, params, W):
        MS, _ = numba_batch_metrics(model, kind, params, np.outer(W[:, 0], e), W)
        return [finish_metrics(m, n, DT) for m in MS]

    report = {}
    for key in args.controllers:
        name, make, kind = CONTROLLERS[key]
        ctrl = make()
        params = law_params(kind, ctrl, car)
        log(f"{name}: warm-up (loop build or cache hit, numba threads) …")
        simulate_batch(roads[:4], car, ctrl, duration=DURATION, dt=DT)
        tasks = {}
        for wk in workers:
            tasks[f"ours simulate_batch, {wk} thread(s)"] = (
                lambda wk=wk: simulate_batch(roads, car, ctrl, duration=DURATION, dt=DT,
                                             workers=wk))

            def peer(wk=wk):
                """Chunk by chunk as ours: the chunk's roads, then its runs."""
                numba.set_num_threads(wk)
                out, road_s, run_s = [], 0.0, 0.0
                try:
                    for i in range(0, len(roads), CHUNK):
                        t0 = time.perf_counter()
                        W = sample_roads(roads[i:i + CHUNK], DT, n, wk)
                        t1 = time.perf_counter()
                        out += numba_runs(kind, params, W)
                        road_s, run_s = road_s + t1 - t0, run_s + time.perf_counter() - t1
                finally:
                    numba.set_num_threads(max(workers))
                return out, road_s, run_s

            tasks[f"peer: sample_roads + numba prange, {wk} thread(s)"] = peer
            tasks[f"context roads: FFT recipe (irfft), {wk} thread(s)"] = (
                lambda wk=wk: fft_roads(roads, DT, n, wk))
        cpu = {k: [] for k in tasks}

        def with_cpu(key, fn):  # the process's CPU time too (all threads)
            def run():
                c0 = time.process_time()
                out = fn()
                cpu[key].append(time.process_time() - c0)
                return out
            return run

        log(f"{name}: timing ({args.repeats} repeats) …")
        res = interleaved({k: with_cpu(k, fn) for k, fn in tasks.items()}, args.repeats)

        batch = res[f"ours simulate_batch, {workers[0]} thread(s)"][2]
        peer = res[f"peer: sample_roads + numba prange, {workers[0]} thread(s)"][2][0]
        worst = max(metric_gap(peer[b], batch.metrics(b)) for b in range(args.runs))
        log(f"{name}: spot checks against simulate() …")
        same, loop = {}, compiled_loop(car, acts, ctrl, get_integrator("zoh"), DT, 1)[0]
        for b in spot:
            r = simulate(roads[b], car, ctrl, duration=DURATION, dt=DT)
            w = roads[b].samples(DT, n)
            final = run_loop(loop, car.equilibrium(w[0]), w).x_final  # simulate's loop
            same[b] = bool(all(r.metrics[k] == batch.metrics(b)[k] for k in batch.names)
                           and np.array_equal(batch.x_final[b], final))
        same_w1 = bool(np.array_equal(
            res[f"ours simulate_batch, {workers[1]} thread(s)"][2].values, batch.values))
        infos = {wk: res[f"ours simulate_batch, {wk} thread(s)"][2].info for wk in workers}
        report[name] = {
            "timings": {k: {"median_s": v[0], "times_s": v[1], "cpu_median_s": float(
                np.median(cpu[k])), "cpu_s": cpu[k]} for k, v in res.items()},
            "info": {wk: {k: v for k, v in i.items() if isinstance(v, (int, float, str))}
                     for wk, i in infos.items()},
            "metrics_gap_numba_vs_ours": worst, "bitwise_vs_simulate": same,
            "one_thread_equals_two": same_w1,
            "peer_split_s": {wk: res[f"peer: sample_roads + numba prange, {wk} thread(s)"][2][1:]
                             for wk in workers},
            "mean_rms_body_acc": float(np.mean(batch.column("rms_body_acc")))}

    # ----------------------------------------------------------------- report
    facts = machine_facts()
    R = args.runs
    print(f"\n{R} runs of {DURATION:g} s (dt {DT * 1e3:g} ms, {n} samples) on ISO 8608 C, 20 m/s, "
          f"seeds 0–{R - 1}: simulate_batch vs numba prange, roads and metrics included; "
          f"medians of {args.repeats}, interleaved; chunks of {CHUNK}; roads/runs split: the "
          f"last repeat")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in facts.items()))
    print(f"numba JIT of the prange batch (excluded): {jit:.2f} s")
    for name, rep in report.items():
        t = {k: v["median_s"] for k, v in rep["timings"].items()}
        c = {k: v["cpu_median_s"] for k, v in rep["timings"].items()}
        rows = []
        for wk in workers:
            ours = t[f"ours simulate_batch, {wk} thread(s)"]
            info = rep["info"][wk]
            key = f"peer: sample_roads + numba prange, {wk} thread(s)"
            tp, (pr, pn) = t[key], rep["peer_split_s"][wk]
            fft = t[f"context roads: FFT recipe (irfft), {wk} thread(s)"]
            c_ours = c[f"ours simulate_batch, {wk} thread(s)"]
            c_peer = c[key]
            rows.append((f"ours simulate_batch, {wk} thread(s)", f"{ours:.3f}",
                         f"{ours / R * 1e3:.3f}", f"{info['road_seconds']:.3f}",
                         f"{info['run_seconds']:.3f}", f"{c_ours:.2f}", f"{ours / tp:.2f}"))
            rows.append((f"numba: sample_roads + prange, {wk} thread(s)", f"{tp:.3f}",
                         f"{tp / R * 1e3:.3f}", f"{pr:.3f}", f"{pn:.3f}", f"{c_peer:.2f}",
                         "1"))
            rows.append((f"  context: FFT-recipe roads, {wk} thread(s)", f"{fft:.3f}",
                         f"{fft / R * 1e3:.3f}", f"{fft:.3f}", "",
                         f"{c[f'context roads: FFT recipe (irfft), {wk} thread(s)']:.2f}", ""))
        print(f"\n{name}: mean RMS body acc {rep['mean_rms_body_acc']:.4f} m/s²")
        table(("method", "total [s]", "per run [ms]", "roads [s]", "runs [s]", "CPU [s]",
               "/ numba"), rows)
        ours2 = t[f"ours simulate_batch, {workers[0]} thread(s)"]
        print(f"ours equals simulate() bit for bit on runs {list(rep['bitwise_vs_simulate'])}: "
              f"{all(rep['bitwise_vs_simulate'].values())}; 1 thread equals 2: "
              f"{rep['one_thread_equals_two']}; numba metrics vs ours (worst over {R} runs): "
              f"{rep['metrics_gap_numba_vs_ours']:.1e}")
        goal = "met" if ours2 <= 1.0 else ("within the 2 s limit" if ours2 <= 2.0 else "NOT met")
        print(f"=> ours {ours2:.2f} s for {R} runs on {workers[0]} threads (goal <= 1 s: {goal})")
    total = time.perf_counter() - wall
    print(f"\ntotal wall time {total:.0f} s")
    if args.json:
        write_json(args.json, {"machine": facts, "runs": R, "repeats": args.repeats,
                               "jit_s": jit, "results": report, "total_s": total})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
