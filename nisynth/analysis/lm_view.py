"""The network adapter of the k* analysis: a uniform read-only view of ``L_M`` and Assumption 1.

:func:`as_lm` turns a :class:`nisynth.network.Network` or a plain symmetric array-like ``L_M``
(dense or SciPy sparse) into an :class:`LMView`: the matrix (dense when affordable, always
sparse), all eigenvalues on demand, and ``lambda_max(L_M)`` with a certified bracket
``[lo, hi]`` and the name of its certificate.

Assumption 1 (docs/theory.md §7.1, paper Assumption 1), checked on an array itself:
``L_M = L + diag(p)`` is symmetric (undirected graph), its off-diagonal entries are
non-positive (non-negative edge weights), its row sums ``p_i = sum_j (L_M)_ij`` are
non-negative (pinning gains), at least one ``p_i > 0``, and every agent is connected to a
pinned agent, so that ``L_M > 0``. A ``Network`` checks the same on itself (``Network.check``)
and brings its own cached ``lambda_max`` bracket.

``lambda_max`` of an array: for a dense matrix (or a sparse one with at most 1000 agents) the
lower end is a Rayleigh quotient minus the residual norm of the computed eigenvector and the
upper end ``hi`` is proven by a Cholesky factorization of ``hi I - L_M`` (padded by its backward
error); for a larger sparse matrix :func:`nisynth.network.extreme_bound` gives the bracket
(sparse LDL^T inertia, or the Lanczos bracket with a randomized gap guard, or Gershgorin).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..errors import AssumptionError, NetworkError, ShapeError
from ..lti import readonly as _ro
from ..tolerances import EPS

__all__ = ["LMView", "as_lm", "DENSE_EIG_MAX"]

#: networks up to this size get a dense eigen-decomposition of L_M (all eigenvalues)
DENSE_EIG_MAX = 3000
#: a sparse L_M up to this size gets the dense lambda_max bracket (above: no densification)
_DENSE_LAM_MAX = 1000


@dataclass(frozen=True, eq=False)
class LMView:
    """Uniform read-only view of ``L_M`` for a :class:`nisynth.network.Network` or an array.

    Attributes
    ----------
    M : int
    LM : numpy.ndarray or None
        Dense ``L_M`` (``None`` when M is too large to densify).
    LM_sparse : scipy.sparse.csr_matrix
    lam : tuple
        ``(value, lo, hi, method)`` of ``lambda_max(L_M)`` with a certified bracket ``[lo, hi]``.
    network : object or None
        The Network, when one was given.
    """

    M: int
    LM: np.ndarray | None
    LM_sparse: Any
    lam: tuple[float, float, float, str]
    network: Any = None
    _cache: dict = field(default_factory=dict, repr=False)
    lam_detail: str = ""

    def eigenvalues(self) -> np.ndarray | None:
        """All eigenvalues (ascending) when affordable, else ``None``."""
        if "eig" not in self._cache:
            ev = None
            if self.network is not None and hasattr(self.network, "eigenvalues") and self.M <= DENSE_EIG_MAX:
                ev = np.sort(np.asarray(self.network.eigenvalues(), dtype=float))
            elif self.LM is not None or self.M <= DENSE_EIG_MAX:
                ev = np.linalg.eigvalsh(self.dense())
            self._cache["eig"] = None if ev is None else _ro(ev)
        return self._cache["eig"]

    def dense(self) -> np.ndarray:
        """Dense ``L_M`` (built from the sparse matrix on demand)."""
        if self.LM is not None:
            return self.LM
        if "dense" not in self._cache:
            self._cache["dense"] = _ro(self.LM_sparse.toarray())
        return self._cache["dense"]


def _lam_dense(LM: np.ndarray) -> tuple[float, float, float, str]:
    """``lambda_max`` of a dense symmetric matrix with a certified bracket.

    Lower end: Rayleigh quotient minus the residual norm of the computed eigenvector (some
    eigenvalue lies within ``||r||`` of the quotient). Upper end: ``hi I - L_M`` is shown
    positive definite by a Cholesky factorization, with ``hi`` padded by the Cholesky backward
    error ``(n+1) eps ||L_M||``.
    """
    w, V = np.linalg.eigh(LM)
    v = V[:, -1]
    theta = float(v @ LM @ v / (v @ v))
    r = float(np.linalg.norm(LM @ v - theta * v) / np.linalg.norm(v))
    nrm = float(np.abs(LM).sum(axis=1).max())
    pad = 4 * (LM.shape[0] + 1) * EPS * nrm
    lo = theta - r - pad
    hi = max(theta, float(w[-1])) + r + 2 * pad
    for _ in range(30):
        try:
            np.linalg.cholesky(hi * np.eye(LM.shape[0]) - LM)
            break
        except np.linalg.LinAlgError:
            hi += max(hi - lo, pad)
    else:  # pragma: no cover - impossible for a symmetric matrix
        hi = nrm
    return theta, lo, hi, "dense eigh + residual (lower) + Cholesky of hi*I - L_M (upper)"


def _lam_sparse(S: Any) -> tuple[float, float, float, str, str]:
    """``lambda_max`` of a large sparse ``L_M`` given as a matrix, with a bracket.

    :func:`nisynth.network.extreme_bound` (``method="auto"``): the sparse LDL^T inertia proof
    of ``hi I - L_M > 0`` up to ``nisynth.network.LDL_AUTO_MAX`` agents, above that the
    Lanczos bracket (a proven Rayleigh lower bound and block-residual upper bound whose gap
    condition is checked by a randomized Lanczos guard, valid with probability
    ``>= 1 - LANCZOS_DELTA``), falling back to LDL^T (up to
    ``nisynth.network.LDL_FALLBACK_MAX`` agents) or to the smaller of Gershgorin's and the
    guard's probabilistic bound when the guard cannot resolve the gap. ``L_M`` is positive
    semidefinite here because :func:`_check_array_assumptions` verified non-positive
    off-diagonal entries and non-negative row sums (diagonal dominance), as the Lanczos guard
    requires.
    Returns ``(value, lo, hi, method, detail)``.
    """
    from ..network import extreme_bound

    eb = extreme_bound(S, True, "auto")
    return float(eb.value), float(eb.lo), float(eb.hi), str(eb.method), str(eb.detail)


def as_lm(net: Any) -> LMView:
    """Adapter: a ``Network`` (``.LM``, ``.LM_sparse``, ``.lambda_max()``, ``.check()``) or a plain
    symmetric array-like ``L_M``.

    For an array, Assumption 1 is checked on the matrix itself: symmetric, non-positive
    off-diagonal entries (non-negative weights), non-negative row sums (pinning gains
    ``p_i = sum_j (L_M)_ij >= 0``) and every agent connected to a pinned agent (equivalently
    ``L_M > 0``; the same reading as ``Network.check``: connected once the leader is added).

    Raises
    ------
    AssumptionError, ShapeError, NetworkError
    """
    if isinstance(net, LMView):
        return net
    if hasattr(type(net), "lambda_max") and hasattr(type(net), "LM_sparse"):
        # a Network (checked on the class: reading .LM would densify a large network)
        if hasattr(net, "check"):
            net.check()  # Assumption 1 (connected components, cached on the Network)
        eb = net.lambda_max()  # cached on the Network: one eigen-solve per Network
        lam = (float(eb.value), float(eb.lo), float(eb.hi), str(getattr(eb, "method", "network")))
        return LMView(int(net.M), None, net.LM_sparse, lam, net, lam_detail=str(getattr(eb, "detail", "")))
    if sp.issparse(net):
        S = sp.csr_matrix(net, dtype=float)
        _check_array_assumptions(S)
        M = S.shape[0]
        if M <= _DENSE_LAM_MAX:
            D = _ro(S.toarray())
            return LMView(M, D, S, _lam_dense(D))
        value, lo, hi, method, detail = _lam_sparse(S)
        return LMView(M, None, S, (value, lo, hi, method), lam_detail=detail)
    try:
        D = np.array(net, dtype=float)
    except (TypeError, ValueError) as exc:
        raise NetworkError(
            f"net must be a Network or a symmetric matrix L_M; got {type(net).__name__} ({exc})"
        ) from exc
    if D.ndim != 2 or D.shape[0] != D.shape[1] or D.shape[0] == 0:
        raise ShapeError(f"L_M must be a non-empty square matrix, got shape {D.shape}")
    S = sp.csr_matrix(D)
    _check_array_assumptions(S)
    return LMView(D.shape[0], _ro(D), S, _lam_dense(D))


def _check_array_assumptions(S: Any) -> None:
    M = S.shape[0]
    if S.shape != (M, M):
        raise ShapeError(f"L_M must be square, got shape {S.shape}")
    data = S.data if sp.issparse(S) else np.asarray(S)
    if not np.all(np.isfinite(data)):
        raise NetworkError("L_M has a non-finite entry")
    scale = max(1.0, float(abs(S).max()))
    asym = abs(S - S.T)
    if asym.nnz and float(asym.max()) > 1e-12 * scale:
        i, j = (int(t[0]) for t in asym.nonzero())
        raise AssumptionError(
            f"L_M is not symmetric (entry ({i},{j}) = {S[i, j]} vs ({j},{i}) = "
            f"{S[j, i]}): Assumption 1 needs an undirected graph"
        )
    off = sp.triu(S, k=1).tocoo()
    if off.nnz and float(off.data.max()) > 0:
        k = int(np.argmax(off.data))
        raise AssumptionError(
            f"L_M has a positive off-diagonal entry ({off.row[k]},{off.col[k]}) = "
            f"{off.data[k]}: a negative edge weight breaks Assumption 1"
        )
    rows = np.asarray(S.sum(axis=1)).ravel()
    if np.any(rows < -1e-12 * scale):
        i = int(np.argmin(rows))
        raise AssumptionError(
            f"row {i} of L_M sums to {rows[i]} < 0: a negative pinning gain breaks Assumption 1"
        )
    if not np.any(rows > 1e-12 * scale):
        raise AssumptionError(
            "no agent is pinned (every row of L_M sums to 0): Assumption 1 needs at least one p_i > 0"
        )
    import scipy.sparse.csgraph as csg

    ncomp, lab = csg.connected_components(abs(S) > 0, directed=False)
    if ncomp > 1:
        pinned = rows > 1e-12 * scale
        bad = [c for c in range(ncomp) if not np.any(pinned[lab == c])]
        if bad:
            agents = np.nonzero(lab == bad[0])[0].tolist()
            raise AssumptionError(
                f"agents {agents[:10]} cannot reach a pinned agent (their component of "
                "the graph of L_M has no p_i > 0, so L_M is singular): Assumption 1 "
                "needs every agent connected to a pinned agent"
            )
