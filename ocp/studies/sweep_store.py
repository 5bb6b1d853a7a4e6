"""Where a sweep keeps what has finished, so an interrupted sweep resumes.

Next to the table ``OUT`` (``.parquet`` or ``.csv``) a folder ``OUT.parts/`` holds
``sweep.json`` (the sweep's definition, :meth:`Sweep.to_dict`) and one Parquet file per
finished task, ``task-00012.parquet`` (its index in :meth:`Sweep.tasks`), each written to a
temporary name and renamed (a killed sweep never leaves half a part). The same sweep run
again skips the tasks whose part exists; a different sweep into the same ``OUT`` is refused
rather than mixed. When every task is done the parts are combined into ``OUT`` (written
the same way) and the folder is removed.
"""
from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

import pandas as pd

__all__ = ["PartStore", "write_table", "read_table", "check_table_path", "TABLE_FORMATS"]

#: file name suffix -> format of the combined table
TABLE_FORMATS = {".parquet": "parquet", ".pq": "parquet", ".csv": "csv"}
_MANIFEST = "sweep.json"
_PART = re.compile(r"task-(\d{5,})\.parquet")
_VERSION = 1


def _format(path: Path) -> str:
    try:
        return TABLE_FORMATS[path.suffix.lower()]
    except KeyError:
        raise ValueError(f"cannot write a table to {path.name}: use a name ending in "
                         f"{', '.join(TABLE_FORMATS)}") from None


def check_table_path(path) -> Path:
    """``path`` if a table can be written there (a known suffix, an existing folder), else
    ``ValueError``."""
    path = Path(path).expanduser()
    _format(path)
    if not path.parent.is_dir():
        raise ValueError(f"cannot write {path}: {path.parent} is not a folder")
    return path


def write_table(table: pd.DataFrame, path) -> None:
    """Write ``table`` to ``path`` (Parquet or CSV by suffix) atomically (temp + rename).
    CSV floats are written shortest-exact (:func:`read_table` reads them back bit for bit)."""
    path = Path(path)
    kind = _format(path)
    partial = path.with_name(f".{path.name}.partial")
    if kind == "parquet":
        table.to_parquet(partial, index=False)
    else:
        table.to_csv(partial, index=False)
    os.replace(partial, path)


def read_table(path) -> pd.DataFrame:
    """A table written by :func:`write_table` (CSV floats parsed round-trip exact)."""
    path = Path(path)
    if _format(path) == "parquet":
        return pd.read_parquet(path)
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    return pd.read_csv(path, **exact)  # pandas 3 parses round-trip by default


class PartStore:
    """The parts of one sweep written into ``OUT.parts/``.

    Parameters
    ----------
    out : path
        The combined table (``.parquet``, ``.pq`` or ``.csv``).
    definition : dict
        The sweep's definition (:meth:`Sweep.to_dict`); parts left by another raise.
    """

    def __init__(self, out, definition: dict):
        self.out = Path(out).expanduser()
        _format(self.out)
        self.directory = self.out.with_name(self.out.name + ".parts")
        self.definition = {"version": _VERSION, "sweep": definition}

    def open(self) -> set:
        """Create the folder (or check the one there) and return the finished task indices.

        Raises
        ------
        ValueError
            The folder holds parts of another sweep, or cannot be created or written.
        """
        check_table_path(self.out)
        manifest = self.directory / _MANIFEST
        text = json.dumps(self.definition, indent=1, sort_keys=True)
        try:
            if manifest.exists():
                if json.loads(manifest.read_text()) != json.loads(text):
                    raise ValueError(f"{self.directory} holds the parts of another sweep; "
                                     f"run that sweep again to finish it, or remove the folder")
            else:
                self.directory.mkdir(exist_ok=True)
                partial = manifest.with_name(manifest.name + ".partial")
                partial.write_text(text)
                os.replace(partial, manifest)
        except OSError as exc:
            raise ValueError(f"cannot write the sweep's parts into {self.directory}: "
                             f"{exc.strerror or exc}") from None
        return {int(m.group(1)) for p in self.directory.iterdir()
                if (m := _PART.fullmatch(p.name))}

    def path(self, index: int) -> Path:
        """The part file of task ``index``."""
        return self.directory / f"task-{index:05d}.parquet"

    def write(self, index: int, frame: pd.DataFrame) -> None:
        """Keep a finished task's frame."""
        write_table(frame, self.path(index))

    def read(self, index: int) -> pd.DataFrame:
        """A finished task's frame."""
        return pd.read_parquet(self.path(index))

    def finish(self, table: pd.DataFrame) -> None:
        """Write the combined table to ``out`` and remove the parts."""
        write_table(table, self.out)
        shutil.rmtree(self.directory)
