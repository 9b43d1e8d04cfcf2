"""Communication networks of robot teams: graph, pinning, ``L``, ``P``, ``L_M = L + P``.

A :class:`Network` is an immutable, validated description of M agents exchanging relative
outputs over a weighted undirected graph (``a_ij = a_ji >= 0``), some of which also receive
the leader's reference with a pinning gain ``p_i >= 0``. With ``L = D - A`` (``D`` the
weighted degrees) and ``P = diag(p_i)`` the paper writes ``L_M = L + P``.

Assumption 1 of the reference paper (undirected, connected graph with a root node, the
leader, that feeds at least one follower) is read on the graph of the agents *plus the
leader node*, the leader being joined to every pinned agent. That augmented graph is
connected iff every agent has a path to a pinned agent, and for non-negative weights this
holds iff ``L_M = L_M^T > 0``:

* ``L_M = sum_{i<j} a_ij (e_i - e_j)(e_i - e_j)^T + P >= 0`` (a sum of PSD terms);
* ``x^T L_M x = 0`` forces ``x`` constant on every connected component and zero on the
  pinned agents, so ``L_M`` is singular iff some component contains no pinned agent
  (its indicator vector lies in the kernel).

:meth:`Network.check` names the agents that break it (connected components by
``scipy.sparse.csgraph``, cached). :meth:`Network.lambda_max` and :meth:`Network.lambda_min`
return brackets: a Rayleigh quotient on one side (deterministic), and on the other a
floating-point Cholesky / LDL^T inertia proof with a rounding-error bound (deterministic) or,
for ``lambda_max`` of large networks, a block-residual bound with a randomized Lanczos gap
guard (:func:`lanczos_lambda_max`; probability ``>= 1 - delta``; the method string says which).

Large networks are built in time and memory linear in the edges, whatever the input: edge
lists and arrays, SciPy sparse adjacency matrices and networkx graphs are read by vectorized
(or C-level) code, checked, and ``L_M`` is assembled once, in canonical CSR form, from the
sorted edge arrays (``_sym_csr``); malformed input falls back to the edge-by-edge readers,
whose error messages name the offending edge or agent.

:func:`networked` composes a homogeneous agent (or controller) model ``G`` with a network
into ``L_M (x) G`` (paper, Lemma 1), which :func:`nisynth.certify` certifies structurally.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import chain
from numbers import Integral, Real
from operator import itemgetter, methodcaller
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sps
import scipy.sparse.linalg as spla
from scipy.linalg.blas import daxpy as _axpy
from scipy.linalg.blas import dnrm2 as _nrm2

from .errors import ArgumentError, AssumptionError, NetworkError, ProblemError
from .lti import LTISystem, as_system, readonly

__all__ = [
    "Network",
    "EigBound",
    "NetworkedSystem",
    "networked",
    "network_from_dict",
    "DENSE_MAX",
    "DENSE_EIG_MAX",
    "LANCZOS_DELTA",
    "extreme_bound",
    "lanczos_lambda_max",
]

#: dense ``L``, ``P``, ``LM`` are refused above this many agents (use the ``_sparse`` forms)
DENSE_MAX = 20000
#: :meth:`Network.eigenvalues` (dense ``eigh``) is refused above this many agents
DENSE_EIG_MAX = 5000
#: ``lambda_max`` / ``lambda_min`` use dense factorizations up to this many agents
DENSE_BOUND_MAX = 1000

#: ``lambda_max(method="auto")`` uses the dense Cholesky certificate up to this many agents
DENSE_LMAX_MAX = 200
#: ``lambda_max(method="auto")`` uses the sparse LDL^T certificate up to this many agents
LDL_AUTO_MAX = 2000
#: an unresolved Lanczos gap guard falls back to LDL^T up to this many agents; above, to the
#: smaller of Gershgorin's bound and the guard's own (probabilistic) block bound, both linear-time
LDL_FALLBACK_MAX = 5000
#: Kuczynski-Wozniakowski constant of the Lanczos failure-probability bound
_KW_C = 1.648
#: default failure probability of the randomized gap guard of the Lanczos bracket
LANCZOS_DELTA = 1e-10
_LMAX_METHODS = ("auto", "dense", "ldl", "sparse", "lanczos")

_EPS = float(np.finfo(float).eps)
_U = _EPS / 2  # unit round-off


def _ro(a: Any, dtype: Any = None) -> np.ndarray:
    return readonly(a, dtype)


def _ro_sparse(m: sps.spmatrix) -> sps.csr_matrix:
    m = sps.csr_matrix(m, dtype=float, copy=True)
    m.sum_duplicates()
    m.eliminate_zeros()
    m.sort_indices()
    for arr in (m.data, m.indices, m.indptr):
        arr.setflags(write=False)
    return m


def _fmt_set(items: Iterable[int]) -> str:
    return "{" + ", ".join(str(int(i)) for i in sorted(items)) + "}"


def _as_int(x: Any, what: str) -> int:
    if isinstance(x, bool) or not isinstance(x, (Integral, np.integer)):
        if isinstance(x, (Real, np.floating)) and float(x).is_integer():
            return int(x)
        raise NetworkError(f"{what} must be an integer agent index, got {x!r}")
    return int(x)


def _as_weight(x: Any, what: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (Real, np.floating, np.integer)):
        raise NetworkError(f"{what} must be a real number, got {x!r}")
    f = float(x)
    if not math.isfinite(f):
        raise NetworkError(f"{what} is non-finite ({f!r}); weights and gains must be finite")
    return f


def _edges_fast(M: int, edges: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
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


def _num_types(types: Iterable[type], *, ints_only: bool) -> bool:
    """Whether every type is a (numpy) integer or, unless ``ints_only``, real float type; booleans
    are not numbers here."""
    ok = (Integral, np.integer) if ints_only else (Integral, np.integer, float, np.floating)
    return all(issubclass(t, ok) and not issubclass(t, (bool, np.bool_)) for t in types)


def _upper_from_csr(S: sps.csr_matrix) -> tuple[int, np.ndarray, np.ndarray, np.ndarray] | None:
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


def _networkx_upper(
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


def _sym_csr(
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


# ============================================================ certified eigen-bounds
@dataclass(frozen=True)
class EigBound:
    """A certified bracket ``lo <= lambda <= hi`` for an extreme eigenvalue of ``L_M``.

    Attributes
    ----------
    value : float
        Best estimate (a Rayleigh quotient of the computed eigenvector).
    lo, hi : float
        Proven bounds (see ``method`` and ``detail``).
    method : str
        Which certificate bounds the far side: ``"rayleigh+cholesky"`` (dense) and
        ``"rayleigh+ldl"`` (sparse LDL^T) are deterministic proofs up to a rounding-error
        bound; ``"rayleigh+lanczos-gap"`` (``lambda_max`` only) is a proven block-residual
        bound whose gap condition is established by a randomized Lanczos guard, so ``hi``
        holds with probability ``>= 1 - delta`` over the guard's random start (``delta`` in
        ``detail``); ``"rayleigh+lanczos-kw"`` is the same block bound when no gap could be
        shown (probabilistic in the same way, loose); ``"rayleigh+gershgorin"`` /
        ``"rayleigh+structural"`` are deterministic but loose fallbacks. The Rayleigh side is
        always a deterministic proof.
    detail : str
        How each side was proven (and, for a fallback, why the faster route did not certify).
    """

    value: float
    lo: float
    hi: float
    method: str
    detail: str = ""

    @property
    def width(self) -> float:
        return self.hi - self.lo

    def to_dict(self) -> dict:
        """The bracket as a JSON-ready dict (keys ``value``, ``lo``, ``hi``, ``method``, ``detail``).

        Returns
        -------
        dict
        """
        return {
            "value": self.value,
            "lo": self.lo,
            "hi": self.hi,
            "method": self.method,
            "detail": self.detail,
        }


def _gamma(k: int) -> float:
    """Higham's ``gamma_k = k u / (1 - k u)``."""
    ku = k * _U
    return ku / (1.0 - ku)


def _psd_lower_bound(S: Any, dense: bool) -> tuple[bool, float, float]:
    """Try to prove that the symmetric matrix ``S`` is positive semidefinite up to ``-err``.

    Returns ``(ok, min_pivot, err)``: when ``ok`` the factorization succeeded with positive
    pivots and ``lambda_min(S) >= -err``.

    Dense: ``S + E = R^T R`` with ``|E| <= gamma_{n+1} |R^T||R|`` (Higham, *Accuracy and
    Stability of Numerical Algorithms*, Thm 10.3), so ``lambda_min(S) >= -||E||_2 >=
    -2 gamma_{n+1} || |R^T||R| ||_inf`` (factor 2 as a safety margin).

    Sparse: a symmetric-mode SuperLU factorization ``Pr S Pc = L U`` with diagonal pivots
    (checked: ``Pr = Pc^T``). With ``D = diag(U)`` (all > 0) the matrix ``L D L^T`` is PSD
    exactly; the residual ``F = L D L^T - P S P^T`` is formed explicitly and bounded in
    infinity norm, including the rounding of its own evaluation
    (``gamma_{k+2} (|L||D||L^T| + |S|)``, k the longest row of L), so
    ``lambda_min(S) >= -||F||``.
    """
    if dense:
        Sd = np.asarray(S, dtype=float)
        n = Sd.shape[0]
        try:
            R, _ = sla.cho_factor(Sd, lower=False, check_finite=True)
        except (np.linalg.LinAlgError, ValueError):
            return False, -math.inf, math.inf
        R = np.triu(R)
        piv = np.diag(R) ** 2
        absR = np.abs(R)
        bound = float(np.max(absR.T @ (absR @ np.ones(n))))
        return True, float(np.min(piv)), 2.0 * _gamma(n + 1) * bound
    Ssp = sps.csc_matrix(S, dtype=float)
    n = Ssp.shape[0]
    try:
        lu = spla.splu(
            Ssp, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
        )
    except RuntimeError:  # exactly singular
        return False, -math.inf, math.inf
    if not np.array_equal(lu.perm_r, lu.perm_c):
        return False, -math.inf, math.inf
    d = lu.U.diagonal()
    if not np.all(d > 0) or not np.all(np.isfinite(d)):
        return False, float(np.min(d)) if d.size else -math.inf, math.inf
    Lf = sps.csr_matrix(lu.L)
    perm = lu.perm_c
    Pc = sps.csc_matrix((np.ones(n), (np.arange(n), perm)), shape=(n, n))
    PSP = (Pc.T @ Ssp @ Pc).tocsr()
    LDLt = (Lf @ sps.diags(d) @ Lf.T).tocsr()
    F = (LDLt - PSP).tocsr()
    absL = abs(Lf)
    k = int(np.max(np.diff(Lf.indptr))) if n else 1
    ones = np.ones(n)
    mag = absL @ (d * (absL.T @ ones)) + abs(PSP) @ ones
    resid = float(np.max(abs(F) @ ones)) if F.nnz else 0.0
    err = 2.0 * (resid * (1 + 4 * _U * n) + _gamma(k + 2) * float(np.max(mag)))
    return True, float(np.min(d)), err


