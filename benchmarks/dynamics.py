"""Time Pinocchio against the reference Newton-Euler recursion (3.15)-(3.33), side by side.

Per robot, each row times two ways of computing the same terms in ONE run: the repeats are
interleaved (A, B, A, B, ...) on the same random states, and the medians reported, so that
the noise of a shared machine hits both alike. Beside each row: the largest relative
difference (max |A - B| / |B|, in the thesis's convention, joints matched by name) over the
states. Robots: Mari-2 (nv 18) and two larger ones of example-robot-data, G1 (nv 35) and
Talos full v2 (nv 50, its mimic joints independent as Pinocchio's parser makes them).

Usage: python benchmarks/dynamics.py [--repeats N] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from hybrid_walk.mari2 import MARI2, URDF_PATH, corner_frames
from hybrid_walk.model import RobotModel, to_thesis_convention
from hybrid_walk.reference_dynamics import ReferenceDynamics, State, example_robot_data_dir

N_STATES = 8
TARGET_S = 2e-3  # each timing sample runs a function for about this long
TICK_TARGET_US = 15.0  # "everything the controller needs in one tick"
GRAVITY = np.array([0.0, 0.0, -MARI2.gravity])
SWING_GRAVITY = np.array([0.0, 0.0, -11.5])  # a virtual gravity (5.1), any vector will do

# Larger robots: URDF, eight contact points (link, point in link frame [m]) on the feet.
G1_FOOT = [(x, y, -0.03) for x in (-0.05, 0.12) for y in (0.025, -0.025)]
TALOS_FOOT = [(x, y, 0.0) for x in (-0.1, 0.1) for y in (0.05, -0.05)]
LARGER = {
    "G1": (
        "g1_description/urdf/g1_29dof_rev_1_0.urdf",
        [(f"{s}_ankle_roll_link", p) for s in ("right", "left") for p in G1_FOOT],
    ),
    "Talos": (
        "talos_data/robots/talos_full_v2.urdf",
        [(f"{s}_sole_link", p) for s in ("right", "left") for p in TALOS_FOOT],
    ),
}


@dataclass
class Row:
    """Two timed ways to the same terms; ``diff`` compares their results."""

    robot: str
    nv: int
    quantity: str
    label_a: str
    label_b: str
    run_a: Callable[[int], object]  # argument: index of the state
    run_b: Callable[[int], object]
    diff: Callable[[int], float] | None = None
    times_a: list[float] = field(default_factory=list)
    times_b: list[float] = field(default_factory=list)
    number_a: int = 1
    number_b: int = 1


@dataclass
class Robot:
    """Pinocchio's model and the reference of one robot, at a few random states."""

    name: str
    model: pin.Model
    data: pin.Data
    ref: ReferenceDynamics
    points: list[tuple[str, np.ndarray]]  # contact points, in the reference's terms
    point_ids: list[int]  # the same points as Pinocchio frames
    perm: np.ndarray  # index in Pinocchio's v of each entry of the reference's v
    qs: list[np.ndarray] = field(default_factory=list)
    vs: list[np.ndarray] = field(default_factory=list)
    states: list[State] = field(default_factory=list)


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.linalg.norm(b))


def make_robot(
    name: str,
    model: pin.Model,
    ref: ReferenceDynamics,
    points: list[tuple[str, np.ndarray]],
    rng: np.random.Generator,
) -> Robot:
    """Add the contact points as Pinocchio frames and draw the random states."""
    model.gravity.linear = GRAVITY
    ids = []
    for k, (link, point) in enumerate(points):
        frame = model.frames[model.getFrameId(link)]
        placement = frame.placement * pin.SE3(np.eye(3), np.asarray(point, dtype=float))
        frame_type = pin.FrameType.OP_FRAME
        ids.append(
            model.addFrame(pin.Frame(f"bench_{k}", frame.parentJoint, placement, frame_type))
        )
    joints = [model.joints[model.getJointId(n)] for n in ref.joint_names]
    perm = np.r_[0:6, [j.idx_v for j in joints]].astype(int)
    robot = Robot(name, model, model.createData(), ref, points, ids, perm)
    for _ in range(N_STATES):
        theta = rng.uniform(-1.0, 1.0, ref.n_joints)
        q = pin.neutral(model)
        q[0:3] = rng.uniform(-1.0, 1.0, 3)
        q[3:7] = pin.Quaternion(pin.exp3(rng.normal(size=3))).coeffs()
        v = rng.normal(size=model.nv)
        for k, joint in enumerate(joints):
            if joint.nq == 2:
                q[joint.idx_q : joint.idx_q + 2] = math.cos(theta[k]), math.sin(theta[k])
            else:
                q[joint.idx_q] = theta[k]
        R = pin.Quaternion(q[3:7]).matrix()
        theta_dot = v[perm[6:]]
        robot.qs.append(q)
        robot.vs.append(v)
        robot.states.append(State(q[0:3].copy(), R, theta, R @ v[0:3], R @ v[3:6], theta_dot))
    return robot


