"""Damping synthesis for a user's own NI plant: maximize the smallest closed-loop damping ratio.

The loop
    Positive feedback ``u = C(s) y``, ``y = G(s) u`` (the sign convention of the NI theorems),
    ``G`` square ``m x m`` with realization ``(A_g, B_g, C_g, D_g)``, ``C`` strictly proper with
    realization ``(A_c, B_c, C_c, 0)``. With ``x = (x_g, x_c)``,

        ``dx_g/dt = A_g x_g + B_g C_c x_c``,
        ``y = C_g x_g + D_g C_c x_c``,
        ``dx_c/dt = A_c x_c + B_c y``,

    so the closed-loop state matrix is

        ``A_cl = [[A_g, B_g C_c], [B_c C_g, A_c + B_c D_g C_c]]``.

The objective
    For a frequency band ``[w_lo, w_hi]`` the design maximizes

        ``zeta_min = min { zeta(p) : p eigenvalue of A_cl, w_lo <= |p| <= w_hi }``,
        ``zeta(p) = -Re p / |p|``,

    the smallest damping ratio of the closed-loop poles whose natural frequency ``|p|`` lies in
    the band (each complex pair counted once). The default band is ``[0, 1.5 w_4]`` with ``w_4``
    the 4th smallest natural frequency ``|p|`` of the *lightly damped* poles of ``G`` (damping
    ratio below :data:`LIGHT_DAMPING`; the largest one when ``G`` has fewer than four): the first
    few modes of a flexible structure, where a low-order controller has authority.

The controller family ``"ppf"`` (positive position feedback)
    ``C(s) = sum_{i=1}^{N} g_i w_i^2 v_i v_i^T / (s^2 + 2 z_i w_i s + w_i^2)``, ``N = order // 2``,

    with unit directions ``v_i in R^m`` (for ``m = 1`` the scalars ``v_i = 1``), gains
    ``g_i > 0``, damping ratios ``z_i > 0`` and frequencies ``w_i > 0``. Each term is NI
    (``j(T(jw) - T(jw)^*) = g_i w_i^2 v_i v_i^T 4 z_i w_i w / |w_i^2 - w^2 + 2j z_i w_i w|^2``),
    so ``j(C(jw) - C(jw)^*) = V diag(h_i(w)) V^T`` with ``h_i(w) > 0`` for ``w > 0``: C is
    strictly NI (Lanzon and Petersen 2008) iff the directions span ``R^m`` (needs ``N >= m``),
    its poles being in the open left half-plane; ``C(inf) = 0``. The parametrization keeps
    ``g_i, z_i, w_i > 0`` (logarithms) and ``v_i`` of unit norm, so every candidate is SNI except
    on the measure-zero set where the directions fail to span; the returned design is
    certified by :func:`nisynth.certify` regardless. The family covers every sum of ``N``
    rank-one, second-order PPF filters, decentralized PPF (``v_i`` coordinate vectors) included.

The DC constraint and stability
    ``C(0) = sum_i g_i v_i v_i^T``. The gains are rescaled by one common factor so that
    ``lambda_max(G(0) C(0)) = s * dc_loop_gain_max`` with an optimized fraction ``s in (0, 1]``:
    the cap holds exactly for every candidate. With ``G`` NI and without poles in ``Re s >= 0``
    (or with imaginary-axis poles, none at the origin), C SNI, ``G(inf) C(inf) = 0`` and
    ``C(inf) = 0 >= 0``, the loop is internally stable iff ``lambda_max(G(0) C(0)) < 1``
    (Lanzon and Petersen 2008, IEEE TAC 53(4); Xiong, Petersen and Lanzon 2010, IEEE TAC 55(10)),
    and the gain margin is ``alpha* = 1 / lambda_max(G(0) C(0))``. The returned design is checked
    again by :func:`nisynth.feedback_stability`.

The optimizer
    Multistart from physically sensible points: the filters tuned near the lightly damped modes
    in the band (``w_i`` a little above a mode frequency, ``z_i`` between 0.1 and 0.6, ``v_i``
    along the mode's shape, i.e. the principal direction of its residue). Each start minimizes a
    smooth soft-min of the damping ratios,

        ``S_tau(x) = tau log sum_j b_j(x) exp(-zeta_j(x) / tau)``   (``-S_tau <= zeta_min``),

    with a smooth band indicator ``b_j`` (logistic in ``|p_j|``), by L-BFGS-B for decreasing
    ``tau``, with gradients from first-order eigenvalue perturbation
    (``d lambda_j = w_j^T dA_cl x_j`` for right/left eigenvectors ``x_j, w_j^T``, ``W = X^{-1}``).
    The best starts are polished on the exact (nonsmooth) objective: SLSQP on the epigraph
    ``max t s.t. zeta_j(x) >= t`` for the poles in the band (a pole leaving the band releases its
    constraint continuously), then a short Nelder-Mead. The design is then re-analysed on the
    full model and certified; one that misses a constraint is never reported as optimal.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import minimize

from ..certify import certify
from ..certify.certificate import Certificate
from ..errors import ArgumentError
from ..lti import LTISystem, as_system
from ..models import modal_matrices
from ..results import Result, to_jsonable

__all__ = [
    "DampingDesign",
    "synthesize_damping",
    "default_band",
    "FAMILIES",
    "LIGHT_DAMPING",
    "PlantRequirements",
    "plant_requirements_from_dict",
    "closed_loop_damping",
]

#: controller families of :func:`synthesize_damping`
FAMILIES = ("ppf",)
#: poles of G with a damping ratio below this are "lightly damped" (they define the default band)
LIGHT_DAMPING = 0.2
#: width of the logistic band edge of the soft objective, relative to the band's upper end
_EDGE = 0.01
#: soft-min temperatures of the smooth stage
_TAUS = (0.01, 0.003, 0.001)


# ============================================================================ the plant
def _light_modes(Gs: LTISystem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lightly damped poles of G (upper half-plane), sorted by ``|p|``, with their residues'
    principal directions ``(|p|, p, directions (k x m))``."""
    if Gs.n == 0:
        return np.zeros(0), np.zeros(0, complex), np.zeros((0, Gs.m))
    lam, X = np.linalg.eig(Gs.A)
    keep = [k for k in range(lam.size) if lam[k].imag > 0 and -lam[k].real / abs(lam[k]) < LIGHT_DAMPING]
    keep.sort(key=lambda k: abs(lam[k]))
    dirs = np.zeros((len(keep), Gs.m))
    try:
        W = np.linalg.inv(X)
    except np.linalg.LinAlgError:  # pragma: no cover - defective A: no residues, generic directions
        W = None
    for i, k in enumerate(keep):
        if W is None:
            dirs[i] = np.ones(Gs.m) / math.sqrt(Gs.m)
            continue
        R = np.outer(Gs.C @ X[:, k], W[k] @ Gs.B) * (2j * lam[k].imag)  # phi phi^T for a modal G
        M = R.real
        M = (M + M.T) / 2
        ev, U = np.linalg.eigh(M)
        j = int(np.argmax(np.abs(ev)))
        d = U[:, j]
        dirs[i] = d if abs(ev[j]) > 0 else np.ones(Gs.m) / math.sqrt(Gs.m)
    return np.abs(lam[keep]), lam[keep], dirs


