"""One-sample integrators of the closed loop, and the registry that names them."""
from ocp.integrators.base import Integrator
from ocp.integrators.explicit import RK4, ExactZOH
from ocp.integrators.implicit import IMPLICIT_METHODS, RadauIIA, Rodas4, radau_step, rosenbrock_step
from ocp.integrators.registry import get_integrator, integrator_names, register_integrator

__all__ = ["Integrator", "ExactZOH", "RK4", "RadauIIA", "Rodas4", "radau_step",
           "rosenbrock_step", "IMPLICIT_METHODS", "get_integrator", "integrator_names",
           "register_integrator"]
