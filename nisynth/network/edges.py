"""Reading a network's input into sorted edge arrays, and the CSR matrices assembled from them.

A :class:`nisynth.Network` holds its edges as three arrays ``(i, j, w)`` with ``i < j``, sorted
by ``(i, j)``, without repeats or zero weights (:func:`canonical_edges`). It is built in time
and memory linear in the edges whatever the input: numeric edge lists and arrays
(:func:`edges_fast`), SciPy sparse adjacency matrices (:func:`upper_from_csr`: symmetry is
tested by comparing the canonical CSR of ``A`` with that of ``A^T``) and networkx graphs
(:func:`networkx_upper`, read from the adjacency dicts by C-level iteration) are read by
vectorized code and checked. Anything else, or input that breaks a rule, goes through the
edge-by-edge readers (:func:`read_edges`, :func:`read_adjacency`, :func:`read_networkx`), whose
error messages name the offending edge or agent. Pinning gains (:func:`pinning_vector`),
labels (:func:`agent_labels`) and the number of agents (:func:`agent_count`) are checked here
too.

:func:`sym_csr` assembles ``A``, ``L`` and ``L_M`` from the edge arrays in canonical CSR form,
in one linear-time pass without a sort; :func:`readonly_csr` makes any other matrix canonical
and read-only.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from itertools import chain
from numbers import Integral, Real
from operator import itemgetter, methodcaller
from typing import Any

import numpy as np
import scipy.sparse as sps

from ..errors import NetworkError

__all__ = [
    "read_edges",
    "read_adjacency",
    "read_networkx",
    "canonical_edges",
    "sym_csr",
    "readonly_csr",
    "pinning_vector",
    "agent_labels",
    "agent_count",
    "edges_fast",
    "upper_from_csr",
    "networkx_upper",
    "num_types",
    "as_int",
    "as_weight",
    "fmt_set",
]


def fmt_set(items: Iterable[int]) -> str:
    """Agents (indices or labels) as a sorted set ``{0, 2, 5}``, for messages."""
    return "{" + ", ".join(str(int(i)) for i in sorted(items)) + "}"


def as_int(x: Any, what: str) -> int:
    """``x`` as an agent index (an integer, or a float with an integer value); NetworkError naming
    ``what`` otherwise."""
    if isinstance(x, bool) or not isinstance(x, (Integral, np.integer)):
        if isinstance(x, (Real, np.floating)) and float(x).is_integer():
            return int(x)
        raise NetworkError(f"{what} must be an integer agent index, got {x!r}")
    return int(x)


def as_weight(x: Any, what: str) -> float:
    """``x`` as a finite real weight or gain (booleans refused); NetworkError naming ``what``
    otherwise."""
    if isinstance(x, bool) or not isinstance(x, (Real, np.floating, np.integer)):
        raise NetworkError(f"{what} must be a real number, got {x!r}")
    f = float(x)
    if not math.isfinite(f):
        raise NetworkError(f"{what} is non-finite ({f!r}); weights and gains must be finite")
    return f


def edges_fast(M: int, edges: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Vectorized reading of a numeric ``(k, 2)`` / ``(k, 3)`` edge array (or list of equal-length
    numeric tuples): ``(i, j, w)`` with ``i < j``, sorted by ``(i, j)``, duplicates merged.
    ``None`` when the input is not such an array or breaks a rule; the caller then reads it edge
    by edge, which names the offending edge in its error message."""
    if isinstance(edges, np.ndarray):
        arr = edges
    elif isinstance(edges, (list, tuple)):
        if not edges:
            return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
        try:
            arr = np.asarray(edges)
        except (ValueError, TypeError):
            return None
        if arr.ndim == 2 and arr.shape[1] == 3 and bool in set(map(type, map(itemgetter(2), edges))):
            return None  # a boolean is not a weight
    else:
        return None
    if arr.ndim == 1 and arr.size == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
    if arr.ndim != 2 or arr.shape[1] not in (2, 3) or arr.dtype.kind not in "iuf":
        return None
    ab = arr[:, :2]
    if arr.dtype.kind == "f":
        if not np.all(np.isfinite(ab)) or not np.all(ab == np.round(ab)):
            return None
    a = ab[:, 0].astype(np.int64)
    b = ab[:, 1].astype(np.int64)
    if a.size:
        if np.all(a < b):
            lo, hi = a, b
        elif np.any(a == b):
            return None  # a self-loop
        else:
            lo, hi = np.minimum(a, b), np.maximum(a, b)
        if lo.min() < 0 or hi.max() >= M:
            return None
    else:
        lo, hi = a, b
    w = arr[:, 2].astype(float) if arr.shape[1] == 3 else np.ones(len(a))
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        return None
    key = lo * M + hi
    if key.size > 1 and not np.all(key[1:] > key[:-1]):  # not already sorted without repeats
        order = np.argsort(key)
        key, lo, hi, w = key[order], lo[order], hi[order], w[order]
        first = np.ones(len(key), dtype=bool)
        first[1:] = key[1:] != key[:-1]
        if not np.all(first):
            grp = np.cumsum(first) - 1
            if np.any(w != w[first][grp]):
                return None  # the same edge with different weights: let the loop name it
            lo, hi, w = lo[first], hi[first], w[first]
    return lo, hi, w


