"""Walks under a torque delay, with and without the state predictor (issue 12, latency).

For each walk (``forward``, ``backward``, ``forward-robust``, ``backward-robust`` by default)
and each plant delay ``run.delay`` (5, 10, 20 ms; 0 is today's walk, unchanged), the walk
without compensation and with the controller assuming the plant's delay
(``controller.latency.delay = run.delay``, the ``hybrid_walk.scenarios.ROBUST_LATENCY``
predictor) is run; ``--mismatch`` adds the controller assuming 10 and 30 ms under a
20 ms plant delay; ``--every 2`` runs the controller at 1 kHz (``run.control_every``,
``controller.latency.period``). Printed per walk: outcome and time stood, touch-downs
(clean), the trunk height error (max after 1 s), the tilt, x and y RMS, and the
predictor's wall time per tick next to the rest of the controller's.

``--cost`` instead times the ``forward`` walk with Clarabel at 2 kHz and at 1 kHz
(``run.control_every = 2``, ``controller.latency.period = 0.001``), without delay and
without the predictor (today's), and with the torques 20 ms late and the predictor of 4
and of 1 substeps, side by side (a 0.5 s chunk of each in turn, so that the load of a
shared machine hits all alike): the predictor's and the rest of the controller's cost per
tick, the plant's per step, and the real-time factor (simulated over wall seconds).

    python benchmarks/latency.py [--duration 40] [--workers 2] [--plant sim|mujoco]
                                 [--walks forward,backward] [--delays 0,0.02]
                                 [--mismatch] [--every 2] [--json PATH]
    python benchmarks/latency.py --cost [--duration 10]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from collections import deque
from concurrent.futures import ProcessPoolExecutor

from rows import walk_row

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
    walk, delay, assumed, duration, plant, every = job
    overrides = {}
    if assumed is not None:
        overrides = {
            **ROBUST_LATENCY,
            "controller.latency.delay": str(assumed),
            "controller.latency.period": str(every * 5e-4),  # the plant's dt: 0.5 ms
        }
    overrides |= {
        "run.delay": str(delay),
        "run.duration": str(duration),
        "run.control_every": str(every),
    }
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
        **walk_row(result, f),
        "controller_us": (controller.timing["total"] - controller.timing["predict"]) / ticks * 1e6,
        "predictor_us": (predictor.time / ticks * 1e6) if predictor is not None else 0.0,
        "wall": result.wall_time,
    }


#: ROBUST_LATENCY with the controller at 2 kHz (every plant step).
ROBUST_2KHZ = {**ROBUST_LATENCY, "run.control_every": "1", "controller.latency.period": "0.0005"}
#: (label, control_every, overrides) of the cost figures.
COST_CASES = [
    ("2 kHz, no delay", 1, {}),
    ("2 kHz, 20 ms, 4 substeps", 1, {**ROBUST_2KHZ, "run.delay": "0.02"}),
    (
        "2 kHz, 20 ms, 1 substep",
        1,
        {**ROBUST_2KHZ, "run.delay": "0.02", "controller.latency.substeps": "1"},
    ),
    ("1 kHz, no delay", 2, {"run.control_every": "2"}),
    (
        "1 kHz, 20 ms, 4 substeps",
        2,
        {**ROBUST_LATENCY, "run.delay": "0.02"},
    ),
]


class _Timed:
    """One walk advanced chunk by chunk through the runner's delay line, timed."""

    def __init__(self, every: int, overrides: dict[str, str]) -> None:
        self.s = with_overrides(scenario("forward"), overrides)
        self.controller, self.plant = self.s.build()
        self.every, self.k, self.wall, self.plant_wall = every, 0, 0.0, 0.0
        self.n = self.s.run.delay_steps(self.plant.dt)
        self.fifo: deque = deque(maxlen=self.n + 1)

    def advance(self, steps: int) -> None:
        controller, plant = self.controller, self.plant
        start = time.perf_counter()
        for _ in range(steps):
            if self.k % self.every == 0:
                self.out = controller.compute(plant.t, plant.q, plant.v, plant.corner_force[:, 2])
            self.k += 1
            if not self.fifo:
                self.fifo.extend([self.out.tau] * self.n)
            self.fifo.append(self.out.tau)
            t0 = time.perf_counter()
            plant.step(self.fifo[0])
            self.plant_wall += time.perf_counter() - t0
        self.wall += time.perf_counter() - start

    def figures(self) -> dict:
        timing = self.controller.timing
        ticks = max(timing["ticks"], 1.0)
        predictor = self.controller.predictor
        predict = predictor.time / ticks * 1e6 if predictor is not None else 0.0
        return {
            "predictor_us": predict,
            "controller_us": (timing["total"] - timing["predict"]) / ticks * 1e6,
            "plant_us": self.plant_wall / max(self.k, 1) * 1e6,
            "rtf": self.plant.t / self.wall,
        }


