"""One campaign scenario: build it from its spec, analyse it, simulate it, return one table row.

Analysis (docs/theory.md §7.2, §7.10): the nominal ``k*`` of ``L_M (x) C(s)/s``
(:func:`nisynth.analysis.kstar.kstar`) fixes the gain ``k = k_fraction k*``; with uncertain agents
``1/s + delta_i(s)`` the scenario's ``k*`` is that of the homogeneous loop (every agent
uncertain, exact) or of the heterogeneous closed loop ``A_0 + k E`` (some agents uncertain,
certified bracket); the margins (gain, phase, delay, slowest pole) come from
:func:`nisynth.analysis.margins.margins` when the agents are homogeneous and ``k < k*`` (an
unstable loop has no margins: empty cells). Lost agents
(paper Lemma 4): :func:`nisynth.analysis.dic.check_dic` with ``k_i = 0`` decides the frozen
phase (exactly for nominal agents; with uncertain agents by the closed-loop eigenvalues at the
given gains); the reconfigured network :meth:`Network.without` is checked against Assumption 1
(:meth:`Network.check`) and repaired (:meth:`Network.repair`) when broken, and its ``k*`` decides
the phase after the removal. The analysis predicts stability iff ``k`` is below every such
``k*`` (and, with a latency and homogeneous agents, the latency is below the delay margin).

Simulation: :func:`nisynth.sim.simulate` on the problem's scenario with the spec's network, gain,
agents, losses (events), latency and initial positions, over the campaign's horizon.

Every random choice of a scenario (random chords, geometric graphs, random layouts) is drawn
from ``numpy.random.default_rng([seed, tag])`` with the scenario's own seed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ArgumentError
from .sweep import PARAMETERS, Sweep

__all__ = [
    "Context",
    "run_scenario",
    "build_network",
    "build_simulation",
    "RESULT_COLUMNS",
    "error_row",
    "is_infrastructural",
    "INFRASTRUCTURE_ERRORS",
]

#: result columns of the table, after ``id, index, seed`` and the parameters
RESULT_COLUMNS: dict[str, type] = {
    "status": str,
    "success": bool,
    "analysis_stable": bool,
    "sim_verdict": str,
    "agree": bool,
    "gain": float,
    "kstar_nominal": float,
    "kstar": float,
    "kstar_after_loss": float,
    "k_ratio": float,
    "gm": float,
    "pm": float,
    "dm": float,
    "settling_predicted": float,
    "dic_stable": bool,
    "assumption_after_loss": bool,
    "repaired": bool,
    "repair": str,
    "settling_time": float,
    "peak_error": float,
    "final_error": float,
    "min_distance": float,
    "control_effort": float,
    "spectral_abscissa": float,
    "engine": str,
    "error": str,
    "error_kind": str,
    "elapsed": float,
}

#: exception types (by name, anywhere in the class hierarchy) that mean the machinery running a
#: scenario failed -- a dead worker process or a lost Dask worker, memory exhaustion -- rather
#: than the scenario itself: ``error_kind = "infrastructure"``, retried and re-run on resume
INFRASTRUCTURE_ERRORS = frozenset(
    {
        "MemoryError",
        "BrokenExecutor",
        "BrokenProcessPool",
        "TerminatedWorkerError",
        "KilledWorker",
        "CommClosedError",
        "FutureCancelledError",
        "WorkerLostError",
    }
)


@dataclass(frozen=True, eq=False)
class Context:
    """What every scenario of a campaign shares (pickled once per worker).

    Attributes
    ----------
    problem_name : str
        Name of the problem.
    controllers : dict of str -> LTISystem
        The controllers to compare, by name.
    network : Network
        The problem's network (graph ``"problem"``; pinning of generated graphs).
    base : Scenario
        The problem's simulation scenario (formation, reference, initial layout, agents).
    sweep : Sweep
        The campaign's sweep.
    arena : (4,) tuple
        Region ``(xmin, xmax, ymin, ymax)`` of random initial layouts.
    """

    problem_name: str
    controllers: dict
    network: Any
    base: Any
    sweep: Sweep
    arena: tuple

    @property
    def M(self) -> int:
        return int(self.network.M)


# ------------------------------------------------------------------------------- pieces
def _agents_of(text: str | None, M: int, what: str) -> list[int]:
    if text in (None, "", "none"):
        return []
    if text == "all":
        return list(range(M))
    out = sorted({int(x) for x in str(text).split(",")})
    bad = [a for a in out if not 0 <= a < M]
    if bad:
        raise ArgumentError(f"{what} names agent(s) {bad}, but the network has M = {M} agents (0..{M - 1})")
    return out


def build_network(ctx: Context, spec: dict) -> tuple[Any, list[str]]:
    """The scenario's network and the repair actions applied to it (Assumption 1).

    ``ring_chords``: the ring ``0-1-...-(M-1)-0`` plus ``chords`` distinct random non-ring
    edges; ``geometric``: :func:`networkx.random_geometric_graph` of ``radius`` in the unit
    square. Generated graphs keep the problem's pinning; a generated graph that breaks
    Assumption 1 (e.g. a disconnected geometric graph) is repaired with the campaign's strategy.
    """
    import networkx as nx

    from ..network import Network

    base = ctx.network
    g = spec.get("graph") or "problem"
    if g == "problem":
        return base, []
    M = base.M
    pin = {i: float(p) for i, p in enumerate(base.pinning) if p > 0}
    rng = np.random.default_rng([int(spec["seed"]), 0x6A])
    if g in ("ring", "path", "star", "complete"):
        net = getattr(Network, g)(M, pin)
    elif g == "ring_chords":
        ring = {(i, (i + 1) % M) if i < (i + 1) % M else ((i + 1) % M, i) for i in range(M)}
        cand = [(i, j) for i in range(M) for j in range(i + 1, M) if (i, j) not in ring]
        n = min(int(spec.get("chords") or 0), len(cand))
        pick = [cand[q] for q in sorted(rng.choice(len(cand), n, replace=False))] if n else []
        net = Network.from_edges(M, sorted(ring) + pick, pin, name=f"ring{M}+{n}chords")
    elif g == "geometric":
        r = float(spec.get("radius") or 0.0)
        if r <= 0:
            raise ArgumentError(f"graph 'geometric' needs a radius > 0, got {r!r}")
        G = nx.random_geometric_graph(M, r, seed=int(rng.integers(2**31)))
        net = Network.from_edges(M, sorted(G.edges), pin, name=f"geometric(r={r:g})")
    else:
        raise ArgumentError(f"unknown graph family {g!r}")
    actions: list[str] = []
    if not net.is_valid():
        net, actions = net.repair(ctx.sweep.repair)
    return net.check(), actions


def _poly_trim(p: np.ndarray) -> np.ndarray:
    p = np.atleast_1d(np.asarray(p, float))
    nz = np.nonzero(p != 0)[0]
    return p[nz[0] :] if nz.size else np.zeros(1)


def delta_of(spec: dict) -> tuple[np.ndarray, np.ndarray] | None:
    """``delta(s)`` of an uncertain agent as ``(num, den)``: ``-tau/(tau s + 1)`` (actuator lag
    ``lag_tau``) plus ``d/(tau_d s + 1)`` (``delta_d``, ``delta_tau``); ``None`` if zero."""
    parts = []
    tau = float(spec.get("lag_tau") or 0.0)
    if tau > 0:
        parts.append((np.array([-tau]), np.array([tau, 1.0])))
    d = float(spec.get("delta_d") or 0.0)
    if d != 0:
        td = float(spec.get("delta_tau") or 0.0)
        parts.append((np.array([d]), np.array([td, 1.0]) if td != 0 else np.array([1.0])))
    if not parts:
        return None
    num, den = parts[0]
    for n2, d2 in parts[1:]:
        num = np.polyadd(np.polymul(num, d2), np.polymul(n2, den))
        den = np.polymul(den, d2)
    return _poly_trim(num), _poly_trim(den)


def _agent_model(delta: tuple[np.ndarray, np.ndarray] | None):
    """``1/s + delta(s) = (den + s num) / (s den)``."""
    from ..lti import as_system

    if delta is None:
        return as_system(([1.0], [1.0, 0.0]))
    num, den = delta
    return as_system((_poly_trim(np.polyadd(den, np.polymul([1.0, 0.0], num))), np.polymul([1.0, 0.0], den)))


def build_simulation(ctx: Context, spec: dict, net: Any, k: float, unc: list[int], lost: list[int]):
    """The :class:`nisynth.sim.Scenario` of a spec (network, gain, agents, losses, latency,
    initial positions) on the problem's formation and reference."""
    from ..lti import as_system
    from ..sim import Event, Reference
    from ..sim.scenario import random_layout

    sw = ctx.sweep
    base = ctx.base
    M = ctx.M
    delta = delta_of(spec)
    deltas: tuple = ()
    model = sw.model
    if unc and delta is not None:
        if model == "unicycle":
            raise ArgumentError(
                "uncertain agents (lag_tau, delta_d) need integrator-type agents; "
                "the campaign's model is 'unicycle'"
            )
        model = "uncertain"
        d_sys = as_system(delta)
        deltas = tuple(d_sys if i in unc else None for i in range(M))
    t_loss = sw.loss_time if sw.loss_time is not None else sw.t_final / 3
    events = tuple(
        Event(time=t_loss, kind="loss", agent=int(i), fault=sw.fault, reconfigure_after=sw.reconfigure_after)
        for i in lost
    )
    lat = float(spec.get("latency") or 0.0)
    ref = base.reference if sw.reference == "problem" else Reference("static", start=base.reference.start)
    p0 = base.initial_positions
    th = base.initial_headings
    if spec.get("initial") == "random":
        rng = np.random.default_rng([int(spec["seed"]), 0x1A])
        p0 = random_layout(M, np.asarray(ctx.arena, float), sw.min_separation, rng)
        th = rng.uniform(-np.pi, np.pi, M) if model == "unicycle" else np.zeros(M)
    return base.with_overrides(
        controller=ctx.controllers[spec["controller"]],
        network=net,
        k=k,
        model=model,
        deltas=deltas,
        events=events,
        t_final=sw.t_final,
        dt=sw.dt,
        camera_rate=sw.camera_rate if lat > 0 else None,
        latency=lat,
        collision="none",
        engine="auto",
        repair=sw.repair,
        reference=ref,
        initial_positions=p0,
        initial_headings=th,
        seed=int(spec["seed"]),
        name=str(spec["id"]),
        store_controller_states=False,
    )