def num_types(types: Iterable[type], *, ints_only: bool) -> bool:
    """Whether every type is a (numpy) integer or, unless ``ints_only``, real float type; booleans
    are not numbers here."""
    ok = (Integral, np.integer) if ints_only else (Integral, np.integer, float, np.floating)
    return all(issubclass(t, ok) and not issubclass(t, (bool, np.bool_)) for t in types)


def upper_from_csr(S: sps.csr_matrix) -> tuple[int, np.ndarray, np.ndarray, np.ndarray] | None:
    """``(M, i, j, w)``, the strictly upper entries (sorted by ``(i, j)``, zeros dropped) of a square,
    finite, non-negative, exactly symmetric CSR matrix with a zero diagonal; ``None`` when ``S``
    is anything else (the caller then produces the precise error message). Linear in nnz: the
    symmetry test compares the canonical CSR of ``S`` with that of its transpose."""
    if S.shape[0] != S.shape[1] or S.shape[0] < 1 or S.dtype.kind not in "iuf":
        return None
    M = S.shape[0]
    if not S.has_canonical_format:
        S = S.copy()
        S.sum_duplicates()
    data = np.asarray(S.data, dtype=float)
    if not np.all(np.isfinite(data)) or (data.size and data.min() < 0):
        return None
    indptr, cols = S.indptr, S.indices
    rows = np.repeat(np.arange(M, dtype=cols.dtype), np.diff(indptr))
    if np.any((rows == cols) & (data != 0)):
        return None  # a self-loop
    T = S.T.tocsr()  # canonical (counting sort)
    if not (
        np.array_equal(T.indptr, indptr)
        and np.array_equal(T.indices, cols)
        and np.array_equal(np.asarray(T.data, dtype=float), data)
    ):
        return None
    up = (cols > rows) & (data != 0)
    return M, rows[up].astype(np.int64), cols[up].astype(np.int64), data[up]


