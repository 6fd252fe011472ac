"""Issue 12's changes, each on and off, on the 40 s walks and under model error.

Walks (every step logged, for the impacts): ``forward`` and ``backward`` (today's
baseline), each with the soft landing alone (``swing.landing = profile``), the integral
action alone (``controller.gains`` of ``hybrid_walk.scenarios.ROBUST_CONTROLLER``), both
(``forward-robust``, ``backward-robust``), both with the load-transfer ramp, and
``forward-stiff``, the position-controlled baseline of the soft-landing claim. Printed per
walk: outcome, touch-downs (clean), trunk height error (max after 1 s), tilt, x and y RMS,
landing speed (sole's downward speed over the 10 ms before first contact: mean and
largest), the converged impact figures of :mod:`hybrid_walk.metrics` (the landing foot's
normal-force impulse over the first 30 ms and its 50 Hz low-passed peak, means) and the
raw peak normal force and force rate in the 30 ms after contact (mean and largest).
``--plant mujoco`` runs the walks and the model error on MuJoCo instead.

Model error (plant only, the controller's model nominal, ``mismatch.*``): trunk mass +20 %
and -20 %, and a 10 kg payload 20 cm ahead of and 20 cm beside the trunk's centre of mass
(``mismatch.payload_mass``, ``mismatch.payload_offset``), each walk
without and with the integral action, and with both changes; the figure of issue 12 is the
height error after the first 5 s.

    python benchmarks/robust.py [--duration 40] [--workers 2] [--only walks|model]
                                [--plant sim|mujoco] [--json PATH] [--set KEY=VALUE ...]

``--set`` overrides, on top of every variant's, a scenario parameter of the model-error
walks (as ``hybrid-walk run --set``), e.g. ``--set controller.sway_width.centre_rate=0.1``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from rows import walk_row

from hybrid_walk.metrics import walk_figures
from hybrid_walk.scenarios import (
    ROBUST_CONTROLLER,
    ROBUST_DWELL,
    ROBUST_DWELL2,
    ROBUST_PAYLOAD,
    ROBUST_RAMP,
    ROBUST_SOFT,
    ROBUST_SOFT2,
    ROBUST_SWING,
    ROBUST_TOUCH,
    scenario,
    with_overrides,
)

LOAD_TRANSFER = {"controller.load_transfer_time": "0.1"}

#: (label, scenario, overrides): each change alone on the baseline, then both.
WALKS = [
    (label, f"{d}{base}", overrides)
    for d in ("forward", "backward")
    for label, base, overrides in (
        (d, "", {}),
        ("  + soft landing", "", ROBUST_SWING),
        ("  + integral action", "", ROBUST_CONTROLLER),
        (f"{d}-robust (both)", "-robust", {}),
        ("  + load transfer 0.1 s", "-robust", LOAD_TRANSFER),
    )
] + [("forward-stiff", "forward-stiff", {})]

#: Plant cases: (label, ``mismatch.*`` overrides of the plant's robot).
PLANTS = [
    ("nominal", {}),
    ("trunk mass +20 %", {"mismatch.trunk_mass": "1.2"}),
    ("trunk mass -20 %", {"mismatch.trunk_mass": "0.8"}),
    ("10 kg, 20 cm ahead", {"mismatch.payload_mass": "10", "mismatch.payload_offset": "0.2,0,0"}),
    ("10 kg, 20 cm aside", {"mismatch.payload_mass": "10", "mismatch.payload_offset": "0,0.2,0"}),
]
#: Controllers under model error: (label, scenario suffix, overrides).
MODEL_VARIANTS = [
    ("baseline", "", {}),
    ("+ integral", "", ROBUST_CONTROLLER),
    ("robust", "-robust", {}),
    ("push", "-push", {}),
    ("hold", "-hold", {}),
    # HOLD without ROBUST_PAYLOAD's late call, and with ROBUST_RAMP (not in HOLD: the ramp
    # undoes the late call's landings with the payload aside, tests/test_late_call.py).
    ("hold-late", "-hold", {key: "none" for key in ROBUST_PAYLOAD}),
    ("hold+ramp", "-hold", ROBUST_RAMP),
    ("hold+touch", "-hold", ROBUST_TOUCH),  # (experimental: the landing's sensed ground)
    ("hold+soft", "-hold", ROBUST_SOFT),  # (experimental: touch, ramp, the growth rule)
    ("hold+soft2", "-hold", ROBUST_SOFT2),  # (experimental: soft, landing back in time)
    ("hold+dwell", "-hold", ROBUST_DWELL),  # (experimental: the ramp held in a long double support)
    ("hold+dwell2", "-hold", ROBUST_DWELL2),  # (experimental: + the outward error held)
]


def measure(job: tuple) -> dict:
    """Run one walk (every step logged) and measure it."""
    label, name, overrides, duration, mismatch, plant = job
    changes = {**overrides, **mismatch, "run.duration": str(duration), "plant": plant}
    s = with_overrides(scenario(name), changes)
    s = dataclasses.replace(s, run=dataclasses.replace(s.run, log_every=1))
    result = s.execute()
    f = walk_figures(result.log, s.direction)
    late = walk_figures(result.log, s.direction, settle=5.0)
    landed = [st for st in f.steps if st.contact is not None and st.touchdown is not None]

    def stat(key: str, how) -> float:
        return float(how([getattr(st, key) for st in landed])) if landed else float("nan")

    return {
        "variant": label.strip(),
        "scenario": name,
        "overrides": overrides,
        "plant": mismatch,
        **walk_row(result, f),
        "alternating": f.alternating,
        "height_error_after_5s": late.height_error_max,
        "landing_speed_mean": stat("landing_speed", np.mean),
        "landing_speed_max": stat("landing_speed", np.max),
        "impact_peak_mean": stat("peak_force", np.mean),
        "impact_peak_max": stat("peak_force", np.max),
        "impact_rate_mean": stat("peak_rate", np.mean),
        "impact_rate_max": stat("peak_rate", np.max),
        "impulse_30ms_mean": stat("impulse_30ms", np.mean),
        "peak_force_lp_mean": stat("peak_force_lp", np.mean),
    }


def _run(jobs: list[tuple], workers: int) -> list[dict]:
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:  # results in order: deterministic print
            return list(pool.map(measure, jobs))
    return [measure(job) for job in jobs]


WALK_HEAD = (
    f"{'variant':26s} {'outcome':8s} {'stood':>5s} {'TD (clean)':>10s} {'dz cm':>5s} "
    f"{'tilt':>5s} {'x mm':>5s} {'y mm':>5s} {'v cm/s mean/max':>15s} {'J30 N s':>7s} "
    f"{'F_lp N':>6s} {'F30 N mean/max':>14s} {'kN/s mean/max':>13s}"
)


def _walk_row(r: dict) -> str:
    row = (
        f"{r['variant']:26s} {r['outcome']:8s} {r['stood']:5.1f} "
        f"{r['touchdowns']:4d} ({r['clean_steps']:2d})  {100 * r['height_error_max']:5.2f} "
        f"{r['tilt_max_deg']:5.2f} {1e3 * r['x_rms']:5.1f} {1e3 * r['y_rms']:5.1f} "
        f"{100 * r['landing_speed_mean']:7.2f}/{100 * r['landing_speed_max']:5.2f}  "
        f"{r['impulse_30ms_mean']:7.2f} {r['peak_force_lp_mean']:6.0f} "
        f"{r['impact_peak_mean']:7.0f}/{r['impact_peak_max']:5.0f}  "
        f"{r['impact_rate_mean'] / 1e3:6.1f}/{r['impact_rate_max'] / 1e3:5.1f}"
    )
    if r["outcome"] != "ok":
        row += f"\n{'':26s} {r['message']}"
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument("--workers", type=int, default=1, help="walks run in parallel")
    parser.add_argument("--only", choices=("walks", "model", "all"), default="all")
    parser.add_argument("--plant", choices=("sim", "mujoco"), default="sim")
    parser.add_argument("--json", type=Path)
    parser.add_argument(
        "--variants",
        default="baseline,+ integral,robust",
        help="model-error controllers, of: " + ", ".join(v[0] for v in MODEL_VARIANTS),
    )
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    bad = [item for item in args.set if "=" not in item]
    if bad:
        parser.error(f"--set takes KEY=VALUE, got {', '.join(bad)}")
    extra = dict(item.split("=", 1) for item in args.set)
    variants = [v for v in MODEL_VARIANTS if v[0] in args.variants.split(",")]
    out: dict = {"duration": args.duration, "plant": args.plant}
    if args.only in ("walks", "all"):
        jobs = [(label, name, ov, args.duration, {}, args.plant) for label, name, ov in WALKS]
        print(WALK_HEAD)
        out["walks"] = _run(jobs, args.workers)
        for r, (label, _, _) in zip(out["walks"], WALKS, strict=True):
            print(_walk_row({**r, "variant": label}), flush=True)
    if args.only in ("model", "all"):
        jobs, keys = [], []
        for plant, mismatch in PLANTS:
            for d in ("forward", "backward"):
                for label, suffix, ov in variants:
                    overrides = {**ov, **extra}
                    jobs.append((label, d + suffix, overrides, args.duration, mismatch, args.plant))
                    keys.append((plant, d, label))
        rows = _run(jobs, args.workers)
        for r, (plant, _, _) in zip(rows, keys, strict=True):
            r["plant"] = plant
        out["model_error"] = rows
        print("\nModel error (plant only): trunk height error after 5 s [cm] / tilt [deg]")
        labels = [label for label, _, _ in variants]
        cells = [f"{d} {label}" for d in ("forward", "backward") for label in labels]
        print(f"{'plant':20s} " + " ".join(f"{c:>22s}" for c in cells))
        by = {k: r for k, r in zip(keys, rows, strict=True)}
        for plant, _ in PLANTS:
            line = []
            for d in ("forward", "backward"):
                for label in labels:
                    r = by[(plant, d, label)]
                    fig = f"{100 * r['height_error_after_5s']:.2f} / {r['tilt_max_deg']:.2f}"
                    if r["outcome"] != "ok":
                        fig = f"{r['outcome']} {r['stood']:.1f} s"
                    line.append(f"{fig:>22s}")
            print(f"{plant:20s} " + " ".join(line), flush=True)
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