# -- Pinocchio's terms in the thesis's convention, for the differences ---------------------
def pin_h_b(robot: Robot, i: int) -> tuple[np.ndarray, np.ndarray]:
    model, data, q, v, p = robot.model, robot.data, robot.qs[i], robot.vs[i], robot.perm
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    H, b, _ = to_thesis_convention(q, v, M, pin.nonLinearEffects(model, data, q, v))
    return H[np.ix_(p, p)], b[p]


def point_jacobians(robot: Robot, i: int) -> list[np.ndarray]:
    """The 8 getFrameJacobian(LOCAL_WORLD_ALIGNED) calls after their kinematics."""
    model, data = robot.model, robot.data
    pin.computeJointJacobians(model, data, robot.qs[i])
    pin.updateFramePlacements(model, data)
    return [pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED) for f in robot.point_ids]


def pin_k(robot: Robot, i: int) -> np.ndarray:
    J = np.vstack([Jf[0:3] for Jf in point_jacobians(robot, i)])
    nv = robot.model.nv
    _, _, J_w = to_thesis_convention(robot.qs[i], robot.vs[i], np.eye(nv), np.zeros(nv), J)
    return J_w.T[robot.perm]


def ref_k(robot: Robot, i: int) -> np.ndarray:
    return robot.ref.contact_jacobian_transpose(robot.states[i], robot.points)


# -- rows ----------------------------------------------------------------------------------
def common_rows(robot: Robot) -> list[Row]:
    """H, b and K of the eight points: Pinocchio against the reference."""
    model, data, ref, nv = robot.model, robot.data, robot.ref, robot.model.nv
    qs, vs, states = robot.qs, robot.vs, robot.states
    return [
        Row(
            robot.name,
            nv,
            "H",
            "pin.crba",
            "reference, unit accelerations",
            lambda i: pin.crba(model, data, qs[i]),
            lambda i: ref.mass_matrix(states[i]),
            lambda i: rel(ref.mass_matrix(states[i]), pin_h_b(robot, i)[0]),
        ),
        Row(
            robot.name,
            nv,
            "b",
            "pin.nonLinearEffects",
            "reference, zero acceleration",
            lambda i: pin.nonLinearEffects(model, data, qs[i], vs[i]),
            lambda i: ref.bias(states[i]),
            lambda i: rel(ref.bias(states[i]), pin_h_b(robot, i)[1]),
        ),
        Row(
            robot.name,
            nv,
            "K (8 points)",
            "jointJacobians + 8 getFrameJacobian",
            "reference, unit forces",
            lambda i: point_jacobians(robot, i),
            lambda i: ref_k(robot, i),
            lambda i: rel(ref_k(robot, i), pin_k(robot, i)),
        ),
    ]


def mari2_rows(robot: Robot, model_layer: RobotModel) -> list[Row]:
    """The model layer's per-tick set against the reference, and against raw Pinocchio."""
    ref, nv, qs, vs, states = robot.ref, robot.model.nv, robot.qs, robot.vs, robot.states
    soles = ["r_sole", "l_sole"]

    def ref_all(i: int) -> tuple[np.ndarray, ...]:
        s = states[i]
        H, b = ref.mass_matrix(s), ref.bias(s)
        return H, b, ref_k(robot, i), ref.wrench_jacobian_transpose(s, soles)

    def diff_all(i: int) -> float:
        q, v, p = qs[i], vs[i], robot.perm
        model_layer.update(q, v)
        H, b, Jc = to_thesis_convention(q, v, model_layer.H, model_layer.b, model_layer.J_corners)
        Js = to_thesis_convention(q, v, model_layer.H, model_layer.b, model_layer.J_soles)[2]
        mine = ref_all(i)
        theirs = (H[np.ix_(p, p)], b[p], Jc.T[p], Js.T[p])
        return max(rel(a, b) for a, b in zip(mine, theirs, strict=True))

    def tick(i: int) -> None:
        model_layer.update(qs[i], vs[i])
        model_layer.bias_with_gravity(SWING_GRAVITY)

    pm = model_layer.model
    pd = pm.createData()  # its own data: the model layer's H and b are views on its data
    return [
        Row(
            robot.name,
            nv,
            "H, b, K, K_fc",
            "RobotModel.update",
            "reference, steps 2-4 + K_fc",
            lambda i: model_layer.update(qs[i], vs[i]),
            ref_all,
            diff_all,
        ),
        Row(
            robot.name,
            nv,
            "one tick",
            "update + bias_with_gravity",
            "raw pin.computeAllTerms",
            tick,
            lambda i: pin.computeAllTerms(pm, pd, qs[i], vs[i]),
        ),
    ]


def larger_tick_row(robot: Robot) -> Row:
    """A larger robot's per-tick set by hand (no RobotModel for it) against computeAllTerms."""
    model, data, qs, vs = robot.model, robot.data, robot.qs, robot.vs

    def tick(i: int) -> None:
        pin.computeAllTerms(model, data, qs[i], vs[i])
        pin.updateFramePlacements(model, data)
        for f in robot.point_ids:
            pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)

    return Row(
        robot.name,
        model.nv,
        "one tick",
        "computeAllTerms + 8 getFrameJacobian",
        "raw pin.computeAllTerms",
        tick,
        lambda i: pin.computeAllTerms(model, data, qs[i], vs[i]),
    )


