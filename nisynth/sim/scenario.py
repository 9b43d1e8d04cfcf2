"""Simulation scenarios: formation, reference, agents, events and run options.

A :class:`Scenario` is an immutable description of one formation-tracking run of the reference
paper's Section 5 kind (eqs. (7)-(8), Fig. 4): ``M`` planar agents with outputs ``y_i``, offsets
``h_i`` and a virtual target ``r(t)``, driven by the distributed law
``u = sign * k (C(s) (x) I_2)(L_M (x) I_2)(y - h - 1 (x) r)`` with ``sign = -1`` (negative
feedback, docs/theory.md §7.6).

:func:`scenario_from_dict` parses the simulation tables of a problem file
(``[formation] [reference] [agents] [[events]] [simulation]``); the controller and the
:class:`nisynth.network.Network` are built by the problem loader and passed in.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from numbers import Integral, Real
from typing import Any

import numpy as np

from ..errors import ArgumentError, ModelError, NisynthError, ProblemError
from ..lti import LTISystem, as_system
from ..lti import readonly as _ro

__all__ = [
    "Scenario",
    "Reference",
    "Event",
    "UnicycleParams",
    "formation_offsets",
    "scenario_from_dict",
    "SHAPES",
    "DEFAULT_K_FRACTION",
]

#: formation shapes understood by :func:`formation_offsets`
SHAPES = ("triangle", "square", "polygon", "line")

#: fraction of k* used when a problem file gives neither ``k`` nor ``k_fraction``. With the
#: reference controller on the paper's graphs, 0.3 k* puts the slowest closed-loop mode near
#: -0.15 1/s, so a 1 m initial error decays to the 2 % band in roughly 25 s (paper Fig. 10).
DEFAULT_K_FRACTION = 0.3


# ----------------------------------------------------------------------------- shapes
def _perimeter_points(vertices: np.ndarray, M: int) -> np.ndarray:
    """``M`` points evenly spaced (by arc length) on the closed polygon through ``vertices``,
    starting at the first vertex. With ``M = q * len(vertices)`` the vertices are among them."""
    V = np.asarray(vertices, float)
    seg = np.roll(V, -1, axis=0) - V
    lens = np.linalg.norm(seg, axis=1)
    total = lens.sum()
    s = np.arange(M) * total / M
    out = np.empty((M, 2))
    cum = np.concatenate([[0.0], np.cumsum(lens)])
    for n, si in enumerate(s):
        k = min(int(np.searchsorted(cum, si, side="right")) - 1, len(V) - 1)
        out[n] = V[k] + (si - cum[k]) / lens[k] * seg[k]
    return out


def formation_offsets(shape: str, M: int, scale: float = 1.0) -> np.ndarray:
    """Offsets ``h_i`` (M x 2, metres) of a named formation centred on the target.

    Parameters
    ----------
    shape : {"triangle", "square", "polygon", "line"}
        ``"triangle"``: equilateral triangle pointing up, agents evenly spaced along its
        perimeter starting at the top corner — for M = 6 the three corners and the three edge
        midpoints in perimeter order (corner, midpoint, corner, ...), as in the paper's Fig. 8.
        ``"square"``: the same on a square (M = 4: its corners). ``"polygon"``: the vertices
        of a regular M-gon. ``"line"``: a horizontal line, spacing ``scale``.
    M : int
        Number of agents.
    scale : float
        Circumradius (distance from the centre to a corner) for triangle, square and polygon;
        spacing between neighbours for line.

    Returns
    -------
    numpy.ndarray
        Read-only (M, 2) array; its centroid of corners is the origin (the target).
    """
    if shape not in SHAPES:
        raise ArgumentError(f"formation shape must be one of {SHAPES}, got {shape!r}")
    if isinstance(M, bool) or not isinstance(M, Integral) or M < 1:
        raise ArgumentError(f"number of agents must be an integer >= 1, got {M!r}")
    if not (isinstance(scale, Real) and math.isfinite(scale) and scale > 0):
        raise ArgumentError(f"formation scale must be a positive finite length (m), got {scale!r}")
    if M == 1:
        return _ro(np.zeros((1, 2)))
    if shape == "line":
        x = (np.arange(M) - (M - 1) / 2) * scale
        return _ro(np.column_stack([x, np.zeros(M)]))
    if shape == "polygon":
        ang = np.pi / 2 + 2 * np.pi * np.arange(M) / M
        return _ro(scale * np.column_stack([np.cos(ang), np.sin(ang)]))
    nv = 3 if shape == "triangle" else 4
    start = np.pi / 2 if shape == "triangle" else 3 * np.pi / 4
    ang = start - 2 * np.pi * np.arange(nv) / nv
    verts = scale * np.column_stack([np.cos(ang), np.sin(ang)])
    return _ro(_perimeter_points(verts, M))


# -------------------------------------------------------------------------- reference
@dataclass(frozen=True)
class Reference:
    """The virtual target ``r(t)``: piecewise linear in time.

    Attributes
    ----------
    kind : {"static", "line", "waypoints"}
        ``"static"``: ``r(t) = start``. ``"line"``: ``r = start`` until ``t_start``, then
        ``start + velocity (t - t_start)``. ``"waypoints"``: ``r = waypoints[0]`` until
        ``t_start``, then along the polyline at ``speed`` (m/s), stopping at the last point.
    start, velocity : (2,) arrays
    waypoints : (K, 2) array or None
    speed : float or None
    t_start : float
        Time (s) at which the target starts moving.
    """

    kind: str = "static"
    start: Any = (0.0, 0.0)
    velocity: Any = (0.0, 0.0)
    waypoints: Any = None
    speed: float | None = None
    t_start: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("static", "line", "waypoints"):
            raise ArgumentError(f"reference kind must be 'static', 'line' or 'waypoints', got {self.kind!r}")
        object.__setattr__(self, "start", _vec2(self.start, "reference start"))
        object.__setattr__(self, "velocity", _vec2(self.velocity, "reference velocity"))
        if not (math.isfinite(self.t_start) and self.t_start >= 0):
            raise ArgumentError(f"reference t_start must be a finite time >= 0, got {self.t_start!r}")
        if self.kind == "waypoints":
            W = np.array(self.waypoints if self.waypoints is not None else [], float)
            if W.ndim != 2 or W.shape[1] != 2 or W.shape[0] < 2 or not np.all(np.isfinite(W)):
                raise ArgumentError(
                    f"waypoints must be a list of at least two finite [x, y] points, got {self.waypoints!r}"
                )
            if not (self.speed is not None and math.isfinite(self.speed) and self.speed > 0):
                raise ArgumentError(f"waypoints need a positive finite speed (m/s), got {self.speed!r}")
            object.__setattr__(self, "waypoints", _ro(W))
            object.__setattr__(self, "start", _ro(W[0]))

    def breakpoints(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(times, positions, velocities)``: ``r(t) = positions[q] + velocities[q] (t - times[q])``
        on ``[times[q], times[q+1])``, the last piece extending to infinity."""
        cached = self.__dict__.get("_bp")
        if cached is None:
            cached = self._breakpoints()
            for a in cached:
                a.setflags(write=False)
            object.__setattr__(self, "_bp", cached)
        return cached

    def _breakpoints(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r0 = np.asarray(self.start, float)
        if self.kind == "static" or (self.kind == "line" and not np.any(self.velocity)):
            return np.array([0.0]), r0[None, :], np.zeros((1, 2))
        if self.kind == "line":
            ts = [0.0, self.t_start] if self.t_start > 0 else [0.0]
            ps = [r0, r0] if self.t_start > 0 else [r0]
            vs = (
                [np.zeros(2), np.asarray(self.velocity, float)]
                if self.t_start > 0
                else [np.asarray(self.velocity, float)]
            )
            return np.array(ts), np.array(ps), np.array(vs)
        W = np.asarray(self.waypoints, float)
        ts, ps, vs = [0.0], [W[0]], [np.zeros(2)]
        t = self.t_start
        for a, b in zip(W[:-1], W[1:]):
            d = float(np.linalg.norm(b - a))
            if d == 0:
                continue
            ts.append(t)
            ps.append(a)
            vs.append((b - a) / d * self.speed)
            t += d / self.speed
        ts.append(t)
        ps.append(W[-1])
        vs.append(np.zeros(2))
        ts_a = np.array(ts)
        keep = np.concatenate([ts_a[1:] > ts_a[:-1], [True]])  # drop zero-length pieces
        return ts_a[keep], np.array(ps)[keep], np.array(vs)[keep]

    def __call__(self, t: Any) -> np.ndarray:
        """``r(t)`` for scalar or array ``t`` (returns (..., 2))."""
        ts, ps, vs = self.breakpoints()
        if isinstance(t, float) and len(ts) == 1:
            return ps[0] + vs[0] * t
        tt = np.asarray(t, float)
        q = np.clip(np.searchsorted(ts, tt, side="right") - 1, 0, len(ts) - 1)
        return ps[q] + vs[q] * (tt - ts[q])[..., None]

    def velocity_at(self, t: Any) -> np.ndarray:
        """The target velocity ``dr/dt`` at time ``t`` (that of the piece containing ``t``; the
        right-hand value at a breakpoint).

        Parameters
        ----------
        t : float or array_like
            Time(s) in seconds.

        Returns
        -------
        numpy.ndarray
            Shape ``(..., 2)``: ``(2,)`` for a scalar ``t``.
        """
        tt = np.asarray(t, float)
        ts, _, vs = self.breakpoints()
        q = np.clip(np.searchsorted(ts, tt, side="right") - 1, 0, len(ts) - 1)
        return vs[q]


def _vec2(v: Any, what: str) -> np.ndarray:
    try:
        a = np.array(v, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"{what} must be a pair [x, y] of numbers, got {v!r}") from exc
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ArgumentError(f"{what} must be a pair [x, y] of finite numbers, got {v!r}")
    return _ro(a)


# ----------------------------------------------------------------------------- events
@dataclass(frozen=True)
class Event:
    """A scheduled change during a run.

    Attributes
    ----------
    time : float
        When it happens (s).
    kind : {"loss", "gain"}
        ``"loss"``: agent ``agent`` fails. ``"gain"``: the gain becomes ``k`` — for every agent
        (``agent=None``) or for one agent.
    agent : int or None
        0-based index of the agent in the initial network.
    fault : {"hardware", "communication"}
        ``"hardware"``: the robot freezes (own velocity zero, ``k_i = 0``) but its neighbours
        still see its position (Lemma 4). ``"communication"``: it vanishes from the graph
        (:meth:`nisynth.Network.without`) and stops.
    reconfigure_after : float or None
        Delay (s) after which the lost agent is removed from the network, the others take the
        new shape, and Assumption 1 is re-checked (repaired with a logged warning if broken).
    new_shape, new_scale, new_offsets :
        Formation after the reconfiguration (default: keep the old offsets).
    k : float or None
        New gain of a ``"gain"`` event.
    """

    time: float
    kind: str = "loss"
    agent: int | None = None
    fault: str = "hardware"
    reconfigure_after: float | None = None
    new_shape: str | None = None
    new_scale: float | None = None
    new_offsets: Any = None
    k: float | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.time, Real) and math.isfinite(self.time) and self.time >= 0):
            raise ArgumentError(f"event time must be a finite time >= 0, got {self.time!r}")
        if self.kind not in ("loss", "gain"):
            raise ArgumentError(f"event kind must be 'loss' or 'gain', got {self.kind!r}")
        if self.kind == "loss":
            if self.agent is None:
                raise ArgumentError("a loss event needs the index of the lost agent ('agent')")
            if self.fault not in ("hardware", "communication"):
                raise ArgumentError(f"fault must be 'hardware' or 'communication', got {self.fault!r}")
        else:
            if self.k is None or not (math.isfinite(self.k) and self.k >= 0):
                raise ArgumentError(f"a gain event needs a finite gain k >= 0, got {self.k!r}")
        if self.reconfigure_after is not None and not (
            math.isfinite(self.reconfigure_after) and self.reconfigure_after >= 0
        ):
            raise ArgumentError(f"reconfigure_after must be a delay >= 0 (s), got {self.reconfigure_after!r}")
        if self.new_shape is not None and self.new_shape not in SHAPES:
            raise ArgumentError(f"new_shape must be one of {SHAPES}, got {self.new_shape!r}")


