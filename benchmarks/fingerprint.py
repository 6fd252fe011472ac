"""Fingerprints of walks: a hash of every control tick's outputs, to compare code versions.

Runs each scenario (presets, and presets with pushes and terrain that reach the step
adjustment, the step timing and the ground estimate's paths) for ``--duration`` seconds
and hashes, every tick, the torques, planned forces, wrench and residual, the swing
gravity, the trunk target, the phase and the QP status, then the final state. Two code
versions give the same hash only if their walks are bit-identical. ``--json PATH``
writes the fingerprints; ``--compare PATH`` prints, per walk, whether they match the
ones written by another version (e.g. main's: run this script from each worktree).

    python benchmarks/fingerprint.py [--duration 8] [--walks forward,...] [--json f.json]
    python benchmarks/fingerprint.py --compare f.json
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path

import numpy as np

from hybrid_walk.runner import check_fall
from hybrid_walk.scenarios import ROBUST_NSTEP, ROBUST_TIMING, scenario, with_overrides

#: name: (preset, overrides); the perturbed ones reach the issue-12 changes' branches.
WALKS: dict[str, tuple[str, dict[str, str]]] = {
    name: (name, {})
    for name in (
        "forward",
        "backward",
        "forward-thesis",
        "backward-thesis",
        "vg-forward",
        "forward-robust",
        "backward-robust",
        "forward-push",
        "backward-push",
        "forward-stance",
        "backward-stance",
        "forward-hold",
        "backward-hold",
    )
}
WALKS.update(
    {
        # The hold presets run their controller at 1 kHz (ROBUST_RATE): this one at 2 kHz.
        "forward-hold@1": ("forward-hold", {"run.control_every": "1"}),
        "forward-hold+push-single-0": (
            "forward-hold",
            {"push.impulse": "20", "push.phase": "single", "push.step": "2"},
        ),
        "backward-hold+push-single-90": (
            "backward-hold",
            {"push.impulse": "20", "push.direction": "-90", "push.phase": "single"},
        ),
        "forward-push+push-double-180": (
            "forward-push",
            {"push.impulse": "30", "push.direction": "180", "push.phase": "double"},
        ),
        "forward-hold+early+push": (
            "forward-hold",
            {
                "controller.step_adjustment.early_margin": "0.01",
                "push.impulse": "30",
                "push.time": "3.1",
            },
        ),
        "forward-hold+nstep+push-double-0": (
            "forward-hold",
            {**ROBUST_TIMING, **ROBUST_NSTEP, "push.impulse": "37.5", "push.phase": "double"},
        ),
        "forward-hold+slope-3": (
            "forward-hold",
            {"terrain.kind": "slope", "terrain.angle": "3"},
        ),
        "forward-hold+stairs": (
            "forward-hold",
            {"terrain.kind": "stairs", "controller.ground.step_clearance": "0.07"},
        ),
    }
)


def fingerprint(name: str, overrides: dict[str, str], duration: float) -> dict:
    """The hash of the walk's tick outputs and its outcome."""
    s = with_overrides(scenario(name), {**overrides, "run.duration": str(duration)}).resolved()
    sensor = s.contact_sensor()
    controller, plant = s.build()
    digest = hashlib.sha256()
    outcome = "ok"
    for k in range(int(round(duration / plant.dt))):
        if k % s.run.control_every == 0:
            out = controller.compute(plant.t, plant.q, plant.v, sensor(plant.corner_force))
            status = np.array([int(out.phase), out.qp_status], dtype=float)
            for a in (out.tau, out.forces, out.wrench, out.wrench_residual, out.swing_gravity):
                digest.update(np.ascontiguousarray(a, dtype=float).tobytes())
            for a in (out.target.position, out.target.velocity, status):
                digest.update(np.ascontiguousarray(a, dtype=float).tobytes())
        plant.step(out.tau)
        try:
            check_fall(plant.t, plant.q, s.run)
        except RuntimeError as exc:
            outcome = str(exc)
            break
    digest.update(plant.q.tobytes())
    return {"hash": digest.hexdigest()[:16], "outcome": outcome}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=8.0, help="walk length [s]")
    parser.add_argument("--walks", help="comma-separated names of WALKS (default: all)")
    parser.add_argument("--json", type=Path, help="write the fingerprints here")
    parser.add_argument("--compare", type=Path, help="compare with these fingerprints")
    args = parser.parse_args()
    reference = json.loads(args.compare.read_text()) if args.compare else None
    if reference is not None:
        duration, names = reference["duration"], list(reference["walks"])
    else:
        duration = args.duration
        names = args.walks.split(",") if args.walks else list(WALKS)
    unknown = [n for n in names if n not in WALKS]
    if unknown:
        raise SystemExit(f"unknown walks {unknown}; known: {', '.join(WALKS)}")
    results = {}
    for n in names:
        results[n] = fingerprint(*WALKS[n], duration)
        verdict = ""
        if reference is not None:
            same = reference["walks"][n] == results[n]
            verdict = "  identical" if same else "  DIFFERS"
        print(f"{n:36s} {results[n]['hash']}  {results[n]['outcome'][:40]}{verdict}", flush=True)
    if args.json:
        args.json.write_text(json.dumps({"duration": duration, "walks": results}, indent=1))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
