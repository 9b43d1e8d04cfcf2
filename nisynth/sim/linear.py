"""Exact simulation of the networked LTI closed loop between events.

Between two events the robots (single integrators or ``1/s + delta_i``) and the per-agent
controllers form one LTI system ``ds/dt = A s + B_v dr/dt`` with a piecewise-constant target
velocity ``dr/dt`` (docs/theory.md §7.1, §7.7). Its solution at the output times is computed with
matrix exponentials of the closed loop — no Runge-Kutta:

* ``modal`` (identical agents, SISO C, all gains ``k_i > 0``): ``K L_M`` is similar to the
  symmetric ``S = K^{1/2} L_M K^{1/2} = U diag(g) U^T``, so in the coordinates
  ``Z = U^T K^{-1/2} X`` the loop splits into M independent modes
  ``dz_j/dt = (A_0 + g_j E) z_j + c_j b_v dr/dt`` per axis (docs/theory.md §7.2, §7.5). Each mode is
  advanced with ``expm`` of its small augmented matrix (batched), the output times are
  reached by powers of the one-step map in blocks of ``sqrt(T)`` steps, and one matrix
  product maps the modal outputs back (``X = K^{1/2} U Z``). Memory O(M^2 + T M); used for
  M <= ``MODAL_MAX``.
* ``chebyshev`` (identical agents, SISO C, common gain, larger teams): the one-step map is
  ``F(L_M)`` with ``F(lam) = expm(h (A_0 + k lam E))``, expanded in Chebyshev polynomials of
  L_M over a Gershgorin interval containing its spectrum and applied with sparse products,
  in blocks of up to 64 output steps (the truncated expansions are checked against ``expm`` to
  the tolerance ``"sim.chebyshev_tol"`` of :mod:`nisynth.tolerances`; for the reference
  controller at h = 0.01 s, blocks of 64 steps need degree 5).
  Memory linear in M.
* ``general`` (anything else: frozen agents, heterogeneous uncertainty, MIMO C): the sparse
  closed loop ``A = blkdiag(A_i) + blkdiag(Bw_i)(L_M (x) I_2) blkdiag(Ce_i)`` augmented with
  the constant target velocity; advanced by a dense ``expm`` for small systems and by
  ``scipy.sparse.linalg.expm_multiply`` (Al-Mohy and Higham, accurate to unit roundoff)
  otherwise. Memory linear in M for sparse graphs.

Every path hands its outputs to one writer (:class:`_Sink`) block by block (at most 64 output
steps, or ``sqrt(T)`` for the modal path): the positions ``Y = (e + h) + r(t)`` and inputs are
written once into the run's arrays — for a full team the Chebyshev path's matrix products write
the errors straight into ``Y`` and ``U`` and the offsets and the target are added while the
block is in cache — and on the way each block gives the per-row figures of the metrics
(:func:`nisynth.sim.metrics.block_row_stats`) and the divergence check, so that no later pass
reads the outputs again.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from .. import tolerances
from ..errors import ModelError, NisynthError
from .agents import Blocks, agent_blocks, controller_matrices
from .events import ACTIVE, FROZEN, Config
from .metrics import block_row_stats

__all__ = ["SimState", "ClosedLoop", "assemble", "lti_segment", "spectral_abscissa", "DENSE_MAX"]

#: largest augmented state dimension advanced with a dense transition matrix
DENSE_MAX = 600
#: largest closed-loop dimension whose spectrum is computed densely
DENSE_EIG_MAX = 3000
#: largest team advanced by the modal path (dense M x M eigenvectors, one dense product
#: mapping the modal outputs back); larger identical teams with a common gain use the
#: Chebyshev path, everything else the sparse path (memory linear in M for both)
MODAL_MAX = 200


@dataclass
class SimState:
    """Physical state of the team (internal): integrator positions ``p`` (M x 2), uncertainty
    states per agent, controller states ``xc`` (M x n_c2), unicycle poses (M x 3) or None."""

    p: np.ndarray
    xd: list
    xc: np.ndarray
    pose: np.ndarray | None = None

    def outputs(self, deltas: tuple, ud: np.ndarray | None = None) -> np.ndarray:
        """Robot outputs ``y = p + C_d x_d (+ D_d u)``."""
        y = self.p.copy()
        for i, d in enumerate(deltas):
            if d is not None and d.n:
                nd = d.n
                y[i, 0] += float(d.C[0] @ self.xd[i][:nd])
                y[i, 1] += float(d.C[0] @ self.xd[i][nd:])
                if ud is not None:
                    y[i] += float(d.D[0, 0]) * ud[i]
        return y


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """Continuous-time closed loop of one configuration.

    Attributes
    ----------
    A : scipy.sparse.csr_matrix
        State matrix (N x N) in error coordinates.
    Bv : (N, 2) array
        Input matrix of the target velocity ``dr/dt``.
    Ce, Cu : scipy.sparse.csr_matrix
        Maps from the state to the stacked errors ``e`` (2 M_n) and inputs ``u`` (2 M_n).
    members : tuple of int
        Global agent index of each network node.
    offsets : (M_n + 1,) int array
        Start of each member's state block (``offsets[-1] = N``).
    blocks : tuple of Blocks
    """

    A: Any
    Bv: np.ndarray
    Ce: Any
    Cu: Any
    members: tuple
    offsets: np.ndarray
    blocks: tuple

    @property
    def N(self) -> int:
        return self.A.shape[0]


def _member_blocks(cfg: Config, scn: Any, axes: int = 2, first_only: bool = False) -> list[Blocks]:
    Cm = controller_matrices(scn.controller, axes)
    deltas = scn.deltas or (None,) * scn.M
    mem = cfg.members[:1] if first_only else cfg.members
    return [
        agent_blocks(deltas[g], Cm, float(cfg.k[g]), scn.sign, cfg.status[g] == FROZEN, axes) for g in mem
    ]


def assemble(cfg: Config, scn: Any) -> ClosedLoop:
    """Sparse closed loop ``A = blkdiag(A_i) + blkdiag(Bw_i)(L_M (x) I_2) blkdiag(Ce_i)`` of the
    configuration (module docstring of :mod:`nisynth.sim.agents`)."""
    blocks = _member_blocks(cfg, scn)
    sizes = np.array([b.n for b in blocks])
    offs = np.concatenate([[0], np.cumsum(sizes)])
    LM = sps.csr_matrix(cfg.net.LM_sparse)
    L2 = sps.kron(LM, sps.eye(2), format="csr")
    Abd = sps.block_diag([b.A for b in blocks], format="csr")
    Bw = sps.block_diag([b.Bw for b in blocks], format="csr")
    Ce = sps.block_diag([b.Ce for b in blocks], format="csr")
    Cu = sps.block_diag([b.Cu for b in blocks], format="csr")
    Du = sps.block_diag([b.Du for b in blocks], format="csr")
    A = (Abd + Bw @ L2 @ Ce).tocsr()
    Cu_full = (Cu + Du @ L2 @ Ce).tocsr()
    Bv = np.vstack([b.bv for b in blocks])
    return ClosedLoop(A, Bv, Ce, Cu_full, tuple(cfg.members), offs, tuple(blocks))


def _homogeneous(cfg: Config, scn: Any) -> bool:
    if not scn.controller.is_siso:
        return False
    mem = cfg.members
    if any(cfg.status[g] != ACTIVE for g in mem) or np.any(cfg.k[mem] <= 0):
        return False
    if scn.deltas:
        d0 = scn.deltas[mem[0]]
        for g in mem[1:]:
            d = scn.deltas[g]
            if d is d0:
                continue
            if (d is None) != (d0 is None):
                return False
            if d is not None and not all(np.array_equal(getattr(d, x), getattr(d0, x)) for x in "ABCD"):
                return False
    return True


def spectral_abscissa(cfg: Config, scn: Any) -> tuple[float, str]:
    """Largest real part of the closed-loop eigenvalues of the configuration, and how it was
    obtained (per-mode for identical agents, dense or sparse eigenvalues otherwise)."""
    if _homogeneous(cfg, scn) and len(cfg.members) <= DENSE_EIG_MAX:
        if len(cfg.members) <= MODAL_MAX:
            g = _modes(cfg)[0]
        else:
            g = _mode_gains(cfg)
        b1 = _member_blocks(cfg, scn, axes=1, first_only=True)[0]
        kref = float(cfg.k[cfg.members[0]])
        E = np.outer(b1.Bw[:, 0], b1.Ce[0]) / kref
        mats = b1.A[None] + g[:, None, None] * E[None]
        ev = np.linalg.eigvals(mats)
        return float(ev.real.max()), "per-mode eigenvalues of A_0 + g_j E (g_j = eig(K L_M))"
    if _homogeneous(cfg, scn) and np.all(cfg.k[cfg.members] == cfg.k[cfg.members[0]]):
        # large identical team, common gain: modes g = k lambda over [k lambda_min, k lambda_max]
        kk = float(cfg.k[cfg.members[0]])
        lo, hi = cfg.net.lambda_min().lo, cfg.net.lambda_max().hi
        g = kk * np.concatenate([[lo, hi], np.linspace(lo, hi, 2000)])
        b1 = _member_blocks(cfg, scn, axes=1, first_only=True)[0]
        E = np.outer(b1.Bw[:, 0], b1.Ce[0]) / kk
        ev = np.linalg.eigvals(b1.A[None] + g[:, None, None] * E[None])
        return float(ev.real.max()), (
            "per-mode eigenvalues over the certified interval of k eig(L_M) (its ends and a 2000-point grid)"
        )
    cl = assemble(cfg, scn)
    if cl.N <= DENSE_EIG_MAX:
        return float(np.linalg.eigvals(cl.A.toarray()).real.max()), "dense eigenvalues of the closed loop"
    try:
        vals = spla.eigs(cl.A, k=6, which="LR", return_eigenvectors=False, tol=1e-10, maxiter=20000)
        return float(vals.real.max()), "sparse ARPACK estimate (which='LR') of the closed loop"
    except (spla.ArpackNoConvergence, RuntimeError):
        return float("nan"), "not computed (ARPACK did not converge)"


def _mode_gains(cfg: Config) -> np.ndarray:
    """``eig(K L_M)`` (ascending): for a common gain ``k`` the network's cached spectrum times
    ``k`` (one dense eigendecomposition per network, shared by every run on it), else the
    eigenvalues of ``K^{1/2} L_M K^{1/2}``."""
    k = cfg.k[cfg.members]
    if np.all(k == k[0]) and not getattr(cfg.net, "directed", False):
        try:
            return float(k[0]) * np.asarray(cfg.net.eigenvalues())
        except NisynthError:  # e.g. a network without a dense spectrum
            pass
    kk = np.sqrt(k)
    return np.linalg.eigvalsh(kk[:, None] * cfg.net.LM_sparse.toarray() * kk[None, :])


def _modes(cfg: Config) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``g, V, Vinv`` with ``K L_M = V diag(g) Vinv`` via ``S = K^{1/2} L_M K^{1/2}``."""
    key = ("modes", tuple(cfg.members), tuple(cfg.k[cfg.members]))
    cache = getattr(cfg.net, "_cache", None)
    if isinstance(cache, dict) and key in cache:
        return cache[key]
    kk = np.sqrt(cfg.k[cfg.members])
    LM = np.asarray(cfg.net.LM_sparse.toarray())
    S = kk[:, None] * LM * kk[None, :]
    g, U = np.linalg.eigh(S)
    V = kk[:, None] * U
    Vinv = U.T / kk[None, :]
    out = (g, V, Vinv)
    if isinstance(cache, dict):
        cache[key] = out
    return out


