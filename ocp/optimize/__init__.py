"""Optimisations that run the simulator: the clairvoyant bound, fuzzy tuning and MR-damper
identification (IPOPT, L-BFGS-B). ``identify`` itself is the subpackage
:mod:`ocp.optimize.identify` (its function is ``ocp.optimize.identify.identify``)."""
from ocp.optimize.bound import (BoundError, BoundResult, MultiStartBound, bound_from_starts,
                                clairvoyant_bound, damping_schedule, replay)
from ocp.optimize.identify import IdentificationError, IdentificationResult, identify_csv
from ocp.optimize.mr_bound import mr_bound
from ocp.optimize.tuning import TuningResult, tune_fuzzy

__all__ = ["clairvoyant_bound", "BoundResult", "BoundError", "replay", "damping_schedule",
           "bound_from_starts", "MultiStartBound", "mr_bound", "tune_fuzzy", "TuningResult",
           "identify_csv", "IdentificationResult", "IdentificationError"]
