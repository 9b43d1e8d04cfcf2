"""Rigorous bounds on a floating-point similarity transform ``(T^{-1} A T, T^{-1} B, C T)``.

A witness computed in other coordinates (a balanced or a modal realization) is re-verified
there only with the distance of the floating-point transformed data from the exact transform by
the binary64 ``T`` bounded: :func:`exact_similarity` computes the transform in rational
arithmetic and rounds it once; :func:`similarity_error` bounds the distance a posteriori from
the residuals ``T A_b - A T``, ``T B_b - B`` and ``C_b - C T``, each evaluated with accurate
(error-free split) products (:func:`accurate_product`, Ozaki's splitting).
"""

from __future__ import annotations

import numpy as np

from .lmi_poles import EXACT_NULLITY_MAX_N
from .lmi_tolerances import EPS

__all__ = ["exact_similarity", "accurate_product", "similarity_error"]


def exact_similarity(A, B, C, T):
    """``(T^{-1} A T, T^{-1} B, C T)`` computed exactly (rational arithmetic, python-flint)
    and rounded to binary64, with the bound ``eta = u ||(|Ab|, |Bb|, |Cb|)||_F + tiny`` on
    the rounding (``u = 2^-53``, Python's correctly rounded ``float(Fraction)``); None above
    ``EXACT_NULLITY_MAX_N`` states or without python-flint."""
    n = A.shape[0]
    if n == 0 or n > EXACT_NULLITY_MAX_N:
        return None
    try:
        from fractions import Fraction

        from flint import fmpq, fmpq_mat
    except ImportError:  # pragma: no cover - python-flint is a dependency
        return None

    def q(M):
        return fmpq_mat(M.shape[0], M.shape[1], [fmpq(*float(x).as_integer_ratio()) for x in M.ravel()])

    def f(M):
        return np.array(
            [
                [float(Fraction(int(M[i, j].p), int(M[i, j].q))) for j in range(M.ncols())]
                for i in range(M.nrows())
            ]
        ).reshape(M.nrows(), M.ncols())

    try:
        qT = q(T)
        Ti = qT.inv()
        Ab, Bb, Cb = f(Ti * q(A) * qT), f(Ti * q(B)), f(q(C) * qT)
    except (ZeroDivisionError, ValueError, OverflowError):
        return None
    u = EPS / 2
    eta = u * max(float(np.linalg.norm(Ab)), float(np.linalg.norm(Bb)), float(np.linalg.norm(Cb)))
    return Ab, Bb, Cb, float(eta + n * np.finfo(float).tiny)


def _split_rows(X: np.ndarray, beta: int, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """Error-free split ``X = X1 + X2``: ``X1`` holds, per row (``axis=1``) or column
    (``axis=0``), integer multiples of ``g = 2^(e - beta)`` with ``2^e >= max |x|`` (at most
    ``beta`` significant bits), ``|X2| <= g / 2``; scaling by powers of two, rounding to an
    integer and the difference are exact in binary64 (no underflow at these scales)."""
    mu = np.max(np.abs(X), axis=axis, keepdims=True)
    e = np.where(mu > 0, np.ceil(np.log2(np.where(mu > 0, mu, 1.0))), 0.0)
    g = np.exp2(e - beta)
    X1 = np.round(X / g) * g
    return X1, X - X1


def accurate_product(X: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``X Y = P + E + err`` with ``P`` exact, ``E`` a small float correction and ``|err|`` at
    most the returned entrywise bound (Ozaki's splitting).

    With ``beta = floor((53 - ceil(log2 k)) / 2)`` (``k`` the inner dimension) the product of
    the leading parts ``X1 Y1`` has entries that are sums of ``k`` integers below ``2^(2 beta)``
    times one power of two per entry, so every partial sum is exact in binary64 whatever the
    summation order (BLAS, FMA): ``P = fl(X1 Y1) = X1 Y1``. The rest, ``X1 Y2 + X2 Y1 + X2 Y2``,
    is ``2^-beta`` times smaller and is computed in float64 with the standard bound
    ``gamma_(k+2) (|X1||Y2| + |X2||Y1| + |X2||Y2|)`` (Higham, *Accuracy and Stability of
    Numerical Algorithms*, §3.5). This turns an ``n eps ||A|| ||T||`` bound on a residual
    ``T A_b - A T`` into one close to the residual's own rounding.
    """
    k = X.shape[1]
    beta = int((53 - int(np.ceil(np.log2(max(k, 2))))) // 2)
    X1, X2 = _split_rows(X, beta, axis=1)
    Y1, Y2 = _split_rows(Y, beta, axis=0)
    P = X1 @ Y1
    aX1, aX2, aY1, aY2 = np.abs(X1), np.abs(X2), np.abs(Y1), np.abs(Y2)
    E = X1 @ Y2 + X2 @ Y1 + X2 @ Y2
    gam = (k + 2) * EPS / (1 - (k + 2) * EPS)
    err = gam * (aX1 @ aY2 + aX2 @ aY1 + aX2 @ aY2) + 3 * EPS * np.abs(E)
    return P, E, err


def _residual_bound(X1: np.ndarray, Y1: np.ndarray, X2: np.ndarray, Y2: np.ndarray) -> float:
    """Bound on ``||X1 Y1 - X2 Y2||_F`` (exact products), from :func:`accurate_product`."""
    P1, E1, e1 = accurate_product(X1, Y1)
    P2, E2, e2 = accurate_product(X2, Y2)
    D = P1 - P2  # both exact; one rounding
    R = D + (E1 - E2)
    err = EPS * np.abs(D) + 3 * EPS * (np.abs(E1) + np.abs(E2)) + e1 + e2 + EPS * np.abs(R)
    return float(np.linalg.norm(R)) + float(np.linalg.norm(err))


def similarity_error(A, B, C, T, Ab, Bb, Cb) -> float:
    """Bound on the 2-norm distance of the floating-point ``(Ab, Bb, Cb)`` from the exact
    similarity transform ``(T^{-1} A T, T^{-1} B, C T)`` of the binary64 matrix ``T``.

    ``Ab - T^{-1} A T = T^{-1} (T Ab - A T)``: the residual, bounded rigorously with
    accurate products (:func:`_residual_bound`), times a bound on ``||T^{-1}||``; likewise
    ``Bb - T^{-1} B = T^{-1} (T Bb - B)`` and ``Cb - C T``. ``inf`` when ``T`` is singular to
    working precision.
    """
    n = A.shape[0]
    sv = np.linalg.svd(T, compute_uv=False)
    low = float(sv[-1]) - 10 * n * EPS * float(sv[0])
    if not np.isfinite(low) or low <= 0:
        return np.inf
    tinv = 1.0 / low
    eye_m = np.eye(B.shape[1])
    ea = _residual_bound(T, Ab, A, T)
    eb = _residual_bound(T, Bb, B, eye_m)
    ec = _residual_bound(C, T, Cb, np.eye(n))
    return float(max(tinv * ea, tinv * eb, ec))