def _split_state(st: SimState, g: int, blk: Blocks, axis: int | None) -> np.ndarray:
    """Per-agent state vector (error coordinates are filled in by the caller)."""
    nd = blk.n_delta
    xd = st.xd[g] if st.xd and st.xd[g] is not None else np.zeros(0)
    xc = st.xc[g]
    if axis is None:
        return np.concatenate([np.zeros(2), xd, xc])
    ncs = xc.size // 2
    return np.concatenate([np.zeros(1), xd[axis * nd : (axis + 1) * nd], xc[axis * ncs : (axis + 1) * ncs]])


class _Sink:
    """Writes one segment's outputs into the run's arrays, once: ``Y = (e + h) + r(t)`` (the
    members' rows), ``U`` and ``XC``; on the way the errors ``e`` are checked against the
    divergence bound (``bad``: first offending row of the segment, or None).

    The paths either hand over finished blocks (:meth:`put`) or write ``e`` and ``u`` straight
    into the destination rows (:meth:`rows`, then :meth:`commit`), which for a full team are
    views of ``Y`` and ``U`` themselves: a matrix product writes them in place and the offsets
    and the target are added while the block is in cache.
    """

    def __init__(self, Y, U, XC, memi, h_off, r0, v, t0, tgrid, bound, stats=None, act=None) -> None:
        self.Y, self.U, self.XC = Y, U, XC
        self.stats, self.act = stats, act
        self.memi = memi
        self.full = isinstance(memi, slice)
        self.h = h_off[None]
        self.r0, self.v, self.t0, self.tg = r0, v, t0, tgrid
        self.zero_target = not (np.any(r0) or np.any(v))
        self.bound = bound
        self.bad: int | None = None
        self._bufs: tuple | None = None

    def _rt(self, i0: int, c: int) -> np.ndarray | None:
        """The target over rows ``i0 .. i0 + c`` (c, 1, 2); None when it is identically zero
        (adding it would change nothing)."""
        if self.zero_target:
            return None
        return (self.r0 + np.outer(self.tg[i0 : i0 + c] - self.t0, self.v))[:, None, :]

    def _check(self, i0: int, e: np.ndarray, u: np.ndarray) -> None:
        full = False
        c = len(e)
        if self.stats is not None:
            rm = self.stats[0][i0 : i0 + c]
            full = block_row_stats(e, u, self.act, rm, self.stats[1][i0 : i0 + c])
        if self.bound is None or self.bad is not None:
            return
        if full and float(rm.max()) <= self.bound:  # |component| <= norm, all finite
            return
        if np.min(e) >= -self.bound and np.max(e) <= self.bound:  # False for NaN
            return
        mag = np.abs(e).max(axis=(1, 2), initial=0.0)
        bad = np.nonzero(~np.isfinite(mag) | (mag > self.bound))[0]
        if len(bad):
            self.bad = i0 + int(bad[0])

    def rows(self, i0: int, c: int) -> tuple[np.ndarray, np.ndarray]:
        """Contiguous (c, M_n, 2) destinations for ``e`` and ``u`` of rows ``i0 .. i0 + c``."""
        if self.full:
            return self.Y[i0 : i0 + c], self.U[i0 : i0 + c]
        n = self.h.shape[1]
        if self._bufs is None or self._bufs[0].shape[0] < c:
            self._bufs = (np.empty((c, n, 2)), np.empty((c, n, 2)))
        return self._bufs[0][:c], self._bufs[1][:c]

    def commit(self, i0: int, c: int, e: np.ndarray, u: np.ndarray, xc: np.ndarray | None = None) -> None:
        """Finish rows filled through :meth:`rows` (``e`` holds the errors, ``u`` the inputs)."""
        self._check(i0, e, u)
        rt = self._rt(i0, c)
        if self.full:
            e += self.h
            if rt is not None:
                e += rt
        else:
            self.Y[i0 : i0 + c, self.memi] = e + self.h if rt is None else e + self.h + rt
            self.U[i0 : i0 + c, self.memi] = u
        if self.XC is not None and xc is not None:
            self.XC[i0 : i0 + c, self.memi] = xc

    def put(self, i0: int, e: np.ndarray, uu: np.ndarray, xc: np.ndarray | None = None) -> None:
        """Write finished blocks (any strides) of errors, inputs and controller states."""
        c = len(e)
        self._check(i0, e, uu)
        rt = self._rt(i0, c)
        if self.full:
            dst = self.Y[i0 : i0 + c]
            np.add(e, self.h, out=dst)
            if rt is not None:
                dst += rt
        else:
            self.Y[i0 : i0 + c, self.memi] = e + self.h if rt is None else e + self.h + rt
        self.U[i0 : i0 + c, self.memi] = uu
        if self.XC is not None and xc is not None:
            self.XC[i0 : i0 + c, self.memi] = xc


