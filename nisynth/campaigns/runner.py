"""Running a campaign: serially, on local processes, or on a Dask distributed cluster.

Scenarios are grouped into chunks (a few per worker and round, so that cheap scenarios do not
drown in scheduling overhead). The shared :class:`~nisynth.campaigns.scenario.Context` travels
once per worker: the initializer of a :class:`concurrent.futures.ProcessPoolExecutor` (forkserver
start method with nisynth preloaded, where available), or ``Client.scatter(..., broadcast=True)``
on Dask. Every scenario is deterministic from its own spec and seed, so all three back ends
give the same table (except the wall-time column ``elapsed``). A chunk that fails as a whole
(a worker killed) is recorded as errors of its scenarios; the campaign goes on.
"""

from __future__ import annotations

import logging
import math
import os
import pickle
import threading
import time
from pathlib import Path
from typing import Any

from ..errors import ArgumentError, ProblemError
from .scenario import Context, error_row, run_scenario
from .store import Store, _normal
from .summary import CampaignResult
from .sweep import Sweep, expand, sweep_from_dict

__all__ = ["campaign", "make_context", "scenarios"]

_CTX: Context | None = None
#: modules a fresh worker imports before its first scenario (the analysis pulls in control and networkx)
_PRELOAD = ("nisynth.campaigns.runner", "nisynth.analysis.kstar", "nisynth.analysis.margins",
            "nisynth.analysis.dic", "nisynth.network", "nisynth.sim", "control", "networkx")


def _warm() -> int:
    import importlib

    for m in _PRELOAD:
        importlib.import_module(m)
    return len(_PRELOAD)


def _init_worker(blob: bytes) -> None:
    global _CTX
    _CTX = pickle.loads(blob)


_LOCAL = threading.local()


