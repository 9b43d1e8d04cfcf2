"""Agent uncertainty: NI uncertainty families (paper Theorem 3), robust k* and the NI margin.

Agents are ``G(s) = 1/s + delta(s)`` (per axis). Theorem 3 of the reference paper covers every
``delta`` that is stable NI with ``delta(0) > 0`` and ``delta(inf) >= 0``. The families here
are parametric boxes of such ``delta`` (or, for :class:`ActuatorLag`, of agents outside that
class); :meth:`UncertaintyFamily.membership` says which, with the reason.

* :func:`robust_kstar`: ``inf`` over the family of the exact ``k*(delta)`` of the homogeneous loop
  ``lambda_i k C(s)(1/s + delta(s))`` (``nisynth.analysis.kstar.scalar_stable_set``), searched
  over the box vertices, seeded random samples and a bounded local minimisation.
* :func:`ni_margin`: the NI robustness margin ``gamma*(k)`` of docs/theory.md §7.10 (zero
  exclusion), computed grid-free from polynomial roots.
"""

from __future__ import annotations

import itertools
import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import flint
import numpy as np

from ..errors import ArgumentError, ModelError
from ..lti import as_system
from ..poly import even_odd_fmpq, fmpq_poly_hi, fractions_hi
from ..results import Result, to_jsonable
from .kstar import (
    as_lm,
    loop_polynomials,
    rational_coefficients,
    scalar_stable_set,
)

__all__ = [
    "UncertaintyFamily",
    "FirstOrder",
    "Resonant",
    "Sum",
    "Custom",
    "ActuatorLag",
    "Membership",
    "RobustKStar",
    "NIMargin",
    "robust_kstar",
    "ni_margin",
    "integrator_plus",
    "family_from_dict",
]

Poly = tuple[list[Fraction], list[Fraction]]


def _box(name: str, v: Any, *, lo_min: float | None = None) -> tuple[float, float]:
    try:
        if isinstance(v, (int, float)):
            a = b = float(v)
        else:
            a, b = (float(t) for t in v)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"{name} must be a number or a (lo, hi) pair, got {v!r}") from exc
    if not (math.isfinite(a) and math.isfinite(b)) or a > b:
        raise ArgumentError(f"{name} = {v!r} must be a finite interval with lo <= hi")
    if lo_min is not None and a < lo_min:
        raise ArgumentError(f"{name} = {v!r}: the lower end must be >= {lo_min}")
    return a, b


def _q(x: float) -> Fraction:
    return Fraction(float(x))


def integrator_plus(delta: Poly) -> Poly:
    """``1/s + delta(s)`` as ``(num, den)``: ``(den_d + s num_d) / (s den_d)`` (no cancellation)."""
    n, d = fmpq_poly_hi(delta[0]), fmpq_poly_hi(delta[1])
    s = flint.fmpq_poly([0, 1])
    return list(fractions_hi(d + s * n)), list(fractions_hi(s * d))


def _add(a: Poly, b: Poly) -> Poly:
    na, da, nb, db = (fmpq_poly_hi(x) for x in (a[0], a[1], b[0], b[1]))
    return list(fractions_hi(na * db + nb * da)), list(fractions_hi(da * db))


def _certify_ni(delta: Poly) -> str:
    """Verdict of ``nisynth.certify.certify(delta, "ni")`` or a note why it is unavailable."""
    if all(c == 0 for c in delta[0]):
        return "holds (delta = 0)"
    try:
        from ..certify import certify

        return certify((delta[0], delta[1]), "ni", method="auto").verdict
    except Exception as exc:  # noqa: BLE001 - the certifier is optional evidence here
        return f"unavailable ({type(exc).__name__}: {exc})"[:160]


@dataclass(frozen=True)
class Membership:
    """Whether every member of a family is in Theorem 3's class (stable NI ``delta`` with
    ``delta(0) > 0`` and ``delta(inf) >= 0``).

    Attributes
    ----------
    in_class : bool or None
        ``True`` proven for the whole box, ``False`` some member is outside, ``None`` undecided.
    reason : str
    method : str
        ``"symbolic"`` (closed-form argument over the box) or ``"sampled"``.
    vertex_checks : tuple of (dict, str)
        ``certify(delta, "ni")`` verdicts at the box vertices (evidence, not the proof).
    """

    in_class: bool | None
    reason: str
    method: str
    vertex_checks: tuple[tuple[dict, str], ...] = ()

    def to_dict(self) -> dict:
        return to_jsonable(
            {
                "in_class": self.in_class,
                "reason": self.reason,
                "method": self.method,
                "vertex_checks": [[p, v] for p, v in self.vertex_checks],
            }
        )


