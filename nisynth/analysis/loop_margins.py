"""Exact, grid-free stability margins of a continuous-time SISO loop.

For a proper real-rational loop ``L(s) = C (sI - A)^{-1} B + D`` (stable or not, integrators
allowed) this module finds *every* crossing of the Nyquist curve without a frequency grid and
without transfer-function polynomials (docs/numerics.md §6):

* **Real-axis (phase) crossings** are the imaginary-axis zeros of the para-odd function
  ``Phi(s) = L(s) - L(-s)``, since ``Phi(jw) = 2j Im L(jw)``. A realization of ``Phi`` is
  ``(blkdiag(A, -A), [B; B], [C, C], 0)`` (``L(-s)`` is realized by ``(-A, B, -C, D)``).
* **Unit-circle (gain) crossings** are the imaginary-axis zeros of ``1 - L(-s) L(s)``, since
  ``L(-jw) L(jw) = |L(jw)|^2``; the product is realized in series.
* Zeros of a realization ``(A, B, C, D)`` are the finite generalized eigenvalues of the
  Rosenbrock pencil ``[[A, B], [C, D]] - s [[I, 0], [0, 0]]`` (``scipy.linalg.eig``).

Every eigenvalue close to the imaginary axis is only a *candidate*: it is accepted after a sign
change of the scalar function ``sin arg L(jw)`` (phase) or ``log |L(jw)|`` (gain) has been
bracketed around it and the root polished with Brent's method to ``4 eps`` relative accuracy.
Spurious zeros (the zero of ``Phi`` at ``s = 0``, decoupling zeros of the non-minimal product
realizations, imaginary-axis poles of ``L``) fail this test and are discarded; tangential
contacts are accepted only when a local minimum of ``|f|`` with ``|f| <= rtol`` is found inside
the bracket.

The stability margin ``min_w |1 + L(jw)| = 1/||S||_inf`` is computed by the level-set
(Boyd-Balakrishnan / Bruinsma-Steinbuch) iteration on the realization of ``1 + L``: the
frequencies where ``|1 + L(jw)| = gamma`` are again imaginary-axis zeros of a product pencil.

The set of gains ``g > 0`` for which ``g L`` is stable in unity negative feedback is exact: the
closed-loop characteristic polynomial ``den + g num`` can only gain or lose right-half-plane
roots where ``g L(jw) = -1`` for some ``w`` in ``[0, inf]`` (or where ``1 + g D = 0`` and the
degree drops), so one eigenvalue test of ``A - g B (1 + g D)^{-1} C`` inside each interval
between consecutive critical gains decides the whole interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq, minimize_scalar

from .. import tolerances
from ..errors import ArgumentError, ModelError, NotSquareError
from ..lti import LTISystem, as_system, minreal, readonly
from ..results import Result, to_jsonable

__all__ = ["Crossing", "LoopMargins", "loop_margins"]

from ..tolerances import EPS as _EPS


# --------------------------------------------------------------------------- results
def fmt_value(x: float | None, unit: str = "", digits: int = 10) -> str:
    """A margin for people: ``-`` when absent, ``inf`` when unbounded, else ``digits`` significant
    digits followed by ``unit``."""
    if x is None:
        return "-"
    return ("inf" if math.isinf(x) else f"{x:.{digits}g}") + unit


@dataclass(frozen=True)
class Crossing:
    """One polished crossing of the Nyquist curve ``L(jw)``.

    Attributes
    ----------
    kind : {"real", "unit"}
        ``"real"``: ``Im L(jw) = 0`` (phase crossover when ``Re L < 0``); ``"unit"``:
        ``|L(jw)| = 1`` (gain crossover).
    w : float
        Frequency in rad/s (``0.0`` and ``math.inf`` for the end points of the curve).
    value : complex
        ``L(jw)`` at the polished frequency.
    residual : float
        ``|sin arg L(jw)|`` (real) or ``|log |L(jw)||`` (unit) at ``w``.
    estimate : float
        Imaginary part of the pencil eigenvalue the crossing was found from (``nan`` for end
        points).
    polish : {"brentq", "tangent", "endpoint"}
        How the crossing was confirmed: a bracketed sign change refined by Brent's method,
        a tangential contact (local minimum of ``|f|``), or an end point ``w = 0`` / ``w = inf``.
    """

    kind: str
    w: float
    value: complex
    residual: float
    estimate: float
    polish: str

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "w": to_jsonable(self.w),
            "value": to_jsonable(self.value),
            "residual": self.residual,
            "estimate": to_jsonable(self.estimate),
            "polish": self.polish,
        }


@dataclass(frozen=True)
class LoopMargins(Result):
    """Every classical margin of a SISO loop ``L`` in unity negative feedback.

    Attributes
    ----------
    gain_margins : tuple of float
        ``1/|L(jw)|`` at every phase crossover (``L(jw)`` real negative), ascending in ``w``;
        values below 1 are *lower* gain margins (gain reductions that destabilise).
    gm, w_gm : float, float or None
        Smallest gain margin ``>= 1`` (``math.inf`` and ``None`` if there is none).
    gm_lower, w_gm_lower : float, float or None
        Largest gain margin ``< 1`` (``0.0`` and ``None`` if there is none).
    phase_crossovers : tuple of float
        Frequencies with ``L(jw)`` real negative (``0.0`` / ``math.inf`` included when
        ``L(0) < 0`` / ``L(inf) < 0``).
    phase_crossover_values : tuple of float
        ``L(jw)`` at those frequencies.
    positive_real_crossings : tuple of float
        Frequencies ``w > 0`` with ``L(jw)`` real positive (relevant for negative gains).
    gain_crossovers : tuple of float
        Frequencies ``w > 0`` with ``|L(jw)| = 1``.
    phase_margins : tuple of float
        ``180 + arg L(jw)`` in degrees, wrapped to ``(-180, 180]``, one per gain crossover.
    pm, w_pm : float, float or None
        Phase margin of smallest magnitude (``math.inf`` / ``None`` without gain crossover).
    delay_margins : tuple of float
        Per gain crossover, the smallest delay ``tau > 0`` with ``arg L(jw) - w tau = -180 deg``
        (mod 360): ``tau = (pm + 2 pi k)/w``.
    dm, w_dm : float, float or None
        Smallest delay margin and its crossover.
    stability_margin, w_sm : float, float
        ``min_w |1 + L(jw)| = 1/||S||_inf`` (an L-infinity norm when the loop is unstable) and
        where it is attained (``math.inf`` for the limit ``w -> inf``).
    closed_loop_stable : bool
        All eigenvalues of ``A - B (1 + D)^{-1} C`` (minimal realization) have ``Re < 0``.
    closed_loop_poles : numpy.ndarray
        Those eigenvalues (read-only).
    open_loop_rhp_poles : int
        Number of poles of ``L`` with ``Re > 0``.
    stable_gain_intervals : tuple of (float, float)
        Open intervals of gains ``g > 0`` for which ``g L`` is stable in negative feedback.
    critical_gains : tuple of float
        Positive gains at which a closed-loop pole lies on the imaginary axis (or at infinity).
    crossings : tuple of Crossing
        Every polished crossing with its residual and pencil estimate.
    method : str
    warnings : tuple of str
    rtol : float
    """

    gain_margins: tuple[float, ...]
    gm: float
    w_gm: float | None
    gm_lower: float
    w_gm_lower: float | None
    phase_crossovers: tuple[float, ...]
    phase_crossover_values: tuple[float, ...]
    positive_real_crossings: tuple[float, ...]
    gain_crossovers: tuple[float, ...]
    phase_margins: tuple[float, ...]
    pm: float
    w_pm: float | None
    delay_margins: tuple[float, ...]
    dm: float
    w_dm: float | None
    stability_margin: float
    w_sm: float
    closed_loop_stable: bool
    closed_loop_poles: np.ndarray = field(repr=False)
    open_loop_rhp_poles: int
    stable_gain_intervals: tuple[tuple[float, float], ...]
    critical_gains: tuple[float, ...]
    crossings: tuple[Crossing, ...] = field(repr=False)
    method: str
    warnings: tuple[str, ...]
    rtol: float

    def to_dict(self) -> dict:
        """The margins as a JSON-ready dict (one key per attribute; arrays as lists).

        Returns
        -------
        dict
        """
        out = {}
        for name in self.__dataclass_fields__:
            out[name] = to_jsonable(getattr(self, name))
        return out

    def explain(self) -> str:
        """A plain-text summary: closed-loop stability, the gain, phase, delay and stability
        margins with their frequencies, the crossings and the stable gain intervals.

        Returns
        -------
        str
            Several lines of text.
        """

        def f(x: float | None, unit: str = "") -> str:
            return fmt_value(x, unit, 10)

        lines = [
            f"Loop margins ({self.method}); closed loop "
            f"{'stable' if self.closed_loop_stable else 'NOT stable'}, "
            f"{self.open_loop_rhp_poles} open-loop RHP pole(s)."
        ]
        lines.append(
            f"  gain margin   gm = {f(self.gm)} at w = {f(self.w_gm, ' rad/s')}; "
            f"lower gm = {f(self.gm_lower)} at w = {f(self.w_gm_lower, ' rad/s')}"
        )
        lines.append(f"  phase margin  pm = {f(self.pm, ' deg')} at w = {f(self.w_pm, ' rad/s')}")
        lines.append(f"  delay margin  dm = {f(self.dm, ' s')} at w = {f(self.w_dm, ' rad/s')}")
        lines.append(
            f"  stability margin min|1+L| = {f(self.stability_margin)} at w = {f(self.w_sm, ' rad/s')}"
        )
        lines.append(
            f"  {len(self.phase_crossovers)} phase crossover(s), "
            f"{len(self.positive_real_crossings)} positive-real crossing(s), "
            f"{len(self.gain_crossovers)} gain crossover(s)"
        )
        ivs = ", ".join(f"({f(a)}, {f(b)})" for a, b in self.stable_gain_intervals) or "none"
        lines.append(f"  stable gains g > 0: {ivs}")
        for w in self.warnings:
            lines.append(f"  warning: {w}")
        return "\n".join(lines)


# ---------------------------------------------------------------------- primitives
def _resp(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: float, w: np.ndarray) -> np.ndarray:
    """``L(j w_k)`` for a batch of frequencies (``inf`` at an imaginary-axis pole)."""
    w = np.atleast_1d(np.asarray(w, dtype=float))
    n = A.shape[0]
    if n == 0:
        return np.full(w.shape, complex(D))
    if w.size == 1:
        try:
            x = np.linalg.solve(1j * w[0] * np.eye(n) - A, B[:, 0])
            return np.array([C[0] @ x + D])
        except np.linalg.LinAlgError:
            return np.array([complex(math.inf, 0.0)])
    M = 1j * w[:, None, None] * np.eye(n)[None] - A[None]
    try:
        X = np.linalg.solve(M, np.broadcast_to(B.astype(complex), (w.size, n, 1)))
        return (C[None] @ X)[:, 0, 0] + D
    except np.linalg.LinAlgError:
        out = np.empty(w.size, complex)
        for i, wi in enumerate(w):
            try:
                out[i] = (C @ np.linalg.solve(1j * wi * np.eye(n) - A, B))[0, 0] + D
            except np.linalg.LinAlgError:
                out[i] = complex(math.inf, 0.0)
        return out


def _pencil_zeros(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Finite invariant zeros of ``(A, B, C, D)`` (SISO): generalized eigenvalues of the
    Rosenbrock pencil ``[[A, B], [C, D]] - s [[I, 0], [0, 0]]``."""
    n = A.shape[0]
    if n == 0:
        return np.zeros(0, complex)
    d = float(np.asarray(D).reshape(-1)[0])
    scale = max(1.0, np.linalg.norm(A, 1))
    if abs(d) > 1e-8 * max(1.0, np.linalg.norm(B) * np.linalg.norm(C) / scale):
        return np.linalg.eigvals(A - np.outer(B[:, 0], C[0, :]) / d)
    M = np.block([[A, B], [C, np.atleast_2d(d)]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    ab = sla.eig(M, N, right=False, homogeneous_eigvals=True)
    alpha, beta = ab[0], ab[1]
    finite = np.abs(beta) > 1e3 * _EPS * np.abs(alpha) / scale + 1e-300
    return alpha[finite] / beta[finite]


def _phi_realization(A, B, C):
    """Realization of ``L(s) - L(-s)`` (D cancels)."""
    n = A.shape[0]
    Z = np.zeros((n, n))
    return (np.block([[A, Z], [Z, -A]]), np.vstack([B, B]), np.hstack([C, C]), np.zeros((1, 1)))


def _unit_realization(A, B, C, d):
    """Realization of ``1 - L(-s) L(s)`` (series connection of L(s) then L(-s))."""
    n = A.shape[0]
    Ap = np.block([[A, np.zeros((n, n))], [B @ C, -A]])
    Bp = np.vstack([B, B * d])
    Cp = np.hstack([d * C, -C])
    return Ap, Bp, -Cp, np.array([[1.0 - d * d]])


def _candidates(zeros: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Imaginary parts (> 0) and real parts of the eigenvalues near the imaginary axis."""
    z = zeros[np.isfinite(zeros)]
    keep = (z.imag > 0) & (np.abs(z.real) <= tolerances.get("margins.axis_rtol") * np.abs(z))
    order = np.argsort(z.imag[keep])
    return z.imag[keep][order], z.real[keep][order]


def _confirm(fun, wc: np.ndarray, sig: np.ndarray, rtol: float) -> list[tuple[float, float, str]]:
    """Turn candidate frequencies into confirmed roots of the scalar function ``fun``.

    For each candidate a symmetric bracket ``[w - rho, w + rho]`` is grown geometrically from
    ``max(2|sigma|, 64 eps w)`` up to half the gap to its neighbours; a sign change is refined
    with Brent's method (``xtol = 4 eps w``). Without a sign change, a local minimum of ``|f|``
    strictly inside the bracket with ``|f| <= rtol`` counts as a tangential contact.
    Returns ``(w, estimate, polish)`` triples.
    """
    out: list[tuple[float, float, str]] = []
    m = wc.size
    if m == 0:
        return out
    gaps = np.diff(wc)
    left = np.concatenate([[wc[0]], gaps]) if m > 1 else np.array([wc[0]])
    right = np.concatenate([gaps, [np.inf]]) if m > 1 else np.array([np.inf])
    rho_max = np.minimum(0.5 * np.minimum(left, right), 0.5 * wc)
    rho_max = np.minimum(rho_max, 0.1 * wc)
    rho = np.minimum(np.maximum(2.0 * np.abs(sig), 64 * _EPS * wc), rho_max)
    active = np.ones(m, bool)
    found = np.zeros(m, bool)
    lo = np.zeros(m)
    hi = np.zeros(m)
    f0 = fun(wc)
    exact = f0 == 0
    found |= exact
    active &= ~exact
    for _ in range(40):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        a, b = wc[idx] - rho[idx], wc[idx] + rho[idx]
        fa, fb = fun(a), fun(b)
        ok = np.isfinite(fa) & np.isfinite(fb) & (fa * fb < 0)
        sel = idx[ok]
        found[sel] = True
        lo[sel], hi[sel] = a[ok], b[ok]
        active[sel] = False
        at_max = rho[idx] >= rho_max[idx]
        active[idx[~ok & at_max]] = False
        rho[idx] = np.minimum(rho[idx] * 8.0, rho_max[idx])
    for i in range(m):
        if exact[i]:
            out.append((float(wc[i]), float(wc[i]), "brentq"))
            continue
        if found[i]:

            def g(x):
                return float(fun(np.array([x]))[0])

            r = brentq(g, lo[i], hi[i], xtol=4 * _EPS * wc[i], rtol=4 * _EPS, maxiter=200)
            out.append((float(r), float(wc[i]), "brentq"))
            continue
        if abs(sig[i]) > 1e-6 * wc[i]:
            continue
        # possible tangential contact (double zero split off the axis by rounding)
        rad = min(0.1 * wc[i], max(1000 * abs(sig[i]), 1e-4 * wc[i]))
        a, b = wc[i] - rad, wc[i] + rad

        def absf(x):
            v = float(fun(np.array([x]))[0])
            return abs(v) if math.isfinite(v) else math.inf

        res = minimize_scalar(absf, bounds=(a, b), method="bounded", options={"xatol": 8 * _EPS * wc[i]})
        x = float(res.x)
        inner = (x - a) > 1e-3 * rad and (b - x) > 1e-3 * rad
        if inner and absf(x) <= rtol:
            out.append((x, float(wc[i]), "tangent"))
    return out


#: rounding level of the scalar functions ``sin arg L`` and ``log |L|``
_NOISE = 1e3 * _EPS


def _classify(fun, raw: list[tuple[float, float, str]], rtol: float) -> list[tuple[float, float, str]]:
    """Merge roots closer than ``1e-7`` relative into clusters and decide each cluster from
    the signs of ``f`` just outside it (at relative distance ``min(1e-4, half the gap to the
    neighbouring clusters)``): opposite signs -> one crossing; equal signs -> an even contact,
    kept as a tangent point only if ``|f|`` outside exceeds ``100 x`` the rounding level (a
    double zero split by rounding, e.g. docs/theory.md §8.1, E10); otherwise it is rounding noise (e.g.
    the cluster of ``log |L|`` at ``w -> 0`` when ``|L(0)| = 1``) and dropped.
    """
    raw = sorted(raw)
    groups: list[list[tuple[float, float, str]]] = []
    for it in raw:
        if groups and it[0] - groups[-1][-1][0] <= 1e-7 * max(it[0], 1e-300):
            groups[-1].append(it)
        else:
            groups.append([it])
    out = []
    for k, g in enumerate(groups):
        lo, hi = g[0][0], g[-1][0]
        gap_l = lo - groups[k - 1][-1][0] if k > 0 else lo
        gap_r = groups[k + 1][0][0] - hi if k + 1 < len(groups) else math.inf
        dl = min(1e-4 * lo, 0.5 * gap_l)
        dr = min(1e-4 * hi, 0.5 * gap_r)
        fa, fb = fun(np.array([lo - dl, hi + dr]))
        if not (math.isfinite(fa) and math.isfinite(fb)):
            continue
        if fa * fb < 0:
            best = next((it for it in g if it[2] == "brentq"), g[0])
            out.append((best[0], best[1], "brentq"))
            continue
        if min(abs(fa), abs(fb)) <= 100 * _NOISE:
            continue
        vals = np.abs(fun(np.array([it[0] for it in g])))
        j = int(np.nanargmin(vals))
        if vals[j] <= rtol:
            out.append((g[j][0], g[j][1], "tangent"))
    return out


def _level_zeros(A, B, C, d, gamma):
    """Candidate frequencies where ``|F(jw)| = gamma`` for ``F = (A, B, C, d)``."""
    Ap, Bp, Cp, Dp = _unit_realization(A, B, C / gamma, d / gamma)
    return _candidates(_pencil_zeros(Ap, Bp, Cp, Dp))[0]


def _min_abs_on_axis(
    A, B, C, d, has_origin_pole: bool, test_w: np.ndarray, rtol: float
) -> tuple[float, float]:
    """``min_w |F(jw)|`` for ``F = (A, B, C, d)`` by the level-set iteration.

    Each step takes ``gamma`` = smallest value found so far, computes all frequencies where
    ``|F(jw)| = gamma (1 - 2 rtol)`` from the imaginary-axis zeros of
    ``gamma^2 - F(-s) F(s)`` and evaluates ``|F|`` at the midpoints of consecutive ones (the
    intervals where ``|F| < gamma``). When no such frequency exists, ``gamma`` is within
    ``2 rtol`` of the minimum. The best point is finally refined by a bounded scalar search.
    """
    pts = [w for w in test_w if np.isfinite(w) and w > 0]
    if not has_origin_pole:
        pts.append(0.0)
    best_g, best_w = abs(d), math.inf
    if pts:
        vals = np.abs(_resp(A, B, C, d, np.array(pts)))
        i = int(np.argmin(vals))
        if vals[i] < best_g:
            best_g, best_w = float(vals[i]), float(pts[i])
    if A.shape[0] == 0 or best_g == 0.0:
        return best_g, best_w
    for _ in range(60):
        lvl = best_g * (1 - 2 * rtol)
        if lvl <= 0:
            break
        ws = _level_zeros(A, B, C, d, lvl)
        if ws.size == 0:
            break
        grid = np.concatenate([[0.0] if not has_origin_pole else [], ws])
        mids = 0.5 * (grid[:-1] + grid[1:]) if grid.size > 1 else np.zeros(0)
        mids = np.concatenate([mids, ws])
        mids = mids[mids > 0] if has_origin_pole else mids
        if mids.size == 0:
            break
        vals = np.abs(_resp(A, B, C, d, mids))
        i = int(np.argmin(vals))
        if not vals[i] < best_g * (1 - rtol):
            if vals[i] < best_g:
                best_g, best_w = float(vals[i]), float(mids[i])
            break
        best_g, best_w = float(vals[i]), float(mids[i])
    if math.isfinite(best_w) and best_w > 0:
        rad = 1e-3 * best_w
        res = minimize_scalar(
            lambda x: float(np.abs(_resp(A, B, C, d, np.array([x])))[0]),
            bounds=(best_w - rad, best_w + rad),
            method="bounded",
            options={"xatol": 1e-10 * best_w},
        )
        if res.fun < best_g:
            best_g, best_w = float(res.fun), float(res.x)
    return best_g, best_w


def _closed_loop(A, B, C, d, g) -> np.ndarray:
    """Eigenvalues of the unity negative feedback of ``g L``: ``A - g B (1 + g d)^{-1} C``."""
    return np.linalg.eigvals(A - (g / (1.0 + g * d)) * (B @ C)) if A.shape[0] else np.zeros(0)


def _is_stable(poles: np.ndarray, scale: float, rtol: float) -> tuple[bool, bool]:
    """(stable, marginal): stable when every ``Re p < -rtol * scale``."""
    if poles.size == 0:
        return True, False
    a = float(np.max(poles.real))
    return a < -rtol * scale, abs(a) <= rtol * scale


# ------------------------------------------------------------------ real crossings
def real_axis_crossings(A, B, C, d, rtol: float | None = None) -> list[tuple[float, float, str]]:
    """Frequencies ``w > 0`` with ``Im L(jw) = 0`` (``L(jw)`` finite and nonzero).

    Parameters
    ----------
    A, B, C : numpy.ndarray
        Realization of the SISO loop (preferably minimal and balanced).
    d : float
        Feedthrough ``L(inf)``.
    rtol : float, optional
        Acceptance tolerance on ``|sin arg L(jw)|`` at a polished root; default the tolerance
        ``"margins.rtol"`` of :mod:`nisynth.tolerances`.

    Returns
    -------
    list of (w, estimate, polish)
    """

    def fun(w):
        v = _resp(A, B, C, d, w)
        with np.errstate(invalid="ignore", divide="ignore"):
            r = v.imag / np.abs(v)
        return np.where(np.isfinite(v), r, np.nan)

    if rtol is None:
        rtol = tolerances.get("margins.rtol")
    return _polished_crossings(
        A, B, C, d, _phi_realization(A, B, C), fun, lambda v, tol: abs(v.imag) <= tol * abs(v), rtol
    )


def _unit_crossings(A, B, C, d, rtol: float) -> list[tuple[float, float, str]]:
    def fun(w):
        v = _resp(A, B, C, d, w)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.log(np.abs(v))
        return np.where(np.isfinite(r), r, np.nan)

    return _polished_crossings(
        A, B, C, d, _unit_realization(A, B, C, d), fun, lambda v, tol: abs(math.log(abs(v))) <= tol, rtol
    )


def _polished_crossings(
    A, B, C, d, pencil_realization, fun, accept, rtol: float
) -> list[tuple[float, float, str]]:
    """Crossings of a scalar condition on ``L(jw)``: candidates from the imaginary-axis zeros of
    ``pencil_realization`` (no grid), confirmed by a sign change of ``fun`` and polished; a root is
    kept when ``accept(L(jw), tol)`` holds at it (or it is a tangential contact)."""
    wc, sig = _candidates(_pencil_zeros(*pencil_realization))
    tol = max(rtol, 1e3 * _EPS)
    out = []
    for w, est, how in _classify(fun, _confirm(fun, wc, sig, rtol), rtol):
        v = _resp(A, B, C, d, np.array([w]))[0]
        if not np.isfinite(v) or v == 0:
            continue
        if how == "tangent" or accept(v, tol):
            out.append((w, est, how))
    return out


def balanced_siso(sys: LTISystem) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    A, B, C = np.array(sys.A), np.array(sys.B), np.array(sys.C)
    d = float(sys.D[0, 0])
    if A.shape[0]:
        _, (sc, _) = sla.matrix_balance(A, permute=False, separate=True)
        A = A * (1.0 / sc)[:, None] * sc[None, :]
        B = B / sc[:, None]
        C = C * sc[None, :]
        nb, nc = np.linalg.norm(B), np.linalg.norm(C)
        if nb > 0 and nc > 0:
            t = math.sqrt(nc / nb)
            B, C = B * t, C / t
    return A, B, C, d


def _minimal_balanced(sys0: LTISystem, warns: list[str]):
    """Balanced minimal realization of ``L``.

    The realization is balanced first (diagonal similarity, then equal ``||B||`` and ``||C||``)
    so that :func:`nisynth.lti.minreal`'s norm-scaled threshold sees well-scaled data; the
    reduced model is accepted only if its frequency response matches the original to ``1e-8``
    at test frequencies, otherwise the balanced full realization is kept (with a warning).
    """
    A0, B0, C0, d0 = balanced_siso(sys0)
    if A0.shape[0] == 0:
        return A0, B0, C0, d0
    bal = LTISystem(A0, B0, C0, np.array([[d0]]))
    red = minreal(bal)
    if red.was_minimal:
        return A0, B0, C0, d0
    A, B, C, d = balanced_siso(red.system)
    poles = np.linalg.eigvals(A0)
    ref = max(1e-3, float(np.max(np.abs(poles))))
    wt = ref * np.array([1e-4, 3e-3, 0.07, 0.31, 1.7, 13.0]) + 0.123
    g0 = _resp(A0, B0, C0, d0, wt)
    g1 = _resp(A, B, C, d, wt)
    ok = np.all(np.isfinite(g0)) and np.all(
        np.abs(g1 - g0) <= 1e-8 * np.maximum(np.abs(g0), 1e-300) + 1e-12 * abs(d0)
    )
    if not ok:
        warns.append(
            f"minimal-realization reduction changed the frequency response; the full "
            f"realization of order {A0.shape[0]} is analysed"
        )
        return A0, B0, C0, d0
    hid = red.hidden
    msg = f"removed {hid.size} hidden mode(s) {np.round(hid, 6).tolist()} before analysis"
    if np.any(hid.real >= 0):
        msg += " — including modes in Re s >= 0: the interconnection is internally unstable"
    warns.append(msg)
    return A, B, C, d


def _degenerate(A, B, C, d, kind: str) -> bool:
    """True when ``Im L(jw)`` (kind "real") or ``|L(jw)| - 1`` (kind "unit") vanishes at
    several unrelated frequencies, i.e. identically (singular pencil)."""
    rng = np.random.default_rng(12345)
    scale = max(1.0, float(np.max(np.abs(np.linalg.eigvals(A))))) if A.shape[0] else 1.0
    w = scale * np.exp(rng.uniform(-3, 3, 7))
    v = _resp(A, B, C, d, w)
    if kind == "real":
        return bool(np.all(np.abs(v.imag) <= 1e-12 * np.maximum(np.abs(v), 1e-300)))
    return bool(np.all(np.abs(np.abs(v) - 1.0) <= 1e-12))


# --------------------------------------------------------------------------- driver
def loop_margins(L: Any, *, rtol: float | None = None) -> LoopMargins:
    """Exact gain, phase, delay and stability margins of a SISO loop, with all crossings.

    Parameters
    ----------
    L : model
        Any continuous-time SISO model accepted by :func:`nisynth.lti.as_system` (proper;
        stable or unstable; poles at the origin and on the imaginary axis allowed).
    rtol : float, optional
        Relative tolerance: acceptance of a polished crossing (``|sin arg L|`` or
        ``|log|L||`` at the root), tangential contacts, convergence of the level-set
        iteration and the closed-loop stability decision (``max Re p < -rtol max(1, ||A||)``);
        default the tolerance ``"margins.rtol"`` of :mod:`nisynth.tolerances` (shipped 1e-9).

    Returns
    -------
    LoopMargins

    Notes
    -----
    Conventions follow python-control's ``stability_margins`` and MATLAB's ``allmargin``:
    unity *negative* feedback, ``pm = 180 deg + arg L(j w_c)``, gain margins ``1/|L(jw)|`` at
    ``L(jw) < 0`` including the end points ``w = 0`` and ``w = inf``. The crossings are
    computed from state-space pencils (module docstring), never from transfer-function
    polynomials, and each is polished on the scalar function. The margins of the reference
    controller loop ``C(s)/s`` are in docs/theory.md §7.8; the integral-loop catalogue entry E21 (§8.1)
    gives closed forms.

    A square MIMO ``L`` returns the loop-at-a-time and disk margins of
    :func:`nisynth.analysis.mimo_margins.mimo_loop_margins` instead.

    Raises
    ------
    NotSquareError
        If ``L`` is not square.
    ModelError
        If ``L(jw)`` is real (or of unit modulus) at every frequency, where crossings are not
        isolated, or the model cannot be coerced.
    ArgumentError
        If ``rtol`` is not in ``(0, 1e-2]``.
    """
    if rtol is None:
        rtol = tolerances.get("margins.rtol")
    if not (isinstance(rtol, (int, float)) and 0 < rtol <= 1e-2):
        raise ArgumentError(f"rtol = {rtol!r} must be a float in (0, 1e-2]")
    sys0 = as_system(L)
    if not sys0.is_siso and sys0.is_square:
        from .mimo_margins import mimo_loop_margins

        return mimo_loop_margins(sys0, rtol=rtol)  # type: ignore[return-value]
    if not sys0.is_siso:
        raise NotSquareError(f"loop_margins needs a square loop; L has {sys0.m} inputs and {sys0.p} outputs")
    warns: list[str] = []
    A, B, C, d = _minimal_balanced(sys0, warns)
    n = A.shape[0]
    if n == 0:
        raise ModelError(
            f"L is a static gain {d!r}: L(jw) is real at every frequency, so "
            "phase crossovers are not isolated"
        )
    if _degenerate(A, B, C, d, "real"):
        raise ModelError(
            "L(jw) is real at every frequency (L(s) = L(-s)); phase crossovers are "
            "not isolated and the margins are undefined"
        )
    if _degenerate(A, B, C, d, "unit"):
        raise ModelError("|L(jw)| = 1 at every frequency (all-pass loop); gain crossovers are not isolated")
    ol_poles = np.linalg.eigvals(A)
    scale = max(1.0, float(np.linalg.norm(A, 2)))
    origin_pole = bool(np.any(np.abs(ol_poles) <= 1e-10 * scale))
    axis_poles = ol_poles[(np.abs(ol_poles.real) <= 1e-10 * scale) & (np.abs(ol_poles) > 1e-10 * scale)]
    if axis_poles.size:
        warns.append(
            f"L has {axis_poles.size} pole(s) on the imaginary axis "
            f"({np.round(axis_poles, 8).tolist()}); the Nyquist curve is indented there"
        )
    rhp = int(np.sum(ol_poles.real > 1e-10 * scale))

    crossings: list[Crossing] = []
    # ---- real-axis crossings (phase crossovers and positive-real crossings)
    real = real_axis_crossings(A, B, C, d, rtol)
    pc, pcv, prc = [], [], []
    # end points count when L(0) or L(inf) is negative beyond rounding of the data
    zero_level = 1e3 * _EPS * max(abs(d), float(np.linalg.norm(C) * np.linalg.norm(B)) / scale)
    if not origin_pole:
        L0 = _resp(A, B, C, d, np.array([0.0]))[0].real
        if L0 < -zero_level:
            pc.append(0.0)
            pcv.append(float(L0))
            crossings.append(Crossing("real", 0.0, complex(L0), 0.0, math.nan, "endpoint"))
    for w, est, how in real:
        v = _resp(A, B, C, d, np.array([w]))[0]
        res = abs(v.imag) / abs(v)
        crossings.append(Crossing("real", w, complex(v), float(res), est, how))
        if how == "tangent":
            warns.append(f"L(jw) touches the real axis tangentially at w = {w:.10g} rad/s")
        if v.real < 0:
            pc.append(w)
            pcv.append(float(v.real))
        else:
            prc.append(w)
    if d < -zero_level:
        pc.append(math.inf)
        pcv.append(d)
        crossings.append(Crossing("real", math.inf, complex(d), 0.0, math.nan, "endpoint"))
    gms = tuple(-1.0 / v for v in pcv)
    above = [(g, w) for g, w in zip(gms, pc) if g >= 1.0 - rtol]
    below = [(g, w) for g, w in zip(gms, pc) if g < 1.0 - rtol]
    gm, w_gm = min(above) if above else (math.inf, None)
    gm_lower, w_gm_lower = max(below) if below else (0.0, None)

    # ---- unit-circle crossings (gain crossovers)
    unit = _unit_crossings(A, B, C, d, rtol)
    gc, pms, dms = [], [], []
    for w, est, how in unit:
        v = _resp(A, B, C, d, np.array([w]))[0]
        crossings.append(Crossing("unit", w, complex(v), float(abs(math.log(abs(v)))), est, how))
        if how == "tangent":
            warns.append(f"|L(jw)| touches 1 tangentially at w = {w:.10g} rad/s")
        pm_rad = math.remainder(float(np.angle(v)) + math.pi, 2 * math.pi)
        if pm_rad == -math.pi:
            pm_rad = math.pi
        gc.append(w)
        pms.append(math.degrees(pm_rad))
        dms.append((pm_rad if pm_rad >= 0 else pm_rad + 2 * math.pi) / w)
    if abs(abs(d) - 1.0) <= rtol:
        warns.append(
            "|L(inf)| = 1: the Nyquist curve ends on the unit circle (gain crossover at w = inf, not listed)"
        )
    if pms:
        i = int(np.argmin(np.abs(pms)))
        pm, w_pm = pms[i], gc[i]
        j = int(np.argmin(dms))
        dm, w_dm = dms[j], gc[j]
    else:
        pm, w_pm, dm, w_dm = math.inf, None, math.inf, None

    # ---- closed loop and stability margin
    if abs(1.0 + d) <= rtol:
        warns.append("1 + L(inf) = 0: unity feedback is ill-posed (closed loop improper)")
        cl = np.zeros(0, complex)
        cl_stable = False
        sm, w_sm = 0.0, math.inf
    else:
        cl = _closed_loop(A, B, C, d, 1.0)
        cl_stable, marg = _is_stable(cl, scale, rtol)
        if marg:
            warns.append(f"closed loop is marginal: max Re(pole) = {float(np.max(cl.real)):.3g}")
        test_w = np.concatenate([np.abs(cl.imag), np.abs(cl), np.array(gc)])
        sm, w_sm = _min_abs_on_axis(A, B, C, 1.0 + d, origin_pole, test_w, rtol)
        if not cl_stable:
            warns.append("closed loop is unstable: 1/||S|| is an L-infinity (not H-infinity) value")

    # ---- stable gain set
    crit = sorted({g for g in gms if g > 0 and math.isfinite(g)})
    intervals = _stable_gain_intervals(A, B, C, d, crit, scale, rtol, warns)

    return LoopMargins(
        gain_margins=tuple(float(g) for g in gms),
        gm=float(gm),
        w_gm=w_gm,
        gm_lower=float(gm_lower),
        w_gm_lower=w_gm_lower,
        phase_crossovers=tuple(float(w) for w in pc),
        phase_crossover_values=tuple(float(v) for v in pcv),
        positive_real_crossings=tuple(float(w) for w in prc),
        gain_crossovers=tuple(float(w) for w in gc),
        phase_margins=tuple(pms),
        pm=float(pm),
        w_pm=w_pm,
        delay_margins=tuple(dms),
        dm=float(dm),
        w_dm=w_dm,
        stability_margin=float(sm),
        w_sm=float(w_sm),
        closed_loop_stable=bool(cl_stable),
        closed_loop_poles=_ro(cl),
        open_loop_rhp_poles=rhp,
        stable_gain_intervals=intervals,
        critical_gains=tuple(crit),
        crossings=tuple(crossings),
        method="pencil+brentq",
        warnings=tuple(warns),
        rtol=float(rtol),
    )


def _ro(a: Any, dtype: Any = None) -> np.ndarray:
    return readonly(a, dtype)


def _stable_gain_intervals(
    A, B, C, d, crit: list[float], scale: float, rtol: float, warns: list[str]
) -> tuple[tuple[float, float], ...]:
    """Open gain intervals between consecutive critical gains on which ``g L`` is stable."""
    edges = [0.0, *crit, math.inf]
    flags = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        if lo == 0.0 and math.isinf(hi):
            g = 1.0
        elif lo == 0.0:
            g = 0.5 * hi
        elif math.isinf(hi):
            g = 2.0 * lo
        else:
            g = math.sqrt(lo * hi)
        if abs(1.0 + g * d) <= rtol:
            g = 0.5 * (g + (hi if math.isfinite(hi) else 2 * g))
        st, marg = _is_stable(_closed_loop(A, B, C, d, g), scale, rtol)
        if marg:
            warns.append(f"stability at sample gain g = {g:.6g} is marginal")
        flags.append(st)
    out: list[list[float]] = []
    for (lo, hi), st in zip(zip(edges[:-1], edges[1:]), flags):
        if not st:
            continue
        if out and out[-1][1] == lo:
            out[-1][1] = hi
        else:
            out.append([lo, hi])
    return tuple((float(a), float(b)) for a, b in out)
