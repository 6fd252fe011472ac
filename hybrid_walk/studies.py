"""Studies: many walks at once on local processes or a Dask cluster, kept as CSV rows.

- :func:`sweep`: one walk per point of a grid (product of values) and/or a seeded Latin
  hypercube over ranges, each a row of ``DIR/results.csv`` (pandas reads it as is).
  Rows are keyed by a hash of the run's full parameters (:func:`run_key`): a sweep
  started again skips the runs already there; a run that raises is a row with its error.
- :func:`survival`: per push direction and support phase, the largest survived push
  impulse by bisection, the bisections advancing together, a round of runs at a time.
- Executors (:func:`executor`): :class:`LocalExecutor` (worker processes) or
  :class:`DaskExecutor` (``distributed.Client`` at a scheduler's address), behind the
  same two calls, ``submit`` and ``as_completed``. A run is the same whichever runs it.

Top floor, with :mod:`hybrid_walk.scenarios`: the runs are scenarios changed by dotted
names. A run inside a study writes no page and starts no server; with ``keep_logs`` it
writes its log and figures under ``DIR/logs/KEY/``.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import sys
import time
import typing
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import as_completed as _futures_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from hybrid_walk import metrics
from hybrid_walk.mari2 import URDF_PATH
from hybrid_walk.metrics import WalkFigures, walk_figures
from hybrid_walk.scenarios import Scenario, scenario, with_overrides

#: The columns every row has after the swept keys; then the walk figures, then wall_time.
OUTCOME_COLUMNS = ("outcome", "end_time", "reason")
#: The per-touchdown impact figures, as mean and max over the landed steps (the rates and
#: the low-passed peak mean much only with ``run.log_every=1``).
IMPACTS = getattr(metrics, "IMPACT_FIGURES", ("peak_force", "peak_rate", "landing_speed"))
IMPACT_COLUMNS = tuple(f"impact_{name}_{k}" for name in IMPACTS for k in ("mean", "max"))
#: Torque saturation: plant steps with a joint clipped (summed), the largest joint's share.
SATURATION_COLUMNS = ("saturated_steps", "saturated_fraction_max")
ERROR = "error"  # outcome of a run that raised
SURVIVAL_COLUMNS = ("direction_deg", "phase", "survived_impulse", "fell_impulse")


def figure_columns() -> tuple[str, ...]:
    """The scalar figures of :class:`~hybrid_walk.metrics.WalkFigures`, impacts, saturation."""
    hints = typing.get_type_hints(WalkFigures)
    scalars = tuple(
        f.name
        for f in dataclasses.fields(WalkFigures)
        if hints[f.name] in (int, float, bool) and f.name != "duration"
    )
    return scalars + IMPACT_COLUMNS + SATURATION_COLUMNS


# -- one run -------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunSpec:
    """One run of a study: a scenario by name and its dotted-name overrides."""

    scenario: str
    overrides: tuple[tuple[str, str], ...]
    logs: str | None = None  # directory to keep the log and figures in (None: none)

    def build(self) -> Scenario:
        """The scenario of this run (raises on a bad key or value)."""
        return with_overrides(scenario(self.scenario), dict(self.overrides))


def run_key(s: Scenario) -> str:
    """Hash of a run's full parameters (every field of the scenario, its name included).

    The committed URDF's path counts by its name in the repository, not where this
    checkout is, so that keys are the same on every machine.
    """
    text = json.dumps(dataclasses.asdict(s), sort_keys=True, default=str)
    text = text.replace(json.dumps(str(URDF_PATH))[1:-1], "robots/mari2.urdf")
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Run ``spec`` and return its row; a run that raises returns a row with its error."""
    start = time.perf_counter()
    row: dict[str, Any] = dict(spec.overrides)
    try:
        s = spec.build()
        row["key"] = run_key(s)
        result = s.execute()
        figures = walk_figures(result.log, s.direction)
        row.update(_figures_row(figures))
        row.update(
            outcome=result.outcome,
            end_time=float(result.log.meta.get("sim_time", figures.duration)),
            reason="" if result.ok else result.message,
        )
        if spec.logs is not None:
            folder = Path(spec.logs) / row["key"]
            result.log.save(folder / "log.npz")
            text = json.dumps(figures.as_dict(), indent=1, default=_plain)
            (folder / "figures.json").write_text(text)
    except Exception as exc:  # noqa: BLE001 - a failing run is a row, never a lost study
        row.update(outcome=ERROR, end_time="", reason=f"{type(exc).__name__}: {exc}")
    row["wall_time"] = time.perf_counter() - start
    return row