class UncertaintyFamily(ABC):
    """Base class: a box of parameters and a map to agent models."""

    names: tuple[str, ...] = ()

    @property
    @abstractmethod
    def box(self) -> tuple[tuple[float, float], ...]:
        """The parameter box, one ``(lo, hi)`` per name in ``names``."""

    @abstractmethod
    def delta(self, params: Any) -> Poly:
        """``delta(s)`` of the member with parameters ``params``.

        Parameters
        ----------
        params : dict or array_like of float
            One value per parameter: a dict keyed by the names in ``names``, or a sequence in
            that order.

        Returns
        -------
        tuple of (list of Fraction, list of Fraction)
            ``(num, den)`` coefficients, highest power first.
        """

    def agent(self, params: Any) -> Poly:
        """The agent model ``1/s + delta(s)`` as ``(num, den)``.

        Parameters
        ----------
        params : dict or array_like of float
            The member's parameters, as for :meth:`delta`.

        Returns
        -------
        tuple of (list of Fraction, list of Fraction)
            ``(num, den)`` coefficients, highest power first (no cancellation).
        """
        return integrator_plus(self.delta(params))

    def member(self, base: Any, params: Any) -> Any:
        """The uncertain version of a heterogeneous agent ``base``: ``base + delta(s)`` (families
        defined by an additive ``delta``; :class:`nisynth.ActuatorLag` multiplies instead).

        Parameters
        ----------
        base : system-like
            The agent's nominal model (anything :func:`nisynth.as_system` accepts).
        params : dict or array_like of float
            The member's parameters, as for :meth:`delta`.

        Returns
        -------
        control.TransferFunction or control.StateSpace
            ``base + delta(s)`` as a python-control system.
        """
        import control

        num, den = self.delta(params)
        d = control.tf([float(c) for c in num], [float(c) for c in den])
        return as_system(base).to_control() + d

    def sup_norm(self) -> float | None:
        """``sup`` over the family of ``||delta||_inf`` when known in closed form."""
        return None

    def vertices(self) -> list[tuple[float, ...]]:
        """The corners of the parameter box (a degenerate interval contributes one value).

        Returns
        -------
        list of tuple of float
            One parameter tuple per vertex, in ``names`` order.
        """
        return list(itertools.product(*[sorted(set(b)) for b in self.box]))

    def _params(self, params: Any) -> tuple[float, ...]:
        if isinstance(params, dict):
            return tuple(float(params[n]) for n in self.names)
        p = tuple(float(x) for x in np.atleast_1d(params))
        if len(p) != len(self.names):
            raise ArgumentError(f"expected {len(self.names)} parameters {self.names}, got {params!r}")
        return p

    def _vertex_checks(self) -> tuple[tuple[dict, str], ...]:
        out = []
        for v in self.vertices()[:16]:
            out.append((dict(zip(self.names, v)), _certify_ni(self.delta(v))))
        return tuple(out)

    @abstractmethod
    def membership(self) -> Membership:
        """Whether every member lies in Theorem 3's class, and why."""


@dataclass(frozen=True)
class FirstOrder(UncertaintyFamily):
    """``delta(s) = d / (tau s + 1)``, ``d in [d_lo, d_hi]``, ``tau in [tau_lo, tau_hi]`` (tau >= 0).

    Parameters
    ----------
    d : float or (float, float), default (0.1, 0.5)
        The DC gain ``delta(0)``: a number (a degenerate interval) or a ``(lo, hi)`` interval.
    tau : float or (float, float), default (0.1, 1.0)
        The time constant, same forms; the lower end must be >= 0 (``tau = 0`` is the static
        ``delta = d``).
    """

    d: tuple[float, float] = (0.1, 0.5)
    tau: tuple[float, float] = (0.1, 1.0)
    names = ("d", "tau")

    def __post_init__(self) -> None:
        object.__setattr__(self, "d", _box("d", self.d))
        object.__setattr__(self, "tau", _box("tau", self.tau, lo_min=0.0))

    @property
    def box(self) -> tuple[tuple[float, float], ...]:
        return (self.d, self.tau)

    def delta(self, params: Any) -> Poly:
        d, tau = self._params(params)
        return [_q(d)], ([_q(tau), Fraction(1)] if tau > 0 else [Fraction(1)])

    def sup_norm(self) -> float:
        return max(abs(self.d[0]), abs(self.d[1]))

    def membership(self) -> Membership:
        checks = self._vertex_checks()
        if self.d[0] > 0:
            return Membership(
                True,
                "delta = d/(tau s + 1) with d > 0, tau >= 0: stable (pole -1/tau or "
                "static), Im delta(jw) = -d tau w/(1 + tau^2 w^2) <= 0 (NI), delta(0) = d > 0, "
                "delta(inf) = 0 (or d when tau = 0) >= 0 for every member",
                "symbolic",
                checks,
            )
        why = (
            "d = 0 gives delta(0) = 0, not > 0"
            if self.d[0] == 0
            else f"d = {self.d[0]} < 0 gives delta(0) < 0 and Im delta(jw) > 0 (not NI)"
        )
        return Membership(False, f"the box contains d <= 0: {why}", "symbolic", checks)


@dataclass(frozen=True)
class Resonant(UncertaintyFamily):
    """``delta(s) = d wn^2 / (s^2 + 2 zeta wn s + wn^2)`` over a box of ``(d, wn, zeta)``.

    Each parameter is a number (a degenerate interval) or a ``(lo, hi)`` interval.

    Parameters
    ----------
    d : float or (float, float), default (0.1, 0.5)
        The DC gain ``delta(0)``.
    wn : float or (float, float), default (1.0, 10.0)
        The natural frequency in rad/s (lower end >= 0).
    zeta : float or (float, float), default (0.05, 0.5)
        The damping ratio (lower end >= 0).
    """

    d: tuple[float, float] = (0.1, 0.5)
    wn: tuple[float, float] = (1.0, 10.0)
    zeta: tuple[float, float] = (0.05, 0.5)
    names = ("d", "wn", "zeta")

    def __post_init__(self) -> None:
        object.__setattr__(self, "d", _box("d", self.d))
        object.__setattr__(self, "wn", _box("wn", self.wn, lo_min=0.0))
        object.__setattr__(self, "zeta", _box("zeta", self.zeta, lo_min=0.0))

    @property
    def box(self) -> tuple[tuple[float, float], ...]:
        return (self.d, self.wn, self.zeta)

    def delta(self, params: Any) -> Poly:
        d, wn, z = self._params(params)
        w2 = _q(wn) * _q(wn)
        return [_q(d) * w2], [Fraction(1), 2 * _q(z) * _q(wn), w2]

    def sup_norm(self) -> float:
        dmax = max(abs(self.d[0]), abs(self.d[1]))
        z = self.zeta[0]
        if z <= 0:
            return math.inf
        return dmax / (2 * z * math.sqrt(1 - z * z)) if z < 1 / math.sqrt(2) else dmax

    def membership(self) -> Membership:
        checks = self._vertex_checks()
        if self.d[0] > 0 and self.wn[0] > 0 and self.zeta[0] > 0:
            return Membership(
                True,
                "d > 0, wn > 0, zeta > 0: stable poles, Im delta(jw) = "
                "-2 d zeta wn^3 w / |wn^2 - w^2 + 2j zeta wn w|^2 <= 0 (NI), delta(0) = d > 0, "
                "delta(inf) = 0",
                "symbolic",
                checks,
            )
        bad = []
        if self.d[0] <= 0:
            bad.append("d <= 0 (delta(0) = d is not > 0)")
        if self.wn[0] <= 0:
            bad.append("wn = 0 (not a resonance; delta = 0 or undefined)")
        if self.zeta[0] <= 0:
            bad.append("zeta = 0 (poles on the imaginary axis: not stable)")
        return Membership(
            False, "the box contains members outside the class: " + "; ".join(bad), "symbolic", checks
        )


