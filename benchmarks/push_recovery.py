"""Survival maps before and after: issue 12's push-recovery presets side by side.

For each preset (``--presets``, default the thesis's baseline, the step adjustment and the
stance strategy of each walk) on each plant: the survival map of ``hybrid-walk survival``
(largest survived 0.1 s push at the trunk's CoM per direction, in the first left single
support and the first double support, bisection to 2.5 N s, survived = walking on 4 s
after the push). All maps share one pool of workers; each run is a resumable row of
``DIR/PRESET-PLANT/runs.csv``. Prints one table per walk and plant (a column per preset
and phase) and writes ``DIR/WALK-PLANT.png`` (:func:`viz.studies.survival_comparison`).

    python benchmarks/push_recovery.py --out runs/push [--presets forward-push,forward-stance]
        [--plants sim,mujoco] [--directions 4] [--workers N | --scheduler ADDRESS]
"""

from __future__ import annotations

import argparse
import csv
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from hybrid_walk import studies

PRESETS = "forward,forward-push,forward-stance,backward,backward-push,backward-stance"


def _walk(preset: str) -> str:
    return preset.split("-")[0]


def table(maps: dict[str, list[dict[str, Any]]]) -> str:
    """Markdown: a row per direction, survived / toppling impulse per preset and phase."""
    phases = list(dict.fromkeys(str(r["phase"]) for rows in maps.values() for r in rows))
    head = [f"{name}, {phase}" for phase in phases for name in maps]
    lines = ["| direction | " + " | ".join(head) + " |", "| --- " * (len(head) + 1) + "|"]
    directions = sorted({float(r["direction_deg"]) for rows in maps.values() for r in rows})
    for d in directions:
        cells = []
        for phase in phases:
            for rows in maps.values():
                row = next(
                    (r for r in rows if float(r["direction_deg"]) == d and r["phase"] == phase),
                    None,
                )
                fell = "" if row is None else row["fell_impulse"]
                cells.append("" if row is None else f"{row['survived_impulse']} / {fell or '-'}")
        lines.append(f"| {d:g} deg | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--presets", default=PRESETS)
    parser.add_argument("--plants", default="sim")
    parser.add_argument("--directions", type=int, default=4)
    parser.add_argument("--workers", type=int)
    parser.add_argument("--scheduler")
    parser.add_argument(
        "--include",
        action="append",
        default=[],
        metavar="PRESET-PLANT=DIR",
        help="a map already computed (DIR/survival.csv) instead of running it",
    )
    args = parser.parse_args()
    included = dict(item.split("=", 1) for item in args.include)
    presets, plants = args.presets.split(","), args.plants.split(",")
    directions = [360.0 * k / args.directions for k in range(args.directions)]
    pool = studies.executor(args.workers, args.scheduler)

    def one(job: tuple[str, str]) -> list[dict[str, Any]]:
        preset, plant = job
        if f"{preset}-{plant}" in included:
            with open(Path(included[f"{preset}-{plant}"]) / "survival.csv", newline="") as f:
                return list(csv.DictReader(f))
        return studies.survival(
            preset,
            args.out / f"{preset}-{plant}",
            directions,
            fixed={"plant": plant},
            pool=pool,
            progress=False,
        )

    jobs = [(p, plant) for p in presets for plant in plants]
    try:
        with ThreadPoolExecutor(len(jobs)) as threads:
            results = dict(zip(jobs, threads.map(one, jobs), strict=True))
    finally:
        pool.close()
    from viz.studies import write_survival_comparison

    for walk in dict.fromkeys(map(_walk, presets)):
        for plant in plants:
            maps = {p: results[(p, plant)] for p in presets if _walk(p) == walk}
            print(f"\n{walk} on {plant}: largest survived / smallest toppling push [N s]\n")
            print(table(maps))
            path = args.out / f"{walk}-{plant}.png"
            title = f"{walk} on {plant}: largest survived push [N s]; 0° = +x, 90° = +y"
            print("wrote", write_survival_comparison(maps, path, title))


if __name__ == "__main__":
    main()
