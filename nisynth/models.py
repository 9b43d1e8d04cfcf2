"""Plant models a researcher has: modal models of flexible structures and MATLAB files.

``modal``
    A flexible structure with collocated (or general) force actuators and position sensors,

        ``G(s) = sum_i psi_i phi_i^T / (s^2 + 2 zeta_i omega_i s + omega_i^2)``,

    mode ``i`` with natural frequency ``omega_i >= 0`` (``omega_i = 0``: a free-body mode
    ``psi_i phi_i^T / s^2``), damping ratio ``zeta_i >= 0``, input shape ``phi_i`` (how the
    actuators excite the mode) and output shape ``psi_i`` (how the sensors see it). With
    collocated sensors (``psi_i = phi_i``, the default) every term is NI: for ``omega_i > 0``
    ``-Im`` of the scalar factor is ``2 zeta omega w / |.|^2 >= 0`` and the residue of an undamped
    mode is ``phi phi^T / (2 omega) >= 0``; a free-body term has ``lim s^2 G = phi phi^T >= 0``
    (Petersen and Lanzon 2010, IEEE Control Systems Magazine 30(5), on flexible structures as NI
    systems). A non-collocated sensor (``psi_i != phi_i``) generally breaks NI, which
    :func:`nisynth.certify` then shows with a witness.

``load_mat``
    ``A, B, C, D`` of a continuous-time state-space model from a MATLAB ``.mat`` file
    (:func:`scipy.io.loadmat`). A discrete-time model (a non-zero sample time under ``Ts`` or ``dt``)
    is refused: the NI tests here are continuous-time; map a discrete-time model with the
    Cayley transform ``z = (1 + s)/(1 - s)`` first.

``controller_from_dict``, ``parse_expr``
    A model from a problem file's ``[controller]`` table (``num`` + ``den``, ``expr`` or ``A``,
    ``B``, ``C``, ``D``) and the parser of an ``expr``; :mod:`nisynth.problem` (which re-exports
    both) and :mod:`nisynth.campaigns.sweep` read such tables.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ArgumentError, DiscreteTimeError, ModelError, ProblemError, ShapeError
from .lti import LTISystem, as_system

__all__ = ["modal", "modal_matrices", "pinned_beam", "load_mat", "parse_expr", "controller_from_dict"]


def _vector(x: Any, name: str) -> np.ndarray:
    try:
        v = np.atleast_1d(np.asarray(x, dtype=float)).ravel()
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"{name} must be numbers, got {x!r}") from exc
    if not np.all(np.isfinite(v)):
        raise ArgumentError(f"{name} must be finite, got {v.tolist()}")
    return v


def _shapes(x: Any, n_modes: int, name: str) -> np.ndarray:
    try:
        S = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"{name} must be a numeric array, got {x!r}") from exc
    if S.ndim == 1:
        S = S[:, None]
    if S.ndim != 2 or S.shape[0] != n_modes:
        raise ShapeError(f"{name} must have one row per mode ({n_modes} x channels), got shape {S.shape}")
    if not np.all(np.isfinite(S)):
        raise ArgumentError(f"{name} must be finite")
    return S


def modal_matrices(
    w: np.ndarray, z: np.ndarray, Phi: np.ndarray, Psi: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C)`` of ``sum_i psi_i phi_i^T / (s^2 + 2 z_i w_i s + w_i^2)``, unchecked (the kernel
    of :func:`modal`, also used inside optimization loops).

    Parameters
    ----------
    w, z : numpy.ndarray, shape (n_modes,)
        Natural frequencies and damping ratios.
    Phi : numpy.ndarray, shape (n_modes, m)
        Input shapes (rows ``phi_i``).
    Psi : numpy.ndarray, shape (n_modes, p), optional
        Output shapes; default ``Phi`` (collocated).

    Returns
    -------
    tuple of numpy.ndarray
        States ``(q_i, dq_i/dt)`` per mode.
    """
    Psi = Phi if Psi is None else Psi
    n_modes, m = Phi.shape
    A = np.zeros((2 * n_modes, 2 * n_modes))
    B = np.zeros((2 * n_modes, m))
    C = np.zeros((Psi.shape[1], 2 * n_modes))
    for i in range(n_modes):
        A[2 * i, 2 * i + 1] = 1.0
        A[2 * i + 1, 2 * i] = -(w[i] ** 2)
        A[2 * i + 1, 2 * i + 1] = -2.0 * z[i] * w[i]
        B[2 * i + 1] = Phi[i]
        C[:, 2 * i] = Psi[i]
    return A, B, C


