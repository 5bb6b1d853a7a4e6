"""semiactive's toolkit: symbolic models turned into compiled closed loops, run, optimised
and compared.

The layers, bottom-up (each imports only from those below it):

* :mod:`ocp.integrators` — one-sample steps (exact zoh, RK4, Radau IIA, Rodas4);
* :mod:`ocp.codegen` — C generation and the content-hash cache;
* :mod:`ocp.sim` — plant ⊕ actuators ⊕ law ⊕ road assembled and run (:func:`simulate`);
* :mod:`ocp.optimize` — the clairvoyant bound, fuzzy tuning, MR-damper identification;
* :mod:`ocp.studies` — comparisons, the lag study, the thesis reproduction;
* :mod:`ocp.plots` (figures; no computing module imports it) and :mod:`ocp.cli`.
"""
from ocp.codegen import build, cache_directory
from ocp.integrators import get_integrator, integrator_names
from ocp.optimize import (BoundError, BoundResult, IdentificationError, IdentificationResult,
                          MultiStartBound, TuningResult, bound_from_starts, clairvoyant_bound,
                          damping_schedule, identify_csv, mr_bound, replay, tune_fuzzy)
from ocp.optimize.identify import identify
from ocp.sim import (MR_SUBSTEP, BatchResult, SimulationError, SimulationResult,
                     compute_metrics, hysteresis_loop, ride_cost_of, scipy_replay, simulate,
                     simulate_batch, track_force)
from ocp.studies import compare, comparison_table, gain_fraction, lag_study, reproduce

__all__ = ["simulate", "simulate_batch", "BatchResult", "SimulationResult", "SimulationError",
           "MR_SUBSTEP", "compute_metrics", "ride_cost_of", "hysteresis_loop", "track_force",
           "scipy_replay", "clairvoyant_bound", "bound_from_starts", "MultiStartBound",
           "mr_bound", "BoundResult", "BoundError", "damping_schedule", "replay",
           "tune_fuzzy", "TuningResult", "identify", "identify_csv", "IdentificationResult",
           "IdentificationError", "compare", "comparison_table", "gain_fraction", "lag_study",
           "reproduce", "build", "cache_directory", "get_integrator", "integrator_names"]