def lti_segment(
    cfg: Config,
    scn: Any,
    st: SimState,
    t0: float,
    t1: float,
    tgrid: np.ndarray,
    r0: np.ndarray,
    v: np.ndarray,
    Y: np.ndarray,
    U: np.ndarray,
    XC: np.ndarray | None,
    bound: float | None = None,
    info: dict | None = None,
    stats: tuple | None = None,
) -> list:
    """Advance the configuration exactly from ``t0`` to ``t1`` with target ``r = r0 + v (t - t0)``.

    Writes the outputs at the grid times ``tgrid`` (inside ``[t0, t1]``) into ``Y`` (T x M x 2,
    positions), ``U`` (inputs) and ``XC`` (controller states, or None); ``st`` is updated to
    time ``t1``. Non-members keep their positions and have zero input. Returns notes.

    With a divergence ``bound``, the members' errors are checked as they are written: at the
    first row with a non-finite error or one beyond the bound, ``info["bad"]`` is set to its
    index in ``tgrid``, the rows up to the end of that block are written and the run of the
    segment stops there (``st`` is then not advanced: the caller stops the simulation).
    ``stats = (rowmax, p2)`` (arrays over ``tgrid``) receive the per-row figures of
    :func:`nisynth.sim.metrics.block_row_stats` of the written blocks (NaN and 0 without
    members).
    """
    M = scn.M
    deltas = scn.deltas or (None,) * M
    y_fixed = st.outputs(deltas)
    mem = list(cfg.members)
    others = np.setdiff1d(np.arange(M), np.asarray(mem, dtype=int))
    if len(others):
        Y[:, others] = y_fixed[others][None]
        U[:, others] = 0.0
        if XC is not None:
            XC[:, others] = st.xc[others][None]
    if info is not None:
        info["bad"] = None
    if not mem:
        return []
    h_off = cfg.offsets[mem]
    e_start = st.p[mem] - h_off - r0
    memi: Any = np.asarray(mem)
    if len(mem) == M and np.array_equal(memi, np.arange(M)):
        memi = slice(None)  # plain slices: no fancy-index copies
    act = cfg.status[mem] == ACTIVE
    sink = _Sink(Y, U, XC, memi, h_off, r0, v, t0, tgrid, bound, stats, None if act.all() else act)
    want = XC is not None
    notes: list = []
    homog = _homogeneous(cfg, scn)
    if homog and len(mem) <= MODAL_MAX:
        res = _modal(cfg, scn, st, t0, t1, tgrid, e_start, v, want, sink)
    elif homog and np.all(cfg.k[mem] == cfg.k[mem[0]]) and _cheb_ok(cfg, scn, tgrid, notes):
        res = _cheb(cfg, scn, st, t0, t1, tgrid, e_start, v, want, sink, notes)
    else:
        res = _general(cfg, scn, st, t0, t1, tgrid, e_start, v, want, sink)
    frozen = np.asarray([g for g in mem if cfg.status[g] == FROZEN], dtype=int)
    if info is not None:
        info["bad"] = sink.bad
    if res is None:  # stopped at a diverging row
        if len(frozen):
            Y[:, frozen] = y_fixed[frozen][None]
        return notes
    # end state back to physical coordinates; frozen robots keep their exact position
    r1 = r0 + v * (t1 - t0)
    p_frozen = st.p[frozen].copy()
    st.p[mem] = res["ep_end"] + h_off + r1
    if len(frozen):
        Y[:, frozen] = y_fixed[frozen][None]
        st.p[frozen] = p_frozen
    for n, g in enumerate(mem):
        if res["xd_end"][n] is not None:
            st.xd[g] = res["xd_end"][n]
    st.xc[mem] = res["xc_end"].reshape(len(mem), st.xc.shape[1])
    return notes