@dataclass(frozen=True, init=False)
class Sum(UncertaintyFamily):
    """``delta = delta_1 + delta_2 + ...`` (parameters concatenated, named ``"<i>.<name>"``).

    Parameters
    ----------
    *parts : UncertaintyFamily
        One or more families whose ``delta`` are added; the box is the product of their boxes.
    """

    parts: tuple[UncertaintyFamily, ...] = ()

    def __init__(self, *parts: UncertaintyFamily) -> None:
        if not parts or not all(isinstance(p, UncertaintyFamily) for p in parts):
            raise ArgumentError("Sum needs one or more UncertaintyFamily parts")
        object.__setattr__(self, "parts", tuple(parts))

    @property
    def names(self) -> tuple[str, ...]:  # type: ignore[override]
        return tuple(f"{i}.{n}" for i, p in enumerate(self.parts) for n in p.names)

    @property
    def box(self) -> tuple[tuple[float, float], ...]:
        return tuple(b for p in self.parts for b in p.box)

    def _split(self, params: Any) -> list[tuple[float, ...]]:
        p = self._params(params)
        out, i = [], 0
        for part in self.parts:
            out.append(p[i : i + len(part.names)])
            i += len(part.names)
        return out

    def delta(self, params: Any) -> Poly:
        chunks = self._split(params)
        acc = self.parts[0].delta(chunks[0])
        for part, ch in zip(self.parts[1:], chunks[1:]):
            acc = _add(acc, part.delta(ch))
        return acc

    def sup_norm(self) -> float | None:
        vals = [p.sup_norm() for p in self.parts]
        return None if any(v is None for v in vals) else float(sum(vals))

    def membership(self) -> Membership:
        ms = [p.membership() for p in self.parts]
        checks = self._vertex_checks()
        if all(m.in_class for m in ms):
            return Membership(
                True,
                "every part is stable NI with delta_j(0) > 0 and delta_j(inf) >= 0; "
                "NI is closed under sums (docs/theory.md §3.5) and the end values add",
                "symbolic",
                checks,
            )
        return Membership(
            None if any(m.in_class is None for m in ms) else False,
            "not every part is in the class: "
            + "; ".join(m.reason for m in ms if not m.in_class)
            + " (the sum may still be; see the vertex checks)",
            "symbolic",
            checks,
        )


