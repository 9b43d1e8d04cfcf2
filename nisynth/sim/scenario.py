"""Simulation scenarios: formation, reference, agents, events and run options.

A :class:`Scenario` is an immutable description of one formation-tracking run of the reference
paper's Section 5 kind (eqs. (7)-(8), Fig. 4): ``M`` planar agents with outputs ``y_i``, offsets
``h_i`` and a virtual target ``r(t)``, driven by the distributed law
``u = sign * k (C(s) (x) I_2)(L_M (x) I_2)(y - h - 1 (x) r)`` with ``sign = -1`` (negative
feedback, docs/theory.md §7.6).

:func:`scenario_from_dict` parses the simulation tables of a problem file
(``[formation] [reference] [agents] [[events]] [simulation]``); the controller and the
:class:`nisynth.network.Network` are built by the problem loader and passed in.

This module holds :class:`Scenario` (with its validation and overrides), the unicycle
parameters and :func:`scenario_from_dict`, and is the one import path of the scenario's
parts, which live in their own modules: the formation offsets and initial layouts
(:mod:`nisynth.sim.scenario_formation`), the virtual target
(:mod:`nisynth.sim.scenario_reference`), the scheduled events
(:mod:`nisynth.sim.scenario_events`) and the readers of the problem file's tables
(:mod:`nisynth.sim.scenario_tables`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from numbers import Real
from typing import Any

import numpy as np

from ..errors import ArgumentError, ModelError, ProblemError
from ..lti import LTISystem, as_system
from ..lti import readonly as _ro
from .scenario_events import Event, check_events
from .scenario_formation import SHAPES, formation_offsets
from .scenario_formation import random_layout as random_layout
from .scenario_reference import Reference
from .scenario_tables import (
    DEFAULT_K_FRACTION,
    read_agents,
    read_events,
    read_formation,
    read_reference,
    read_simulation,
    section_error,
)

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
            conv: list[LTISystem | None] = []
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
        check_events(self.events, None, lambda n, msg, key: ArgumentError(msg))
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
    offsets = read_formation(doc, M, file)
    reference = read_reference(doc, file)
    model, positions, headings, ukw, deltas, seed = read_agents(doc, M, file, validate_only=validate_only)
    events = read_events(doc, M, file)
    skw, k = read_simulation(doc, C, network, file, validate_only=validate_only)
    se = section_error(file, "simulation")
    t_final = skw.get("t_final", Scenario.t_final)
    if skw.get("dt", Scenario.dt) > t_final:
        raise se(f"dt = {skw.get('dt', Scenario.dt):g} s exceeds t_final = {t_final:g} s", "dt")

    def event_err(n: int, msg: str, key: str) -> ProblemError:
        return ProblemError(msg, file=file, section=f"events[{n}]", key=key)

    check_events(events, t_final, event_err)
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
            seed=seed,
            name=name,
            **skw,
        )
        return None if validate_only else scn
    except (ArgumentError, ModelError) as exc:
        raise ProblemError(str(exc), file=file, section="simulation") from exc
