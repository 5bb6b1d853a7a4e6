"""Optimisations that run the simulator: the clairvoyant bound, fuzzy tuning and MR-damper
identification (IPOPT, L-BFGS-B)."""
from ocp.optimize.bound import BoundError, BoundResult, clairvoyant_bound, damping_schedule, replay
from ocp.optimize.identify import IdentificationError, IdentificationResult, identify, identify_csv
from ocp.optimize.tuning import TuningResult, tune_fuzzy

__all__ = ["clairvoyant_bound", "BoundResult", "BoundError", "replay", "damping_schedule", "tune_fuzzy",
           "TuningResult", "identify", "identify_csv", "IdentificationResult",
           "IdentificationError"]
