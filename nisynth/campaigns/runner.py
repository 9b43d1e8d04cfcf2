"""Running a campaign: serially, on local processes, or on a Dask distributed cluster.

Scenarios are grouped into chunks (a few per worker and round, so that cheap scenarios do not
drown in scheduling overhead). The shared :class:`~nisynth.campaigns.scenario.Context` travels
once per worker: the initializer of a :class:`concurrent.futures.ProcessPoolExecutor` (forkserver
start method with nisynth preloaded, where available), or ``Client.scatter(..., broadcast=True)``
on Dask. Every scenario is deterministic from its own spec and seed, so all three back ends
give the same table (except the wall-time column ``elapsed``).

A scenario that raises is a result (a row with ``status = "error"``, ``error_kind =
"scenario"``). A failure of the machinery is not: when a worker process dies (the pool breaks),
a Dask worker is lost (``KilledWorker``) or a scenario runs out of memory, the scenarios it took
with it are run again -- each at most ``retries`` more times, the scenarios that were running
when a pool broke one at a time in a pool of their own, so that only the scenario that kills its
worker is blamed. Every retry is announced with a :class:`RuntimeWarning` and recorded in
``campaign.json`` (``retries``). A scenario still failing after its retries gets a row with
``error_kind = "infrastructure"`` (run again by ``resume``) and the campaign ends with
:class:`CampaignIncompleteError` once everything else is done and saved.
"""

from __future__ import annotations

import logging
import math
import os
import pickle
import threading
import time
import warnings
from pathlib import Path
from typing import Any

from ..errors import ArgumentError, NisynthError, ProblemError
from .scenario import Context, error_row, run_scenario
from .store import CampaignStoreError, ResultsExistError, Store, normal_row
from .summary import CampaignResult
from .sweep import Sweep, expand, sweep_from_dict

__all__ = [
    "campaign",
    "make_context",
    "scenarios",
    "CampaignIncompleteError",
    "CampaignStoreError",
    "ResultsExistError",
    "DEFAULT_RETRIES",
]

#: retries of a scenario lost to an infrastructural failure (a dead worker, memory exhaustion)
DEFAULT_RETRIES = 2


class CampaignIncompleteError(NisynthError, RuntimeError):
    """Scenarios of a campaign could not be run: their workers kept failing (infrastructural
    errors) after every retry. Everything else ran and is saved.

    Parameters
    ----------
    result : CampaignResult
        The campaign's result (``status = "incomplete"``); the rows that could not run have
        ``error_kind = "infrastructure"``.
    retries : int
        How many times each lost scenario was retried (for the message).

    Attributes
    ----------
    result : CampaignResult
        The ``result`` argument.
    """

    def __init__(self, result: CampaignResult, retries: int) -> None:
        lost = [r for r in result.rows if r["error_kind"] == "infrastructure"]
        ids = ", ".join(r["id"] for r in lost[:10]) + (", ..." if len(lost) > 10 else "")
        where = f"; the other rows are saved in {result.out}" if result.out is not None else ""
        super().__init__(
            f"campaign {result.name!r} is incomplete: {len(lost)} scenario(s) ({ids}) failed "
            f"for infrastructural reasons after {retries} retries each (last: "
            f"{lost[0]['error'][:200]}){where}; rerun with resume=True (--resume) to run "
            "them again"
        )
        self.result = result


_CTX: Context | None = None
#: per scenario of the current pool round: 0 queued, 1 running, 2 done (shared with the workers)
_STATE: Any = None
#: modules a fresh worker imports before its first scenario (the analysis pulls in control and networkx)
_PRELOAD = (
    "nisynth.campaigns.runner",
    "nisynth.analysis.kstar",
    "nisynth.analysis.margins",
    "nisynth.analysis.dic",
    "nisynth.network",
    "nisynth.sim",
    "control",
    "networkx",
)


def _warm() -> int:
    import importlib

    for m in _PRELOAD:
        importlib.import_module(m)
    return len(_PRELOAD)


