"""k* at scale: every input kind gives the same network, and the lambda_max bracket is certified.

Small graphs (M ~ 200 - 2000) of the families of ``benchmarks/kstar_scaling.py`` (random
geometric, ring lattice + random chords, 2-D grid, Barabasi-Albert, Watts-Strogatz, stochastic
block model), weighted and unweighted, few or many pinned agents: the four input kinds of a
network (a list of edge tuples, a NumPy edge array, a SciPy sparse adjacency matrix, a networkx
graph) must give the identical ``L_M`` and the identical ``k*``; the certified ``lambda_max``
bracket must contain the dense ``numpy.linalg.eigvalsh`` value; bad input keeps its typed errors.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from nisynth.analysis.kstar import kstar
from nisynth.errors import NetworkError
from nisynth.network import Network, lanczos_lambda_max

SEED_C = ([1, 1, 1], [2, 7, 17, 17, 5])
GM = 27.28810387  # gain margin of C(s)/s for SEED_C (docs/theory.md §7.2, §7.8)


# ------------------------------------------------------------------ small graph families
def _connect(M: int, e: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    from scipy.sparse.csgraph import connected_components

    A = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(M, M))
    n, lab = connected_components(A, directed=False)
    if n > 1:
        big = int(np.argmax(np.bincount(lab)))
        reps = np.unique(lab, return_index=True)[1][np.arange(n) != big]
        e = np.vstack([e, np.stack([reps, rng.choice(np.flatnonzero(lab == big), len(reps))], 1)])
    return np.unique(np.sort(e, axis=1), axis=0)


def geometric(M, rng):
    from scipy.spatial import cKDTree

    pts = rng.random((M, 2))
    pairs = cKDTree(pts).query_pairs(np.sqrt(8.0 / (np.pi * M)), output_type="ndarray")
    order = np.argsort(pts[:, 0])
    e = np.vstack([pairs.reshape(-1, 2), np.stack([order[:-1], order[1:]], 1)])
    return np.unique(np.sort(e, axis=1), axis=0)


def ring_chords(M, rng):
    i = np.arange(M)
    e = np.vstack(
        [np.stack([i, (i + 1) % M], 1), np.stack([i, (i + 2) % M], 1), rng.integers(0, M, (M // 10, 2))]
    )
    e = e[e[:, 0] != e[:, 1]]
    return np.unique(np.sort(e, axis=1), axis=0)


def grid(M, rng):
    a = int(math.isqrt(M))
    idx = np.arange(M)
    right = idx[(idx % a != a - 1) & (idx + 1 < M)]
    down = idx[idx + a < M]
    return np.vstack([np.stack([right, right + 1], 1), np.stack([down, down + a], 1)])


def barabasi_albert(M, rng):
    G = nx.barabasi_albert_graph(M, 3, seed=int(rng.integers(1 << 30)))
    return np.unique(np.sort(np.array(G.edges()), axis=1), axis=0)


def watts_strogatz(M, rng):
    G = nx.watts_strogatz_graph(M, 6, 0.1, seed=int(rng.integers(1 << 30)))
    return _connect(M, np.unique(np.sort(np.array(G.edges()), axis=1), axis=0), rng)


def block_model(M, rng):
    sizes = [M // 4] * 3 + [M - 3 * (M // 4)]
    P = [[8.0 / (M // 4) if a == b else 1.0 / M for b in range(4)] for a in range(4)]
    G = nx.stochastic_block_model(sizes, P, seed=int(rng.integers(1 << 30)))
    return _connect(M, np.unique(np.sort(np.array(G.edges()).reshape(-1, 2), axis=1), axis=0), rng)


FAMILIES = {
    "geom": geometric,
    "ring": ring_chords,
    "grid": grid,
    "ba": barabasi_albert,
    "ws": watts_strogatz,
    "sbm": block_model,
}


def make_case(family: str, M: int, weighted: bool, many: bool, seed: int = 0):
    rng = np.random.default_rng(seed + 101 * list(FAMILIES).index(family))
    e = FAMILIES[family](M, rng)
    w = rng.uniform(0.5, 2.0, len(e)) if weighted else None
    pins = rng.choice(M, M // 10 if many else 2, replace=False)
    pin = {int(k): float(g) for k, g in zip(pins, rng.uniform(0.5, 2.0, len(pins)))}
    return e, w, pin


def four_inputs(M, e, w, pin) -> dict[str, Network]:
    """The same network from each input kind (edges in a shuffled, partly reversed order)."""
    rng = np.random.default_rng(7)
    order = rng.permutation(len(e))
    ee = e[order].copy()
    flip = rng.random(len(e)) < 0.5
    ee[flip] = ee[flip][:, ::-1]
    ww = None if w is None else w[order]
    rows = (
        [tuple(map(int, r)) for r in ee]
        if ww is None
        else [(int(a), int(b), float(x)) for (a, b), x in zip(ee, ww)]
    )
    arr = ee if ww is None else np.column_stack([ee, ww])
    wv = np.ones(len(ee)) if ww is None else ww
    A = sp.coo_matrix((wv, (ee[:, 0], ee[:, 1])), shape=(M, M))
    A = (A + A.T).tocsr()
    G = nx.Graph()
    G.add_nodes_from(range(M))
    if ww is None:
        G.add_edges_from(rows)
    else:
        G.add_weighted_edges_from(rows)
    return {
        "list": Network.from_edges(M, rows, pin),
        "array": Network.from_edges(M, arr, pin),
        "sparse": Network.from_adjacency(A, pin),
        "nx": Network.from_networkx(G, pin),
    }


def reference_LM(M, e, w, pin) -> np.ndarray:
    """``L_M`` written out densely, entry by entry (independent of nisynth)."""
    LM = np.zeros((M, M))
    for k, (a, b) in enumerate(e):
        x = 1.0 if w is None else w[k]
        LM[a, b] -= x
        LM[b, a] -= x
        LM[a, a] += x
        LM[b, b] += x
    for k, g in pin.items():
        LM[k, k] += g
    return LM


def same_sparse(A, B) -> bool:
    return (
        A.shape == B.shape
        and np.array_equal(A.indptr, B.indptr)
        and np.array_equal(A.indices, B.indices)
        and np.array_equal(A.data, B.data)
    )


def _mark(weighted: bool, many: bool) -> tuple:
    # the fast subset keeps the two diagonal combinations per family; all four run in the full suite
    return () if weighted == many else (pytest.mark.slow,)


CASES = [
    pytest.param(family, M, weighted, many, marks=_mark(weighted, many))
    for family, M in [("geom", 600), ("ring", 500), ("grid", 400), ("ba", 500), ("ws", 500), ("sbm", 600)]
    for weighted in (False, True)
    for many in (False, True)
]


# ------------------------------------------------------------------ the four input kinds
@pytest.mark.parametrize("family,M,weighted,many", CASES)
def test_four_input_kinds_give_the_same_network_and_kstar(family, M, weighted, many):
    e, w, pin = make_case(family, M, weighted, many)
    nets = four_inputs(M, e, w, pin)
    ref = nets["array"]
    assert ref.M == M and len(ref.edges) == len(e)
    np.testing.assert_allclose(ref.LM, reference_LM(M, e, w, pin), rtol=0, atol=1e-12)
    lam = np.linalg.eigvalsh(ref.LM)[-1]
    ks_ref = kstar(SEED_C, ref)
    for kind, net in nets.items():
        assert net == ref, kind
        assert same_sparse(net.LM_sparse, ref.LM_sparse), kind  # bit-identical L_M
        assert net.LM_sparse.has_canonical_format
        ks = kstar(SEED_C, net)
        # the same k* (the eigensolver's random start moves the last digit, not the bracket's truth)
        assert math.isclose(ks.value, ks_ref.value, rel_tol=1e-12), kind
        assert ks.details["lambda_method"] == ks_ref.details["lambda_method"], kind
        lo, hi = ks.bracket
        g_lo, g_hi = ks.details["gm_bracket"]
        assert lo <= g_hi / lam and g_lo / lam <= hi, kind  # contains GM / dense lambda_max
        assert hi / lo - 1 < 1e-9, kind
    assert math.isclose(ks_ref.value, GM / lam, rel_tol=1e-9)


@pytest.mark.parametrize(
    "family,weighted,many",
    [
        pytest.param(f, w, m, marks=_mark(w, m))
        for f in FAMILIES
        for w in (False, True)
        for m in (False, True)
    ],
)
def test_lanczos_bracket_contains_the_dense_lambda_max(family, weighted, many):
    e, w, pin = make_case(family, 1200, weighted, many, seed=3)
    net = Network.from_edges(1200, e if w is None else np.column_stack([e, w]), pin)
    top = np.linalg.eigvalsh(net.LM)[-1]
    for method in ("lanczos", "auto"):
        b = net.lambda_max(method=method, seed=11)
        assert b.lo <= top <= b.hi, (method, b)
        assert b.lo <= b.value <= b.hi
        assert b.hi <= net.gershgorin_max() + 1e-12
    lz = net.lambda_max(method="lanczos", seed=11)
    assert lz.method in ("rayleigh+lanczos-gap", "rayleigh+ldl"), lz.method
    if lz.method == "rayleigh+lanczos-gap":
        assert "probability >= 1 - 1e-10" in lz.detail and "deterministic" in lz.detail
        assert lz.hi / lz.lo - 1 < 1e-9


def test_lanczos_absorbs_a_missed_copy_of_a_repeated_top_eigenvalue():
    """Two identical stars on a ring: the top eigenvalue is (numerically) double. A block with one
    copy leaves the other in the complement; the guard must find it, and the retried block
    holds both."""
    M = 600
    e = [(i, (i + 1) % M, 1.0) for i in range(M)]
    for hub in (50, 350):
        e += [(hub, hub + d, 2.0) for d in range(2, 25)]
    net = Network.from_edges(M, e, {0: 1.0, 300: 1.0})
    ev = np.linalg.eigvalsh(net.LM)
    assert ev[-1] - ev[-2] < 1e-9 * ev[-1]
    for seed in range(4):
        eb, info = lanczos_lambda_max(net.LM_sparse, seed=seed)
        assert eb is not None and eb.lo <= ev[-1] <= eb.hi and eb.hi / eb.lo - 1 < 1e-9
        assert info["block"] >= 2  # the final block holds both copies


def test_unresolved_guard_gives_a_valid_loose_bound():
    # a pinned path: the top eigenvalues crowd below 4 (relative gaps ~ 1e-7), no gap can be
    # shown; above the LDL^T fallback size the bound is Gershgorin's 4 or the guard's
    # probabilistic block bound, whichever is smaller, and never below the truth
    M = 6000
    net = Network.path(M, {0: 1.0})
    eb, info = lanczos_lambda_max(net.LM_sparse, seed=2)
    assert eb is None and info["attempts"][0]["source"] == "lanczos"
    top = 2 - 2 * math.cos((2 * M - 1) * math.pi / (2 * M + 1))  # docs/theory.md §7.2
    assert info["rayleigh"] - info["rounding"] <= top <= info["hi_any"]
    b = net.lambda_max(seed=2)
    assert b.method in ("rayleigh+gershgorin", "rayleigh+lanczos-kw") and "unresolved" in b.detail
    assert b.lo <= top <= b.hi <= 4.0
    assert b.hi == min(4.0, info["hi_any"])


# ------------------------------------------------------------------ networkx node labels
def test_networkx_non_integer_labels():
    G = nx.grid_2d_graph(6, 7)  # tuple nodes
    for u, v in G.edges:
        G.edges[u, v]["weight"] = 1.0 + 0.1 * (u[0] + v[1])
    net = Network.from_networkx(G, {(0, 0): 1.0, (5, 6): 2.0})
    nodes = list(G.nodes)
    assert net.labels == tuple(range(len(nodes)))  # not integers: labels are the indices
    H = nx.relabel_nodes(G, {u: k for k, u in enumerate(nodes)})
    assert net == Network.from_networkx(H, {0: 1.0, len(nodes) - 1: 2.0})
    assert net.pinning[nodes.index((5, 6))] == 2.0
    # string nodes, missing weights count 1, an edge without the attribute among weighted ones
    S = nx.Graph()
    S.add_edge("a", "b", weight=2.5)
    S.add_edge("b", "c")
    S.add_edge("c", "a", weight=0.5)
    s = Network.from_networkx(S, {"a": 1.0})
    assert s.edges == ((0, 1, 2.5), (0, 2, 0.5), (1, 2, 1.0))
    # integer nodes in any order become the labels
    T = nx.Graph()
    T.add_edges_from([(10, 3), (3, 7), (7, 10)])
    t = Network.from_networkx(T, {3: 1.0})
    assert t.labels == (10, 3, 7) and t.pinned == (1,)
    with pytest.raises(NetworkError, match=r"pinning names node 'z', which is not in the graph"):
        Network.from_networkx(S, {"z": 1.0})


def test_networkx_bad_input_keeps_its_errors():
    G = nx.path_graph(4)
    G.add_edge(2, 2)
    with pytest.raises(NetworkError, match=r"self-loop at agent 2"):
        Network.from_networkx(G, {0: 1.0})
    G = nx.path_graph(4)
    G.edges[1, 2]["weight"] = -1.0
    with pytest.raises(NetworkError, match=r"negative weight"):
        Network.from_networkx(G, {0: 1.0})
    G.edges[1, 2]["weight"] = math.nan
    with pytest.raises(NetworkError, match=r"non-finite entry"):
        Network.from_networkx(G, {0: 1.0})
    G.edges[1, 2]["weight"] = "heavy"
    with pytest.raises(ValueError):
        Network.from_networkx(G, {0: 1.0})
    with pytest.raises(NetworkError, match="multigraphs are not supported"):
        Network.from_networkx(nx.MultiGraph([(0, 1), (0, 1)]), {0: 1.0})
    D = nx.DiGraph([(0, 1), (1, 2)])
    with pytest.raises(NetworkError, match="not symmetric"):
        Network.from_networkx(D, {0: 1.0})
    assert Network.from_networkx(D, {0: 1.0}, directed_ok=True).directed


# ------------------------------------------------------------------ typed errors on every path
def test_sparse_adjacency_errors_and_formats():
    A = sp.csr_matrix(np.array([[0, 1.0, 0], [1.0, 0, 2.0], [0, 2.0, 0]]))
    ref = Network.from_adjacency(A, {0: 1.0})
    for B in (A.tocoo(), A.tocsc(), sp.csr_array(A), sp.lil_matrix(A), A.toarray()):
        assert Network.from_adjacency(B, {0: 1.0}) == ref
    dup = sp.coo_matrix(([0.5, 0.5, 1.0, 2.0, 2.0], ([0, 0, 1, 1, 2], [1, 1, 0, 2, 1])), shape=(3, 3))
    assert Network.from_adjacency(dup, {0: 1.0}) == ref  # duplicates are summed
    with pytest.raises(NetworkError, match=r"adjacency is not symmetric \(a directed graph\)"):
        Network.from_adjacency(sp.csr_matrix(np.array([[0, 1.0, 0], [3.0, 0, 2], [0, 2, 0]])), {0: 1.0})
    with pytest.raises(NetworkError, match=r"edge \(1, 2\) has negative weight"):
        Network.from_adjacency(sp.csr_matrix(np.array([[0, 1.0, 0], [1, 0, -2], [0, -2, 0]])), {0: 1.0})
    with pytest.raises(NetworkError, match=r"self-loop at agent 1"):
        Network.from_adjacency(sp.csr_matrix(np.array([[0, 1.0, 0], [1, 4, 2], [0, 2, 0]])), {0: 1.0})
    with pytest.raises(NetworkError, match=r"non-finite entry"):
        Network.from_adjacency(sp.csr_matrix(np.array([[0, np.inf], [np.inf, 0]])), {0: 1.0})
    with pytest.raises(NetworkError, match="must be real"):
        Network.from_adjacency(sp.csr_matrix(np.array([[0, 1j], [1j, 0]])), {0: 1.0})
    with pytest.raises(NetworkError, match="must be square"):
        Network.from_adjacency(sp.csr_matrix(np.ones((2, 3))), {0: 1.0})


def test_edge_and_pinning_errors_still_name_the_culprit():
    with pytest.raises(NetworkError, match=r"edge \(0, 5\) names agent 5, but the network has M = 3"):
        Network.from_edges(3, [(0, 1), (0, 5)], {0: 1.0})
    with pytest.raises(NetworkError, match=r"edge \(1, 2\) has negative weight -1\.0"):
        Network.from_edges(3, [(0, 1, 1.0), (1, 2, -1.0)], {0: 1.0})
    with pytest.raises(NetworkError, match=r"edge \(1, 2\) is given twice with different weights"):
        Network.from_edges(3, [(1, 2, 1.0), (2, 1, 2.0)], {0: 1.0})
    with pytest.raises(NetworkError, match="must be a real number"):
        Network.from_edges(3, [(0, 1, "1.5")], {0: 1.0})
    with pytest.raises(NetworkError, match="must be a pair"):
        Network.from_edges(3, [(0, 1), (1, 2, 1.0, 4)], {0: 1.0})
    with pytest.raises(NetworkError, match=r"pinning gain of agent 1 is -2\.0"):
        Network.from_edges(3, [(0, 1), (1, 2)], {0: 1.0, 1: -2.0})
    with pytest.raises(NetworkError, match=r"pinning names agent 7, but the network has M = 3"):
        Network.from_edges(3, [(0, 1), (1, 2)], {7: 1.0})
    with pytest.raises(NetworkError, match=r"pinning sequence has 2 gains but the network has M = 3"):
        Network.from_edges(3, [(0, 1), (1, 2)], [1.0, 0.0])
    with pytest.raises(NetworkError, match="pinning gain of agent 2 is non-finite"):
        Network.from_edges(3, [(0, 1), (1, 2)], np.array([1.0, 0.0, np.nan]))
    with pytest.raises(NetworkError, match="must be a real number"):
        Network.from_edges(3, [(0, 1), (1, 2)], {0: True})
    with pytest.raises(NetworkError, match=r"labels must be distinct; repeated: \[4\]"):
        Network.from_edges(3, [(0, 1), (1, 2)], {0: 1.0}, labels=[4, 4, 5])
    # the vectorized and the loop readers agree on every kind of pinning
    net = Network.from_edges(4, [(0, 1), (1, 2), (2, 3)], {1: 2, 3: 0.5})
    for pin in (
        [0, 2, 0, 0.5],
        (0, 2.0, 0, 0.5),
        np.array([0, 2, 0, 0.5]),
        {np.int64(1): 2.0, 3: np.float32(0.5)},
    ):
        assert Network.from_edges(4, [(0, 1), (1, 2), (2, 3)], pin) == net


# ------------------------------------------------------------------ random small graphs
@st.composite
def small_networks(draw):
    M = draw(st.integers(3, 30))
    pairs = draw(
        st.lists(
            st.tuples(st.integers(0, M - 1), st.integers(0, M - 1)).filter(lambda t: t[0] != t[1]),
            max_size=80,
        )
    )
    key = {}
    for a, b in pairs:
        key.setdefault((min(a, b), max(a, b)), (a, b))
    edges = list(key.values())
    weights = draw(st.lists(st.floats(0.1, 10.0), min_size=len(edges), max_size=len(edges)))
    weighted = draw(st.booleans())
    pins = draw(st.dictionaries(st.integers(0, M - 1), st.floats(0.0, 5.0), min_size=1, max_size=M))
    return M, edges, (weights if weighted else None), pins


@settings(max_examples=60, deadline=None)
@given(small_networks())
def test_random_small_graphs_every_input_kind_agrees(case):
    M, edges, weights, pins = case
    e = np.array(edges, dtype=np.int64).reshape(-1, 2)
    w = None if weights is None else np.array(weights)
    nets = four_inputs(M, e, w, pins)
    ref = nets["list"]
    np.testing.assert_allclose(ref.LM, reference_LM(M, e, w, pins), rtol=0, atol=1e-12)
    for kind, net in nets.items():
        assert net == ref, kind
        assert same_sparse(net.LM_sparse, ref.LM_sparse), kind
    # the edge-by-edge reader (a generator is not read as an array) gives the same network
    rows = edges if w is None else [(a, b, x) for (a, b), x in zip(edges, weights)]
    assert Network.from_edges(M, (tuple(r) for r in rows), pins) == ref
    # the components seen by the Assumption 1 check are those of networkx
    G = nx.Graph()
    G.add_nodes_from(range(M))
    G.add_edges_from(edges)
    assert ref.components() == tuple(sorted(tuple(sorted(c)) for c in nx.connected_components(G)))
    assert ref.is_valid() == all(any(pins.get(k, 0) > 0 for k in c) for c in nx.connected_components(G))
    if ref.is_valid() and M >= 16:
        top = np.linalg.eigvalsh(ref.LM)[-1]
        b = ref.lambda_max(method="lanczos", seed=0)
        assert b.lo <= top <= b.hi


# ------------------------------------------------------------------ large (slow)
@pytest.mark.slow
@pytest.mark.parametrize("family", ["ring", "ba", "grid"])
def test_large_network_bracket_contains_eigsh(family):
    import scipy.sparse.linalg as spla

    M = 20000
    e, w, pin = make_case(family, M, True, False, seed=5)
    net = Network.from_edges(M, np.column_stack([e, w]), pin)
    b = net.lambda_max()
    top = spla.eigsh(net.LM_sparse, k=1, which="LA", tol=1e-14, return_eigenvectors=False)[0]
    assert b.lo <= top * (1 + 1e-12) and top <= b.hi * (1 + 1e-12)
    assert b.method in ("rayleigh+lanczos-gap", "rayleigh+lanczos-kw", "rayleigh+gershgorin")
    assert kstar(SEED_C, net).bracket[0] <= GM / top * (1 + 1e-9)
