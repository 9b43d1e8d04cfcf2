"""Scenario campaigns: sweep expansion, per-scenario verdicts, back ends, fault tolerance, resume."""

import csv
import json
import math

import numpy as np
import pytest

import nisynth as ni
from nisynth.campaigns import campaign, runner, scenarios, sweep_from_dict
from nisynth.cli import main
from nisynth.errors import ProblemError
from nisynth.problem import parse_problem
from nisynth.stages import PROBLEMS_DIR

REF = PROBLEMS_DIR / "campaign_reference.toml"
C_REF = ([1, 1, 1], [2, 7, 17, 17, 5])


def assert_same_results(rows_a, rows_b, rtol=1e-12):
    """Equal tables: every field identical, except that floating-point values computed in
    different processes may differ in their last bits (BLAS kernels depend on memory alignment),
    so floats are compared to ``rtol``; verdicts, statuses and every other field must match
    exactly."""
    assert len(rows_a) == len(rows_b)
    for ra, rb in zip(rows_a, rows_b):
        assert ra.keys() == rb.keys()
        for key in ra:
            a, b = ra[key], rb[key]
            try:
                fa, fb = float(a), float(b)
            except (TypeError, ValueError):
                assert a == b, (ra.get("id"), key, a, b)
                continue
            if isinstance(a, bool) or a in ("true", "false"):
                assert a == b, (ra.get("id"), key, a, b)
            elif math.isnan(fa) or math.isnan(fb):
                assert math.isnan(fa) and math.isnan(fb), (ra.get("id"), key, a, b)
            else:
                assert fa == pytest.approx(fb, rel=rtol, abs=1e-300), (ra.get("id"), key, a, b)


def small_problem(agents=4, shape="path", pinning=None, **campaign_table):
    """A four-robot problem (static target, random layout) with a [campaign] table."""
    doc = {
        "problem": {"name": "small"},
        "controller": {"name": "C_ref", "num": C_REF[0], "den": C_REF[1]},
        "network": {"agents": agents, "shape": shape, "pinning": pinning or {"0": 1.0}},
        "formation": {"shape": "polygon", "scale": 0.3},
        "agents": {"initial": "random", "arena": [-1.0, 1.0, -1.0, 1.0], "min_separation": 0.2},
        "simulation": {"t_final": 40.0, "dt": 0.1, "k_fraction": 0.3, "seed": 1},
        "campaign": {"t_final": 60.0, "dt": 0.1, "loss_time": 5.0, "worst": 1, **campaign_table},
    }
    return parse_problem(doc)


