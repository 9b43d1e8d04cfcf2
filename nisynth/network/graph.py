"""The :class:`Network` class: M agents, a weighted graph and pinning gains; ``L``, ``P``, ``L_M``.

A Network is immutable and validated when it is built. Its constructors (``from_edges``,
``from_adjacency``, ``from_networkx`` and the shapes ``ring``, ``path``, ``complete``, ``star``)
read their input through ``nisynth.network.edges`` into sorted edge arrays (``i < j``, no
repeats, no zero weights) and pinning gains, from which the sparse ``A``, ``L = D - A``,
``P = diag(p_i)`` and ``L_M = L + P`` are assembled once, in canonical CSR form, and cached.
Its methods check Assumption 1 (``nisynth.network.assumption``; the equivalence with
``L_M = L_M^T > 0`` is derived in the docstring of ``nisynth.network``), remove and repair
agents (``nisynth.network.repair``) and bracket the extreme eigenvalues of ``L_M``
(``nisynth.network.eigbounds``). ``DENSE_MAX`` and ``DENSE_EIG_MAX`` bound the size of the
dense matrices and of the dense eigendecomposition.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from numbers import Integral
from typing import Any

import numpy as np
import scipy.sparse as sps

from ..errors import ArgumentError, AssumptionError, NetworkError
from ..lti import readonly
from .assumption import (
    assumption_violations,
    component_labels,
    index_graph,
    leader_articulation_points,
    unpinned_components,
    unreachable_directed,
)
from .bracket import EigBound
from .edges import (
    agent_count,
    agent_labels,
    canonical_edges,
    fmt_set,
    pinning_vector,
    read_adjacency,
    read_edges,
    read_networkx,
    readonly_csr,
    sym_csr,
)
from .eigbounds import DENSE_BOUND_MAX, extreme_bound, psd_lower_bound
from .lanczos import LANCZOS_DELTA
from .repair import plan_repair

__all__ = ["Network", "DENSE_MAX", "DENSE_EIG_MAX"]

#: dense ``L``, ``P``, ``LM`` are refused above this many agents (use the ``_sparse`` forms)
DENSE_MAX = 20000
#: :meth:`Network.eigenvalues` (dense ``eigh``) is refused above this many agents
DENSE_EIG_MAX = 5000
_LMAX_METHODS = ("auto", "dense", "ldl", "sparse", "lanczos")


def _ro(a: Any, dtype: Any = None) -> np.ndarray:
    return readonly(a, dtype)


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
        i, j, w = canonical_edges(M, i, j, w)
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
        M = agent_count(M)
        i, j, w = read_edges(M, edges)
        p = pinning_vector(M, pinning)
        return cls._make(M, i, j, w, p, agent_labels(M, labels), name)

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
        M, i, j, w, asymmetry = read_adjacency(A)
        p = pinning_vector(M, pinning)
        lab = agent_labels(M, labels)
        if asymmetry and not directed_ok:
            raise NetworkError(asymmetry)
        return cls._make(M, i, j, w, p, lab, name, directed=bool(asymmetry))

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
        edges, pin, labels = read_networkx(G, pinning, weight)
        name = name or str(G.name or "")
        if isinstance(edges, tuple):
            M, i, j, w = edges
            p = pinning_vector(M, pin)
            return cls._make(M, i, j, w, p, agent_labels(M, labels), name)
        if G.is_directed():
            return cls.from_adjacency(edges, pin, labels=labels, name=name, directed_ok=directed_ok)
        return cls.from_adjacency(edges, pin, labels=labels, name=name)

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
        M = agent_count(M)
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
        M = agent_count(M)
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
        M = agent_count(M)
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
        M = agent_count(M)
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
                return readonly_csr(sps.csr_matrix((self._w, (self._i, self._j)), shape=(self.M, self.M)))
            return sym_csr(self.M, self._i, self._j, self._w, None, 1.0)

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
            return readonly_csr(sps.diags(diag) - self.adjacency_sparse)
        return sym_csr(self.M, self._i, self._j, self._w, diag, -1.0)

    @property
    def L_sparse(self) -> sps.csr_matrix:
        """Laplacian ``L = diag(A 1) - A`` (CSR, read-only); ``L 1 = 0``."""
        return self._cached("L", lambda: self._laplacian(self.degree))

    @property
    def P_sparse(self) -> sps.csr_matrix:
        """Pinning matrix ``P = diag(p)`` (CSR, read-only)."""
        return self._cached("P", lambda: readonly_csr(sps.diags(self._p)))

    @property
    def LM_sparse(self) -> sps.csr_matrix:
        """``L_M = L + P`` (CSR, read-only; canonical: sorted indices, no repeats, no explicit
        zeros), assembled once from the edge arrays in linear time (``sym_csr``)."""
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
        return index_graph(self.M, self.edges, self.directed)

    def _component_labels(self) -> tuple[int, np.ndarray]:
        """``(count, component index of each agent)`` of the agents' graph (weakly connected
        components if directed), by ``scipy.sparse.csgraph.connected_components`` (cached)."""

        def build():
            n, lab = component_labels(
                self.M, self._i, self._j, self.adjacency_sparse if self.directed else None
            )
            return n, _ro(lab)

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
                bad = unreachable_directed(self.M, self.edges, self.pinned)
            else:
                bad = unpinned_components(*self._component_labels(), self._p)
            labels = np.asarray(self.labels)
            return tuple(sorted(int(x) for x in labels[bad]))

        return self._cached("unreachable", build)

    def violations(self) -> tuple[str, ...]:
        """Every violation of Assumption 1, one sentence each (empty when it holds)."""
        return assumption_violations(self)

    def check(self) -> Network:
        """Return ``self`` if Assumption 1 holds, else raise :class:`AssumptionError`.

        Assumption 1 (paper): undirected graph, connected once the leader node is added
        (joined to the pinned agents), i.e. every agent has a path to a pinned agent; this is
        equivalent to ``L_M = L_M^T > 0`` (:mod:`nisynth.network`). The message names the agents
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
            raise NetworkError(f"removing agents {fmt_set(drop)} leaves no agent")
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
        edges, p, actions = plan_repair(self, strategy, self._origin, self._removed)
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
        self.check()
        crit = leader_articulation_points(self._index_graph(), self.M, self.pinned)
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
            bound ``err`` (``psd_lower_bound``), proves ``lambda_max <= sigma + err``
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
        ok, piv, _ = psd_lower_bound(self.LM_sparse.toarray() if dense else self.LM_sparse, dense)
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
