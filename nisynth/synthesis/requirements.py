"""Written requirements on a distributed SNI controller, and the strictness measure.

A :class:`Requirements` says what ``C(s)`` must be (order, relative degree, pole and zero
regions, ``C(0)``, high-frequency gain cap, SNI strictness floor), which network(s) and agent
models it must serve, which constraints must hold (``kstar_min``, ``delay_margin_min``,
``single_agent_loss``) and what to optimise (``objective``). It is read from a problem file's
``[requirements]`` table by :func:`requirements_from_dict`.

SNI strictness (used as a floor during synthesis and reported for every controller)
    Write ``C = N/D`` (D Hurwitz) and ``Im C(jw) = -w q(w^2)/d(w^2)`` with ``d(x) = |D(jw)|^2``
    and ``q(x) = N_e(x) D_o(x) - N_o(x) D_e(x)`` (``P(jw) = P_e(w^2) + jw P_o(w^2)``;
    docs/theory.md §5.4). The *strictness* is

    ``sigma(C) = min_{x >= 0} (w_s / C(0)) * q(x)/d(x) * (1 + x/w_s^2)^2``

    with a reference frequency ``w_s`` (``strictness_omega``, default 1 rad/s). ``q/d`` is
    ``-Im C(jw)/w``; the factor ``(1 + x/w_s^2)^2`` compensates its fastest admissible decay
    (``w^-4``, relative degree two: an SNI controller has relative degree at most two), and
    ``w_s/C(0)`` makes sigma dimensionless and invariant under ``C -> a C`` (a > 0) and under the
    frequency scaling ``s -> s/a, w_s -> a w_s``. ``sigma > 0`` iff ``Im C(jw) < 0`` for all
    ``w > 0`` *with margin at both ends*: ``-Im C(jw) >= c w`` near 0 and ``>= c w^-3`` at
    infinity (the SSNI-type end conditions) — so sigma is a margin, not just a sign. It is
    computed grid-free (:func:`strictness`): the minimum of a rational function on
    ``[0, inf)`` is at ``x = 0``, at ``x -> inf`` or at a positive real root of the numerator of
    its derivative, isolated rigorously with python-flint (Arb) on the exact rational
    coefficients, and evaluated in ball arithmetic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import flint
import numpy as np

from ..errors import ArgumentError, ProblemError
from ..lti import as_system
from ..poly import fmpq_poly_hi, frequency_polys_fmpq
from ..results import to_jsonable

__all__ = [
    "Requirements",
    "requirements_from_dict",
    "strictness",
    "Strictness",
    "check_controller",
    "OBJECTIVES",
    "ill_posed",
    "structural_infeasibility",
    "numden",
]

OBJECTIVES = ("kstar", "robust_kstar", "ni_margin", "decay")
_LOSS = ("none", "require", "pin", "connect")

_KEYS = (
    "objective",
    "order",
    "relative_degree",
    "c0",
    "hf_gain_cap",
    "pole_magnitude",
    "zero_magnitude",
    "min_damping",
    "zero_min_damping",
    "strictness_min",
    "strictness_omega",
    "kstar_min",
    "delay_margin_min",
    "single_agent_loss",
    "k",
    "k_fraction",
    "networks",
    "uncertainty",
    "n_starts",
    "seed",
    "n_members",
)


@dataclass(frozen=True, eq=False)
class Requirements:
    """What a synthesized controller must satisfy, and what it optimises (immutable).

    Attributes
    ----------
    network : nisynth.network.Network
        The nominal network (the problem's ``[network]``).
    networks : tuple of Network
        Further networks the same controller must serve (k* is the worst over all).
    order : int
        Denominator degree n of ``C(s)`` (SISO).
    relative_degree : int
        Minimum relative degree r (numerator degree <= n - r); SNI needs the actual one <= 2.
    c0 : (float, float)
        Bounds on ``C(0)`` (equal ends: fixed).
    hf_gain_cap : float or None
        Cap on ``lim_{s->inf} s^r C(s)`` (``math.inf``/None: none).
    pole_magnitude, zero_magnitude : (float, float)
        Magnitude bounds (rad/s) of every pole / zero (``zero_magnitude`` may be ``(0, inf)``).
    min_damping, zero_min_damping : float
        Minimum damping ratio of the poles / zeros (real roots have damping 1). Zeros are always
        in the open left half plane.
    strictness_min : float
        Floor on :func:`nisynth.synthesis.strictness` (> 0).
    strictness_omega : float
        Reference frequency ``w_s`` of the strictness measure (rad/s).
    objective : {"kstar", "robust_kstar", "ni_margin", "decay"}
    kstar_min, delay_margin_min : float or None
        Constraints (the delay margin is at the operating gain ``k``).
    single_agent_loss : {"none", "require", "pin", "connect"}
        ``"require"``: Assumption 1 must survive the removal of any one agent and the remaining
        agents must stay stable (DIC); ``"pin"``/``"connect"``: the same after the stated repair
        (:meth:`nisynth.network.Network.repair`).
    k, k_fraction : float or None
        Operating gain (absolute, or as a fraction of the design's k*) for ``ni_margin``,
        ``decay`` and ``delay_margin_min``.
    uncertainty : UncertaintyFamily or None
        Agent family for ``robust_kstar`` (default: the problem's ``[uncertainty]``).
    n_members : int
        Members of the family used inside the optimisation (vertices + interior samples).
    reference : LTISystem or None
        The problem's ``[controller]`` (used by ``strictness_min = "reference"`` and in reports).
    scenario : Scenario or None
        Simulation scenario used to verify the design.
    n_starts, seed : int
    source : str
        Where the requirements came from (file name).
    """

    network: Any
    order: int = 4
    relative_degree: int = 2
    c0: tuple[float, float] = (0.0, math.inf)
    hf_gain_cap: float = math.inf
    pole_magnitude: tuple[float, float] = (0.0, math.inf)
    zero_magnitude: tuple[float, float] = (0.0, math.inf)
    min_damping: float = 0.0
    zero_min_damping: float = 0.0
    strictness_min: float = 1e-6
    strictness_omega: float = 1.0
    objective: str = "kstar"
    kstar_min: float | None = None
    delay_margin_min: float | None = None
    single_agent_loss: str = "none"
    k: float | None = None
    k_fraction: float | None = None
    networks: tuple = ()
    uncertainty: Any = None
    n_members: int = 5
    reference: Any = None
    scenario: Any = field(default=None, repr=False)
    n_starts: int = 6
    seed: int = 0
    source: str = ""

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise ArgumentError(f"objective must be one of {OBJECTIVES}, got {self.objective!r}")
        if self.single_agent_loss not in _LOSS:
            raise ArgumentError(f"single_agent_loss must be one of {_LOSS}, got {self.single_agent_loss!r}")
        if not isinstance(self.order, int) or self.order < 1:
            raise ArgumentError(f"order must be an integer >= 1, got {self.order!r}")
        if not isinstance(self.relative_degree, int) or not 1 <= self.relative_degree <= self.order:
            raise ArgumentError(
                f"relative_degree must be an integer in [1, order = {self.order}], "
                f"got {self.relative_degree!r} (a strictly proper controller)"
            )
        for name in ("c0", "pole_magnitude", "zero_magnitude"):
            lo, hi = getattr(self, name)
            if not (0 <= lo <= hi) or math.isnan(lo) or math.isnan(hi):
                raise ArgumentError(f"{name} must be an interval 0 <= lo <= hi, got {(lo, hi)}")
        if not self.strictness_min > 0:
            raise ArgumentError(f"strictness_min must be > 0 (SNI with a margin), got {self.strictness_min}")
        if self.objective in ("ni_margin", "decay") and self.k is None:
            raise ArgumentError(f"objective {self.objective!r} needs an absolute operating gain k")

    @property
    def all_networks(self) -> tuple:
        """Every network the controller must serve (nominal, extra, and single-agent losses)."""
        return (self.network, *self.networks)

    def to_dict(self) -> dict:
        """The requirements as a JSON-ready dict: the scalar settings, the number of networks
        served and the ``repr`` of the uncertainty family.

        Returns
        -------
        dict
        """
        keys = (
            "order",
            "relative_degree",
            "c0",
            "hf_gain_cap",
            "pole_magnitude",
            "zero_magnitude",
            "min_damping",
            "zero_min_damping",
            "strictness_min",
            "strictness_omega",
            "objective",
            "kstar_min",
            "delay_margin_min",
            "single_agent_loss",
            "k",
            "k_fraction",
            "n_members",
            "n_starts",
            "seed",
            "source",
        )
        d = {k: getattr(self, k) for k in keys}
        d["networks"] = len(self.all_networks)
        d["uncertainty"] = repr(self.uncertainty) if self.uncertainty is not None else None
        return to_jsonable(d)


# ================================================================================ strictness
@dataclass(frozen=True)
class Strictness:
    """Value of the strictness measure and where it is attained (see
    :func:`nisynth.synthesis.strictness`).

    Attributes
    ----------
    value : float
        ``sigma(C)``: a rigorous lower end of the enclosure of the minimum; negative (possibly
        ``-inf``) when ``Im C(jw) > 0`` somewhere.
    x : float
        ``w^2`` at the minimiser (``math.inf``: the limit at infinity); ``omega`` is ``sqrt(x)``.
    omega_ref : float
        The reference frequency ``w_s`` (rad/s).
    method : str
        How the minimum was computed.
    """

    value: float
    x: float
    omega_ref: float
    method: str = "exact critical points (Arb root isolation), ball evaluation"

    @property
    def omega(self) -> float:
        return math.sqrt(self.x) if math.isfinite(self.x) else math.inf

    def to_dict(self) -> dict:
        """The measure as a JSON-ready dict (``value``, ``x``, ``omega``, ``omega_ref``, ``method``).

        Returns
        -------
        dict
        """
        return to_jsonable(
            {
                "value": self.value,
                "x": self.x,
                "omega": self.omega,
                "omega_ref": self.omega_ref,
                "method": self.method,
            }
        )


def _qd(C: Any) -> tuple[flint.fmpq_poly, flint.fmpq_poly, Fraction]:
    cs = as_system(C)
    if not cs.is_siso:
        raise ArgumentError("the strictness measure is defined for SISO controllers")
    if cs.rational is not None:
        num, den = [Fraction(c) for c in cs.rational[0]], [Fraction(c) for c in cs.rational[1]]
    else:
        nf, df = numden(cs)
        num, den = [Fraction(float(c)) for c in nf], [Fraction(float(c)) for c in df]
    q, d, _ = frequency_polys_fmpq(fmpq_poly_hi(num), fmpq_poly_hi(den))
    if d(0) == 0:
        raise ArgumentError("C has a pole at the origin: C(0) and the strictness are undefined")
    c0 = Fraction(num[-1]) / Fraction(den[-1])
    return q, d, c0


def strictness(C: Any, omega_ref: float = 1.0) -> Strictness:
    """SNI strictness ``sigma(C)`` (module docstring), grid-free.

    Parameters
    ----------
    C : model
        SISO controller with ``C(0) > 0`` (any model :func:`nisynth.lti.as_system` accepts).
    omega_ref : float
        Reference frequency ``w_s`` (rad/s).

    Returns
    -------
    Strictness
        ``value`` is a rigorous lower end of the Arb enclosure of the minimum (never overstated);
        it is negative (possibly ``-inf``, the limit at infinity) when ``Im C(jw) > 0`` somewhere.
    """
    if not (isinstance(omega_ref, (int, float)) and math.isfinite(omega_ref) and omega_ref > 0):
        raise ArgumentError(f"omega_ref must be a positive finite frequency, got {omega_ref!r}")
    q, d, c0 = _qd(C)
    if c0 <= 0:
        raise ArgumentError(f"the strictness measure needs C(0) > 0, got C(0) = {float(c0):.6g}")
    ws = Fraction(omega_ref)
    wq = flint.fmpq(ws.numerator, ws.denominator)
    p = flint.fmpq_poly([1, 1 / (wq * wq)]) ** 2
    scale = wq / flint.fmpq(c0.numerator, c0.denominator)
    f_num = q * p * scale
    deriv = f_num.derivative() * d - f_num * d.derivative()
    old = flint.ctx.prec
    flint.ctx.prec = 160
    try:
        cands: list[tuple[float, flint.arb]] = [(0.0, flint.arb(0))]
        if not deriv.is_zero() and deriv.degree() > 0:
            sq = deriv // deriv.gcd(deriv.derivative())
            for root, _m in sq.complex_roots():
                if root.imag == 0 and root.real > 0:
                    cands.append((float(root.real.mid()), root.real))
        fa, da = flint.arb_poly(f_num), flint.arb_poly(d)
        best = (math.inf, math.nan)
        for xf, xa in cands:
            v = fa(xa) / da(xa)
            # lower end of the ball: never over-state the margin
            vf = float(v.lower())
            if vf < best[0]:
                best = (vf, xf)
        # limit at infinity
        if f_num.degree() < d.degree():
            lim = 0.0
        elif f_num.degree() == d.degree():
            lim = float(f_num[f_num.degree()] / d[d.degree()])
        else:
            lim = math.inf if f_num[f_num.degree()] / d[d.degree()] > 0 else -math.inf
        if lim < best[0]:
            best = (lim, math.inf)
    finally:
        flint.ctx.prec = old
    return Strictness(float(best[0]), float(best[1]), float(omega_ref))


# ======================================================================== constraint check
def _quad_roots(r: np.ndarray) -> list[tuple[float, float]]:
    """(magnitude, damping ratio) of each root (real roots: damping 1 if in the LHP, -1 if not)."""
    out = []
    for z in r:
        mag = abs(z)
        zeta = -z.real / mag if mag > 0 else 1.0
        out.append((float(mag), float(zeta)))
    return out


def numden(C: Any) -> tuple[np.ndarray, np.ndarray]:
    """Float numerator and denominator (highest power first, leading zeros trimmed) of a SISO model."""
    cs = as_system(C)
    if not cs.is_siso:
        raise ArgumentError("a SISO controller is required")
    if cs.rational is not None:
        num = np.array([float(c) for c in cs.rational[0]])
        den = np.array([float(c) for c in cs.rational[1]])
    else:
        import control

        tfc = control.ss2tf(cs.to_control())
        num = np.atleast_1d(np.squeeze(tfc.num[0][0])).astype(float)
        den = np.atleast_1d(np.squeeze(tfc.den[0][0])).astype(float)
    num = np.trim_zeros(num, "f")
    den = np.trim_zeros(den, "f")
    return (num if num.size else np.zeros(1)), den


def check_controller(req: Requirements, C: Any, *, rtol: float = 1e-6) -> list[str]:
    """Every structural requirement the controller violates (empty list: all met).

    Independent of the synthesis parameterization: poles and zeros are the numpy roots of the
    transfer function's polynomials; magnitudes and damping ratios are compared with a relative
    tolerance ``rtol`` (boundaries count as met); ``C(0)``, the high-frequency gain
    ``lim s^r C(s)`` and the relative degree are read from the coefficients; the strictness from
    :func:`nisynth.synthesis.strictness`.

    Parameters
    ----------
    req : Requirements
        The requirements (order, relative degree, pole and zero regions, ``C(0)``, gain cap,
        strictness floor).
    C : model
        SISO controller (any model :func:`nisynth.as_system` accepts).
    rtol : float, default 1e-6
        Relative tolerance of the comparisons.

    Returns
    -------
    list of str
        One message per violated requirement.
    """
    cs = as_system(C)
    num, den = numden(cs)
    bad: list[str] = []
    n = len(den) - 1
    if n != req.order:
        bad.append(f"order {n} != required {req.order}")
    rd = n - (len(num) - 1)
    if rd < req.relative_degree:
        bad.append(f"relative degree {rd} < required {req.relative_degree}")
    lo, hi = req.pole_magnitude
    for mag, z in _quad_roots(np.roots(den)):
        if mag < lo * (1 - rtol) or mag > hi * (1 + rtol):
            bad.append(f"pole magnitude {mag:.6g} outside [{lo:g}, {hi:g}]")
        if z < req.min_damping - rtol:
            bad.append(f"pole damping {z:.6g} < {req.min_damping:g}")
    zlo, zhi = req.zero_magnitude
    for mag, z in _quad_roots(np.roots(num)) if len(num) > 1 else []:
        if z <= 0:
            bad.append(f"zero with damping {z:.6g}: not in the open left half plane")
        if mag < zlo * (1 - rtol) or mag > zhi * (1 + rtol):
            bad.append(f"zero magnitude {mag:.6g} outside [{zlo:g}, {zhi:g}]")
        if z < req.zero_min_damping - rtol:
            bad.append(f"zero damping {z:.6g} < {req.zero_min_damping:g}")
    c0 = num[-1] / den[-1]
    if c0 < req.c0[0] * (1 - rtol) - 1e-15 or c0 > req.c0[1] * (1 + rtol) + 1e-15:
        bad.append(f"C(0) = {c0:.8g} outside [{req.c0[0]:g}, {req.c0[1]:g}]")
    if math.isfinite(req.hf_gain_cap) and rd == req.relative_degree:
        hf = num[0] / den[0]
        if hf > req.hf_gain_cap * (1 + rtol):
            bad.append(f"lim s^{req.relative_degree} C(s) = {hf:.8g} > cap {req.hf_gain_cap:g}")
    if c0 > 0:
        st = strictness(cs, req.strictness_omega)
        if st.value < req.strictness_min * (1 - rtol):
            bad.append(f"strictness {st.value:.8g} < floor {req.strictness_min:.8g}")
    return bad


# ============================================================================= well-posedness
def ill_posed(req: Requirements) -> str | None:
    """Reason the optimisation has no finite optimum (``None`` when it is well posed).

    k* = GM(C/s)/lambda_max scales as 1/gain: without a positive lower bound on ``C(0)`` it
    grows without bound as ``C -> 0``; with ``C(0)`` fixed it still grows without bound as the
    poles move out (``C -> C(0)``-like, less phase lag: ``C(0)/(tau s + 1)^2`` has
    ``GM = 2/(C(0) tau)``) unless the pole magnitudes are bounded above or the high-frequency
    gain is capped (``lim s^2 C = C(0)/tau^2``).

    Parameters
    ----------
    req : Requirements
        The requirements (only the ``kstar`` and ``robust_kstar`` objectives can be ill posed).

    Returns
    -------
    str or None
        The reason, naming the missing constraint.
    """
    if req.objective in ("kstar", "robust_kstar"):
        if not req.c0[0] > 0:
            return (
                "unbounded: k* scales as 1/C(0) and grows without bound as the gain shrinks; "
                "add c0 (a value, or [lo, hi] with lo > 0)"
            )
        if not math.isfinite(req.pole_magnitude[1]) and not math.isfinite(req.hf_gain_cap):
            return (
                "unbounded: with C(0) fixed, k* still grows without bound as the bandwidth grows "
                "(poles moving out); add pole_magnitude or hf_gain_cap"
            )
    return None


def structural_infeasibility(req: Requirements) -> str | None:
    """A proven reason no controller meets the requirements (``None``: none found).

    Checked: SNI needs relative degree <= 2 (with LHP zeros, Hurwitz D and ``C(0) > 0`` all
    coefficients are positive and ``Im C(jw) ~ +h/w^3 > 0`` at relative degree 3, worse above);
    ``C(0) > 0`` must be allowed (the design's Lemma 2 setting); ``single_agent_loss =
    "require"`` fails when some agent's removal breaks Assumption 1 (a network property).

    Parameters
    ----------
    req : Requirements
        The requirements.

    Returns
    -------
    str or None
        The reason, starting ``"infeasible because ..."``.
    """
    if req.relative_degree > 2:
        return (
            f"infeasible because relative_degree >= {req.relative_degree}: an SNI controller with "
            "left-half-plane zeros, Hurwitz denominator and C(0) > 0 has relative degree <= 2 "
            "(at relative degree 3, Im C(jw) ~ +h/w^3 > 0 at high frequency)"
        )
    if req.c0[1] <= 0:
        return f"infeasible because C(0) must be > 0, but c0 <= {req.c0[1]:g}"
    if req.order < 2 and req.relative_degree == 2:
        return "infeasible because relative degree 2 needs order >= 2"
    if req.single_agent_loss == "require":
        for net in req.all_networks:
            crit = net.critical_agents()
            if crit:
                return (
                    f"infeasible because removing agent {crit[0]} breaks Assumption 1 (critical agents "
                    f"{list(crit)}: a cut vertex or the only pinned agent) and no repair is allowed; "
                    'set single_agent_loss = "pin" or "connect" to state a repair'
                )
    return None


# ================================================================================ TOML table
def _interval(v: Any, key: str, err: Any, *, allow_scalar: bool = False) -> tuple[float, float]:
    if allow_scalar and isinstance(v, (int, float)) and not isinstance(v, bool):
        x = float(v)
        if not math.isfinite(x):
            raise err(f"must be finite, got {v!r}", key)
        return (x, x)
    if (
        not isinstance(v, list)
        or len(v) != 2
        or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
    ):
        raise err(
            f"must be an interval [lo, hi] of numbers{' or a number' if allow_scalar else ''}, got {v!r}", key
        )
    lo, hi = float(v[0]), float(v[1])
    if math.isnan(lo) or math.isnan(hi) or lo < 0 or hi < lo:
        raise err(f"must satisfy 0 <= lo <= hi, got {v!r}", key)
    return (lo, hi)


def requirements_from_dict(
    table: Any,
    *,
    file: str | None = None,
    network: Any = None,
    uncertainty: Any = None,
    reference: Any = None,
    scenario: Any = None,
) -> Requirements:
    """Build :class:`Requirements` from a problem file's ``[requirements]`` table.

    Keys (all optional except where an objective needs them)::

        objective = "kstar" | "robust_kstar" | "ni_margin" | "decay"
        order = 4                   relative_degree = 2
        c0 = 0.2 | [lo, hi]         hf_gain_cap = 0.5         # on lim s^r C(s)
        pole_magnitude = [lo, hi]   zero_magnitude = [lo, hi] # rad/s
        min_damping = 0.3           zero_min_damping = 0.3    # default: min_damping
        strictness_min = 1e-3 | "reference"                   # "reference": that of [controller]
        strictness_omega = 1.0
        kstar_min = 5.0             delay_margin_min = 0.2    # s, at the operating gain
        single_agent_loss = "none" | "require" | "pin" | "connect"
        k = 2.0 | k_fraction = 0.3   # operating gain (ni_margin and decay need k)
        networks = [{agents = 5, shape = "ring", pinning = {"0" = 1.0}}]   # extra networks
        uncertainty = {family = "actuator_lag", tau = [0.0, 0.2]}           # default: [uncertainty]
        n_members = 5   n_starts = 6   seed = 0

    Parameters
    ----------
    table : dict
        The ``[requirements]`` table.
    file : str, optional
        File name quoted in the errors and kept as ``source``.
    network : Network
        The problem's network (required: the network the controller must serve).
    uncertainty : UncertaintyFamily, optional
        The problem's ``[uncertainty]`` family, used unless the table has its own
        ``uncertainty``.
    reference : model, optional
        The problem's ``[controller]`` (needed by ``strictness_min = "reference"``).
    scenario : Scenario, optional
        The problem's simulation scenario, used to verify the design.

    Returns
    -------
    Requirements

    Raises
    ------
    ProblemError
        With ``section="requirements"`` and the offending key.
    """

    def err(msg: str, key: str | None = None) -> ProblemError:
        return ProblemError(msg, file=file, section="requirements", key=key)

    if not isinstance(table, dict):
        raise err(f"must be a table, got {type(table).__name__}")
    bad = sorted(set(table) - set(_KEYS))
    if bad:
        raise err(f"unknown key(s) {bad}; allowed: {sorted(_KEYS)}", bad[0])
    if network is None:
        raise err("[requirements] needs a [network] section (the network the controller must serve)")
    kw: dict[str, Any] = {
        "network": network,
        "reference": reference,
        "scenario": scenario,
        "source": str(file or ""),
    }

    def num(key: str, *, positive: bool = False, nonneg: bool = False) -> float:
        v = table[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
            raise err(f"must be a finite number, got {v!r}", key)
        if positive and v <= 0:
            raise err(f"must be > 0, got {v!r}", key)
        if nonneg and v < 0:
            raise err(f"must be >= 0, got {v!r}", key)
        return float(v)

    def integer(key: str, lo: int) -> int:
        v = table[key]
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise err(f"must be an integer >= {lo}, got {v!r}", key)
        return int(v)

    if "objective" in table:
        if table["objective"] not in OBJECTIVES:
            raise err(f"must be one of {list(OBJECTIVES)}, got {table['objective']!r}", "objective")
        kw["objective"] = table["objective"]
    for key, lo in (("order", 1), ("relative_degree", 1), ("n_starts", 1), ("seed", 0), ("n_members", 1)):
        if key in table:
            kw[key] = integer(key, lo)
    if kw.get("relative_degree", 2) > kw.get("order", 4):
        raise err(
            f"must be <= order = {kw.get('order', 4)}, got {kw.get('relative_degree')}", "relative_degree"
        )
    if "c0" in table:
        kw["c0"] = _interval(table["c0"], "c0", err, allow_scalar=True)
        if kw["c0"][0] < 0:
            raise err(f"must be >= 0, got {table['c0']!r}", "c0")
    for key in ("pole_magnitude", "zero_magnitude"):
        if key in table:
            kw[key] = _interval(table[key], key, err)
    if "pole_magnitude" in kw and kw["pole_magnitude"][0] <= 0:
        raise err("the lower bound must be > 0 (a pole at the origin makes C(0) infinite)", "pole_magnitude")
    if "hf_gain_cap" in table:
        kw["hf_gain_cap"] = num("hf_gain_cap", positive=True)
    for key in ("min_damping", "zero_min_damping"):
        if key in table:
            v = num(key, nonneg=True)
            if v > 1:
                raise err(f"a damping ratio floor must be in [0, 1], got {v!r}", key)
            kw[key] = v
    if "zero_min_damping" not in kw and "min_damping" in kw:
        kw["zero_min_damping"] = kw["min_damping"]
    if "strictness_omega" in table:
        kw["strictness_omega"] = num("strictness_omega", positive=True)
    if "strictness_min" in table:
        v = table["strictness_min"]
        if v == "reference":
            if reference is None:
                raise err('"reference" needs a [controller] section', "strictness_min")
            try:
                kw["strictness_min"] = strictness(reference, kw.get("strictness_omega", 1.0)).value
            except ArgumentError as exc:
                raise err(f"the reference controller has no strictness: {exc}", "strictness_min") from exc
            if not kw["strictness_min"] > 0:
                raise err(
                    f"the reference controller's strictness is {kw['strictness_min']:.6g} <= 0 "
                    "(not SNI with margin); give a positive number",
                    "strictness_min",
                )
        else:
            kw["strictness_min"] = num("strictness_min", positive=True)
    for key in ("kstar_min", "k"):
        if key in table:
            kw[key] = num(key, positive=True)
    if "delay_margin_min" in table:
        kw["delay_margin_min"] = num("delay_margin_min", positive=True)
    if "k_fraction" in table:
        v = num("k_fraction", positive=True)
        if v >= 1:
            raise err(f"must be in (0, 1) (a fraction of k*), got {v!r}", "k_fraction")
        kw["k_fraction"] = v
    if "k" in kw and "k_fraction" in kw:
        raise err("give k or k_fraction, not both", "k")
    if "single_agent_loss" in table:
        v = table["single_agent_loss"]
        if v is True:
            v = "require"
        elif v is False:
            v = "none"
        if v not in _LOSS:
            raise err(f"must be one of {list(_LOSS)} (or true/false), got {v!r}", "single_agent_loss")
        kw["single_agent_loss"] = v
    if "networks" in table:
        from ..errors import NetworkError
        from ..network import network_from_dict

        nets = table["networks"]
        if not isinstance(nets, list) or not all(isinstance(x, dict) for x in nets):
            raise err(f"must be a list of network tables, got {nets!r}", "networks")
        try:
            kw["networks"] = tuple(network_from_dict(x, file=file) for x in nets)
        except (NetworkError, ProblemError) as exc:
            raise err(str(exc), "networks") from exc
    fam = uncertainty
    if "uncertainty" in table:
        from ..analysis.uncertainty import family_from_dict

        try:
            fam = family_from_dict(table["uncertainty"], file=file)
        except ProblemError as exc:
            raise err(str(exc), "uncertainty") from exc
    kw["uncertainty"] = fam
    obj = kw.get("objective", "kstar")
    if obj == "robust_kstar" and fam is None:
        raise err(
            'objective "robust_kstar" needs an uncertainty family (requirements.uncertainty '
            "or an [uncertainty] section)",
            "objective",
        )
    if obj in ("ni_margin", "decay") and "k" not in kw:
        raise err(f"objective {obj!r} needs an absolute operating gain: add k", "k")
    try:
        return Requirements(**kw)
    except ArgumentError as exc:
        raise err(str(exc)) from exc
