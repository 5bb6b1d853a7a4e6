"""Studies over many runs: controller comparison, actuator lag, the thesis reproduction."""
from ocp.studies.compare import TABLE_METRICS, compare, comparison_table, metric_value
from ocp.studies.lag import lag_study
from ocp.studies.reproduce import Reproduction, reproduce

__all__ = ["compare", "comparison_table", "metric_value", "TABLE_METRICS", "lag_study",
           "reproduce", "Reproduction"]