def _figures_row(f: WalkFigures) -> dict[str, Any]:
    row: dict[str, Any] = {name: getattr(f, name) for name in figure_columns() if hasattr(f, name)}
    landed = [s for s in f.steps if s.touchdown is not None and s.contact is not None]
    for name in IMPACTS:
        values = [v for v in (getattr(s, name, None) for s in landed) if v is not None]
        values = [v for v in values if math.isfinite(v)]
        row[f"impact_{name}_mean"] = float(np.mean(values)) if values else ""
        row[f"impact_{name}_max"] = float(np.max(values)) if values else ""
    clipped = getattr(f, "saturated_steps", {}) or {}
    share = getattr(f, "saturated_fraction", {}) or {}
    row["saturated_steps"] = int(sum(clipped.values()))
    row["saturated_fraction_max"] = float(max(share.values(), default=0.0))
    return {k: _plain(v) for k, v in row.items()}


def _plain(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, (bool, int, float, str)):
        return x
    return str(x)


# -- executors -----------------------------------------------------------------------------
class Executor(Protocol):
    """Runs functions of one argument somewhere; the study's only view of a cluster."""

    def submit(self, fn: Callable[[Any], Any], arg: Any) -> Any:
        """Start ``fn(arg)``; returns a future (``.result()``)."""
        ...

    def as_completed(self, futures: Iterable[Any]) -> Iterator[Any]:
        """The futures as they finish."""
        ...

    def close(self) -> None:
        """Release the workers (those this executor started)."""
        ...


class LocalExecutor:
    """Worker processes on this machine (``forkserver``: no state inherited by a fork)."""

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or os.cpu_count() or 1
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
        self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=context)

    def submit(self, fn: Callable[[Any], Any], arg: Any) -> Any:
        """Start ``fn(arg)`` in a worker process."""
        return self._pool.submit(fn, arg)

    def as_completed(self, futures: Iterable[Any]) -> Iterator[Any]:
        """:func:`concurrent.futures.as_completed`."""
        return _futures_completed(list(futures))

    def close(self) -> None:
        """Stop the worker processes."""
        self._pool.shutdown(cancel_futures=True)

    def __repr__(self) -> str:
        return f"{self.workers} local worker process{'es' if self.workers > 1 else ''}"


#: Dask settings for a walking study's cluster (``dask.config.set(DASK_STUDY_CONFIG)``
#: before a ``LocalCluster``, or ``examples/dask-study.yaml`` through ``DASK_CONFIG`` for
#: ``dask scheduler`` and ``dask worker``, see the README). A run is one Python thread
#: holding the GIL for seconds; every wake-up of the worker's other threads takes the GIL
#: from it (after ``sys.getswitchinterval()``, 5 ms) and, on a loaded machine, costs it a
#: trip through the OS run queue to get it back. So: the event loop's health check
#: (``admin.tick.interval``, Dask's 20 ms: 50 wake-ups a second, most of the worker's
#: GIL hand-overs, benchmarks/dask_runs.py) every 1 s, the memory checks for spilling and
#: pausing (``worker.memory.monitor-interval``, 100 ms) every 1 s, the system monitor
#: (CPU, memory, network for the dashboard, 500 ms) every 2 s, and Dask's statistical
#: profiler (a stack sample every 10 ms) off. The scheduler hands each worker thread one
#: run at a time (``worker-saturation`` 1.0; Dask's 1.1 rounds up to two per
#: single-threaded worker, so that runs of unequal length, walks that fall early, queue
#: behind one another), and the allocator trim threshold that Dask's nanny sets for its
#: workers (``MALLOC_TRIM_THRESHOLD_=65536``) is unset, leaving glibc's adaptive one.
DASK_STUDY_CONFIG: dict[str, Any] = {
    "distributed.scheduler.worker-saturation": 1.0,
    "distributed.worker.profile.enabled": False,
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
}