class _QuietCampaign(logging.Filter):
    """Drops the simulator's log records (e.g. repaired networks) in threads running campaign
    scenarios: the table records them (``repair`` column) and thousands of runs would flood
    the log. Other threads keep logging."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not getattr(_LOCAL, "quiet", False)


def _chunk(specs: list[dict], ctx: Context) -> list[dict]:
    log = logging.getLogger("nisynth.sim")
    if not any(isinstance(f, _QuietCampaign) for f in log.filters):
        log.addFilter(_QuietCampaign())
    _LOCAL.quiet = True
    try:
        return [run_scenario(ctx, s) for s in specs]
    finally:
        _LOCAL.quiet = False


def _chunk_local(specs: list[dict]) -> list[dict]:
    assert _CTX is not None
    return _chunk(specs, _CTX)


# --------------------------------------------------------------------------- preparation
def _problem(problem: Any) -> Any:
    if isinstance(problem, (str, Path)):
        from ..problem import load_problem

        return load_problem(problem)
    if not hasattr(problem, "controller") or not hasattr(problem, "network"):
        raise ArgumentError("campaign() needs a Problem or a problem file path, got "
                            f"{type(problem).__name__}")
    return problem


def _sweep(problem: Any, sweep: Any) -> Sweep:
    if sweep is None:
        sweep = getattr(problem, "campaign", None)
        if sweep is None:
            raw = getattr(problem, "raw", {}) or {}
            if "campaign" not in raw:
                raise ProblemError("the problem has no [campaign] section and no sweep was given",
                                   file=str(getattr(problem, "path", None) or ""), section="campaign")
            sweep = raw["campaign"]
    if isinstance(sweep, dict):
        sweep = sweep_from_dict(sweep)
    if not isinstance(sweep, Sweep):
        raise ArgumentError(f"sweep must be a Sweep or a [campaign] table (dict), got {type(sweep).__name__}")
    return sweep


def make_context(problem: Any, sweep: Sweep) -> Context:
    """The shared data of a campaign on ``problem``."""
    from ..sim import Scenario, formation_offsets

    if problem.network is None:
        raise ProblemError("a campaign needs a [network] section", file=str(problem.path or ""),
                           section="network")
    net = problem.network.check()
    ctrls = dict(sweep.controllers) or {problem.controller.name or "C": problem.controller}
    base = problem.scenario
    if base is None:
        base = Scenario(controller=problem.controller, network=net, k=1.0,
                        offsets=formation_offsets("polygon", net.M, 0.3), seed=sweep.seed)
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
    out = {"loss": "none", "uncertain": "none", "lag_tau": 0.0, "delta_d": 0.0, "delta_tau": 0.0,
           "graph": "problem", "chords": 0, "radius": 0.0, "latency": 0.0, "initial": "problem"}
    if kf is None and k is not None:
        out.update(k=float(k), k_fraction=None)
    else:
        out.update(k=None, k_fraction=float(kf if kf is not None else DEFAULT_K_FRACTION))
    return out


def scenarios(problem: Any, sweep: Any = None) -> list[dict]:
    """The scenario specs a campaign on ``problem`` runs (without running them)."""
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
    return [specs[i:i + size] for i in range(0, len(specs), size)]


def _run_serial(ctx: Context, chunks: list[list[dict]], sink) -> None:
    for ch in chunks:
        sink(_chunk(ch, ctx))


def _run_processes(ctx: Context, chunks: list[list[dict]], workers: int, sink) -> None:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    blob = pickle.dumps(ctx)
    methods = mp.get_all_start_methods()
    others = [t for t in threading.enumerate()
              if t is not threading.main_thread() and t.name != "tqdm_monitor"]  # tqdm's idle monitor
    if "fork" in methods and not others:
        mpc = mp.get_context("fork")  # workers inherit the loaded modules: no start-up imports
    elif "forkserver" in methods:  # forking a process with threads is unsafe
        mpc = mp.get_context("forkserver")
        mpc.set_forkserver_preload(list(_PRELOAD))
    else:
        mpc = mp.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=mpc, initializer=_init_worker,
                             initargs=(blob,)) as ex:
        futs = {ex.submit(_chunk_local, ch): ch for ch in chunks}
        try:
            for f in as_completed(futs):
                try:
                    rows = f.result()
                except Exception as exc:  # noqa: BLE001 - a dead worker: record, go on
                    rows = [{**s, **error_row(s, exc)} for s in futs[f]]
                sink(rows)
        except BaseException:
            for f in futs:
                f.cancel()
            raise


def _run_dask(ctx: Context, todo: list[dict], dask: Any, sink) -> str:
    from distributed import Client, as_completed

    own = False
    if isinstance(dask, Client):
        client = dask
    else:
        target = getattr(dask, "scheduler_address", None) or dask
        if not isinstance(target, str):
            raise ArgumentError(f"dask must be a scheduler address, a distributed.Client or a cluster, "
                                f"got {type(dask).__name__}")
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
        try:
            for f in as_completed(futs, loop=client.loop):
                try:
                    rows = f.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker or task: record, go on
                    rows = [{**s, **error_row(s, exc)} for s in where[f.key]]
                sink(rows)
        except BaseException:
            client.cancel(futs)
            raise
        return f"dask ({client.scheduler.address})"
    finally:
        if own:
            client.close()


# ------------------------------------------------------------------------------- entry
def campaign(problem: Any, sweep: Any = None, *, workers: int | None = None, dask: Any = None,
             out: str | Path | None = None, resume: bool = False, progress: bool = True,
             plots: bool = True) -> CampaignResult:
    """Run a scenario campaign: Monte Carlo / grid verification of a formation controller.

    Parameters
    ----------
    problem : Problem or path
        A loaded problem (or its TOML file) with a ``[network]``; its simulation tables give
        the formation, reference and initial layout.
    sweep : Sweep or dict, optional
        The sweep (default: the problem's ``[campaign]`` section); see :mod:`nisynth.campaigns.sweep`.
    workers : int, optional
        Local processes (default: all cores); ``1`` runs serially in this process.
    dask : str, distributed.Client or cluster, optional
        Run on a Dask distributed cluster instead (scheduler address such as ``"tcp://host:8786"``).
    out : path, optional
        Results folder: ``campaign.csv`` (appended as scenarios finish), ``campaign.json``,
        ``summary.json`` and, with ``plots``, PNG figures.
    resume : bool
        Keep the complete rows already in ``out`` and run only the missing scenarios.
    progress : bool
        Show a tqdm progress bar.
    plots : bool
        With ``out``: write the summary plots (re-simulating the worst scenarios).

    Returns
    -------
    CampaignResult
    """
    prob = _problem(problem)
    sw = _sweep(prob, sweep)
    ctx = make_context(prob, sw)
    specs = expand(sw, ctx.M, list(ctx.controllers), _defaults(prob))
    if resume and out is None:
        raise ArgumentError("resume needs the results folder (out)")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ArgumentError(f"workers must be an integer >= 1, got {workers!r}")
    fp = _fingerprint(prob, sw)
    store = None
    done: dict[str, dict] = {}
    if out is not None:
        store = Store(out, fp, {"problem": prob.name, "campaign": sw.name, "scenarios": len(specs),
                                "sweep": sw.to_dict()})
        if resume:
            done = store.load()
        store.open(done)
    want = {s["id"] for s in specs}
    done = {i: r for i, r in done.items() if i in want}
    todo = [s for s in specs if s["id"] not in done]
    rows: dict[str, dict] = dict(done)
    nw = workers or os.cpu_count() or 1
    from tqdm.auto import tqdm

    bars: list[Any] = []

    def sink(new: list[dict]) -> None:
        if progress and not bars:  # created on the first results, after the workers were forked
            bars.append(tqdm(total=len(specs), initial=len(done), desc=f"campaign {sw.name}", unit="scn",
                             leave=False))
        norm = [_normal(r) for r in new]
        for r in norm:
            rows[r["id"]] = r
        if store is not None:
            store.append(norm)
        for bar in bars:
            bar.update(len(norm))

    t0 = time.perf_counter()
    try:
        if not todo:
            backend = "none (all scenarios already saved)"
        elif dask is not None:
            backend = _run_dask(ctx, todo, dask, sink)
        elif nw == 1 or len(todo) == 1:
            backend = "serial"
            _run_serial(ctx, _chunks(todo, 1), sink)
        else:
            backend = f"local processes ({nw})"
            _run_processes(ctx, _chunks(todo, nw), nw, sink)
    finally:
        for bar in bars:
            bar.close()
        if store is not None:
            store.close()
    elapsed = time.perf_counter() - t0
    ordered = tuple(sorted(rows.values(), key=lambda r: r["index"]))
    res = CampaignResult(name=sw.name, problem=prob.name, rows=ordered, sweep=sw, executed=len(todo),
                         reused=len(done), elapsed=elapsed, backend=backend,
                         out=Path(out) if out is not None else None, context=ctx)
    if out is not None:
        res.save(out, plots=plots)
    return res
