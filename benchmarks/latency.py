"""Walks under a torque delay, with and without the state predictor (issue 12, latency).

For each walk (``forward``, ``backward``, ``forward-robust``, ``backward-robust`` by default)
and each plant delay ``run.delay`` (0, 5, 10, 20 ms), the walk without compensation and with
the controller assuming the plant's delay (``controller.latency.delay = run.delay``, the
``hybrid_walk.scenarios.ROBUST_LATENCY`` predictor) is run; ``--mismatch`` adds the
controller assuming 10 and 30 ms under a 20 ms plant delay. Printed per walk: outcome and
time stood, touch-downs (clean), the trunk height error (max after 1 s), the tilt, x and y
RMS, and the predictor's wall time per tick next to the rest of the controller's.

    python benchmarks/latency.py [--duration 40] [--workers 2] [--plant sim|mujoco]
                                 [--walks forward,backward] [--delays 0,0.02]
                                 [--mismatch] [--json PATH]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from hybrid_walk.metrics import walk_figures
from hybrid_walk.runner import run
from hybrid_walk.scenarios import ROBUST_LATENCY, scenario, with_overrides


def jobs(walks: list[str], delays: list[float], mismatch: bool) -> list[tuple]:
    """(walk, plant delay, assumed delay or None) for every case."""
    out = []
    for walk in walks:
        for d in delays:
            out.append((walk, d, None))
            if d > 0:
                out.append((walk, d, d))
        if mismatch:
            out += [(walk, 0.02, 0.01), (walk, 0.02, 0.03)]
    return out


def measure(job: tuple) -> dict:
    """Run one walk and measure it."""
    walk, delay, assumed, duration, plant = job
    overrides = {"run.delay": str(delay), "run.duration": str(duration)}
    if assumed is not None:
        overrides |= {**ROBUST_LATENCY, "controller.latency.delay": str(assumed)}
    s = dataclasses.replace(with_overrides(scenario(walk), overrides), plant=plant)
    controller, plant_ = s.build()
    result = run(controller, plant_, s.run, sensor=s.contact_sensor())
    f = walk_figures(result.log, s.direction)
    ticks = max(controller.timing["ticks"], 1.0)
    predictor = controller.predictor
    return {
        "walk": walk,
        "plant": plant,
        "run_delay": delay,
        "assumed_delay": assumed,
        "outcome": result.outcome,
        "message": result.message,
        "stood": f.duration,
        "touchdowns": f.touchdowns,
        "clean_steps": f.clean_steps,
        "height_error_max": f.height_error_max,
        "tilt_max_deg": float(np.degrees(f.tilt_max)),
        "x_rms": f.x_rms,
        "y_rms": f.y_rms,
        "controller_us": controller.timing["total"] / ticks * 1e6,
        "predictor_us": (predictor.time / ticks * 1e6) if predictor is not None else 0.0,
        "wall": result.wall_time,
    }


def main() -> None:
    """Run the cases and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--plant", default="sim", choices=("sim", "mujoco"))
    parser.add_argument("--walks", default="forward,backward,forward-robust,backward-robust")
    parser.add_argument("--delays", default="0,0.005,0.01,0.02")
    parser.add_argument("--mismatch", action="store_true")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    cases = jobs(args.walks.split(","), [float(d) for d in args.delays.split(",")], args.mismatch)
    work = [(*c, args.duration, args.plant) for c in cases]
    if args.workers > 1:
        with ProcessPoolExecutor(args.workers) as pool:
            results = list(pool.map(measure, work))
    else:
        results = [measure(w) for w in work]
    print(
        f"{'walk':16s} {'delay':>5s} {'assumed':>7s} {'outcome':8s} {'stood':>6s} "
        f"{'TD (clean)':>10s} {'dz cm':>5s} {'tilt':>5s} {'x mm':>5s} {'y mm':>5s} "
        f"{'pred us':>7s} {'ctrl us':>7s}"
    )
    for r in results:
        assumed = "-" if r["assumed_delay"] is None else f"{r['assumed_delay'] * 1e3:g} ms"
        print(
            f"{r['walk']:16s} {r['run_delay'] * 1e3:3g} ms {assumed:>7s} {r['outcome']:8s} "
            f"{r['stood']:6.2f} {r['touchdowns']:4d} ({r['clean_steps']:2d}) "
            f"{r['height_error_max'] * 100:5.2f} {r['tilt_max_deg']:5.2f} "
            f"{r['x_rms'] * 1e3:5.1f} {r['y_rms'] * 1e3:5.1f} "
            f"{r['predictor_us']:7.1f} {r['controller_us']:7.1f}"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)


if __name__ == "__main__":
    main()
