"""Correctness of the simulator's fast paths (not timings).

* the exact linear engine (modal, Chebyshev and sparse paths, writing its outputs once)
  against ``scipy.integrate.solve_ivp`` at tight tolerance on small teams;
* the lazily derived ``errors`` and ``status`` against their eager definitions, and the
  single-pass metrics against the direct (previous) definitions;
* the vectorised sampled-data loop against a plain per-agent loop;
* the barrier-function filter (exact active-set solution, Verlet neighbour lists) against the
  Clarabel QP, and the barrier constraints at its output;
* the closest-pair sweep of the distance metric.
"""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest
import scipy.signal as ssig
from scipy.integrate import solve_ivp
from scipy.spatial import cKDTree

import nisynth.sim.linear as lin
from nisynth.network import Network
from nisynth.sim import Event, Reference, Scenario, closed_loop_matrix, formation_offsets, simulate
from nisynth.sim.agents import controller_matrices, unicycle_command
from nisynth.sim.collision import NeighbourList, cbf_filter, close_pairs
from nisynth.sim.metrics import _closest_pair, compute_metrics, min_distance

C_REF = ([1.0, 1.0, 1.0], [2.0, 7.0, 17.0, 17.0, 5.0])
GM = 27.28810387


def ring_chords(M: int, seed: int = 0) -> Network:
    rng = np.random.default_rng(seed)
    edges = {tuple(sorted((i, (i + 1) % M))) for i in range(M)}
    while len(edges) < M + max(1, M // 10):
        edges.add(tuple(sorted(int(x) for x in rng.choice(M, 2, replace=False))))
    return Network.from_edges(M, sorted(edges), {0: 1.0, M // 2: 1.0})


def ivp_reference(scn: Scenario, rtol: float = 1e-11, atol: float = 1e-13):
    """Positions and inputs of a constant-velocity target run by solve_ivp on the closed loop
    ``ds/dt = A s + B_v v`` (error coordinates; docs/theory.md §7.1)."""
    cl = closed_loop_matrix(scn)
    v = np.asarray(scn.reference.velocity_at(0.0), float)
    x0 = np.zeros(cl.N)
    e0 = np.asarray(scn.initial_positions) - np.asarray(scn.offsets) - scn.reference(0.0)
    for j in range(scn.M):
        x0[cl.offsets[j] : cl.offsets[j] + 2] = e0[j]
    A, Bv = cl.A.toarray(), cl.Bv @ v
    n = int(round(scn.t_final / scn.dt))
    tg = np.arange(n + 1) * scn.dt
    sol = solve_ivp(
        lambda t, x: A @ x + Bv, (0.0, tg[-1]), x0, t_eval=tg, rtol=rtol, atol=atol, method="DOP853"
    )
    e = (cl.Ce @ sol.y).T.reshape(len(tg), scn.M, 2)
    u = (cl.Cu @ sol.y).T.reshape(len(tg), scn.M, 2)
    return e + np.asarray(scn.offsets) + scn.reference(tg)[:, None, :], u


@pytest.mark.parametrize("path", ["modal", "chebyshev", "sparse"])
def test_exact_paths_match_solve_ivp(monkeypatch, path):
    M = 24
    net = ring_chords(M)
    k = 0.3 * GM / net.lambda_max().value
    kw = {}
    if path == "chebyshev":
        monkeypatch.setattr(lin, "MODAL_MAX", 4)
    elif path == "sparse":
        kw = dict(k=k * np.linspace(0.7, 1.0, M))  # per-agent gains: the sparse path beyond MODAL_MAX
        monkeypatch.setattr(lin, "MODAL_MAX", 4)
    rng = np.random.default_rng(3)
    scn = Scenario(
        C_REF,
        net,
        k=kw.pop("k", k),
        offsets=formation_offsets("polygon", M, 1.0),
        initial_positions=rng.uniform(-1, 1, (M, 2)),
        reference=Reference("line", velocity=(0.03, -0.01)),
        t_final=6.0,
        dt=0.02,
        store_controller_states=True,
    )
    res = simulate(scn)
    assert any("Chebyshev path" in x for x in res.notes) == (path == "chebyshev")
    y, u = ivp_reference(scn)
    np.testing.assert_allclose(res.positions, y, atol=1e-9)
    np.testing.assert_allclose(res.inputs, u, atol=1e-9)
    assert res.controller_states.shape == (len(res.t), M, 8)


def test_chebyshev_with_feedthrough_matches_solve_ivp(monkeypatch):
    # C(inf) != 0: the D_c k L_M e term of the inputs, added block by block
    monkeypatch.setattr(lin, "MODAL_MAX", 4)
    M = 20
    net = ring_chords(M, seed=2)
    rng = np.random.default_rng(5)
    scn = Scenario(
        ([1.0, 3.0], [1.0, 1.0]),
        net,
        k=0.4,
        initial_positions=rng.uniform(-1, 1, (M, 2)),
        reference=Reference("line", velocity=(-0.02, 0.01)),
        t_final=4.0,
        dt=0.02,
    )
    res = simulate(scn)
    assert any("Chebyshev path" in x for x in res.notes)
    y, u = ivp_reference(scn)
    np.testing.assert_allclose(res.positions, y, atol=1e-9)
    np.testing.assert_allclose(res.inputs, u, atol=1e-9)


# ------------------------------------------------------------------ lazy fields and metrics
def _runs():
    net = Network.from_edges(5, [(0, 1), (1, 2), (2, 3), (3, 4), (4, 0), (0, 2), (0, 3)], {0: 1.0})
    off = formation_offsets("polygon", 5, 0.4)
    p0 = off + np.random.default_rng(8).uniform(-0.3, 0.3, (5, 2))
    ref = Reference("line", velocity=(0.01, 0.005), t_start=4.0)
    evs = (
        Event(6.0, "loss", agent=1, fault="hardware", reconfigure_after=2.0, new_shape="polygon"),
        Event(12.0, "loss", agent=3, fault="communication"),
    )
    base = dict(offsets=off, initial_positions=p0, reference=ref, events=evs, t_final=20.0, dt=0.02)
    return (
        simulate(Scenario(C_REF, net, k=1.2, **base)),
        simulate(Scenario(C_REF, net, k=1.2, model="unicycle", **base)),
        simulate(Scenario(C_REF, net, k=1.2, camera_rate=25.0, latency=0.04, **base)),
    )


@pytest.fixture(scope="module")
def runs():
    return _runs()


def _offsets_over_time(res) -> np.ndarray:
    """Offsets in force at each output time, from the events (eager definition)."""
    off = np.repeat(np.asarray(res.offsets_initial)[None], len(res.t), axis=0).astype(float)
    for ev in res.events:
        when = ev.get("applied_at", ev["time"])
        k = int(np.searchsorted(res.t, when - 1e-9))
        if ev["kind"] == "reconfigure" or (ev["kind"] == "loss" and "communication" in ev["detail"]):
            seg = [s for s in res.segments if abs(s["t0"] - when) < 1e-9] if res.segments else []
            if seg:
                off[k:] = seg[0]["offsets"]
    return off


def test_lazy_errors_and_status_equal_eager_definitions(runs):
    for res in runs:
        assert "errors" not in res.__dict__ and "status" not in res.__dict__  # not built yet
        d = res.to_dict(max_samples=37)  # decimated rows only, still not built
        assert "errors" not in res.__dict__
        E, S = res.errors, res.status
        assert E.dtype == np.float64 and E.shape == res.positions.shape and not E.flags.writeable
        assert S.dtype == np.int8 and S.shape == res.positions.shape[:2] and not S.flags.writeable
        step = d["decimation"]
        np.testing.assert_array_equal(np.asarray(d["series"]["status"]), S[::step])
        got = np.array(d["series"]["errors"], dtype=object)
        got = np.vectorize(lambda v: np.nan if v is None else float(v))(got).astype(float)
        np.testing.assert_array_equal(got, E[::step])
        # y - h - r where the agent is in the formation, NaN once it has left
        removed = S == 2
        assert np.all(np.isnan(E[removed]))
        if res.engine == "exact":
            eager = res.positions - _offsets_over_time(res) - res.references[:, None, :]
            ok = ~removed
            np.testing.assert_array_equal(E[ok], eager[ok])
        # status: frozen from the hardware fault until the removal, removed afterwards
        t_fault = res.events[0].get("applied_at", res.events[0]["time"])
        k = int(np.searchsorted(res.t, t_fault - 1e-9))
        assert np.all(S[:k] == 0) and S[k, 1] == 1 and S[-1, 1] == 2 and S[-1, 3] == 2


def test_pickle_materialises_lazy_fields(runs):
    res = runs[0]
    back = pickle.loads(pickle.dumps(res))
    np.testing.assert_array_equal(back.errors, res.errors)
    np.testing.assert_array_equal(back.status, res.status)
    assert back.metrics.to_dict() == res.metrics.to_dict()


def _reference_metrics(t, errors, status, phases, tol):
    """The direct definitions (the previous implementation): E0, peak, steady errors,
    settling times."""
    act = status == 0
    norms = np.hypot(errors[..., 0], errors[..., 1])
    norms = np.where(act & np.isfinite(norms), norms, np.nan)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        E0 = float(np.nanmax(norms[0])) if np.any(np.isfinite(norms[0])) else 0.0
        tol = tol if tol is not None else max(0.02 * E0, 0.02)
        peak = float(np.nanmax(norms)) if np.any(np.isfinite(norms)) else 0.0
        out = []
        for ph in phases:
            sel = np.nonzero((t >= ph["t0"] - 1e-12) & (t <= ph["t1"] + 1e-12))[0]
            t0, t1 = float(t[sel[0]]), float(t[sel[-1]])
            tail = sel[t[sel] >= t1 - 0.1 * (t1 - t0) - 1e-12]
            ss = np.nanmean(np.where(act[tail][..., None], errors[tail], np.nan), axis=0)
            dev = np.hypot(errors[sel, :, 0] - ss[None, :, 0], errors[sel, :, 1] - ss[None, :, 1])
            dev = np.where(act[sel], dev, np.nan)
            dmax = np.nanmax(np.where(np.isfinite(dev), dev, -np.inf), axis=1)
            bad = np.nonzero(dmax > tol)[0]
            ts = t0 if len(bad) == 0 else (None if bad[-1] == len(sel) - 1 else float(t[sel[bad[-1] + 1]]))
            out.append((ss, ts))
    return E0, tol, peak, out


@pytest.mark.parametrize("tol", [None, 0.004, 0.05])
def test_single_pass_metrics_equal_direct_definitions(runs, tol):
    for res in runs:
        phases = [{"t0": p["t0"], "t1": p["t1"], "velocity": p["velocity"]} for p in res.metrics.phases]
        E0, tol_v, peak, ref = _reference_metrics(res.t, res.errors, res.status, phases, tol)
        m = compute_metrics(
            res.t,
            res.errors,
            res.inputs,
            res.status,
            res.positions,
            res.body_positions,
            phases,
            [],
            False,
            tol,
        )
        for mm in (m,) if tol is not None else (m, res.metrics):  # the engine's figures too
            assert mm.tolerance == pytest.approx(tol_v, rel=1e-15)
            assert mm.peak_error == pytest.approx(peak, rel=1e-14)
            for ph, (ss, ts) in zip(mm.phases, ref):
                np.testing.assert_allclose(ph["steady_error"], ss, rtol=1e-12, atol=1e-15)
                assert ph["settling_time"] == ts
        p2 = np.einsum("tmi,tmi->t", res.inputs, res.inputs)
        assert m.control_effort == pytest.approx(float(np.sum(0.5 * (p2[1:] + p2[:-1]) * np.diff(res.t))))
        assert res.metrics.control_effort == pytest.approx(m.control_effort, rel=1e-12)


def test_divergence_stops_at_the_first_row_beyond_the_bound():
    net = Network.ring(4, {0: 1.0})
    p0 = np.random.default_rng(1).uniform(-0.3, 0.3, (4, 2))
    scn = Scenario(
        C_REF, net, k=1.5, sign=1, initial_positions=p0, t_final=400.0, dt=0.05, divergence_bound=50.0
    )
    res = simulate(scn)
    full = simulate(scn, divergence_bound=1e300)  # the same trajectory, not stopped
    mag = np.abs(full.errors).max(axis=(1, 2))
    first = int(np.nonzero(mag > 50.0)[0][0])
    assert len(res.t) == first + 1 and res.metrics.diverging
    np.testing.assert_array_equal(res.positions, full.positions[: first + 1])


# --------------------------------------------------------------------- sampled-data loop
def _plain_sampled(scn: Scenario) -> np.ndarray:
    """Reference loop, agent by agent: integrators + per-agent ZOH uncertainty, camera with
    latency, Tustin controller (no events, no collisions)."""
    M = scn.M
    Tc = 1.0 / scn.camera_rate
    h = scn.dt
    nctrl = int(round(Tc / h))
    dly = int(round(scn.latency / Tc))
    Ac, Bc, Cc, Dc = controller_matrices(scn.controller, 2)
    Ad, Bd, Cd, Dd, _ = ssig.cont2discrete((Ac, Bc, Cc, Dc), Tc, method="bilinear")
    LM = np.asarray(scn.network.LM)
    k = np.asarray(scn.k)
    from scipy.linalg import expm

    zoh = []
    for d in scn.deltas:
        n = d.n
        aug = np.zeros((n + 1, n + 1))
        aug[:n, :n], aug[:n, n] = d.A, d.B[:, 0]
        E = expm(aug * h)
        zoh.append((E[:n, :n], E[:n, n], d.C[0], float(d.D[0, 0])))
    p = np.array(scn.initial_positions, float)
    xd = [np.zeros((2, z[0].shape[0])) for z in zoh]
    xc = np.zeros((M, Ad.shape[0]))
    u = np.zeros((M, 2))

    def out():
        return np.array([p[i] + zoh[i][2] @ xd[i].T + zoh[i][3] * u[i] for i in range(M)])

    buf = [out()] * (dly + 1)
    n = int(round(scn.t_final / h))
    Y = np.zeros((n + 1, M, 2))
    for step in range(n + 1):
        t = step * h
        if step % nctrl == 0:
            y = out()
            buf = buf[1:] + [y]
            w = LM @ (buf[0] - scn.offsets - scn.reference(t))
            for i in range(M):
                kw = k[i] * w[i]
                u[i] = scn.sign * (Cd @ xc[i] + Dd @ kw)
                xc[i] = Ad @ xc[i] + Bd @ kw
        Y[step] = out()
        for i in range(M):
            Phi, Gam = zoh[i][:2]
            xd[i] = xd[i] @ Phi.T + np.outer(u[i], Gam)
        p = p + h * u
    return Y


def test_vectorised_sampled_loop_matches_plain_loop():
    M = 5
    net = Network.path(M, {0: 1.0})
    deltas = (
        ([0.1], [1.0, 2.0]),
        ([0.05, 0.0], [1.0, 3.0, 2.0]),
        ([0.2], [1.0, 4.0]),
        ([0.1], [1.0, 2.0]),
        ([0.0], [1.0, 1.0]),
    )
    scn = Scenario(
        C_REF,
        net,
        k=np.linspace(0.6, 1.0, M),
        model="uncertain",
        deltas=deltas,
        initial_positions=np.random.default_rng(2).uniform(-0.5, 0.5, (M, 2)),
        reference=Reference("line", velocity=(0.01, 0.0)),
        camera_rate=25.0,
        latency=0.08,
        t_final=6.0,
        dt=0.02,
    )
    res = simulate(scn)
    np.testing.assert_allclose(res.positions, _plain_sampled(scn), atol=1e-12)


def test_unicycle_command_with_given_trigonometry():
    rng = np.random.default_rng(0)
    u, th = rng.normal(size=(7, 2)), rng.uniform(-3, 3, 7)
    cs = np.column_stack([np.cos(th), np.sin(th)])
    for a, b in zip(
        unicycle_command(u, th, 0.05, 0.08, 0.3), unicycle_command(u, th, 0.05, 0.08, 0.3, cs=cs)
    ):
        np.testing.assert_array_equal(a, b)


# --------------------------------------------------------------------------- barrier QP
def _slacks(u, p, movable, d_s, gamma):
    pr = close_pairs(p, 3 * d_s)
    i, j = pr[:, 0], pr[:, 1]
    keep = movable[i] | movable[j]
    i, j = i[keep], j[keep]
    dp = p[i] - p[j]
    ui = np.where(movable[i, None], u[i], 0)
    uj = np.where(movable[j, None], u[j], 0)
    return 2 * (dp * (ui - uj)).sum(1) + gamma * ((dp**2).sum(1) - d_s**2)


def test_cbf_single_pair_closed_form_is_exact():
    p = np.array([[0.0, 0.0], [0.15, 0.0], [5.0, 5.0]])
    u = np.array([[0.4, 0.1], [-0.4, 0.0], [0.3, 0.3]])
    d_s, g = 0.1, 5.0
    for movable in (np.ones(3, bool), np.array([True, False, True])):
        out, info = cbf_filter(u, p, movable, d_s, g)
        assert info["method"] == "active-set" and not info["failed"]
        dp = p[0] - p[1]
        a = np.concatenate([2 * dp, -2 * dp * movable[1]])
        un = np.concatenate([u[0], u[1] * movable[1]])
        r = -g * (dp @ dp - d_s**2) - a @ un
        lam = 2 * r / (a @ a)
        x = un + 0.5 * lam * a
        np.testing.assert_allclose(out[0], x[:2], rtol=1e-14, atol=1e-15)
        if movable[1]:
            np.testing.assert_allclose(out[1], x[2:], rtol=1e-14, atol=1e-15)
        else:
            np.testing.assert_array_equal(out[1], u[1])  # a frozen robot keeps its (zero) command
        np.testing.assert_array_equal(out[2], u[2])
        qp, _ = cbf_filter(u, p, movable, d_s, g, method="qp")
        np.testing.assert_allclose(out, qp, atol=1e-7)


@pytest.mark.parametrize("seed", range(12))
def test_cbf_active_set_equals_qp_and_keeps_the_barrier(seed):
    rng = np.random.default_rng(seed)
    M = int(rng.integers(3, 10))
    d_s, g = 0.1, 5.0
    p = rng.uniform(-0.12, 0.12, (M, 2)) * np.sqrt(M)
    u = -2.0 * p + rng.normal(scale=0.2, size=(M, 2))  # converging: several constraints compete
    movable = rng.uniform(size=M) > 0.2
    u[~movable] = 0.0
    # keep the start outside the safe distance, so that the QP is feasible
    d = np.hypot(*(p[:, None] - p[None]).transpose(2, 0, 1))[np.triu_indices(M, 1)]
    if d.min() < 1.05 * d_s:
        p *= 1.05 * d_s / d.min()
    out, info = cbf_filter(u, p, movable, d_s, g)
    qp, qinfo = cbf_filter(u, p, movable, d_s, g, method="qp")
    if info is None:  # nominal input already safe
        assert np.all(_slacks(u, p, movable, d_s, g) >= -1e-12)
        return
    assert not info["failed"] and not qinfo["failed"]
    assert np.all(_slacks(out, p, movable, d_s, g) >= -1e-12)  # the barrier constraints hold
    np.testing.assert_allclose(out, qp, atol=2e-6)
    np.testing.assert_array_equal(out[~movable], u[~movable])
    assert ((out - u) ** 2).sum() <= ((qp - u) ** 2).sum() + 1e-12  # optimal, to rounding


def test_cbf_crowd_keeps_the_barrier_and_matches_qp():
    rng = np.random.default_rng(11)
    M = 40
    p = np.stack(np.meshgrid(np.arange(8), np.arange(5)), -1).reshape(-1, 2) * 0.12
    p = p + rng.uniform(-0.005, 0.005, p.shape)
    u = rng.normal(scale=0.5, size=(M, 2))
    movable = np.ones(M, bool)
    out, info = cbf_filter(u, p, movable, 0.1, 5.0)
    qp, _ = cbf_filter(u, p, movable, 0.1, 5.0, method="qp")
    tol = 1e-12 if info["method"] == "active-set" else 1e-7
    assert np.all(_slacks(out, p, movable, 0.1, 5.0) >= -tol)
    np.testing.assert_allclose(out, qp, atol=1e-5)


def test_neighbour_list_returns_exactly_the_close_pairs():
    rng = np.random.default_rng(4)
    M, R = 60, 0.3
    p = rng.uniform(-1, 1, (M, 2))
    nl = NeighbourList(R, 0.1)
    for step in range(80):
        p = p + rng.normal(scale=0.005, size=p.shape)  # small moves: the list is reused
        if step == 40:
            p[3] = np.nan  # a non-finite position: measured directly
        if step == 41:
            p[3] = 0.0
        pr, dp, dist = nl.pairs(p)
        ref = close_pairs(p, R)
        ref = ref[np.lexsort((ref[:, 1], ref[:, 0]))] if len(ref) else ref
        np.testing.assert_array_equal(pr, ref)
        np.testing.assert_allclose(dp, p[pr[:, 0]] - p[pr[:, 1]], rtol=0, atol=0)
        np.testing.assert_allclose(dist, np.hypot(dp[:, 0], dp[:, 1]), rtol=1e-15)
    # rebuilt at the start, after the non-finite position and when agents moved past half the
    # skin, but reused on most steps (7 rebuilds in 80 steps for this seed)
    assert 2 <= nl.rebuilds <= 20


def test_cbf_run_keeps_safe_distance_with_warm_start():
    M = 6
    net = Network.complete(M, {0: 1.0})
    off = formation_offsets("polygon", M, 0.3)
    p0 = -off + np.random.default_rng(0).uniform(-0.02, 0.02, (M, 2))  # everyone crosses the centre
    res = simulate(
        Scenario(C_REF, net, k=1.5, offsets=off, initial_positions=p0, collision="cbf", t_final=15.0, dt=0.01)
    )
    P = res.positions
    iu = np.triu_indices(M, 1)
    dmin = np.sqrt(((P[:, iu[0]] - P[:, iu[1]]) ** 2).sum(-1)).min()
    assert dmin >= 0.1 - 2e-3 and not res.qp_failures


# ------------------------------------------------------------------------------ helpers
@pytest.mark.parametrize("seed", range(6))
def test_closest_pair_sweep_equals_kdtree(seed):
    rng = np.random.default_rng(seed)
    p = rng.uniform(-1, 1, (400, 2)) * [1.0, 10.0 ** rng.uniform(-3, 0)]
    if seed % 2:
        p[:, 0] = np.round(p[:, 0], 1)  # many ties along the sweep axis
    dd, _ = cKDTree(p).query(p, k=2)
    d = _closest_pair(p, max_offset=10_000)
    assert d == float(dd[:, 1].min())
    body = np.repeat(p[None], 3, axis=0)
    assert min_distance(body) == float(dd[:, 1].min())


def test_cbf_degenerate_collinear_cluster(monkeypatch):
    # three robots on a line squeezed together: the three pair constraints are linearly
    # dependent (a_02 = 2 (a_01 + a_12)), the dual block is singular and the least-distance
    # (NNLS) route solves it
    import nisynth.sim.collision as col

    calls = []
    orig = col._ldp_multipliers

    def spy(A, r):
        calls.append(len(r))
        return orig(A, r)

    monkeypatch.setattr(col, "_ldp_multipliers", spy)
    p = np.array([[0.0, 0.0], [0.12, 0.0], [0.24, 0.0]])
    u = np.array([[1.0, 0.2], [0.0, -0.1], [-1.0, 0.1]])
    movable = np.ones(3, bool)
    out, info = cbf_filter(u, p, movable, 0.1, 5.0)
    qp, _ = cbf_filter(u, p, movable, 0.1, 5.0, method="qp")
    assert calls and info["method"] == "active-set"
    assert np.all(_slacks(out, p, movable, 0.1, 5.0) >= -1e-12)
    np.testing.assert_allclose(out, qp, atol=1e-6)