def modal(
    freqs: Any,
    damping: Any,
    input_shapes: Any,
    output_shapes: Any = None,
    *,
    feedthrough: Any = None,
    name: str = "",
) -> LTISystem:
    """Modal model of a flexible structure (module docstring for the formula and why it is NI).

    Parameters
    ----------
    freqs : array_like, shape (n_modes,)
        Natural frequencies ``omega_i >= 0`` in rad/s (0: a free-body mode).
    damping : float or array_like, shape (n_modes,)
        Damping ratios ``zeta_i >= 0`` (ignored for free-body modes).
    input_shapes : array_like, shape (n_modes, m)
        Row ``i`` is ``phi_i``, the actuators' participation in mode ``i``.
    output_shapes : array_like, shape (n_modes, p), optional
        Row ``i`` is ``psi_i``; default: collocated, ``psi_i = phi_i``.
    feedthrough : array_like, shape (p, m), optional
        ``D`` (default 0); NI needs it symmetric.
    name : str

    Returns
    -------
    LTISystem
        States ``(q_i, dq_i/dt)`` per mode, outputs the sensed positions.
    """
    w = _vector(freqs, "freqs")
    if np.any(w < 0):
        raise ArgumentError(f"freqs must be >= 0 (rad/s), got {w.tolist()}")
    z = _vector(damping, "damping")
    if z.size == 1:
        z = np.full(w.size, z[0])
    if z.size != w.size:
        raise ShapeError(f"damping has {z.size} values for {w.size} modes")
    if np.any(z < 0):
        raise ArgumentError(f"damping ratios must be >= 0, got {z.tolist()}")
    Phi = _shapes(input_shapes, w.size, "input_shapes")
    Psi = Phi if output_shapes is None else _shapes(output_shapes, w.size, "output_shapes")
    A, B, C = modal_matrices(w, z, Phi, Psi)
    p, m = C.shape[0], B.shape[1]
    D = np.zeros((p, m)) if feedthrough is None else np.asarray(feedthrough, dtype=float)
    if D.shape != (p, m):
        raise ShapeError(f"feedthrough must be {p} x {m}, got shape {D.shape}")
    return as_system((A, B, C, D), name=name)


def load_mat(path: str | Path, names: Any = ("A", "B", "C", "D"), *, name: str = "") -> LTISystem:
    """Continuous-time ``(A, B, C, D)`` from a MATLAB ``.mat`` file.

    Parameters
    ----------
    path : str or Path
    names : sequence of 4 str or dict
        Variable names of ``A, B, C, D`` in the file (a dict maps ``"A"``... to the names). A
        missing ``D`` is taken as zero.
    name : str

    Raises
    ------
    ArgumentError
        The file cannot be read, or a variable is missing (the available ones are named).
    DiscreteTimeError
        The file holds a non-zero sample time ``Ts`` or ``dt``.
    """
    from scipy.io import loadmat

    p = Path(path)
    if isinstance(names, dict):
        keys = [names.get(k, k) for k in "ABCD"]
    else:
        keys = list(names)
        if len(keys) != 4:
            raise ArgumentError(f"names must give the 4 variable names of A, B, C, D, got {names!r}")
    if not p.is_file():
        raise ArgumentError(f"{p}: no such file")
    try:
        data = loadmat(p)
    except Exception as exc:  # noqa: BLE001 - scipy raises several types for a bad file
        raise ArgumentError(f"{p}: not a readable MATLAB file ({type(exc).__name__}: {exc})") from exc
    available = sorted(k for k in data if not k.startswith("__"))
    for ts_key in ("Ts", "dt", "ts"):
        if ts_key in data:
            ts = float(np.asarray(data[ts_key], dtype=float).ravel()[0])
            if ts != 0:
                raise DiscreteTimeError(
                    f"{p}: the model is discrete-time ({ts_key} = {ts}); the NI tests are "
                    "continuous-time: map it with the Cayley transform z = (1 + s)/(1 - s) "
                    "first"
                )
    mats = []
    for label, key in zip("ABCD", keys):
        if key not in data:
            if label == "D":
                mats.append(None)
                continue
            raise ArgumentError(f"{p}: no variable {key!r} for {label} (the file has {available})")
        try:
            mats.append(np.asarray(data[key], dtype=float))
        except (TypeError, ValueError) as exc:
            raise ModelError(f"{p}: variable {key!r} ({label}) is not numeric") from exc
    A, B, C, D = mats
    if D is None:
        D = np.zeros((np.atleast_2d(C).shape[0], np.atleast_2d(B).shape[1]))
    return as_system((A, B, C, D), name=name or p.stem)


