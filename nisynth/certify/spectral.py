"""Grid-free (spectral) NI / SNI / SSNI / lossless certification for MIMO systems.

Mathematics (ni-theory.md sections 3.1-3.3, 3.6, 1.2-1.4; facts 6-7 of section 0.1)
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
Between consecutive such frequencies the inertia of ``H`` is constant (ni-theory 3.1), so
one sample per interval decides the sign: NI <=> ``H >= 0`` at one sample of every
interval; SNI <=> ``A`` Hurwitz, full normal rank and ``H > 0`` at every sample and every
candidate (a genuine imaginary-axis zero is a point where ``H`` is singular).

Imaginary-axis poles (definition 1.3 of ni-theory, Mabrok et al. 2014) are split off by an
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

SSNI adds ``CB + B^T C^T > 0`` and ``C A^{-2} B + (C A^{-2} B)^T > 0`` (ni-theory 1.4);
lossless NI means all poles on the axis and ``H == 0``.

Numerical rules
---------------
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
  :func:`nisynth.lti.freqresp` on the realization given; NI tolerates ``|lambda_min| <=
  zero_rtol s(w)`` at the candidates themselves (touching, catalogue E10). ``"fails"``: a
  re-evaluated negative eigenvalue (refined by bounded scalar minimisation), a violated
  pole/residue condition, or an unambiguous singularity (SNI). Anything else is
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
from .certificate import Certificate, Check, to_jsonable
from .common import DEFAULT_RTOL, check_options, prepare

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
#: zeros with ``|Re z| <= AXIS_RHO |z|`` become candidate frequencies (generous on purpose)
AXIS_RHO = 1e-2
#: a pencil zero is "on the axis" for the SNI touching rule when ``|Re z| <= AXIS_ON_RTOL |z|``
AXIS_ON_RTOL = 1e-6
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
        rel = self.relative_lambda_min
        for i, r in zip(self.interval, rel):
            out[i] = max(out[i], r)
        out[self.asymptotic()] = np.inf
        return _ro(out)

    def to_dict(self) -> dict:
        return to_jsonable({k: getattr(self, k) for k in (
            "candidates", "pole_frequencies", "samples", "lambda_min", "scale", "interval", "edges",
            "candidate_lambda_min", "candidate_scale", "zeros", "pencil", "normal_rank", "m",
            "kernel", "kernel_constant", "zero_rtol", "positive_below", "positive_above", "cluster_points",
            "cluster_lambda_min", "cluster_scale", "notes")})

    def explain(self) -> str:
        lines = [f"imaginary-axis crossings ({self.pencil} pencil, normal rank {self.normal_rank}/{self.m})",
                 f"  candidates: {np.array2string(self.candidates, precision=6)}",
                 f"  pole frequencies: {np.array2string(self.pole_frequencies, precision=6)}"]
        margins = self.interval_margins()
        for k in range(len(self.edges) - 1):
            lines.append(f"  interval ({self.edges[k]:.6g}, {self.edges[k + 1]:.6g}): "
                         f"best lambda_min/scale = {margins[k]:.3g}")
        if self.positive_below > 0 or math.isfinite(self.positive_above):
            lines.append(f"  H > 0 proved by expansion for w < {self.positive_below:.3g} and "
                         f"w > {self.positive_above:.3g}")
        lines.extend(f"  note: {n}" for n in self.notes)
        return "\n".join(lines)


# ----------------------------------------------------------------- realizations
def phi_realization(system: Any, *, deflate: bool = True) -> tuple[np.ndarray, np.ndarray,
                                                                    np.ndarray, np.ndarray]:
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
            raise ArgumentError("deflate=True needs an invertible A (no pole at s = 0); "
                                f"cond(A) = {np.linalg.cond(A):.3g}")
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


# ------------------------------------------------------------ axis-pole analysis
def _block_split(A: np.ndarray, B: np.ndarray, C: np.ndarray, select) -> tuple[tuple, tuple]:
    """``G - D = G1 + G2`` with ``A1`` carrying the eigenvalues picked by ``select(re, im)``
    (ordered real Schur form, then the Sylvester equation ``T11 X - X T22 = -T12``)."""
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
    return (T[:k, :k], Bn[:k], Cn[:, :k]), (T[k:, k:], Bn[k:], Cn[:, k:])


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


def _axis_analysis(A: np.ndarray, B: np.ndarray, C: np.ndarray, pole_tol: float, rtol: float,
                   ev: np.ndarray | None = None) -> _Axis:
    """Split off the imaginary-axis poles and check definition 1.3 conditions 3-4."""
    n, m = B.shape
    if ev is None:
        ev = np.linalg.eigvals(A) if n else np.zeros(0, complex)
    on = np.abs(ev.real) <= pole_tol
    if not np.any(on):
        return _Axis((A, B, C), np.zeros(0), np.zeros((m, m)))
    exact_axis = bool(np.all(np.abs(ev[on].real) <= 1e3 * _EPS * max(1.0, float(np.linalg.norm(A, 2)))))
    try:
        (Aax, Bax, Cax), ns = _block_split(A, B, C, lambda re, im: abs(re) <= pole_tol)
        if Aax.shape[0] != int(np.sum(on)):
            raise np.linalg.LinAlgError("Schur reordering changed the axis count")
        (A0, B0, C0), (Aw, Bw, Cw) = _block_split(Aax, Bax, Cax,
                                                  lambda re, im: math.hypot(re, im) <= pole_tol)
    except (np.linalg.LinAlgError, ValueError) as exc:
        ax = _Axis((A, B, C), np.zeros(0), np.zeros((m, m)), status="marginal")
        ax.reasons.append(f"could not separate the imaginary-axis poles ({exc})")
        return ax
    ax = _Axis(ns, np.zeros(0), np.zeros((m, m)), exact_axis=exact_axis)
    scaleA = max(1.0, float(np.linalg.norm(A, 2)))
    # --- poles j w0, w0 > 0: semisimple with Hermitian PSD residue (definition 1.2/1.3, item 3)
    evw = np.linalg.eigvals(Aw) if Aw.size else np.zeros(0, complex)
    upper = np.sort_complex(evw[evw.imag > 0])
    clusters: list[list[complex]] = []
    for z in upper:
        if clusters and abs(z - clusters[-1][-1]) <= CLUSTER_RTOL * max(1.0, abs(z)) + 1e-7 * scaleA:
            clusters[-1].append(z)
        else:
            clusters.append([z])
    freqs = []
    for cl in clusters:
        w0 = float(np.mean([z.imag for z in cl]))
        k = len(cl)
        freqs.append(w0)
        Mw = Aw - 1j * w0 * np.eye(Aw.shape[0])
        U, s, Vh = np.linalg.svd(Mw)
        small = s[::-1]
        geo = int(np.sum(small <= 1e-6 * scaleA))
        if geo < k:
            gap = small[geo]
            clear = gap >= 1e-3 * scaleA
            c = Check(f"pole j{w0:.6g} simple", False if clear else None, float(gap), 1e-6 * scaleA,
                      f"eigenvalue j{w0:.6g} has algebraic multiplicity {k} but geometric "
                      f"multiplicity {geo}: a multiple pole on the imaginary axis is not NI")
            ax.checks.append(c)
            _worsen(ax, "fails" if clear else "marginal", c.detail)
            ax.witness.setdefault("pole", complex(1j * w0))
            continue
        V = Vh.conj().T[:, -k:]
        W = U[:, -k:]
        P = V @ np.linalg.solve(W.conj().T @ V, W.conj().T)
        K0 = 1j * (Cw @ P @ Bw)
        rsc = max(1.0, float(np.linalg.norm(Cw, 2) * np.linalg.norm(P, 2) * np.linalg.norm(Bw, 2)))
        tol = max(rtol, 1e3 * _EPS) * rsc * 10
        skew = float(np.linalg.norm(K0 - K0.conj().T, 2))
        lam = float(np.linalg.eigvalsh((K0 + K0.conj().T) / 2)[0])
        herm_ok = True if skew <= tol else (False if skew > 1e3 * tol else None)
        psd_ok = True if lam >= -tol else (False if lam < -1e3 * tol else None)
        ok = herm_ok if herm_ok is not True else psd_ok
        c = Check(f"residue at j{w0:.6g} Hermitian PSD", ok, {"skew": skew, "lambda_min": lam}, tol,
                  f"K0 = lim (s - j w0) j G(s) at w0 = {w0:.6g}: ||K0 - K0^*|| = {skew:.3g}, "
                  f"lambda_min(K0) = {lam:.3g} (definition 1.3, item 3)")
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
        sc0 = max(1.0, float(np.linalg.norm(C0, 2) * np.linalg.norm(B0, 2)))
        tol0 = max(rtol, 1e3 * _EPS) * sc0 * max(1.0, float(np.linalg.norm(A0, 2))) ** 2 * 10
        Mk = A0 @ A0
        worst = 0.0
        for _ in range(2, n0 + 1):
            worst = max(worst, float(np.linalg.norm(C0 @ Mk @ B0, 2)))
            Mk = Mk @ A0
        ok3 = True if worst <= tol0 else (False if worst > 1e3 * tol0 else None)
        c = Check("pole at 0 at most double", ok3, worst, tol0,
                  "lim_{s->0} s^k G(s) = 0 for k >= 3 (definition 1.3, item 4); largest "
                  f"||C0 A0^k B0||, k >= 2, is {worst:.3g}")
        ax.checks.append(c)
        if ok3 is not True:
            _worsen(ax, "fails" if ok3 is False else "marginal", c.detail)
        asym = float(np.linalg.norm(R0 - R0.T, 2))
        lam0 = float(np.linalg.eigvalsh((R0 + R0.T) / 2)[0])
        ok_s = True if asym <= tol0 else (False if asym > 1e3 * tol0 else None)
        ok_p = True if lam0 >= -tol0 else (False if lam0 < -1e3 * tol0 else None)
        ok4 = ok_s if ok_s is not True else ok_p
        c = Check("lim s^2 G(s) symmetric PSD", ok4, {"asym": asym, "lambda_min": lam0}, tol0,
                  f"R0 = lim s^2 G(s): ||R0 - R0^T|| = {asym:.3g}, lambda_min = {lam0:.3g} "
                  "(definition 1.3, item 4)")
        ax.checks.append(c)
        if ok4 is not True:
            _worsen(ax, "fails" if ok4 is False else "marginal", c.detail)
            ax.witness.setdefault("lim_s2G", _ro(R0))
        R1s = (R1 + R1.T) / 2
        ax.R1s = np.zeros_like(R1s) if np.linalg.norm(R1s, 2) <= tol0 else R1s
    return ax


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
        scale = (np.linalg.norm(G - self.Dsym[None], 2, axis=(1, 2)) + 2 * r1 / w
                 + self.err_scale / (w + self.a_norm))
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


def _analyse_frequency(A, B, C, D, R1s, pole_freqs, zero_rtol, rtol, pole_tol) -> _Freq:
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
    wr = fc * np.array([math.exp(0.2718281828), math.exp(-0.5772156649)])
    Hr, scr = fr.H(wr)
    svals = [np.linalg.svd(Hr[i] / scr[i], compute_uv=False) for i in range(2)]
    ranks = [int(np.sum(s > zero_rtol)) for s in svals]
    ambiguous = [int(np.sum((s > UNAMBIGUOUS_RTOL) & (s <= zero_rtol))) for s in svals]
    r = max(ranks)
    fr.rank_clear = not any(ambiguous)
    kernel = np.zeros((m, 0))
    kconst: bool | None = None
    if r < m:
        stack = np.vstack([np.vstack([(Hr[i] / scr[i]).real, (Hr[i] / scr[i]).imag]) for i in range(2)])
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
            notes.append(f"Phi has normal rank {r} < {m}; H = T H_r T^T with a constant kernel "
                         f"of dimension {m - r} (verified on the state space)")
    if min(ranks) == m and any(ambiguous):
        notes.append("H nearly singular at a generic frequency")
    # --- zeros and candidates
    zeros = np.zeros(0, complex)
    if real is not None and (r == m or kconst) and r > 0:
        Az, Bz, Cz, Dz = real
        zeros = _finite_zeros(Az, Bz, Cz, Dz)
    wfloor = 1e-10 * max(1.0, float(np.linalg.norm(A, 2)) if A.size else 1.0)
    near = np.abs(zeros.real) <= AXIS_RHO * np.abs(zeros)
    cand = np.abs(zeros[near].imag)
    cand = cand[cand > wfloor]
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
            extra += [(k, (a + b) / 2), (k, a ** 0.75 * b ** 0.25), (k, a ** 0.25 * b ** 0.75)]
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
    is_pole = np.array([np.any(np.abs(pf - w) <= CLUSTER_RTOL * w) for w in cw], bool) if cw.size else \
        np.zeros(0, bool)
    sw = np.array([w for _, w in primary])
    ev_w = np.concatenate([sw, cw[~is_pole], cpts_a])
    lam, sc, _ = fr.lam(ev_w)
    ncp = cpts_a.size
    cl_lam, cl_sc = lam[ev_w.size - ncp:], sc[ev_w.size - ncp:]
    lam, sc = lam[: ev_w.size - ncp], sc[: ev_w.size - ncp]
    s_lam, s_sc = lam[: sw.size], sc[: sw.size]
    c_lam = np.full(cw.size, np.nan)
    c_sc = np.full(cw.size, np.nan)
    c_lam[~is_pole], c_sc[~is_pole] = lam[sw.size:], sc[sw.size:]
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
        candidates=_ro(cw), pole_frequencies=_ro(pf), samples=_ro(sw[order]), lambda_min=_ro(s_lam[order]),
        scale=_ro(s_sc[order]), interval=_ro(np.array(s_int)[order], int), edges=_ro(edges),
        candidate_lambda_min=_ro(c_lam), candidate_scale=_ro(c_sc), zeros=_ro(zeros, complex),
        pencil=kind if (r == m or kconst) else "singular", normal_rank=r, m=m, kernel=_ro(kernel),
        kernel_constant=kconst, zero_rtol=float(zero_rtol), positive_below=float(w_lo),
        positive_above=float(w_hi), cluster_points=_ro(cpts_a), cluster_lambda_min=_ro(cl_lam),
        cluster_scale=_ro(cl_sc), notes=tuple(notes))
    return fr


def _asymptotic_bounds(A, B, C, R1s, T, kind, zero_rtol) -> tuple[float, float]:
    """Frequencies below/above which ``H(w) > 0`` follows from the expansions of ni-theory 1.4.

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
        small = (float(np.linalg.norm(L0, 2)) <= UNAMBIGUOUS_RTOL * max(sc0, 1e-300) and
                 float(np.linalg.norm(M1 - M1.T, 2)) <= UNAMBIGUOUS_RTOL * float(np.linalg.norm(CA, 2)) * bn)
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
        return bool(np.linalg.norm(Dsk @ N) <= rtol * max(1.0, np.linalg.norm(Dsk)) and
                    np.linalg.norm(R1s @ N) <= rtol * max(1.0, np.linalg.norm(R1s)))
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
    A, B, C, D = (np.array(x) for x in (mn.A, mn.B, mn.C, mn.D))
    pole_tol = rtol * max(1.0, float(np.linalg.norm(A, 2)) if A.size else 1.0)
    ax = _axis_analysis(A, B, C, pole_tol, rtol)
    if ax.status == "ok":
        An, Bn, Cn = ax.ns
        return _analyse_frequency(An, Bn, Cn, D, ax.R1s, ax.pole_freqs, zero_rtol, rtol, pole_tol).crossings
    ev = np.linalg.eigvals(A) if A.size else np.zeros(0)
    on = (np.abs(ev.real) <= pole_tol) & (np.abs(ev.imag) > pole_tol)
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
        default ``1e-9``), and the common ``realization``, ``rtol``, ``minreal_tol``.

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