def _modal(cfg, scn, st, t0, t1, tgrid, e_start, v, want_ctrl, sink) -> dict | None:
    mem = cfg.members
    Mn = len(mem)
    T = len(tgrid)
    g, V, Vinv = _modes(cfg)
    b1 = _member_blocks(cfg, scn, axes=1, first_only=True)[0]
    kref = float(cfg.k[mem[0]])
    n = b1.n
    # k = 1 versions: Bw and Du scale with k_i
    E = np.outer(b1.Bw[:, 0], b1.Ce[0]) / kref
    Du1 = b1.Du[0, 0] / kref
    # physical per-axis states X[a] (Mn x n)
    X = np.zeros((2, Mn, n))
    for j, gidx in enumerate(mem):
        for a in range(2):
            X[a, j] = _split_state(st, gidx, b1, a)
            X[a, j, 0] = e_start[j, a]
    c = Vinv @ np.ones(Mn)
    Zhat = np.zeros((Mn, n + 1, 2))
    Zhat[:, :n, 0] = Vinv @ X[0]
    Zhat[:, :n, 1] = Vinv @ X[1]
    Zhat[:, n, 0] = c * v[0]
    Zhat[:, n, 1] = c * v[1]
    Ahat = np.zeros((Mn, n + 1, n + 1))
    Ahat[:, :n, :n] = b1.A[None] + g[:, None, None] * E[None]
    Ahat[:, :n, n] = b1.bv[:, 0][None]
    # output rows: e, u (, controller states)
    sc = b1.sl_ctrl
    nc = sc.stop - sc.start
    q = 2 + (nc if want_ctrl else 0)
    O = np.zeros((Mn, q, n + 1))
    O[:, 0, :n] = b1.Ce[0]
    O[:, 1, :n] = b1.Cu[0][None] + (g * Du1)[:, None] * b1.Ce[0][None]
    if want_ctrl:
        for r in range(nc):
            O[:, 2 + r, sc.start + r] = 1.0
    h = float(tgrid[1] - tgrid[0]) if T > 1 else 0.0
    if T:
        Zhat = _expm_b(Ahat, tgrid[0] - t0) @ Zhat
        B = max(1, int(np.ceil(np.sqrt(T))))
        K = int(np.ceil(T / B))
        Ph = sla.expm(Ahat * h) if T > 1 else np.broadcast_to(np.eye(n + 1), Ahat.shape).copy()
        P = np.empty((B, Mn, q, n + 1))
        powr = np.broadcast_to(np.eye(n + 1), (Mn, n + 1, n + 1)).copy()
        for r in range(B):
            P[r] = O @ powr
            powr = powr @ Ph
        PB = powr  # Ph ** B
        Zc = np.empty((K, Mn, n + 1, 2))
        z = Zhat
        for kk in range(K):
            Zc[kk] = z
            z = PB @ z
        # per block of B output times: the modal outputs P[r][j] @ Zc[kk][j] (small batched
        # products), one matrix product back to the agents (X = K^{1/2} U Z), written once
        Pm = np.ascontiguousarray(P.transpose(1, 0, 2, 3).reshape(Mn, B * q, n + 1))
        raw = np.empty((Mn, B * q, 2))
        phys = np.empty((Mn, B, q, 2))
        for kk in range(K):
            i0 = kk * B
            cb = min(B, T - i0)
            np.matmul(Pm, Zc[kk], out=raw)
            np.matmul(V, raw.reshape(Mn, -1), out=phys.reshape(Mn, -1))
            tm = np.ascontiguousarray(phys[:, :cb].transpose(1, 2, 0, 3))  # time-major, in cache
            xcs = None
            if want_ctrl:
                xc3 = tm[:, 2:].transpose(0, 2, 1, 3)
                xcs = np.concatenate([xc3[..., 0], xc3[..., 1]], axis=2)
            sink.put(i0, tm[:, 0], tm[:, 1], xcs)
            if sink.bad is not None:
                return None
        # full state at the last grid time, then to t1
        kl, rl = divmod(T - 1, B)
        z = Zc[kl]
        for _ in range(rl):
            z = Ph @ z
        Zend = _expm_b(Ahat, t1 - tgrid[-1]) @ z
    else:
        Zend = sla.expm(Ahat * (t1 - t0)) @ Zhat
    Xend = np.einsum("ij,jna->ina", V, Zend[:, :n, :])  # (Mn, n, 2)
    nd = b1.n_delta
    res = {
        "ep_end": Xend[:, 0, :],
        "xd_end": [
            np.concatenate([Xend[j, 1 : 1 + nd, 0], Xend[j, 1 : 1 + nd, 1]]) if nd else None
            for j in range(Mn)
        ],
        "xc_end": np.concatenate([Xend[:, sc, 0], Xend[:, sc, 1]], axis=1),
    }
    return res


