"""Simulation: plant ⊕ actuators ⊕ law ⊕ road assembled, compiled and run; results,
metrics, MR-damper hysteresis loops and a scipy replay."""
from ocp.sim.damper import ForceTracking, HysteresisLoop, hysteresis_loop, track_force
from ocp.sim.metrics import compute_metrics, ride_cost_of
from ocp.sim.reference import ReplayResult, scipy_replay
from ocp.sim.result import SimulationResult
from ocp.sim.batch import BatchError, BatchResult, simulate_batch
from ocp.sim.checks import MR_SUBSTEP
from ocp.sim.simulate import SimulationError, simulate

__all__ = ["simulate", "simulate_batch", "BatchResult", "BatchError", "SimulationError", "SimulationResult", "MR_SUBSTEP", "compute_metrics",
           "ride_cost_of", "hysteresis_loop", "HysteresisLoop", "track_force", "ForceTracking",
           "scipy_replay", "ReplayResult"]
