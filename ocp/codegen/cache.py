"""C code generation of CasADi functions, compiled once and cached by content hash.

:func:`compile_cached` is the cache itself — any C source, keyed by what determines it,
compiled once, checked and loaded by the caller's loader (``casadi.external`` here, ctypes
for the closed-loop kernel of :mod:`ocp.codegen.kernel`).

:func:`build` generates C for a function (CasADi ``CodeGenerator``), compiles it with
the system C compiler into a shared library and loads it back (``casadi.external``).
The library is stored in a per-user cache directory under a key that hashes the
generated source (a deterministic image of the expression graph), the compiler's
identity, the flags and the CasADi version (:func:`build_cached` takes the content to
hash explicitly, so a long-horizon graph is not even built on a cache hit): an unchanged
model is never rebuilt and a changed one never reuses a stale binary. Nothing is written
to the working directory.

Without a C compiler (or if compilation fails) the function runs in the CasADi
virtual machine instead, with a warning; the :class:`Build` says which backend ran.

Each library is stored with the SHA-256 of its bytes (``<library>.sha256``). A cached
library that does not match it (truncated, overwritten) or cannot be loaded (built
for another ABI) is rebuilt once, with a ``RuntimeWarning`` naming the file: a truncated
library must never reach the dynamic loader, which does not fail on it but crashes the
process (SIGBUS). If the rebuilt library cannot be loaded either, :class:`BuildError`
says so (the compiler makes libraries this process cannot load: a broken toolchain, not
something to hide behind the slower VM).

The flags keep IEEE semantics (``-ffp-contract=off``: no fused multiply-add) so the
compiled result equals the virtual machine's bit for bit.
"""
from __future__ import annotations

import contextlib
import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import casadi as ca
import platformdirs

__all__ = ["Build", "BuildError", "build", "build_cached", "compile_cached", "generated_source",
           "cache_directory", "find_compiler", "DEFAULT_FLAGS", "CACHE_ENV"]

CACHE_ENV = "SEMIACTIVE_CACHE"
#: IEEE semantics kept (no contraction, no fast math: the VM's results bit for bit);
#: ``-fno-semantic-interposition`` lets the compiler inline the generated helpers
#: (``casadi_fmin`` …) that a shared library would otherwise call through the PLT
DEFAULT_FLAGS = ("-O2", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math",
                 "-fno-semantic-interposition")
_COMPILERS = ("cc", "gcc", "clang")


class BuildError(RuntimeError):
    """Generated code could not be compiled (``backend="c"``) or its library loaded."""


@dataclass(frozen=True)
class Build:
    """A function ready to evaluate, and how it was obtained.

    Attributes
    ----------
    function : casadi.Function
        The compiled library's function, or the original one on the ``vm`` backend.
    backend : str
        ``"c"`` (compiled shared library) or ``"vm"`` (CasADi virtual machine).
    cache_hit : bool
        True when the library was found in the cache (no compilation).
    seconds : float
        Wall time of code generation + compilation (or cache lookup) [s].
    path : Path or None
        The shared library.
    note : str
        Why the virtual machine was used, if it was.
    """

    function: ca.Function
    backend: str
    cache_hit: bool
    seconds: float
    path: Path | None = None
    note: str = ""


def cache_directory(cache_dir: str | os.PathLike | None = None) -> Path:
    """The cache directory: the argument, else ``$SEMIACTIVE_CACHE``, else the user cache."""
    chosen = cache_dir or os.environ.get(CACHE_ENV) or platformdirs.user_cache_dir("semiactive")
    try:
        path = Path(chosen).expanduser().resolve()
    except RuntimeError:  # "~user/..." of a user with no home
        raise ValueError(f"cannot use the cache directory {chosen}: its home directory "
                         f"cannot be determined") from None
    if path.exists() and not path.is_dir():  # mkdir would say "File exists"
        raise NotADirectoryError(20, "Not a directory", str(path))
    path.mkdir(parents=True, exist_ok=True)
    return path


@contextlib.contextmanager
def _naming(root: Path):
    """An ``OSError`` without a file name in the block (a full disk while the compiler or
    CasADi writes) is raised again naming the cache directory ``root``."""
    try:
        yield
    except OSError as exc:
        if exc.filename is None:
            raise type(exc)(exc.errno, exc.strerror, str(root)) from None
        raise


def find_compiler(compiler: str | None = None) -> str | None:
    """Absolute path of ``compiler`` (or the first of cc, gcc, clang on PATH), or None."""
    for candidate in ([compiler] if compiler else _COMPILERS):
        found = shutil.which(candidate)
        if found:
            return found
    return None


