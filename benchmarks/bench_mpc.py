"""Per-step MPC solve time: our OSQP MPC (``controllers.mpc.MPC``) vs do-mpc (IPOPT) on
the same prediction model, cost and road, side by side in one run.

**Scenario.** Thesis quarter car ``QuarterCar()`` with its default semi-active damper
(b = 0 … 4000 N·s/m), ISO 8608 class C at 20 m/s (``ISO8608Road("C", speed=20.0,
seed=0)``), dt = 1 ms, horizons N = 10, 20, 40, road held constant over the horizon
(no preview) in both.

**Ours.** ``simulate(road, car, MPC(MPCSettings(horizon=N)), duration=2.0)`` (2000
steps, stepping mode on the compiled plant), repeated ``--repeats`` times, interleaved
round robin over N. Per-step time is ``controller.solve_times`` (``time.perf_counter``
around ``MPC.step``: linear-term/bound updates, OSQP solves and the velocity refinement;
the condensed QP is built once in ``start`` and not timed). The statistics pool every
step of every repeat; garbage collection stays on, as in any Python loop. Closed-loop
quality: ``result.metrics`` (whole 2 s) and the same RMS over the do-mpc window;
``result.info["fallbacks"]``. For context the per-step *thread CPU time* is also
recorded around ``step`` (``time.thread_time``): steps whose wall time exceeds their CPU
time by far were preempted by the guest OS, not slow (in a VM, time the hypervisor takes
from the vCPU still counts as CPU time, so this does not remove contention from other VMs
or a loaded host). One extra, untimed diagnostic run at N = 20 counts OSQP
solves/iterations per step and OSQP's own C solve time (through a counting proxy around
the private ``MPC._solver``).

**do-mpc.** ``do_mpc.model.Model("discrete")`` with ``x⁺ = Φx + Bd u + L0 w0 + L1 w1``
from ``QuarterCar().linear.discretize(dt)``; ``w0, w1`` are time-varying parameters,
both set to the current road height over the whole horizon (what our non-preview MPC
predicts). Stage cost ``lterm = zᵀWz + w_force u²`` with ``z = Cz x + Dz u + Ez w0`` from
``RideCost().outputs(car)``, ``RideCost().W``; terminal cost ``mterm = x̃ᵀPx̃``,
``x̃ = x − e·w`` with the same discrete-Riccati ``P`` and equilibrium ``e = −A⁻¹L`` our MPC
uses; no Δu penalty (``set_rterm(u=0)``). Dissipative domain as do-mpc users write it, two
nonlinear (bilinear/quadratic) constraints at every stage ``k = 0 … N−1``::

    u·v + b_min·v² ≤ 0          (the force opposes the damper velocity v = Cv x)
    u² − b_max²·v² ≤ 0          (|u| ≤ b_max |v|)

hard by default, soft (slack, penalty 1e4) with ``--soft``. Force scaled to kN
(``mpc.scaling["_u", "u"] = 1e3``). IPOPT with do-mpc's defaults (MUMPS, max_iter
3000, warm start from the previous solution) and ``nlpsol_opts={"ipopt.print_level": 0,
"print_time": 0, "ipopt.sb": "yes"}`` plus ``"record_time": True`` (only so that IPOPT's
own ``t_wall_total`` is in the stats). Closed loop on our compiled plant
(``ocp.sim.assembly.plant_function(car, car.default_actuators(), zoh, dt)``, which also
passes the demand through the actuator), from the same initial state and road samples
as ``simulate`` (the road is sampled on the same 2 s grid: IPOPT's iteration counts on
these degenerate constraints change even with ~1e-16 differences in the road). The tvp
function writes the template's master vector directly (the idiomatic
``tvp["_tvp", :, "w0"] = …`` costs milliseconds per call). Each ``mpc.make_step(x)`` is
timed with ``time.perf_counter``; IPOPT's own ``t_wall_total``, iteration count and
return status are recorded. do-mpc has no
fallback: on a failed solve ``make_step`` returns IPOPT's last iterate (counted as a
failure), and the actuator clips it.

do-mpc is two to three orders of magnitude slower per step, so it runs fewer steps:
``--dompc-steps`` (default 200 = 0.2 s) and at most ``--dompc-budget`` seconds of solves
per N (default 40 s; the table reports how many steps were timed). Its run is a single
closed loop (its spread is dominated by IPOPT iteration counts, not timer noise). The
RMS columns compare both controllers over the same window (the first steps of the run).

**Reference bar (from the issue, not measured here).** acados RTI + HPIPM ≈ 113 µs
median per step for a quarter car at N = 20. Our target at N = 20: median < 50 µs and
p99 < 150 µs; the report prints PASS/MISS against it.

Run: ``python benchmarks/bench_mpc.py [--repeats N] [--dompc-steps S]
[--dompc-budget SEC] [--soft] [--json FILE]`` (defaults 5, 200, 40; about 2 minutes on
2 cores). Needs do-mpc (the ``benchmarks`` extra). Writes nothing except the optional
``--json`` file (the compiled plant goes to the normal semiactive cache). Progress goes
to stderr and the report to stdout.
"""
from __future__ import annotations

