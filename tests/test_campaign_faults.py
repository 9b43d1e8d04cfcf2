"""Campaign fault tolerance: dead workers are retried (never recorded as scenario results), an
existing results folder is never wiped silently, a full disk leaves no torn row behind."""

import csv
import errno
import json
import multiprocessing as mp
import os
import signal
import warnings
from types import SimpleNamespace

import pytest
from test_campaign import assert_same_results, small_problem

from nisynth.campaigns import campaign, runner, store
from nisynth.cli import main
from nisynth.errors import NisynthError

MEMORY = "MemoryError: the allocator gave up"
SMALL_TOML = """
[problem]
name = "small"
[controller]
num = [1, 1, 1]
den = [2, 7, 17, 17, 5]
[network]
agents = 4
shape = "path"
pinning = { "0" = 1.0 }
[formation]
shape = "polygon"
scale = 0.3
[simulation]
t_final = 20.0
dt = 0.1
k_fraction = 0.3
[campaign]
t_final = 20.0
dt = 0.1
worst = 1
[campaign.parameters]
loss = ["none", 3]
"""


def _problem():
    return small_problem(parameters={"k_fraction": [0.2, 0.3, 0.4], "loss": ["none", 3]})


def _force_fork(monkeypatch):
    """Workers forked from this process see the monkeypatched scenario function."""
    if "fork" not in mp.get_all_start_methods():
        pytest.skip(
            "the worker-death tests patch the scenario function in forked workers; this platform "
            "has no 'fork' start method (Windows, some macOS set-ups)"
        )
    monkeypatch.setattr(runner, "_mp_context", lambda: mp.get_context("fork"), raising=False)


def _killing(monkeypatch, victim, marker=None):
    """``run_scenario`` that SIGKILLs its own process on scenario ``victim`` (once, if a
    ``marker`` file is given: the kill creates it, the retry then runs normally)."""
    real = runner.run_scenario

    def run(ctx, spec):
        if spec["id"] == victim and (marker is None or not marker.exists()):
            if marker is not None:
                marker.write_text("killed")
            os.kill(os.getpid(), signal.SIGKILL)
        return real(ctx, spec)

    monkeypatch.setattr(runner, "run_scenario", run)


