"""Agent and controller blocks of the networked closed loop, and unicycle kinematics.

Per agent ``i`` (paper Fig. 4 and Fig. 6; docs/theory.md §7.1) the linear part is written in
*error coordinates* ``e_p = p - h_i - r`` (``p`` the integrator state, the robot position):

* plant ``1/s + delta_i(s)`` per axis: ``de_p/dt = u - dr/dt``, ``dx_d/dt = A_d x_d + B_d u``,
  output error ``e_i = e_p + C_d x_d + D_d u`` (``y_i = e_i + h_i + r``);
* controller (per agent, ``C (x) I_2`` for SISO C): ``dx_c/dt = A_c x_c + B_c k_i w_i``,
  ``u_i = sign (C_c x_c + D_c k_i w_i)``, ``w_i = sum_j (L_M)_ij e_j`` (eq. (7) with the
  minus sign of eq. (8): ``sign = -1``).

Eliminating ``u`` (no algebraic loop: either ``D_c = 0`` or ``D_d = 0``) gives the per-agent
blocks ``ds/dt = A_i s + Bw_i w_i + bv_i dr/dt``, ``e_i = Ce_i s``, ``u_i = Cu_i s + Du_i w_i``,
so the network closed loop is ``A = blkdiag(A_i) + blkdiag(Bw_i)(L_M (x) I_2) blkdiag(Ce_i)``;
for identical agents and gains ``K = diag(k_i)`` it is ``I (x) A_0 + (K L_M) (x) E``
(docs/theory.md §7.2, §7.5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ModelError
from ..lti import LTISystem

__all__ = [
    "Blocks",
    "agent_blocks",
    "controller_matrices",
    "delta_matrices",
    "unicycle_command",
    "unicycle_step",
    "lookahead_point",
]


@dataclass(frozen=True, eq=False)
class Blocks:
    """Per-agent closed-loop blocks (see the module docstring).

    ``A`` (n x n), ``Bw`` (n x d), ``Ce`` (d x n), ``Cu`` (d x n), ``Du`` (d x d), ``bv`` (n x d),
    with ``d`` the number of axes handled (2, or 1 for one decoupled axis). State layout:
    ``[e_p (d), x_d (d * n_d), x_c (n_c2)]``; ``sl_ctrl`` is the slice of the controller states.
    """

    A: np.ndarray
    Bw: np.ndarray
    Ce: np.ndarray
    Cu: np.ndarray
    Du: np.ndarray
    bv: np.ndarray
    n_delta: int
    sl_ctrl: slice

    @property
    def n(self) -> int:
        return self.A.shape[0]


def controller_matrices(C: LTISystem, axes: int = 2) -> tuple[np.ndarray, ...]:
    """``(A, B, C, D)`` of the per-agent controller acting on ``axes`` axes: ``C (x) I_axes`` for
    a SISO C, C itself for a 2 x 2 C (only with ``axes = 2``)."""
    if C.is_siso:
        eye = np.eye(axes)
        return (np.kron(eye, C.A), np.kron(eye, C.B), np.kron(eye, C.C), np.kron(eye, C.D))
    if axes != 2 or C.m != 2 or C.p != 2:
        raise ModelError(f"a {C.p} x {C.m} controller cannot act on {axes} decoupled axis")
    return (np.asarray(C.A), np.asarray(C.B), np.asarray(C.C), np.asarray(C.D))


def delta_matrices(delta: LTISystem | None, axes: int = 2) -> tuple[np.ndarray, ...]:
    """Per-axis copies of a SISO uncertainty ``delta(s)`` (zero-order when ``None``)."""
    eye = np.eye(axes)
    if delta is None:
        return (np.zeros((0, 0)), np.zeros((0, axes)), np.zeros((axes, 0)), np.zeros((axes, axes)))
    return (np.kron(eye, delta.A), np.kron(eye, delta.B), np.kron(eye, delta.C), np.kron(eye, delta.D))


def agent_blocks(
    delta: LTISystem | None,
    Cm: tuple[np.ndarray, ...],
    k: float,
    sign: int,
    frozen: bool = False,
    axes: int = 2,
) -> Blocks:
    """Closed-loop blocks of one agent (module docstring).

    Parameters
    ----------
    delta : LTISystem or None
        Additive uncertainty of ``1/s + delta(s)`` (None: single integrator).
    Cm : tuple
        Controller matrices from :func:`controller_matrices`.
    k : float
        The agent's gain ``k_i``.
    sign : {-1, +1}
        -1 negative feedback (eq. (8)); +1 the law (7) as printed.
    frozen : bool
        Hardware fault: the robot does not move (``u = 0``), its states are held and only
        ``e_p`` drifts with the target, ``de_p/dt = -dr/dt``.
    axes : int
        2 (both planar axes) or 1 (one decoupled axis, SISO C only).
    """
    Ad, Bd, Cd, Dd = delta_matrices(delta, axes)
    Ac, Bc, Cc, Dc = Cm
    d = axes
    nd, nc = Ad.shape[0], Ac.shape[0]
    n = d + nd + nc
    sd, sc = slice(d, d + nd), slice(d + nd, n)
    bv = np.zeros((n, d))
    bv[:d, :d] = -np.eye(d)
    if frozen:
        Ce = np.zeros((d, n))
        Ce[:, :d] = np.eye(d)
        Ce[:, sd] = Cd
        return Blocks(
            np.zeros((n, n)), np.zeros((n, d)), Ce, np.zeros((d, n)), np.zeros((d, d)), bv, nd // d, sc
        )
    As = np.zeros((n, n))
    As[sd, sd] = Ad
    As[sc, sc] = Ac
    Bu = np.zeros((n, d))
    Bu[:d] = np.eye(d)
    Bu[sd] = Bd
    Bw0 = np.zeros((n, d))
    Bw0[sc] = Bc * k
    Ce0 = np.zeros((d, n))
    Ce0[:, :d] = np.eye(d)
    Ce0[:, sd] = Cd
    Cu = np.zeros((d, n))
    Cu[:, sc] = sign * Cc
    Du = sign * Dc * k
    if np.any(Dd != 0) and np.any(Dc != 0):
        raise ModelError(
            "algebraic loop: the uncertainty delta(s) and the controller C(s) both have a "
            "direct feed-through (D != 0); make one of them strictly proper"
        )
    A = As + Bu @ Cu
    Bw = Bw0 + Bu @ Du
    Ce = Ce0 + Dd @ Cu
    return Blocks(A, Bw, Ce, Cu, Du, bv, nd // d, sc)


# --------------------------------------------------------------------------- unicycles
def lookahead_point(pose: np.ndarray, ell: float) -> np.ndarray:
    """Controlled output of a unicycle: the point ``ell`` ahead of the axle centre,
    ``(x + ell cos theta, y + ell sin theta)``; ``pose`` is (..., 3)."""
    out = pose[..., :2].copy()
    out[..., 0] += ell * np.cos(pose[..., 2])
    out[..., 1] += ell * np.sin(pose[..., 2])
    return out


def unicycle_command(
    u: np.ndarray,
    theta: np.ndarray,
    ell: float,
    wheel_base: float,
    vmax: float,
    cs: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Input-output feedback linearization about the look-ahead point, with wheel saturation.

    The look-ahead point ``q = (x, y) + ell (cos theta, sin theta)`` moves with
    ``dq/dt = R(theta) [v, ell omega]^T``, so the desired point velocity ``u`` is produced by
    ``v = cos(theta) u_x + sin(theta) u_y``, ``omega = (-sin(theta) u_x + cos(theta) u_y) / ell``
    (Slotine & Li; the paper's Section 5 "input-output feedback linearization").
    Wheel speeds ``v_R, v_L = v +- omega b / 2``; when ``max(|v_R|, |v_L|) > vmax`` both are
    scaled by the same factor, which keeps the turning radius (assumption: the robot's speed
    controller saturates that way).

    ``cs`` (..., 2), optional: ``[cos(theta), sin(theta)]`` already computed by the caller.

    Returns
    -------
    v, omega, wheels, saturated
        Linear and angular speeds after saturation, wheel speeds (..., 2) ``[v_R, v_L]``, and
        a boolean mask of saturated agents.
    """
    if cs is None:
        c, s = np.cos(theta), np.sin(theta)
    else:
        c, s = cs[..., 0], cs[..., 1]
    v = c * u[..., 0] + s * u[..., 1]
    om = (-s * u[..., 0] + c * u[..., 1]) / ell
    vr, vl = v + om * wheel_base / 2, v - om * wheel_base / 2
    peak = np.maximum(np.abs(vr), np.abs(vl))
    sat = peak > vmax
    fac = np.where(sat, vmax / np.where(sat, peak, 1.0), 1.0)
    vr, vl = vr * fac, vl * fac
    wheels = np.empty(vr.shape + (2,))
    wheels[..., 0], wheels[..., 1] = vr, vl
    return (vr + vl) / 2, (vr - vl) / wheel_base, wheels, sat


def unicycle_step(pose: np.ndarray, v: np.ndarray, om: np.ndarray, h: float) -> np.ndarray:
    """Exact pose after ``h`` seconds at constant ``(v, omega)`` (circular arcs).

    ``x += v h cos(theta + omega h / 2) sinc(omega h / 2)`` (and ``sin`` for y), ``theta += omega h``:
    the closed form of ``dx/dt = v cos theta, dy/dt = v sin theta, dtheta/dt = omega``, written
    with ``sinc`` so that it stays exact as ``omega -> 0`` (straight line).
    """
    th = pose[..., 2]
    half = om * h / 2
    sc = np.sinc(half / np.pi)
    out = np.empty_like(pose)
    out[..., 0] = pose[..., 0] + v * h * np.cos(th + half) * sc
    out[..., 1] = pose[..., 1] + v * h * np.sin(th + half) * sc
    out[..., 2] = th + om * h
    return out