# -------------------------------------------------------------------------- unicycles
@dataclass(frozen=True)
class UnicycleParams:
    """Two-wheeled robot parameters (metres, m/s).

    Defaults are *assumptions* for a small differential-drive robot of the Mona's size
    (the paper's Fig. 7(a); its exact figures are not given in the paper): wheel base
    ``b = 0.08 m``, look-ahead distance ``ell = 0.05 m`` ahead of the axle, maximum wheel speed
    ``0.3 m/s``.

    Attributes
    ----------
    wheel_base : float, default 0.08
        Distance ``b`` between the wheels (m), > 0.
    lookahead : float, default 0.05
        Distance ``ell`` of the controlled (look-ahead) point ahead of the axle centre (m), > 0.
    max_wheel_speed : float, default 0.3
        Wheel speed limit (m/s), > 0; commands are saturated to it.
    """

    wheel_base: float = 0.08
    lookahead: float = 0.05
    max_wheel_speed: float = 0.3

    def __post_init__(self) -> None:
        for name in ("wheel_base", "lookahead", "max_wheel_speed"):
            v = getattr(self, name)
            if not (isinstance(v, Real) and math.isfinite(v) and v > 0):
                raise ArgumentError(f"unicycle {name} must be a positive finite number, got {v!r}")


# --------------------------------------------------------------------------- scenario
@dataclass(frozen=True, eq=False)
class Scenario:
    """Everything one simulation run needs (immutable; use ``dataclasses.replace`` or
    ``simulate(scenario, **overrides)`` to vary it).

    Attributes
    ----------
    controller : LTISystem
        ``C(s)``: SISO (applied per axis, ``C (x) I_2``) or 2 x 2.
    network : Network
        Communication graph with pinning (Assumption 1 is checked at the start).
    k : float or (M,) array
        Common gain or per-agent gains ``k_i``.
    offsets : (M, 2) array
        Formation offsets ``h_i``.
    reference : Reference
    model : {"integrator", "unicycle", "uncertain"}
    initial_positions : (M, 2) array
        Robot positions at t = 0 (the axle centre for unicycles; the controlled output of a
        unicycle is the look-ahead point ``ell`` ahead of it).
    initial_headings : (M,) array
    deltas : tuple of (LTISystem or None)
        Per-agent stable uncertainty ``delta_i(s)`` (SISO, applied per axis) of the
        ``"uncertain"`` model ``1/s + delta_i(s)``.
    unicycle : UnicycleParams
    events : tuple of Event
    t_final, dt : float
        Horizon and output step (s).
    camera_rate : float or None
        Measurement rate (Hz). ``None``: continuous measurements (exact LTI simulation when
        the rest allows it).
    latency : float
        Measurement latency (s), rounded to a whole number of camera periods.
    discretization : {"zoh", "tustin"}
        Controller discretization at the camera rate (scipy.signal.cont2discrete).
    collision : {"none", "repulsion", "cbf"}
    safe_radius : float
        Safe-zone radius (m), 0.1 m in the paper.
    repulsion_speed : float
        Peak repulsive speed (m/s) of the safe-zone term (see ``nisynth.sim.collision``).
    cbf_gamma : float
        Class-K gain (1/s) of the barrier-function filter.
    sign : {-1, +1}
        -1: negative feedback (correct); +1: the law as printed in the paper (diverges).
    repair : {"pin", "connect"}
        Strategy of :meth:`Network.repair` when a reconfiguration breaks Assumption 1.
    engine : {"auto", "exact", "sampled"}
    store_controller_states : bool or None
        Keep the controller states over time (``None``: only when they fit in 50 MB).
    seed : int
    divergence_bound : float or None
        Error norm (m) beyond which a run is declared diverging and stopped
        (default ``1e6 * (1 + initial error + formation size)``).
    name : str
    """

    controller: Any
    network: Any
    k: Any
    offsets: Any = None
    reference: Reference = field(default_factory=Reference)
    model: str = "integrator"
    initial_positions: Any = None
    initial_headings: Any = None
    deltas: tuple = ()
    unicycle: UnicycleParams = field(default_factory=UnicycleParams)
    events: tuple = ()
    t_final: float = 60.0
    dt: float = 0.01
    camera_rate: float | None = None
    latency: float = 0.0
    discretization: str = "tustin"
    collision: str = "none"
    safe_radius: float = 0.1
    repulsion_speed: float = 0.5
    cbf_gamma: float = 5.0
    sign: int = -1
    repair: str = "pin"
    engine: str = "auto"
    store_controller_states: bool | None = None
    seed: int = 0
    divergence_bound: float | None = None
    name: str = ""

    def __post_init__(self) -> None:
        net = self.network
        if not hasattr(net, "M") or not hasattr(net, "LM_sparse"):
            raise ArgumentError(f"network must be a nisynth.network.Network, got {type(net).__name__}")
        M = int(net.M)
        object.__setattr__(self, "controller", as_system(self.controller, name="C"))
        C = self.controller
        if not ((C.m == 1 and C.p == 1) or (C.m == 2 and C.p == 2)):
            raise ModelError(f"controller must be SISO (per axis) or 2 x 2, got {C.p} x {C.m}")
        kk = np.array(self.k, dtype=float)
        if kk.ndim == 0:
            kk = np.full(M, float(kk))
        if kk.shape != (M,) or not np.all(np.isfinite(kk)) or np.any(kk < 0):
            raise ArgumentError(f"k must be a finite gain >= 0 or a list of {M} such gains, got {self.k!r}")
        object.__setattr__(self, "k", _ro(kk))
        off = np.zeros((M, 2)) if self.offsets is None else np.array(self.offsets, float)
        if off.shape != (M, 2) or not np.all(np.isfinite(off)):
            raise ArgumentError(f"offsets must be {M} finite [x, y] pairs, got shape {off.shape}")
        object.__setattr__(self, "offsets", _ro(off))
        if self.model not in ("integrator", "unicycle", "uncertain"):
            raise ArgumentError(
                f"agent model must be 'integrator', 'unicycle' or 'uncertain', got {self.model!r}"
            )
        if self.initial_positions is None:
            rng = np.random.default_rng(self.seed)
            p0 = np.asarray(self.offsets) + rng.uniform(-0.5, 0.5, (M, 2))
        else:
            p0 = np.array(self.initial_positions, float)
        if p0.shape != (M, 2) or not np.all(np.isfinite(p0)):
            raise ArgumentError(f"initial_positions must be {M} finite [x, y] pairs, got shape {p0.shape}")
        object.__setattr__(self, "initial_positions", _ro(p0))
        th = np.zeros(M) if self.initial_headings is None else np.array(self.initial_headings, float)
        if th.ndim == 0:
            th = np.full(M, float(th))
        if th.shape != (M,) or not np.all(np.isfinite(th)):
            raise ArgumentError(f"initial_headings must be {M} finite angles (rad), got shape {th.shape}")
        object.__setattr__(self, "initial_headings", _ro(th))
        deltas = tuple(self.deltas) if self.deltas else ()
        if self.model == "uncertain":
            if len(deltas) == 1:
                deltas = deltas * M
            if len(deltas) != M:
                raise ArgumentError(
                    f"uncertain agents need one delta per agent ({M}) or one for all, got {len(deltas)}"
                )
            conv = []
            for i, d in enumerate(deltas):
                if d is None:
                    conv.append(None)
                    continue
                ds = as_system(d, name=f"delta_{i}")
                if not ds.is_siso:
                    raise ModelError(f"delta of agent {i} must be SISO (applied per axis)")
                if ds.n and np.max(np.linalg.eigvals(ds.A).real) >= 0:
                    raise ModelError(
                        f"delta of agent {i} has a pole with Re >= 0 "
                        f"({np.linalg.eigvals(ds.A)}); Theorem 3 needs a stable delta"
                    )
                conv.append(ds)
            deltas = tuple(conv)
        elif deltas:
            raise ArgumentError("deltas are only used by the 'uncertain' agent model")
        object.__setattr__(self, "deltas", deltas)
        events = tuple(self.events)
        for ev in events:
            if not isinstance(ev, Event):
                raise ArgumentError(f"events must be Event objects, got {type(ev).__name__}")
            if ev.agent is not None and not (0 <= ev.agent < M):
                raise ArgumentError(f"event agent {ev.agent} is not an agent index 0..{M - 1}")
        object.__setattr__(self, "events", tuple(sorted(events, key=lambda e: e.time)))
        for name in ("t_final", "dt"):
            v = getattr(self, name)
            if not (isinstance(v, Real) and math.isfinite(v) and v > 0):
                raise ArgumentError(f"{name} must be a positive finite time (s), got {v!r}")
        if self.dt > self.t_final:
            raise ArgumentError(f"dt = {self.dt} exceeds t_final = {self.t_final}")
        _check_events(self.events, None, lambda n, msg, key: ArgumentError(msg))
        if self.camera_rate is not None and not (math.isfinite(self.camera_rate) and self.camera_rate > 0):
            raise ArgumentError(f"camera_rate must be a positive rate (Hz), got {self.camera_rate!r}")
        if not (math.isfinite(self.latency) and self.latency >= 0):
            raise ArgumentError(f"latency must be a delay >= 0 (s), got {self.latency!r}")
        if self.latency > 0 and self.camera_rate is None:
            raise ArgumentError("latency needs a camera_rate (the delay is applied to sampled measurements)")
        checks = (
            ("discretization", ("zoh", "tustin")),
            ("collision", ("none", "repulsion", "cbf")),
            ("repair", ("pin", "connect")),
            ("engine", ("auto", "exact", "sampled")),
        )
        for name, allowed in checks:
            if getattr(self, name) not in allowed:
                raise ArgumentError(f"{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if self.sign not in (-1, 1):
            raise ArgumentError(
                f"sign must be -1 (negative feedback) or +1 (paper's (7) as printed), got {self.sign!r}"
            )
        for name in ("safe_radius", "repulsion_speed", "cbf_gamma"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ArgumentError(f"{name} must be positive and finite, got {v!r}")

    @property
    def M(self) -> int:
        return int(self.network.M)

    @property
    def needs_sampled(self) -> bool:
        """Whether the run needs the sampled-data engine (unicycles, a camera, collisions)."""
        return (
            self.model == "unicycle"
            or self.camera_rate is not None
            or self.collision != "none"
            or self.engine == "sampled"
        )

    def with_overrides(self, **overrides: Any) -> Scenario:
        """A copy of the scenario with some fields replaced (``dataclasses.replace``; the copy is
        validated again).

        Parameters
        ----------
        **overrides
            Field names and their new values, e.g. ``k=2.0``, ``t_final=100``.

        Returns
        -------
        Scenario

        Raises
        ------
        ArgumentError
            An override names no field of :class:`nisynth.Scenario`.
        """
        try:
            return replace(self, **overrides)
        except TypeError as exc:
            raise ArgumentError(f"unknown scenario override: {exc}") from exc


# ---------------------------------------------------------------------------- parsing
_FORMATION_KEYS = ("shape", "scale", "offsets")
_REFERENCE_KEYS = ("kind", "start", "velocity", "waypoints", "speed", "t_start")
_AGENT_KEYS = (
    "model",
    "positions",
    "headings",
    "initial",
    "arena",
    "min_separation",
    "wheel_base",
    "lookahead",
    "max_wheel_speed",
    "delta",
    "uncertainty",
)
_EVENT_KEYS = (
    "time",
    "kind",
    "agent",
    "fault",
    "reconfigure_after",
    "new_shape",
    "new_scale",
    "new_offsets",
    "k",
)
_SIM_KEYS = (
    "t_final",
    "dt",
    "k",
    "k_fraction",
    "gains",
    "camera_rate",
    "latency",
    "discretization",
    "collision",
    "safe_radius",
    "repulsion_speed",
    "cbf_gamma",
    "sign",
    "seed",
    "repair",
    "engine",
    "store_controller_states",
    "divergence_bound",
)


def _num(v: Any, err, key: str, *, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(float(v)):
        raise err(f"{key} must be a finite number, got {v!r}", key)
    v = float(v)
    if positive and v <= 0:
        raise err(f"{key} must be > 0, got {v!r}", key)
    if nonneg and v < 0:
        raise err(f"{key} must be >= 0, got {v!r}", key)
    return v


def _table(doc: Mapping, name: str, keys: Sequence[str], file: str | None) -> Mapping:
    t = doc.get(name, {})
    if not isinstance(t, Mapping):
        raise ProblemError(f"[{name}] must be a table, got {type(t).__name__}", file=file, section=name)
    for k in t:
        if k not in keys:
            raise ProblemError(
                f"unknown key {k!r}; accepted keys: {', '.join(keys)}", file=file, section=name, key=str(k)
            )
    return t


def _points(v: Any, err, key: str, count: int | None = None) -> np.ndarray:
    try:
        a = np.array(v, dtype=float)
    except (TypeError, ValueError):
        raise err(f"{key} must be a list of [x, y] pairs, got {v!r}", key) from None
    if a.ndim != 2 or a.shape[1] != 2 or not np.all(np.isfinite(a)):
        raise err(f"{key} must be a list of finite [x, y] pairs, got {v!r}", key)
    if count is not None and a.shape[0] != count:
        raise err(f"{key} has {a.shape[0]} points but the network has {count} agents", key)
    return a


def _check_events(
    events: Sequence[Event], t_final: float | None, err: Callable[[int, str, str], Exception]
) -> None:
    """Refuse a second loss of the same agent and, when ``t_final`` is given (a problem file's
    own horizon), events at or after it (they would never happen); ``err(n, message, key)``
    builds the exception for event ``n``. A run may still be shortened below its events'
    times (``simulate(..., t_final=...)``)."""
    lost: dict[int, int] = {}
    for n, ev in enumerate(events):
        if t_final is not None and ev.time >= t_final:
            raise err(
                n,
                f"event {n} ({ev.kind}) at t = {ev.time:g} s is not before t_final = {t_final:g} s: "
                "it would never happen; move it earlier or extend t_final",
                "time",
            )
        t_re = None if ev.reconfigure_after is None else ev.time + ev.reconfigure_after
        if t_final is not None and t_re is not None and t_re >= t_final:
            raise err(
                n,
                f"the reconfiguration of event {n} at t = {t_re:g} s is not before t_final = "
                f"{t_final:g} s: it would never happen; shorten reconfigure_after, drop it, or "
                "extend t_final",
                "reconfigure_after",
            )
        if ev.kind != "loss":
            continue
        if ev.agent in lost:
            raise err(
                n,
                f"agent {ev.agent} is lost twice (events {lost[ev.agent]} and {n}); an agent can "
                "be lost only once",
                "agent",
            )
        lost[ev.agent] = n


def random_layout(M: int, arena: np.ndarray, sep: float, rng: np.random.Generator) -> np.ndarray:
    """Uniform positions in the arena, rejecting points closer than ``sep`` (up to 200 tries
    per agent, then accepting the best)."""
    pts: list[np.ndarray] = []
    for _ in range(M):
        best, bestd = None, -1.0
        for _ in range(200):
            p = np.array([rng.uniform(arena[0], arena[1]), rng.uniform(arena[2], arena[3])])
            d = min((float(np.linalg.norm(p - q)) for q in pts), default=np.inf)
            if d >= sep:
                best = p
                break
            if d > bestd:
                best, bestd = p, d
        pts.append(best)
    return np.array(pts)


def _default_k(controller: LTISystem, network: Any, fraction: float, err) -> float:
    try:
        from ..analysis.kstar import kstar
    except ImportError:
        raise err(
            "k is not given and nisynth.analysis.kstar is unavailable to compute k*; give [simulation] k", "k"
        ) from None
    try:
        ks = float(kstar(controller, network).value)
    except NisynthError as exc:
        raise err(f"cannot compute k* for the default gain: {exc}; give [simulation] k", "k") from exc
    if not math.isfinite(ks):
        raise err("k* is infinite (no finite gain limit); give [simulation] k explicitly", "k")
    return fraction * ks


def scenario_from_dict(
    doc: Mapping[str, Any],
    *,
    controller: Any,
    network: Any,
    file: str | None = None,
    validate_only: bool = False,
) -> Scenario | None:
    """Build a :class:`Scenario` from the simulation tables of a TOML problem document.

    Reads ``[formation]`` (shape, scale, offsets), ``[reference]`` (kind, start, velocity,
    waypoints, speed, t_start), ``[agents]`` (model, positions | initial = "random" with arena,
    min_separation; headings; wheel_base, lookahead, max_wheel_speed; delta = {num, den} for
    every agent and/or ``uncertainty = [{agent, num, den}, ...]``), ``[[events]]`` (time, kind,
    agent, fault, reconfigure_after, new_shape, new_scale, new_offsets, k) and ``[simulation]``
    (t_final, dt, k | k_fraction (of k*, computed with :func:`nisynth.analysis.kstar.kstar`;
    default :data:`DEFAULT_K_FRACTION`) | gains (per agent), camera_rate, latency,
    discretization, collision, safe_radius, repulsion_speed, cbf_gamma, sign, seed, repair,
    engine, store_controller_states, divergence_bound). Other tables are ignored.

    With ``validate_only=True`` every value is checked but nothing costly is built (no random
    initial layout, no k* for the default gain) and ``None`` is returned.

    Parameters
    ----------
    doc : Mapping
        The parsed TOML document (its ``formation``, ``reference``, ``agents``, ``events`` and
        ``simulation`` tables are read).
    controller : system-like
        ``C(s)`` (anything :func:`nisynth.as_system` accepts): SISO or 2 x 2.
    network : Network
        The communication graph; fixes the number of agents ``M``.
    file : str, optional
        File name quoted in the error messages.
    validate_only : bool, default False
        Check every value without building the scenario.

    Returns
    -------
    Scenario or None
        The scenario, or ``None`` with ``validate_only=True``.

    Raises
    ------
    ProblemError
        Naming the file, the table and the key, for unknown keys and bad values.
    """
    if not isinstance(doc, Mapping):
        raise ProblemError(f"problem document must be a table, got {type(doc).__name__}", file=file)
    M = int(network.M)
    C = as_system(controller, name="C")

    def mk(section: str):
        def err(msg: str, key: str | None = None) -> ProblemError:
            return ProblemError(msg, file=file, section=section, key=key)

        return err

    # [formation]
    fe = mk("formation")
    ft = _table(doc, "formation", _FORMATION_KEYS, file)
    scale = _num(ft.get("scale", 0.3), fe, "scale", positive=True)
    if "offsets" in ft:
        if "shape" in ft:
            raise fe("give either shape or offsets, not both", "offsets")
        offsets = _points(ft["offsets"], fe, "offsets", M)
    else:
        shape = ft.get("shape", "polygon" if ft else None)
        if shape is None:
            offsets = np.zeros((M, 2))
        else:
            if shape not in SHAPES:
                raise fe(f"shape must be one of {', '.join(SHAPES)}, got {shape!r}", "shape")
            offsets = formation_offsets(shape, M, scale)

    # [reference]
    re_ = mk("reference")
    rt = _table(doc, "reference", _REFERENCE_KEYS, file)
    kind = rt.get("kind", "static")
    if kind not in ("static", "line", "waypoints"):
        raise re_(f"kind must be 'static', 'line' or 'waypoints', got {kind!r}", "kind")
    rkw: dict[str, Any] = {"kind": kind}
    if "start" in rt:
        rkw["start"] = _points([rt["start"]], re_, "start")[0]
    if "velocity" in rt:
        if kind != "line":
            raise re_(f"velocity is only used by kind = 'line' (kind is {kind!r})", "velocity")
        rkw["velocity"] = _points([rt["velocity"]], re_, "velocity")[0]
    elif kind == "line":
        raise re_("kind = 'line' needs a velocity [vx, vy] (m/s)", "velocity")
    if kind == "waypoints":
        if "waypoints" not in rt:
            raise re_("kind = 'waypoints' needs waypoints = [[x, y], ...]", "waypoints")
        rkw["waypoints"] = _points(rt["waypoints"], re_, "waypoints")
        if len(rkw["waypoints"]) < 2:
            raise re_("waypoints needs at least two points", "waypoints")
        if "speed" not in rt:
            raise re_("kind = 'waypoints' needs a speed (m/s)", "speed")
        rkw["speed"] = _num(rt["speed"], re_, "speed", positive=True)
        if "start" in rt:
            raise re_("with waypoints the start is the first waypoint; remove 'start'", "start")
    else:
        for key in ("waypoints", "speed"):
            if key in rt:
                raise re_(f"{key} is only used by kind = 'waypoints'", key)
    if "t_start" in rt:
        rkw["t_start"] = _num(rt["t_start"], re_, "t_start", nonneg=True)
    reference = Reference(**rkw)

    # [agents]
    ae = mk("agents")
    at = _table(doc, "agents", _AGENT_KEYS, file)
    model = at.get("model", "integrator")
    if model not in ("integrator", "unicycle", "uncertain"):
        raise ae(f"model must be 'integrator', 'unicycle' or 'uncertain', got {model!r}", "model")
    st = doc.get("simulation", {}) if isinstance(doc.get("simulation", {}), Mapping) else {}
    seed = st.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, Integral):
        raise ProblemError(
            f"seed must be an integer, got {seed!r}", file=file, section="simulation", key="seed"
        )
    rng = np.random.default_rng(int(seed))
    initial = at.get("initial", "given" if "positions" in at else "random")
    if initial not in ("given", "random"):
        raise ae(f"initial must be 'random' (or give positions), got {initial!r}", "initial")
    if "positions" in at:
        if "initial" in at and initial == "random":
            raise ae("give positions or initial = 'random', not both", "initial")
        positions = _points(at["positions"], ae, "positions", M)
    else:
        arena = np.array(at.get("arena", [-1.0, 1.0, -1.0, 1.0]), dtype=float)
        if (
            arena.shape != (4,)
            or not np.all(np.isfinite(arena))
            or arena[1] <= arena[0]
            or arena[3] <= arena[2]
        ):
            raise ae(
                f"arena must be [xmin, xmax, ymin, ymax] with xmin < xmax, ymin < ymax, got "
                f"{at.get('arena')!r}",
                "arena",
            )
        sep = _num(at.get("min_separation", 0.2), ae, "min_separation", nonneg=True)
        positions = None if validate_only else random_layout(M, arena, sep, rng)
    if "headings" in at:
        h = at["headings"]
        try:
            headings = np.array(h, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ae(f"headings must be a list of {M} angles (rad), got {h!r}", "headings") from None
        if headings.shape != (M,) or not np.all(np.isfinite(headings)):
            raise ae(f"headings must be a list of {M} finite angles (rad), got {h!r}", "headings")
    else:
        headings = rng.uniform(-np.pi, np.pi, M) if model == "unicycle" else np.zeros(M)
    ukw = {}
    for key in ("wheel_base", "lookahead", "max_wheel_speed"):
        if key in at:
            if model != "unicycle":
                raise ae(f"{key} is a unicycle parameter (model is {model!r})", key)
            ukw[key] = _num(at[key], ae, key, positive=True)
    deltas: list[Any] = []
    if model == "uncertain":
        base = None
        if "delta" in at:
            base = _delta_from(at["delta"], ae, "delta")
        per: list[Any] = [base] * M
        unc = at.get("uncertainty", [])
        if not isinstance(unc, list):
            raise ae("uncertainty must be an array of tables {agent, num, den}", "uncertainty")
        for n, item in enumerate(unc):
            if not isinstance(item, Mapping) or set(item) - {"agent", "num", "den"} or "agent" not in item:
                raise ae(
                    f"uncertainty[{n}] must be a table with keys agent, num, den; got {item!r}", "uncertainty"
                )
            a = item["agent"]
            if isinstance(a, bool) or not isinstance(a, Integral) or not 0 <= a < M:
                raise ae(
                    f"uncertainty[{n}].agent must be an agent index 0..{M - 1}, got {a!r}", "uncertainty"
                )
            per[int(a)] = _delta_from(
                {"num": item.get("num"), "den": item.get("den")}, ae, f"uncertainty[{n}]"
            )
        if base is None and not unc:
            raise ae(
                "model = 'uncertain' needs delta = {num, den} or uncertainty = [{agent, num, den}]", "delta"
            )
        deltas = per
    else:
        for key in ("delta", "uncertainty"):
            if key in at:
                raise ae(f"{key} is only used by model = 'uncertain' (model is {model!r})", key)

    # [[events]]
    events = []
    evs = doc.get("events", [])
    if not isinstance(evs, list):
        raise ProblemError("events must be an array of tables [[events]]", file=file, section="events")
    for n, ev in enumerate(evs):
        sec = f"events[{n}]"
        ee = mk(sec)
        if not isinstance(ev, Mapping):
            raise ee(f"each [[events]] entry must be a table, got {ev!r}")
        for key in ev:
            if key not in _EVENT_KEYS:
                raise ee(f"unknown key {key!r}; accepted keys: {', '.join(_EVENT_KEYS)}", str(key))
        if "time" not in ev:
            raise ee("missing required key 'time' (s)", "time")
        kw: dict[str, Any] = {"time": _num(ev["time"], ee, "time", nonneg=True)}
        kind_e = ev.get("kind", "loss")
        if kind_e not in ("loss", "gain"):
            raise ee(f"kind must be 'loss' or 'gain', got {kind_e!r}", "kind")
        kw["kind"] = kind_e
        if "agent" in ev:
            a = ev["agent"]
            if isinstance(a, bool) or not isinstance(a, Integral) or not 0 <= a < M:
                raise ee(f"agent must be an agent index 0..{M - 1}, got {a!r}", "agent")
            kw["agent"] = int(a)
        elif kind_e == "loss":
            raise ee("a loss event needs 'agent'", "agent")
        if "fault" in ev:
            if ev["fault"] not in ("hardware", "communication"):
                raise ee(f"fault must be 'hardware' or 'communication', got {ev['fault']!r}", "fault")
            kw["fault"] = ev["fault"]
        if "reconfigure_after" in ev:
            kw["reconfigure_after"] = _num(ev["reconfigure_after"], ee, "reconfigure_after", nonneg=True)
        if "new_shape" in ev:
            if ev["new_shape"] not in SHAPES:
                raise ee(
                    f"new_shape must be one of {', '.join(SHAPES)}, got {ev['new_shape']!r}", "new_shape"
                )
            kw["new_shape"] = ev["new_shape"]
        if "new_scale" in ev:
            kw["new_scale"] = _num(ev["new_scale"], ee, "new_scale", positive=True)
        if "new_offsets" in ev:
            kw["new_offsets"] = _points(ev["new_offsets"], ee, "new_offsets")
        if "k" in ev:
            kw["k"] = _num(ev["k"], ee, "k", nonneg=True)
        if kind_e == "gain" and "k" not in kw:
            raise ee("a gain event needs 'k'", "k")
        if kind_e == "gain" and ("fault" in kw or "reconfigure_after" in kw):
            raise ee("fault / reconfigure_after belong to loss events", "fault")
        events.append(Event(**kw))

    # [simulation]
    se = mk("simulation")
    st = _table(doc, "simulation", _SIM_KEYS, file)
    skw: dict[str, Any] = {}
    for key in (
        "t_final",
        "dt",
        "camera_rate",
        "safe_radius",
        "repulsion_speed",
        "cbf_gamma",
        "divergence_bound",
    ):
        if key in st:
            skw[key] = _num(st[key], se, key, positive=True)
    if "latency" in st:
        skw["latency"] = _num(st["latency"], se, "latency", nonneg=True)
        if "camera_rate" not in st and skw["latency"] > 0:
            raise se("latency needs camera_rate (measurements are sampled)", "latency")
    for key, allowed in (
        ("discretization", ("zoh", "tustin")),
        ("collision", ("none", "repulsion", "cbf")),
        ("repair", ("pin", "connect")),
        ("engine", ("auto", "exact", "sampled")),
    ):
        if key in st:
            if st[key] not in allowed:
                raise se(f"{key} must be one of {', '.join(map(repr, allowed))}, got {st[key]!r}", key)
            skw[key] = st[key]
    if "sign" in st:
        if st["sign"] not in (-1, 1) or isinstance(st["sign"], bool):
            raise se(
                f"sign must be -1 (negative feedback) or +1 (the paper's (7) as printed), got {st['sign']!r}",
                "sign",
            )
        skw["sign"] = int(st["sign"])
    if "store_controller_states" in st:
        if not isinstance(st["store_controller_states"], bool):
            raise se("store_controller_states must be true or false", "store_controller_states")
        skw["store_controller_states"] = st["store_controller_states"]
    given = [key for key in ("k", "k_fraction", "gains") if key in st]
    if len(given) > 1:
        raise se(f"give one of k, k_fraction, gains (got {', '.join(given)})", given[1])
    if "k" in st:
        k: Any = _num(st["k"], se, "k", positive=True)
    elif "gains" in st:
        g = st["gains"]
        if not isinstance(g, list) or len(g) != M:
            raise se(f"gains must be a list of {M} gains, got {g!r}", "gains")
        k = [_num(x, se, "gains", nonneg=True) for x in g]
    else:
        frac = _num(st.get("k_fraction", DEFAULT_K_FRACTION), se, "k_fraction", positive=True)
        k = frac if validate_only else _default_k(C, network, frac, se)
    t_final = skw.get("t_final", Scenario.t_final)
    if skw.get("dt", Scenario.dt) > t_final:
        raise se(f"dt = {skw.get('dt', Scenario.dt):g} s exceeds t_final = {t_final:g} s", "dt")

    def event_err(n: int, msg: str, key: str) -> ProblemError:
        return ProblemError(msg, file=file, section=f"events[{n}]", key=key)

    _check_events(events, t_final, event_err)
    meta = doc.get("problem", {})
    name = str(meta.get("name", "")) if isinstance(meta, Mapping) else ""
    try:
        scn = Scenario(
            controller=C,
            network=network,
            k=k,
            offsets=offsets,
            reference=reference,
            model=model,
            initial_positions=positions,
            initial_headings=headings,
            deltas=tuple(deltas),
            unicycle=UnicycleParams(**ukw),
            events=tuple(events),
            seed=int(seed),
            name=name,
            **skw,
        )
        return None if validate_only else scn
    except (ArgumentError, ModelError) as exc:
        raise ProblemError(str(exc), file=file, section="simulation") from exc


def _delta_from(d: Any, err, key: str) -> LTISystem:
    if not isinstance(d, Mapping) or set(d) != {"num", "den"}:
        raise err(f"{key} must be a table {{num = [...], den = [...]}}, got {d!r}", key)
    try:
        ds = as_system((d["num"], d["den"]), name=key)
    except ModelError as exc:
        raise err(f"{key}: {exc}", key) from exc
    if ds.n and np.max(np.linalg.eigvals(ds.A).real) >= 0:
        raise err(f"{key} = {d['num']}/{d['den']} is not stable; Theorem 3 needs a stable delta", key)
    return ds