import argparse
import sys
import collections
import gc
import os
import time
import warnings

import casadi as ca
import numpy as np
import osqp
from scipy.linalg import solve_discrete_are

from _common import log, machine_facts, write_json
from controllers.mpc import MPC, MPCSettings
from controllers.ride_cost import RideCost
from models.roads import ISO8608Road
from models.vehicles import QuarterCar
from ocp.sim.assembly import plant_function
from ocp.codegen import build
from ocp.integrators import get_integrator
from ocp.sim.simulate import simulate

HORIZONS = (10, 20, 40)
DT = 1e-3
DURATION = 2.0  # s, our runs
ACADOS_RTI_MEDIAN_US = 113.0  # from the issue: acados RTI + HPIPM, quarter car, N = 20
TARGET_N, TARGET_MEDIAN_US, TARGET_P99_US = 20, 50.0, 150.0


def road():
    return ISO8608Road("C", speed=20.0, seed=0)


def stats_us(seconds) -> dict:
    t = np.asarray(seconds, dtype=float) * 1e6
    return {"steps": int(t.size), "median_us": float(np.median(t)),
            "p99_us": float(np.percentile(t, 99)), "max_us": float(t.max())}


def rms(a) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


def solver_facts() -> dict:
    """Machine facts plus the solver versions."""
    return {**machine_facts(), "osqp": getattr(osqp, "__version__", "?"),
            "do_mpc": _import_do_mpc().__version__}


# --------------------------------------------------------------------------- ours


class _TimedMPC(MPC):
    """Our MPC, unchanged, with the thread CPU time of each step recorded beside its own
    perf_counter ``solve_times`` (outside them, so they are not affected)."""

    def start(self, *args, **kwargs):
        super().start(*args, **kwargs)
        self.cpu_times = []

    def step(self, k, x, w):
        c0 = time.thread_time()
        u = super().step(k, x, w)
        self.cpu_times.append(time.thread_time() - c0)
        return u


class _CountingSolver:
    """Proxy around an ``osqp.OSQP`` that counts solves, iterations and OSQP's own time."""

    def __init__(self, solver, log_):
        self._s, self._log = solver, log_

    def update(self, **kw):
        return self._s.update(**kw)

    def warm_start(self, **kw):
        return self._s.warm_start(**kw)

    def solve(self, *a, **kw):
        res = self._s.solve(*a, **kw)
        self._log.append((int(res.info.iter), float(res.info.solve_time)))
        return res


class _CountingMPC(MPC):
    def start(self, *args, **kwargs):
        super().start(*args, **kwargs)
        self.per_step, self._calls = [], []
        if hasattr(self, "_solver"):
            self._solver = _CountingSolver(self._solver, self._calls)

    def step(self, k, x, w):
        self._calls.clear()
        u = super().step(k, x, w)
        self.per_step.append(list(self._calls))
        return u


def run_ours(n: int):
    ctrl = _TimedMPC(MPCSettings(horizon=n))
    gc.collect()
    res = simulate(road(), QuarterCar(), ctrl, duration=DURATION, dt=DT)
    return ctrl, res


