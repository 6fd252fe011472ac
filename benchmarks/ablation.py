"""What each reading of the thesis and each change to it does, on the 40 s walks.

Readings (README, "Reading the thesis"): from each coherent reading of the thesis, the
text's and the listings' (``hybrid_walk.scenarios.READINGS``), forward and backward, each
ambiguity flipped to the other reading one at a time, and Appendix A's plain contact.
Changes (README, "The changes"): the walks with each change taken out or added, on the
listing's clock (``forward``, ``backward``) and on the text's.

Prints, per variant, the walk's figures (issue 4): how long it stood, touchdowns, clean
steps (lifted >= 1 cm, landed ahead), trunk height error, tilt, x and y RMS errors, and the
landing impacts (peak normal force and rate in the 30 ms after first contact, landing
speed) of the hybrid law against the stiff baseline. Also the stand-steps settling times
and how long the virtual-gravity walk of chapter 5 lasts. ``--json PATH`` writes it all.

    python benchmarks/ablation.py [--only readings|changes|vg] [--duration 40]
                                  [--workers 2] [--json ablation.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from rows import walk_row

from hybrid_walk.metrics import step_responses, walk_figures
from hybrid_walk.references import StepReference
from hybrid_walk.scenarios import READINGS, scenario, with_overrides

#: Appendix A's plain contact values (``sim.ContactParams.appendix_a``) as overrides.
APPENDIX_A_CONTACT = {
    "contact.stiffness": "20000",
    "contact.damping": "2000",
    "contact.tangent_stiffness": "1000",
    "contact.tangent_damping": "0.1",
    "contact.max_penetration": "0.05",
}
#: Short names of the ambiguities (the keys of READINGS); the plant's refresh flips
#: ``sim.dynamics`` with it (a group's overrides are set together).
AMBIGUITY = {
    "swing.gz_clock": "t_r, t_l clock",
    "swing.selection": "S first entry",
    "swing.error_rate": "e-dot of (6.7)",
    "controller.bias_friction": "friction in b",
    "controller.model_refresh": "H, b refresh",
    "controller.phase.after_crossing": "after crossing",
    "sim.mass_refresh": "plant H, b refresh",
}
ALONG = {"sim.mass_refresh": ("sim.dynamics",)}


def reading_variants() -> list[tuple[str, str, dict[str, str]]]:
    """Each preset of each reading, then each ambiguity flipped to the other reading."""
    rows = []
    for direction in ("forward", "backward"):
        for name, other in (("text", "listing"), ("listing", "text")):
            base = f"{direction}-{name}"
            rows.append((base, base, {}))
            for key, label in AMBIGUITY.items():
                value = READINGS[other][key]
                values = [value]
                if key == "controller.bias_friction":  # and each leg's part alone
                    values = [
                        v for v in ("none", "stance", "swing", "both") if v != READINGS[name][key]
                    ]
                for v in values:
                    flip = {key: v, **{k: READINGS[other][k] for k in ALONG.get(key, ())}}
                    rows.append((f"  {label}: {v}", base, flip))
            rows.append(("  Appendix A contact", base, APPENDIX_A_CONTACT))
    return rows


#: The listing's readings that the text's forward walk survives one at a time, together:
#: all but its g_z clock and the friction in b, then with the stance part of that friction.
SURVIVABLE = {
    "swing.selection": READINGS["listing"]["swing.selection"],
    "swing.error_rate": READINGS["listing"]["swing.error_rate"],
    "controller.model_refresh": READINGS["listing"]["controller.model_refresh"],
    "controller.phase.after_crossing": READINGS["listing"]["controller.phase.after_crossing"],
    "sim.dynamics": READINGS["listing"]["sim.dynamics"],
    "sim.mass_refresh": READINGS["listing"]["sim.mass_refresh"],
}
COMBINATIONS = [
    ("forward-text + listing's S, e-dot, refreshes, hold", "forward-text", SURVIVABLE),
    ("  + stance friction", "forward-text", {**SURVIVABLE, "controller.bias_friction": "stance"}),
    ("backward-text + the same", "backward-text", SURVIVABLE),
]


#: Today's changes on the text's clock: forward-text with each change added alone, and
#: forward with the text's clock (all changes).
TEXT_CHANGES = [
    ("forward-text", "forward-text", {}),
    ("  + sway 9.5 cm", "forward-text", {"reference.sway": "0.095"}),
    ("  + height bound", "forward-text", {"swing.max_height": "0.04"}),
    ("forward, text clock", "forward", {"swing.gz_clock": "last_touchdown"}),
    ("  - sway 9.5 cm", "forward", {"swing.gz_clock": "last_touchdown", "reference.sway": "0.075"}),
    (
        "  - height bound",
        "forward",
        {"swing.gz_clock": "last_touchdown", "swing.max_height": "none"},
    ),
    ("backward-text", "backward-text", {}),
    ("backward, text clock", "backward", {"swing.gz_clock": "last_touchdown"}),
]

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
        **walk_row(result, f),
        "apex_mean": float(np.mean([st.apex for st in landed])) if landed else 0.0,
        "impact_peak_mean": float(np.mean([st.peak_force for st in landed])) if landed else 0.0,
        "impact_rate_mean": float(np.mean([st.peak_rate for st in landed])) if landed else 0.0,
        "landing_speed_mean": float(np.mean([st.landing_speed for st in landed]))
        if landed
        else 0.0,
    }


def _measure(job: tuple[str, str, dict[str, str], float]) -> dict:
    return measure(*job)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument(
        "--only", choices=("readings", "combinations", "changes", "all"), default="all"
    )
    parser.add_argument("--workers", type=int, default=1, help="walks run in parallel")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    variants = []
    if args.only in ("readings", "all"):
        variants += reading_variants() + COMBINATIONS
    if args.only == "combinations":
        variants += COMBINATIONS
    if args.only in ("changes", "all"):
        variants += TEXT_CHANGES + VARIANTS
    rows = []
    head = (
        f"{'variant':24s} {'outcome':8s} {'stood':>6s} {'TD':>3s} {'clean':>5s} {'dz cm':>6s} "
        f"{'tilt':>5s} {'x mm':>5s} {'y mm':>5s} {'apex':>5s} {'F30 N':>6s} {'kN/s':>5s} "
        f"{'v m/s':>5s}"
    )
    print(head)
    jobs = [(name, base, overrides, args.duration) for name, base, overrides in variants]
    with ProcessPoolExecutor(args.workers) as pool:  # results in order: deterministic print
        results = list(pool.map(_measure, jobs)) if args.workers > 1 else map(_measure, jobs)
        for (name, _, _), r in zip(variants, results, strict=True):
            _print_row(name, r)
            rows.append(r)
    if args.only in ("readings", "combinations"):
        _write(args.json, rows, [])
        return
    steps = scenario("stand-steps").execute()
    responses = step_responses(steps.log, StepReference())
    print("\nstand-steps: settling time (5 % band) and share of the step reached")
    for resp in responses:
        settle, share = resp.settling_time, resp.reached
        print(f"  {resp.time:5.1f} s {resp.coordinate:5s} {settle:5.2f} s {share:5.3f}")
    _write(args.json, rows, responses)


def _write(path: Path | None, rows: list[dict], responses: list) -> None:
    if path:
        payload = {"walks": rows, "stand_steps": [dataclasses.asdict(x) for x in responses]}
        path.write_text(json.dumps(payload, indent=1))
        print(f"wrote {path}")


def _print_row(name: str, r: dict) -> None:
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


if __name__ == "__main__":
    main()