# ------------------------------------------------- model tables of a problem file
# [controller] / [plant] tables and the controllers of [campaign] (nisynth.problem and
# nisynth.campaigns.sweep both read them, so the parser lives here, below both)
def check_keys(table: Any, allowed: tuple[str, ...], section: str, file: str | None) -> dict:
    """``table`` itself after checking that it is a table (a dict) whose keys are all in ``allowed``.

    Raises :class:`~nisynth.errors.ProblemError` naming ``section`` (and ``file``) otherwise.
    """
    if not isinstance(table, dict):
        raise ProblemError(f"must be a table, got {type(table).__name__}", file=file, section=section)
    bad = sorted(set(table) - set(allowed))
    if bad:
        raise ProblemError(
            f"unknown key(s) {bad}; allowed: {sorted(allowed)}", file=file, section=section, key=bad[0]
        )
    return table


def parse_expr(text: str):
    """Parse a rational function of ``s`` written like ``(s^2+s+1)/((s+1)(2s+1))``.

    ``^`` means power and implicit multiplication is allowed; decimals are kept exact
    (``0.1`` becomes ``1/10``) so that the exact certifier sees the number the user wrote.

    Parameters
    ----------
    text : str
        The expression; ``s`` is the only symbol allowed.

    Returns
    -------
    sympy.Expr
        The rational function of the symbol ``s``.

    Raises
    ------
    ModelError
        If the text does not parse or uses another symbol.
    """
    import sympy as sp
    from sympy.parsing.sympy_parser import (
        convert_xor,
        implicit_multiplication_application,
        rationalize,
        standard_transformations,
    )
    from sympy.parsing.sympy_parser import parse_expr as _parse

    s = sp.Symbol("s")
    tr = standard_transformations + (implicit_multiplication_application, convert_xor, rationalize)
    try:
        expr = _parse(str(text), local_dict={"s": s}, transformations=tr, evaluate=True)
    except Exception as exc:  # sympy raises many types here; report one clear error
        raise ModelError(f"cannot parse expression {text!r}: {exc}") from exc
    extra = {str(x) for x in expr.free_symbols} - {"s"}
    if extra:
        raise ModelError(f"expression {text!r} uses unknown symbol(s) {sorted(extra)}; only s is allowed")
    return expr


def controller_from_dict(table: dict, *, file: str | None = None, section: str = "controller") -> LTISystem:
    """Build the controller from a ``[controller]`` table (num/den, expr, or A/B/C/D).

    Parameters
    ----------
    table : dict
        The table: exactly one of ``num`` + ``den`` (coefficient lists, highest power first),
        ``expr`` (see :func:`nisynth.problem.parse_expr`) or ``A``, ``B``, ``C``, ``D``; optional
        ``name``.
    file : str, optional
        Name of the problem file, for the error messages.
    section : str
        Name of the table, for the error messages.

    Returns
    -------
    LTISystem
        The controller, square.

    Raises
    ------
    ProblemError
        For unknown keys, a missing or ambiguous form, a bad model, or a non-square system.
    """
    t = check_keys(table, ("num", "den", "expr", "A", "B", "C", "D", "name"), section, file)
    name = str(t.get("name", ""))
    forms = [
        f
        for f, ks in (("tf", ("num", "den")), ("expr", ("expr",)), ("ss", ("A", "B", "C", "D")))
        if any(k in t for k in ks)
    ]
    if len(forms) != 1:
        raise ProblemError(
            "give exactly one of num+den, expr, or A+B+C+D" + (f" (found {forms})" if forms else ""),
            file=file,
            section=section,
        )
    try:
        if forms[0] == "tf":
            for k in ("num", "den"):
                if k not in t:
                    raise ProblemError("num and den must both be given", file=file, section=section, key=k)
                _coefficients(t[k], k, section, file)
            sys = as_system((t["num"], t["den"]), name=name)
        elif forms[0] == "expr":
            sys = as_system(parse_expr(t["expr"]), name=name)
        else:
            missing = [k for k in "ABCD" if k not in t]
            if missing:
                raise ProblemError(
                    f"state-space form needs A, B, C, D; missing {missing}",
                    file=file,
                    section=section,
                    key=missing[0],
                )
            sys = as_system((t["A"], t["B"], t["C"], t["D"]), name=name)
    except ModelError as exc:
        key = {"tf": "num", "expr": "expr", "ss": "A"}[forms[0]]
        first = str(exc).split(" ", 1)[0]
        if forms[0] == "tf" and first == "denominator":
            key = "den"
        elif forms[0] == "ss" and first in ("A", "B", "C", "D"):
            key = first  # the matrix the message is about
        raise ProblemError(str(exc), file=file, section=section, key=key) from exc
    if not sys.is_square:
        raise ProblemError(
            f"the controller has {sys.m} input(s) (columns of B and D) and {sys.p} output(s) "
            "(rows of C and D); negative-imaginary theory needs a square system (as many "
            "inputs as outputs)",
            file=file,
            section=section,
            key="D",
        )
    return sys


