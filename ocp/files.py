"""Files the tool writes: whole or not at all.

Every file the tool writes for a user — a CSV, a JSON, a figure, a table, a sweep's part,
an export's source — goes through :func:`replacing`: it is written to a temporary name in
the same folder, flushed to the disk, and renamed into place. A failure on the way (a
full disk, a read-only folder, Ctrl-C) leaves the old file, if any, as it was, removes the
temporary one and raises an ``OSError`` that names the file the user asked for.

What cannot be written whole is refused before anything is written: an empty name, a
folder, and a path that is not a regular file (``/dev/full``, ``/dev/stdout``, a FIFO):
renaming onto it would replace the device, and writing into it cannot be undone.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

__all__ = ["replacing", "checked_output", "write_text"]

#: the process's umask, read once (reading it means setting it, which threads must not race)
_UMASK = os.umask(0o022)
os.umask(_UMASK)


def checked_output(path) -> Path:
    """``path`` as a ``Path`` if a file can be written there whole, else an error.

    Raises
    ------
    ValueError
        An empty name, or a path that exists and is not a regular file.
    IsADirectoryError, FileNotFoundError
        ``path`` is a folder, or its folder does not exist (``filename`` names it).
    """
    if path is None or str(path).strip() == "":
        raise ValueError("an output file needs a name (got an empty one)")
    path = Path(path).expanduser()
    if path.is_dir():
        raise IsADirectoryError(21, "Is a directory", str(path))
    if path.exists() and not path.is_file():
        raise ValueError(f"cannot write {path}: not a regular file (the tool writes a file "
                         f"whole under a temporary name, then renames it into place)")
    if not path.parent.is_dir():
        raise FileNotFoundError(2, "No such directory", str(path.parent))
    return path


@contextlib.contextmanager
def replacing(path):
    """Write ``path`` whole or not at all: yield a temporary path beside it, then rename.

    Parameters
    ----------
    path : path-like
        The file to write (checked by :func:`checked_output`).

    Yields
    ------
    Path
        A temporary file in the same folder to write to; on a clean exit it is flushed to
        disk and renamed onto ``path`` (an existing file is replaced in one step).

    Raises
    ------
    OSError
        Writing, flushing or renaming failed; ``filename`` is ``path`` (the temporary file
        is removed). Any other exception inside the block also removes it.
    """
    path = checked_output(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    except OSError as exc:
        raise type(exc)(exc.errno, exc.strerror, str(path)) from None
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:  # the data on disk before the name points at it
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; a written file gets the usual mode
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if exc.filename in (None, str(tmp)):
            raise type(exc)(exc.errno, exc.strerror, str(path)) from None
        raise
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all (:func:`replacing`)."""
    with replacing(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
