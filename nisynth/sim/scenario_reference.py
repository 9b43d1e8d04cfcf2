"""The virtual target ``r(t)`` of a formation-tracking run: piecewise linear in time.

The agents track ``r(t) + h_i`` (the reference paper's Section 5, eqs. (7)-(8)). A
:class:`Reference` is static, a straight line at constant velocity from ``t_start`` on, or a
polyline of waypoints travelled at constant speed. Every kind is written through its
breakpoints ``times[q]``, ``positions[q]``, ``velocities[q]``:

    ``r(t) = positions[q] + velocities[q] (t - times[q])`` on ``[times[q], times[q+1])``,

the last piece extending to infinity, so that ``r`` and its velocity ``dr/dt`` (which enters the
closed loop in error coordinates, :mod:`nisynth.sim.agents`) are exact at every time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from ..errors import ArgumentError
from ..lti import readonly as _ro

__all__ = ["Reference"]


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
        speed = cast(float, self.speed)  # checked positive and finite by __post_init__
        for a, b in zip(W[:-1], W[1:]):
            d = float(np.linalg.norm(b - a))
            if d == 0:
                continue
            ts.append(t)
            ps.append(a)
            vs.append((b - a) / d * speed)
            t += d / speed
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
