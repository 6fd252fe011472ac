"""The project's margins: how far each walk holds under pushes, model error, terrain, noise.

For each walk (``forward``, ``backward`` by default) on each plant (``sim``, ``mujoco``):
the survival map (largest survived 0.1 s push per direction, single support of the left
stance and double support, by bisection, survival = walking on 4 s after the push), and
one sweep per perturbation, each run walking ``--duration`` seconds (40: the thesis's):

=========== ============================================================
mass        ``mismatch.trunk_mass`` (plant's trunk mass against the model's)
payload     ``mismatch.payload_mass`` at the trunk's centre of mass [kg]
friction    the plant's friction coefficient (``contact.mu`` / ``mujoco.friction``;
            the controller keeps its 0.7)
slope       ``terrain.angle`` [deg] of a slope rising along +x
step        ``terrain.height`` [m] of a step 0.3 m ahead
noise       ``sensor.noise`` [N] of each corner's sensed normal force
delay       ``run.delay`` [s] of the torques
=========== ============================================================

Every run is a row of ``DIR/WALK-PLANT/STUDY/results.csv`` (resumable: kill it and start
again and finished runs are kept). All studies share one pool of workers, submitted
together, so that no worker idles at a study's tail. Writes ``DIR/report.md`` (one table
per walk, a column per plant), ``DIR/WALK-PLANT/survival.png`` and ``DIR/margins.png``
(time walked against each perturbation).

    python benchmarks/robustness.py --out runs/robustness [--walks forward,backward]
        [--plants sim,mujoco] [--only mass,slope] [--duration 40]
        [--workers N | --scheduler ADDRESS]
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from hybrid_walk import studies

STUDIES: dict[str, tuple[dict, dict]] = {
    # name: (grid, fixed); "friction"'s key is the plant's (FRICTION)
    "mass": ({"mismatch.trunk_mass": [0.6, 0.8, 1.2, 1.4]}, {}),
    "payload": ({"mismatch.payload_mass": [5, 10, 20]}, {}),
    "friction": ({"": [0.02, 0.05, 0.1, 0.2, 1.0]}, {}),
    "slope": ({"terrain.angle": [-5, -3, -2, 2, 3, 5]}, {"terrain.kind": "slope"}),
    "step": (
        {"terrain.height": [-0.04, -0.02, 0.01, 0.02, 0.03]},
        {"terrain.kind": "step", "terrain.edge": 0.3},
    ),
    "noise": ({"sensor.noise": [2, 5, 10, 20]}, {"sensor.dead_band": 1.0}),
    "delay": ({"run.delay": [0.001, 0.002, 0.005, 0.01]}, {}),
}
FRICTION = {"sim": "contact.mu", "mujoco": "mujoco.friction"}
#: The support pushed in the survival maps (``push.step``), as in the first study (issue 11's
#: table): the backward walk's second left-stance support, the forward walk's first.
SURVIVAL_STEP = {"backward": 2}
UNITS = {
    "mass": "x",
    "payload": "kg",
    "friction": "",
    "slope": "deg",
    "step": "m",
    "noise": "N",
    "delay": "s",
}


def _cell(row: dict) -> str:
    if row["outcome"] == "ok":
        return f"ok {100 * float(row['height_error_max']):.2f} cm"
    if row["outcome"] == studies.ERROR:
        return f"error ({row['reason'][:40]})"
    return f"{row['outcome']} {float(row['end_time']):.1f} s"


def _grid(name: str, plant: str) -> tuple[dict, dict]:
    grid, fixed = STUDIES[name]
    if name == "friction":
        grid = {FRICTION[plant]: grid[""]}
    return grid, fixed


def run_all(
    walks: list[str],
    plants: list[str],
    chosen: list[str],
    out: Path,
    duration: float,
    pool: studies.Executor,
) -> dict[tuple[str, str, str], Any]:
    """Every (walk, plant, study) at once on ``pool``: rows (survival) or a SweepResult."""

    def one(job: tuple[str, str, str]) -> Any:
        walk, plant, name = job
        where = out / f"{walk}-{plant}" / name
        start = time.perf_counter()
        if name == "survival":
            step = SURVIVAL_STEP.get(walk.split("-")[0], 1)
            fixed = {"plant": plant}
            result = studies.survival(
                walk, where, step=step, fixed=fixed, pool=pool, progress=False
            )
        else:
            grid, fixed = _grid(name, plant)
            fixed = {**fixed, "plant": plant, "run.duration": duration}
            result = studies.sweep(walk, where, grid, fixed=fixed, pool=pool, progress=False)
        print(f"done {walk} {plant} {name} ({time.perf_counter() - start:.0f} s)", flush=True)
        return result

    jobs = [(w, p, n) for w in walks for p in plants for n in chosen]
    with ThreadPoolExecutor(len(jobs)) as threads:
        return dict(zip(jobs, threads.map(one, jobs), strict=True))


def report(results: dict[tuple[str, str, str], Any], walks, plants, chosen, duration) -> str:  # noqa: ANN001
    """Markdown: per walk, a row per study, a column per plant."""
    lines = []
    for walk in walks:
        lines += [
            f"\n### {walk} ({duration:g} s walks; ok: largest height error; else when it fell)\n",
            "| study | " + " | ".join(plants) + " |",
            "| --- |" + " --- |" * len(plants),
        ]
        for name in chosen:
            cells = []
            for plant in plants:
                result = results[(walk, plant, name)]
                if name == "survival":
                    text = []
                    for phase in ("single", "double"):
                        mine = [r for r in result if r["phase"] == phase]
                        text.append(
                            f"{phase}: "
                            + ", ".join(
                                f"{float(r['direction_deg']):g}° {float(r['survived_impulse']):g}"
                                for r in mine
                            )
                        )
                    cells.append("<br>".join(text))
                else:
                    (key,) = result.swept
                    cells.append(
                        "<br>".join(
                            f"{row[key]} {UNITS[name]}: {_cell(row)}" for row in result.rows
                        )
                    )
            label = "survival (N s)" if name == "survival" else f"{name}"
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--walks", default="forward,backward")
    parser.add_argument("--plants", default="sim,mujoco")
    parser.add_argument("--only", help="studies (comma-separated), 'survival' among them")
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument("--workers", type=int)
    parser.add_argument("--scheduler")
    args = parser.parse_args()
    walks, plants = args.walks.split(","), args.plants.split(",")
    chosen = args.only.split(",") if args.only else ["survival", *STUDIES]
    for name in chosen:
        if name != "survival" and name not in STUDIES:
            raise SystemExit(f"no study '{name}'; studies: survival, {', '.join(STUDIES)}")
    pool = studies.executor(args.workers, args.scheduler)
    try:
        results = run_all(walks, plants, chosen, args.out, args.duration, pool)
    finally:
        pool.close()
    text = report(results, walks, plants, chosen, args.duration)
    (args.out / "report.md").write_text(text)
    print(text)
    from viz.studies import write_margins, write_survival

    for (walk, plant, name), result in results.items():
        if name == "survival":
            title = f"{walk} on {plant}: largest survived push [N s]"
            print(
                "wrote",
                write_survival(result, args.out / f"{walk}-{plant}" / "survival.png", title),
            )
    sweeps = {k: r for k, r in results.items() if k[2] != "survival"}
    if sweeps:
        rows = {k: (r.swept[0], r.rows) for k, r in sweeps.items()}
        print("wrote", write_margins(rows, args.out / "margins.png", args.duration))


if __name__ == "__main__":
    main()