# -- timing --------------------------------------------------------------------------------
def calibrate(run: Callable[[int], object]) -> int:
    """Number of calls that take about TARGET_S."""
    run(0)
    start = time.perf_counter()
    run(0)
    single = time.perf_counter() - start
    return max(1, int(TARGET_S / max(single, 1e-9)))


def sample(run: Callable[[int], object], number: int, state: int) -> float:
    """Time per call [s] of ``number`` calls at one state."""
    start = time.perf_counter()
    for _ in range(number):
        run(state)
    return (time.perf_counter() - start) / number


def time_rows(rows: list[Row], repeats: int) -> None:
    """Interleave A and B of every row over the repeats; keep every sample."""
    for row in rows:
        row.number_a, row.number_b = calibrate(row.run_a), calibrate(row.run_b)
    for r in range(repeats):
        state = r % N_STATES
        for row in rows:
            if r % 2:  # alternate which side goes first
                row.times_b.append(sample(row.run_b, row.number_b, state))
                row.times_a.append(sample(row.run_a, row.number_a, state))
            else:
                row.times_a.append(sample(row.run_a, row.number_a, state))
                row.times_b.append(sample(row.run_b, row.number_b, state))


def figures(row: Row) -> dict[str, object]:
    a_us = 1e6 * statistics.median(row.times_a)
    b_us = 1e6 * statistics.median(row.times_b)
    diff = None if row.diff is None else max(row.diff(i) for i in range(N_STATES))
    return {
        "robot": row.robot,
        "nv": row.nv,
        "quantity": row.quantity,
        "a": row.label_a,
        "a_us": a_us,
        "b": row.label_b,
        "b_us": b_us,
        "b_over_a": b_us / a_us,
        "max_rel_diff": diff,
    }


def print_table(results: list[dict[str, object]]) -> None:
    header = (
        f"{'robot':<7}{'nv':>3}  {'quantity':<15}{'A':<37}{'A [us]':>9}  "
        f"{'B':<30}{'B [us]':>9}{'B/A':>8}  {'max rel diff':>12}"
    )
    print(header)
    print("-" * len(header))
    for r in results:
        diff = "-" if r["max_rel_diff"] is None else f"{r['max_rel_diff']:.1e}"
        print(
            f"{r['robot']:<7}{r['nv']:>3}  {r['quantity']:<15}{r['a']:<37}{r['a_us']:>9.1f}  "
            f"{r['b']:<30}{r['b_us']:>9.1f}{r['b_over_a']:>8.1f}  {diff:>12}"
        )


def build_robots(rng: np.random.Generator) -> tuple[list[Robot], RobotModel]:
    model_layer = RobotModel()
    mari2_points = [(c, np.zeros(3)) for c in corner_frames("r") + corner_frames("l")]
    robots = [
        make_robot(
            "Mari-2",
            load_free_flyer(URDF_PATH),
            ReferenceDynamics(URDF_PATH),
            mari2_points,
            rng,
        )
    ]
    root = example_robot_data_dir()
    for name, (relative, points) in LARGER.items():
        path = root / relative
        robots.append(
            make_robot(
                name,
                load_free_flyer(path),
                ReferenceDynamics(path, ignore_mimic=True),
                [(link, np.asarray(p, dtype=float)) for link, p in points],
                rng,
            )
        )
    return robots, model_layer


def load_free_flyer(path: Path) -> pin.Model:
    return pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=101, help="timing samples per side")
    parser.add_argument("--json", type=Path, help="write the figures to this file")
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    rng = np.random.default_rng(20040615)
    robots, model_layer = build_robots(rng)
    rows: list[Row] = []
    for robot in robots:
        rows += common_rows(robot)
        if robot.name == "Mari-2":
            rows += mari2_rows(robot, model_layer)
        else:
            rows.append(larger_tick_row(robot))
    start = time.perf_counter()
    time_rows(rows, args.repeats)
    results = [figures(row) for row in rows]
    print(
        f"medians of {args.repeats} interleaved samples of ~{1e3 * TARGET_S:.0f} ms each; "
        f"Pinocchio {pin.__version__}, NumPy {np.__version__}, Python {platform.python_version()}"
    )
    print_table(results)
    tick = next(r for r in results if r["robot"] == "Mari-2" and r["quantity"] == "one tick")
    verdict = "meets" if tick["a_us"] <= TICK_TARGET_US else "MISSES"
    print(
        f"Mari-2 tick (update + bias_with_gravity): {tick['a_us']:.1f} us, "
        f"{verdict} the {TICK_TARGET_US:.0f} us target; timing took "
        f"{time.perf_counter() - start:.0f} s"
    )
    if args.json is not None:
        meta = {
            "repeats": args.repeats,
            "sample_s": TARGET_S,
            "n_states": N_STATES,
            "pinocchio": pin.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
            "tick_target_us": TICK_TARGET_US,
        }
        args.json.write_text(json.dumps({"meta": meta, "rows": results}, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
