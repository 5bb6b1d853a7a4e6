"""The OSQP MPC: prediction model, unconstrained limit, dissipativity, fallback, quality."""
import numpy as np
import pytest

from controllers import FuzzyController, OutputLQR, Passive
from controllers.mpc import MPC, MPCSettings, condensed_prediction
from controllers.ride_cost import RideCost
from models.roads import ISO8608Road
from models.vehicles import QuarterCar, QuarterCarSeat
from ocp.sim.metrics import ride_cost_of
from ocp.sim.simulate import simulate


@pytest.mark.parametrize("vehicle", [QuarterCar(), QuarterCarSeat()], ids=["qc", "seat"])
def test_condensed_prediction_equals_the_simulator(vehicle):
    road, dt, n, k0 = ISO8608Road(seed=3), 1e-3, 50, 200
    r = simulate(road, vehicle, duration=1.0, dt=dt)
    Sx, Su, Sw = condensed_prediction(*vehicle.linear.discretize(dt), n)
    W = road.sample(np.arange(k0, k0 + n + 1) * dt)
    U = r.u[k0:k0 + n].ravel()
    pred = np.array([Sx[k] @ r.x[k0] + Su[k] @ U + Sw[k] @ W for k in range(n + 1)])
    np.testing.assert_allclose(pred, r.x[k0:k0 + n + 1], atol=1e-14)


def test_unconstrained_mpc_is_the_discrete_lqr():
    """Box bounds wide open, road at rest: u_0 = −K x with K from the same Riccati tail."""
    car = QuarterCar()
    mpc = MPC(MPCSettings(eps=1e-8, max_iter=4000))
    wide = tuple(type(a)(b_min=0.0, b_max=1e9) for a in car.default_actuators())
    mpc.start(car, 1e-3, wide, np.zeros(100))
    x = np.array([0.0, 0.3, 0.0, 0.0])  # body rising: v_rel = 0.3 m/s
    u = mpc.step(0, x, 0.0)
    expected = -mpc._K @ x
    assert expected[0] < 0  # a dissipative demand, inside the interval
    assert u[0] == pytest.approx(expected[0], rel=1e-4)


@pytest.mark.parametrize("settings", [MPCSettings(), MPCSettings(preview=True),
                                      MPCSettings(max_iter=1)], ids=["mpc", "preview", "capped"])
def test_applied_force_is_dissipative_including_fallbacks(settings):
    car = QuarterCar()
    mpc = MPC(settings)
    r = simulate(ISO8608Road(seed=2), car, mpc, duration=1.0)
    v = r.outputs["damper_velocity"]
    assert np.all(r.u[:, 0] * v <= 0)
    assert np.all(np.abs(r.u[:, 0]) <= 4000.0 * np.abs(v) * (1 + 1e-12) + 1e-12)
    if settings.max_iter == 1:  # one OSQP iteration rarely converges: nearly all fall back
        assert r.info["fallbacks"] > 0.9 * r.t.size
    else:
        assert r.info["fallbacks"] == 0
    assert r.info["solve_time_median"] > 0


def test_seat_model_mpc_runs_with_two_dampers():
    r = simulate(ISO8608Road(seed=1), QuarterCarSeat(), MPC(), duration=1.0)
    for i, name in enumerate(("damper_velocity", "seat_velocity")):
        assert np.all(r.u[:, i] * r.outputs[name] <= 0)
    assert np.isfinite(r.metrics["rms_seat_acc"])


@pytest.mark.slow
def test_preview_mpc_beats_clipped_lqr_and_fuzzy_on_iso_c():
    """Three 10 s ISO C roads, all on the same RideCost.

    Measured (seeds 0/1/2): ride cost over passive — preview MPC 0.601/0.708/0.596,
    MPC 0.623/0.726/0.609, clipped LQR 0.623/0.726/0.609, FLC 0.623/0.730/0.659; RMS body
    acc — preview MPC 0.766/0.839/0.758, clipped LQR 0.770/0.837/0.754, FLC
    0.787/0.857/0.807. So with preview the MPC wins in the cost it optimises and in
    road holding on every seed, at the clipped LQR's comfort (within 1 %) and better
    comfort than the FLC; without preview it equals clipped LQR of the same cost.
    """
    car = QuarterCar()
    for seed in range(3):
        road = ISO8608Road(seed=seed)
        runs = {name: simulate(road, car, c) for name, c in (
            ("passive", Passive()), ("mpc", MPC()),
            ("mpc-preview", MPC(MPCSettings(preview=True))),
            ("lqr", OutputLQR()), ("fuzzy", FuzzyController()))}
        cost = {k: ride_cost_of(r, RideCost(), car) for k, r in runs.items()}
        m = {k: r.metrics for k, r in runs.items()}
        for rival in ("lqr", "fuzzy"):
            assert cost["mpc-preview"] < cost[rival], (seed, rival)
            assert m["mpc-preview"]["rms_tire_deflection"] < m[rival]["rms_tire_deflection"]
        assert m["mpc-preview"]["rms_body_acc"] < 1.01 * m["lqr"]["rms_body_acc"], seed
        assert m["mpc-preview"]["rms_body_acc"] < m["fuzzy"]["rms_body_acc"], seed
        assert m["mpc"]["rms_body_acc"] < m["fuzzy"]["rms_body_acc"], seed
        assert cost["mpc"] < 1.005 * cost["lqr"], seed


@pytest.mark.parametrize("kw, match", [({"horizon": 0}, "horizon must be an integer >= 1"),
                                       ({"horizon": 2.5}, "horizon must be an integer"),
                                       ({"refinements": -1}, "refinements"),
                                       ({"eps": 0.0}, "eps must lie"),
                                       ({"cost": "soft"}, "cost must be a RideCost"),
                                       ({"weighting": "Wd"}, "weighting must be")])
def test_bad_mpc_settings(kw, match):
    with pytest.raises(ValueError, match=match):
        MPCSettings(**kw)


def test_mpc_is_numeric_only():
    with pytest.raises(ValueError, match="stepping mode only"):
        simulate(ISO8608Road(), controller=MPC(), duration=1.0, mode="horizon")
    assert RideCost().W.shape == (3, 3)


def test_wk_mpc_runs_its_filter_on_the_delivered_acceleration():
    """The controller's Wk states equal the filter driven by the simulated acceleration."""
    from scipy.signal import cont2discrete

    from models.comfort import wk_filter
    car, dt = QuarterCar(), 1e-3
    mpc = MPC(MPCSettings(weighting="Wk"))
    r = simulate(ISO8608Road(seed=4), car, mpc, duration=0.5, dt=dt)
    wk = wk_filter()
    afd, bfd, *_ = cont2discrete((wk.A, wk.B, wk.C, wk.D), dt, method="zoh")
    xf = np.zeros(wk.A.shape[0])
    for a in r.outputs["body_acc"]:
        xf = afd @ xf + bfd[:, 0] * a
    np.testing.assert_allclose(mpc._xf, xf, rtol=1e-9, atol=1e-12)
    assert np.all(r.u[:, 0] * r.outputs["damper_velocity"] <= 0)
