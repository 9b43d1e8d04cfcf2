"""Simulation results and the metrics computed from them.

Metrics (all over the agents that are ACTIVE at each instant; frozen and removed robots are
excluded from error metrics but count as obstacles for distances):

* **tolerance** ``max(0.02 * E0, 0.02 m)`` with ``E0 = max_i |eps_i(0)|`` — "2 % of the initial
  error or 2 cm, whichever is larger" (default; ``tol=`` overrides).
* **phases**: the target's constant-velocity pieces. For each: the steady error
  ``eps_ss,i`` = mean of ``eps_i`` over the last 10 % of the phase (the ramp lag when the target
  moves), its prediction ``-(L_M^{-1} K^{-1} 1) (x) C(0)^{-1} v`` (docs/theory.md §7.7; for a common
  gain ``-(v / (k C(0))) L_M^{-1} 1``) for the configuration at the end of the phase, and the
  settling time: the first time after which ``max_i |eps_i(t) - eps_ss,i| <= tol`` until the
  end of the phase (``None`` if it never settles).
* **settling_time**: that of the first phase; **peak_error** ``max_t,i |eps_i|``;
* **min_distance** between the robots' controlled points — where the safe zone and the barrier
  filter act (the look-ahead points of unicycles) — and **min_body_distance** between robot
  centres (k-d tree per sample; at most 5e4 robot-samples: 2000 samples for M <= 25, 50 for
  M = 1000, 20 beyond — the figure is then a sampled estimate);
* **control_effort** ``int sum_i |u_i|^2 dt`` (trapezoid);
* **stability**: the closed-loop spectral abscissa of each configuration and a trajectory
  check (stopped beyond the divergence bound, or the largest error over the last 10 % of the run
  more than 10 times the largest error over its first half — a bounded ramp lag is not growth);
  the verdict is "unstable" if either says so, "marginal"
  if the final abscissa is within ``1e-9`` of zero (e.g. a frozen robot, docs/theory.md §7.5),
  else "stable".

Cost: the figures come from one pass over the run (:func:`metrics_of_frames`; for the exact
engine that pass happens as the outputs are written, :func:`block_row_stats`) plus exact
re-evaluations of the few rows that decide them; the formation errors are never stored for
it. ``SimResult.errors`` and ``status`` follow from the positions and the piecewise-constant
offsets and statuses (:class:`Piece`) and are built on first access (:class:`Lazy`), with
the values of their eager definitions.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from scipy.spatial import cKDTree

from ..results import Result, to_jsonable

__all__ = [
    "SimResult",
    "SimMetrics",
    "Lazy",
    "Piece",
    "Frames",
    "block_row_stats",
    "compute_metrics",
    "metrics_of_frames",
    "errors_from_pieces",
    "status_from_pieces",
    "min_distance",
]


def _ro(a: Any) -> Any:
    """Read-only view (no copy: the engines hand over arrays they no longer touch)."""
    if a is None:
        return None
    arr = np.asarray(a).view()
    arr.setflags(write=False)
    return arr


class Lazy:
    """A :class:`SimResult` array computed on its first access (``fn()`` returns it).

    The engines pass ``errors`` and ``status`` this way: both follow from the positions and the
    piecewise-constant offsets and statuses of the run (:func:`errors_from_pieces`,
    :func:`status_from_pieces`), so a large run does not write them unless they are read.
    """

    __slots__ = ("fn", "rows")

    def __init__(self, fn: Any, rows: Any = None) -> None:
        self.fn = fn
        #: optional ``rows(slice) -> array``: some rows only, without building the whole array
        self.rows = rows


#: array fields of SimResult (read-only; ``errors`` and ``status`` may be given as ``Lazy``)
_ARRAY_FIELDS = (
    "t",
    "positions",
    "body_positions",
    "headings",
    "controller_states",
    "inputs",
    "wheel_speeds",
    "errors",
    "references",
    "status",
    "offsets_initial",
)


@dataclass(frozen=True)
class SimMetrics:
    """Scalar and per-phase figures of a run.

    Errors are taken over the agents that are active at each instant; frozen and removed robots
    still count as obstacles for the distances.

    Attributes
    ----------
    tolerance : float
        Settling tolerance (m): ``max(0.02 * E0, 0.02)`` with ``E0`` the largest initial error,
        unless given explicitly.
    settling_time : float or None
        Settling time of the first phase (``None`` if it never settles).
    peak_error : float
        ``max_t,i |eps_i|`` (m).
    phases : tuple of dict
        One dict per constant-velocity piece of the target: ``t0``, ``t1``, ``velocity``,
        ``steady_error`` (mean error over the last 10 % of the phase, per agent),
        ``steady_max``, ``settling_time`` (the first time after which every error stays within
        ``tolerance`` of its steady value; ``None`` if never), and the closed-form prediction
        ``predicted``, ``predicted_max``, ``prediction_error`` (``None`` when it does not
        apply; docs/theory.md §7.7).
    min_distance : float
        Smallest distance between the robots' controlled points (look-ahead points of
        unicycles); a sampled estimate for large runs.
    min_body_distance : float
        Smallest distance between robot centres.
    control_effort : float
        ``int sum_i |u_i|^2 dt`` (trapezoid rule).
    verdict : {"stable", "marginal", "unstable"}
        From the final configuration's spectral abscissa and the trajectory check.
    spectral_abscissa : float
        Closed-loop spectral abscissa of the final configuration (``nan`` if not computed).
    abscissa_method : str
        How it was computed (``"not computed"`` if it was not).
    diverging : bool
        The run was stopped at the divergence bound, or ``error_growth > 10``.
    error_growth : float
        Largest error over the last 10 % of the run divided by the largest over its first half
        (at least the initial error and the tolerance).
    reasons : tuple of str
        Why the verdict is not a plain "stable" (empty otherwise).
    """

    tolerance: float
    settling_time: float | None
    peak_error: float
    phases: tuple
    min_distance: float
    min_body_distance: float
    control_effort: float
    verdict: str
    spectral_abscissa: float
    abscissa_method: str
    diverging: bool
    error_growth: float
    reasons: tuple = ()

    def to_dict(self) -> dict:
        """The metrics as a JSON-ready dict (one key per attribute; arrays as lists).

        Returns
        -------
        dict
        """
        return to_jsonable({k: getattr(self, k) for k in self.__dataclass_fields__})


@dataclass(frozen=True, eq=False)
class SimResult(Result):
    """Outcome of :func:`nisynth.sim.simulate` (read-only arrays).

    Attributes
    ----------
    t : (T,)
    positions : (T, M, 2)
        Controlled outputs ``y_i`` (the look-ahead point of a unicycle).
    body_positions : (T, M, 2)
        Robot centres (axle centre of a unicycle; equal to ``positions`` otherwise).
    headings : (T, M)
        Unicycle headings (rad); zeros for integrator-type agents.
    controller_states : (T, M, n_c2) or None
    inputs : (T, M, 2)
        Velocity commands ``u_i`` (after collision avoidance; for unicycles the look-ahead point
        velocity produced after wheel saturation).
    wheel_speeds : (T, M, 2) or None
        ``[v_R, v_L]`` of unicycles.
    errors : (T, M, 2)
        Formation errors ``eps_i = y_i - h_i - r`` (NaN once an agent has left the formation).
        Derived from ``positions``, the offsets in force and ``references`` on first access
        (the engines pass a ``Lazy``); the values are those of the eager definition.
    references : (T, 2)
    status : (T, M) int8
        0 active, 1 frozen (hardware fault), 2 removed (derived on first access, like
        ``errors``).
    active : (T, M) bool
    events : tuple of dict
        ``time, kind, agent, detail, warnings`` (+ ``repair``).
    metrics : SimMetrics
    engine : str
        The engine used: ``"exact"`` or ``"sampled"``.
    notes : tuple of str
    qp_failures : tuple of dict
    segments : tuple of dict
        One dict per piece of constant configuration: ``t0``, ``t1``, ``members`` (number of
        agents in the network), ``spectral_abscissa``, ``frozen`` (agent indices) and
        ``offsets``.
    edges_initial, edges_final : tuple of (int, int)
        The network's edges (agent labels) at the start and at the end of the run.
    name : str
        The scenario's name.
    offsets_initial : (M, 2) or None
        The formation offsets at the start of the run.
    """

    t: np.ndarray
    positions: np.ndarray
    body_positions: np.ndarray
    headings: np.ndarray
    controller_states: np.ndarray | None
    inputs: np.ndarray
    wheel_speeds: np.ndarray | None
    errors: np.ndarray
    references: np.ndarray
    status: np.ndarray
    events: tuple
    metrics: SimMetrics
    engine: str
    notes: tuple = ()
    qp_failures: tuple = ()
    segments: tuple = ()
    edges_initial: tuple = ()
    edges_final: tuple = ()
    name: str = ""
    offsets_initial: np.ndarray | None = None
    _extra: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        d = self.__dict__
        lazy = {}
        for k in _ARRAY_FIELDS:
            v = d[k]
            if isinstance(v, Lazy):
                lazy[k] = v
                del d[k]  # no class attribute either: the first access reaches __getattr__
            else:
                d[k] = _ro(v)
        d["_lazy"] = lazy

    def __getattr__(self, name: str) -> Any:
        lazy = self.__dict__.get("_lazy")
        if lazy and name in lazy:
            val = _ro(lazy[name].fn())
            self.__dict__[name] = val
            del lazy[name]
            return val
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __getstate__(self) -> dict:
        for k in tuple(self.__dict__.get("_lazy", ())):
            getattr(self, k)
        return dict(self.__dict__)

    @property
    def active(self) -> np.ndarray:
        a = self.status == 0
        a.setflags(write=False)
        return a

    @property
    def M(self) -> int:
        return self.positions.shape[1]

    @property
    def stable(self) -> bool:
        return self.metrics.verdict == "stable"

    def to_dict(self, max_samples: int = 500) -> dict:
        """JSON-ready dict; time series decimated to at most ``max_samples`` samples.

        Parameters
        ----------
        max_samples : int, default 500
            Largest number of samples kept per time series (every ``ceil(T / max_samples)``-th
            sample).

        Returns
        -------
        dict
            ``name``, ``engine``, ``M``, ``samples``, ``decimation``, ``metrics``, ``events``,
            ``notes``, ``qp_failures``, ``segments`` and the decimated ``series``.
        """
        T = len(self.t)
        step = max(1, math.ceil(T / max_samples))
        sl = slice(0, T, step)
        arrays = {}
        lazy = self.__dict__.get("_lazy", {})
        for k in ("t", "positions", "headings", "inputs", "wheel_speeds", "errors", "references", "status"):
            if k in lazy and lazy[k].rows is not None:  # the decimated rows only
                arrays[k] = lazy[k].rows(sl)
                continue
            a = getattr(self, k)
            arrays[k] = None if a is None else a[sl]
        return to_jsonable(
            {
                "name": self.name,
                "engine": self.engine,
                "M": self.M,
                "samples": T,
                "decimation": step,
                "metrics": self.metrics.to_dict(),
                "events": list(self.events),
                "notes": list(self.notes),
                "qp_failures": list(self.qp_failures),
                "segments": list(self.segments),
                "series": arrays,
            }
        )

    def explain(self) -> str:
        """A plain-text summary: stability, tolerance, settling, errors, distances, effort, each
        phase and each event.

        Returns
        -------
        str
            Several lines of text.
        """
        m = self.metrics
        title = f"Simulation {self.name}" if self.name else "Simulation"
        lines = [
            f"{title}: {self.M} agents, {self.t[-1]:g} s, engine '{self.engine}'.",
            f"Stability: {m.verdict} (closed-loop spectral abscissa {m.spectral_abscissa:.4g} 1/s, "
            f"{m.abscissa_method}; trajectory {'diverging' if m.diverging else 'bounded'}, error growth "
            f"x{m.error_growth:.3g}).",
            f"Tolerance {m.tolerance:.4g} m; settling time "
            + (f"{m.settling_time:.2f} s" if m.settling_time is not None else "not reached")
            + f"; peak error {m.peak_error:.4g} m; min distance {m.min_distance:.4g} m "
            f"(robot centres {m.min_body_distance:.4g} m); "
            f"control effort {m.control_effort:.4g} m^2/s.",
        ]
        for ph in m.phases:
            v = ph["velocity"]
            s = (
                f"  phase [{ph['t0']:g}, {ph['t1']:g}] s, target velocity ({v[0]:g}, {v[1]:g}) m/s: "
                f"steady error max {ph['steady_max']:.4g} m"
            )
            if ph.get("predicted_max") is not None:
                s += f" (closed form {ph['predicted_max']:.4g} m, difference {ph['prediction_error']:.2g})"
            s += ", settles " + (
                f"at {ph['settling_time']:.2f} s" if ph["settling_time"] is not None else "never"
            )
            lines.append(s)
        for ev in self.events:
            lines.append(f"  t = {ev['time']:g} s {ev['kind']}: {ev['detail']}")
            lines += [f"    {w}" for w in ev.get("warnings", [])]
        for q in self.qp_failures[:5]:
            lines.append(f"  QP failure at t = {q['time']:g} s: {q['status']}")
        lines += list(m.reasons) + list(self.notes)
        return "\n".join(lines)


# ------------------------------------------------------------------ piecewise-constant fields
class Piece(NamedTuple):
    """Output rows ``[lo, hi)`` of a run with constant offsets (M x 2, NaN for removed agents)
    and status (M,) — the engines' compact description of ``errors`` and ``status``."""

    lo: int
    hi: int
    offsets: np.ndarray
    status: np.ndarray


