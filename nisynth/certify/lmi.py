"""LMI certification of NI / SNI / SSNI / lossless properties, with facial reduction.

Method ``"lmi"`` of :func:`nisynth.certify`. Every lemma is applied to the *minimal*
realization produced by :func:`nisynth.certify.common.prepare`, so the necessity halves of
the lemmas apply (docs/theory.md §3.8, §4.2, §4.3).

Lemmas (docs/theory.md §4)
-------------------------------
* ``det A != 0`` -- NI lemma (Xiong, Petersen, Lanzon 2010; docs/theory.md §4.2): ``Y = Y^T > 0``,
  ``B + A Y C^T = 0``, ``Q := -(A Y + Y A^T) >= 0``. Identity (any realization):
  ``H(w) = w C R Q R^* C^T`` with ``R = (jwI - A)^{-1}``, and ``G(0) - D = C Y C^T``.
* poles at the origin -- generalized lemma (Mabrok, Kallapur, Petersen, Lanzon 2014;
  docs/theory.md §4.3): ``P >= 0``, ``Lambda(P) = [[PA + A^T P, PB - A^T C^T],
  [B^T P - CA, -(CB + B^T C^T)]] <= 0``.
* SNI (Lanzon, Petersen 2008; docs/theory.md §4.4): A Hurwitz, the NI witness, and the rank
  condition below.
* SSNI (docs/theory.md §4.5, sufficient): ``Y > 0``, ``AY + YA^T <= -t I``, ``B + AYC^T = 0``,
  ``rank C = m``; necessary: ``CB + B^T C^T > 0`` and ``C A^{-2} B + (.)^T > 0``.
* lossless (docs/theory.md §4.6): ``Y > 0``, ``AY + YA^T = 0``, ``B + AYC^T = 0`` (``det A != 0``).

Facial reduction (:mod:`nisynth.certify.lmi_reduce`)
------------------------------------------------------
Y-lemma: with ``U0`` the numerical null space of ``R1 = CB + B^T C^T`` (eigenvalues within
100 x their rounding error of zero, the error bounded from the model's own ``B``, ``C`` and
the reduction), every feasible ``Y`` satisfies ``Q C^T U0 = 0`` (``C Q C^T = R1``
and ``Q >= 0``). ``Y`` is parametrised on ``{A Y C^T = -B, Q(Y) C^T U0 = 0}`` and only
``V^T Q V`` is constrained, ``V`` an orthonormal basis of ``range(C^T U0)^perp`` minus the
directions in which ``V^T Q V`` vanishes identically. When A is Hurwitz (verified
separately), ``Y > 0`` follows from the Lyapunov equation and controllability, so the
``Y`` cone is omitted (it is still re-checked); otherwise ``Y >= t I`` is kept.
P-lemma: ``P`` vanishes on the unobservable subspace ``N_o`` of ``(A, CA)``, so
``P = T P_r T^T`` with ``T`` a basis of ``N_o^perp``; null vectors ``u`` of ``R1`` force
``(PB - A^T C^T) u = 0``; only the complement of ``[0; U0]`` (and of the axis directions,
below) is kept in ``-Lambda(P)``.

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
``"fails"`` is only reported with a structural condition (below), ``R1`` with a negative
eigenvalue beyond its rounding error, a singular ``R1`` for SSNI, an empty face or a face
point that is clearly indefinite with no free coordinate, or with a violating frequency
``w`` at which ``lambda_min(H(w)) < 0`` is verified by direct evaluation (frequencies
proposed by the imaginary-axis zeros of ``Phi(s) = G(s) - G^T(-s)``, docs/theory.md §5.1, the
resonances of the poles and a logarithmic sweep). SSNI whose strict LMI is infeasible fails
when SNI is refuted, else it is ``"inconclusive"`` (sufficient test).

Scaling
-------
Before any test the minimal realization is rescaled exactly (powers of two, no rounding):
``s -> omega s`` with ``omega`` the largest pole modulus, a diagonal state similarity
balancing ``[[A, B], [C, 0]]``, and ``G -> G / (b c)`` with ``||B_s|| ~ ||C_s|| ~ 1``. The
properties are invariant (``H_s(w) = H(omega w) / (b c)``), so every tolerance is relative
to the problem's own magnitudes; witnesses, poles and frequencies are reported in the
original units (``Y = (b/c) T Y_s T^T``, ``P = (c/b) T^{-1} P_s T^{-1}``).

Structural checks (each with its witness)
-----------------------------------------
Eigenvalues of ``A`` with first-order rounding bounds ``err_i`` (:class:`_Poles`):
``Re > 100 err`` is a pole in the open right half plane (``"fails"``, the pole as
witness); ``err < Re <= 100 err`` is undecided; a pole within ``err`` of the axis that is
not computed exactly on it is undecided unless exact rational arithmetic (python-flint)
places it on the axis (``dim null(A^k)`` at the origin, axis factors of the characteristic
polynomial elsewhere). Exact Jordan chains of length three at the origin and non-semisimple
poles ``j w0`` give ``"fails"`` with the pole. Lossless NI needs every pole on the axis: a
pole with ``Re < -100 err`` gives ``"fails"`` with that pole. ``D - D^T`` nonzero but below
the tolerance of :func:`nisynth.certify.common.prepare` is undecided. An undecided
structure is still refuted by a verified violating frequency away from the uncertain poles.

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
* Witness coordinates: the witness is reported for the minimal realization and for the
  state-balanced one (``Y = T Y_b T^T``, ``P = T^{-1} P_b T^{-1}``, ``T = diag(2^k)``).
* Axis face: for imaginary-axis poles every witness has ``Q y = 0`` (left eigenvectors,
  Y-lemma) and ``Lambda(P) [x; 0] = 0`` (right eigenvectors, generalized lemma); these
  equalities are imposed before the solver runs (:func:`_axis_basis`).
* Guard: when minimisation removed states, the frequency response of the minimal
  realization is compared with the model's; a mismatch (too coarse ``minreal_tol``) gives
  ``"inconclusive"``.
* Dual facial reduction: when the margin ``t*`` of the reduced problem is ~0 (faces the
  ``R1`` argument does not see, e.g. E10, E8, E18), the dual matrices ``Z_i`` (with
  ``sum <Z_i, S_i(z)> = t* ~ 0``) give further forced directions ``S_i(z) range(Z_i) = 0``;
  they are polished and imposed, and the problem is solved again
  (:func:`nisynth.certify.lmi_reduce.reduce_by_dual`); a round whose margin drops is
  discarded. The re-check does not depend on how the face was found.
* Boundary gate (SISO): a witness that rests on a numerically found face, on eigenvalues of
  ``R1`` zero only to rounding, or on a realization that differs from the model's exact
  transfer function by rounding, gives ``"holds"`` only when the exact rational method
  confirms it (:func:`_boundary_gate`); a touch and a dip far below rounding are otherwise
  indistinguishable in floating point.
* Guard on hidden modes: a right-half-plane hidden mode reported by the reduction that is
  not an eigenvalue of the model's ``A`` (to rounding) is not taken as a witness.
* Balanced path: when the dense LMI of a Hurwitz realization is not verified (a witness huge
  in a few directions: nearly hidden modes, modes spread over decades), the reduced LMI is
  solved in the square-root balanced realization (:func:`balanced_witness`; the face of
  ``null(R1)`` decided on the given realization). The witness is re-verified mapped back,
  ``Y = T Y_b T^T``, on the given realization; else on the exact similarity transform by the
  binary64 ``T`` (computed in rational arithmetic and rounded, the rounding bounded and
  propagated: ``perturb`` of :func:`verify_y_witness`); else, up to order
  ``EXACT_WITNESS_MAX_N`` and with an exact face, ``Y_b`` is moved to an exact face point of
  that transform and ``Y > 0``, ``-(A Y + Y A^T) >= 0`` are decided exactly
  (:func:`_exact_y_witness`).
* Guard on removed modes: a hidden mode right of the axis (an eigenvalue of the model's
  ``A``) gives ``"fails"`` with the pole when real and beyond 100 x its rounding error, else
  ``"inconclusive"`` when beyond its rounding error (:func:`_hidden_modes_undecided`).
* Refutations decided in floating point only by a threshold (a singular value of ``T(jw)``
  small to working precision, face equalities inconsistent only at the rank threshold or on
  a realization reduced in floating point, ``CB = 0`` only in a realization of
  transfer-function data) give ``"fails"`` only when the exact rational method (SISO)
  confirms it, else ``"inconclusive"``.
* Modal path: per-mode LMIs assembled into a block-diagonal witness in modal coordinates
  (:func:`modal_witness`), re-verified on the full realization; tried first from order
  ``MODAL_MIN_N`` (when a modal term is not NI by itself the dense LMI is solved), and after
  an undecided dense LMI below it (badly conditioned realizations). Above 62 states the
  witness is verified blockwise (:func:`verify_modal_witness`, docs/numerics.md §4.5): the
  given data lie within a rigorously bounded ``2 cond(T) eta`` of the block-diagonal data
  (accurate residual products, :func:`_accurate_product`), and each block is re-verified.
* Large orders: when the modal path gives no witness, a violating frequency is looked for
  before the dense LMI (through :func:`_scan_candidates` above ``FAST_SCAN_N`` states);
  above ``DENSE_LMI_MAX_N`` no dense LMI is built and the answer without a modal witness is
  ``"inconclusive"`` (the spectral method decides).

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
100    modal path, SNI       12 s before the blockwise verification (below)      0.20 GB
=====  ====================  =================================================  ========

With the blockwise verification (``m = 2``, ``benchmarks/lmi_scaling.py``, same machine under
load): n = 200 in 0.3 s, n = 1000 in 15 s, each re-verified; the plain cvxpy + Clarabel
Y-lemma ends "optimal_inaccurate" at n = 20-60, 5.5-6.9 x slower than nisynth there.

Re-check residuals in all these runs: relative equality residual <= 1.6e-12, face residual
<= 1e-12, distance to the exact face <= 5e-9. The dense LMI stops being usable around
``n ~ 40``: Clarabel's cost per iteration grows like ``(n^2/2)^3`` (one dense PSD cone of
size ``r(r+1)/2``, ``r ~ n``, coupled to ``~n^2/2`` free coordinates); cvxpy compilation is
secondary (3 % of the time at n = 60).
"""

from __future__ import annotations

import functools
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
    "balanced_witness",
    "LIMITS",
]

#: required ratio between a margin and the residual scale it must beat
ROOM = 100.0
#: relative rank threshold for the equality operator and the constant-null test
RANK_RTOL = 1e-10
#: relative threshold of the observability staircase of (A, CA) (P-lemma face)
OBS_RTOL = 1e-9
#: systems of at least this order first try the modal fast path (:func:`modal_witness`)
MODAL_MIN_N = 12
#: at most this many dual facial-reduction rounds
MAX_REDUCTIONS = 4
#: a dual facial-reduction step is attempted when the margin |t*| is below this
DUAL_REDUCE_T = 1e-6
#: largest order for which the dense (interior-point) LMI is built; larger systems use the
#: modal fast path or are "inconclusive" with the reason (method "spectral" decides them)
DENSE_LMI_MAX_N = 64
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


def _r1_rounding(B: np.ndarray, C: np.ndarray) -> float:
    """Bound on the rounding error of the eigenvalues of ``R1 = CB + B^T C^T`` computed in
    float64 from the given ``B``, ``C``: ``2 n eps || |C| |B| ||`` plus the eigenvalue solver's
    ``m eps ||R1||``, with a floor at the smallest normal number."""
    n, m = B.shape
    if n == 0 or m == 0:
        return 0.0
    prod = float(np.linalg.norm(np.abs(C) @ np.abs(B), 2))
    return 2 * (n + m) * _EPS * prod + np.finfo(float).tiny


def _r1_split(B: np.ndarray, C: np.ndarray, tol: float, r1_tol: float | None = None):
    """Eigen-split of ``R1``: eigenvalues within 100 x their rounding error of zero are zero.

    ``tol`` is accepted for a uniform signature; the split is relative to the data (scale
    free), not to the re-check tolerance. ``r1_tol`` overrides the threshold (e.g. when
    ``B``, ``C`` come from a floating-point reduction of the model).
    """
    R1 = C @ B + (C @ B).T
    lam, U = np.linalg.eigh(R1)
    rtol = ROOM * _r1_rounding(B, C) if r1_tol is None else r1_tol
    zero = np.abs(lam) <= rtol
    return R1, lam, U[:, zero], U[:, ~zero], rtol


def _rank_tol(M: np.ndarray, rtol: float = RANK_RTOL) -> float:
    return rtol * max(1.0, float(np.linalg.norm(M, 2)) if M.size else 1.0)


#: singular values of ``A - j w0 I`` below this times ``||A||`` span the eigenspace of an
#: imaginary-axis pole ``j w0`` (axis face of :func:`y_face` and :func:`p_face`)
AXIS_VEC_RTOL = 1e-8


def _axis_basis(A: np.ndarray, left: bool) -> np.ndarray:
    """Real orthonormal basis of the (left or right) eigenvectors of the imaginary-axis
    eigenvalues of ``A`` (those within their rounding error of the axis, :func:`_poles`).

    For such an eigenvalue ``lambda`` every feasible witness satisfies ``Q y = 0`` (Y-lemma,
    ``y^* A = lambda y^*``: ``y^* Q y = -2 Re(lambda) y^* Y y = 0`` and ``Q >= 0``) and
    ``Lambda(P) [x; 0] = 0`` (generalized lemma, ``A x = lambda x``; at the origin every
    ``x`` in ``null(A^2)``: ``P A x = 0`` by controllability, so ``x^T (PA + A^T P) x = 0``): a
    face of the LMI that the ``CB + B^T C^T`` argument does not see (lossless modes, free-body
    modes).
    """
    n = A.shape[0]
    pl = _poles(A)
    idx = np.flatnonzero(pl.axis)
    if n == 0 or idx.size == 0:
        return np.zeros((n, 0))
    nA = max(float(np.linalg.norm(A, 2)), np.finfo(float).tiny)
    seen: list[float] = []
    cols = []
    for i in idx:
        w0 = abs(float(pl.ev[i].imag)) if abs(pl.ev[i]) > pl.err[i] else 0.0
        if any(abs(w0 - d) <= 2 * pl.err[i] for d in seen):
            continue
        seen.append(w0)
        M = A - 1j * w0 * np.eye(n)
        ref = nA
        if left:
            M = M.conj().T
        elif w0 == 0.0:
            M, ref = A @ A, nA * nA  # Jordan chains of length two at the origin: null(A^2)
        _, sv, vh = np.linalg.svd(M)
        k = int(np.sum(sv <= AXIS_VEC_RTOL * ref))
        if k:
            vec = vh[n - k :].conj().T
            cols += [vec.real, vec.imag]
    if not cols:
        return np.zeros((n, 0))
    W = np.hstack(cols)
    u, sv, _ = np.linalg.svd(W, full_matrices=False)
    return u[:, sv > 1e-8 * max(1.0, float(sv[0]))]


