"""Stairs (issue 12): 5 steps of 5 cm, treads 0.3 m, up and down, forward and backward.

Each case runs a walk (``forward-hold`` / ``backward-hold`` plus ``STAIRS_EDGES`` and the
variant's overrides) and prints: outcome and end time, the steps done (levels the lower
sole has gained or lost, of 5, with both feet on the ground, up to 0.5 s before the
end), touchdowns (clean: lifted >= 1 cm above the terrain under the sole and landed
ahead, :mod:`hybrid_walk.metrics`), the height error against the
controller's reference (max after 1 s), the trunk's height above the ground under the
stance feet (max |error| against the standing height), the tilt and the landing speeds.
Stairs rise along +x from x = 0.5 m (forward); the backward walk's are mirrored: their
last edge at x = -0.5 m, so it starts on the top tread (down) or the bottom one (up).
Variants: ``clock`` is ``STAIRS_CLOCK``; ``riser`` adds ``STAIRS_RISER`` (and walking
backward ``STAIRS_BACKWARD``, as every variant named ``riser*``); ``riser-feel`` /
``riser-lead`` take one of ``STAIRS_RISER``'s two changes alone; ``riser-anchor`` adds
the re-anchoring (``edges.reanchor = 1``), ``riser-climb`` ``STAIRS_CLIMB``, ``riser-lift``
the two-sided clearance spring (``ground.clearance_lift``), ``riser-passed``
``STAIRS_CROSS`` (a crossing that has passed the edge stays passed), ``riser-down``
``STAIRS_CROSS`` and ``STAIRS_DOWN`` (no wait for the rise from a foot across an edge
with the lower tread ahead), ``riser-over`` those and ``STAIRS_OVER`` (a riser felt is
stepped over in the same swing), ``riser-wait`` those and ``STAIRS_WAIT`` (a single
support waits for the capture point past the new stance heel), ``riser-toe`` those and
``STAIRS_TOE`` (the reference held inside the stance toe, a front bound on the capture
point), ``riser-drop`` those of ``riser-wait`` and ``STAIRS_DROP`` (a down edge bounded by
the stance foot standing across it, later footholds moved beyond it), ``riser-up`` those
of ``riser-drop`` and ``STAIRS_UP`` (the sway waits over the upper foot for the capture
point, the trunk lowered to the legs' reach), ``riser-back`` those of ``riser-drop`` and
``STAIRS_BACK_UP`` (a swing crossing a known edge with its x under position control),
``riser-back2`` those of ``riser-drop`` and ``STAIRS_BACK_UP2`` (``STAIRS_BACK_UP``, a
riser felt beyond the leg's reach not stepped over but a step along the tread, the
reference kept 7 cm inside the stance heel).

    python benchmarks/stairs.py [--cases fwd-up,fwd-down,bwd-up,bwd-down] [--plant sim]
        [--variants base,clock] [--duration 40] [--workers 1] [--set KEY=VALUE ...]

``--set`` overrides, on top of every variant's, a scenario parameter (as ``hybrid-walk run
--set``), e.g. ``--set controller.load_transfer_time=0`` for the walks without the ramp.
"""

from __future__ import annotations

import argparse
import dataclasses
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from rows import landing_speeds

from hybrid_walk.metrics import walk_figures
from hybrid_walk.perturbations import terrain_height
from hybrid_walk.scenarios import (
    STAIRS_BACK_UP,
    STAIRS_BACK_UP2,
    STAIRS_BACKWARD,
    STAIRS_CLIMB,
    STAIRS_CLOCK,
    STAIRS_CROSS,
    STAIRS_DOWN,
    STAIRS_DROP,
    STAIRS_EDGES,
    STAIRS_OVER,
    STAIRS_RISER,
    STAIRS_RISER_WAIT,
    STAIRS_TOE,
    STAIRS_UP,
    scenario,
    with_overrides,
)

RISE, COUNT = 0.05, 5
#: name: (walk, terrain overrides, levels gained per step: +1 up, -1 down).
CASES = {
    "fwd-up": ("forward-hold", {"terrain.height": str(RISE), "terrain.edge": "0.5"}, 1),
    "fwd-down": ("forward-hold", {"terrain.height": str(-RISE), "terrain.edge": "0.5"}, -1),
    "bwd-up": ("backward-hold", {"terrain.height": str(-RISE), "terrain.edge": "-1.7"}, 1),
    "bwd-down": ("backward-hold", {"terrain.height": str(RISE), "terrain.edge": "-1.7"}, -1),
}
#: The trunk 0.30 m above z = 0 is no fall 0.25 m below it: falls are told by the tilt.
STAIRS = {
    "terrain.kind": "stairs",
    "terrain.tread": "0.3",
    "terrain.count": str(COUNT),
    "run.min_trunk_height": "0.05",
}
#: name: overrides on top of ``STAIRS_EDGES``.
VARIANTS = {
    "base": {},
    "clock": STAIRS_CLOCK,
    "no-clock": {k: v for k, v in STAIRS_CLOCK.items() if "gait_clock" not in k},
    "mean-ground": {**STAIRS_CLOCK, "controller.ground.trunk_ground": "mean"},
    "riser": {**STAIRS_CLOCK, **STAIRS_RISER},
    "riser-feel": {**STAIRS_CLOCK, "controller.ground.edges.tread_from_support": "true"},
    "riser-lead": {**STAIRS_CLOCK, "controller.gait_clock.double_max_lead": "0"},
    "riser-anchor": {**STAIRS_CLOCK, **STAIRS_RISER, "controller.ground.edges.reanchor": "1"},
    "riser-climb": {**STAIRS_CLOCK, **STAIRS_RISER, **STAIRS_CLIMB},
    "riser-lift": {**STAIRS_CLOCK, **STAIRS_RISER, "controller.ground.clearance_lift": "true"},
    "riser-passed": {**STAIRS_CLOCK, **STAIRS_RISER, **STAIRS_CROSS},
    "riser-down": {**STAIRS_CLOCK, **STAIRS_RISER, **STAIRS_CROSS, **STAIRS_DOWN},
    "riser-over": {**STAIRS_CLOCK, **STAIRS_RISER, **STAIRS_CROSS, **STAIRS_DOWN, **STAIRS_OVER},
    "riser-wait": STAIRS_RISER_WAIT,
    "riser-drop": {**STAIRS_RISER_WAIT, **STAIRS_DROP},
    "riser-up": {**STAIRS_RISER_WAIT, **STAIRS_DROP, **STAIRS_UP},
    "riser-toe": {**STAIRS_RISER_WAIT, **STAIRS_TOE},
    "riser-back": {**STAIRS_RISER_WAIT, **STAIRS_DROP, **STAIRS_BACK_UP},
    "riser-back2": {**STAIRS_RISER_WAIT, **STAIRS_DROP, **STAIRS_BACK_UP2},
}