def _piece_rows(pieces: list, rows: np.ndarray) -> np.ndarray:
    starts = np.array([p.lo for p in pieces])
    return np.clip(np.searchsorted(starts, rows, side="right") - 1, 0, len(pieces) - 1)


def errors_from_pieces(
    positions: np.ndarray, references: np.ndarray, pieces: list, rows: slice | None = None
) -> np.ndarray:
    """``errors = (positions - offsets) - references`` (T x M x 2, or the rows ``rows``), with
    the offsets of each piece — the eager definition, operation for operation."""
    if rows is not None:
        idx = np.arange(len(positions))[rows]
        offs = np.stack([p.offsets for p in pieces])[_piece_rows(pieces, idx)]
        return positions[idx] - offs - references[idx][:, None, :]
    E = np.empty_like(positions)
    for p in pieces:
        np.subtract(positions[p.lo : p.hi], p.offsets[None], out=E[p.lo : p.hi])
        E[p.lo : p.hi] -= references[p.lo : p.hi, None, :]
    return E


def status_from_pieces(T: int, M: int, pieces: list, rows: slice | None = None) -> np.ndarray:
    """``status`` (T x M int8, or the rows ``rows``) from the pieces."""
    if rows is not None:
        idx = np.arange(T)[rows]
        return np.stack([p.status for p in pieces]).astype(np.int8)[_piece_rows(pieces, idx)]
    S = np.empty((T, M), np.int8)
    for p in pieces:
        S[p.lo : p.hi] = p.status
    return S


