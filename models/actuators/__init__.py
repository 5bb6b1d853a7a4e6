"""What turns a demanded force into the force on the car: the ideal semi-active actuator
and an MR damper model scaled into the car."""
from models.actuators.ideal import SemiActiveActuator
from models.actuators.mr import MRDamperActuator

__all__ = ["SemiActiveActuator", "MRDamperActuator"]
