"""Files the tool writes: whole or not at all.

Every file the tool writes for a user — a CSV, a JSON, a figure, a table, a sweep's part,
an export's source — goes through :func:`replacing`: it is written to a temporary name in
the same folder, flushed to the disk, and renamed into place. A failure on the way (a
full disk, a read-only folder, Ctrl-C) leaves the old file, if any, as it was, removes the
temporary one and raises an ``OSError`` that names the file the user asked for.

What cannot be written whole is refused before anything is written: an empty name, a
folder, and a path that is not a regular file (``/dev/full``, ``/dev/stdout``, a FIFO):
renaming onto it would replace the device, and writing into it cannot be undone. A
symbolic link the user names is followed (the file it names is replaced), and
:func:`checked_output` / :func:`checked_folder` tell before any work whether a file, or a
folder of files, can be written at all (a real probe: a file created and removed there).
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
from pathlib import Path

__all__ = ["replacing", "checked_output", "checked_folder", "write_text", "MANIFEST",
           "check_owned_folder", "write_owned_folder"]

#: the process's umask, read once (reading it means setting it, which threads must not race)
_UMASK = os.umask(0o022)
os.umask(_UMASK)


def _target(path) -> Path:
    """``path`` checked by :func:`checked_output`, without the probe."""
    if path is None or str(path).strip() == "":
        raise ValueError("an output file needs a name (got an empty one)")
    given = Path(path).expanduser()  # asked through any link, named as the user named it
    if given.is_dir():
        raise IsADirectoryError(21, "Is a directory", str(given))
    if given.exists() and not given.is_file():  # /dev/stdout (a link to a pipe), a FIFO
        raise ValueError(f"cannot write {given}: not a regular file (the tool writes a file "
                         f"whole under a temporary name, then renames it into place)")
    # the file the link names is written (renaming would replace the link)
    path = given.resolve() if given.is_symlink() else given
    if not path.parent.is_dir():
        raise FileNotFoundError(2, "No such directory", str(path.parent))
    return path


def _probe(folder: Path) -> None:
    """Create and remove a file in ``folder``: an ``OSError`` naming ``folder`` if it
    cannot take one (read-only, no permission, full inode table)."""
    try:
        fd, name = tempfile.mkstemp(prefix=".semiactive-probe.", dir=folder)
    except OSError as exc:
        raise type(exc)(exc.errno, exc.strerror, str(folder)) from None
    os.close(fd)
    os.unlink(name)


def checked_output(path) -> Path:
    """``path`` as a ``Path`` if a file can be written there whole, else an error.

    A symbolic link is followed: the file it names is the one written.

    Raises
    ------
    ValueError
        An empty name, or a path that exists and is not a regular file.
    OSError
        ``path`` is a folder (``IsADirectoryError``), its folder does not exist
        (``FileNotFoundError``) or cannot take a new file (``PermissionError``, a
        read-only file system...); ``filename`` names the path or the folder.
    """
    path = _target(path)
    _probe(path.parent)
    return path


def checked_folder(path) -> Path:
    """``path`` as a ``Path`` if files can be written into it: a folder, or a name that
    can be created as one (the nearest existing parent takes new entries).

    Raises
    ------
    ValueError
        An empty name.
    OSError
        ``path`` or a parent on the way exists and is not a folder (``NotADirectoryError``),
        or the folder that would hold it cannot take new entries; ``filename`` names it.
    """
    if path is None or str(path).strip() == "":
        raise ValueError("an output folder needs a name (got an empty one)")
    path = Path(path).expanduser()
    existing = next(p for p in (path, *path.parents) if p.exists() or p == p.parent)
    if not existing.is_dir():
        raise NotADirectoryError(20, "Not a directory", str(existing))
    _probe(existing)
    return path


@contextlib.contextmanager
def replacing(path):
    """Write ``path`` whole or not at all: yield a temporary path beside it, then rename.

    Parameters
    ----------
    path : path-like
        The file to write (checked as by :func:`checked_output`).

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
    path = _target(path)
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
        # mkstemp makes 0600: a replaced file keeps its mode, a new one gets the usual one
        os.chmod(tmp, path.stat().st_mode & 0o7777 if path.exists() else 0o666 & ~_UMASK)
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


