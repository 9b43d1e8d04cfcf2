"""Benchmark of the formation simulator against general-purpose integrators (one process).

Same networked LTI system for every method: M single-integrator agents on a ring with M/10
random chords (seeded), agents 0 and M/2 pinned, the reference controller
C(s) = (s^2+s+1)/((s+1)(2s+1)(s^2+2s+5)) per axis, k = 0.3 k* (k* = 27.28810387 / lambda_max(L_M)),
random initial positions, static target; 60 s simulated, output at 100 Hz.

* nisynth  — ``nisynth.sim.simulate`` (exact: per-mode matrix exponentials for M <= 200, the
  Chebyshev expansion of the one-step transition map in L_M beyond), metrics included;
* RK45     — ``scipy.integrate.solve_ivp`` on the sparse closed loop at rtol 1e-6, atol 1e-9
  (what users run);
* control  — python-control ``forced_response`` (dense state space).

Columns: wall time (best of ``--repeat`` untraced runs, each on a freshly built scenario and
network, so no cache carries over), ratio to nisynth, max position difference to nisynth, peak
traced memory of a further, traced run (tracemalloc: numpy and Python allocations; nisynth and
RK45 only). Slow baselines are skipped where they would take minutes (the table says so).

After each team size, the output-writing floor: the bytes nisynth writes once (positions and
inputs) divided by the bandwidth of a first-touch write of an array of the same size, measured
in this process right after the runs — with NumPy's allocation, as nisynth allocates (huge
pages requested: fast when the kernel has free huge pages, slow when it must compact memory on
the fault path), and with ordinary 4 KiB pages for comparison — and the best ratio to RK45 that
floor allows.

Then 100 unicycles with collision avoidance, as a real-time factor, with the result's
``min_distance`` (sampled, see :mod:`nisynth.sim.metrics`), the exact minimum over every output
sample, and the number of barrier-QP failures. For the barrier-function run, a second,
instrumented run shows the share of the QP solvers and the barrier constraints per step.
Run: ``python benchmarks/simulate.py [--quick | --unicycles]``.
"""

from __future__ import annotations

import os

# one BLAS thread for every method: the comparison is per core and not distorted by
# oversubscription on a shared machine
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import math  # noqa: E402
import mmap  # noqa: E402
import resource  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402

import numpy as np  # noqa: E402

C_REF = ([1.0, 1.0, 1.0], [2.0, 7.0, 17.0, 17.0, 5.0])
GM = 27.28810387
RK_RTOL, RK_ATOL = 1e-6, 1e-9


