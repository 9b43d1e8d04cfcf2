"""LMI witnesses at scale: nisynth's ``method="lmi"`` beside a plain cvxpy + Clarabel Y-lemma.

Systems: ``n/2`` lightly damped modes ``psi psi^T / (s^2 + 2 zeta w s + w^2)`` with two inputs
and outputs, seen through a random orthogonal state transform (a dense realization: no
structure is visible to a solver), and the same system with every fifth residue sign flipped (not NI).
For each order: nisynth's verdict and wall time (the witness re-verified on the given data),
the plain Y-lemma LMI (``Y > 0``, ``A Y + Y A^T <= 0``, ``B + A Y C^T = 0``, cvxpy + Clarabel,
defaults) with its status and time where it finishes in reasonable time, their ratio, and the
verdict of ``method="spectral"`` (the grid-free Hamiltonian test) as an independent check.

    python benchmarks/lmi_scaling.py             # n = 20, 40, 60, 200, 1000
    python benchmarks/lmi_scaling.py --quick     # n = 20, 60, 200
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import nisynth as ni  # noqa: E402
from benchmarks.certify import modal_system as _modal  # noqa: E402

#: the plain LMI is run up to this order (beyond, an interior-point solve takes many minutes)
BASELINE_MAX_N = 60
#: the spectral cross-check is run up to this order
SPECTRAL_MAX_N = 400


def modal_system(n: int, flip: bool = False):
    """Two-input modal system of ``benchmarks/certify.py`` (every fifth residue flipped: not NI)."""
    return _modal(n, m=2, flip=flip)


def plain_lmi(A, B, C) -> tuple[str, float]:
    """The Y-lemma as a user would write it in cvxpy (Clarabel, default settings)."""
    import cvxpy as cp

    n = A.shape[0]
    Y = cp.Variable((n, n), symmetric=True)
    cons = [Y >> 1e-8 * np.eye(n), A @ Y + Y @ A.T << 0, B + A @ Y @ C.T == 0]
    t = time.perf_counter()
    prob = cp.Problem(cp.Minimize(0), cons)
    try:
        prob.solve(solver="CLARABEL")
        status = str(prob.status)
    except cp.error.SolverError as exc:
        status = f"solver failed ({str(exc)[:30]})"
    return status, time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="n = 20, 60, 200 only")
    ap.add_argument("--sizes", type=int, nargs="*", default=None)
    args = ap.parse_args()
    sizes = args.sizes or ((20, 60, 200) if args.quick else (20, 40, 60, 200, 1000))
    ni.certify(modal_system(12), "ni", "lmi")  # warm-up: imports, first-call costs
    print(
        f"{'n':>5} {'system':>7} {'nisynth':>9} {'time (s)':>9} {'plain LMI':>22} {'time (s)':>9} "
        f"{'ratio':>7} {'spectral':>9}",
        flush=True,
    )
    for n in sizes:
        for flip in (False, True):
            A, B, C, D = modal_system(n, flip=flip)
            t = time.perf_counter()
            cert = ni.certify((A, B, C, D), "ni", "lmi")
            tn = time.perf_counter() - t
            if n <= BASELINE_MAX_N and not flip:
                status, tb = plain_lmi(A, B, C)
                ratio = f"{tb / tn:7.1f}"
                tb_s = f"{tb:9.2f}"
            else:
                status, tb_s, ratio = "not run", f"{'-':>9}", f"{'-':>7}"
            spec = ni.certify((A, B, C, D), "ni", "spectral").verdict if n <= SPECTRAL_MAX_N else "not run"
            print(
                f"{n:>5} {'not NI' if flip else 'NI':>7} {cert.verdict:>9} {tn:9.2f} {status:>22} {tb_s} "
                f"{ratio} {spec:>9}",
                flush=True,
            )


if __name__ == "__main__":
    main()
