"""Tolerances and decision rules shared by the steps of the LMI method (:mod:`nisynth.certify.lmi`).

A floating-point quantity decides a condition only with room: a margin of at least ``ROOM``
times the residual scale it must beat passes, one below the negative bound fails, anything
between is undecided (:func:`three_way`). A list of checks passes when every check passes and
fails when one fails (:func:`combine`). Rank decisions are relative to the norm of the matrix
(:func:`rank_tol`).
"""

from __future__ import annotations

import numpy as np

from ..tolerances import EPS
from .certificate import Check

__all__ = ["EPS", "ROOM", "RANK_RTOL", "rank_tol", "lmin", "three_way", "combine"]

#: required ratio between a margin and the residual scale it must beat
ROOM = 100.0
#: relative rank threshold for the equality operator and the constant-null test
RANK_RTOL = 1e-10


def rank_tol(M: np.ndarray, rtol: float = RANK_RTOL) -> float:
    """Absolute rank threshold of ``M``: ``rtol max(1, ||M||_2)``."""
    return rtol * max(1.0, float(np.linalg.norm(M, 2)) if M.size else 1.0)


def lmin(S: np.ndarray) -> float:
    """Smallest eigenvalue of the symmetric part of ``S`` (``inf`` for an empty matrix)."""
    return float(np.linalg.eigvalsh(0.5 * (S + S.T))[0]) if S.size else np.inf


def three_way(value: float, need: float, bad: float) -> bool | None:
    """``True`` if ``value >= need``; ``False`` if ``value < bad``; else ``None``."""
    if value >= need:
        return True
    if value < bad:
        return False
    return None


def combine(checks: list[Check]) -> bool | None:
    """``False`` if a check failed; ``True`` if every check passed; else ``None``."""
    if any(c.passed is False for c in checks):
        return False
    if all(c.passed is True for c in checks):
        return True
    return None