class Frames:
    """Rows of the formation errors and of the active mask, block by block: views of given
    arrays, or computed from the positions and pieces into a small buffer (never the whole
    ``errors`` array)."""

    def __init__(
        self, T: int, M: int, errors=None, status=None, positions=None, references=None, pieces=None
    ):
        self.T, self.M = T, M
        self.E, self.S = errors, status
        self.Y, self.R = positions, references
        self.pieces = pieces
        if pieces is not None:
            self.allact = [bool(np.all(p.status == 0)) for p in pieces]

    def _overlap(self, a: int, b: int):
        for q, p in enumerate(self.pieces):
            lo, hi = max(a, p.lo), min(b, p.hi)
            if lo < hi:
                yield q, p, lo, hi

    def errors(self, a: int, b: int, buf: np.ndarray) -> np.ndarray:
        if self.E is not None:
            return self.E[a:b]
        out = buf[: b - a]
        for _, p, lo, hi in self._overlap(a, b):
            o = out[lo - a : hi - a]
            np.subtract(self.Y[lo:hi], p.offsets[None], out=o)
            o -= self.R[lo:hi, None, :]
        return out

    def active(self, a: int, b: int) -> np.ndarray | None:
        """(b - a, M) bool, or None when every agent is active on ``[a, b)``."""
        if self.S is not None:
            act = self.S[a:b] == 0
            return None if act.all() else act
        parts = list(self._overlap(a, b))
        if all(self.allact[q] for q, *_ in parts):
            return None
        act = np.empty((b - a, self.M), bool)
        for _, p, lo, hi in parts:
            act[lo - a : hi - a] = p.status == 0
        return act


