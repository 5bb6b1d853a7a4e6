"""do-mpc on the MPC's prediction model, cost and dissipative domain, in closed loop on
our compiled plant: the NLP peer of ``bench_mpc.py``.

It solves a DIFFERENT problem from our MPC: the dissipative domain as do-mpc users write
it, two nonlinear (bilinear/quadratic) constraints at every stage ``k = 0 … N−1``::

    u·v + b_min·v² ≤ 0          (the force opposes the damper velocity v = Cv x)
    u² − b_max²·v² ≤ 0          (|u| ≤ b_max |v|)

(hard; soft with a slack and penalty 1e4 if asked), solved by IPOPT, where ours
convexifies them into box bounds around the predicted velocity signs (a QP).
``do_mpc.model.Model("discrete")`` with ``x⁺ = Φx + Bd u + L0 w0 + L1 w1`` from
``QuarterCar().linear.discretize(dt)``; ``w0, w1`` time-varying parameters set to the
current road height over the whole horizon (what our non-preview MPC predicts). Stage
cost ``zᵀWz + w_force u²`` with ``z = Cz x + Dz u + Ez w0`` from ``RideCost()``, terminal
cost ``x̃ᵀPx̃`` (``x̃ = x − e·w``, the discrete-Riccati ``P`` our MPC uses), no Δu penalty,
force scaled to kN, IPOPT with do-mpc's defaults (MUMPS, max_iter 3000, warm start from
the previous solution). On a failed solve ``make_step`` returns IPOPT's last iterate
(counted as a failure) and the actuator clips it.
"""
from __future__ import annotations

import collections
import gc
import time
import warnings

import casadi as ca
import numpy as np
from scipy.linalg import solve_discrete_are

from _common import log
from controllers.ride_cost import RideCost
from models.vehicles import QuarterCar

__all__ = ["import_do_mpc", "make_dompc", "run_dompc"]


def _stats_us(seconds) -> dict:
    t = np.asarray(seconds, dtype=float) * 1e6
    return {"steps": int(t.size), "median_us": float(np.median(t)),
            "p99_us": float(np.percentile(t, 99)), "max_us": float(t.max())}


def _rms(a) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


def import_do_mpc():
    with warnings.catch_warnings():  # optional-feature notices (ONNX, opcua, torch)
        warnings.simplefilter("ignore")
        import do_mpc
    return do_mpc


def make_dompc(n: int, car, soft: bool, dt: float):
    """do-mpc MPC on the same discrete model, cost and dissipative domain as ours."""
    do_mpc = import_do_mpc()
    cost, lin = RideCost(), car.linear
    phi, bd, l0, l1 = lin.discretize(dt)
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
    mpc.settings.t_step = dt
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


def run_dompc(n: int, steps: int, budget: float, soft: bool, plant, w, x0, dt: float) -> dict:
    car = QuarterCar()
    mpc, current, setup_s = make_dompc(n, car, soft, dt)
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
    out = _stats_us(times)
    out.update({
        "N": n, "setup_s": setup_s, "failures": failures,
        "status": dict(collections.Counter(status)),
        "iters_median": float(np.median(it)), "iters_p90": float(np.percentile(it, 90)),
        "iters_max": int(it.max()), "steps_over_100_iters": int((it > 100).sum()),
        "ipopt_median_us": float(np.nanmedian(ipopt_t) * 1e6),
        "overhead_median_us": float(np.median(np.array(times) - np.array(ipopt_t)) * 1e6),
        "total_s": float(np.sum(times)),
        "rms_body_acc": _rms(acc), "rms_tire_deflection": _rms(tire),
    })
    return out
