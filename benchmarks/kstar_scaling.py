"""k* scaling benchmark (not part of the test run).

(b) Homogeneous k* on large sparse networks: for every graph family (random geometric, ring
    lattice + M/10 random chords, 2-D grid, Barabasi-Albert, Watts-Strogatz, stochastic block
    model), weighted and unweighted, with few (2) or many (10%) pinned agents, and for every
    input kind (a Python list of edge tuples, a NumPy (E, 2) / (E, 3) array, a SciPy sparse
    adjacency matrix, a networkx graph), at M = 10,000 and 100,000: the time to build the
    ``Network`` from the user's edges, the time of ``kstar(C, net)`` (Assumption 1 check,
    certified lambda_max bracket, exact GM), their total, beside a bare
    ``scipy.sparse.linalg.eigsh(L_M, k=1, which="LA")`` on a prebuilt ``L_M`` (scipy only,
    independent of nisynth), their ratio, the relative width of the certified lambda_max
    bracket, its kind of certificate and the peak resident set size. Each case runs in its own
    process (so the peak RSS is the case's own); times are the best of ``--repeat`` runs, each
    building a new Network (nothing cached across runs).
(d) Heterogeneous k*: M = 50 agents, 5 of them uncertain ``1/s + d/(tau s + 1)``.

Usage::

    python benchmarks/kstar_scaling.py                 # everything, M = 10,000 and 100,000
    python benchmarks/kstar_scaling.py --quick         # M = 10,000 only
    python benchmarks/kstar_scaling.py --part b --family ba,ring --input list,nx --sizes 100000

BLAS threads default to 1 (``OPENBLAS_NUM_THREADS``/``OMP_NUM_THREADS``, unless already set):
the dense problems here are small, and on a shared machine multi-threaded BLAS on 255 x 255
matrices is slower, not faster.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import resource  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402
import scipy.sparse.linalg as spla  # noqa: E402

from nisynth.analysis.kstar import kstar  # noqa: E402

SEED_C = ([1, 1, 1], [2, 7, 17, 17, 5])


# ------------------------------------------------------------------ graph families
def _connect(M: int, e: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Join every connected component but the largest to a random agent of the largest by one
    edge (keeps the family's structure, makes Assumption 1 hold with any pinning)."""
    from scipy.sparse.csgraph import connected_components

    A = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(M, M))
    n, lab = connected_components(A, directed=False)
    if n > 1:
        big = int(np.argmax(np.bincount(lab)))
        first = np.unique(lab, return_index=True)[1]
        reps = first[np.arange(n) != big]
        hub = rng.choice(np.flatnonzero(lab == big), len(reps))
        e = np.vstack([e, np.stack([reps, hub], axis=1)])
    return np.unique(np.sort(e, axis=1), axis=0)


def geometric_edges(M: int, rng: np.random.Generator) -> np.ndarray:
    """Random geometric graph in the unit square (expected degree ~ 8) made connected by a
    chain through the points sorted along x (keeps it sparse); ``(k, 2)`` int array."""
    from scipy.spatial import cKDTree

    pts = rng.random((M, 2))
    r = np.sqrt(8.0 / (np.pi * M))
    pairs = cKDTree(pts).query_pairs(r, output_type="ndarray")
    order = np.argsort(pts[:, 0])
    chain = np.stack([order[:-1], order[1:]], axis=1)
    return np.unique(np.sort(np.vstack([pairs, chain]), axis=1), axis=0)