def _norm_max_rows(e: np.ndarray, act: np.ndarray | None) -> np.ndarray:
    """Exact ``max_i |e_i|`` per row over the active agents with a finite norm (NaN if none)."""
    n = np.hypot(e[..., 0], e[..., 1])
    ok = np.isfinite(n) if act is None else act & np.isfinite(n)
    m = np.max(np.where(ok, n, -np.inf), axis=1, initial=-np.inf)
    m[m == -np.inf] = np.nan
    return m


def block_row_stats(
    e: np.ndarray, u: np.ndarray, act: np.ndarray | None, rowmax: np.ndarray, p2: np.ndarray
) -> bool:
    """Per-row figures of a block of output rows (c x M x 2), computed while it is in cache:
    ``rowmax`` = ``max_i |e_i|`` over the active agents with a finite error (NaN if none;
    squared norms, ``hypot`` where a row has non-finite, tiny or masked entries) and ``p2`` =
    ``sum_i |u_i|^2``. ``act``: None (all active), a column mask (M,) or a (c, M) mask.
    Returns True when every agent of the block is active with finite errors (then ``rowmax``
    covers all of ``e``)."""
    p2[...] = np.einsum("tmi,tmi->t", u, u)
    if act is not None and act.ndim == 1:
        e = e[:, act]
        act = None
        full = False
    else:
        full = act is None
    if e.shape[1] == 0:
        rowmax[...] = np.nan
        return False
    if act is None:
        sq = np.multiply(e, e)
        m = np.add(sq[..., 0], sq[..., 1]).max(axis=1)
        if np.all(np.isfinite(m)) and np.all(m >= 1e-290):
            np.sqrt(m, out=rowmax)
            return full
    rowmax[...] = _norm_max_rows(e, act)
    return False


