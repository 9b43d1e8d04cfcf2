"""Certification benchmark: each method on SISO order 4 and MIMO m = 3, n = 10, 30, 60.

Prints the median wall time per call (after one warm-up call) and the largest re-check residual
reported in the certificate's checks. Targets: exact SISO < 50 ms; spectral n = 60 < 50 ms;
LMI n = 60 < 5 s.

    python benchmarks/certify.py [--repeats 5] [--sizes 10 30 60]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg as sla

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import nisynth as ni  # noqa: E402


def modal_system(n: int, m: int = 3, seed: int = 0, *, flip: bool = False, repeat: bool = False):
    """n/2 lightly damped modes psi psi^T/(s^2 + 2 zeta w s + w^2) plus a random orthogonal
    state transform (so no structure is visible to the solver). ``flip``: every fifth residue
    of the wrong sign (not NI); ``repeat``: the first two modes share frequency and damping
    (repeated eigenvalues)."""
    rng = np.random.default_rng(seed)
    k = n // 2
    w = 10 ** rng.uniform(np.log10(0.5), np.log10(20), k)
    z = rng.uniform(0.005, 0.05, k)
    if repeat:
        w[1], z[1] = w[0], z[0]
    psi = rng.standard_normal((k, m))
    sign = np.ones(k)
    if flip:
        sign[::5] = -1.0
    A = sla.block_diag(*[np.array([[0.0, 1], [-wi * wi, -2 * zi * wi]]) for wi, zi in zip(w, z)])
    B = np.vstack([np.vstack([np.zeros((1, m)), s * p[None]]) for p, s in zip(psi, sign)])
    C = np.hstack([np.hstack([p[:, None], np.zeros((m, 1))]) for p in psi])
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return (Q.T @ A @ Q, Q.T @ B, C @ Q, np.zeros((m, m)))


def largest_residual(cert) -> float:
    """Largest re-check residual a certificate reports: the LMI equality/face residuals, the
    spectral method's re-evaluation difference; exact certificates have none (0)."""
    vals = []
    res = cert.solver.get("residuals") if isinstance(cert.solver, dict) else None
    if isinstance(res, dict):
        vals += [
            abs(float(res[k])) for k in ("equality", "face", "delta") if isinstance(res.get(k), (int, float))
        ]
    if isinstance(cert.witness, dict) and isinstance(cert.witness.get("recheck_residual"), (int, float)):
        vals.append(abs(float(cert.witness["recheck_residual"])))
    vals += [largest_residual(p) for p in cert.parts]
    return max(vals, default=0.0)


def bench_opts(system, method, prop, repeats, **opts):
    ni.certify(system, prop, method, **opts)  # warm-up (imports, compilation caches)
    times, cert = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        cert = ni.certify(system, prop, method, **opts)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), cert


def bench(system, method, prop, repeats):
    return bench_opts(system, method, prop, repeats)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--sizes", type=int, nargs="+", default=[10, 30, 60])
    ap.add_argument("--lmi-repeats", type=int, default=1)
    ap.add_argument(
        "--dense-lmi",
        type=int,
        default=30,
        help="also time the dense LMI (modal fast path off) up to this order",
    )
    args = ap.parse_args()
    ref = ni.tf([1, 1, 1], [2, 7, 17, 17, 5])
    rows = []
    for method in ("exact", "lmi", "spectral"):
        t, c = bench(ref, method, "sni", args.repeats if method != "lmi" else max(args.lmi_repeats, 3))
        rows.append(("SISO order 4 (reference C)", method, t, c.verdict, largest_residual(c)))
    for n in args.sizes:
        sysm = modal_system(n)
        for method in ("spectral", "lmi"):
            reps = args.repeats if method == "spectral" else args.lmi_repeats
            t, c = bench(sysm, method, "sni", reps)
            path = c.solver.get("path", "") if method == "lmi" else ""
            rows.append(
                (
                    f"MIMO m=3 n={n}",
                    method + (f" ({path})" if path else ""),
                    t,
                    c.verdict,
                    largest_residual(c),
                )
            )
        if args.dense_lmi and n <= args.dense_lmi:
            t, c = bench_opts(sysm, "lmi", "sni", args.lmi_repeats, modal=False)
            rows.append((f"MIMO m=3 n={n}", "lmi (dense)", t, c.verdict, largest_residual(c)))
    print(f"{'system':28s} {'method':16s} {'median time':>12s} {'verdict':>13s} {'max residual':>13s}")
    for name, method, t, verdict, res in rows:
        print(f"{name:28s} {method:16s} {t * 1e3:10.2f}ms {verdict:>13s} {res:13.2e}")


if __name__ == "__main__":
    main()
