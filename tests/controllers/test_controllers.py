"""Controllers: LQR against python-control and by hand, dissipativity of every law."""
import control
import numpy as np
import pytest

from controllers import ADD, LQR, SHADD, Groundhook, Hybrid, OutputLQR, Skyhook, lqr_gain
from controllers.base import NumericController
from controllers.ride_cost import RideCost
from models.comfort import wk_filter
from models.roads import ISO8608Road
from models.vehicles import QuarterCar, QuarterCarSeat
from ocp.sim.assembly import plant_function
from ocp.integrators import get_integrator
from ocp.factory import CONTROLLERS
from ocp.sim.simulate import simulate

VEHICLES = [QuarterCar(), QuarterCarSeat()]


def test_scalar_lqr_by_hand():
    """ẋ = a x + b u, J = ∫ q x² + r u²: P = r(a + √(a² + b²q/r))/b², K = bP/r."""
    a, b, q, r = 0.7, 2.0, 3.0, 0.5
    K, P = lqr_gain([[a]], [[b]], [[q]], [[r]])
    p = r * (a + np.sqrt(a * a + b * b * q / r)) / (b * b)
    assert P[0, 0] == pytest.approx(p, rel=1e-12)
    assert K[0, 0] == pytest.approx(b * p / r, rel=1e-12)


@pytest.mark.parametrize("vehicle", VEHICLES, ids=["qc", "seat"])
def test_thesis_lqr_gain_equals_python_control(vehicle):
    Q, R = LQR().weights(vehicle)
    K_ref, _, _ = control.lqr(vehicle.linear.A, vehicle.linear.B, Q, R)
    np.testing.assert_allclose(LQR().gain(vehicle), K_ref, rtol=1e-9)


@pytest.mark.parametrize("weighting", ["none", "Wk"])
@pytest.mark.parametrize("vehicle", VEHICLES, ids=["qc", "seat"])
def test_output_lqr_with_cross_term_equals_python_control(vehicle, weighting):
    design = OutputLQR(weighting=weighting)
    A, B, K = design.design(vehicle)
    # rebuild Q, N, R the way python-control takes them, from the same outputs
    K_ref, _, E = control.lqr(A, B, *_weights(design, vehicle, A, B))
    np.testing.assert_allclose(K, K_ref, rtol=1e-8, atol=1e-9 * np.abs(K_ref).max())
    assert np.all(E.real < 0)


