"""Networks from problem files: :func:`network_from_dict`.

It reads a problem file's ``[network]`` table (``agents``, ``edges`` or a ``shape``,
``pinning``, ``labels``, ``name``, ``directed``) into a :class:`nisynth.Network`; every error
is a ProblemError with ``section="network"`` naming the offending key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from numbers import Integral, Real
from typing import Any

import numpy as np

from ..errors import NetworkError, ProblemError
from .edges import agent_labels, as_int, pinning_vector
from .graph import Network

__all__ = ["network_from_dict"]

_NETWORK_KEYS = ("agents", "edges", "pinning", "name", "labels", "shape", "weight", "directed")
_SHAPES = ("ring", "path", "complete", "star")


def network_from_dict(d: Mapping[str, Any], *, file: str | None = None) -> Network:
    """Build a :class:`~nisynth.Network` from a problem file's ``[network]`` table.

    Keys: ``agents`` (int, required), ``edges`` (list of ``[i, j]`` or ``[i, j, w]``) or
    ``shape`` (``"ring"``, ``"path"``, ``"complete"``, ``"star"``, with optional ``weight``),
    ``pinning`` (table ``{"0" = 1.0}`` or list of ``[agent, gain]``), optional ``name``,
    ``labels`` (list of ints), ``directed`` (bool, counterexamples only). Each edge is listed
    once (``[i, j]`` and ``[j, i]`` are the same undirected edge; a repeat is refused).

    Parameters
    ----------
    d : mapping
        The ``[network]`` table (keys above).
    file : str, optional
        Name of the problem file, for the error messages.

    Returns
    -------
    Network

    Raises
    ------
    ProblemError
        With ``section="network"`` and the offending ``key``, for unknown keys and bad values.
    """

    def err(msg: str, key: str | None) -> ProblemError:
        return ProblemError(msg, file=file, section="network", key=key)

    if not isinstance(d, Mapping):
        raise err(f"[network] must be a table, got {type(d).__name__}", None)
    for k in d:
        if k not in _NETWORK_KEYS:
            raise err(f"unknown key {k!r}; accepted keys: {', '.join(_NETWORK_KEYS)}", str(k))
    if "agents" not in d:
        raise err("missing required key 'agents' (number of agents)", "agents")
    M = d["agents"]
    if isinstance(M, bool) or not isinstance(M, Integral) or M < 1:
        raise err(f"agents must be an integer >= 1, got {M!r}", "agents")
    name = d.get("name", "")
    if not isinstance(name, str):
        raise err(f"name must be a string, got {name!r}", "name")
    if "pinning" not in d:
        raise err("missing required key 'pinning' (table {\"0\" = 1.0} or list of [agent, gain])", "pinning")
    raw = d["pinning"]
    pin: dict[int, Any] = {}
    if isinstance(raw, Mapping):
        for a, g in raw.items():
            try:
                ai = int(a) if isinstance(a, str) and a.strip().lstrip("-").isdigit() else as_int(a, "x")
            except NetworkError:
                raise err(f"pinning key {a!r} is not an agent index", "pinning") from None
            pin[ai] = g
    elif isinstance(raw, (list, tuple)):
        for k, item in enumerate(raw):
            if not isinstance(item, (list, tuple)) or len(item) != 2:
                raise err(f"pinning[{k}] = {item!r} must be [agent, gain]", "pinning")
            pin[item[0]] = item[1]
    else:
        raise err(f"pinning must be a table or a list of [agent, gain], got {raw!r}", "pinning")
    labels = d.get("labels")
    if labels is not None and not isinstance(labels, (list, tuple)):
        raise err(f"labels must be a list of integers, got {labels!r}", "labels")
    directed = d.get("directed", False)
    if not isinstance(directed, bool):
        raise err(f"directed must be true or false, got {directed!r}", "directed")
    if "shape" in d and "edges" in d:
        raise err("give either 'edges' or 'shape', not both", "shape")
    try:
        pinning_vector(M, pin)
    except NetworkError as exc:
        raise err(str(exc), "pinning") from exc
    try:
        if "shape" in d:
            shape = d["shape"]
            if shape not in _SHAPES:
                raise err(f"shape must be one of {', '.join(_SHAPES)}, got {shape!r}", "shape")
            weight = d.get("weight", 1.0)
            if isinstance(weight, bool) or not isinstance(weight, Real):
                raise err(f"weight must be a number, got {weight!r}", "weight")
            if not math.isfinite(weight) or weight < 0:
                raise err(
                    f"weight must be a finite number >= 0, got {weight!r}; Assumption 1 needs "
                    "a_ij = a_ji >= 0",
                    "weight",
                )
            net = getattr(Network, shape)(M, pin, weight=float(weight), name=name)
            if labels is not None:
                net = Network.from_edges(M, net.edges, pin, labels=labels, name=net.name)
            return net
        if "weight" in d:
            raise err("'weight' applies to 'shape' only; give weights as [i, j, w] in edges", "weight")
        edges = d.get("edges", [])
        if not isinstance(edges, (list, tuple)):
            raise err(f"edges must be a list of [i, j] or [i, j, w], got {edges!r}", "edges")
        first: dict[tuple[int, int], int] = {}
        for k, e in enumerate(edges):
            if not isinstance(e, (list, tuple)) or len(e) not in (2, 3):
                raise err(f"edges[{k}] = {e!r} must be [i, j] or [i, j, w]", "edges")
            if all(isinstance(x, Integral) and not isinstance(x, bool) for x in e[:2]):
                pair = (int(e[0]), int(e[1])) if directed else (min(e[0], e[1]), max(e[0], e[1]))
                if pair in first:
                    same = "" if directed else " (edges are undirected: [i, j] and [j, i] are the same edge)"
                    raise err(
                        f"edges[{first[pair]}] = {list(edges[first[pair]])!r} and edges[{k}] = "
                        f"{list(e)!r} both give the edge {pair}{same}; list each edge once",
                        "edges",
                    )
                first[pair] = k
    except ProblemError:
        raise
    except NetworkError as exc:
        raise err(str(exc), "shape") from exc
    if directed:
        A = np.zeros((M, M))
        try:
            for e in edges:
                A[as_int(e[0], "edge agent"), as_int(e[1], "edge agent")] = e[2] if len(e) == 3 else 1.0
            return Network.from_adjacency(A, pin, labels=labels, name=name, directed_ok=True)
        except (NetworkError, IndexError) as exc:
            raise err(str(exc), "edges") from exc
    try:
        agent_labels(M, labels)
    except NetworkError as exc:
        raise err(str(exc), "labels") from exc
    try:
        return Network.from_edges(M, [tuple(e) for e in edges], pin, labels=labels, name=name)
    except NetworkError as exc:
        raise err(str(exc), "edges") from exc
