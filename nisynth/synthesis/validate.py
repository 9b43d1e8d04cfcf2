"""Validation of a designed controller by simulation, beside the reference, on the user's scenarios.

A synthesized controller is certified (SNI) and analysed exactly (k*, margins, agent loss) by
:func:`nisynth.synthesis.synthesize`; :func:`validate` then runs it the way a team would use it:
every scenario of the given problem files (formations, moving targets, agent loss and
reconfiguration, unicycles, collision avoidance, as each file writes them), for the reference
controller and for the design side by side. Where a problem carries an actuator-lag
uncertainty family (``[uncertainty] family = "actuator_lag"``), each controller is also run with
every agent replaced by the slowest member of the family, ``1/(s (tau_max s + 1))`` — the
"uncertain agent" model ``1/s + delta`` of :mod:`nisynth.sim` with
``delta(s) = -tau_max / (tau_max s + 1)``.

Gains: each controller runs at its own operating gain. A scenario written with
``[simulation] k_fraction`` (or neither ``k`` nor ``gains``) uses that fraction of each
controller's own exact k* on the scenario's network; an absolute ``k`` or per-agent ``gains`` is
used as written for both controllers (the table then says whether it is below each one's k*).

The figures compared per run are those of :class:`nisynth.sim.SimMetrics`: the simulator's
verdict, settling time of the formation error, the error the formation is left with at the end
(the tracking error of a moving target), the smallest distance between robots and the control
effort.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..errors import ArgumentError
from ..results import Result, to_jsonable

__all__ = ["ValidationRun", "Validation", "validate"]


@dataclass(frozen=True)
class ValidationRun:
    """One simulation of one controller on one scenario.

    Parameters
    ----------
    problem : str
        Name of the problem file's problem.
    scenario : str
        ``"as written"`` or the variant (e.g. ``"agents 1/(s(0.2 s + 1)): actuator lag"``).
    controller : str
        ``"reference"`` or ``"design"``.
    k : float or None
        The gain used (None for per-agent gains).
    kstar : float
        Exact k* of this controller on the scenario's network (integrator agents).
    gain_rule : str
        How ``k`` was chosen.
    verdict : str
        The simulator's verdict (``"converged"``, ``"diverged"``, ...).
    settling_time : float or None
        Settling time of the formation error (None: did not settle).
    final_error : float
        Formation error of the worst robot at the end of the run (the tracking error the
        formation is left with; robots that left the formation are not counted).
    min_distance : float
        Smallest distance between two robots.
    control_effort : float
        Control effort of the run (see :class:`nisynth.sim.SimMetrics`).
    """

    problem: str
    scenario: str
    controller: str
    k: float | None
    kstar: float
    gain_rule: str
    verdict: str
    settling_time: float | None
    final_error: float
    min_distance: float
    control_effort: float

    def to_dict(self) -> dict:
        """JSON-ready dictionary of the run."""
        return to_jsonable(dict(self.__dict__))


@dataclass(frozen=True)
class Validation(Result):
    """The design beside the reference on every validation scenario (module docstring).

    Parameters
    ----------
    runs : tuple of ValidationRun
        Reference and design run of each scenario, in that order.
    results : tuple
        The :class:`nisynth.sim.SimResult` of each run (same order; not serialized).
    """

    runs: tuple
    results: tuple = ()

    @property
    def scenarios(self) -> list[tuple[str, str]]:
        """The ``(problem, scenario)`` pairs, in order."""
        seen: list[tuple[str, str]] = []
        for r in self.runs:
            if (r.problem, r.scenario) not in seen:
                seen.append((r.problem, r.scenario))
        return seen

    def pairs(self) -> list[tuple[ValidationRun, ValidationRun]]:
        """``(reference run, design run)`` of each scenario.

        Returns
        -------
        list of tuple
        """
        by = {(r.problem, r.scenario, r.controller): r for r in self.runs}
        return [(by[(p, s, "reference")], by[(p, s, "design")]) for p, s in self.scenarios]

    @property
    def design_no_worse(self) -> bool:
        """Whether on every scenario the design settles (when the reference does) no slower and
        keeps robots at least as far apart as the reference, to 1 %."""
        for ref, des in self.pairs():
            if ref.settling_time is not None and (
                des.settling_time is None or des.settling_time > 1.01 * ref.settling_time
            ):
                return False
            if des.min_distance < 0.99 * ref.min_distance:
                return False
        return True

    def to_dict(self) -> dict:
        """JSON-ready dictionary: every run and ``design_no_worse``."""
        return {"runs": [r.to_dict() for r in self.runs], "design_no_worse": self.design_no_worse}

    def table(self) -> list[dict]:
        """One row per scenario and quantity with the reference's and the design's value.

        Returns
        -------
        list of dict
            Keys ``problem``, ``scenario``, ``quantity``, ``reference``, ``design``.
        """
        rows = []
        for ref, des in self.pairs():
            for q in (
                "k",
                "kstar",
                "verdict",
                "settling_time",
                "final_error",
                "min_distance",
                "control_effort",
            ):
                rows.append(
                    {
                        "problem": ref.problem,
                        "scenario": ref.scenario,
                        "quantity": q,
                        "reference": getattr(ref, q),
                        "design": getattr(des, q),
                    }
                )
        return rows

    def explain(self) -> str:
        """The comparison as a plain-text table."""

        lines = ["Validation by simulation: the design beside the reference controller"]
        for ref, des in self.pairs():
            lines.append(f"  {ref.problem} [{ref.scenario}] (gain: {ref.gain_rule})")
            lines.append(f"    {'':16s} {'reference':>14s} {'design':>14s}")
            for q, label in (
                ("k", "gain k"),
                ("kstar", "k*"),
                ("verdict", "verdict"),
                ("settling_time", "settling [s]"),
                ("final_error", "final error [m]"),
                ("min_distance", "min dist [m]"),
                ("control_effort", "effort"),
            ):
                lines.append(
                    f"    {label:16s} {fmt_cell(getattr(ref, q)):>14s} {fmt_cell(getattr(des, q)):>14s}"
                )
        lines.append(
            "  design no worse than the reference on every scenario (settling, separation): "
            + ("yes" if self.design_no_worse else "no")
        )
        return "\n".join(lines)

    def plot(self, ax: Any = None) -> Any:
        """Formation error against time, reference and design, one panel per scenario.

        Parameters
        ----------
        ax : sequence of matplotlib Axes, optional
            One per scenario; a new figure when omitted.

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt

        scen = self.scenarios
        axes: list[Any]
        if ax is None:
            fig, grid = plt.subplots(len(scen), 1, figsize=(8, 2.4 * len(scen)), squeeze=False)
            axes = list(grid[:, 0])
        else:
            axes = list(ax)
            fig = axes[0].figure
        for a, (p, s) in zip(axes, scen):
            for run, res in zip(self.runs, self.results):
                if (run.problem, run.scenario) != (p, s):
                    continue
                worst = _worst_error(res)
                style = "--" if run.controller == "reference" else "-"
                a.plot(res.t, worst, style, lw=1.2, label=f"{run.controller} (k = {_fmt_k(run.k)})")
            a.set_title(f"{p} [{s}]", fontsize=9)
            a.set_ylabel("max formation\nerror [m]")
            a.set_yscale("log")
            a.grid(alpha=0.3)
            a.legend(fontsize=7)
        axes[-1].set_xlabel("t [s]")
        fig.tight_layout()
        return fig


