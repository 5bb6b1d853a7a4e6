"""Studies over many runs: controller comparison, actuator lag, the thesis reproduction."""
from ocp.studies.compare import TABLE_METRICS, compare, comparison_table, gain_fraction
from ocp.studies.lag import lag_study
from ocp.studies.reproduce import Reproduction, reproduce
from ocp.studies.thesis import THESIS

__all__ = ["compare", "comparison_table", "gain_fraction", "TABLE_METRICS", "lag_study",
           "reproduce", "Reproduction", "THESIS"]