def _saved(folder):
    with (folder / "campaign.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


# ----------------------------------------------------------------------------- dead workers
@pytest.mark.slow
def test_a_killed_worker_is_retried_and_never_recorded_as_a_result(tmp_path, monkeypatch):
    prob = _problem()
    serial = campaign(prob, workers=1, progress=False)
    victim = serial.rows[2]["id"]
    marker = tmp_path / "killed.marker"
    _force_fork(monkeypatch)
    _killing(monkeypatch, victim, marker)
    out = tmp_path / "run"
    with pytest.warns(RuntimeWarning, match="retry"):
        res = campaign(prob, workers=2, progress=False, out=out, plots=False)
    assert marker.exists()  # the worker really died
    assert res.status == "complete"
    assert [r["status"] for r in res.rows] == ["ok"] * len(serial)
    assert all(r["error_kind"] == "" for r in res.rows)
    assert_same_results(serial.table(), res.table())
    assert res.summary()["errors"] == 0 and res.summary()["status"] == "complete"
    assert [r["status"] for r in _saved(out)] == ["ok"] * len(serial)
    assert [r["id"] for r in _saved(out)] == [r["id"] for r in serial.rows]  # in order, the retry too
    meta = json.loads((out / "campaign.json").read_text())
    assert meta["status"] == "complete"
    assert meta["retries"] and victim in meta["retries"][0]["scenarios"]
    assert "BrokenProcessPool" in meta["retries"][0]["cause"]


def test_a_worker_dying_every_time_ends_the_run_incomplete(tmp_path, monkeypatch):
    prob = _problem()
    victim = runner.scenarios(prob)[1]["id"]
    _force_fork(monkeypatch)
    _killing(monkeypatch, victim)
    out = tmp_path / "run"
    with pytest.warns(RuntimeWarning), pytest.raises(runner.CampaignIncompleteError) as info:
        campaign(prob, workers=2, progress=False, out=out, plots=False, retries=1)
    assert isinstance(info.value, NisynthError) and victim in str(info.value)
    res = info.value.result
    assert res.status == "incomplete"
    bad = {r["id"]: r for r in res.rows if r["status"] != "ok"}
    assert list(bad) == [victim]  # the scenarios running beside it are not blamed
    assert bad[victim]["error_kind"] == "infrastructure" and "BrokenProcessPool" in bad[victim]["error"]
    s = res.summary()
    assert (s["status"], s["errors"], s["infrastructure_errors"]) == ("incomplete", 0, 1)
    assert json.loads((out / "campaign.json").read_text())["status"] == "incomplete"
    saved = {r["id"]: r for r in _saved(out)}
    assert saved[victim]["error_kind"] == "infrastructure"


@pytest.mark.slow
def test_a_lost_dask_worker_is_retried_and_never_recorded_as_a_result(monkeypatch):
    import distributed

    prob = _problem()
    serial = campaign(prob, workers=1, progress=False)
    real = runner.run_scenario
    failed = []

    def flaky(ctx, spec):
        if not failed:  # the worker of the first task is lost for good
            failed.append(spec["id"])
            raise distributed.KilledWorker("chunk", SimpleNamespace(address="tcp://worker"), 3)
        return real(ctx, spec)

    monkeypatch.setattr(runner, "run_scenario", flaky)
    # the in-process workers run scenarios in threads that enter and leave
    # warnings.catch_warnings (not thread-safe), which can drop a recorder installed by
    # pytest.warns in this thread: record the runner's warning calls themselves instead
    seen: list[tuple[str, type]] = []
    warn = warnings.warn

    def record(message, category=UserWarning, stacklevel=1, **kw):
        seen.append((str(message), category))
        return warn(message, category, stacklevel + 1, **kw)

    monkeypatch.setattr(runner.warnings, "warn", record)
    with distributed.LocalCluster(
        n_workers=2, processes=False, threads_per_worker=1, dashboard_address=None
    ) as cl:
        res = campaign(prob, dask=cl.scheduler_address, progress=False)
    assert any(c is RuntimeWarning and "KilledWorker" in m for m, c in seen), seen
    assert failed and res.status == "complete"
    assert [r["status"] for r in res.rows] == ["ok"] * len(serial)
    assert_same_results(serial.table(), res.table())
    assert failed[0] in res.retries[0]["scenarios"] and "KilledWorker" in res.retries[0]["cause"]


def test_memory_errors_are_infrastructural_and_retried(monkeypatch):
    prob = _problem()
    victim = runner.scenarios(prob)[0]["id"]
    real = runner.run_scenario
    calls = []

    def flaky(ctx, spec):
        calls.append(spec["id"])
        if spec["id"] == victim and calls.count(victim) == 1:
            return {**real(ctx, spec), "status": "error", "error": MEMORY, "error_kind": "infrastructure"}
        return real(ctx, spec)

    monkeypatch.setattr(runner, "run_scenario", flaky)
    with pytest.warns(RuntimeWarning, match="MemoryError"):
        res = campaign(prob, workers=1, progress=False)
    assert calls.count(victim) == 2 and res.status == "complete"
    assert all(r["status"] == "ok" for r in res.rows)


def test_scenario_errors_and_memory_errors_get_their_kind():
    from nisynth.campaigns.scenario import error_row

    assert error_row({}, ValueError("bad"))["error_kind"] == "scenario"
    assert error_row({}, MemoryError())["error_kind"] == "infrastructure"
    from concurrent.futures.process import BrokenProcessPool

    assert error_row({}, BrokenProcessPool("gone"))["error_kind"] == "infrastructure"
    prob = small_problem(parameters={"loss": ["none", [99]]})
    res = campaign(prob, workers=1, progress=False)
    assert [r["error_kind"] for r in res.rows] == ["", "scenario"]
    assert res.status == "complete" and res.summary()["errors"] == 1


def test_resume_reruns_infrastructural_rows_but_keeps_scenario_errors(tmp_path, monkeypatch):
    prob = small_problem(parameters={"loss": ["none", [99], 1, 3]})
    full = campaign(prob, workers=1, progress=False, out=tmp_path, plots=False)
    table = tmp_path / "campaign.csv"
    lines = table.read_text().splitlines(keepends=True)
    head = lines[0].rstrip("\r\n").split(",")
    rows = [next(csv.reader([ln])) for ln in lines[1:]]
    # scenario 2 was lost to a dead worker in an earlier run
    rows[2][head.index("status")] = "error"
    rows[2][head.index("success")] = "false"
    rows[2][head.index("error")] = "BrokenProcessPool: A process in the process pool was terminated abruptly"
    rows[2][head.index("error_kind")] = "infrastructure"
    with table.open("w", newline="") as fh:
        csv.writer(fh).writerows([head, *rows])
    calls = []
    real = runner.run_scenario
    monkeypatch.setattr(runner, "run_scenario", lambda ctx, spec: calls.append(spec["id"]) or real(ctx, spec))
    resumed = campaign(prob, workers=1, progress=False, out=tmp_path, resume=True, plots=False)
    assert calls == [full.rows[2]["id"]]  # the scenario error of row 1 is a result: kept
    assert resumed.table() == full.table()
    assert [r["status"] for r in resumed.rows] == ["ok", "error", "ok", "ok"]


def test_resume_reruns_dead_worker_rows_of_tables_without_an_error_kind_column(tmp_path, monkeypatch):
    prob = small_problem(parameters={"loss": ["none", [99], 1]})
    full = campaign(prob, workers=1, progress=False, out=tmp_path, plots=False)
    table = tmp_path / "campaign.csv"
    saved = _saved(tmp_path)
    saved[2].update(status="error", success="false", error="BrokenProcessPool: terminated abruptly")
    old = [c for c in saved[0] if c != "error_kind"]
    with table.open("w", newline="") as fh:
        w = csv.DictWriter(fh, old, extrasaction="ignore")
        w.writeheader()
        w.writerows(saved)
    calls = []
    real = runner.run_scenario
    monkeypatch.setattr(runner, "run_scenario", lambda ctx, spec: calls.append(spec["id"]) or real(ctx, spec))
    resumed = campaign(prob, workers=1, progress=False, out=tmp_path, resume=True, plots=False)
    assert calls == [full.rows[2]["id"]]
    assert resumed.table() == full.table()
    assert list(_saved(tmp_path)[0]) == list(full.columns)


# ------------------------------------------------------------------------- existing folders
def test_an_existing_results_folder_is_never_wiped_without_overwrite(tmp_path):
    prob = small_problem(parameters={"loss": ["none", 3]})
    campaign(prob, workers=1, progress=False, out=tmp_path, plots=False)
    before = (tmp_path / "campaign.csv").read_text()
    with pytest.raises(NisynthError) as info:
        campaign(prob, workers=1, progress=False, out=tmp_path, plots=False)
    assert isinstance(info.value, runner.ResultsExistError)
    assert str(tmp_path) in str(info.value) and "overwrite" in str(info.value)
    assert (tmp_path / "campaign.csv").read_text() == before
    res = campaign(prob, workers=1, progress=False, out=tmp_path, plots=False, overwrite=True)
    assert res.executed == 2 and len(_saved(tmp_path)) == 2
    with pytest.raises(NisynthError, match="resume"):
        campaign(prob, workers=1, progress=False, out=tmp_path, resume=True, overwrite=True)
    # an empty folder (or one without a campaign table) is fine
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    assert campaign(prob, workers=1, progress=False, out=fresh, plots=False).executed == 2


def test_cli_refuses_an_existing_folder_in_one_line_unless_overwrite(tmp_path, capsys):
    src = tmp_path / "small.toml"
    src.write_text(SMALL_TOML)
    out = tmp_path / "run"
    args = ["campaign", str(src), "--workers", "1", "--out", str(out), "--no-plots", "--json"]
    assert main(args) == 0
    capsys.readouterr()
    before = (out / "campaign.csv").read_text()
    assert main(args[:-2]) == 2  # without --json: one line on stderr
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--overwrite" in err and str(out) in err
    assert (out / "campaign.csv").read_text() == before
    assert main([*args, "--overwrite"]) == 0
    assert json.loads(capsys.readouterr().out)["executed"] == 2


# ------------------------------------------------------------------------------ disk full
def _full_disk_after(monkeypatch, n_rows):
    """``os.write`` of the campaign table: ``n_rows`` succeed, the next one stores half its
    bytes and fails with ENOSPC."""
    real = os.write
    calls = []

    def write(fd, data):
        calls.append(len(data))
        if len(calls) > n_rows:
            real(fd, bytes(data)[: len(data) // 2])
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, data)

    monkeypatch.setattr(store, "_write", write)


def test_a_full_disk_keeps_the_written_rows_and_names_the_table(tmp_path, monkeypatch):
    prob = _problem()
    full = campaign(prob, workers=1, progress=False)
    _full_disk_after(monkeypatch, 3)
    with pytest.raises(store.CampaignStoreError) as info:
        campaign(prob, workers=1, progress=False, out=tmp_path, plots=False)
    assert isinstance(info.value, OSError) and isinstance(info.value, NisynthError)
    assert str(tmp_path / "campaign.csv") in str(info.value) and "No space left" in str(info.value)
    text = (tmp_path / "campaign.csv").read_text()
    assert text.endswith("\n")  # the half-written row was taken back
    assert [r["id"] for r in _saved(tmp_path)] == [r["id"] for r in full.rows[:3]]
    monkeypatch.undo()
    resumed = campaign(prob, workers=1, progress=False, out=tmp_path, resume=True, plots=False)
    assert (resumed.executed, resumed.reused) == (len(full) - 3, 3)
    assert_same_results(resumed.table(), full.table())


def test_resume_drops_a_row_torn_inside_its_last_field(tmp_path, monkeypatch):
    prob = small_problem(parameters={"loss": ["none", 3, 1]})
    full = campaign(prob, workers=1, progress=False, out=tmp_path, plots=False)
    table = tmp_path / "campaign.csv"
    text = table.read_text()
    # the disk filled up two characters before the end of the last row: every field is there,
    # but the elapsed time is cut short and the line has no end
    table.write_text(text.rstrip("\r\n")[:-2])
    calls = []
    real = runner.run_scenario
    monkeypatch.setattr(runner, "run_scenario", lambda ctx, spec: calls.append(spec["id"]) or real(ctx, spec))
    resumed = campaign(prob, workers=1, progress=False, out=tmp_path, resume=True, plots=False)
    assert calls == [full.rows[-1]["id"]]
    assert resumed.table() == full.table()
