"""k* scaling benchmark (not part of the test run).

(b) Homogeneous k* versus the number of agents M for sparse random geometric graphs and ring
    lattices with random chords (M = 10 ... 100,000): time of ``Network`` build + ``kstar``
    beside a bare ``scipy.sparse.linalg.eigsh`` lambda_max of the same L_M, their ratio, the
    certified k* bracket and the peak resident set size.
(d) Heterogeneous k*: M = 50 agents, 5 of them uncertain ``1/s + d/(tau s + 1)``.

Usage::

    python benchmarks/kstar_scaling.py            # up to M = 100,000
    python benchmarks/kstar_scaling.py --max 10000 --part b

BLAS threads default to 1 (``OPENBLAS_NUM_THREADS``/``OMP_NUM_THREADS``, unless already set):
the dense problems here are small, and on a shared machine multi-threaded BLAS on 255 x 255
matrices is slower, not faster.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import resource  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402
import scipy.sparse.linalg as spla  # noqa: E402

from nisynth.analysis.kstar import kstar  # noqa: E402

SEED_C = ([1, 1, 1], [2, 7, 17, 17, 5])


def geometric_edges(M: int, rng: np.random.Generator) -> list[tuple[int, int]]:
    """Random geometric graph in the unit square (expected degree ~ 8) made connected by a
    chain through the points sorted along x (keeps it sparse)."""
    from scipy.spatial import cKDTree

    pts = rng.random((M, 2))
    r = np.sqrt(8.0 / (np.pi * M))
    pairs = cKDTree(pts).query_pairs(r, output_type="ndarray")
    order = np.argsort(pts[:, 0])
    chain = np.stack([order[:-1], order[1:]], axis=1)
    e = np.unique(np.sort(np.vstack([pairs, chain]), axis=1), axis=0)
    return [(int(a), int(b)) for a, b in e]


def ring_chords_edges(M: int, rng: np.random.Generator) -> list[tuple[int, int]]:
    """Ring lattice (each agent joined to its 2 nearest on each side) plus M/10 random chords."""
    e = set()
    for k in (1, 2):
        for i in range(M):
            a, b = i, (i + k) % M
            if a != b:
                e.add((min(a, b), max(a, b)))
    for _ in range(max(1, M // 10)):
        a, b = (int(x) for x in rng.integers(0, M, 2))
        if a != b:
            e.add((min(a, b), max(a, b)))
    return sorted(e)


def laplacian(M: int, edges: list[tuple[int, int]], pin: dict[int, float]) -> sp.csr_matrix:
    i = np.array([a for a, _ in edges])
    j = np.array([b for _, b in edges])
    A = sp.coo_matrix((np.ones(len(edges)), (i, j)), shape=(M, M))
    A = (A + A.T).tocsr()
    L = sp.diags(np.asarray(A.sum(axis=1)).ravel()) - A
    p = np.zeros(M)
    for k, v in pin.items():
        p[k] = v
    return (L + sp.diags(p)).tocsr()


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def bench_homogeneous(max_M: int) -> None:
    try:
        from nisynth.network import Network
    except ImportError:  # pragma: no cover - the array path is used instead
        Network = None
    print("(b) homogeneous k* vs M (seed controller); times in seconds")
    print("    build = Network.from_edges; lmax = its certified lambda_max (cached, reused by kstar);")
    print("    k* = kstar(C, net) after that (Assumption 1 check + exact GM); ratio = total / eigsh")
    print(f"{'graph':8s} {'M':>7s} {'edges':>7s} {'build':>7s} {'lmax':>7s} {'k*':>7s} {'total':>7s} "
          f"{'eigsh':>7s} {'ratio':>7s} {'k* value':>13s} {'rel width':>9s} {'RSS MB':>7s}")
    kstar(SEED_C, np.array([[1.0]]))  # warm-up (imports)
    sizes = [M for M in (10, 100, 1000, 10_000, 100_000) if M <= max_M]
    for kind, gen in (("geom", geometric_edges), ("ring+ch", ring_chords_edges)):
        for M in sizes:
            rng = np.random.default_rng(M)
            edges = gen(M, rng)
            pin = {0: 1.0, M // 2: 1.0}
            LM = laplacian(M, edges, pin)
            t0 = time.perf_counter()
            vals = spla.eigsh(LM, k=1, which="LA", tol=1e-12, return_eigenvectors=False)
            t_eigsh = time.perf_counter() - t0
            t0 = time.perf_counter()
            net = Network.from_edges(M, edges, pinning=pin) if Network is not None else LM
            t_build = time.perf_counter() - t0
            t0 = time.perf_counter()
            if Network is not None:
                net.lambda_max()
            t_lmax = time.perf_counter() - t0
            t0 = time.perf_counter()
            ks = kstar(SEED_C, net)
            t_k = time.perf_counter() - t0
            total = t_build + t_lmax + t_k
            lo, hi = ks.bracket
            print(f"{kind:8s} {M:7d} {len(edges):7d} {t_build:7.3f} {t_lmax:7.3f} {t_k:7.3f} {total:7.3f} "
                  f"{t_eigsh:7.3f} {total / t_eigsh:7.1f} {ks.value:13.10g} {hi / lo - 1:9.1e} "
                  f"{peak_rss_mb():7.0f}"
                  + ("" if abs(ks.mode - vals[0]) <= 1e-8 * vals[0] else "  (lambda mismatch!)"), flush=True)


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
        print(f"  seed {seed}: k* = {ks.value:.10g}  bracket [{lo:.12g}, {hi:.12g}] (rel {hi / lo - 1:.2e})  "
              f"time {el:.2f} s  states {ks.details['n_states']}  warnings {len(ks.warnings)}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max", type=int, default=100_000, help="largest M in part (b)")
    ap.add_argument("--part", choices=("b", "d", "both"), default="both")
    args = ap.parse_args()
    if args.part in ("b", "both"):
        bench_homogeneous(args.max)
    if args.part in ("d", "both"):
        bench_heterogeneous()


if __name__ == "__main__":
    main()