def networkx_upper(
    G: Any, nodes: list, idx: dict, weight: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Edges ``(i, j, w)`` (node indices in ``nodes`` order, ``i < j``, sorted) of an undirected
    networkx ``Graph``, read from its adjacency dicts by C-level iteration (``map``, ``chain``,
    ``itemgetter``: no Python code per edge; each edge's data dict, shared by both directions, is
    read once). ``None`` for anything unusual (non-dict adjacency, a weight that is not a real
    number, a negative or non-finite weight, a self-loop, an asymmetric adjacency), which the
    caller then reads through ``networkx.to_scipy_sparse_array`` and its checks."""
    adj = getattr(G, "_adj", None)
    if type(adj) is not dict or len(adj) != len(nodes):
        return None
    n = len(nodes)
    try:
        nbrs = list(map(adj.__getitem__, nodes))
        if set(map(type, nbrs)) != {dict}:
            return None
        deg = np.fromiter(map(len, nbrs), np.int64, count=n)
        nnz = int(deg.sum())
        keys = chain.from_iterable(nbrs)
        if nodes == list(range(n)):
            cols = np.fromiter(keys, np.int64, count=nnz)
        else:
            cols = np.fromiter(map(idx.__getitem__, keys), np.int64, count=nnz)
        rows = np.repeat(np.arange(n, dtype=np.int64), deg)
        up = cols > rows
        sel = np.flatnonzero(up)
        if cols.size and (cols.min() < 0 or cols.max() >= n or np.any(cols == rows)):
            return None  # a self-loop: the slow path names it
        if 2 * sel.size != nnz:
            return None  # not symmetric
        if weight is None or not any(map(len, chain.from_iterable(map(dict.values, nbrs)))):
            w = np.ones(sel.size)  # no edge has any attribute (an unweighted graph)
        elif sel.size:
            data = list(chain.from_iterable(map(dict.values, nbrs)))
            half = itemgetter(*sel.tolist())(data) if sel.size > 1 else (data[int(sel[0])],)
            try:
                vals = list(map(itemgetter(weight), half))
            except KeyError:  # some edge without the attribute: it weighs 1
                vals = list(map(methodcaller("get", weight, 1), half))
            if not all(
                issubclass(t, (Integral, np.integer, float, np.floating)) for t in set(map(type, vals))
            ):
                return None  # strings, None, complex...: the slow path raises as it always did
            w = np.array(vals, dtype=float)
        else:
            w = np.zeros(0)
    except (KeyError, TypeError, ValueError, OverflowError):
        return None
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        return None
    i, j = rows[sel], cols[sel]
    keep = w != 0
    if not np.all(keep):
        i, j, w = i[keep], j[keep], w[keep]
    key = i * n + j
    if key.size > 1 and not np.all(key[1:] > key[:-1]):
        order = np.argsort(key)
        i, j, w = i[order], j[order], w[order]
    return i, j, w


def agent_count(M: Any) -> int:
    """The number of agents ``M`` as an int; NetworkError unless it is an integer ``>= 1``."""
    if isinstance(M, bool) or not isinstance(M, (Integral, np.integer)) or int(M) < 1:
        raise NetworkError(f"number of agents M must be an integer >= 1, got {M!r}")
    return int(M)


def _pinning_fast(M: int, pinning: Any) -> np.ndarray | None:
    """Vectorized :func:`pinning_vector` for the plain cases (a dict of integer agents to real
    gains, a length-M numeric sequence); ``None`` when a rule is broken (the loop names it)."""
    if isinstance(pinning, Mapping):
        keys, vals = list(pinning.keys()), list(pinning.values())
        if not keys:
            return np.zeros(M)
        if not (
            num_types(set(map(type, keys)), ints_only=True)
            and num_types(set(map(type, vals)), ints_only=False)
        ):
            return None
        try:
            k = np.array(keys, dtype=np.int64)
        except OverflowError:
            return None
        g = np.array(vals, dtype=float)
        if k.min() < 0 or k.max() >= M:
            return None
        p = np.zeros(M)
        p[k] = g
    elif isinstance(pinning, np.ndarray):
        if pinning.dtype.kind not in "iuf" or pinning.size != M:
            return None
        p = pinning.astype(float).ravel()
    elif isinstance(pinning, (list, tuple)) and len(pinning) == M:
        if not num_types(set(map(type, pinning)), ints_only=False):
            return None
        p = np.array(pinning, dtype=float)
    else:
        return None
    if not np.all(np.isfinite(p)) or np.any(p < 0):
        return None
    return p


def pinning_vector(M: int, pinning: Any) -> np.ndarray:
    """The pinning gains ``p`` (length ``M``) of a dict ``{agent: gain}`` or a sequence of M gains;
    NetworkError naming the agent for an index out of range or a negative or non-finite gain, and
    for a missing ``pinning`` (Assumption 1 needs a pinned agent)."""
    fast = None if pinning is None else _pinning_fast(M, pinning)
    if fast is not None:
        return fast
    p = np.zeros(M)
    if pinning is None:
        raise NetworkError(
            "pinning is required: a dict {agent: gain} or a sequence of M gains "
            "(Assumption 1 needs at least one agent pinned to the leader)"
        )
    if isinstance(pinning, Mapping):
        items = list(pinning.items())
    else:
        seq = (
            list(np.asarray(pinning, dtype=object).ravel())
            if not isinstance(pinning, list)
            else list(pinning)
        )
        if len(seq) != M:
            raise NetworkError(
                f"pinning sequence has {len(seq)} gains but the network has "
                f"M = {M} agents; give M gains or a dict {{agent: gain}}"
            )
        items = list(enumerate(seq))
    for a, g in items:
        i = as_int(a, "pinning agent")
        if not 0 <= i < M:
            raise NetworkError(f"pinning names agent {i}, but the network has M = {M} agents (0..{M - 1})")
        gv = as_weight(g, f"pinning gain of agent {i}")
        if gv < 0:
            raise NetworkError(
                f"pinning gain of agent {i} is {gv!r}; pinning gains must be >= 0 (P = diag(p_i) >= 0)"
            )
        p[i] = gv
    return p


def agent_labels(M: int, labels: Any) -> tuple[int, ...]:
    """The agents' labels: ``0..M-1`` for ``None``, else ``M`` distinct integers (NetworkError
    naming the repeated ones)."""
    if labels is None:
        return tuple(range(M))
    if isinstance(labels, (list, tuple)) and num_types(set(map(type, labels)), ints_only=True):
        lab = tuple(map(int, labels))
    else:
        lab = tuple(as_int(x, "label") for x in labels)
    if len(lab) != M:
        raise NetworkError(f"labels has {len(lab)} entries but the network has M = {M} agents")
    if len(set(lab)) != M:
        seen: set[int] = set()
        dup = sorted({x for x in lab if x in seen or seen.add(x)})
        raise NetworkError(f"labels must be distinct; repeated: {dup}")
    return lab


def read_edges(M: int, edges: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The edges ``(i, j, w)`` of an edge list (``i < j``, sorted by ``(i, j)``, no repeats, zero
    weights kept), for :meth:`nisynth.Network.from_edges`: a numeric array (or list of equal-length
    numeric tuples) by :func:`edges_fast`, anything else edge by edge, the error message naming the
    offending edge or agent."""
    fast = edges_fast(M, edges)
    if fast is not None:
        return fast
    seen: dict[tuple[int, int], float] = {}
    for e in edges:
        try:
            e = tuple(e)
        except TypeError:
            raise NetworkError(f"edge {e!r} must be a pair (i, j) or a triple (i, j, w)") from None
        if len(e) not in (2, 3):
            raise NetworkError(f"edge {e!r} must be a pair (i, j) or a triple (i, j, w)")
        a = as_int(e[0], f"edge {e!r}: first agent")
        b = as_int(e[1], f"edge {e!r}: second agent")
        for x in (a, b):
            if not 0 <= x < M:
                raise NetworkError(
                    f"edge ({a}, {b}) names agent {x}, but the network has M = {M} agents (0..{M - 1})"
                )
        if a == b:
            raise NetworkError(
                f"edge ({a}, {b}) is a self-loop; a communication graph has no "
                "self-loops (L = D - A ignores them) — remove it"
            )
        w = as_weight(e[2], f"weight of edge ({a}, {b})") if len(e) == 3 else 1.0
        if w < 0:
            raise NetworkError(
                f"edge ({a}, {b}) has negative weight {w!r}; Assumption 1 needs "
                "a_ij = a_ji >= 0 (a negative weight can make L_M indefinite)"
            )
        key = (min(a, b), max(a, b))
        if key in seen and seen[key] != w:
            raise NetworkError(
                f"edge {key} is given twice with different weights {seen[key]!r} "
                f"and {w!r} (edges are undirected: ({key[1]}, {key[0]}) is the "
                "same edge)"
            )
        seen[key] = w
    ij = np.array(list(seen.keys()), dtype=np.int64).reshape(-1, 2)
    w = np.array(list(seen.values()), dtype=float)
    return ij[:, 0], ij[:, 1], w