def _coefficients(v: Any, key: str, section: str, file: str | None) -> None:
    """Check a ``num`` / ``den`` entry: a non-empty list of finite real numbers (``den`` not all 0)."""

    def bad(msg: str) -> ProblemError:
        return ProblemError(msg, file=file, section=section, key=key)

    what = "numerator" if key == "num" else "denominator"
    if not isinstance(v, list) or not v:
        raise bad(f"must be a non-empty list of {what} coefficients (highest power first), got {v!r}")
    for i, c in enumerate(v):
        if isinstance(c, bool) or not isinstance(c, (int, float)):
            raise bad(f"{what} coefficient {i} is {c!r}; coefficients must be real numbers")
        if not math.isfinite(c):
            raise bad(f"{what} coefficient {i} is {c!r}; coefficients must be finite")
    if key == "den" and not any(v):
        raise bad(f"denominator {v!r} is identically zero; a transfer function needs a non-zero denominator")


def pinned_beam(
    n_modes: int = 15,
    w_lo: float = 1.0,
    w_hi: float = 100.0,
    zeta_lo: float = 0.005,
    zeta_hi: float = 0.02,
    positions: Any = (0.2, 0.7),
    mode_numbers: Any = None,
) -> LTISystem:
    """Collocated pinned-pinned beam: force actuators and position sensors at the same stations.

    The modal model (built by :func:`modal`)

        ``G(s) = sum_{i=1}^{n} phi_i phi_i^T / (s^2 + 2 zeta_i omega_i s + omega_i^2)``,
        ``(phi_i)_j = sin(k_i pi x_j)``,

    with station ``j`` at the fraction ``x_j`` of the beam's length and mode ``i`` the ``k_i``-th
    bending mode of the pinned-pinned beam (mode shape ``sin(k pi x)``). The natural frequencies
    are log-spaced, ``omega_i = w_lo (w_hi / w_lo)^((i-1)/(n-1))``, and the damping ratios are
    linearly spaced from ``zeta_lo`` (first mode) to ``zeta_hi`` (last mode). Collocation makes G
    NI (see :func:`modal`); with ``zeta_i > 0`` it is also stable.

    Parameters
    ----------
    n_modes : int
        Number of modes ``n >= 1``.
    w_lo, w_hi : float
        Lowest and highest natural frequency in rad/s, ``0 < w_lo <= w_hi``.
    zeta_lo, zeta_hi : float
        Damping ratio of the first and of the last mode (``>= 0``).
    positions : sequence of float
        Stations ``x_j`` as fractions of the length (one actuator/sensor pair each, so G is
        ``len(positions) x len(positions)``); a station at a node of a mode (``k x_j`` an
        integer) does not see that mode.
    mode_numbers : sequence of int, optional
        The mode numbers ``k_i`` of the ``n`` modes (default ``1, ..., n``).

    Returns
    -------
    LTISystem
        States ``(q_i, dq_i/dt)`` per mode, outputs the positions at the stations.

    Raises
    ------
    ArgumentError
        For a bad mode count, frequency range, damping or station.
    ShapeError
        When ``mode_numbers`` does not give one number per mode.
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise ArgumentError(f"n_modes must be a positive integer, got {n_modes!r}")
    if not (math.isfinite(w_lo) and math.isfinite(w_hi) and 0 < w_lo <= w_hi):
        raise ArgumentError(f"need 0 < w_lo <= w_hi (rad/s), got w_lo={w_lo!r}, w_hi={w_hi!r}")
    if not (math.isfinite(zeta_lo) and math.isfinite(zeta_hi) and zeta_lo >= 0 and zeta_hi >= 0):
        raise ArgumentError(f"damping ratios must be finite and >= 0, got {zeta_lo!r}, {zeta_hi!r}")
    x = _vector(positions, "positions")
    if np.any((x < 0) | (x > 1)):
        raise ArgumentError(f"positions must be fractions of the length in [0, 1], got {x.tolist()}")
    n = int(n_modes)
    if mode_numbers is None:
        k = np.arange(1, n + 1, dtype=float)
    else:
        k = _vector(mode_numbers, "mode_numbers")
        if k.size != n:
            raise ShapeError(f"mode_numbers has {k.size} entries for {n} modes")
        if np.any(k < 1) or np.any(k != np.round(k)):
            raise ArgumentError(f"mode_numbers must be positive integers, got {k.tolist()}")
    freqs = np.geomspace(w_lo, w_hi, n) if n > 1 else np.array([float(w_lo)])
    damping = np.linspace(zeta_lo, zeta_hi, n) if n > 1 else np.array([float(zeta_lo)])
    shapes = np.sin(np.pi * np.outer(k, x))
    shapes[np.abs(shapes) < 1e-15] = 0.0  # exact nodes (k x_j an integer)
    return modal(freqs, damping, shapes, name=f"pinned beam ({n} modes, stations {x.tolist()})")