def default_band(G: Any) -> tuple[float, float]:
    """The default band ``(0, 1.5 w_4)`` of :func:`synthesize_damping`.

    Parameters
    ----------
    G : model
        The plant (anything :func:`nisynth.as_system` accepts).

    Returns
    -------
    (float, float)
        ``0`` and 1.5 times the 4th smallest natural frequency ``|p|`` of the lightly damped poles
        of ``G`` (damping ratio below :data:`LIGHT_DAMPING`; the largest when there are fewer
        than four; all poles of ``G`` when none is lightly damped).

    Raises
    ------
    ArgumentError
        When ``G`` has no oscillatory pole to define a band by.
    """
    Gs = as_system(G, square=True, name="G")
    wn, _, _ = _light_modes(Gs)
    if wn.size == 0:
        lam = Gs.poles() if Gs.n else np.zeros(0)
        wn = np.sort(np.abs(lam[np.abs(lam) > 0]))
    if wn.size == 0:
        raise ArgumentError("G has no non-zero pole: give the band explicitly")
    return 0.0, float(1.5 * wn[min(3, wn.size - 1)])


# ====================================================================== parametrization
class _PPF:
    """Parameter vector ``x`` -> SNI PPF controller with the DC loop gain pinned by gain scaling.

    ``x = (log w_1..N, log z_1..N, log g_1..N, directions, log s)``; directions are one angle per
    term for ``m = 2``, an unnormalized vector in ``R^m`` per term for ``m >= 3``, none for SISO.
    """

    def __init__(self, Gs: LTISystem, n_terms: int, cap: float, band: tuple[float, float]) -> None:
        self.G, self.N, self.m, self.cap = Gs, n_terms, Gs.m, cap
        self.G0 = Gs.dcgain()
        self.G0 = (self.G0 + self.G0.T) / 2
        self.nd = {1: 0, 2: 1}.get(self.m, self.m)
        self.size = 3 * n_terms + self.nd * n_terms + 1
        ref = max(band[1], 1e-6)
        wlo = max(band[0], ref * 1e-2) / 4.0
        self.bounds = (
            [(math.log(wlo), math.log(4.0 * ref))] * n_terms
            + [(math.log(0.02), math.log(3.0))] * n_terms
            + [(-9.0, 9.0)] * n_terms
            + [(-20.0, 20.0)] * (self.nd * n_terms)
            + [(math.log(1e-3), 0.0)]
        )
        self.lo = np.array([b[0] for b in self.bounds])
        self.hi = np.array([b[1] for b in self.bounds])
        n = Gs.n
        self.n = n
        self.nc = 2 * n_terms

    def directions(self, x: np.ndarray) -> np.ndarray:
        N, m = self.N, self.m
        d = x[3 * N : 3 * N + self.nd * N]
        if m == 1:
            return np.ones((N, 1))
        if m == 2:
            return np.stack([np.cos(d), np.sin(d)], axis=1)
        U = d.reshape(N, m)
        nrm = np.linalg.norm(U, axis=1, keepdims=True)
        return U / np.where(nrm > 0, nrm, 1.0)

    def params(self, x: np.ndarray) -> dict:
        """Physical parameters (DC scaling applied): w, z, g, V, lambda_dc."""
        N = self.N
        w, z, g = np.exp(x[:N]), np.exp(x[N : 2 * N]), np.exp(x[2 * N : 3 * N])
        V = self.directions(x)
        C0 = (V.T * g) @ V
        lam = float(np.max(np.linalg.eigvals(self.G0 @ C0).real)) if self.m else 0.0
        s = math.exp(min(x[-1], 0.0))
        lam = max(lam, 1e-300)
        g = g * (s * self.cap / lam)
        return {"w": w, "z": z, "g": g, "V": V, "lambda_dc": s * self.cap, "fraction": s}

    def realize(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(A_c, B_c, C_c)`` of the controller; ``D_c = 0``."""
        p = self.params(x)
        return _ppf_matrices(p["w"], p["z"], p["g"], p["V"])

    def closed_loop(self, x: np.ndarray) -> np.ndarray:
        Ac, Bc, Cc = self.realize(x)
        G = self.G
        return np.block([[G.A, G.B @ Cc], [Bc @ G.C, Ac + Bc @ G.D @ Cc]])


def _ppf_matrices(w, z, g, V) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The PPF sum as a collocated modal model with shapes ``sqrt(g_i) w_i v_i`` (``g w^2`` split
    between input and output)."""
    return modal_matrices(w, z, (np.sqrt(g) * w)[:, None] * V)


# ============================================================================ objectives
class _Objective:
    """Poles, damping ratios and their gradients for one plant, band and parametrization."""

    def __init__(self, par: _PPF, band: tuple[float, float]) -> None:
        self.par, self.band = par, band
        self.width = _EDGE * max(band[1], 1e-9)
        self.evals = 0

    # ---- poles
    def poles(self, x: np.ndarray) -> np.ndarray:
        self.evals += 1
        lam = np.linalg.eigvals(self.par.closed_loop(x))
        return lam[lam.imag >= 0]

    def exact(self, x: np.ndarray) -> float:
        """The true objective ``zeta_min`` (``+1`` when no pole is in the band)."""
        p = self.poles(x)
        r = np.abs(p)
        inb = (r >= self.band[0]) & (r <= self.band[1]) & (r > 0)
        if not np.any(inb):
            return 1.0
        return float(np.min(-p[inb].real / r[inb]))

    def _spectral(self, x: np.ndarray, h: float = 1e-7):
        """Upper-half-plane poles, damping ratios, |p| and their Jacobians (rows: poles)."""
        self.evals += 1
        A = self.par.closed_loop(x)
        lam, X = np.linalg.eig(A)
        keep = np.flatnonzero(lam.imag >= -1e-12 * np.maximum(1.0, np.abs(lam)))
        try:
            W = np.linalg.inv(X)
        except np.linalg.LinAlgError:
            W = np.linalg.pinv(X)
        Xk, Wk = X[:, keep], W[keep, :]
        lam = lam[keep]
        J = np.zeros((lam.size, x.size), complex)
        n = self.par.n
        for k in range(x.size):
            xp = x.copy()
            step = h * max(1.0, abs(x[k]))
            if x[k] + step > self.par.hi[k]:  # stay inside the bounds (log s <= 0 is clamped)
                step = -step
            xp[k] += step
            dA = (self.par.closed_loop(xp) - A) / step
            # only the controller columns/rows change: restrict the products to them
            dAc = dA[:, n:]
            Jk = np.einsum("ji,ij->j", Wk, dAc @ Xk[n:, :]) + np.einsum(
                "ji,ij->j", Wk[:, n:], dA[n:, :n] @ Xk[:n, :]
            )
            J[:, k] = Jk
        a, b = lam.real, lam.imag
        r = np.abs(lam)
        r = np.where(r > 0, r, 1e-300)
        zeta = -a / r
        da, db = J.real, J.imag
        dr = (a[:, None] * da + b[:, None] * db) / r[:, None]
        dzeta = (-da * r[:, None] + a[:, None] * dr) / (r[:, None] ** 2)
        return lam, zeta, r, dzeta, dr

    def soft(self, x: np.ndarray, tau: float) -> tuple[float, np.ndarray]:
        """``S_tau`` and its gradient (module docstring)."""
        _lam, zeta, r, dzeta, dr = self._spectral(x)
        lo, hi = self.band
        u = np.clip((hi - r) / self.width, -60, 60)
        logb = -np.logaddexp(0.0, -u)  # log sigmoid(u)
        dlogb = (1.0 - np.exp(logb))[:, None] * (-dr / self.width)
        if lo > 0:
            v = np.clip((r - lo) / self.width, -60, 60)
            lb2 = -np.logaddexp(0.0, -v)
            logb = logb + lb2
            dlogb = dlogb + (1.0 - np.exp(lb2))[:, None] * (dr / self.width)
        a = logb - zeta / tau
        M = np.max(a)
        e = np.exp(a - M)
        S = e.sum()
        pi = e / S
        f = tau * (M + math.log(S))
        grad = pi @ (tau * dlogb - dzeta)
        return float(f), np.real(grad)

    def constraints(self, x: np.ndarray, K: int) -> tuple[np.ndarray, np.ndarray]:
        """The ``K`` smallest relaxed damping ratios ``zeta_j + rho_j`` and their Jacobian; the
        relaxation ``rho_j = 10 dist(|p_j|, band) / w_hi`` releases a pole that leaves the band."""
        _lam, zeta, r, dzeta, dr = self._spectral(x)
        lo, hi = self.band
        out = np.maximum(r - hi, 0.0) + np.maximum(lo - r, 0.0)
        dout = np.where((r > hi)[:, None], dr, 0.0) - np.where((r < lo)[:, None], dr, 0.0)
        c = zeta + 10.0 * out / hi
        dc = dzeta + 10.0 * dout / hi
        idx = np.argsort(c)[:K]
        return c[idx], np.real(dc[idx])


# ============================================================================ starts
def _starts(par: _PPF, modes: tuple, band: tuple[float, float], n_starts: int, rng) -> list[np.ndarray]:
    wn, _lam, dirs = modes
    inb = (wn >= band[0]) & (wn <= band[1])
    mw, md = wn[inb], dirs[inb]
    if mw.size == 0:
        mw = np.geomspace(max(band[0], band[1] / 10), band[1], par.N)
        md = np.tile(np.eye(par.m)[0], (par.N, 1))
    N, m = par.N, par.m
    out = []
    for s in range(n_starts):
        if s == 0:
            pick = np.arange(N) % mw.size
            fac, zz, gg = np.full(N, 1.2), np.full(N, 0.3), np.zeros(N)
        else:
            if mw.size >= N:
                pick = np.sort(rng.choice(mw.size, N, replace=False))
            else:
                pick = np.r_[np.arange(mw.size), rng.integers(0, mw.size, N - mw.size)]
            fac = rng.uniform(0.95, 1.6, N)
            zz = np.exp(rng.uniform(math.log(0.1), math.log(0.6), N))
            gg = rng.normal(0.0, 0.7, N)
        d = md[pick]
        if m == 1:
            dpar = np.zeros(0)
        elif m == 2:
            ang = np.arctan2(d[:, 1], d[:, 0])
            if s > 0:
                ang = ang + rng.normal(0.0, 0.3, N)
            dpar = ang
        else:
            dpar = (d + (rng.normal(0.0, 0.2, d.shape) if s > 0 else 0.0)).ravel()
        x = np.r_[np.log(mw[pick] * fac), np.log(zz), gg, dpar, 0.0]
        out.append(np.clip(x, par.lo, par.hi))
    return out


def _local(obj: _Objective, x: np.ndarray, maxiter: int) -> np.ndarray:
    """Smooth stage: L-BFGS-B on ``S_tau`` for decreasing ``tau``."""
    bounds = obj.par.bounds
    for tau in _TAUS:
        with np.errstate(all="ignore"):
            r = minimize(
                obj.soft, x, args=(tau,), jac=True, method="L-BFGS-B", bounds=bounds,
                options={"maxiter": maxiter},
            )  # fmt: skip
        if np.all(np.isfinite(r.x)):
            x = r.x
    return x


def _epigraph(obj: _Objective, x: np.ndarray, maxiter: int) -> np.ndarray:
    """SLSQP on ``max t s.t. zeta_j(x) >= t`` (relaxed outside the band); keeps the best point."""
    c0, _ = obj.constraints(x, 10**9)
    K = min(int(c0.size), max(8, 2 * int(np.sum(c0 < 1.0))))
    z0 = np.r_[x, float(np.min(c0))]
    nx = x.size

    def cons(z):
        c, _ = obj.constraints(z[:nx], K)
        return c - z[-1]

    def cjac(z):
        _, J = obj.constraints(z[:nx], K)
        return np.hstack([J, -np.ones((J.shape[0], 1))])

    bounds = list(obj.par.bounds) + [(-1.0, 1.0)]
    with np.errstate(all="ignore"):
        try:
            r = minimize(
                lambda z: -z[-1],
                z0,
                jac=lambda z: np.r_[np.zeros(nx), -1.0],
                method="SLSQP",
                bounds=bounds,
                constraints=[{"type": "ineq", "fun": cons, "jac": cjac}],
                options={"maxiter": maxiter, "ftol": 1e-10},
            )
            cand = np.clip(r.x[:nx], obj.par.lo, obj.par.hi)
        except (ValueError, np.linalg.LinAlgError):  # pragma: no cover - SLSQP breakdown
            return x
    return cand if obj.exact(cand) > obj.exact(x) else x


def _nelder_mead(obj: _Objective, x: np.ndarray, maxfev: int, step: float = 0.02) -> np.ndarray:
    simplex = x + step * np.vstack([np.zeros(x.size), np.eye(x.size)])
    simplex = np.clip(simplex, obj.par.lo, obj.par.hi)
    with np.errstate(all="ignore"):
        r = minimize(
            lambda y: -obj.exact(np.clip(y, obj.par.lo, obj.par.hi)),
            x,
            method="Nelder-Mead",
            options={"maxfev": maxfev, "xatol": 1e-9, "fatol": 1e-10, "initial_simplex": simplex},
        )
    cand = np.clip(r.x, obj.par.lo, obj.par.hi)
    return cand if obj.exact(cand) > obj.exact(x) else x


# ============================================================================ result
@dataclass(frozen=True)
class DampingDesign(Result):
    """Outcome of :func:`synthesize_damping`.

    Attributes
    ----------
    status : {"optimal", "infeasible"}
        ``"optimal"``: the best design found meets every constraint (C certified SNI, the loop
        certified internally stable, ``lambda_max(G(0)C(0)) <= dc_loop_gain_max``).
        ``"infeasible"``: no candidate met them all; ``reason`` says which failed.
    reason : str
        Why the status is what it is.
    controller : LTISystem
        ``C(s)`` with ``.A .B .C .D`` (``D = 0``).
    min_damping : float
        ``min zeta(p)`` over the closed-loop poles ``p`` with ``|p|`` in ``band``.
    band : (float, float)
        The frequency band (rad/s).
    lambda_dc : float
        ``lambda_max(G(0) C(0))`` computed from the returned controller.
    dc_loop_gain_max : float
        The cap asked for.
    alpha_star : float
        Gain margin ``1 / lambda_dc`` (Lanzon-Petersen) as found by the stability analysis.
    sni : Certificate
        :func:`nisynth.certify` of ``C`` for ``"sni"``.
    stability : FeedbackStability
        :func:`nisynth.feedback_stability` of ``[G, C]``.
    poles_in_band : numpy.ndarray
        Closed-loop poles (upper half-plane) with ``|p|`` in the band, sorted by ``|p|``.
    poles : numpy.ndarray
        All closed-loop poles (upper half-plane).
    open_loop_poles : numpy.ndarray
        Poles of ``G`` (upper half-plane).
    family : str
    order : int
    parameters : dict
        ``w``, ``z``, ``g`` (DC scaling applied) and ``V`` (directions, one row per term).
    starts : list of dict
        Per start: the smooth-stage and final objective values.
    wall_time : float
        Seconds.
    details : dict
    """

    status: str
    reason: str
    controller: LTISystem
    min_damping: float
    band: tuple[float, float]
    lambda_dc: float
    dc_loop_gain_max: float
    alpha_star: float
    sni: Certificate
    stability: Any
    poles_in_band: np.ndarray
    poles: np.ndarray
    open_loop_poles: np.ndarray
    family: str
    order: int
    parameters: dict
    starts: list = field(default_factory=list)
    wall_time: float = 0.0
    details: dict = field(default_factory=dict)

    @property
    def optimal(self) -> bool:
        """Whether the status is ``"optimal"``."""
        return self.status == "optimal"

    def to_dict(self) -> dict:
        """JSON-ready dictionary of the design.

        Returns
        -------
        dict
            Status, objective, constraints, the controller's matrices, its parameters, the
            certificate and the stability analysis, poles and timings.
        """
        C = self.controller
        return to_jsonable(
            {
                "status": self.status,
                "reason": self.reason,
                "family": self.family,
                "order": self.order,
                "min_damping": self.min_damping,
                "band": list(self.band),
                "lambda_dc": self.lambda_dc,
                "dc_loop_gain_max": self.dc_loop_gain_max,
                "alpha_star": self.alpha_star,
                "controller": {"A": C.A, "B": C.B, "C": C.C, "D": C.D},
                "parameters": self.parameters,
                "sni": self.sni.to_dict(),
                "stability": self.stability.to_dict(),
                "poles_in_band": self.poles_in_band,
                "starts": self.starts,
                "wall_time": self.wall_time,
                "details": self.details,
            }
        )

    def explain(self) -> str:
        """A readable account: status, objective, each constraint, the controller's terms.

        Returns
        -------
        str
        """
        lo, hi = self.band
        ol = self.open_loop_poles
        r = np.abs(ol)
        inb = (r >= lo) & (r <= hi) & (r > 0)
        ol_min = float(np.min(-ol[inb].real / r[inb])) if np.any(inb) else math.nan
        lines = [
            f"damping synthesis ({self.family}, order {self.order}): {self.status} — {self.reason}",
            f"min damping ratio of the closed-loop poles with |p| in [{lo:.4g}, {hi:.4g}] rad/s: "
            f"{self.min_damping:.5g} ({100 * self.min_damping:.3f} %; open loop {100 * ol_min:.3f} %)",
            f"lambda_max(G(0)C(0)) = {self.lambda_dc:.6g} (cap {self.dc_loop_gain_max:.6g}); "
            f"alpha* = {self.alpha_star:.6g}",
            f"C strictly NI: {self.sni.verdict} ({self.sni.method})",
            f"loop internally stable: {self.stability.verdict} (theorem: {self.stability.theorem})",
            "terms g w^2 v v^T / (s^2 + 2 z w s + w^2):",
        ]
        p = self.parameters
        for i in range(len(p["w"])):
            v = ", ".join(f"{c:.4f}" for c in p["V"][i])
            lines.append(f"  w = {p['w'][i]:.5g}, z = {p['z'][i]:.4g}, g = {p['g'][i]:.5g}, v = [{v}]")
        lines.append("closed-loop poles in the band (|p|, zeta):")
        for q in self.poles_in_band:
            lines.append(f"  {abs(q):10.5g}  {-q.real / abs(q):.5f}")
        lines.append(f"wall time {self.wall_time:.2f} s, {len(self.starts)} starts")
        return "\n".join(lines)

    def plot(self, ax: Any = None):
        """Damping ratio against natural frequency of the open- and closed-loop poles.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Where to draw (a new figure otherwise).

        Returns
        -------
        matplotlib.axes.Axes
        """
        if ax is None:
            import matplotlib.pyplot as plt  # headless: matplotlib falls back to Agg by itself

            _fig, ax = plt.subplots(figsize=(7, 4))
        lo, hi = self.band
        mags = np.abs(np.r_[self.open_loop_poles, self.poles])
        mags = mags[mags > 0]
        left = 0.5 * float(np.min(mags)) if mags.size else 1e-3 * hi
        ax.axvspan(max(lo, left), hi, color="0.92", label="band")
        for P, mk, lab in ((self.open_loop_poles, "x", "open loop"), (self.poles, "o", "closed loop")):
            P = P[np.abs(P) > 0]
            ax.semilogx(np.abs(P), -P.real / np.abs(P), mk, mfc="none", label=lab)
        ax.axhline(self.min_damping, ls="--", lw=0.8, color="k", label=f"min {100 * self.min_damping:.2f} %")
        ax.set_xlabel("|p| (rad/s)")
        ax.set_ylabel("damping ratio -Re p / |p|")
        ax.set_ylim(0, min(1.02, max(0.2, 3 * self.min_damping)))
        ax.legend(loc="best", fontsize=8)
        ax.set_title(f"{self.family} order {self.order}: {self.status}")
        return ax


# ============================================================================ main entry
def synthesize_damping(
    G: Any,
    *,
    band: tuple[float, float] | None = None,
    order: int = 8,
    family: str = "ppf",
    dc_loop_gain_max: float = 0.6,
    n_starts: int = 8,
    seed: int = 0,
    progress: bool = True,
) -> DampingDesign:
    """Maximize the smallest closed-loop damping ratio in a band over SNI controllers of an NI plant.

    The loop is ``u = C(s) y``, ``y = G(s) u`` (positive feedback); the objective is
    ``min {-Re p / |p| : p closed-loop pole, |p| in band}``; C is strictly NI by construction and
    ``lambda_max(G(0) C(0)) <= dc_loop_gain_max < 1``, which by the Lanzon-Petersen theorem makes
    the loop internally stable with gain margin ``1 / lambda_max(G(0) C(0))``. The mathematics,
    the controller family and the optimizer are in the module docstring of
    ``nisynth.synthesis.plant``.

    Parameters
    ----------
    G : model
        The plant, square ``m x m``, NI, without poles at the origin (``G(0)`` must exist);
        anything :func:`nisynth.as_system` accepts (e.g. :func:`nisynth.models.modal`).
    band : (float, float), optional
        ``(w_lo, w_hi)`` in rad/s. Default ``(0, 1.5 w_4)``, ``w_4`` the 4th smallest natural
        frequency of the lightly damped poles of G (``default_band``).
    order : int
        Controller order (number of states), even, ``>= 2``; ``order // 2`` PPF terms. MIMO
        plants need ``order // 2 >= m`` for C to be SNI.
    family : {"ppf"}
        Controller family (module docstring).
    dc_loop_gain_max : float
        Cap on ``lambda_max(G(0) C(0))``, in ``(0, 1)``.
    n_starts : int
        Number of starts of the multistart search (>= 1).
    seed : int
        Seed of the random starts.
    progress : bool
        Show a tqdm progress bar over the starts.

    Returns
    -------
    DampingDesign
        The controller, its objective, constraints, certificate and stability analysis;
        ``status == "optimal"`` only when every constraint is certified.

    Raises
    ------
    ArgumentError
        For a bad ``family``, ``order``, ``dc_loop_gain_max``, ``band`` or ``n_starts``, or a plant
        with a pole at the origin.
    """
    t0 = time.perf_counter()
    if family not in FAMILIES:
        raise ArgumentError(f"family must be one of {FAMILIES}, got {family!r}")
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 2 or order % 2:
        raise ArgumentError(f"order must be an even integer >= 2 (two states per PPF term), got {order!r}")
    try:
        cap = float(dc_loop_gain_max)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"dc_loop_gain_max must be a number in (0, 1), got {dc_loop_gain_max!r}") from exc
    if not (0.0 < cap < 1.0):
        raise ArgumentError(
            f"dc_loop_gain_max must be in (0, 1), got {dc_loop_gain_max!r}: 0 or less leaves no admissible "
            "gain, 1 or more forfeits the Lanzon-Petersen stability guarantee lambda_max(G(0)C(0)) < 1"
        )
    if isinstance(n_starts, bool) or not isinstance(n_starts, (int, np.integer)) or n_starts < 1:
        raise ArgumentError(f"n_starts must be a positive integer, got {n_starts!r}")
    Gs = as_system(G, square=True, name="G")
    if Gs.n and np.min(np.abs(np.linalg.eigvals(Gs.A))) <= 1e-12 * max(1.0, np.abs(Gs.A).max()):
        raise ArgumentError(
            "G has a pole at the origin: G(0) and the DC loop-gain constraint are undefined "
            "(free-body modes need a different theorem)"
        )
    n_terms = int(order) // 2
    if band is None:
        band = default_band(Gs)
    else:
        try:
            band = (float(band[0]), float(band[1]))
        except (TypeError, ValueError, IndexError) as exc:
            raise ArgumentError(f"band must be (w_lo, w_hi) in rad/s, got {band!r}") from exc
        if not (math.isfinite(band[0]) and math.isfinite(band[1]) and 0 <= band[0] < band[1]):
            raise ArgumentError(f"band must satisfy 0 <= w_lo < w_hi < inf, got {band!r}")

    par = _PPF(Gs, n_terms, cap, band)
    obj = _Objective(par, band)
    rng = np.random.default_rng(seed)
    modes = _light_modes(Gs)
    xs = _starts(par, modes, band, int(n_starts), rng)

    n_polish = min(3, len(xs))
    bar = None
    if progress:
        from tqdm.auto import tqdm

        # shown only when the run takes more than two seconds
        bar = tqdm(total=len(xs) + n_polish, desc="synthesize_damping", unit="step", leave=False, delay=2.0)
    runs: list[dict[str, Any]] = []
    for x0 in xs:
        x1 = _local(obj, x0, maxiter=200)
        runs.append({"x": x1, "smooth": obj.exact(x1), "initial": obj.exact(x0)})
        if bar is not None:
            bar.update()
            bar.set_postfix(best=f"{max(r['smooth'] for r in runs):.4f}")
    # polish the best few on the exact objective
    order_ix = sorted(range(len(runs)), key=lambda i: -runs[i]["smooth"])
    for i in order_ix[:n_polish]:
        x = _epigraph(obj, runs[i]["x"], maxiter=150)
        x = _nelder_mead(obj, x, maxfev=60 * par.size)
        x = _epigraph(obj, x, maxiter=100)
        runs[i]["x"], runs[i]["final"] = x, obj.exact(x)
        if bar is not None:
            bar.update()
            bar.set_postfix(best=f"{max(r.get('final', r['smooth']) for r in runs):.4f}")
    if bar is not None:
        bar.close()
    for r in runs:
        r.setdefault("final", r["smooth"])
    ranked = sorted(runs, key=lambda r: -r["final"])

    chosen: dict[str, Any] | None = None
    failures = []
    for r in ranked[: min(3, len(ranked))]:
        cand = _assess(Gs, par, obj, r["x"], cap, family, int(order))
        if cand["status"] == "optimal":
            chosen = cand
            break
        failures.append(cand["reason"])
        chosen = chosen or cand
    assert chosen is not None  # at least one start ran (n_starts >= 1)
    reason = chosen["reason"]
    if chosen["status"] != "optimal":
        reason = "no candidate met every constraint: " + "; ".join(failures)
    lam_all = np.linalg.eigvals(par.closed_loop(chosen["x"]))
    lam_all = lam_all[lam_all.imag >= 0]
    r_all = np.abs(lam_all)
    inb = (r_all >= band[0]) & (r_all <= band[1]) & (r_all > 0)
    pin = lam_all[inb][np.argsort(r_all[inb])]
    olp = Gs.poles() if Gs.n else np.zeros(0, complex)
    return DampingDesign(
        status=chosen["status"],
        reason=reason,
        controller=chosen["C"],
        min_damping=chosen["min_damping"],
        band=band,
        lambda_dc=chosen["lambda_dc"],
        dc_loop_gain_max=cap,
        alpha_star=float(chosen["stability"].alpha_star),
        sni=chosen["sni"],
        stability=chosen["stability"],
        poles_in_band=pin,
        poles=lam_all,
        open_loop_poles=olp[olp.imag >= 0],
        family=family,
        order=int(order),
        parameters=chosen["parameters"],
        starts=[{"initial": r["initial"], "smooth": r["smooth"], "final": r["final"]} for r in runs],
        wall_time=time.perf_counter() - t0,
        details={
            "objective_evaluations": obj.evals,
            "n_terms": n_terms,
            "m": Gs.m,
            "n_starts": int(n_starts),
            "seed": seed,
            "x": chosen["x"],
        },
    )


