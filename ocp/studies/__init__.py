"""Studies over many runs: controller comparison, actuator lag, the thesis reproduction, and
sweeps (grids of controllers, settings and ISO roads on a local or Dask backend, with their
comfort / road-holding Pareto front)."""
from ocp.studies.backends import BACKENDS, DaskBackend, LocalBackend
from ocp.studies.compare import TABLE_METRICS, compare, comparison_table, gain_fraction
from ocp.studies.lag import lag_study
from ocp.studies.pareto import bound_points, non_dominated, pareto_points
from ocp.studies.reproduce import Reproduction, reproduce
from ocp.studies.sweep import run_sweep
from ocp.studies.sweep_plan import Sweep
from ocp.studies.thesis import THESIS

__all__ = ["compare", "comparison_table", "gain_fraction", "TABLE_METRICS", "lag_study",
           "reproduce", "Reproduction", "THESIS", "Sweep", "run_sweep", "pareto_points",
           "non_dominated", "bound_points", "LocalBackend", "DaskBackend", "BACKENDS"]
