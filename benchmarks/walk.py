"""Closed-loop cost of the forward walk: per-tick split and real-time factor, per QP solver.

Runs the ``forward`` scenario with Clarabel and with the fastest other installed qpsolvers
backend (picked by a short trial of each), side by side in one process (a chunk of each walk
in turn, so that the load of a shared machine hits all alike), with the controller
every plant step (2 kHz) and every other one (1 kHz, ``--every``), and prints:
the per-tick cost of the model terms, the QP build, the QP solve, the swing law, the rest
of the controller, and the plant step (medians over chunks of ticks), and the real-time
factor (simulated seconds per wall second). ``--json PATH`` writes the figures.
``--scenarios A,B,...`` instead runs those walks side by side with Clarabel, each at its
preset's rate (``NAME@1``: every plant step, 2 kHz; ``NAME@2``: every other step, 1 kHz):
the controller's cost of each preset against the others' (issue 12's tick budget).

    python benchmarks/walk.py [--duration 40] [--json walk.json] [--scenarios forward,...]
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np
import qpsolvers

from hybrid_walk.runner import check_fall
from hybrid_walk.scenarios import scenario, with_overrides

PARTS = ("model", "qp_build", "qp_solve", "swing", "predict", "controller_rest", "plant", "tick")
CANDIDATES = ("daqp", "quadprog", "proxqp", "piqp", "osqp", "highs", "cvxopt", "ecos", "scs")


class TimedWalk:
    """A walk with one QP solver, advanced chunk by chunk, its costs recorded."""

    def __init__(self, solver: str, every: int | None = 1, name: str = "forward") -> None:
        """``every``: the controller every so many plant steps; None: the preset's own."""
        self.solver, self.name = solver, name
        overrides = {"controller.qp.solver": solver}
        if every is not None:
            overrides["run.control_every"] = str(every)
        self.scenario = with_overrides(scenario(name), overrides)
        self.every = self.scenario.run.control_every
        self.controller, self.plant = self.scenario.build()
        self.samples: dict[str, list[float]] = {p: [] for p in PARTS}
        self.wall, self.k, self.outcome = 0.0, 0, "ok"

    def advance(self, steps: int) -> None:
        """Run ``steps`` plant steps (one chunk) unless the walk has ended."""
        if self.outcome != "ok":
            return
        controller, plant, every = self.controller, self.plant, self.every
        last, plant_time = dict(controller.timing), 0.0
        start = time.perf_counter()
        for _ in range(steps):
            if self.k % every == 0:
                self.out = controller.compute(plant.t, plant.q, plant.v, plant.corner_force[:, 2])
            self.k += 1
            t0 = time.perf_counter()
            plant.step(self.out.tau)
            plant_time += time.perf_counter() - t0
            try:
                check_fall(plant.t, plant.q, self.scenario.run)
            except RuntimeError as exc:
                self.outcome = str(exc)
                break
        elapsed = time.perf_counter() - start
        self.wall += elapsed
        if self.outcome != "ok":
            return
        timing = controller.timing
        per = {key: (timing[key] - last[key]) / steps * 1e6 for key in timing if key != "ticks"}
        parts = ("model", "qp_build", "qp_solve", "swing", "predict")
        for part in parts:
            self.samples[part].append(per[part])
        rest = per["total"] - sum(per[part] for part in parts)
        self.samples["controller_rest"].append(rest)
        self.samples["plant"].append(plant_time / steps * 1e6)
        self.samples["tick"].append(elapsed / steps * 1e6)

    def figures(self) -> dict:
        """Real-time factors and per-chunk medians of each part [us per plant step]."""
        dt, ticks = self.plant.dt, self.samples["tick"]
        return {
            "scenario": self.name,
            "solver": self.solver,
            "control_every": self.every,
            "control_rate_hz": 1.0 / (self.every * dt),
            "dt": dt,
            "simulated": self.plant.t,
            "wall": self.wall,
            "rtf": self.plant.t / self.wall,
            # Robust to the bursts of a shared machine: dt over the median tick.
            "rtf_median_tick": dt * 1e6 / float(np.median(ticks)) if ticks else float("nan"),
            "outcome": self.outcome,
            "per_tick_us": {
                p: float(np.median(v)) if v else float("nan") for p, v in self.samples.items()
            },
        }


def timed_walks(
    configs: list[tuple[str, int]], duration: float, chunk: int = 2000, names: list[str] = ()
) -> list[dict]:
    """Walks (solver, control_every) run side by side: one chunk of each in turn.

    Interleaving puts the walks under the same load of the shared machine, so that
    their ratios hold even when the absolute figures drift. ``names``: the scenarios
    (``forward`` for each if empty).
    """
    names = list(names) or ["forward"] * len(configs)
    walks = [
        TimedWalk(solver, every, name) for (solver, every), name in zip(configs, names, strict=True)
    ]
    steps = int(round(duration / walks[0].plant.dt))
    for first in range(0, steps, chunk):
        for walk in walks:
            walk.advance(min(chunk, steps - first))
    return [walk.figures() for walk in walks]


def rtf_bounds(run: dict, target: float = 10.0) -> dict[str, float]:
    """What the plant step alone allows: its RTF ceiling, and the controller's budget at target."""
    per, dt = run["per_tick_us"], run["dt"]
    controller = per["model"] + per["qp_build"] + per["qp_solve"] + per["swing"]
    return {
        "plant_only_rtf": dt * 1e6 / per["plant"],
        "controller_budget_us": dt * 1e6 / target - per["plant"],
        "controller_us": controller + per["controller_rest"],
    }


