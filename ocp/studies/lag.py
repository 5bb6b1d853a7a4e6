"""Parameter studies over many runs: actuator response lag."""
from __future__ import annotations

from dataclasses import replace

from tqdm import tqdm

from ocp.sim.simulate import simulate

__all__ = ["lag_study"]


def lag_study(controllers: dict, lags, road, vehicle, *, delay: float = 0.0,
              progress: bool = True, **sim_options) -> dict:
    """How each controller degrades as the damper's response lag grows.

    Parameters
    ----------
    controllers : dict of str -> callable
        Name -> zero-argument factory of a (fresh) controller.
    lags : sequence of float
        First-order lag time constants of the damping coefficient [s].
    road, vehicle
        As :func:`ocp.sim.simulate.simulate`; the vehicle's default actuators get the lag
        (and ``delay`` [s]).

    Returns
    -------
    dict
        ``{name: [metrics of each lag]}`` plus ``"passive"`` (lag-free baseline metrics)
        and ``"lags"``.
    """
    base = vehicle.default_actuators()
    passive = simulate(road, vehicle, **sim_options).metrics
    out = {"lags": list(lags), "passive": passive}
    jobs = [(name, lag) for name in controllers for lag in lags]
    for name, lag in tqdm(jobs, desc="lag study", disable=None if progress else True,
                          leave=False):
        actuators = tuple(replace(a, lag=lag, delay=delay) for a in base)
        r = simulate(road, vehicle, controllers[name](), actuators=actuators, **sim_options)
        out.setdefault(name, []).append(r.metrics)
    return out