def extreme_bound(
    A: Any,
    top: bool,
    method: str = "auto",
    *,
    delta: float = LANCZOS_DELTA,
    seed: Any = None,
    gershgorin: float | None = None,
) -> EigBound:
    """Bracket of ``lambda_max`` (``top``) or ``lambda_min`` of a sparse symmetric positive
    semidefinite matrix (e.g. ``L_M``).

    See :meth:`nisynth.Network.lambda_max` for the methods and what each proves.

    Parameters
    ----------
    A : array_like or scipy.sparse matrix, shape (n, n)
        Symmetric positive semidefinite matrix (converted to CSR).
    top : bool
        ``True`` for ``lambda_max``, ``False`` for ``lambda_min``.
    method : {"auto", "dense", "ldl", "sparse", "lanczos"}
        Certificate of the far side; ``"auto"`` chooses by size (``lambda_max``: dense up to
        n = 200, LDL^T up to n = 2000, Lanczos above; ``lambda_min``: dense up to n = 1000,
        LDL^T above). ``"lanczos"`` applies to ``lambda_max`` of matrices with n >= 16 only
        (otherwise a factorization is used).
    delta : float
        Failure probability of the Lanczos gap guard (``"lanczos"`` only).
    seed : int or None, optional
        Seed of the guard's random start (default: fresh entropy).
    gershgorin : float, optional
        A proven upper bound of ``lambda_max`` for the fallback (default ``||A||_inf``).

    Returns
    -------
    EigBound
    """
    A = sps.csr_matrix(A, dtype=float)
    n = A.shape[0]
    if method == "auto" and top:
        method = "dense" if n <= DENSE_LMAX_MAX else ("ldl" if n <= LDL_AUTO_MAX else "lanczos")
    elif method == "auto":
        method = "dense" if n <= DENSE_BOUND_MAX else "ldl"
    if method == "lanczos" and (not top or n < 16):
        method = "dense" if n <= DENSE_BOUND_MAX else "ldl"
    note = ""
    if method == "lanczos":
        eb, info = lanczos_lambda_max(A, delta=delta, seed=seed)
        if eb is not None:
            return eb
        if not info:  # no Ritz block at all: the largest diagonal entry is a Rayleigh quotient
            k = int(np.argmax(A.diagonal()))
            info = {
                "beta_hat": math.nan,
                "theta": math.nan,
                "steps": 0,
                "rayleigh": float(A[k, k]),
                "rounding": 0.0,
            }
        note = (
            f" (lanczos guard unresolved: beta_hat = {info['beta_hat']:.6g} >= theta = "
            f"{info['theta']:.6g} after {info['steps']} steps)"
        )
        if n > LDL_FALLBACK_MAX:
            scale = float(np.max(abs(A) @ np.ones(n)))
            g = gershgorin if gershgorin is not None else scale
            rho, rnd = info["rayleigh"], info["rounding"]
            kw = info.get("hi_any", math.inf)
            if kw < g:
                return EigBound(
                    rho,
                    rho - rnd,
                    max(kw, rho),
                    "rayleigh+lanczos-kw",
                    f"lo: Rayleigh quotient (rounding {rnd:.1e}; deterministic); hi: block bound "
                    f"lambda_max([[theta, r], [r, beta_hat]]) with the guard's beta_hat >= the top of "
                    f"the complement of the block, which holds with probability >= 1 - {delta:.0e} "
                    f"(Kuczynski-Wozniakowski; loose: no gap shown; tighter than Gershgorin "
                    f"{g:.6g}){note}",
                )
            return EigBound(
                rho,
                rho - rnd,
                max(g, rho),
                "rayleigh+gershgorin",
                f"lo: Rayleigh quotient (rounding {rnd:.1e}); hi: Gershgorin bound (proven, loose){note}",
            )
        method = "ldl"
    dense = method == "dense"
    row_nnz = int(np.max(np.diff(A.indptr))) if n else 1
    scale = float(np.max(abs(A) @ np.ones(n)))  # ||L_M||_inf >= ||L_M||_2
    if dense or n <= 2:
        Ad = A.toarray()
        lam, V = np.linalg.eigh(Ad)
        x = V[:, -1] if top else V[:, 0]
        kind = "cholesky"
    else:
        Ad = None
        kind = "ldl"
        if top:
            _, X = spla.eigsh(A, k=1, which="LA", tol=1e-14, ncv=min(n, 40))
        else:
            try:
                _, X = spla.eigsh(A, k=1, sigma=-1e-3 * scale, which="LM", tol=1e-14)
            except (RuntimeError, spla.ArpackNoConvergence):
                _, X = spla.eigsh(A, k=1, which="SA", tol=1e-12, maxiter=20 * n)
        x = X[:, 0]
    rho, rnd, r = _rayleigh(A, x, row_nnz)
    eye = sps.identity(n, format="csr")
    tau = max(1e-10 * max(abs(rho), scale * 1e-6), 4 * r, 64 * n * _EPS * scale)
    detail_r = f"Ritz residual {r:.2e}"
    for _ in range(4):
        sigma = rho + tau if top else rho - tau
        S = (sigma * eye - A) if top else (A - sigma * eye)
        ok, piv, err = _psd_lower_bound(S.toarray() if Ad is not None else S, Ad is not None)
        if ok and err < tau:
            if top:
                return EigBound(
                    rho,
                    rho - rnd,
                    sigma + err,
                    f"rayleigh+{kind}",
                    f"lo: Rayleigh quotient (rounding {rnd:.1e}); hi: {kind} of "
                    f"sigma I - L_M with sigma = {sigma:.12g}, min pivot {piv:.3g}, "
                    f"rounding bound {err:.1e}; {detail_r}{note}",
                )
            return EigBound(
                rho,
                sigma - err,
                rho + rnd,
                f"rayleigh+{kind}",
                f"hi: Rayleigh quotient (rounding {rnd:.1e}); lo: {kind} of "
                f"L_M - sigma I with sigma = {sigma:.12g}, min pivot {piv:.3g}, "
                f"rounding bound {err:.1e}; {detail_r}",
            )
        tau *= 1e3
    if top:
        g = gershgorin if gershgorin is not None else scale
        return EigBound(
            rho,
            rho - rnd,
            max(g, rho),
            "rayleigh+gershgorin",
            f"factorization could not certify; hi from Gershgorin max_i(2 deg_i + p_i); {detail_r}{note}",
        )
    return EigBound(
        rho,
        0.0,
        rho + rnd,
        "rayleigh+structural",
        "factorization could not certify; lo = 0 because L_M is a sum of PSD terms "
        f"(non-negative weights and gains); {detail_r}",
    )


def _rayleigh(A: Any, x: np.ndarray, row_nnz: int, absA: Any = None) -> tuple[float, float, float]:
    """Rayleigh quotient ``rho``, its rounding bound, and the residual ``||A x - rho x||/||x||``."""
    x = np.asarray(x, dtype=float).ravel()
    Ax = A @ x
    xx = float(x @ x)
    rho = float(x @ Ax) / xx
    absx = np.abs(x)
    absA = abs(A) if absA is None else absA
    rnd = _gamma(row_nnz + x.size + 2) * float(absx @ (absA @ absx)) / xx * 2.0
    r = float(np.linalg.norm(Ax - rho * x)) / math.sqrt(xx)
    return rho, rnd, r


def _kw_eps(n: int, k: int, delta: float) -> float:
    """Relative accuracy ``eps`` certified with probability ``>= 1 - delta`` after ``k`` Lanczos
    vectors on an ``n x n`` symmetric positive semidefinite matrix from a start vector drawn
    uniformly on the unit sphere.

    Kuczynski and Wozniakowski (SIAM J. Matrix Anal. Appl. 13(4), 1992, Thm 4.2): the largest
    Ritz value ``xi`` satisfies ``P[xi <= (1 - eps) lambda_max] <= 1.648 sqrt(n) exp(-sqrt(eps)
    (2q - 1))`` with q the number of matrix-vector products. We use ``q = k - 1`` (the
    conservative reading of their count), i.e. ``eps = (ln(1.648 sqrt(n) / delta) / (2k - 3))^2``.
    """
    m = 2 * k - 3
    if m <= 0:
        return math.inf
    return (math.log(_KW_C * math.sqrt(max(n, 1)) / delta) / m) ** 2


def _two_by_two(theta: float, r: float, beta: float) -> float:
    """``lambda_max([[theta, r], [r, beta]])`` (the block bound, see :func:`lanczos_lambda_max`)."""
    return 0.5 * (theta + beta) + math.hypot(0.5 * (theta - beta), r)


def _guard_L(n: int, delta: float) -> float:
    """``ln(1.648 sqrt(n) / delta)``: the Kuczynski-Wozniakowski exponent (:func:`_kw_eps`)."""
    return math.log(_KW_C * math.sqrt(max(n, 1)) / delta)


def _guard_recurrence(A: Any, Xt: np.ndarray, q0: np.ndarray):
    """The Lanczos recurrence on ``P A P`` (``P = I - X X^T``, ``Xt = X^T``) from the unit vector
    ``q0 ⊥ X``: yields ``(q_k, alpha_k, beta_k)`` for k = 1, 2, ... (``beta_k`` the norm of the
    next residual). Deterministic: replaying it from the same ``q0`` gives the same vectors,
    which is how a Ritz vector of the guard is formed without storing its basis."""
    p = Xt.shape[0]

    def proj(v: np.ndarray) -> np.ndarray:
        c = Xt @ v
        for k in range(p):
            v = _axpy(Xt[k], v, a=-c[k])
        return v

    q = q0
    q_prev = None
    b_prev = 0.0
    while True:
        w = proj(A @ q)
        a = float(q @ w)
        w = _axpy(q, w, a=-a)
        if q_prev is not None:
            w = _axpy(q_prev, w, a=-b_prev)
        w = _axpy(q, w, a=-float(q @ w))  # local re-orthogonalization (keeps the recurrence tidy)
        b = _nrm2(w)
        yield q, a, b
        if b <= 1e-300:
            return
        w *= 1.0 / b
        q_prev, q, b_prev = q, w, b


def _guard_looks(dim: int, kmax: int, delta: float, theta: float, pad: float, beta_est: float) -> list[int]:
    """The steps at which the gap guard looks at its Ritz value, fixed before it starts (the
    union bound is over them). With an estimate ``beta_est`` of the top of the complement (the
    next Ritz value of the run that made the block, independent of the guard's start), the first
    look is where ``beta_est`` would just be shown below ``theta`` and the next ones 15% apart;
    without one, every 8 steps."""
    looks: set[int] = {kmax}
    if 0 <= beta_est < theta:
        g = 1 - (beta_est * (1 + 1e-3) + pad) / theta
        if g > 0:
            L = _guard_L(dim, delta / 24)
            k0 = max(2, math.ceil((L / math.sqrt(g) + 3) / 2))
            k = float(k0)
            while k < kmax:
                looks.add(int(round(k)))
                k *= 1.15
            if k0 < kmax:
                return sorted(looks)
    looks.update(range(8, kmax, 8))
    return sorted(looks)