def read_adjacency(A: Any) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, str]:
    """``(M, i, j, w, asymmetry)`` of a weighted adjacency matrix (dense array-like or scipy.sparse),
    for :meth:`nisynth.Network.from_adjacency`.

    ``A`` must be square, real, finite, non-negative, with a zero diagonal (else NetworkError,
    naming the entry). A symmetric ``A`` gives its strictly upper entries and ``asymmetry = ""``
    (canonical CSR input by :func:`upper_from_csr`, in linear time); an asymmetric one gives
    every arc ``a_ij > 0`` and, in ``asymmetry``, the message naming its largest asymmetric pair.
    """
    if sps.issparse(A) and A.ndim == 2 and np.isrealobj(A.data if hasattr(A, "data") else 0):
        try:
            fast = upper_from_csr(sps.csr_matrix(A))
        except (TypeError, ValueError):
            fast = None
        if fast is not None:
            return (*fast, "")
    if sps.issparse(A):
        As = sps.coo_matrix(A)
        if not np.isrealobj(As.data):
            raise NetworkError("adjacency matrix must be real")
        As = sps.coo_matrix(As, dtype=float)
        As.sum_duplicates()
    else:
        try:
            Ad = np.array(A, dtype=float)
        except (TypeError, ValueError) as exc:
            raise NetworkError(f"adjacency matrix is not a real numeric matrix: {exc}") from exc
        if Ad.ndim != 2:
            raise NetworkError(f"adjacency matrix must be 2-D, got shape {Ad.shape}")
        As = sps.coo_matrix(Ad)
    if As.shape[0] != As.shape[1]:
        raise NetworkError(f"adjacency matrix must be square, got shape {As.shape}")
    M = agent_count(As.shape[0])
    r, c, v = As.row.astype(np.int64), As.col.astype(np.int64), As.data.astype(float)
    nz = v != 0
    r, c, v = r[nz], c[nz], v[nz]
    bad = ~np.isfinite(v)
    if bad.any():
        k = int(np.argmax(bad))
        raise NetworkError(f"adjacency has a non-finite entry a[{r[k]}, {c[k]}] = {float(v[k])!r}")
    neg = v < 0
    if neg.any():
        k = int(np.argmax(neg))
        raise NetworkError(
            f"edge ({r[k]}, {c[k]}) has negative weight a[{r[k]}, {c[k]}] = "
            f"{float(v[k])!r}; Assumption 1 needs a_ij = a_ji >= 0"
        )
    loop = r == c
    if loop.any():
        k = int(np.argmax(loop))
        raise NetworkError(
            f"adjacency has a self-loop at agent {r[k]} (a[{r[k]}, {r[k]}] = "
            f"{float(v[k])!r}); the diagonal of A must be zero"
        )
    Acsr = sps.csr_matrix((v, (r, c)), shape=(M, M))
    diff = (Acsr - Acsr.T).tocoo()
    diff.eliminate_zeros()
    if diff.nnz:
        k = int(np.argmax(np.abs(diff.data)))
        a, b = int(diff.row[k]), int(diff.col[k])
        return (
            M,
            r,
            c,
            v,
            f"adjacency is not symmetric (a directed graph): a[{a}, {b}] = {float(Acsr[a, b])!r} but "
            f"a[{b}, {a}] = {float(Acsr[b, a])!r}; Assumption 1 needs an undirected graph "
            "(pass directed_ok=True to build it anyway as a counterexample)",
        )
    up = r < c
    return M, r[up], c[up], v[up], ""


