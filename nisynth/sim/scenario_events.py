"""Scheduled events of a run and the check of an event schedule.

An :class:`Event` describes one change at a given time (the reference paper's Section 4.3,
Lemma 4, and Section 5.2):

* loss of agent ``a`` by a hardware fault (the robot freezes, ``k_a = 0``, but stays in the
  graph: its neighbours still see its position, Lemma 4) or a communication fault (it leaves
  the graph, :meth:`nisynth.Network.without`);
* optionally, after a delay, the reconfiguration of the remaining agents into a new shape;
* a change of the gain ``k`` of every agent or of one agent.

:func:`check_events` refuses schedules that cannot be run as written: a second loss of the same
agent and, against a problem file's own horizon, events or reconfigurations that would never
happen. How events change the closed loop at run time is :mod:`nisynth.sim.events`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from numbers import Real
from typing import Any

from ..errors import ArgumentError
from .scenario_formation import SHAPES

__all__ = ["Event", "check_events"]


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


def check_events(
    events: Sequence[Event], t_final: float | None, err: Callable[[int, str, str], Exception]
) -> None:
    """Refuse a second loss of the same agent and, when ``t_final`` is given (a problem file's
    own horizon), events at or after it (they would never happen); ``err(n, message, key)``
    builds the exception for event ``n``. A run may still be shortened below its events'
    times (``simulate(..., t_final=...)``)."""
    lost: dict[int | None, int] = {}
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