def _assess(Gs: LTISystem, par: _PPF, obj: _Objective, x: np.ndarray, cap: float, family: str, order: int):
    """Re-analyse one candidate on the full model: certify C, analyse the loop, check the cap."""
    from ..analysis.interconnection import feedback_stability

    p = par.params(x)
    A, B, Cm = _ppf_matrices(p["w"], p["z"], p["g"], p["V"])
    C = as_system((A, B, Cm, np.zeros((par.m, par.m))), name=f"{family} controller (order {order})")
    lam_dc = float(np.max(np.linalg.eigvals(Gs.dcgain() @ C.dcgain()).real))
    sni_cert = certify(C, "sni")
    stab = feedback_stability(Gs, C)
    failed = []
    if sni_cert.verdict != "holds":
        failed.append(f"C is not certified SNI ({sni_cert.verdict})")
    if stab.verdict != "holds":
        failed.append(f"the loop is not certified internally stable ({stab.verdict})")
    if not lam_dc <= cap * (1 + 1e-9):
        failed.append(f"lambda_max(G(0)C(0)) = {lam_dc:.6g} exceeds the cap {cap:.6g}")
    if failed:
        status, reason = "infeasible", "; ".join(failed)
    else:
        status = "optimal"
        reason = (
            "C certified SNI, the loop certified internally stable"
            + (f" ({stab.theorem})" if stab.theorem else "")
            + f", lambda_max(G(0)C(0)) = {lam_dc:.6g} <= {cap:.6g}"
        )
    return {
        "status": status,
        "reason": reason,
        "C": C,
        "sni": sni_cert,
        "stability": stab,
        "lambda_dc": lam_dc,
        "min_damping": obj.exact(x),
        "parameters": {"w": p["w"], "z": p["z"], "g": p["g"], "V": p["V"], "dc_fraction": p["fraction"]},
        "x": x,
    }


