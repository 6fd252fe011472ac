"""Inside a run: the same 8 runs on 2 local worker processes and 2 Dask workers, per run.

Where the Dask path's time goes, with figures the machine's load does not swamp: for each
run, its thread's own CPU time, its time off the CPU (wall minus CPU: waiting for a core
or for the GIL), the CPU of the worker's other threads meanwhile (Dask's event loop), and
the run thread's voluntary context switches (``getrusage(RUSAGE_THREAD)``; in a run, which
does no I/O, these are GIL hand-overs to the worker's other threads). Executors: local
worker processes, a Dask ``LocalCluster`` with Dask's defaults and one with
:data:`hybrid_walk.studies.DASK_STUDY_CONFIG`; the rounds alternate them. Linux only.

    python benchmarks/dask_runs.py [--duration 3] [--rounds 3]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import threading
import time

from hybrid_walk import studies


def measured_run(spec: studies.RunSpec) -> dict[str, float]:
    """Run ``spec`` (:func:`~hybrid_walk.studies.run_one`) and time it from its own thread."""
    r0 = resource.getrusage(resource.RUSAGE_THREAD)
    t0, c0, p0 = time.perf_counter(), time.thread_time(), time.process_time()
    row = studies.run_one(spec)
    t1, c1, p1 = time.perf_counter(), time.thread_time(), time.process_time()
    r1 = resource.getrusage(resource.RUSAGE_THREAD)
    return {
        "wall": t1 - t0,
        "cpu": c1 - c0,
        "off_cpu": (t1 - t0) - (c1 - c0),
        "other_threads_cpu": (p1 - p0) - (c1 - c0),
        "gil_handovers": r1.ru_nvcsw - r0.ru_nvcsw,
        "preempted": r1.ru_nivcsw - r0.ru_nivcsw,
        "main_thread": threading.current_thread() is threading.main_thread(),
        "ok": row["outcome"] != studies.ERROR,
    }


def _specs(n: int, duration: float) -> list[studies.RunSpec]:
    fixed = (("push.impulse", "15"), ("push.time", "1.0"), ("run.duration", f"{duration:g}"))
    return [
        studies.RunSpec("forward", (("push.direction", f"{360.0 * k / n:g}"), *fixed))
        for k in range(n)
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=8)
    parser.add_argument("--duration", type=float, default=3.0, help="simulated per run [s]")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    import dask
    from distributed import LocalCluster

    env = dict(os.environ)
    pools: dict[str, studies.Executor] = {"2 local workers": studies.LocalExecutor(2)}
    clusters = []
    for name, config in (("Dask, defaults", {}), ("Dask, study config", studies.DASK_STUDY_CONFIG)):
        with dask.config.set(config):
            cluster = LocalCluster(
                n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
            )
        os.environ.clear()  # the nanny sets its workers' variables here too: not for the rest
        os.environ.update(env)
        clusters.append(cluster)
        pools[name] = studies.executor(scheduler=cluster.scheduler_address)
    for pool in pools.values():  # warm: every worker has imported the package
        list(pool.as_completed([pool.submit(measured_run, s) for s in _specs(4, 0.05)]))
    runs: dict[str, list[dict[str, float]]] = {name: [] for name in pools}
    sweeps: dict[str, list[float]] = {name: [] for name in pools}
    for _ in range(args.rounds):
        for name, pool in pools.items():
            t0 = time.perf_counter()
            futures = [pool.submit(measured_run, s) for s in _specs(args.runs, args.duration)]
            runs[name] += [f.result() for f in pool.as_completed(futures)]
            sweeps[name].append(time.perf_counter() - t0)
    for pool in pools.values():
        pool.close()
    for cluster in clusters:
        cluster.close()
    print(
        f"{args.runs} runs of {args.duration:g} s on 2 workers, {args.rounds} round(s); "
        "medians over runs [s], GIL hand-overs and preemptions per run"
    )
    columns = ("wall", "cpu", "off_cpu", "other_threads_cpu", "gil_handovers", "preempted")
    print(f"{'executor':20s} {'sweeps [s]':>22s} " + " ".join(f"{c:>17s}" for c in columns))
    for name, rows in runs.items():
        spread = "/".join(f"{t:.1f}" for t in sweeps[name])
        figures = " ".join(f"{statistics.median(r[c] for r in rows):17.3f}" for c in columns)
        print(f"{name:20s} {spread:>22s} {figures}")
    base = statistics.median(r["cpu"] for r in runs["2 local workers"])
    for name, rows in runs.items():
        cpu = statistics.median(r["cpu"] for r in rows)
        print(
            f"{name}: run CPU / local {cpu / base:.3f}; all runs ok: {all(r['ok'] for r in rows)}"
        )


if __name__ == "__main__":
    main()