@lru_cache(maxsize=None)
def _compiler_identity(compiler: str) -> str:
    out = subprocess.run([compiler, "--version"], capture_output=True, text=True, check=False)
    return f"{compiler}\n{out.stdout.strip()}"


def _generate_source(f: ca.Function, workdir: Path) -> Path:
    cg = ca.CodeGenerator(f"{f.name()}.c", {"with_header": False})
    cg.add(f)
    cg.generate(str(workdir) + os.sep)
    return workdir / f"{f.name()}.c"


def generated_source(f: ca.Function) -> bytes:
    """The C source CasADi generates for ``f``: a deterministic image of its graph."""
    with tempfile.TemporaryDirectory(prefix="semiactive-src-") as tmp:
        return _generate_source(f, Path(tmp)).read_bytes()


def _vm(f: ca.Function, start: float, note: str) -> Build:
    warnings.warn(f"{note}; running {f.name()} in the CasADi virtual machine (same results, "
                  "slower)", RuntimeWarning, stacklevel=3)
    return Build(f, "vm", False, time.perf_counter() - start, None, note)


class _Status:
    """A one-line status on stderr while a library is built, erased afterwards; only
    when ``enabled`` and stderr is a terminal (never in a pipe or a log)."""

    def __init__(self, message: str, enabled: bool):
        stream = sys.stderr
        self._stream = stream if enabled and getattr(stream, "isatty", lambda: False)() else None
        self._message = message

    def __enter__(self):
        if self._stream is not None:
            self._stream.write(f"{self._message}\u2026")
            self._stream.flush()
        return self

    def __exit__(self, *exc):
        if self._stream is not None:
            self._stream.write("\r\x1b[K")  # back to the line's start, erase it
            self._stream.flush()
        return False


def _load_error(exc: Exception, library: Path) -> str:
    """The loader's reason in one line, out of CasADi's 30-line message."""
    text = str(exc)
    found = re.search(rf"Error code: {re.escape(str(library))}: (.*)", text)
    if found:
        return found.group(1).strip()
    found = re.search(r"(Could not find any function/symbol[^.]*)", text)
    if found:
        return found.group(1).strip()
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return lines[-1] if lines else type(exc).__name__


def _load(name: str, library: Path):
    """``(function, None)`` from the library, or ``(None, reason)`` if it cannot be loaded."""
    try:
        return ca.external(name, str(library)), None
    except RuntimeError as exc:
        return None, _load_error(exc, library)


def _checksum_path(library: Path) -> Path:
    return library.with_name(library.name + ".sha256")


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _load_cached(library: Path, load):
    """``load(library)`` of a cached library, after checking it is the file that was built:
    the dynamic loader does not fail cleanly on a truncated library, it crashes the
    process (SIGBUS), so a damaged file must never reach it."""
    try:
        expected = _checksum_path(library).read_text().strip()
    except OSError:
        return None, "has no checksum (written by an older version, or being replaced)"
    try:
        if _digest(library) != expected:
            return None, "is damaged (truncated or overwritten: its checksum differs)"
    except OSError as exc:
        return None, f"cannot be read ({exc.strerror})"
    loaded, reason = load(library)
    return loaded, None if loaded is not None else f"cannot be loaded ({reason})"