def osqp_diagnostic(n: int) -> dict:
    ctrl = _CountingMPC(MPCSettings(horizon=n))
    simulate(road(), QuarterCar(), ctrl, duration=DURATION, dt=DT)
    if not getattr(ctrl, "per_step", None) or not isinstance(ctrl._solver, _CountingSolver):
        return {}
    solves = np.array([len(c) for c in ctrl.per_step])
    iters = np.array([sum(i for i, _ in c) for c in ctrl.per_step])
    osqp_t = np.array([sum(t for _, t in c) for c in ctrl.per_step]) * 1e6
    return {"N": n, "solves_per_step_mean": float(solves.mean()),
            "solves_per_step_max": int(solves.max()),
            "iters_per_step_median": float(np.median(iters)),
            "iters_per_step_max": int(iters.max()),
            "osqp_solve_us_median": float(np.median(osqp_t)),
            "step_us_median_instrumented": float(np.median(ctrl.solve_times) * 1e6)}


# --------------------------------------------------------------------------- do-mpc


def _import_do_mpc():
    with warnings.catch_warnings():  # optional-feature notices (ONNX, opcua, torch)
        warnings.simplefilter("ignore")
        import do_mpc
    return do_mpc


def make_dompc(n: int, car, soft: bool):
    """do-mpc MPC on the same discrete model, cost and dissipative domain as ours."""
    do_mpc = _import_do_mpc()
    cost, lin = RideCost(), car.linear
    phi, bd, l0, l1 = lin.discretize(DT)
    Cz, Dz, Ez = cost.outputs(car)
    W, R = cost.W, cost.R(car.nu)
    Q, S, Rr = Cz.T @ W @ Cz, Cz.T @ W @ Dz, Dz.T @ W @ Dz + R
    P = solve_discrete_are(phi, bd, Q, Rr, s=S)  # the terminal cost our MPC uses
    e = np.linalg.solve(lin.A, -lin.L[:, 0])
    Cv = car.damper_velocity_matrix()
    act = car.default_actuators()[0]

    model = do_mpc.model.Model("discrete")
    x = model.set_variable("_x", "x", (car.nx, 1))
    u = model.set_variable("_u", "u", (1, 1))
    w0 = model.set_variable("_tvp", "w0")
    w1 = model.set_variable("_tvp", "w1")
    model.set_rhs("x", ca.DM(phi) @ x + ca.DM(bd) @ u + ca.DM(l0) * w0 + ca.DM(l1) * w1)
    model.setup()

    mpc = do_mpc.controller.MPC(model)
    mpc.settings.n_horizon = n
    mpc.settings.t_step = DT
    mpc.settings.store_full_solution = False
    # the options of the brief, plus record_time so IPOPT's t_wall_total is reported
    # (with print_time 0 CasADi leaves it out of the stats; it changes nothing else)
    mpc.settings.nlpsol_opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes",
                                "record_time": True}
    z = ca.DM(Cz) @ x + ca.DM(Dz) @ u + ca.DM(Ez) * w0
    xt = x - ca.DM(e) * w0
    mpc.set_objective(lterm=z.T @ ca.DM(W) @ z + cost.w_force * u ** 2,
                      mterm=xt.T @ ca.DM(P) @ xt)
    v = (ca.DM(Cv) @ x)[0]
    kw = {"soft_constraint": True, "penalty_term_cons": 1e4} if soft else {}
    mpc.set_nl_cons("dissipative", u * v + act.b_min * v ** 2, ub=0.0, **kw)
    mpc.set_nl_cons("b_max", u ** 2 - act.b_max ** 2 * v ** 2, ub=0.0, **kw)
    mpc.scaling["_u", "u"] = 1e3
    # no Δu penalty, like ours; set explicitly, because an unset rterm makes
    # MPC.setup() warn and sleep 2 s (do_mpc/controller/_mpc.py:893-895)
    mpc.set_rterm(u=0.0)

    tvp = mpc.get_tvp_template()
    ones = np.ones(tvp.master.shape)
    current = [0.0]

    def tvp_fun(_t):
        # road held over the horizon (no preview): every w0, w1 entry is the current
        # height. Written to the struct's master vector, since the idiomatic
        # tvp["_tvp", :, "w0"] = ... costs ~2.5 ms per call here (casadi struct indexing)
        tvp.master = ca.DM(ones * current[0])
        return tvp

    mpc.set_tvp_fun(tvp_fun)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        # casadi 3.8 FutureWarning on np.any(DM) in do_mpc/controller/_mpc.py:911
        warnings.simplefilter("ignore", FutureWarning)
        mpc.setup()
    return mpc, current, time.perf_counter() - t0


