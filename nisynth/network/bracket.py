"""The certified bracket :class:`EigBound` of an extreme eigenvalue, and the rounding bounds its sides share.

Every bracket of :func:`nisynth.network.extreme_bound` and
:func:`nisynth.network.lanczos_lambda_max` has a Rayleigh side: for any ``x != 0`` the
quotient ``rho = x^T A x / x^T x`` of a symmetric ``A`` lies in ``[lambda_min, lambda_max]``
(Courant-Fischer), so ``rho`` minus (plus) a bound of its rounding error is a proven lower
bound of ``lambda_max`` (upper bound of ``lambda_min``). :func:`rayleigh` evaluates ``rho``,
that bound and the residual ``||A x - rho x|| / ||x||``; the bound uses Higham's
``gamma_k = k u / (1 - k u)`` (:func:`gamma`; N. J. Higham, *Accuracy and Stability of
Numerical Algorithms*, 2nd ed., SIAM, 2002, §3.1), with ``u`` (``U``) the unit round-off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["EigBound"]

#: machine epsilon of double precision
from ..tolerances import EPS

#: unit round-off
U = EPS / 2


@dataclass(frozen=True)
class EigBound:
    """A certified bracket ``lo <= lambda <= hi`` for an extreme eigenvalue of ``L_M``.

    Attributes
    ----------
    value : float
        Best estimate (a Rayleigh quotient of the computed eigenvector).
    lo, hi : float
        Proven bounds (see ``method`` and ``detail``).
    method : str
        Which certificate bounds the far side: ``"rayleigh+cholesky"`` (dense) and
        ``"rayleigh+ldl"`` (sparse LDL^T) are deterministic proofs up to a rounding-error
        bound; ``"rayleigh+lanczos-gap"`` (``lambda_max`` only) is a proven block-residual
        bound whose gap condition is established by a randomized Lanczos guard, so ``hi``
        holds with probability ``>= 1 - delta`` over the guard's random start (``delta`` in
        ``detail``); ``"rayleigh+lanczos-kw"`` is the same block bound when no gap could be
        shown (probabilistic in the same way, loose); ``"rayleigh+gershgorin"`` /
        ``"rayleigh+structural"`` are deterministic but loose fallbacks. The Rayleigh side is
        always a deterministic proof.
    detail : str
        How each side was proven (and, for a fallback, why the faster route did not certify).
    """

    value: float
    lo: float
    hi: float
    method: str
    detail: str = ""

    @property
    def width(self) -> float:
        return self.hi - self.lo

    def to_dict(self) -> dict:
        """The bracket as a JSON-ready dict (keys ``value``, ``lo``, ``hi``, ``method``, ``detail``).

        Returns
        -------
        dict
        """
        return {
            "value": self.value,
            "lo": self.lo,
            "hi": self.hi,
            "method": self.method,
            "detail": self.detail,
        }


def gamma(k: int) -> float:
    """Higham's ``gamma_k = k u / (1 - k u)``."""
    ku = k * U
    return ku / (1.0 - ku)


def rayleigh(A: Any, x: np.ndarray, row_nnz: int, absA: Any = None) -> tuple[float, float, float]:
    """Rayleigh quotient ``rho``, its rounding bound, and the residual ``||A x - rho x||/||x||``."""
    x = np.asarray(x, dtype=float).ravel()
    Ax = A @ x
    xx = float(x @ x)
    rho = float(x @ Ax) / xx
    absx = np.abs(x)
    absA = abs(A) if absA is None else absA
    rnd = gamma(row_nnz + x.size + 2) * float(absx @ (absA @ absx)) / xx * 2.0
    r = float(np.linalg.norm(Ax - rho * x)) / math.sqrt(xx)
    return rho, rnd, r