def _chunk_rows(M: int) -> int:
    """Rows per block of the metric passes (about 256 kB of errors: the block stays in cache)."""
    return max(1, 16384 // max(M, 1))


# --------------------------------------------------------------------------- distances
def min_distance(body: np.ndarray, max_samples: int | None = None) -> float:
    """Smallest distance between two robots over (at most ``max_samples``) samples; the default
    budget is ``5e4`` robot-samples (2000 samples for M <= 25, 50 for M = 1000, 20 beyond)."""
    T, M, _ = body.shape
    if M < 2:
        return float("inf")
    if max_samples is None:
        max_samples = int(np.clip(5e4 // M, 20, 2000))
    step = max(1, math.ceil(T / max_samples))
    best = np.inf
    if M <= 128:  # all sampled pairs at once, in blocks: squared distances, then the exact one
        iu = _triu(M)
        P = body[::step]
        per = 256 if M <= 64 else max(1, 65536 // len(iu[0]))
        best2, where = np.inf, None
        for c in range(0, len(P), per):
            Q = P[c : c + per]
            dx = Q[:, iu[0], 0] - Q[:, iu[1], 0]
            dy = Q[:, iu[0], 1] - Q[:, iu[1], 1]
            d2 = dx * dx
            d2 += dy * dy
            k = int(np.argmin(d2))  # NaN-first like min()
            v = d2.flat[k]
            if not (1e-290 <= v < np.inf):  # NaN or underflow: the exact distances of this block
                d = np.hypot(dx, dy)
                best = min(best, float(d.min()))
                continue
            if v < best2:
                best2, where = v, (dx.flat[k], dy.flat[k])
        if where is not None:
            best = min(best, float(np.hypot(*where)))
        return best
    for k in range(0, T, step):
        p = body[k]
        d = _closest_pair(p)
        if d is None:
            dd, _ = cKDTree(p).query(p, k=2)
            d = float(dd[:, 1].min())
        best = min(best, d)
    return best


def _closest_pair(p: np.ndarray, max_offset: int = 64) -> float | None:
    """Exact smallest distance between the points ``p`` (n x 2) by a sweep along the wider
    axis: in sorted order the gap along that axis grows with the index offset, so once no pair
    ``offset`` apart is closer along it than the best distance so far, none further apart is
    (None when that needs more than ``max_offset`` offsets, or for non-finite points: the
    caller then uses a k-d tree)."""
    if not np.all(np.isfinite(p)):
        return None
    ax = 0 if np.ptp(p[:, 0]) >= np.ptp(p[:, 1]) else 1
    q = p[np.argsort(p[:, ax], kind="stable")]
    s = q[:, ax]
    best2 = np.inf
    for k in range(1, len(q)):
        if k > max_offset:
            return None
        if k > 3:  # the first offsets always run: they give the bound
            gap = s[k:] - s[:-k]
            sel = gap * gap < best2
            if not sel.any():
                break
            d = q[k:][sel] - q[:-k][sel]
        else:
            d = q[k:] - q[:-k]
        best2 = min(best2, float(np.min(np.einsum("ij,ij->i", d, d))))
    return float(np.sqrt(best2))


_TRIU: dict = {}


def _triu(M: int) -> tuple[np.ndarray, np.ndarray]:
    iu = _TRIU.get(M)
    if iu is None:
        iu = _TRIU[M] = np.triu_indices(M, 1)
    return iu


# ----------------------------------------------------------------------------- metrics
def compute_metrics(
    t: np.ndarray,
    errors: np.ndarray,
    inputs: np.ndarray,
    status: np.ndarray,
    points: np.ndarray,
    body: np.ndarray,
    phases: list[dict],
    abscissas: list[tuple[float, str]],
    stopped: bool,
    tol: float | None = None,
) -> SimMetrics:
    """Metrics of a run (module docstring). ``phases`` holds ``t0, t1, velocity`` and the
    closed-form ``predicted`` steady error (M x 2 or None) for each constant-velocity piece."""
    errors = np.asarray(errors)
    fr = Frames(errors.shape[0], errors.shape[1], errors=errors, status=np.asarray(status))
    return metrics_of_frames(t, fr, inputs, points, body, phases, abscissas, stopped, tol)


def metrics_of_frames(
    t: np.ndarray,
    fr: Frames,
    inputs: np.ndarray,
    points: np.ndarray,
    body: np.ndarray,
    phases: list[dict],
    abscissas: list[tuple[float, str]],
    stopped: bool,
    tol: float | None = None,
    row_stats: tuple[np.ndarray, np.ndarray] | None = None,
) -> SimMetrics:
    """:func:`compute_metrics` on errors given block by block (``errors`` is never built).

    ``row_stats = (rowmax, p2)``: the per-row figures of :func:`block_row_stats` when the engine
    has computed them as it wrote the outputs (then there is no pass over the run here).

    One pass over the run gives, per output row, the largest error norm over the active agents
    (squared norms, exact ``hypot`` where a row needs it: non-finite or masked entries) and the
    input power; every figure that is a maximum of norms is then re-evaluated exactly on its
    row. Settling: rows whose fate follows from ``|max_i |eps_i| -+ max_i |ss_i||`` against
    the tolerance (triangle inequality, with a 1e-9 relative margin) are not revisited; the
    others are checked exactly, from the end of the phase backwards, up to the last row above
    the tolerance. Results equal the direct definitions except for the summation order of the
    steady-error means (rounding).
    """
    T, M = fr.T, fr.M
    CH = _chunk_rows(M)
    buf = np.empty((min(CH, max(T, 1)), M, 2))
    if row_stats is None:
        # max_i |eps_i(t_k)| over the active agents with finite errors (NaN: none), input power
        rowmax = np.empty(T)
        p2 = np.empty(T)
        for a in range(0, T, CH):
            b = min(T, a + CH)
            block_row_stats(fr.errors(a, b, buf), inputs[a:b], fr.active(a, b), rowmax[a:b], p2[a:b])
        slack = 0.0
    else:
        rowmax, p2 = row_stats
        # the engine's rows come from its own errors e, not from (y - h) - r: rounding apart
        scale = float(np.nanmax(rowmax, initial=0.0)) if np.any(np.isfinite(rowmax)) else 0.0
        if fr.pieces is not None:
            offs = [np.abs(p.offsets[np.isfinite(p.offsets)]) for p in fr.pieces]
            scale += max((float(o.max()) for o in offs if o.size), default=0.0)
        if fr.R is not None and len(fr.R):
            scale += float(np.max(np.abs(fr.R)))
        slack = 1e-13 * scale

    def exact_max(lo: int, hi: int) -> float:
        """Largest error norm over rows [lo, hi) (exact on the maximising row), 0 if none."""
        seg = rowmax[lo:hi]
        if hi <= lo or not np.any(np.isfinite(seg)):
            return 0.0
        k = lo + int(np.nanargmax(seg))
        return float(_norm_max_rows(fr.errors(k, k + 1, buf), fr.active(k, k + 1))[0])

    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        E0 = exact_max(0, 1) if T else 0.0
        tol_v = float(tol) if tol is not None else max(0.02 * E0, 0.02)
        peak = exact_max(0, T)
    out_phases = []
    for ph in phases:
        sel = np.nonzero((t >= ph["t0"] - 1e-12) & (t <= ph["t1"] + 1e-12))[0]
        if len(sel) == 0:
            continue
        t0, t1 = float(t[sel[0]]), float(t[sel[-1]])
        tail = sel[t[sel] >= t1 - 0.1 * (t1 - t0) - 1e-12]
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            ss = _tail_mean(fr, tail, buf, CH)
            last_bad = _last_bad(fr, int(sel[0]), int(sel[-1]) + 1, ss, tol_v, rowmax, slack, buf, CH)
        if last_bad is None:
            ts = t0
        elif last_bad == int(sel[-1]):
            ts = None
        else:
            ts = float(t[last_bad + 1])
        ss_norm = np.linalg.norm(ss, axis=1)
        entry = {
            "t0": t0,
            "t1": t1,
            "velocity": [float(x) for x in ph["velocity"]],
            "steady_error": ss,
            "steady_max": float(np.nanmax(ss_norm)) if np.any(np.isfinite(ss_norm)) else float("nan"),
            "settling_time": ts,
            "predicted": ph.get("predicted"),
            "predicted_max": None,
            "prediction_error": None,
        }
        pred = ph.get("predicted")
        if pred is not None:
            ok = np.isfinite(ss[:, 0]) & np.isfinite(pred[:, 0])
            entry["predicted_max"] = float(np.max(np.linalg.norm(pred[ok], axis=1))) if ok.any() else None
            entry["prediction_error"] = float(np.max(np.abs(ss[ok] - pred[ok]))) if ok.any() else None
        out_phases.append(entry)
    settle = out_phases[0]["settling_time"] if out_phases else None
    dtv = np.diff(t)
    effort = float(np.sum(0.5 * (p2[1:] + p2[:-1]) * dtv)) if len(t) > 1 else 0.0
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        end_err = exact_max(int(0.9 * T), T) if T else 0.0
        early = exact_max(0, max(1, T // 2))
    growth = end_err / max(early, E0, tol_v)
    diverging = bool(stopped or growth > 10 or not np.isfinite(growth))
    a_final, method = abscissas[-1] if abscissas else (float("nan"), "not computed")
    dmin = min_distance(points)
    scale = 1e-9
    reasons = []
    if stopped:
        reasons.append("The error exceeded the divergence bound; the run was stopped there.")
    if diverging or (np.isfinite(a_final) and a_final > scale):
        verdict = "unstable"
        if np.isfinite(a_final) and a_final > scale:
            reasons.append(
                f"The final configuration has a closed-loop eigenvalue with real part {a_final:.4g} > 0."
            )
    elif np.isfinite(a_final) and abs(a_final) <= scale:
        verdict = "marginal"
        reasons.append(
            "The final configuration has closed-loop eigenvalues on the imaginary axis "
            "(e.g. a frozen robot: bounded, not asymptotically stable; docs/theory.md §7.5)."
        )
    elif not np.isfinite(a_final):
        verdict = "stable" if not diverging else "unstable"
        reasons.append("The spectral abscissa was not computed; the verdict rests on the trajectory.")
    else:
        verdict = "stable"
    if any(a > scale for a, _ in abscissas if np.isfinite(a)) and verdict == "stable":
        reasons.append("An earlier configuration was unstable (positive spectral abscissa).")
    return SimMetrics(
        tol_v,
        settle,
        peak,
        tuple(out_phases),
        dmin,
        dmin if np.shares_memory(body, points) else min_distance(body),
        effort,
        verdict,
        float(a_final),
        method,
        diverging,
        float(growth),
        tuple(reasons),
    )


def _tail_mean(fr: Frames, tail: np.ndarray, buf: np.ndarray, CH: int) -> np.ndarray:
    """Steady error: mean of ``eps_i`` over the tail rows where agent i is active (NaN values
    skipped, NaN where there is none) — ``nanmean`` of the masked errors, by blocks."""
    M = fr.M
    if len(tail) == 0:
        return np.full((M, 2), np.nan)
    lo, hi = int(tail[0]), int(tail[-1]) + 1
    acc = np.zeros((M, 2))
    cnt = np.zeros((M, 2))
    for a in range(lo, hi, CH):
        b = min(hi, a + CH)
        e = fr.errors(a, b, buf)
        act = fr.active(a, b)
        if act is None and np.isfinite(e).all():
            acc += e.sum(axis=0)
            cnt += b - a
        else:
            ok = ~np.isnan(e)
            if act is not None:
                ok &= act[..., None]
            acc += np.where(ok, e, 0.0).sum(axis=0)
            cnt += ok.sum(axis=0)
    return acc / cnt


def _bad_rows(fr: Frames, a: int, b: int, ss: np.ndarray, tol: float, buf: np.ndarray) -> np.ndarray:
    """``max_i |eps_i - ss_i| > tol`` per row of ``[a, b)``, over the active agents with a
    finite deviation (exact: squared deviations, ``hypot`` on rows within rounding of tol)."""
    e = fr.errors(a, b, buf)
    act = fr.active(a, b)
    d0 = e[..., 0] - ss[None, :, 0]
    d1 = e[..., 1] - ss[None, :, 1]
    valid = np.isfinite(d0) & np.isfinite(d1)
    if act is not None:
        valid &= act
    if not (tol > 0):
        dev = np.where(valid, np.hypot(d0, d1), -np.inf)
        return dev.max(axis=1, initial=-np.inf) > tol
    q = d0 * d0
    q += d1 * d1
    qm = np.where(valid, q, -np.inf).max(axis=1, initial=-np.inf)
    tol2 = tol * tol
    bad = qm > tol2 * (1 + 1e-12)
    amb = np.nonzero(~bad & (qm >= tol2 * (1 - 1e-12)))[0]
    for r in amb:
        dev = np.hypot(d0[r], d1[r])[valid[r]]
        bad[r] = dev.size > 0 and float(dev.max()) > tol
    return bad


def _last_bad(
    fr: Frames,
    s0: int,
    s1: int,
    ss: np.ndarray,
    tol: float,
    rowmax: np.ndarray,
    slack: float,
    buf: np.ndarray,
    CH: int,
) -> int | None:
    """Last row of ``[s0, s1)`` with ``max_i |eps_i - ss_i| > tol`` (None if there is none);
    ``rowmax`` is accurate to ``slack`` (absolute) and 1e-9 (relative)."""
    fin = np.isfinite(ss[:, 0]) & np.isfinite(ss[:, 1])
    smax = float(np.max(np.hypot(ss[fin, 0], ss[fin, 1]), initial=0.0))
    rm = rowmax[s0:s1]
    if tol > 0:
        # |eps_i - ss_i| <= |eps_i| + |ss_i|: rows certainly within the tolerance (NaN: no agent)
        undecided = rm + smax >= tol * (1 - 1e-9) - slack
        # |eps_i - ss_i| >= |eps_i| - |ss_i| for the maximising agent (its ss is finite)
        sure = np.nonzero(rm - smax > tol * (1 + 1e-9) + slack)[0] if fin.all() else np.zeros(0, int)
    else:
        undecided = np.ones(s1 - s0, bool)
        sure = np.zeros(0, int)
    first = int(sure[-1]) + 1 if len(sure) else 0  # rows after the last certain one
    hi = s1 - s0
    while hi > first:
        lo = max(first, hi - CH)
        und = undecided[lo:hi]
        if und.any():
            bad = _bad_rows(fr, s0 + lo, s0 + hi, ss, tol, buf) & und
            if bad.any():
                return s0 + lo + int(np.nonzero(bad)[0][-1])
        hi = lo
    return s0 + int(sure[-1]) if len(sure) else None
