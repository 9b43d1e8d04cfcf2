"""LMI certification of NI / SNI / SSNI / lossless properties, with facial reduction.

Method ``"lmi"`` of :func:`nisynth.certify`. Every lemma is applied to the *minimal*
realization produced by :func:`nisynth.certify.common.prepare`, so the necessity halves of
the lemmas apply (ni-theory.md 0.1 fact 6, 2.2, 2.3).

Lemmas (ni-theory.md section 2)
-------------------------------
* ``det A != 0`` -- NI lemma (Xiong, Petersen, Lanzon 2010; ni-theory 2.2): ``Y = Y^T > 0``,
  ``B + A Y C^T = 0``, ``Q := -(A Y + Y A^T) >= 0``. Identity (any realization):
  ``H(w) = w C R Q R^* C^T`` with ``R = (jwI - A)^{-1}``, and ``G(0) - D = C Y C^T``.
* poles at the origin -- generalized lemma (Mabrok, Kallapur, Petersen, Lanzon 2014;
  ni-theory 2.3): ``P >= 0``, ``Lambda(P) = [[PA + A^T P, PB - A^T C^T],
  [B^T P - CA, -(CB + B^T C^T)]] <= 0``.
* SNI (Lanzon, Petersen 2008; ni-theory 2.4): A Hurwitz, the NI witness, and the rank
  condition below.
* SSNI (ni-theory 2.5, sufficient): ``Y > 0``, ``AY + YA^T <= -t I``, ``B + AYC^T = 0``,
  ``rank C = m``; necessary: ``CB + B^T C^T > 0`` and ``C A^{-2} B + (.)^T > 0``.
* lossless (ni-theory 2.6): ``Y > 0``, ``AY + YA^T = 0``, ``B + AYC^T = 0`` (``det A != 0``).

Facial reduction (:mod:`nisynth.certify.lmi_reduce`)
------------------------------------------------------
Y-lemma: with ``U0`` the numerical null space of ``R1 = CB + B^T C^T`` (eigenvalues below
``tol * max(1, ||R1||)``), every feasible ``Y`` satisfies ``Q C^T U0 = 0`` (``C Q C^T = R1``
and ``Q >= 0``). ``Y`` is parametrised on ``{A Y C^T = -B, Q(Y) C^T U0 = 0}`` and only
``V^T Q V`` is constrained, ``V`` an orthonormal basis of ``range(C^T U0)^perp`` minus the
directions in which ``V^T Q V`` vanishes identically. When A is Hurwitz (verified
separately), ``Y > 0`` follows from the Lyapunov equation and controllability, so the
``Y`` cone is omitted (it is still re-checked); otherwise ``Y >= t I`` is kept.
P-lemma: ``P`` vanishes on the unobservable subspace ``N_o`` of ``(A, CA)``, so
``P = T P_r T^T`` with ``T`` a basis of ``N_o^perp``; null vectors ``u`` of ``R1`` force
``(PB - A^T C^T) u = 0``; only the complement of ``[0; U0]`` is kept in ``-Lambda(P)``.

Margin problem and normalisation
--------------------------------
maximise ``t`` subject to ``S_i(z) >= t I`` for every reduced block, ``t <= 1`` and
``||z||_2 <= rho``, ``rho = 1e3 max(1, ||x0||)``, where ``svec X = x0 + N z`` (``x0`` the
least-norm particular solution, so ``||X||_F^2 = ||x0||^2 + ||z||^2``). The problem is
compact; the scale of ``Y`` is fixed by ``B + A Y C^T = 0`` (and of ``P`` by its
equalities). ``t`` is a solver-reliability margin, realization dependent.

Re-check
--------
The solver status is never trusted. From the returned ``Y`` (or ``P``) nisynth recomputes
in float64 ``lambda_min(Y)``, ``lambda_max(AY + YA^T)`` on the full space, the equality
and face residuals, and ``lambda_min(V^T Q V)``. With ``delta`` = equality residual /
smallest kept singular value of the face equality operator (dense SVD; for more than
``DENSE_DISTANCE_MAX`` unknowns the least-norm correction computed by LSQR) -- a bound on
the distance to an exact point of the face -- ``"holds"`` needs every reduced margin
``>= 100 x`` the propagated residual scale; marginal values give ``"inconclusive"``.
:func:`verify_y_witness` and :func:`verify_p_witness` can be called on their own.
``"fails"`` is only reported with an exact necessary condition (pole in the open right
half plane, ``R1`` with a negative eigenvalue, a singular ``R1`` for SSNI, an empty face
or a face point that is clearly indefinite with no free coordinate), or with a violating
frequency ``w`` at which ``lambda_min(H(w)) < 0`` is verified by direct evaluation
(frequencies proposed by the imaginary-axis zeros of ``Phi(s) = G(s) - G^T(-s)``,
ni-theory 3.1). SSNI whose strict LMI is infeasible fails when SNI is refuted, else it is
``"inconclusive"`` (sufficient test).

SNI rank condition (grid-free)
------------------------------
With ``Q = V S V^T``, ``S > 0``: ``H(w) = w T(jw)^* S T(jw)`` with
``T(s) = V^T (s I - A^T)^{-1} C^T`` at ``s = -jw``; SNI <=> ``T(jw)`` has full column rank
``m`` for all ``w > 0``. A rank drop at ``jw0`` makes ``jw0`` an invariant zero of the square
system ``K^T T(s)`` for any ``K``; the zeros of ``K^T T`` (random orthonormal ``K``) come from
the Rosenbrock pencil (``scipy.linalg.eig`` with the B matrix, infinite eigenvalues
discarded), and at every candidate near the imaginary axis ``sigma_min(T(jw))`` is compared
with a scaled tolerance.

Further steps
-------------
* State balancing: the minimal realization is balanced by ``T = diag(2^k)`` (exact in
  floating point); the witness is reported in both coordinates (``Y = T Y_b T^T``,
  ``P = T^{-1} P_b T^{-1}``).
* Guard: when minimisation removed states, the frequency response of the minimal
  realization is compared with the model's; a mismatch (too coarse ``minreal_tol``) gives
  ``"inconclusive"``.
* Dual facial reduction: when the margin ``t*`` of the reduced problem is ~0 (faces the
  ``R1`` argument does not see, e.g. E10, E8, E18), the dual matrices ``Z_i`` (with
  ``sum <Z_i, S_i(z)> = t* ~ 0``) give further forced directions ``S_i(z) range(Z_i) = 0``;
  they are polished and imposed, and the problem is solved again
  (:func:`nisynth.certify.lmi_reduce.reduce_by_dual`). The re-check does not depend on how
  the face was found.
* Modal fast path (order >= ``MODAL_MIN_N``): per-mode LMIs assembled into a block-diagonal
  witness in modal coordinates (:func:`modal_witness`), re-verified on the full realization;
  when a modal term is not NI by itself the dense LMI is solved.

Limits
------
Measured with ``OPENBLAS_NUM_THREADS=1`` on a 2-core machine shared with other jobs (load
about 5), sums of lightly damped modes ``psi_i psi_i^T/(s^2 + 2 zeta_i w_i s + w_i^2)``,
``m = 3``, ``zeta_i`` log-uniform in [1e-3, 5e-2], ``w_i`` in [0.5, 20], random orthogonal state
transform; single runs, expect +-30 %:

=====  ====================  =================================================  ========
n      path                  time (compile / Clarabel)                           peak RSS
=====  ====================  =================================================  ========
10     dense LMI (median 3)  0.026 s (0.012 s / 0.001-0.005 s, 11-14 iterations)  0.14 GB
30     dense LMI (median 3)  1.6 s (0.14-0.27 s / 1.35-1.50 s, 13-14 it.)          0.18 GB
44     dense LMI             30 s (2.3 s / 26 s, 16 it.)                          0.35 GB
60     dense LMI             248 s (7.8 s / 235 s, 15 it.; 1485 free coordinates,  0.86 GB
                             one 57 x 57 cone)
10     default, SNI          0.012 s (order < MODAL_MIN_N: dense LMI)            0.14 GB
30     modal path, SNI       0.05 s                                              0.13 GB
60     modal path, SNI       1.6 s (dense SVD for the face distance dominates;   0.22 GB
                             0.9-5.2 s with multithreaded BLAS on the busy box)
100    modal path, SNI       12 s (LSQR face distance; 11-92 s multithreaded)    0.20 GB
=====  ====================  =================================================  ========

Re-check residuals in all these runs: relative equality residual <= 1.6e-12, face residual
<= 1e-12, distance to the exact face <= 5e-9. The dense LMI stops being usable around
``n ~ 40``: Clarabel's cost per iteration grows like ``(n^2/2)^3`` (one dense PSD cone of
size ``r(r+1)/2``, ``r ~ n``, coupled to ``~n^2/2`` free coordinates); cvxpy compilation is
secondary (3 % of the time at n = 60).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..errors import ArgumentError, ModelError
from ..lti import LTISystem, freqresp
from ..lti import readonly as _ro
from .certificate import Certificate, Check
from .common import check_options, fail_certificate, prepare, rel_tol
from .lmi_reduce import (
    AffineSubspace,
    Block,
    build_block,
    drop_constant_null,
    krylov_basis,
    linear_map_matrix,
    orth_complement,
    reduce_by_dual,
    solve_affine,
    sym_operator,
)

__all__ = [
    "certify_lmi",
    "Face",
    "WitnessCheck",
    "y_face",
    "p_face",
    "verify_y_witness",
    "verify_p_witness",
    "sni_rank_test",
    "modal_witness",
    "LIMITS",
]

#: required ratio between a margin and the residual scale it must beat
ROOM = 100.0
#: relative rank threshold for the equality operator and the constant-null test
RANK_RTOL = 1e-10
#: ``sigma_min(A) <= SINGULAR_A_RTOL ||A||``: treat A as singular (generalized lemma)
SINGULAR_A_RTOL = 1e-6
#: relative threshold of the observability staircase of (A, CA) (P-lemma face)
OBS_RTOL = 1e-9
#: systems of at least this order first try the modal fast path (:func:`modal_witness`)
MODAL_MIN_N = 12
#: at most this many dual facial-reduction rounds
MAX_REDUCTIONS = 4
#: a dual facial-reduction step is attempted when the margin |t*| is below this
DUAL_REDUCE_T = 1e-6
#: measured figures (module docstring): order -> seconds per ``certify_lmi`` call
LIMITS: dict[str, dict[int, float]] = {
    "dense_ni_seconds": {10: 0.026, 30: 1.6, 44: 30.0, 60: 248.0},
    "modal_sni_seconds": {30: 0.05, 60: 1.6, 100: 12.0},
}

_EPS = float(np.finfo(float).eps)


# ------------------------------------------------------------------------- faces
@dataclass(frozen=True)
class Face:
    """The reduced LMI: an affine family ``X(z)`` and the semidefinite blocks kept.

    Attributes
    ----------
    kind : {"Y", "P"}
        Which lemma.
    mode : str
        ``"ni"``, ``"strict"`` (SSNI) or ``"lossless"``.
    space : AffineSubspace
        ``svec(Y) = x0 + N z`` (Y-lemma) or ``svec(P_r) = x0 + N z`` (P-lemma).
    blocks : tuple of Block
        Reduced semidefinite blocks, each required ``>= t I``.
    U0 : numpy.ndarray
        Numerical null space of ``R1 = CB + B^T C^T`` used by the face.
    T : numpy.ndarray or None
        P-lemma: orthonormal basis of ``N_o^perp`` (``P = T P_r T^T``).
    r1_eigs : numpy.ndarray
        Eigenvalues of ``R1``.
    r1_tol : float
        Threshold below which an eigenvalue of ``R1`` counted as zero.
    dropped : int
        Directions removed because a block vanishes identically on them.
    """

    kind: str
    mode: str
    space: AffineSubspace
    blocks: tuple[Block, ...]
    U0: np.ndarray
    T: np.ndarray | None
    r1_eigs: np.ndarray
    r1_tol: float
    dropped: int = 0

    def lift(self, z: np.ndarray) -> np.ndarray:
        """``Y`` or ``P`` (full size) for free coordinates ``z``."""
        X = self.space.matrix(z)
        return X if self.T is None else self.T @ X @ self.T.T

    def block(self, name: str) -> Block | None:
        for b in self.blocks:
            if b.name == name:
                return b
        return None


def _r1_split(B: np.ndarray, C: np.ndarray, tol: float):
    R1 = C @ B + (C @ B).T
    lam, U = np.linalg.eigh(R1)
    rtol = tol * max(1.0, float(np.max(np.abs(lam))) if lam.size else 1.0)
    zero = np.abs(lam) <= rtol
    return R1, lam, U[:, zero], U[:, ~zero], rtol


def _rank_tol(M: np.ndarray) -> float:
    return RANK_RTOL * max(1.0, float(np.linalg.norm(M, 2)) if M.size else 1.0)


def y_face(A: np.ndarray, B: np.ndarray, C: np.ndarray, tol: float, *, mode: str = "ni",
           hurwitz: bool = True) -> Face:
    """Reduced Y-lemma (ni-theory 2.2 / 2.5 / 2.6) for ``det A != 0``.

    ``mode="ni"``: face ``{A Y C^T = -B, Q C^T U0 = 0}``, block ``V^T Q V``.
    ``mode="strict"``: no face, block ``Q`` on the full space (SSNI, ``Q >= t I``).
    ``mode="lossless"``: ``A Y + Y A^T = 0`` added to the equalities, block ``Y``.
    The ``Y`` block is added when ``hurwitz`` is False or for ``"lossless"``.
    """
    n, m = B.shape
    R1, lam, U0, _, r1_tol = _r1_split(B, C, tol)
    if mode != "ni":
        U0 = np.zeros((m, 0))
    W = C.T @ U0
    eye = np.eye(n)
    rows = [sym_operator(A, C.T)]
    rhs = [-B.reshape(-1)]
    if mode == "lossless":
        rows.append(sym_operator(A, eye) + sym_operator(eye, A.T))
        rhs.append(np.zeros(n * n))
    elif W.shape[1]:
        rows.append(sym_operator(A, W) + sym_operator(eye, A.T @ W))
        rhs.append(np.zeros(n * W.shape[1]))
    E = np.vstack(rows)
    space = solve_affine(E, np.concatenate(rhs), n, _rank_tol(E))
    blocks: list[Block] = []
    dropped = 0
    if mode != "lossless":
        V = orth_complement(W, _rank_tol(W)) if W.size else eye
        bq = build_block("Q", space, V, lambda Ys: -(A @ Ys + Ys @ np.swapaxes(A, 0, 1)))
        if mode == "ni":
            scale = max(1.0, float(np.max(np.abs(bq.F))) if bq.F.size else 0.0,
                        float(np.max(np.abs(bq.g))) if bq.g.size else 0.0)
            bq, gone = drop_constant_null(bq, RANK_RTOL * scale)
            dropped = gone.shape[1]
        blocks.append(bq)
    if mode == "lossless" or not hurwitz:
        blocks.append(build_block("Y", space, eye, lambda Ys: Ys))
    return Face("Y", mode, space, tuple(blocks), U0, None, lam, r1_tol, dropped)


def p_face(A: np.ndarray, B: np.ndarray, C: np.ndarray, tol: float) -> Face:
    """Reduced generalized (free-body) lemma of ni-theory 2.3.

    ``P = T P_r T^T`` with ``T`` an orthonormal basis of the observable subspace of
    ``(A, CA)`` (``P N_o = 0`` is forced for a minimal realization); ``(PB - A^T C^T) U0 = 0``
    for ``U0 = null(R1)``; blocks ``V^T(-Lambda(P))V`` (``V = diag(I, U1)``, identically
    vanishing directions removed) and ``P_r``.
    """
    n, m = B.shape
    R1, lam, U0, U1, r1_tol = _r1_split(B, C, tol)
    CA = C @ A
    T = krylov_basis(A.T, CA.T, OBS_RTOL) if n else np.zeros((0, 0))
    nT = T.shape[1]
    if U0.shape[1] and nT:
        E = sym_operator(T, T.T @ B @ U0)
        f = (A.T @ C.T @ U0).reshape(-1)
        space = solve_affine(E, f, nT, _rank_tol(E))
    elif U0.shape[1]:
        f = (A.T @ C.T @ U0).reshape(-1)
        space = AffineSubspace(0, np.zeros(0), np.zeros((0, 0)), 0, np.inf,
                               float(np.linalg.norm(f)), 0.0)
    else:
        space = solve_affine(np.zeros((0, nT * (nT + 1) // 2)), np.zeros(0), nT, 0.0)
    Vl = sla.block_diag(np.eye(n), U1) if U1.shape[1] else np.vstack([np.eye(n), np.zeros((m, n))])
    ATCT = A.T @ C.T

    def lam_neg(Prs: np.ndarray) -> np.ndarray:
        P = T[None] @ Prs @ T.T[None]
        top = P @ A + np.swapaxes(P @ A, 1, 2)
        off = P @ B - ATCT
        k = Prs.shape[0]
        M = np.zeros((k, n + m, n + m))
        M[:, :n, :n] = -top
        M[:, :n, n:] = -off
        M[:, n:, :n] = -np.swapaxes(off, 1, 2)
        M[:, n:, n:] = R1
        return M

    bl = build_block("-Lambda", space, Vl, lam_neg)
    scale = max(1.0, float(np.max(np.abs(bl.F))) if bl.F.size else 0.0,
                float(np.max(np.abs(bl.g))) if bl.g.size else 0.0)
    bl, gone = drop_constant_null(bl, RANK_RTOL * scale)
    blocks = [bl]
    if nT:
        blocks.append(build_block("P_r", space, np.eye(nT), lambda Ps: Ps))
    return Face("P", "ni", space, tuple(blocks), U0, T, lam, r1_tol, gone.shape[1])


# ---------------------------------------------------------------------- re-check
@dataclass(frozen=True)
class WitnessCheck:
    """Float64 re-verification of an LMI witness.

    Attributes
    ----------
    ok : bool or None
        ``True``: every condition passed with room; ``False``: a condition is violated;
        ``None``: marginal.
    checks : tuple of Check
    margin : float
        Smallest reduced margin (``lambda_min`` of the kept blocks), ``inf`` if none.
    residuals : dict
        Equality and face residuals, ``delta`` (distance bound to an exact face point),
        ``cond`` of the witness.
    """

    ok: bool | None
    checks: tuple[Check, ...]
    margin: float
    residuals: dict = field(default_factory=dict)


def _three_way(value: float, need: float, bad: float) -> bool | None:
    """``True`` if ``value >= need``; ``False`` if ``value < bad``; else ``None``."""
    if value >= need:
        return True
    if value < bad:
        return False
    return None


def _combine(checks: list[Check]) -> bool | None:
    if any(c.passed is False for c in checks):
        return False
    if all(c.passed is True for c in checks):
        return True
    return None


def _lmin(S: np.ndarray) -> float:
    return float(np.linalg.eigvalsh(0.5 * (S + S.T))[0]) if S.size else np.inf


def _sigma_plus(E: np.ndarray) -> float:
    """Smallest singular value of ``E`` above the rank threshold (``inf`` if none)."""
    if E.size == 0:
        return np.inf
    s = np.linalg.svd(E, compute_uv=False)
    keep = s[s > RANK_RTOL * max(1.0, float(s[0]))]
    return float(keep[-1]) if keep.size else np.inf


#: above this many symmetric unknowns the distance to the face is computed by LSQR
DENSE_DISTANCE_MAX = 2000


def _y_face_distance(A: np.ndarray, C: np.ndarray, off: np.ndarray, eqm: np.ndarray,
                     qoff: np.ndarray, floor: float) -> float:
    """Bound on the distance from ``Y`` to the exact face ``{A Y C^T = -B, Q(Y) off = 0}``.

    Small problems: ``||residual|| / sigma_+(E)`` with ``E`` the face operator (dense SVD).
    Large problems: the least-norm correction ``dY`` solving ``E dY = -residual`` by LSQR on
    the matrix-free operator; accepted only if the corrected residual drops by 1e3 or to the
    rounding level ``floor`` (else ``inf``, which makes the margins undecided).
    """
    n = A.shape[0]
    rnorm = float(np.hypot(np.linalg.norm(eqm), np.linalg.norm(qoff)))
    if rnorm == 0.0:
        return 0.0
    if n * (n + 1) // 2 <= DENSE_DISTANCE_MAX:
        E = sym_operator(A, C.T)
        if off.size:
            E = np.vstack([E, linear_map_matrix(lambda Ys: -(A @ Ys + Ys @ A.T), n, off)])
        return rnorm / _sigma_plus(E)
    from scipy.sparse.linalg import LinearOperator, lsqr

    m, k = C.shape[0], off.shape[1]

    def mv(x):
        S = x.reshape(n, n)
        S = 0.5 * (S + S.T)
        return np.concatenate([(A @ S @ C.T).ravel(), (-(A @ S + S @ A.T) @ off).ravel()])

    def rmv(g):
        G1 = g[: n * m].reshape(n, m)
        M = g[n * m:].reshape(n, k) @ off.T
        Z = A.T @ G1 @ C - (A.T @ M + M @ A)
        return (0.5 * (Z + Z.T)).ravel()

    op = LinearOperator((n * m + n * k, n * n), matvec=mv, rmatvec=rmv, dtype=float)
    rhs = -np.concatenate([eqm.ravel(), qoff.ravel()])
    x = lsqr(op, rhs, atol=1e-15, btol=1e-15, iter_lim=200 * n)[0]
    after = float(np.linalg.norm(op.matvec(x) - rhs))
    if after > max(1e-3 * rnorm, floor):
        return np.inf
    dY = x.reshape(n, n)
    return float(np.linalg.norm(0.5 * (dY + dY.T), 2))


def verify_y_witness(A: np.ndarray, B: np.ndarray, C: np.ndarray, Y: np.ndarray, *,
                     tol: float, V: np.ndarray | None = None, mode: str = "ni") -> WitnessCheck:
    """Re-verify a Y-lemma witness in float64, independently of the solver.

    Parameters
    ----------
    A, B, C : numpy.ndarray
        The (minimal) realization.
    Y : numpy.ndarray
        Candidate witness (symmetrised here).
    tol : float
        Absolute tolerance scaled to the data (:func:`nisynth.certify.common.rel_tol`).
    V : numpy.ndarray, optional
        Orthonormal basis of the directions where ``Q = -(AY + YA^T)`` must be positive
        definite (the reduced face); ``Q`` must vanish on ``range(V)^perp``. Default: the
        complement of ``C^T null(CB + B^T C^T)`` minus identically vanishing directions
        (``"ni"``, from :func:`y_face`) or the full space (``"strict"``).
    mode : {"ni", "strict", "lossless"}

    Notes
    -----
    Checks ``||B + A Y C^T|| / max(1, ||B||)``; the face residual ``||Q V_perp||``;
    ``lambda_min(Y) > 0``; ``lambda_max(A Y + Y A^T) <= 0`` on the full space (``Q = 0`` for
    ``"lossless"``); ``lambda_min(V^T Q V)``. ``delta`` = (residual of all face equalities) /
    (smallest kept singular value of the face equality operator) bounds the distance from
    ``Y`` to an exact point of the face; margins must exceed ``ROOM x 2 ||A|| delta`` (plus a
    rounding floor), so that the exact point satisfies the LMI too.
    """
    n = A.shape[0]
    Y = 0.5 * (Y + Y.T)
    Q = -(A @ Y + Y @ A.T)
    if mode == "lossless":
        V = np.zeros((n, 0))
    elif V is None:
        fc = y_face(A, B, C, tol, mode=mode, hurwitz=True)
        V = fc.block("Q").V
    off = orth_complement(V, _rank_tol(V)) if V.shape[1] else np.eye(n)
    nA = max(1.0, float(np.linalg.norm(A, 2)))
    nY = float(np.linalg.norm(Y, 2))
    nQ = float(np.linalg.norm(Q, 2))
    nB = max(1.0, float(np.linalg.norm(B, 2)))
    eqm = B + A @ Y @ C.T
    eq = float(np.linalg.norm(eqm, 2))
    fres = float(np.linalg.norm(Q @ off, 2)) if off.size else 0.0
    floor = 10 * n * _EPS * nA * max(1.0, nY)
    delta = _y_face_distance(A, C, off, eqm, Q @ off if off.size else np.zeros((n, 0)), floor)
    scale = 2 * nA * delta + floor
    checks: list[Check] = []
    eq_tol = tol * max(1.0, nY)
    checks.append(Check("B + A Y C^T = 0", eq / nB <= eq_tol, eq / nB, eq_tol,
                        "relative residual ||B + A Y C^T|| / max(1, ||B||)"))
    ftol = eq_tol * max(1.0, nQ) * nA
    if off.size:
        label = "A Y + Y A^T = 0" if mode == "lossless" else "Q V_perp = 0 (face)"
        checks.append(Check(label, fres <= ftol, fres, ftol,
                            f"Q = -(A Y + Y A^T) vanishes on {off.shape[1]} forced direction(s)"))
    ly = _lmin(Y)
    need_y = max(ROOM * delta, ROOM * floor)
    checks.append(Check("Y > 0", _three_way(ly, need_y, -need_y), ly, need_y,
                        f"lambda_min(Y); cond(Y) = {np.linalg.cond(Y):.3g}"))
    lq = float(np.linalg.eigvalsh(-Q)[-1]) if n else -np.inf
    margin = np.inf
    if mode != "lossless":
        qtol = scale + tol * max(1.0, nQ)
        checks.append(Check("A Y + Y A^T <= 0", lq <= qtol, lq, qtol,
                            "lambda_max(A Y + Y A^T) on the full space"))
        S = V.T @ Q @ V
        margin = _lmin(S)
        need = max(ROOM * scale, tol)
        label = "Q > 0" if mode == "strict" else "V^T Q V > 0 (reduced face)"
        checks.append(Check(label, _three_way(margin, need, -scale) if V.shape[1] else True,
                            margin if np.isfinite(margin) else None, need,
                            f"lambda_min on {V.shape[1]} kept direction(s) of {n}"))
    res = {"equality": eq / nB, "face": fres, "delta": delta, "cond_Y": float(np.linalg.cond(Y)),
           "lambda_min_Y": ly, "lambda_max_AY_YAt": lq}
    return WitnessCheck(_combine(checks), tuple(checks), float(min(margin, ly)), res)


def _lambda(A, B, C, P):
    R1 = C @ B + (C @ B).T
    top = P @ A + A.T @ P
    off = P @ B - A.T @ C.T
    return np.block([[top, off], [off.T, -R1]])


def verify_p_witness(A: np.ndarray, B: np.ndarray, C: np.ndarray, P: np.ndarray, *,
                     tol: float, V: np.ndarray | None = None,
                     T: np.ndarray | None = None) -> WitnessCheck:
    """Re-verify a generalized-lemma witness ``P`` (ni-theory 2.3) in float64.

    ``T`` (default from :func:`p_face`: orthonormal basis of the observable subspace of
    ``(A, CA)``) is where ``P`` may be nonzero; ``V`` (default from :func:`p_face`) the
    directions of ``R^{n+m}`` where ``-Lambda(P)`` must be positive definite, ``Lambda`` must
    vanish on the rest. Checks ``P N_o = 0``, the face residual, ``P >= 0``
    (``lambda_min(T^T P T)`` with room), ``lambda_max(Lambda(P)) <= 0`` on the full space and
    the reduced margin; ``delta`` as in :func:`verify_y_witness`.
    """
    n, m = B.shape
    P = 0.5 * (P + P.T)
    if T is None or V is None:
        fc = p_face(A, B, C, tol)
        T = fc.T if T is None else T
        V = fc.block("-Lambda").V if V is None else V
    nT = T.shape[1]
    No = orth_complement(T, _rank_tol(T)) if nT < n else np.zeros((n, 0))
    off = orth_complement(V, _rank_tol(V)) if V.shape[1] < n + m else np.zeros((n + m, 0))
    L = _lambda(A, B, C, P)
    nA = max(1.0, float(np.linalg.norm(A, 2)), float(np.linalg.norm(B, 2)))
    nP = float(np.linalg.norm(P, 2)) if n else 0.0
    po = float(np.linalg.norm(P @ No, 2)) if No.size else 0.0
    fres = float(np.linalg.norm(L @ off, 2)) if off.size else 0.0

    def lam_lin(Prs: np.ndarray) -> np.ndarray:
        Pf = T[None] @ Prs @ T.T[None]
        k = Prs.shape[0]
        M = np.zeros((k, n + m, n + m))
        M[:, :n, :n] = Pf @ A + np.swapaxes(Pf @ A, 1, 2)
        M[:, :n, n:] = Pf @ B
        M[:, n:, :n] = np.swapaxes(Pf @ B, 1, 2)
        return M

    sig = _sigma_plus(linear_map_matrix(lam_lin, nT, off)) if off.size and nT else np.inf
    delta = float(np.hypot(po, fres / sig if np.isfinite(sig) else 0.0))
    floor = 10 * (n + m) * _EPS * nA * max(1.0, nP, float(np.linalg.norm(C, 2)))
    scale = 2 * nA * delta + floor
    ctol = tol * max(1.0, nP) * nA
    checks = [Check("P N_o = 0", po <= ctol, po, ctol,
                    f"P vanishes on the {No.shape[1]}-dim unobservable subspace of (A, CA)")]
    if off.size:
        checks.append(Check("Lambda V_perp = 0 (face)", fres <= ctol, fres, ctol,
                            f"Lambda(P) vanishes on {off.shape[1]} forced direction(s)"))
    lp = _lmin(T.T @ P @ T) if nT else np.inf
    need = max(ROOM * scale, tol)
    checks.append(Check("P >= 0", _three_way(lp, need, -scale) if nT else True,
                        lp if np.isfinite(lp) else None, need,
                        f"lambda_min(T^T P T) on the {nT}-dim observable part"))
    lmax = float(np.linalg.eigvalsh(L)[-1])
    ltol = scale + tol * max(1.0, float(np.linalg.norm(L, 2)))
    checks.append(Check("Lambda(P) <= 0", lmax <= ltol, lmax, ltol,
                        "lambda_max(Lambda(P)) on the full space"))
    margin = _lmin(V.T @ (-L) @ V) if V.shape[1] else np.inf
    checks.append(Check("-V^T Lambda V > 0 (reduced face)",
                        _three_way(margin, need, -scale) if V.shape[1] else True,
                        margin if np.isfinite(margin) else None, need,
                        f"lambda_min on {V.shape[1]} kept direction(s) of {n + m}"))
    res = {"P_No": po, "face": fres, "delta": delta, "lambda_max_Lambda": lmax,
           "cond_P_reduced": float(np.linalg.cond(T.T @ P @ T)) if nT else 1.0}
    return WitnessCheck(_combine(checks), tuple(checks), float(min(margin, lp)), res)


# ----------------------------------------------------------------- margin solve
@dataclass(frozen=True)
class _Solve:
    z: np.ndarray | None
    t: float | None
    info: dict
    duals: list | None = None


def _solve_margin(face: Face, solver: str, solver_options: dict, verbose: bool) -> _Solve:
    """maximise t s.t. S_i(z) >= t I, t <= 1, ||z||_2 <= rho (module docstring)."""
    d = face.space.d
    blocks = [b for b in face.blocks if b.r]
    if d == 0:
        t = min((_lmin(b.value(np.zeros(0))) for b in blocks), default=np.inf)
        return _Solve(np.zeros(0), float(t), {"name": "none", "status": "no free coordinates",
                                              "margin": float(t), "variables": 0})
    import cvxpy as cp

    rho = 1e3 * max(1.0, float(np.linalg.norm(face.space.x0)))
    z = cp.Variable(d)
    t = cp.Variable()
    cons = []
    for b in blocks:
        S = cp.reshape(b.F @ z + b.g, (b.r, b.r), order="C")
        cons.append(0.5 * (S + S.T) - t * np.eye(b.r) >> 0)
    npsd = len(cons)
    cons += [t <= 1, cp.SOC(cp.Constant(rho), z)]
    prob = cp.Problem(cp.Maximize(t), cons)
    opts = {"accept_unknown": True} if solver.upper() == "CLARABEL" else {}
    opts.update(solver_options)
    info: dict[str, Any] = {"name": solver, "variables": d, "rho": rho,
                            "blocks": {b.name: b.r for b in blocks}}
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            # the status is reported in the certificate and the point is re-checked anyway
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            prob.solve(solver=solver, verbose=verbose, **opts)
        status = str(prob.status)
    except cp.error.SolverError as exc:
        status = f"solver_error: {exc}"
    info["wall_time"] = time.perf_counter() - t0
    info["status"] = status
    stats = getattr(prob, "_solver_stats", None)
    if stats is not None:
        info["solve_time"] = stats.solve_time
        info["iterations"] = stats.num_iters
    ct = getattr(prob, "_compilation_time", None)
    if ct is not None:
        info["compile_time"] = ct
    if z.value is None or t.value is None:
        return _Solve(None, None, info)
    info["margin"] = float(t.value)
    duals = [None if c.dual_value is None else np.asarray(c.dual_value, float).reshape(b.r, b.r)
             for c, b in zip(cons[:npsd], blocks)]
    full = []
    it = iter(duals)
    for b in face.blocks:
        full.append(next(it) if b.r else None)
    return _Solve(np.asarray(z.value, float), float(t.value), info, full)


# ------------------------------------------------------------- exact conditions
def _hurwitz(A: np.ndarray, tol: float) -> tuple[bool | None, Check]:
    """A Hurwitz, decided by a Lyapunov certificate.

    ``X = X^T`` solving ``A^T X + X A = -I`` (scipy) is accepted when ``lambda_min(X) > 0``
    with room and the residual ``E = A^T X + X A + I`` has ``||E|| <= 1/2``: then
    ``A^T X + X A <= -I/2 < 0`` with ``X > 0``, so A is Hurwitz. An eigenvalue with
    ``Re > 100 tol`` is a verified pole in the open right half plane (``False``); anything
    else is undecided (``None``). An eigenvalue with ``Re >= -100 eps ||A||`` is a pole on the
    imaginary axis to working precision (``False``).
    """
    n = A.shape[0]
    if n == 0:
        return True, Check("A Hurwitz", True, None, None, "no states")
    ev = np.linalg.eigvals(A)
    worst = float(np.max(ev.real))
    margin = ROOM * tol
    if worst > margin:
        return False, Check("A Hurwitz", False, worst, margin,
                            f"pole with Re = {worst:.3g} > 0 (minimal realization: a pole of G)")
    axis = ROOM * _EPS * max(1.0, float(np.linalg.norm(A, 2)))
    if worst > -axis:
        return False, Check("A Hurwitz", False, worst, axis,
                            f"pole on the imaginary axis to working precision (max Re = {worst:.3g}, "
                            f"|Re| <= 100 eps ||A||; minimal realization: a pole of G)")
    with np.errstate(all="ignore"):
        X = sla.solve_continuous_lyapunov(A.T, -np.eye(n))
    X = 0.5 * (X + X.T)
    if not np.all(np.isfinite(X)):
        return None, Check("A Hurwitz", None, worst, margin, "Lyapunov equation not solvable")
    res = float(np.linalg.norm(A.T @ X + X @ A + np.eye(n), 2))
    lx = _lmin(X)
    ok = res <= 0.5 and lx > ROOM * n * _EPS * float(np.linalg.norm(X, 2))
    return (True if ok else None), Check(
        "A Hurwitz", True if ok else None, worst, margin,
        f"max Re(eig A) = {worst:.3g}; Lyapunov A^T X + X A = -I: lambda_min(X) = {lx:.3g}, "
        f"||residual|| = {res:.2g} (<= 1/2 needed)")


def _H(sys: LTISystem, w: np.ndarray) -> np.ndarray:
    G = freqresp(sys, w)
    return 1j * (G - np.conj(np.swapaxes(G, 1, 2)))


def _phi_axis_frequencies(sys: LTISystem) -> np.ndarray:
    """Imaginary parts of the zeros of ``Phi(s) = G(s) - G^T(-s)`` near the axis (and of the
    imaginary-axis poles): the only frequencies where the inertia of ``H`` can change."""
    A, B, C = sys.A, sys.B, sys.C
    n, m = B.shape
    At = sla.block_diag(A, -A.T)
    Bt = np.vstack([B, C.T])
    Ct = np.hstack([C, B.T])
    M = np.block([[At, Bt], [Ct, np.zeros((m, m))]])
    N = sla.block_diag(np.eye(2 * n), np.zeros((m, m)))
    with np.errstate(all="ignore"):
        ev = sla.eig(M, N, right=False)
    ev = ev[np.isfinite(ev)]
    ev = np.concatenate([ev, np.linalg.eigvals(A)])
    near = np.abs(ev.real) <= 1e-6 * (1 + np.abs(ev))
    w = np.abs(ev[near].imag)
    return np.unique(w[w > 1e-12])


def _find_violation(sys: LTISystem, tol: float, extra: tuple[float, ...] = ()) -> dict | None:
    """A frequency with ``lambda_min(H(w)) < 0`` verified by direct evaluation, or None.

    Test frequencies: one inside every interval cut by the axis zeros of ``Phi`` (ni-theory
    3.1), and ``extra`` (e.g. large w when ``R1`` has a negative eigenvalue)."""
    cuts = _phi_axis_frequencies(sys) if sys.n else np.zeros(0)
    scale = max(1.0, float(np.linalg.norm(sys.A, 2)) if sys.n else 1.0)
    pts = list(extra)
    if cuts.size:
        pts += [cuts[0] / 2, 2 * cuts[-1]] + list(np.sqrt(cuts[1:] * cuts[:-1]))
    pts += [1e-3 / scale, 1.0, scale, 1e3 * scale]
    poles = np.abs(np.linalg.eigvals(sys.A).imag) if sys.n else np.zeros(0)
    best = None
    for w in sorted(set(float(p) for p in pts if p > 0)):
        if poles.size and np.min(np.abs(poles - w)) < 1e-9 * max(1.0, w):
            continue
        try:
            Hw = _H(sys, np.array([w]))[0]
            gw = freqresp(sys, [w])[0]
        except ModelError:
            continue
        lam, vec = np.linalg.eigh(0.5 * (Hw + Hw.conj().T))
        gtol = tol * max(1.0, float(np.linalg.norm(gw, 2)))
        if lam[0] < -ROOM * gtol and (best is None or lam[0] / gtol < best["ratio"]):
            best = {"omega": w, "lambda_min_H": float(lam[0]), "vector": vec[:, 0], "tol": gtol,
                    "ratio": float(lam[0] / gtol)}
    return best


def sni_rank_test(A: np.ndarray, C: np.ndarray, V: np.ndarray, tol: float,
                  seed: int = 0) -> tuple[bool | None, Check, dict]:
    """Grid-free rank condition of the SNI lemma (module docstring).

    ``T(s) = V^T (sI - A^T)^{-1} C^T`` must have full column rank ``m`` on ``s = jw, w > 0``.
    Candidates: invariant zeros of ``K^T T(s)``, ``K`` a random orthonormal ``r x m`` matrix
    (Rosenbrock pencil, generalized eigenvalues, infinite ones discarded); each candidate
    within ``1e-4 (1 + |s|)`` of the axis is checked by ``sigma_min(T(j Im s))``.
    """
    n, m = A.shape[0], C.shape[0]
    r = V.shape[1]
    if r < m:
        return False, Check("SNI rank condition", False, r, m,
                            f"the reduced witness has rank {r} < m = {m}: H(w) is singular for "
                            "every w (H = w T^* S T with T of rank <= r)"), {"rank": r}
    rng = np.random.default_rng(seed)
    K = np.linalg.qr(rng.standard_normal((r, m)))[0]
    Ct = K.T @ V.T

    def T_at(w: float) -> np.ndarray:
        return V.T @ np.linalg.solve(1j * w * np.eye(n) - A.T, C.T)

    nC = max(float(np.linalg.norm(C, 2)), _EPS)

    def smin(w: float) -> tuple[float, float]:
        """sigma_min(T(jw)) and its scale ||V^T R(jw)^*|| ||C|| (an upper bound of ||T(jw)||)."""
        Rt = V.T @ np.linalg.inv(1j * w * np.eye(n) - A.T)
        s = np.linalg.svd(Rt @ C.T, compute_uv=False)
        return float(s[-1]), nC * float(np.linalg.norm(Rt, 2))

    # regularity (full normal rank) at a generic point: sigma_min / sigma_max of T(jw_r)
    ev_a = np.abs(np.linalg.eigvals(A))
    w_r = float(rng.uniform(0.5, 2.0)) * float(np.exp(np.mean(np.log(np.maximum(ev_a, 1e-12)))))
    sv = np.linalg.svd(T_at(w_r), compute_uv=False)
    ktol = 1e3 * max(tol, _EPS)
    if sv[-1] <= ktol * sv[0]:
        return False, Check("SNI rank condition", False, float(sv[-1] / sv[0]), ktol,
                            f"T(jw) is rank deficient at a generic frequency w = {w_r:.3g}: "
                            "H(w) singular for all w"), {"omega": w_r}
    M = np.block([[A.T, C.T], [Ct, np.zeros((m, m))]])
    N = sla.block_diag(np.eye(n), np.zeros((m, m)))
    with np.errstate(all="ignore"):
        ev = sla.eig(M, N, right=False)
    ev = ev[np.isfinite(ev)]
    wmax = 1e6 * max(1.0, float(np.linalg.norm(A, 2)))
    cand = ev[(np.abs(ev.real) <= 1e-4 * (1 + np.abs(ev))) & (ev.imag > 0) & (np.abs(ev) < wmax)]
    worst = (np.inf, None)
    for s0 in cand:
        w0 = float(s0.imag)
        lo, hi = smin(w0)
        rel = lo / max(hi, _EPS)
        if rel < worst[0]:
            worst = (rel, w0)
    info = {"candidates": int(cand.size), "zeros": int(ev.size)}
    if worst[1] is None:
        return True, Check("SNI rank condition", True, None, None,
                           f"no invariant zero of K^T T(s) near the imaginary axis ({ev.size} finite "
                           "zeros): T(jw) has full column rank for all w > 0"), info
    rel, w0 = worst
    info["omega"] = w0
    need = ROOM * max(tol, 1e3 * _EPS)
    if rel >= need:
        return True, Check("SNI rank condition", True, rel, need,
                           f"{cand.size} near-axis candidate(s); smallest relative sigma_min(T(jw)) "
                           f"= {rel:.3g} at w = {w0:.6g}"), info
    passed = False if rel <= 10 * max(tol, 1e3 * _EPS) else None
    return passed, Check("SNI rank condition", passed, rel, need,
                         f"T(jw) loses rank at w = {w0:.6g} (relative sigma_min {rel:.3g}): "
                         "H(w0) singular to working precision"), info


def modal_witness(A: np.ndarray, B: np.ndarray, C: np.ndarray, tol: float, *,
                  solver: str = "CLARABEL",
                  solver_options: dict | None = None
                  ) -> tuple[np.ndarray | None, np.ndarray | None, dict]:
    """Block-diagonal Y-lemma witness from a modal decomposition (fast path).

    With distinct eigenvalues, ``A = T diag(A_i) T^{-1}`` with real 1x1 / 2x2 blocks
    (``T`` from the eigenvectors, conditioning checked). If every modal subsystem
    ``(A_i, (T^{-1}B)_i, (CT)_i)`` has a re-verified NI witness ``Y_i`` (reduced LMI of
    :func:`y_face`), then ``Y = T diag(Y_i) T^T`` satisfies ``B + A Y C^T = 0`` and
    ``Q = T diag(Q_i) T^T >= 0`` for the full system. This holds for sums of NI modes (e.g.
    lightly damped structures ``sum psi_i psi_i^T / (s^2 + 2 zeta_i w_i s + w_i^2)``); a
    modal term need not be NI in general, and then ``None`` is returned (the dense LMI is
    used). Also returned: an orthonormal basis ``V`` of ``range(Q) = T range(diag(Q_i))``, the
    face on which the caller re-verifies ``Y`` (full realization, :func:`verify_y_witness`).
    """
    n = A.shape[0]
    info: dict[str, Any] = {"path": "modal", "name": solver, "status": "per-mode LMIs"}
    lam, X = np.linalg.eig(A)
    gap = np.abs(lam[:, None] - lam[None, :]) + np.diag(np.full(n, np.inf))
    if n < 2 or np.min(gap) <= 1e-8 * (1.0 + float(np.max(np.abs(lam)))):
        info["aborted"] = "repeated eigenvalues"
        return None, None, info
    cols, groups = [], []
    for i in range(n):
        if lam[i].imag < 0:
            continue
        x = X[:, i]
        if lam[i].imag == 0:
            groups.append([len(cols)])
            v = x.real
            cols.append(v / np.linalg.norm(v))
        else:
            groups.append([len(cols), len(cols) + 1])
            nr = np.linalg.norm(x)
            cols += [x.real / nr, x.imag / nr]
    if len(cols) != n:
        info["aborted"] = "eigenvalue pairing"
        return None, None, info
    T = np.column_stack(cols)
    cond = float(np.linalg.cond(T))
    info["cond_T"] = cond
    if cond > 1e6:
        info["aborted"] = "ill-conditioned modal basis"
        return None, None, info
    Ti = np.linalg.inv(T)
    At, Bt, Ct = Ti @ A @ T, Ti @ B, C @ T
    mask = np.zeros((n, n), bool)
    for g in groups:
        mask[np.ix_(g, g)] = True
    if np.linalg.norm(np.where(mask, 0.0, At)) > 1e-9 * max(1.0, float(np.linalg.norm(A, 2))) * cond:
        info["aborted"] = "not block diagonal"
        return None, None, info
    Yt = np.zeros((n, n))
    Vcols = []
    for g in groups:
        Ai, Bi, Ci = At[np.ix_(g, g)], Bt[g], Ct[:, g]
        fc = y_face(Ai, Bi, Ci, tol, mode="ni", hurwitz=bool(np.max(np.linalg.eigvals(Ai).real) < 0))
        if fc.space.residual > 1e3 * max(fc.space.tol, _EPS) * max(1.0, float(np.linalg.norm(fc.space.x0))):
            info["aborted"] = f"modal block {g} has no witness"
            return None, None, info
        sol = _solve_margin(fc, solver, solver_options or {}, False)
        info["solve_time"] = info.get("solve_time", 0.0) + float(sol.info.get("solve_time") or 0.0)
        info["iterations"] = info.get("iterations", 0) + int(sol.info.get("iterations") or 0)
        info["solver_calls"] = info.get("solver_calls", 0) + (1 if fc.space.d else 0)
        info["min_block_margin"] = min(info.get("min_block_margin", np.inf), float(sol.t or -np.inf))
        if sol.z is None or sol.t is None or sol.t <= 0:
            info["aborted"] = f"modal block {g}: margin {sol.t}"
            return None, None, info
        Yi = fc.lift(sol.z)
        bq = fc.block("Q")
        chk = verify_y_witness(Ai, Bi, Ci, Yi, tol=tol, V=None if bq is None else bq.V)
        if chk.ok is not True:
            info["aborted"] = f"modal block {g} witness not verified"
            return None, None, info
        Yt[np.ix_(g, g)] = 0.5 * (Yi + Yi.T)
        Vi = np.eye(len(g)) if bq is None else bq.V
        emb = np.zeros((n, Vi.shape[1]))
        emb[g] = Vi
        Vcols.append(T @ emb)
    info["blocks"] = len(groups)
    Vm = np.hstack(Vcols)
    Vm = np.linalg.qr(Vm)[0] if Vm.shape[1] else Vm
    return T @ Yt @ T.T, Vm, info


# ------------------------------------------------------------------- the method
def _balanced(sys: LTISystem) -> tuple[LTISystem, np.ndarray]:
    """State balancing ``A -> T^{-1} A T`` with ``T = diag(2^k)`` (scipy ``matrix_balance``).

    Powers of two make the similarity exact in floating point; companion-form realizations
    (scipy ``tf2ss``) of plants with fast or slow poles are badly scaled without it.
    """
    if sys.n == 0:
        return sys, np.ones(0)
    _, (sc, _) = sla.matrix_balance(sys.A, permute=False, separate=True)
    sc = np.asarray(sc, float)
    Ab = sys.A * (1.0 / sc)[:, None] * sc[None, :]
    return LTISystem(_ro(Ab), _ro(sys.B / sc[:, None]), _ro(sys.C * sc[None, :]), sys.D,
                     name=sys.name), sc


def _witness(name: str, Xb: np.ndarray, V: np.ndarray | None, sc: np.ndarray) -> dict:
    """Witness in the coordinates of the minimal realization and in the balanced ones.

    ``Y = T Y_b T^T`` (Y-lemma), ``P = T^{-1} P_b T^{-1}`` (generalized lemma), ``T = diag(sc)``.
    """
    X = sc[:, None] * Xb * sc[None, :] if name == "Y" else Xb / sc[:, None] / sc[None, :]
    out: dict[str, Any] = {name: _ro(0.5 * (X + X.T)), f"{name}_balanced": _ro(Xb), "balance": _ro(sc)}
    if V is not None:
        out["V_balanced"] = _ro(V)
    return out


def _minimal_matches(orig: LTISystem, mnl: LTISystem) -> Check | None:
    """Independent guard: the minimal realization must have the same frequency response.

    Compared at ``w = 1`` and at ``1.37 |lambda|`` for the eigenvalues of the original A
    (relative error ``1e-6``). ``None`` when no state was removed.
    """
    if mnl.n == orig.n:
        return None
    lam = np.abs(np.linalg.eigvals(orig.A)) if orig.n else np.zeros(0)
    lam = lam[lam > 0]
    w = np.unique(np.concatenate([[1.0], 1.37 * lam]))
    if w.size > 12:
        w = np.quantile(w, np.linspace(0, 1, 12))
    try:
        G1, G2 = freqresp(orig, w), freqresp(mnl, w)
    except Exception:  # evaluation at a pole: no independent comparison possible
        return None
    err = np.max(np.abs(G1 - G2), axis=(1, 2))
    ref = np.maximum(np.max(np.abs(G1), axis=(1, 2)), 1e-300)
    rel = float(np.max(err / ref))
    ok = rel <= 1e-6
    return Check("minimal realization matches", ok, rel, 1e-6,
                 "relative difference of G(jw) between the model and its minimal realization"
                 if ok else
                 f"the minimal realization (n = {mnl.n} of {orig.n}) changes G(jw) by {rel:.3g} "
                 "(relative): the minreal tolerance is too coarse for this realization; pass "
                 "minreal_tol or a better-scaled model")


def _viol_witness(viol: dict) -> dict:
    """Violating frequency, as top-level keys and as a ``"violation"`` record."""
    rec = {"omega": viol["omega"], "lambda_min_H": viol["lambda_min_H"],
           "eigenvector": _ro_c(viol["vector"]), "tol": viol["tol"]}
    return {"omega": viol["omega"], "lambda_min_H": viol["lambda_min_H"], "violation": rec}


def _ro_c(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=complex, copy=True)
    a.setflags(write=False)
    return a


def _inconclusive(prep, prop, checks, reasons, witness=None, solver=None) -> Certificate:
    return Certificate(prop, "inconclusive", "lmi", witness=witness or {}, checks=tuple(checks),
                       reasons=tuple(reasons), solver=solver or {}, system=prep.info)


def _fails(prep, prop, checks, reasons, witness=None, solver=None) -> Certificate:
    return Certificate(prop, "fails", "lmi", witness=witness or {}, checks=tuple(checks),
                       reasons=tuple(reasons), solver=solver or {}, system=prep.info)




def certify_lmi(system: LTISystem, prop: str, **options: Any) -> Certificate:
    """Certify ``prop`` in {"ni", "sni", "ssni", "lossless"} by the LMI lemmas.

    Options
    -------
    solver : str
        cvxpy solver name, default ``"CLARABEL"``.
    solver_options : dict
        Passed to the solver (Clarabel: ``accept_unknown=True`` is set unless overridden).
    verbose : bool
    modal : bool
        Try the modal fast path (per-mode LMIs, order >= ``MODAL_MIN_N``) before the dense LMI
        (default ``True``); the assembled witness is re-checked on the full system either way.
    realization, rtol, minreal_tol
        See :func:`nisynth.certify.common.prepare`.

    Returns
    -------
    Certificate
        ``witness`` holds ``Y`` (or ``P``) and the reduced basis; ``solver`` the solver name,
        status, times, iterations, margin ``t``, residuals and conditioning.
    """
    opts = check_options("lmi", options)
    solver = opts.pop("solver", "CLARABEL")
    solver_options = opts.pop("solver_options", None) or {}
    verbose = bool(opts.pop("verbose", False))
    modal = opts.pop("modal", True)
    if not isinstance(modal, bool):
        raise ArgumentError(f"modal must be True or False, got {modal!r}")
    if not isinstance(solver, str):
        raise ArgumentError(f"solver must be a cvxpy solver name (str), got {solver!r}")
    if not isinstance(solver_options, dict):
        raise ArgumentError(f"solver_options must be a dict, got {type(solver_options).__name__}")
    prep = prepare(system, prop, realization=opts.get("realization", "internal"),
                   minreal_tol=opts.get("minreal_tol"), rtol=opts.get("rtol"))
    prop = prep.prop
    if prep.failed is not None:
        return fail_certificate(prep, "lmi")
    mchk = _minimal_matches(prep.original, prep.minimal)
    sys, bal = _balanced(prep.minimal)
    tol = rel_tol(sys, opts.get("rtol"))
    checks = list(prep.checks)
    if mchk is not None:
        checks.append(mchk)
        if mchk.passed is not True:
            return _inconclusive(prep, prop, checks, [mchk.detail])
    reasons = [f"lemmas applied to the minimal realization (n = {sys.n}, state-balanced by an exact "
               "power-of-2 diagonal similarity), so their necessity parts apply"]
    if prep.marginal is not None:
        reasons.append(f"precondition undecided: {prep.marginal.detail}")
    A, B, C = sys.A, sys.B, sys.C
    n = sys.n
    t_start = time.perf_counter()

    if n == 0:
        if prop in ("sni", "ssni"):
            return _fails(prep, prop, checks, reasons + ["static gain: H(w) = 0 is not positive definite"])
        if prep.marginal is not None:
            return _inconclusive(prep, prop, checks, reasons)
        checks.append(Check("H(w) = 0", True, 0.0, tol, "static gain with D = D^T"))
        return Certificate(prop, "holds", "lmi", checks=tuple(checks),
                           reasons=tuple(reasons + ["static symmetric gain: H(w) = 0"]),
                           system=prep.info)

    # --- exact necessary conditions --------------------------------------------------
    ev = np.linalg.eigvals(A)
    worst = float(np.max(ev.real))
    nA = max(1.0, float(np.linalg.norm(A, 2)))
    if worst > ROOM * tol:
        checks.append(Check("no poles in Re s > 0", False, worst, ROOM * tol,
                            "minimal realization: an eigenvalue of A is a pole of G"))
        return _fails(prep, prop, checks, reasons + [f"G has a pole with Re = {worst:.6g} > 0"],
                      {"poles": _ro(ev.real), "poles_imag": _ro(ev.imag)})
    R1 = C @ B + (C @ B).T
    lam1 = np.linalg.eigvalsh(R1)
    r1tol = tol * max(1.0, float(np.max(np.abs(lam1))))
    if lam1[0] < -ROOM * r1tol:
        big = 1e3 * nA * max(1.0, float(np.linalg.norm(C, 2) * np.linalg.norm(B, 2)))
        viol = _find_violation(sys, tol, (big, 10 * big))
        checks.append(Check("CB + B^T C^T >= 0", False, float(lam1[0]), r1tol,
                            "lim w H(w) = CB + B^T C^T has a negative eigenvalue, so H(w) < 0 "
                            "for large w"))
        wit = {"R1_eigenvalues": _ro(lam1)}
        if viol:
            wit.update(_viol_witness(viol))
        return _fails(prep, prop, checks, reasons + ["CB + B^T C^T is not positive semidefinite"], wit)
    if prop == "ssni":
        if lam1[0] <= ROOM * r1tol:
            checks.append(Check("CB + B^T C^T > 0", False, float(lam1[0]), ROOM * r1tol,
                                "SSNI needs lim w H(w) = CB + B^T C^T > 0"))
            return _fails(prep, prop, checks,
                          reasons + ["lim w H(w) = CB + B^T C^T is singular to working precision "
                                     "(a relative-degree-two direction): not SSNI"],
                          {"R1_eigenvalues": _ro(lam1)})
        checks.append(Check("CB + B^T C^T > 0", True, float(lam1[0]), ROOM * r1tol,
                            "lim w H(w) > 0"))

    # the generalized lemma is valid for every A; the Y-lemma needs A safely invertible
    singular_A = float(np.linalg.svd(A, compute_uv=False)[-1]) <= SINGULAR_A_RTOL * nA
    hurwitz, hcheck = _hurwitz(A, tol)
    if prop in ("sni", "ssni"):
        checks.append(hcheck)
        if hurwitz is False:
            return _fails(prep, prop, checks, reasons + [hcheck.detail])
        if hurwitz is None:
            return _inconclusive(prep, prop, checks, reasons + [hcheck.detail])
    if prop == "ssni":
        L0 = C @ np.linalg.solve(A, np.linalg.solve(A, B))
        L0 = L0 + L0.T
        l0 = np.linalg.eigvalsh(L0)
        l0tol = ROOM * tol * max(1.0, float(np.max(np.abs(l0))))
        ok0 = _three_way(float(l0[0]), l0tol, -l0tol)
        checks.append(Check("C A^-2 B + (.)^T > 0", ok0, float(l0[0]), l0tol,
                            "lim H(w)/w at w -> 0+ (SSNI condition 4)"))
        if ok0 is None:
            return _inconclusive(prep, prop, checks, reasons + [
                "lim H(w)/w = C A^-2 B + (C A^-2 B)^T is positive definite only to a tolerance"])
        if ok0 is False:
            return _fails(prep, prop, checks,
                          reasons + ["lim H(w)/w = C A^-2 B + (C A^-2 B)^T is not positive definite"])
    if prop == "lossless":
        pw = np.abs(ev.imag)
        wt = np.array([w for w in np.array([0.3719, 1.3137, 4.1173]) * nA
                       if np.min(np.abs(pw - w)) > 1e-6 * w])
        try:
            Hs = _H(sys, wt)
            gs = freqresp(sys, wt)
        except ModelError:
            wt, Hs, gs = np.zeros(0), np.zeros((0, 1, 1)), np.zeros((0, 1, 1))
        hn = np.array([np.linalg.norm(h, 2) for h in Hs])
        gn = np.array([np.linalg.norm(g, 2) for g in gs])
        htol = ROOM * tol * np.maximum(1.0, gn)
        if hn.size and np.any(hn > htol):
            k = int(np.argmax(hn / htol))
            checks.append(Check("H(w) = 0", False, float(hn[k]), float(htol[k]),
                                f"lossless needs H(w) = 0; ||H({wt[k]:.4g})|| = {hn[k]:.3g}"))
            return _fails(prep, prop, checks, reasons + ["H(w) is not identically zero"],
                          {"omega": float(wt[k]), "norm_H": float(hn[k])})
        if singular_A:
            return _inconclusive(prep, prop, checks, reasons + [
                "pole at the origin: the lossless lemma 2.6 needs det A != 0 (no sound LMI test here)"])

    # --- build and solve the reduced LMI -----------------------------------------------
    use_p = singular_A
    mode = {"ssni": "strict", "lossless": "lossless"}.get(prop, "ni")
    if modal and not use_p and mode == "ni" and n >= MODAL_MIN_N:
        t_fast = time.perf_counter()
        Yf, Vd, finfo = modal_witness(A, B, C, tol, solver=solver, solver_options=solver_options)
        if Yf is not None:
            wcf = verify_y_witness(A, B, C, Yf, tol=tol, V=Vd, mode="ni")
            finfo["recheck_ok"] = wcf.ok
            if wcf.ok is True:
                checks.extend(wcf.checks)
                finfo.update({"residuals": wcf.residuals, "recheck_margin": wcf.margin,
                              "margin": finfo.get("min_block_margin"),
                              "total_time": time.perf_counter() - t_start,
                              "fast_path_time": time.perf_counter() - t_fast})
                reasons.append("det A != 0: NI lemma of Xiong, Petersen, Lanzon 2010 (ni-theory 2.2); "
                               "witness assembled from the modal blocks (block-diagonal in modal "
                               "coordinates) and re-verified on the full realization")
                return _finish(prep, prop, checks, reasons, _witness("Y", Yf, Vd, bal), finfo,
                               A, C, tol, Vd, wcf, "Y")
        modal_note = finfo
    else:
        modal_note = None
    t_face = time.perf_counter()
    if use_p:
        face = p_face(A, B, C, tol)
        reasons.append("A is singular (pole at the origin): generalized lemma of Mabrok et al. "
                       "2014 (ni-theory 2.3), P = T P_r T^T on the observable part of (A, CA)")
    else:
        face = y_face(A, B, C, tol, mode=mode, hurwitz=bool(hurwitz))
        reasons.append({"ni": "det A != 0: NI lemma of Xiong, Petersen, Lanzon 2010 (ni-theory 2.2)",
                        "strict": "strict Y-LMI of ni-theory 2.5 (sufficient for SSNI)",
                        "lossless": "lossless lemma (ni-theory 2.6)"}[mode])
    face_time = time.perf_counter() - t_face
    red = {"free_coordinates": face.space.d, "equalities_kept": face.space.rank,
           "face_null_R1": int(face.U0.shape[1]), "dropped_constant_directions": face.dropped,
           "blocks": {b.name: b.r for b in face.blocks}, "face_time": face_time,
           "equality_consistency": face.space.residual}
    eq_tol = 1e3 * max(face.space.tol, _EPS) * max(1.0, float(np.linalg.norm(face.space.x0)))
    # the face is exact when the null eigenvalues of R1 vanish to rounding level
    null_eigs = face.r1_eigs[np.abs(face.r1_eigs) <= face.r1_tol]
    face_exact = bool(null_eigs.size == 0 or np.max(np.abs(null_eigs)) <= ROOM * _EPS * max(
        1.0, float(np.linalg.norm(C, 2) * np.linalg.norm(B, 2))))
    red["face_exact"] = face_exact
    if face.space.residual > eq_tol:
        viol = _find_violation(sys, tol)
        checks.append(Check("face equalities consistent", False, face.space.residual, eq_tol,
                            "the equalities the lemma forces have no solution"))
        if viol:
            return _fails(prep, prop, checks, reasons + [
                f"the reduced LMI is empty and H({viol['omega']:.6g}) has eigenvalue "
                f"{viol['lambda_min_H']:.3g} < 0"], _viol_witness(viol),
                          {"reduction": red})
        if mode == "strict" or not face_exact:
            return _inconclusive(prep, prop, checks, reasons + [
                "the reduced LMI is empty, but the face uses eigenvalues of CB + B^T C^T that are "
                "only zero to a tolerance (or the test is only sufficient)"], solver={"reduction": red})
        return _fails(prep, prop, checks, reasons + [
            "the linear equalities forced by the lemma (B + A Y C^T = 0 and the face of "
            "null(CB + B^T C^T)) are inconsistent: no witness exists"], solver={"reduction": red})

    main_name = "-Lambda" if use_p else ("Y" if mode == "lossless" else "Q")

    def recheck(fc: Face, z: np.ndarray) -> tuple[np.ndarray, WitnessCheck]:
        Xw = fc.lift(z)
        mb = fc.block(main_name)
        if use_p:
            return Xw, verify_p_witness(A, B, C, Xw, tol=tol, V=None if mb is None else mb.V, T=fc.T)
        return Xw, verify_y_witness(A, B, C, Xw, tol=tol, V=None if mb is None else mb.V, mode=mode)

    rounds: list[dict] = []
    while True:
        sol = _solve_margin(face, solver, solver_options, verbose)
        rounds.append({k: sol.info.get(k) for k in ("status", "margin", "solve_time", "compile_time",
                                                    "iterations", "wall_time", "variables")})
        if sol.z is None:
            break
        X, wc = recheck(face, sol.z)
        if wc.ok is True or mode != "ni" or len(rounds) > MAX_REDUCTIONS:
            break
        if sol.t is None or abs(sol.t) > DUAL_REDUCE_T or sol.duals is None:
            break
        # facial reduction from the dual: sum <Z_i, S_i(z)> = t* ~ 0 on the whole family
        duals = [Z if b.name == main_name else None for Z, b in zip(sol.duals, face.blocks)]
        space2, blocks2, removed = reduce_by_dual(face.space, list(face.blocks), duals,
                                                  1e-6, RANK_RTOL)
        if removed == 0:
            break
        cleaned = []
        for bl in blocks2:
            sc = max(1.0, float(np.max(np.abs(bl.F))) if bl.F.size else 0.0,
                     float(np.max(np.abs(bl.g))) if bl.g.size else 0.0)
            cleaned.append(drop_constant_null(bl, RANK_RTOL * sc)[0])
        face = replace(face, space=space2, blocks=tuple(cleaned), dropped=face.dropped + removed)
        red["dual_reductions"] = red.get("dual_reductions", 0) + 1
    info = dict(sol.info)
    info["reduction"] = red
    if modal_note is not None:
        info["modal_attempt"] = modal_note
    info["rounds"] = rounds
    red["free_coordinates"] = face.space.d
    red["blocks"] = {bl.name: bl.r for bl in face.blocks}
    if sol.z is None:
        viol = _find_violation(sys, tol) if prop != "ssni" else None
        if viol:
            return _fails(prep, prop, checks, reasons + [
                f"solver returned no point ({info['status']}); violating frequency "
                f"w = {viol['omega']:.6g}: lambda_min(H) = {viol['lambda_min_H']:.3g}"],
                _viol_witness(viol), info)
        return _inconclusive(prep, prop, checks, reasons + [
            f"solver returned no point ({info['status']})"], solver=info)
    checks.extend(wc.checks)
    info.update({"residuals": wc.residuals, "recheck_margin": wc.margin})
    info["total_time"] = time.perf_counter() - t_start
    name = "P" if use_p else "Y"
    main = face.block(main_name)
    witness = _witness(name, X, None if main is None else main.V, bal)

    if wc.ok is not True:
        t_star = sol.t if sol.t is not None else np.nan
        no_free = face.space.d == 0 and not red.get("dual_reductions") and face_exact
        sign_bad = any(c.passed is False for c in wc.checks if c.name in _SIGN_CHECKS)
        eqs_ok = all(c.passed is True for c in wc.checks if c.name not in _SIGN_CHECKS)
        if no_free and sign_bad and eqs_ok and mode != "strict":
            return _fails(prep, prop, checks, reasons + [
                "the forced equalities determine the witness uniquely and it violates the LMI: "
                "no witness exists"], witness, info)
        viol = _find_violation(sys, tol) if mode != "strict" else None
        if viol:
            return _fails(prep, prop, checks, reasons + [
                f"no LMI witness (margin t = {t_star:.3g}); H({viol['omega']:.6g}) has eigenvalue "
                f"{viol['lambda_min_H']:.3g} < 0 (direct evaluation)"],
                _viol_witness(viol), info)
        why = "strict LMI" if mode == "strict" else "LMI"
        if mode == "strict":
            # SSNI implies SNI: a refuted SNI refutes SSNI
            sub = certify_lmi(system, "sni", **options)
            if sub.verdict == "fails":
                return _fails(prep, prop, checks + list(sub.checks[len(prep.checks):]), reasons + [
                    "strict LMI infeasible, and SNI (implied by SSNI) fails: " +
                    (sub.reasons[-1] if sub.reasons else "")], dict(sub.witness), info)
        return _inconclusive(prep, prop, checks, reasons + [
            f"{why} witness not verified with room (solver margin t = {t_star:.3g}, "
            f"status {info.get('status')}); only a verified witness or violation decides"],
            witness, info)

    return _finish(prep, prop, checks, reasons, witness, info, A, C, tol, main.V, wc, name)


_SIGN_CHECKS = frozenset({"Y > 0", "P >= 0", "V^T Q V > 0 (reduced face)", "Q > 0",
                          "-V^T Lambda V > 0 (reduced face)", "A Y + Y A^T <= 0", "Lambda(P) <= 0"})


def _finish(prep, prop, checks, reasons, witness, info, A, C, tol, Vf, wc, name) -> Certificate:
    """Common end of a verified NI witness: SNI rank test, SSNI rank C, verdict."""
    reasons.append(f"witness {name} re-verified in float64 (reduced margin {wc.margin:.3g}, "
                   f"delta {wc.residuals['delta']:.2g})")
    if prop == "sni":
        ok, rc, rinfo = sni_rank_test(A, C, Vf, tol)
        checks.append(rc)
        witness.update({f"rank_{k}": v for k, v in rinfo.items()})
        if ok is not True:
            maker = _fails if ok is False else _inconclusive
            return maker(prep, prop, checks, reasons + ["NI holds, but " + rc.detail], witness, info)
        reasons.append(rc.detail)
    if prop == "ssni":
        sc = np.linalg.svd(C, compute_uv=False)
        okc = sc[-1] > ROOM * tol * max(1.0, sc[0])
        checks.append(Check("rank C = m", bool(okc), float(sc[-1]), ROOM * tol * max(1.0, sc[0]),
                            "sigma_min(C)"))
        if not okc:
            return _inconclusive(prep, prop, checks, reasons, witness, info)
    if prep.marginal is not None:
        return _inconclusive(prep, prop, checks, reasons, witness, info)
    return Certificate(prop, "holds", "lmi", witness=witness, checks=tuple(checks),
                       reasons=tuple(reasons), solver=info, system=prep.info)
