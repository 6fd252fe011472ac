"""Plant step rate: hybrid-walk's sim against MuJoCo on the same robot, side by side.

    python benchmarks/plant_step.py [--repeats 15] [--steps 1000] [--json PATH]

Cases: standing on all 8 corners (stand-up posture, settled under a joint PD, then timed
with the settled torque held constant) and flight (5 m up, random joint velocities). Both
engines at h = 0.5 ms with the same masses, inertias, joint damping (5 N m s/rad) and
friction (0.7); MuJoCo's robot is :mod:`sim.mjcf`'s, built from the same URDF through
Pinocchio (hinges, the free trunk, a small sphere at each foot corner, a plane), stepped
here by ``mj_step`` alone (the plant of :mod:`sim.mujoco_plant` adds its readout: see
benchmarks/plants.py). MuJoCo is an optional extra (``pip install .[bench]``). Figures
are medians over repeats.

Also: ABA against CRBA + Cholesky for the plant's forward dynamics, and how close the two
engines' standing corner normal forces are (statics fixes only their sum; the split
between heel and toe depends on each engine's contact compliance).
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from hybrid_walk.mari2 import MARI2, SIDES, URDF_PATH, corner_frames
from sim import MujocoParams, SimParams, Simulator, mjcf_from_pinocchio

KP, KD = 5000.0, 30.0


def median_us(fn: object, steps: int, repeats: int) -> tuple[float, float]:
    out = []
    for _ in range(repeats):
        out.append(fn() / steps * 1e6)  # type: ignore[operator]
    return float(np.median(out)), float(np.min(out))


def bench_ours(sim: Simulator, q: np.ndarray, v: np.ndarray, tau: np.ndarray, steps: int):
    def run() -> float:
        sim.reset(q, v)
        step = sim.step
        t0 = time.perf_counter()
        for _ in range(steps):
            step(tau)
        return time.perf_counter() - t0

    return run


def settle_ours(dynamics: str) -> tuple[Simulator, np.ndarray, np.ndarray, np.ndarray]:
    sim = Simulator(SimParams(dynamics=dynamics))
    q_ref = sim.stand_up_configuration(clearance=0.02)
    sim.reset(q_ref)
    for _ in range(int(3.0 / sim.params.dt)):
        sim.step(KP * (q_ref[7:] - sim.q[7:]) - KD * sim.v[6:])
    tau = KP * (q_ref[7:] - sim.q[7:]) - KD * sim.v[6:]
    return sim, sim.q, sim.v, tau


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    steps, repeats = args.steps, args.repeats
    res: dict[str, object] = {"machine": platform.processor() or platform.machine()}

    # -- ours: ABA and CRBA, standing and flight ------------------------------------------
    ours: dict[str, dict[str, float]] = {}
    for dyn in ("aba", "crba"):
        sim, q, v, tau = settle_ours(dyn)
        stand = median_us(bench_ours(sim, q, v, tau, steps), steps, repeats)
        assert sim.corner_contact.all(), "the standing case lost a corner"
        rng = np.random.default_rng(0)
        qf = sim.standing_configuration(clearance=5.0)
        vf = np.zeros(18)
        vf[6:] = rng.uniform(-1, 1, 12)
        flight = median_us(bench_ours(sim, qf, vf, np.zeros(12), steps), steps, repeats)
        assert not sim.corner_contact.any()
        ours[dyn] = {
            "standing": stand[0],
            "standing_min": stand[1],
            "flight": flight[0],
            "flight_min": flight[1],
        }
    res["ours_us"] = ours
    sim, q_st, v_st, tau_st = settle_ours("aba")
    f_ours = sim.corner_force[:, 2].copy()

    # -- MuJoCo ---------------------------------------------------------------------------
    try:
        import mujoco
    except ImportError:
        mujoco = None
    mj: dict[str, float] = {}
    f_mj = None
    if mujoco is not None:
        model = pin.buildModelFromUrdf(str(URDF_PATH), pin.JointModelFreeFlyer())
        m = mujoco.MjModel.from_xml_string(mjcf_from_pinocchio(model, MujocoParams(dt=5e-4)))
        d = mujoco.MjData(m)
        names = [model.names[j] for j in range(2, model.njoints)]
        qadr = np.array([m.joint(n).qposadr[0] for n in names])
        vadr = np.array([m.joint(n).dofadr[0] for n in names])
        q_ref = sim.stand_up_configuration(clearance=0.02)
        d.qpos[0:3] = q_ref[0:3]  # spheres' bottoms at the corners
        d.qpos[3:7] = [q_ref[6], q_ref[3], q_ref[4], q_ref[5]]
        d.qpos[qadr] = q_ref[7:]
        mujoco.mj_forward(m, d)
        for _ in range(int(3.0 / 5e-4)):
            d.qfrc_applied[vadr] = KP * (q_ref[7:] - d.qpos[qadr]) - KD * d.qvel[vadr]
            mujoco.mj_step(m, d)
        qs, vs = d.qpos.copy(), d.qvel.copy()
        tau_mj = d.qfrc_applied.copy()
        # Normal force per corner sphere.
        gid = {m.geom(n).id: k for k, n in enumerate(n for s in SIDES for n in corner_frames(s))}
        f_mj = np.zeros(8)
        buf = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            k = gid.get(c.geom1, gid.get(c.geom2))
            if k is not None:
                mujoco.mj_contactForce(m, d, i, buf)
                f_mj[k] += buf[0]

        def run_mj(qpos: np.ndarray, qvel: np.ndarray, nstep: bool) -> float:
            d.qpos[:], d.qvel[:], d.time = qpos, qvel, 0.0
            d.qfrc_applied[:] = tau_mj if qpos is qs else 0.0
            mujoco.mj_forward(m, d)
            t0 = time.perf_counter()
            if nstep:
                mujoco.mj_step(m, d, nstep=steps)
            else:
                step = mujoco.mj_step
                for _ in range(steps):
                    step(m, d)
            return time.perf_counter() - t0

        mj["standing_python"] = median_us(lambda: run_mj(qs, vs, False), steps, repeats)[0]
        mj["standing_c"] = median_us(lambda: run_mj(qs, vs, True), steps, repeats)[0]
        ncon = d.ncon
        qfl = qs.copy()
        qfl[2] += 5.0
        vfl = np.zeros(m.nv)
        vfl[vadr] = np.random.default_rng(0).uniform(-1, 1, 12)
        mj["flight_python"] = median_us(lambda: run_mj(qfl, vfl, False), steps, repeats)[0]
        mj["flight_c"] = median_us(lambda: run_mj(qfl, vfl, True), steps, repeats)[0]
        mj["standing_contacts"] = ncon
        res["mujoco_us"] = mj
        res["mujoco_version"] = mujoco.__version__

    # -- table ----------------------------------------------------------------------------
    a = ours["aba"]
    print(f"Plant step, h = 0.5 ms, median of {repeats} x {steps} steps [us/step]")
    head = ("sim ABA", "sim CRBA", "MuJoCo py", "MuJoCo C", "ABA/MuJoCo C")
    print(f"{'case':24s} " + " ".join(f"{h:>12s}" for h in head))
    for case in ("standing", "flight"):
        label = case + (" (8 corners)" if case == "standing" else "")
        cells = [a[case], ours["crba"][case]]
        if mj:
            cells += [mj[case + "_python"], mj[case + "_c"], a[case] / mj[case + "_c"]]
        row = f"{label:24s} " + " ".join(f"{x:12.2f}" for x in cells)
        print(row)
    print(f"steps per second, standing: sim {1e6 / a['standing']:.0f}", end="")
    if mj:
        print(f", MuJoCo (C loop) {1e6 / mj['standing_c']:.0f}", end="")
    print()
    mg = sim.mass * MARI2.gravity
    forces: dict[str, object] = {"mg": mg, "sim_sum": float(f_ours.sum()), "sim": f_ours.tolist()}
    print(f"standing normal forces [N], m g = {mg:.1f}")
    print("  sim:    " + " ".join(f"{x:6.1f}" for x in f_ours) + f"   sum {f_ours.sum():.2f}")
    if f_mj is not None:
        diff = np.abs(f_mj - f_ours)
        print("  MuJoCo: " + " ".join(f"{x:6.1f}" for x in f_mj) + f"   sum {f_mj.sum():.2f}")
        print(
            f"  max |difference| per corner {diff.max():.1f} N "
            f"({diff.max() / (mg / 8):.1%} of m g / 8); "
            f"heel/toe share sim {f_ours[[0, 2, 4, 6]].sum() / f_ours.sum():.3f}, "
            f"MuJoCo {f_mj[[0, 2, 4, 6]].sum() / f_mj.sum():.3f}"
        )
        forces.update(
            mujoco=f_mj.tolist(),
            mujoco_sum=float(f_mj.sum()),
            max_abs_diff=float(diff.max()),
        )
    res["standing_normal_forces_N"] = forces
    if args.json is not None:
        args.json.write_text(json.dumps(res, indent=2))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
