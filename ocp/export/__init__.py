"""Generated code that leaves the machine: the controller and the plant as plain C99
(:func:`export_c`), and the loader that runs an export in our loop (:func:`load_export`)."""
from ocp.export.c99 import ExportResult, export_c
from ocp.export.loader import ExportedLoop, load_export

__all__ = ["export_c", "ExportResult", "load_export", "ExportedLoop"]
