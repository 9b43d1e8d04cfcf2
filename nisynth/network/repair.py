"""Repairing a network after agent loss, so that Assumption 1 holds again.

:func:`plan_repair` serves :meth:`nisynth.Network.repair`: every component without a pinned
agent is either pinned (strategy ``"pin"``: its agent nearest to a lost, else a surviving,
pinned agent, with that agent's gain) or joined to a pinned component by one unit-weight edge
(strategy ``"connect"``: between the two agents closest to each other). Distances are hop
counts (networkx breadth-first search) in the network the agents were removed from, when
:meth:`nisynth.Network.without` recorded it; ties, and networks without that history, go to
the lowest labels. Every change is logged as a sentence naming labels and gains.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .edges import fmt_set

__all__ = ["plan_repair"]


def plan_repair(
    net: Any, strategy: str, origin: Any, removed: tuple[int, ...]
) -> tuple[list[tuple[int, int, float]], np.ndarray, list[str]]:
    """The changes that restore Assumption 1 on the undirected network ``net``, for
    :meth:`nisynth.Network.repair` (which documents the strategies).

    Parameters
    ----------
    net : Network
        An undirected network that violates Assumption 1.
    strategy : {"pin", "connect"}
        Re-pin one agent per unpinned component, or join each unpinned component to a
        pinned one by an edge.
    origin : Network or None
        The network ``net`` was reduced from by :meth:`nisynth.Network.without` (its hop
        distances choose the agents), ``None`` without removal history.
    removed : tuple of int
        Labels of the agents removed from ``origin``.

    Returns
    -------
    edges : list of (i, j, w)
        The edges of the repaired network, by index (``net``'s and the added ones).
    pinning : numpy.ndarray
        Its pinning gains, by index.
    actions : list of str
        One sentence per change, naming labels and gains.
    """
    import networkx as nx

    actions: list[str] = []
    p = np.array(net.pinning, dtype=float)
    edges = list(net.edges)
    OG = origin.to_networkx() if origin is not None else None
    lost_pinned = (
        [] if origin is None else [lab for lab in removed if origin.pinning[origin.index_of(lab)] > 0]
    )

    def hops_from(sources: list[int]) -> dict[int, int]:
        if OG is None or not sources:
            return {}
        return dict(nx.multi_source_dijkstra_path_length(OG, set(sources), weight=None))

    def comps_now():
        G = nx.Graph()
        G.add_nodes_from(range(net.M))
        G.add_edges_from((a, b) for a, b, _ in edges)
        return [sorted(c, key=lambda k: net.labels[k]) for c in nx.connected_components(G)]

    def origin_gain(lab: int) -> float:
        return float(origin.pinning[origin.index_of(lab)]) if origin is not None else 1.0

    def pin_component(comp: list[int]) -> None:
        if lost_pinned:
            srcs = lost_pinned
        elif origin is not None:
            srcs = [origin.labels[k] for k in origin.pinned]
        else:
            srcs = []
        dist = hops_from(srcs)
        if dist:
            best = min(comp, key=lambda k: (dist.get(net.labels[k], math.inf), net.labels[k]))
            lab = net.labels[best]
            d = dist.get(lab, math.inf)
            # nearest source to this agent
            src = min(srcs, key=lambda s: (_hop(OG, s, lab), s))
            gain = origin_gain(src)
            why = (
                f"{d} hop(s) from {'lost ' if lost_pinned else ''}pinned agent {src} in the original network"
                if math.isfinite(d)
                else "no path in the original network"
            )
        else:
            best = comp[0]
            lab = net.labels[best]
            gain = float(np.max(p)) if np.any(p > 0) else 1.0
            why = "lowest label; no removal history"
            src = None
        p[best] = gain
        actions.append(
            f"pinned agent {lab} with gain {gain:g} (component "
            f"{fmt_set(net.labels[k] for k in comp)} had no pinned agent; {why}"
            + (f"; gain of agent {src}" if src is not None else "")
            + ")"
        )

    comps = comps_now()
    unpinned = [c for c in comps if not np.any(p[c] > 0)]
    if strategy == "pin" or len(unpinned) == len(comps):
        if strategy == "connect":
            actions.append(
                "no agent is pinned: edges alone cannot restore Assumption 1, so one "
                "component is re-pinned first"
            )
            pin_component(unpinned[0])
            unpinned = unpinned[1:]
        if strategy == "pin":
            for c in unpinned:
                pin_component(c)
            unpinned = []
    pinned_agents = [k for cc in comps if np.any(p[cc] > 0) for k in cc]
    for c in unpinned:
        if OG is not None:
            best = None
            for a in c:
                da = dict(nx.single_source_shortest_path_length(OG, net.labels[a]))
                for b in pinned_agents:
                    d = da.get(net.labels[b], math.inf)
                    key = (d, net.labels[a], net.labels[b])
                    if best is None or key < best[0]:
                        best = (key, a, b)
            (d, _, _), a, b = best
            why = (
                f"{d} hop(s) apart in the original network"
                if math.isfinite(d)
                else "not joined in the original network; lowest labels"
            )
        else:
            a, b = c[0], min(pinned_agents, key=lambda k: net.labels[k])
            why = "lowest labels; no removal history"
        edges.append((min(a, b), max(a, b), 1.0))
        actions.append(
            f"added edge ({net.labels[a]}, {net.labels[b]}) with weight 1 joining "
            f"unpinned component {fmt_set(net.labels[k] for k in c)} to a pinned one "
            f"({why})"
        )
    return edges, p, actions


def _hop(G, a: int, b: int) -> float:
    import networkx as nx

    try:
        return float(nx.shortest_path_length(G, a, b))
    except (nx.NetworkXNoPath, nx.NodeNotFound):
        return math.inf
