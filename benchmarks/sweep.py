"""Speed of a study: one sweep on 1 and 2 local worker processes and local Dask clusters.

The same 8 runs (``forward`` pushed in 8 directions, a few seconds each) through
:func:`hybrid_walk.studies.sweep` on each executor, side by side in one run: two local
Dask clusters of 2 workers, one with Dask's default settings and one with
:data:`hybrid_walk.studies.DASK_STUDY_CONFIG` (the rounds
alternate the executors, so that the machine's load hits all alike). Each executor is
started and warmed first (its workers have imported the package); the sweep's wall time
then excludes start-up, which is printed apart. The rows must be identical. The local
pools run in this process's own environment (a Dask nanny also sets its workers' variables,
``OMP_NUM_THREADS=1`` and others, in the process that starts it: undone here once the
clusters are up). The CPU column: this process (the schedulers and nannies) and all
processes under it, during the sweep; benchmarks/dask_runs.py breaks a run's time down
inside the workers.

    python benchmarks/sweep.py [--runs 8] [--duration 3] [--rounds 1] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

from hybrid_walk import studies


def _rows(path: Path) -> tuple[list[dict], float]:
    """The rows without their wall times, and those summed (the runs' own cost) [s]."""
    import csv

    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    busy = sum(float(r["wall_time"]) for r in rows)
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows], busy


def _cpu_times() -> dict[int, float]:
    """CPU time [s] of this process (which holds the Dask schedulers and nannies) and of
    every process under it (the workers), by process id."""
    import psutil  # Dask's dependency

    me = psutil.Process()
    times = {}
    for p in [me, *me.children(recursive=True)]:
        try:
            t = p.cpu_times()
        except psutil.NoSuchProcess:
            continue
        times[p.pid] = t.user + t.system
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=8)
    parser.add_argument("--duration", type=float, default=3.0, help="simulated per run [s]")
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    from distributed import LocalCluster

    grid = {"push.direction": [360.0 * k / args.runs for k in range(args.runs)]}
    fixed = {"push.impulse": 15.0, "push.time": 1.0, "run.duration": args.duration}
    import os

    import dask

    env = dict(os.environ)
    start = time.perf_counter()
    options = dict(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1")
    clusters = []
    for config in ({}, studies.DASK_STUDY_CONFIG):
        with dask.config.set(config):
            clusters.append(LocalCluster(**options, dashboard_address=None))
        os.environ.clear()  # each nanny's variables for its own workers only
        os.environ.update(env)
    default, tuned = clusters
    makers = {
        "1 local worker": lambda: studies.LocalExecutor(1),
        "2 local workers": lambda: studies.LocalExecutor(2),
        "Dask, 2 workers": lambda: studies.executor(scheduler=tuned.scheduler_address),
        "Dask, defaults": lambda: studies.executor(scheduler=default.scheduler_address),
    }
    dask_start = (time.perf_counter() - start) / 2
    times: dict[str, list[float]] = {name: [] for name in makers}
    busy: dict[str, list[float]] = {name: [] for name in makers}
    startup: dict[str, list[float]] = {name: [] for name in makers}
    cpu: dict[str, list[float]] = {name: [] for name in makers}
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            for name, make in makers.items():
                t0 = time.perf_counter()
                pool = make()
                warm = {"run.duration": 0.05}
                studies.sweep(
                    "forward", Path(tmp) / f"warm-{r}-{name}", {"sensor.seed": [0, 1]},
                    fixed=warm, pool=pool, progress=False,
                )  # fmt: skip
                t1 = time.perf_counter()
                cpu0 = _cpu_times()
                out = Path(tmp) / f"{r}-{name}"
                studies.sweep("forward", out, grid, fixed=fixed, pool=pool, progress=False)
                t2 = time.perf_counter()
                cpu1 = _cpu_times()
                cpu[name].append(sum(cpu1[p] - cpu0[p] for p in cpu0.keys() & cpu1.keys()))
                pool.close()
                startup[name].append(t1 - t0)
                times[name].append(t2 - t1)
                rows[name], run_time = _rows(out / "results.csv")
                busy[name].append(run_time)
    default.close()
    tuned.close()
    one = statistics.median(times["1 local worker"])
    two = statistics.median(times["2 local workers"])
    dask = statistics.median(times["Dask, 2 workers"])
    plain = statistics.median(times["Dask, defaults"])
    same = all(rows[name] == rows["1 local worker"] for name in makers)
    print(
        f"sweep of {args.runs} runs of {args.duration:g} s (forward, pushed), "
        f"{args.rounds} round(s)"
    )
    print(
        f"{'executor':18s} {'sweep [s]':>10s} {'start-up [s]':>13s} {'speed-up':>9s} "
        f"{'runs, summed [s]':>17s} {'CPU, all [s]':>13s} {'sweeps, each round [s]':>24s}"
    )
    for name in makers:
        t = statistics.median(times[name])
        s = statistics.median(startup[name])
        b = statistics.median(busy[name])
        each = "/".join(f"{x:.1f}" for x in times[name])
        c = statistics.median(cpu[name])
        print(f"{name:18s} {t:10.2f} {s:13.2f} {one / t:9.2f} {b:17.2f} {c:13.2f} {each:>24s}")
    print(f"2 workers / 1 worker: {one / two:.2f} x; Dask / local (2 workers): {dask / two:.3f}")
    print(f"Dask with its defaults / local (2 workers): {plain / two:.3f}")
    local_cpu = statistics.median(cpu["2 local workers"])
    print(
        f"CPU of the sweep, all processes, over local (2 workers): Dask "
        f"{statistics.median(cpu['Dask, 2 workers']) / local_cpu:.3f}, Dask defaults "
        f"{statistics.median(cpu['Dask, defaults']) / local_cpu:.3f}"
    )
    print(f"(Dask cluster start-up {dask_start:.2f} s; rows identical on all four: {same})")
    if args.json:
        figures = {"times": times, "startup": startup, "runs_summed": busy, "cpu": cpu,
                   "speedup": one / two,
                   "dask_over_local": dask / two, "dask_defaults_over_local": plain / two,
                   "identical": same}  # fmt: skip
        args.json.write_text(json.dumps(figures, indent=1))


if __name__ == "__main__":
    main()
