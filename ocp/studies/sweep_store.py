"""Where a sweep keeps what has finished, so an interrupted sweep resumes.

Next to the table ``OUT`` (``.parquet`` or ``.csv``) a folder ``OUT.parts/`` holds
``sweep.json`` (the sweep's definition, :meth:`Sweep.to_dict`), a ``lock`` and, for each
finished task, its frame ``task-00012.parquet`` (its index in :meth:`Sweep.tasks`) and
beside it ``task-00012.json``: the part's SHA-256, its row count and the task it holds (a
hash of the task's configuration and roads). Each file is written whole
(:func:`ocp.files.replacing`), the part first: a part without its checksum is not trusted.

The same sweep run again keeps the parts that verify and runs the other tasks; a part
that does not — changed bytes, rows removed, another task's part copied over it, no
checksum — is removed and its task run again, with a one-line
:class:`DamagedPartWarning` naming it (as damaged entries of the compiled-code cache
are). A different sweep into the same ``OUT`` is refused rather than mixed, and so is a
second sweep while one is writing there (the ``lock``, held with ``flock`` until the
sweep ends or its process dies). When every task is done the parts are combined into
``OUT`` (written whole) and the folder is removed.
"""
from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import shutil
import warnings
from pathlib import Path

import pandas as pd

from ocp.files import checked_output, replacing, write_text

__all__ = ["PartStore", "DamagedPartWarning", "write_table", "read_table",
           "check_table_path", "TABLE_FORMATS"]

#: file name suffix -> format of the combined table
TABLE_FORMATS = {".parquet": "parquet", ".pq": "parquet", ".csv": "csv"}
_MANIFEST = "sweep.json"
_LOCK = "lock"
_VERSION = 1


class DamagedPartWarning(RuntimeWarning):
    """A kept part of an interrupted sweep did not verify; its task runs again."""


def _format(path: Path) -> str:
    try:
        return TABLE_FORMATS[path.suffix.lower()]
    except KeyError:
        raise ValueError(f"cannot write a table to {path.name}: use a name ending in "
                         f"{', '.join(TABLE_FORMATS)}") from None


def check_table_path(path) -> Path:
    """``path`` if a table can be written there (a known suffix; not a folder nor a device;
    in an existing folder), else ``ValueError``."""
    path = Path(path).expanduser()
    _format(path)
    try:
        return checked_output(path)
    except IsADirectoryError:
        raise ValueError(f"cannot write the table to {path}: it is a folder") from None
    except FileNotFoundError:
        raise ValueError(f"cannot write {path}: {path.parent} is not a folder") from None


def write_table(table: pd.DataFrame, path) -> None:
    """Write ``table`` to ``path`` (Parquet or CSV by suffix) whole or not at all
    (:func:`ocp.files.replacing`). CSV floats are written shortest-exact
    (:func:`read_table` reads them back bit for bit)."""
    path = Path(path)
    kind = _format(path)
    with replacing(path) as tmp:
        if kind == "parquet":
            table.to_parquet(tmp, index=False)
        else:
            table.to_csv(tmp, index=False)


def read_table(path) -> pd.DataFrame:
    """A table written by :func:`write_table` (CSV floats parsed round-trip exact)."""
    path = Path(path)
    if _format(path) == "parquet":
        return pd.read_parquet(path)
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    return pd.read_csv(path, **exact)  # pandas 3 parses round-trip by default


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _task_key(task) -> str:
    """What a task is, as a hash: its index, configuration and roads (their reprs: floats
    shortest round-trip)."""
    identity = (task.index, task.configuration, task.roads)
    return hashlib.sha256(repr(identity).encode()).hexdigest()


def _is_at(fh, path: Path) -> bool:
    """Whether the open file ``fh`` is the one at ``path`` (not removed, nor replaced)."""
    try:
        return os.path.samestat(os.fstat(fh.fileno()), os.stat(path))
    except FileNotFoundError:
        return False


