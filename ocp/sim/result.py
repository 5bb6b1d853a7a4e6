"""The result of a simulation: time series, metrics and how they were computed."""
from __future__ import annotations

import csv
from dataclasses import dataclass, field

import numpy as np

from models.vehicles.base import output_unit
from ocp.files import replacing
from ocp.sim.metrics import compute_metrics

__all__ = ["SimulationResult"]


@dataclass
class SimulationResult:
    """Time series and metrics of one closed-loop run.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times [s].
    x : ndarray, shape (N, nx)
        States at ``t`` (``state_names``).
    road : ndarray, shape (N,)
        Road displacement [m] at ``t``.
    outputs : dict of str -> ndarray
        The vehicle's named outputs at ``t`` (SI).
    u, u_demand : ndarray, shape (N, nu)
        Applied (at the sample) and demanded controllable forces [N].
    commands : ndarray, shape (N, nu)
        What each actuator was told over the sample: the damping coefficient of an ideal
        actuator [N·s/m], the voltage of an MR damper [V] (``command_names``).
    metrics : dict of str -> float
        See :mod:`ocp.sim.metrics`.
    info : dict
        vehicle, controller, road, dt, integrator, substeps, actuators, mode, backend,
        cache_hit, build_seconds, run_seconds, fallbacks (samples that used a fallback law).
    comfort_output : str
        The output that is the ride-comfort acceleration (the vehicle's
        ``comfort_output``: the seat's on a seat model, else the body's).
    road_names : tuple of str
        The road inputs (one per wheel); ``road`` is (N, nw) when there are several.
    """

    t: np.ndarray
    x: np.ndarray
    road: np.ndarray
    outputs: dict
    u: np.ndarray
    u_demand: np.ndarray
    commands: np.ndarray
    command_names: tuple
    state_names: tuple
    force_names: tuple
    metrics: dict
    info: dict = field(default_factory=dict)
    comfort_output: str = "body_acc"
    road_names: tuple = ("road",)

    @classmethod
    def of_run(cls, vehicle, actuators, *, t, x, road, y, u, u_demand, commands, dt: float,
               info: dict, metrics: dict | None = None) -> "SimulationResult":
        """A result from a run's sampled arrays: the outputs ``y`` (columns ordered as
        ``vehicle.output_names``) named, the metrics computed (unless the run accumulated
        them: ``metrics``), the names taken from the vehicle and its actuators."""
        outputs = {name: y[:, i] for i, name in enumerate(vehicle.output_names)}
        return cls(t=t, x=x, road=road, outputs=outputs, u=u, u_demand=u_demand,
                   commands=commands, command_names=tuple(a.command_name for a in actuators),
                   state_names=vehicle.state_names, force_names=vehicle.force_names,
                   metrics=metrics if metrics is not None else
                   compute_metrics(vehicle, outputs, u, dt), info=info,
                   comfort_output=vehicle.comfort_output,
                   road_names=("road",) if vehicle.nw == 1 else
                   tuple(n.split(" ")[0] for n in vehicle.road_input_names))

    @property
    def comfort_acc(self) -> np.ndarray:
        """The ride-comfort acceleration [m/s²] at ``t`` (seat on a seat model, else body)."""
        return self.outputs[self.comfort_output]

    def metric(self, key: str) -> float:
        """``metrics[key]``; ``"rms_comfort_acc"`` is the RMS of :attr:`comfort_acc`."""
        name = f"rms_{self.comfort_output}" if key == "rms_comfort_acc" else key
        try:
            return self.metrics[name]
        except KeyError:
            raise ValueError(f"unknown metric {key!r}; choose 'rms_comfort_acc' or one of "
                             f"{', '.join(self.metrics)}") from None

    def to_dict(self) -> dict:
        """Metrics and run information as one flat JSON-ready dict."""
        return {**self.metrics, **self.info}

    def columns(self) -> dict:
        """Every time series by column name with units (``t [s]``, states, outputs, forces)."""
        cols = {"t [s]": self.t}
        road = self.road.reshape(self.t.size, -1)
        cols.update({f"{name} [m]": road[:, i] for i, name in enumerate(self.road_names)})
        cols.update({name: self.x[:, i] for i, name in enumerate(self.state_names)})
        cols.update({f"{k} [{output_unit(k)}]": v for k, v in self.outputs.items()})
        for i, name in enumerate(self.force_names):
            cols[f"{name} [N]"] = self.u[:, i]
            cols[f"{name}_demand [N]"] = self.u_demand[:, i]
            cols[f"{name}_{self.command_names[i]}"] = self.commands[:, i]
        return cols

    def to_csv(self, path) -> None:
        """Write every time series to ``path`` as CSV with a header row, whole or not at
        all (:func:`ocp.files.replacing`: a failure raises and leaves the old file)."""
        cols = self.columns()
        with replacing(path) as tmp, open(tmp, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(list(cols))
            writer.writerows(np.column_stack(list(cols.values())).tolist())