def read_networkx(G: Any, pinning: Any, weight: Any) -> tuple[Any, Any, list | None]:
    """``(edges, pin, labels)`` of a networkx graph, for :meth:`nisynth.Network.from_networkx`.

    Nodes are taken in ``G.nodes`` order; ``labels`` is the node list if the nodes are integers
    other than ``0..M-1`` (else ``None``) and ``pin`` the pinning by node index (a dict keyed by
    node is re-keyed; NetworkError for a key that is not a node). ``edges`` is ``(M, i, j, w)``
    read from the adjacency dicts of an undirected graph by :func:`networkx_upper`, else (a
    directed graph, or anything unusual) the SciPy COO adjacency matrix, which
    :meth:`nisynth.Network.from_adjacency` checks. Multigraphs are refused (NetworkError).
    """
    import networkx as nx

    if G.is_multigraph():
        raise NetworkError(
            "multigraphs are not supported: combine parallel edges into one weighted edge first"
        )
    nodes = list(G.nodes)
    idx = dict(zip(nodes, range(len(nodes))))
    if nodes == list(range(len(nodes))) and num_types(set(map(type, nodes)), ints_only=True):
        labels = None  # the labels are the indices
    else:
        labels = nodes if num_types(set(map(type, nodes)), ints_only=True) else None
    if isinstance(pinning, Mapping):
        for u in pinning:
            if u not in idx:
                raise NetworkError(f"pinning names node {u!r}, which is not in the graph")
        pin = {idx[u]: g for u, g in pinning.items()}
    else:
        pin = pinning
    if not G.is_directed() and nodes:
        fast = networkx_upper(G, nodes, idx, weight)
        if fast is not None:
            return (len(nodes), *fast), pin, labels
    return nx.to_scipy_sparse_array(G, nodelist=nodes, weight=weight, format="coo"), pin, labels