def _weights(design, vehicle, A, B):
    """Q, R, N rebuilt independently from the output definitions of OutputLQR."""
    lin = vehicle.linear
    idx = {k: i for i, k in enumerate(vehicle.output_names)}
    ca_row, da_row = lin.C[idx[vehicle.comfort_output]], lin.D[idx[vehicle.comfort_output]]
    other = lin.C[[idx["tire_deflection"], idx["suspension_travel"]]]
    nf = A.shape[0] - vehicle.nx
    if nf:
        wk = wk_filter()
        c_acc = np.hstack([wk.D[0, 0] * ca_row, wk.C[0]])
        d_acc = wk.D[0, 0] * da_row
        other = np.hstack([other, np.zeros((2, nf))])
    else:
        c_acc, d_acc = ca_row, da_row
    Cz = np.vstack([c_acc, other])
    Dz = np.vstack([d_acc, np.zeros((2, vehicle.nu))])
    c = design.cost
    W = np.diag([c.w_acc, c.w_tire, c.w_travel])
    return Cz.T @ W @ Cz, Dz.T @ W @ Dz + c.w_force * np.eye(vehicle.nu), Cz.T @ W @ Dz


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
@pytest.mark.parametrize("vehicle", VEHICLES, ids=["qc", "seat"])
def test_every_controller_is_dissipative_at_random_states(vehicle, name):
    """Seeded property: u·v_rel ≤ 0 and |u| ≤ b_max|v_rel| per damper, any state and demand."""
    actuators = vehicle.default_actuators()
    controller = CONTROLLERS[name](actuators)
    plant = plant_function(vehicle, actuators, get_integrator("zoh"), 1e-3)
    rng = np.random.default_rng(11)
    if isinstance(controller, NumericController):
        controller.start(vehicle, 1e-3, actuators, rng.normal(0, 0.05, 400))

        def demand(k, x):
            return controller.step(k, x, rng.normal(0, 0.05))
    else:
        law = controller.law(vehicle, 1e-3, actuators)
        nc = law.c0.size

        def demand(k, x):
            c = rng.uniform(0, 4000, nc) if name in ("add", "sh-add") else rng.normal(0, 1, nc)
            return np.array(law.function(x, rng.normal(0, 0.05), c)[0]).ravel()
    for k in range(300):
        x = rng.normal(0, [0.05, 0.5] * (vehicle.nx // 2))
        _, _, _, u, _ = plant(x, [], demand(k, x), rng.normal(0, 0.05), rng.normal(0, 0.05))
        u = np.array(u).ravel()
        v = np.array(vehicle.velocity(x)).ravel()
        for ui, vi, act in zip(u, v, actuators):
            assert ui * vi <= 0.0
            assert abs(ui) <= act.b_max * abs(vi) * (1 + 1e-12) + 1e-12


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_every_controller_runs_and_is_dissipative_in_the_loop(name):
    car = QuarterCar()
    actuators = car.default_actuators()
    r = simulate(ISO8608Road(seed=5), car, CONTROLLERS[name](actuators), duration=2.0)
    v = r.outputs["damper_velocity"]
    assert np.all(r.u[:, 0] * v <= 0)
    assert np.all(np.abs(r.u[:, 0]) <= 4000.0 * np.abs(v) * (1 + 1e-12) + 1e-12)
    assert all(np.isfinite(list(r.metrics.values())))


def _mean_ratio(controller, key, seeds=(0, 1, 2)):
    car, ratios = QuarterCar(), []
    for seed in seeds:
        road = ISO8608Road(seed=seed)
        ratios.append(simulate(road, car, controller).metrics[key]
                      / simulate(road, car).metrics[key])
    return float(np.mean(ratios))


@pytest.mark.parametrize("controller", [Skyhook("continuous"), Hybrid(), ADD(), SHADD(),
                                        OutputLQR()], ids=lambda c: c.label)
def test_comfort_controllers_beat_passive_on_iso_roads(controller):
    """Mean RMS body-acceleration ratio over three 10 s ISO C roads (measured 0.80–0.94)."""
    assert _mean_ratio(controller, "rms_body_acc") < 0.97


@pytest.mark.parametrize("mode", ["on-off", "continuous"])
def test_groundhook_improves_road_holding(mode):
    """Mean RMS tyre-deflection ratio over three ISO C roads (measured 0.88–0.90)."""
    assert _mean_ratio(Groundhook(mode), "rms_tire_deflection") < 0.95


def test_add_uses_last_coefficient_state():
    law = ADD().law(QuarterCar(), 1e-3, QuarterCar().default_actuators())
    assert law.c0.tolist() == [0.0]
    x = np.array([0.0, 0.3, 0.0, -0.2])  # body rising faster than the wheel: v_rel > 0
    u, b = law.function(x, 0.0, [0.0])
    # passive spring/damper decelerate the body (a < 0): a·v_rel < 0 → b_min
    assert float(b) == 0.0 and float(u) == 0.0


@pytest.mark.parametrize("make, match", [
    (lambda: Skyhook(mode="sometimes"), "mode must be"),
    (lambda: Skyhook(c_sky=-1.0), "c_sky must be non-negative"),
    (lambda: Hybrid(alpha=1.5), r"alpha must lie in \[0, 1\]"),
    (lambda: SHADD(f_cross=0.0), "f_cross must be positive"),
    (lambda: LQR(q=(1.0, 1.0, 1.0, 1.0), r=(0.0,)), "r must be positive"),
    (lambda: OutputLQR(weighting="Wd"), "weighting must be"),
    (lambda: RideCost(w_force=0.0), "w_force must be positive"),
    (lambda: RideCost(w_tire=-1.0), "w_tire must be non-negative"),
])
def test_bad_controller_settings(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_lqr_weights_must_fit_the_vehicle():
    with pytest.raises(ValueError, match="needs 4 state weights"):
        LQR(q=(1.0, 2.0), r=(1.0,)).gain(QuarterCar())


@pytest.mark.parametrize("weighting", ["none", "Wk"])
def test_output_lqr_demands_nothing_at_rest_on_a_raised_road(weighting):
    """Its weighted outputs are all relative, so the law acts on x − e·w."""
    car = QuarterCar()
    law = OutputLQR(weighting=weighting).law(car, 1e-3, car.default_actuators())
    w = 0.05
    u, _ = law.function([w, 0.0, w, 0.0], w, law.c0)
    assert abs(float(u)) < 1e-9
