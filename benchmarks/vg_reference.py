"""Search for the trunk reference of chapter 5's walk (7.2): a ramp with a step, a sway.

Section 7.2 gives the virtual-gravity walk's laws (7.2)-(7.6) but not its reference: "a
combination of a ramp with a step function" in x, a sinusoid in y "synchronized with the
gravity compensation phases of the swinging leg", with the slope, amplitude and frequency
"obtained by trial and error". This screens that family on the text's reading
(``vg-forward-appendix-b`` with its reference changed): the ramp's slope and start, a
step in x at the end of the first single support (t = T / 2), the sway's amplitude A and
period T (the phases follow the sway: single support begins when the trunk passes 1 cm
beyond a foot's inner edge). Each candidate runs ``--screen`` seconds; those that stand
are run to ``--duration``. Prints the candidates by how long they stood, then clean steps.

    python benchmarks/vg_reference.py [--screen 12] [--duration 40] [--workers 2] [--json P]
"""

from __future__ import annotations

import argparse
import itertools
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from hybrid_walk.metrics import walk_figures
from hybrid_walk.scenarios import scenario, with_overrides

#: The search's grids, by g_z clock: under the text's (the preset's reading), g_z has
#: decayed below g by the time a swing starts (0.5-0.7 s after the last touchdown, the
#: hold is 0.3 s), so no foot lifts 1 cm whatever the reference; under the listing's the
#: hold covers the lift-off.
GRIDS = {
    "last_touchdown": {
        "reference.speed": (0.02, 0.03, 0.045),
        "reference.sway": (0.075, 0.085, 0.095),
        "reference.period": (3.0, 4.0),
        "reference.step": (0.0, 0.03),
        "reference.ramp_start": (0.0, 2.0),
    },
    "support_start": {
        "reference.speed": (0.02, 0.03, 0.045, 0.06),
        "reference.sway": (0.085, 0.095, 0.105),
        "reference.period": (4.0,),
        "reference.step": (0.0, 0.03),
        "reference.ramp_start": (0.0, 2.0),
    },
}
#: The second round, around the first round's best (listing's clock, 9.5 cm, slowest ramp).
REFINED = {
    "reference.speed": (0.01, 0.015, 0.02),
    "reference.sway": (0.09, 0.095, 0.1),
    "reference.period": (3.5, 4.0, 4.5),
    "reference.step": (0.0, 0.03),
    "reference.ramp_start": (0.0,),
}
GRID = GRIDS["last_touchdown"]  # the columns printed


def candidates(clocks: list[str], refined: bool = False) -> list[dict[str, str]]:
    """Each grid's product; the step sits at the end of the first single support, T / 2."""
    rows = []
    for clock in clocks:
        grid = REFINED if refined and clock == "support_start" else GRIDS[clock]
        for values in itertools.product(*grid.values()):
            c = dict(zip(grid, values, strict=True))
            c["reference.step_time"] = c["reference.period"] / 2
            rows.append({"swing.gz_clock": clock, **{k: str(v) for k, v in c.items()}})
    return rows


def measure(job: tuple[dict[str, str], float]) -> dict:
    """Run vg-forward-appendix-b with the candidate reference for ``duration`` s."""
    overrides, duration = job
    s = with_overrides(
        scenario("vg-forward-appendix-b"), {**overrides, "run.duration": str(duration)}
    )
    result = s.execute()
    f = walk_figures(result.log, s.direction)
    return {
        **overrides,
        "outcome": result.outcome,
        "stood": f.duration,
        "touchdowns": f.touchdowns,
        "clean_steps": f.clean_steps,
        "alternating": f.alternating,
        "x_end": float(result.log["q"][-1, 0]),
        "height_error_max": f.height_error_max,
        "tilt_max_deg": float(np.degrees(f.tilt_max)),
        "message": result.message,
    }


def _row(r: dict) -> str:
    keys = [k for k in GRID] + ["reference.step_time"]
    ref = " ".join(f"{float(r[k]):6.3f}" for k in keys)
    return (
        f"{r['swing.gz_clock'][:6]} {ref}  {r['outcome']:8s} {r['stood']:5.1f} "
        f"{r['touchdowns']:3d} {r['clean_steps']:3d} "
        f"{r['x_end']:6.2f} {100 * r['height_error_max']:5.2f} {r['tilt_max_deg']:5.2f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--screen", type=float, default=12.0)
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--clock", action="append", choices=list(GRIDS), help="default: both")
    parser.add_argument("--refined", action="store_true", help="the second round's grid")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    head = "clock  speed   sway   period step  ramp0  t_step  outcome  stood  TD  clean x_end "
    head += "dz cm tilt"
    with ProcessPoolExecutor(args.workers) as pool:
        screened = list(
            pool.map(
                measure,
                [(c, args.screen) for c in candidates(args.clock or list(GRIDS), args.refined)],
            )
        )
        print(f"screen, {args.screen} s:\n{head}")
        order = sorted(screened, key=lambda r: (-r["stood"], -r["clean_steps"]))
        for r in order:
            print(_row(r))
        keys = ["swing.gz_clock", *GRID, "reference.step_time"]
        stood = [{k: r[k] for k in keys} for r in order if r["outcome"] == "ok"]
        final = list(pool.map(measure, [(c, args.duration) for c in stood]))
    print(f"\nfull, {args.duration} s:\n{head}")
    for r in sorted(final, key=lambda r: (-r["stood"], -r["clean_steps"])):
        print(_row(r))
    if args.json:
        args.json.write_text(json.dumps({"screen": screened, "full": final}, indent=1))


if __name__ == "__main__":
    main()