def _f(x: Any) -> float | None:
    if x is None:
        return None
    x = float(x)
    return None if math.isnan(x) else x


# ------------------------------------------------------------------------------ the run
def analyse(ctx: Context, spec: dict) -> dict:
    """Analysis part of a scenario (module docstring); returns the row's analysis fields plus
    the objects the simulation needs (``_net``, ``_k``, ``_unc``, ``_lost``)."""
    from ..analysis.dic import check_dic
    from ..analysis.kstar import kstar
    from ..analysis.margins import margins

    C = ctx.controllers[spec["controller"]]
    net, actions = build_network(ctx, spec)
    M = net.M
    ks0 = float(kstar(C, net).value)
    if spec.get("k") is not None:
        k = float(spec["k"])
    else:
        frac = float(spec["k_fraction"])
        if not (math.isfinite(ks0) and ks0 > 0):
            raise ArgumentError(
                f"k_fraction = {frac} needs a finite positive nominal k*, got k* = {ks0}; sweep k instead"
            )
        k = frac * ks0
    unc = _agents_of(spec.get("uncertain"), M, "uncertain")
    lost = _agents_of(spec.get("loss"), M, "loss")
    delta = delta_of(spec)
    if delta is None:
        unc = []
    P = _agent_model(delta)
    nominal = _agent_model(None)
    models = [P if i in unc else nominal for i in range(M)]
    homogeneous = len(unc) in (0, M)
    if not unc:
        ks = ks0
        mg = margins(C, net, k) if 0 < k < ks else None  # an unstable loop has no margins
    elif homogeneous:
        ks = float(kstar(C, net, agent=P).value)
        mg = margins(C, net, k, agent=P) if 0 < k < ks else None
    else:
        ks, mg = float(kstar(C, net, agents=models).value), None
    row: dict[str, Any] = {
        "gain": k,
        "kstar_nominal": ks0,
        "kstar": ks,
        "dic_stable": None,
        "assumption_after_loss": None,
        "kstar_after_loss": None,
        "repaired": bool(actions),
        "repair": "; ".join(actions),
    }
    stable = 0 < k < ks
    limit = ks
    if mg is not None:
        row.update(gm=_f(mg.gm), pm=_f(mg.pm), dm=_f(mg.dm), settling_predicted=_f(mg.settling_time))
        lat = float(spec.get("latency") or 0.0)
        if lat > 0:
            stable = stable and lat < mg.dm
    else:
        row.update(gm=None, pm=None, dm=None, settling_predicted=None)
    if lost:
        if ctx.sweep.fault == "hardware":
            kk = np.full(M, k)
            kk[lost] = 0.0
            if not unc:
                dic_ok = bool(check_dic(C, net, kk, allow_unstable=True).stable)
            else:
                dic_ok = _frozen_phase_stable(C, net, models, kk)
            row["dic_stable"] = dic_ok
            stable = stable and dic_ok
        after = net.without([net.labels[i] for i in lost])
        row["assumption_after_loss"] = after.is_valid()
        if not after.is_valid():
            after, acts = after.repair(ctx.sweep.repair)
            row["repaired"] = True
            row["repair"] = "; ".join([*actions, *acts])
        after.check()
        rest = [models[i] for i in range(M) if i not in lost]
        rest_unc = [i for i in unc if i not in lost]
        if not rest_unc:
            ka = float(kstar(C, after).value)
        elif len(rest_unc) == len(rest):
            ka = float(kstar(C, after, agent=P).value)
        else:
            ka = float(kstar(C, after, agents=rest).value)
        row["kstar_after_loss"] = ka
        stable = stable and k < ka
        limit = min(limit, ka)
    row["k_ratio"] = k / limit if limit > 0 else math.inf
    row["analysis_stable"] = bool(stable)
    row.update(_net=net, _k=k, _unc=unc, _lost=lost)
    return row