def cost(duration: float) -> list[dict]:
    """The cost figures (COST_CASES), printed side by side."""
    walks = [(label, _Timed(every, o)) for label, every, o in COST_CASES]
    chunk = 1000
    for _ in range(int(round(duration / 5e-4)) // chunk):
        for _, w in walks:
            w.advance(chunk)
    rows = [{"case": label, **w.figures()} for label, w in walks]
    print(
        f"{'case':26s} {'predictor us':>12s} {'rest of ctrl us':>15s} {'plant us':>8s} {'RTF':>5s}"
    )
    for r in rows:
        print(
            f"{r['case']:26s} {r['predictor_us']:12.1f} {r['controller_us']:15.1f} "
            f"{r['plant_us']:8.1f} {r['rtf']:5.2f}"
        )
    return rows


def main() -> None:
    """Run the cases and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--plant", default="sim", choices=("sim", "mujoco"))
    parser.add_argument("--walks", default="forward,backward,forward-robust,backward-robust")
    parser.add_argument("--delays", default="0.005,0.01,0.02")
    parser.add_argument("--mismatch", action="store_true")
    parser.add_argument("--every", type=int, default=1, help="plant steps per control tick")
    # (--every 1: the figures at 2 kHz; ROBUST_LATENCY's own rate is 1 kHz, --every 2)
    parser.add_argument("--json", default=None)
    parser.add_argument("--cost", action="store_true", help="time the predictor instead")
    args = parser.parse_args()
    if args.cost:
        rows = cost(args.duration)
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(rows, fh, indent=1)
        return
    cases = jobs(args.walks.split(","), [float(d) for d in args.delays.split(",")], args.mismatch)
    work = [(*c, args.duration, args.plant, args.every) for c in cases]
    print(
        f"{'walk':16s} {'delay':>5s} {'assumed':>7s} {'outcome':8s} {'stood':>6s} "
        f"{'TD (clean)':>10s} {'dz cm':>5s} {'tilt':>5s} {'x mm':>5s} {'y mm':>5s} "
        f"{'pred us':>7s} {'ctrl us':>7s}",
        flush=True,
    )
    results = []
    with ProcessPoolExecutor(max(args.workers, 1)) as pool:
        for r in pool.map(measure, work):  # printed (and saved) as each one ends, in order
            results.append(r)
            _print_row(r)
            if args.json:
                with open(args.json, "w") as fh:
                    json.dump(results, fh, indent=1)


def _print_row(r: dict) -> None:
    assumed = "-" if r["assumed_delay"] is None else f"{r['assumed_delay'] * 1e3:g} ms"
    print(
        f"{r['walk']:16s} {r['run_delay'] * 1e3:3g} ms {assumed:>7s} {r['outcome']:8s} "
        f"{r['stood']:6.2f} {r['touchdowns']:4d} ({r['clean_steps']:2d}) "
        f"{r['height_error_max'] * 100:5.2f} {r['tilt_max_deg']:5.2f} "
        f"{r['x_rms'] * 1e3:5.1f} {r['y_rms'] * 1e3:5.1f} "
        f"{r['predictor_us']:7.1f} {r['controller_us']:7.1f}",
        flush=True,
    )


if __name__ == "__main__":
    main()