@dataclass(frozen=True, init=False)
class Custom(UncertaintyFamily):
    """``fn(params) -> model`` (``delta`` when ``kind="delta"``, the whole agent when ``kind="agent"``)
    over ``box`` (a sequence of ``(lo, hi)``).

    Membership in Theorem 3's class is only sampled (vertices and 8 seeded random points), never
    proven.

    Parameters
    ----------
    fn : callable
        Called with the parameters as separate arguments (one argument when there is one
        parameter; an array of them when that raises ``TypeError``); returns a system-like
        model (anything :func:`nisynth.as_system` accepts).
    box : sequence of (float, float)
        One interval (or number) per parameter.
    names : sequence of str, optional
        Parameter names, one per box dimension; default ``p0, p1, ...``.
    kind : {"delta", "agent"}, default "delta"
        Whether ``fn`` returns ``delta(s)`` (agents ``1/s + delta``) or the whole agent model
        (which then also replaces the base model in :meth:`member`).
    """

    fn: Callable[..., Any] = None  # type: ignore[assignment]
    box_: tuple[tuple[float, float], ...] = ()
    names_: tuple[str, ...] = ()
    kind: str = "delta"

    def __init__(self, fn: Callable[..., Any], box: Any, names: Any = None, kind: str = "delta") -> None:
        if not callable(fn):
            raise ArgumentError(f"Custom needs a callable fn(params) -> model, got {type(fn).__name__}")
        if kind not in ("delta", "agent"):
            raise ArgumentError(f"kind must be 'delta' or 'agent', got {kind!r}")
        b = tuple(_box(f"box[{i}]", v) for i, v in enumerate(box))
        nm = tuple(names) if names is not None else tuple(f"p{i}" for i in range(len(b)))
        if len(nm) != len(b):
            raise ArgumentError(f"{len(nm)} names for {len(b)} box dimensions")
        object.__setattr__(self, "fn", fn)
        object.__setattr__(self, "box_", b)
        object.__setattr__(self, "names_", nm)
        object.__setattr__(self, "kind", kind)

    @property
    def names(self) -> tuple[str, ...]:  # type: ignore[override]
        return self.names_

    @property
    def box(self) -> tuple[tuple[float, float], ...]:
        return self.box_

    def _model(self, params: Any) -> Poly:
        p = self._params(params)
        try:
            sys_ = as_system(self.fn(*p) if len(p) != 1 else self.fn(p[0]))
        except TypeError:
            sys_ = as_system(self.fn(np.asarray(p)))
        num, den, _ = rational_coefficients(sys_)
        return num, den

    def delta(self, params: Any) -> Poly:
        if self.kind == "delta":
            return self._model(params)
        a = self._model(params)
        return _add(a, ([Fraction(-1)], [Fraction(1), Fraction(0)]))

    def agent(self, params: Any) -> Poly:
        return self._model(params) if self.kind == "agent" else integrator_plus(self._model(params))

    def member(self, base: Any, params: Any) -> Any:
        if self.kind == "agent":  # the function gives the whole agent: it replaces the base model
            p = self._params(params)
            try:
                return as_system(self.fn(*p) if len(p) != 1 else self.fn(p[0]))
            except TypeError:
                return as_system(self.fn(np.asarray(p)))
        return super().member(base, params)

    def membership(self) -> Membership:
        rng = np.random.default_rng(0)
        pts = self.vertices()[:16] + [tuple(rng.uniform(lo, hi) for lo, hi in self.box) for _ in range(8)]
        checks = []
        verdicts = []
        for p in pts:
            dl = self.delta(p)
            v = _certify_ni(dl)
            d0 = _at_zero(dl)
            dinf = _at_inf(dl)
            ok = v == "holds" and d0 is not None and d0 > 0 and dinf >= 0
            checks.append((dict(zip(self.names, p)), f"{v}; delta(0) = {d0}, delta(inf) = {dinf}"))
            verdicts.append(ok if v in ("holds", "fails") else None)
        if any(v is False for v in verdicts):
            return Membership(
                False, "a sampled member is outside the class (see vertex_checks)", "sampled", tuple(checks)
            )
        return Membership(
            None,
            "every sampled member (vertices + 8 seeded random points) is in the class; "
            "not a proof for the whole box",
            "sampled",
            tuple(checks),
        )


@dataclass(frozen=True)
class ActuatorLag(UncertaintyFamily):
    """Agent ``1/(s (tau s + 1))`` (an actuator lag), ``tau in [lo, hi]``.

    Not in Theorem 3's class: ``delta = 1/(s(tau s+1)) - 1/s = -tau/(tau s + 1)``.

    Parameters
    ----------
    tau : float or (float, float), default (0.0, 0.2)
        The lag time constant: a number or a ``(lo, hi)`` interval with lower end >= 0.
    """

    tau: tuple[float, float] = (0.0, 0.2)
    names = ("tau",)

    def __post_init__(self) -> None:
        object.__setattr__(self, "tau", _box("tau", self.tau, lo_min=0.0))

    @property
    def box(self) -> tuple[tuple[float, float], ...]:
        return (self.tau,)

    def delta(self, params: Any) -> Poly:
        (tau,) = self._params(params)
        return [-_q(tau)], ([_q(tau), Fraction(1)] if tau > 0 else [Fraction(1)])

    def agent(self, params: Any) -> Poly:
        (tau,) = self._params(params)
        return [Fraction(1)], [_q(tau), Fraction(1), Fraction(0)] if tau > 0 else [Fraction(1), Fraction(0)]

    def member(self, base: Any, params: Any) -> Any:
        """``base(s) / (tau s + 1)``: the same actuator lag in front of any agent.

        Parameters
        ----------
        base : system-like
            The agent's nominal model (anything :func:`nisynth.as_system` accepts).
        params : dict or array_like of float
            The lag ``tau`` (one parameter).

        Returns
        -------
        control.TransferFunction or control.StateSpace
            ``base`` in series with ``1/(tau s + 1)`` (``base`` itself when ``tau = 0``).
        """
        import control

        (tau,) = self._params(params)
        sys_ = as_system(base).to_control()
        return sys_ * control.tf([1.0], [float(tau), 1.0]) if tau > 0 else sys_

    def sup_norm(self) -> float:
        return self.tau[1]

    def membership(self) -> Membership:
        checks = self._vertex_checks()
        return Membership(
            False,
            "agent 1/(s(tau s+1)) = 1/s + delta with delta = -tau/(tau s + 1): "
            "for tau > 0, delta(0) = -tau < 0 and Im delta(jw) = tau^2 w/(1 + tau^2 w^2) > 0 "
            "for w > 0, so delta is not NI (and tau = 0 gives delta = 0 with delta(0) = 0, "
            "not > 0); "
            "Theorem 3 does not apply — k* is computed per member instead",
            "symbolic",
            checks,
        )


def _at_zero(p: Poly) -> float | None:
    n, d = p
    return None if d[-1] == 0 else float(n[-1] / d[-1])


def _at_inf(p: Poly) -> float:
    n, d = p
    dn = len(n) - 1
    dd = len(d) - 1
    if dn < dd:
        return 0.0
    return float(n[0] / d[0])


