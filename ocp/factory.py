"""Named vehicles, roads and controllers, as the CLI and studies select them."""
from __future__ import annotations

from dataclasses import fields as dataclass_fields
from dataclasses import replace

from controllers.add import ADD, SHADD
from controllers.base import Controller
from controllers.fuzzy import FuzzyController
from controllers.h2 import H2Controller
from controllers.lqr import LQR, OutputLQR
from controllers.mpc import MPC, MPCSettings
from controllers.passive import Passive
from controllers.road_model import ISORoadModel
from controllers.skyhook import Groundhook, Hybrid, Skyhook
from models.actuators import CAR_DAMPERS, MR_DAMPERS, car_damper, car_parameter_defaults
from models.roads import BumpRoad, ISO8608Road, SineRoad, StepRoad
from models.vehicles import FullCar, HalfCar, QuarterCar, QuarterCarSeat
from ocp.codegen.mpc import compiled_step_factory

__all__ = ["VEHICLES", "DAMPERS", "CAR_DAMPERS", "ROADS", "CONTROLLERS", "compiled_laws",
           "make_vehicle", "make_road", "make_controller", "parse_overrides"]

VEHICLES = {"quarter-car": QuarterCar, "seat": QuarterCarSeat, "half-car": HalfCar,
            "full-car": FullCar}
#: the MR damper models by name (``semiactive damper --model``)
DAMPERS = MR_DAMPERS
ROADS = ("step", "sine", "bump", "iso8608")
#: controller name -> factory(actuators) -> controller
CONTROLLERS = {
    "passive": lambda actuators: Passive(),
    "passive-hard": lambda actuators: Passive(damping=max(a.b_max for a in actuators)),
    "skyhook": lambda actuators: Skyhook("on-off"),
    "skyhook-continuous": lambda actuators: Skyhook("continuous"),
    "groundhook": lambda actuators: Groundhook("on-off"),
    "groundhook-continuous": lambda actuators: Groundhook("continuous"),
    "hybrid": lambda actuators: Hybrid(),
    "add": lambda actuators: ADD(),
    "sh-add": lambda actuators: SHADD(),
    "lqr": lambda actuators: LQR(),
    "lqr-output": lambda actuators: OutputLQR(),
    "lqr-wk": lambda actuators: OutputLQR(weighting="Wk"),
    "fuzzy": lambda actuators: FuzzyController(),
    "lqr-h2": lambda actuators: H2Controller(),
    # the MPCs run their compiled step (ocp.codegen.mpc); without preview the road is
    # predicted by the ISO 8608 shaping filter (at 20 m/s)
    "mpc": lambda actuators: MPC(MPCSettings(road_model=ISORoadModel()),
                                 compiled_step_factory()),
    "mpc-preview": lambda actuators: MPC(MPCSettings(preview=True), compiled_step_factory()),
}


def compiled_laws() -> tuple:
    """The names of :data:`CONTROLLERS` that are compiled laws, not a QP solved each sample:
    what exports to C (``semiactive codegen``) and what sweeps and batches run."""
    actuators = make_vehicle()[1]
    return tuple(name for name, make in CONTROLLERS.items()
                 if isinstance(make(actuators), Controller))


def parse_overrides(items, option: str = "--set") -> dict:
    """``["bs=1500", "ms=350"]`` -> ``{"bs": "1500", "ms": "350"}`` (values checked later).

    Raises
    ------
    ValueError
        An item that is not ``FIELD=VALUE``, or a field given twice (as a sweep's
        ``--grid`` refuses it: the last value silently winning would hide a typo);
        ``option`` names the command-line option in the message.
    """
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"{option} expects FIELD=VALUE, got {item!r}")
        if name.strip() in out:
            raise ValueError(f"{option} {name.strip()} is given twice "
                             f"({out[name.strip()]} and {value.strip()})")
        out[name.strip()] = value.strip()
    return out


def make_vehicle(name: str = "quarter-car", overrides: dict | None = None,
                 damper: str = "ideal"):
    """The vehicle ``name`` and its actuators, with parameters overridden by field name.

    ``b_min`` / ``b_max`` override the suspension dampers' actuators (every corner's; not
    a seat's); every other name must be a field of the vehicle's parameter dataclass.
    ``damper`` puts an MR damper model, scaled into the car, in place of each ideal
    suspension actuator (:func:`models.actuators.car_damper`), with the car parameters that
    go with it (:func:`models.actuators.car_parameter_defaults`: the parallel ``bs`` = 0)
    unless ``overrides`` sets them.
    """
    try:
        vehicle = VEHICLES[name]()
    except KeyError:
        raise ValueError(f"unknown vehicle {name!r}; choose from {', '.join(VEHICLES)}") from None
    fields = [f.name for f in dataclass_fields(vehicle.params)]
    overrides = {**car_parameter_defaults(damper, fields), **dict(overrides or {})}
    actuator_changes = {k: overrides.pop(k) for k in ("b_min", "b_max") if k in overrides}
    if overrides:
        vehicle = vehicle.with_params(**overrides)
    actuators = list(vehicle.default_actuators())
    for i, force in enumerate(vehicle.force_names):
        if "seat" in force:  # the seat's damper stays the ideal one
            continue
        if actuator_changes:
            actuators[i] = replace(actuators[i], **actuator_changes)
        actuators[i] = car_damper(damper, actuators[i])
    return vehicle, tuple(actuators)


def make_road(kind: str = "iso8608", *, road_class: str = "C", speed: float | None = None,
              amplitude: float | None = None, frequency: float | None = None, seed: int = 0,
              generator: str = "harmonic"):
    """A road by kind, from CLI-style options (``None`` keeps the road's default)."""
    given = {"amplitude": amplitude, "frequency": frequency, "speed": speed}
    allowed = {"step": {"amplitude"}, "sine": {"amplitude", "frequency"},
               "bump": {"amplitude", "speed"}, "iso8608": {"speed"}}
    if kind not in allowed:
        raise ValueError(f"unknown road {kind!r}; choose from {', '.join(ROADS)}")
    wrong = [k for k, v in given.items() if v is not None and k not in allowed[kind]]
    if wrong:
        raise ValueError(f"--{wrong[0]} does not apply to the {kind} road")
    opts = {k: v for k, v in given.items() if v is not None}
    if kind == "step":
        return StepRoad(**({"height": opts["amplitude"]} if "amplitude" in opts else {}))
    if kind == "sine":
        return SineRoad(**opts)
    if kind == "bump":
        if "amplitude" in opts:
            opts["height"] = opts.pop("amplitude")
        return BumpRoad(**opts)
    return ISO8608Road(road_class=road_class, seed=seed, generator=generator, **opts)


def make_controller(name: str, vehicle, actuators, *, horizon: int | None = None,
                    preview: bool = False):
    """The controller ``name`` for ``vehicle`` with ``actuators``.

    ``horizon`` and ``preview`` set the MPC's horizon [samples] and road preview
    (``mpc`` with ``preview`` is ``mpc-preview``); other controllers reject them.
    """
    try:
        controller = CONTROLLERS[name](actuators)
    except KeyError:
        raise ValueError(f"unknown controller {name!r}; "
                         f"choose from {', '.join(CONTROLLERS)}") from None
    reason = controller.refusal(vehicle)
    if reason:
        raise ValueError(reason)
    if horizon is None and not preview:
        return controller
    if not isinstance(controller, MPC):
        raise ValueError(f"--horizon and --preview apply to the MPC, not to {name}")
    changes = {"preview": True} if preview else {}
    if horizon is not None:
        changes["horizon"] = horizon
    return MPC(replace(controller.settings, **changes), controller.step_factory)