class DaskExecutor:
    """A Dask distributed cluster: ``distributed.Client`` at the scheduler's ``address``."""

    def __init__(self, address: str) -> None:
        try:
            from distributed import Client
        except ImportError as exc:  # pragma: no cover - the cluster extra
            raise ValueError("--scheduler needs Dask: pip install 'hybrid-walk[cluster]'") from exc
        self.address = address
        try:
            self.client = Client(address, timeout="20s")
        except OSError as exc:
            raise ValueError(f"no Dask scheduler at {address}: {exc}") from exc

    def submit(self, fn: Callable[[Any], Any], arg: Any) -> Any:
        """Start ``fn(arg)`` on a worker (``pure=False``: every submission runs)."""
        return self.client.submit(fn, arg, pure=False)

    def as_completed(self, futures: Iterable[Any]) -> Iterator[Any]:
        """:func:`distributed.as_completed`."""
        from distributed import as_completed

        return iter(as_completed(list(futures)))

    def close(self) -> None:
        """Disconnect (the cluster keeps running)."""
        self.client.close()

    def __repr__(self) -> str:
        workers = len(self.client.scheduler_info().get("workers", {}))
        return f"Dask cluster at {self.address} ({workers} workers)"


class InlineExecutor:
    """In this process, one after the other (``workers = 0``: for debugging)."""

    class _Done:
        def __init__(self, fn: Callable[[Any], Any], arg: Any) -> None:
            self.fn, self.arg = fn, arg

        def result(self) -> Any:
            return self.fn(self.arg)

    def submit(self, fn: Callable[[Any], Any], arg: Any) -> Any:
        """Defer ``fn(arg)`` to ``result()``."""
        return self._Done(fn, arg)

    def as_completed(self, futures: Iterable[Any]) -> Iterator[Any]:
        """The futures in order."""
        return iter(list(futures))

    def close(self) -> None:
        """Nothing to release."""

    def __repr__(self) -> str:
        return "this process"


def executor(workers: int | None = None, scheduler: str | None = None) -> Executor:
    """A Dask executor if ``scheduler`` is given, else ``workers`` local processes."""
    if scheduler:
        return DaskExecutor(scheduler)
    if workers is not None and workers < 0:
        raise ValueError(f"--workers must be >= 0, got {workers}")
    return InlineExecutor() if workers == 0 else LocalExecutor(workers)


def map_unordered(
    pool: Executor, fn: Callable[[Any], Any], args: Sequence[Any]
) -> Iterator[tuple[int, Any, BaseException | None]]:
    """``(index, fn(args[index]), None)`` as they finish, or ``(index, None, error)``."""
    futures = {pool.submit(fn, arg): i for i, arg in enumerate(args)}
    for future in pool.as_completed(futures):
        try:
            yield futures[future], future.result(), None
        except Exception as exc:  # noqa: BLE001 - a lost worker is the run's error
            yield futures[future], None, exc


