"""What turns a demanded force into the force on the car: the ideal semi-active actuator,
an MR damper model as the actuator, and how a laboratory MR damper is scaled into a car."""
from models.actuators.car_scale import (CAR_DAMPERS, MR_DAMPERS, car_damper, car_force_scale,
                                        car_parameter_defaults)
from models.actuators.ideal import SemiActiveActuator
from models.actuators.mr import MRDamperActuator

__all__ = ["SemiActiveActuator", "MRDamperActuator", "MR_DAMPERS", "CAR_DAMPERS",
           "car_force_scale", "car_damper", "car_parameter_defaults"]