def _expm_b(A: np.ndarray, t: float) -> np.ndarray:
    """Batched ``expm(A t)``, the identity for ``t = 0``."""
    if t == 0:
        return np.broadcast_to(np.eye(A.shape[-1]), A.shape).copy()
    return sla.expm(A * t)


def _general(cfg, scn, st, t0, t1, tgrid, e_start, v, want_ctrl, sink) -> dict | None:
    mem = cfg.members
    Mn = len(mem)
    T = len(tgrid)
    cl = assemble(cfg, scn)
    N = cl.N
    x0 = np.zeros(N + 2)
    for j, gidx in enumerate(mem):
        blk = cl.blocks[j]
        s = _split_state(st, gidx, blk, None)
        s[:2] = e_start[j]
        x0[cl.offsets[j] : cl.offsets[j + 1]] = s
    x0[N:] = v
    Aaug = sps.bmat([[cl.A, sps.csr_matrix(cl.Bv)], [None, sps.csr_matrix((2, 2))]], format="csr")
    ctrl_idx = np.concatenate(
        [
            np.arange(cl.offsets[j] + b.sl_ctrl.start, cl.offsets[j] + b.sl_ctrl.stop)
            for j, b in enumerate(cl.blocks)
        ]
    )
    dense = N + 2 <= DENSE_MAX
    nctl = len(ctrl_idx) // max(Mn, 1)

    def emit_states(i0: int, Xc: np.ndarray) -> None:
        Xs = Xc[:, :N]
        c = len(Xc)
        xc = Xs[:, ctrl_idx].reshape(c, Mn, nctl) if want_ctrl else None
        sink.put(i0, (cl.Ce @ Xs.T).T.reshape(c, Mn, 2), (cl.Cu @ Xs.T).T.reshape(c, Mn, 2), xc)

    if dense:
        Ad = Aaug.toarray()
    if T:
        d0 = tgrid[0] - t0
        x = sla.expm(Ad * d0) @ x0 if dense else _expm_mult(Aaug, x0, d0)
        h = float(tgrid[1] - tgrid[0]) if T > 1 else 0.0
        i = 0
        Ph = sla.expm(Ad * h) if dense else None
        while i < T:
            c = min(200, T - i)
            if dense:
                Xc = np.empty((c, N + 2))
                for r in range(c):
                    Xc[r] = x
                    x = Ph @ x
            elif c == 1:
                Xc = x[None]
            else:
                Xc = spla.expm_multiply(Aaug, x, start=0.0, stop=h * (c - 1), num=c, endpoint=True)
            emit_states(i, Xc)
            if sink.bad is not None:
                return None
            i += c
            xe = Xc[-1]
            if not dense and i < T:
                x = _expm_mult(Aaug, xe, h)
        dend = t1 - tgrid[-1]
    else:
        xe, dend = x0, t1 - t0
    xend = (sla.expm(Ad * dend) @ xe) if dense else _expm_mult(Aaug, xe, dend)
    res = {"ep_end": np.array([xend[cl.offsets[j] : cl.offsets[j] + 2] for j in range(Mn)])}
    xd_end, xc_end = [], []
    for j, b in enumerate(cl.blocks):
        seg = xend[cl.offsets[j] : cl.offsets[j + 1]]
        xd_end.append(seg[2 : b.sl_ctrl.start].copy() if b.n_delta else None)
        xc_end.append(seg[b.sl_ctrl])
    res["xd_end"] = xd_end
    res["xc_end"] = np.array(xc_end).reshape(Mn, -1)
    return res