def _deflated_lanczos(
    A: Any,
    X: np.ndarray,
    theta: float,
    r: float,
    delta: float,
    rng: np.random.Generator,
    kmax: int,
    target: float,
    pad: float,
    tol: float = 1e-7,
    beta_est: float = math.nan,
    resolve: bool = True,
) -> dict:
    """The gap guard: plain Lanczos on ``B = P A P`` (``P = I - X X^T``) from ``P g``, g standard
    normal (:func:`_guard_recurrence`).

    At each of the steps fixed by :func:`_guard_looks` the largest Ritz value ``xi`` gives,
    with failure probability ``delta / (number of looks)``, ``lambda_max(B) <= beta_hat =
    xi / (1 - eps_k) + pad`` (:func:`_kw_eps`). It stops as soon as ``beta_hat < theta`` and the
    block bound ``_two_by_two(theta, r, beta_hat)`` is within ``target`` of ``theta``, or within
    twice the best any later look could give (``theta - beta_hat >= (theta - xi) / 2``: since
    ``xi <= beta``, no look can get closer than ``xi``).

    Once ``xi / (1 - eps_kmax) + pad >= theta`` no later look can show a gap (the Ritz values
    only grow, ``eps`` only shrinks, and ``xi <= beta`` is deterministic). If ``resolve``, the
    run then also tries to converge its own top Ritz pair (residual estimate ``<= tol *
    theta``): a direction of the complement that blocks the gap (a missed copy of a repeated top
    eigenvalue, or the true top eigenvector when the block missed it), which the caller adds to
    the block. Either way the remaining looks still tighten ``hi_any``.

    Returns a dict: ``hi, beta_hat, steps, eps, xi`` of the best look with ``beta_hat < theta``
    (``hi = inf`` if none), ``hi_any`` (the smallest block bound over all looks, valid with the
    same probability whether or not a gap was shown), ``last = (beta_hat, k)`` of the last look,
    ``looks`` (their number) and ``absorb = (s, q0)`` (the top eigenvector of the guard's
    tridiagonal and its start, for :func:`_guard_ritz`) or ``None``.
    """
    n = A.shape[0]
    p = X.shape[1]
    dim = n - p
    Xt = np.ascontiguousarray(X.T)
    q0 = rng.standard_normal(n)
    for _ in range(2):
        c = Xt @ q0
        for k in range(p):
            q0 = _axpy(Xt[k], q0, a=-c[k])
    q0 /= _nrm2(q0)
    kmax = max(2, min(kmax, dim))
    looks = _guard_looks(dim, kmax, delta, theta, pad, beta_est)
    look_at = set(looks)
    d_look = delta / len(looks)
    al = np.empty(kmax)
    be = np.empty(kmax)
    out: dict = {
        "hi": math.inf,
        "beta_hat": math.inf,
        "steps": 0,
        "eps": math.inf,
        "xi": math.nan,
        "hi_any": math.inf,
        "last": (math.inf, 0),
        "absorb": None,
        "looks": len(looks),
    }
    eps_last = _kw_eps(dim, kmax, d_look)
    proving, resolving = True, False
    for k, (_, a, b) in enumerate(_guard_recurrence(A, Xt, q0), start=1):
        al[k - 1] = a
        last = k == kmax or b <= 1e-300
        if resolving and (k % 8 == 0 or last):
            th, S = sla.eigh_tridiagonal(al[:k], be[: k - 1], select="i", select_range=(k - 1, k - 1))
            if b * abs(S[-1, 0]) <= tol * max(abs(float(th[0])), theta):
                out["absorb"] = (S[:, 0].copy(), q0)
                return out
        if k >= 2 and (k in look_at or last):
            xi = float(
                sla.eigvalsh_tridiagonal(al[:k], be[: k - 1], select="i", select_range=(k - 1, k - 1))[0]
            )
            eps = _kw_eps(dim, k, d_look)
            if eps < 1:
                bh = max(xi, 0.0) / (1 - eps) + pad
                hi = _two_by_two(theta, r, bh)
                out["hi_any"] = min(out["hi_any"], hi)
                out["last"] = (bh, k)
                if bh < theta and hi < out["hi"]:
                    out.update(hi=hi, beta_hat=bh, steps=k, eps=eps, xi=xi)
                if bh < theta and (hi - theta <= target or theta - bh >= 0.5 * (theta - xi)):
                    return out
            if proving and eps_last < 1 and max(xi, 0.0) / (1 - eps_last) + pad >= theta:
                if math.isfinite(out["hi"]):
                    return out  # a gap was shown earlier: keep that look
                proving, resolving = False, resolve  # hopeless: no look can show a gap now
        if last:
            break
        be[k - 1] = b
    return out


def _guard_ritz(A: Any, X: np.ndarray, s: np.ndarray, q0: np.ndarray) -> np.ndarray:
    """The guard's Ritz vector ``sum_k s_k q_k``, by replaying its recurrence from ``q0``."""
    Xt = np.ascontiguousarray(X.T)
    y = np.zeros(A.shape[0])
    for k, (q, _, _) in enumerate(_guard_recurrence(A, Xt, q0)):
        y = _axpy(q, y, a=float(s[k]))
        if k + 1 == len(s):
            break
    return y


def _lanczos_ritz(
    A: Any, p: int, rng: np.random.Generator, tol: float, mmax: int = 150, stats: dict | None = None
) -> np.ndarray | None:
    """Ritz vectors of the top of the spectrum of ``A`` from a plain Lanczos run (random start,
    basis kept); ``None`` if it breaks down at once.

    The top Ritz pair's residual estimate ``b_m |s_m1|`` is checked at every step. Once it is
    below ``tol * theta_1`` the run stops if the top ``p`` pairs have converged, or if the gap
    guard that follows is predicted to be cheap for the top pair alone: about
    ``ln(1.648 sqrt(n) / delta) / (2 sqrt(1 - theta_2 / theta_1))`` steps, at most twice the
    steps spent here (and at least 40). Otherwise it goes on (up to ``mmax`` steps) so that a
    close second eigenvalue can join the block, orthogonalizing each new Lanczos vector against
    the converged top Ritz vector (selective orthogonalization, Parlett-Scott: without it the
    recurrence would grow copies of the converged pair). Only an estimate: every bound built on
    the vectors is re-verified from explicit residuals, so a poor block costs a fallback, not a
    wrong bracket. ``stats["next"]`` receives the Ritz value below the block (an estimate of the
    top of its complement, for :func:`_guard_looks`).
    """
    n = A.shape[0]
    mmax = max(1, min(mmax, n - 1))
    q = rng.standard_normal(n)
    V = [q / _nrm2(q)]  # the Lanczos vectors (each freshly allocated by A @ v, kept as is)
    al = np.empty(mmax)
    be = np.empty(mmax)
    b_prev = 0.0
    L = _guard_L(n, LANCZOS_DELTA / 64)
    Yc: np.ndarray | None = None  # converged top Ritz vector, for selective orthogonalization

    def ritz(S: np.ndarray) -> np.ndarray:
        Y = np.zeros((S.shape[1], n))
        for k in range(S.shape[0]):
            for c in range(S.shape[1]):
                Y[c] = _axpy(V[k], Y[c], a=S[k, c])
        return Y.T

    for m in range(1, mmax + 1):
        v = V[m - 1]
        w = A @ v
        a = float(v @ w)
        w = _axpy(v, w, a=-a)
        if m > 1:
            w = _axpy(V[m - 2], w, a=-b_prev)
        if Yc is not None:
            w = _axpy(Yc, w, a=-float(Yc @ w))
        b = _nrm2(w)
        al[m - 1] = a
        final = m == mmax or b <= 1e-300
        # convergence checks: every step at first, then every 2nd / 4th (a check costs about a
        # product with a sparse matrix of 10^4 - 10^5 nonzeros)
        if final or (m >= 2 and (m <= 10 or (m <= 40 and m % 2 == 0) or m % 4 == 0)):
            top = min(p + 1, m)
            th, S = sla.eigh_tridiagonal(al[:m], be[: m - 1], select="i", select_range=(m - top, m - 1))
            th, S = th[::-1], S[:, ::-1]  # descending
            est = b * np.abs(S[-1, :])
            t1 = max(abs(th[0]), 1e-300)
            if est[0] <= tol * t1 or final:
                nconv = 1
                while nconv < min(p, top) and est[nconv] <= tol * t1:
                    nconv += 1
                cheap = top < 2 or L / (2 * math.sqrt(max(1 - th[1] / t1, 1e-300))) <= 2 * max(m, 20)
                if final or nconv >= p or cheap:
                    if stats is not None:
                        stats["next"] = float(th[nconv]) if nconv < top else math.nan
                        stats["steps"] = m
                    return ritz(S[:, :nconv])
                if Yc is None:
                    y = ritz(S[:, :1])[:, 0]
                    Yc = y / _nrm2(y)
        if b <= 1e-300:
            return None
        be[m - 1] = b
        w *= 1.0 / b
        V.append(w)
        b_prev = b
    return None