# =================================================================================== robust k*
@dataclass(frozen=True)
class RobustKStar(Result):
    """Outcome of :func:`robust_kstar`.

    Attributes
    ----------
    value : float
        Smallest ``k*(delta)`` found over the family (an upper bound on the robust k*; exact
        per member).
    worst : dict
        Parameters of the worst member found.
    how : str
        ``"vertex"``, ``"random"`` or ``"refinement"``.
    nominal : float
        ``k*`` with ``delta = 0`` (agents ``1/s``).
    evaluations : int
    membership : Membership
    proven : tuple of str
        Statements that are proven (e.g. zero exclusion from the NI margin) or verified.
    proven_k : float
        A gain at which every member is proven stable by :func:`ni_margin` (``nan`` if none).
    warnings : tuple of str
    samples : tuple of (tuple, float)
        Every evaluated ``(params, k*)``.
    """

    value: float
    worst: dict
    how: str
    nominal: float
    evaluations: int
    membership: Membership
    proven: tuple[str, ...] = ()
    proven_k: float = math.nan
    warnings: tuple[str, ...] = ()
    samples: tuple[tuple[tuple[float, ...], float], ...] = field(default=(), repr=False)

    def to_dict(self) -> dict:
        return to_jsonable(
            {
                "value": self.value,
                "worst": self.worst,
                "how": self.how,
                "nominal": self.nominal,
                "evaluations": self.evaluations,
                "membership": self.membership.to_dict(),
                "proven": list(self.proven),
                "proven_k": self.proven_k,
                "warnings": list(self.warnings),
            }
        )

    def explain(self) -> str:
        lines = [
            f"robust k* <= {self.value:.10g} (worst member {self.worst}, found by {self.how}; "
            f"nominal k* = {self.nominal:.10g}; {self.evaluations} members evaluated exactly)",
            f"  Theorem 3 class: {self.membership.in_class} — {self.membership.reason}",
        ]
        for p in self.proven:
            lines.append(f"  {p}")
        for w in self.warnings:
            lines.append(f"  warning: {w}")
        return "\n".join(lines)


def _loop_of(Cnd: Poly, agent: Poly) -> Poly:
    return (
        list(fractions_hi(fmpq_poly_hi(Cnd[0]) * fmpq_poly_hi(agent[0]))),
        list(fractions_hi(fmpq_poly_hi(Cnd[1]) * fmpq_poly_hi(agent[1]))),
    )