# -- the rows on disk ----------------------------------------------------------------------
class ResultStore:
    """``results.csv``: rows by key, appended as they come, rewritten in order at the end."""

    def __init__(self, path: Path, columns: Sequence[str]) -> None:
        self.path = Path(path)
        self.columns = list(columns)
        self.rows: dict[str, dict[str, Any]] = {}
        if self.path.is_file() and self.path.stat().st_size:
            with self.path.open(newline="") as f:
                for row in csv.DictReader(f):
                    if row.get("key"):
                        self.rows[row["key"]] = row
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._write(list(self.rows.values()))  # the header of this study
        self._file = self.path.open("a", newline="")
        self._writer = csv.DictWriter(self._file, self.columns, extrasaction="ignore")

    def add(self, row: dict[str, Any]) -> None:
        """Append a row, on disk at once."""
        self.rows[row["key"]] = row
        self._writer.writerow(row)
        self._file.flush()

    def finish(self, order: Sequence[str]) -> list[dict[str, Any]]:
        """Rewrite the file: the study's rows in ``order``, then any others found there."""
        self._file.close()
        ordered = [self.rows[k] for k in order if k in self.rows]
        rest = [row for k, row in self.rows.items() if k not in set(order)]
        self._write(ordered + rest)
        return ordered

    def _write(self, rows: list[dict[str, Any]]) -> None:
        tmp = self.path.with_suffix(".csv.tmp")
        with tmp.open("w", newline="") as f:
            writer = csv.DictWriter(f, self.columns, extrasaction="ignore")
            writer.writeheader()
            writer.writerows(rows)
        tmp.replace(self.path)


def run_all(
    specs: Sequence[RunSpec],
    pool: Executor,
    store: ResultStore,
    progress: bool = True,
    label: str = "runs",
    bar: Any = None,
) -> list[dict[str, Any]]:
    """Run the specs not in ``store`` yet (by key) on ``pool``; rows in the specs' order.

    ``bar``: a progress bar (tqdm) to go on with, else one of this call's own.
    """
    keys = [run_key(spec.build()) for spec in specs]
    todo: dict[str, RunSpec] = {}
    for key, spec in zip(keys, specs, strict=True):
        if key not in store.rows and key not in todo:
            todo[key] = spec
    failed = sum(store.rows[k]["outcome"] == ERROR for k in set(keys) if k in store.rows)
    own_bar = bar is None
    if bar is None:
        bar = _bar(len(set(keys)), len(set(keys)) - len(todo), label, progress)
    else:
        bar.update(len(set(keys)) - len(todo))
        failed += getattr(bar, "failed", 0)
    bar.set_postfix_str(f"failed {failed}")
    items = list(todo.items())
    for i, row, exc in map_unordered(pool, run_one, [spec for _, spec in items]):
        key, spec = items[i]
        if exc is not None:
            row = dict(spec.overrides)
            row.update(outcome=ERROR, end_time="", reason=f"{type(exc).__name__}: {exc}")
        row["key"] = key
        store.add(row)
        failed += row["outcome"] == ERROR
        bar.update(1)
        bar.set_postfix_str(f"failed {failed}")
    if own_bar:
        bar.close()
    else:
        bar.failed = failed
    return [store.rows[k] for k in keys]


def _bar(total: int, done: int, label: str, show: bool) -> Any:
    from tqdm import tqdm

    return tqdm(
        total=total, initial=done, unit="run", desc=label, disable=not show, file=sys.stderr
    )


# -- sweeps --------------------------------------------------------------------------------
def grid_points(grid: dict[str, Sequence[Any]]) -> list[dict[str, str]]:
    """The product of the grids, the last key varying fastest."""
    if not grid:
        return [{}]
    keys = list(grid)
    values = [[_text(v) for v in grid[k]] for k in keys]
    for key, vals in zip(keys, values, strict=True):
        if not vals:
            raise ValueError(f"--grid {key} has no values")
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*values)]


