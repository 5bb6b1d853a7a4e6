"""Run an export (:func:`ocp.export.c99.export_c`) in our loop: its sources compiled into a
shared library (cached like every other), its two steps called through ctypes.

The loop is the one ``main.c`` runs — controller step, command held, plant step — driven
from Python, so the exported code is tested against the simulation it came from.
"""
from __future__ import annotations

import ctypes
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ocp.codegen.cache import compile_cached

__all__ = ["ExportedLoop", "load_export"]

_P = ctypes.POINTER(ctypes.c_double)


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(_P)


@dataclass
class ExportedLoop:
    """The exported controller and plant, loaded (:func:`load_export`)."""

    library: Path
    prefix: str
    sizes: dict
    dt: float
    _lib: ctypes.CDLL

    def run(self, w, X0=None) -> dict:
        """The closed loop over the road samples ``w`` (``n + 1`` rows, one height per
        wheel): from the plant at rest on ``w[0]`` (``<p>_plant_init``) or from
        ``X0 = [x; a]``. Returns ``x``, ``a``, ``u_demand``, ``command``, ``u``, ``y`` per
        sample ((n, ·) arrays)."""
        s, lib, p = self.sizes, self._lib, self.prefix
        w = np.ascontiguousarray(w, dtype=float).reshape(-1, s["nw"])
        n = w.shape[0] - 1
        X = np.empty(s["nx"] + s["na"])
        if X0 is None:
            getattr(lib, f"{p}_plant_init")(_ptr(X), _ptr(w[0]))
        else:
            X[:] = np.asarray(X0, dtype=float).reshape(-1)
        state = (ctypes.c_double * max(s["nc"], 1))()
        getattr(lib, f"{p}_controller_init")(state)
        out = {k: np.empty((n, m)) for k, m in (("x", s["nx"]), ("a", s["na"]),
                                                 ("u_demand", s["nu"]), ("command", s["nu"]),
                                                 ("u", s["nu"]), ("y", s["ny"]))}
        ud, cmd, y, u = (np.empty(s[k]) for k in ("nu", "nu", "ny", "nu"))
        ctrl, plant = getattr(lib, f"{p}_controller_step"), getattr(lib, f"{p}_plant_step")
        a_ptr = X[s["nx"]:].ctypes.data_as(_P) if s["na"] else _ptr(X)
        for k in range(n):
            out["x"][k], out["a"][k] = X[:s["nx"]], X[s["nx"]:]
            if ctrl(state, _ptr(X), a_ptr, _ptr(w[k]), _ptr(ud), _ptr(cmd)) or \
                    plant(_ptr(X), _ptr(cmd), _ptr(w[k]), _ptr(w[k + 1]), _ptr(y), _ptr(u)):
                raise RuntimeError(f"the exported step failed at sample {k}")
            out["u_demand"][k], out["command"][k], out["u"][k], out["y"][k] = ud, cmd, u, y
        return out


def load_export(export, *, cache_dir=None, compiler=None) -> ExportedLoop:
    """Compile an export's sources (``<p>.c``, ``<p>_model.c``) into a shared library in
    the cache (keyed by their contents) and load it.

    Raises
    ------
    ocp.codegen.BuildError
        The library cannot be loaded; RuntimeError when there is no C compiler or the
        sources do not compile (an export is C: it needs a compiler).
    """
    d, p = Path(export.directory), export.prefix
    sources = [d / f"{p}.c", d / f"{p}_model.c"]
    headers = [d / f"{p}.h", d / f"{p}_model.h"]
    key = b"\0".join(f.read_bytes() for f in sources + headers)

    def write(directory: Path) -> Path:
        for f in sources[1:] + headers:
            shutil.copy(f, directory / f.name)
        unity = directory / f"{p}_export.c"
        unity.write_text(f'#include "{p}.c"\n#include "{p}_model.c"\n')
        shutil.copy(sources[0], directory / sources[0].name)
        return unity

    def load(library: Path):
        try:
            lib = ctypes.CDLL(str(library))
            for name in ("controller_step", "plant_step", "plant_init", "controller_init"):
                getattr(lib, f"{p}_{name}")
        except (OSError, AttributeError) as exc:
            return None, str(exc).splitlines()[0]
        lib[f"{p}_controller_step"].argtypes = [ctypes.c_void_p, _P, _P, _P, _P, _P]
        lib[f"{p}_plant_step"].argtypes = [_P, _P, _P, _P, _P, _P]
        lib[f"{p}_plant_init"].argtypes = [_P, _P]
        lib[f"{p}_controller_init"].argtypes = [ctypes.c_void_p]
        return lib, None

    lib, library, _, note = compile_cached(
        f"{p}_export", key, write, load, cache_dir=cache_dir, compiler=compiler,
        flags=("-std=c99", "-O2", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math"))
    if lib is None:
        raise RuntimeError(f"the export cannot be compiled: {note}")
    return ExportedLoop(library=library, prefix=p, sizes=dict(export.sizes), dt=export.dt,
                        _lib=lib)