def robust_kstar(
    C: Any,
    net: Any,
    family: UncertaintyFamily,
    *,
    n_samples: int = 64,
    seed: int = 0,
    refine: bool = True,
    agents: Any = None,
    uncertain: Any = None,
) -> RobustKStar:
    """Worst ``k*`` over an uncertainty family (homogeneous agents ``family.agent(p)``).

    With ``agents`` (one model per agent: a heterogeneous team) the member for parameters ``p``
    replaces each agent ``i`` in ``uncertain`` (default: every agent) by ``family.member(agents[i],
    p)`` and its ``k*`` is the heterogeneous ``k*`` of :func:`nisynth.kstar` (closed-loop state
    matrix; numerical evidence for the absence of earlier crossings, as there). The search is the
    same (vertices, seeded samples, optional refinement); the zero-exclusion proof below is for
    homogeneous teams only.

    Every member's ``k*(p) = GM(C(s) G_p(s)) / lambda_max(L_M)`` is exact
    (``nisynth.analysis.kstar.scalar_stable_set``). The infimum over the box is searched by
    (i) all vertices, (ii) ``n_samples`` seeded uniform samples, (iii) a bounded Powell
    minimisation started at the worst point found — so ``value`` is an upper bound on the true
    infimum, attained by ``worst``. Proven: when the family is in Theorem 3's class with a known
    ``sup ||delta||_inf = gamma_f``, every member is stable at any gain k with
    ``ni_margin(C, net, k).gamma > gamma_f`` (zero exclusion); ``proven_k`` is the largest such k
    found by bisection on ``(0, nominal k*)``. Monotonicity of ``k*`` in each parameter along the
    worst point is checked on 9 points and reported as observed (not proven).

    Parameters
    ----------
    C : system-like
        The SISO controller (anything :func:`nisynth.as_system` accepts).
    net : Network or array_like
        A :class:`nisynth.Network` or a symmetric ``L_M`` satisfying Assumption 1.
    family : UncertaintyFamily
        The uncertainty family (e.g. :class:`nisynth.FirstOrder`, :class:`nisynth.Sum`).
    n_samples : int, default 64
        Number of seeded uniform random samples of the box (>= 0).
    seed : int, default 0
        Seed of the random samples.
    refine : bool, default True
        Run the bounded Powell minimisation from the worst point found (homogeneous teams
        only).
    agents : sequence of system-like, optional
        One nominal model per agent (a heterogeneous team); default: homogeneous agents
        ``family.agent(p)``.
    uncertain : iterable of int, optional
        With ``agents``: the indices of the agents that carry the uncertainty; default every
        agent.

    Returns
    -------
    RobustKStar
        The worst member found, the nominal ``k*``, the family's membership in Theorem 3's
        class, what is proven and every evaluated sample.
    """
    if not isinstance(family, UncertaintyFamily):
        raise ArgumentError(f"family must be an UncertaintyFamily, got {type(family).__name__}")
    if n_samples < 0:
        raise ArgumentError(f"n_samples must be >= 0, got {n_samples}")
    view = as_lm(net)
    if agents is not None:
        return _robust_kstar_hetero(C, net, view, family, agents, uncertain, n_samples, seed)
    lam = view.lam[0]
    Cs = as_system(C)
    if not Cs.is_siso:
        raise ModelError("robust_kstar needs a SISO controller (homogeneous decoupled loops)")
    Cn, Cd, _ = rational_coefficients(Cs)
    box = family.box
    samples: list[tuple[tuple[float, ...], float]] = []

    def kfun(p: Any) -> float:
        p = tuple(float(min(max(x, lo), hi)) for x, (lo, hi) in zip(np.atleast_1d(p), box))
        num, den = _loop_of((Cn, Cd), family.agent(p))
        S = scalar_stable_set(num, den)
        val = S.gm / lam if S.gm not in (0.0, math.inf) else S.gm
        samples.append((p, float(val)))
        return float(val)

    nominal_num, nominal_den, _ = loop_polynomials(Cs)
    S0 = scalar_stable_set(nominal_num, nominal_den)
    nominal = S0.gm / lam if S0.gm not in (0.0, math.inf) else S0.gm
    best_val, best_p, how = math.inf, None, "none"
    for v in family.vertices():
        val = kfun(v)
        if val < best_val:
            best_val, best_p, how = val, v, "vertex"
    rng = np.random.default_rng(seed)
    for _ in range(n_samples):
        p = tuple(rng.uniform(lo, hi) if hi > lo else lo for lo, hi in box)
        val = kfun(p)
        if val < best_val:
            best_val, best_p, how = val, p, "random"
    warnings: list[str] = []
    free = [i for i, (lo, hi) in enumerate(box) if hi > lo]
    if refine and free and best_p is not None and math.isfinite(best_val):
        from scipy.optimize import minimize

        x0 = np.array(best_p, dtype=float)

        def sub(z: np.ndarray) -> float:
            x = x0.copy()
            x[free] = z
            v = kfun(x)
            return v if math.isfinite(v) else 1e300

        res = minimize(
            sub,
            x0[free],
            method="Powell",
            bounds=[box[i] for i in free],
            options={"xtol": 1e-8, "ftol": 1e-12, "maxfev": 300},
        )
        if res.fun < best_val:
            x = x0.copy()
            x[free] = res.x
            best_val, best_p, how = float(res.fun), tuple(float(t) for t in x), "refinement"
    proven: list[str] = []
    # monotonicity along each parameter through the worst point (observed)
    if best_p is not None:
        for i in free:
            lo, hi = box[i]
            vals = []
            for t in np.linspace(lo, hi, 9):
                x = list(best_p)
                x[i] = float(t)
                vals.append(kfun(x))
            dif = np.diff(vals)
            if np.all(dif <= 1e-12 * max(1.0, abs(best_val))):
                proven.append(
                    f"observed (9 points, not proven): k* non-increasing in {family.names[i]} "
                    "through the worst member"
                )
            elif np.all(dif >= -1e-12 * max(1.0, abs(best_val))):
                proven.append(
                    f"observed (9 points, not proven): k* non-decreasing in {family.names[i]} "
                    "through the worst member"
                )
    mem = family.membership()
    proven_k = math.nan
    gf = family.sup_norm()
    if mem.in_class and gf is not None and math.isfinite(gf) and math.isfinite(nominal) and nominal > 0:
        lo, hi = 0.0, nominal
        for _ in range(30):
            mid = (lo + hi) / 2
            if ni_margin(C, view, mid).gamma > gf:
                lo, proven_k = mid, mid
            else:
                hi = mid
        if math.isfinite(proven_k):
            proven.append(
                f"proven: at k = {proven_k:.8g} every member is stable (sup ||delta||_inf = "
                f"{gf:.6g} < ni_margin gamma*(k); zero exclusion for stable NI delta)"
            )
    elif not mem.in_class:
        warnings.append(
            "the family is not (proven to be) in Theorem 3's class: no zero-exclusion bound; "
            "the value rests on the exact per-member k* only"
        )
    return RobustKStar(
        float(best_val),
        dict(zip(family.names, best_p or ())),
        how,
        float(nominal),
        len(samples),
        mem,
        tuple(proven),
        float(proven_k),
        tuple(warnings),
        tuple(samples),
    )


def _robust_kstar_hetero(
    C: Any,
    net: Any,
    view: Any,
    family: UncertaintyFamily,
    agents: Any,
    uncertain: Any,
    n_samples: int,
    seed: int,
) -> RobustKStar:
    """Heterogeneous teams: see :func:`robust_kstar`."""
    from .kstar import kstar

    base = [as_system(a, square=True) for a in agents]
    if len(base) != view.M:
        raise ArgumentError(f"agents has {len(base)} models for {view.M} agents")
    idx = set(range(view.M)) if uncertain is None else {int(i) for i in uncertain}
    if not idx <= set(range(view.M)):
        raise ArgumentError(f"uncertain must list agent indices in 0..{view.M - 1}, got {sorted(idx)}")
    samples: list[tuple[tuple[float, ...], float]] = []

    def kfun(p: Any) -> float:
        p = tuple(float(x) for x in np.atleast_1d(p))
        team = [family.member(a, p) if i in idx else a for i, a in enumerate(base)]
        val = float(kstar(C, net, agents=team).value)
        samples.append((p, val))
        return val

    nominal = float(kstar(C, net, agents=base).value)
    best_val, best_p, how = math.inf, None, "none"
    for v in family.vertices():
        val = kfun(v)
        if val < best_val:
            best_val, best_p, how = val, tuple(v), "vertex"
    rng = np.random.default_rng(seed)
    for _ in range(n_samples):
        p = tuple(rng.uniform(lo, hi) if hi > lo else lo for lo, hi in family.box)
        val = kfun(p)
        if val < best_val:
            best_val, best_p, how = val, p, "random"
    warnings = [
        "heterogeneous team: each member's k* comes from the closed-loop state matrix (numerical "
        "evidence for the absence of an earlier crossing); no zero-exclusion proof"
    ]
    return RobustKStar(
        float(best_val),
        dict(zip(family.names, best_p or ())),
        how,
        nominal,
        len(samples),
        family.membership(),
        (),
        math.nan,
        tuple(warnings),
        tuple(samples),
    )