#: keys of a problem file's ``[requirements]`` table for a plant (objective "min_damping")
PLANT_REQUIREMENT_KEYS = ("objective", "family", "order", "dc_loop_gain_max", "band", "n_starts", "seed")


@dataclass(frozen=True)
class PlantRequirements:
    """Written requirements of a damping design for a plant (a problem file's ``[requirements]``
    with ``objective = "min_damping"`` beside a ``[plant]``).

    Attributes
    ----------
    plant : LTISystem
        The NI plant G.
    options : dict
        Keyword arguments of :func:`synthesize_damping` (``band``, ``order``, ``family``,
        ``dc_loop_gain_max``, ``n_starts``, ``seed``).
    reference : LTISystem or None
        A controller to compare with (the problem's ``[controller]``, when given).
    """

    plant: LTISystem
    options: dict
    reference: LTISystem | None = None

    def synthesize(self, *, progress: bool = False) -> DampingDesign:
        """Run :func:`synthesize_damping` on these requirements.

        Parameters
        ----------
        progress : bool
            Show a progress bar over the starts.

        Returns
        -------
        DampingDesign
        """
        return synthesize_damping(self.plant, progress=progress, **self.options)


def plant_requirements_from_dict(
    table: Any, plant: LTISystem, *, file: str | None = None, reference: LTISystem | None = None
) -> PlantRequirements:
    """Read ``[requirements]`` of a damping design for ``plant``.

    Parameters
    ----------
    table : dict
        The ``[requirements]`` table: ``objective = "min_damping"`` and any of ``family``,
        ``order``, ``dc_loop_gain_max``, ``band = [w_lo, w_hi]``, ``n_starts``, ``seed``.
    plant : LTISystem
        The problem's plant.
    file : str, optional
        The problem file, named in errors.
    reference : LTISystem, optional
        The problem's ``[controller]``, reported beside the design.

    Returns
    -------
    PlantRequirements

    Raises
    ------
    ProblemError
        Naming the file, the table and the key of an unknown key or a value
        :func:`synthesize_damping` refuses.
    """
    from ..errors import ProblemError

    if not isinstance(table, dict):
        raise ProblemError(f"must be a table, got {type(table).__name__}", file=file, section="requirements")
    for key in table:
        if key not in PLANT_REQUIREMENT_KEYS:
            raise ProblemError(
                f"unknown key for a plant damping design; known: {list(PLANT_REQUIREMENT_KEYS)}",
                file=file,
                section="requirements",
                key=key,
            )
    opts = {k: v for k, v in table.items() if k != "objective"}
    if "band" in opts:
        b = opts["band"]
        if not (isinstance(b, list) and len(b) == 2 and all(isinstance(x, (int, float)) for x in b)):
            raise ProblemError(
                f"band must be [w_lo, w_hi] in rad/s, got {b!r}",
                file=file,
                section="requirements",
                key="band",
            )
        opts["band"] = (float(b[0]), float(b[1]))
    # validate every value now (a bad file fails at load time, not after minutes of work)
    checks = {
        "family": lambda v: v in FAMILIES,
        "order": lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 2 and v % 2 == 0,
        "dc_loop_gain_max": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and 0 < v < 1,
        "n_starts": lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 1,
        "seed": lambda v: isinstance(v, int) and not isinstance(v, bool),
        "band": lambda v: math.isfinite(v[1]) and 0 <= v[0] < v[1],
    }
    need = {
        "family": f"one of {list(FAMILIES)}",
        "order": "an even integer >= 2 (two states per PPF term)",
        "dc_loop_gain_max": "a number in (0, 1) (the Lanzon-Petersen theorem needs lambda_max(G(0)C(0)) < 1)",
        "n_starts": "a positive integer",
        "seed": "an integer",
        "band": "0 <= w_lo < w_hi < inf",
    }
    for key, ok in checks.items():
        if key in opts and not ok(opts[key]):
            raise ProblemError(
                f"must be {need[key]}, got {table[key]!r}", file=file, section="requirements", key=key
            )
    return PlantRequirements(plant, opts, reference)


def closed_loop_damping(G: Any, C: Any, band: tuple[float, float]) -> float:
    """Smallest damping ratio ``-Re p / |p|`` of the closed-loop poles ``p`` of ``u = C y``,
    ``y = G u`` (positive feedback) with ``band[0] <= |p| <= band[1]``.

    Parameters
    ----------
    G, C : model
        Plant and controller, square and of one size, ``G(inf) C(inf) = 0``.
    band : (float, float)
        ``(w_lo, w_hi)`` in rad/s.

    Returns
    -------
    float
        The smallest damping ratio in the band (negative for an unstable pole there), ``1.0``
        when no pole lies in the band.
    """
    from ..analysis.interconnection import closed_loop

    A0, E = closed_loop(G, C)
    lam = np.linalg.eigvals(A0 + E) if A0.size else np.zeros(0, complex)
    r = np.abs(lam)
    inb = (r >= band[0]) & (r <= band[1]) & (r > 0)
    return float(np.min(-lam[inb].real / r[inb])) if np.any(inb) else 1.0