# a folder of files the tool owns (an export) ---------------------------------------------

#: the record of what an export wrote, in its folder: ``{"files": {name: [sha256, ...]}}``
MANIFEST = ".semiactive-export.json"


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _recorded(folder: Path) -> dict:
    """``{name: [sha256, ...]}`` of the export in ``folder`` (``{}`` for a new or empty
    folder); ``ValueError`` for a folder that holds anything else."""
    if not folder.exists():
        return {}
    entries = sorted(p.name for p in folder.iterdir())
    manifest = folder / MANIFEST
    if not entries:
        return {}
    if MANIFEST not in entries:
        shown = ", ".join(entries[:5]) + (", ..." if len(entries) > 5 else "")
        raise ValueError(f"{folder} is not empty ({shown}) and holds no export (no {MANIFEST}); "
                         f"export into a new or empty folder")
    try:
        if manifest.is_symlink() or not manifest.is_file():
            raise ValueError("not a regular file")
        files = json.loads(manifest.read_text(encoding="utf-8"))["files"]
        if not all(isinstance(n, str) and n == Path(n).name and n not in ("", ".", "..", MANIFEST)
                   and isinstance(h, list) and all(isinstance(x, str) for x in h)
                   for n, h in files.items()):
            raise ValueError("a name or checksum is malformed")
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"{manifest} is not an export's record ({exc}); export into a new "
                         f"or empty folder") from None
    return files


def check_owned_folder(folder, names) -> dict:
    """Whether the files ``names`` can be written into ``folder``: it is new or empty, or
    holds an export of ours (its :data:`MANIFEST`) whose files are as it wrote them.

    A name the previous export did not write, a file changed since, or a symbolic link
    among the names is refused: nothing of the user's is overwritten, and no link is
    followed out of the folder. Files neither export names are left alone.

    Returns
    -------
    dict
        The previous export's record, ``{name: [sha256, ...]}`` (``{}`` if none).

    Raises
    ------
    ValueError
        The folder holds something else, or a file is refused (named).
    OSError
        The folder cannot be created or written (:func:`checked_folder`).
    """
    folder = checked_folder(folder)
    recorded = _recorded(folder)
    for name in sorted(set(names) | set(recorded)):
        path = folder / name
        if path.is_symlink():
            raise ValueError(f"{path} is a symbolic link; an export replaces only the files "
                             f"it wrote and follows no link (remove it, or choose another "
                             f"folder)")
        if not path.exists():
            continue
        if not path.is_file():
            raise ValueError(f"{path} is not a regular file; an export would replace it")
        if name not in recorded:
            raise ValueError(f"{path} was not written by the export in {folder}; it would be "
                             f"replaced (move it away, or choose another folder)")
        if _sha256(path) not in recorded[name]:
            raise ValueError(f"{path} was changed since it was exported; it would be replaced "
                             f"(move it away, or choose another folder)")
    return recorded


def write_owned_folder(folder, contents: dict) -> None:
    """Write the files ``{name: bytes}`` into ``folder`` (checked by
    :func:`check_owned_folder`), each whole, and record them in its :data:`MANIFEST`.

    Files of the previous export that ``contents`` does not name are removed. The record
    is written first with the old and the new checksum of every file, then with the new
    ones only, so that an export interrupted half-way is still recognised as ours.
    """
    folder = Path(folder).expanduser()
    recorded = check_owned_folder(folder, contents)
    new = {name: hashlib.sha256(data).hexdigest() for name, data in contents.items()}
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError as exc:  # a dangling link, or a file made since the check
        raise NotADirectoryError(20, "Not a directory", exc.filename) from None
    journal = {n: sorted(set(recorded.get(n, ())) | ({new[n]} if n in new else set()))
               for n in sorted(set(recorded) | set(new))}
    write_text(folder / MANIFEST, json.dumps({"files": journal}, indent=1) + "\n")
    for name, data in contents.items():
        with replacing(folder / name) as tmp:
            tmp.write_bytes(data)
    for name in set(recorded) - set(new):
        (folder / name).unlink(missing_ok=True)
    write_text(folder / MANIFEST,
               json.dumps({"files": {n: [h] for n, h in sorted(new.items())}}, indent=1) + "\n")