# =================================================================================== NI margin
@dataclass(frozen=True)
class NIMargin(Result):
    """Outcome of :func:`ni_margin`.

    Attributes
    ----------
    gamma : float
        ``gamma*(k)`` (``0.0`` when the nominal loop is not stable, ``math.inf`` when no
        ``z_i(w)`` has ``Im <= 0``).
    omega : float
        Frequency where the minimum is attained.
    mode : float
        Laplacian eigenvalue attaining it.
    k : float
    nominal_stable : bool
    grid_check : float
        Minimum of ``|z_i(w)|`` over ``Im z_i <= 0`` on a dense logarithmic grid (an upper bound
        on ``gamma``, cross-check only).
    statement : str
        What is proven.
    warnings : tuple of str
    """

    gamma: float
    omega: float
    mode: float
    k: float
    nominal_stable: bool
    grid_check: float
    statement: str
    warnings: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        return to_jsonable(
            {
                "gamma": self.gamma,
                "omega": self.omega,
                "mode": self.mode,
                "k": self.k,
                "nominal_stable": self.nominal_stable,
                "grid_check": self.grid_check,
                "statement": self.statement,
                "warnings": list(self.warnings),
            }
        )

    def explain(self) -> str:
        lines = [
            f"NI robustness margin at k = {self.k:.8g}: gamma* = {self.gamma:.10g} (at w = "
            f"{self.omega:.6g} rad/s, lambda = {self.mode:.6g}); grid cross-check "
            f"{self.grid_check:.10g}",
            f"  {self.statement}",
        ]
        for w in self.warnings:
            lines.append(f"  warning: {w}")
        return "\n".join(lines)


_STATEMENT = (
    "proven (zero exclusion): for every stable NI delta with ||delta||_inf < gamma* and "
    "1 + k lambda_i C(inf) tau delta(inf) != 0 (tau in [0, 1]), agents 1/s + delta keep the loop "
    "stable; tightness over the NI class is not claimed"
)


def ni_margin(C: Any, net: Any, k: float) -> NIMargin:
    """NI robustness margin ``gamma*(k)`` (docs/theory.md §7.10), grid-free.

    With ``z_i(w) = -1/(lambda_i k C(jw)) - 1/(jw)``, ``gamma* = min`` over i and over ``w > 0``
    with ``Im z_i(w) <= 0`` of ``|z_i(w)|``. Writing ``C = N/D``, ``g = k lambda_i`` and
    ``p = s D + g N``: ``z = -p(jw)/(g jw N(jw))``, so ``|z|^2 = A(x)/B(x)`` with
    ``A = |p(jw)|^2``, ``B = g^2 x |N(jw)|^2`` and ``Im z = Re(p(jw) conj N(jw)) / (g w |N|^2)``,
    all polynomials in ``x = w^2``. The feasible set ``{x > 0 : R(x) = Re(p conj N) <= 0}`` is a
    union of intervals with end points at the positive roots of R; the minimum of ``A/B`` is at
    an end point or at a root of ``A'B - AB'`` inside — all isolated exactly (Arb), evaluated in
    ball arithmetic. A dense logarithmic grid is evaluated as a cross-check.

    What is proven. Let C be stable with ``k lambda_i`` in the stable set of ``g C(s)/s`` for all
    i (nominal stability). For a stable NI ``delta`` with ``||delta||_inf <= gamma < gamma*`` the
    mode polynomial ``s D D_d + g N (D_d + tau s N_d)`` depends continuously on ``tau in [0, 1]``;
    at ``tau = 0`` its roots are the nominal ones and the (stable) poles of delta; a root on the
    imaginary axis at ``jw``, ``w > 0`` needs ``tau delta(jw) = z_i(w)``, impossible because
    ``tau delta(jw)`` lies in the closed lower half-disk of radius ``gamma < gamma*`` (NI) while
    ``z_i(w)`` is outside it; ``s = 0`` is never a root (``g N(0) D_d(0) != 0``); the degree is
    constant when ``1 + g C(inf) tau delta(inf) != 0``. Hence stability (zero exclusion). Not
    claimed: that some NI delta with ``||delta||_inf = gamma*`` destabilizes (tightness).

    Parameters
    ----------
    C : system-like
        The SISO controller (anything :func:`nisynth.as_system` accepts).
    net : Network or array_like
        A :class:`nisynth.Network` or a symmetric ``L_M`` satisfying Assumption 1; all its
        eigenvalues are used when the network is small enough, otherwise only ``lambda_max``
        (with a warning).
    k : float
        The gain, finite and > 0.

    Returns
    -------
    NIMargin
        ``gamma*(k)`` with the frequency and mode attaining it (``gamma = 0`` when the nominal
        loop is not stable at ``k``).
    """
    try:
        k = float(k)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"k must be a finite gain > 0, got {k!r}") from exc
    if not (math.isfinite(k) and k > 0):
        raise ArgumentError(f"k must be a finite gain > 0, got {k!r}")
    view = as_lm(net)
    Cs = as_system(C)
    if not Cs.is_siso:
        raise ModelError("ni_margin needs a SISO controller")
    ev = view.eigenvalues()
    warnings: list[str] = []
    if ev is None:
        lam = view.lam[0]
        ev = np.array([lam])
        warnings.append("network too large for all eigenvalues: only lambda_max was used")
    lams = np.unique(np.round(np.asarray(ev, dtype=float), 12))
    num, den, _ = loop_polynomials(Cs)
    S = scalar_stable_set(num, den)
    nominal = bool(np.all(S.contains(k * lams)))
    if not nominal:
        return NIMargin(
            0.0,
            math.nan,
            math.nan,
            float(k),
            False,
            0.0,
            "nominal loop not stable at this k: no margin",
            tuple(warnings),
        )
    Cn, Cd, _ = rational_coefficients(Cs)
    N = fmpq_poly_hi(Cn)
    D = fmpq_poly_hi(Cd)
    x = flint.fmpq_poly([0, 1])
    s = flint.fmpq_poly([0, 1])
    ne, no = even_odd_fmpq(N)
    best = (math.inf, math.nan, math.nan)
    old = flint.ctx.prec
    flint.ctx.prec = 160
    try:
        for lam in lams:
            gq = Fraction(float(k * lam))
            g = flint.fmpq(gq.numerator, gq.denominator)
            p = s * D + N * g
            pe, po = even_odd_fmpq(p)
            A = pe * pe + x * po * po
            B = (g * g) * x * (ne * ne + x * no * no)
            R = pe * ne + x * po * no
            cands: list[flint.arb] = []
            for poly in (R, A.derivative() * B - A * B.derivative()):
                if poly.is_zero() or poly.degree() <= 0:
                    continue
                sq = poly // poly.gcd(poly.derivative())
                for root, _m in sq.complex_roots():
                    if root.imag == 0 and root.real > 0:
                        cands.append(root.real)
            Ra, Aa, Ba = flint.arb_poly(R), flint.arb_poly(A), flint.arb_poly(B)
            for xr in cands:
                rv = Ra(xr)
                if rv > 0:
                    continue
                bv = Ba(xr)
                if not bv > 0:
                    continue
                f = Aa(xr) / bv
                fv = float(f.mid())
                if fv < best[0]:
                    best = (fv, float(xr.sqrt().mid()), float(lam))
            # the feasible set reaching w -> inf
            if not R.is_zero() and R[R.degree()] < 0 and A.degree() <= B.degree():
                lim = float(A[A.degree()] / B[B.degree()]) if A.degree() == B.degree() else 0.0
                if lim < best[0]:
                    best = (lim, math.inf, float(lam))
    finally:
        flint.ctx.prec = old
    gamma = math.sqrt(best[0]) if math.isfinite(best[0]) else math.inf
    grid = _grid_margin(Cs, lams, k)
    if math.isfinite(grid) and grid < gamma * (1 - 1e-7):
        warnings.append(
            f"the dense grid found |z| = {grid:.10g} below the exact minimum {gamma:.10g}; "
            "the exact computation is suspect and the grid value is reported"
        )
        gamma = grid
    return NIMargin(float(gamma), best[1], best[2], float(k), True, float(grid), _STATEMENT, tuple(warnings))