def run_dompc(n: int, steps: int, budget: float, soft: bool, plant, w, x0) -> dict:
    car = QuarterCar()
    mpc, current, setup_s = make_dompc(n, car, soft)
    mpc.x0 = x0
    mpc.set_initial_guess()
    times, ipopt_t, iters, status, acc, tire = [], [], [], [], [], []
    failures = 0
    xk = x0.copy()
    gc.collect()
    spent = 0.0
    for k in range(steps):
        current[0] = w[k]
        t0 = time.perf_counter()
        uk = mpc.make_step(xk.reshape(-1, 1))
        dt_step = time.perf_counter() - t0
        times.append(dt_step)
        st = mpc.solver_stats
        ipopt_t.append(float(st.get("t_wall_total", np.nan)))
        iters.append(int(st.get("iter_count", -1)))
        status.append(str(st.get("return_status", "?")))
        failures += not bool(st.get("success", False))
        xn, _, yk, _, _ = plant(xk, [], float(np.asarray(uk).reshape(-1)[0]), w[k], w[k + 1])
        yk = np.asarray(yk).reshape(-1)
        acc.append(yk[0])
        tire.append(yk[1])
        xk = np.asarray(xn).reshape(-1)
        if not np.all(np.isfinite(xk)):
            raise RuntimeError(f"do-mpc closed loop diverged at step {k} (N = {n})")
        spent += dt_step
        if spent > budget:
            log(f"  do-mpc N={n}: budget of {budget:g} s reached after {k + 1} steps")
            break
    it = np.array(iters)
    out = stats_us(times)
    out.update({
        "N": n, "setup_s": setup_s, "failures": failures,
        "status": dict(collections.Counter(status)),
        "iters_median": float(np.median(it)), "iters_p90": float(np.percentile(it, 90)),
        "iters_max": int(it.max()), "steps_over_100_iters": int((it > 100).sum()),
        "ipopt_median_us": float(np.nanmedian(ipopt_t) * 1e6),
        "overhead_median_us": float(np.median(np.array(times) - np.array(ipopt_t)) * 1e6),
        "total_s": float(np.sum(times)),
        "rms_body_acc": rms(acc), "rms_tire_deflection": rms(tire),
    })
    return out