_QUANTITIES = ("k", "kstar", "verdict", "settling_time", "final_error", "min_distance", "control_effort")


def fmt_cell(v: Any, unit: str = "") -> str:
    """A validation figure for people: ``"not settled"`` for a missing settling time, floats to
    four significant digits (followed by ``unit``), anything else as text."""
    if v is None:
        return "not settled"
    if isinstance(v, float):
        return f"{v:.4g}" + (f" {unit}" if unit else "")
    return str(v)


def _worst_error(res: Any) -> Any:
    """Formation error of the worst robot at each sample (robots without an error -- lost or
    removed -- are skipped)."""
    import numpy as np

    err = np.linalg.norm(np.asarray(res.errors, float), axis=-1)
    if err.ndim == 1:
        return err
    with np.errstate(invalid="ignore"):
        out = np.where(np.isnan(err), -np.inf, err).max(axis=1)
    return np.where(np.isfinite(out), out, np.nan)


def _fmt_k(k: float | None) -> str:
    return "per-agent gains" if k is None else f"{k:.3g}"


def _lag_tau(prob: Any) -> float | None:
    """Largest time constant of an actuator-lag family of the problem, or None."""
    from ..analysis.uncertainty import ActuatorLag

    fam = getattr(prob, "uncertainty", None)
    if not isinstance(fam, ActuatorLag):
        return None
    hi = max(b for _, b in fam.box)
    return float(hi) if hi > 0 else None


