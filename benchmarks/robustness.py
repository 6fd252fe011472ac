"""The project's margins: how far each walk holds under pushes, model error, terrain, noise.

For each walk (``forward``, ``backward`` by default): the survival map (largest survived
0.1 s push per direction, single support of the left stance and double support, by
bisection, survival = walking on 4 s after the push), and one sweep per perturbation,
each run walking ``--duration`` seconds (40: the thesis's walks):

=========== ============================================================
mass        ``mismatch.trunk_mass`` (plant's trunk mass against the model's)
payload     ``mismatch.payload_mass`` at the trunk's centre of mass [kg]
friction    ``contact.mu`` of the plant (the controller keeps its 0.7)
slope       ``terrain.angle`` [deg] of a slope rising along +x
step        ``terrain.height`` [m] of a step 0.3 m ahead
noise       ``sensor.noise`` [N] of each corner's sensed normal force
delay       ``run.delay`` [s] of the torques
=========== ============================================================

Every run is a row of ``DIR/WALK/STUDY/results.csv`` (resumable: kill it and start again
and finished runs are kept). Prints one table per walk (Markdown).

    python benchmarks/robustness.py --out runs/robustness [--walks forward,backward]
        [--only mass,slope] [--duration 40] [--workers N | --scheduler ADDRESS]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hybrid_walk import studies

STUDIES: dict[str, tuple[dict, dict]] = {
    # name: (grid, fixed)
    "mass": ({"mismatch.trunk_mass": [0.6, 0.8, 1.2, 1.4]}, {}),
    "payload": ({"mismatch.payload_mass": [5, 10, 20]}, {}),
    "friction": ({"contact.mu": [0.05, 0.2, 1.0]}, {}),
    "slope": ({"terrain.angle": [-5, -3, -2, 2, 3, 5]}, {"terrain.kind": "slope"}),
    "step": (
        {"terrain.height": [-0.02, 0.01, 0.02]},
        {"terrain.kind": "step", "terrain.edge": 0.3},
    ),
    "noise": ({"sensor.noise": [2, 5, 10]}, {"sensor.dead_band": 1.0}),
    "delay": ({"run.delay": [0.002, 0.005, 0.01]}, {}),
}


def _cell(row: dict) -> str:
    if row["outcome"] == "ok":
        return f"ok, {100 * float(row['height_error_max']):.2f} cm"
    if row["outcome"] == studies.ERROR:
        return "error"
    return f"{row['outcome']} at {float(row['end_time']):.1f} s"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--walks", default="forward,backward")
    parser.add_argument("--only", help="studies (comma-separated), 'survival' among them")
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument("--workers", type=int)
    parser.add_argument("--scheduler")
    args = parser.parse_args()
    chosen = args.only.split(",") if args.only else ["survival", *STUDIES]
    pool = studies.executor(args.workers, args.scheduler)
    try:
        for walk in args.walks.split(","):
            print(f"\n### {walk} ({args.duration:g} s walks; ok: height error max)\n")
            print("| study | parameter | value: outcome |\n| --- | --- | --- |")
            for name in chosen:
                if name == "survival":
                    rows = studies.survival(walk, args.out / walk / "survival", pool=pool)
                    for phase in ("single", "double"):
                        mine = [r for r in rows if r["phase"] == phase]
                        text = ", ".join(
                            f"{r['direction_deg']:g} deg: {r['survived_impulse']:g}" for r in mine
                        )
                        print(f"| survival | {phase} (N s) | {text} |")
                    continue
                grid, fixed = STUDIES[name]
                fixed = {**fixed, "run.duration": args.duration}
                result = studies.sweep(walk, args.out / walk / name, grid, fixed=fixed, pool=pool)
                (key,) = grid
                text = "; ".join(f"{row[key]}: {_cell(row)}" for row in result.rows)
                print(f"| {name} | `{key}` | {text} |")
    finally:
        pool.close()


if __name__ == "__main__":
    main()