# --------------------------------------------------------------------------- main


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="runs of our MPC per N (default 5)")
    ap.add_argument("--dompc-steps", type=int, default=200,
                    help="closed-loop steps of do-mpc per N (default 200)")
    ap.add_argument("--dompc-budget", type=float, default=40.0,
                    help="stop a do-mpc run after this many seconds of solves (default 40)")
    ap.add_argument("--soft", action="store_true", help="soft dissipative constraints in do-mpc")
    ap.add_argument("--json", metavar="FILE", help="also write every number to FILE")
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.dompc_steps < 2 or args.dompc_budget <= 0:
        ap.error("--repeats >= 1, --dompc-steps >= 2 and --dompc-budget > 0 required")
    n_dompc = min(args.dompc_steps, int(round(DURATION / DT)))
    wall0 = time.perf_counter()
    facts = solver_facts()

    # ours: warm up once (cache load, imports), then round robin over N
    log("ours: warm-up")
    run_ours(TARGET_N)
    ours = {n: {"wall": [], "cpu": [], "medians": [], "fallbacks": [], "result": None}
            for n in HORIZONS}
    for r in range(args.repeats):
        for n in HORIZONS:
            log(f"ours: repeat {r + 1}/{args.repeats}, N = {n}")
            ctrl, res = run_ours(n)
            o = ours[n]
            o["wall"].extend(ctrl.solve_times)
            o["cpu"].extend(ctrl.cpu_times)
            o["medians"].append(float(np.median(ctrl.solve_times) * 1e6))
            o["fallbacks"].append(int(res.info["fallbacks"]))
            o["result"] = res  # deterministic: every repeat gives the same trajectory
    log("ours: OSQP diagnostic run (untimed)")
    diag = osqp_diagnostic(TARGET_N)

    # do-mpc on our compiled plant, same road samples and initial state as simulate
    car = QuarterCar()
    # the very samples simulate() uses (the whole 2 s grid: sampling a shorter grid differs
    # by ~1e-16, and IPOPT's iteration counts on the bilinear constraints react to that)
    n_full = int(round(DURATION / DT))
    w = np.asarray(road().sample(np.arange(n_full + 1) * DT), dtype=float)
    x0 = np.linalg.solve(car.linear.A, -car.linear.L[:, 0] * w[0])
    plant = build(plant_function(car, car.default_actuators(), get_integrator("zoh"), DT)).function
    dompc = {}
    for n in HORIZONS:
        log(f"do-mpc: N = {n}, up to {n_dompc} steps")
        dompc[n] = run_dompc(n, n_dompc, args.dompc_budget, args.soft, plant, w, x0)

    # ----------------------------------------------------------------- report
    rows = []
    for n in HORIZONS:
        o, d = ours[n], dompc[n]
        s = stats_us(o["wall"])
        c = stats_us(o["cpu"])
        res = o["result"]
        m = d["steps"]
        s.update({
            "N": n, "runs": args.repeats,
            "run_median_us_min": min(o["medians"]), "run_median_us_max": max(o["medians"]),
            "cpu_median_us": c["median_us"], "cpu_p99_us": c["p99_us"], "cpu_max_us": c["max_us"],
            "steps_over_1ms": int((np.asarray(o["wall"]) > 1e-3).sum()),
            "fallbacks": max(o["fallbacks"]),
            "rms_body_acc_2s": float(res.metrics["rms_body_acc"]),
            "rms_tire_deflection_2s": float(res.metrics["rms_tire_deflection"]),
            "rms_body_acc_window": rms(res.outputs["body_acc"][:m]),
            "rms_tire_deflection_window": rms(res.outputs["tire_deflection"][:m]),
        })
        rows.append((s, d))

    print("# MPC per-step solve time: ours (OSQP) vs do-mpc (IPOPT)\n")
    print(f"Quarter car, ISO 8608 C at 20 m/s, dt = 1 ms, road held over the horizon. "
          f"Ours: {args.repeats} × {int(round(DURATION / DT))} steps per N (pooled); do-mpc: "
          f"1 × up to {n_dompc} steps per N ({'soft' if args.soft else 'hard'} bilinear "
          f"constraints, IPOPT/MUMPS). time.perf_counter per step.\n")
    print("| method | N | steps timed | median [µs] | p99 [µs] | max [µs] | ratio do-mpc/ours "
          "(median) | ratio (p99) | RMS body acc [m/s²] (window) | RMS tyre defl [mm] (window) "
          "| failures / fallbacks |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for s, d in rows:
        print(f"| ours OSQP | {s['N']} | {s['steps']} | {s['median_us']:.1f} | {s['p99_us']:.1f} "
              f"| {s['max_us']:.0f} | | | {s['rms_body_acc_window']:.4f} "
              f"| {s['rms_tire_deflection_window'] * 1e3:.4f} | {s['fallbacks']} fallbacks |")
        print(f"| do-mpc IPOPT | {d['N']} | {d['steps']} | {d['median_us']:.0f} "
              f"| {d['p99_us']:.0f} | {d['max_us']:.0f} | {d['median_us'] / s['median_us']:.0f}× "
              f"| {d['p99_us'] / s['p99_us']:.0f}× | {d['rms_body_acc']:.4f} "
              f"| {d['rms_tire_deflection'] * 1e3:.4f} | {d['failures']} failed solves |")
    print(f"\nThe window is the first {rows[0][1]['steps']} (N = 10) / {rows[1][1]['steps']} "
          f"(N = 20) / {rows[2][1]['steps']} (N = 40) steps, the same for both methods.\n")

    print("Ours, more detail:\n")
    print("| N | per-run medians [µs] | thread CPU median / p99 / max [µs] | steps > 1 ms (wall) "
          "| RMS body acc 2 s [m/s²] | RMS tyre defl 2 s [mm] |")
    print("|---|---|---|---|---|---|")
    for s, _ in rows:
        print(f"| {s['N']} | {s['run_median_us_min']:.1f} – {s['run_median_us_max']:.1f} "
              f"| {s['cpu_median_us']:.1f} / {s['cpu_p99_us']:.1f} / {s['cpu_max_us']:.0f} "
              f"| {s['steps_over_1ms']} of {s['steps']} | {s['rms_body_acc_2s']:.4f} "
              f"| {s['rms_tire_deflection_2s'] * 1e3:.4f} |")
    if diag:
        print(f"\nOSQP diagnostic (N = {diag['N']}, one untimed-proxy run): "
              f"{diag['solves_per_step_mean']:.2f} solves per step (max "
              f"{diag['solves_per_step_max']}), {diag['iters_per_step_median']:.0f} OSQP "
              f"iterations per step (median; max {diag['iters_per_step_max']}), OSQP's own "
              f"solve time {diag['osqp_solve_us_median']:.1f} µs per step (median) of "
              f"{diag['step_us_median_instrumented']:.1f} µs for the whole step.")

    print("\ndo-mpc, more detail:\n")
    print("| N | setup [s] | IPOPT t_wall median [µs] | do-mpc overhead median [µs] "
          "| iterations median / p90 / max | steps > 100 iter | return status | solve total [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for _, d in rows:
        st = ", ".join(f"{k}: {v}" for k, v in sorted(d["status"].items()))
        print(f"| {d['N']} | {d['setup_s']:.1f} | {d['ipopt_median_us']:.0f} "
              f"| {d['overhead_median_us']:.0f} | {d['iters_median']:.0f} / {d['iters_p90']:.0f} / "
              f"{d['iters_max']} | {d['steps_over_100_iters']} | {st} | {d['total_s']:.1f} |")

    t = next(s for s, _ in rows if s["N"] == TARGET_N)
    ok_med, ok_p99 = t["median_us"] < TARGET_MEDIAN_US, t["p99_us"] < TARGET_P99_US
    print(f"\nTarget at N = {TARGET_N} (ours): median {t['median_us']:.1f} µs vs < "
          f"{TARGET_MEDIAN_US:g} µs: {'PASS' if ok_med else 'MISS'}; p99 {t['p99_us']:.1f} µs vs "
          f"< {TARGET_P99_US:g} µs: {'PASS' if ok_p99 else 'MISS'}. Thread CPU time, for "
          f"context: median {t['cpu_median_us']:.1f} µs, p99 {t['cpu_p99_us']:.1f} µs.")
    print(f"Bar from the issue (acados RTI + HPIPM, not measured here): ≈ "
          f"{ACADOS_RTI_MEDIAN_US:g} µs median at N = 20; ours is "
          f"{ACADOS_RTI_MEDIAN_US / t['median_us']:.2f}× faster"
          if t["median_us"] < ACADOS_RTI_MEDIAN_US else
          f"Bar from the issue (acados RTI + HPIPM, not measured here): ≈ "
          f"{ACADOS_RTI_MEDIAN_US:g} µs median at N = 20; ours is "
          f"{t['median_us'] / ACADOS_RTI_MEDIAN_US:.2f}× slower")
    if hasattr(os, "getloadavg"):
        facts["load_average_end"] = [round(v, 2) for v in os.getloadavg()]
    facts["wall_s"] = round(time.perf_counter() - wall0, 1)
    print("\nMachine: " + ", ".join(f"{k} {v}" for k, v in facts.items()))

    if args.json:
        write_json(args.json, {"machine": facts, "ours": [s for s, _ in rows],
                               "do_mpc": [d for _, d in rows], "osqp_diagnostic": diag,
                               "soft": args.soft,
                               "target": {"N": TARGET_N, "median_us": TARGET_MEDIAN_US,
                                          "p99_us": TARGET_P99_US, "median_pass": ok_med,
                                          "p99_pass": ok_p99},
                               "acados_rti_median_us_from_issue": ACADOS_RTI_MEDIAN_US})
    return 0


if __name__ == "__main__":
    sys.exit(main())