def latin_hypercube(
    ranges: dict[str, tuple[float, float]], samples: int, seed: int, base: Scenario
) -> list[dict[str, str]]:
    """``samples`` points of a seeded Latin hypercube over ``ranges`` (integers rounded)."""
    if not ranges:
        return [{}]
    if samples < 1:
        raise ValueError(f"--samples must be >= 1 with --range, got {samples}")
    from scipy.stats import qmc

    try:
        sampler = qmc.LatinHypercube(d=len(ranges), rng=np.random.default_rng(seed))
    except TypeError:  # scipy < 1.15
        sampler = qmc.LatinHypercube(d=len(ranges), seed=seed)
    lo = np.array([r[0] for r in ranges.values()], dtype=float)
    hi = np.array([r[1] for r in ranges.values()], dtype=float)
    if np.any(hi < lo):
        raise ValueError(f"--range needs LO <= HI: {ranges}")
    points = qmc.scale(sampler.random(samples), lo, hi) if np.any(hi > lo) else None
    rows = []
    for k in range(samples):
        row = {}
        for j, key in enumerate(ranges):
            value = lo[j] if points is None else points[k, j]
            whole = isinstance(_current(base, key), int)
            row[key] = str(int(round(value))) if whole else repr(float(value))
        rows.append(row)
    return rows


def _current(obj: Any, key: str) -> Any:
    for name in key.split("."):
        obj = getattr(obj, name)
    return obj


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return ",".join(_text(v) for v in value)
    return str(value)


@dataclass
class SweepResult:
    """The rows of a sweep, in its order, and where they are."""

    rows: list[dict[str, Any]]
    path: Path
    swept: list[str]


def sweep(
    name: str,
    out: Path,
    grid: dict[str, Sequence[Any]] | None = None,
    ranges: dict[str, tuple[float, float]] | None = None,
    samples: int = 0,
    seed: int = 0,
    fixed: dict[str, Any] | None = None,
    pool: Executor | None = None,
    keep_logs: bool = False,
    progress: bool = True,
) -> SweepResult:
    """Walk ``name`` at every point of ``grid`` x Latin hypercube of ``ranges``.

    ``fixed`` dotted-name values apply to every run (``run.duration`` among them). Writes
    ``out/results.csv``: a column per swept key, then ``key``, ``outcome``, ``end_time``,
    ``reason``, the walk figures and ``wall_time``; runs already in it are not redone.

    Raises:
        KeyError, ValueError: a bad key or value, before any run.
    """
    grid, ranges, fixed = dict(grid or {}), dict(ranges or {}), dict(fixed or {})
    base = with_overrides(scenario(name), {k: _text(v) for k, v in fixed.items()})
    points = [
        {**a, **b} for a in grid_points(grid) for b in latin_hypercube(ranges, samples, seed, base)
    ]
    swept = [*grid, *ranges]
    fixed_text = {k: _text(v) for k, v in fixed.items() if k not in swept}
    logs = str(Path(out) / "logs") if keep_logs else None
    specs = [RunSpec(name, tuple({**fixed_text, **p}.items()), logs) for p in points]
    columns = [*swept, "key", *OUTCOME_COLUMNS, *figure_columns(), "wall_time"]
    store = ResultStore(Path(out) / "results.csv", columns)
    own = pool is None
    pool = executor() if own else pool
    try:
        run_all(specs, pool, store, progress, label=f"sweep {name}")
    finally:
        if own:
            pool.close()
    keys = [run_key(spec.build()) for spec in specs]
    rows = store.finish(keys)
    by_key = {row["key"]: row for row in rows}
    return SweepResult([by_key[k] for k in keys], store.path, swept)


# -- survival ------------------------------------------------------------------------------
def push_start(spec: RunSpec) -> float:
    """Start [s] of ``spec``'s push, its phase resolved (one unpushed walk, see resolved)."""
    push = spec.build().resolved().push
    assert push.time is not None
    return push.time


@dataclass
class _Bisection:
    direction: float
    phase: str
    start: float  # push start [s]
    lo: float = 0.0  # survived [N s]
    hi: float = math.nan  # fell [N s] (nan: not yet)
    runs: int = 0


