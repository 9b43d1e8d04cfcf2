"""Fixed-order parameterization of ``C(s)`` over the allowed pole/zero region.

``C(s) = C(0) D(0) Z(s) / D(s)`` with

* ``D(s) = prod_i (s^2 + b_i s + c_i) [* (s + p)]`` (monic, degree n = ``order``), and
* ``Z(s) = prod_j (1 + beta_j s + alpha_j s^2) [* (1 + beta s)]`` (degree <= m = n - r, Z(0) = 1),

so ``C(0)`` is a parameter (fixed when its bounds coincide) and ``lim s^r C(s) = C(0) D(0)
prod alpha_j [beta]``. A quadratic factor ``s^2 + b s + c`` has both roots with magnitude in
``[lo, hi]`` and damping ratio ``>= zeta`` iff (proof: for complex roots ``c = w^2`` and the two
quadratic inequalities hold automatically since ``lo^2 - 2 zeta w lo + w^2 >= (w - lo)^2``; for
real roots ``f(lo) >= 0`` and ``f(hi) >= 0`` leave both roots in ``[lo, hi]`` or both outside on
one side, which ``c in [lo^2, hi^2]`` excludes)::

    lo^2 <= c <= hi^2,   b^2 >= 4 zeta^2 c,   lo^2 - b lo + c >= 0,   hi^2 - b hi + c >= 0,   b > 0.

A zero factor ``1 + beta s + alpha s^2`` is the reciprocal of ``s^2 + beta s + alpha`` (roots
``1/z``: same damping, reciprocal magnitude), so the same inequalities with ``[1/zhi, 1/zlo]``
apply; ``alpha = 0`` (a real zero or none) is allowed, so the numerator degree may drop. Every
parameter vector in the region is an admissible controller: Hurwitz D, zeros in the open left
half plane (``beta > 0`` when ``alpha > 0`` through the damping floor; with a zero damping
floor the strictness floor excludes imaginary-axis zeros), bounded magnitudes and damping.
The polynomial arithmetic is generic, so the same code builds numpy values and casadi
expressions (exact derivatives for IPOPT).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..poly import polymul
from .requirements import Requirements, numden

__all__ = ["Parametrization", "peval"]

_BIG = 1e4


def peval(asc: list, x: Any) -> Any:
    """Horner evaluation of an ascending coefficient list."""
    acc = 0.0
    for c in reversed(asc):
        acc = acc * x + c
    return acc


# ------------------------------------------------------------------------- parameterization
def _quad_constraints(b: Any, c: Any, lo: float, hi: float, zeta: float) -> list:
    """Scaled inequality expressions ``g >= 0`` for the region of a quadratic ``s^2 + b s + c``."""
    g = []
    if zeta > 0:
        g.append(b * b - 4 * zeta * zeta * c)
    if lo > 0:
        g.append((lo * lo - b * lo + c) / (lo * lo))
    if math.isfinite(hi):
        g.append((hi * hi - b * hi + c) / (hi * hi))
    return g


@dataclass(frozen=True)
class Parametrization:
    """The parameter vector of a fixed-order SISO controller (module docstring).

    Layout of ``theta``: ``[c0, (b_i, c_i) x nq, (p), (beta_j, alpha_j) x mq, (beta)]``.
    """

    order: int
    relative_degree: int
    pole: tuple[float, float]
    zero: tuple[float, float]
    zeta: float
    zeta_z: float
    c0: tuple[float, float]
    hf_cap: float

    @classmethod
    def from_requirements(cls, req: Requirements) -> Parametrization:
        return cls(
            req.order,
            req.relative_degree,
            req.pole_magnitude,
            req.zero_magnitude,
            req.min_damping,
            req.zero_min_damping,
            req.c0,
            req.hf_gain_cap,
        )

    # sizes --------------------------------------------------------------------------------
    @property
    def nq(self) -> int:
        return self.order // 2

    @property
    def m(self) -> int:
        return self.order - self.relative_degree

    @property
    def mq(self) -> int:
        return self.m // 2

    @property
    def size(self) -> int:
        return 1 + 2 * self.nq + self.order % 2 + 2 * self.mq + self.m % 2

    @property
    def zrec(self) -> tuple[float, float]:
        """Magnitude bounds of the reciprocal zeros ``1/z``."""
        zlo, zhi = self.zero
        return (1.0 / zhi if math.isfinite(zhi) and zhi > 0 else 0.0, 1.0 / zlo if zlo > 0 else math.inf)

    # building ---------------------------------------------------------------------------
    def split(self, th: Any) -> dict:
        i = 0
        out: dict[str, Any] = {"c0": th[0]}
        i = 1
        out["quads"] = [(th[i + 2 * k], th[i + 2 * k + 1]) for k in range(self.nq)]
        i += 2 * self.nq
        out["p"] = th[i] if self.order % 2 else None
        i += self.order % 2
        out["zquads"] = [(th[i + 2 * k], th[i + 2 * k + 1]) for k in range(self.mq)]
        i += 2 * self.mq
        out["zlin"] = th[i] if self.m % 2 else None
        return out

    def polys(self, th: Any) -> tuple[list, list]:
        """Numerator and denominator coefficient lists (highest power first)."""
        sp = self.split(th)
        den: list = [1.0]
        d0: Any = 1.0
        for b, c in sp["quads"]:
            den = polymul(den, [1.0, b, c])
            d0 = d0 * c
        if sp["p"] is not None:
            den = polymul(den, [1.0, sp["p"]])
            d0 = d0 * sp["p"]
        z: list = [1.0]
        for beta, alpha in sp["zquads"]:
            z = polymul(z, [alpha, beta, 1.0])
        if sp["zlin"] is not None:
            z = polymul(z, [sp["zlin"], 1.0])
        n0 = sp["c0"] * d0
        return [n0 * c for c in z], den

    def hf_gain(self, th: Any) -> Any:
        """``lim s^r C(s)`` (leading numerator coefficient of degree m, D monic)."""
        return self.polys(th)[0][0]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = self.pole
        zl, zh = self.zrec
        lb, ub = [self.c0[0]], [self.c0[1] if math.isfinite(self.c0[1]) else _BIG]
        for _ in range(self.nq):
            lb += [1e-9 + 2 * self.zeta * lo, lo * lo]
            ub += [2 * hi if math.isfinite(hi) else _BIG, hi * hi if math.isfinite(hi) else _BIG]
        if self.order % 2:
            lb.append(max(lo, 1e-9))
            ub.append(hi if math.isfinite(hi) else _BIG)
        for _ in range(self.mq):
            lb += [0.0, zl * zl]
            ub += [2 * zh if math.isfinite(zh) else _BIG, zh * zh if math.isfinite(zh) else _BIG]
        if self.m % 2:
            lb.append(zl)
            ub.append(zh if math.isfinite(zh) else _BIG)
        return np.array(lb, float), np.array(ub, float)

    def constraints(self, th: Any) -> list:
        """Region inequalities ``g(theta) >= 0`` (besides the box :meth:`bounds`)."""
        sp = self.split(th)
        g: list = []
        for b, c in sp["quads"]:
            g += _quad_constraints(b, c, *self.pole, self.zeta)
        zl, zh = self.zrec
        for beta, alpha in sp["zquads"]:
            g += _quad_constraints(beta, alpha, zl, zh, self.zeta_z)
        if math.isfinite(self.hf_cap):
            g.append(1.0 - self.hf_gain(th) / self.hf_cap)
        return g

    def is_feasible(self, th: np.ndarray, tol: float = 1e-9) -> bool:
        lb, ub = self.bounds()
        if np.any(th < lb - tol * (1 + abs(lb))) or np.any(th > ub + tol * (1 + abs(ub))):
            return False
        return all(float(v) >= -tol for v in self.constraints(list(th)))

    # controllers ------------------------------------------------------------------------
    def controller(self, th: np.ndarray):
        """``control.TransferFunction`` of the parameter vector."""
        import control

        num, den = self.polys([float(x) for x in th])
        num = np.trim_zeros(np.array(num, float), "f")
        return control.tf(num if num.size else [0.0], np.array(den, float))

    def from_controller(self, C: Any) -> np.ndarray | None:
        """Parameter vector of a given controller, or ``None`` when it has another structure."""
        num, den = numden(C)
        num, den = num / den[0], den / den[0]
        if len(den) - 1 != self.order or len(num) - 1 > self.m or den[-1] == 0 or num[-1] == 0:
            return None
        c0 = num[-1] / den[-1]
        poles = _pair(np.roots(den))
        zeros = np.roots(num) if len(num) > 1 else np.array([])
        if np.any(zeros.real >= 0) or poles is None:
            return None
        th = [c0]
        for pr in poles["quads"]:
            th += [float(-(pr[0] + pr[1]).real), float((pr[0] * pr[1]).real)]
        if self.order % 2:
            if poles["lin"] is None:
                return None
            th.append(float(-poles["lin"].real))
        zp = _pair(zeros)
        if zp is None:
            return None
        zq = list(zp["quads"])
        zlin = zp["lin"]
        if len(zq) > self.mq or (zlin is not None and self.m % 2 == 0 and len(zq) >= self.mq):
            return None
        for pr in zq:
            r1, r2 = 1 / pr[0], 1 / pr[1]  # 1 + beta s + alpha s^2 = (1 - s/z1)(1 - s/z2)
            th += [float(-(r1 + r2).real), float((r1 * r2).real)]
        extra_lin = zlin
        for _ in range(self.mq - len(zq)):
            if extra_lin is not None and self.m % 2 == 0:
                th += [float(-1 / extra_lin.real), 0.0]
                extra_lin = None
            else:
                th += [0.0, 0.0]
        if self.m % 2:
            th.append(float(-1 / extra_lin.real) if extra_lin is not None else 0.0)
        elif extra_lin is not None:
            return None
        return np.array(th, float)

    def sample(self, rng: np.random.Generator, tries: int = 400) -> np.ndarray:
        """A random parameter vector in the region (rejection on the HF cap)."""
        lo, hi = self.pole
        plo = lo if lo > 0 else 0.1
        phi = hi if math.isfinite(hi) else 10 * plo
        zl, zh = self.zero
        zlo = max(zl, plo / 2) if zl < phi * 2 else zl
        zhi = min(zh, 2 * phi) if zh > zlo else zh
        if zhi < zlo:
            zlo, zhi = zl, zh if math.isfinite(zh) else 2 * zl
        th = None
        for _ in range(tries):
            c0 = (
                self.c0[0]
                if self.c0[0] == self.c0[1]
                else rng.uniform(
                    self.c0[0], self.c0[1] if math.isfinite(self.c0[1]) else 10 * max(self.c0[0], 1.0)
                )
            )
            th = [c0]
            for _ in range(self.nq):
                if rng.random() < 0.6:
                    w = math.exp(rng.uniform(math.log(plo), math.log(phi)))
                    z = rng.uniform(max(self.zeta, 0.05), 1.0)
                    th += [2 * z * w, w * w]
                else:
                    r1, r2 = np.exp(rng.uniform(math.log(plo), math.log(phi), 2))
                    th += [float(r1 + r2), float(r1 * r2)]
            if self.order % 2:
                th.append(math.exp(rng.uniform(math.log(plo), math.log(phi))))
            for _ in range(self.mq):
                w = math.exp(rng.uniform(math.log(zlo), math.log(zhi)))
                z = rng.uniform(max(self.zeta_z, 0.05), 1.0)
                th += [2 * z / w, 1 / (w * w)]
            if self.m % 2:
                th.append(1 / math.exp(rng.uniform(math.log(zlo), math.log(zhi))))
            th = np.array(th, float)
            if self.is_feasible(th):
                return th
        assert th is not None
        return th


def _pair(roots: np.ndarray) -> dict | None:
    """Group roots into conjugate / real pairs and at most one leftover real root."""
    roots = list(roots)
    cplx = [r for r in roots if abs(r.imag) > 1e-9 * max(1.0, abs(r))]
    real = sorted([r.real for r in roots if abs(r.imag) <= 1e-9 * max(1.0, abs(r))])
    quads = []
    used = [False] * len(cplx)
    for i, r in enumerate(cplx):
        if used[i] or r.imag < 0:
            continue
        j = min(
            (k for k in range(len(cplx)) if not used[k] and k != i),
            key=lambda k: abs(cplx[k] - r.conjugate()),
            default=None,
        )
        if j is None:
            return None
        used[i] = used[j] = True
        quads.append((r, r.conjugate()))
    if not all(used):
        return None
    lin = None
    if len(real) % 2:
        lin = complex(real.pop(0))
    for k in range(0, len(real), 2):
        quads.append((complex(real[k]), complex(real[k + 1])))
    return {"quads": quads, "lin": lin}
