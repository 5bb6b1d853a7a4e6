"""Named vehicles, roads and controllers, as the CLI and studies select them."""
from __future__ import annotations

from dataclasses import replace

from controllers.add import ADD, SHADD
from controllers.fuzzy import FuzzyController
from controllers.lqr import LQR, OutputLQR
from controllers.mpc import MPC, MPCSettings
from controllers.passive import Passive
from controllers.skyhook import Groundhook, Hybrid, Skyhook
import math

from models.dampers import Bingham, BinghamParams, BoucWen, Spencer
from models.actuators.mr import MRDamperActuator
from models.roads import BumpRoad, ISO8608Road, SineRoad, StepRoad
from models.vehicles import QuarterCar, QuarterCarSeat

__all__ = ["VEHICLES", "DAMPERS", "CAR_DAMPERS", "ROADS", "CONTROLLERS", "VALIDATION_PEAK_FORCE",
           "VALIDATION_PEAK_VELOCITY",
           "BINGHAM_SMOOTHING", "car_force_scale", "make_damper_actuator", "make_vehicle",
           "make_road", "make_controller", "parse_overrides"]

VEHICLES = {"quarter-car": QuarterCar, "seat": QuarterCarSeat}
DAMPERS = {"bingham": Bingham, "bouc-wen": BoucWen, "spencer": Spencer}
#: what drives the suspension force in a car: the ideal actuator or an MR damper model
CAR_DAMPERS = ("ideal", *DAMPERS)
#: peak |F| [N] of each model (published parameters, top voltage) on Spencer's validation
#: stroke, 2.5 Hz × 1.5 cm (``ocp.sim.damper.hysteresis_loop``, dt 2e-5 s; re-measured by
#: tests/test_mr_car.py)
VALIDATION_PEAK_FORCE = {"bingham": 1943.10, "bouc-wen": 1955.34, "spencer": 1691.22}
#: the validation stroke's peak velocity 2π·2.5 Hz·0.015 m [m/s]
VALIDATION_PEAK_VELOCITY = 2.0 * math.pi * 2.5 * 0.015
#: velocity scale of the Bingham model's smooth sign in a car [m/s]
BINGHAM_SMOOTHING = 0.005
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
    "mpc": lambda actuators: MPC(MPCSettings()),
    "mpc-preview": lambda actuators: MPC(MPCSettings(preview=True)),
}


def parse_overrides(items) -> dict:
    """``["bs=1500", "ms=350"]`` -> ``{"bs": "1500", "ms": "350"}`` (values checked later)."""
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--set expects FIELD=VALUE, got {item!r}")
        out[name.strip()] = value.strip()
    return out


def car_force_scale(damper: str, b_max: float) -> float:
    """Force scale that puts the laboratory damper ``damper`` in a car (a documented choice):
    its peak force on the validation stroke, ``VALIDATION_PEAK_FORCE``, brought to what the
    ideal actuator at ``b_max`` [N·s/m] delivers at that stroke's peak velocity
    (0.236 m/s). For b_max = 4000 N·s/m: 942 N, so Spencer ×0.557, Bouc-Wen ×0.482,
    Bingham ×0.485."""
    if b_max <= 0.0:
        raise ValueError(f"an MR damper needs b_max > 0 to set its force scale, got {b_max}")
    return b_max * VALIDATION_PEAK_VELOCITY / VALIDATION_PEAK_FORCE[damper]


def make_damper_actuator(damper: str, nominal):
    """The suspension actuator ``damper`` (``"ideal"`` or a name of :data:`DAMPERS`) with
    the nominal range of the ideal actuator ``nominal``, scaled by :func:`car_force_scale`.
    The Bingham model's sign is smoothed over :data:`BINGHAM_SMOOTHING`."""
    if damper not in CAR_DAMPERS:
        raise ValueError(f"unknown damper {damper!r}; choose from {', '.join(CAR_DAMPERS)}")
    if damper == "ideal":
        return nominal
    if nominal.lag or nominal.delay:
        raise ValueError("lag/delay model the ideal actuator's response; an MR damper's "
                         "response is its own model (Spencer's voltage filter)")
    model = (Bingham(BinghamParams(v_smooth=BINGHAM_SMOOTHING)) if damper == "bingham"
             else DAMPERS[damper]())
    return MRDamperActuator(model, car_force_scale(damper, nominal.b_max),
                            b_min=nominal.b_min, b_max=nominal.b_max)


def make_vehicle(name: str = "quarter-car", overrides: dict | None = None,
                 damper: str = "ideal"):
    """The vehicle ``name`` and its actuators, with parameters overridden by field name.

    ``b_min`` / ``b_max`` override the suspension damper's actuator; every other name
    must be a field of the vehicle's parameter dataclass. ``damper`` puts an MR damper
    model in place of the ideal suspension actuator (:func:`make_damper_actuator`).

    An MR damper model is the *whole* suspension damper: its off-state (0 V) force is the
    car's passive damping, the role the thesis' ``bs`` plays beside the ideal actuator
    (whose ``b_min`` = 0 adds nothing). So with an MR damper ``bs`` defaults to 0 —
    keeping it would count the off-state damping twice (notebook 05) — unless
    ``overrides`` sets it.
    """
    try:
        vehicle = VEHICLES[name]()
    except KeyError:
        raise ValueError(f"unknown vehicle {name!r}; choose from {', '.join(VEHICLES)}") from None
    overrides = dict(overrides or {})
    if damper != "ideal":
        overrides.setdefault("bs", 0.0)
    actuator_changes = {k: overrides.pop(k) for k in ("b_min", "b_max") if k in overrides}
    if overrides:
        vehicle = vehicle.with_params(**overrides)
    actuators = list(vehicle.default_actuators())
    if actuator_changes:
        actuators[0] = replace(actuators[0], **actuator_changes)
    actuators[0] = make_damper_actuator(damper, actuators[0])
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
    if horizon is None and not preview:
        return controller
    if not isinstance(controller, MPC):
        raise ValueError(f"--horizon and --preview apply to the MPC, not to {name}")
    changes = {"preview": True} if preview else {}
    if horizon is not None:
        changes["horizon"] = horizon
    return MPC(replace(controller.settings, **changes))