def measure(
    case: str, variant: str, plant: str, duration: float, extra: dict[str, str] | None = None
) -> dict:
    """Run one case and variant (with the overrides ``extra``); the module docstring's figures."""
    walk, terrain, sign = CASES[case]
    overrides = {**STAIRS, **terrain, **STAIRS_EDGES, **VARIANTS[variant]}
    if "riser" in variant and scenario(walk).direction < 0:
        overrides.update(STAIRS_BACKWARD)
    overrides.update(extra or {})
    s = with_overrides(scenario(walk), {**overrides, "run.duration": str(duration)})
    s = dataclasses.replace(s, plant=plant)
    log = s.execute().log
    f = walk_figures(log, s.direction)
    t, q, sole = log["t"], log["q"], log["sole_pos"]
    ground = terrain_height(s.terrain, sole[..., 0], sole[..., 1])  # (n, 2)
    levels = np.round((ground - ground[0]) / (sign * RISE))
    contact = log["corner_contact"]
    stance = np.stack([contact[:, 0:4].any(1), contact[:, 4:8].any(1)], axis=1)
    standing = stance.all(axis=1) & (t < t[-1] - 0.5)  # both feet down, not in the fall
    done = int(levels.min(axis=1)[standing].max(initial=0))  # both feet this many levels on
    below = np.where(stance, ground, -np.inf).max(axis=1)  # the highest stance ground
    above = q[:, 2] - below
    late = (t >= 1.0) & np.isfinite(below)
    landing_mean, landing_max = landing_speeds(f)
    return {
        "outcome": f.outcome,
        "end": float(t[-1]),
        "done": done,
        "touchdowns": f.touchdowns,
        "clean": f.clean_steps,
        "height_error": f.height_error_max,
        "above_error": float(np.abs(above[late] - s.reference.height).max(initial=0.0)),
        "tilt": float(np.degrees(f.tilt_max)),
        "landing_mean": landing_mean,
        "landing_max": landing_max,
    }


def _row(label: str, r: dict) -> str:
    """One Markdown row of :func:`measure`'s figures."""
    return (
        f"| {label} | {r['outcome']} {r['end']:.1f} s | {r['done']}/{COUNT} | "
        f"{r['touchdowns']} ({r['clean']}) | {100 * r['height_error']:.2f} | "
        f"{100 * r['above_error']:.2f} | {r['tilt']:.2f} | "
        f"{100 * r['landing_mean']:.1f} / {100 * r['landing_max']:.1f} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default=",".join(CASES))
    parser.add_argument("--variants", default=",".join(VARIANTS))
    parser.add_argument("--plant", default="sim", choices=("sim", "mujoco"))
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    bad = [item for item in args.set if "=" not in item]
    if bad:
        parser.error(f"--set takes KEY=VALUE, got {', '.join(bad)}")
    extra = dict(item.split("=", 1) for item in args.set)
    jobs = [(c, v) for c in args.cases.split(",") for v in args.variants.split(",")]
    unknown = sorted({c for c, _ in jobs} - set(CASES)) + sorted(
        {v for _, v in jobs} - set(VARIANTS)
    )
    if unknown:
        parser.error(f"unknown case or variant: {', '.join(unknown)}")
    print(
        f"\n{args.plant}, {args.duration:g} s\n\n| case, variant | outcome | steps done | "
        "touchdowns (clean) | height error [cm] | above ground error [cm] | tilt [deg] | "
        "landing [cm/s] mean / max |\n| --- | --- | --- | --- | --- | --- | --- | --- |",
        flush=True,
    )
    with ProcessPoolExecutor(args.workers) as pool:
        futures = [
            (f"{c} {v}", pool.submit(measure, c, v, args.plant, args.duration, extra))
            for c, v in jobs
        ]
        for label, future in futures:
            try:  # one failed walk does not lose the others' rows
                print(_row(label, future.result()), flush=True)
            except Exception as error:  # noqa: BLE001 - reported as the row
                print(f"| {label} | error: {error} |", flush=True)


if __name__ == "__main__":
    main()