def critical_scalar_gain(num, den):
    """Smallest g > 0 making s den(s) + g num(s) non-Hurwitz, by bisection on numpy roots
    (independent of the exact algorithm in nisynth.analysis.kstar)."""

    def absc(g):
        return np.max(np.roots(np.polyadd(np.polymul([1, 0], den), g * np.asarray(num, float))).real)

    lo, hi = 1e-6, 1.0
    while absc(hi) < 0:
        hi *= 2
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if absc(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


# ------------------------------------------------------------------------------ sweeps
def test_grid_expansion_every_single_loss_for_each_controller():
    prob = ni.load_problem(REF)
    specs = scenarios(prob)
    # loss: none + 6 single losses; uncertain: none, all, {0, 3}; two controllers
    assert len(specs) == 7 * 3 * 2
    for c in ("C_ref", "C_lag"):
        losses = sorted({s["loss"] for s in specs if s["controller"] == c})
        assert losses == ["0", "1", "2", "3", "4", "5", "none"]
    # controllers are compared on identical scenarios: same seeds, same parameters
    by = {}
    for s in specs:
        by.setdefault((s["loss"], s["uncertain"]), []).append(s)
    assert all(len(v) == 2 and v[0]["seed"] == v[1]["seed"] for v in by.values())
    assert len({s["id"] for s in specs}) == len(specs)


def test_random_sweep_scenarios_depend_only_on_their_own_index():
    table = {
        "mode": "random",
        "samples": 12,
        "seed": 5,
        "parameters": {
            "k_fraction": {"low": 0.1, "high": 0.9},
            "loss": ["none", {"size": 2}],
            "graph": ["ring_chords", "geometric"],
            "chords": {"low": 0, "high": 3},
            "radius": {"low": 0.5, "high": 0.9},
        },
    }
    prob = small_problem(agents=6, shape="ring", **table)
    a = scenarios(prob)
    b = scenarios(prob, sweep_from_dict({**table, "samples": 5}))
    assert a[:5] == b
    assert a == scenarios(prob)
    kf = [s["k_fraction"] for s in a]
    assert all(0.1 <= x <= 0.9 for x in kf) and len(set(kf)) == len(kf)
    assert all(s["loss"] == "none" or len(s["loss"].split(",")) == 2 for s in a)
    assert set(s["chords"] for s in a) <= {0, 1, 2, 3}


@pytest.mark.parametrize(
    "table, key",
    [
        ({"bogus": 1}, "bogus"),
        ({"parameters": {"graph": ["torus"]}}, "graph"),
        ({"parameters": {"k": [1.0], "k_fraction": [0.3]}}, "k"),
        ({"parameters": {"latency": [-0.1]}}, "latency"),
        ({"mode": "grid", "parameters": {"k_fraction": {"low": 0.1, "high": 0.5}}}, "k_fraction"),
        ({"parameters": {"loss": ["some"]}}, "loss"),
    ],
)
def test_bad_campaign_tables_name_the_key(table, key):
    with pytest.raises(ProblemError) as exc:
        sweep_from_dict(table, file="x.toml")
    assert exc.value.section == "campaign" and exc.value.key == key
    assert "x.toml" in str(exc.value)


def test_problem_loader_parses_the_campaign_section():
    prob = ni.load_problem(REF)
    assert prob.campaign is not None and prob.campaign.name == "reference-validation"
    assert [n for n, _ in prob.campaign.controllers] == ["C_ref", "C_lag"]
    for name, C in prob.campaign.controllers:
        assert ni.certify(C, "sni").verdict == "holds", name


# ------------------------------------------------------------------- scenario verdicts
def test_verdicts_follow_the_independent_critical_gain():
    prob = small_problem(parameters={"k_fraction": [0.3, 1.3]})
    res = campaign(prob, workers=1, progress=False)
    lam = np.linalg.eigvalsh(prob.network.LM).max()
    kstar_indep = critical_scalar_gain(*C_REF) / lam
    below, above = res.rows
    for r in res.rows:
        assert r["status"] == "ok", r["error"]
        assert r["kstar"] == pytest.approx(kstar_indep, rel=1e-6)
    assert below["gain"] == pytest.approx(0.3 * kstar_indep, rel=1e-6)
    assert below["analysis_stable"] and below["sim_verdict"] == "stable" and below["success"]
    assert not above["analysis_stable"] and above["sim_verdict"] == "unstable" and not above["success"]
    assert below["agree"] and above["agree"]


def test_losses_that_break_assumption_1_are_repaired():
    # path 0-1-2-3 pinned at 0: losing 0 removes the only pinned robot, losing 1 or 2 cuts the path
    prob = small_problem(parameters={"loss": ["each"]})
    rows = {r["loss"]: r for r in campaign(prob, workers=1, progress=False).rows}
    expected = {"0": False, "1": False, "2": False, "3": True}
    for agent, ok in expected.items():
        r = rows[agent]
        assert r["status"] == "ok", r["error"]
        assert r["assumption_after_loss"] is ok
        assert r["repaired"] is (not ok)
        assert (r["repair"] != "") is (not ok)
        assert r["dic_stable"] is True  # frozen robot: the active robots stay stable (Lemma 4)
        assert r["sim_verdict"] == "stable"


def test_a_failing_scenario_is_recorded_and_the_campaign_goes_on():
    prob = small_problem(parameters={"loss": ["none", [99], 1]})
    for workers in (1, 2):
        res = campaign(prob, workers=workers, progress=False)
        status = [r["status"] for r in res.rows]
        assert status == ["ok", "error", "ok"]
        bad = res.rows[1]
        assert "99" in bad["error"] and "ArgumentError" in bad["error"] and bad["success"] is False
        assert res.summary()["errors"] == 1


# ---------------------------------------------------------------- back ends and resume
def _mixed_problem():
    return small_problem(
        agents=5,
        shape="ring",
        mode="random",
        samples=10,
        seed=3,
        parameters={
            "k_fraction": {"low": 0.2, "high": 1.1},
            "graph": ["problem", "ring_chords", "geometric"],
            "chords": {"low": 1, "high": 3},
            "radius": [0.6],
            "loss": ["none", "each"],
            "initial": ["problem", "random"],
            "uncertain": ["none", [1]],
            "lag_tau": [0.2],
            "latency": [0.0, 0.0, 0.1],
        },
    )


def test_local_processes_and_dask_cluster_give_the_same_table():
    from distributed import LocalCluster

    prob = _mixed_problem()
    serial = campaign(prob, workers=1, progress=False)
    assert len({r["graph"] for r in serial.rows}) > 1 and any(r["latency"] > 0 for r in serial.rows)
    assert all(r["status"] == "ok" for r in serial.rows), [r["error"] for r in serial.rows]
    assert 0 < serial.success_rate < 1  # gains up to 1.1 k*: some scenarios must fail
    local = campaign(prob, workers=2, progress=False)
    assert local.backend.startswith("local processes")
    with LocalCluster(n_workers=2, processes=False, threads_per_worker=1, dashboard_address=None) as cl:
        dist = campaign(prob, dask=cl.scheduler_address, progress=False)
    assert dist.backend.startswith("dask")
    assert_same_results(serial.table(), local.table())
    assert_same_results(serial.table(), dist.table())


def test_resume_skips_saved_scenarios(tmp_path, monkeypatch):
    prob = _mixed_problem()
    full = campaign(prob, workers=1, progress=False, out=tmp_path, plots=False)
    table = tmp_path / "campaign.csv"
    lines = table.read_text().splitlines(keepends=True)
    assert len(lines) == 1 + len(full)
    # an interruption after 4 scenarios, in the middle of writing the fifth row
    table.write_text("".join(lines[:5]) + lines[5][: len(lines[5]) // 2])
    calls = []
    real = runner.run_scenario

    def counting(ctx, spec):
        calls.append(spec["id"])
        return real(ctx, spec)

    monkeypatch.setattr(runner, "run_scenario", counting)
    resumed = campaign(prob, workers=1, progress=False, out=tmp_path, resume=True, plots=False)
    assert sorted(calls) == [r["id"] for r in full.rows[4:]]
    assert (resumed.executed, resumed.reused) == (len(full) - 4, 4)
    assert resumed.table() == full.table()
    with table.open() as fh:
        saved = list(csv.DictReader(fh))
    assert [r["id"] for r in saved] == [r["id"] for r in full.rows]
    calls.clear()
    again = campaign(prob, workers=1, progress=False, out=tmp_path, resume=True, plots=False)
    assert calls == [] and again.executed == 0 and again.table() == full.table()
    other = small_problem(agents=5, shape="ring", parameters={"k_fraction": [0.5]})
    with pytest.raises(ProblemError, match="different campaign"):
        campaign(other, workers=1, progress=False, out=tmp_path, resume=True)


@pytest.mark.slow
def test_cli_runs_the_shipped_campaign_locally_and_on_a_cluster(tmp_path, capsys):
    from distributed import LocalCluster

    a, b = tmp_path / "local", tmp_path / "dask"
    assert main(["campaign", str(REF), "--workers", "2", "--out", str(a), "--json"]) == 0
    local = json.loads(capsys.readouterr().out)
    assert local["scenarios"] == 42 and local["errors"] == 0 and local["executed"] == 42
    # the reference controller and the two-lag controller pass every single loss x uncertainty
    assert local["controllers"]["C_ref"]["success_rate"] == 1.0
    assert local["controllers"]["C_lag"]["success_rate"] == 1.0
    assert sorted(p.name for p in a.glob("*.png"))[-1].startswith("worst-")
    with LocalCluster(n_workers=2, processes=False, threads_per_worker=1, dashboard_address=None) as cl:
        assert (
            main(
                [
                    "campaign",
                    str(REF),
                    "--dask",
                    cl.scheduler_address,
                    "--out",
                    str(b),
                    "--json",
                    "--no-plots",
                ]
            )
            == 0
        )
    dist = json.loads(capsys.readouterr().out)
    assert dist["backend"].startswith("dask")

    def table(folder):
        with (folder / "campaign.csv").open() as fh:
            return [{k: v for k, v in r.items() if k != "elapsed"} for r in csv.DictReader(fh)]

    assert_same_results(table(a), table(b))
    assert main(["campaign", str(REF), "--out", str(a), "--resume", "--json", "--no-plots"]) == 0
    resumed = json.loads(capsys.readouterr().out)
    assert (resumed["executed"], resumed["reused"]) == (0, 42)
    assert main(["campaign", str(PROBLEMS_DIR / "reference_controller.toml")]) == 2
    assert "no [campaign] section" in capsys.readouterr().err


def test_summary_rates_and_plots():
    import matplotlib

    matplotlib.use("Agg")
    prob = small_problem(parameters={"k_fraction": [0.3, 1.3], "loss": ["none", 3]})
    res = campaign(prob, workers=1, progress=False)
    by = {g["value"]: g for g in res.summary()["by_parameter"]["k_fraction"]}
    assert by[0.3]["success_rate"] == 1.0 and by[1.3]["success_rate"] == 0.0
    assert res.worst(1)[0]["k_fraction"] == 1.3
    figs = res.plot(n_worst=1)
    worst_id = res.worst(1)[0]["id"]
    assert set(figs) == {"success", f"worst-{worst_id}-trajectories", f"worst-{worst_id}-errors"}
    heights = sorted(round(p.get_height(), 6) for p in figs["success"].axes[0].patches)
    assert heights == [0.0, 1.0]
    assert "success rate 50.0%" in res.explain()


def test_any_controller_can_be_compared_programmatically():
    import control

    prob = small_problem(parameters={"loss": ["none", 3]})
    sw = prob.campaign.with_controllers({"C_ref": prob.controller, "C_lag": control.tf([1], [2, 3, 1])})
    res = campaign(prob, sw, workers=1, progress=False)
    lam = np.linalg.eigvalsh(prob.network.LM).max()
    for r in res.rows:
        assert r["status"] == "ok", r["error"]
        num, den = C_REF if r["controller"] == "C_ref" else ([1], [2, 3, 1])
        assert r["kstar_nominal"] == pytest.approx(critical_scalar_gain(num, den) / lam, rel=1e-6)
    assert [r["controller"] for r in res.rows] == ["C_ref", "C_lag", "C_ref", "C_lag"]
    assert sw.fingerprint() != prob.campaign.fingerprint()
