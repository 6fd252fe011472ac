"""What each change to the thesis does: the 40 s walks with each change taken out, and more.

Prints, per variant, the walk's figures (issue 4): how long it stood, touchdowns, clean
steps (lifted >= 1 cm, landed ahead), trunk height error, tilt, x and y RMS errors, and the
landing impacts (peak normal force and rate in the 30 ms after first contact, landing
speed) of the hybrid law against the stiff baseline. Also the stand-steps settling times
and how long the virtual-gravity walk of chapter 5 lasts. ``--json PATH`` writes it all.

    python benchmarks/ablation.py [--duration 40] [--json ablation.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

# benchmarks/sim.py would shadow the sim package: keep this folder off the path.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np  # noqa: E402

from hybrid_walk.metrics import step_responses, walk_figures  # noqa: E402
from hybrid_walk.references import StepReference  # noqa: E402
from hybrid_walk.scenarios import scenario, with_overrides  # noqa: E402

#: Variants: (name, scenario, overrides): '-' undoes one change of the preset, '+' adds one
#: that the preset leaves off.
VARIANTS = [
    ("forward", "forward", {}),
    ("  - sway 9.5 cm", "forward", {"reference.sway": "0.075"}),
    ("  - height bound", "forward", {"swing.max_height": "none"}),
    ("  + damped inverse", "forward", {"swing.damping": "0.05"}),
    ("  + wait for lift-off", "forward", {"controller.phase.require_liftoff": "true"}),
    ("  + swing reaction", "forward", {"controller.swing_reaction": "true"}),
    ("  + stance feedforward", "forward", {"controller.stance_feedforward": "true"}),
    ("forward-thesis", "forward-thesis", {}),
    ("forward-stiff", "forward-stiff", {}),
    ("backward", "backward", {}),
    ("  - task-space PD", "backward", {"swing.task_space": "false"}),
    ("  - sole-centred feet", "backward", {"swing.foot_x_offset": "-0.05"}),
    ("  - late ramp", "backward", {"reference.ramp_start": "0"}),
    ("  - height bound", "backward", {"swing.max_height": "none"}),
    ("  - sway 9.5 cm", "backward", {"reference.sway": "0.075"}),
    ("  + swing reaction", "backward", {"controller.swing_reaction": "true"}),
    ("  + stance feedforward", "backward", {"controller.stance_feedforward": "true"}),
    ("backward-thesis", "backward-thesis", {}),
    ("vg-forward", "vg-forward", {}),
]


def measure(name: str, base: str, overrides: dict[str, str], duration: float) -> dict:
    """Run one variant (every step logged, for the impacts) and measure it."""
    s = with_overrides(scenario(base), {**overrides, "run.duration": str(duration)})
    s = dataclasses.replace(s, run=dataclasses.replace(s.run, log_every=1))
    result = s.execute()
    f = walk_figures(result.log, s.direction)
    landed = [st for st in f.steps if st.contact is not None and st.touchdown is not None]
    return {
        "variant": name.strip(),
        "scenario": base,
        "overrides": overrides,
        "outcome": result.outcome,
        "message": result.message,
        "stood": f.duration,
        "touchdowns": f.touchdowns,
        "clean_steps": f.clean_steps,
        "height_error_max": f.height_error_max,
        "tilt_max_deg": float(np.degrees(f.tilt_max)),
        "x_rms": f.x_rms,
        "y_rms": f.y_rms,
        "apex_mean": float(np.mean([st.apex for st in landed])) if landed else 0.0,
        "impact_peak_mean": float(np.mean([st.peak_force for st in landed])) if landed else 0.0,
        "impact_rate_mean": float(np.mean([st.peak_rate for st in landed])) if landed else 0.0,
        "landing_speed_mean": float(np.mean([st.landing_speed for st in landed]))
        if landed
        else 0.0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    rows = []
    head = (
        f"{'variant':24s} {'outcome':8s} {'stood':>6s} {'TD':>3s} {'clean':>5s} {'dz cm':>6s} "
        f"{'tilt':>5s} {'x mm':>5s} {'y mm':>5s} {'apex':>5s} {'F30 N':>6s} {'kN/s':>5s} "
        f"{'v m/s':>5s}"
    )
    print(head)
    for name, base, overrides in VARIANTS:
        r = measure(name, base, overrides, args.duration)
        rows.append(r)
        print(
            f"{name:24s} {r['outcome']:8s} {r['stood']:6.1f} {r['touchdowns']:3d} "
            f"{r['clean_steps']:5d} {100 * r['height_error_max']:6.2f} {r['tilt_max_deg']:5.2f} "
            f"{1e3 * r['x_rms']:5.1f} {1e3 * r['y_rms']:5.1f} {100 * r['apex_mean']:5.1f} "
            f"{r['impact_peak_mean']:6.0f} {r['impact_rate_mean'] / 1e3:5.0f} "
            f"{r['landing_speed_mean']:5.2f}",
            flush=True,
        )
        if r["outcome"] != "ok":
            print(f"{'':24s} {r['message']}")
    steps = scenario("stand-steps").execute()
    responses = step_responses(steps.log, StepReference())
    print("\nstand-steps: settling time (5 % band) and share of the step reached")
    for resp in responses:
        settle, share = resp.settling_time, resp.reached
        print(f"  {resp.time:5.1f} s {resp.coordinate:5s} {settle:5.2f} s {share:5.3f}")
    if args.json:
        payload = {
            "walks": rows,
            "stand_steps": [dataclasses.asdict(x) for x in responses],
        }
        args.json.write_text(json.dumps(payload, indent=1))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
