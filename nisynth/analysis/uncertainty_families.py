"""Uncertainty families of agent models and their parsing from problem files.

Agents are ``G(s) = 1/s + delta(s)`` (per axis). Theorem 3 of the reference paper
(docs/theory.md §7.10) covers every ``delta`` that is stable NI with ``delta(0) > 0`` and
``delta(inf) >= 0``. The families here are parametric boxes of such ``delta`` (or, for
:class:`ActuatorLag`, of agents outside that class); :meth:`UncertaintyFamily.membership` says
which, with the reason (:class:`nisynth.analysis.uncertainty_membership.Membership`).

Families
--------
* :class:`FirstOrder`: ``delta(s) = d/(tau s + 1)``; for ``d > 0``, ``tau >= 0``,
  ``Im delta(jw) = -d tau w/(1 + tau^2 w^2) <= 0``, ``delta(0) = d``, ``delta(inf) = 0``.
* :class:`Resonant`: ``delta(s) = d wn^2/(s^2 + 2 zeta wn s + wn^2)``;
  ``Im delta(jw) = -2 d zeta wn^3 w/|wn^2 - w^2 + 2j zeta wn w|^2``, and
  ``||delta||_inf = d/(2 zeta sqrt(1 - zeta^2))`` for ``zeta < 1/sqrt 2`` (else ``d``).
* :class:`Sum`: ``delta_1 + delta_2 + ...``; NI is closed under sums (docs/theory.md §3.5).
* :class:`Custom`: a user function of the parameters giving ``delta`` or the whole agent; its
  membership is only sampled.
* :class:`ActuatorLag`: the agent ``1/(s (tau s + 1))``, i.e. ``delta = -tau/(tau s + 1)``,
  which is not NI for ``tau > 0``.

Every ``delta`` and agent model is written as exact ``(num, den)`` coefficients
(:data:`~nisynth.analysis.uncertainty_membership.Poly`); :func:`integrator_plus` forms
``1/s + delta(s)``.

Problem files
-------------
:func:`family_from_dict` builds a family from a problem file's ``[uncertainty]`` table.
"""

from __future__ import annotations

import itertools
import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import flint
import numpy as np

from ..errors import ArgumentError
from ..lti import as_system
from ..poly import fmpq_poly_hi, fractions_hi
from .kstar import rational_coefficients
from .uncertainty_membership import Membership, Poly, at_inf, at_zero, certify_ni

__all__ = [
    "UncertaintyFamily",
    "integrator_plus",
    "FirstOrder",
    "Resonant",
    "Sum",
    "Custom",
    "ActuatorLag",
    "family_from_dict",
]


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
            out.append((dict(zip(self.names, v)), certify_ni(self.delta(v))))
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
        known = [v for v in vals if v is not None]
        return None if len(known) < len(vals) else float(sum(known))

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
            v = certify_ni(dl)
            d0 = at_zero(dl)
            dinf = at_inf(dl)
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