def fastest_backend(trial: float) -> tuple[str, dict[str, float]]:
    """The qpsolvers backend (other than Clarabel) with the best trial real-time factor.

    Ranked by the median-tick factor: a burst of the shared machine during one short
    trial would otherwise pick the wrong backend.
    """
    rtf = {}
    for name in CANDIDATES:
        if name in qpsolvers.available_solvers:
            try:
                rtf[name] = timed_walks([(name, 1)], trial, chunk=500)[0]["rtf_median_tick"]
            except Exception as exc:  # noqa: BLE001 - a backend that fails is not a candidate
                print(f"  {name}: failed ({type(exc).__name__}: {exc})")
    if not rtf:
        raise SystemExit(
            "no qpsolvers backend besides Clarabel is installed (pip install .[bench])"
        )
    return max(rtf, key=rtf.__getitem__), rtf


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=40.0, help="walk length [s]")
    parser.add_argument("--trial", type=float, default=1.5, help="trial per backend [s]")
    parser.add_argument("--json", type=Path, help="write the figures here")
    parser.add_argument(
        "--every", default="1,2", help="controller every N plant steps, comma-separated"
    )
    parser.add_argument("--scenarios", help="compare these walks (Clarabel, every step)")
    args = parser.parse_args()
    if args.scenarios:
        compare(args.scenarios.split(","), args.duration, args.json)
        return
    print(f"trial of {args.trial} s per backend: {', '.join(qpsolvers.available_solvers)}")
    best, trials = fastest_backend(args.trial)
    print("  trial RTF (median tick): " + ", ".join(f"{k} {v:.2f}" for k, v in trials.items()))
    everies = [int(x) for x in args.every.split(",")]
    configs = [(solver, every) for every in everies for solver in ("clarabel", best)]
    results = timed_walks(configs, args.duration)
    print(f"\nforward walk, {args.duration} s at h = 0.5 ms; costs per plant step [us]")
    print(f"{'solver':18s}" + "".join(f"{r['solver']:>12s}" for r in results))
    print(f"{'control [Hz]':18s}" + "".join(f"{r['control_rate_hz']:12.0f}" for r in results))
    _print_costs(results, 12)
    print(f"{'outcome':18s}" + "".join(f"{r['outcome']:>12s}" for r in results))
    ratio = results[0]["per_tick_us"]["tick"] / results[1]["per_tick_us"]["tick"]
    print(f"tick ratio clarabel / {best}, controller every step: {ratio:.2f}")
    fast = [r for r in results if r["solver"] == best and r["control_every"] == 1]
    bounds = rtf_bounds(fast[0]) if fast else {}
    if bounds:
        print(
            f"targets, controller every step: RTF 2 with Clarabel, 10 with the fastest backend. "
            f"The plant alone allows {bounds['plant_only_rtf']:.1f}; RTF 10 leaves "
            f"{bounds['controller_budget_us']:.0f} us per tick to the controller, which takes "
            f"{bounds['controller_us']:.0f} with {best}."
        )
    if args.json:
        figures = {
            "machine": platform.platform(),
            "python": platform.python_version(),
            "trial_rtf": trials,
            "runs": results,
            "rtf_bounds": bounds,
        }
        args.json.write_text(json.dumps(figures, indent=1))
        print(f"wrote {args.json}")


def _print_costs(results: list[dict], width: int) -> None:
    """The rows of costs per part [us] and real-time factors, a column of ``width`` per walk."""
    for part in PARTS:
        print(f"{part:18s}" + "".join(f"{r['per_tick_us'][part]:{width}.1f}" for r in results))
    print(f"{'real-time factor':18s}" + "".join(f"{r['rtf']:{width}.2f}" for r in results))
    print(f"{'  median tick':18s}" + "".join(f"{r['rtf_median_tick']:{width}.2f}" for r in results))


def compare(names: list[str], duration: float, path: Path | None) -> None:
    """The walks ``names`` side by side, Clarabel, controller every step: cost per part."""
    # NAME@2: the controller every other plant step (1 kHz), NAME@1 every step (2 kHz);
    # NAME alone: at the preset's own rate (the hold presets': 1 kHz).
    every = [int(n.partition("@")[2]) if "@" in n else None for n in names]
    bare = [n.partition("@")[0] for n in names]
    results = timed_walks([("clarabel", e) for e in every], duration, names=bare)
    print(f"{duration:g} s walks at h = 0.5 ms, Clarabel; costs per plant step [us]")
    print(f"{'':18s}" + "".join(f"{n:>18s}" for n in names))
    _print_costs(results, 18)
    print(f"{'outcome':18s}" + "".join(f"{r['outcome'][:17]:>18s}" for r in results))
    base = results[0]["per_tick_us"]["tick"] - results[0]["per_tick_us"]["plant"]
    for r in results[1:]:
        controller = r["per_tick_us"]["tick"] - r["per_tick_us"]["plant"]
        print(
            f"{r['scenario']}: controller {controller:.1f} us against {names[0]}'s "
            f"{base:.1f} ({controller / base:.2f} x)"
        )
    if path:
        path.write_text(json.dumps({"machine": platform.platform(), "runs": results}, indent=1))
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
