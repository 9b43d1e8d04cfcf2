"""The critical integral gain k* of the networked formation loop.

Setting (docs/theory.md §7.1-§7.5, paper eqs. (7)-(8)): agent i is
``G_i(s)`` (nominally ``1/s`` per axis), the controller is the negative feedback
``u = -k (C(s) ⊗ I)(L_M ⊗ I) y`` (error form ``u = -k C(s) L_M e``), so the loop is
``L_M ⊗ k C(s) G(s)``.

Homogeneous SISO case (``agents=None``, ``gains=None``, SISO ``C``)
    With ``L_M = V diag(lambda_i) V^T`` the loop decouples into the scalar loops
    ``lambda_i k C(s) G(s)`` (docs/theory.md §7.2); with ``C G = n/d`` the mode characteristic
    polynomials are ``d(s) + k lambda_i n(s)``. Let ``S = {g > 0 : d + g n Hurwitz}``. The
    networked loop is stable iff ``k lambda_i in S`` for every i. ``S`` is computed *exactly*:
    a root of ``d + g n`` is on the imaginary axis at ``s = jw`` (w > 0) iff ``x = w^2`` is a
    positive root of ``h(x) = d_o(x) n_e(x) - d_e(x) n_o(x)`` (``p(jw) = p_e(w^2) + j w p_o(w^2)``)
    and then ``g = -(d_e n_e + x d_o n_o)/(n_e^2 + x n_o^2)`` (docs/theory.md §7.3: for ``G = 1/s``
    these are the negative-real-axis crossings of ``C(jw)/(jw)``, ``Re C(jw) = 0``). The roots
    are isolated rigorously (python-flint / Arb, rational coefficients), the crossing gains
    enclosed in certified balls; the gains ``-d(0)/n(0)`` (root through the origin) and
    ``-lc(d)/lc(n)`` (root through infinity) are added. Between consecutive critical gains the
    root count in the right half plane is constant, so one exact Routh test (rational arithmetic)
    at a rational gain strictly inside each interval decides the whole interval. Then
    ``k* = GM / lambda_max(L_M)`` where ``GM`` ends the stable interval of ``S`` starting at 0,
    with the ``lambda_max`` bracket giving the ``k*`` bracket. Which certificate bounds
    ``lambda_max`` from above is named in ``KStar.method`` and ``details["lambda_method"]``:
    a deterministic Cholesky / LDL^T proof for small and mid-sized networks, and for large
    ones the Lanczos bracket of :func:`nisynth.network.lanczos_lambda_max`, whose upper end
    rests on a randomized gap guard (``"rayleigh+lanczos-gap"``, or the looser
    ``"rayleigh+lanczos-kw"`` when the top eigenvalues cluster; probability ``>= 1 - delta``
    over its random start, ``details["lambda_detail"]``) or, for clustered spectra, on the
    deterministic Gershgorin bound; its lower end, hence the upper end of the k* bracket, is
    always proven (a Rayleigh quotient).

Heterogeneous case (``agents=[...]``, per-agent ``gains``, or MIMO ``C``)
    The loop no longer decouples. The closed-loop state matrix is affine in k,
    ``A_cl(k) = A_0 + k E`` (built blockwise by :func:`closed_loop_matrices`), and
    ``k* = min{k > 0 : A_cl(k) has an eigenvalue on the imaginary axis}``. See
    :func:`kstar` for what is certified there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import flint
import numpy as np
import scipy.linalg as sla
import scipy.signal as ssig
import scipy.sparse as sp

from ..errors import ArgumentError, AssumptionError, ModelError, NetworkError, ShapeError
from ..freq import (
    ReturnRatio,
    certify_bracket,
    freq_range,
    loci_crossings,
    matrix_stability,
    newton_crossing,
    refine_locus,
)
from ..lti import LTISystem, as_system, freqresp
from ..lti import readonly as _ro
from ..poly import even_odd_fmpq, fmpq_poly_hi, fractions_hi, routh_column
from ..results import Result, to_jsonable
from ..tolerances import EPS

__all__ = [
    "KStar",
    "LMView",
    "ScalarStableSet",
    "as_lm",
    "closed_loop_matrices",
    "kstar",
    "loop_polynomials",
    "scalar_stable_set",
    "DENSE_EIG_MAX",
]

#: networks up to this size get a dense eigen-decomposition of L_M (all eigenvalues)
DENSE_EIG_MAX = 3000
#: a sparse L_M up to this size gets the dense lambda_max bracket (above: no densification)
_DENSE_LAM_MAX = 1000
_PREC = 160  # bits of the Arb computations


# =============================================================================== network view
@dataclass(frozen=True, eq=False)
class LMView:
    """Uniform read-only view of ``L_M`` for a :class:`nisynth.network.Network` or an array.

    Attributes
    ----------
    M : int
    LM : numpy.ndarray or None
        Dense ``L_M`` (``None`` when M is too large to densify).
    LM_sparse : scipy.sparse.csr_matrix
    lam : tuple
        ``(value, lo, hi, method)`` of ``lambda_max(L_M)`` with a certified bracket ``[lo, hi]``.
    network : object or None
        The Network, when one was given.
    """

    M: int
    LM: np.ndarray | None
    LM_sparse: Any
    lam: tuple[float, float, float, str]
    network: Any = None
    _cache: dict = field(default_factory=dict, repr=False)
    lam_detail: str = ""

    def eigenvalues(self) -> np.ndarray | None:
        """All eigenvalues (ascending) when affordable, else ``None``."""
        if "eig" not in self._cache:
            ev = None
            if self.network is not None and hasattr(self.network, "eigenvalues") and self.M <= DENSE_EIG_MAX:
                ev = np.sort(np.asarray(self.network.eigenvalues(), dtype=float))
            elif self.LM is not None or self.M <= DENSE_EIG_MAX:
                ev = np.linalg.eigvalsh(self.dense())
            self._cache["eig"] = None if ev is None else _ro(ev)
        return self._cache["eig"]

    def dense(self) -> np.ndarray:
        """Dense ``L_M`` (built from the sparse matrix on demand)."""
        if self.LM is not None:
            return self.LM
        if "dense" not in self._cache:
            self._cache["dense"] = _ro(self.LM_sparse.toarray())
        return self._cache["dense"]


def _lam_dense(LM: np.ndarray) -> tuple[float, float, float, str]:
    """``lambda_max`` of a dense symmetric matrix with a certified bracket.

    Lower end: Rayleigh quotient minus the residual norm of the computed eigenvector (some
    eigenvalue lies within ``||r||`` of the quotient). Upper end: ``hi I - L_M`` is shown
    positive definite by a Cholesky factorization, with ``hi`` padded by the Cholesky backward
    error ``(n+1) eps ||L_M||``.
    """
    w, V = np.linalg.eigh(LM)
    v = V[:, -1]
    theta = float(v @ LM @ v / (v @ v))
    r = float(np.linalg.norm(LM @ v - theta * v) / np.linalg.norm(v))
    nrm = float(np.abs(LM).sum(axis=1).max())
    pad = 4 * (LM.shape[0] + 1) * EPS * nrm
    lo = theta - r - pad
    hi = max(theta, float(w[-1])) + r + 2 * pad
    for _ in range(30):
        try:
            np.linalg.cholesky(hi * np.eye(LM.shape[0]) - LM)
            break
        except np.linalg.LinAlgError:
            hi += max(hi - lo, pad)
    else:  # pragma: no cover - impossible for a symmetric matrix
        hi = nrm
    return theta, lo, hi, "dense eigh + residual (lower) + Cholesky of hi*I - L_M (upper)"


def _lam_sparse(S: Any) -> tuple[float, float, float, str, str]:
    """``lambda_max`` of a large sparse ``L_M`` given as a matrix, with a bracket.

    :func:`nisynth.network.extreme_bound` (``method="auto"``): the sparse LDL^T inertia proof
    of ``hi I - L_M > 0`` up to ``nisynth.network.LDL_AUTO_MAX`` agents, above that the
    Lanczos bracket (a proven Rayleigh lower bound and block-residual upper bound whose gap
    condition is checked by a randomized Lanczos guard, valid with probability
    ``>= 1 - LANCZOS_DELTA``), falling back to LDL^T (up to
    ``nisynth.network.LDL_FALLBACK_MAX`` agents) or to the smaller of Gershgorin's and the
    guard's probabilistic bound when the guard cannot resolve the gap. ``L_M`` is positive
    semidefinite here because :func:`_check_array_assumptions` verified non-positive
    off-diagonal entries and non-negative row sums (diagonal dominance), as the Lanczos guard
    requires.
    Returns ``(value, lo, hi, method, detail)``.
    """
    from ..network import extreme_bound

    eb = extreme_bound(S, True, "auto")
    return float(eb.value), float(eb.lo), float(eb.hi), str(eb.method), str(eb.detail)


def as_lm(net: Any) -> LMView:
    """Adapter: a ``Network`` (``.LM``, ``.LM_sparse``, ``.lambda_max()``, ``.check()``) or a plain
    symmetric array-like ``L_M``.

    For an array, Assumption 1 is checked on the matrix itself: symmetric, non-positive
    off-diagonal entries (non-negative weights), non-negative row sums (pinning gains
    ``p_i = sum_j (L_M)_ij >= 0``) and every agent connected to a pinned agent (equivalently
    ``L_M > 0``; the same reading as ``Network.check``: connected once the leader is added).

    Raises
    ------
    AssumptionError, ShapeError, NetworkError
    """
    if isinstance(net, LMView):
        return net
    if hasattr(type(net), "lambda_max") and hasattr(type(net), "LM_sparse"):
        # a Network (checked on the class: reading .LM would densify a large network)
        if hasattr(net, "check"):
            net.check()  # Assumption 1 (connected components, cached on the Network)
        eb = net.lambda_max()  # cached on the Network: one eigen-solve per Network
        lam = (float(eb.value), float(eb.lo), float(eb.hi), str(getattr(eb, "method", "network")))
        return LMView(int(net.M), None, net.LM_sparse, lam, net, lam_detail=str(getattr(eb, "detail", "")))
    if sp.issparse(net):
        S = sp.csr_matrix(net, dtype=float)
        _check_array_assumptions(S)
        M = S.shape[0]
        if M <= _DENSE_LAM_MAX:
            D = _ro(S.toarray())
            return LMView(M, D, S, _lam_dense(D))
        *lam, detail = _lam_sparse(S)
        return LMView(M, None, S, tuple(lam), lam_detail=detail)
    try:
        D = np.array(net, dtype=float)
    except (TypeError, ValueError) as exc:
        raise NetworkError(
            f"net must be a Network or a symmetric matrix L_M; got {type(net).__name__} ({exc})"
        ) from exc
    if D.ndim != 2 or D.shape[0] != D.shape[1] or D.shape[0] == 0:
        raise ShapeError(f"L_M must be a non-empty square matrix, got shape {D.shape}")
    S = sp.csr_matrix(D)
    _check_array_assumptions(S)
    return LMView(D.shape[0], _ro(D), S, _lam_dense(D))


def _check_array_assumptions(S: Any) -> None:
    M = S.shape[0]
    if S.shape != (M, M):
        raise ShapeError(f"L_M must be square, got shape {S.shape}")
    data = S.data if sp.issparse(S) else np.asarray(S)
    if not np.all(np.isfinite(data)):
        raise NetworkError("L_M has a non-finite entry")
    scale = max(1.0, float(abs(S).max()))
    asym = abs(S - S.T)
    if asym.nnz and float(asym.max()) > 1e-12 * scale:
        i, j = (int(t[0]) for t in asym.nonzero())
        raise AssumptionError(
            f"L_M is not symmetric (entry ({i},{j}) = {S[i, j]} vs ({j},{i}) = "
            f"{S[j, i]}): Assumption 1 needs an undirected graph"
        )
    off = sp.triu(S, k=1).tocoo()
    if off.nnz and float(off.data.max()) > 0:
        k = int(np.argmax(off.data))
        raise AssumptionError(
            f"L_M has a positive off-diagonal entry ({off.row[k]},{off.col[k]}) = "
            f"{off.data[k]}: a negative edge weight breaks Assumption 1"
        )
    rows = np.asarray(S.sum(axis=1)).ravel()
    if np.any(rows < -1e-12 * scale):
        i = int(np.argmin(rows))
        raise AssumptionError(
            f"row {i} of L_M sums to {rows[i]} < 0: a negative pinning gain breaks Assumption 1"
        )
    if not np.any(rows > 1e-12 * scale):
        raise AssumptionError(
            "no agent is pinned (every row of L_M sums to 0): Assumption 1 needs at least one p_i > 0"
        )
    import scipy.sparse.csgraph as csg

    ncomp, lab = csg.connected_components(abs(S) > 0, directed=False)
    if ncomp > 1:
        pinned = rows > 1e-12 * scale
        bad = [c for c in range(ncomp) if not np.any(pinned[lab == c])]
        if bad:
            agents = np.nonzero(lab == bad[0])[0].tolist()
            raise AssumptionError(
                f"agents {agents[:10]} cannot reach a pinned agent (their component of "
                "the graph of L_M has no p_i > 0, so L_M is singular): Assumption 1 "
                "needs every agent connected to a pinned agent"
            )


# ============================================================================ polynomials
def rational_coefficients(sys: LTISystem) -> tuple[list[Fraction], list[Fraction], bool]:
    """``(num, den)`` as Fractions (highest power first) and whether they are the user's exact
    coefficients. State-space input goes through ``ss2tf`` (``den = det(sI - A)``, so hidden
    modes stay in the characteristic polynomial)."""
    if not sys.is_siso:
        raise ModelError(f"a SISO model is required here, got {sys.p} x {sys.m}")
    if sys.rational is not None:
        num, den = sys.rational
        return list(num), list(den), sys.rational_source == "exact"
    if sys.n == 0:
        return [Fraction(float(sys.D[0, 0]))], [Fraction(1)], False
    n, d = ssig.ss2tf(np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D))
    return [Fraction(float(c)) for c in np.atleast_2d(n)[0]], [Fraction(float(c)) for c in d], False


def loop_polynomials(C: Any, agent: Any = None) -> tuple[list[Fraction], list[Fraction], bool]:
    """Numerator and denominator (Fractions, highest power first) of the scalar loop
    ``C(s) G(s)`` with ``G = 1/s`` by default; the characteristic polynomial of a mode with
    gain g is ``den + g num`` (products of the given polynomials, no cancellation, so the
    internal modes of both blocks are kept). The flag tells whether all coefficients were exact."""
    cs = as_system(C)
    nc, dc, exc = rational_coefficients(cs)
    if agent is None:
        na, da, exa = [Fraction(1)], [Fraction(1), Fraction(0)], True
    else:
        na, da, exa = rational_coefficients(as_system(agent))
    num = fmpq_poly_hi(nc) * fmpq_poly_hi(na)
    den = fmpq_poly_hi(dc) * fmpq_poly_hi(da)
    return list(fractions_hi(num)), list(fractions_hi(den)), exc and exa


def hurwitz_exact(coeffs: list[Fraction]) -> bool:
    """Exact Routh test (rational arithmetic): ``True`` iff every root has ``Re < 0``.

    A Hurwitz polynomial has positive coefficients (after normalising the leading one) and a
    regular Routh array whose first-column entries are all positive (they are ratios of
    consecutive Hurwitz determinants); any zero or sign change means a root in the closed
    right half plane."""
    c = list(coeffs)
    while len(c) > 1 and c[0] == 0:
        c.pop(0)
    if len(c) == 1:
        return c[0] != 0
    if c[0] < 0:
        c = [-x for x in c]
    if any(x <= 0 for x in c):
        return False
    col = routh_column(c)
    return len(col) == len(c) and all(v > 0 for v in col)


# ========================================================================= scalar stable set
@dataclass(frozen=True)
class ScalarStableSet:
    """The exact stable gain set ``S = {g > 0 : den + g num Hurwitz}`` of a scalar loop.

    Attributes
    ----------
    intervals : tuple of (float, float)
        Open stable intervals, ascending (``math.inf`` allowed as the right end).
    critical : tuple of (float, float, float, float)
        Every critical gain ``(g, omega, g_lo, g_hi)``: an imaginary-axis root ``j omega``
        (``omega = 0``: through the origin, ``math.inf``: through infinity), with a certified
        enclosure ``[g_lo, g_hi]`` of g.
    gm : float
        Right end of the stable interval starting at 0 (``0.0`` if small gains are unstable,
        ``math.inf`` if no crossing ends it).
    gm_bracket : (float, float)
    omega : float
        Frequency of the crossing at ``gm`` (``nan`` when ``gm`` is infinite or 0).
    exact : bool
        Coefficients were the user's exact rationals (else binary64 values taken exactly).
    fixed_modes : str
        Description of a common factor of ``num`` and ``den`` (closed-loop modes that no gain moves).
    """

    intervals: tuple[tuple[float, float], ...]
    critical: tuple[tuple[float, float, float, float], ...]
    gm: float
    gm_bracket: tuple[float, float]
    omega: float
    exact: bool
    fixed_modes: str = ""

    def contains(self, g: float | np.ndarray) -> np.ndarray:
        """Whether each g lies in S (open intervals)."""
        g = np.asarray(g, dtype=float)
        out = np.zeros(g.shape, dtype=bool)
        for a, b in self.intervals:
            out |= (g > a) & (g < b)
        return out


def _ball(x: flint.arb) -> tuple[float, float, float]:
    """Midpoint and an outward-rounded float enclosure of an Arb ball."""
    return (
        float(x.mid()),
        math.nextafter(float(x.lower()), -math.inf),
        math.nextafter(float(x.upper()), math.inf),
    )


def scalar_stable_set(num: list[Fraction], den: list[Fraction], *, exact: bool = True) -> ScalarStableSet:
    """Exact stable set of the gain g in ``den(s) + g num(s)`` (see the module docstring).

    Parameters
    ----------
    num, den : list of Fraction
        Loop numerator and denominator, highest power first.
    exact : bool
        Recorded in the result (whether the coefficients are the user's exact values).
    """
    n, d = fmpq_poly_hi(num), fmpq_poly_hi(den)
    if n.is_zero():
        raise ModelError("the loop numerator is identically zero (controller or agent is zero)")
    if d.is_zero():
        raise ModelError("the loop denominator is identically zero")
    old = flint.ctx.prec
    flint.ctx.prec = _PREC
    try:
        return _stable_set(n, d, exact)
    finally:
        flint.ctx.prec = old


def _stable_set(n: flint.fmpq_poly, d: flint.fmpq_poly, exact: bool) -> ScalarStableSet:
    c = n.gcd(d)
    fixed = ""
    fixed_ok = True
    if c.degree() > 0:
        fixed_ok = hurwitz_exact(list(fractions_hi(c)))
        fixed = (
            f"common factor of degree {c.degree()} of numerator and denominator: closed-loop "
            f"modes fixed for every gain, {'stable' if fixed_ok else 'NOT stable'}"
        )
        n, d = n // c, d // c
    ne, no = even_odd_fmpq(n)
    de, do = even_odd_fmpq(d)
    h = do * ne - de * no
    P = de * ne + flint.fmpq_poly([0, 1]) * do * no
    Q = ne * ne + flint.fmpq_poly([0, 1]) * no * no
    crit: list[tuple[float, float, float, float]] = []
    if not h.is_zero() and h.degree() > 0:
        # drop roots where n(jw) = 0 (Q = 0) or d(jw) = 0 (open-loop axis poles, g = 0)
        hs = h
        for bad in (Q, de * de + flint.fmpq_poly([0, 1]) * do * do):
            g_ = hs.gcd(bad)
            while g_.degree() > 0:
                hs = hs // g_
                g_ = hs.gcd(bad)
        sqf = hs // hs.gcd(hs.derivative()) if hs.degree() > 0 else hs
        if sqf.degree() > 0:
            Pa, Qa = flint.arb_poly(P), flint.arb_poly(Q)
            for root, _mult in sqf.complex_roots():
                if root.imag != 0:
                    continue
                x = root.real
                if not x > 0:
                    continue
                g = -Pa(x) / Qa(x)
                if g > 0:
                    gm_, glo, ghi = _ball(g)
                    crit.append((gm_, float(x.sqrt().mid()), glo, ghi))
                elif not g < 0:  # undecided sign at this precision: keep as a candidate
                    gm_, glo, ghi = _ball(g)
                    if ghi > 0:
                        crit.append((max(gm_, 0.0), float(x.sqrt().mid()), max(glo, 0.0), ghi))
    # root through the origin: d(0) + g n(0) = 0
    n0, d0 = n[0], d[0]
    if n0 != 0:
        g0 = -d0 / n0
        if g0 > 0:
            f = float(g0)
            crit.append((f, 0.0, math.nextafter(f, 0.0), math.nextafter(f, math.inf)))
    # degree drop (root through infinity)
    if n.degree() == d.degree():
        gi = -d[d.degree()] / n[n.degree()]
        if gi > 0:
            f = float(gi)
            crit.append((f, math.inf, math.nextafter(f, 0.0), math.nextafter(f, math.inf)))
    crit.sort(key=lambda t: t[0])
    # merge overlapping balls
    merged: list[tuple[float, float, float, float]] = []
    for t in crit:
        if merged and t[2] <= merged[-1][3]:
            a = merged[-1]
            merged[-1] = (a[0], a[1], min(a[2], t[2]), max(a[3], t[3]))
        else:
            merged.append(t)
    edges = [0.0] + [t[0] for t in merged] + [math.inf]
    stable_flags = []
    for i in range(len(edges) - 1):
        if i == 0:
            rep = Fraction(merged[0][2]) / 2 if merged else Fraction(1)
        elif i == len(edges) - 2:
            rep = Fraction(merged[-1][3]) * 2 + 1
        else:
            rep = (Fraction(merged[i - 1][3]) + Fraction(merged[i][2])) / 2
        if rep <= 0:
            rep = Fraction(merged[i][2]) / 2 if merged and merged[i][2] > 0 else Fraction(1, 10**12)
        poly = d + n * flint.fmpq(rep.numerator, rep.denominator)
        stable_flags.append(fixed_ok and hurwitz_exact(list(fractions_hi(poly))))
    intervals = tuple((edges[i], edges[i + 1]) for i in range(len(edges) - 1) if stable_flags[i])
    if stable_flags and stable_flags[0]:
        if merged:
            gm, gmb, om = merged[0][0], (merged[0][2], merged[0][3]), merged[0][1]
        else:
            gm, gmb, om = math.inf, (math.inf, math.inf), math.nan
    else:
        gm, gmb, om = 0.0, (0.0, 0.0), math.nan
    return ScalarStableSet(intervals, tuple(merged), gm, gmb, om, exact, fixed)


def _k_intervals(S: ScalarStableSet, lams: np.ndarray) -> tuple[tuple[float, float], ...]:
    """``{k > 0 : k lambda_i in S for all i}`` as a union of open intervals."""
    cur = [(0.0, math.inf)]
    for lam in np.unique(np.round(lams, 14)):
        if lam <= 0:
            continue
        mine = [(a / lam, b / lam) for a, b in S.intervals]
        nxt = []
        for a, b in cur:
            for c, e in mine:
                lo, hi = max(a, c), min(b, e)
                if hi > lo:
                    nxt.append((lo, hi))
        cur = nxt
        if not cur:
            break
    return tuple(cur)


# =================================================================================== result
@dataclass(frozen=True)
class KStar(Result):
    """The critical gain k* and the stable gain set.

    Attributes
    ----------
    value : float
        ``k*`` (``math.inf`` when no finite gain destabilizes; ``0.0`` when small gains are
        already unstable).
    omega : float
        Frequency (rad/s) of the imaginary-axis closed-loop pole pair at ``k*``.
    mode : float
        Critical Laplacian eigenvalue (``lambda_max(L_M)`` in the homogeneous case; ``nan`` in
        the heterogeneous case).
    method : str
    bracket : (float, float)
        Enclosure of k*: proven, except that in the homogeneous case with
        ``details["lambda_method"] == "rayleigh+lanczos-gap"`` its lower end holds with the
        guard's probability (``details["lambda_detail"]``).
    intervals : tuple of (float, float)
        All stable k intervals found (``k*`` ends the first one).
    warnings : tuple of str
    gain_margin : float
        ``GM`` of the scalar loop (homogeneous case), else ``nan``.
    details : dict
        Method-specific evidence (critical gains, ``lambda_max`` bracket, checks).
    """

    value: float
    omega: float
    mode: float
    method: str
    bracket: tuple[float, float]
    intervals: tuple[tuple[float, float], ...] = ()
    warnings: tuple[str, ...] = ()
    gain_margin: float = math.nan
    details: dict = field(default_factory=dict)

    def __float__(self) -> float:
        return float(self.value)

    def to_dict(self) -> dict:
        """The result as a JSON-ready dict (one key per attribute).

        Returns
        -------
        dict
        """
        return to_jsonable(
            {
                "value": self.value,
                "omega": self.omega,
                "mode": self.mode,
                "method": self.method,
                "bracket": list(self.bracket),
                "intervals": [list(t) for t in self.intervals],
                "warnings": list(self.warnings),
                "gain_margin": self.gain_margin,
                "details": self.details,
            }
        )

    def explain(self) -> str:
        """A plain-text summary: ``k*`` with its certified bracket, the critical frequency and mode,
        the gain margin, the stable gain intervals and the warnings.

        Returns
        -------
        str
            Several lines of text.
        """
        lines = [
            f"k* = {self.value:.10g}  (certified bracket [{self.bracket[0]:.12g}, "
            f"{self.bracket[1]:.12g}]; method: {self.method})"
        ]
        if math.isfinite(self.value) and self.value > 0:
            lines.append(
                f"  at k = k* a closed-loop pole pair sits at +-j{self.omega:.10g} rad/s; "
                f"the loop is stable for 0 < k < k* (open at k*)"
            )
        if not math.isnan(self.mode):
            lines.append(f"  critical Laplacian eigenvalue lambda = {self.mode:.10g}")
        if not math.isnan(self.gain_margin):
            lines.append(f"  gain margin of the scalar loop: GM = {self.gain_margin:.10g}")
        if len(self.intervals) > 1:
            lines.append(
                "  the stable gain set is a union of intervals: "
                + ", ".join(f"({a:.6g}, {b:.6g})" for a, b in self.intervals)
            )
        for w in self.warnings:
            lines.append(f"  warning: {w}")
        return "\n".join(lines)


# ============================================================================ main function
def kstar(
    C: Any, net: Any, *, agent: Any = None, agents: Any = None, gains: Any = None, rtol: float = 1e-9
) -> KStar:
    """Critical gain ``k*`` of the networked loop ``u = -k C(s) L_M e`` (docs/theory.md §7.2).

    Parameters
    ----------
    C : model
        Controller (SISO, or m x m for m-dimensional agents). Anything ``as_system`` accepts.
    net : Network or array_like
        A :class:`nisynth.network.Network` or a symmetric ``L_M`` satisfying Assumption 1.
    agent : model, optional
        Homogeneous agent model (default ``1/s``), e.g. ``1/s + delta(s)``; scalar loop
        ``C(s) agent(s)``, solved exactly (module docstring).
    agents : sequence of models, optional
        One model per agent (heterogeneous case).
    gains : array_like, optional
        Per-agent gain multipliers ``g_i > 0``: the loop gain is ``k diag(g)``.
    rtol : float
        Relative width target of the certified bracket (heterogeneous case).

    Returns
    -------
    KStar

    Notes
    -----
    Homogeneous SISO case: exact (module docstring); the bracket combines the Arb enclosure of
    ``GM`` with the certified ``lambda_max`` bracket.

    Heterogeneous case: ``A_cl(k) = A_0 + k E`` (``nisynth.analysis.kstar.closed_loop_matrices``).
    What is certified:

    * ``k_hi`` is unstable: an eigenvalue of ``A_cl(k_hi)`` has ``Re > 10 e`` where
      ``e = eps ||A||_1 / s`` is LAPACK's first-order error bound (``s = |y^H x|`` for unit
      left/right eigenvectors).
    * ``k_lo`` is stable: every eigenvalue has ``Re < -10 e_j``.
    * ``k_hi / k_lo - 1 <= rtol`` (widened by factors of 10, with a warning, when the bounds do not
      allow it; "numerical only" is said when no width up to 5% certifies).

    These are first-order (asymptotic) bounds, not interval arithmetic. That no crossing occurs
    in ``(0, k_lo]`` is established numerically, not proven: candidate crossing gains come from
    (i) the real positive generalized eigenvalues of ``(A_0, -E)`` (a root through the origin)
    and (ii) the negative-real-axis crossings of the eigenvalue loci of the return ratio
    ``T(jw)`` (``-1/k`` is then an eigenvalue of ``T``): sign changes of ``Im lambda_j(w)`` along
    branches matched by an assignment on an adaptively bisected logarithmic grid (refined until
    the matching is unambiguous near the axis), Brent refinement of the first crossings and a
    Newton polish of ``Re lambda(A_cl(k)) = 0`` (inverse iteration, the final pencil check).
    The small-gain end (open-loop right-half-plane modes; stability at ``1e-7`` of the first
    candidate) and the spectral abscissa at 8 gains below the first candidate are checked; a
    crossing missed by the loci scan but seen by the abscissa is located by bisection (warned).
    Crossings above ``k_cap`` (``1e8`` over the loop scale, in ``details``) are not searched.
    """
    if not (isinstance(rtol, (int, float)) and 0 < rtol < 1):
        raise ArgumentError(f"rtol must be in (0, 1), got {rtol!r}")
    if agent is not None and agents is not None:
        raise ArgumentError("give either agent= (homogeneous) or agents= (one per agent), not both")
    view = as_lm(net)
    Cs = as_system(C, square=True)
    if agents is None and gains is None and Cs.is_siso:
        return _kstar_homogeneous(Cs, view, agent)
    M = view.M
    if agents is None:
        base = agent if agent is not None else _integrators(Cs.m)
        agents_sys = [as_system(base, square=True)] * M
    else:
        agents_list = list(agents)
        if len(agents_list) != M:
            raise ShapeError(f"agents has {len(agents_list)} models but the network has M = {M} agents")
        agents_sys = [as_system(a, square=True) for a in agents_list]
    g = _gains(gains, M)
    return _kstar_hetero(Cs, view, agents_sys, g, rtol)


def _integrators(m: int) -> LTISystem:
    return as_system((np.zeros((m, m)), np.eye(m), np.eye(m), np.zeros((m, m))))


def _gains(gains: Any, M: int) -> np.ndarray:
    if gains is None:
        return np.ones(M)
    g = np.asarray(gains, dtype=float).ravel()
    if g.size == 1:
        g = np.full(M, float(g[0]))
    if g.size != M:
        raise ShapeError(f"gains has {g.size} entries but the network has M = {M} agents")
    if not np.all(np.isfinite(g)) or np.any(g <= 0):
        i = int(np.argmax(~np.isfinite(g) | (g <= 0)))
        raise ArgumentError(
            f"gains[{i}] = {g[i]} must be finite and > 0 (a zero gain is an agent loss: use check_dic)"
        )
    return g


def _kstar_homogeneous(Cs: LTISystem, view: LMView, agent: Any) -> KStar:
    num, den, exact = loop_polynomials(Cs, agent)
    S = scalar_stable_set(num, den, exact=exact)
    lam, lam_lo, lam_hi, lam_method = view.lam
    warnings = []
    if not exact:
        warnings.append(
            "coefficients were binary64 values (taken exactly as rationals); the result "
            "is exact for those values"
        )
    if S.fixed_modes:
        warnings.append(S.fixed_modes)
    if S.gm == 0.0:
        warnings.append("the loop is unstable for small gains: k* = 0 (no stable interval starts at 0)")
    value = S.gm / lam if S.gm not in (0.0, math.inf) else S.gm
    if math.isfinite(value) and value > 0:
        bracket = (
            math.nextafter(S.gm_bracket[0] / lam_hi, 0.0),
            math.nextafter(S.gm_bracket[1] / lam_lo, math.inf),
        )
    else:
        bracket = (value, value)
    ev = None
    if not S.intervals:
        intervals: tuple[tuple[float, float], ...] = ()
    elif len(S.intervals) == 1 and S.intervals[0][0] == 0.0:
        intervals = ((0.0, S.intervals[0][1] / lam),)
    elif (ev := view.eigenvalues()) is not None:
        intervals = _k_intervals(S, ev)
    else:
        intervals = ((0.0, value),) if value > 0 else ()
        warnings.append(
            "the scalar stable set has several intervals but the network is too large "
            "for all eigenvalues; only the first k interval is reported"
        )
    agent_txt = "1/s" if agent is None else "given agent"
    details = {
        "lambda_max": lam,
        "lambda_bracket": [lam_lo, lam_hi],
        "lambda_method": lam_method,
        "lambda_detail": view.lam_detail,
        "scalar_intervals": [list(t) for t in S.intervals],
        "critical_gains": [list(t) for t in S.critical],
        "gm_bracket": list(S.gm_bracket),
        "agent": agent_txt,
        "loop_num": [str(c) for c in num],
        "loop_den": [str(c) for c in den],
    }
    return KStar(
        float(value),
        float(S.omega),
        float(lam),
        f"homogeneous-exact (Arb root isolation + exact Routh) / lambda_max bracket: {lam_method}"
        + (
            " (its upper end rests on a randomized gap guard: see details['lambda_detail'])"
            if "lanczos-gap" in lam_method or "lanczos-kw" in lam_method
            else ""
        ),
        (float(bracket[0]), float(bracket[1])),
        intervals,
        tuple(warnings),
        float(S.gm),
        details,
    )


# ======================================================================== heterogeneous
def closed_loop_matrices(
    C: Any, LM: Any, agents: list[Any], gains: Any = None, *, sparse: bool = False, allow_zero: bool = False
) -> tuple[Any, Any]:
    """``(A_0, E)`` with ``A_cl(k) = A_0 + k E`` for ``u_i = -k g_i C(s) [(L_M ⊗ I_m) y]_i``.

    State ordering: all agent states (agent by agent), then all controller states. With agent
    realizations ``(A_i, B_i, C_i, D_i)``, controller ``(A_c, B_c, C_c, D_c)``, ``G = diag(g) ⊗ I_m``
    and ``L = L_M ⊗ I_m``:

    * ``D_i = 0`` for all i: ``A_0 = [[A_x, 0], [B L C_x, A_C]]``,
      ``E = [[-B_x G D_c L C_x, -B_x G C_C], [0, 0]]``.
    * ``D_c = 0``: ``A_0 = [[A_x, 0], [B L C_x, A_C]]``, ``E = [[0, -B_x G C_C], [0, -B L D_x G C_C]]``.

    Both feedthroughs non-zero would be an algebraic loop that is not affine in k.
    ``allow_zero=True`` accepts zero gains (lost agents, :mod:`nisynth.analysis.dic`).
    """
    Cs = as_system(C, square=True)
    m = Cs.m
    L = sp.csr_matrix(LM) if sp.issparse(LM) else sp.csr_matrix(np.asarray(LM, dtype=float))
    M = L.shape[0]
    ags = [as_system(a, square=True) for a in agents]
    for i, a in enumerate(ags):
        if a.m != m:
            raise ShapeError(f"agents[{i}] has {a.m} inputs but the controller has {m}")
    if allow_zero and gains is not None:
        g = np.asarray(gains, dtype=float).ravel()
        if g.size != M or np.any(g < 0) or not np.all(np.isfinite(g)):
            raise ArgumentError(f"gains must be {M} finite values >= 0, got {gains!r}")
    else:
        g = _gains(gains, M)
    Ax = (
        sp.block_diag([sp.csr_matrix(a.A) for a in ags], format="csr")
        if any(a.n for a in ags)
        else sp.csr_matrix((0, 0))
    )
    Bx = sp.block_diag([sp.csr_matrix(a.B) if a.n else sp.csr_matrix((0, m)) for a in ags], format="csr")
    Cx = sp.block_diag([sp.csr_matrix(a.C) if a.n else sp.csr_matrix((m, 0)) for a in ags], format="csr")
    Dx = sp.block_diag([sp.csr_matrix(a.D) for a in ags], format="csr")
    I_M = sp.identity(M, format="csr")
    AC = sp.kron(I_M, sp.csr_matrix(Cs.A), format="csr")
    BC = sp.kron(I_M, sp.csr_matrix(Cs.B), format="csr")
    CC = sp.kron(I_M, sp.csr_matrix(Cs.C), format="csr")
    Dc = np.asarray(Cs.D)
    Lm = sp.kron(L, sp.identity(m), format="csr")
    G = sp.kron(sp.diags(g), sp.identity(m), format="csr")
    nx, nc = Ax.shape[0], AC.shape[0]
    has_dx = Dx.nnz > 0 and abs(Dx).max() > 0
    has_dc = bool(np.any(Dc != 0))
    if has_dx and has_dc:
        raise ModelError(
            "both an agent and the controller have a non-zero feedthrough D: the loop "
            "has an algebraic loop and A_cl(k) is not affine in k; make one strictly proper"
        )
    A0 = sp.bmat([[Ax, sp.csr_matrix((nx, nc))], [BC @ Lm @ Cx, AC]], format="csr")
    if has_dx:
        E = sp.bmat(
            [[sp.csr_matrix((nx, nx)), -Bx @ G @ CC], [sp.csr_matrix((nc, nx)), -BC @ Lm @ Dx @ G @ CC]],
            format="csr",
        )
    else:
        DC = sp.kron(I_M, sp.csr_matrix(Dc), format="csr")
        E = sp.bmat(
            [[-Bx @ G @ DC @ Lm @ Cx, -Bx @ G @ CC], [sp.csr_matrix((nc, nx)), sp.csr_matrix((nc, nc))]],
            format="csr",
        )
    if sparse:
        return A0, E
    return A0.toarray(), E.toarray()


def _kstar_hetero(Cs: LTISystem, view: LMView, agents: list[LTISystem], g: np.ndarray, rtol: float) -> KStar:
    M = view.M
    if M > 2000:
        raise ArgumentError(f"the heterogeneous k* uses dense eigenvalue problems; M = {M} > 2000")
    L = np.asarray(view.dense())
    A0, E = closed_loop_matrices(Cs, L, agents, g)
    warnings: list[str] = []
    cands: list[tuple[float, float, str]] = []
    # (i) roots through the origin: A0 + k E singular
    try:
        ev = sla.eigvals(A0, -E)
        for z in ev[np.isfinite(ev)]:
            if abs(z.imag) <= 1e-9 * max(abs(z), 1.0) and z.real > 0:
                cands.append((float(z.real), 0.0, "origin"))
    except (np.linalg.LinAlgError, ValueError):  # pragma: no cover
        warnings.append("generalized eigenvalues of (A_0, -E) failed; origin crossings not checked")
    # (ii) crossings at w > 0 from the return-ratio eigenvalue loci
    T = ReturnRatio(Cs, L, agents, g)
    lam_scale = float(np.max(np.abs(np.linalg.eigvals(np.diag(g) @ L))))
    try:
        c_mag = float(np.max(np.abs(freqresp(Cs, [0.0, 1.0, 10.0]))))
    except ModelError:
        c_mag = float(np.max(np.abs(freqresp(Cs, [0.5, 1.0, 10.0]))))
    k_cap = 1e8 / max(lam_scale * max(c_mag, 1e-12), 1e-300)
    wlo, whi, extra = freq_range(Cs, agents)
    loci, unresolved = loci_crossings(T, wlo, whi, extra, 1.0 / k_cap)
    if unresolved:
        warnings.append(
            f"{unresolved} frequency intervals of the loci scan stayed ambiguous at the "
            "refinement limit (branch matching)"
        )
    if loci:
        k_first = min(min((c[0] for c in cands), default=math.inf), loci[0][0])
        for c in loci:
            if c[0] > 1.05 * k_first:
                cands.append((c[0], c[1], "loci (unpolished)"))
                continue
            k0, w0 = refine_locus(T, c)
            kc, wcc, ok = newton_crossing(A0, E, k0, w0)
            if ok and kc > 0:
                cands.append((kc, wcc, "loci"))
            else:
                cands.append((k0, w0, "loci (not polished)"))
                warnings.append(
                    f"the loci crossing at w = {w0:.6g} (k ~ {k0:.6g}) did not polish "
                    "to an imaginary-axis pole of A_cl(k)"
                )
    # a "crossing" at a gain that is zero to rounding (relative to the loop's natural gain scale
    # k_cap / 1e8) is an open-loop mode at the origin -- e.g. the Jordan block of a double
    # integrator -- not a crossing
    k_zero = 1e-9 * k_cap / 1e8
    cands = [c for c in cands if c[0] > k_zero]
    cands.sort(key=lambda c: c[0])
    # ------------------------------------------------- cross-check with the spectral abscissa
    k_top = cands[0][0] if cands else k_cap
    details = {"n_states": int(A0.shape[0]), "k_cap": k_cap}
    # small gains: open-loop modes in the right half plane, or instability at k -> 0+
    a0 = np.linalg.eigvals(A0)
    k_small = k_top * 1e-7
    why = ""
    if np.max(a0.real) > 1e-9 * max(1.0, float(np.linalg.norm(A0, 1))):
        why = f"open-loop mode at {complex(a0[np.argmax(a0.real)]):.4g} in the right half plane"
    elif matrix_stability(A0 + k_small * E)[1] == "unstable":
        why = f"unstable already at k = {k_small:.3g}"
    if why:
        return KStar(
            0.0,
            math.nan,
            math.nan,
            "heterogeneous: unstable for small gains",
            (0.0, 0.0),
            (),
            tuple(warnings + [f"the loop is unstable for small gains ({why}): k* = 0"]),
            math.nan,
            details,
        )
    prev = k_small
    for ks in k_top * np.geomspace(1e-4, 1 - 1e-4, 8):
        _, status = matrix_stability(A0 + ks * E)
        if status != "stable":
            lo_k = prev
            kc = _bisect_crossing(A0, E, lo_k, ks)
            warnings.append(
                f"the loci scan missed a crossing; the spectral abscissa found one near k = {kc:.6g}"
            )
            w_ = np.linalg.eigvals(A0 + kc * E)
            cands.insert(0, (kc, float(abs(w_[np.argmax(w_.real)].imag)), "abscissa"))
            break
        prev = ks
    details.update({"frequency_range": [wlo, whi], "loci_evaluations": T.calls})
    if not cands:
        return KStar(
            math.inf,
            math.nan,
            math.nan,
            "heterogeneous: loci scan + spectral abscissa",
            (math.inf, math.inf),
            ((0.0, math.inf),),
            tuple(warnings + [f"no crossing found for k <= {k_cap:.3g} (search cap)"]),
            math.nan,
            details,
        )
    kc, wc, src = cands[0]
    k_lo, k_hi, cert_w = certify_bracket(A0, E, kc, rtol)
    warnings.extend(cert_w)
    crit = sorted({float(f"{c[0]:.9g}"): c for c in cands}.values(), key=lambda c: c[0])
    edges = [0.0] + [c[0] for c in crit[:4]] + ([math.inf] if len(crit) <= 4 else [])
    if len(crit) > 4:
        details["intervals_note"] = (
            f"{len(crit)} candidate crossing gains; stable intervals tested up to the 4th"
        )
    intervals = []
    for a, b in zip(edges[:-1], edges[1:]):
        rep = b / 2 if a == 0 else (a * 2 if not math.isfinite(b) else math.sqrt(a * b))
        if matrix_stability(A0 + rep * E)[1] == "stable":
            intervals.append((float(a), float(b)))
    details.update({"candidates": [[float(c[0]), float(c[1]), c[2]] for c in crit[:20]], "source": src})
    return KStar(
        float(kc),
        float(wc),
        math.nan,
        "heterogeneous: A_cl(k) = A_0 + kE; loci scan + Newton + certified eigenvalue bracket",
        (float(k_lo), float(k_hi)),
        tuple(intervals),
        tuple(warnings),
        math.nan,
        details,
    )


def _bisect_crossing(A0: np.ndarray, E: np.ndarray, lo: float, hi: float) -> float:
    for _ in range(100):
        mid = math.sqrt(lo * hi)
        if matrix_stability(A0 + mid * E)[1] == "stable":
            lo = mid
        else:
            hi = mid
        if hi / lo - 1 < 1e-12:
            break
    return hi
