"""The integrators selectable by name (``simulate(..., integrator="rodas4")``, ``--integrator``)."""
from __future__ import annotations

from ocp.integrators.base import Integrator
from ocp.integrators.explicit import RK4, ExactZOH
from ocp.integrators.implicit import RadauIIA, Rodas4

__all__ = ["register_integrator", "get_integrator", "integrator_names"]

_INTEGRATORS: dict[str, Integrator] = {m.name: m for m in (ExactZOH(), RK4(), RadauIIA(), Rodas4())}


def register_integrator(integrator: Integrator) -> None:
    """Make ``integrator`` selectable by its ``name``."""
    if not isinstance(integrator, Integrator):
        raise TypeError(f"an integrator must subclass Integrator, got {integrator!r}")
    _INTEGRATORS[integrator.name] = integrator


def get_integrator(name: str) -> Integrator:
    """The registered integrator called ``name``."""
    try:
        return _INTEGRATORS[name]
    except KeyError:
        raise ValueError(f"unknown integrator {name!r}; "
                         f"choose from {', '.join(integrator_names())}") from None


def integrator_names() -> list:
    """Names of the registered integrators, sorted."""
    return sorted(_INTEGRATORS)