def _cheb_coeffs(
    A0: np.ndarray, E: np.ndarray, a: float, b: float, h: float, nodes: int = 48
) -> tuple[np.ndarray, float]:
    """Chebyshev coefficients ``c_m`` of ``F(lam) = expm(h (A0 + lam E))`` on ``[a, b]`` and the
    largest error of the truncated series against ``expm`` at 65 points of ``[a, b]``."""
    j = np.arange(nodes)
    th = np.pi * (j + 0.5) / nodes
    lam = (a + b) / 2 + (b - a) / 2 * np.cos(th)
    F = sla.expm(h * (A0[None] + lam[:, None, None] * E[None]))
    m = np.arange(nodes)
    c = (2.0 / nodes) * np.einsum("mj,jab->mab", np.cos(np.outer(m, th)), F)
    c[0] /= 2
    mag = np.abs(c).reshape(nodes, -1).max(axis=1)
    small = mag <= 1e-15 * max(mag[0], 1.0)  # at the rounding floor of the node values
    p = next((m for m in range(1, nodes - 1) if small[m] and small[m + 1]), nodes)
    c = c[:p]
    x = np.linspace(-1.0, 1.0, 65)
    lt = (a + b) / 2 + (b - a) / 2 * x
    ref = sla.expm(h * (A0[None] + lt[:, None, None] * E[None]))
    Tm = np.cos(np.outer(np.arange(p), np.arccos(x)))
    approx = np.einsum("mx,mab->xab", Tm, c)
    return c, float(np.abs(approx - ref).max() / max(1.0, np.abs(ref).max()))