def y_face(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    tol: float,
    *,
    mode: str = "ni",
    hurwitz: bool = True,
    r1_tol: float | None = None,
    U0: np.ndarray | None = None,
    rank_rtol: float = RANK_RTOL,
    U_low: np.ndarray | None = None,
) -> Face:
    """Reduced Y-lemma (docs/theory.md §4.2 / §4.5 / §4.6) for ``det A != 0``.

    ``mode="ni"``: face ``{A Y C^T = -B, Q C^T U0 = 0, Q Y_ax = 0}``, block ``V^T Q V``
    (``Y_ax`` the left eigenvectors of the imaginary-axis poles, :func:`_axis_basis`).
    ``mode="strict"``: no face, block ``Q`` on the full space (SSNI, ``Q >= t I``).
    ``mode="lossless"``: ``A Y + Y A^T = 0`` added to the equalities, block ``Y``.
    ``rank_rtol``: relative rank threshold of the equality operator (singular values below
    it are dropped as dependent equalities). ``U_low`` (``"ni"``): null vectors of
    ``L0 = C A^-2 B + (C A^-2 B)^T = lim H(w)/w`` (``w -> 0+``); as ``L0 = C A^-1 Q A^-T
    C^T`` for every witness, ``Q A^-T C^T U_low = 0`` is added to the face.
    The ``Y`` block is added when ``hurwitz`` is False or for ``"lossless"``. ``U0``
    overrides the null space of ``R1`` (it does not depend on the state coordinates: a
    realization obtained by a floating-point similarity has the same ``R1`` up to rounding).
    """
    n, m = B.shape
    R1, lam, U0s, _, r1_tol = _r1_split(B, C, tol, r1_tol)
    U0 = U0s if U0 is None else U0
    if mode != "ni":
        U0 = np.zeros((m, 0))
    W = C.T @ U0
    if mode == "ni" and U_low is not None and U_low.shape[1]:
        W = np.hstack([W, np.linalg.solve(A.T, C.T) @ U_low])
    if mode == "ni":
        Wax = _axis_basis(A, left=True)
        if Wax.shape[1]:
            W = np.hstack([W, Wax])
            u, sv, _ = np.linalg.svd(W, full_matrices=False)
            W = u[:, sv > _rank_tol(W)]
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
    space = solve_affine(E, np.concatenate(rhs), n, _rank_tol(E, rank_rtol))
    blocks: list[Block] = []
    dropped = 0
    if mode != "lossless":
        V = orth_complement(W, _rank_tol(W)) if W.size else eye
        bq = build_block("Q", space, V, lambda Ys: -(A @ Ys + Ys @ np.swapaxes(A, 0, 1)))
        if mode == "ni":
            scale = max(
                1.0,
                float(np.max(np.abs(bq.F))) if bq.F.size else 0.0,
                float(np.max(np.abs(bq.g))) if bq.g.size else 0.0,
            )
            bq, gone = drop_constant_null(bq, RANK_RTOL * scale)
            dropped = gone.shape[1]
        blocks.append(bq)
    if mode == "lossless" or not hurwitz:
        blocks.append(build_block("Y", space, eye, lambda Ys: Ys))
    return Face("Y", mode, space, tuple(blocks), U0, None, lam, r1_tol, dropped)


def _lambda_lin(T: np.ndarray, A: np.ndarray, B: np.ndarray):
    """Linear part of ``P_r -> Lambda(T P_r T^T)`` on a batch ``(k, r, r)``:
    ``[[P A + A^T P, P B], [B^T P, 0]]``."""
    n, m = B.shape

    def lin(Prs: np.ndarray) -> np.ndarray:
        Pf = T[None] @ Prs @ T.T[None]
        k = Prs.shape[0]
        M = np.zeros((k, n + m, n + m))
        M[:, :n, :n] = Pf @ A + np.swapaxes(Pf @ A, 1, 2)
        M[:, :n, n:] = Pf @ B
        M[:, n:, :n] = np.swapaxes(Pf @ B, 1, 2)
        return M

    return lin