def _gain(prob: Any, C: Any) -> tuple[Any, float, str]:
    """``(k, k*, rule)`` for controller ``C`` on the problem's scenario (module docstring)."""
    from ..analysis.kstar import kstar
    from ..sim.scenario import DEFAULT_K_FRACTION

    ks = kstar(C, prob.network).value
    st = prob.raw.get("simulation", {}) if isinstance(prob.raw, dict) else {}
    if "gains" in st:
        return None, ks, "per-agent gains as written"
    if "k" in st:
        k = float(st["k"])
        return k, ks, f"k = {k:g} as written"
    frac = float(st.get("k_fraction", DEFAULT_K_FRACTION))
    return frac * ks, ks, f"{frac:g} x each controller's own k*"


def validate(
    design: Any, problems: Any, *, reference: Any = None, uncertain_agents: bool = True
) -> Validation:
    """Simulate a controller beside the reference on every scenario of ``problems``.

    Parameters
    ----------
    design : Design or model
        A :class:`nisynth.synthesis.Design` (its ``controller``) or any SISO model.
    problems : sequence of Problem
        Problem files with simulation tables (``nisynth.load_problem``).
    reference : model, optional
        The reference controller; default each problem's own ``[controller]``.
    uncertain_agents : bool
        Also run the slowest member of each problem's actuator-lag family (module docstring).

    Returns
    -------
    Validation

    Raises
    ------
    ArgumentError
        If the design has no controller, or a problem has no simulation tables.
    """
    from ..lti import as_system
    from ..sim import simulate

    C = getattr(design, "controller", design)
    if C is None:
        raise ArgumentError("the design has no controller to validate (its status is not optimal)")
    Cd = as_system(C)
    runs: list[ValidationRun] = []
    results: list[Any] = []
    for prob in problems:
        if not getattr(prob, "has_scenario", False):
            raise ArgumentError(
                f"problem {getattr(prob, 'name', prob)!r} has no simulation tables to validate on"
            )
        Cr = as_system(reference if reference is not None else prob.controller)
        variants: list[tuple[str, dict]] = [("as written", {})]
        tau = _lag_tau(prob) if uncertain_agents else None
        if tau is not None:
            from ..lti import tf

            variants.append(
                (
                    f"agents 1/(s({tau:g} s + 1)): actuator lag",
                    {"model": "uncertain", "deltas": (tf([-tau], [tau, 1.0]),)},
                )
            )
        for label, extra in variants:
            for who, Cx in (("reference", Cr), ("design", Cd)):
                k, ks, rule = _gain(prob, Cx)
                kw = dict(extra, controller=Cx)
                if k is not None:
                    kw["k"] = k
                res = simulate(prob.scenario, **kw)
                m = res.metrics
                runs.append(
                    ValidationRun(
                        prob.name,
                        label,
                        who,
                        k,
                        ks,
                        rule,
                        m.verdict,
                        m.settling_time,
                        float(_worst_error(res)[-1]),
                        float(m.min_distance),
                        float(m.control_effort),
                    )
                )
                results.append(res)
    if not runs:
        raise ArgumentError("no problems to validate on")
    return Validation(tuple(runs), tuple(results))