def _frozen_phase_stable(C: Any, net: Any, models: list, kk: np.ndarray) -> bool:
    """Frozen phase with uncertain agents: the nonzero closed-loop eigenvalues of
    ``A_0 + E`` at the gains ``kk`` (``k_i = 0`` for lost agents) all have ``Re < 0`` -- the
    point check of :func:`nisynth.analysis.dic.check_dic`'s numerical path, without its box
    search (a campaign asks about these gains only)."""
    from ..analysis.kstar import closed_loop_matrices

    A0, E = closed_loop_matrices(C, np.asarray(net.LM, float), models, kk, allow_zero=True)
    A = A0 + E
    w = np.linalg.eigvals(A)
    w = w[np.abs(w) > 1e-9 * max(1.0, float(np.linalg.norm(A, 1)))]
    return bool(w.size == 0 or np.max(w.real) < 0)


def run_scenario(ctx: Context, spec: dict) -> dict:
    """Analyse and simulate one scenario; never raises: a failure is recorded in the row
    (``status = "error"``, ``error`` = the exception's type and message, ``error_kind`` =
    ``"scenario"``, or ``"infrastructure"`` for a :class:`MemoryError`).

    Parameters
    ----------
    ctx : Context
        The campaign's shared data (:func:`nisynth.campaigns.make_context`).
    spec : dict
        One scenario spec (:func:`nisynth.campaigns.scenarios`): ``id``, ``index``, ``seed`` and
        the parameter values.

    Returns
    -------
    dict
        The scenario's row of the result table (every column of
        :attr:`nisynth.CampaignResult.columns`).
    """
    t0 = time.perf_counter()
    row = {key: spec.get(key) for key in ("id", "index", "seed", *PARAMETERS)}
    row.update({c: None for c in RESULT_COLUMNS})
    try:
        an = analyse(ctx, spec)
        from ..sim import simulate

        scn = build_simulation(ctx, spec, an.pop("_net"), an.pop("_k"), an.pop("_unc"), an.pop("_lost"))
        res = simulate(scn)
        m = res.metrics
        err = np.asarray(res.errors[-1], float)
        fin = np.linalg.norm(err, axis=1)
        row.update(an)
        row.update(
            sim_verdict=m.verdict,
            settling_time=_f(m.settling_time),
            peak_error=_f(m.peak_error),
            final_error=_f(np.nanmax(fin)) if np.any(np.isfinite(fin)) else None,
            min_distance=_f(m.min_distance),
            control_effort=_f(m.control_effort),
            spectral_abscissa=_f(m.spectral_abscissa),
            engine=res.engine,
            status="ok",
            error="",
            error_kind="",
        )
        sim_ok = m.verdict == "stable" and (m.settling_time is not None or not ctx.sweep.require_settled)
        row["agree"] = bool(an["analysis_stable"] == (m.verdict == "stable"))
        row["success"] = bool(an["analysis_stable"] and sim_ok)
    except Exception as exc:  # noqa: BLE001 - a failing scenario is data, never a campaign stop
        row.update(error_row(spec, exc))
    row["elapsed"] = time.perf_counter() - t0
    return row


def is_infrastructural(exc: BaseException | str) -> bool:
    """Whether ``exc`` (an exception, or the ``error`` text of a row: ``"Type: message"``) is one
    of the :data:`INFRASTRUCTURE_ERRORS`, i.e. not a result of the scenario."""
    if isinstance(exc, str):
        return exc.split(":", 1)[0].strip() in INFRASTRUCTURE_ERRORS
    return any(t.__name__ in INFRASTRUCTURE_ERRORS for t in type(exc).__mro__)


def error_row(spec: dict, exc: BaseException, kind: str | None = None) -> dict:
    """The result fields of a scenario that raised ``exc``; ``error_kind`` is ``kind`` or, by
    default, ``"infrastructure"`` for :func:`is_infrastructural` errors and ``"scenario"``
    otherwise."""
    try:
        text = str(exc)
    except Exception:  # noqa: BLE001 - an exception whose message cannot be formatted
        text = repr(getattr(exc, "args", ()))
    msg = " ".join(f"{type(exc).__name__}: {text}".split())
    if kind is None:
        kind = "infrastructure" if is_infrastructural(exc) else "scenario"
    return {"status": "error", "success": False, "error": msg[:2000], "error_kind": kind}
