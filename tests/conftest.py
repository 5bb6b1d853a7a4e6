"""Shared fixtures and the suite's tolerances (one place, tied to the methods' accuracy)."""
from __future__ import annotations

import atexit
import os
import shutil
import tempfile

import pytest

# hypothesis keeps a directory (example database, caches) in the working directory unless
# told otherwise: tests write only into temporary directories
_HYPOTHESIS_DIR = tempfile.mkdtemp(prefix="hypothesis-")
atexit.register(shutil.rmtree, _HYPOTHESIS_DIR, ignore_errors=True)
os.environ.setdefault("HYPOTHESIS_STORAGE_DIRECTORY", _HYPOTHESIS_DIR)
from hypothesis import settings  # noqa: E402  (after the storage directory is set)

settings.register_profile("semiactive", database=None)
settings.load_profile("semiactive")

#: steady-state sine amplitude vs the transfer function (issue: 0.5 %)
STEADY_STATE_RTOL = 5e-3
#: exact ZOH/FOH discretisation vs a scipy solve_ivp reference at rtol 1e-11
EXACT_VS_SCIPY_RTOL = 1e-7
#: RK4 at dt = 1 ms vs exact discretisation (4th order: error ~ (ω dt)^4)
RK4_VS_EXACT_RTOL = 1e-5

#: band-averaged Welch PSD vs ISO 8608 target
PSD_BAND_RTOL = 0.10
#: fast (uniform-grid) harmonic sum vs the direct sum
HARMONIC_RTOL = 1e-12
#: the C export vs ``simulate``, relative to each signal's range: both start from the same
#: bits (E·w0 summed the same way), but the exported ideal actuator applies −b*·v for its
#: command b* where the simulator clips the demand into the same interval — one rounding
#: apart, however long the run
EXPORT_RTOL = 1e-12

#: |W| vs ISO 2631-1 Table 3 (three significant digits)
TABLE_RTOL = 0.02
#: FOH filter vs scipy.signal.lsim
SIM_RTOL = 1e-9

#: exact Mamdani vs skfuzzy.control on universe points: the same arithmetic, round-off only
SKFUZZY_ATOL = 1e-6
#: smooth vs exact Mamdani surface over [−1, 1]², default settings: measured 0.2324 max,
#: 0.0766 RMS on this 101×101 grid (0.2330 / 0.0764 on 201×201); bounds with margin
SMOOTH_MAX_DEV, SMOOTH_RMS_DEV = 0.25, 0.085
#: a surface that must be odd: round-off of the exponentials
ODD_ATOL = 1e-12

#: car + Spencer run (Rodas4, default 0.1 ms substeps) vs its commands replayed through
#: scipy Radau at rtol 1e-11: measured 6.4e-7 (states, relative to their peaks) and 1.0e-5
#: (force, relative to its peak) over 0.3 s of ISO C (1.2e-6 / 1.6e-5 with bs = 1000 kept);
#: bounds with margin
MR_STATE_RTOL, MR_FORCE_RTOL = 1e-5, 1e-4
#: Rodas4 local error O(h^5): halving h divides it by ~2^5 (measured 24.6 and 28.1 on the
#: van der Pol test problem below)
RODAS4_RATIO_MIN = 2 ** 4.4

#: NLP states vs the same schedule replayed by simulate: IPOPT's constraint violation
#: (tol 1e-8 on the scaled defects) accumulated over the run
REPLAY_RTOL = 1e-8
#: a program without freedom (b_min = b_max) vs the simulator: round-off only
FIXED_DAMPING_RTOL = 1e-12
#: two local optima found from different starts (the program is nonconvex)
LOCAL_OPTIMA_RTOL = 1e-3
#: bound at dt = 2 ms vs 1 ms ("a few %"; measured: ~0.2 %)
FINER_DT_RTOL = 0.03


@pytest.fixture(scope="session", autouse=True)
def _session_cache(tmp_path_factory):
    """Every compiled library of the run goes to one temporary cache, never the user's."""
    cache = tmp_path_factory.mktemp("semiactive-cache")
    old = os.environ.get("SEMIACTIVE_CACHE")
    os.environ["SEMIACTIVE_CACHE"] = str(cache)
    yield cache
    if old is None:
        os.environ.pop("SEMIACTIVE_CACHE", None)
    else:
        os.environ["SEMIACTIVE_CACHE"] = old
