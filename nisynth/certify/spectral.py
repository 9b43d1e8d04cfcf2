"""Grid-free (spectral) NI / SNI / SSNI / lossless certification for MIMO systems.

Mathematics (docs/theory.md §5.1-§5.3, §5.6, §2.2-§2.4, §3.8-§3.9)
----------------------------------------------------------------------------------
``H(w) = j [G(jw) - G(jw)^*] = j Phi(jw)`` with ``Phi(s) = G(s) - G(-s)^T``. For a minimal
realization ``(A, B, C, D)`` with ``D = D^T``, ``Phi`` has the realization

    At = diag(A, -A^T),  Bt = [B; C^T],  Ct = [C, B^T]   (feedthrough D - D^T = 0).

``Phi(0) = -Ct At^{-1} Bt = -(G(0) - G(0)^T)`` vanishes when ``G(0)`` is symmetric, and then
the zero at the origin is deflated exactly: from
``(sI - At)^{-1} = -At^{-1} + s (sI - At)^{-1} At^{-1}``,

    Phi(s) / s = Ct (sI - At)^{-1} (At^{-1} Bt).

The invariant zeros of that system (Rosenbrock pencil ``[[At, Bz], [Cz, Dz]] - lambda
diag(I, 0)``, QZ with homogeneous eigenvalues) contain every ``jw``, ``w > 0``, at which
``det H(w)`` vanishes (the pencil is regular exactly when ``Phi`` has full normal rank).
Between consecutive such frequencies the inertia of ``H`` is constant (docs/theory.md §5.1), so
one sample per interval decides the sign: NI <=> ``H >= 0`` at one sample of every
interval; SNI <=> ``A`` Hurwitz, full normal rank and ``H > 0`` at every sample and every
candidate (a genuine imaginary-axis zero is a point where ``H`` is singular).

Imaginary-axis poles (definition of docs/theory.md §2.3, Mabrok et al. 2014) are split off by an
ordered real Schur form and a Sylvester equation, ``G = G_ns + G_axis + G_0``. Each pole
``jw0`` (``w0 > 0``) must be semisimple with Hermitian PSD residue
``K0 = j C P B`` (``P`` the spectral projector); the origin must be at most a double pole
with ``R0 = lim s^2 G(s)`` symmetric PSD. Under these conditions the axis poles contribute
nothing to ``H`` and the origin contributes ``(R1 + R1^T)/w`` (``R1 = C_0 B_0``), so

    H(w) = H_ns(w) + 2 R1s / w,        R1s = (R1 + R1^T) / 2,

whose determinant vanishes exactly where ``Xi(s) = s Phi_ns(s) + 2 R1s`` (realization
``(At, Bt, Ct At, Ct Bt + 2 R1s)``) has a zero ``s = jw``.

A normal-rank deficient ``Phi`` (catalogue E13, E18) makes the pencil singular. When the
kernel of ``H`` is a constant subspace ``N`` (verified exactly on the state space:
``Phi(s) N == 0`` iff the realization ``(At, Bt N, Ct)`` has no controllable and observable
part), ``H = T H_r T^T`` with ``T`` an orthonormal basis of ``N``'s complement, and the test
runs on the compressed ``H_r``; otherwise NI is left to ``method='lmi'``.

SSNI adds ``CB + B^T C^T > 0`` and ``C A^{-2} B + (C A^{-2} B)^T > 0`` (docs/theory.md §2.4);
lossless NI means all poles on the axis and ``H == 0``.

Numerical rules
---------------
* Working realization: the minimal one in balanced coordinates (diagonal and scalar similarities
  by powers of two, exact in floating point). When the poles spread over many decades the
  minimal realization is computed block by block (poles grouped by modulus) so that slow modes
  are not taken for unreachable ones. SISO data (rational coefficients, or a float realization
  of order up to ``MAX_EXACT_SS_ORDER`` taken at its exact binary64 value) get a real modal
  realization built from the poles and residues of their exact transfer function in ball
  arithmetic (accurate whatever the spread of the poles; the exactly cancelled factor is
  judged as the hidden modes);
  their positive roots of ``Im(N(jw) D(-jw))`` are exact crossing candidates, and ``G(jw)`` is
  re-evaluated in ball arithmetic.
* Poles are classified relative to their own modulus, with a first-order error estimate
  ``1e3 eps kappa ||A||`` (``kappa`` the eigenvalue condition number): on the axis when
  ``|Re z| <= AXIS_EXACT_RTOL |z|``, undecided ("inconclusive") when
  ``|Re z| <= max(rtol |z|, err)``, else in one half plane. Exact rational SISO data decide the
  pole location exactly (``gcd(D(s), D(-s))``, Routh over Q) and the frequency condition from
  the sign structure of ``q`` (square-free factors, root isolation); float-derived rational
  data are cross-checked against that exact analysis of their binary64 values, and a
  disagreement is "inconclusive"; where the floating-point frequency test is only within
  tolerance, the exact binary64 values decide (frequency condition and SSNI limits). A nonzero
  ``D - D^T`` within tolerance is "inconclusive".
* A cluster of poles near ``+-j w0`` whose side of the axis is undecided still "fails" when NI is
  violated whichever side it is on (:func:`_near_axis_refutation`): mean real part clearly
  positive, residue sum clearly not Hermitian PSD, or a clearly nonzero coefficient of
  ``(s - j w0)^-2`` (a multiple pole).
* Internal stability of the realization given: its eigenvalues (balanced, each relative to its
  modulus) and, for state-space data up to ``MAX_EXACT_SS_ORDER``, the exact roots of the
  characteristic polynomial of the binary64 ``A``. A root in ``Re s > 0`` that floating point
  cannot see leaves "holds" undecided; a hidden mode is never judged with the reduction's
  tolerance ``rtol ||A||`` alone (meaningless for a companion form).
* Residues at a pole frequency ``w0`` are computed from the whole eigenspace: the real Schur
  block ``A1`` of ``+-j w0`` must satisfy ``A1^2 + w0^2 I = 0`` (semisimple), and then
  ``K0 = C1 (A1 + j w0 I) B1 / (2 w0)``.
* Candidates: ``|Im z|`` for every finite zero with ``|Re z| <= AXIS_RHO |z|`` (generous: an
  extra candidate only adds samples), plus the axis-pole frequencies. Candidates closer than
  ``CLUSTER_RTOL`` are one interval end point; the cluster members and the points between
  them are evaluated as well.
* ``lambda_min(H(w))`` is compared with ``zero_rtol * s(w)``,
  ``s(w) = ||G(jw) - D|| + ||C|| ||B|| / (w + ||A||)`` (the size of the data ``H`` is formed
  from by cancellation, and of its rounding error at high frequency).
* Ends of the frequency axis: the expansions ``H(w) = L/w^(k0+1) + ...`` (``w -> inf``) and
  ``H(w) = w L' + ...`` (``w -> 0``) with explicit tail bounds give frequencies beyond which
  ``H > 0`` is proved without evaluation; spurious huge "finite" zeros (the perturbed
  infinite structure of the pencil) then do no harm.
* ``"holds"``: a decisive sample in every interval, re-evaluated with
  :func:`nisynth.lti.freqresp` on the realization given (balanced; its rounding error
  ``100 n eps cond(jwI - A) ||C|| ||(jwI - A)^{-1} B||`` enlarges the scale); a value within
  tolerance of zero at a candidate (a touch, or a dip of the size of the rounding) leaves NI
  "inconclusive" unless exact rational data decide it (catalogue E10). ``"fails"``: a
  re-evaluated negative eigenvalue (refined by bounded scalar minimisation), a violated
  pole/residue condition, or (exact rational data) a touch of zero (SNI). Anything else is
  ``"inconclusive"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize_scalar

from ..errors import ArgumentError
from ..lti import LTISystem, as_system, freqresp, minreal
from ..lti import readonly as _ro
from ..poly import even_odd_fmpq, reflect, routh_hurwitz, to_fmpq, trailing_zeros
from ..results import to_jsonable
from .certificate import Certificate, Check
from .common import DEFAULT_RTOL, check_options, prepare, rel_tol

__all__ = [
    "Crossings",
    "certify_spectral",
    "imaginary_axis_crossings",
    "phi_realization",
    "DEFAULT_ZERO_RTOL",
]

_EPS = float(np.finfo(float).eps)

#: ``lambda_min(H(w))`` counts as zero when ``|lambda_min| <= zero_rtol * ||G(jw) - D||``
DEFAULT_ZERO_RTOL = 1e-9
#: a singularity of ``H`` is unambiguous below this relative size (SNI "fails" at a touch)
UNAMBIGUOUS_RTOL = 1e-12
#: an SSNI limit this small (relative) is zero to rounding: "fails"; up to ``zero_rtol`` it is undecided
ROUNDING_RTOL = 1e3 * float(np.finfo(float).eps)
#: zeros with ``|Re z| <= AXIS_RHO |z|`` become candidate frequencies (generous on purpose)
AXIS_RHO = 1e-2
#: a nonzero pole ``z`` with ``|Re z| <= AXIS_EXACT_RTOL |z|`` cannot be told from the axis in float
AXIS_EXACT_RTOL = 1e3 * float(np.finfo(float).eps)
#: an exact root of the characteristic polynomial of float state-space data in ``Re s > 0`` with
#: ``Re z > EXACT_AXIS_BAND |z|`` leaves "holds" undecided even where the float eigenvalue is taken as
#: on the axis (the rounding of a realization with an axis pole moves it by a few ``eps`` only)
EXACT_AXIS_BAND = 64 * float(np.finfo(float).eps)
#: candidate frequencies closer than this (relative) are one cluster
CLUSTER_RTOL = 1e-6
#: ``|alpha| <= FINITE_BOUND * ||M|| * |beta|`` separates finite from infinite pencil eigenvalues
FINITE_BOUND = 1e8


# ---------------------------------------------------------------------------- results


@dataclass(frozen=True)
class Crossings:
    """Every frequency ``w > 0`` where ``det H(w)`` can vanish, with interval samples.

    Attributes
    ----------
    candidates : numpy.ndarray
        Sorted candidate frequencies: ``|Im z|`` of near-axis pencil zeros plus
        imaginary-axis pole frequencies (interval end points).
    pole_frequencies : numpy.ndarray
        ``w0 > 0`` with a pole at ``j w0`` (never sampled).
    samples : numpy.ndarray
        Sample frequencies strictly inside the intervals between candidates.
    lambda_min : numpy.ndarray
        ``lambda_min(H)`` at ``samples`` (of the compressed ``H_r`` if ``normal_rank < m``).
    scale : numpy.ndarray
        ``||G(jw) - D||_2`` (plus ``2||R1s||/w``) at ``samples``: the size of the data ``H``
        is formed from by cancellation, used to scale tolerances.
    interval : numpy.ndarray
        Index of the interval each sample lies in (interval ``k`` is
        ``(edges[k], edges[k+1])``).
    edges : numpy.ndarray
        ``0``, the candidate clusters, ``inf``.
    candidate_lambda_min, candidate_scale : numpy.ndarray
        The same at every candidate (``nan`` at pole frequencies).
    positive_below, positive_above : float
        ``H > 0`` is proved for ``w < positive_below`` and ``w > positive_above`` from the
        low/high-frequency expansions with a tail bound (``0`` / ``inf`` when unavailable).
    cluster_points, cluster_lambda_min, cluster_scale : numpy.ndarray
        Candidates closer than ``CLUSTER_RTOL`` are merged into one interval end point; the
        members of such a cluster and the points between them are evaluated too, so that a
        dip of ``H`` between two nearly coincident crossings is not missed.
    zeros : numpy.ndarray
        Finite invariant zeros of the pencil used.
    pencil : str
        ``"phi/s"`` (origin deflated), ``"phi"``, ``"s*phi+2R"`` (free body), ``"none"``.
    normal_rank : int
        Normal rank of ``Phi`` (``m`` when full).
    m : int
        Number of inputs (= outputs).
    kernel : numpy.ndarray
        Real orthonormal basis of the constant kernel of ``H`` (``m x (m - r)``).
    kernel_constant : bool or None
        ``True`` when the kernel was verified constant, ``False`` when it is not, ``None``
        when the rank is full.
    zero_rtol : float
        Relative tolerance used.
    notes : tuple of str
    """

    candidates: np.ndarray
    pole_frequencies: np.ndarray
    samples: np.ndarray
    lambda_min: np.ndarray
    scale: np.ndarray
    interval: np.ndarray
    edges: np.ndarray
    candidate_lambda_min: np.ndarray
    candidate_scale: np.ndarray
    zeros: np.ndarray
    pencil: str
    normal_rank: int
    m: int
    kernel: np.ndarray
    kernel_constant: bool | None
    zero_rtol: float
    positive_below: float = 0.0
    positive_above: float = math.inf
    cluster_points: np.ndarray = field(default_factory=lambda: _ro(np.zeros(0)))
    cluster_lambda_min: np.ndarray = field(default_factory=lambda: _ro(np.zeros(0)))
    cluster_scale: np.ndarray = field(default_factory=lambda: _ro(np.zeros(0)))
    notes: tuple[str, ...] = ()

    def asymptotic(self) -> np.ndarray:
        """Intervals inside ``(0, positive_below)`` or ``(positive_above, inf)``, where ``H > 0`` is
        proved by the low/high-frequency expansion with a tail bound (no sample needed)."""
        lo, hi = self.edges[:-1], self.edges[1:]
        return _ro((hi <= self.positive_below) | (lo >= self.positive_above), bool)

    @property
    def relative_lambda_min(self) -> np.ndarray:
        """``lambda_min(H) / scale`` at the samples."""
        return _ro(self.lambda_min / np.maximum(self.scale, 1e-300))

    def interval_margins(self) -> np.ndarray:
        """Per interval, the best (largest) ``lambda_min / scale`` among its samples; one
        decisive sample per interval suffices because the inertia is constant there."""
        k = len(self.edges) - 1
        out = np.full(k, -np.inf)
        rel = np.where(self.proved(self.samples), np.inf, self.relative_lambda_min)
        for i, r in zip(self.interval, rel):
            out[i] = max(out[i], r)
        out[self.asymptotic()] = np.inf
        return _ro(out)

    def proved(self, w: np.ndarray) -> np.ndarray:
        """Frequencies at which ``H > 0`` is proved by an expansion with a tail bound (one such
        point decides its whole interval, the inertia being constant there)."""
        w = np.asarray(w, float)
        return (w < self.positive_below) | (w > self.positive_above)

    def to_dict(self) -> dict:
        return to_jsonable(
            {
                k: getattr(self, k)
                for k in (
                    "candidates",
                    "pole_frequencies",
                    "samples",
                    "lambda_min",
                    "scale",
                    "interval",
                    "edges",
                    "candidate_lambda_min",
                    "candidate_scale",
                    "zeros",
                    "pencil",
                    "normal_rank",
                    "m",
                    "kernel",
                    "kernel_constant",
                    "zero_rtol",
                    "positive_below",
                    "positive_above",
                    "cluster_points",
                    "cluster_lambda_min",
                    "cluster_scale",
                    "notes",
                )
            }
        )

    def explain(self) -> str:
        lines = [
            f"imaginary-axis crossings ({self.pencil} pencil, normal rank {self.normal_rank}/{self.m})",
            f"  candidates: {np.array2string(self.candidates, precision=6)}",
            f"  pole frequencies: {np.array2string(self.pole_frequencies, precision=6)}",
        ]
        margins = self.interval_margins()
        for k in range(len(self.edges) - 1):
            lines.append(
                f"  interval ({self.edges[k]:.6g}, {self.edges[k + 1]:.6g}): "
                f"best lambda_min/scale = {margins[k]:.3g}"
            )
        if self.positive_below > 0 or math.isfinite(self.positive_above):
            lines.append(
                f"  H > 0 proved by expansion for w < {self.positive_below:.3g} and "
                f"w > {self.positive_above:.3g}"
            )
        lines.extend(f"  note: {n}" for n in self.notes)
        return "\n".join(lines)


# ----------------------------------------------------------------- realizations
def phi_realization(
    system: Any, *, deflate: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """State-space data ``(At, Bz, Ct, Dz)`` of ``Phi(s) = G(s) - G(-s)^T`` or of ``Phi(s)/s``.

    ``At = diag(A, -A^T)``, ``Ct = [C, B^T]``, ``Dz = D - D^T``; ``Bz = [B; C^T]``, or with
    ``deflate=True`` ``Bz = At^{-1} [B; C^T]`` so that ``Phi(s)/s = Ct (sI - At)^{-1} Bz``
    (valid when ``det A != 0``, ``D = D^T`` and ``G(0) = G(0)^T``, which make ``Phi(0) = 0``).
    """
    sys = as_system(system, square=True)
    A, B, C, D = sys.A, sys.B, sys.C, sys.D
    At = sla.block_diag(A, -A.T)
    Bt = np.vstack([B, C.T])
    Ct = np.hstack([C, B.T])
    Dz = D - D.T
    if deflate:
        if sys.n and np.linalg.cond(A) > 1 / (1e3 * _EPS):
            raise ArgumentError(
                f"deflate=True needs an invertible A (no pole at s = 0); cond(A) = {np.linalg.cond(A):.3g}"
            )
        if np.max(np.abs(Dz), initial=0.0) > 0:
            raise ArgumentError("deflate=True needs D = D^T (Phi(0) = 0)")
        Bz = np.vstack([np.linalg.solve(A, B), -np.linalg.solve(A.T, C.T)]) if sys.n else Bt
        return At, Bz, Ct, Dz
    return At, Bt, Ct, Dz


def _finite_zeros(Az: np.ndarray, Bz: np.ndarray, Cz: np.ndarray, Dz: np.ndarray) -> np.ndarray:
    """Finite invariant zeros from the Rosenbrock pencil (infinite ones discarded using the
    homogeneous pair ``(alpha, beta)``: finite iff ``|alpha| <= FINITE_BOUND ||M|| |beta|``)."""
    nz, m = Bz.shape
    if nz == 0:
        return np.zeros(0, complex)
    M = np.block([[Az, Bz], [Cz, Dz]])
    N = sla.block_diag(np.eye(nz), np.zeros((m, m)))
    ab = sla.eig(M, N, left=False, right=False, homogeneous_eigvals=True)
    alpha, beta = ab[0], ab[1]
    bound = FINITE_BOUND * max(1.0, float(np.linalg.norm(M, "fro")))
    fin = np.abs(alpha) <= bound * np.abs(beta)
    return alpha[fin] / beta[fin]


# ------------------------------------------------------------ conditioning and poles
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


def _balanced_system(sys: LTISystem) -> LTISystem:
    """:func:`_balanced` applied to a system (the feedthrough is unchanged)."""
    A, B, C = _balanced(np.array(sys.A, float), np.array(sys.B, float), np.array(sys.C, float))
    return LTISystem(A, B, C, np.array(sys.D, float))


@dataclass
class _PoleMap:
    """Where every eigenvalue of ``A`` lies: origin, imaginary axis, near it (undecided), right
    half plane; the rest is in the open left half plane. ``exact`` when decided from exact
    rational data rather than from the floating-point eigenvalues."""

    ev: np.ndarray
    origin: np.ndarray
    axis: np.ndarray
    near: np.ndarray
    rhp: np.ndarray
    exact: bool = False
    note: str = ""

    @property
    def lhp(self) -> np.ndarray:
        return ~(self.origin | self.axis | self.near | self.rhp)

    def select(self, mask: np.ndarray):
        """``select(re, im)`` for an ordered Schur form: true for the eigenvalues in ``mask``
        (matched to the nearest eigenvalue of the map)."""
        ev = self.ev

        def sel(re: float, im: float) -> bool:
            return bool(mask[int(np.argmin(np.abs(ev - complex(re, im))))])

        return sel


#: SISO float realizations up to this order are also analysed at their exact binary64 value
MAX_EXACT_SS_ORDER = 32
#: working precision (bits) of the ball arithmetic used on exact rational SISO data
_EXACT_PREC = 212


@dataclass
class _ExactSISO:
    """Exact rational SISO data ``N/D`` (coprime): exact pole location, a modal float
    realization built from poles and residues computed in ball arithmetic, and a
    high-precision evaluator of ``G(jw)``.

    ``poles = (k0, axis, rhp, degree)``: multiplicity of the pole at the origin, the axis poles
    ``(w0, multiplicity)`` with ``w0 > 0``, whether a pole lies in ``Re s > 0``, and the
    McMillan degree (:func:`_locate_roots`). ``hidden`` is the sign class of the worst root
    of the factor cancelled between the given numerator and denominator (``1`` right half
    plane, ``0`` on the axis, ``-1`` stable, ``None`` when nothing cancels).
    """

    num: Any
    den: Any
    poles: tuple[int, list[tuple[float, int]], bool, int]
    exact_source: bool = True
    hidden: float | None = None
    hidden_known: bool = False
    charpoly: Any = None
    realization: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None

    def q(self) -> Any:
        """``q`` with ``H(w) = 2 w q(w^2) / |D(jw)|^2`` (``N(s) D(-s) = sum_k c_k s^k``,
        ``q(x) = -sum_i c_{2i+1} (-x)^i``), a ``flint.fmpq_poly``."""
        return -even_odd_fmpq(self.num * reflect(self.den))[1]

    def frequency_facts(self) -> dict:
        """Exact sign structure of ``H`` on ``w > 0``: ``q`` identically zero, sign of its leading
        coefficient, its positive roots (as ``w``) and those of odd multiplicity (where ``H``
        changes sign), ``q(0) > 0`` and ``deg q = deg D - 1`` (the SSNI limits)."""
        from flint import ctx

        q = self.q()
        out = {
            "q_zero": q.is_zero(),
            "lc_pos": False,
            "roots": [],
            "odd_roots": [],
            "q0_pos": False,
            "deg_ok": False,
        }
        if q.is_zero():
            return out
        out["lc_pos"] = bool(q[q.degree()] > 0)
        out["q0_pos"] = bool(q[0] > 0)
        out["deg_ok"] = q.degree() == self.den.degree() - 1
        old = ctx.prec
        ctx.prec = _EXACT_PREC
        try:
            for f, mult in q.factor_squarefree()[1]:
                for r, _ in f.complex_roots():
                    if r.imag.is_zero() and r.real > 0:
                        w = math.sqrt(float(r.real.mid()))
                        out["roots"].append(w)
                        if int(mult) % 2:
                            out["odd_roots"].append(w)
        finally:
            ctx.prec = old
        return out

    def crossings(self) -> np.ndarray:
        """Every ``w > 0`` where ``H(w) = -2 Im G(jw)`` can change sign, exactly: ``H = 2 w q(w^2)
        / |D(jw)|^2`` with ``q(x) = -sum_i c_{2i+1} (-x)^i`` from ``N(s) D(-s) = sum_k c_k s^k``;
        the positive roots of ``q`` are isolated in ball arithmetic (all of them)."""
        from flint import ctx

        q = self.q()
        if q.is_zero():
            return np.zeros(0)
        q = q.right_shift(trailing_zeros(q))
        if q.degree() == 0:
            return np.zeros(0)
        old = ctx.prec
        ctx.prec = _EXACT_PREC
        try:
            out = [
                math.sqrt(float(r.real.mid()))
                for f, _ in q.factor_squarefree()[1]
                for r, _ in f.complex_roots()
                if r.imag.is_zero() and r.real > 0
            ]
        finally:
            ctx.prec = old
        return np.array(sorted(out), float)

    def G(self, w: np.ndarray) -> np.ndarray:
        """``G(j w_k)`` as an array of shape ``(K, 1, 1)`` (ball arithmetic, rounded once)."""
        from flint import acb, acb_poly, ctx

        old = ctx.prec
        ctx.prec = _EXACT_PREC
        try:
            pn, pd = acb_poly(self.num), acb_poly(self.den)
            out = np.empty((len(w), 1, 1), complex)
            for k, wk in enumerate(np.asarray(w, float)):
                z = acb(0, float(wk))
                v = pn(z) / pd(z)
                out[k, 0, 0] = complex(float(v.real.mid()), float(v.imag.mid()))
            return out
        finally:
            ctx.prec = old


def _exact_siso(sys: LTISystem) -> _ExactSISO | None:
    """:class:`_ExactSISO` for SISO data: rational coefficients (exact rationals, or binary64
    floats taken at their exact value), or a small float realization taken at its exact value
    (``exact_source`` false); ``None`` otherwise."""
    if sys.m != 1 or sys.p != 1 or (sys.rational is None and sys.n > MAX_EXACT_SS_ORDER):
        return None
    try:
        from flint import ctx, fmpq, fmpq_mat, fmpq_poly

        from .exact import exact_transfer_function

        num, den, _ = exact_transfer_function(sys)
        n = fmpq_poly([fmpq(c.numerator, c.denominator) for c in reversed(num)])
        d = fmpq_poly([fmpq(c.numerator, c.denominator) for c in reversed(den)])
        old = ctx.prec
        ctx.prec = _EXACT_PREC
        try:
            k0, axis, rhp, dp = _locate_roots(d)
            ex = _ExactSISO(
                n, d, (k0, axis, rhp, d.degree()), sys.rational is not None and sys.rational_source == "exact"
            )
            ex.realization = _modal_realization(n, d, k0, dp, sum(mu for _, mu in axis))
            if sys.rational is None:
                # hidden modes of the realization: det(sI - A) / den, exactly
                entries = [to_fmpq(float(v)) for v in sys.A.ravel()]
                ch = fmpq_mat(sys.n, sys.n, entries).charpoly()
                ex.charpoly = ch
                g = ch / ch.leading_coefficient() // (d / d.leading_coefficient())
            else:
                on, og = (
                    fmpq_poly([fmpq(c.numerator, c.denominator) for c in reversed(x)]) for x in sys.rational
                )
                g = og.gcd(on) if not on.is_zero() else og
            ex.hidden_known = True
            if g.degree() > 0:
                hk0, hax, hrhp, _ = _locate_roots(g)
                ex.hidden = 1.0 if hrhp else (0.0 if (hk0 or hax) else -1.0)
        finally:
            ctx.prec = old
        return ex
    except Exception:  # noqa: BLE001 - an exact decision is an extra; the float analysis stands
        return None


def _exact_eig_location(
    A: np.ndarray, charpoly: Any = None
) -> tuple[int, list[tuple[float, int]], bool, Any] | None:
    """:func:`_locate_roots` of the characteristic polynomial of ``A`` taken at its exact binary64
    value (``None`` when python-flint is unavailable or the order exceeds ``MAX_EXACT_SS_ORDER``)."""
    n = A.shape[0]
    if n > MAX_EXACT_SS_ORDER:
        return None
    try:
        from flint import ctx, fmpq_mat

        if charpoly is None:
            entries = [to_fmpq(float(v)) for v in np.asarray(A, float).ravel()]
            charpoly = fmpq_mat(n, n, entries).charpoly()
        old = ctx.prec
        ctx.prec = _EXACT_PREC
        try:
            return _locate_roots(charpoly)
        finally:
            ctx.prec = old
    except Exception:  # noqa: BLE001 - an exact decision is an extra; the float analysis stands
        return None


def _exact_rhp_root(dp: Any) -> complex | None:
    """A root of ``dp`` (``flint.fmpq_poly``) certainly in ``Re s > 0`` and farther than
    ``EXACT_AXIS_BAND |z|`` from the imaginary axis (the rightmost such root), else ``None``. Roots
    closer to the axis are what float data with poles on the axis look like after rounding (a
    rounded similarity), so they are left to the floating-point classification."""
    try:
        from flint import ctx

        old = ctx.prec
        ctx.prec = _EXACT_PREC
        try:
            best = None
            for r, _ in dp.complex_roots() if dp.degree() > 0 else []:
                if not r.real > 0:
                    continue
                z = complex(float(r.real.mid()), float(r.imag.mid()))
                if z.real > EXACT_AXIS_BAND * abs(z) and (best is None or z.real > best.real):
                    best = z
            return best
        finally:
            ctx.prec = old
    except Exception:  # noqa: BLE001 - the float analysis stands then
        return None


def _locate_roots(d: Any) -> tuple[int, list[tuple[float, int]], bool, Any]:
    """Exact location of the roots of ``d`` (a ``flint.fmpq_poly``): multiplicity ``k0`` of the
    root 0, the roots ``+-j w0`` as ``(w0, multiplicity)``, whether a root has ``Re s > 0``, and
    ``dp = d / s^k0``. ``S = gcd(dp(s), dp(-s))`` holds every root whose mirror is a root (the
    axis roots among them; ``S(s) = beta(-s^2)``) and ``dp / S`` has none on the axis (Routh)."""

    k0 = trailing_zeros(d)
    dp = d.right_shift(k0)
    sym = dp.gcd(reflect(dp))
    rhp = not routh_hurwitz(list(reversed((dp // sym).coeffs())))
    axis: list[tuple[float, int]] = []
    if sym.degree() > 0:
        beta = even_odd_fmpq(sym)[0]
        for r, mult in beta.complex_roots():
            if r.imag.is_zero() and r.real > 0:
                axis.append((math.sqrt(float(r.real.mid())), int(mult)))
            else:
                rhp = True  # a mirrored pair off the axis: one of the two is in Re s > 0
    return k0, sorted(axis), rhp, dp


def _modal_realization(
    n: Any, d: Any, k0: int, dp: Any, n_axis: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """Real modal realization of ``n/d`` from its poles and residues (ball arithmetic).

    Every pole is accurate to the last bit, whatever the spread of the poles (a companion
    form of such a denominator loses the small poles to rounding). Needs ``dp`` square-free;
    an axis pole (its ball straddles ``Re s = 0``; exactly ``n_axis`` of them) gets ``Re = 0``
    exactly; the origin gets a Jordan chain carrying the principal part at ``s = 0``.
    """
    from flint import acb_poly, fmpq

    if dp.degree() > 0 and dp.gcd(dp.derivative()).degree() > 0:
        return None
    N, Dd = acb_poly(n), acb_poly(d.derivative())
    blocks: list[np.ndarray] = []
    bs: list[np.ndarray] = []
    cs: list[np.ndarray] = []
    straddle = 0
    for r, _mult in dp.complex_roots() if dp.degree() > 0 else []:
        res = N(r) / Dd(r)
        u, v = float(res.real.mid()), float(res.imag.mid())
        if r.imag.is_zero():
            p = float(r.real.mid())
            t = math.sqrt(abs(u)) or 1.0
            blocks.append(np.array([[p]]))
            bs.append(np.array([[t]]))
            cs.append(np.array([[u / t]]))
            continue
        if not r.imag > 0:
            continue
        a, b = float(r.real.mid()), float(r.imag.mid())
        if not (r.real > 0 or r.real < 0):
            straddle += 2
            a = 0.0
        t = math.sqrt(2 * (abs(u) + abs(v))) or 1.0
        blocks.append(np.array([[a, b], [-b, a]]))
        bs.append(np.array([[t], [0.0]]))
        cs.append(np.array([[2 * u / t, 2 * v / t]]))
    if straddle != 2 * n_axis:
        return None
    if k0:
        # principal part at 0: n/dp = sum_i t_i s^i, coefficients t_0 .. t_{k0-1}
        tser: list[Any] = []
        for i in range(k0):
            acc = n[i] - sum((dp[i - j] * tser[j] for j in range(i) if i - j <= dp.degree()), fmpq(0))
            tser.append(acc / dp[0])
        Aj = np.diag(np.ones(k0 - 1), 1) if k0 > 1 else np.zeros((1, 1))
        Bj = np.zeros((k0, 1))
        Bj[-1, 0] = 1.0
        # sum_j c_j / s^j with c_j = t_{k0-j}; C = [c_k0, ..., c_1]
        Cj = np.array([[float(tser[k0 - (k0 - k + 1)]) for k in range(1, k0 + 1)]])
        blocks.append(Aj)
        bs.append(Bj)
        cs.append(Cj)
    Dm = np.array([[float(n[d.degree()] / d[d.degree()]) if n.degree() == d.degree() else 0.0]])
    if not blocks:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), Dm
    return sla.block_diag(*blocks), np.vstack(bs), np.hstack(cs), Dm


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
                blk, rest = _block_split(
                    Ar, Br, Cr, _PoleMap(evr, pick, pick, pick & False, pick & False).select(pick)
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


def _working(
    original: LTISystem, minimal: LTISystem, minreal_tol: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, _ExactSISO | None, np.ndarray | None]:
    """The realization every step works on, balanced (:func:`_balanced`): the modal one of
    rational SISO data when it can be built, else the block-wise minimal realization
    (:func:`_block_minimal`) when it keeps more states than ``minimal``, else ``minimal``.
    The last entry is the hidden modes found along the way when they replace those of
    ``minimal`` (``None`` otherwise)."""
    ex = _exact_siso(original)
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


def _pole_map(A: np.ndarray, rtol: float, exact: tuple | None = None) -> _PoleMap:
    """Classify the eigenvalues of ``A`` relative to their own modulus.

    Each eigenvalue ``z`` has the first-order error estimate ``err = 1e3 eps kappa ||A||``
    (``kappa`` its condition number from the left and right eigenvectors). The origin holds
    ``|z| <= min(err, rtol ||A||)``; a nonzero ``z`` is on the axis when
    ``|Re z| <= AXIS_EXACT_RTOL |z|`` (floating point cannot tell it from the axis), near the
    axis (undecided) when ``|Re z| <= max(rtol |z|, err)``. With ``exact`` (from
    :func:`_exact_siso`) the counts are exact and the float eigenvalues closest to the exact
    locations are assigned to them.
    """
    n = A.shape[0]
    if n:
        ev, vl, vr = sla.eig(A, left=True, right=True)
        dots = np.abs(np.sum(vl.conj() * vr, axis=0))
        kappa = np.where(dots > 0, 1.0 / np.maximum(dots, 1e-300), np.inf)
    else:
        ev, kappa = np.zeros(0, complex), np.zeros(0)
    an = float(np.linalg.norm(A, 2)) if n else 0.0
    err = np.minimum(1e3 * _EPS * kappa * an, an)
    mod = np.abs(ev)
    origin = mod <= np.minimum(np.maximum(err, 1e3 * _EPS * an), rtol * an)
    rel = np.where(mod > 0, ev.real / np.maximum(mod, 1e-300), 0.0)
    axis = ~origin & (np.abs(rel) <= AXIS_EXACT_RTOL)
    near = ~origin & ~axis & ((np.abs(rel) <= rtol) | (np.abs(ev.real) <= err))
    rhp = ~origin & ~axis & ~near & (rel > 0)
    pm = _PoleMap(ev, origin, axis, near, rhp)
    if exact is None:
        return pm
    k0, ax, has_rhp, degree = exact
    if degree != n:
        return pm
    want = k0 + 2 * sum(mu for _, mu in ax)
    origin = np.zeros(n, bool)
    axis = np.zeros(n, bool)
    if k0:
        origin[np.argsort(mod)[:k0]] = True
    for w0, mu in ax:
        for sgn in (1, -1):
            d = np.abs(ev - sgn * 1j * w0)
            d[origin | axis] = np.inf
            axis[np.argsort(d)[:mu]] = True
    if int(origin.sum() + axis.sum()) != want or want > n:
        return pm
    rhp = np.zeros(n, bool)
    if has_rhp:
        rest = ~(origin | axis)
        rhp[np.flatnonzero(rest)[np.argmax(ev[rest].real)]] = True
    return _PoleMap(
        ev,
        origin,
        axis,
        np.zeros(n, bool),
        rhp,
        True,
        "pole locations decided exactly from the rational coefficients",
    )


# ------------------------------------------------------------ axis-pole analysis
def _block_split(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, select, with_x: bool = False
) -> tuple[tuple, tuple] | tuple[tuple, tuple, float]:
    """``G - D = G1 + G2`` with ``A1`` carrying the eigenvalues picked by ``select(re, im)``
    (ordered real Schur form, then the Sylvester equation ``T11 X - X T22 = -T12``); with
    ``with_x`` also ``||X||_2`` (the spectral projector onto the picked part has norm
    ``sqrt(1 + ||X||^2)``)."""
    T, Z, k = sla.schur(A, output="real", sort=select)
    n = A.shape[0]
    X = np.zeros((k, n - k))
    if 0 < k < n:
        X = sla.solve_sylvester(T[:k, :k], -T[k:, k:], -T[:k, k:])
    S = np.eye(n)
    S[:k, k:] = X
    Sinv = np.eye(n)
    Sinv[:k, k:] = -X
    Bn = Sinv @ (Z.T @ B)
    Cn = (C @ Z) @ S
    out = (T[:k, :k], Bn[:k], Cn[:, :k]), (T[k:, k:], Bn[k:], Cn[:, k:])
    if with_x:
        return out + (float(np.linalg.norm(X, 2)) if X.size else 0.0,)
    return out


def _near_axis_refutation(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, pm: _PoleMap, rtol: float
) -> tuple[Check, dict] | None:
    """A violation of NI by a cluster of poles near ``+-j w0`` that holds *whichever side* of the
    axis the poles are on (``None`` when there is none; then the location stays undecided).

    The cluster (every eigenvalue within ``1e-6 w0`` of ``+-j w0``) is split off as one real
    block ``(A1, B1, C1)`` with spectral projector norm ``p``. Its exact eigenvalues lie within
    ``rho`` of ``+-j w0`` (``rho`` from the computed spread and the perturbation bound
    ``(1e3 eps p ||A||)^(1/k) w0^(1 - 1/k)`` of a cluster of ``k`` eigenvalues). Refuted are:

    * mean real part ``trace(A1) / 2k`` clearly positive (the sum of a cluster's eigenvalues is
      well conditioned): an eigenvalue lies in ``Re s > 0``;
    * ``K = C1 (A1 + j w0 I) B1 / (2 w0)`` clearly not Hermitian PSD: for poles on the axis it is
      the sum of the residues (up to ``rho / w0``), which NI requires PSD; for poles within
      ``rho`` left of it, ``H`` near the resonance is dominated by ``2 a K_i / (a^2 + x^2)`` and
      a negative or skew part larger than ``rho ||G_rest(j w0)||`` makes it negative;
    * ``C1 (A1^2 + w0^2 I)(A1 + j w0 I) B1 / (2 w0)`` (``2 j w0`` times the coefficient of
      ``(s - j w0)^-2``) clearly larger than the ``2.2 k w0 rho ||K||`` that semisimple poles
      with PSD residues within ``rho`` of ``j w0`` allow: a multiple pole on the axis, or poles
      off it with residues too large and of both signs.
    """
    ev = pm.ev
    an = float(np.linalg.norm(A, 2)) if A.size else 0.0
    done: list[float] = []
    for z in ev[pm.near]:
        w = abs(float(z.imag))
        if w <= 0 or any(abs(w - d) <= 1e-6 * w for d in done):
            continue
        done.append(w)
        pick = (np.abs(ev.real) <= 1e-6 * w) & (np.abs(np.abs(ev.imag) - w) <= 1e-6 * w)
        k = int(np.sum(pick & (ev.imag > 0)))
        if k == 0 or int(np.sum(pick & (ev.imag < 0))) != k:
            continue
        w0 = float(np.mean(np.abs(ev[pick].imag)))
        try:
            (A1, B1, C1), (A2, B2, C2), xn = _block_split(
                A, B, C, _PoleMap(ev, pick, pick, pick & False, pick & False).select(pick), with_x=True
            )
            if A1.shape[0] != 2 * k:
                continue
            p = math.sqrt(1.0 + xn * xn)
            I1 = np.eye(2 * k)
            spread = float(np.max(np.abs(np.abs(ev[pick] - 1j * w0 * np.sign(ev[pick].imag)))))
            rho = max(4 * spread, w0 * (1e3 * _EPS * p * max(an, w0) / w0) ** (1.0 / k))
            if not rho <= 1e-3 * w0:
                continue
            mu = float(np.trace(A1)) / (2 * k)
            e_mu = 1e3 * _EPS * p * max(an, w0)
            Pm = A1 + 1j * w0 * I1
            K = (C1 @ Pm @ B1) / (2 * w0)
            rsc = float(np.linalg.norm(C1, 2) * np.linalg.norm(Pm, 2) * np.linalg.norm(B1, 2)) / (2 * w0)
            grest = 0.0
            if A2.size:
                grest = float(np.linalg.norm(C2 @ np.linalg.solve(1j * w0 * np.eye(A2.shape[0]) - A2, B2), 2))
            kn = float(np.linalg.norm(K, 2))
            tolk = 10 * max(rtol, 1e3 * _EPS) * p * rsc + 4 * k * (rho / w0) * kn + 8 * rho * grest
            skew = float(np.linalg.norm(K - K.conj().T, 2))
            lam = float(np.linalg.eigvalsh((K + K.conj().T) / 2)[0])
            a1 = float(np.linalg.norm(A1, 2))
            Dn = C1 @ (A1 @ A1 + w0 * w0 * I1) @ Pm @ B1 / (2 * w0)
            dn = float(np.linalg.norm(Dn, 2))
            told = 10 * 1e3 * _EPS * p * float(
                np.linalg.norm(C1, 2) * np.linalg.norm(B1, 2)
            ) * a1**3 / w0 + 2.2 * k * w0 * rho * (kn + tolk)
        except (np.linalg.LinAlgError, ValueError):
            continue
        where = (
            f"the {2 * k} pole(s) within {rho / w0:.2g} w0 of +-j{w0:.6g} (on, left or right of the "
            "imaginary axis: floating point cannot tell)"
        )
        if mu > 10 * e_mu:
            c = Check(
                "poles off or on the imaginary axis",
                False,
                mu,
                e_mu,
                f"{where} have mean real part trace(A1)/{2 * k} = {mu:.3g} > 0 (error {e_mu:.2g}): "
                "one of them is in the open right half plane",
            )
            return c, {"pole": complex(mu, w0)}
        if skew > 1e3 * tolk or lam < -1e3 * tolk:
            c = Check(
                f"residue near j{w0:.6g} Hermitian PSD",
                False,
                {"skew": skew, "lambda_min": lam},
                tolk,
                f"{where}: K = C1 (A1 + j w0 I) B1 / (2 w0) has ||K - K^*|| = {skew:.3g}, lambda_min = "
                f"{lam:.3g} (allowed {tolk:.2g}): on the axis the residue is not Hermitian PSD; "
                "off it, H(w) < 0 near the resonance or a pole is in Re s > 0",
            )
            return c, {"pole": complex(0.0, w0), "residue": _ro(K, complex)}
        if dn > 1e3 * told:
            c = Check(
                f"pole j{w0:.6g} semisimple",
                False,
                dn,
                told,
                f"{where}: ||C1 (A1^2 + w0^2 I)(A1 + j w0 I) B1|| / (2 w0) = {dn:.3g} > {told:.2g}: a "
                "multiple pole on the axis is not NI, and poles this close to it with such residues "
                "make H(w) indefinite near the resonance (or one of them is in Re s > 0)",
            )
            return c, {"pole": complex(0.0, w0)}
    return None


@dataclass
class _Axis:
    """Axis-pole data of a minimal realization."""

    ns: tuple  # (A, B, C) of the part without imaginary-axis poles
    pole_freqs: np.ndarray
    R1s: np.ndarray
    checks: list = field(default_factory=list)
    status: str = "ok"  # "ok" | "fails" | "marginal"
    reasons: list = field(default_factory=list)
    witness: dict = field(default_factory=dict)
    has_origin: bool = False
    exact_axis: bool = True


def _axis_analysis(A: np.ndarray, B: np.ndarray, C: np.ndarray, pm: _PoleMap, rtol: float) -> _Axis:
    """Split off the imaginary-axis poles and check definition 1.3 conditions 3-4.

    The poles are those of ``pm`` (origin and axis). Each axis frequency ``w0`` is treated as
    one cluster (all its eigenvalues, ``+-j w0``, split off together by an ordered real Schur
    form): on that block ``A1`` semisimplicity means ``A1^2 + w0^2 I = 0``, and then the spectral
    projector onto ``j w0`` is ``(A1 + j w0 I) / (2 j w0)``, so the residue is
    ``K0 = C1 (A1 + j w0 I) B1 / (2 w0)`` computed from the whole eigenspace at once.
    """
    n, m = B.shape
    if np.any(pm.near):
        ref = _near_axis_refutation(A, B, C, pm, rtol)
        if ref is not None:
            ax = _Axis((A, B, C), np.zeros(0), np.zeros((m, m)), status="fails", exact_axis=False)
            ax.checks.append(ref[0])
            ax.reasons.append(ref[0].detail)
            ax.witness.update(ref[1])
            return ax
        z = complex(pm.ev[pm.near][np.argmax(pm.ev[pm.near].real)])
        ax = _Axis((A, B, C), np.zeros(0), np.zeros((m, m)), status="marginal", exact_axis=False)
        c = Check(
            "poles off or on the imaginary axis",
            None,
            z,
            rtol,
            f"pole {z:.6g} has |Re z|/|z| = {abs(z.real) / abs(z):.2g}, "
            + (f"<= {rtol:.2g}" if abs(z.real) <= rtol * abs(z) else "within its rounding-error estimate")
            + ": floating point cannot decide whether it is on the axis, just left of it or just right of it",
        )
        ax.checks.append(c)
        ax.reasons.append(c.detail)
        ax.witness["pole"] = z
        return ax
    on = pm.origin | pm.axis
    if not np.any(on):
        return _Axis((A, B, C), np.zeros(0), np.zeros((m, m)))
    exact_axis = True
    try:
        (Aax, Bax, Cax), ns = _block_split(A, B, C, pm.select(on))
        if Aax.shape[0] != int(np.sum(on)):
            raise np.linalg.LinAlgError("Schur reordering changed the axis count")
        evax = np.linalg.eigvals(Aax) if Aax.size else np.zeros(0, complex)
        n0 = int(np.sum(pm.origin))
        org = np.zeros(evax.size, bool)
        org[np.argsort(np.abs(evax))[:n0]] = True
        (A0, B0, C0), (Aw, Bw, Cw) = _block_split(
            Aax, Bax, Cax, _PoleMap(evax, org, ~org, org & False, org & False).select(org)
        )
        if A0.shape[0] != n0:
            raise np.linalg.LinAlgError("Schur reordering changed the origin count")
    except (np.linalg.LinAlgError, ValueError) as exc:
        ax = _Axis((A, B, C), np.zeros(0), np.zeros((m, m)), status="marginal")
        ax.reasons.append(f"could not separate the imaginary-axis poles ({exc})")
        return ax
    ax = _Axis(ns, np.zeros(0), np.zeros((m, m)), exact_axis=exact_axis)
    # --- poles j w0, w0 > 0: semisimple with Hermitian PSD residue (definition 1.2/1.3, item 3)
    evw = np.linalg.eigvals(Aw) if Aw.size else np.zeros(0, complex)
    upper = np.sort(np.abs(evw.imag[evw.imag > 0]))
    clusters: list[list[float]] = []
    for w in upper:
        if clusters and w - clusters[-1][-1] <= CLUSTER_RTOL * w:
            clusters[-1].append(float(w))
        else:
            clusters.append([float(w)])
    freqs = []
    rest = (Aw, Bw, Cw)
    for cl in clusters:
        w0 = float(np.mean(cl))
        k = len(cl)
        freqs.append(w0)
        Ar, Br, Cr = rest
        evr = np.linalg.eigvals(Ar)
        pick = np.abs(np.abs(evr.imag) - w0) <= 2 * CLUSTER_RTOL * w0
        try:
            (A1, B1, C1), rest = _block_split(
                Ar, Br, Cr, _PoleMap(evr, pick, pick, pick & False, pick & False).select(pick)
            )
            if A1.shape[0] != 2 * k:
                raise np.linalg.LinAlgError("Schur reordering changed the cluster size")
        except (np.linalg.LinAlgError, ValueError) as exc:
            _worsen(ax, "marginal", f"could not separate the poles at +-j{w0:.6g} ({exc})")
            continue
        a1 = float(np.linalg.norm(A1, 2))
        defect = float(np.linalg.norm(A1 @ A1 + w0 * w0 * np.eye(2 * k), 2)) / max(a1 * a1, 1e-300)
        if defect > 1e-6:
            clear = defect >= 1e-3
            c = Check(
                f"pole j{w0:.6g} semisimple",
                False if clear else None,
                defect,
                1e-6,
                f"the {2 * k} pole(s) at +-j{w0:.6g} are not semisimple: "
                f"||A1^2 + w0^2 I|| / ||A1||^2 = {defect:.3g}; a multiple pole on the imaginary axis "
                "is not NI",
            )
            ax.checks.append(c)
            _worsen(ax, "fails" if clear else "marginal", c.detail)
            ax.witness.setdefault("pole", complex(1j * w0))
            continue
        split = _cluster_split_check(A1, B1, C1, w0, k, rtol) if k > 1 else None
        if split is not None:
            ax.checks.append(split)
            _worsen(ax, "marginal", split.detail)
            ax.witness.setdefault("pole", complex(1j * w0))
            continue
        Pm = A1 + 1j * w0 * np.eye(2 * k)
        K0 = (C1 @ Pm @ B1) / (2 * w0)
        rsc = float(np.linalg.norm(C1, 2) * np.linalg.norm(Pm, 2) * np.linalg.norm(B1, 2)) / (2 * w0)
        tol = max(rtol, 1e3 * _EPS) * max(rsc, 1e-300) * 10
        skew = float(np.linalg.norm(K0 - K0.conj().T, 2))
        lam = float(np.linalg.eigvalsh((K0 + K0.conj().T) / 2)[0])
        herm_ok = True if skew <= tol else (False if skew > 1e3 * tol else None)
        psd_ok = True if lam >= -tol else (False if lam < -1e3 * tol else None)
        ok = herm_ok if herm_ok is not True else psd_ok
        c = Check(
            f"residue at j{w0:.6g} Hermitian PSD",
            ok,
            {"skew": skew, "lambda_min": lam},
            tol,
            f"K0 = lim (s - j w0) j G(s) at w0 = {w0:.6g}: ||K0 - K0^*|| = {skew:.3g}, "
            f"lambda_min(K0) = {lam:.3g} (definition 1.3, item 3)",
        )
        ax.checks.append(c)
        if ok is not True:
            _worsen(ax, "fails" if ok is False else "marginal", c.detail)
            ax.witness.setdefault("pole", complex(1j * w0))
            ax.witness.setdefault("residue", _ro(K0, complex))
    ax.pole_freqs = np.array(sorted(freqs))
    # --- origin: at most a double pole, lim s^2 G symmetric PSD (definition 1.3, item 4)
    n0 = A0.shape[0]
    if n0:
        ax.has_origin = True
        R1 = C0 @ B0
        R0 = C0 @ A0 @ B0
        # every tolerance relative to the size of the term it judges (no absolute floor: the
        # origin block is tiny in the units of the rest of the system)
        a0 = max(float(np.linalg.norm(A0, 2)), rtol * float(np.linalg.norm(A, 2)), 1e-300)
        base = max(rtol, 1e3 * _EPS) * 10 * max(float(np.linalg.norm(C0, 2) * np.linalg.norm(B0, 2)), 1e-300)
        tol0 = base * a0
        Mk = A0 @ A0 / a0
        worst = 0.0
        for _ in range(2, n0 + 1):
            worst = max(worst, float(np.linalg.norm(C0 @ Mk @ B0, 2)) / a0)
            Mk = Mk @ A0 / a0
        ok3 = True if worst <= base else (False if worst > 1e3 * base else None)
        c = Check(
            "pole at 0 at most double",
            ok3,
            worst,
            base,
            "lim_{s->0} s^k G(s) = 0 for k >= 3 (definition 1.3, item 4); largest "
            f"||C0 A0^k B0||, k >= 2, is {worst:.3g}",
        )
        ax.checks.append(c)
        if ok3 is not True:
            _worsen(ax, "fails" if ok3 is False else "marginal", c.detail)
        asym = float(np.linalg.norm(R0 - R0.T, 2))
        lam0 = float(np.linalg.eigvalsh((R0 + R0.T) / 2)[0])
        ok_s = True if asym <= tol0 else (False if asym > 1e3 * tol0 else None)
        ok_p = True if lam0 >= -tol0 else (False if lam0 < -1e3 * tol0 else None)
        ok4 = ok_s if ok_s is not True else ok_p
        c = Check(
            "lim s^2 G(s) symmetric PSD",
            ok4,
            {"asym": asym, "lambda_min": lam0},
            tol0,
            f"R0 = lim s^2 G(s): ||R0 - R0^T|| = {asym:.3g}, lambda_min = {lam0:.3g} "
            "(definition 1.3, item 4)",
        )
        ax.checks.append(c)
        if ok4 is not True:
            _worsen(ax, "fails" if ok4 is False else "marginal", c.detail)
            ax.witness.setdefault("lim_s2G", _ro(R0))
        R1s = (R1 + R1.T) / 2
        ax.R1s = np.zeros_like(R1s) if np.linalg.norm(R1s, 2) <= base else R1s
    return ax


def _cluster_split_check(
    A1: np.ndarray, B1: np.ndarray, C1: np.ndarray, w0: float, k: int, rtol: float
) -> Check | None:
    """Undecided check when a cluster of ``k > 1`` pole pairs at ``+-j w0`` may be distinct poles
    whose residues cancel.

    The cluster ``A1`` passed the semisimplicity test ``A1^2 + w0^2 I ~ 0`` to a tolerance. Its
    computed frequencies differ, and they may be one repeated semisimple pole (its residue is
    the cluster's sum ``K0``) or distinct poles closer than the tolerance (each has its own
    residue ``K_i = j C1 x_i y_i^H B1``, ``y_i^H x_i = 1``, and every one must be Hermitian PSD).
    When the individual residues are large and indefinite while their sum is small (a near
    double pole of ``k / ((s^2 + w1^2)(s^2 + w2^2))``: two huge residues of opposite sign),
    the two readings give opposite verdicts and floating point cannot choose: the check is
    undecided. ``None`` when the cluster is a repeat to working precision or no residue
    cancels.
    """
    ev, X = np.linalg.eig(A1)
    up = np.nonzero(ev.imag > 0)[0]
    spread = float(np.ptp(ev.imag[up])) if up.size else 0.0
    if up.size < 2 or spread <= 1e3 * _EPS * max(w0, 1e-300):
        return None
    try:
        Yl = np.linalg.inv(X)
    except np.linalg.LinAlgError:
        return None
    Ks = [1j * np.outer(C1 @ X[:, i], Yl[i, :] @ B1) for i in up]
    K0 = np.sum(Ks, axis=0)
    size = max(float(np.linalg.norm(K, 2)) for K in Ks)
    worst = min(float(np.linalg.eigvalsh((K + K.conj().T) / 2)[0]) for K in Ks)
    total = float(np.linalg.norm(K0, 2))
    if not (worst < -0.1 * size and size > 10 * max(total, max(rtol, 1e3 * _EPS) * size)):
        return None
    return Check(
        f"poles at +-j{w0:.6g} repeated or distinct",
        None,
        {"spread": spread, "residue_size": size, "lambda_min": worst, "cluster_residue": total},
        CLUSTER_RTOL,
        f"the {2 * k} poles at +-j{w0:.6g} agree to {spread / w0:.2g} relative: one repeated pole "
        f"(residue of size {total:.3g}) or distinct poles whose residues of size {size:.3g} are "
        f"indefinite (lambda_min {worst:.3g}); floating point cannot tell which",
    )


def _worsen(ax: _Axis, status: str, reason: str) -> None:
    order = {"ok": 0, "marginal": 1, "fails": 2}
    if order[status] > order[ax.status]:
        ax.status = status
    ax.reasons.append(reason)


# ------------------------------------------------------------- frequency analysis
@dataclass
class _Freq:
    """Evaluator of ``H`` and the crossing structure (internal)."""

    sys_ns: LTISystem
    Dsym: np.ndarray
    R1s: np.ndarray
    T: np.ndarray | None
    crossings: Crossings | None = None
    zeros: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    rank_clear: bool = True
    err_scale: float = 0.0
    a_norm: float = 0.0

    def H(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``H(w)`` (compressed by ``T`` when the normal rank is deficient) and its scale."""
        w = np.asarray(w, float)
        G = freqresp(self.sys_ns, w)
        H = 1j * (G - np.conj(np.swapaxes(G, 1, 2)))
        r1 = float(np.linalg.norm(self.R1s, 2)) if self.R1s.size else 0.0
        if r1:
            H = H + 2 * self.R1s[None] / w[:, None, None]
        H = (H + np.conj(np.swapaxes(H, 1, 2))) / 2
        scale = (
            np.linalg.norm(G - self.Dsym[None], 2, axis=(1, 2))
            + 2 * r1 / w
            + self.err_scale / (w + self.a_norm)
        )
        if self.T is not None:
            H = np.swapaxes(self.T, 0, 1)[None] @ H @ self.T[None]
        return H, np.maximum(scale, 1e-300)

    def lam(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        H, sc = self.H(w)
        if H.shape[1] == 0:
            return np.zeros(len(w)), sc, np.zeros((len(w), 0, 0))
        ev, evec = np.linalg.eigh(H)
        return ev[:, 0], sc, evec[:, :, 0]


def _zero_function(A, B, C, D, R1s, dtol, pole_tol, ev) -> tuple[str, tuple | None, list[str]]:
    """Choose the rational matrix whose imaginary-axis zeros are those of ``det H``."""
    n = A.shape[0]
    notes: list[str] = []
    Dsk = D - D.T
    dsk = float(np.max(np.abs(Dsk), initial=0.0))
    r1 = float(np.linalg.norm(R1s, 2)) if R1s.size else 0.0
    if n == 0:
        return "none", None, ["no dynamics off the imaginary axis: H(w) = j(D - D^T) + 2 R1s / w"]
    At = sla.block_diag(A, -A.T)
    Bt = np.vstack([B, C.T])
    Ct = np.hstack([C, B.T])
    if r1 > 0:
        if dsk > dtol:
            return "unsupported", None, ["pole at the origin together with D != D^T"]
        return "s*phi+2R", (At, Bt, Ct @ At, Ct @ Bt + 2 * R1s), notes
    phi0 = np.linalg.solve(A, B) if np.min(np.abs(ev)) > pole_tol else None
    if dsk <= dtol and phi0 is not None:
        P0 = C @ phi0
        if float(np.linalg.norm(P0 - P0.T, 2)) <= dtol * max(1.0, float(np.linalg.norm(P0, 2))):
            Bz = np.vstack([phi0, -np.linalg.solve(A.T, C.T)])
            return "phi/s", (At, Bz, Ct, np.zeros_like(D)), notes
        notes.append("G(0) is not symmetric: Phi(0) != 0, origin not deflated")
    return "phi", (At, Bt, Ct, Dsk), notes


def _freq_scale(ev: np.ndarray) -> float:
    ev = np.abs(ev)
    ev = ev[ev > 0]
    return float(np.sqrt(ev.min() * ev.max())) if ev.size else 1.0


def _analyse_frequency(
    A, B, C, D, R1s, pole_freqs, zero_rtol, rtol, pole_tol, exact_cand: np.ndarray | None = None
) -> _Freq:
    m = B.shape[1]
    Dsym = (D + D.T) / 2
    sys_ns = LTISystem(A, B, C, D)
    fr = _Freq(sys_ns, Dsym, R1s, None)
    if A.size:
        fr.err_scale = float(np.linalg.norm(C, 2) * np.linalg.norm(B, 2))
        fr.a_norm = float(np.linalg.norm(A, 2))
    notes: list[str] = []
    dtol = rtol * max(1.0, float(np.linalg.norm(D, 2)) if D.size else 1.0)
    evA = np.linalg.eigvals(A) if A.size else np.zeros(0, complex)
    kind, real, zn = _zero_function(A, B, C, D, R1s, dtol, pole_tol, evA)
    notes += zn
    fc = _freq_scale(evA)
    # --- normal rank from two generic frequencies; constant kernel compression
    # generic frequencies spread over the data's own range (one per pole modulus, off resonance):
    # a direction of H that is tiny at one frequency is seen where its mode dominates
    pm_ = np.unique(np.round(np.abs(evA[np.abs(evA) > 0]), 12)) if A.size else np.zeros(0)
    wr = np.concatenate(
        [fc * np.array([math.exp(0.2718281828), math.exp(-0.5772156649)]), pm_ * math.exp(0.1234567)]
    )
    Hr, scr = fr.H(wr)
    svals = [np.linalg.svd(Hr[i] / scr[i], compute_uv=False) for i in range(len(wr))]
    ranks = [int(np.sum(s > zero_rtol)) for s in svals]
    ambiguous = [int(np.sum((s > UNAMBIGUOUS_RTOL) & (s <= zero_rtol))) for s in svals]
    r = max(ranks)
    fr.rank_clear = not any(ambiguous)
    kernel = np.zeros((m, 0))
    kconst: bool | None = None
    if r < m:
        stack = np.vstack([np.vstack([(Hr[i] / scr[i]).real, (Hr[i] / scr[i]).imag]) for i in range(len(wr))])
        _, s, Vh = np.linalg.svd(stack)
        rk = int(np.sum(s > zero_rtol))
        kernel = Vh[rk:].T
        kconst = False
        if kernel.shape[1] == m - r:
            kconst = _kernel_is_constant(kind, real, D, R1s, kernel, rtol)
        if kconst:
            comp = Vh[:rk].T
            fr.T = comp
            if real is not None and kind != "none":
                Az, Bz, Cz, Dz = real
                real = (Az, Bz @ comp, comp.T @ Cz, comp.T @ Dz @ comp)
            notes.append(
                f"Phi has normal rank {r} < {m}; H = T H_r T^T with a constant kernel "
                f"of dimension {m - r} (verified on the state space)"
            )
    if min(ranks) == m and any(ambiguous):
        notes.append("H nearly singular at a generic frequency")
    # --- zeros and candidates
    zeros = np.zeros(0, complex)
    if real is not None and (r == m or kconst) and r > 0:
        Az, Bz, Cz, Dz = real
        zeros = _finite_zeros(Az, Bz, Cz, Dz)
    mods = np.abs(evA[np.abs(evA) > 0])
    wfloor = 1e-8 * (float(mods.min()) if mods.size else 1.0)
    near = np.abs(zeros.real) <= AXIS_RHO * np.abs(zeros)
    cand = np.abs(zeros[near].imag)
    # zeros far beyond the poles come from a nearly infinite part of the pencil and are computed
    # with a large relative error: H is sampled around them as well (extra evidence, no edges)
    far = (np.abs(zeros) > 1e2 * (float(mods.max()) if mods.size else 1.0)) & ~near
    far_w = np.concatenate(
        [np.abs(zeros[far]), np.abs(zeros[far].imag), 2 * np.abs(zeros[far]), 10 * np.abs(zeros[far])]
    )
    far_w = far_w[far_w > wfloor]
    cand = cand[cand > wfloor]
    if exact_cand is not None:
        cand = np.concatenate([cand, np.asarray(exact_cand, float)])
    pf = np.asarray(pole_freqs, float)
    allc = np.sort(np.concatenate([cand, pf]))
    clusters: list[list[float]] = []
    for w in allc:
        if clusters and w - clusters[-1][-1] <= CLUSTER_RTOL * w:
            clusters[-1].append(float(w))
        else:
            clusters.append([float(w)])
    edges = [0.0] + [float(np.exp(np.mean(np.log(c)))) for c in clusters] + [math.inf]
    lo = [0.0] + [c[0] for c in clusters]
    hi = [c[-1] for c in clusters] + [math.inf]
    # --- samples per interval (primary, then extra ones where undecided)
    primary: list[tuple[int, float]] = []
    extra: list[tuple[int, float]] = []
    K = len(edges) - 1
    for k in range(K):
        a, b = lo[k], hi[k]
        if a == 0.0 and b == math.inf:
            primary += [(k, fc * f) for f in (1e-2, 1e-1, 1.0, 10.0, 100.0)]
        elif a == 0.0:
            primary += [(k, b / 10), (k, b / 100)]
            extra += [(k, b / 2), (k, b / 1e3)]
        elif b == math.inf:
            primary += [(k, 10 * a), (k, 100 * a)]
            extra += [(k, 2 * a), (k, 1e3 * a)]
        else:
            primary.append((k, math.sqrt(a * b)))
            extra += [(k, (a + b) / 2), (k, a**0.75 * b**0.25), (k, a**0.25 * b**0.75)]
    # the ends of the data's own frequency range (poles, zeros, candidates) are sampled too
    span = np.concatenate([mods, allc])
    ends = [span.min() / 10, span.min() / 1e3, span.max() * 10, span.max() * 1e3] if span.size else []
    for w in list(ends) + list(far_w):
        if np.isfinite(w) and w > 0 and not np.any(np.abs(allc - w) <= CLUSTER_RTOL * w):
            primary.append((int(np.searchsorted(edges, w)) - 1, float(w)))
    # resonance samples |Im lambda(A)| as extra evidence (any interval may contain them)
    for w in np.unique(np.abs(evA.imag)):
        if w > wfloor and not np.any(np.abs(allc - w) <= CLUSTER_RTOL * w):
            primary.append((int(np.searchsorted(edges, w)) - 1, float(w)))
    cpts = []
    for c in clusters:
        u = np.unique(c)
        if u.size > 1:
            cpts += list(u) + list(np.sqrt(u[1:] * u[:-1]))
    cpts_a = np.array([w for w in cpts if not np.any(np.abs(pf - w) <= CLUSTER_RTOL * w)], float)
    cw = np.array(edges[1:-1], float)
    is_pole = (
        np.array([np.any(np.abs(pf - w) <= CLUSTER_RTOL * w) for w in cw], bool)
        if cw.size
        else np.zeros(0, bool)
    )
    sw = np.array([w for _, w in primary])
    ev_w = np.concatenate([sw, cw[~is_pole], cpts_a])
    lam, sc, _ = fr.lam(ev_w)
    ncp = cpts_a.size
    cl_lam, cl_sc = lam[ev_w.size - ncp :], sc[ev_w.size - ncp :]
    lam, sc = lam[: ev_w.size - ncp], sc[: ev_w.size - ncp]
    s_lam, s_sc = lam[: sw.size], sc[: sw.size]
    c_lam = np.full(cw.size, np.nan)
    c_sc = np.full(cw.size, np.nan)
    c_lam[~is_pole], c_sc[~is_pole] = lam[sw.size :], sc[sw.size :]
    s_int = [k for k, _ in primary]
    rel = s_lam / s_sc
    undecided = {k for k in range(K) if not np.any((rel > zero_rtol) & (np.array(s_int) == k))}
    ex = [(k, w) for k, w in extra if k in undecided]
    if ex:
        ew = np.array([w for _, w in ex])
        el, es, _ = fr.lam(ew)
        sw = np.concatenate([sw, ew])
        s_lam = np.concatenate([s_lam, el])
        s_sc = np.concatenate([s_sc, es])
        s_int += [k for k, _ in ex]
    order = np.argsort(sw)
    fr.zeros = zeros
    w_lo, w_hi = (0.0, math.inf)
    if r > 0 and (r == m or kconst):
        w_lo, w_hi = _asymptotic_bounds(A, B, C, R1s, fr.T, kind, zero_rtol)
    fr.crossings = Crossings(
        candidates=_ro(cw),
        pole_frequencies=_ro(pf),
        samples=_ro(sw[order]),
        lambda_min=_ro(s_lam[order]),
        scale=_ro(s_sc[order]),
        interval=_ro(np.array(s_int)[order], int),
        edges=_ro(edges),
        candidate_lambda_min=_ro(c_lam),
        candidate_scale=_ro(c_sc),
        zeros=_ro(zeros, complex),
        pencil=kind if (r == m or kconst) else "singular",
        normal_rank=r,
        m=m,
        kernel=_ro(kernel),
        kernel_constant=kconst,
        zero_rtol=float(zero_rtol),
        positive_below=float(w_lo),
        positive_above=float(w_hi),
        cluster_points=_ro(cpts_a),
        cluster_lambda_min=_ro(cl_lam),
        cluster_scale=_ro(cl_sc),
        notes=tuple(notes),
    )
    return fr


def _asymptotic_bounds(A, B, C, R1s, T, kind, zero_rtol) -> tuple[float, float]:
    """Frequencies below/above which ``H(w) > 0`` follows from the expansions of docs/theory.md §2.4.

    High frequency: ``H(w) = sum_k j (jw)^{-(k+1)} (M_k + (-1)^k M_k^T) + 2 R1s / w`` with
    ``M_k = C A^k B``. If the leading coefficient ``L`` (``k0 = 0``: ``M_0 + M_0^T + 2 R1s``; or
    ``k0 = 2`` when the ``k = 0, 1`` terms vanish to rounding: ``-(M_2 + M_2^T)``) is positive
    definite, ``||sum_{k > k0}|| <= 2 ||C A^{k0+1}|| ||B|| / (w^{k0+1} (w - ||A||))``, so ``H > 0``
    for ``w > ||A|| + 2 ||C A^{k0+1}|| ||B|| / lambda_min(L)``.
    Low frequency (origin deflated, no pole at 0): ``H(w)/w = sum_k Ct At^{-(k+2)} Bt (jw)^k``;
    with ``L = Ct At^{-2} Bt > 0`` and ``a = ||A^{-1}||``, ``b = ||Ct At^{-3}|| ||Bt||``,
    ``H > 0`` for ``w < lambda_min(L) / (b + a lambda_min(L))``.
    """
    n = A.shape[0]
    if n == 0:
        return 0.0, math.inf
    Bc, Cc = (B, C) if T is None else (B @ T, T.T @ C)
    Rc = R1s if T is None else T.T @ R1s @ T
    an = float(np.linalg.norm(A, 2))
    bn = float(np.linalg.norm(Bc, 2))
    w_hi = math.inf
    CA = Cc @ A
    M0 = Cc @ Bc
    L0 = M0 + M0.T + 2 * Rc
    sc0 = float(np.linalg.norm(Cc, 2)) * bn + 2 * float(np.linalg.norm(Rc, 2))
    lam0 = float(np.linalg.eigvalsh(L0)[0])
    if lam0 > zero_rtol * sc0:
        w_hi = an + 2 * float(np.linalg.norm(CA, 2)) * bn / lam0
    else:
        M1 = CA @ Bc
        CA2 = CA @ A
        M2 = CA2 @ Bc
        L2 = -(M2 + M2.T)
        lam2 = float(np.linalg.eigvalsh(L2)[0])
        small = (
            float(np.linalg.norm(L0, 2)) <= UNAMBIGUOUS_RTOL * max(sc0, 1e-300)
            and float(np.linalg.norm(M1 - M1.T, 2)) <= UNAMBIGUOUS_RTOL * float(np.linalg.norm(CA, 2)) * bn
        )
        if small and lam2 > zero_rtol * float(np.linalg.norm(CA2, 2)) * bn:
            w_hi = an + 2 * float(np.linalg.norm(CA2 @ A, 2)) * bn / lam2
    w_lo = 0.0
    if kind == "phi/s" and not np.any(Rc):
        try:
            Ainv = np.linalg.inv(A)
        except np.linalg.LinAlgError:
            return w_lo, w_hi
        Ati = sla.block_diag(Ainv, -Ainv.T)
        Bt = np.vstack([Bc, Cc.T])
        Ct = np.hstack([Cc, Bc.T])
        X = Ati @ Bt
        L = Ct @ Ati @ X
        L = (L + L.T) / 2
        lamL = float(np.linalg.eigvalsh(L)[0])
        if lamL > zero_rtol * float(np.linalg.norm(Ct @ Ati, 2) * np.linalg.norm(X, 2)):
            a = float(np.linalg.norm(Ainv, 2))
            b = float(np.linalg.norm(Ct @ Ati @ Ati @ Ati, 2) * np.linalg.norm(Bt, 2))
            w_lo = lamL / (b + a * lamL)
    return w_lo, w_hi


def _kernel_is_constant(kind, real, D, R1s, N, rtol) -> bool:
    """``H(w) N == 0`` for every ``w``: the zero function times ``N`` has no controllable and
    observable part and no feedthrough (exact on the state space, up to ``minreal``'s tolerance)."""
    if kind in ("none", "unsupported") or real is None:
        Dsk = D - D.T
        return bool(
            np.linalg.norm(Dsk @ N) <= rtol * max(1.0, np.linalg.norm(Dsk))
            and np.linalg.norm(R1s @ N) <= rtol * max(1.0, np.linalg.norm(R1s))
        )
    Az, Bz, Cz, Dz = real
    if np.linalg.norm(Dz @ N) > rtol * max(1.0, float(np.linalg.norm(Dz))):
        return False
    # absolute threshold on the scale of the data: B N is zero up to rounding, and a relative
    # test on B N alone would take rounding noise for a direction
    scale = max(1.0, *(float(np.linalg.norm(X, 2)) for X in (Az, Bz, Cz) if X.size))
    red = minreal(LTISystem(Az, Bz @ N, Cz, Dz @ N), tol=rtol * scale)
    return red.system.n == 0


# ----------------------------------------------------------------- public: crossings
def imaginary_axis_crossings(system: Any, **tol: Any) -> Crossings:
    """Every ``w > 0`` at which ``det H(w) = 0`` can occur, with ``lambda_min(H)`` in between.

    Parameters
    ----------
    system : model accepted by :func:`nisynth.lti.as_system` (square)
    **tol
        ``zero_rtol`` (default :data:`DEFAULT_ZERO_RTOL`), ``rtol`` (pole and symmetry
        tolerance relative to the data, default ``1e-9``), ``minreal_tol``.

    Returns
    -------
    Crossings
        Candidates, samples and ``lambda_min(H)`` at the samples (module docstring for the
        mathematics). Imaginary-axis poles whose residues satisfy definition 1.3 are split
        off exactly; otherwise ``H`` is evaluated from the full transfer function.
    """
    bad = sorted(set(tol) - {"zero_rtol", "rtol", "minreal_tol"})
    if bad:
        raise ArgumentError(f"unknown tolerance option(s) {bad}; accepted: zero_rtol, rtol, minreal_tol")
    zero_rtol = _positive("zero_rtol", tol.get("zero_rtol"), DEFAULT_ZERO_RTOL)
    rtol = _positive("rtol", tol.get("rtol"), DEFAULT_RTOL)
    sys = as_system(system, square=True)
    mn = minreal(sys, tol.get("minreal_tol")).system
    A, B, C, D, ex, _ = _working(sys, mn, tol.get("minreal_tol"))
    pole_tol = rtol * (float(np.linalg.norm(A, 2)) if A.size else 1.0)
    pm = _pole_map(A, rtol, ex.poles if ex is not None and ex.exact_source else None)
    ax = _axis_analysis(A, B, C, pm, rtol)
    if ax.status == "ok":
        An, Bn, Cn = ax.ns
        return _analyse_frequency(
            An,
            Bn,
            Cn,
            D,
            ax.R1s,
            ax.pole_freqs,
            zero_rtol,
            rtol,
            pole_tol,
            ex.crossings() if ex is not None else None,
        ).crossings
    ev = pm.ev
    on = pm.axis | pm.near
    pf = np.unique(np.round(np.abs(ev[on].imag), 12))
    fr = _analyse_frequency(A, B, C, D, np.zeros_like(D), pf, zero_rtol, rtol, pole_tol)
    return fr.crossings


def _positive(name: str, value: Any, default: float) -> float:
    if value is None:
        return default
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"{name} must be a positive number, got {value!r}") from exc
    if not (math.isfinite(v) and v > 0):
        raise ArgumentError(f"{name} must be a positive finite number, got {value!r}")
    return v