def readonly_csr(m: sps.spmatrix) -> sps.csr_matrix:
    """A read-only canonical CSR copy of ``m`` (duplicates summed, explicit zeros dropped, indices
    sorted)."""
    m = sps.csr_matrix(m, dtype=float, copy=True)
    m.sum_duplicates()
    m.eliminate_zeros()
    m.sort_indices()
    for arr in (m.data, m.indices, m.indptr):
        arr.setflags(write=False)
    return m


def sym_csr(
    M: int, i: np.ndarray, j: np.ndarray, w: np.ndarray, diag: np.ndarray | None, sign: float
) -> sps.csr_matrix:
    """Canonical read-only CSR of ``diag(diag) + sign * (U + U^T)`` where ``U`` holds the weights
    ``w`` at ``(i, j)`` (``i < j``, sorted by ``(i, j)``, no repeats), in one linear-time pass:
    the COO to CSR conversion is a stable counting sort by row, so feeding it the left parts
    ``(j, i)`` (in edge order, hence by increasing column within a row), then the diagonal, then
    the right parts ``(i, j)`` gives sorted rows without a sort. Zero diagonal entries are left
    out."""
    it = np.int32 if 2 * len(i) + M < np.iinfo(np.int32).max else np.int64
    ii, jj = i.astype(it), j.astype(it)
    sw = w * sign if sign != 1.0 else w
    if diag is not None:
        dk = np.flatnonzero(diag).astype(it)
        rows = np.concatenate([jj, dk, ii])
        cols = np.concatenate([ii, dk, jj])
        data = np.concatenate([sw, diag[dk], sw])
    else:
        rows, cols, data = np.concatenate([jj, ii]), np.concatenate([ii, jj]), np.concatenate([sw, sw])
    m = sps.coo_matrix((data, (rows, cols)), shape=(M, M)).tocsr()
    m.has_canonical_format = True
    for arr in (m.data, m.indices, m.indptr):
        arr.setflags(write=False)
    return m


def canonical_edges(
    M: int, i: np.ndarray, j: np.ndarray, w: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The edge arrays ``(i, j, w)`` of a network: zero weights dropped, indices as int64, sorted
    by ``(i, j)`` (a stable sort, skipped when already in order)."""
    keep = w != 0
    if not np.all(keep):
        i, j, w = i[keep], j[keep], w[keep]
    i, j = np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64)
    key = i * M + j
    if key.size > 1 and not np.all(key[1:] > key[:-1]):  # not yet in (i, j) order
        order = np.argsort(key, kind="stable")
        i, j, w = i[order], j[order], w[order]
    return i, j, w
