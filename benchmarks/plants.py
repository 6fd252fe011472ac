"""Two plants, one controller: the walks on sim and on MuJoCo, side by side.

    python benchmarks/plants.py [--duration 40] [--walks forward,backward] [--json PATH]

Runs each walk (``stand-steps``, ``forward``, ``backward``, ``forward-stiff``, the thesis
presets, ``vg-forward``) on ``sim`` and on MuJoCo (:mod:`sim.mujoco_plant`, its default
contact settings), logged every plant step, and prints one table: outcome and end time,
touchdowns (clean), height error, tilt, trunk x / y RMS, saturated steps, and the impact
figures (means over the touchdowns, :func:`hybrid_walk.metrics.walk_figures`: the sole's
landing speed, the normal-force impulse over 10 and 30 ms, the 50 Hz low-passed peak, the
raw peak; the JSON has all of ``IMPACT_FIGURES``), stance-foot drift (largest horizontal travel
of the supporting sole over one single support), the deepest corner (corner frames below
the ground, from the logged q), and for the MuJoCo row the largest distance between the
two plants' trunk paths over their common time. Then each plant's step cost, measured
here in the same process, standing on 8 corners with a held torque: ``sim`` 's step,
MuJoCo's plant step, and of it MuJoCo alone (``mj_step``; and the ``mj_step2`` +
``mj_step1`` + ``mj_forwardSkip`` the plant calls) and the Python readout. ``--duration``
caps every walk's length (the presets: 18.5 s for stand-steps, 40 s for the walks).
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from hybrid_walk.log import RunLog
from hybrid_walk.mari2 import SIDES, corner_frames
from hybrid_walk.metrics import IMPACT_FIGURES, step_responses, walk_figures
from hybrid_walk.phase import Phase
from hybrid_walk.references import StepReference
from hybrid_walk.scenarios import scenario, with_overrides

WALKS = (
    "stand-steps",
    "forward",
    "backward",
    "forward-stiff",
    "forward-thesis",
    "backward-thesis",
    "vg-forward",
)
PLANTS = ("sim", "mujoco")
#: The impact figures in the table (units), means over the touchdowns.
IMPACT = {
    "landing_speed": "m/s",
    "impulse_10ms": "N s",
    "impulse_30ms": "N s",
    "peak_force_lp": "N",
    "peak_force": "N",
}


def stance_drift(log: RunLog) -> float:
    """Largest horizontal travel [m] of the supporting sole within one single support."""
    phase, sole = log["phase"], log["sole_pos"]
    worst, k, n = 0.0, 0, len(phase)
    while k < n:
        if phase[k] == Phase.DOUBLE:
            k += 1
            continue
        end = k
        while end < n and phase[end] == phase[k]:
            end += 1
        s = SIDES.index("r" if phase[k] == Phase.RIGHT else "l")
        xy = sole[k:end, s, :2]
        worst = max(worst, float(np.linalg.norm(xy - xy[0], axis=1).max()))
        k = end
    return worst


def corner_depth(log: RunLog, model: pin.Model, every: int = 1) -> float:
    """Deepest corner frame below z = 0 [m] over the logged configurations."""
    data = model.createData()
    ids = [model.getFrameId(n) for s in SIDES for n in corner_frames(s)]
    deepest = 0.0
    for q in log["q"][::every]:
        pin.framesForwardKinematics(model, data, q)
        deepest = max(deepest, max(-data.oMf[i].translation[2] for i in ids))
    return deepest


def walk(
    name: str, plant: str, duration: float | None, model: pin.Model
) -> tuple[dict, np.ndarray, np.ndarray]:
    """Run one walk on one plant; its figures and its trunk path."""
    s = scenario(name)
    overrides = {"plant": plant, "run.log_every": "1"}
    if duration is not None:
        overrides["run.duration"] = str(min(duration, s.run.duration))
    s = with_overrides(s, overrides)
    result = s.execute()
    log = result.log
    f = walk_figures(log, s.direction)
    row = {
        "outcome": result.outcome,
        "end": float(log["t"][-1]) if len(log) else 0.0,
        "message": result.message,
        "wall": result.wall_time,
        "touchdowns": f.touchdowns,
        "clean": f.clean_steps,
        "alternating": f.alternating,
        "height_error_max": f.height_error_max,
        "tilt_max": f.tilt_max,
        "x_rms": f.x_rms,
        "y_rms": f.y_rms,
        "stance_drift": stance_drift(log),
        "corner_depth": corner_depth(log, model),
        "saturated_steps": int(sum(f.saturated_steps.values())),
        "impact": {k: f.impacts.get(k, float("nan")) for k in IMPACT_FIGURES},
        "plant_meta": log.meta.get("plant", {}),
    }
    if name == "stand-steps" and result.ok and s.run.duration >= scenario(name).run.duration:
        responses = step_responses(log, StepReference())
        row["settling"] = [r.settling_time for r in responses]
    return row, log["t"].copy(), log["q"][:, :3].copy()


def path_gap(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> float:
    """max over the common samples of |p_a - p_b| [m] (same log times)."""
    n = min(len(a[0]), len(b[0]))
    assert np.allclose(a[0][:n], b[0][:n]), "the logs are not on one time grid"
    return float(np.linalg.norm(a[1][:n] - b[1][:n], axis=1).max()) if n else 0.0


def _median_us(fn, steps: int, repeats: int) -> float:  # noqa: ANN001
    return float(np.median([fn(steps) / steps * 1e6 for _ in range(repeats)]))


def step_costs(steps: int = 1000, repeats: int = 15) -> dict:
    """Per-step cost [us] of each plant standing, measured in turns in this process."""
    import mujoco

    from hybrid_walk.model import RobotModel
    from hybrid_walk.posture import stand_configuration
    from sim import Simulator
    from sim.mujoco_plant import MujocoPlant

    q0 = stand_configuration(RobotModel(), 0.527, -0.05)
    q0[2] += 0.0002
    plants = {"sim": Simulator(q=q0), "mujoco": MujocoPlant(q=q0)}
    held = {}
    for key, p in plants.items():  # settle 2 s under a joint PD, then hold its torque
        for _ in range(4000):
            tau = 5000.0 * (q0[7:] - p.q[7:]) - 30.0 * p.v[6:]
            p.step(tau)
        held[key] = (p.q, p.v, tau)

    def plant_loop(key: str):  # noqa: ANN202
        p = plants[key]
        q, v, tau = held[key]

        def run(n: int) -> float:
            p.reset(q, v)
            step = p.step
            t0 = time.perf_counter()
            for _ in range(n):
                step(tau)
            return time.perf_counter() - t0

        return run

    mj = plants["mujoco"]
    m, d = mj.mj_model, mj.mj_data

    def raw(kind: str):  # noqa: ANN202
        q, v, tau = held["mujoco"]

        def run(n: int) -> float:
            mj.reset(q, v)
            d.ctrl[:] = tau
            t0 = time.perf_counter()
            if kind == "mj_step":
                for _ in range(n):
                    mujoco.mj_step(m, d)
            else:
                for _ in range(n):
                    mujoco.mj_step2(m, d)
                    mujoco.mj_step1(m, d)
                    mujoco.mj_forwardSkip(m, d, mujoco.mjtStage.mjSTAGE_VEL, 1)
            return time.perf_counter() - t0

        return run

    def readout(n: int) -> float:
        mj.reset(*held["mujoco"][:2])
        t0 = time.perf_counter()
        for _ in range(n):
            mj._read_contacts()
            mj._read_state(d.qpos, d.qvel, mj._q, mj._v)
        return time.perf_counter() - t0

    cases = {
        "sim step": plant_loop("sim"),
        "MuJoCo plant step": plant_loop("mujoco"),
        "  mj_step alone": raw("mj_step"),
        "  mj_step2 + mj_step1 + mj_forwardSkip": raw("split"),
        "  Python readout (contacts, q, v)": readout,
    }
    samples: dict[str, list[float]] = {k: [] for k in cases}
    for _ in range(repeats):  # in turns: the load of a shared machine hits all alike
        for key, fn in cases.items():
            samples[key].append(fn(steps) / steps * 1e6)
    return {k: float(np.median(v)) for k, v in samples.items()}


def _cell(row: dict, key: str, scale: float = 1.0, fmt: str = ".1f") -> str:
    return f"{row[key] * scale:{fmt}}"


def table(results: dict, gaps: dict) -> str:
    """Markdown table, one row per walk and plant."""
    head = [
        "walk",
        "plant",
        "outcome (end s)",
        "touchdowns (clean)",
        "height err mm",
        "tilt deg",
        "x / y RMS mm",
        "saturated steps",
        *[f"{k} {unit}" for k, unit in IMPACT.items()],
        "stance drift mm",
        "corner depth mm",
        "path gap mm",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, rows in results.items():
        for plant, r in rows.items():
            cells = [
                name,
                plant,
                f"{r['outcome']} ({r['end']:.2f})",
                f"{r['touchdowns']} ({r['clean']})",
                _cell(r, "height_error_max", 1e3),
                _cell(r, "tilt_max", 180 / np.pi, ".2f"),
                f"{r['x_rms'] * 1e3:.1f} / {r['y_rms'] * 1e3:.1f}",
                str(r["saturated_steps"]),
                *[f"{r['impact'][k]:.3g}" for k in IMPACT],
                _cell(r, "stance_drift", 1e3, ".2f"),
                _cell(r, "corner_depth", 1e3, ".2f"),
                f"{gaps[name] * 1e3:.2f}" if plant == "mujoco" else "",
            ]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=None, help="cap on each walk [s]")
    ap.add_argument(
        "--walks", default=",".join(WALKS), help="comma-separated scenarios ('': step cost only)"
    )
    ap.add_argument("--steps", type=int, default=1000, help="steps per step-cost sample")
    ap.add_argument("--repeats", type=int, default=15, help="step-cost samples")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    import mujoco

    from hybrid_walk.mari2 import URDF_PATH

    model = pin.buildModelFromUrdf(str(URDF_PATH), pin.JointModelFreeFlyer())
    results: dict[str, dict[str, dict]] = {}
    gaps: dict[str, float] = {}
    for name in filter(None, args.walks.split(",")):
        paths = {}
        results[name] = {}
        for plant in PLANTS:
            row, t, p = walk(name, plant, args.duration, model)
            results[name][plant] = row
            paths[plant] = (t, p)
            print(f"{name:16s} {plant:7s} {row['outcome']:8s} {row['end']:6.2f} s "
                  f"(wall {row['wall']:.0f} s)", flush=True)  # fmt: skip
        gaps[name] = path_gap(paths["sim"], paths["mujoco"])
    if results:
        print(f"\nBoth plants at 0.5 ms, logged every step; MuJoCo {mujoco.__version__}, defaults")
        print(table(results, gaps))
    if "stand-steps" in results:
        for plant in PLANTS:
            settle = results["stand-steps"][plant].get("settling", [])
            print(f"stand-steps settling times on {plant}: " + " ".join(f"{x:.2f}" for x in settle))
    costs = step_costs(args.steps, args.repeats)
    print()
    print(f"Step cost, standing on 8 corners, medians of {args.repeats} x {args.steps} steps")
    for key, us in costs.items():
        print(f"  {key:42s} {us:7.1f} us")
    if args.json is not None:
        out = {
            "machine": platform.processor() or platform.machine(),
            "mujoco_version": mujoco.__version__,
            "duration_cap": args.duration,
            "walks": results,
            "path_gap_m": gaps,
            "step_cost_us": costs,
        }
        args.json.write_text(json.dumps(out, indent=1, default=str))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