def compile_cached(name: str, key_material: bytes, write_source, load, *,
                   cache_dir=None, compiler: str | None = None, flags: tuple = DEFAULT_FLAGS,
                   progress: bool = False, libraries: tuple = ("-lm",)):
    """The cached library of C source keyed by ``key_material``, compiled on a miss, loaded.

    Parameters
    ----------
    name : str
        Names the library (``<name>_<key>.so``).
    key_material : bytes
        Content that determines the source (the key hashes it with the compiler's
        identity, the flags and the CasADi version).
    write_source : callable
        ``write_source(directory) -> Path`` of the C file; called only on a miss.
    load : callable
        ``load(library) -> (object, None)`` or ``(None, reason)``.
    cache_dir, compiler, flags, progress
        As :func:`build_cached`.
    libraries : tuple of str
        Link flags after the source.

    Returns
    -------
    (object, library, cache_hit, note)
        The loaded object, the library and whether it came from the cache; or
        ``(None, None, False, note)`` when there is no compiler or the compilation failed
        (``note`` says why; the caller chooses a fallback).

    Raises
    ------
    BuildError
        A freshly compiled library cannot be loaded (a cached one that cannot be loaded
        is rebuilt once, with a ``RuntimeWarning`` naming it).
    """
    cc = find_compiler(compiler)
    if cc is None:
        return None, None, False, f"no C compiler found ({compiler or ', '.join(_COMPILERS)})"
    root = cache_directory(cache_dir)
    key = hashlib.sha256(b"\0".join([
        name.encode(), key_material, _compiler_identity(cc).encode(), " ".join(flags).encode(),
        " ".join(libraries).encode(), ca.__version__.encode()])).hexdigest()[:20]
    library = root / f"{name}_{key}.so"
    if library.exists():
        loaded, reason = _load_cached(library, load)
        if loaded is not None:
            return loaded, library, True, ""
        warnings.warn(f"the cached library {library} {reason}; rebuilding it",
                      RuntimeWarning, stacklevel=3)
        library.unlink(missing_ok=True)
    with _Status(f"compiling {name} to C (once: it is cached in {root})", progress), \
            _naming(root), tempfile.TemporaryDirectory(dir=root, prefix="build-") as tmp:
        source = write_source(Path(tmp))
        partial = Path(tmp) / library.name
        proc = subprocess.run([cc, *flags, str(source), "-o", str(partial), *libraries],
                              capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            return None, None, False, f"C compilation failed: {proc.stderr.strip()[:500]}"
        digest = _checksum_path(partial)
        digest.write_text(_digest(partial))
        # checksum first: a reader never finds a new library without its checksum;
        # each replace is atomic, so concurrent builders never see half a file
        os.replace(digest, _checksum_path(library))
        os.replace(partial, library)
    loaded, reason = load(library)
    if loaded is None:
        for path in (library, _checksum_path(library)):  # never leave an unloadable entry
            path.unlink(missing_ok=True)
        raise BuildError(f"the library {cc} just compiled cannot be loaded ({reason}): "
                         f"{library}; use backend='vm' or another compiler")
    return loaded, library, False, ""


def build(f: ca.Function, **options) -> Build:
    """Compile ``f`` to C and load it, reusing the cached library when nothing changed.

    Parameters
    ----------
    f : casadi.Function
        Function to compile; its name names the library.
    **options
        ``backend``, ``cache_dir``, ``compiler``, ``flags``, ``progress`` of
        :func:`build_cached`.
    """
    return build_cached(f.name(), generated_source(f), lambda: f, **options)


def build_cached(name: str, key_material: bytes, make, *, backend: str = "auto",
                 cache_dir=None, compiler: str | None = None,
                 flags: tuple = DEFAULT_FLAGS, progress: bool = False) -> Build:
    """Load the library keyed by ``key_material``, or build it from ``make()`` first.

    ``make`` is called only on a cache miss (or for the VM backend), so an expensive
    graph — a ``mapaccum`` over a long horizon — is not even constructed on a hit;
    ``key_material`` must determine ``make()``'s result (e.g. the generated source of
    the one-step function and the horizon length).

    Parameters
    ----------
    name : str
        Name of the function ``make()`` returns; names the library.
    key_material : bytes
        Content that determines the function.
    make : callable
        ``make() -> casadi.Function``.
    backend : {"auto", "c", "vm"}
        ``"auto"`` compiles when a compiler exists, else falls back to the VM with a
        warning; ``"c"`` raises instead of falling back; ``"vm"`` never compiles.
    cache_dir : path-like, optional
        Overrides ``$SEMIACTIVE_CACHE`` and the per-user cache directory.
    compiler : str, optional
        C compiler command; default the first of cc, gcc, clang on PATH.
    flags : tuple of str
        Compiler flags, part of the cache key.
    progress : bool
        While building (a cache miss), show a one-line status on stderr if it is a
        terminal: the first build of a long horizon can take seconds.

    Raises
    ------
    BuildError
        ``backend="c"`` and no compiler or a failed compilation; or a library that
        cannot be loaded even when freshly built (a cached one that cannot be loaded is
        rebuilt once, with a ``RuntimeWarning`` naming it).
    """
    if backend not in ("auto", "c", "vm"):
        raise ValueError(f"backend must be 'auto', 'c' or 'vm', got {backend!r}")
    start = time.perf_counter()
    if backend == "vm":
        return Build(make(), "vm", False, time.perf_counter() - start, None,
                     "virtual machine requested")
    made = []

    def write_source(directory: Path) -> Path:
        made.append(make())
        return _generate_source(made[0], directory)

    compiled, library, hit, note = compile_cached(
        name, key_material, write_source, lambda lib: _load(name, lib), cache_dir=cache_dir,
        compiler=compiler, flags=flags, progress=progress)
    if compiled is None:
        if backend == "c":
            raise BuildError(note)
        return _vm(made[0] if made else make(), start, note)
    return Build(compiled, "c", hit, time.perf_counter() - start, library)
