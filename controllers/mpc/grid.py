"""The MPC's prediction grid: move blocking, fine near now and coarse later.

The prediction runs on the simulator's own samples (``dt``) over ``horizon`` samples, but
the force is a decision only once per *block*: block ``j`` holds its force over ``m_j``
consecutive samples. The first block is one sample long (its force is the one applied,
and its dissipative bound uses the measured velocity); the lengths then grow
geometrically, ``m_j ≈ m_0·r^j`` with ``r`` chosen so that ``Σ m_j = horizon``, so the
plan is fine where the next samples are decided and coarse where only the trend of the
body's motion matters. With ``blocks == horizon`` every sample is its own block (no
blocking).

A block's transition is exact: the states inside it are the simulator's (force held over
every sample of the block, the road linear between its samples), see
:mod:`controllers.mpc.prediction`.
"""
from __future__ import annotations

import numpy as np

__all__ = ["block_lengths", "blocking_matrix", "shift_matrix"]


def block_lengths(horizon: int, blocks: int) -> np.ndarray:
    """Lengths ``m_0 … m_{B−1}`` [samples] of ``blocks`` blocks spanning ``horizon`` samples.

    ``m_0 = 1``, non-decreasing, ``Σ m_j = horizon``. The real lengths ``r^j`` (``r ≥ 1``
    the root of ``Σ_{j<B} r^j = horizon``) are rounded down to integers ≥ 1 and the
    remainder handed out by largest fractional part, then sorted.

    Raises
    ------
    ValueError
        ``blocks`` not in ``1 … horizon``, or ``blocks == 1 < horizon`` (one block of
        more than one sample would make the applied force a block average).
    """
    horizon, blocks = int(horizon), int(blocks)
    if not 1 <= blocks <= horizon:
        raise ValueError(f"blocks must lie in 1 … horizon ({horizon}), got {blocks}")
    if blocks == horizon:
        return np.ones(horizon, dtype=int)
    if blocks == 1:
        raise ValueError(f"one block cannot span {horizon} samples: the first block is the "
                         "applied force and must be one sample long (use blocks >= 2)")
    lo, hi = 1.0, 2.0
    while (hi ** blocks - 1.0) / (hi - 1.0) < horizon:  # bracket the ratio
        hi *= 2.0
    for _ in range(200):  # bisection on Σ r^j = horizon (monotone in r)
        r = 0.5 * (lo + hi)
        lo, hi = (r, hi) if (r ** blocks - 1.0) / (r - 1.0) < horizon else (lo, r)
    real = r ** np.arange(blocks)
    real *= horizon / real.sum()
    lengths = np.maximum(np.floor(real).astype(int), 1)
    while lengths.sum() < horizon:
        lengths[np.argmax(real - lengths)] += 1
    while lengths.sum() > horizon:
        lengths[np.argmax(lengths)] -= 1
    lengths = np.sort(lengths)
    lengths[-1] += lengths[0] - 1  # m_0 = 1: the applied force is one sample's
    lengths[0] = 1
    return lengths


def blocking_matrix(lengths: np.ndarray) -> np.ndarray:
    """``T`` (horizon × B): sample ``k``'s force is ``u_k = Σ_j T[k, j] U_j``."""
    lengths = np.asarray(lengths, dtype=int)
    return np.repeat(np.eye(lengths.size), lengths, axis=0)


def shift_matrix(lengths: np.ndarray) -> np.ndarray:
    """``M`` (B × B): the previous plan moved one sample on, re-blocked.

    The previous plan's per-sample forces ``T U`` are shifted by one sample (the last one
    repeated) and averaged over each block: ``U_shifted = diag(1/m) Tᵀ S T U``. The
    warm start and the velocity prediction of the next sample use it.
    """
    lengths = np.asarray(lengths, dtype=int)
    block = np.repeat(np.arange(lengths.size), lengths)    # the block of every sample
    n = block.size
    M = np.zeros((lengths.size, lengths.size))
    np.add.at(M, (block, block[np.minimum(np.arange(n) + 1, n - 1)]), 1.0)
    return M / lengths[:, None]
