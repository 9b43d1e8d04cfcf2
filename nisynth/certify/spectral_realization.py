"""The working realization of the spectral certificate.

Holds the exact rescaling of a realization (:func:`balanced_system`), the minimal realization
computed block by block with the poles grouped by modulus, and :func:`working_realization`, which
chooses the realization that every step of :mod:`nisynth.certify.spectral` works on.

Numerical rules (docs/theory.md §3.8, docs/numerics.md §5)
----------------------------------------------------------
* Working realization: the minimal one in balanced coordinates (diagonal and scalar similarities
  by powers of two, exact in floating point). When the poles spread over many decades the
  minimal realization is computed block by block (poles grouped by modulus) so that slow modes
  are not taken for unreachable ones. SISO data get the real modal realization of their exact
  transfer function (:mod:`nisynth.certify.spectral_exact`).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla

from ..lti import LTISystem, minreal
from .spectral_exact import ExactSISO, exact_siso_data
from .spectral_poles import PoleMap, block_split


def _balanced(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The same transfer function on a better scaled realization, by exact similarities.

    A diagonal similarity by powers of two (LAPACK ``gebal`` without permutation) balances
    ``A``; a scalar power of two then makes ``||B|| ~ ||C||``. Both are exact in binary
    floating point, so the result is the given realization in other state coordinates; a
    companion form with coefficients of very different sizes otherwise makes norms (and the
    tolerances built from them) meaningless.
    """
    n = A.shape[0]
    if n == 0:
        return A, B, C
    with np.errstate(invalid="ignore"):  # scipy casts an unused permutation vector
        _, (sc, _) = sla.matrix_balance(A, permute=False, separate=True)
    A = A * (1.0 / sc)[:, None] * sc[None, :]
    B = B / sc[:, None]
    C = C * sc[None, :]
    nb, nc = float(np.linalg.norm(B)), float(np.linalg.norm(C))
    if nb > 0 and nc > 0:
        alpha = 2.0 ** round(0.5 * math.log2(nc / nb))
        B, C = B * alpha, C / alpha
    return A, B, C


def balanced_system(sys: LTISystem) -> LTISystem:
    """:func:`_balanced` applied to a system (the feedthrough is unchanged)."""
    A, B, C = _balanced(np.array(sys.A, float), np.array(sys.B, float), np.array(sys.C, float))
    return LTISystem(A, B, C, np.array(sys.D, float))


def _block_minimal(
    sys: LTISystem, tol: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """Minimal realization computed block by block: the poles are grouped by modulus (a new
    group wherever consecutive moduli differ by more than a factor 10), the groups are
    decoupled (ordered Schur form and Sylvester equations) and :func:`nisynth.lti.minreal` is
    applied to each group, whose poles have comparable size. A Krylov basis of the whole
    realization mistakes the slow modes of a system whose poles spread over many decades for
    unreachable ones. Returns ``(A, B, C, hidden)`` or ``None`` when the split fails."""
    A, B, C = _balanced(np.array(sys.A, float), np.array(sys.B, float), np.array(sys.C, float))
    n = A.shape[0]
    if n == 0:
        return A, B, C, np.zeros(0, complex)
    try:
        ev = np.linalg.eigvals(A)
        mods = np.sort(np.abs(ev))
        cuts = (
            [0.0]
            + [math.sqrt(a * b) if a > 0 else b / 2 for a, b in zip(mods, mods[1:]) if b > 10 * a]
            + [math.inf]
        )
        blocks, hidden = [], []
        rest = (A, B, C)
        for lo, hi in zip(cuts, cuts[1:]):
            Ar, Br, Cr = rest
            evr = np.linalg.eigvals(Ar) if Ar.size else np.zeros(0, complex)
            pick = (np.abs(evr) >= lo) & (np.abs(evr) < hi)
            if not np.any(pick):
                continue
            if np.all(pick):
                blk = (Ar, Br, Cr)
                rest = (np.zeros((0, 0)), np.zeros((0, B.shape[1])), np.zeros((C.shape[0], 0)))
            else:
                blk, rest = block_split(
                    Ar, Br, Cr, PoleMap(evr, pick, pick, pick & False, pick & False).select(pick)
                )
                if blk[0].shape[0] != int(pick.sum()):
                    return None
            red = minreal(LTISystem(*blk, np.zeros((C.shape[0], B.shape[1]))), tol)
            blocks.append(red.system)
            hidden.append(red.hidden)
        if rest[0].shape[0]:
            return None
        Am = sla.block_diag(*[b.A for b in blocks]) if blocks else np.zeros((0, 0))
        Bm = np.vstack([b.B for b in blocks]) if blocks else np.zeros((0, B.shape[1]))
        Cm = np.hstack([b.C for b in blocks]) if blocks else np.zeros((C.shape[0], 0))
        return Am, Bm, Cm, np.concatenate(hidden) if hidden else np.zeros(0, complex)
    except (np.linalg.LinAlgError, ValueError):
        return None


def working_realization(
    original: LTISystem, minimal: LTISystem, minreal_tol: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, ExactSISO | None, np.ndarray | None]:
    """The realization every step works on, balanced (:func:`_balanced`): the modal one of
    rational SISO data when it can be built, else the block-wise minimal realization
    (:func:`_block_minimal`) when it keeps more states than ``minimal``, else ``minimal``.
    The last entry is the hidden modes found along the way when they replace those of
    ``minimal`` (``None`` otherwise)."""
    ex = exact_siso_data(original)
    hidden = None
    if ex is not None and ex.realization is not None:
        A, B, C, D = ex.realization
        if ex.hidden_known:
            hidden = np.zeros(0, complex) if ex.hidden is None else np.array([complex(ex.hidden)])
    else:
        A, B, C, D = (np.array(x, float) for x in (minimal.A, minimal.B, minimal.C, minimal.D))
        bm = _block_minimal(original, minreal_tol)
        if bm is not None and bm[0].shape[0] > A.shape[0]:
            A, B, C, hidden = bm
            D = np.array(original.D, float)
    A, B, C = _balanced(A, B, C)
    return A, B, C, D, ex, hidden