# ------------------------------------------------------------------ certification
def certify_spectral(system: LTISystem, prop: str, **options: Any) -> Certificate:
    """Grid-free spectral certificate of NI, SNI, SSNI or lossless NI (see module docstring).

    Parameters
    ----------
    system : LTISystem or any model accepted by :func:`nisynth.lti.as_system`
    prop : {"ni", "sni", "ssni", "lossless"}
    **options
        ``zero_rtol`` (``lambda_min(H)`` is "zero" below ``zero_rtol * ||G(jw) - D||``;
        default ``1e-9``; exact rational SISO data are decided exactly, and a ``zero_rtol``
        above the default is then a margin that the floating-point values must also show),
        and the common ``realization``, ``rtol``, ``minreal_tol``.

    Returns
    -------
    Certificate
        ``witness`` keys: ``"crossings"`` (:class:`Crossings`), ``"min_relative_lambda_min"``
        and ``"tolerance"`` (the decisive margin and what it was compared with),
        ``"recheck_residual"``; for ``"fails"`` also ``"omega"``, ``"lambda_min"``,
        ``"eigenvector"`` and ``"violations"`` (one refined point per violating interval,
        each re-evaluated with :func:`nisynth.lti.freqresp` on the realization given), or
        ``"pole"`` / ``"residue"`` / ``"lim_s2G"`` / ``"kernel"`` / ``"ssni_limit"`` for the
        structural conditions.

    Raises
    ------
    ArgumentError
        Unknown option or a ``zero_rtol`` that is not a positive finite number.
    ModelError
        From :func:`nisynth.lti.as_system` (non-square, non-finite, improper, discrete time).
    """
    opts = check_options("spectral", options)
    zero_rtol = _positive("zero_rtol", opts.pop("zero_rtol", None), DEFAULT_ZERO_RTOL)
    prep = prepare(system, prop, **opts)
    return _Run(prep, zero_rtol, opts.get("rtol")).run()


