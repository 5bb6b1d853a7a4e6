"""The H2 design with the ISO road's shaping filter: Riccati vs Lyapunov, optimality, the
limit of a road that never returns (OutputLQR), and the clipped law on ISO roads."""
import numpy as np
import pytest

from controllers import OutputLQR
from controllers.h2 import H2Controller
from controllers.ride_cost import RideCost
from controllers.road_model import ISORoadModel
from models.roads import ISO8608Road
from models.vehicles import HalfCar, QuarterCar, QuarterCarSeat
from ocp.sim.metrics import ride_cost_of
from ocp.sim.simulate import simulate

VEHICLES = [QuarterCar(), QuarterCarSeat(), HalfCar()]
IDS = ["qc", "seat", "half"]


def _lqr_on_xi(vehicle):
    """OutputLQR's law u = −K(x − E w) as a gain on ξ = [x; w]."""
    K = OutputLQR().design(vehicle)[2]
    return np.hstack([K, -K @ vehicle.road_equilibrium_matrix])


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
def test_optimal_rate_from_riccati_equals_the_lyapunov_covariance(vehicle):
    """q σ² tr P_ww (Riccati) = tr(Q_cl Σ) (stationary covariance of the closed loop)."""
    h = H2Controller()
    K, P = h.design(vehicle)
    expected = 0.5 * h.road_model.noise_gain ** 2 * np.trace(P[vehicle.nx:, vehicle.nx:])
    assert h.cost_rate(vehicle, K) == pytest.approx(expected, rel=1e-8)


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
def test_h2_gain_is_optimal(vehicle):
    h, rng = H2Controller(), np.random.default_rng(3)
    K = h.design(vehicle)[0]
    best = h.cost_rate(vehicle, K)
    assert best < h.cost_rate(vehicle, _lqr_on_xi(vehicle))
    for _ in range(10):
        assert best < h.cost_rate(vehicle, K * (1 + 0.02 * rng.normal(size=K.shape)))


@pytest.mark.parametrize("vehicle", VEHICLES, ids=IDS)
def test_state_gain_is_the_output_lqr_and_a_still_road_gives_its_road_gain(vehicle):
    """The road mode is uncontrollable: K_x is OutputLQR's; as a → 0 the road gain tends
    to OutputLQR's −K_x e (the law on the deviation from the road equilibrium)."""
    K = H2Controller().design(vehicle)[0]
    ref = _lqr_on_xi(vehicle)
    np.testing.assert_allclose(K[:, :vehicle.nx], ref[:, :vehicle.nx], rtol=1e-7, atol=1e-6)
    slow = H2Controller(ISORoadModel(n00=1e-7)).design(vehicle)[0]
    np.testing.assert_allclose(slow, ref, rtol=1e-4)


def test_clipped_h2_beats_clipped_lqr_on_iso_c():
    """Measured ride cost over OutputLQR's (ISO C, 20 m/s, 10 s, seeds 0/1/2):
    0.986 / 0.987 / 0.992."""
    car = QuarterCar()
    for seed in range(3):
        road = ISO8608Road(seed=seed)
        h2 = simulate(road, car, H2Controller())
        lqr = simulate(road, car, OutputLQR())
        assert ride_cost_of(h2, RideCost(), car) < ride_cost_of(lqr, RideCost(), car), seed
        v = h2.outputs["damper_velocity"]
        assert np.all(h2.u[:, 0] * v <= 0)


def test_bad_input():
    with pytest.raises(ValueError, match="road_model must be"):
        H2Controller(road_model="iso")
    with pytest.raises(ValueError, match="cost must be"):
        H2Controller(cost="soft")