def survival(
    name: str,
    out: Path,
    directions: Sequence[float] = (0.0, 90.0, 180.0, 270.0),
    phases: Sequence[str] = ("single", "double"),
    max_impulse: float = 80.0,
    tolerance: float = 2.5,
    horizon: float = 4.0,
    stance: str = "left",
    step: int = 1,
    fixed: dict[str, Any] | None = None,
    pool: Executor | None = None,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """The largest survived push impulse per direction and phase, by bisection.

    A push of ``push.duration`` (0.1 s) at the trunk's centre of mass, centred on the
    middle of the ``step``-th support of each phase (single supports: ``stance``'s), is
    survived if the walk goes on to ``horizon`` seconds after the push ends (outcome
    ``ok``). Starting from [0, ``max_impulse``], each bisection halves its interval until
    it is at most ``tolerance`` [N s]. Writes ``out/survival.csv`` (direction_deg, phase,
    survived_impulse, fell_impulse (blank if ``max_impulse`` was survived), push_time,
    runs) and every run as a row of ``out/runs.csv`` (resumable, as a sweep).
    """
    if not (max_impulse > 0.0 and tolerance > 0.0 and horizon > 0.0):
        raise ValueError("max impulse, tolerance and horizon must be > 0")
    for phase in phases:
        if phase not in ("single", "double"):
            raise ValueError(f"phases are 'single' and 'double', got {phase!r}")
    fixed = {k: _text(v) for k, v in (fixed or {}).items()}
    with_overrides(scenario(name), fixed)  # bad keys now, before any run
    own = pool is None
    pool = executor() if own else pool
    swept = ["push.direction", "push.impulse", "push.time", "run.duration"]
    columns = [*swept, "key", *OUTCOME_COLUMNS, *figure_columns(), "wall_time"]
    store = ResultStore(Path(out) / "runs.csv", columns)
    try:
        starts = {}
        timing = []
        for phase in phases:
            push = {"push.impulse": "1", "push.phase": phase, "push.step": str(step)}
            if phase == "single":
                push["push.stance"] = stance
            timing.append(RunSpec(name, tuple({**fixed, **push}.items())))
        for i, start, exc in map_unordered(pool, push_start, timing):
            if exc is not None:
                raise ValueError(f"no {phases[i]} support to push in: {exc}") from exc
            starts[phases[i]] = start
        duration = float(with_overrides(scenario(name), fixed).push.duration)
        states = [_Bisection(d, p, starts[p]) for p in phases for d in directions]
        rounds = 1 + max(0, math.ceil(math.log2(max_impulse / tolerance)))
        bar = _bar(len(states) * rounds, 0, "survival runs (at most)", progress)
        first = True
        while True:
            active = [b for b in states if first or b.hi - b.lo > tolerance]
            if not active:
                break
            specs = []
            for b in active:
                impulse = max_impulse if first else 0.5 * (b.lo + b.hi)
                run = {
                    "push.impulse": repr(float(impulse)),
                    "push.direction": repr(float(b.direction)),
                    "push.time": repr(b.start),
                    "run.duration": repr(b.start + duration + horizon),
                }
                specs.append((b, impulse, RunSpec(name, tuple({**fixed, **run}.items()))))
            rows = run_all([s for *_, s in specs], pool, store, progress, bar=bar)
            for (b, impulse, _), row in zip(specs, rows, strict=True):
                b.runs += 1
                if row["outcome"] == "ok":
                    b.lo = impulse
                    if first:
                        b.hi = b.lo  # the largest tried was survived: done
                        bar.total -= rounds - 1
                else:
                    b.hi = impulse
            first = False
        bar.close()
    finally:
        if own:
            pool.close()
    found = []
    for b in states:
        survived_all = b.hi == b.lo == max_impulse
        found.append(
            {
                "direction_deg": b.direction,
                "phase": b.phase,
                "survived_impulse": b.lo,
                "fell_impulse": "" if survived_all else b.hi,
                "push_time": b.start,
                "runs": b.runs,
            }
        )
    path = Path(out) / "survival.csv"
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, [*SURVIVAL_COLUMNS, "push_time", "runs"])
        writer.writeheader()
        writer.writerows(found)
    store.finish([])
    return found
