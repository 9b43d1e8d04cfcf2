"""Campaign results: the table, its statistics, the worst scenarios and plots.

Statistics: success rate overall, per controller and against every swept parameter (numeric
parameters with many values are grouped into equal-width bins); agreement of the analysis'
prediction with the simulation verdict; the scenarios that raised. Rows of scenarios that could
not run (``error_kind = "infrastructure"``: their workers kept dying) are no results: they are left
out of every rate and counted apart (``infrastructure_errors``, ``status = "incomplete"``). The
*worst* scenarios are
the successful-or-not runs ranked by failure first, then by ``k_ratio = k / k*`` (closeness of
the gain to the scenario's stability limit, paper Theorem 1 / Lemma 4), then by settling time;
they are re-simulated for their trajectories (:mod:`nisynth.sim.plot`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..results import Result, to_jsonable

__all__ = ["CampaignResult", "success_by", "plot_success", "NUMERIC_BINS", "is_lost"]

#: numeric parameters with more distinct values than this are binned
NUMERIC_BINS = 6


def is_lost(row: dict) -> bool:
    """Whether ``row`` is no result: its scenario could not run (infrastructural error)."""
    return row.get("error_kind") == "infrastructure"


def _rate(rows: list[dict]) -> float:
    return float(np.mean([bool(r["success"]) for r in rows])) if rows else math.nan


def success_by(rows: list[dict], name: str) -> list[dict]:
    """Success rate of ``rows`` grouped by the value of parameter ``name``.

    Numeric values with more than ``NUMERIC_BINS`` (6) distinct values are grouped into that
    many equal-width bins. Rows that are no results (scenarios that could not run,
    ``error_kind = "infrastructure"``) are left out.

    Parameters
    ----------
    rows : list of dict
        Rows of a campaign table (``CampaignResult.rows``).
    name : str
        The column to group by (a swept parameter, e.g. ``"k_fraction"`` or ``"controller"``).

    Returns
    -------
    list of dict
        One ``{"value", "n", "success_rate", "errors"}`` per non-empty group, in value order
        (a bin's value is its interval as text).
    """
    rows = [r for r in rows if not is_lost(r)]
    vals = [r.get(name) for r in rows]
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals if v is not None)
    distinct = sorted({v for v in vals if v is not None}, key=lambda x: (str(type(x)), x))
    groups: list[tuple[Any, list[dict]]] = []
    if numeric and len(distinct) > NUMERIC_BINS:
        x = np.array([np.nan if v is None else float(v) for v in vals])
        edges = np.linspace(np.nanmin(x), np.nanmax(x), NUMERIC_BINS + 1)
        idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, NUMERIC_BINS - 1)
        for b in range(NUMERIC_BINS):
            sel = [r for r, i, xv in zip(rows, idx, x) if i == b and not np.isnan(xv)]
            groups.append((f"[{edges[b]:.3g}, {edges[b + 1]:.3g}]", sel))
    else:
        for v in distinct:
            groups.append((v, [r for r in rows if r.get(name) == v]))
    return [
        {"value": v, "n": len(g), "success_rate": _rate(g), "errors": sum(r["status"] == "error" for r in g)}
        for v, g in groups
        if g
    ]


@dataclass(frozen=True, eq=False)
class CampaignResult(Result):
    """Outcome of :func:`nisynth.campaigns.campaign` (one row per scenario, in scenario order).

    Attributes
    ----------
    name, problem : str
        Name of the campaign and of its problem.
    rows : tuple of dict
        The tidy table: ``id, index, seed``, the parameters, the verdicts (``status``,
        ``success``, ``analysis_stable``, ``sim_verdict``, ``agree``, ``dic_stable``,
        ``assumption_after_loss``), metrics (``k``, ``kstar*``, ``k_ratio``, ``gm``, ``pm``,
        ``dm``, ``settling_*``, ``peak_error``, ``final_error``, ``min_distance``,
        ``control_effort``, ``spectral_abscissa``), ``error`` text, ``error_kind``
        (``""``, ``"scenario"`` or ``"infrastructure"``) and ``elapsed`` (s).
    sweep : Sweep
        The sweep that was run.
    executed, reused : int
        Scenarios run by this call, and rows taken from a resumed results folder.
    elapsed : float
        Wall time of the runs (s).
    backend : str
        Where the scenarios ran (serial, processes, or a Dask cluster), in words.
    out : Path or None
        The results folder, if the campaign was saved.
    context : nisynth.campaigns.Context or None
        The campaign context (controllers, network, defaults), needed by :meth:`resimulate`
        and :meth:`plot`; ``None`` for a result loaded without it.
    retries : tuple of dict
        The infrastructural failures met and what was done: ``cause``, ``scenarios``,
        ``retried``, ``given_up``.
    """

    name: str
    problem: str
    rows: tuple
    sweep: Any = field(repr=False)
    executed: int = 0
    reused: int = 0
    elapsed: float = 0.0
    backend: str = ""
    out: Path | None = None
    context: Any = field(default=None, repr=False)
    retries: tuple = ()

    # ------------------------------------------------------------------ table
    @property
    def columns(self) -> tuple[str, ...]:
        """Names of the table's columns, in table order."""
        from .store import COLUMNS

        return COLUMNS

    def __len__(self) -> int:
        return len(self.rows)

    def table(self, exclude: tuple[str, ...] = ("elapsed",)) -> list[dict]:
        """The rows without some columns.

        Parameters
        ----------
        exclude : tuple of str
            Columns to leave out; by default the wall time, the only column that differs
            between two runs of the same campaign.

        Returns
        -------
        list of dict
        """
        return [{k: v for k, v in r.items() if k not in exclude} for r in self.rows]

    def to_pandas(self):
        """The table as a ``pandas.DataFrame`` (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(list(self.rows), columns=list(self.columns))

    def to_csv(self, path: str | Path) -> Path:
        """Write the table as CSV (every column, in the results folder's encoding).

        Parameters
        ----------
        path : str or os.PathLike
            The file to write (overwritten).

        Returns
        -------
        pathlib.Path
            ``path``.
        """
        import csv

        from .store import COLUMNS, encode

        p = Path(path)
        with p.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(COLUMNS)
            for r in self.rows:
                w.writerow([encode(r[c]) for c in COLUMNS])
        return p

    # ------------------------------------------------------------- statistics
    @property
    def errors(self) -> list[dict]:
        """Rows of scenarios that raised (their error is their result)."""
        return [r for r in self.rows if r["status"] == "error" and not is_lost(r)]

    @property
    def lost(self) -> list[dict]:
        """Rows of scenarios that could not run (infrastructural errors after every retry)."""
        return [r for r in self.rows if is_lost(r)]

    @property
    def status(self) -> str:
        """``"complete"``, or ``"incomplete"`` when some scenarios could not run (:attr:`lost`)."""
        return "incomplete" if self.lost else "complete"

    @property
    def success_rate(self) -> float:
        return _rate([r for r in self.rows if not is_lost(r)])

    def varied(self) -> list[str]:
        """Parameters that take more than one value in the table (controller first)."""
        from .sweep import PARAMETERS

        return [p for p in PARAMETERS if len({r.get(p) for r in self.rows}) > 1]

    def worst(self, n: int = 5) -> list[dict]:
        """The ``n`` worst scenarios that ran.

        Ranked by failure first, then by ``k_ratio = k / k*`` (closeness of the gain to the
        stability limit), then by settling time.

        Parameters
        ----------
        n : int
            Number of rows to return.

        Returns
        -------
        list of dict
            Rows, worst first.
        """
        ok = [r for r in self.rows if r["status"] == "ok"]

        def key(r: dict) -> tuple:
            kr = r["k_ratio"] if r["k_ratio"] is not None else math.inf
            st = r["settling_time"] if r["settling_time"] is not None else math.inf
            return (bool(r["success"]), -kr, -st, r["index"])

        return sorted(ok, key=key)[:n]

    def summary(self) -> dict:
        """Statistics as a JSON-ready dict."""
        rows = [r for r in self.rows if not is_lost(r)]
        ok = [r for r in rows if r["status"] == "ok"]
        per_ctrl = {}
        for c in sorted({r["controller"] for r in rows}):
            g = [r for r in rows if r["controller"] == c]
            gok = [r for r in g if r["status"] == "ok"]
            st = [r["settling_time"] for r in gok if r["settling_time"] is not None]
            kr = [r["k_ratio"] for r in gok if r["k_ratio"] is not None]
            pk = [r["peak_error"] for r in gok if r["peak_error"] is not None]
            per_ctrl[c] = {
                "n": len(g),
                "success_rate": _rate(g),
                "errors": len(g) - len(gok),
                "analysis_stable_rate": float(np.mean([r["analysis_stable"] for r in gok]))
                if gok
                else math.nan,
                "median_settling_time": float(np.median(st)) if st else None,
                "max_settling_time": float(np.max(st)) if st else None,
                "max_k_ratio": float(np.max(kr)) if kr else None,
                "max_peak_error": max(pk, default=None),
            }
        keys = (
            "id",
            "controller",
            *[p for p in self.varied() if p != "controller"],
            "success",
            "analysis_stable",
            "sim_verdict",
            "k_ratio",
            "settling_time",
            "peak_error",
        )
        return to_jsonable(
            {
                "name": self.name,
                "problem": self.problem,
                "status": self.status,
                "scenarios": len(self.rows),
                "ran": len(ok),
                "errors": len(rows) - len(ok),
                "infrastructure_errors": len(self.lost),
                "retried": len({i for e in self.retries for i in e["retried"]}),
                "success_rate": self.success_rate,
                "agreement_rate": float(np.mean([r["agree"] for r in ok])) if ok else None,
                "executed": self.executed,
                "reused": self.reused,
                "elapsed": self.elapsed,
                "backend": self.backend,
                "controllers": per_ctrl,
                "by_parameter": {p: success_by(rows, p) for p in self.varied()},
                "worst": [{k: r.get(k) for k in keys} for r in self.worst(max(self.sweep.worst, 5))],
                "error_rows": [{"id": r["id"], "error": r["error"]} for r in self.errors[:20]],
                "infrastructure_error_rows": [{"id": r["id"], "error": r["error"]} for r in self.lost[:20]],
            }
        )

    def to_dict(self) -> dict:
        """JSON-ready dictionary: the :meth:`summary` and the path of the table (or ``None``).

        Returns
        -------
        dict
        """
        return {"summary": self.summary(), "table": str(self.out / "campaign.csv") if self.out else None}

    def explain(self) -> str:
        """Plain-text report: success and agreement rates, per controller and per parameter,
        the worst scenarios, errors and retries.

        Returns
        -------
        str
        """
        s = self.summary()
        lines = [
            f"Campaign {self.name!r} on {self.problem}: {s['scenarios']} scenarios "
            f"({self.executed} run, {self.reused} resumed; {self.backend}, {self.elapsed:.1f} s)",
            f"  success rate {s['success_rate']:.1%}; analysis and simulation agree in "
            + (f"{s['agreement_rate']:.1%}" if s["agreement_rate"] is not None else "-")
            + f" of runs; {s['errors']} scenario(s) raised",
        ]
        for c, d in s["controllers"].items():
            med = d["median_settling_time"]
            lines.append(
                f"  controller {c}: success {d['success_rate']:.1%} of {d['n']}, median settling "
                + (f"{med:.3g} s" if med is not None else "-")
                + (f", max k/k* {d['max_k_ratio']:.3g}" if d["max_k_ratio"] is not None else "")
            )
        for p, groups in s["by_parameter"].items():
            if p == "controller":
                continue
            lines.append(
                f"  success by {p}: "
                + ", ".join(
                    (f"{g['value']:.4g}" if isinstance(g["value"], float) else f"{g['value']}")
                    + f": {g['success_rate']:.0%} (n={g['n']})"
                    for g in groups
                )
            )
        lines.append("  worst scenarios:")
        for r in s["worst"][:5]:
            lines.append(
                "    "
                + ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in r.items())
            )
        for e in s["error_rows"][:5]:
            lines.append(f"  error in {e['id']}: {e['error']}")
        if s["retried"]:
            lines.append(f"  {s['retried']} scenario(s) were run again after infrastructural failures")
        if s["infrastructure_errors"]:
            lines.append(
                f"  INCOMPLETE: {s['infrastructure_errors']} scenario(s) could not run (e.g. "
                f"{s['infrastructure_error_rows'][0]['id']}: "
                f"{s['infrastructure_error_rows'][0]['error'][:200]}); resume to run them again"
            )
        return "\n".join(lines)

    # ----------------------------------------------------------------- replay
    def spec(self, row_or_id: Any) -> dict:
        """The scenario spec of a row (or row id), as the runner received it.

        Parameters
        ----------
        row_or_id : dict or str
            A row of ``rows`` or its ``id``.

        Returns
        -------
        dict
            ``id``, ``index``, ``seed`` and the value of every parameter.
        """
        from .sweep import PARAMETERS

        row = row_or_id if isinstance(row_or_id, dict) else next(r for r in self.rows if r["id"] == row_or_id)
        spec = {k: row[k] for k in ("id", "index", "seed", *PARAMETERS)}
        for k in ("loss", "uncertain"):
            spec[k] = spec[k] or "none"
        return spec

    def resimulate(self, row_or_id: Any, **overrides: Any):
        """Re-run one scenario's simulation (full output, e.g. for plots).

        Parameters
        ----------
        row_or_id : dict or str
            A row of ``rows`` or its ``id``.
        **overrides
            :class:`nisynth.Scenario` fields to change, passed on to :func:`nisynth.simulate`.

        Returns
        -------
        SimResult

        Raises
        ------
        RuntimeError
            If the result has no campaign context.
        """
        from ..sim import simulate
        from .scenario import analyse, build_simulation

        if self.context is None:
            raise RuntimeError("this result has no campaign context to re-simulate from")
        spec = self.spec(row_or_id)
        an = analyse(self.context, spec)
        scn = build_simulation(self.context, spec, an["_net"], an["_k"], an["_unc"], an["_lost"])
        return simulate(scn, **overrides)

    # ------------------------------------------------------------------ plots
    def plot(self, n_worst: int | None = None) -> dict:
        """Figures: ``success`` (rate against each parameter) and, per worst scenario,
        ``worst-<id>-trajectories`` and ``worst-<id>-errors`` (re-simulated).

        Parameters
        ----------
        n_worst : int, optional
            Number of worst scenarios to re-simulate (default: the sweep's ``worst``).

        Returns
        -------
        dict
            ``{name: matplotlib.figure.Figure}``.
        """
        from ..sim import plot as simplot

        figs = {"success": plot_success(self)}
        n = self.sweep.worst if n_worst is None else n_worst
        for r in self.worst(n):
            res = self.resimulate(r)
            fig = simplot.plot_trajectories(res)
            what = ", ".join(f"{p}={r[p]}" for p in self.varied() if p != "controller")
            fig.suptitle(
                f"{r['id']} ({r['controller']}; {what}): sim {r['sim_verdict']}, k/k* = {r['k_ratio']:.3g}",
                fontsize=9,
            )
            figs[f"worst-{r['id']}-trajectories"] = fig
            figs[f"worst-{r['id']}-errors"] = simplot.plot_errors(res)
        return figs

    def save(self, out: str | Path, *, plots: bool = True) -> Path:
        """Write ``summary.json`` (and the plots as PNG) into ``out``; the table is already there.

        Parameters
        ----------
        out : str or os.PathLike
            The results folder (created if needed).
        plots : bool
            Also write the figures of :meth:`plot` as PNG files.

        Returns
        -------
        pathlib.Path
            The folder.
        """
        o = Path(out)
        o.mkdir(parents=True, exist_ok=True)
        (o / "summary.json").write_text(json.dumps(self.summary(), indent=2))
        if plots:
            import matplotlib.pyplot as plt

            for name, fig in self.plot().items():
                fig.savefig(o / f"{name}.png", dpi=100, bbox_inches="tight")
                plt.close(fig)
        return o


def plot_success(result: CampaignResult):
    """Success rate against each varied parameter, one panel each, bars split by controller.

    Parameters
    ----------
    result : CampaignResult
        The campaign to plot.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    params = [p for p in result.varied() if p != "controller"] or ["controller"]
    ctrls = sorted({r["controller"] for r in result.rows})
    n = len(params)
    ncol = min(3, n)
    nrow = math.ceil(n / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.6 * ncol, 3.2 * nrow), squeeze=False)
    for ax, p in zip(axes.ravel(), params):
        width = 0.8 / len(ctrls)
        labels: list[str] = []
        for q, c in enumerate(ctrls):
            g = success_by([r for r in result.rows if r["controller"] == c], p)
            labels = labels or [str(x["value"]) for x in g]
            xs = np.arange(len(g)) + (q - (len(ctrls) - 1) / 2) * width
            ax.bar(xs, [x["success_rate"] for x in g], width, label=c)
        ax.set_xticks(np.arange(len(labels)))
        ax.set_xticklabels(labels, rotation=45 if len(labels) > 4 else 0, fontsize=8)
        ax.set_ylim(0, 1.05)
        ax.set_title(p, fontsize=10)
        ax.set_ylabel("success rate")
        ax.grid(alpha=0.3, axis="y")
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    axes.ravel()[0].legend(fontsize=8)
    fig.suptitle(
        f"Campaign {result.name}: {len(result)} scenarios, success {result.success_rate:.1%}", fontsize=11
    )
    fig.tight_layout()
    return fig