def lanczos_lambda_max(
    A: Any,
    *,
    delta: float = LANCZOS_DELTA,
    seed: Any = None,
    block: int = 2,
    eigsh_tol: float = 1e-7,
    kmax: int = 300,
    target_rtol: float = 1e-11,
) -> tuple[EigBound | None, dict]:
    """Lanczos bracket of ``lambda_max`` of a sparse symmetric positive semidefinite ``A``.

    Cost: about ``(ln(1/tol) + ln(1.648 sqrt(n) / delta)) / (2 sqrt(g))`` products with ``A``
    (``g`` the relative gap below the block) plus O(n) work per product; memory O(nnz + m n)
    for the ``m <= 150`` Lanczos vectors of step 1.

    Steps (at most ``p = block`` Ritz vectors):

    1. A plain Lanczos run from a random start (``_lanczos_ritz``, stopped as soon as the
       top Ritz pair has converged and the guard of step 4 is predicted to be cheap) gives up
       to ``p`` Ritz vectors;
       ``X`` (n x p) is their QR orthonormalization, ``Theta = X^T A X``, ``R = A X - X Theta``
       (formed explicitly).
    2. **Lower bound (deterministic).** ``y = X s`` for the top eigenvector s of ``Theta``; its
       Rayleigh quotient minus a rounding bound is ``<= lambda_max`` (Courant-Fischer).
    3. **Block bound (deterministic, given beta).** For a unit vector ``z = X a + w`` with
       ``w ⊥ X``: ``z^T A z = a^T Theta a + 2 a^T R^T w + w^T A w <= theta ||a||^2 +
       2 r ||a|| ||w|| + beta ||w||^2``, with ``theta = lambda_max(Theta)``, ``r = ||R||_2 <=
       ||R||_F`` and ``beta = lambda_max`` of ``A`` compressed to ``X^⊥``; hence
       ``lambda_max(A) <= lambda_max([[theta, r], [r, beta]])``, ``<= theta + r^2 / (theta -
       beta)`` when ``beta < theta`` (a Kahan-Parlett-Jiang type residual bound).
       ``theta``, ``r`` enter with rounding bounds, plus a pad for the departure of X from
       orthonormality (first order).
    4. **Gap guard (probabilistic).** ``beta`` is bounded by a plain Lanczos run on
       ``P A P`` (``P = I - X X^T``) from ``P g``, g standard normal from ``seed`` (fresh
       entropy by default; the seed is recorded): ``P g`` is uniformly distributed on the
       sphere of ``X^⊥`` and the compression is PSD, so the Kuczynski-Wozniakowski bound
       (``_kw_eps``) gives ``beta <= xi / (1 - eps)`` except with probability ``delta``
       (split by a union bound over the two attempts and the looks at the Ritz value, one
       at steps fixed in advance by ``_guard_looks``). The probability is over the start
       vector, for a matrix not chosen with
       knowledge of the seed, and is the exact-arithmetic one: the recurrence runs in floating
       point without full re-orthogonalization, which only duplicates converged Ritz values
       (Paige; Greenbaum 1989) and is not covered by the theorem; a pad of
       ``64 k u ||A||_inf`` covers the rounding of the Ritz value itself.

    5. **Retry.** When the guard shows that no gap can be proven (its Ritz value rose too
       close to ``theta``), it converges its own top Ritz pair instead: a direction of the
       complement near or above ``theta`` (a missed copy of a repeated eigenvalue, or the
       top eigenvector if the block missed it). That vector (recomputed by replaying the
       guard's recurrence, so no basis is stored) joins the block, and steps 2-4 are redone
       with a fresh start and the other half of ``delta``.

    What is deterministic: ``lo``, and ``hi`` *given* ``beta <= beta_hat``. What holds with
    probability ``>= 1 - delta``: ``beta <= beta_hat``, hence ``hi``. When no attempt shows
    ``beta_hat < theta`` within ``kmax`` steps (the top eigenvalues cluster within the
    guard's resolution) the function returns ``(None, info)`` and the caller falls back;
    ``info["hi_any"]`` is then the smallest block bound ``lambda_max([[theta, r], [r,
    beta_hat]])`` over all looks, still an upper bound with probability ``>= 1 - delta``
    (loose: about ``beta_hat``); ``info["attempts"]`` has the diagnostics of each attempt.

    Parameters
    ----------
    A : scipy.sparse matrix, shape (n, n)
        Symmetric positive semidefinite matrix in CSR form (e.g. ``L_M``).
    delta : float
        Failure probability of the gap guard, in ``(0, 1)``.
    seed : int or None, optional
        Seed of the random start vectors (``numpy.random.SeedSequence``; default: fresh
        entropy, recorded in the diagnostics and the detail string).
    block : int
        Largest number ``p`` of Ritz vectors in the block (clipped to ``[1, n - 2]``).
    eigsh_tol : float
        Relative residual tolerance at which a Ritz pair counts as converged (step 1, and
        the retry of step 5).
    kmax : int
        Largest number of steps of each gap-guard run.
    target_rtol : float
        The guard stops once ``hi`` is within ``target_rtol * lambda`` of the block's
        ``theta`` (or within its rounding bound).

    Returns
    -------
    bound : EigBound or None
        The bracket (``method="rayleigh+lanczos-gap"``), or ``None`` when no gap could be shown.
    info : dict
        Diagnostics (``theta``, ``r``, ``beta_hat``, ``steps``, ``eps``, ``block``, ``seed_entropy``,
        ``rayleigh``, ``rounding``, ``hi_any``, ``attempts``...).

    Raises
    ------
    ArgumentError
        If ``delta`` is not in ``(0, 1)``.
    """
    n = A.shape[0]
    if not (0 < delta < 1):
        raise ArgumentError(f"delta must be in (0, 1), got {delta!r}")
    p = int(min(max(block, 1), n - 2))
    absA = abs(A)
    scale = float(np.max(absA @ np.ones(n))) if n else 0.0  # ||A||_inf >= ||A||_2
    row_nnz = int(np.max(np.diff(A.indptr))) if n else 1
    ss = np.random.SeedSequence(seed)
    rng = np.random.default_rng(ss)
    info: dict = {}
    attempts: list[dict] = []
    hi_any = math.inf
    stats: dict = {}
    Xe = _lanczos_ritz(A, p, rng, eigsh_tol, stats=stats)
    beta_est = stats.get("next", math.nan)
    source = "lanczos"
    for attempt in range(2):  # two attempts at most, each with half the failure budget (union bound)
        if Xe is None:
            break
        eb, info = _block_bracket(
            A,
            Xe,
            absA,
            scale,
            row_nnz,
            delta / 2,
            rng,
            kmax,
            target_rtol,
            ss,
            source,
            delta,
            eigsh_tol,
            beta_est=beta_est,
            resolve=attempt == 0,
        )
        X = info.pop("X")
        absorb = info.pop("absorb")
        attempts.append(dict(info))
        info["attempts"] = attempts
        if eb is not None:
            return eb, info
        hi_any = min(hi_any, info["hi_any"])
        info["hi_any"] = hi_any
        if absorb is None or len(attempts) == 2:
            break
        # the guard converged a direction of the complement that blocks the gap: add it
        Xe = np.column_stack([X, _guard_ritz(A, X, *absorb)])
        source = "lanczos+guard"
        beta_est = math.nan
    return None, info


def _block_bracket(
    A: Any,
    Xe: np.ndarray,
    absA: Any,
    scale: float,
    row_nnz: int,
    delta: float,
    rng: np.random.Generator,
    kmax: int,
    target_rtol: float,
    ss: Any,
    source: str,
    delta_total: float,
    tol: float = 1e-7,
    *,
    beta_est: float = math.nan,
    resolve: bool = True,
) -> tuple[EigBound | None, dict]:
    """Steps 1-4 of :func:`lanczos_lambda_max` for one Ritz block ``Xe``."""
    n = A.shape[0]
    X, _ = np.linalg.qr(Xe)
    if X.shape[1] > 1:
        # Rayleigh-Ritz in the block; keep the top Ritz vector and those that converged (an
        # unconverged one would only inflate the block residual r)
        T0 = X.T @ (A @ X)
        w0, S0 = np.linalg.eigh(0.5 * (T0 + T0.T))
        Y = X @ S0[:, ::-1]
        res = np.linalg.norm(A @ Y - Y * w0[::-1], axis=0)
        keep = res <= max(res[0], 1e-6 * abs(w0[-1]))
        keep[0] = True
        X, _ = np.linalg.qr(Y[:, keep])
    p = X.shape[1]
    AX = A @ X
    Theta = X.T @ AX
    Theta = 0.5 * (Theta + Theta.T)
    ev, S = np.linalg.eigh(Theta)
    y = X @ S[:, -1]
    rho, rnd, _ = _rayleigh(A, y, row_nnz, absA)
    absX = np.abs(X)
    g = _gamma(row_nnz + n + p + 2)
    # rounding of Theta (entries of X^T A X) and of its eigenvalue, and of R = A X - X Theta
    absAX = absA @ absX
    theta_err = 2 * g * float(np.linalg.norm(absX.T @ absAX)) + 4 * p * _U * float(np.max(np.abs(ev)))
    R = AX - X @ Theta
    r = float(np.linalg.norm(R))
    r_err = 2 * g * float(np.linalg.norm(absAX + absX @ np.abs(Theta)))
    orth = float(np.linalg.norm(X.T @ X - np.eye(p)))
    theta_up = float(ev[-1]) + theta_err + 4 * orth * scale
    r_up = r * (1 + 4 * g) + r_err + 4 * orth * scale
    pad = 64 * kmax * _U * scale
    target = max(target_rtol * abs(rho), 4 * rnd)
    g_out = _deflated_lanczos(
        A, X, theta_up, r_up, delta, rng, kmax, target, pad, tol, beta_est=beta_est, resolve=resolve
    )
    hi, bh, k, eps = g_out["hi"], g_out["beta_hat"], g_out["steps"], g_out["eps"]
    resolved = bh < theta_up and math.isfinite(hi)
    bh_last, k_last = g_out["last"]
    info = {
        "theta": theta_up,
        "r": r_up,
        "beta_hat": bh if resolved else bh_last,
        "steps": k if resolved else k_last,
        "eps": eps,
        "xi": g_out["xi"],
        "block": p,
        "source": source,
        "seed_entropy": ss.entropy,
        "rayleigh": rho,
        "rounding": rnd,
        "hi_any": max(g_out["hi_any"], rho),
        "X": X,
        "absorb": g_out["absorb"],
    }
    if not resolved:
        return None, info
    lo = rho - rnd
    detail = (
        f"lo: Rayleigh quotient of the top Ritz vector of a {p}-vector {source} block (rounding "
        f"{rnd:.1e}; deterministic); hi = lambda_max([[theta, r], [r, beta_hat]]) with theta = "
        f"{theta_up:.15g}, block residual r = {r_up:.2e} (deterministic, given beta <= beta_hat) and "
        f"beta_hat = {bh:.10g} >= lambda_max of L_M compressed to the complement of the block, "
        f"which holds with probability >= 1 - {delta_total:.0e} over a random start (Lanczos gap "
        f"guard, {k} steps, Kuczynski-Wozniakowski eps = {eps:.2e}, seed entropy {ss.entropy}); the "
        f"guard proves the gap theta - beta_hat = {theta_up - bh:.3g} > 0"
    )
    return EigBound(rho, lo, max(hi, rho), "rayleigh+lanczos-gap", detail), info