def p_face(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    tol: float,
    *,
    r1_tol: float | None = None,
    rank_rtol: float = RANK_RTOL,
) -> Face:
    """Reduced generalized (free-body) lemma of docs/theory.md §4.3.

    ``P = T P_r T^T`` with ``T`` an orthonormal basis of the observable subspace of
    ``(A, CA)`` (``P N_o = 0`` is forced for a minimal realization); ``(PB - A^T C^T) U0 = 0``
    for ``U0 = null(R1)`` and ``Lambda(P) [x; 0] = 0`` for the eigenvectors ``x`` of the
    imaginary-axis poles (:func:`_axis_basis`); blocks ``V^T(-Lambda(P))V`` (``V`` the
    complement of those directions, identically vanishing directions removed) and ``P_r``.
    """
    n, m = B.shape
    R1, lam, U0, _, r1_tol = _r1_split(B, C, tol, r1_tol)
    CA = C @ A
    T = krylov_basis(A.T, CA.T, OBS_RTOL) if n else np.zeros((0, 0))
    nT = T.shape[1]
    # forced directions of -Lambda: [0; U0] (null(R1)) and [X_ax; 0] (axis eigenvectors)
    Xax = _axis_basis(A, left=False) if n else np.zeros((0, 0))
    k0, ka = U0.shape[1], Xax.shape[1]
    Wl = np.zeros((n + m, k0 + ka))
    Wl[n:, :k0] = U0
    Wl[:n, k0:] = Xax
    const = np.block([[np.zeros((n, n)), -A.T @ C.T], [-CA, -R1]])
    f = -(const @ Wl).reshape(-1)
    if Wl.shape[1] and nT:
        E = linear_map_matrix(_lambda_lin(T, A, B), nT, Wl)
        space = solve_affine(E, f, nT, _rank_tol(E, rank_rtol))
    elif Wl.shape[1]:
        space = AffineSubspace(0, np.zeros(0), np.zeros((0, 0)), 0, np.inf, float(np.linalg.norm(f)), 0.0)
    else:
        space = solve_affine(np.zeros((0, nT * (nT + 1) // 2)), np.zeros(0), nT, 0.0)
    Vl = orth_complement(Wl, _rank_tol(Wl)) if Wl.shape[1] else np.eye(n + m)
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
    scale = max(
        1.0,
        float(np.max(np.abs(bl.F))) if bl.F.size else 0.0,
        float(np.max(np.abs(bl.g))) if bl.g.size else 0.0,
    )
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
#: work (flops) allowed for that LSQR solve; when it does not converge within it the distance
#: is unbounded (``inf``) and the margins are undecided ("inconclusive", never a guess)
LSQR_FLOP_BUDGET = 2e11


def _y_face_distance(
    A: np.ndarray, C: np.ndarray, off: np.ndarray, eqm: np.ndarray, qoff: np.ndarray, floor: float
) -> float:
    """Bound on the distance from ``Y`` to the exact face ``{A Y C^T = -B, Q(Y) off = 0}``.

    Small problems: the residual in the coordinates of the SVD of the face operator ``E``:
    its part in the kept singular directions divided by their singular values; a part outside
    them above ``100 floor`` (an exact face that may be empty: the equalities were judged
    dependent in floating point) gives ``inf``.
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
        if E.size == 0:
            return 0.0
        u, sv, _ = np.linalg.svd(E, full_matrices=True)
        r = int(np.sum(sv > RANK_RTOL * max(1.0, float(sv[0]))))
        coef = u.T @ np.concatenate([eqm.ravel(), qoff.ravel()])
        # the residual outside range(E) (dependent equalities, near-singular directions) must be
        # rounding: otherwise the exact face may be empty or far away and no bound holds
        if float(np.linalg.norm(coef[r:])) > ROOM * floor:
            return np.inf
        return float(np.linalg.norm(coef[:r] / sv[:r])) + float(np.linalg.norm(coef[r:])) / max(
            float(sv[r - 1]) if r else np.inf, np.finfo(float).tiny
        )
    from scipy.sparse.linalg import LinearOperator, lsqr

    m, k = C.shape[0], off.shape[1]

    def mv(x):
        S = x.reshape(n, n)
        S = 0.5 * (S + S.T)
        return np.concatenate([(A @ S @ C.T).ravel(), (-(A @ S + S @ A.T) @ off).ravel()])

    def rmv(g):
        G1 = g[: n * m].reshape(n, m)
        M = g[n * m :].reshape(n, k) @ off.T
        Z = A.T @ G1 @ C - (A.T @ M + M @ A)
        return (0.5 * (Z + Z.T)).ravel()

    op = LinearOperator((n * m + n * k, n * n), matvec=mv, rmatvec=rmv, dtype=float)
    rhs = -np.concatenate([eqm.ravel(), qoff.ravel()])
    # stop as soon as the acceptance below is met (btol), within a bounded amount of work:
    # each product costs about 4 n^3 + 4 n^2 (m + k) flops
    target = max(1e-3, floor / rnorm) if rnorm > 0 else 1.0
    per_iter = 4.0 * n**3 + 4.0 * n * n * (m + k)
    iters = int(min(200 * n, max(50, LSQR_FLOP_BUDGET / per_iter)))
    x = lsqr(op, rhs, atol=1e-15, btol=0.5 * target, iter_lim=iters)[0]
    after = float(np.linalg.norm(op.matvec(x) - rhs))
    if after > max(1e-3 * rnorm, floor):
        return np.inf
    dY = x.reshape(n, n)
    return float(np.linalg.norm(0.5 * (dY + dY.T), 2))


def verify_y_witness(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    Y: np.ndarray,
    *,
    tol: float,
    V: np.ndarray | None = None,
    mode: str = "ni",
    perturb: float = 0.0,
) -> WitnessCheck:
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
    perturb : float, optional
        A bound ``eta`` on the 2-norm distance of ``A``, ``B``, ``C`` from the realization
        the witness is meant for (e.g. a balanced realization computed in floating point,
        :func:`balanced_witness`); the residuals and margins are then bounded for that exact
        realization: the residual of the face equalities grows by at most
        ``eta (1 + ||Y|| (||A|| + ||C|| + eta)) + 2 eta ||Y||``, the smallest kept singular
        value of the face operator shrinks by at most ``eta (||A|| + ||C|| + eta + 2)``, and
        ``Q`` moves by at most ``2 eta ||Y||``.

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
    floor = 10 * n * _EPS * nA * max(nY, np.finfo(float).tiny)
    dr = dq = 0.0
    if perturb > 0:
        nC = float(np.linalg.norm(C, 2))
        dq = 2 * perturb * nY
        dr = perturb * (1 + nY * (nA + nC + perturb)) + dq
    delta = _y_face_distance(A, C, off, eqm, Q @ off if off.size else np.zeros((n, 0)), floor + dr)
    if perturb > 0 and np.isfinite(delta):
        E = sym_operator(A, C.T)
        if off.size:
            E = np.vstack([E, linear_map_matrix(lambda Ys: -(A @ Ys + Ys @ A.T), n, off)])
        sig = _sigma_plus(E)
        dE = perturb * (nA + nC + perturb + 2)
        rnorm = float(np.hypot(eq, float(np.linalg.norm(Q @ off)) if off.size else 0.0))
        delta = max(delta, (rnorm + dr) / (sig - dE)) if np.isfinite(sig) and sig > 2 * dE else np.inf
        nA += perturb
    scale = 2 * nA * delta + floor + dq
    checks: list[Check] = []
    eq_tol = tol * max(1.0, nY)
    checks.append(
        Check(
            "B + A Y C^T = 0",
            eq / nB <= eq_tol,
            eq / nB,
            eq_tol,
            "relative residual ||B + A Y C^T|| / max(1, ||B||)",
        )
    )
    ftol = eq_tol * max(1.0, nQ) * nA
    if off.size:
        label = "A Y + Y A^T = 0" if mode == "lossless" else "Q V_perp = 0 (face)"
        checks.append(
            Check(
                label,
                fres <= ftol,
                fres,
                ftol,
                f"Q = -(A Y + Y A^T) vanishes on {off.shape[1]} forced direction(s)",
            )
        )
    ly = _lmin(Y)
    need_y = ROOM * max(delta, 10 * n * _EPS * nY)  # relative to ||Y||, as the claim
    checks.append(
        Check(
            "Y > 0",
            _three_way(ly, need_y, -need_y),
            ly,
            need_y,
            f"lambda_min(Y); cond(Y) = {np.linalg.cond(Y):.3g}",
        )
    )
    lq = float(np.linalg.eigvalsh(-Q)[-1]) if n else -np.inf
    margin = np.inf
    if mode != "lossless":
        qtol = scale + tol * max(1.0, nQ)
        checks.append(
            Check("A Y + Y A^T <= 0", lq <= qtol, lq, qtol, "lambda_max(A Y + Y A^T) on the full space")
        )
        S = V.T @ Q @ V
        margin = _lmin(S)
        need = ROOM * scale  # rounding and distance to the face: scale free
        label = "Q > 0" if mode == "strict" else "V^T Q V > 0 (reduced face)"
        checks.append(
            Check(
                label,
                _three_way(margin, need, -scale) if V.shape[1] else True,
                margin if np.isfinite(margin) else None,
                need,
                f"lambda_min on {V.shape[1]} kept direction(s) of {n}",
            )
        )
    res = {
        "equality": eq / nB,
        "face": fres,
        "delta": delta,
        "cond_Y": float(np.linalg.cond(Y)),
        "lambda_min_Y": ly,
        "lambda_max_AY_YAt": lq,
    }
    return WitnessCheck(_combine(checks), tuple(checks), float(min(margin, ly)), res)


def _lambda(A, B, C, P):
    R1 = C @ B + (C @ B).T
    top = P @ A + A.T @ P
    off = P @ B - A.T @ C.T
    return np.block([[top, off], [off.T, -R1]])


def verify_p_witness(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    P: np.ndarray,
    *,
    tol: float,
    V: np.ndarray | None = None,
    T: np.ndarray | None = None,
) -> WitnessCheck:
    """Re-verify a generalized-lemma witness ``P`` (docs/theory.md §4.3) in float64.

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

    sig = _sigma_plus(linear_map_matrix(_lambda_lin(T, A, B), nT, off)) if off.size and nT else np.inf
    delta = float(np.hypot(po, fres / sig if np.isfinite(sig) else 0.0))
    floor = 10 * (n + m) * _EPS * nA * max(1.0, nP, float(np.linalg.norm(C, 2)))
    scale = 2 * nA * delta + floor
    ctol = tol * max(1.0, nP) * nA
    checks = [
        Check(
            "P N_o = 0",
            po <= ctol,
            po,
            ctol,
            f"P vanishes on the {No.shape[1]}-dim unobservable subspace of (A, CA)",
        )
    ]
    if off.size:
        checks.append(
            Check(
                "Lambda V_perp = 0 (face)",
                fres <= ctol,
                fres,
                ctol,
                f"Lambda(P) vanishes on {off.shape[1]} forced direction(s)",
            )
        )
    lp = _lmin(T.T @ P @ T) if nT else np.inf
    need = max(ROOM * scale, tol)
    checks.append(
        Check(
            "P >= 0",
            _three_way(lp, need, -scale) if nT else True,
            lp if np.isfinite(lp) else None,
            need,
            f"lambda_min(T^T P T) on the {nT}-dim observable part",
        )
    )
    lmax = float(np.linalg.eigvalsh(L)[-1])
    ltol = scale + tol * max(1.0, float(np.linalg.norm(L, 2)))
    checks.append(
        Check("Lambda(P) <= 0", lmax <= ltol, lmax, ltol, "lambda_max(Lambda(P)) on the full space")
    )
    margin = _lmin(V.T @ (-L) @ V) if V.shape[1] else np.inf
    checks.append(
        Check(
            "-V^T Lambda V > 0 (reduced face)",
            _three_way(margin, need, -scale) if V.shape[1] else True,
            margin if np.isfinite(margin) else None,
            need,
            f"lambda_min on {V.shape[1]} kept direction(s) of {n + m}",
        )
    )
    res = {
        "P_No": po,
        "face": fres,
        "delta": delta,
        "lambda_max_Lambda": lmax,
        "cond_P_reduced": float(np.linalg.cond(T.T @ P @ T)) if nT else 1.0,
    }
    return WitnessCheck(_combine(checks), tuple(checks), float(min(margin, lp)), res)


# ----------------------------------------------------------------- margin solve
@dataclass(frozen=True)
class _Solve:
    z: np.ndarray | None
    t: float | None
    info: dict
    duals: list | None = None


@functools.cache
def _clarabel_accepts_unknown() -> bool:
    """Whether the installed Clarabel has the ``accept_unknown`` setting (0.11 and later): with it an
    unconverged iterate is still returned, and the point is re-checked like any other."""
    try:
        import clarabel

        return hasattr(clarabel.DefaultSettings(), "accept_unknown")
    except Exception:  # noqa: BLE001 - no Clarabel: the option is irrelevant
        return False


def _solve_margin(face: Face, solver: str, solver_options: dict, verbose: bool) -> _Solve:
    """maximise t s.t. S_i(z) >= t I, t <= 1, ||z||_2 <= rho (module docstring)."""
    d = face.space.d
    blocks = [b for b in face.blocks if b.r]
    if d == 0:
        t = min((_lmin(b.value(np.zeros(0))) for b in blocks), default=np.inf)
        return _Solve(
            np.zeros(0),
            float(t),
            {"name": "none", "status": "no free coordinates", "margin": float(t), "variables": 0},
        )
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
    opts = {"accept_unknown": True} if solver.upper() == "CLARABEL" and _clarabel_accepts_unknown() else {}
    opts.update(solver_options)
    info: dict[str, Any] = {
        "name": solver,
        "variables": d,
        "rho": rho,
        "blocks": {b.name: b.r for b in blocks},
    }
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
    duals = [
        None if c.dual_value is None else np.asarray(c.dual_value, float).reshape(b.r, b.r)
        for c, b in zip(cons[:npsd], blocks)
    ]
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
        return False, Check(
            "A Hurwitz",
            False,
            worst,
            margin,
            f"pole with Re = {worst:.3g} > 0 (minimal realization: a pole of G)",
        )
    axis = ROOM * _EPS * max(1.0, float(np.linalg.norm(A, 2)))
    if worst > -axis:
        return False, Check(
            "A Hurwitz",
            False,
            worst,
            axis,
            f"pole on the imaginary axis to working precision (max Re = {worst:.3g}, "
            f"|Re| <= 100 eps ||A||; minimal realization: a pole of G)",
        )
    with np.errstate(all="ignore"):
        X = sla.solve_continuous_lyapunov(A.T, -np.eye(n))
    X = 0.5 * (X + X.T)
    if not np.all(np.isfinite(X)):
        return None, Check("A Hurwitz", None, worst, margin, "Lyapunov equation not solvable")
    res = float(np.linalg.norm(A.T @ X + X @ A + np.eye(n), 2))
    lx = _lmin(X)
    ok = res <= 0.5 and lx > ROOM * n * _EPS * float(np.linalg.norm(X, 2))
    return (True if ok else None), Check(
        "A Hurwitz",
        True if ok else None,
        worst,
        margin,
        f"max Re(eig A) = {worst:.3g}; Lyapunov A^T X + X A = -I: lambda_min(X) = {lx:.3g}, "
        f"||residual|| = {res:.2g} (<= 1/2 needed)",
    )


@dataclass(frozen=True)
class _Poles:
    """Eigenvalues of A with first-order error bounds, classified against the axis.

    ``err_i = 10 n eps ||A||_F kappa_i`` with ``kappa_i = 1/|y_i^* x_i|`` (unit left and right
    eigenvectors, capped at ``eps^-1/2``): a bound on the rounding error of ``lambda_i``, so
    ``Re lambda_i > ROOM err_i`` is a pole in the open right half plane and
    ``Re lambda_i < -ROOM err_i`` one in the open left half plane; ``|Re lambda_i| <= err_i``
    is on the imaginary axis to working precision; anything else is undecided. Defective
    eigenvalues have a large ``kappa`` and a wide band.
    """

    ev: np.ndarray
    err: np.ndarray

    @property
    def rhp(self) -> np.ndarray:
        return self.ev.real > ROOM * self.err

    @property
    def near_rhp(self) -> np.ndarray:
        return (self.ev.real > self.err) & ~self.rhp

    @property
    def axis(self) -> np.ndarray:
        return np.abs(self.ev.real) <= self.err

    @property
    def lhp(self) -> np.ndarray:
        return self.ev.real < -ROOM * self.err


def _poles(A: np.ndarray, nref: float = 0.0) -> _Poles:
    """:class:`_Poles` of ``A``; ``nref`` (e.g. the norm of the realization ``A`` was reduced
    from) raises the norm the rounding bound is relative to."""
    n = A.shape[0]
    if n == 0:
        return _Poles(np.zeros(0, complex), np.zeros(0))
    ev, vl, vr = sla.eig(A, left=True, right=True)
    dots = np.abs(np.sum(np.conj(vl) * vr, axis=0))
    kappa = 1.0 / np.maximum(dots, np.sqrt(_EPS))  # a defective pair splits by ~ sqrt(eps)
    nA = max(float(np.linalg.norm(A, "fro")), nref, np.finfo(float).tiny)
    return _Poles(ev, 10 * n * _EPS * nA * kappa)


#: above this order the exact (rational) nullities of ``A, A^2, A^3`` are not computed
EXACT_NULLITY_MAX_N = 40


def _exact_matrix(A: np.ndarray):
    """``A`` as an exact rational matrix (python-flint ``fmpq_mat``; every binary64 number is
    a rational), or None above ``EXACT_NULLITY_MAX_N`` or when unavailable."""
    n = A.shape[0]
    if n == 0 or n > EXACT_NULLITY_MAX_N or not np.all(np.isfinite(A)):
        return None
    try:
        from flint import fmpq, fmpq_mat
    except ImportError:  # pragma: no cover - python-flint is a dependency
        return None
    return fmpq_mat(n, n, [fmpq(*float(x).as_integer_ratio()) for x in A.ravel()])


def _exact_nullities(A: np.ndarray) -> tuple[int, int, int] | None:
    """Exact ``dim null(A^k)``, ``k = 1, 2, 3``, of the binary64 matrix ``A`` (rational
    arithmetic), or None when unavailable."""
    M = _exact_matrix(A)
    if M is None:
        return None
    n = A.shape[0]
    M2 = M * M
    M3 = M2 * M
    return n - M.rank(), n - M2.rank(), n - M3.rank()


def _exact_axis_factors(A: np.ndarray) -> list[dict] | None:
    """Exact imaginary-axis poles of the binary64 matrix ``A`` (rational arithmetic).

    The characteristic polynomial is factored over Q (python-flint); an irreducible factor
    ``f`` has roots on the axis iff ``f = s`` or ``f(s) = g(s^2)`` with a negative real root of
    ``g`` (certified root isolation). For a repeated factor, ``dim null(f(A)^2) > dim
    null(f(A))`` is a Jordan block of size >= 2 at every root of ``f`` (Galois conjugates share
    the Jordan structure). Returns, per axis factor, the frequencies ``w0 >= 0`` of its axis
    roots, the multiplicity and ``defective`` (``None`` for ``s``, judged elsewhere); None when
    the computation is not available (order above ``EXACT_NULLITY_MAX_N``).
    """
    M = _exact_matrix(A)
    if M is None:
        return None
    from flint import fmpq, fmpq_mat, fmpq_poly

    n = A.shape[0]
    eye = fmpq_mat(n, n, [1 if i == j else 0 for i in range(n) for j in range(n)])
    out = []
    for f, mult in M.charpoly().factor()[1]:
        c = [fmpq(x) for x in f.coeffs()]
        if f.degree() == 1 and c[0] == 0:
            out.append({"omega": np.zeros(1), "mult": int(mult), "defective": None})
            continue
        if any(c[k] != 0 for k in range(1, len(c), 2)):
            continue
        g = fmpq_poly(c[0::2]).numer()
        xs = [r for r, _ in g.complex_roots() if r.imag == 0 and r.real < 0]
        if not xs:
            continue
        defective = False
        if mult > 1:
            F = fmpq_mat(n, n, [0] * (n * n))
            for ck in reversed(c):
                F = F * M + eye * ck
            defective = (n - (F * F).rank()) > (n - F.rank())
        out.append(
            {
                "omega": np.array([float(np.sqrt(-float(r.real.mid()))) for r in xs]),
                "mult": int(mult),
                "defective": bool(defective),
            }
        )
    return out


#: a cluster of k axis eigenvalues is defective when the k-th smallest singular value of
#: ``A - j w0 I`` (of ``A^2`` at the origin) exceeds this times ``||A||`` (``||A||^2``)
DEFECT_RTOL = 1e-6


def _axis_structure(A: np.ndarray, pl: _Poles) -> tuple[list[dict], list[dict]]:
    """Imaginary-axis pole clusters that are (verified) defective, and undecided ones.

    NI allows semisimple poles on the axis and Jordan blocks of size at most two at the
    origin (docs/theory.md §2.2): a cluster of ``k`` eigenvalues at ``j w0`` (``w0 > 0``) must give
    ``dim null(A - j w0 I) = k``, one at the origin ``dim null(A^2) = k``. The null
    dimension is read from the singular values: the ``k``-th smallest above
    ``DEFECT_RTOL`` (relative) is a verified defect; between the rounding level of the
    cluster and that threshold the structure is undecided.
    """
    idx = np.flatnonzero(pl.axis)
    bad, unsure = [], []
    if idx.size == 0:
        return bad, unsure
    n = A.shape[0]
    nA = max(float(np.linalg.norm(A, 2)), np.finfo(float).tiny)
    left = list(idx)
    while left:
        i = left.pop(0)
        group = [i]
        for j in list(left):
            if any(abs(pl.ev[j] - pl.ev[g]) <= pl.err[j] + pl.err[g] for g in group):
                group.append(j)
                left.remove(j)
        if pl.ev[i].imag < -pl.err[i]:
            continue  # the conjugate cluster is examined instead
        k = len(group)
        center = complex(np.mean(pl.ev[group]))
        e = float(np.max(pl.err[group]))
        origin = abs(center) <= e
        if origin:
            M, ref = A @ A, max(nA * nA, np.finfo(float).tiny)
        else:
            M, ref = A - 1j * abs(center.imag) * np.eye(n), nA
        s = np.linalg.svd(M, compute_uv=False)
        sk = float(s[n - k]) if k <= n else np.inf
        rec = {
            "pole": 0j if origin else complex(0.0, abs(center.imag)),
            "multiplicity": k,
            "sigma_k": sk / ref,
            "origin": bool(origin),
        }
        if sk > DEFECT_RTOL * ref:
            bad.append(rec)
        elif sk > ROOM * max(e, 10 * n * _EPS * nA) * (nA if origin else 1.0):
            unsure.append(rec)
    return bad, unsure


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


def _freq_rounding(sys: LTISystem, w: float, gw: np.ndarray) -> float:
    """Bound on the rounding error of ``H(w)`` evaluated in float64 (the larger of the
    tolerance bound and this is what a violation must beat by ``ROOM``).

    ``G = C (jwI - A)^{-1} B + D`` by an LU solve: backward error ``10 n eps ||M||`` on
    ``M = jwI - A``, so ``||dG|| <= 10 n eps (cond(M) + 1) ||C|| ||M^{-1} B|| + m eps ||D||``
    and ``||dH|| <= 2 ||dG||`` plus the eigenvalue solver's ``m eps ||H||``.
    """
    A, B, C, D = sys.A, sys.B, sys.C, sys.D
    n, m = B.shape
    M = 1j * w * np.eye(n) - A
    try:
        X = np.linalg.solve(M, B)
        kappa = float(np.linalg.cond(M))
    except np.linalg.LinAlgError:
        return np.inf
    if not np.isfinite(kappa):
        return np.inf
    dG = 10 * n * _EPS * (kappa + 1) * float(np.linalg.norm(C, 2) * np.linalg.norm(X, 2)) + m * _EPS * float(
        np.linalg.norm(D, 2) if D.size else 0.0
    )
    return 2 * dG + 2 * m * _EPS * float(np.linalg.norm(gw, 2)) + np.finfo(float).tiny


#: above this order :func:`_find_violation` scans its test frequencies through one
#: eigendecomposition of ``A`` (``O(n m^2)`` per frequency) and evaluates only the most
#: negative candidates directly (``O(n^3)`` each)
FAST_SCAN_N = 120
#: candidates evaluated directly after that scan
FAST_SCAN_KEEP = 8


def _scan_candidates(sys: LTISystem, freqs: list[float]) -> list[float]:
    """The ``FAST_SCAN_KEEP`` test frequencies where ``lambda_min(H) / ||G||`` is most
    negative, from ``G(jw) = C X (jw - Lambda)^-1 X^-1 B + D`` with ``A = X Lambda X^-1``.
    Only a proposal: every candidate is re-evaluated directly by the caller (an
    ill-conditioned ``X`` can only make the scan miss a violation, never invent one)."""
    A, B, C, D = sys.A, sys.B, sys.C, sys.D
    try:
        ev, X = np.linalg.eig(A)
        XB = np.linalg.solve(X, B)
    except np.linalg.LinAlgError:
        return freqs
    CX = C @ X
    w = np.asarray(freqs, dtype=float)
    if w.size == 0:
        return []
    with np.errstate(all="ignore"):
        R = 1.0 / (1j * w[:, None] - ev[None, :])  # (k, n)
        G = np.einsum("in,kn,nj->kij", CX, R, XB) + D[None]
        H = 1j * (G - np.conj(np.swapaxes(G, 1, 2)))
        lmin = np.linalg.eigvalsh(0.5 * (H + np.conj(np.swapaxes(H, 1, 2))))[:, 0]
        gn = np.maximum(np.linalg.norm(G, axis=(1, 2)), np.finfo(float).tiny)
        score = lmin / gn
    score = np.where(np.isfinite(score), score, np.inf)
    order = np.argsort(score)[:FAST_SCAN_KEEP]
    return sorted(float(w[i]) for i in order if score[i] < 0)


def _find_violation(
    sys: LTISystem,
    tol: float,
    extra: tuple[float, ...] = (),
    avoid: tuple[tuple[complex, float], ...] = (),
    exact_data: bool = False,
) -> dict | None:
    """A frequency with ``lambda_min(H(w)) < 0`` verified by direct evaluation, or None.

    The violation must exceed ``ROOM`` times ``tol ||G(jw)||``; when ``exact_data`` (the
    realization is exactly the model's, not reduced or realized in floating point) the
    smaller rounding bound of the evaluation (:func:`_freq_rounding`) is used instead.

    Test frequencies: one inside every interval cut by the axis zeros of ``Phi`` (docs/theory.md
    §5.1), the resonances ``|Im lambda| (+-|Re lambda|)`` of the poles, a logarithmic sweep over
    the poles' range, and ``extra`` (e.g. large w when ``R1`` has a negative eigenvalue).
    Every proposal is only a candidate: the violation is verified by direct evaluation.
    Frequencies with ``|jw - p| <= r`` for ``(p, r)`` in ``avoid`` are skipped (poles whose
    position is uncertain to ``r``: ``H`` near them depends on digits the data do not fix)."""
    large = sys.n > FAST_SCAN_N
    # the zeros of Phi need a (2n + m)-pencil: at large orders the poles and the sweep suffice
    cuts = _phi_axis_frequencies(sys) if sys.n and not large else np.zeros(0)
    scale = max(1.0, float(np.linalg.norm(sys.A, 2)) if sys.n else 1.0)
    pts = list(extra)
    if cuts.size:
        pts += [cuts[0] / 2, 2 * cuts[-1]] + list(np.sqrt(cuts[1:] * cuts[:-1]))
    pts += [1e-3 / scale, 1.0, scale, 1e3 * scale]
    ev = np.linalg.eigvals(sys.A) if sys.n else np.zeros(0, complex)
    poles = np.abs(ev.imag)
    # resonances (a negative residue shows there) and a coarse logarithmic sweep
    mags = np.abs(ev)
    for lam in ev:
        wi, d = abs(float(lam.imag)), abs(float(lam.real))
        pts += [wi, wi + d, wi - d, abs(lam)]
    ref = np.concatenate([mags[mags > 0], cuts])
    if ref.size:
        lo, hi = float(np.log10(np.min(ref))) - 1, float(np.log10(np.max(ref))) + 1
        pts += list(np.logspace(lo, hi, int(min(200, max(9, 8 * (hi - lo))))))
    best = None
    freqs = sorted(set(float(p) for p in pts if p > 0))
    if large:
        freqs = _scan_candidates(sys, freqs)
    for w in freqs:
        if poles.size and np.min(np.abs(poles - w)) < 1e-9 * w:
            continue
        if any(abs(1j * w - p) <= r for p, r in avoid):
            continue
        try:
            Hw = _H(sys, np.array([w]))[0]
            gw = freqresp(sys, [w])[0]
        except ModelError:
            continue
        lam, vec = np.linalg.eigh(0.5 * (Hw + Hw.conj().T))
        gtol = tol * max(float(np.linalg.norm(gw, 2)), np.finfo(float).tiny)
        if exact_data:
            gtol = min(gtol, _freq_rounding(sys, w, gw))
        if lam[0] < -ROOM * gtol and (best is None or lam[0] / gtol < best["ratio"]):
            best = {
                "omega": w,
                "lambda_min_H": float(lam[0]),
                "vector": vec[:, 0],
                "tol": gtol,
                "ratio": float(lam[0] / gtol),
            }
    return best


def sni_rank_test(
    A: np.ndarray, C: np.ndarray, V: np.ndarray, tol: float, seed: int = 0
) -> tuple[bool | None, Check, dict]:
    """Grid-free rank condition of the SNI lemma (module docstring).

    ``T(s) = V^T (sI - A^T)^{-1} C^T`` must have full column rank ``m`` on ``s = jw, w > 0``.
    Candidates: invariant zeros of ``K^T T(s)``, ``K`` a random orthonormal ``r x m`` matrix
    (Rosenbrock pencil, generalized eigenvalues, infinite ones discarded); each candidate
    within ``1e-4 (1 + |s|)`` of the axis is checked by ``sigma_min(T(j Im s))``.
    """
    n, m = A.shape[0], C.shape[0]
    r = V.shape[1]
    if r < m:
        return (
            False,
            Check(
                "SNI rank condition",
                False,
                r,
                m,
                f"the reduced witness has rank {r} < m = {m}: H(w) is singular for "
                "every w (H = w T^* S T with T of rank <= r)",
            ),
            {"rank": r},
        )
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
        return (
            False,
            Check(
                "SNI rank condition",
                False,
                float(sv[-1] / sv[0]),
                ktol,
                f"T(jw) is rank deficient at a generic frequency w = {w_r:.3g}: H(w) singular for all w",
            ),
            {"omega": w_r},
        )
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
        return (
            True,
            Check(
                "SNI rank condition",
                True,
                None,
                None,
                f"no invariant zero of K^T T(s) near the imaginary axis ({ev.size} finite "
                "zeros): T(jw) has full column rank for all w > 0",
            ),
            info,
        )
    rel, w0 = worst
    info["omega"] = w0
    need = ROOM * max(tol, 1e3 * _EPS)
    if rel >= need:
        return (
            True,
            Check(
                "SNI rank condition",
                True,
                rel,
                need,
                f"{cand.size} near-axis candidate(s); smallest relative sigma_min(T(jw)) "
                f"= {rel:.3g} at w = {w0:.6g}",
            ),
            info,
        )
    passed = False if rel <= 10 * max(tol, 1e3 * _EPS) else None
    return (
        passed,
        Check(
            "SNI rank condition",
            passed,
            rel,
            need,
            f"T(jw) loses rank at w = {w0:.6g} (relative sigma_min {rel:.3g}): "
            "H(w0) singular to working precision",
        ),
        info,
    )


def modal_witness(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    tol: float,
    *,
    solver: str = "CLARABEL",
    solver_options: dict | None = None,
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
    parts: list[tuple[list[int], np.ndarray, np.ndarray | None]] = []
    for g in groups:
        Ai, Bi, Ci = At[np.ix_(g, g)], Bt[g], Ct[:, g]
        # R1 of a block carries the rounding of the modal transformation (cond(T) eps)
        r1_blk = ROOM * (
            _r1_rounding(Bi, Ci) + 2 * n * cond * _EPS * float(np.linalg.norm(Ci, 2) * np.linalg.norm(Bi, 2))
        )
        fc = y_face(
            Ai, Bi, Ci, tol, mode="ni", hurwitz=bool(np.max(np.linalg.eigvals(Ai).real) < 0), r1_tol=r1_blk
        )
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
        # a block's data carry the rounding of the modal transformation, so its own re-check
        # may be undecided; only a refuted block stops the fast path (the assembled witness is
        # re-verified on the full realization by the caller)
        if chk.ok is False:
            info["aborted"] = f"modal block {g} witness refuted"
            return None, None, info
        Yt[np.ix_(g, g)] = 0.5 * (Yi + Yi.T)
        parts.append((g, Yt[np.ix_(g, g)].copy(), None if bq is None else bq.V))
        Vi = np.eye(len(g)) if bq is None else bq.V
        emb = np.zeros((n, Vi.shape[1]))
        emb[g] = Vi
        Vcols.append(T @ emb)
    info["blocks"] = len(groups)
    info["modal"] = {"T": T, "A": At, "B": Bt, "C": Ct, "parts": parts}
    Vm = np.hstack(Vcols)
    Vm = np.linalg.qr(Vm)[0] if Vm.shape[1] else Vm
    return T @ Yt @ T.T, Vm, info


def verify_modal_witness(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, Y: np.ndarray, modal: dict, *, tol: float
) -> WitnessCheck:
    """Re-verify a modal witness blockwise (large orders, where the face distance of
    :func:`verify_y_witness` would need an iterative solve on ``n (n + 1) / 2`` unknowns).

    ``T`` (binary64, exactly invertible) maps the given realization to
    ``(T^{-1} A T, T^{-1} B, C T)``, which is within ``eta`` (:func:`_similarity_error`,
    a posteriori) of the block-diagonal ``(A_b, B_b, C_b)`` with ``A_b`` the diagonal blocks
    of the computed ``T^{-1} A T``. ``A_b`` is exactly block diagonal, so its transfer
    function is the sum of the block systems; each block's witness is re-verified with the
    perturbation bound ``eta`` (:func:`verify_y_witness`, dense face distance on the block).
    A sum of NI systems is NI, so the given realization is within
    ``eta_total = 2 cond(T) eta`` (relative to the data) of an NI realization; the claim
    holds when ``eta_total`` is within the relative perturbation that the equality check
    accepts (``tol max(1, ||Y||)`` relative to the data). The witness
    ``Y = T diag(Y_i) T^T`` is also checked directly on the given data (equality residual,
    ``lambda_min(Y)``, ``lambda_max(A Y + Y A^T)``), all in ``O(n^3)``.
    """
    n = A.shape[0]
    T, At, Bt, Ct, parts = modal["T"], modal["A"], modal["B"], modal["C"], modal["parts"]
    mask = np.zeros((n, n), bool)
    for g, _, _ in parts:
        mask[np.ix_(g, g)] = True
    Ab = np.where(mask, At, 0.0)
    eta = _similarity_error(A, B, C, T, Ab, Bt, Ct)
    scale = max(1.0, float(np.linalg.norm(A, 2)), float(np.linalg.norm(B, 2)), float(np.linalg.norm(C, 2)))
    cond = float(np.linalg.cond(T))
    eta_rel = 2.0 * cond * eta / scale if np.isfinite(eta) else np.inf
    checks: list[Check] = []
    Y = 0.5 * (Y + Y.T)
    nY = float(np.linalg.norm(Y, 2))
    # the perturbation the equality check below accepts: a residual of tol max(1, ||Y||)
    rtol = tol * max(1.0, nY) / scale
    checks.append(
        Check(
            "modal blocks within tolerance",
            bool(eta_rel <= rtol),
            eta_rel,
            rtol,
            "relative distance of the given realization from T diag(A_i, B_i, C_i) T^-1 "
            f"(2 cond(T) eta, cond(T) = {cond:.3g})",
        )
    )
    worst, oks = np.inf, []
    for g, Yi, Vi in parts:
        chk = verify_y_witness(Ab[np.ix_(g, g)], Bt[g], Ct[:, g], Yi, tol=tol, V=Vi, perturb=eta)
        oks.append(chk.ok)
        worst = min(worst, chk.margin)
    block_ok = False if any(o is False for o in oks) else (True if all(o is True for o in oks) else None)
    checks.append(
        Check(
            "every modal block NI (re-verified)",
            block_ok,
            worst,
            None,
            f"{len(parts)} block(s), each with the perturbation bound eta = {eta:.3g}",
        )
    )
    nB = max(1.0, float(np.linalg.norm(B, 2)))
    eq = float(np.linalg.norm(B + A @ Y @ C.T, 2)) / nB
    eq_tol = tol * max(1.0, nY)
    checks.append(Check("B + A Y C^T = 0", eq <= eq_tol, eq, eq_tol, "relative residual on the given data"))
    ly = _lmin(Y)
    need_y = ROOM * 10 * n * _EPS * nY
    checks.append(
        Check("Y > 0", _three_way(ly, need_y, -need_y), ly, need_y, "lambda_min(Y) on the given data")
    )
    lq = float(np.linalg.eigvalsh(A @ Y + Y @ A.T)[-1]) if n else -np.inf
    qtol = tol * max(1.0, float(np.linalg.norm(A @ Y, 2)))
    checks.append(
        Check("A Y + Y A^T <= 0", lq <= qtol, lq, qtol, "lambda_max on the given data (within tolerance)")
    )
    res = {
        "equality": eq,
        "eta": eta,
        "eta_relative": eta_rel,
        "cond_T": cond,
        "lambda_min_Y": ly,
        "lambda_max_AY_YAt": lq,
        "delta": 0.0,
    }
    return WitnessCheck(_combine(checks), tuple(checks), float(min(worst, ly)), res)


#: a balanced realization whose transformation has a larger condition number is not used
BALANCED_COND_MAX = 1e8


def balanced_witness(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    tol: float,
    *,
    mode: str = "ni",
    U0: np.ndarray | None = None,
    solver: str = "CLARABEL",
    solver_options: dict | None = None,
    U_low: np.ndarray | None = None,
) -> tuple[np.ndarray | None, np.ndarray | None, dict]:
    """Y-lemma witness computed in a balanced realization (fallback for ill-conditioned data).

    For Hurwitz ``A`` the controllability and observability gramians ``W_c``, ``W_o`` give
    the square-root balancing transformation ``T`` (``T^{-1} W_c T^{-T} = T^T W_o T =
    Sigma``, the Hankel singular values). A nearly unobservable (or uncontrollable) mode,
    or modes spread over decades of frequency, make the witness ``Y`` of the given
    realization huge in a few directions (beyond the bound ``rho`` of the margin problem)
    and the reduced margin tiny relative to ``||Y||``; in balanced coordinates ``Y`` is of
    moderate size. The reduced LMI (:func:`y_face`) is solved for
    ``(T^{-1} A T, T^{-1} B, C T)`` (computed in floating point) and the witness is mapped
    back, ``Y = T Y_b T^T``, with the kept directions ``V = orth(T V_b)`` (``Q = T Q_b
    T^T``); ``U0`` is the null space of ``R1 = CB + B^T C^T`` decided on the given
    realization (the balanced ``R1`` differs from it by the rounding of ``T``). The caller
    re-verifies ``Y`` on the given realization (:func:`verify_y_witness`), or ``Y_b`` on the
    exact similarity transform by ``T`` with the rounding of the balanced data bounded
    (``info["balanced"]["eta"]``, :func:`_similarity_error`, the ``perturb`` option of
    :func:`verify_y_witness`): the floating-point balancing only proposes the point.

    Returns
    -------
    Y : numpy.ndarray or None
    V : numpy.ndarray or None
        Orthonormal basis of the directions where ``Q`` must be positive definite.
    info : dict
        Hankel singular values, ``cond(T)``, solver facts, or why no witness was proposed.
    """
    n = A.shape[0]
    info: dict[str, Any] = {"path": "balanced", "name": solver}
    try:
        with np.errstate(all="ignore"):
            Wc = sla.solve_continuous_lyapunov(A, -B @ B.T)
            Wo = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
        lc, uc = np.linalg.eigh(0.5 * (Wc + Wc.T))
        lo, uo = np.linalg.eigh(0.5 * (Wo + Wo.T))
        Lc = uc * np.sqrt(np.maximum(lc, 0.0))
        Lo = uo * np.sqrt(np.maximum(lo, 0.0))
        _, hsv, vt = np.linalg.svd(Lo.T @ Lc)
    except (np.linalg.LinAlgError, ValueError) as exc:
        info["aborted"] = f"gramians: {exc}"
        return None, None, info
    info["hankel_singular_values"] = hsv
    if not np.all(np.isfinite(hsv)) or hsv.size == 0 or hsv[-1] <= 1e-14 * hsv[0]:
        info["aborted"] = "Hankel singular values at the rounding level"
        return None, None, info
    T = Lc @ vt.T / np.sqrt(hsv)
    cond = float(np.linalg.cond(T))
    info["cond_T"] = cond
    if not np.isfinite(cond) or cond > BALANCED_COND_MAX:
        info["aborted"] = "ill-conditioned balancing transformation"
        return None, None, info
    ex = _exact_similarity(A, B, C, T)
    if ex is not None:
        Ab, Bb, Cb, eta = ex
    else:
        Ab, Bb, Cb = np.linalg.solve(T, A @ T), np.linalg.solve(T, B), C @ T
        eta = _similarity_error(A, B, C, T, Ab, Bb, Cb)
    info["eta_exact_rounding"] = ex is not None
    fc = y_face(Ab, Bb, Cb, tol, mode=mode, hurwitz=True, U0=U0, U_low=U_low)
    eq_tol = 1e3 * max(fc.space.tol, _EPS) * max(1.0, float(np.linalg.norm(fc.space.x0)))
    if fc.space.residual > eq_tol:
        info["aborted"] = "balanced face empty"
        return None, None, info
    sol = _solve_margin(fc, solver, solver_options or {}, False)
    info.update({k: sol.info.get(k) for k in ("status", "margin", "solve_time", "iterations")})
    if sol.z is None or sol.t is None or sol.t <= 0:
        info["aborted"] = f"balanced margin {sol.t}"
        return None, None, info
    Yb = fc.lift(sol.z)
    bq = fc.block("Q")
    Vb = np.eye(n) if bq is None else bq.V
    Vm = np.linalg.qr(T @ Vb)[0] if Vb.shape[1] else np.zeros((n, 0))
    Y = T @ (0.5 * (Yb + Yb.T)) @ T.T
    info["balanced"] = {"A": Ab, "B": Bb, "C": Cb, "Y": Yb, "V": Vb, "T": T, "eta": eta}
    return 0.5 * (Y + Y.T), Vm, info


def _exact_similarity(A, B, C, T):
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
    u = _EPS / 2
    eta = u * max(float(np.linalg.norm(Ab)), float(np.linalg.norm(Bb)), float(np.linalg.norm(Cb)))
    return Ab, Bb, Cb, float(eta + n * np.finfo(float).tiny)


#: the exact re-verification of a balanced witness is attempted up to this order
EXACT_WITNESS_MAX_N = 12


def _exact_psd(M, strict: bool) -> bool:
    """Exact (rational) test ``M >= 0`` (``M > 0`` if ``strict``) by symmetric-pivoted LDL^T
    of an ``fmpq_mat``: a zero pivot needs its whole remaining row to vanish."""
    n = M.nrows()
    S = [[M[i, j] for j in range(n)] for i in range(n)]
    idx = list(range(n))
    while idx:
        k = max(idx, key=lambda i: S[i][i])
        p = S[k][k]
        if p < 0 or (strict and p == 0):
            return False
        idx.remove(k)
        if p == 0:
            if any(S[k][j] != 0 for j in idx):
                return False
            continue
        for i in idx:
            if S[i][k] == 0:
                continue
            f = S[i][k] / p
            for j in idx:
                S[i][j] -= f * S[k][j]
    return True


def _exact_y_witness(A, B, C, T, Yb, U0, U_low=None) -> bool:
    """Exact check that the transfer function of ``(A, B, C)`` is NI, from a floating-point
    witness ``Yb`` of the similarity transform by ``T`` (rational arithmetic, python-flint).

    ``(A', B', C') = (T^{-1} A T, T^{-1} B, C T)`` exactly; ``Yb`` is moved to an exact point
    ``Y'`` of the face ``{B' + A' Y C'^T = 0, Q(Y) C'^T U0 = 0}`` by the least-norm rational
    correction (``U0`` exact: ``R1 U0 = 0`` exactly; ``U_low`` adds ``Q A'^-T C'^T U_low =
    0``; any extra equality only restricts the face, so the conclusion stays valid), and
    ``Y' > 0``, ``Q' = -(A' Y' + Y' A'^T) >= 0`` are decided by exact pivoted LDL^T. True only
    if all of this holds.
    """
    from flint import fmpq, fmpq_mat

    n, m = B.shape
    if n == 0 or n > EXACT_WITNESS_MAX_N:
        return False

    def q(M):
        M = np.atleast_2d(M)
        return fmpq_mat(M.shape[0], M.shape[1], [fmpq(*float(x).as_integer_ratio()) for x in M.ravel()])

    qT = q(T)
    Ti = qT.inv()
    Aq, Bq, Cq = Ti * q(A) * qT, Ti * q(B), q(C) * qT
    Ws = []
    if U0.shape[1]:
        Ws.append(Cq.transpose() * q(U0))
    if U_low is not None and U_low.shape[1]:
        Ws.append(Aq.transpose().inv() * Cq.transpose() * q(U_low))
    W = None
    if Ws:
        W = (
            Ws[0]
            if len(Ws) == 1
            else fmpq_mat(
                n,
                sum(w.ncols() for w in Ws),
                [w[i, j] for i in range(n) for w in Ws for j in range(w.ncols())],
            )
        )
    pairs = [(i, j) for i in range(n) for j in range(i, n)]

    def basis(i, j):
        E = fmpq_mat(n, n)
        E[i, j] = 1
        E[j, i] = 1
        return E

    def lin(Y):
        out = [
            x
            for r in range((Aq * Y * Cq.transpose()).nrows())
            for x in [(Aq * Y * Cq.transpose())[r, c] for c in range(m)]
        ]
        if W is not None:
            G = (Aq * Y + Y * Aq.transpose()) * W
            out += [G[r, c] for r in range(n) for c in range(W.ncols())]
        return out

    cols = [lin(basis(i, j)) for i, j in pairs]
    nr = len(cols[0])
    E = fmpq_mat(nr, len(pairs), [cols[k][r] for r in range(nr) for k in range(len(pairs))])
    Y0 = q(0.5 * (Yb + Yb.T))
    rhs = [-Bq[r, c] for r in range(n) for c in range(m)] + ([0] * (n * W.ncols()) if W is not None else [])
    cur = lin(Y0)
    r = fmpq_mat(nr, 1, [fmpq(rhs[k]) - cur[k] for k in range(nr)])
    # independent rows of E: pivot columns of rref(E^T)
    R, rank = E.transpose().rref()
    piv, c0 = [], 0
    for row in range(rank):
        while R[row, c0] == 0:
            c0 += 1
        piv.append(c0)
    Ei = fmpq_mat(len(piv), len(pairs), [E[p, k] for p in piv for k in range(len(pairs))])
    ri = fmpq_mat(len(piv), 1, [r[p, 0] for p in piv])
    w = (Ei * Ei.transpose()).solve(ri)
    d = Ei.transpose() * w
    if E * d != r:
        return False  # the dependent equalities are inconsistent: no exact face point
    Y = Y0
    for k, (i, j) in enumerate(pairs):
        if d[k, 0] != 0:
            Y = Y + basis(i, j) * d[k, 0]
    Q = -(Aq * Y + Y * Aq.transpose())
    return _exact_psd(Y, True) and _exact_psd(Q, False)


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


def _accurate_product(X: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
    gam = (k + 2) * _EPS / (1 - (k + 2) * _EPS)
    err = gam * (aX1 @ aY2 + aX2 @ aY1 + aX2 @ aY2) + 3 * _EPS * np.abs(E)
    return P, E, err


def _residual_bound(X1: np.ndarray, Y1: np.ndarray, X2: np.ndarray, Y2: np.ndarray) -> float:
    """Bound on ``||X1 Y1 - X2 Y2||_F`` (exact products), from :func:`_accurate_product`."""
    P1, E1, e1 = _accurate_product(X1, Y1)
    P2, E2, e2 = _accurate_product(X2, Y2)
    D = P1 - P2  # both exact; one rounding
    R = D + (E1 - E2)
    err = _EPS * np.abs(D) + 3 * _EPS * (np.abs(E1) + np.abs(E2)) + e1 + e2 + _EPS * np.abs(R)
    return float(np.linalg.norm(R)) + float(np.linalg.norm(err))


def _similarity_error(A, B, C, T, Ab, Bb, Cb) -> float:
    """Bound on the 2-norm distance of the floating-point ``(Ab, Bb, Cb)`` from the exact
    similarity transform ``(T^{-1} A T, T^{-1} B, C T)`` of the binary64 matrix ``T``.

    ``Ab - T^{-1} A T = T^{-1} (T Ab - A T)``: the residual, bounded rigorously with
    accurate products (:func:`_residual_bound`), times a bound on ``||T^{-1}||``; likewise
    ``Bb - T^{-1} B = T^{-1} (T Bb - B)`` and ``Cb - C T``. ``inf`` when ``T`` is singular to
    working precision.
    """
    n = A.shape[0]
    sv = np.linalg.svd(T, compute_uv=False)
    low = float(sv[-1]) - 10 * n * _EPS * float(sv[0])
    if not np.isfinite(low) or low <= 0:
        return np.inf
    tinv = 1.0 / low
    eye_m = np.eye(B.shape[1])
    ea = _residual_bound(T, Ab, A, T)
    eb = _residual_bound(T, Bb, B, eye_m)
    ec = _residual_bound(C, T, Cb, np.eye(n))
    return float(max(tinv * ea, tinv * eb, ec))


# ------------------------------------------------------------------- the method
def _pow2(x: float) -> float:
    """The power of two nearest to ``x > 0`` (1 for 0, inf or nan)."""
    if not np.isfinite(x) or x <= 0:
        return 1.0
    return float(2.0 ** np.round(np.log2(x)))


@dataclass(frozen=True)
class _Scaling:
    """Exact (power-of-two) rescaling of the minimal realization.

    ``G_s(s) = G(omega s) / (b c)`` realized by ``A_s = T^{-1} A T / omega``,
    ``B_s = T^{-1} B / (omega b)``, ``C_s = C T / c``, ``D_s = D / (b c)`` with
    ``T = diag(sc)``; every factor is a power of two, so the scaled data are the original
    data exactly (no rounding). NI, SNI, SSNI and lossless NI are invariant: ``H_s(w) =
    H(omega w) / (b c)``. A witness of the scaled system maps back as ``Y = (b/c) T Y_s T^T``
    and ``P = (c/b) T^{-1} P_s T^{-1}`` (``Y`` and ``P`` do not depend on ``omega``).
    """

    sys: LTISystem
    sc: np.ndarray
    omega: float
    b: float
    c: float

    @property
    def gain(self) -> float:
        """``b c``: the scaled ``H_s`` times ``gain`` is ``H`` at ``omega w``."""
        return self.b * self.c

    def witness(self, name: str, Xs: np.ndarray, V: np.ndarray | None) -> dict:
        """Witness in the coordinates of the minimal realization and the balanced ones.

        ``Y = T Y_b T^T`` (Y-lemma), ``P = T^{-1} P_b T^{-1}`` (generalized lemma); ``Y_b``,
        ``P_b`` are witnesses of the state-balanced realization ``(T^{-1} A T, T^{-1} B, C T)``.
        """
        sc = self.sc
        if name == "Y":
            Xb = (self.b / self.c) * Xs
            X = sc[:, None] * Xb * sc[None, :]
        else:
            Xb = (self.c / self.b) * Xs
            X = Xb / sc[:, None] / sc[None, :]
        out: dict[str, Any] = {
            name: _ro(0.5 * (X + X.T)),
            f"{name}_balanced": _ro(Xb),
            "balance": _ro(sc),
            "frequency_scale": self.omega,
            "gain_scale": self.gain,
        }
        if V is not None:
            out["V_balanced"] = _ro(V)
        return out

    def violation(self, viol: dict) -> dict:
        """A violation found on the scaled system, in the original units."""
        return dict(
            viol,
            omega=viol["omega"] * self.omega,
            lambda_min_H=viol["lambda_min_H"] * self.gain,
            tol=viol["tol"] * self.gain,
        )


def _scaled(sys: LTISystem) -> _Scaling:
    """Frequency, gain and state scaling of a minimal realization (:class:`_Scaling`).

    ``omega`` is the largest pole modulus (at least ``1e-4 ||A_bal||``, ``A_bal`` the
    diagonally balanced A, so that rounding-level poles never set the scale), ``T``
    balances ``[[A, B], [C, 0]]`` (scipy ``matrix_balance``) and ``b``, ``c`` normalise
    ``||B_s|| ~ ||C_s|| ~ 1``, all rounded to powers of two. Companion-form realizations
    (scipy ``tf2ss``) of plants with fast or slow poles or large gains are badly scaled
    without it, and every tolerance of the method is then relative to the problem's own
    magnitudes.
    """
    n, m = sys.n, sys.m
    if n == 0:
        return _Scaling(sys, np.ones(0), 1.0, 1.0, 1.0)
    lam = np.abs(np.linalg.eigvals(sys.A))
    top = float(np.max(lam))
    # nilpotent-dominated A (free-body chains; poles at the origin to rounding): ||A|| sets the
    # scale, never the rounding-level eigenvalues
    nbal = float(np.linalg.norm(sla.matrix_balance(sys.A, permute=False)[0], 2))
    omega = _pow2(max(top, 1e-4 * nbal))
    A1, B1, C1 = sys.A / omega, sys.B / omega, sys.C
    nb, nc = float(np.linalg.norm(B1, 2)), float(np.linalg.norm(C1, 2))
    M = np.block([[A1, B1 / _pow2(nb)], [C1 / _pow2(nc), np.zeros((m, m))]])
    _, (sc, _) = sla.matrix_balance(M, permute=False, separate=True)
    sc = np.asarray(sc[:n], float)
    sc = sc / _pow2(float(np.exp(np.mean(np.log(sc)))))
    Ab = A1 * (1.0 / sc)[:, None] * sc[None, :]
    Bb = B1 / sc[:, None]
    Cb = C1 * sc[None, :]
    b = _pow2(float(np.linalg.norm(Bb, 2)))
    c = _pow2(float(np.linalg.norm(Cb, 2)))
    ss = LTISystem(_ro(Ab), _ro(Bb / b), _ro(Cb / c), _ro(sys.D / (b * c)), name=sys.name)
    return _Scaling(ss, sc, omega, b, c)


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
    return Check(
        "minimal realization matches",
        ok,
        rel,
        1e-6,
        "relative difference of G(jw) between the model and its minimal realization"
        if ok
        else f"the minimal realization (n = {mnl.n} of {orig.n}) changes G(jw) by {rel:.3g} "
        "(relative): the minreal tolerance is too coarse for this realization; pass "
        "minreal_tol or a better-scaled model",
    )


def _hidden_mode_claim_unsupported(prep) -> Check | None:
    """Independent guard on a hidden mode reported in the right half plane.

    The hidden modes are eigenvalues of the model's ``A``; when no eigenvalue of ``A``
    (diagonally balanced, :class:`_Poles` bounds) lies right of the axis beyond its rounding
    error, the reported mode is an artefact of the reduction and is not a witness.
    """
    c = prep.failed
    if c is None or c.name != "hidden modes stable" or prep.original.n == 0:
        return None
    Ab = sla.matrix_balance(prep.original.A, permute=False)[0]
    po = _poles(Ab)
    if np.any(po.ev.real > po.err):
        return None
    worst = float(np.max(po.ev.real / po.err))
    return Check(
        "hidden modes stable",
        None,
        c.value,
        c.tol,
        f"{c.detail}; but no eigenvalue of the model's A lies right of the imaginary axis "
        f"beyond its rounding error (max Re/err = {worst:.3g}): the reported hidden mode "
        "is an artefact of the minimal-realization tolerance; pass minreal_tol or a "
        "better-scaled model",
    )


def _low_frequency_null(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Null vectors of ``L0 = C A^-2 B + (C A^-2 B)^T`` (``lim H(w)/w`` at ``w -> 0+``):
    eigenvalues within ``100 x`` a rounding bound ``10 (n + m) eps cond(A) ||C A^-1||
    ||A^-1 B||`` of zero."""
    n, m = B.shape
    try:
        AiB = np.linalg.solve(A, B)
        CAi = np.linalg.solve(A.T, C.T).T
    except np.linalg.LinAlgError:
        return np.zeros((m, 0))
    L0 = CAi @ AiB
    L0 = L0 + L0.T
    lam, U = np.linalg.eigh(L0)
    bound = (
        10
        * (n + m)
        * _EPS
        * float(np.linalg.cond(A))
        * float(np.linalg.norm(CAi, 2) * np.linalg.norm(AiB, 2))
    )
    if not np.isfinite(bound):
        return np.zeros((m, 0))
    return U[:, np.abs(lam) <= ROOM * bound]


def _hidden_modes_undecided(prep) -> Check | None:
    """Guard on the hidden modes removed by the minimal realization (internal realization).

    A removed mode that is an eigenvalue of the model's ``A`` (diagonally balanced,
    :class:`_Poles` bounds) right of the imaginary axis beyond its rounding error is a hidden
    pole in the open right half plane, however small its real part: the minimal
    realization's witness does not decide the property of the model then.
    """
    if prep.realization != "internal" or prep.original.n == 0 or prep.minimal.n == prep.original.n:
        return None
    hidden = np.asarray(prep.reduction.hidden, complex)
    if hidden.size == 0:
        return None
    Ab = sla.matrix_balance(prep.original.A, permute=False)[0]
    po = _poles(Ab)
    near = [int(np.argmin(np.abs(po.ev - h))) for h in hidden]
    blurred = [k for k in near if po.axis[k] and po.ev[k].real != 0.0]
    if blurred:
        # within rounding of the axis but not computed exactly on it: open left half plane, axis
        # or open right half plane is below the resolution of the floating-point data
        k = blurred[0]
        verdict = _exact_verdict(prep, prep.prop)
        if verdict is None or verdict == "inconclusive":
            return Check(
                "hidden modes stable",
                None,
                float(po.ev[k].real),
                float(po.err[k]),
                f"the minimal realization removed the mode {complex(po.ev[k]):.6g}, an "
                "eigenvalue of the model's A within its rounding error of the imaginary axis: "
                "whether this hidden mode lies in the open right half plane is below the "
                "resolution of the data",
            )
        if verdict == "fails":
            return Check(
                "hidden modes stable",
                False,
                float(po.ev[k].real),
                float(po.err[k]),
                f"the minimal realization removed the mode {complex(po.ev[k]):.6g}, within "
                "rounding of the imaginary axis; the exact rational method decides the "
                "model's coefficients: the property fails",
            )
    for h in hidden[hidden.real > 0]:
        k = int(np.argmin(np.abs(po.ev - h)))
        if po.ev[k].real > ROOM * po.err[k] and abs(po.ev[k].imag) <= po.err[k]:
            return Check(
                "hidden modes stable",
                False,
                float(po.ev[k].real),
                float(ROOM * po.err[k]),
                f"the minimal realization removed the mode {complex(po.ev[k]):.6g}, an "
                "eigenvalue of the model's A in the open right half plane (beyond 100 x its "
                "rounding error): the realization is not NI",
            )
        if po.ev[k].real > po.err[k]:
            return Check(
                "hidden modes stable",
                None,
                float(po.ev[k].real),
                float(po.err[k]),
                f"the minimal realization removed the mode {complex(po.ev[k]):.6g}, an "
                "eigenvalue of the model's A right of the imaginary axis beyond its rounding "
                "error: a hidden pole in the open right half plane is not excluded",
            )
    return None


def _viol_witness(viol: dict) -> dict:
    """Violating frequency, as top-level keys and as a ``"violation"`` record."""
    rec = {
        "omega": viol["omega"],
        "lambda_min_H": viol["lambda_min_H"],
        "eigenvector": _ro_c(viol["vector"]),
        "tol": viol["tol"],
    }
    return {"omega": viol["omega"], "lambda_min_H": viol["lambda_min_H"], "violation": rec}


def _ro_c(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=complex, copy=True)
    a.setflags(write=False)
    return a


def _inconclusive(prep, prop, checks, reasons, witness=None, solver=None) -> Certificate:
    return Certificate(
        prop,
        "inconclusive",
        "lmi",
        witness=witness or {},
        checks=tuple(checks),
        reasons=tuple(reasons),
        solver=solver or {},
        system=prep.info,
    )


def _fails(prep, prop, checks, reasons, witness=None, solver=None, *, on_model=False) -> Certificate:
    """A "fails" certificate, or "inconclusive" when the failure is not the model's.

    A failure found on a minimal realization that floating-point ``minreal`` reduced (states
    removed) is a property of the reduced system: a mode removed by a tolerance can carry the
    violation's sign when the model lies within that tolerance of the boundary. It stands when
    the reduction was not in doubt (MIMO) or the exact rational method confirms it (SISO);
    otherwise the verdict is "inconclusive". ``on_model=True``: the evidence was read off the
    model itself.
    """
    reduced = prep.minimal.n < prep.original.n
    if reduced and not on_model:
        confirmed = _exact_verdict(prep, prop) == "fails" if prep.original.is_siso else prep.marginal is None
        if not confirmed:
            why = (
                "the failure was found on the floating-point minimal realization, which removed "
                f"{prep.original.n - prep.minimal.n} mode(s) by a tolerance, and "
                + (
                    "the exact rational method does not confirm it for the model's coefficients"
                    if prep.original.is_siso
                    else "whether those modes are hidden is itself undecided"
                )
            )
            return _inconclusive(prep, prop, checks, list(reasons) + [why], witness, solver)
    return Certificate(
        prop,
        "fails",
        "lmi",
        witness=witness or {},
        checks=tuple(checks),
        reasons=tuple(reasons),
        solver=solver or {},
        system=prep.info,
    )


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
    return _certify_lmi(system, prop, options, opts, solver, solver_options, verbose, modal)


def _certify_lmi(
    system: LTISystem,
    prop: str,
    options: dict,
    opts: dict,
    solver: str,
    solver_options: dict,
    verbose: bool,
    modal: bool,
) -> Certificate:
    """Body of :func:`certify_lmi` (options already validated)."""
    prep = prepare(
        system,
        prop,
        realization=opts.get("realization", "internal"),
        minreal_tol=opts.get("minreal_tol"),
        rtol=opts.get("rtol"),
    )
    prop = prep.prop
    if prep.failed is not None:
        unsupported = _hidden_mode_claim_unsupported(prep)
        if unsupported is not None:
            return _inconclusive(prep, prop, list(prep.checks) + [unsupported], [unsupported.detail])
        return fail_certificate(prep, "lmi")
    hchk = _hidden_modes_undecided(prep)
    if hchk is not None:
        if hchk.passed is False:
            return _fails(
                prep,
                prop,
                list(prep.checks) + [hchk],
                [hchk.detail],
                {"pole": complex(hchk.value, 0.0)},
                on_model=True,
            )
        return _inconclusive(prep, prop, list(prep.checks) + [hchk], [hchk.detail])
    mchk = _minimal_matches(prep.original, prep.minimal)
    scl = _scaled(prep.minimal)
    sys = scl.sys
    tol = rel_tol(sys, opts.get("rtol"))
    checks = list(prep.checks)
    if mchk is not None:
        checks.append(mchk)
        if mchk.passed is not True:
            return _inconclusive(prep, prop, checks, [mchk.detail])
    reasons = [
        f"lemmas applied to the minimal realization (n = {sys.n}), rescaled exactly by powers "
        f"of two (s -> {scl.omega:.6g} s, gain 1/{scl.gain:.6g}, diagonal state similarity), "
        "so their necessity parts apply and every tolerance is relative to the data"
    ]
    if prep.marginal is not None:
        reasons.append(f"precondition undecided: {prep.marginal.detail}")
    D0 = prep.minimal.D
    asym = float(np.max(np.abs(D0 - D0.T))) if D0.size else 0.0
    A, B, C = sys.A, sys.B, sys.C
    n = sys.n
    t_start = time.perf_counter()

    exact_cache: list[bool] = []

    def exact_data() -> bool:
        """The certified realization is exactly the model (not reduced, and for SISO with
        exactly the model's transfer function)."""
        if not exact_cache:
            same_sys = (
                prep.minimal.n == prep.original.n
                and np.array_equal(prep.minimal.A, prep.original.A)
                and np.array_equal(prep.minimal.B, prep.original.B)
                and np.array_equal(prep.minimal.C, prep.original.C)
            )
            if same_sys and prep.original.is_siso:
                rc = _exact_realization_check(prep)
                same_sys = rc is not None and rc.passed is True
            exact_cache.append(bool(same_sys))
        return exact_cache[0]

    def find_viol(
        extra: tuple[float, ...] = (), avoid: tuple[tuple[complex, float], ...] = ()
    ) -> dict | None:
        v = _find_violation(sys, tol, extra, avoid, exact_data=exact_data())
        return None if v is None else scl.violation(v)

    # --- structural conditions, each with its witness ------------------------------------
    # minreal works in floating point: its rounding is relative to the model's own A
    nref = (
        float(np.linalg.norm(prep.original.A, "fro")) / scl.omega if prep.minimal.n < prep.original.n else 0.0
    )
    pl = _poles(A, nref)
    orig_pole = lambda k: complex(pl.ev[k] * scl.omega)  # noqa: E731
    pole_wit = {"poles": _ro(pl.ev.real * scl.omega), "poles_imag": _ro(pl.ev.imag * scl.omega)}
    if np.any(pl.rhp):
        k = int(np.argmax(np.where(pl.rhp, pl.ev.real / pl.err, -np.inf)))
        checks.append(
            Check(
                "no poles in Re s > 0",
                False,
                float(pl.ev[k].real),
                float(ROOM * pl.err[k]),
                "minimal realization: an eigenvalue of A is a pole of G (scaled units; "
                "bound = 100 x its rounding error)",
            )
        )
        return _fails(
            prep,
            prop,
            checks,
            reasons + [f"G has a pole at {orig_pole(k):.6g} in the open right half plane"],
            dict(pole_wit, pole=orig_pole(k)),
        )
    # poles whose side of the axis the data do not fix, and how far their influence reaches
    # (a relative change of H of 1e-7 at distance 1e7 x the uncertainty)
    vague = ~pl.lhp & ~pl.rhp
    avoid = tuple(
        (complex(p), 1e7 * max(float(e), abs(float(p.real)))) for p, e in zip(pl.ev[vague], pl.err[vague])
    )

    def undecided(why: str, wit: dict | None = None) -> Certificate:
        """Inconclusive structure: a verified H(w) < 0 away from the poles whose position is
        uncertain still refutes every property."""
        viol = find_viol(avoid=avoid)
        if viol:
            return _fails(
                prep,
                prop,
                checks,
                reasons
                + [
                    f"{why}; but H({viol['omega']:.6g}) has eigenvalue {viol['lambda_min_H']:.3g} < 0 "
                    "(direct evaluation), so G is not NI"
                ],
                dict(wit or {}, **_viol_witness(viol)),
            )
        return _inconclusive(prep, prop, checks, reasons + [why], wit)

    if np.any(pl.near_rhp):
        k = int(np.argmax(np.where(pl.near_rhp, pl.ev.real / pl.err, -np.inf)))
        checks.append(
            Check(
                "no poles in Re s > 0",
                None,
                float(pl.ev[k].real),
                float(ROOM * pl.err[k]),
                "an eigenvalue of A is within 100 x its rounding error of the imaginary axis, on the right",
            )
        )
        return undecided(
            f"pole {orig_pole(k):.6g} lies right of the imaginary axis by less than its "
            "rounding error bound allows to decide",
            dict(pole_wit, pole=orig_pole(k)),
        )
    checks.append(
        Check(
            "no poles in Re s > 0",
            True,
            float(np.max(pl.ev.real)) if n else None,
            None,
            "every eigenvalue of A has Re <= its rounding error bound",
        )
    )
    if prop == "lossless" and n:
        off_axis = ~pl.axis
        if np.any(off_axis):
            k = int(np.argmin(np.where(off_axis, pl.ev.real / pl.err, np.inf)))
            clear = bool(pl.lhp[k])
            checks.append(
                Check(
                    "poles on the imaginary axis",
                    False if clear else None,
                    float(pl.ev[k].real),
                    float(ROOM * pl.err[k]),
                    "lossless NI needs A Y + Y A^T = 0 with Y > 0: every pole on the axis",
                )
            )
            wit = dict(pole_wit, pole=orig_pole(k))
            if clear:
                return _fails(
                    prep,
                    prop,
                    checks,
                    reasons
                    + [
                        f"G has a pole at {orig_pole(k):.6g} in the open left half plane: a lossless "
                        "system has every pole on the imaginary axis"
                    ],
                    wit,
                )
            return undecided(
                f"pole {orig_pole(k):.6g} is off the imaginary axis by less than 100 x its "
                "rounding error bound",
                wit,
            )
    # a pole within rounding of the axis but not computed exactly on it: left (NI possible),
    # on, or right (not NI) of the axis is below the resolution of the data
    blur = pl.axis & (pl.ev.real != 0.0)
    at0 = pl.axis & (np.abs(pl.ev) <= pl.err)
    exact0 = _exact_nullities(A) if np.any(blur & at0) else None
    if exact0 is not None and prop in ("ni", "lossless") and exact0[2] > exact0[1]:
        checks.append(
            Check(
                "poles at the origin at most double",
                False,
                exact0[2],
                exact0[1],
                "exact rational ranks: dim null(A^3) > dim null(A^2), a Jordan chain of length >= 3 at s = 0",
            )
        )
        return _fails(
            prep,
            prop,
            checks,
            reasons
            + [
                "G has a pole of order >= 3 at the origin (exact: dim null(A^3) > dim null(A^2)); NI "
                "allows at most a double pole there"
            ],
            dict(pole_wit, pole=0j, nullities=exact0),
        )
    if np.any(blur & ~at0):
        # poles near j w0 != 0: exactly on the axis when an axis factor of the exact
        # characteristic polynomial accounts for them
        for fac in _exact_axis_factors(A) or []:
            if fac["defective"] is None:
                continue
            for w0 in fac["omega"]:
                near = np.abs(pl.ev - 1j * w0) <= 2 * pl.err + np.finfo(float).tiny
                p0 = complex(0.0, w0 * scl.omega)
                if fac["defective"] and prop in ("ni", "lossless"):
                    checks.append(
                        Check(
                            "imaginary-axis poles semisimple",
                            False,
                            fac["mult"],
                            1,
                            "exact rational arithmetic: a repeated irreducible factor "
                            "f of det(sI - A) with roots on the axis and dim null f(A)^2 "
                            "> dim null f(A)",
                        )
                    )
                    return _fails(
                        prep,
                        prop,
                        checks,
                        reasons
                        + [
                            f"G has a non-semisimple pole on the imaginary axis at s = {p0:.6g} "
                            f"(multiplicity {fac['mult']}, a Jordan block; exact); NI allows only simple "
                            "poles there"
                        ],
                        dict(pole_wit, pole=p0, multiplicity=fac["mult"]),
                    )
                near = near | (np.abs(pl.ev + 1j * w0) <= 2 * pl.err + np.finfo(float).tiny)
                if int(np.sum(near)) == 2 * fac["mult"]:
                    if prop in ("sni", "ssni"):
                        checks.append(
                            Check(
                                "A Hurwitz",
                                False,
                                0.0,
                                None,
                                "exact rational arithmetic: det(sI - A) has a factor "
                                "with roots on the imaginary axis",
                            )
                        )
                        return _fails(
                            prep,
                            prop,
                            checks,
                            reasons
                            + [
                                f"G has a pole on the imaginary axis at s = {p0:.6g} (exact): not strictly NI"
                            ],
                            dict(pole_wit, pole=p0),
                        )
                    blur = blur & ~near
    if exact0 is not None and exact0[1] == exact0[2] == int(np.sum(at0)):
        # the eigenvalues computed near 0 are exactly 0 (algebraic multiplicity = dim null(A^2))
        blur = blur & ~at0
        checks.append(
            Check(
                "poles at the origin exact",
                True,
                exact0[1],
                int(np.sum(at0)),
                "exact rational ranks: the eigenvalues computed near s = 0 are all 0",
            )
        )
    if np.any(blur):
        k = int(np.argmax(np.where(blur, np.abs(pl.ev.real), -np.inf)))
        checks.append(
            Check(
                "imaginary-axis poles resolved",
                None,
                float(pl.ev[k].real),
                float(pl.err[k]),
                "an eigenvalue of A lies within its rounding error of the imaginary axis "
                "without being on it exactly",
            )
        )
        return undecided(
            f"pole {orig_pole(k):.6g} is within its rounding error bound of the imaginary "
            "axis: whether it lies in the open left half plane, on the axis or in the "
            "open right half plane is not decided by floating-point data",
            dict(pole_wit, pole=orig_pole(k)),
        )
    bad_axis, unsure_axis = _axis_structure(A, pl)
    if prop in ("ni", "lossless"):
        for rec in bad_axis:
            p0 = rec["pole"] * scl.omega
            what = (
                "a Jordan chain of length >= 3 at the origin (NI allows at most a double pole)"
                if rec["origin"]
                else "a non-semisimple pole on the imaginary axis (NI allows only simple poles there)"
            )
            checks.append(
                Check(
                    "imaginary-axis poles semisimple",
                    False,
                    rec["sigma_k"],
                    DEFECT_RTOL,
                    f"cluster of {rec['multiplicity']} eigenvalue(s) at {p0:.6g}: {what}",
                )
            )
            return _fails(
                prep,
                prop,
                checks,
                reasons + [f"G has {what}, at s = {p0:.6g}"],
                dict(pole_wit, pole=complex(p0), multiplicity=rec["multiplicity"]),
            )
        if unsure_axis:
            rec = unsure_axis[0]
            p0 = rec["pole"] * scl.omega
            checks.append(
                Check(
                    "imaginary-axis poles semisimple",
                    None,
                    rec["sigma_k"],
                    DEFECT_RTOL,
                    f"cluster of {rec['multiplicity']} eigenvalue(s) at {p0:.6g}",
                )
            )
            return undecided(
                f"the Jordan structure of the imaginary-axis pole {p0:.6g} is not decided "
                "to working precision",
                dict(pole_wit, pole=complex(p0)),
            )
    if 0.0 < asym and prep.failed is None and (prep.checks[0].passed is True):
        checks.append(
            Check(
                "D = D^T exactly",
                None,
                asym,
                0.0,
                "D - D^T is nonzero but below the tolerance: NI needs D = D^T exactly",
            )
        )
        return undecided(
            f"D is symmetric only to a tolerance (max|D - D^T| = {asym:.3g}); NI needs "
            "D = D^T, so a floating-point input this close to the boundary is not decided"
        )

    if n == 0:
        if prop in ("sni", "ssni"):
            return _fails(prep, prop, checks, reasons + ["static gain: H(w) = 0 is not positive definite"])
        if prep.marginal is not None:
            return _inconclusive(prep, prop, checks, reasons)
        checks.append(Check("H(w) = 0", True, 0.0, tol, "static gain with D = D^T"))
        return Certificate(
            prop,
            "holds",
            "lmi",
            checks=tuple(checks),
            reasons=tuple(reasons + ["static symmetric gain: H(w) = 0"]),
            system=prep.info,
        )

    # --- relative degree: lim w H(w) = CB + B^T C^T --------------------------------------
    nA = max(1.0, float(np.linalg.norm(A, 2)))
    # R1 is a Markov parameter: the model's own B, C give it with the model's rounding; the
    # reduced realization adds the rounding of the (orthogonal) reduction
    B0, C0 = prep.original.B, prep.original.C
    R10 = C0 @ B0 + (C0 @ B0).T
    lam1_orig = np.linalg.eigvalsh(R10)
    unit = scl.gain * scl.omega  # R1 of the model = unit x R1 of the scaled realization
    lam1 = lam1_orig / unit
    same = (
        prep.minimal.n == prep.original.n
        and np.array_equal(prep.minimal.A, prep.original.A)
        and np.array_equal(prep.minimal.B, B0)
        and np.array_equal(prep.minimal.C, C0)
    )
    r1tol = _r1_rounding(B0, C0) / unit
    if not same:
        r1tol += 2 * (n + sys.m) * _EPS * float(np.linalg.norm(C, 2) * np.linalg.norm(B, 2))
    if lam1[0] < -ROOM * r1tol:
        big = 1e3 * nA * max(1.0, float(np.linalg.norm(C, 2) * np.linalg.norm(B, 2)))
        viol = find_viol((big, 10 * big))
        checks.append(
            Check(
                "CB + B^T C^T >= 0",
                False,
                float(lam1[0]),
                ROOM * r1tol,
                "lim w H(w) = CB + B^T C^T has a negative eigenvalue, so H(w) < 0 for large w (scaled units)",
            )
        )
        wit = {"R1_eigenvalues": _ro(lam1_orig)}
        if viol:
            wit.update(_viol_witness(viol))
        return _fails(prep, prop, checks, reasons + ["CB + B^T C^T is not positive semidefinite"], wit)
    if lam1[0] < -r1tol:
        checks.append(
            Check(
                "CB + B^T C^T >= 0",
                None,
                float(lam1[0]),
                ROOM * r1tol,
                "smallest eigenvalue of CB + B^T C^T negative, within 100 x its rounding error",
            )
        )
        return undecided(
            "lim w H(w) = CB + B^T C^T has an eigenvalue that is negative only at the "
            "rounding level: not decided",
            {"R1_eigenvalues": _ro(lam1_orig)},
        )
    if prop == "ssni":
        if lam1[0] <= ROOM * r1tol:
            exact_zero = bool(lam1[0] == 0.0 and np.all(R10 @ np.linalg.eigh(R10)[1][:, :1] == 0.0))
            if exact_zero and prep.original.is_siso:
                # a realization computed from transfer-function data (tf2ss drops or rounds a
                # tiny leading numerator coefficient) has CB = 0 while the model's may not
                rc = _exact_realization_check(prep)
                exact_zero = (rc is not None and rc.passed is True) or _exact_verdict(prep, prop) == "fails"
            checks.append(
                Check(
                    "CB + B^T C^T > 0",
                    False if exact_zero else None,
                    float(lam1[0]),
                    ROOM * r1tol,
                    "SSNI needs lim w H(w) = CB + B^T C^T > 0",
                )
            )
            why = (
                "lim w H(w) = CB + B^T C^T is singular (a relative-degree-two direction): not SSNI"
                if exact_zero
                else "lim w H(w) = CB + B^T C^T is singular to working precision"
            )
            maker = _fails if exact_zero else _inconclusive
            return maker(prep, prop, checks, reasons + [why], {"R1_eigenvalues": _ro(lam1_orig)})
        checks.append(Check("CB + B^T C^T > 0", True, float(lam1[0]), ROOM * r1tol, "lim w H(w) > 0"))

    # the generalized lemma is valid for every A; the Y-lemma needs det A != 0: used unless a
    # pole is at the origin to working precision (a slow pole is clearly off it)
    at_origin = bool(np.any(pl.axis & (np.abs(pl.ev) <= pl.err)))
    singular_A = at_origin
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
        checks.append(
            Check(
                "C A^-2 B + (.)^T > 0", ok0, float(l0[0]), l0tol, "lim H(w)/w at w -> 0+ (SSNI condition 4)"
            )
        )
        if ok0 is None:
            return _inconclusive(
                prep,
                prop,
                checks,
                reasons + ["lim H(w)/w = C A^-2 B + (C A^-2 B)^T is positive definite only to a tolerance"],
            )
        if ok0 is False:
            return _fails(
                prep,
                prop,
                checks,
                reasons + ["lim H(w)/w = C A^-2 B + (C A^-2 B)^T is not positive definite"],
            )
    if prop == "lossless":
        pw = np.abs(pl.ev.imag)
        wt = np.array(
            [w for w in np.array([0.3719, 1.3137, 4.1173]) * nA if np.min(np.abs(pw - w)) > 1e-6 * w]
        )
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
            checks.append(
                Check(
                    "H(w) = 0",
                    False,
                    float(hn[k]),
                    float(htol[k]),
                    f"lossless needs H(w) = 0; ||H({wt[k]:.4g})|| = {hn[k]:.3g}",
                )
            )
            return _fails(
                prep,
                prop,
                checks,
                reasons + ["H(w) is not identically zero"],
                {"omega": float(wt[k] * scl.omega), "norm_H": float(hn[k] * scl.gain)},
            )
        if singular_A:
            return _inconclusive(
                prep,
                prop,
                checks,
                reasons
                + ["pole at the origin: the lossless lemma 2.6 needs det A != 0 (no sound LMI test here)"],
            )

    # --- build and solve the reduced LMI -----------------------------------------------
    use_p = singular_A
    mode = {"ssni": "strict", "lossless": "lossless"}.get(prop, "ni")

    def try_modal() -> tuple[Certificate | None, dict]:
        t_fast = time.perf_counter()
        Yf, Vd, finfo = modal_witness(A, B, C, tol, solver=solver, solver_options=solver_options)
        if Yf is not None:
            if n * (n + 1) // 2 > DENSE_DISTANCE_MAX:
                wcf = verify_modal_witness(A, B, C, Yf, finfo.pop("modal"), tol=tol)
            else:
                finfo.pop("modal", None)
                wcf = verify_y_witness(A, B, C, Yf, tol=tol, V=Vd, mode="ni")
            finfo["recheck_ok"] = wcf.ok
            if wcf.ok is True:
                finfo.update(
                    {
                        "residuals": wcf.residuals,
                        "recheck_margin": wcf.margin,
                        "margin": finfo.get("min_block_margin"),
                        "total_time": time.perf_counter() - t_start,
                        "fast_path_time": time.perf_counter() - t_fast,
                    }
                )
                why = (
                    "det A != 0: NI lemma of Xiong, Petersen, Lanzon 2010 (docs/theory.md §4.2); "
                    "witness assembled from the modal blocks (block-diagonal in modal "
                    "coordinates) and re-verified on the full realization"
                )
                return _finish(
                    prep,
                    prop,
                    checks + list(wcf.checks),
                    reasons + [why],
                    scl.witness("Y", Yf, Vd),
                    finfo,
                    A,
                    C,
                    tol,
                    Vd,
                    wcf,
                    "Y",
                    scl,
                ), finfo
        return None, finfo

    modal_ok = modal and not use_p and mode == "ni"
    modal_note = None
    if modal_ok and n >= MODAL_MIN_N:
        done, modal_note = try_modal()
        if done is not None:
            return done
    if n > FAST_SCAN_N or modal_note is not None:
        # without a modal witness, a refutation (direct evaluations of H; above FAST_SCAN_N
        # one eigendecomposition and a few of them) costs far less than the dense LMI
        viol = find_viol()
        if viol:
            return _fails(
                prep,
                prop,
                checks,
                reasons + [f"H({viol['omega']:.6g}) has eigenvalue {viol['lambda_min_H']:.3g} < 0"],
                _viol_witness(viol),
            )
    if n > DENSE_LMI_MAX_N:
        why = (
            f"order n = {n} exceeds DENSE_LMI_MAX_N = {DENSE_LMI_MAX_N}: the dense LMI would need "
            f"a {n} x {n} semidefinite block on {n * (n + 1) // 2} unknowns"
        )
        if modal_note is not None:
            why += (
                "; the modal fast path gave no witness ("
                + str(modal_note.get("aborted", "not verified"))
                + ")"
            )
        return _inconclusive(prep, prop, checks, reasons + [why + "; use method='spectral' or 'exact'"])
    t_face = time.perf_counter()
    if use_p:
        face = p_face(A, B, C, tol, r1_tol=ROOM * r1tol)
        reasons.append(
            "A is singular (pole at the origin): generalized lemma of Mabrok et al. "
            "2014 (docs/theory.md §4.3), P = T P_r T^T on the observable part of (A, CA)"
        )
    else:
        face = y_face(A, B, C, tol, mode=mode, hurwitz=bool(hurwitz), r1_tol=ROOM * r1tol)
        reasons.append(
            {
                "ni": "det A != 0: NI lemma of Xiong, Petersen, Lanzon 2010 (docs/theory.md §4.2)",
                "strict": "strict Y-LMI of docs/theory.md §4.5 (sufficient for SSNI)",
                "lossless": "lossless lemma (docs/theory.md §4.6)",
            }[mode]
        )
    face_time = time.perf_counter() - t_face
    red = {
        "free_coordinates": face.space.d,
        "equalities_kept": face.space.rank,
        "face_null_R1": int(face.U0.shape[1]),
        "dropped_constant_directions": face.dropped,
        "blocks": {b.name: b.r for b in face.blocks},
        "face_time": face_time,
        "equality_consistency": face.space.residual,
    }
    eq_tol = 1e3 * max(face.space.tol, _EPS) * max(1.0, float(np.linalg.norm(face.space.x0)))
    # the face is exact when the null eigenvalues of R1 vanish to rounding level
    null_eigs = face.r1_eigs[np.abs(face.r1_eigs) <= face.r1_tol]
    face_exact = bool(null_eigs.size == 0 or np.max(np.abs(null_eigs)) <= r1tol)
    red["face_exact"] = face_exact
    if face.space.residual > eq_tol:
        viol = find_viol()
        checks.append(
            Check(
                "face equalities consistent",
                False,
                face.space.residual,
                eq_tol,
                "the equalities the lemma forces have no solution",
            )
        )
        if viol:
            return _fails(
                prep,
                prop,
                checks,
                reasons
                + [
                    f"the reduced LMI is empty and H({viol['omega']:.6g}) has eigenvalue "
                    f"{viol['lambda_min_H']:.3g} < 0"
                ],
                _viol_witness(viol),
                {"reduction": red},
            )
        if use_p:
            fine = p_face(A, B, C, tol, r1_tol=ROOM * r1tol, rank_rtol=ROOM * _EPS)
        else:
            fine = y_face(
                A, B, C, tol, mode=mode, hurwitz=bool(hurwitz), r1_tol=ROOM * r1tol, rank_rtol=ROOM * _EPS
            )
        fine_tol = 1e3 * max(fine.space.tol, _EPS) * max(1.0, float(np.linalg.norm(fine.space.x0)))
        if fine.space.residual <= fine_tol:
            return _inconclusive(
                prep,
                prop,
                checks,
                reasons
                + [
                    "the face equalities are inconsistent only at the rank threshold "
                    f"{RANK_RTOL:g}: with near-dependent equalities kept they have a (large) solution, so "
                    "no conclusion is drawn"
                ],
                solver={"reduction": red},
            )
        reduced = prep.minimal.n < prep.original.n
        if reduced and _exact_verdict(prep, prop) != "fails":
            return _inconclusive(
                prep,
                prop,
                checks,
                reasons
                + [
                    "the reduced LMI is empty for the minimal realization computed in floating point "
                    "(states removed by minreal); not a refutation of the model by itself"
                ],
                solver={"reduction": red},
            )
        if mode == "strict" or not face_exact:
            return _inconclusive(
                prep,
                prop,
                checks,
                reasons
                + [
                    "the reduced LMI is empty, but the face uses eigenvalues of CB + B^T C^T that are "
                    "only zero to a tolerance (or the test is only sufficient)"
                ],
                solver={"reduction": red},
            )
        return _fails(
            prep,
            prop,
            checks,
            reasons
            + [
                "the linear equalities forced by the lemma (B + A Y C^T = 0 and the face of "
                "null(CB + B^T C^T)) are inconsistent: no witness exists"
            ],
            solver={"reduction": red},
        )

    main_name = "-Lambda" if use_p else ("Y" if mode == "lossless" else "Q")

    def recheck(fc: Face, z: np.ndarray) -> tuple[np.ndarray, WitnessCheck]:
        Xw = fc.lift(z)
        mb = fc.block(main_name)
        if use_p:
            return Xw, verify_p_witness(A, B, C, Xw, tol=tol, V=None if mb is None else mb.V, T=fc.T)
        return Xw, verify_y_witness(A, B, C, Xw, tol=tol, V=None if mb is None else mb.V, mode=mode)

    rounds: list[dict] = []
    prev = None
    while True:
        sol = _solve_margin(face, solver, solver_options, verbose)
        rounds.append(
            {
                k: sol.info.get(k)
                for k in (
                    "status",
                    "margin",
                    "solve_time",
                    "compile_time",
                    "iterations",
                    "wall_time",
                    "variables",
                )
            }
        )
        if prev is not None and (sol.z is None or sol.t is None or sol.t < prev[0].t - DUAL_REDUCE_T):
            # the reduced face lost the (near-)feasible points: keep the previous round
            sol, face, X, wc = prev
            red["dual_reduction_reverted"] = True
            break
        if sol.z is None:
            break
        X, wc = recheck(face, sol.z)
        prev = (sol, face, X, wc)
        if wc.ok is True or mode != "ni" or len(rounds) > MAX_REDUCTIONS:
            break
        if sol.t is None or abs(sol.t) > DUAL_REDUCE_T or sol.duals is None:
            break
        # facial reduction from the dual: sum <Z_i, S_i(z)> = t* ~ 0 on the whole family
        duals = [Z if b.name == main_name else None for Z, b in zip(sol.duals, face.blocks)]
        space2, blocks2, removed = reduce_by_dual(face.space, list(face.blocks), duals, 1e-6, RANK_RTOL)
        if removed == 0:
            break
        cleaned = []
        for bl in blocks2:
            sc = max(
                1.0,
                float(np.max(np.abs(bl.F))) if bl.F.size else 0.0,
                float(np.max(np.abs(bl.g))) if bl.g.size else 0.0,
            )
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
        viol = find_viol() if prop != "ssni" else None
        if viol:
            return _fails(
                prep,
                prop,
                checks,
                reasons
                + [
                    f"solver returned no point ({info['status']}); violating frequency "
                    f"w = {viol['omega']:.6g}: lambda_min(H) = {viol['lambda_min_H']:.3g}"
                ],
                _viol_witness(viol),
                info,
            )
        return _inconclusive(
            prep, prop, checks, reasons + [f"solver returned no point ({info['status']})"], solver=info
        )
    main_v = None
    fin = None  # (A, C, V) of the coordinates the witness was verified in, if not these

    def try_balanced(U_low: np.ndarray | None, exact_face: bool):
        """The LMI solved in balanced coordinates; ``(Y, check, V, fin, reason)`` or None."""
        Yb, Vb, binfo = balanced_witness(
            A, B, C, tol, mode=mode, U0=face.U0, solver=solver, solver_options=solver_options, U_low=U_low
        )
        info["balanced_attempt" if U_low is None else "balanced_low_attempt"] = binfo
        if Yb is None:
            return None
        bd = binfo.pop("balanced")
        wcb = verify_y_witness(A, B, C, Yb, tol=tol, V=Vb, mode=mode)
        binfo["recheck_ok"] = wcb.ok
        if wcb.ok is True:
            return (
                Yb,
                wcb,
                Vb,
                None,
                (
                    "witness computed in a balanced realization (square-root "
                    "balancing of the gramians) and mapped back, Y = T Y_b T^T"
                ),
            )
        # verified in the balanced coordinates instead: for the exact similarity transform by
        # T (the same transfer function), with the distance of the floating-point balanced
        # data from it bounded (perturb)
        wcs = verify_y_witness(
            bd["A"], bd["B"], bd["C"], bd["Y"], tol=tol, V=bd["V"], mode=mode, perturb=bd["eta"]
        )
        binfo.update({"eta": bd["eta"], "recheck_balanced_ok": wcs.ok})
        exact_ok = False
        if wcs.ok is None and exact_face:
            try:
                exact_ok = _exact_y_witness(A, B, C, bd["T"], bd["Y"], face.U0, U_low)
            except Exception:  # noqa: BLE001 - no exact verification: stays undecided
                exact_ok = False
            binfo["recheck_exact_ok"] = exact_ok
        if exact_ok:
            wcs = WitnessCheck(
                True,
                tuple(c for c in wcs.checks if c.passed is True)
                + (
                    Check(
                        "exact witness",
                        True,
                        None,
                        None,
                        "Y_b moved to an exact point of the face of (T^-1 A T, T^-1 B, C T) "
                        "(rational arithmetic): Y > 0 and -(A Y + Y A^T) >= 0 exactly "
                        "(pivoted LDL^T)",
                    ),
                ),
                wcs.margin,
                wcs.residuals,
            )
        if wcs.ok is not True:
            return None
        return (
            Yb,
            wcs,
            Vb,
            (bd["A"], bd["C"], bd["V"]),
            (
                "witness Y_b computed and re-verified in a balanced realization (T^-1 A T, T^-1 B, C T), "
                f"cond(T) = {binfo.get('cond_T', np.nan):.3g}, with the floating-point error of the "
                f"similarity bounded by {bd['eta']:.2g}; reported mapped back, Y = T Y_b T^T"
            ),
        )

    if wc.ok is not True and not use_p and mode in ("ni", "strict") and hurwitz is True:
        # a badly conditioned realization
        got = try_balanced(None, face_exact)
        if got is not None:
            X, wc, main_v, fin, why_b = got
            reasons.append(why_b)
    if wc.ok is not True and not use_p and mode == "ni" and main_v is None:
        low = _low_frequency_null(A, B, C)
        if low.shape[1]:
            # the face of lim H(w)/w = C A^-1 Q A^-T C^T (zero to rounding): a numerically
            # decided face, so the exact confirmation of the boundary gate applies
            fl = y_face(A, B, C, tol, mode=mode, hurwitz=bool(hurwitz), r1_tol=ROOM * r1tol, U_low=low)
            red["low_frequency_face"] = int(low.shape[1])
            if fl.space.residual <= eq_tol:
                sl = _solve_margin(fl, solver, solver_options, verbose)
                if sl.z is not None:
                    Xl, wcl = recheck(fl, sl.z)
                    red["low_frequency_recheck_ok"] = wcl.ok
                    if wcl.ok is True:
                        face, X, wc, sol = fl, Xl, wcl, sl
                        red["face_exact"] = False
            if wc.ok is not True and hurwitz is True:
                got = try_balanced(low, face_exact)
                if got is not None:
                    X, wc, main_v, fin, why_b = got
                    reasons.append(why_b + "; face of lim H(w)/w = C A^-2 B + (.)^T (zero to rounding)")
                    red["face_exact"] = False
    if wc.ok is not True and modal_ok and n < MODAL_MIN_N:
        # a badly conditioned realization: per-mode LMIs in modal coordinates, re-verified on
        # the full realization
        done, modal_note = try_modal()
        if done is not None:
            return done
        info["modal_attempt"] = modal_note
    checks.extend(wc.checks)
    info.update({"residuals": wc.residuals, "recheck_margin": wc.margin})
    info["total_time"] = time.perf_counter() - t_start
    name = "P" if use_p else "Y"
    main = face.block(main_name)
    if main_v is None and main is not None:
        main_v = main.V
    witness = scl.witness(name, X, main_v)

    if wc.ok is not True:
        t_star = sol.t if sol.t is not None else np.nan
        no_free = face.space.d == 0 and not red.get("dual_reductions") and face_exact
        sign_bad = any(c.passed is False for c in wc.checks if c.name in _SIGN_CHECKS)
        eqs_ok = all(c.passed is True for c in wc.checks if c.name not in _SIGN_CHECKS)
        if no_free and sign_bad and eqs_ok and mode != "strict":
            return _fails(
                prep,
                prop,
                checks,
                reasons
                + [
                    "the forced equalities determine the witness uniquely and it violates the LMI: "
                    "no witness exists"
                ],
                witness,
                info,
            )
        viol = find_viol() if mode != "strict" else None
        if viol:
            return _fails(
                prep,
                prop,
                checks,
                reasons
                + [
                    f"no LMI witness (margin t = {t_star:.3g}); H({viol['omega']:.6g}) has eigenvalue "
                    f"{viol['lambda_min_H']:.3g} < 0 (direct evaluation)"
                ],
                _viol_witness(viol),
                info,
            )
        why = "strict LMI" if mode == "strict" else "LMI"
        if mode == "strict":
            # SSNI implies SNI: a refuted SNI refutes SSNI
            sub = certify_lmi(system, "sni", **options)
            if sub.verdict == "fails":
                return _fails(
                    prep,
                    prop,
                    checks + list(sub.checks[len(prep.checks) :]),
                    reasons
                    + [
                        "strict LMI infeasible, and SNI (implied by SSNI) fails: "
                        + (sub.reasons[-1] if sub.reasons else "")
                    ],
                    dict(sub.witness),
                    info,
                )
        return _inconclusive(
            prep,
            prop,
            checks,
            reasons
            + [
                f"{why} witness not verified with room (solver margin t = {t_star:.3g}, "
                f"status {info.get('status')}); only a verified witness or violation decides"
            ],
            witness,
            info,
        )

    fa, fcm, fv = (A, C, main_v) if fin is None else fin
    return _finish(prep, prop, checks, reasons, witness, info, fa, fcm, tol, fv, wc, name, scl)


_SIGN_CHECKS = frozenset(
    {
        "Y > 0",
        "P >= 0",
        "V^T Q V > 0 (reduced face)",
        "Q > 0",
        "-V^T Lambda V > 0 (reduced face)",
        "A Y + Y A^T <= 0",
        "Lambda(P) <= 0",
    }
)


def _finish(
    prep, prop, checks, reasons, witness, info, A, C, tol, Vf, wc, name, scale: _Scaling
) -> Certificate:
    """Common end of a verified NI witness: SNI rank test, SSNI rank C, verdict."""
    reasons.append(
        f"witness {name} re-verified in float64 (reduced margin {wc.margin:.3g}, "
        f"delta {wc.residuals['delta']:.2g})"
    )
    if prop == "sni":
        ok, rc, rinfo = sni_rank_test(A, C, Vf, tol)
        checks.append(rc)
        if "omega" in rinfo:
            rinfo = dict(rinfo, omega=rinfo["omega"] * scale.omega)
        witness.update({f"rank_{k}": v for k, v in rinfo.items()})
        if ok is False and rinfo.get("candidates") is not None:
            # a singular value small to working precision is not an exact zero: only the exact
            # rational method (SISO) refutes SNI here
            ok = False if _exact_verdict(prep, prop) == "fails" else None
        if ok is not True:
            maker = _fails if ok is False else _inconclusive
            return maker(prep, prop, checks, reasons + ["NI holds, but " + rc.detail], witness, info)
        reasons.append(rc.detail)
    if prop == "ssni":
        sc = np.linalg.svd(C, compute_uv=False)
        okc = sc[-1] > ROOM * tol * max(1.0, sc[0])
        checks.append(
            Check("rank C = m", bool(okc), float(sc[-1]), ROOM * tol * max(1.0, sc[0]), "sigma_min(C)")
        )
        if not okc:
            return _inconclusive(prep, prop, checks, reasons, witness, info)
    if prep.marginal is not None:
        return _inconclusive(prep, prop, checks, reasons, witness, info)
    exact = _boundary_gate(prep, prop, info)
    if exact is not None:
        checks.append(exact)
        if exact.passed is not True:
            return _inconclusive(prep, prop, checks, reasons + [exact.detail], witness, info)
    return Certificate(
        prop,
        "holds",
        "lmi",
        witness=witness,
        checks=tuple(checks),
        reasons=tuple(reasons),
        solver=info,
        system=prep.info,
    )


def _exact_verdict(prep, prop: str) -> str | None:
    """Verdict of the exact rational method for a SISO model (None for MIMO or on error)."""
    if not prep.original.is_siso:
        return None
    try:
        from .exact import certify_exact

        return certify_exact(prep.original, prop, realization=prep.realization).verdict
    except Exception:  # noqa: BLE001 - no exact verdict
        return None


def _boundary_gate(prep, prop: str, info: dict) -> Check | None:
    """Last check of a verified witness whose validity rests on floating-point judgements.

    A witness on a face found numerically (dual facial reduction: ``H`` touches zero) or on
    eigenvalues of ``CB + B^T C^T`` that are zero only to rounding proves the property for
    the data as computed; a model within rounding of the boundary (a touch versus a dip far
    below rounding) is not decided by it. The same holds when the certified realization
    differs from the model by rounding (:func:`_exact_realization_check`). For SISO models the
    exact rational method (:func:`nisynth.certify.exact.certify_exact`) then decides; MIMO
    models have no exact counterpart here (a known limit: their touching faces are judged in
    floating point).
    """
    red = info.get("reduction", {}) if isinstance(info, dict) else {}
    numerical_face = bool(red.get("dual_reductions")) and not red.get("dual_reduction_reverted")
    inexact_face = red.get("face_exact") is False
    if not prep.original.is_siso:
        return None
    # poles on the imaginary axis: the lemma's equalities there (real, PSD residues) hold for
    # the witness only to a tolerance, so even an exact realization is not proved by it
    axis = prep.minimal.n > 0 and bool(np.any(_poles(prep.minimal.A).axis))
    rc = _exact_realization_check(prep)
    if rc is not None and rc.passed is True and not (numerical_face or inexact_face or axis):
        return rc
    try:
        from .exact import certify_exact

        ex = certify_exact(prep.original, prop, realization=prep.realization)
        verdict = ex.verdict
    except Exception:  # noqa: BLE001 - no exact confirmation: the verdict stays undecided
        verdict = None
    why = (
        "equalities at imaginary-axis poles met to a tolerance"
        if axis
        else "a face found numerically (H touches zero)"
        if numerical_face
        else "eigenvalues of CB + B^T C^T zero only to rounding"
        if inexact_face
        else "a realization that differs from the model by rounding"
    )
    if verdict == "holds":
        return Check(
            "exact confirmation",
            True,
            None,
            None,
            f"the witness rests on {why}; the exact rational method confirms the property "
            "for the model's coefficients",
        )
    return Check(
        "exact confirmation",
        None,
        None,
        None,
        f"the witness rests on {why}, and the exact rational method does not confirm the "
        f"property (verdict {verdict}): the model lies within rounding of the boundary",
    )


def _exact_realization_check(prep) -> Check | None:
    """SISO: the certified (minimal, floating-point) realization has exactly the model's
    transfer function (rational arithmetic, :func:`nisynth.lti.exact_siso`).

    A transfer function realized in floating point (``tf2ss`` divides by the leading
    coefficient and subtracts ``D den``) or reduced by ``minreal`` can differ from the model by
    rounding; a witness then proves the property of a neighbouring system only, which is not
    the model's when the model lies within rounding of the boundary. None for MIMO models.
    """
    if not prep.original.is_siso:
        return None
    try:
        from ..lti import exact_siso
        from ..poly import fmpq_poly_hi

        mod = exact_siso(prep.original)
        mn = prep.minimal
        rea = exact_siso(LTISystem(mn.A, mn.B, mn.C, mn.D))
    except Exception:  # noqa: BLE001 - no exact comparison possible: not claimed either way
        return Check(
            "realization exact",
            None,
            None,
            None,
            "the exact transfer function of the realization could not be compared with the model's",
        )

    same = fmpq_poly_hi(mod.num) * fmpq_poly_hi(rea.den) == fmpq_poly_hi(rea.num) * fmpq_poly_hi(mod.den)
    return Check(
        "realization exact",
        True if same else None,
        None,
        None,
        "the certified realization has exactly the model's transfer function (rational arithmetic)"
        if same
        else "the floating-point realization certified differs from the model's exact "
        "transfer function by rounding (realization of the coefficients or minimal "
        "realization): the witness proves the property for a system within rounding of "
        "the model, not for the model itself",
    )
