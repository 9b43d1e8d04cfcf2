"""Coercion of user models to one continuous-time state-space form.

Everything nisynth analyses passes through :func:`as_system`, which accepts

* python-control ``StateSpace`` and ``TransferFunction`` objects (continuous time only),
* a ``(num, den)`` pair of coefficient lists, highest power first (SISO),
* an ``(A, B, C, D)`` tuple of array-likes,
* a sympy rational function of ``s`` (SISO) or a sympy ``Matrix`` of them (MIMO),
* a real scalar (static gain),
* an :class:`LTISystem` (returned unchanged).

and returns an immutable :class:`LTISystem` ``G(s) = C (sI - A)^{-1} B + D``. For SISO
transfer-function input the rational coefficients are kept beside the realization so
that the exact certifier can work on the polynomials the user wrote; floating-point
coefficients are converted to rationals *exactly* (``fractions.Fraction(float)``), and
``LTISystem.rational_source`` records which of the two happened.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from fractions import Fraction
from numbers import Integral, Rational, Real
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.signal as ssig

from . import tolerances
from .errors import (
    DiscreteTimeError,
    ImproperError,
    ModelError,
    NonFiniteError,
    NotSquareError,
    ShapeError,
)

__all__ = [
    "LTISystem",
    "MinimalRealization",
    "as_system",
    "tf",
    "ss",
    "freqresp",
    "minreal",
    "ExactSISO",
    "exact_siso",
    "exact_matrices",
    "readonly",
    "reachable_basis",
]


def readonly(a: Any, dtype: Any = float) -> np.ndarray:
    """A read-only copy of ``a`` (results of nisynth never alias user data and cannot be
    modified in place).

    Parameters
    ----------
    a : array_like
        The data to copy.
    dtype : data-type or None, default float
        Type of the copy; ``None`` keeps the input's type.
    """
    arr = np.array(a, dtype=dtype, copy=True)
    arr.setflags(write=False)
    return arr


_readonly = readonly


@dataclass(frozen=True, eq=False)
class LTISystem:
    """Continuous-time LTI system ``G(s) = C (sI - A)^{-1} B + D`` (read-only arrays).

    Attributes
    ----------
    A, B, C, D : numpy.ndarray
        Real matrices of shapes (n, n), (n, m), (p, n), (p, m).
    rational : tuple of tuple of Fraction, or None
        For SISO transfer-function input, ``(num, den)`` exactly as given (highest power
        first, ``den`` monic-normalised is *not* applied).
    rational_source : {"exact", "float", None}
        ``"exact"`` when the coefficients were integers or rationals, ``"float"`` when
        binary64 floats were converted exactly to rationals.
    name : str
        Optional label used in reports.
    rational_abcd : tuple or None
        For state-space input with exact entries that binary64 cannot hold (e.g.
        ``Fraction(1, 3)``), the exact ``(A, B, C, D)`` as tuples of rows of
        ``fractions.Fraction``; ``None`` when the float matrices are exact.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    rational: tuple[tuple[Fraction, ...], tuple[Fraction, ...]] | None = None
    rational_source: str | None = None
    name: str = ""
    rational_abcd: tuple | None = None
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    # ------------------------------------------------------------------ shape
    @property
    def n(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    @property
    def m(self) -> int:
        """Number of inputs."""
        return self.B.shape[1]

    @property
    def p(self) -> int:
        """Number of outputs."""
        return self.C.shape[0]

    @property
    def is_siso(self) -> bool:
        return self.m == 1 and self.p == 1

    @property
    def is_square(self) -> bool:
        return self.m == self.p

    # ------------------------------------------------------------ evaluation
    def __call__(self, s: complex | np.ndarray) -> np.ndarray:
        """Evaluate ``G(s)`` at one complex point (returns a p x m array) or an array of points
        (returns K x p x m)."""
        s_arr = np.asarray(s, dtype=complex)
        pts = np.atleast_1d(s_arr).ravel()
        out = _evaluate(self.A, self.B, self.C, self.D, pts)
        return out[0] if s_arr.ndim == 0 else out.reshape(s_arr.shape + out.shape[1:])

    def poles(self) -> np.ndarray:
        """Eigenvalues of A (poles of this realization, hidden modes included)."""
        if "poles" not in self._cache:
            self._cache["poles"] = np.linalg.eigvals(self.A) if self.n else np.zeros(0, complex)
        return self._cache["poles"]

    def dcgain(self) -> np.ndarray:
        """``G(0)``; raises :class:`ModelError` when A is singular (pole at the origin)."""
        return self(0.0).real

    def norms(self) -> dict[str, float]:
        """Spectral norms of A, B, C, D (used to scale tolerances)."""
        return {
            k: float(np.linalg.norm(getattr(self, k), 2)) if getattr(self, k).size else 0.0 for k in "ABCD"
        }

    # ------------------------------------------------------------- conversion
    def to_control(self):
        """Return a python-control ``StateSpace``."""
        import control

        return control.ss(self.A, self.B, self.C, self.D)

    def with_name(self, name: str) -> LTISystem:
        """The same system with another label.

        Parameters
        ----------
        name : str
            The new label used in reports.
        """
        return LTISystem(
            self.A, self.B, self.C, self.D, self.rational, self.rational_source, name, self.rational_abcd
        )

    def __repr__(self) -> str:  # pragma: no cover - cosmetic
        label = f" {self.name!r}" if self.name else ""
        return f"<LTISystem{label}: n={self.n}, inputs={self.m}, outputs={self.p}>"


def _evaluate(A, B, C, D, pts: np.ndarray) -> np.ndarray:
    """``G(s_k)`` for every point, by batched linear solves (no eigen-decomposition)."""
    n = A.shape[0]
    K = pts.size
    out = np.broadcast_to(D.astype(complex), (K,) + D.shape).copy()
    if n == 0:
        return out
    eye = np.eye(n)
    M = pts[:, None, None] * eye[None] - A[None].astype(complex)
    try:
        X = np.linalg.solve(M, np.broadcast_to(B.astype(complex), (K,) + B.shape))
    except np.linalg.LinAlgError as exc:
        bad = [complex(z) for z in pts if abs(np.linalg.det(z * eye - A)) == 0.0][:3]
        raise ModelError(f"G(s) evaluated at a pole: s = {bad}") from exc
    out += C[None] @ X
    return out


def freqresp(system: Any, omega: Any) -> np.ndarray:
    """Frequency response ``G(j omega_k)``.

    Parameters
    ----------
    system : model accepted by :func:`as_system`
    omega : array_like of float
        Frequencies in rad/s.

    Returns
    -------
    numpy.ndarray
        Complex array of shape ``(K, p, m)``.
    """
    sys = as_system(system)
    w = np.asarray(omega, dtype=float).ravel()
    if not np.all(np.isfinite(w)):
        raise NonFiniteError(f"frequencies must be finite, got {w[~np.isfinite(w)][:3]}")
    return _evaluate(sys.A, sys.B, sys.C, sys.D, 1j * w)


# ---------------------------------------------------------------------- coercion
def _check_finite(name: str, a: np.ndarray) -> None:
    if not np.all(np.isfinite(a)):
        idx = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
        raise NonFiniteError(f"{name} has a non-finite entry {a[idx]!r} at index {idx}")


def _to_fraction(c: Any, where: str) -> tuple[Fraction, bool]:
    """Exact rational value of a coefficient and whether it was exact to begin with."""
    try:
        import sympy as sp
    except ImportError:  # pragma: no cover - sympy is a core dependency
        sp = None
    if isinstance(c, bool):
        raise ModelError(f"{where}: boolean coefficient {c!r}")
    if isinstance(c, Fraction):
        return c, True
    if isinstance(c, Integral):
        return Fraction(int(c)), True
    if sp is not None and isinstance(c, sp.Basic):
        if c.is_Rational:
            return Fraction(int(c.p), int(c.q)), True
        if c.is_Float:
            return Fraction(float(c)), float(c).is_integer()
        if c.is_number and c.is_real:
            raise ModelError(f"{where}: coefficient {c} is not rational; give a rational or float")
        raise ModelError(f"{where}: coefficient {c} is not a real number")
    if isinstance(c, Rational):
        return Fraction(c.numerator, c.denominator), True
    if isinstance(c, (np.integer,)):
        return Fraction(int(c)), True
    if isinstance(c, (Real, np.floating)):
        f = float(c)
        if not math.isfinite(f):
            raise NonFiniteError(f"{where}: non-finite coefficient {c!r}")
        return Fraction(f), f.is_integer()
    if isinstance(c, (complex, np.complexfloating)):
        raise ModelError(f"{where}: complex coefficient {c!r}; nisynth handles real systems")
    raise ModelError(f"{where}: coefficient {c!r} of type {type(c).__name__} is not a number")


def _coeff_list(coeffs: Any, where: str) -> list[Any]:
    if isinstance(coeffs, (Real, Fraction)) and not isinstance(coeffs, bool):
        return [coeffs]
    try:
        import sympy as sp

        if isinstance(coeffs, sp.Basic) and coeffs.is_number:
            return [coeffs]
    except ImportError:  # pragma: no cover
        pass
    arr = np.asarray(coeffs, dtype=object)
    if arr.ndim != 1:
        raise ShapeError(f"{where} must be a 1-D list of coefficients, got shape {arr.shape}")
    if arr.size == 0:
        raise ShapeError(f"{where} is empty")
    return list(arr)


def _strip(c: list[Fraction]) -> list[Fraction]:
    i = 0
    while i < len(c) - 1 and c[i] == 0:
        i += 1
    return c[i:]


def _siso_from_rational(num: list[Fraction], den: list[Fraction], source: str, name: str = "") -> LTISystem:
    num, den = _strip(num), _strip(den)
    if all(c == 0 for c in den):
        raise ModelError("denominator polynomial is identically zero")
    if len(num) > len(den) and any(c != 0 for c in num[: len(num) - len(den)]):
        raise ImproperError(
            f"transfer function is improper: numerator degree {len(num) - 1} exceeds "
            f"denominator degree {len(den) - 1}"
        )
    numf = np.array([_float_exact(c, f"numerator coefficient {i}") for i, c in enumerate(num)])
    denf = np.array([_float_exact(c, f"denominator coefficient {i}") for i, c in enumerate(den)])
    if len(den) == 1:
        A = np.zeros((0, 0))
        B = np.zeros((0, 1))
        C = np.zeros((1, 0))
        D = np.array([[_float_exact(num[-1] / den[0], "static gain num/den")]])
    else:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            # scipy warns about tiny leading numerator coefficients; the exact rational
            # coefficients are kept beside the realization, so nothing is lost here
            warnings.simplefilter("ignore", ssig.BadCoefficients)
            warnings.simplefilter("ignore", RuntimeWarning)
            A, B, C, D = ssig.tf2ss(numf, denf)
        if not all(np.all(np.isfinite(M)) for M in (A, B, C, D)):
            A, B, C, D = _companion_exact(num, den)
    return LTISystem(
        _readonly(A),
        _readonly(B),
        _readonly(C),
        _readonly(np.atleast_2d(D)),
        (tuple(num), tuple(den)),
        source,
        name,
    )


def _float_exact(c: Fraction, what: str) -> float:
    """``float(c)`` or :class:`NonFiniteError` naming the value when it leaves the float64 range."""
    try:
        v = float(c)
    except OverflowError:
        v = math.inf
    if not math.isfinite(v):
        raise NonFiniteError(
            f"{what} = {_magnitude(c)} overflows float64; the float realization cannot "
            "hold it (rescale the model)"
        )
    return v


def _magnitude(c: Fraction) -> str:
    """Short text of a rational's sign and order of magnitude (never overflows)."""
    if c == 0:
        return "0"
    e = math.log10(abs(c.numerator)) - math.log10(c.denominator)
    return f"{'-' if c < 0 else ''}~1e{math.floor(e)}"


def _log2_abs(c: Fraction) -> int:
    """Approximate ``log2 |c|`` of a nonzero rational (bit lengths, any magnitude)."""
    return abs(c.numerator).bit_length() - c.denominator.bit_length()


def _companion_exact(num: list[Fraction], den: list[Fraction]) -> tuple[np.ndarray, ...]:
    """Controllable canonical form computed in rationals, scaled by exact powers of two and
    rounded once, for coefficients whose float normalisation overflows.

    With ``a_k = den_k / den_0`` the states are scaled by ``t_j = 2^(-j e)`` (``2^e`` near the
    root scale ``max |a_k|^(1/k)``) and the input/output gains balanced by ``2^b``, so that
    ``A``, ``B`` and ``C`` stay inside the float64 range whenever the poles and the gain do.
    """
    n = len(den) - 1
    a0 = den[0]
    nm = [Fraction(0)] * (n + 1 - len(num)) + list(num)
    a = [c / a0 for c in den]
    b = [c / a0 for c in nm]
    d = b[0]
    c_ = [b[k + 1] - d * a[k + 1] for k in range(n)]
    logs = [_log2_abs(a[k]) / k for k in range(1, n + 1) if a[k] != 0]
    e = round(max(logs)) if logs else 0
    t = [Fraction(2) ** (-j * e) for j in range(n)]
    A_row = [-a[j + 1] * t[j] for j in range(n)]
    C_row = [c_[j] * t[j] for j in range(n)]
    cl = [_log2_abs(v) for v in C_row if v != 0]
    beta = Fraction(2) ** (min(1000, max(-1000, round(max(cl) / 2))) if cl else 0)
    A = np.zeros((n, n))
    A[0, :] = [_float_exact(v, f"scaled denominator coefficient {j + 1}") for j, v in enumerate(A_row)]
    if n > 1:
        A[1:, :-1] = np.eye(n - 1) * _float_exact(Fraction(2) ** e, "root scale")
    B = np.zeros((n, 1))
    B[0, 0] = _float_exact(beta, "input scaling")
    C = np.array([[_float_exact(v / beta, f"C entry {j}") for j, v in enumerate(C_row)]])
    D = np.array([[_float_exact(d, "feedthrough num[0]/den[0]")]])
    return A, B, C, D


def _from_num_den(num: Any, den: Any, name: str = "") -> LTISystem:
    exact = True
    fnum, fden = [], []
    for label, src, dst in (("numerator", num, fnum), ("denominator", den, fden)):
        for i, c in enumerate(_coeff_list(src, label)):
            f, ok = _to_fraction(c, f"{label} coefficient {i}")
            dst.append(f)
            exact &= ok
    return _siso_from_rational(fnum, fden, "exact" if exact else "float", name)


def _from_sympy(expr: Any, name: str = "") -> LTISystem:
    import sympy as sp

    if isinstance(expr, sp.MatrixBase):
        rows = [[_from_sympy(expr[i, j]) for j in range(expr.shape[1])] for i in range(expr.shape[0])]
        return _stack_blocks(rows, name)
    free = expr.free_symbols
    if len(free) > 1:
        raise ModelError(
            f"sympy expression has several free symbols {sorted(map(str, free))}; use one Laplace variable s"
        )
    if not free:
        return _from_num_den([expr], [1], name)
    (s,) = free
    if str(s) != "s":
        raise ModelError(
            f"sympy expression {expr} is a function of {s}; a transfer function must be "
            "written in the Laplace variable s (substitute it first)"
        )
    num, den = sp.fraction(sp.cancel(sp.together(expr)))
    try:
        pn, pd = sp.Poly(num, s), sp.Poly(den, s)
    except sp.PolynomialError as exc:
        raise ModelError(f"sympy expression {expr} is not a rational function of {s}") from exc
    return _from_num_den(pn.all_coeffs(), pd.all_coeffs(), name)


def _stack_blocks(rows: list[list[LTISystem]], name: str = "") -> LTISystem:
    """Realize a matrix of SISO systems (non-minimal; reduced by :func:`minreal`)."""
    p, m = len(rows), len(rows[0])
    As, Bs, Cs = [], [], []
    D = np.zeros((p, m))
    for i in range(p):
        if len(rows[i]) != m:
            raise ShapeError(f"row {i} of the transfer matrix has {len(rows[i])} entries, expected {m}")
        for j in range(m):
            g = rows[i][j]
            nk = g.n
            As.append(g.A)
            b = np.zeros((nk, m))
            b[:, j] = g.B[:, 0]
            c = np.zeros((p, nk))
            c[i, :] = g.C[0, :]
            Bs.append(b)
            Cs.append(c)
            D[i, j] = g.D[0, 0]
    A = sla.block_diag(*As) if As else np.zeros((0, 0))
    B = np.vstack(Bs) if Bs else np.zeros((0, m))
    C = np.hstack(Cs) if Cs else np.zeros((p, 0))
    full = LTISystem(_readonly(A), _readonly(B), _readonly(C), _readonly(D), name=name)
    return minreal(full).system.with_name(name)


def _from_control(obj: Any, name: str = "") -> LTISystem:
    import control

    dt = getattr(obj, "dt", 0)
    if dt not in (0, None) and dt is not False:
        raise DiscreteTimeError(
            f"model is discrete-time (dt = {dt}); continuous-time NI tests need dt = 0 "
            "(map it with the Cayley transform z = (1 + s)/(1 - s) first)"
        )
    label = name or (getattr(obj, "name", "") or "")
    if label.startswith("sys["):
        label = name
    if isinstance(obj, control.TransferFunction):
        p, m = obj.noutputs, obj.ninputs
        if p == 1 and m == 1:
            return _from_num_den(list(obj.num[0][0]), list(obj.den[0][0]), label)
        rows = [[_from_num_den(list(obj.num[i][j]), list(obj.den[i][j])) for j in range(m)] for i in range(p)]
        return _stack_blocks(rows, label)
    if isinstance(obj, control.StateSpace):
        return _from_matrices(obj.A, obj.B, obj.C, obj.D, label)
    raise ModelError(f"unsupported python-control object {type(obj).__name__}")


def _from_matrices(A: Any, B: Any, C: Any, D: Any, name: str = "") -> LTISystem:
    mats = {}
    mats_in = {"A": A, "B": B, "C": C, "D": D}
    for label, val in zip("ABCD", (A, B, C, D)):
        try:
            arr = np.array(val, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ModelError(f"{label} is not a real numeric matrix: {exc}") from exc
        if np.iscomplexobj(np.asarray(val)):
            raise ModelError(f"{label} is complex; nisynth handles real systems")
        mats[label] = arr
    A, B, C, D = mats["A"], mats["B"], mats["C"], mats["D"]
    if A.ndim == 0 and A.size == 1:
        A = A.reshape(1, 1)
    if A.size == 0:
        A = A.reshape(0, 0)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ShapeError(f"A must be square, got shape {A.shape}")
    n = A.shape[0]
    B = B.reshape(n, -1) if B.ndim < 2 else B
    C = C.reshape(-1, n) if C.ndim < 2 else C
    if B.shape[0] != n:
        raise ShapeError(f"B has {B.shape[0]} rows but A is {n} x {n}")
    if C.shape[1] != n:
        raise ShapeError(f"C has {C.shape[1]} columns but A is {n} x {n}")
    m, p = B.shape[1], C.shape[0]
    if D.ndim < 2:
        D = D.reshape(p, m) if D.size == p * m else D
    if D.shape != (p, m):
        raise ShapeError(f"D has shape {D.shape}, expected ({p}, {m}) from B and C")
    for label, arr in zip("ABCD", (A, B, C, D)):
        _check_finite(label, arr)
    exact = _exact_entries((mats_in["A"], mats_in["B"], mats_in["C"], mats_in["D"]), (A, B, C, D))
    return LTISystem(_readonly(A), _readonly(B), _readonly(C), _readonly(D), name=name, rational_abcd=exact)


def _exact_entries(given: tuple, floats: tuple) -> tuple | None:
    """Exact rational ``(A, B, C, D)`` (tuples of rows) when some given entry is an exact number
    that its binary64 value does not represent (a Fraction, a sympy Rational, a huge int);
    ``None`` when the float matrices already hold the data exactly."""
    if all(isinstance(g, np.ndarray) and g.dtype.kind in "fiub" and g.dtype.itemsize <= 8 for g in given):
        return None
    objs = [np.asarray(g, dtype=object).reshape(f.shape) for g, f in zip(given, floats)]

    def plain(v: Any) -> bool:
        if isinstance(v, (bool, np.bool_)):
            return True
        if isinstance(v, (int, np.integer)):
            return abs(int(v)) <= 2**53
        return isinstance(v, (float, np.floating))

    if all(plain(v) for o in objs for v in o.flat):
        return None
    out, differs = [], False
    for label, obj, f in zip("ABCD", objs, floats):
        rows = []
        for i in range(f.shape[0]):
            row = []
            for j in range(f.shape[1]):
                v = obj[i, j]
                if isinstance(v, (float, np.floating)):
                    q = Fraction(float(v))
                else:
                    q, _ = _to_fraction(v, f"{label}[{i}, {j}]")
                    differs |= q != Fraction(float(f[i, j]))
                row.append(q)
            rows.append(tuple(row))
        out.append(tuple(rows))
    return tuple(out) if differs else None


def as_system(obj: Any, *, square: bool = False, name: str = "") -> LTISystem:
    """Coerce a user model to an :class:`LTISystem`.

    Parameters
    ----------
    obj : model
        See the module docstring for the accepted forms.
    square : bool
        Raise :class:`NotSquareError` unless the system has as many inputs as outputs.
    name : str
        Label for reports.

    Raises
    ------
    ModelError
        And its subclasses ``NonFiniteError``, ``ShapeError``, ``NotSquareError``,
        ``ImproperError``, ``DiscreteTimeError``, each naming the offending value.
    """
    sys = _coerce(obj, name)
    if square and not sys.is_square:
        raise NotSquareError(f"system must be square; it has {sys.m} inputs and {sys.p} outputs")
    return sys


def _coerce(obj: Any, name: str) -> LTISystem:
    if isinstance(obj, LTISystem):
        return obj.with_name(name) if name and name != obj.name else obj
    mod = type(obj).__module__ or ""
    if mod.startswith("control"):
        return _from_control(obj, name)
    if mod.startswith("sympy"):
        return _from_sympy(obj, name)
    if isinstance(obj, (Real, Fraction, np.floating, np.integer)) and not isinstance(obj, bool):
        return _from_num_den([obj], [1], name)
    if isinstance(obj, dict):
        keys = set(obj)
        if {"num", "den"} <= keys:
            return _from_num_den(obj["num"], obj["den"], name)
        if set("ABCD") <= keys:
            return _from_matrices(obj["A"], obj["B"], obj["C"], obj["D"], name)
        raise ModelError(f"model dict needs keys num/den or A/B/C/D, got {sorted(keys)}")
    if isinstance(obj, (tuple, list)):
        if len(obj) == 2:
            return _from_num_den(obj[0], obj[1], name)
        if len(obj) == 4:
            return _from_matrices(*obj, name=name)
        raise ModelError(f"a model tuple must be (num, den) or (A, B, C, D); got {len(obj)} items")
    if hasattr(obj, "A") and hasattr(obj, "B") and hasattr(obj, "C") and hasattr(obj, "D"):
        return _from_matrices(obj.A, obj.B, obj.C, obj.D, name)
    raise ModelError(f"cannot interpret an object of type {type(obj).__name__} as an LTI model")


def tf(num: Any, den: Any = None):
    """Build a python-control ``TransferFunction`` (SISO ``tf(num, den)`` or from a sympy
    expression ``tf(expr)``), validated like :func:`as_system`.

    Coefficients are stored by python-control as float64; pass rationals or sympy
    expressions straight to :func:`nisynth.certify` to keep them exact.

    Parameters
    ----------
    num : sequence of numbers, sympy expression or model
        Numerator coefficients, highest power first (ints, floats, Fractions); without
        ``den``, a sympy expression in ``s`` or any other model :func:`as_system` accepts.
    den : sequence of numbers, optional
        Denominator coefficients, highest power first.
    """
    import control

    sys = as_system(num if den is None else (num, den))
    if sys.rational is not None:
        n_, d_ = sys.rational
        return control.tf([float(c) for c in n_], [float(c) for c in d_])
    return control.ss2tf(sys.to_control()) if sys.is_siso else _mimo_tf(sys)


def _mimo_tf(sys: LTISystem):  # pragma: no cover - MIMO sympy input to tf() is rare
    import control

    return control.ss2tf(sys.to_control())


def ss(*args: Any):
    """Build a python-control ``StateSpace`` from ``(A, B, C, D)`` or any model
    accepted by :func:`as_system`.

    Parameters
    ----------
    *args : array_like or model
        Either the four matrices ``A, B, C, D`` or a single model.
    """
    sys = as_system(args if len(args) == 4 else args[0])
    return sys.to_control()


# ---------------------------------------------------------------- minimal form
@dataclass(frozen=True)
class MinimalRealization:
    """Result of :func:`minreal`.

    Attributes
    ----------
    system : LTISystem
        Controllable and observable realization (same transfer function).
    uncontrollable : numpy.ndarray
        Eigenvalues of the removed uncontrollable modes.
    unobservable : numpy.ndarray
        Eigenvalues of the removed unobservable (but controllable) modes.
    tol : float
        The threshold used: absolute when given to :func:`minreal`, else the relative
        tolerance ``"lti.minreal_rtol"`` of :mod:`nisynth.tolerances` applied per staircase step.
    """

    system: LTISystem
    uncontrollable: np.ndarray
    unobservable: np.ndarray
    tol: float

    @property
    def hidden(self) -> np.ndarray:
        return np.concatenate([self.uncontrollable, self.unobservable])

    @property
    def was_minimal(self) -> bool:
        return self.hidden.size == 0


def reachable_basis(A: np.ndarray, B: np.ndarray, rtol: float, atol: float | None = None) -> np.ndarray:
    """Orthonormal basis of the reachable subspace by a block-Krylov staircase with full
    re-orthogonalisation (equivalent to the orthogonal staircase form).

    A new direction is kept when its singular value exceeds ``atol`` if given, else
    ``rtol`` times the norm of the operator that produced it (``||B||`` on the first step,
    ``||A||`` afterwards), so that the threshold follows the scale of each step.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, shape (n, n).
    B : numpy.ndarray
        Input matrix, shape (n, m).
    rtol : float
        Relative threshold (per step, times ``||B||`` or ``||A||``).
    atol : float, optional
        Absolute threshold; overrides ``rtol`` when given.

    Returns
    -------
    numpy.ndarray
        Orthonormal columns spanning the reachable subspace, shape (n, r).
    """
    n = A.shape[0]
    U = np.zeros((n, 0))
    W = B
    scale = float(np.linalg.norm(B, 2)) if B.size else 0.0
    nA = float(np.linalg.norm(A, 2)) if A.size else 0.0
    while U.shape[1] < n and W.size:
        for _ in range(2):
            W = W - U @ (U.T @ W)
        u, s, _ = np.linalg.svd(W, full_matrices=False)
        thr = atol if atol is not None else max(rtol * scale, np.finfo(float).tiny)
        r = int(np.sum(s > thr))
        if r == 0:
            break
        Unew = u[:, :r]
        U = np.hstack([U, Unew])
        W = A @ Unew
        scale = nA
    return U


def _complement(U: np.ndarray) -> np.ndarray:
    n, r = U.shape
    if r == n:
        return np.zeros((n, 0))
    q, _ = np.linalg.qr(np.hstack([U, np.eye(n)]))
    return q[:, r:n]


def minreal(system: Any, tol: float | None = None) -> MinimalRealization:
    """Controllable and observable part of a realization.

    The realization is first balanced by a diagonal similarity (LAPACK ``gebal`` through
    ``scipy.linalg.matrix_balance``). The reachable subspace of (A, B) and then the observable
    subspace of the reduced (A, C) are computed with orthonormal block-Krylov bases (an
    orthogonal staircase). A new direction counts as unreachable/unobservable when its singular
    value falls below ``tol`` (absolute) if given, else below the relative tolerance
    ``"lti.minreal_rtol"`` (:mod:`nisynth.tolerances`, shipped 1e-9) times the
    norm of the operator that produced it (``||B||`` or ``||C||`` on the first step, ``||A||``
    on later ones): modes whose coupling is nine orders of magnitude below the data are hidden.
    The eigenvalues of every removed mode are returned, so that a caller can judge internal
    stability of the original realization.

    (python-control's ``minreal`` for state space needs the optional slycot package;
    this routine keeps nisynth free of it.)

    Parameters
    ----------
    system : model
        Anything :func:`as_system` accepts.
    tol : float, optional
        Absolute singular-value threshold; default: the relative ``"lti.minreal_rtol"`` of
        :mod:`nisynth.tolerances` per staircase step.

    Returns
    -------
    MinimalRealization
    """
    sys = as_system(system)
    if sys.n == 0:
        return MinimalRealization(
            sys,
            np.zeros(0, complex),
            np.zeros(0, complex),
            float(tolerances.get("lti.minreal_rtol") if tol is None else tol),
        )
    # diagonal similarity balancing first (scipy's LAPACK gebal, no permutation): companion
    # forms of badly scaled polynomials would otherwise lose genuine states to the threshold
    _, (scale, _) = sla.matrix_balance(sys.A, permute=False, separate=True)
    A = sys.A * (1.0 / scale)[:, None] * scale[None, :]
    B = sys.B / scale[:, None]
    C = sys.C * scale[None, :]
    rtol = tolerances.get("lti.minreal_rtol")
    U = reachable_basis(A, B, rtol, tol)
    Up = _complement(U)
    unc = np.linalg.eigvals(Up.T @ A @ Up) if Up.shape[1] else np.zeros(0, complex)
    Ac, Bc, Cc = U.T @ A @ U, U.T @ B, C @ U
    V = reachable_basis(Ac.T, Cc.T, rtol, tol)
    Vp = _complement(V)
    uno = np.linalg.eigvals(Vp.T @ Ac @ Vp) if Vp.shape[1] else np.zeros(0, complex)
    Am, Bm, Cm = V.T @ Ac @ V, V.T @ Bc, Cc @ V
    if Up.shape[1] == 0 and Vp.shape[1] == 0:
        red = sys  # already minimal: keep the user's realization untouched
    else:
        red = LTISystem(
            _readonly(Am), _readonly(Bm), _readonly(Cm), sys.D, sys.rational, sys.rational_source, sys.name
        )
    return MinimalRealization(red, unc, uno, float(rtol if tol is None else tol))


# ------------------------------------------------------------ exact SISO reduction
@dataclass(frozen=True)
class ExactSISO:
    """Exact transfer function and hidden part of a SISO realization (result of :func:`exact_siso`).

    Polynomials are tuples of ``fractions.Fraction``, highest power first.

    Attributes
    ----------
    num, den : tuple of Fraction
        Coprime numerator and denominator (``den`` has a positive leading coefficient).
    full_num, full_den : tuple of Fraction
        Before cancellation: for state-space data ``C adj(sI - A) B + D det(sI - A)`` and
        ``det(sI - A)``; for transfer-function data the coefficients as given.
    hidden : tuple of Fraction
        The monic common factor cancelled, ``full_den / den`` up to a constant: its roots (with
        multiplicity) are the eigenvalues of the hidden (uncontrollable or unobservable) modes.
    source : {"exact", "float", "state-space"}
        Exact rational coefficients, binary64 coefficients converted exactly, or state-space
        matrices (binary64 entries converted exactly).
    """

    num: tuple[Fraction, ...]
    den: tuple[Fraction, ...]
    full_num: tuple[Fraction, ...]
    full_den: tuple[Fraction, ...]
    hidden: tuple[Fraction, ...]
    source: str

    @property
    def order(self) -> int:
        """McMillan degree (order of a minimal realization)."""
        return len(self.den) - 1

    @property
    def n_hidden(self) -> int:
        """Number of hidden modes (with multiplicity)."""
        return len(self.hidden) - 1

    def hidden_modes(self) -> np.ndarray:
        """Eigenvalues of the hidden modes, numerically (display only; the exact polynomial is
        ``hidden``)."""
        if self.n_hidden == 0:
            return np.zeros(0, complex)
        from flint import fmpq_poly

        p = fmpq_poly([_fmpq(c) for c in reversed(self.hidden)])
        out = []
        for z, m in p.complex_roots():
            out += [complex(z)] * int(m)
        return np.array(out, complex)

    def system(self, name: str = "") -> LTISystem:
        """A minimal float64 realization of ``num / den`` carrying the exact coefficients.

        Parameters
        ----------
        name : str, default ""
            Label of the returned :class:`LTISystem`.
        """
        src = "exact" if self.source == "exact" else "float"
        return _siso_from_rational(list(self.num), list(self.den), src, name)


def _fmpq(c: Fraction):
    from flint import fmpq

    return fmpq(c.numerator, c.denominator)


def _frac_poly(p) -> tuple[Fraction, ...]:
    cs = p.coeffs()
    return tuple(Fraction(int(c.p), int(c.q)) for c in reversed(cs)) if cs else (Fraction(0),)


def exact_matrices(system: Any) -> tuple[tuple[tuple[Fraction, ...], ...], ...]:
    """The exact ``(A, B, C, D)`` of a model as tuples of rows of ``fractions.Fraction``:
    the exact entries given (``LTISystem.rational_abcd``) or the binary64 entries converted
    exactly.

    Parameters
    ----------
    system : model
        Anything :func:`as_system` accepts.
    """
    sys = as_system(system)
    if sys.rational_abcd is not None:
        return sys.rational_abcd
    return tuple(
        tuple(tuple(Fraction(float(v)) for v in row) for row in M) for M in (sys.A, sys.B, sys.C, sys.D)
    )


def exact_siso(system: Any) -> ExactSISO:
    """Exact transfer function of a SISO model, with its hidden part, in rational arithmetic.

    For transfer-function data the rational coefficients are used as given; for state-space
    data the exact entries given are used (binary64 entries converted exactly,
    ``Fraction(float)``; see :func:`exact_matrices`) and

    ``N(s) = C adj(sI - A) B + D det(sI - A) = det(sI - A + BC) - det(sI - A) + D det(sI - A)``,
    ``D(s) = det(sI - A)``

    are computed from characteristic polynomials over Q (python-flint). The common factor is
    removed by an exact polynomial gcd; its roots are exactly the hidden modes of the
    realization (``det(sI - A)`` is the product of the characteristic polynomials of the
    minimal part and of the hidden part), so no tolerance is involved.

    Parameters
    ----------
    system : model
        Anything :func:`as_system` accepts; must be SISO.

    Returns
    -------
    ExactSISO

    Raises
    ------
    ShapeError
        The model is not SISO.
    """
    from flint import fmpq_mat, fmpq_poly

    sys = as_system(system)
    if not sys.is_siso:
        raise ShapeError(f"exact_siso needs a SISO system; got {sys.m} inputs, {sys.p} outputs")
    if sys.rational is not None:
        num = fmpq_poly([_fmpq(c) for c in reversed(sys.rational[0])])
        den = fmpq_poly([_fmpq(c) for c in reversed(sys.rational[1])])
        source = sys.rational_source or "exact"
    else:
        n = sys.n

        Ae, Be, Ce, De = exact_matrices(sys)
        d = _fmpq(De[0][0])
        if n == 0:
            num, den = fmpq_poly([d]), fmpq_poly([1])
        else:
            A = fmpq_mat(n, n, [_fmpq(v) for row in Ae for v in row])
            B = fmpq_mat(n, 1, [_fmpq(v) for row in Be for v in row])
            C = fmpq_mat(1, n, [_fmpq(v) for row in Ce for v in row])
            den = A.charpoly()
            num = (A - B * C).charpoly() - den + den * d
        source = "state-space"
    full_num, full_den = num, den
    g = num.gcd(den) if not num.is_zero() else den / den.leading_coefficient()
    num, den = num // g, den // g
    if den.leading_coefficient() < 0:
        num, den = -num, -den
    return ExactSISO(
        _frac_poly(num), _frac_poly(den), _frac_poly(full_num), _frac_poly(full_den), _frac_poly(g), source
    )