def _exact_frequency_verdict(f: dict, prop: str) -> str:
    """Verdict of the frequency (and SSNI limit) conditions from :meth:`_ExactSISO.frequency_facts`."""
    strict = prop in ("sni", "ssni")
    if f["q_zero"]:
        return "fails" if strict else "holds"
    if not f["lc_pos"] or f["odd_roots"]:
        return "fails"
    if not strict:
        return "holds"
    if f["roots"] or (prop == "ssni" and not (f["deg_ok"] and f["q0_pos"])):
        return "fails"
    return "holds"


class _Run:
    """One certification (kept as an object so that the steps share their data)."""

    def __init__(self, prep, zero_rtol: float, rtol: float | None) -> None:
        self.prep = prep
        self.prop = prep.prop
        self.zero_rtol = zero_rtol
        self.rtol = DEFAULT_RTOL if rtol is None else float(rtol)
        mn = prep.minimal
        self.A, self.B, self.C, self.D, self.exact, hidden = _working(prep.original, mn, prep.reduction.tol)
        self.checks: list[Check] = list(prep.checks)
        self.failed, self.marginal = prep.failed, prep.marginal
        if hidden is not None:
            self._rejudge_hidden(hidden)
        else:
            self._hidden_rounding()
        self.m = self.B.shape[1]
        self.pole_tol = self.rtol * (float(np.linalg.norm(self.A, 2)) if self.A.size else 1.0)
        self.poles = _pole_map(
            self.A,
            self.rtol,
            self.exact.poles if self.exact is not None and self.exact.exact_source else None,
        )
        # the re-check evaluates the realization given, in balanced coordinates (an exact similarity)
        self.given = _balanced_system(prep.original)
        self.reasons: list[str] = []
        self.witness: dict = {}
        self._cand_recheck = np.zeros(0)
        self._ssni_status = "holds"
        self._ssni_clear = False

    # -------------------------------------------------------------- utilities
    def _hidden_rounding(self) -> None:
        """NI of a realization with hidden modes: a hidden eigenvalue with ``Re > 0`` above the
        rounding of the eigenvalues (``1e3 eps ||A||``) but within the reduction's tolerance is
        undecided, not stable."""
        prep = self.prep
        hid = prep.reduction.hidden
        if self.prop in ("sni", "ssni") or prep.realization != "internal" or not hid.size:
            return
        worst = float(np.max(hid.real))
        floor = 1e3 * _EPS * max(float(np.linalg.norm(prep.original.A, 2)), 1e-300)
        if worst <= floor or self.failed is not None:
            return
        c = Check(
            "hidden modes stable",
            None,
            worst,
            floor,
            f"a hidden mode has Re = {worst:.3g} > 0, above the rounding of the eigenvalues "
            f"({floor:.2g}): cannot decide that it is on the axis",
        )
        self.checks = [x for x in self.checks if not x.name.startswith("hidden modes")] + [c]
        if self.marginal is None:
            self.marginal = c

    def _rejudge_hidden(self, hidden: np.ndarray) -> None:
        """Replace the hidden-mode precondition by the one of the realization worked on (its
        reduction kept states that the whole-realization reduction had removed)."""
        prep = self.prep
        old = [c for c in self.checks if c.name.startswith("hidden modes")]
        if not old and not hidden.size:
            return
        self.checks = [c for c in self.checks if not c.name.startswith("hidden modes")]
        if self.failed in old:
            self.failed = None
        if self.marginal in old:
            self.marginal = None
        if not hidden.size:
            self.checks.append(
                Check(
                    "hidden modes",
                    True,
                    0,
                    None,
                    "no hidden mode: the working realization has the full order "
                    f"{prep.original.n} (a block-wise reduction keeps every state)",
                )
            )
            return
        exact = self.exact is not None and self.exact.hidden_known
        tol = 0.0 if exact else rel_tol(prep.original, self.rtol)
        worst = float(np.max(hidden.real))
        if prep.realization != "internal":
            self.checks.append(
                Check(
                    "hidden modes (not judged)",
                    True,
                    worst,
                    None,
                    f"{hidden.size} hidden mode(s); realization='transfer'",
                )
            )
            return
        strict = self.prop in ("sni", "ssni")
        ok = (True if worst < -tol else (False if worst > tol else None)) if strict else worst <= tol
        how = (
            "the factor cancelled exactly from the transfer function has a root with "
            + {1.0: "Re > 0", 0.0: "Re = 0", -1.0: "Re < 0 only"}.get(worst, "?")
            if exact
            else f"{hidden.size} hidden mode(s) removed block by block (poles grouped by modulus); worst "
            f"Re = {worst:.3g}"
        )
        c = Check("hidden modes stable", ok, worst, tol, how)
        self.checks.append(c)
        if ok is False and self.failed is None:
            self.failed = c
        elif ok is None and self.marginal is None:
            self.marginal = c

    def _exact_crossings(self) -> np.ndarray | None:
        """All sign-change candidates of ``H`` from the rational coefficients (``None`` without)."""
        if self.exact is None:
            return None
        try:
            return self.exact.crossings()
        except Exception:  # noqa: BLE001 - the pencil candidates stand alone then
            return None

    def given_err(self, w: Any) -> np.ndarray:
        """First-order rounding error of :meth:`given_G` per frequency (``0`` for the ball
        arithmetic on rational data): ``100 n eps cond(jwI - A) ||C|| ||(jwI - A)^{-1} B||``."""
        w = np.atleast_1d(np.asarray(w, float))
        g = self.given
        if self.exact is not None or g.n == 0:
            return np.zeros(w.size)
        eye = np.eye(g.n)
        out = np.empty(w.size)
        cn = float(np.linalg.norm(g.C, 2))
        for k, wk in enumerate(w):
            M = 1j * wk * eye - g.A
            try:
                X = np.linalg.solve(M, g.B)
                out[k] = 100 * g.n * _EPS * float(np.linalg.cond(M)) * cn * float(np.linalg.norm(X, 2))
            except np.linalg.LinAlgError:
                out[k] = math.inf
        return out

    def given_G(self, w: Any) -> np.ndarray:
        """``G(jw)`` of the model given, independently of the working realization: from the
        exact rational coefficients in ball arithmetic, or by ``freqresp`` on the realization
        given (balanced by an exact similarity)."""
        if self.exact is not None:
            return self.exact.G(np.asarray(w, float))
        return freqresp(self.given, w)

    def cert(self, verdict: str) -> Certificate:
        if verdict == "holds" and self.marginal is not None:
            verdict = "inconclusive"
            self.reasons.append(f"precondition marginal: {self.marginal.detail}")
        if verdict == "holds" and any(c.passed is not True for c in self.checks):
            verdict = "inconclusive"
        return Certificate(
            self.prop,
            verdict,
            "spectral",
            witness=self.witness,
            checks=tuple(self.checks),
            reasons=tuple(self.reasons),
            system=dict(self.prep.info),
        )

    def recheck(self, w: float) -> tuple[float, float, np.ndarray]:
        """``lambda_min`` of ``H(w)`` re-evaluated on the user's realization by freqresp."""
        G = self.given_G([w])[0]
        H = 1j * (G - G.conj().T)
        H = (H + H.conj().T) / 2
        ev, evec = np.linalg.eigh(H)
        sc = float(np.linalg.norm(G - (self.D + self.D.T) / 2, 2))
        if self.A.size:
            cb = float(np.linalg.norm(self.C, 2) * np.linalg.norm(self.B, 2))
            sc += cb / (w + float(np.linalg.norm(self.A, 2)))
        sc = max(sc, float(self.given_err([w])[0]) / self.zero_rtol)
        return float(ev[0]), max(sc, 1e-300), evec[:, 0]

    def _given_modes(self) -> None:
        """Internal stability of the realization given, judged on its own eigenvalues (balanced
        coordinates, each relative to its modulus with its condition-number error estimate) rather
        than with the reduction's tolerance ``rtol ||A||``, which for a badly scaled realization
        (a companion form) exceeds the real part of a plainly unstable hidden mode. An eigenvalue
        clearly in ``Re s > 0`` fails; one that the reduction removed and whose location is
        undecided (near the axis or within rounding of the origin, more of them than the working
        realization has) is marginal unless the hidden modes were judged exactly."""
        prep = self.prep
        g = self.given
        if prep.realization != "internal" or g.n == 0 or self.failed is not None:
            return
        gm = _pole_map(np.array(g.A, float), self.rtol)
        if prep.original.rational is None:
            # state-space input: its eigenvalues are located exactly (characteristic polynomial of
            # the binary64 entries; the balancing similarity is exact)
            ch = self.exact.charpoly if self.exact is not None else None
            loc = _exact_eig_location(np.array(prep.original.A, float), ch)
            z = _exact_rhp_root(loc[3]) if loc is not None and loc[2] else None
            if z is not None:
                # within the rounding of the float eigenvalues (else the float map has it in Re s > 0):
                # the exact binary64 data are internally unstable, but so tiny a real part is also what
                # rounding a realization with a pole on the axis produces, so no claim is made
                c = Check(
                    "realization internally stable",
                    None,
                    z,
                    EXACT_AXIS_BAND,
                    "the characteristic polynomial of A (exact binary64 entries) has the root "
                    f"{z:.6g} in Re s > 0 (isolated in ball arithmetic), |Re z|/|z| = "
                    f"{abs(z.real) / abs(z):.2g}: within the rounding of the eigenvalues, undecided",
                )
                self.checks.append(c)
                if self.marginal is None:
                    self.marginal = c
                return
        if np.any(gm.rhp):
            z = complex(gm.ev[gm.rhp][np.argmax(gm.ev[gm.rhp].real)])
            c = Check(
                "realization internally stable",
                False,
                z,
                self.rtol,
                f"the realization given has the eigenvalue {z:.6g} in Re s > 0 (|Re z|/|z| = "
                f"{abs(z.real) / abs(z):.2g}, above its error estimate): internally unstable",
            )
            self.checks.append(c)
            self.witness["pole"] = z
            self.failed = c
            return
        if self.exact is not None and self.exact.hidden_known:
            return
        wm = _pole_map(self.A, self.rtol)
        extra = {
            k: int(np.sum(getattr(gm, k))) - int(np.sum(getattr(wm, k))) for k in ("near", "origin", "axis")
        }
        if extra["near"] > 0 or extra["origin"] > 0 or (self.prop in ("sni", "ssni") and extra["axis"] > 0):
            c = Check(
                "hidden modes located",
                None,
                extra,
                self.rtol,
                "eigenvalue(s) of the realization given that the reduction removed lie within "
                "rounding of the imaginary axis or the origin: their side of the axis is undecided",
            )
            self.checks.append(c)
            if self.marginal is None:
                self.marginal = c

    # -------------------------------------------------------------- main
    def run(self) -> Certificate:
        self._given_modes()
        if self.failed is not None:
            self.reasons.append(self.failed.detail)
            if self.failed.name == "D = D^T" and self.A.shape[0]:
                self._frequency_witness_only()
            return self.cert("fails")
        pm = self.poles
        ev = pm.ev
        how = " (decided exactly from the rational coefficients)" if pm.exact else ""
        if self.exact is not None and not self.exact.exact_source and not np.any(pm.near):
            k0, axp, rhp_e, _ = self.exact.poles
            on_e, on_f = k0 + 2 * sum(mu for _, mu in axp), int(np.sum(pm.origin | pm.axis))
            if self.prop == "lossless" and (rhp_e or on_e < self.exact.poles[3]) and np.any(pm.lhp | pm.rhp):
                off = pm.lhp | pm.rhp
                z = complex(ev[off][np.argmax(np.abs(ev[off].real) / np.abs(ev[off]))])
                self.checks.append(
                    Check(
                        "all poles on the imaginary axis",
                        False,
                        z,
                        self.rtol,
                        f"pole {z:.6g} is clearly off the axis, and the exact binary64 "
                        f"coefficients have {self.exact.poles[3] - on_e} pole(s) off it",
                    )
                )
                self.reasons.append(f"pole {z:.6g} is not on the imaginary axis: not lossless")
                self.witness["pole"] = z
                return self.cert("fails")
            if bool(np.any(pm.rhp)) != rhp_e or (not rhp_e and on_e != on_f):
                self.checks.append(
                    Check(
                        "pole location robust to rounding",
                        None,
                        None,
                        None,
                        f"float eigenvalues: {on_f} on the axis, right half plane "
                        f"{bool(np.any(pm.rhp))}; the exact binary64 coefficients: "
                        f"{on_e} on the axis, right half plane {rhp_e}",
                    )
                )
                self.reasons.append(
                    "the pole location hinges on rounding-level differences of the float "
                    "coefficients: cannot decide from float data"
                )
                return self.cert("inconclusive")
        if np.any(pm.rhp):
            z = complex(ev[pm.rhp][np.argmax(ev[pm.rhp].real)])
            self.checks.append(
                Check(
                    "no pole in Re s > 0",
                    False,
                    z,
                    self.rtol,
                    f"pole at {z:.6g} in the open right half plane{how}",
                )
            )
            self.reasons.append(f"unstable pole {z:.6g}{how}")
            self.witness["pole"] = z
            return self.cert("fails")
        dsk = float(np.max(np.abs(self.D - self.D.T), initial=0.0))
        if dsk > 0:
            self.checks.append(
                Check(
                    "D = D^T exactly",
                    None,
                    dsk,
                    0.0,
                    f"max|D - D^T| = {dsk:.3g} is within tolerance but not zero; any "
                    "nonzero skew part makes H indefinite at high frequency",
                )
            )
            self.reasons.append(f"D - D^T = {dsk:.3g} != 0 within tolerance: cannot decide from float data")
            return self.cert("inconclusive")
        if np.any(pm.near):
            ref = _near_axis_refutation(self.A, self.B, self.C, pm, self.rtol)
            if ref is not None:
                self.checks.append(ref[0])
                self.reasons.append(
                    ref[0].detail + ("" if self.prop == "ni" else f" (not NI, hence not {self.prop.upper()})")
                )
                self.witness.update(ref[1])
                return self.cert("fails")
        if self.prop in ("sni", "ssni"):
            onax = pm.origin | pm.axis | pm.near
            if np.any(onax):
                z = complex(ev[onax][np.argmax(ev[onax].real)])
                unamb = not bool(np.any(pm.near))
                self.checks.append(
                    Check(
                        "A Hurwitz",
                        False if unamb else None,
                        z.real,
                        self.rtol,
                        f"pole {z:.6g} on (or within tolerance of) the imaginary axis{how}",
                    )
                )
                self.reasons.append(
                    f"pole {z:.6g} on the imaginary axis: not strictly NI{how}"
                    if unamb
                    else f"pole {z:.6g} within {self.rtol:.2g} |z| of the imaginary axis"
                )
                self.witness["pole"] = z
                return self.cert("fails" if unamb else "inconclusive")
            worst = float(np.max(ev.real / np.abs(ev))) if ev.size else -math.inf
            self.checks.append(
                Check("A Hurwitz", True, worst, self.rtol, f"all poles in Re s < 0 (max Re z/|z| shown){how}")
            )
            if self.prop == "ssni" and not (self.exact is not None and self.exact.exact_source):
                self._ssni_status = self._ssni_limits()
                if self._ssni_status != "holds" and self.exact is not None and not self._ssni_clear:
                    self._ssni_status = self._ssni_limits_exact()
                if self._ssni_status == "fails" and self.exact is None:
                    return self.cert("fails")
        ax = _axis_analysis(self.A, self.B, self.C, pm, self.rtol)
        self.checks.extend(ax.checks)
        if ax.status != "ok":
            self.reasons.extend(ax.reasons)
            self.witness.update(ax.witness)
            return self.cert("fails" if ax.status == "fails" else "inconclusive")
        An, Bn, Cn = ax.ns
        if self.prop == "lossless":
            return self._lossless(ax, An, Bn, Cn)
        fr = _analyse_frequency(
            An,
            Bn,
            Cn,
            self.D,
            ax.R1s,
            ax.pole_freqs,
            self.zero_rtol,
            self.rtol,
            self.pole_tol,
            self._exact_crossings(),
        )
        return self._decide(fr, ax)

    def _frequency_witness_only(self) -> None:
        try:
            ax = _axis_analysis(self.A, self.B, self.C, self.poles, self.rtol)
            if ax.status != "ok":
                return
            An, Bn, Cn = ax.ns
            fr = _analyse_frequency(
                An,
                Bn,
                Cn,
                self.D,
                ax.R1s,
                ax.pole_freqs,
                self.zero_rtol,
                self.rtol,
                self.pole_tol,
                self._exact_crossings(),
            )
        except Exception:  # noqa: BLE001 - the verdict is already decided; the witness is extra
            return
        self._violations(fr)

    # -------------------------------------------------------------- NI / SNI / SSNI
    def _decide(self, fr: _Freq, ax: _Axis) -> Certificate:
        assert fr.crossings is not None
        self.witness["crossings"] = fr.crossings
        if self.exact is not None and self.exact.exact_source:
            c = self._decide_exact(fr)
            if c is not None:
                return c
        n_checks, n_reasons = len(self.checks), len(self.reasons)
        c = self._decide_float(fr, ax)
        if self.exact is None:
            return c
        if c.verdict == "inconclusive":
            # undecided in floating point only because of tolerances: the exact binary64 values of
            # float SISO data decide the frequency condition exactly (same as for rational input)
            if self.marginal is not None or self._ssni_status == "inconclusive":
                return c
            keep_c, keep_r = self.checks, self.reasons
            self.checks = [x for x in keep_c[:n_checks]]
            self.reasons = list(keep_r[:n_reasons])
            self.reasons.append(
                "the floating-point frequency test is within tolerance; decided on the exact "
                "binary64 values of the coefficients"
            )
            e = self._decide_exact(fr)
            if (
                e is not None
                and e.verdict != "inconclusive"
                and (self.prop != "ssni" or e.verdict == "fails" or self._ssni_status == "holds")
            ):
                return e
            self.checks, self.reasons = keep_c, keep_r
            return c
        try:
            want = _exact_frequency_verdict(self.exact.frequency_facts(), self.prop)
        except Exception:  # noqa: BLE001 - no cross-check then
            return c
        if want == c.verdict:
            return c
        self.checks.append(
            Check(
                "robust to rounding",
                None,
                want,
                None,
                f"the exact binary64 coefficients give '{want}', the floating-point analysis '{c.verdict}'",
            )
        )
        self.reasons.append(
            "the verdict hinges on rounding-level terms of the float coefficients: "
            "cannot decide from float data"
        )
        return self.cert("inconclusive")

    def _decide_float(self, fr: _Freq, ax: _Axis) -> Certificate:
        cr = fr.crossings
        assert cr is not None
        m, r = self.m, cr.normal_rank
        strict = self.prop in ("sni", "ssni")
        if r < m:
            if strict:
                clear = fr.rank_clear or bool(cr.kernel_constant)
                self.checks.append(
                    Check(
                        "Phi full normal rank",
                        False if clear else None,
                        r,
                        self.zero_rtol,
                        f"H(w) is singular at generic frequencies (normal rank {r} < {m})",
                    )
                )
                self.reasons.append(
                    f"Phi has deficient normal rank {r} < {m}: H(w) is singular for every w, "
                    "so the system is not strictly NI"
                )
                if cr.kernel.shape[1]:
                    self.witness["kernel"] = cr.kernel
                return self.cert("fails" if clear else "inconclusive")
            if not cr.kernel_constant:
                self.checks.append(
                    Check("constant kernel of H", None, r, self.zero_rtol, "the kernel of H(w) varies with w")
                )
                self.reasons.append(f"Phi has deficient normal rank {r}<{m}; use method='lmi'")
                return self.cert("inconclusive")
            self.checks.append(
                Check(
                    "constant kernel of H",
                    True,
                    m - r,
                    None,
                    f"H(w) N = 0 identically for a constant {m}x{m - r} basis N; the test "
                    f"runs on the compressed {r}x{r} H_r",
                )
            )
            if r == 0:
                self.checks.append(
                    Check(
                        "H identically zero",
                        True,
                        0.0,
                        None,
                        "Phi(s) = 0 identically, so H(w) = 0 >= 0 for all w > 0",
                    )
                )
                self.reasons.append(
                    "H(w) = 0 for every w > 0 (verified on the state space) and the "
                    "imaginary-axis pole conditions hold"
                )
                return self.cert("holds")
        # negative samples refute NI (and SNI) whatever the candidate list
        if self._violations(fr):
            return self.cert("fails")
        margins = cr.interval_margins()
        mmin = float(np.min(margins)) if margins.size else math.inf
        self.witness["min_relative_lambda_min"] = mmin
        self.witness["tolerance"] = self.zero_rtol
        ok_int = mmin > self.zero_rtol
        self.checks.append(
            Check(
                "H > 0 in every interval",
                True if ok_int else None,
                mmin,
                self.zero_rtol,
                f"{len(margins)} interval(s) between {cr.candidates.size} candidate(s); "
                "best lambda_min(H)/||G - D|| per interval, minimum shown",
            )
        )
        if not ok_int:
            self.reasons.append(
                f"min over intervals of lambda_min(H)/||G(jw) - D|| = {mmin:.3g} is within "
                f"the tolerance {self.zero_rtol:.2g} of zero"
            )
            return self.cert("inconclusive")
        if not self._recheck_samples(fr):
            return self.cert("inconclusive")
        if not strict and not self._touches_decided(fr):
            return self.cert("inconclusive")
        if not strict:
            if r < m:
                self.reasons.append("H = T H_r T^T with H_r > 0 in every interval: H >= 0 for all w > 0")
            else:
                self.reasons.append(
                    "H(w) > 0 at a sample of every interval between the candidate crossings, "
                    "hence H(w) >= 0 for all w > 0 (inertia constant between crossings)"
                )
            if ax.pole_freqs.size or ax.has_origin:
                self.reasons.append("imaginary-axis poles satisfy the residue conditions of definition 1.3")
            return self.cert("holds")
        verdict = self._strict_candidates(fr)
        if verdict == "holds" and self.prop == "ssni":
            verdict = self._ssni_status
            if verdict == "holds":
                self.reasons.append("both SSNI limits are positive definite")
        return self.cert(verdict)

    def _decide_exact(self, fr: _Freq) -> Certificate | None:
        """The frequency condition of exact rational SISO data, decided exactly from the sign
        structure of ``q`` (``H = 2 w q(w^2) / |D(jw)|^2``, so ``sign H = sign q`` off the poles)."""

        assert self.exact is not None
        try:
            f = self.exact.frequency_facts()
        except Exception:  # noqa: BLE001 - the floating-point decision stands then
            return None
        margins = fr.crossings.interval_margins() if fr.crossings is not None else np.zeros(0)
        self.witness["min_relative_lambda_min"] = float(np.min(margins)) if margins.size else math.inf
        self.witness["tolerance"] = self.zero_rtol
        strict = self.prop in ("sni", "ssni")
        name = "H >= 0 (exact, rational data)" if not strict else "H > 0 (exact, rational data)"
        if f["q_zero"]:
            self.checks.append(
                Check(
                    name,
                    not strict,
                    "q = 0",
                    None,
                    "Im G(jw) = 0 identically (exact): H(w) = 0 for every w > 0",
                )
            )
            self.reasons.append(
                "H(w) = 0 for every w > 0 (exact, from the rational coefficients)"
                + ("; not strictly NI" if strict else " and the imaginary-axis pole conditions hold")
            )
            return self.cert("fails" if strict else "holds")
        q = self.exact.q()
        if not f["lc_pos"] or f["odd_roots"]:
            if self._violations(fr):
                return self.cert("fails")
            roots = sorted(f["roots"])
            pts = ([roots[0] / 2] if roots else [1.0]) + [math.sqrt(a * b) for a, b in zip(roots, roots[1:])]
            pts += [2 * roots[-1]] if roots else []
            w = next((p for p in pts if q(to_fmpq(p) ** 2) < 0), pts[-1])
            lam, _, vec = self.recheck(w)
            self.witness.update({"omega": w, "lambda_min": lam, "eigenvector": _ro(vec, complex)})
            self.checks.append(
                Check(
                    name,
                    False,
                    w,
                    None,
                    f"q(w^2) < 0 exactly at w = {w:.9g}, so H({w:.9g}) < 0 (float value {lam:.3g})",
                )
            )
            self.reasons.append(f"H(w) < 0 at w = {w:.9g} rad/s (sign decided exactly)")
            return self.cert("fails")
        mmin = self.witness["min_relative_lambda_min"]
        if self.zero_rtol > DEFAULT_ZERO_RTOL and not mmin > self.zero_rtol:
            self.checks.append(
                Check(
                    "margin above zero_rtol",
                    None,
                    mmin,
                    self.zero_rtol,
                    "the requested margin zero_rtol is not met",
                )
            )
            self.reasons.append(
                "H >= 0 holds exactly, but the margin requested "
                f"(zero_rtol = {self.zero_rtol:.3g}) is not met"
            )
            return self.cert("inconclusive")
        if not strict:
            self.checks.append(
                Check(
                    name,
                    True,
                    len(f["roots"]),
                    None,
                    "q has a positive leading coefficient and no positive root of odd "
                    f"multiplicity ({len(f['roots'])} touching point(s)): H(w) >= 0 "
                    "for all w > 0",
                )
            )
            self.reasons.append("H(w) >= 0 for all w > 0 (sign structure of Im G(jw) decided exactly)")
            return self.cert("holds")
        if f["roots"]:
            w = float(f["roots"][0])
            self.witness.update({"omega": w, "lambda_min": 0.0})
            self.checks.append(Check(name, False, w, None, f"H({w:.9g}) = 0 exactly (q has a root at w^2)"))
            self.reasons.append(f"H touches zero at w = {w:.9g} rad/s (exact): NI at best, not strictly NI")
            return self.cert("fails")
        self.checks.append(Check(name, True, 0, None, "q > 0 on (0, inf) exactly: H(w) > 0 for all w > 0"))
        self.reasons.append("A Hurwitz and H(w) > 0 for all w > 0 (decided exactly): strictly NI")
        if self.prop == "ssni":
            for ok, what in ((f["deg_ok"], "lim w H(w) as w -> inf"), (f["q0_pos"], "lim H(w)/w as w -> 0")):
                self.checks.append(
                    Check(
                        f"{what} > 0 (exact)",
                        ok,
                        None,
                        None,
                        "deg q = deg D - 1" if "inf" in what else "q(0) > 0",
                    )
                )
                if not ok:
                    self.reasons.append(f"{what} is zero (exact): not strongly strictly NI")
                    cond = "CB + B^T C^T > 0" if "inf" in what else "C A^-2 B + (C A^-2 B)^T > 0"
                    self.witness.setdefault("ssni_limit", {"condition": cond, "exact": True})
                    return self.cert("fails")
            self.reasons.append("both SSNI limits are positive (exact)")
        return self.cert("holds")

    def _touches_decided(self, fr: _Freq) -> bool:
        """NI from floating-point data: a candidate (or a point of a candidate cluster) where
        ``lambda_min(H)`` is within tolerance of zero may be a touch or a dip below zero of the
        size of the rounding; either is indistinguishable, so the claim is not made."""
        cr = fr.crossings
        assert cr is not None
        crel = np.fmin(cr.candidate_lambda_min / cr.candidate_scale, self._cand_recheck)
        crel[cr.proved(cr.candidates)] = np.inf
        krel = np.where(cr.proved(cr.cluster_points), np.inf, cr.cluster_lambda_min / cr.cluster_scale)
        vals = np.concatenate([crel[~np.isnan(crel)], krel[~np.isnan(krel)]])
        if not vals.size or float(vals.min()) > self.zero_rtol:
            return True
        where = np.concatenate([cr.candidates[~np.isnan(crel)], cr.cluster_points[~np.isnan(krel)]])
        w = float(where[int(np.argmin(vals))])
        self.checks.append(
            Check(
                "H away from zero at candidates",
                None,
                float(vals.min()),
                self.zero_rtol,
                f"lambda_min(H)/||G - D|| = {float(vals.min()):.3g} at the candidate w = {w:.9g}",
            )
        )
        self.reasons.append(
            f"H(w) is within tolerance of zero at w = {w:.9g}: a touch (NI) cannot be told "
            "from a dip below zero of the size of the rounding"
        )
        return False

    def _recheck_samples(self, fr: _Freq) -> bool:
        """Re-evaluate ``lambda_min(H)`` at every sample and candidate on the realization the user
        gave (``nisynth.lti.freqresp``, poles not split off) and redo the interval decision."""
        cr = fr.crossings
        assert cr is not None
        keep = ~np.isnan(cr.candidate_lambda_min)
        w = np.concatenate([cr.samples, cr.candidates[keep]])
        G = self.given_G(w)
        H = 1j * (G - np.conj(np.swapaxes(G, 1, 2)))
        H = (H + np.conj(np.swapaxes(H, 1, 2))) / 2
        if fr.T is not None:
            H = np.swapaxes(fr.T, 0, 1)[None] @ H @ fr.T[None]
        lam = np.linalg.eigvalsh(H)[:, 0]
        ref = np.concatenate([cr.lambda_min, cr.candidate_lambda_min[keep]])
        sc = np.concatenate([cr.scale, cr.candidate_scale[keep]])
        sc = np.maximum(sc, self.given_err(w) / self.zero_rtol)
        resid = float(np.max(np.abs(lam - ref) / sc)) if w.size else 0.0
        ns = cr.samples.size
        best = np.full(len(cr.edges) - 1, -np.inf)
        for k, v in zip(cr.interval, np.where(cr.proved(cr.samples), np.inf, lam[:ns] / sc[:ns])):
            best[k] = max(best[k], v)
        best[cr.asymptotic()] = np.inf
        worst = float(best.min()) if best.size else math.inf
        ok = worst > self.zero_rtol
        crel = np.full(cr.candidates.size, np.nan)
        crel[keep] = lam[ns:] / sc[ns:]
        self._cand_recheck = crel
        self.witness["recheck_residual"] = resid
        self.checks.append(
            Check(
                "re-check on the given realization",
                True if ok else None,
                worst,
                self.zero_rtol,
                f"H re-evaluated by freqresp at {w.size} frequencies on the realization "
                f"given; largest |change of lambda_min|/||G - D|| = {resid:.2g}",
            )
        )
        if not ok:
            self.reasons.append("the re-evaluation on the given realization is not decisive")
        return ok

    def _violations(self, fr: _Freq) -> bool:
        """Refine and re-check every interval whose samples show a negative eigenvalue."""
        cr = fr.crossings
        assert cr is not None
        rel = cr.relative_lambda_min
        neg = rel < -self.zero_rtol
        cneg = np.nan_to_num(cr.candidate_lambda_min / cr.candidate_scale, nan=0.0) < -self.zero_rtol
        kneg = cr.cluster_lambda_min / cr.cluster_scale < -self.zero_rtol
        if not np.any(neg) and not np.any(cneg) and not np.any(kneg):
            return False
        found = []
        edges = cr.edges
        pts = [(float(w), int(k)) for w, k in zip(cr.samples[neg], cr.interval[neg])]
        pts += [(float(w), int(np.searchsorted(edges, w)) - 1) for w in cr.candidates[cneg]]
        pts += [
            (float(w), min(max(int(np.searchsorted(edges, w)) - 1, 0), len(edges) - 2))
            for w in cr.cluster_points[kneg]
        ]
        best_per: dict[int, tuple[float, float]] = {}
        for w, k in pts:
            lam = float(fr.lam(np.array([w]))[0][0])
            if k not in best_per or lam < best_per[k][1]:
                best_per[k] = (w, lam)
        for k, (w, lam) in sorted(best_per.items()):
            a, b = edges[k], edges[k + 1]
            ins = cr.samples[cr.interval == k]
            lo = math.log(a * (1 + 1e-3)) if a > 0 else math.log(min(ins.min(initial=w), w))
            hi = math.log(b * (1 - 1e-3)) if math.isfinite(b) else math.log(max(ins.max(initial=w), w))
            wbest, lbest = w, lam
            if hi > lo:
                res = minimize_scalar(
                    lambda u: float(fr.lam(np.array([math.exp(u)]))[0][0]),
                    bounds=(lo, hi),
                    method="bounded",
                    options={"xatol": 1e-10},
                )
                if res.success and float(res.fun) < lbest:
                    wbest, lbest = float(math.exp(res.x)), float(res.fun)
            lr, sc, vec = self.recheck(wbest)
            found.append((wbest, lr, sc, vec))
        found = [f for f in found if f[1] < -self.zero_rtol * f[2]]
        if not found:
            return False
        found.sort(key=lambda f: f[1] / f[2])
        w, lr, sc, vec = found[0]
        self.witness.update(
            {
                "omega": w,
                "lambda_min": lr,
                "eigenvector": _ro(vec, complex),
                "violations": [{"omega": f[0], "lambda_min": f[1]} for f in found],
            }
        )
        for f in found:
            self.checks.append(
                Check(
                    f"H({f[0]:.6g}) >= 0",
                    False,
                    f[1],
                    self.zero_rtol * f[2],
                    f"lambda_min(j[G(jw) - G(jw)^*]) = {f[1]:.6g} at w = {f[0]:.6g}, "
                    "re-evaluated with nisynth.lti.freqresp",
                )
            )
        self.reasons.append(
            f"H(w) has a negative eigenvalue {lr:.6g} at w = {w:.6g} rad/s"
            + (f" ({len(found)} violating intervals)" if len(found) > 1 else "")
        )
        return True

    def _strict_candidates(self, fr: _Freq) -> str:
        """SNI: ``H > 0`` at every candidate (a genuine axis zero makes ``H`` singular)."""
        cr = fr.crossings
        assert cr is not None
        crel = np.fmin(cr.candidate_lambda_min / cr.candidate_scale, self._cand_recheck)
        proved = (cr.candidates < cr.positive_below) | (cr.candidates > cr.positive_above)
        crel[proved & ~np.isnan(crel)] = np.inf
        bad = np.flatnonzero(~(crel > self.zero_rtol) & ~np.isnan(crel))
        if cr.cluster_points.size and bad.size == 0:
            kr = cr.cluster_lambda_min / cr.cluster_scale
            if np.any(kr <= self.zero_rtol):
                bad = np.array([int(np.argmin(np.abs(cr.candidates - cr.cluster_points[np.argmin(kr)])))])
        if bad.size == 0:
            val = float(np.nanmin(crel)) if crel.size else math.inf
            self.checks.append(
                Check(
                    "H > 0 at candidates",
                    True,
                    val,
                    self.zero_rtol,
                    f"no imaginary-axis zero of Phi besides s = 0 ({cr.candidates.size} candidates checked)",
                )
            )
            self.reasons.append(
                "H(w) > 0 at every sample and candidate, A Hurwitz, Phi of full normal rank: strictly NI"
            )
            return "holds"
        # a singular H at a candidate of floating-point data may be a touch or a margin of the
        # size of the rounding (exact rational data are decided before): never "fails" here
        i = int(bad[np.argmin(crel[bad])])
        self.witness.setdefault("omega", float(cr.candidates[i]))
        self.checks.append(
            Check(
                "H > 0 at candidates",
                None,
                float(np.nanmin(crel)),
                self.zero_rtol,
                "lambda_min(H) within tolerance of zero at a candidate crossing",
            )
        )
        self.reasons.append(
            "H(w) is nearly singular at a candidate frequency; cannot separate a touching "
            "zero from a small positive margin"
        )
        return "inconclusive"

    def _ssni_limits(self) -> str:
        """SSNI = SNI + ``CB + B^T C^T > 0`` + ``C A^{-2} B + (.)^T > 0`` (docs/theory.md §2.4); a limit
        that is singular to rounding or indefinite fails, one within tolerance is marginal."""
        A, B, C = self.A, self.B, self.C
        R1 = C @ B + (C @ B).T
        X = np.linalg.solve(A, B)
        Y = np.linalg.solve(A.T, C.T).T
        R0 = Y @ X
        R0 = R0 + R0.T
        verdict = "holds"
        for name, M, sc, what in (
            (
                "CB + B^T C^T > 0",
                R1,
                float(np.linalg.norm(C, 2) * np.linalg.norm(B, 2)),
                "lim w H(w) as w -> inf",
            ),
            (
                "C A^-2 B + (C A^-2 B)^T > 0",
                R0,
                float(np.linalg.norm(Y, 2) * np.linalg.norm(X, 2)),
                "lim H(w)/w as w -> 0",
            ),
        ):
            lam = float(np.linalg.eigvalsh(M)[0])
            sc = max(sc, 1e-300)
            if lam > self.zero_rtol * sc:
                ok = True
            elif lam < -self.zero_rtol * sc or abs(lam) <= ROUNDING_RTOL * sc:
                ok = False
                self._ssni_clear = self._ssni_clear or lam < -self.zero_rtol * sc
            else:
                ok = None
            self.checks.append(Check(name, ok, lam, self.zero_rtol * sc, f"lambda_min of {what}"))
            if ok is False:
                verdict = "fails"
                self.reasons.append(f"{what} is not positive definite (lambda_min = {lam:.3g})")
                self.witness.setdefault("ssni_limit", {"condition": name, "matrix": _ro(M)})
            elif ok is None and verdict == "holds":
                verdict = "inconclusive"
                self.reasons.append(f"{what}: lambda_min = {lam:.3g} within tolerance of zero")
        return verdict

    def _ssni_limits_exact(self) -> str:
        """SSNI limits within tolerance of zero in floating point, decided on the exact binary64
        values of float SISO data (``deg q = deg D - 1`` and ``q(0) > 0``, docs/theory.md §2.4)."""
        assert self.exact is not None
        try:
            f = self.exact.frequency_facts()
        except Exception:  # noqa: BLE001 - stays undecided then
            return "inconclusive"
        if f["q_zero"]:
            return "inconclusive"
        ok = bool(f["deg_ok"] and f["q0_pos"])
        self.checks.append(
            Check(
                "SSNI limits (exact binary64 values)",
                ok,
                None,
                None,
                "deg q = deg D - 1 and q(0) > 0 decided on the exact values of the float data",
            )
        )
        names = ("CB + B^T C^T > 0", "C A^-2 B + (C A^-2 B)^T > 0")
        self.checks[:] = [c for c in self.checks if c.name not in names or c.passed is True]
        self.reasons[:] = [r for r in self.reasons if not r.startswith("lim ")]
        self.witness.pop("ssni_limit", None)
        if ok:
            self.reasons.append(
                "the SSNI limits, within rounding of zero in floating point, are positive "
                "on the exact binary64 values"
            )
            return "holds"
        self.reasons.append("an SSNI limit is zero on the exact binary64 values: not strongly strictly NI")
        self.witness.setdefault("ssni_limit", {"exact": True})
        return "fails"

    # -------------------------------------------------------------- lossless
    def _lossless(self, ax: _Axis, An, Bn, Cn) -> Certificate:
        if An.shape[0]:
            lam = np.linalg.eigvals(An)
            z = complex(lam[np.argmin(np.abs(lam.real))])
            w = abs(z.imag) if abs(z.imag) > 0 else abs(z)
            fr = _Freq(LTISystem(An, Bn, Cn, self.D), (self.D + self.D.T) / 2, ax.R1s, None)
            lmin, sc, _ = fr.lam(np.array([w]))
            H, _ = fr.H(np.array([w]))
            size = float(np.max(np.abs(np.linalg.eigvalsh(H[0]))))
            self.witness.update({"pole": z, "omega": w, "H_norm": size})
            self.checks.append(
                Check(
                    "all poles on the imaginary axis",
                    False,
                    z,
                    self.pole_tol,
                    f"pole {z:.6g} off the axis; ||H({w:.6g})|| = {size:.3g}",
                )
            )
            self.reasons.append(f"pole {z:.6g} is not on the imaginary axis, so H is not identically zero")
            return self.cert("fails")
        r1 = float(np.linalg.norm(ax.R1s, 2))
        if r1 > 0:
            self.checks.append(
                Check("H = 0", False, 2 * r1, None, "the origin pole contributes (R1 + R1^T)/w != 0 to H")
            )
            self.reasons.append(f"H(w) = (R1 + R1^T)/w with ||R1 + R1^T|| = {2 * r1:.3g}: not lossless")
            self.witness["R1_sym"] = _ro(ax.R1s)
            return self.cert("fails")
        # re-check H == 0 between the pole frequencies on the user's realization
        pf = np.concatenate([[0.0], ax.pole_freqs])
        ws = [math.sqrt(a * b) for a, b in zip(pf[1:-1], pf[2:])] if pf.size > 2 else []
        ws += [pf[-1] * 2 + 1.0, (pf[1] / 2) if pf.size > 1 else 0.5]
        worst = 0.0
        for w in ws:
            G = self.given_G([w])[0]
            H = 1j * (G - G.conj().T)
            worst = max(worst, float(np.linalg.norm(H, 2)) / max(float(np.linalg.norm(G, 2)), 1e-300))
        ok = worst <= self.zero_rtol
        self.checks.append(
            Check(
                "H = 0 between poles",
                True if ok else None,
                worst,
                self.zero_rtol,
                f"||H(w)||/||G(jw)|| at {len(ws)} frequencies between the poles",
            )
        )
        if not ax.exact_axis:
            self.checks.append(
                Check(
                    "poles exactly on the axis",
                    None,
                    None,
                    None,
                    "some poles are only within tolerance of the imaginary axis",
                )
            )
            self.reasons.append("poles within tolerance of, but not exactly on, the imaginary axis")
            return self.cert("inconclusive")
        self.witness["pole_frequencies"] = _ro(ax.pole_freqs)
        self.reasons.append("all poles on the imaginary axis with Hermitian PSD residues and H = 0")
        return self.cert("holds" if ok else "inconclusive")