def _cheb_block(
    A0: np.ndarray, E: np.ndarray, a: float, b: float, h: float, B: int, nodes: int = 64
) -> tuple[np.ndarray, float]:
    """Chebyshev coefficients ``c[r, m]`` of ``F_r(lam) = expm(r h (A0 + lam E))`` on ``[a, b]``
    for ``r = 0..B`` (one truncation degree for all r), and the largest relative error of the
    truncated series against ``expm`` evaluated directly at 33 points and every r."""
    n1 = A0.shape[0]
    th = np.pi * (np.arange(nodes) + 0.5) / nodes
    lam = (a + b) / 2 + (b - a) / 2 * np.cos(th)
    F1 = sla.expm(h * (A0[None] + lam[:, None, None] * E[None]))
    Fr = np.empty((B + 1, nodes, n1, n1))
    Fr[0] = np.eye(n1)
    for r in range(1, B + 1):
        Fr[r] = Fr[r - 1] @ F1
    c = (2.0 / nodes) * np.einsum("mj,rjab->rmab", np.cos(np.outer(np.arange(nodes), th)), Fr)
    c[:, 0] /= 2
    mag = np.abs(c).max(axis=(0, 2, 3))
    small = mag <= 1e-15 * max(mag[0], 1.0)
    p = next((m for m in range(1, nodes - 1) if small[m] and small[m + 1]), nodes)
    c = c[:, :p]
    x = np.linspace(-1.0, 1.0, 33)
    lt = (a + b) / 2 + (b - a) / 2 * x
    rs = np.arange(B + 1)
    ref = sla.expm((rs[:, None, None, None] * h) * (A0[None, None] + lt[None, :, None, None] * E[None, None]))
    Tm = np.cos(np.outer(np.arange(p), np.arccos(x)))
    approx = np.einsum("mx,rmab->rxab", Tm, c)
    return c, float(np.abs(approx - ref).max() / max(1.0, np.abs(ref).max()))


def _cheb_setup(cfg: Config, scn: Any) -> dict:
    b1 = _member_blocks(cfg, scn, axes=1, first_only=True)[0]
    n = b1.n
    A0 = np.zeros((n + 1, n + 1))
    A0[:n, :n] = b1.A
    A0[:n, n] = b1.bv[:, 0]
    E = np.zeros((n + 1, n + 1))
    E[:n, :n] = np.outer(b1.Bw[:, 0], b1.Ce[0])  # includes the common gain k
    # L_M >= 0 and Gershgorin: spec(L_M) in [0, max_i (2 deg_i + p_i)] (no eigenvalue solve)
    LM = sps.csr_matrix(cfg.net.LM_sparse)
    hi = float(np.max(np.asarray(abs(LM).sum(axis=1)).ravel()))
    return {"b1": b1, "A0": A0, "E": E, "a": 0.0, "b": hi * (1 + 1e-12)}


def _cheb_ok(cfg: Config, scn: Any, tgrid: np.ndarray, notes: list) -> bool:
    """Whether the Chebyshev path is accurate for this configuration (else the sparse path)."""
    if len(tgrid) < 2:
        return False
    S = _cheb_setup(cfg, scn)
    c, err = _cheb_coeffs(S["A0"], S["E"], S["a"], S["b"], float(tgrid[1] - tgrid[0]))
    if err > tolerances.get("sim.chebyshev_tol"):
        notes.append(f"Chebyshev expansion not accurate enough (error {err:.2g}); sparse path used.")
        return False
    return True