def _grid_margin(Cs: Any, lams: np.ndarray, k: float) -> float:
    from ..lti import freqresp

    w = np.geomspace(1e-4, 1e4, 4000)
    Cj = freqresp(Cs, w)[:, 0, 0]
    z = -1.0 / (k * lams[:, None] * Cj[None, :]) - 1.0 / (1j * w[None, :])
    mask = z.imag <= 0
    return float(np.min(np.abs(z[mask]))) if np.any(mask) else math.inf


# ------------------------------------------------------------------------- problem files
_FAMILIES = {
    "first_order": (FirstOrder, ("d", "tau")),
    "resonant": (Resonant, ("d", "wn", "zeta")),
    "actuator_lag": (ActuatorLag, ("tau",)),
}


def family_from_dict(table: Any, *, file: str | None = None) -> UncertaintyFamily:
    """Build an uncertainty family from a problem file's ``[uncertainty]`` table.

    ``family = "first_order" | "resonant" | "actuator_lag"`` with one ``[lo, hi]`` interval per
    parameter (first_order: d, tau; resonant: d, wn, zeta; actuator_lag: tau), or
    ``family = "sum"`` with ``parts = [{family = ..., ...}, ...]``. Unknown keys and bad
    values raise :class:`nisynth.errors.ProblemError` naming the key.
    """
    from ..errors import NisynthError, ProblemError

    def err(msg: str, key: str | None = None) -> ProblemError:
        return ProblemError(msg, file=file, section="uncertainty", key=key)

    if not isinstance(table, dict):
        raise err(f"must be a table, got {type(table).__name__}")
    fam = table.get("family")
    if fam == "sum":
        bad = sorted(set(table) - {"family", "parts"})
        if bad:
            raise err(f"unknown key(s) {bad} for family 'sum'", bad[0])
        parts = table.get("parts")
        if not isinstance(parts, list) or not parts:
            raise err("family 'sum' needs a non-empty list of parts", "parts")
        return Sum(*(family_from_dict(p, file=file) for p in parts))
    if fam not in _FAMILIES:
        raise err(f"family must be one of {sorted(_FAMILIES) + ['sum']}, got {fam!r}", "family")
    cls, params = _FAMILIES[fam]
    bad = sorted(set(table) - {"family", *params})
    if bad:
        raise err(f"unknown key(s) {bad} for family {fam!r}; parameters: {list(params)}", bad[0])
    kwargs = {}
    for p in params:
        if p in table:
            v = table[p]
            if (
                not isinstance(v, list)
                or len(v) != 2
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
            ):
                raise err(f"must be an interval [lo, hi] of numbers, got {v!r}", p)
            kwargs[p] = (float(v[0]), float(v[1]))
    try:
        return cls(**kwargs)
    except NisynthError as exc:
        raise err(str(exc), next(iter(kwargs), None)) from exc