def ring_chords_edges(M: int, rng: np.random.Generator) -> np.ndarray:
    """Ring lattice (each agent joined to its 2 nearest on each side) plus M/10 random chords;
    ``(k, 2)`` int array."""
    i = np.arange(M)
    parts = [np.stack([i, (i + k) % M], axis=1) for k in (1, 2)]
    parts.append(rng.integers(0, M, (max(1, M // 10), 2)))
    e = np.vstack(parts)
    e = e[e[:, 0] != e[:, 1]]
    return np.unique(np.sort(e, axis=1), axis=0)


def grid_edges(M: int, rng: np.random.Generator) -> np.ndarray:
    """2-D grid, ``a = floor(sqrt(M))`` columns, rows filled in order (the last one partly)."""
    a = int(math.isqrt(M))
    idx = np.arange(M)
    right = idx[(idx % a != a - 1) & (idx + 1 < M)]
    down = idx[idx + a < M]
    return np.vstack([np.stack([right, right + 1], 1), np.stack([down, down + a], 1)])


def barabasi_albert_edges(M: int, rng: np.random.Generator, m: int = 3) -> np.ndarray:
    """Preferential attachment: each new agent joins ``m`` distinct earlier agents drawn with
    probability proportional to their degree (scale-free, hubs of degree ~ m sqrt(M))."""
    rep = np.empty(2 * m * M, dtype=np.int64)
    rep[:m] = np.arange(m)
    n = m
    src, dst = [], []
    draws = iter(rng.random(8 * m * M))
    for v in range(m, M):
        t: set[int] = set()
        while len(t) < m:
            t.add(int(rep[int(next(draws) * n)]))
        for u in t:
            src.append(v)
            dst.append(u)
        rep[n : n + m] = list(t)
        rep[n + m : n + 2 * m] = v
        n += 2 * m
    return np.unique(np.sort(np.stack([src, dst], 1), axis=1), axis=0)


def watts_strogatz_edges(M: int, rng: np.random.Generator, k: int = 6, p: float = 0.1) -> np.ndarray:
    """Watts-Strogatz: ring lattice with k/2 neighbours each side, each edge's far end rewired
    with probability p."""
    i = np.arange(M)
    e = np.vstack([np.stack([i, (i + d) % M], 1) for d in range(1, k // 2 + 1)])
    mv = rng.random(len(e)) < p
    e[mv, 1] = rng.integers(0, M, int(mv.sum()))
    e = e[e[:, 0] != e[:, 1]]
    return _connect(M, np.unique(np.sort(e, 1), axis=0), rng)


def sbm_edges(
    M: int, rng: np.random.Generator, blocks: int = 20, din: float = 8.0, dout: float = 1.0
) -> np.ndarray:
    """Stochastic block model: ``blocks`` random blocks, expected degree ``din`` inside a block
    and ``dout`` to the others; made connected by :func:`_connect`."""
    lab = np.sort(rng.integers(0, blocks, M))
    size = np.bincount(lab, minlength=blocks)
    start = np.concatenate([[0], np.cumsum(size)])
    out = []
    for a in range(blocks):
        for b in range(a, blocks):
            na, nb = int(size[a]), int(size[b])
            if a == b:
                pairs, prob = na * (na - 1) // 2, din / max(na - 1, 1)
            else:
                pairs, prob = na * nb, dout / max(M - na, 1)
            cnt = rng.binomial(pairs, min(prob, 1.0))
            out.append(
                np.stack([start[a] + rng.integers(0, na, cnt), start[b] + rng.integers(0, nb, cnt)], 1)
            )
    e = np.vstack(out)
    e = e[e[:, 0] != e[:, 1]]
    return _connect(M, np.unique(np.sort(e, 1), axis=0), rng)


GENERATORS = {
    "geom": geometric_edges,
    "ring": ring_chords_edges,
    "grid": grid_edges,
    "ba": barabasi_albert_edges,
    "ws": watts_strogatz_edges,
    "sbm": sbm_edges,
}
INPUTS = ("list", "array", "sparse", "nx")


# ------------------------------------------------------------------ one case
def laplacian(M: int, edges: np.ndarray, w: np.ndarray, p: np.ndarray) -> sp.csr_matrix:
    """``L_M`` built directly with scipy (independent of nisynth), for the bare eigsh baseline."""
    i, j = edges[:, 0], edges[:, 1]
    A = sp.coo_matrix((w, (i, j)), shape=(M, M))
    A = (A + A.T).tocsr()
    L = sp.diags(np.asarray(A.sum(axis=1)).ravel()) - A
    return (L + sp.diags(p)).tocsr()


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def user_input(kind: str, M: int, edges: np.ndarray, w: np.ndarray | None):
    """The edges as the user would hand them over, and the constructor to time."""
    from nisynth.network import Network

    if kind == "list":
        data = (
            [(int(a), int(b)) for a, b in edges.tolist()]
            if w is None
            else [(int(a), int(b), float(x)) for (a, b), x in zip(edges.tolist(), w.tolist())]
        )
        return data, lambda d, pin: Network.from_edges(M, d, pin)
    if kind == "array":
        data = edges.copy() if w is None else np.column_stack([edges, w])
        return data, lambda d, pin: Network.from_edges(M, d, pin)
    if kind == "sparse":
        ww = np.ones(len(edges)) if w is None else w
        A = sp.coo_matrix((ww, (edges[:, 0], edges[:, 1])), shape=(M, M))
        return (A + A.T).tocsr(), lambda d, pin: Network.from_adjacency(d, pin)
    import networkx as nx

    G = nx.Graph()
    G.add_nodes_from(range(M))
    if w is None:
        G.add_edges_from(edges.tolist())
    else:
        G.add_weighted_edges_from((int(a), int(b), float(x)) for (a, b), x in zip(edges.tolist(), w.tolist()))
    return G, lambda d, pin: Network.from_networkx(d, pin)


def one_case(family: str, M: int, inp: str, weighted: bool, pins: str, repeat: int) -> None:
    """One case in a fresh process (so the peak RSS is this case's own)."""
    kstar(SEED_C, np.array([[1.0]]))  # warm-up (imports)
    rng = np.random.default_rng(M + 7919 * list(GENERATORS).index(family))
    edges = GENERATORS[family](M, rng)
    w = rng.uniform(0.5, 2.0, len(edges)) if weighted else None
    if pins == "few":
        pin = {0: 1.0, M // 2: 1.0}
    elif pins == "ten":
        pin = {int(k): 1.0 for k in np.sort(rng.choice(M, 10, replace=False))}
    else:
        pin = {int(k): 1.0 for k in np.sort(rng.choice(M, M // 10, replace=False))}
    p = np.zeros(M)
    p[list(pin)] = list(pin.values())
    LM = laplacian(M, edges, np.ones(len(edges)) if w is None else w, p)
    data, build = user_input(inp, M, edges, w)
    t_eigsh = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        vals = spla.eigsh(LM, k=1, which="LA", return_eigenvectors=False)
        t_eigsh = min(t_eigsh, time.perf_counter() - t0)
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        net = build(data, pin)
        t1 = time.perf_counter()
        ks = kstar(SEED_C, net)  # Assumption 1 check + lambda_max bracket + exact GM
        t2 = time.perf_counter()
        run = (t2 - t0, t1 - t0, t2 - t1)
        if best is None or run[0] < best[0][0]:
            best = (run, net.lambda_max(), ks)
    (total, t_build, t_k), eb, ks = best
    ok = eb.lo <= vals[0] <= eb.hi
    print(
        f"{family:5s} {M:7d} {len(edges):7d} {inp:6s} {'w' if weighted else 'u'} {pins:4s} "
        f"{t_build:7.3f} {t_k:7.3f} {total:7.3f} {t_eigsh:7.3f} {total / t_eigsh:6.2f} "
        f"{eb.hi / eb.lo - 1:9.1e} {peak_rss_mb():7.0f}  {eb.method}"
        + ("" if ok else "  (eigsh value outside the bracket!)"),
        flush=True,
    )


def bench_homogeneous(sizes: list[int], families: list[str], inputs: list[str], repeat: int) -> None:
    print("(b) homogeneous k* on large sparse networks (seed controller); times in seconds, best of", repeat)
    print("    build = Network from the user's edges (list of tuples, NumPy array, SciPy sparse")
    print("    adjacency, networkx graph); k* = kstar(C, net) on the fresh network (Assumption 1")
    print("    check + certified lambda_max bracket + exact GM); total = build + k*; eigsh = bare")
    print("    scipy eigsh(L_M, k=1, which='LA') on a prebuilt L_M; ratio = total / eigsh; width =")
    print("    relative width hi/lo - 1 of the lambda_max bracket; w/u = weighted (a_ij ~ U[0.5, 2])")
    print("    or unit weights; pins = 2 agents or 10% of them; RSS = peak resident set of the case")
    print(
        f"{'graph':5s} {'M':>7s} {'edges':>7s} {'input':6s} w {'pins':4s} {'build':>7s} {'k*':>7s} "
        f"{'total':>7s} {'eigsh':>7s} {'ratio':>6s} {'width':>9s} {'RSS MB':>7s}  certificate"
    )
    for M in sizes:
        for family in families:
            for weighted in (False, True):
                for pins in ("few", "many"):
                    for inp in inputs:
                        args = [family, str(M), inp, "w" if weighted else "u", pins]
                        subprocess.run(
                            [sys.executable, __file__, "--one", *args, "--repeat", str(repeat)], check=True
                        )


def bench_heterogeneous() -> None:
    import networkx as nx

    print("\n(d) heterogeneous k*: M = 50, 5 uncertain agents 1/s + d/(tau s + 1)")
    for seed in (1, 2, 3):
        rng = np.random.default_rng(seed)
        G = nx.connected_watts_strogatz_graph(50, 4, 0.3, seed=seed)
        LM = nx.laplacian_matrix(G).toarray().astype(float)
        LM[0, 0] += 1.0
        agents = [([1.0], [1.0, 0.0])] * 50
        for i in rng.choice(50, 5, replace=False):
            d, tau = rng.uniform(0.1, 0.5), rng.uniform(0.05, 0.5)
            agents[i] = ([tau + d, 1.0], [tau, 1.0, 0.0])
        t0 = time.perf_counter()
        ks = kstar(SEED_C, LM, agents=agents)
        el = time.perf_counter() - t0
        lo, hi = ks.bracket
        print(
            f"  seed {seed}: k* = {ks.value:.10g}  bracket [{lo:.12g}, {hi:.12g}] (rel {hi / lo - 1:.2e})  "
            f"time {el:.2f} s  states {ks.details['n_states']}  warnings {len(ks.warnings)}",
            flush=True,
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="10000,100000", help="comma-separated M of part (b)")
    ap.add_argument("--quick", action="store_true", help="part (b) at M = 10,000 only")
    ap.add_argument("--part", choices=("b", "d", "both"), default="both")
    ap.add_argument("--family", default=",".join(GENERATORS), help="comma-separated: " + ",".join(GENERATORS))
    ap.add_argument("--input", default=",".join(INPUTS), help="comma-separated: " + ",".join(INPUTS))
    ap.add_argument("--repeat", type=int, default=3, help="runs per case in part (b); the best is shown")
    ap.add_argument("--one", nargs=5, metavar=("GRAPH", "M", "INPUT", "W", "PINS"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        family, M, inp, w, pins = args.one
        one_case(family, int(M), inp, w == "w", pins, args.repeat)
        return
    families = [f for f in args.family.split(",") if f]
    inputs = [x for x in args.input.split(",") if x]
    for f in families:
        if f not in GENERATORS:
            ap.error(f"unknown family {f!r}; choose from {', '.join(GENERATORS)}")
    for x in inputs:
        if x not in INPUTS:
            ap.error(f"unknown input kind {x!r}; choose from {', '.join(INPUTS)}")
    sizes = [10_000] if args.quick else [int(s) for s in args.sizes.split(",") if s]
    if args.part in ("b", "both"):
        bench_homogeneous(sizes, families, inputs, args.repeat)
    if args.part in ("d", "both"):
        bench_heterogeneous()


if __name__ == "__main__":
    main()