class PartStore:
    """The parts of one sweep written into ``OUT.parts/``; a context manager that releases
    the folder's lock on exit.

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
        self._lock = None  # the open lock file while this store holds it

    def open(self, tasks) -> dict:
        """Lock the folder (creating it, or checking the one there) and read the kept
        parts of ``tasks`` that verify.

        Returns
        -------
        dict
            Task index -> its frame, for each part that verifies (the others are removed,
            each with a :class:`DamagedPartWarning`).

        Raises
        ------
        ValueError
            Another sweep is writing into the folder, or it holds the parts of another
            sweep, or it cannot be created or written.
        """
        check_table_path(self.out)
        created = not self.directory.exists()
        try:
            self._take_lock()
            self._check_manifest()
        except OSError as exc:
            self.close()
            if created:
                shutil.rmtree(self.directory, ignore_errors=True)
            raise ValueError(f"cannot write the sweep's parts into {self.directory}: "
                             f"{exc.strerror or exc}") from None
        except BaseException:
            self.close()
            raise
        return {t.index: frame for t in tasks if (frame := self._verified(t)) is not None}

    def _take_lock(self) -> None:
        """Hold ``lock`` (``flock``, released by the kernel if this process dies) and write
        this process's id in it; ``ValueError`` naming the holder if another has it."""
        path = self.directory / _LOCK
        while self._lock is None:
            self.directory.mkdir(exist_ok=True)
            fh = open(path, "a+")
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                fh.seek(0)
                holder = fh.read().strip() or "unknown"
                fh.close()
                raise ValueError(f"another sweep is writing {self.out} (pid {holder}); wait "
                                 f"for it to end, or stop it") from None
            except BaseException:
                fh.close()
                raise
            if not _is_at(fh, path):  # a sweep ending between the open and the flock
                fh.close()            # removed the folder: make it again
                continue
            fh.truncate(0)
            fh.write(str(os.getpid()))
            fh.flush()
            self._lock = fh

    def _check_manifest(self) -> None:
        manifest = self.directory / _MANIFEST
        text = json.dumps(self.definition, indent=1, sort_keys=True)
        if not manifest.exists():
            write_text(manifest, text)
        elif json.loads(manifest.read_text()) != json.loads(text):
            raise ValueError(f"{self.directory} holds the parts of another sweep; run that "
                             f"sweep again to finish it, or remove the folder")

    def path(self, index: int) -> Path:
        """The part file of task ``index``."""
        return self.directory / f"task-{index:05d}.parquet"

    def _checksum(self, index: int) -> Path:
        return self.path(index).with_suffix(".json")

    def write(self, task, frame: pd.DataFrame) -> None:
        """Keep a finished task's frame, then its checksum, row count and identity."""
        with replacing(self.path(task.index)) as tmp:
            frame.to_parquet(tmp, index=False)
            digest = _digest(tmp)
        write_text(self._checksum(task.index), json.dumps(
            {"sha256": digest, "rows": len(frame), "task": _task_key(task)}))

    def _verified(self, task) -> pd.DataFrame | None:
        """The kept frame of ``task`` if its part verifies; else None (the part, if any,
        removed with a warning naming it)."""
        part, checksum = self.path(task.index), self._checksum(task.index)
        if not part.exists():
            return None
        frame, reason = self._read(task, part, checksum)
        if frame is None:
            warnings.warn_explicit(  # lineno 0: one line, no source line under it
                f"the sweep's part {part} {reason}; running its task again",
                DamagedPartWarning, filename=__file__, lineno=0, module=__name__)
            for path in (part, checksum):
                path.unlink(missing_ok=True)
        return frame

    def _read(self, task, part: Path, checksum: Path):
        """``(frame, None)``, or ``(None, why the part is not trusted)``."""
        try:
            kept = json.loads(checksum.read_text())
            expected = (kept["sha256"], kept["rows"], kept["task"])
        except FileNotFoundError:
            return None, "has no checksum beside it (the sweep stopped while keeping it)"
        except (OSError, ValueError, KeyError, TypeError):
            return None, f"has a damaged checksum file {checksum.name}"
        if expected[2] != _task_key(task):
            return None, "holds another task's runs"
        try:
            if _digest(part) != expected[0]:
                return None, ("is damaged (its SHA-256 differs from the one kept beside it: "
                              "bytes changed, rows removed or another part copied over it)")
            frame = pd.read_parquet(part)
        except (OSError, ValueError) as exc:
            return None, f"cannot be read ({exc})"
        if not len(frame) == expected[1] == len(task.roads):
            return None, f"holds {len(frame)} runs, not its task's {len(task.roads)}"
        return frame, None

    def finish(self, table: pd.DataFrame) -> None:
        """Write the combined table to ``out``, remove the parts and release the lock."""
        write_table(table, self.out)
        shutil.rmtree(self.directory)
        self.close()

    def close(self) -> None:
        """Release the folder's lock (if held)."""
        if self._lock is not None:
            with contextlib.suppress(OSError):
                self._lock.close()  # closing the file releases the flock
            self._lock = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
