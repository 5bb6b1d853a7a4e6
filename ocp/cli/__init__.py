"""The ``semiactive`` command line: ``simulate``, ``compare``, ``bound``, ``damper``,
``identify``, ``reproduce`` and ``codegen``.

Exit status and what goes to stderr:

* **0** — done.
* **2, bad input** — one line ``semiactive: error: …``: an argument argparse rejects; a
  ``ValueError`` (every check of the models, controllers and simulator raises one,
  including a run whose arrays would not fit in memory); an option that would be ignored
  (``--voltage`` for a damper without a voltage input, ``--seed`` for a non-ISO road…);
  a file the user named that cannot be read or written (``FileNotFoundError``,
  ``IsADirectoryError``, ``NotADirectoryError``, ``PermissionError`` on DATA.csv,
  ``--out``, ``--plot``, ``--cache-dir``).
* **1, internal failure** — one line ``semiactive: internal error while <step>: …``
  naming what was being done; ``--debug`` prints the traceback first. This covers
  generated code that could not be compiled or loaded (``BuildError``), IPOPT failing
  (``BoundError``, ``IdentificationError``), a run that went non-finite
  (``SimulationError``) and anything unexpected. ``SimulationError`` is not bad input:
  every input the checks accept (parameter signs, Nyquist, the integrator's stability
  at the step) is meant to simulate, so a non-finite run says that a check or a control
  law is wrong — nothing the user could correct in the arguments they typed — and it
  deserves the traceback and a report.
* **130** — interrupted (Ctrl-C); **141** — stdout closed early (``| head``), silently.
"""
from __future__ import annotations

import os
import sys
import traceback
from pathlib import Path

from ocp.cli.commands import COMMANDS, Step
from ocp.cli.parser import DEFAULT_COMPARE_PLOT, build_parser
from ocp.codegen import CACHE_ENV, BuildError
from ocp.optimize.bound import BoundError
from ocp.optimize.identify import IdentificationError
from ocp.sim.simulate import SimulationError

__all__ = ["main", "build_parser"]

#: what an internal failure of each kind was doing (else the command's current step)
_FAILING_STEP = {BuildError: "compiling generated C code", SimulationError: "simulating",
                 BoundError: "solving the clairvoyant bound",
                 IdentificationError: "identifying the damper parameters"}
#: file errors that are the user's when they concern a path the user named
_PATH_ERRORS = (FileNotFoundError, IsADirectoryError, NotADirectoryError, PermissionError)


def _one_line(exc: BaseException) -> str:
    """The exception's message on one line (CasADi's span dozens), at most 500 characters."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 500 else text[:499] + "\u2026"


def _user_paths(args):
    """``(files, folders)`` the user named: DATA.csv, --out, --plot; --cache-dir or
    ``$SEMIACTIVE_CACHE``."""
    files = [getattr(args, k, None) for k in ("data", "out", "plot")]
    if args.command == "codegen":  # --out is a folder there
        return [], [Path(args.out).expanduser().resolve()]
    if args.command == "compare":
        files.append(args.plot or DEFAULT_COMPARE_PLOT)
    folders = [getattr(args, "cache_dir", None) or os.environ.get(CACHE_ENV)]
    return ([Path(p).expanduser().resolve() for p in files if p],
            [Path(p).expanduser().resolve() for p in folders if p])


def _is_bad_path(exc: BaseException, args) -> bool:
    """Whether ``exc`` is a file error on a file the user named, or in or on the way to a
    folder the user named."""
    if not isinstance(exc, _PATH_ERRORS) or not isinstance(exc.filename, (str, os.PathLike)):
        return False
    failed = Path(exc.filename).expanduser().resolve()
    files, folders = _user_paths(args)
    return failed in files or any(failed == d or d in failed.parents or failed in d.parents
                                  for d in folders)


def main(argv=None) -> int:
    """Entry point of the ``semiactive`` console script; returns the exit status (module
    docstring: 2 bad input, 1 internal failure)."""
    args = build_parser().parse_args(argv)
    command, first_step = COMMANDS[args.command]
    step = Step(first_step)
    try:
        command(args, step)
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
    except KeyboardInterrupt:
        print("semiactive: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # stdout closed early (| head): nothing more to say
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return 141
    except Exception as exc:  # noqa: BLE001 - every failure ends in one line
        if args.debug:
            traceback.print_exc()
        if isinstance(exc, ValueError) or _is_bad_path(exc, args):
            if isinstance(exc, _PATH_ERRORS):
                message = f"cannot use {exc.filename}: {exc.strerror}"
            else:
                message = _one_line(exc)
            print(f"semiactive: error: {message}", file=sys.stderr)
            return 2
        doing = next((v for k, v in _FAILING_STEP.items() if isinstance(exc, k)), step.now)
        hint = "" if args.debug else " (--debug prints the traceback)"
        print(f"semiactive: internal error while {doing}: {_one_line(exc)}{hint}",
              file=sys.stderr)
        return 1
    return 0