def network(M: int):
    """Ring of M agents plus M // 10 random chords (seed 0), agents 0 and M // 2 pinned."""
    from nisynth.network import Network

    rng = np.random.default_rng(0)
    edges = {tuple(sorted((i, (i + 1) % M))) for i in range(M)}
    target = len(edges) + M // 10
    while len(edges) < target:
        edges.add(tuple(sorted(int(x) for x in rng.choice(M, 2, replace=False))))
    return Network.from_edges(M, sorted(edges), {0: 1.0, M // 2: 1.0})


def scenario(M: int, **kw):
    from nisynth.sim import Scenario

    net = network(M)
    lam = net.lambda_max().value
    rng = np.random.default_rng(0)
    return Scenario(
        C_REF,
        net,
        k=0.3 * GM / lam,
        initial_positions=rng.uniform(-1, 1, (M, 2)),
        t_final=60.0,
        dt=0.01,
        store_controller_states=False,
        **kw,
    )


def timed(fn, scenarios, memory: bool = True):
    """Best wall time of untraced runs (one per scenario), then (optionally) the peak traced
    memory of one more run (MB)."""
    best, out = np.inf, None
    for s in scenarios[:-1] if memory else scenarios:
        out = None
        t = time.perf_counter()
        out = fn(s)
        best = min(best, time.perf_counter() - t)
    if not memory:
        return out, best, float("nan")
    del out
    tracemalloc.start()
    tracemalloc.reset_peak()
    out = fn(scenarios[-1])
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return out, best, peak / 2**20


def run_nisynth(scn):
    from nisynth.sim import simulate

    return simulate(scn).positions


def _loop(scn):
    from nisynth.sim import closed_loop_matrix

    cl = closed_loop_matrix(scn)
    M = scn.M
    x0 = np.zeros(cl.N)
    p0 = np.asarray(scn.initial_positions) - np.asarray(scn.offsets)
    for j in range(M):
        x0[cl.offsets[j] : cl.offsets[j] + 2] = p0[j]
    return cl, x0


def run_rk45(scn):
    from scipy.integrate import solve_ivp

    cl, x0 = _loop(scn)
    A = cl.A
    tg = np.arange(6001) * 0.01
    sol = solve_ivp(lambda t, x: A @ x, (0, 60.0), x0, method="RK45", t_eval=tg, rtol=RK_RTOL, atol=RK_ATOL)
    e = (cl.Ce @ sol.y).T.reshape(len(tg), scn.M, 2)
    return e + np.asarray(scn.offsets)


def run_control(scn):
    import control

    cl, x0 = _loop(scn)
    sys = control.ss(cl.A.toarray(), np.zeros((cl.N, 1)), cl.Ce.toarray(), np.zeros((2 * scn.M, 1)))
    tg = np.arange(6001) * 0.01
    r = control.forced_response(sys, T=tg, U=0.0, X0=x0)
    return r.outputs.T.reshape(len(tg), scn.M, 2) + np.asarray(scn.offsets)


def first_touch(nbytes: int, small_pages: bool) -> float:
    """Seconds to write a fresh array of ``nbytes`` once: NumPy's allocation, or an anonymous
    mapping with ordinary pages (``MADV_NOHUGEPAGE``)."""
    n = nbytes // 8
    t = time.perf_counter()
    if small_pages:
        buf = mmap.mmap(-1, n * 8)
        if hasattr(mmap, "MADV_NOHUGEPAGE"):
            buf.madvise(mmap.MADV_NOHUGEPAGE)
        a = np.frombuffer(buf, dtype=np.float64)
    else:
        a = np.empty(n)
    a.fill(1.0)
    dt = time.perf_counter() - t
    del a
    return dt


def floor_line(M: int, t_n: float, t_rk: float | None) -> str:
    nbytes = 2 * 6001 * M * 2 * 8  # positions and inputs, written once
    t_np = min(first_touch(nbytes, False) for _ in range(3))
    t_4k = min(first_touch(nbytes, True) for _ in range(3))
    s = (
        f"{M:>6} {'floor':>8} {t_np:>10.3f}   {nbytes / 2**20:.0f} MB written once / "
        f"{nbytes / t_np / 1e9:.2f} GB/s (first-touch, NumPy's allocation; 4 KiB pages: "
        f"{t_4k:.3f} s, {nbytes / t_4k / 1e9:.2f} GB/s); nisynth = {t_n / t_np:.1f}x floor"
    )
    if t_rk is not None:
        s += f"; RK45 = {t_rk / t_n:.1f}x nisynth, {t_rk / t_np:.1f}x floor (best possible ratio)"
    return s


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="M = 10, 100, 1000 only")
    ap.add_argument("--repeat", type=int, default=2, help="untraced runs per method (best is shown)")
    ap.add_argument("--unicycles", action="store_true", help="only the 100-unicycle runs")
    args = ap.parse_args()
    if args.unicycles:
        unicycles()
        return
    sizes = (10, 100, 1000) if args.quick else (10, 100, 1000, 10000)
    for fn in (run_nisynth, run_rk45, run_control):  # warm-up: imports and first-call costs
        fn(scenario(4))
    print(
        f"{'M':>6} {'method':>8} {'time (s)':>10} {'x nisynth':>10} {'max |dy| (m)':>13} {'peak MB':>9}",
        flush=True,
    )
    for M in sizes:
        scns = [scenario(M) for _ in range(args.repeat + 1)]  # fresh networks: no shared cache
        ref, t_n, m_n = timed(run_nisynth, scns)
        print(f"{M:>6} {'nisynth':>8} {t_n:>10.3f} {1.0:>10.1f} {0.0:>13.2e} {m_n:>9.1f}", flush=True)
        t_rk = None
        for name, fn, limit in (("RK45", run_rk45, 1000), ("control", run_control, 100)):
            if M > limit:
                why = (
                    f"skipped (dense {10 * M}-state matrices: minutes)"
                    if name == "control"
                    else f"skipped (sol.y alone would hold {10 * M} states x 6001 samples = "
                    f"{10 * M * 6001 * 8 / 2**30:.1f} GiB)"
                )
                print(f"{M:>6} {name:>8} {why}", flush=True)
                continue
            reps = scns if name == "RK45" else scns[:1]
            out, t_b, m_b = timed(fn, reps, memory=name == "RK45")
            diff = float(np.max(np.abs(out - ref)))
            if name == "RK45":
                t_rk = t_b
            print(f"{M:>6} {name:>8} {t_b:>10.3f} {t_b / t_n:>10.1f} {diff:>13.2e} {m_b:>9.1f}", flush=True)
        print(floor_line(M, t_n, t_rk), flush=True)
        del ref
    unicycles()
    print(f"process max RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")


def unicycles() -> None:
    """100 unicycles on a ring, random start, polygon formation (the same scenarios as ever)."""
    from nisynth.network import Network
    from nisynth.sim import Scenario, formation_offsets, simulate
    from nisynth.sim.scenario import random_layout

    M = 100
    net = Network.ring(M, {0: 1.0})
    off = formation_offsets("polygon", M, 2.0)
    rng = np.random.default_rng(1)
    p0 = random_layout(M, np.array([-3.0, 3.0, -3.0, 3.0]), 0.25, rng)
    iu = np.triu_indices(M, 1)
    for coll in ("repulsion", "cbf"):
        scn = Scenario(
            C_REF,
            net,
            k=0.3 * GM / net.lambda_max().value,
            offsets=off,
            model="unicycle",
            collision=coll,
            initial_positions=p0,
            initial_headings=rng.uniform(-np.pi, np.pi, M),  # drawn per run, as before
            t_final=60.0,
            dt=0.01,
        )
        t = time.perf_counter()
        res = simulate(scn)
        wall = time.perf_counter() - t
        if coll == "cbf":
            cbf_floor(scn, wall)
        P = res.positions
        exact = min(
            float(np.sqrt(((P[k : k + 100, iu[0]] - P[k : k + 100, iu[1]]) ** 2).sum(-1)).min())
            for k in range(0, len(P), 100)
        )
        print(
            f"100 unicycles, collision={coll}: {wall:.2f} s for 60 s simulated -> "
            f"{60 / wall:.1f}x real time, "
            f"min distance {res.metrics.min_distance:.3f} m (every sample: {exact:.4f} m), "
            f"QP failures {len(res.qp_failures)}",
            flush=True,
        )


def cbf_floor(scn, wall: float) -> None:
    """Where the time of the barrier-function run goes: a second, instrumented run that times
    every call of the filter and of the QP solvers inside it (Clarabel, the exact small-cluster
    solvers) and counts the barrier constraints per control step. The solver time alone bounds
    the real-time factor of an exact per-step QP at this team size."""
    import nisynth.sim.collision as col
    import nisynth.sim.sampled as smp
    from nisynth.sim import simulate

    spent = {"filter": 0.0, "qp": 0.0}
    sizes: list[int] = []

    def timed(fn, key, count=False):
        def wrapper(*a, **k):
            t0 = time.perf_counter()
            out = fn(*a, **k)
            spent[key] += time.perf_counter() - t0
            if count and out[1] is not None:
                sizes.append(int(out[1]["constraints"]))
            return out

        return wrapper

    saved = (smp.cbf_filter, col._clarabel_ldp, col._pdas, col._ldp_multipliers, col._clarabel)
    smp.cbf_filter = timed(saved[0], "filter", count=True)
    col._clarabel_ldp, col._pdas, col._ldp_multipliers, col._clarabel = (timed(f, "qp") for f in saved[1:])
    try:
        t = time.perf_counter()
        simulate(scn)
        traced = time.perf_counter() - t
    finally:
        smp.cbf_filter, col._clarabel_ldp, col._pdas, col._ldp_multipliers, col._clarabel = saved
    steps = round(scn.t_final / scn.dt)
    qp_ms = 1e3 * spent["qp"] / steps
    print(
        f"    cbf breakdown (instrumented run, {traced:.2f} s): filter {spent['filter'] / traced:.0%} "
        f"of the run, QP solvers {spent['qp'] / traced:.0%} ({qp_ms:.2f} ms per step); "
        f"barrier constraints (pairs closer than 3 d_s) per step with any active: "
        f"mean {np.mean(sizes) if sizes else 0:.0f}, "
        f"max {max(sizes, default=0)} "
        f"({len(sizes)} of {steps} steps); the QP solvers alone allow at most "
        f"{scn.t_final / spent['qp'] if spent['qp'] else math.inf:.0f}x real time",
        flush=True,
    )


if __name__ == "__main__":
    main()
