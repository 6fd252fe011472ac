"""Terrain-relative references (issue 12): the walks on slopes, a step and stairs, off and on.

Each case runs a walk (``forward-robust``, ``backward-robust`` by default) on a terrain with
the ground estimate off (today's absolute references) and on (``ROBUST_TERRAIN``), and
prints: outcome and end time, touchdowns (clean: lifted >= 1 cm above the terrain under
the sole and landed ahead, :mod:`hybrid_walk.metrics`), the height error against the
controller's reference (max after 1 s), the trunk's height above the terrain under it
minus the start's (max |drift|: what the absolute reference lets grow), the tilt, and the
mean and largest landing speed (sole's downward speed over the 10 ms before contact, from
the log sampled every ``run.log_every`` = 10 plant steps).

    python benchmarks/terrain.py [--walks forward-robust,backward-robust] [--plant sim]
        [--cases slope-5,slope+5,...] [--duration 40] [--workers 2] [--ablation]
"""

from __future__ import annotations

import argparse
import dataclasses
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from rows import landing_speeds

from hybrid_walk.metrics import walk_figures
from hybrid_walk.perturbations import terrain_height
from hybrid_walk.scenarios import ROBUST_TERRAIN, scenario, with_overrides

#: name: the terrain's overrides.
CASES = {
    "flat": {},
    **{
        f"slope{a:+d}": {"terrain.kind": "slope", "terrain.angle": str(a)}
        for a in (-5, -3, -2, 2, 3, 5)
    },
    "step+5cm": {"terrain.kind": "step", "terrain.height": "0.05", "terrain.edge": "0.3"},
    "step-5cm": {"terrain.kind": "step", "terrain.height": "-0.05", "terrain.edge": "0.3"},
    "stairs-up": {
        "terrain.kind": "stairs",
        "terrain.height": "0.05",
        "terrain.tread": "0.3",
        "terrain.count": "5",
        "terrain.edge": "0.3",
    },
    "stairs-down": {
        "terrain.kind": "stairs",
        "terrain.height": "-0.05",
        "terrain.tread": "0.3",
        "terrain.count": "5",
        "terrain.edge": "0.3",
    },
}
#: Stairs: the swing clears a 5 cm riser (``controller.ground.step_clearance``).
STAIRS = {"controller.ground.step_clearance": "0.07"}
#: The ablation of the estimate's parts (on a slope): the slope fit off.
ABLATION = {"  level planes": {"controller.ground.slope": "false"}}


def measure(walk: str, plant: str, overrides: dict[str, str], duration: float) -> dict:
    """Run ``walk`` with ``overrides`` on ``plant``; the figures of the module docstring."""
    s = with_overrides(scenario(walk), {**overrides, "run.duration": str(duration)})
    s = dataclasses.replace(s, plant=plant)
    result = s.execute()
    log = result.log
    f = walk_figures(log, s.direction)
    t, q = log["t"], log["q"]
    ground = terrain_height(s.terrain, q[:, 0], q[:, 1])
    above = q[:, 2] - ground
    landing_mean, landing_max = landing_speeds(f)
    return {
        "outcome": f.outcome,
        "end": float(t[-1]),
        "touchdowns": f.touchdowns,
        "clean": f.clean_steps,
        "height_error": f.height_error_max,
        "drift": float(np.abs(above - above[0]).max()),
        "tilt": float(np.degrees(f.tilt_max)),
        "landing_mean": landing_mean,
        "landing_max": landing_max,
    }


def _row(label: str, r: dict) -> str:
    return (
        f"| {label} | {r['outcome']} {r['end']:.1f} s | {r['touchdowns']} ({r['clean']}) | "
        f"{100 * r['height_error']:.2f} | {100 * r['drift']:.2f} | {r['tilt']:.2f} | "
        f"{100 * r['landing_mean']:.1f} / {100 * r['landing_max']:.1f} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--walks", default="forward-robust,backward-robust")
    parser.add_argument("--plant", default="sim", choices=("sim", "mujoco"))
    parser.add_argument("--cases", default=",".join(c for c in CASES if c != "flat"))
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--only-on", action="store_true", help="skip the estimate-off runs")
    parser.add_argument("--ablation", action="store_true", help="also the ABLATION variants")
    args = parser.parse_args()
    jobs = []
    for walk in args.walks.split(","):
        for case in args.cases.split(","):
            terrain = CASES[case]
            on = {**terrain, **ROBUST_TERRAIN, **(STAIRS if "stairs" in case else {})}
            variants = [] if args.only_on else [("off", terrain)]
            variants.append(("on", on))
            if args.ablation:
                variants += [(label, {**on, **extra}) for label, extra in ABLATION.items()]
            jobs += [(f"{walk} {case} {label}", walk, o) for label, o in variants]
    print(
        f"\n{args.plant}, {args.duration:g} s\n\n| walk, terrain, estimate | outcome | "
        "touchdowns (clean) | height error [cm] | drift [cm] | tilt [deg] | "
        "landing [cm/s] mean / max |\n| --- | --- | --- | --- | --- | --- | --- |",
        flush=True,
    )
    with ProcessPoolExecutor(args.workers) as pool:
        futures = [
            (label, pool.submit(measure, walk, args.plant, o, args.duration))
            for label, walk, o in jobs
        ]
        for label, future in futures:
            print(_row(label, future.result()), flush=True)


if __name__ == "__main__":
    main()