def _init_worker(blob: bytes, state: Any = None) -> None:
    global _CTX, _STATE
    _CTX = pickle.loads(blob)
    _STATE = state


_LOCAL = threading.local()


class _QuietCampaign(logging.Filter):
    """Drops the simulator's log records (e.g. repaired networks) in threads running campaign
    scenarios: the table records them (``repair`` column) and thousands of runs would flood
    the log. Other threads keep logging."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not getattr(_LOCAL, "quiet", False)


def _chunk(specs: list[dict], ctx: Context, slots: list[int] | None = None) -> list[dict]:
    log = logging.getLogger("nisynth.sim")
    if not any(isinstance(f, _QuietCampaign) for f in log.filters):
        log.addFilter(_QuietCampaign())
    _LOCAL.quiet = True
    try:
        out = []
        for q, s in enumerate(specs):
            if slots is not None and _STATE is not None:
                _STATE[slots[q]] = 1
            out.append(run_scenario(ctx, s))
            if slots is not None and _STATE is not None:
                _STATE[slots[q]] = 2
        return out
    finally:
        _LOCAL.quiet = False


def _chunk_local(specs: list[dict], slots: list[int] | None = None) -> list[dict]:
    assert _CTX is not None
    return _chunk(specs, _CTX, slots)


# --------------------------------------------------------------------------- preparation
def _problem(problem: Any) -> Any:
    if isinstance(problem, (str, Path)):
        from ..problem import load_problem

        return load_problem(problem)
    if not hasattr(problem, "controller") or not hasattr(problem, "network"):
        raise ArgumentError(
            f"campaign() needs a Problem or a problem file path, got {type(problem).__name__}"
        )
    return problem


def _sweep(problem: Any, sweep: Any) -> Sweep:
    if sweep is None:
        sweep = getattr(problem, "campaign", None)
        if sweep is None:
            raw = getattr(problem, "raw", {}) or {}
            if "campaign" not in raw:
                raise ProblemError(
                    "the problem has no [campaign] section and no sweep was given",
                    file=str(getattr(problem, "path", None) or ""),
                    section="campaign",
                )
            sweep = raw["campaign"]
    if isinstance(sweep, dict):
        sweep = sweep_from_dict(sweep)
    if not isinstance(sweep, Sweep):
        raise ArgumentError(f"sweep must be a Sweep or a [campaign] table (dict), got {type(sweep).__name__}")
    return sweep


def make_context(problem: Any, sweep: Sweep) -> Context:
    """The shared data of a campaign on ``problem``.

    Parameters
    ----------
    problem : Problem
        A loaded problem with a ``[network]`` (which must satisfy Assumption 1).
    sweep : Sweep
        The campaign's sweep (its controllers, seed and arena).

    Returns
    -------
    Context
        The controllers to compare (the sweep's, else the problem's controller), the checked
        network, the base simulation scenario, the sweep and the arena of random layouts.

    Raises
    ------
    ProblemError
        If the problem has no network.
    AssumptionError
        If the network violates Assumption 1.
    """
    from ..sim import Scenario, formation_offsets

    if problem.network is None:
        raise ProblemError(
            "a campaign needs a [network] section", file=str(problem.path or ""), section="network"
        )
    net = problem.network.check()
    ctrls = dict(sweep.controllers) or {problem.controller.name or "C": problem.controller}
    base = problem.scenario
    if base is None:
        base = Scenario(
            controller=problem.controller,
            network=net,
            k=1.0,
            offsets=formation_offsets("polygon", net.M, 0.3),
            seed=sweep.seed,
        )
    arena = sweep.arena
    if arena is None:
        a = (getattr(problem, "raw", {}) or {}).get("agents", {}).get("arena")
        arena = tuple(float(x) for x in a) if a else (-1.0, 1.0, -1.0, 1.0)
    return Context(problem.name, ctrls, net, base, sweep, tuple(arena))


def _defaults(problem: Any) -> dict:
    from ..sim.scenario import DEFAULT_K_FRACTION

    sim = (getattr(problem, "raw", {}) or {}).get("simulation", {})
    kf = problem.analysis.k_fraction or sim.get("k_fraction")
    k = problem.analysis.k if problem.analysis.k is not None else sim.get("k")
    out = {
        "loss": "none",
        "uncertain": "none",
        "lag_tau": 0.0,
        "delta_d": 0.0,
        "delta_tau": 0.0,
        "graph": "problem",
        "chords": 0,
        "radius": 0.0,
        "latency": 0.0,
        "initial": "problem",
    }
    if kf is None and k is not None:
        out.update(k=float(k), k_fraction=None)
    else:
        out.update(k=None, k_fraction=float(kf if kf is not None else DEFAULT_K_FRACTION))
    return out


def scenarios(problem: Any, sweep: Any = None) -> list[dict]:
    """The scenario specs a campaign on ``problem`` runs (without running them).

    Parameters
    ----------
    problem : Problem or path
        A loaded problem, or its TOML file.
    sweep : Sweep or dict, optional
        The sweep (default: the problem's ``[campaign]`` section).

    Returns
    -------
    list of dict
        One spec per scenario (``id``, ``index``, ``seed`` and the parameter values), in
        scenario order, as :func:`nisynth.campaigns.expand` produces them.
    """
    prob = _problem(problem)
    sw = _sweep(prob, sweep)
    ctx = make_context(prob, sw)
    return expand(sw, ctx.M, list(ctx.controllers), _defaults(prob))


def _fingerprint(problem: Any, sweep: Sweep) -> str:
    import hashlib
    import json

    doc = {k: v for k, v in (getattr(problem, "raw", {}) or {}).items() if k != "campaign"}
    text = json.dumps({"problem": doc, "campaign": sweep.raw}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# ---------------------------------------------------------------------------- back ends
def _chunks(specs: list[dict], workers: int) -> list[list[dict]]:
    size = max(1, min(25, math.ceil(len(specs) / max(1, 4 * workers))))
    return [specs[i : i + size] for i in range(0, len(specs), size)]


class _Retries:
    """Bounded retries of the scenarios hit by infrastructural failures (module docstring).

    Rows arrive through :meth:`take`; scenarios lost with a whole task through :meth:`lost`.
    Final rows go to ``sink``; scenarios to run again wait in :attr:`again` (to be run on their
    own)."""

    def __init__(self, todo: list[dict], limit: int, sink: Any, name: str) -> None:
        self.specs = {s["id"]: s for s in todo}
        self.limit = limit
        self.sink = sink
        self.name = name
        self.tries: dict[str, int] = {}
        self.again: list[dict] = []
        self.events: list[dict] = []

    def _charge(self, specs: list[dict], cause: str, final: dict[str, dict], definite: bool = True) -> None:
        """One more infrastructural failure of ``specs``: queue them again or give them up
        (their final rows are ``final[id]``). Only a ``definite`` failure (a scenario that
        failed on its own) gives a scenario up; after an ambiguous one it runs alone next."""
        retry, given_up = [], []
        for s in specs:
            n = self.tries[s["id"]] = self.tries.get(s["id"], 0) + 1
            (retry if n <= self.limit or not definite else given_up).append(s)
        self.again.extend(retry)
        if given_up:
            self.sink([final[s["id"]] for s in given_up])
        self.events.append(
            {
                "cause": cause,
                "scenarios": [s["id"] for s in specs],
                "retried": [s["id"] for s in retry],
                "given_up": [s["id"] for s in given_up],
            }
        )
        ids = ", ".join(s["id"] for s in specs[:5]) + (", ..." if len(specs) > 5 else "")
        what = f"retrying {len(retry)}" + (
            f", giving up {len(given_up)} after {self.limit} retries" if given_up else ""
        )
        warnings.warn(
            f"campaign {self.name!r}: {len(specs)} scenario(s) ({ids}) lost to an infrastructural "
            f"failure ({cause[:200]}); {what}",
            RuntimeWarning,
            stacklevel=2,
        )

    def take(self, rows: list[dict]) -> None:
        """Rows of a finished task: infrastructural errors (memory) are charged, the rest saved."""
        bad = [r for r in rows if r.get("error_kind") == "infrastructure"]
        good = [r for r in rows if r.get("error_kind") != "infrastructure"]
        if good:
            self.sink(good)
        for r in bad:
            self._charge([self.specs[r["id"]]], r["error"], {r["id"]: r})

    def lost(
        self, specs: list[dict], exc: BaseException, charged: list[dict] | None = None, definite: bool = True
    ) -> list[dict]:
        """Scenarios of tasks that failed as a whole with ``exc``: ``charged`` (default: all) are
        charged a failure (``definite``: each of them is known to have failed on its own), the
        others are returned to be run again at no cost."""
        charged = specs if charged is None else charged
        ids = {s["id"] for s in charged}
        final = {s["id"]: {**s, **error_row(s, exc, "infrastructure")} for s in charged}
        cause = error_row({}, exc)["error"]
        self._charge(charged, cause, final, definite)
        return [s for s in specs if s["id"] not in ids]

    def pop(self) -> list[dict]:
        out, self.again = self.again, []
        return out


def _run_serial(ctx: Context, todo: list[dict], rt: _Retries) -> None:
    for ch in _chunks(todo, 1):
        rt.take(_chunk(ch, ctx))
    while rt.again:
        for s in rt.pop():
            rt.take(_chunk([s], ctx))


def _mp_context() -> Any:
    """The multiprocessing context of the local pool: ``fork`` when no other thread is alive
    (the workers inherit the loaded modules), else ``forkserver`` with nisynth preloaded."""
    import multiprocessing as mp

    methods = mp.get_all_start_methods()
    others = [
        t for t in threading.enumerate() if t is not threading.main_thread() and t.name != "tqdm_monitor"
    ]  # tqdm's idle monitor
    if "fork" in methods and not others:
        return mp.get_context("fork")
    if "forkserver" in methods:  # forking a process with threads is unsafe
        mpc = mp.get_context("forkserver")
        mpc.set_forkserver_preload(list(_PRELOAD))
        return mpc
    return mp.get_context("spawn")


def _pool_round(
    mpc: Any, blob: bytes, chunks: list[list[dict]], workers: int, rt: _Retries
) -> tuple[list[dict], BaseException | None, list[dict]]:
    """Run ``chunks`` on a fresh pool of ``workers`` processes; rows go to ``rt``. Returns the
    scenarios of the tasks that failed (all of them once the pool broke), the first failure,
    and those of them that were running when it happened."""
    from concurrent.futures import ProcessPoolExecutor, as_completed

    specs = [s for ch in chunks for s in ch]
    slot = {s["id"]: i for i, s in enumerate(specs)}
    state = mpc.RawArray("b", len(specs))
    lost: list[dict] = []
    cause: BaseException | None = None
    with ProcessPoolExecutor(
        max_workers=max(1, min(workers, len(chunks))),
        mp_context=mpc,
        initializer=_init_worker,
        initargs=(blob, state),
    ) as ex:
        futs = {ex.submit(_chunk_local, ch, [slot[s["id"]] for s in ch]): ch for ch in chunks}
        try:
            for f in as_completed(futs):
                try:
                    rows = f.result()
                except Exception as exc:  # noqa: BLE001 - a dead worker: run its scenarios again
                    cause = cause or exc
                    lost.extend(futs[f])
                    continue
                rt.take(rows)
        except BaseException:
            for f in futs:
                f.cancel()
            raise
    running = [s for s in lost if state[slot[s["id"]]] == 1]
    return lost, cause, running


def _run_processes(ctx: Context, todo: list[dict], workers: int, rt: _Retries) -> None:
    """Pool rounds: everything on ``workers`` processes; after a break, the scenarios that were
    running at the time (the suspects) one at a time on a pool of their own, the rest on the
    big pool again at no cost; a scenario breaking a pool alone is the one to blame."""
    mpc = _mp_context()
    blob = pickle.dumps(ctx)
    pending = list(todo)
    while pending or rt.again:
        isolated = not pending
        if isolated:
            chunks, size = [[s] for s in rt.pop()], 1
        else:
            chunks, size, pending = _chunks(pending, workers), workers, []
        lost, cause, running = _pool_round(mpc, blob, chunks, size, rt)
        if not lost or cause is None:
            continue
        # nobody running: the pool itself failed; several running: any of them may be to blame
        free = rt.lost(lost, cause, running or None, definite=isolated or len(running) == 1)
        if isolated:
            rt.again.extend(free)
        else:
            pending = free


def _run_dask(ctx: Context, todo: list[dict], dask: Any, rt: _Retries) -> str:
    from distributed import Client, as_completed

    own = False
    if isinstance(dask, Client):
        client = dask
    else:
        target = getattr(dask, "scheduler_address", None) or dask
        if not isinstance(target, str):
            raise ArgumentError(
                f"dask must be a scheduler address, a distributed.Client or a cluster, "
                f"got {type(dask).__name__}"
            )
        try:
            client = Client(target, set_as_default=False, timeout=30)
        except (OSError, TimeoutError) as exc:
            raise ArgumentError(f"cannot reach the Dask scheduler at {target!r}: {exc}") from exc
        own = True
    try:
        client.run(_warm)
        threads = sum(client.nthreads().values())
        chunks = _chunks(todo, max(1, threads))
        ctx_f = client.scatter(ctx, broadcast=True, hash=False)
        futs = client.map(_chunk, chunks, ctx=ctx_f, pure=False)
        where = {f.key: ch for f, ch in zip(futs, chunks)}
        done = as_completed(futs, loop=client.loop)

        def again(specs: list[dict]) -> None:
            for s in specs:  # one task per scenario: a lost worker blames only its own
                f = client.submit(_chunk, [s], ctx=ctx_f, pure=False)
                where[f.key] = [s]
                futs.append(f)
                done.add(f)

        try:
            for f in done:
                try:
                    rows = f.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker or task: run it again
                    rt.lost(where[f.key], exc, definite=len(where[f.key]) == 1)
                else:
                    rt.take(rows)
                again(rt.pop())
        except BaseException:
            client.cancel(futs)
            raise
        return f"dask ({client.scheduler.address})"
    finally:
        if own:
            client.close()


# ------------------------------------------------------------------------------- entry
def campaign(
    problem: Any,
    sweep: Any = None,
    *,
    workers: int | None = None,
    dask: Any = None,
    out: str | Path | None = None,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = True,
    plots: bool = True,
    retries: int = DEFAULT_RETRIES,
) -> CampaignResult:
    """Run a scenario campaign: Monte Carlo / grid verification of a formation controller.

    Parameters
    ----------
    problem : Problem or path
        A loaded problem (or its TOML file) with a ``[network]``; its simulation tables give
        the formation, reference and initial layout.
    sweep : Sweep or dict, optional
        The sweep (default: the problem's ``[campaign]`` section); see :class:`nisynth.Sweep`.
    workers : int, optional
        Local processes (default: all cores); ``1`` runs serially in this process.
    dask : str, distributed.Client or cluster, optional
        Run on a Dask distributed cluster instead (scheduler address such as ``"tcp://host:8786"``).
    out : path, optional
        Results folder: ``campaign.csv`` (appended as scenarios finish, in scenario order once
        the campaign is done), ``campaign.json`` (with the run's ``status`` and ``retries``),
        ``summary.json`` and, with ``plots``, PNG figures.
    resume : bool
        Keep the complete rows already in ``out`` and run only the missing scenarios (and those
        whose error was infrastructural, ``error_kind = "infrastructure"``).
    overwrite : bool
        Replace the campaign already in ``out``. Without ``resume`` or ``overwrite``, a folder
        holding a campaign is refused (:class:`~nisynth.campaigns.ResultsExistError`).
    progress : bool
        Show a tqdm progress bar.
    plots : bool
        With ``out``: write the summary plots (re-simulating the worst scenarios).
    retries : int
        How many more times a scenario lost to an infrastructural failure (a dead worker, a
        lost Dask worker, memory exhaustion) is run; module docstring.

    Returns
    -------
    CampaignResult
        ``status`` is ``"complete"``.

    Raises
    ------
    CampaignIncompleteError
        Scenarios still failed for infrastructural reasons after their retries (the exception's
        ``result`` holds everything else, saved in ``out``).
    ResultsExistError
        ``out`` already holds a campaign and neither ``resume`` nor ``overwrite`` was given.
    CampaignStoreError
        A result could not be written (e.g. a full disk); the rows written before are kept.
    """
    prob = _problem(problem)
    sw = _sweep(prob, sweep)
    ctx = make_context(prob, sw)
    specs = expand(sw, ctx.M, list(ctx.controllers), _defaults(prob))
    if resume and out is None:
        raise ArgumentError("resume needs the results folder (out)")
    if resume and overwrite:
        raise ArgumentError("resume=True keeps the saved rows and overwrite=True replaces them: pass one")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ArgumentError(f"workers must be an integer >= 1, got {workers!r}")
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ArgumentError(f"retries must be an integer >= 0, got {retries!r}")
    fp = _fingerprint(prob, sw)
    store = None
    done: dict[str, dict] = {}
    want = {s["id"] for s in specs}
    if out is not None:
        store = Store(
            out,
            fp,
            {"problem": prob.name, "campaign": sw.name, "scenarios": len(specs), "sweep": sw.to_dict()},
        )
        if resume:
            done = {
                i: r for i, r in store.load().items() if i in want and r["error_kind"] != "infrastructure"
            }
        elif not overwrite:
            store.refuse_existing()
        store.open(done)
    todo = [s for s in specs if s["id"] not in done]
    rows: dict[str, dict] = dict(done)
    nw = workers or os.cpu_count() or 1
    from tqdm.auto import tqdm

    bars: list[Any] = []

    def sink(new: list[dict]) -> None:
        if progress and not bars:  # created on the first results, after the workers were forked
            bars.append(
                tqdm(total=len(specs), initial=len(done), desc=f"campaign {sw.name}", unit="scn", leave=False)
            )
        norm = [normal_row(r) for r in new]
        for r in norm:
            rows[r["id"]] = r
        if store is not None:
            store.append(norm)
        for bar in bars:
            bar.update(len(norm))

    rt = _Retries(todo, retries, sink, sw.name)
    t0 = time.perf_counter()
    status = "interrupted"
    try:
        if not todo:
            backend = "none (all scenarios already saved)"
        elif dask is not None:
            backend = _run_dask(ctx, todo, dask, rt)
        elif nw == 1 or len(todo) == 1:
            backend = "serial"
            _run_serial(ctx, todo, rt)
        else:
            backend = f"local processes ({nw})"
            _run_processes(ctx, todo, nw, rt)
        lost = any(r["error_kind"] == "infrastructure" for r in rows.values())
        if store is not None:
            store.finish(rows.values())
        status = "incomplete" if lost else "complete"
    finally:
        for bar in bars:
            bar.close()
        if store is not None:
            store.close()
            try:
                store.write_meta(status=status, retries=rt.events)
            except CampaignStoreError:
                if status != "interrupted":
                    raise  # else the error that interrupted the run is the one to report
    elapsed = time.perf_counter() - t0
    ordered = tuple(sorted(rows.values(), key=lambda r: r["index"]))
    res = CampaignResult(
        name=sw.name,
        problem=prob.name,
        rows=ordered,
        sweep=sw,
        executed=len(todo),
        reused=len(done),
        elapsed=elapsed,
        backend=backend,
        out=Path(out) if out is not None else None,
        context=ctx,
        retries=tuple(rt.events),
    )
    if out is not None:
        res.save(out, plots=plots)
    if res.status != "complete":
        raise CampaignIncompleteError(res, retries)
    return res