def _cheb(cfg, scn, st, t0, t1, tgrid, e_start, v, want_ctrl, sink, notes) -> dict | None:
    """Identical agents, common gain k: the r-step map of ``I (x) A_0 + (k L_M) (x) E`` is
    ``F_r(L_M)`` with ``F_r(lam) = expm(r h (A_0 + lam E))``. For a block of B output steps
    (B <= 64) every ``F_r``, r = 0..B, is expanded in Chebyshev polynomials of L_M over
    ``[0, max_i sum_j |(L_M)_ij|]`` (it contains the spectrum of ``L_M >= 0``, Gershgorin),
    truncated where two consecutive coefficients reach the rounding floor (1e-15 of the
    largest) and checked against ``expm`` at 33 points for every r (``"sim.chebyshev_tol"``, else B is
    halved). One three-term recurrence per block (sparse products with L_M) then gives all B
    outputs by one dense product — memory linear in M."""
    mem = cfg.members
    Mn = len(mem)
    T = len(tgrid)
    S = _cheb_setup(cfg, scn)
    b1, A0, E, a, b = S["b1"], S["A0"], S["E"], S["a"], S["b"]
    n = b1.n
    LM = sps.csr_matrix(cfg.net.LM_sparse)
    Lt = ((2.0 / (b - a)) * LM - ((a + b) / (b - a)) * sps.identity(Mn, format="csr")).tocsr()
    X = np.zeros((Mn, 2, n + 1))
    for j, g in enumerate(mem):
        for ax in range(2):
            X[j, ax, :n] = _split_state(st, g, b1, ax)
            X[j, ax, 0] = e_start[j, ax]
    X[:, :, n] = v[None, :]

    def op(h: float):
        c, err = _cheb_coeffs(A0, E, a, b, h)
        p = len(c)
        Cst = c.transpose(0, 2, 1).reshape(p * (n + 1), n + 1)  # rows m (n+1) + j, cols i
        return p, Cst, err

    bufs: dict = {}

    def apply(X: np.ndarray, p: int, Cst: np.ndarray) -> np.ndarray:
        W = bufs.get(p)
        if W is None:
            W = bufs[p] = np.empty((Mn, 2, p, n + 1))
        flat = X.reshape(Mn, -1)
        W[:, :, 0, :] = X
        if p > 1:
            t_prev, t_cur = flat, Lt @ flat
            W[:, :, 1, :] = t_cur.reshape(Mn, 2, n + 1)
            for m in range(2, p):
                t_prev, t_cur = t_cur, 2.0 * (Lt @ t_cur) - t_prev
                W[:, :, m, :] = t_cur.reshape(Mn, 2, n + 1)
        return (W.reshape(Mn * 2, p * (n + 1)) @ Cst).reshape(Mn, 2, n + 1)

    def step(X: np.ndarray, h: float) -> np.ndarray:
        if h == 0:
            return X
        p, Cst, _ = op(h)
        return apply(X, p, Cst)

    sc = b1.sl_ctrl
    nc = sc.stop - sc.start
    # output map of one agent-axis state: rows e, u (without the Du term), controller states
    Omap = np.zeros((n + 1, 2 + (nc if want_ctrl else 0)))
    Omap[:n, 0] = b1.Ce[0]
    Omap[:n, 1] = b1.Cu[0]
    if want_ctrl:
        Omap[sc.start + np.arange(nc), 2 + np.arange(nc)] = 1.0
    Du1 = float(b1.Du[0, 0])
    n1 = n + 1
    if T:
        X = step(X, float(tgrid[0] - t0))
        h = float(tgrid[1] - tgrid[0]) if T > 1 else 0.0
        B, cb, err = 1, None, 0.0
        if T > 1:
            B = min(64, T)
            while True:
                cb, err = _cheb_block(A0, E, a, b, h, B)
                if (cb.shape[1] <= 21 and err <= tolerances.get("sim.chebyshev_tol")) or B == 1:
                    break
                B //= 2
            notes.append(
                f"Chebyshev path: blocks of {B} steps, degree {cb.shape[1] - 1} in L_M, maps "
                f"accurate to {err:.1e} (relative, against expm)."
            )
        if cb is None:  # a single output time
            cb = np.eye(n1)[None, None]
        p = cb.shape[1]
        G = np.einsum("rmij,io->rmjo", cb, Omap)  # row-vector output maps
        # time-major maps: row r of GT[o] gives output o at step r from the flattened
        # recurrence W (Mn*2 x p*n1), so one product per output writes (c, Mn*2) rows in place
        GT = [np.ascontiguousarray(G[:B, :, :, o].reshape(B, p * n1)) for o in range(2)]
        Gc = None
        if want_ctrl:
            Gc = np.ascontiguousarray(G[:B, :, :, 2:].transpose(0, 3, 1, 2).reshape(B * nc, p * n1))
        Cst = [cb[r].transpose(0, 2, 1).reshape(p * n1, n1) for r in range(cb.shape[0])]
        W = np.empty((Mn, 2, p, n1))
        i = 0
        while i < T:
            c = min(B, T - i)
            flat = X.reshape(Mn, -1)
            W[:, :, 0, :] = X
            if p > 1:
                t_prev, t_cur = flat, Lt @ flat
                W[:, :, 1, :] = t_cur.reshape(Mn, 2, n1)
                for m in range(2, p):
                    t_prev, t_cur = t_cur, 2.0 * (Lt @ t_cur) - t_prev
                    W[:, :, m, :] = t_cur.reshape(Mn, 2, n1)
            Wf = W.reshape(Mn * 2, p * n1)
            ee, uu = sink.rows(i, c)
            np.matmul(GT[0][:c], Wf.T, out=ee.reshape(c, Mn * 2))
            np.matmul(GT[1][:c], Wf.T, out=uu.reshape(c, Mn * 2))
            if Du1:
                Le = LM @ ee.transpose(1, 0, 2).reshape(Mn, -1)
                uu += Du1 * Le.reshape(Mn, c, 2).transpose(1, 0, 2)
            xc = None
            if Gc is not None:
                xc = (Gc[: c * nc] @ Wf.T).reshape(c, nc, Mn, 2).transpose(0, 2, 3, 1).reshape(c, Mn, 2 * nc)
            sink.commit(i, c, ee, uu, xc)
            if sink.bad is not None:
                return None
            i += c
            r_next = B if i < T else c - 1
            X = (Wf @ Cst[r_next]).reshape(Mn, 2, n1)
        X = step(X, float(t1 - tgrid[-1]))
    else:
        X = step(X, float(t1 - t0))
    nd = b1.n_delta
    return {
        "ep_end": X[:, :, 0].copy(),
        "xd_end": [
            np.concatenate([X[j, 0, 1 : 1 + nd], X[j, 1, 1 : 1 + nd]]) if nd else None for j in range(Mn)
        ],
        "xc_end": np.concatenate([X[:, 0, sc], X[:, 1, sc]], axis=1),
    }


def _expm_mult(A, x, t: float) -> np.ndarray:
    if t == 0:
        return np.array(x, float)
    return spla.expm_multiply(A * t, x)


def check_no_algebraic_loop(scn: Any) -> None:
    """Raise ModelError when a direct feed-through of C and of some delta would form an
    algebraic loop (see :func:`nisynth.sim.agents.agent_blocks`)."""
    if not scn.deltas:
        return
    if np.any(np.asarray(scn.controller.D) != 0) and any(
        d is not None and np.any(np.asarray(d.D) != 0) for d in scn.deltas
    ):
        raise ModelError(
            "algebraic loop: C(s) and an uncertainty delta_i(s) both have direct "
            "feed-through; make one strictly proper"
        )