# ==================================================================== the Network
@dataclass(frozen=True, eq=False)
class Network:
    """Weighted graph of M agents with pinning gains (immutable; build with the constructors).

    Agents are addressed in two ways. *Indices* ``0..M-1`` are rows/columns of ``L``,
    ``P``, ``L_M`` and are used by :attr:`edges`, :attr:`pinned`, :attr:`pinning`,
    :attr:`degree`. *Labels* (``labels``) are the agents' identities; they survive
    :meth:`without` and are used in messages, :meth:`without`, :meth:`cut_vertices` and
    :meth:`critical_agents`. A freshly built network has ``labels == (0, ..., M-1)``.

    Constructors: :meth:`from_edges`, :meth:`from_adjacency`, :meth:`from_networkx`,
    :meth:`ring`, :meth:`path`, :meth:`complete`, :meth:`star`, and
    :func:`nisynth.network.network_from_dict` for a problem file's ``[network]`` table. The
    dataclass constructor itself takes the internal, already validated edge and pinning arrays
    and is not meant to be called directly.

    Attributes
    ----------
    M : int
        Number of agents (``>= 1``).
    labels : tuple of int
        The agents' identities, one per index, distinct.
    name : str
        Optional name, used in ``repr`` and reports (``""`` for none).
    directed : bool
        True for a directed network (built by :meth:`from_adjacency` with
        ``directed_ok=True``), which violates Assumption 1; such a network serves as a
        counterexample only.
    """

    M: int
    _i: np.ndarray = field(repr=False)
    _j: np.ndarray = field(repr=False)
    _w: np.ndarray = field(repr=False)
    _p: np.ndarray = field(repr=False)
    labels: tuple[int, ...] = ()
    name: str = ""
    directed: bool = False
    _origin: Network | None = field(default=None, repr=False)
    _removed: tuple[int, ...] = field(default=(), repr=False)
    _cache: dict = field(default_factory=dict, repr=False)

    # ------------------------------------------------------------ constructors
    @staticmethod
    def _check_M(M: Any) -> int:
        if isinstance(M, bool) or not isinstance(M, (Integral, np.integer)) or int(M) < 1:
            raise NetworkError(f"number of agents M must be an integer >= 1, got {M!r}")
        return int(M)

    @staticmethod
    def _pinning_fast(M: int, pinning: Any) -> np.ndarray | None:
        """Vectorized :meth:`_pinning_vector` for the plain cases (a dict of integer agents to real
        gains, a length-M numeric sequence); ``None`` when a rule is broken (the loop names it)."""
        if isinstance(pinning, Mapping):
            keys, vals = list(pinning.keys()), list(pinning.values())
            if not keys:
                return np.zeros(M)
            if not (
                _num_types(set(map(type, keys)), ints_only=True)
                and _num_types(set(map(type, vals)), ints_only=False)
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
            if not _num_types(set(map(type, pinning)), ints_only=False):
                return None
            p = np.array(pinning, dtype=float)
        else:
            return None
        if not np.all(np.isfinite(p)) or np.any(p < 0):
            return None
        return p

    @staticmethod
    def _pinning_vector(M: int, pinning: Any) -> np.ndarray:
        fast = None if pinning is None else Network._pinning_fast(M, pinning)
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
            i = _as_int(a, "pinning agent")
            if not 0 <= i < M:
                raise NetworkError(
                    f"pinning names agent {i}, but the network has M = {M} agents (0..{M - 1})"
                )
            gv = _as_weight(g, f"pinning gain of agent {i}")
            if gv < 0:
                raise NetworkError(
                    f"pinning gain of agent {i} is {gv!r}; pinning gains must be >= 0 (P = diag(p_i) >= 0)"
                )
            p[i] = gv
        return p

    @staticmethod
    def _labels(M: int, labels: Any) -> tuple[int, ...]:
        if labels is None:
            return tuple(range(M))
        if isinstance(labels, (list, tuple)) and _num_types(set(map(type, labels)), ints_only=True):
            lab = tuple(map(int, labels))
        else:
            lab = tuple(_as_int(x, "label") for x in labels)
        if len(lab) != M:
            raise NetworkError(f"labels has {len(lab)} entries but the network has M = {M} agents")
        if len(set(lab)) != M:
            seen: set[int] = set()
            dup = sorted({x for x in lab if x in seen or seen.add(x)})
            raise NetworkError(f"labels must be distinct; repeated: {dup}")
        return lab

    @classmethod
    def _make(
        cls,
        M: int,
        i: np.ndarray,
        j: np.ndarray,
        w: np.ndarray,
        p: np.ndarray,
        labels: tuple[int, ...],
        name: str,
        directed: bool = False,
        origin: Network | None = None,
        removed: tuple[int, ...] = (),
    ) -> Network:
        keep = w != 0
        if not np.all(keep):
            i, j, w = i[keep], j[keep], w[keep]
        i, j = np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64)
        key = i * M + j
        if key.size > 1 and not np.all(key[1:] > key[:-1]):  # not yet in (i, j) order
            order = np.argsort(key, kind="stable")
            i, j, w = i[order], j[order], w[order]
        return cls(
            M,
            _ro(i, np.int64),
            _ro(j, np.int64),
            _ro(w, float),
            _ro(p, float),
            labels,
            str(name),
            directed,
            origin,
            removed,
        )

    @classmethod
    def from_edges(
        cls,
        M: int,
        edges: Iterable[Sequence[Any]],
        pinning: Any,
        *,
        labels: Sequence[int] | None = None,
        name: str = "",
    ) -> Network:
        """Undirected network from an edge list.

        Parameters
        ----------
        M : int
            Number of agents (indices ``0..M-1``).
        edges : iterable of (i, j) or (i, j, w)
            Undirected edges; ``w`` defaults to 1. ``(i, j)`` and ``(j, i)`` are the same edge
            (a repeat with the same weight is accepted, a different weight is an error).
            Zero-weight edges are no edges and are dropped.
        pinning : dict {agent: gain} or sequence of M gains
        labels : sequence of M distinct ints, optional
            Agent identities (default ``0..M-1``).
        name : str

        Raises
        ------
        NetworkError
            Naming the edge/agent: index out of range, self-loop, negative or non-finite
            weight, duplicate edge with different weights, negative or non-finite gain.
        """
        M = cls._check_M(M)
        fast = _edges_fast(M, edges)
        if fast is not None:
            p = cls._pinning_vector(M, pinning)
            return cls._make(M, fast[0], fast[1], fast[2], p, cls._labels(M, labels), name)
        seen: dict[tuple[int, int], float] = {}
        for e in edges:
            try:
                e = tuple(e)
            except TypeError:
                raise NetworkError(f"edge {e!r} must be a pair (i, j) or a triple (i, j, w)") from None
            if len(e) not in (2, 3):
                raise NetworkError(f"edge {e!r} must be a pair (i, j) or a triple (i, j, w)")
            a = _as_int(e[0], f"edge {e!r}: first agent")
            b = _as_int(e[1], f"edge {e!r}: second agent")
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
            w = _as_weight(e[2], f"weight of edge ({a}, {b})") if len(e) == 3 else 1.0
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
        p = cls._pinning_vector(M, pinning)
        ij = np.array(list(seen.keys()), dtype=np.int64).reshape(-1, 2)
        w = np.array(list(seen.values()), dtype=float)
        return cls._make(M, ij[:, 0], ij[:, 1], w, p, cls._labels(M, labels), name)

    @classmethod
    def from_adjacency(
        cls,
        A: Any,
        pinning: Any,
        *,
        labels: Sequence[int] | None = None,
        name: str = "",
        directed_ok: bool = False,
    ) -> Network:
        """Network from a weighted adjacency matrix (dense array-like or scipy.sparse).

        ``A`` must be square, finite, non-negative, with a zero diagonal and (unless
        ``directed_ok``) exactly symmetric. With ``directed_ok=True`` an asymmetric ``A``
        builds a *directed* network (``a_ij > 0``: agent i listens to agent j,
        ``L = diag(A 1) - A``), useful for counterexamples; :meth:`check` then reports the
        violation of Assumption 1.

        Parameters
        ----------
        A : array_like or scipy.sparse matrix, shape (M, M)
            Weighted adjacency matrix; ``a_ij`` is the weight of the edge between agents
            ``i`` and ``j`` (zero: no edge).
        pinning : dict {agent: gain} or sequence of M gains
            Pinning gains ``p_i >= 0`` by agent index.
        labels : sequence of M distinct ints, optional
            Agent identities (default ``0..M-1``).
        name : str
            Name of the network.
        directed_ok : bool
            Accept an asymmetric ``A`` and build a directed network instead of raising.

        Returns
        -------
        Network

        Raises
        ------
        NetworkError
            For a non-square, non-real, non-finite or negative ``A``, a non-zero diagonal
            (self-loop), an asymmetric ``A`` without ``directed_ok``, or bad pinning gains
            or labels.
        """
        if sps.issparse(A) and A.ndim == 2 and np.isrealobj(A.data if hasattr(A, "data") else 0):
            try:
                fast = _upper_from_csr(sps.csr_matrix(A))
            except (TypeError, ValueError):
                fast = None
            if fast is not None:
                M, i, j, w = fast
                p = cls._pinning_vector(M, pinning)
                return cls._make(M, i, j, w, p, cls._labels(M, labels), name)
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
        M = cls._check_M(As.shape[0])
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
        p = cls._pinning_vector(M, pinning)
        lab = cls._labels(M, labels)
        if diff.nnz:
            if not directed_ok:
                k = int(np.argmax(np.abs(diff.data)))
                a, b = int(diff.row[k]), int(diff.col[k])
                raise NetworkError(
                    f"adjacency is not symmetric (a directed graph): a[{a}, {b}] = {float(Acsr[a, b])!r} but "
                    f"a[{b}, {a}] = {float(Acsr[b, a])!r}; Assumption 1 needs an undirected graph "
                    "(pass directed_ok=True to build it anyway as a counterexample)"
                )
            return cls._make(M, r, c, v, p, lab, name, directed=True)
        up = r < c
        return cls._make(M, r[up], c[up], v[up], p, lab, name)

    @classmethod
    def from_networkx(
        cls, G: Any, pinning: Any, weight: str = "weight", *, name: str = "", directed_ok: bool = False
    ) -> Network:
        """Network from a networkx graph.

        Nodes are taken in ``G.nodes`` order; if they are all integers they become the
        labels. ``pinning`` is a dict keyed by node, or a sequence in node order. Missing
        edge weights default to 1. Multigraphs are refused (sum parallel edges first).

        Parameters
        ----------
        G : networkx.Graph or networkx.DiGraph
            The communication graph; a ``DiGraph`` needs ``directed_ok=True``.
        pinning : dict {node: gain} or sequence of gains in node order
            Pinning gains ``p_i >= 0``.
        weight : str
            Name of the edge attribute that holds the weight (an edge without it weighs 1).
        name : str
            Name of the network (default: ``G.name``).
        directed_ok : bool
            For a ``DiGraph``: build a directed network (a counterexample to Assumption 1)
            instead of raising when the adjacency is asymmetric.

        Returns
        -------
        Network

        Raises
        ------
        NetworkError
            For a multigraph, a pinning key that is not a node, or the errors of
            :meth:`from_adjacency`.
        """
        import networkx as nx

        if G.is_multigraph():
            raise NetworkError(
                "multigraphs are not supported: combine parallel edges into one weighted edge first"
            )
        nodes = list(G.nodes)
        idx = dict(zip(nodes, range(len(nodes))))
        if nodes == list(range(len(nodes))) and _num_types(set(map(type, nodes)), ints_only=True):
            labels = None  # the labels are the indices
        else:
            labels = nodes if _num_types(set(map(type, nodes)), ints_only=True) else None
        if isinstance(pinning, Mapping):
            for u in pinning:
                if u not in idx:
                    raise NetworkError(f"pinning names node {u!r}, which is not in the graph")
            pin = {idx[u]: g for u, g in pinning.items()}
        else:
            pin = pinning
        if not G.is_directed() and nodes:
            fast = _networkx_upper(G, nodes, idx, weight)
            if fast is not None:
                M = len(nodes)
                p = cls._pinning_vector(M, pin)
                return cls._make(M, *fast, p, cls._labels(M, labels), name or str(G.name or ""))
        A = nx.to_scipy_sparse_array(G, nodelist=nodes, weight=weight, format="coo")
        if G.is_directed():
            return cls.from_adjacency(
                A, pin, labels=labels, name=name or str(G.name or ""), directed_ok=directed_ok
            )
        return cls.from_adjacency(A, pin, labels=labels, name=name or str(G.name or ""))

    # shapes --------------------------------------------------------------------
    @classmethod
    def ring(cls, M: int, pinning: Any, *, weight: float = 1.0, name: str = "") -> Network:
        """Cycle ``0 - 1 - ... - (M-1) - 0`` with equal weights (M >= 3).

        Parameters
        ----------
        M : int
            Number of agents (``>= 3``).
        pinning : dict {agent: gain} or sequence of M gains
            Pinning gains ``p_i >= 0`` by agent index.
        weight : float
            Weight of every edge.
        name : str
            Name of the network (default ``"ringM"``, e.g. ``"ring5"``).

        Returns
        -------
        Network
        """
        M = cls._check_M(M)
        if M < 3:
            raise NetworkError(f"a ring needs M >= 3 agents, got M = {M} (use path for M = 2)")
        return cls.from_edges(
            M, [(i, (i + 1) % M, weight) for i in range(M)], pinning, name=name or f"ring{M}"
        )

    @classmethod
    def path(cls, M: int, pinning: Any, *, weight: float = 1.0, name: str = "") -> Network:
        """Path ``0 - 1 - ... - (M-1)`` with equal weights.

        Parameters
        ----------
        M : int
            Number of agents.
        pinning : dict {agent: gain} or sequence of M gains
            Pinning gains ``p_i >= 0`` by agent index.
        weight : float
            Weight of every edge.
        name : str
            Name of the network (default ``"pathM"``, e.g. ``"path5"``).

        Returns
        -------
        Network
        """
        M = cls._check_M(M)
        return cls.from_edges(M, [(i, i + 1, weight) for i in range(M - 1)], pinning, name=name or f"path{M}")

    @classmethod
    def complete(cls, M: int, pinning: Any, *, weight: float = 1.0, name: str = "") -> Network:
        """Complete graph on M agents with equal weights.

        Parameters
        ----------
        M : int
            Number of agents.
        pinning : dict {agent: gain} or sequence of M gains
            Pinning gains ``p_i >= 0`` by agent index.
        weight : float
            Weight of every edge.
        name : str
            Name of the network (default ``"completeM"``, e.g. ``"complete5"``).

        Returns
        -------
        Network
        """
        M = cls._check_M(M)
        return cls.from_edges(
            M,
            [(i, j, weight) for i in range(M) for j in range(i + 1, M)],
            pinning,
            name=name or f"complete{M}",
        )

    @classmethod
    def star(cls, M: int, pinning: Any, *, weight: float = 1.0, name: str = "") -> Network:
        """Star with hub 0 joined to agents ``1..M-1``, with equal weights.

        Parameters
        ----------
        M : int
            Number of agents.
        pinning : dict {agent: gain} or sequence of M gains
            Pinning gains ``p_i >= 0`` by agent index.
        weight : float
            Weight of every edge.
        name : str
            Name of the network (default ``"starM"``, e.g. ``"star5"``).

        Returns
        -------
        Network
        """
        M = cls._check_M(M)
        return cls.from_edges(M, [(0, i, weight) for i in range(1, M)], pinning, name=name or f"star{M}")

    # --------------------------------------------------------------- matrices
    @property
    def edges(self) -> tuple[tuple[int, int, float], ...]:
        """``(i, j, w)`` by index, ``i < j`` (undirected); for a directed network every arc
        ``a_ij = w`` is listed."""
        return tuple((int(a), int(b), float(c)) for a, b, c in zip(self._i, self._j, self._w))

    @property
    def pinning(self) -> np.ndarray:
        """Pinning gains ``p_i`` by index (read-only)."""
        return self._p

    @property
    def pinned(self) -> tuple[int, ...]:
        """Indices of agents with ``p_i > 0``."""
        return tuple(int(k) for k in np.flatnonzero(self._p > 0))

    def _cached(self, key: str, fn):
        if key not in self._cache:
            self._cache[key] = fn()
        return self._cache[key]

    @property
    def adjacency_sparse(self) -> sps.csr_matrix:
        """Weighted adjacency ``A`` (CSR, read-only)."""

        def build():
            if self.directed:
                return _ro_sparse(sps.csr_matrix((self._w, (self._i, self._j)), shape=(self.M, self.M)))
            return _sym_csr(self.M, self._i, self._j, self._w, None, 1.0)

        return self._cached("A", build)

    @property
    def degree(self) -> np.ndarray:
        """Weighted degrees ``deg_i = sum_j a_ij`` (read-only)."""

        def build():
            if self.directed:
                return _ro(np.bincount(self._i, self._w, minlength=self.M))
            return _ro(np.bincount(self._i, self._w, self.M) + np.bincount(self._j, self._w, self.M))

        return self._cached("deg", build)

    def _laplacian(self, diag: np.ndarray) -> sps.csr_matrix:
        if self.directed:
            return _ro_sparse(sps.diags(diag) - self.adjacency_sparse)
        return _sym_csr(self.M, self._i, self._j, self._w, diag, -1.0)

    @property
    def L_sparse(self) -> sps.csr_matrix:
        """Laplacian ``L = diag(A 1) - A`` (CSR, read-only); ``L 1 = 0``."""
        return self._cached("L", lambda: self._laplacian(self.degree))

    @property
    def P_sparse(self) -> sps.csr_matrix:
        """Pinning matrix ``P = diag(p)`` (CSR, read-only)."""
        return self._cached("P", lambda: _ro_sparse(sps.diags(self._p)))

    @property
    def LM_sparse(self) -> sps.csr_matrix:
        """``L_M = L + P`` (CSR, read-only; canonical: sorted indices, no repeats, no explicit
        zeros), assembled once from the edge arrays in linear time (``_sym_csr``)."""
        return self._cached("LM", lambda: self._laplacian(self.degree + self._p))

    def _dense(self, key: str) -> np.ndarray:
        if self.M > DENSE_MAX:
            raise NetworkError(
                f"network has M = {self.M} agents (> {DENSE_MAX}); a dense {key} would "
                f"need {8 * self.M**2 / 1e9:.1f} GB — use {key}_sparse"
            )
        return self._cached(key + "_dense", lambda: _ro(getattr(self, key + "_sparse").toarray()))

    @property
    def L(self) -> np.ndarray:
        """Dense Laplacian (read-only)."""
        return self._dense("L")

    @property
    def P(self) -> np.ndarray:
        """Dense pinning matrix (read-only)."""
        return self._dense("P")

    @property
    def LM(self) -> np.ndarray:
        """Dense ``L_M = L + P`` (read-only)."""
        return self._dense("LM")

    # ------------------------------------------------------------ structure
    def to_networkx(self):
        """networkx ``Graph`` (``DiGraph`` if directed) on the labels; node attribute
        ``pinning``, edge attribute ``weight``."""
        import networkx as nx

        G = nx.DiGraph(name=self.name) if self.directed else nx.Graph(name=self.name)
        for k, lab in enumerate(self.labels):
            G.add_node(lab, pinning=float(self._p[k]))
        for a, b, w in self.edges:
            G.add_edge(self.labels[a], self.labels[b], weight=w)
        return G

    def _index_graph(self):
        import networkx as nx

        G = nx.DiGraph() if self.directed else nx.Graph()
        G.add_nodes_from(range(self.M))
        G.add_weighted_edges_from(self.edges)
        return G

    def _component_labels(self) -> tuple[int, np.ndarray]:
        """``(count, component index of each agent)`` of the agents' graph (weakly connected
        components if directed), by ``scipy.sparse.csgraph.connected_components`` (cached)."""

        def build():
            from scipy.sparse.csgraph import connected_components

            if self.directed:
                n, lab = connected_components(self.adjacency_sparse, directed=True, connection="weak")
            else:
                # the weakly connected components of the strictly upper triangle U of A are the
                # components of the graph; U's CSR comes straight from the sorted edge arrays
                M = self.M
                it = np.int32 if len(self._i) < np.iinfo(np.int32).max else np.int64
                ptr = np.zeros(M + 1, dtype=it)
                np.cumsum(np.bincount(self._i, minlength=M), out=ptr[1:])
                U = sps.csr_matrix((np.ones(len(self._j)), self._j.astype(it), ptr), shape=(M, M))
                n, lab = connected_components(U, directed=True, connection="weak")
            return int(n), _ro(lab)

        return self._cached("components", build)

    @property
    def is_connected(self) -> bool:
        """Whether the agents' own graph (without the leader) is connected."""
        return self._component_labels()[0] == 1

    def components(self) -> tuple[tuple[int, ...], ...]:
        """Connected components of the agents' graph, as sorted tuples of labels."""
        n, lab = self._component_labels()
        labels = np.asarray(self.labels)
        out = [tuple(sorted(labels[lab == c].tolist())) for c in range(n)]
        return tuple(sorted(out))

    def unreachable(self) -> tuple[int, ...]:
        """Labels of agents with no path to a pinned agent (for a directed network: no path
        along ``a_ij > 0`` arcs, i.e. the leader's information never arrives).

        Undirected: the agents whose connected component (``scipy.sparse.csgraph``) holds no
        pinned agent; linear in the number of edges, cached.
        """

        def build():
            if self.directed:
                import networkx as nx

                G = self._index_graph()
                pinned = set(self.pinned)
                reach = set(pinned)
                for v in pinned:
                    reach |= nx.ancestors(G, v)
                bad = np.array([k for k in range(self.M) if k not in reach], dtype=np.int64)
            else:
                n, lab = self._component_labels()
                ok = np.zeros(n, dtype=bool)
                ok[lab[self._p > 0]] = True
                bad = np.flatnonzero(~ok[lab])
            labels = np.asarray(self.labels)
            return tuple(sorted(int(x) for x in labels[bad]))

        return self._cached("unreachable", build)

    def violations(self) -> tuple[str, ...]:
        """Every violation of Assumption 1, one sentence each (empty when it holds)."""
        out = []
        if self.directed:
            A = self.adjacency_sparse
            diff = (A - A.T).tocoo()
            diff.eliminate_zeros()
            k = int(np.argmax(np.abs(diff.data)))
            a, b = int(diff.row[k]), int(diff.col[k])
            la, lb = self.labels[a], self.labels[b]
            out.append(
                f"graph is directed: a[{la}, {lb}] = {float(A[a, b])!r} but a[{lb}, {la}] = "
                f"{float(A[b, a])!r} ({diff.nnz // 2 or 1} asymmetric pair(s)); Assumption 1 needs "
                "an undirected graph, and L_M is not symmetric"
            )
        if not np.any(self._p > 0):
            out.append(
                "no agent is pinned (every pinning gain is 0): the leader reaches no agent and "
                "L_M = L is singular (L 1 = 0)"
            )
        else:
            bad = self.unreachable()
            if bad:
                out.append(
                    f"graph is not connected: agents {_fmt_set(bad)} cannot reach a pinned agent "
                    "(their component has no path to the leader, so L_M is singular)"
                )
        return tuple(out)

    def check(self) -> Network:
        """Return ``self`` if Assumption 1 holds, else raise :class:`AssumptionError`.

        Assumption 1 (paper): undirected graph, connected once the leader node is added
        (joined to the pinned agents), i.e. every agent has a path to a pinned agent; this is
        equivalent to ``L_M = L_M^T > 0`` (module docstring). The message names the agents
        (by label) that break it.
        """
        v = self._cached("violations", self.violations)
        if v:
            raise AssumptionError("Assumption 1 violated: " + "; ".join(v))
        return self

    def is_valid(self) -> bool:
        """``True`` iff Assumption 1 holds."""
        return not self._cached("violations", self.violations)

    def index_of(self, label: int) -> int:
        """Index of the agent with this label.

        Parameters
        ----------
        label : int
            The agent's label (identity).

        Returns
        -------
        int
            Its row/column in ``L``, ``P`` and ``L_M``.

        Raises
        ------
        NetworkError
            If no agent has this label.
        """
        try:
            return self.labels.index(int(label))
        except ValueError:
            raise NetworkError(f"no agent with label {label!r}; labels are {list(self.labels)}") from None

    # ------------------------------------------------------ removal and repair
    def without(self, agents: int | Iterable[int]) -> Network:
        """A new network with the agents (by label) removed, their edges dropped, re-indexed.

        The labels of the remaining agents are kept, and the result remembers the original
        network so that :meth:`repair` can use hop distances in it.

        Parameters
        ----------
        agents : int or iterable of int
            Label(s) of the agents to remove.

        Returns
        -------
        Network
            The reduced network (Assumption 1 may no longer hold; see :meth:`repair`).

        Raises
        ------
        NetworkError
            If a label is unknown or no agent would remain.
        """
        drop = {agents} if isinstance(agents, (Integral, np.integer)) else set(agents)
        gone = {self.index_of(a) for a in drop}
        keep = [k for k in range(self.M) if k not in gone]
        if not keep:
            raise NetworkError(f"removing agents {_fmt_set(drop)} leaves no agent")
        new = {old: n for n, old in enumerate(keep)}
        sel = np.array([a in new and b in new for a, b in zip(self._i, self._j)], dtype=bool)
        i = np.array([new[a] for a in self._i[sel]], dtype=np.int64)
        j = np.array([new[b] for b in self._j[sel]], dtype=np.int64)
        origin = self._origin or self
        removed = self._removed + tuple(sorted(self.labels[k] for k in gone))
        return Network._make(
            len(keep),
            i,
            j,
            self._w[sel],
            self._p[keep],
            tuple(self.labels[k] for k in keep),
            self.name,
            self.directed,
            origin,
            removed,
        )

    def repair(self, strategy: str = "pin") -> tuple[Network, list[str]]:
        """Restore Assumption 1 after agents were removed; returns ``(network, actions)``.

        ``strategy="pin"``: every component that has no pinned agent gets one — its agent
        closest (fewest hops in the original network, if known) to a lost pinned agent, with
        that agent's gain; if no pinned agent was lost (a cut vertex was removed), the agent
        closest to a surviving pinned agent, with that agent's gain; without history, the
        lowest label with the largest gain present (1.0 if none).

        ``strategy="connect"``: every unpinned component is joined by one unit-weight edge
        to a pinned component, between the pair of agents closest in the original network
        (lowest labels without history). If no agent is pinned at all, edges cannot help and
        one agent is re-pinned as in ``"pin"`` (logged).

        Directed networks cannot be repaired (NetworkError). Each action is logged as a
        sentence naming labels and gains.

        Parameters
        ----------
        strategy : {"pin", "connect"}
            Re-pin one agent per unpinned component, or join each unpinned component to a
            pinned one by an edge.

        Returns
        -------
        network : Network
            The repaired network (``self`` if Assumption 1 already holds).
        actions : list of str
            One sentence per change made (empty if none was needed).
        """
        if strategy not in ("pin", "connect"):
            raise ArgumentError(f"repair strategy must be 'pin' or 'connect', got {strategy!r}")
        if self.directed:
            raise NetworkError(
                "a directed network cannot be repaired into an undirected one; "
                "rebuild it with symmetric weights"
            )
        if self.is_valid():
            return self, []
        import networkx as nx

        actions: list[str] = []
        p = np.array(self._p, dtype=float)
        edges = list(self.edges)
        origin = self._origin
        OG = origin.to_networkx() if origin is not None else None
        lost_pinned = (
            [] if origin is None else [lab for lab in self._removed if origin._p[origin.index_of(lab)] > 0]
        )

        def hops_from(sources: list[int]) -> dict[int, int]:
            if OG is None or not sources:
                return {}
            return dict(nx.multi_source_dijkstra_path_length(OG, set(sources), weight=None))

        def comps_now():
            G = nx.Graph()
            G.add_nodes_from(range(self.M))
            G.add_edges_from((a, b) for a, b, _ in edges)
            return [sorted(c, key=lambda k: self.labels[k]) for c in nx.connected_components(G)]

        def origin_gain(lab: int) -> float:
            return float(origin._p[origin.index_of(lab)]) if origin is not None else 1.0

        def pin_component(comp: list[int]) -> None:
            if lost_pinned:
                srcs = lost_pinned
            elif origin is not None:
                srcs = [origin.labels[k] for k in origin.pinned]
            else:
                srcs = []
            dist = hops_from(srcs)
            if dist:
                best = min(comp, key=lambda k: (dist.get(self.labels[k], math.inf), self.labels[k]))
                lab = self.labels[best]
                d = dist.get(lab, math.inf)
                # nearest source to this agent
                src = min(srcs, key=lambda s: (_hop(OG, s, lab), s))
                gain = origin_gain(src)
                why = (
                    f"{d} hop(s) from {'lost ' if lost_pinned else ''}pinned agent {src} in the "
                    "original network"
                    if math.isfinite(d)
                    else "no path in the original network"
                )
            else:
                best = comp[0]
                lab = self.labels[best]
                gain = float(np.max(p)) if np.any(p > 0) else 1.0
                why = "lowest label; no removal history"
                src = None
            p[best] = gain
            actions.append(
                f"pinned agent {lab} with gain {gain:g} (component "
                f"{_fmt_set(self.labels[k] for k in comp)} had no pinned agent; {why}"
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
                    da = dict(nx.single_source_shortest_path_length(OG, self.labels[a]))
                    for b in pinned_agents:
                        d = da.get(self.labels[b], math.inf)
                        key = (d, self.labels[a], self.labels[b])
                        if best is None or key < best[0]:
                            best = (key, a, b)
                (d, _, _), a, b = best
                why = (
                    f"{d} hop(s) apart in the original network"
                    if math.isfinite(d)
                    else "not joined in the original network; lowest labels"
                )
            else:
                a, b = c[0], min(pinned_agents, key=lambda k: self.labels[k])
                why = "lowest labels; no removal history"
            edges.append((min(a, b), max(a, b), 1.0))
            actions.append(
                f"added edge ({self.labels[a]}, {self.labels[b]}) with weight 1 joining "
                f"unpinned component {_fmt_set(self.labels[k] for k in c)} to a pinned one "
                f"({why})"
            )
        ij = np.array([(a, b) for a, b, _ in edges], dtype=np.int64).reshape(-1, 2)
        w = np.array([x for _, _, x in edges], dtype=float)
        out = Network._make(
            self.M, ij[:, 0], ij[:, 1], w, p, self.labels, self.name, False, self._origin, self._removed
        )
        out.check()
        return out, actions

    def cut_vertices(self) -> tuple[int, ...]:
        """Articulation points of the agents' graph (networkx), by label."""
        import networkx as nx

        if self.directed:
            raise NetworkError("cut vertices are defined here for undirected networks only")
        return tuple(sorted(self.labels[k] for k in nx.articulation_points(self._index_graph())))

    def critical_agents(self) -> tuple[int, ...]:
        """Labels of the agents whose removal alone breaks Assumption 1.

        These are the articulation points of the graph augmented with the leader node
        (joined to every pinned agent): cut vertices separating some agents from every
        pinned agent, and the only pinned agent (of a component). A cut vertex with a
        pinned agent on each side is *not* critical. Raises AssumptionError if the network
        already violates Assumption 1.
        """
        import networkx as nx

        self.check()
        G = self._index_graph()
        leader = self.M
        G.add_edges_from((leader, k) for k in self.pinned)
        crit = {k for k in nx.articulation_points(G) if k != leader}
        if self.M == 1:
            crit.add(0)
        return tuple(sorted(self.labels[k] for k in crit))

    # --------------------------------------------------------------- spectrum
    def _require_symmetric(self, what: str) -> None:
        if self.directed:
            raise NetworkError(f"{what} needs a symmetric L_M; this network is directed")

    def eigenvalues(self) -> np.ndarray:
        """All eigenvalues of ``L_M`` in ascending order (dense ``eigh``; M <= 5000)."""
        self._require_symmetric("eigenvalues()")
        if self.M > DENSE_EIG_MAX:
            raise NetworkError(
                f"eigenvalues() is dense and limited to M <= {DENSE_EIG_MAX} agents "
                f"(M = {self.M}); use lambda_max()/lambda_min() or scipy eigsh on "
                "LM_sparse"
            )
        return self._cached("eig", lambda: _ro(np.linalg.eigvalsh(self.LM)))

    def eig(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lambda, V)`` with ``L_M = V diag(lambda) V^T`` (dense, M <= 5000, read-only)."""
        self._require_symmetric("eig()")
        if self.M > DENSE_EIG_MAX:
            raise NetworkError(f"eig() is dense and limited to M <= {DENSE_EIG_MAX} agents")

        def build():
            lam, V = np.linalg.eigh(self.LM)
            return _ro(lam), _ro(V)

        return self._cached("eigh", build)

    def gershgorin_max(self) -> float:
        """``max_i (2 deg_i + p_i)``, an upper bound of ``lambda_max(L_M)`` (Gershgorin)."""
        return float(np.max(2 * self.degree + self._p))

    def lambda_max(self, method: str = "auto", *, delta: float = LANCZOS_DELTA, seed: Any = None) -> EigBound:
        """Bracket ``lo <= lambda_max(L_M) <= hi`` of the largest eigenvalue of ``L_M`` (cached).

        Lower side (every method): the Rayleigh quotient of a computed eigenvector minus its
        rounding bound — every Rayleigh quotient is ``<= lambda_max`` — proven.

        Upper side, by ``method`` (the returned :class:`EigBound`'s ``method`` names what was used;
        every upper side is deterministic except the two Lanczos ones, which hold with
        probability ``>= 1 - delta``):

        ``"dense"`` -> ``"rayleigh+cholesky"``; ``"ldl"`` (alias ``"sparse"``) -> ``"rayleigh+ldl"``
            A floating-point Cholesky (dense) or symmetric LDL^T (SuperLU) of
            ``sigma I - L_M`` with ``sigma`` slightly above the estimate, with a rounding-error
            bound ``err`` (``_psd_lower_bound``), proves ``lambda_max <= sigma + err``
            (deterministic). The sparse factorization's fill-in can make it slow and large
            for big, well-connected graphs.
        ``"lanczos"`` -> ``"rayleigh+lanczos-gap"``
            :func:`nisynth.network.lanczos_lambda_max`: a block bound ``lambda_max <= theta + r^2 /
            (theta - beta)`` from the residual of a Ritz block of at most 2 vectors
            (deterministic given ``beta``), with ``beta`` (the top of the spectrum on the
            complement of the block) bounded by a randomized Lanczos gap guard that holds
            with probability ``>= 1 - delta`` over its random start (not a deterministic
            proof). A direction the guard finds above the gap (a repeated top eigenvalue) is
            added to the block and the guard rerun. Linear time and memory in the edges: about
            as many products with ``L_M`` as ``scipy.sparse.linalg.eigsh`` needs for
            ``lambda_max`` alone, with less work per product.
        Fallbacks
            If the guard cannot separate the top of the spectrum (eigenvalues clustered within
            its resolution), the LDL^T route is used for ``M <= 5000`` (``"rayleigh+ldl"``,
            the detail says why), else the smaller of the Gershgorin bound
            ``max_i (2 deg_i + p_i)`` (``"rayleigh+gershgorin"``, deterministic, loose) and the
            guard's block bound with its Kuczynski-Wozniakowski ``beta_hat``
            (``"rayleigh+lanczos-kw"``, probability ``>= 1 - delta``, loose: about ``beta``).
            If a factorization cannot certify, Gershgorin is used too.

        Parameters
        ----------
        method : {"auto", "dense", "ldl", "sparse", "lanczos"}
            ``"auto"``: dense up to M = 200, LDL^T up to M = 2000, Lanczos above.
        delta : float
            Failure probability of the Lanczos gap guard (``"lanczos"`` only).
        seed : int, optional
            Seed of the guard's random start (default: fresh entropy, recorded in ``detail``).

        Returns
        -------
        EigBound
            The bracket (cached per ``method``, ``delta`` and ``seed``).
        """
        if method not in _LMAX_METHODS:
            raise ArgumentError(f"method must be one of {', '.join(_LMAX_METHODS)}, got {method!r}")
        return self._cached(
            f"lmax:{method}:{delta}:{seed}", lambda: self._extreme(True, method, delta=delta, seed=seed)
        )

    def lambda_min(self, method: str = "auto") -> EigBound:
        """Certified bracket of the smallest eigenvalue of ``L_M`` (see :meth:`lambda_max`).

        Upper side: a Rayleigh quotient. Lower side: a Cholesky / LDL^T of
        ``L_M - sigma I`` with ``sigma`` slightly below the estimate proves
        ``lambda_min >= sigma - err``. ``lo > 0`` proves ``L_M > 0``.

        Parameters
        ----------
        method : {"auto", "dense", "ldl", "sparse"}
            ``"dense"``: dense Cholesky; ``"ldl"`` (alias ``"sparse"``): sparse LDL^T;
            ``"auto"``: dense up to M = 1000, LDL^T above.

        Returns
        -------
        EigBound
            The bracket (cached per method).
        """
        if method not in ("auto", "dense", "sparse", "ldl"):
            raise ArgumentError(f"method must be 'auto', 'dense', 'ldl' or 'sparse', got {method!r}")
        return self._cached(f"lmin:{method}", lambda: self._extreme(False, method))

    def _extreme(self, top: bool, method: str, delta: float = LANCZOS_DELTA, seed: Any = None) -> EigBound:
        self._require_symmetric("lambda_max()/lambda_min()")
        return extreme_bound(
            self.LM_sparse,
            top,
            method,
            delta=delta,
            seed=seed,
            gershgorin=self.gershgorin_max() if top else None,
        )

    def cholesky(self) -> tuple[bool, float]:
        """Plain Cholesky (dense, M <= 1000) or symmetric LDL^T (sparse) of ``L_M``:
        ``(success, smallest pivot)``."""
        self._require_symmetric("cholesky()")
        dense = self.M <= DENSE_BOUND_MAX
        ok, piv, _ = _psd_lower_bound(self.LM_sparse.toarray() if dense else self.LM_sparse, dense)
        return ok, piv

    # ------------------------------------------------------------- rendering
    def to_dict(self) -> dict:
        """JSON/TOML-ready description (``network_from_dict(net.to_dict())`` rebuilds it)."""
        d: dict[str, Any] = {
            "agents": self.M,
            "edges": [[a, b, w] for a, b, w in self.edges],
            "pinning": {str(k): float(self._p[k]) for k in self.pinned},
        }
        if self.name:
            d["name"] = self.name
        if self.labels != tuple(range(self.M)):
            d["labels"] = list(self.labels)
        if self.directed:
            d["directed"] = True
        return d

    def explain(self) -> str:
        """Human-readable summary: the ``repr`` line, then one line per violation of Assumption 1.

        Returns
        -------
        str
        """
        lines = [repr(self)]
        for v in self.violations():
            lines.append(f"  - {v}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        label = f" {self.name!r}" if self.name else ""
        kind = "directed " if self.directed else ""
        status = "holds" if self.is_valid() else "VIOLATED"
        pinned = [self.labels[k] for k in self.pinned]
        return (
            f"<Network{label}: M={self.M} agents, {len(self._w)} {kind}edges, pinned {pinned}, "
            f"Assumption 1 {status}>"
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Network):
            return NotImplemented
        return (
            self.M == other.M
            and self.labels == other.labels
            and self.directed == other.directed
            and self.edges == other.edges
            and np.array_equal(self._p, other._p)
        )

    def __hash__(self) -> int:
        return hash((self.M, self.labels, self.directed, self.edges, tuple(self._p.tolist())))


def _hop(G, a: int, b: int) -> float:
    import networkx as nx

    try:
        return float(nx.shortest_path_length(G, a, b))
    except (nx.NetworkXNoPath, nx.NodeNotFound):
        return math.inf


# ================================================================ problem files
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
                ai = int(a) if isinstance(a, str) and a.strip().lstrip("-").isdigit() else _as_int(a, "x")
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
        Network._pinning_vector(M, pin)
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
                A[_as_int(e[0], "edge agent"), _as_int(e[1], "edge agent")] = e[2] if len(e) == 3 else 1.0
            return Network.from_adjacency(A, pin, labels=labels, name=name, directed_ok=True)
        except (NetworkError, IndexError) as exc:
            raise err(str(exc), "edges") from exc
    try:
        Network._labels(M, labels)
    except NetworkError as exc:
        raise err(str(exc), "labels") from exc
    try:
        return Network.from_edges(M, [tuple(e) for e in edges], pin, labels=labels, name=name)
    except NetworkError as exc:
        raise err(str(exc), "edges") from exc


# ============================================================ networked systems
@dataclass(frozen=True, eq=False)
class NetworkedSystem:
    """The homogeneous networked system ``L_M (x) G(s)`` (paper, Lemma 1).

    :func:`nisynth.certify` recognises this object and certifies it through Lemma 1
    (module ``nisynth.certify.networked``); :meth:`system` builds the dense realization.
    Build it with :func:`nisynth.networked`.

    Attributes
    ----------
    G : LTISystem
        The agent (or controller) model, square m x m.
    net : Network
        The communication network, whose ``L_M`` multiplies ``G``.
    """

    G: LTISystem
    net: Network

    @property
    def M(self) -> int:
        return self.net.M

    @property
    def n(self) -> int:
        """States of the networked realization (``M n_G``)."""
        return self.net.M * self.G.n

    def system(self, max_states: int = 5000) -> LTISystem:
        """Dense realization ``(I_M (x) A, I_M (x) B, L_M (x) C, L_M (x) D)`` of ``L_M (x) G``.

        It realizes ``L_M (x) G`` because ``(L_M (x) C)(sI - I (x) A)^{-1}(I (x) B) =
        (L_M (x) C)(I (x) (sI - A)^{-1})(I (x) B) = L_M (x) C(sI - A)^{-1}B`` (mixed-product
        rule). It is minimal when (A, B, C) is minimal and ``L_M`` is nonsingular:
        controllability of the block-diagonal pair is that of (A, B), and
        ``L_M (x) C = (L_M (x) I)(I (x) C)`` with ``L_M (x) I`` invertible keeps observability.
        For singular ``L_M`` the realization has unobservable copies of G's modes.

        Parameters
        ----------
        max_states : int
            Refuse (NetworkError) to build a realization with more than this many states
            (``M n_G``).

        Returns
        -------
        LTISystem
        """
        if self.n > max_states:
            raise NetworkError(
                f"the dense realization would have {self.n} states (> max_states = "
                f"{max_states}); use the structured certificate or raise max_states"
            )
        LM = self.net.LM
        I = np.eye(self.M)
        G = self.G
        name = f"L_M (x) {G.name}" if G.name else "L_M (x) G"
        return as_system((np.kron(I, G.A), np.kron(I, G.B), np.kron(LM, G.C), np.kron(LM, G.D)), name=name)

    def __call__(self, s: complex) -> np.ndarray:
        """``L_M (x) G(s)`` at one point (dense)."""
        return np.kron(self.net.LM, self.G(complex(s)))

    def __repr__(self) -> str:
        return f"<NetworkedSystem: L_M (x) G, M={self.M} agents, G {self.G.p}x{self.G.m} of order {self.G.n}>"


def networked(G: Any, net: Network) -> NetworkedSystem:
    """Compose a homogeneous square model ``G`` with a :class:`~nisynth.Network` into ``L_M (x) G``.

    Parameters
    ----------
    G : LTISystem or anything :func:`nisynth.as_system` accepts
        The agent (or controller) model, square.
    net : Network
        The communication network.

    Returns
    -------
    NetworkedSystem
    """
    if not isinstance(net, Network):
        raise ArgumentError(f"networked() needs a Network as second argument, got {type(net).__name__}")
    return NetworkedSystem(as_system(G, square=True), net)