class _Run:
    """One certification (kept as an object so that the steps share their data)."""

    def __init__(self, prep, zero_rtol: float, rtol: float | None) -> None:
        self.prep = prep
        self.prop = prep.prop
        self.zero_rtol = zero_rtol
        self.rtol = DEFAULT_RTOL if rtol is None else float(rtol)
        mn = prep.minimal
        self.A, self.B, self.C, self.D = (np.array(x) for x in (mn.A, mn.B, mn.C, mn.D))
        self.m = self.B.shape[1]
        self.pole_tol = self.rtol * max(1.0, float(np.linalg.norm(self.A, 2)) if self.A.size else 1.0)
        self.checks: list[Check] = list(prep.checks)
        self.reasons: list[str] = []
        self.witness: dict = {}
        self._cand_recheck = np.zeros(0)
        self._ssni_status = "holds"

    # -------------------------------------------------------------- utilities
    def cert(self, verdict: str) -> Certificate:
        if verdict == "holds" and self.prep.marginal is not None:
            verdict = "inconclusive"
            self.reasons.append(f"precondition marginal: {self.prep.marginal.detail}")
        if verdict == "holds" and any(c.passed is not True for c in self.checks):
            verdict = "inconclusive"
        return Certificate(self.prop, verdict, "spectral", witness=self.witness, checks=tuple(self.checks),
                           reasons=tuple(self.reasons), system=dict(self.prep.info))

    def recheck(self, w: float) -> tuple[float, float, np.ndarray]:
        """``lambda_min`` of ``H(w)`` re-evaluated on the user's realization by freqresp."""
        G = freqresp(self.prep.original, [w])[0]
        H = 1j * (G - G.conj().T)
        H = (H + H.conj().T) / 2
        ev, evec = np.linalg.eigh(H)
        sc = float(np.linalg.norm(G - (self.D + self.D.T) / 2, 2))
        if self.A.size:
            cb = float(np.linalg.norm(self.C, 2) * np.linalg.norm(self.B, 2))
            sc += cb / (w + float(np.linalg.norm(self.A, 2)))
        return float(ev[0]), max(sc, 1e-300), evec[:, 0]

    # -------------------------------------------------------------- main
    def run(self) -> Certificate:
        prep = self.prep
        if prep.failed is not None:
            self.reasons.append(prep.failed.detail)
            if prep.failed.name == "D = D^T" and self.A.shape[0]:
                self._frequency_witness_only()
            return self.cert("fails")
        ev = np.linalg.eigvals(self.A) if self.A.size else np.zeros(0, complex)
        rhp = ev[ev.real > self.pole_tol]
        if rhp.size:
            z = complex(rhp[np.argmax(rhp.real)])
            self.checks.append(Check("no pole in Re s > 0", False, z, self.pole_tol,
                                     f"pole at {z:.6g} in the open right half plane"))
            self.reasons.append(f"unstable pole {z:.6g}")
            self.witness["pole"] = z
            return self.cert("fails")
        axis = ev[np.abs(ev.real) <= self.pole_tol]
        if self.prop in ("sni", "ssni"):
            if axis.size:
                z = complex(axis[np.argmax(axis.real)])
                unamb = abs(z.real) <= 1e3 * _EPS * max(1.0, float(np.linalg.norm(self.A, 2)))
                self.checks.append(Check("A Hurwitz", False if unamb else None, z.real, self.pole_tol,
                                         f"pole {z:.6g} on (or within tolerance of) the imaginary axis"))
                self.reasons.append(f"pole {z:.6g} on the imaginary axis: not strictly NI" if unamb else
                                    f"pole {z:.6g} within {self.pole_tol:.2g} of the imaginary axis")
                self.witness["pole"] = z
                return self.cert("fails" if unamb else "inconclusive")
            worst = float(ev.real.max()) if ev.size else -math.inf
            self.checks.append(Check("A Hurwitz", True, worst, self.pole_tol,
                                     "all poles in Re s < 0 (max Re shown)"))
            if self.prop == "ssni":
                self._ssni_status = self._ssni_limits()
                if self._ssni_status == "fails":
                    return self.cert("fails")
        ax = _axis_analysis(self.A, self.B, self.C, self.pole_tol, self.rtol, ev)
        self.checks.extend(ax.checks)
        if ax.status != "ok":
            self.reasons.extend(ax.reasons)
            self.witness.update(ax.witness)
            return self.cert("fails" if ax.status == "fails" else "inconclusive")
        An, Bn, Cn = ax.ns
        if self.prop == "lossless":
            return self._lossless(ax, An, Bn, Cn)
        fr = _analyse_frequency(An, Bn, Cn, self.D, ax.R1s, ax.pole_freqs, self.zero_rtol, self.rtol,
                                self.pole_tol)
        return self._decide(fr, ax)

    def _frequency_witness_only(self) -> None:
        try:
            ax = _axis_analysis(self.A, self.B, self.C, self.pole_tol, self.rtol)
            if ax.status != "ok":
                return
            An, Bn, Cn = ax.ns
            fr = _analyse_frequency(An, Bn, Cn, self.D, ax.R1s, ax.pole_freqs, self.zero_rtol, self.rtol,
                                    self.pole_tol)
        except Exception:  # noqa: BLE001 - the verdict is already decided; the witness is extra
            return
        self._violations(fr)

    # -------------------------------------------------------------- NI / SNI / SSNI
    def _decide(self, fr: _Freq, ax: _Axis) -> Certificate:
        cr = fr.crossings
        assert cr is not None
        self.witness["crossings"] = cr
        m, r = self.m, cr.normal_rank
        strict = self.prop in ("sni", "ssni")
        if r < m:
            if strict:
                clear = fr.rank_clear or bool(cr.kernel_constant)
                self.checks.append(Check("Phi full normal rank", False if clear else None, r, self.zero_rtol,
                                         f"H(w) is singular at generic frequencies (normal rank {r} < {m})"))
                self.reasons.append(f"Phi has deficient normal rank {r} < {m}: H(w) is singular for every w, "
                                    "so the system is not strictly NI")
                if cr.kernel.shape[1]:
                    self.witness["kernel"] = cr.kernel
                return self.cert("fails" if clear else "inconclusive")
            if not cr.kernel_constant:
                self.checks.append(Check("constant kernel of H", None, r, self.zero_rtol,
                                         "the kernel of H(w) varies with w"))
                self.reasons.append(f"Phi has deficient normal rank {r}<{m}; use method='lmi'")
                return self.cert("inconclusive")
            self.checks.append(Check("constant kernel of H", True, m - r, None,
                                     f"H(w) N = 0 identically for a constant {m}x{m - r} basis N; the test "
                                     f"runs on the compressed {r}x{r} H_r"))
            if r == 0:
                self.checks.append(Check("H identically zero", True, 0.0, None,
                                         "Phi(s) = 0 identically, so H(w) = 0 >= 0 for all w > 0"))
                self.reasons.append("H(w) = 0 for every w > 0 (verified on the state space) and the "
                                    "imaginary-axis pole conditions hold")
                return self.cert("holds")
        # negative samples refute NI (and SNI) whatever the candidate list
        if self._violations(fr):
            return self.cert("fails")
        margins = cr.interval_margins()
        mmin = float(np.min(margins)) if margins.size else math.inf
        self.witness["min_relative_lambda_min"] = mmin
        self.witness["tolerance"] = self.zero_rtol
        ok_int = mmin > self.zero_rtol
        self.checks.append(Check("H > 0 in every interval", True if ok_int else None, mmin, self.zero_rtol,
                                 f"{len(margins)} interval(s) between {cr.candidates.size} candidate(s); "
                                 "best lambda_min(H)/||G - D|| per interval, minimum shown"))
        if not ok_int:
            self.reasons.append(f"min over intervals of lambda_min(H)/||G(jw) - D|| = {mmin:.3g} is within "
                                f"the tolerance {self.zero_rtol:.2g} of zero")
            return self.cert("inconclusive")
        if not self._recheck_samples(fr):
            return self.cert("inconclusive")
        if not strict:
            if r < m:
                self.reasons.append("H = T H_r T^T with H_r > 0 in every interval: H >= 0 for all w > 0")
            else:
                self.reasons.append("H(w) > 0 at a sample of every interval between the candidate crossings, "
                                    "hence H(w) >= 0 for all w > 0 (inertia constant between crossings)")
            if ax.pole_freqs.size or ax.has_origin:
                self.reasons.append("imaginary-axis poles satisfy the residue conditions of definition 1.3")
            return self.cert("holds")
        verdict = self._strict_candidates(fr)
        if verdict == "holds" and self.prop == "ssni":
            verdict = self._ssni_status
            if verdict == "holds":
                self.reasons.append("both SSNI limits are positive definite")
        return self.cert(verdict)

    def _recheck_samples(self, fr: _Freq) -> bool:
        """Re-evaluate ``lambda_min(H)`` at every sample and candidate on the realization the user
        gave (``nisynth.lti.freqresp``, poles not split off) and redo the interval decision."""
        cr = fr.crossings
        assert cr is not None
        keep = ~np.isnan(cr.candidate_lambda_min)
        w = np.concatenate([cr.samples, cr.candidates[keep]])
        G = freqresp(self.prep.original, w)
        H = 1j * (G - np.conj(np.swapaxes(G, 1, 2)))
        H = (H + np.conj(np.swapaxes(H, 1, 2))) / 2
        if fr.T is not None:
            H = np.swapaxes(fr.T, 0, 1)[None] @ H @ fr.T[None]
        lam = np.linalg.eigvalsh(H)[:, 0]
        ref = np.concatenate([cr.lambda_min, cr.candidate_lambda_min[keep]])
        sc = np.concatenate([cr.scale, cr.candidate_scale[keep]])
        resid = float(np.max(np.abs(lam - ref) / sc)) if w.size else 0.0
        ns = cr.samples.size
        best = np.full(len(cr.edges) - 1, -np.inf)
        for k, v in zip(cr.interval, lam[:ns] / sc[:ns]):
            best[k] = max(best[k], v)
        best[cr.asymptotic()] = np.inf
        worst = float(best.min()) if best.size else math.inf
        ok = worst > self.zero_rtol
        crel = np.full(cr.candidates.size, np.nan)
        crel[keep] = lam[ns:] / sc[ns:]
        self._cand_recheck = crel
        self.witness["recheck_residual"] = resid
        self.checks.append(Check("re-check on the given realization", True if ok else None, worst,
                                 self.zero_rtol,
                                 f"H re-evaluated by freqresp at {w.size} frequencies on the realization "
                                 f"given; largest |change of lambda_min|/||G - D|| = {resid:.2g}"))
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
        pts += [(float(w), min(max(int(np.searchsorted(edges, w)) - 1, 0), len(edges) - 2))
                for w in cr.cluster_points[kneg]]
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
                res = minimize_scalar(lambda u: float(fr.lam(np.array([math.exp(u)]))[0][0]),
                                      bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
                if res.success and float(res.fun) < lbest:
                    wbest, lbest = float(math.exp(res.x)), float(res.fun)
            lr, sc, vec = self.recheck(wbest)
            found.append((wbest, lr, sc, vec))
        found = [f for f in found if f[1] < -self.zero_rtol * f[2]]
        if not found:
            return False
        found.sort(key=lambda f: f[1] / f[2])
        w, lr, sc, vec = found[0]
        self.witness.update({"omega": w, "lambda_min": lr, "eigenvector": _ro(vec, complex),
                             "violations": [{"omega": f[0], "lambda_min": f[1]} for f in found]})
        for f in found:
            self.checks.append(Check(f"H({f[0]:.6g}) >= 0", False, f[1], self.zero_rtol * f[2],
                                     f"lambda_min(j[G(jw) - G(jw)^*]) = {f[1]:.6g} at w = {f[0]:.6g}, "
                                     "re-evaluated with nisynth.lti.freqresp"))
        self.reasons.append(f"H(w) has a negative eigenvalue {lr:.6g} at w = {w:.6g} rad/s"
                            + (f" ({len(found)} violating intervals)" if len(found) > 1 else ""))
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
            self.checks.append(Check("H > 0 at candidates", True, val, self.zero_rtol,
                                     f"no imaginary-axis zero of Phi besides s = 0 ({cr.candidates.size} "
                                     "candidates checked)"))
            self.reasons.append("H(w) > 0 at every sample and candidate, A Hurwitz, Phi of full normal rank: "
                                "strictly NI")
            return "holds"
        for i in bad:
            wc = float(cr.candidates[i])
            lo, hi = math.log(wc * (1 - 1e-4)), math.log(wc * (1 + 1e-4))
            res = minimize_scalar(lambda u: abs(float(fr.lam(np.array([math.exp(u)]))[0][0])),
                                  bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
            ws = float(math.exp(res.x)) if res.success else wc
            lam, sc, vec = self.recheck(ws)
            rel = abs(lam) / sc
            z = fr.zeros
            near = (np.abs(z.real) <= AXIS_ON_RTOL * np.abs(z)) & (np.abs(np.abs(z.imag) - ws) <= 1e-5 * ws)
            on_axis = z[near]
            if rel < UNAMBIGUOUS_RTOL and on_axis.size:
                self.witness.update({"omega": ws, "lambda_min": lam, "eigenvector": _ro(vec, complex),
                                     "zero": complex(on_axis[0])})
                self.checks.append(Check("H > 0 at candidates", False, lam, UNAMBIGUOUS_RTOL * sc,
                                         f"H({ws:.9g}) is singular (|lambda_min|/||G - D|| = {rel:.2g}) and "
                                         f"the pencil has the zero {complex(on_axis[0]):.6g} on the axis"))
                self.reasons.append(f"Phi has a zero on the imaginary axis at w = {ws:.9g}: H touches zero, "
                                    "so the system is NI at best, not strictly NI")
                return "fails"
        self.checks.append(Check("H > 0 at candidates", None, float(np.nanmin(crel)), self.zero_rtol,
                                 "lambda_min(H) within tolerance of zero at a candidate crossing"))
        self.reasons.append("H(w) is nearly singular at a candidate frequency; cannot separate a touching "
                            "zero from a small positive margin")
        return "inconclusive"

    def _ssni_limits(self) -> str:
        """SSNI = SNI + ``CB + B^T C^T > 0`` + ``C A^{-2} B + (.)^T > 0`` (ni-theory 1.4); a limit
        that is singular to rounding or indefinite fails, one within tolerance is marginal."""
        A, B, C = self.A, self.B, self.C
        R1 = C @ B + (C @ B).T
        X = np.linalg.solve(A, B)
        Y = np.linalg.solve(A.T, C.T).T
        R0 = Y @ X
        R0 = R0 + R0.T
        verdict = "holds"
        for name, M, sc, what in (
                ("CB + B^T C^T > 0", R1, float(np.linalg.norm(C, 2) * np.linalg.norm(B, 2)),
                 "lim w H(w) as w -> inf"),
                ("C A^-2 B + (C A^-2 B)^T > 0", R0, float(np.linalg.norm(Y, 2) * np.linalg.norm(X, 2)),
                 "lim H(w)/w as w -> 0")):
            lam = float(np.linalg.eigvalsh(M)[0])
            sc = max(sc, 1e-300)
            if lam > self.zero_rtol * sc:
                ok = True
            elif lam < -self.zero_rtol * sc or abs(lam) <= UNAMBIGUOUS_RTOL * sc:
                ok = False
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
            self.checks.append(Check("all poles on the imaginary axis", False, z, self.pole_tol,
                                     f"pole {z:.6g} off the axis; ||H({w:.6g})|| = {size:.3g}"))
            self.reasons.append(f"pole {z:.6g} is not on the imaginary axis, so H is not identically zero")
            return self.cert("fails")
        r1 = float(np.linalg.norm(ax.R1s, 2))
        if r1 > 0:
            self.checks.append(Check("H = 0", False, 2 * r1, None,
                                     "the origin pole contributes (R1 + R1^T)/w != 0 to H"))
            self.reasons.append(f"H(w) = (R1 + R1^T)/w with ||R1 + R1^T|| = {2 * r1:.3g}: not lossless")
            self.witness["R1_sym"] = _ro(ax.R1s)
            return self.cert("fails")
        # re-check H == 0 between the pole frequencies on the user's realization
        pf = np.concatenate([[0.0], ax.pole_freqs])
        ws = [math.sqrt(a * b) for a, b in zip(pf[1:-1], pf[2:])] if pf.size > 2 else []
        ws += [pf[-1] * 2 + 1.0, (pf[1] / 2) if pf.size > 1 else 0.5]
        worst = 0.0
        for w in ws:
            G = freqresp(self.prep.original, [w])[0]
            H = 1j * (G - G.conj().T)
            worst = max(worst, float(np.linalg.norm(H, 2)) / max(float(np.linalg.norm(G, 2)), 1e-300))
        ok = worst <= self.zero_rtol
        self.checks.append(Check("H = 0 between poles", True if ok else None, worst, self.zero_rtol,
                                 f"||H(w)||/||G(jw)|| at {len(ws)} frequencies between the poles"))
        if not ax.exact_axis:
            self.checks.append(Check("poles exactly on the axis", None, None, None,
                                     "some poles are only within tolerance of the imaginary axis"))
            self.reasons.append("poles within tolerance of, but not exactly on, the imaginary axis")
            return self.cert("inconclusive")
        self.witness["pole_frequencies"] = _ro(ax.pole_freqs)
        self.reasons.append("all poles on the imaginary axis with Hermitian PSD residues and H = 0")
        return self.cert("holds" if ok else "inconclusive")
