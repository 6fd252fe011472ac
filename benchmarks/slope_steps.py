"""Step by step on a slope, from a run log: what the swing and the stance feet did.

Per swing (lift-off to touchdown): its duration; from 50 ms after lift-off to its first
contact (:func:`hybrid_walk.metrics.steps`, or the touchdown if none was seen), the
swing foot's lowest and highest corner above the terrain (the trailing toe's clearance,
the leading heel's lift) and the normal-force impulse its corners took from the ground
(a scuff: 0 for a clean swing); the CoM's margin over the stance foot's leading edge in the walking
direction at touchdown (negative: the CoM has passed the edge, the foot rolls on it);
then per stance the planted sole's slide along x (its four corners loaded), and the
plane fitted through the stance corners (:class:`hybrid_walk.ground.GroundEstimate`)
against the terrain. Written for issue 12's fall of ``backward-hold`` going backward up
5 deg on MuJoCo (README, "Beyond the thesis").

    python benchmarks/slope_steps.py runs/x/log.npz
    python benchmarks/slope_steps.py --run backward-hold --plant mujoco --angle -5
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import pinocchio as pin

from hybrid_walk.ground import GroundEstimate, GroundParams
from hybrid_walk.log import RunLog
from hybrid_walk.mari2 import FOOT_CORNERS, corner_frames
from hybrid_walk.metrics import log_terrain, steps
from hybrid_walk.model import frame_id, load_model
from hybrid_walk.perturbations import terrain_height
from hybrid_walk.scenarios import scenario, with_overrides

#: Corners 1, 3 of each foot are its heel (D-H z6 = -0.05 m), 2, 4 its toe (+0.15 m).
HEEL, TOE = [0, 2], [1, 3]
PLANTED = 5.0  # [N] a corner loaded


def corner_positions(log: RunLog) -> tuple[np.ndarray, np.ndarray]:
    """The 8 corners (n, 8, 3) and the whole-body CoM (n, 3), world [m], per sample."""
    model = load_model()
    data = model.createData()
    ids = [frame_id(model, f) for side in ("r", "l") for f in corner_frames(side)]
    q = log["q"]
    corners, com = np.zeros((len(q), 8, 3)), np.zeros((len(q), 3))
    for k, qk in enumerate(q):
        com[k] = pin.centerOfMass(model, data, qk)
        pin.updateFramePlacements(model, data)
        corners[k] = [data.oMf[i].translation for i in ids]
    return corners, com


def report(log: RunLog) -> None:
    """Print the swings' and the stances' table of one log."""
    t, force = log["t"], log["corner_force"][:, :, 2]
    corners, com = corner_positions(log)
    terrain = log_terrain(log)
    ground = terrain_height(terrain, corners[:, :, 0], corners[:, :, 1])
    height = corners[:, :, 2] - ground
    direction = float(np.sign(log.meta["parameters"]["reference"]["speed"]) or 1.0)
    dt = float(np.median(np.diff(t)))
    print(
        "| swing | start [s] | duration [s] | lowest corner [mm] | highest [mm] | scuff [N s]"
        " | CoM over the stance edge at touchdown [cm] |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for s in steps(log):
        if s.touchdown is None:
            continue
        k0 = int(np.searchsorted(t, s.start + 0.05))  # after the lift-off's unloading
        landed = s.touchdown if s.contact is None else s.contact  # the swing's first contact
        k1 = max(int(np.searchsorted(t, landed)) - 1, k0 + 1)
        kt = int(np.searchsorted(t, s.touchdown)) - 1
        swing, stance = FOOT_CORNERS[s.side], FOOT_CORNERS["l" if s.side == "r" else "r"]
        edge = corners[kt, stance][:, 0]
        edge = edge.max() if direction > 0 else edge.min()  # toe forward, heel backward
        margin = direction * (edge - com[kt, 0])
        print(
            f"| {s.side} | {s.start:.2f} | {s.touchdown - s.start:.2f} | "
            f"{1e3 * height[k0:k1, swing].min():.1f} | {1e3 * height[k0:k1, swing].max():.1f} | "
            f"{force[k0:k1, swing].sum() * dt:.2f} | {100 * margin:.2f} |"
        )
    fit = GroundEstimate(GroundParams(enabled=True))
    for k, side in enumerate(("r", "l")):
        rows = FOOT_CORNERS[side]
        planted = np.all(force[:, rows] > PLANTED, axis=1)
        both = planted[1:] & planted[:-1]
        slide = np.diff(log["sole_pos"][:, k, 0])[both].sum()
        slopes = [
            math.degrees(math.atan(fit._fit(corners[j, rows])[0][3]))  # s_x
            for j in np.flatnonzero(planted)[::50]
        ]
        print(
            f"{side} foot: planted sole slid {1e3 * slide:.1f} mm along x in all; "
            f"fitted plane {np.mean(slopes):.2f} deg (terrain {terrain.angle:.2f})"
        )


def main() -> None:
    """Command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("log", nargs="?", help="a run log (.npz)")
    parser.add_argument("--run", help="run this scenario instead of reading a log")
    parser.add_argument("--plant", default="sim")
    parser.add_argument("--angle", default="-5", help="slope [deg]")
    parser.add_argument("--duration", default="40")
    parser.add_argument("--set", action="append", default=[], help="KEY=VALUE")
    args = parser.parse_args()
    if args.run:
        overrides = {"plant": args.plant, "terrain.kind": "slope", "terrain.angle": args.angle}
        overrides["run.duration"] = args.duration
        overrides.update(dict(item.split("=", 1) for item in args.set))
        result = with_overrides(scenario(args.run), overrides).execute()
        print(f"{args.run} on {args.plant}, {args.angle} deg: {result.outcome} {result.message}")
        log = result.log
    elif args.log:
        log = RunLog.load(args.log)
    else:
        parser.error("give a log or --run SCENARIO")
    report(log)


if __name__ == "__main__":
    main()
