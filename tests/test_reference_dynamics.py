"""The reference Newton-Euler recursion (3.15)-(3.33) against Pinocchio and closed forms.

Tolerance. Both sides compute in IEEE double from the same URDF text, so they differ only
by rounding: a few hundred floating-point operations per entry on quantities of order 1-100
(86 kg, lever arms under 1 m), i.e. about 1e-16 * 1e2..1e3 ~ 1e-14 of the norm (measured:
below 1e-15). A physics mistake (a missing inertia or Coriolis term, a wrong sign, axis or
lever arm) shows at 1e-4 of the norm or more: on Mari-2 the smallest inertia (0.5 kg
ankle, 1e-3 kg m^2) is ~1e-5 of |H| ~ 1e2. 1e-9 sits five orders above rounding and four
below the smallest modelling error, so it neither flakes nor hides a bug.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from hybrid_walk.mari2 import MARI2, URDF_PATH, corner_frames
from hybrid_walk.model import RobotModel, to_thesis_convention
from hybrid_walk.reference_dynamics import (
    ReferenceDynamics,
    State,
    example_robot_data_dir,
    skew,
)

RTOL = 1e-9
N_STATES = 50
CORNERS = corner_frames("r") + corner_frames("l")
SOLES = ["r_sole", "l_sole"]
G1 = "g1_description/urdf/g1_29dof_rev_1_0.urdf"
TALOS = "talos_data/robots/talos_full_v2.urdf"  # 12 moving mimic joints (grippers)
GRAVITY = np.array([0.0, 0.0, -MARI2.gravity])


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """Largest entry of a - b relative to the norm of b."""
    return float(np.abs(a - b).max() / np.linalg.norm(b))


# -- state conversion between Pinocchio and the reference, joints matched by name ----------
def v_permutation(model: pin.Model, ref: ReferenceDynamics) -> np.ndarray:
    """Index in Pinocchio's v of each entry of the reference's generalized velocity."""
    joints = [model.joints[model.getJointId(name)] for name in ref.joint_names]
    return np.r_[0:6, [j.idx_v for j in joints]].astype(int)


def random_states(
    model: pin.Model, ref: ReferenceDynamics, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, State]:
    """A random (q, v) of Pinocchio and the same state in the thesis's convention."""
    theta = rng.uniform(-np.pi, np.pi, ref.n_joints)
    theta_dot = rng.normal(0.0, 2.0, ref.n_joints)
    q = pin.neutral(model)
    q[0:3] = rng.uniform(-2.0, 2.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    v = rng.normal(size=model.nv)
    for k, name in enumerate(ref.joint_names):
        joint = model.joints[model.getJointId(name)]
        if joint.nq == 2:  # continuous joint: (cos, sin)
            q[joint.idx_q : joint.idx_q + 2] = np.cos(theta[k]), np.sin(theta[k])
        else:
            q[joint.idx_q] = theta[k]
        v[joint.idx_v] = theta_dot[k]
    R = pin.Quaternion(q[3:7]).matrix()
    state = State(q[0:3].copy(), R, theta, R @ v[0:3], R @ v[3:6], theta_dot)
    return q, v, state


def pinocchio_h_b(
    model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, perm: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's CRBA and RNEA bias in the thesis's convention and joint order."""
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    H, b, _ = to_thesis_convention(q, v, M, pin.nonLinearEffects(model, data, q, v))
    return H[np.ix_(perm, perm)], b[perm]


def free_flyer_model(path: Path) -> tuple[pin.Model, pin.Data]:
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    model.gravity.linear = GRAVITY
    return model, model.createData()


# -- Mari-2 against the model layer ---------------------------------------------------------
@pytest.fixture(scope="module")
def ref() -> ReferenceDynamics:
    return ReferenceDynamics(URDF_PATH)


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


def test_mari2_tree(ref: ReferenceDynamics, robot: RobotModel) -> None:
    assert ref.nv == robot.model.nv == 18
    assert sorted(ref.joint_names) == sorted(robot.model.names[2:])
    assert ref.mass == pytest.approx(MARI2.total_mass, abs=1e-12)
    link, placement = ref.frame_in_link("r_corner_1")
    assert link == "r_foot"
    sole_link, sole = ref.frame_in_link("r_sole")
    assert sole_link == "r_foot"
    # Corner 1 in the sole frame: (x, y) = (-0.0503, 0.038) (x forward, y left), z = 0.
    corner_in_sole = np.linalg.solve(sole, placement)[:3, 3]
    np.testing.assert_allclose(corner_in_sole, [-0.0503, 0.038, 0.0], atol=1e-12)


def test_mari2_h_b_k_match_model_layer(ref: ReferenceDynamics, robot: RobotModel) -> None:
    rng = np.random.default_rng(20040615)
    perm = v_permutation(robot.model, ref)
    worst = {"H": 0.0, "b": 0.0, "K": 0.0, "K_fc": 0.0, "placement": 0.0}
    for _ in range(N_STATES):
        q, v, state = random_states(robot.model, ref, rng)
        robot.update(q, v)
        H_w, b_w, J_w = to_thesis_convention(q, v, robot.H, robot.b, robot.K.T)
        _, _, Jfc_w = to_thesis_convention(q, v, robot.H, robot.b, robot.K_fc.T)
        pairs = {
            "H": (ref.mass_matrix(state), H_w[np.ix_(perm, perm)]),
            "b": (ref.bias(state), b_w[perm]),
            "K": (
                ref.contact_jacobian_transpose(state, [(c, np.zeros(3)) for c in CORNERS]),
                J_w.T[perm],
            ),
            "K_fc": (ref.wrench_jacobian_transpose(state, SOLES), Jfc_w.T[perm]),
            "placement": (
                np.array([ref.frame_placement(state, c)[:3, 3] for c in CORNERS]),
                robot.corner_in_world,
            ),
        }
        for key, (mine, theirs) in pairs.items():
            worst[key] = max(worst[key], rel(mine, theirs))
    assert max(worst.values()) < RTOL, worst


def test_mari2_bias_with_other_gravity(ref: ReferenceDynamics, robot: RobotModel) -> None:
    """RobotModel.bias_with_gravity (virtual gravity, (5.1)) against (3.19) with that g."""
    rng = np.random.default_rng(11)
    perm = v_permutation(robot.model, ref)
    for _ in range(10):
        q, v, state = random_states(robot.model, ref, rng)
        gravity = rng.normal(size=3) + [0.0, 0.0, -11.5]
        robot.update(q, v)
        _, b_w, _ = to_thesis_convention(q, v, robot.H, robot.bias_with_gravity(gravity))
        assert rel(ref.bias(state, gravity), b_w[perm]) < RTOL


# -- generality: example-robot-data and a hand-made tree -----------------------------------
def check_against_pinocchio(ref: ReferenceDynamics, path: Path, n_states: int, seed: int) -> None:
    model, data = free_flyer_model(path)
    assert model.nv == ref.nv
    assert ref.mass == pytest.approx(sum(i.mass for i in model.inertias), rel=1e-12)
    perm = v_permutation(model, ref)
    rng = np.random.default_rng(seed)
    for _ in range(n_states):
        q, v, state = random_states(model, ref, rng)
        H, b = pinocchio_h_b(model, data, q, v, perm)
        assert rel(ref.mass_matrix(state), H) < RTOL
        assert rel(ref.bias(state), b) < RTOL


def test_g1_h_b_match_pinocchio() -> None:
    path = example_robot_data_dir() / G1
    ref = ReferenceDynamics(path)
    assert ref.nv == 35
    check_against_pinocchio(ref, path, n_states=20, seed=1)


def test_talos_mimic_rejected_or_independent() -> None:
    path = example_robot_data_dir() / TALOS
    with pytest.raises(ValueError, match="mimic"):
        ReferenceDynamics(path)
    ref = ReferenceDynamics(path, ignore_mimic=True)  # as Pinocchio's parser by default
    check_against_pinocchio(ref, path, n_states=3, seed=2)


TREE_URDF = """<?xml version="1.0"?>
<robot name="tree">
  <link name="base"><inertial><origin xyz="0.1 -0.2 0.05" rpy="0.3 -0.2 0.7"/>
    <mass value="7"/><inertia ixx="0.3" ixy="0.01" ixz="-0.02" iyy="0.4" iyz="0.03" izz="0.5"/>
  </inertial></link>
  <link name="arm"><inertial><origin xyz="0.2 0 0" rpy="0 0.4 0"/><mass value="2"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/></inertial></link>
  <link name="hand"><inertial><origin xyz="0.03 0.01 0" rpy="0 0 0"/><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial></link>
  <link name="tool_tip"/>
  <link name="slider"><inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1.5"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial></link>
  <link name="wheel"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.8"/>
    <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.007"/></inertial></link>
  <joint name="shoulder" type="revolute"><origin xyz="0.3 0.1 0.2" rpy="0.1 0.2 0.3"/>
    <parent link="base"/><child link="arm"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/></joint>
  <joint name="wrist_fixed" type="fixed"><origin xyz="0.4 0 0" rpy="0 0 1.2"/>
    <parent link="arm"/><child link="hand"/></joint>
  <joint name="tip_fixed" type="fixed"><origin xyz="0.05 0 0" rpy="0.5 0 0"/>
    <parent link="hand"/><child link="tool_tip"/></joint>
  <joint name="slide" type="prismatic"><origin xyz="-0.2 0 -0.1" rpy="0 0.3 0"/>
    <parent link="base"/><child link="slider"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-1" upper="1" effort="10" velocity="10"/></joint>
  <joint name="spin" type="continuous"><origin xyz="0 0 0.2" rpy="0 0 0"/>
    <parent link="slider"/><child link="wheel"/><axis xyz="0 0 1"/></joint>
</robot>
"""


def test_revolute_prismatic_continuous_fixed_tree(tmp_path: Path) -> None:
    path = tmp_path / "tree.urdf"
    path.write_text(TREE_URDF)
    ref = ReferenceDynamics(path)
    assert ref.joint_names == ["shoulder", "slide", "spin"]
    assert ref.frame_in_link("tool_tip")[0] == "arm"
    check_against_pinocchio(ref, path, n_states=20, seed=3)
    # K at a point of a merged fixed link against Pinocchio's frame Jacobian.
    model, data = free_flyer_model(path)
    perm = v_permutation(model, ref)
    point = np.array([0.01, -0.02, 0.03])
    q, v, state = random_states(model, ref, np.random.default_rng(4))
    fid = model.getFrameId("tool_tip")
    frame = model.frames[fid]
    model.addFrame(
        pin.Frame(
            "probe",
            frame.parentJoint,
            frame.placement * pin.SE3(np.eye(3), point),
            pin.FrameType.OP_FRAME,
        )
    )
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, model.getFrameId("probe"), pin.LOCAL_WORLD_ALIGNED)
    _, _, J_w = to_thesis_convention(q, v, np.eye(model.nv), np.zeros(model.nv), J[0:3])
    K = ref.contact_jacobian_transpose(state, [("tool_tip", point)])
    assert rel(K, J_w.T[perm]) < RTOL


# -- properties and closed forms -------------------------------------------------------------
def test_mass_matrix_symmetric_positive_definite(ref: ReferenceDynamics) -> None:
    rng = np.random.default_rng(5)
    for _ in range(N_STATES):
        state = ref.make_state(
            p_B=rng.normal(size=3),
            R_B=pin.exp3(rng.normal(size=3)),
            theta=rng.uniform(-np.pi, np.pi, ref.n_joints),
        )
        H = ref.mass_matrix(state)
        assert np.abs(H - H.T).max() < 1e-13 * np.linalg.norm(H)
        assert np.linalg.eigvalsh(H).min() > 0.0


def com_from_urdf(ref: ReferenceDynamics, state: State) -> np.ndarray:
    """Centre of mass summed link by link from the URDF's <inertial>s, world."""
    urdf = yourdfpy.URDF.load(str(URDF_PATH), build_scene_graph=False, load_meshes=False)
    moment = np.zeros(3)
    for link in urdf.robot.links:
        if link.inertial is not None:
            c = ref.frame_placement(state, link.name) @ link.inertial.origin[:, 3]
            moment += link.inertial.mass * c[:3]
    return moment / MARI2.total_mass


def test_total_mass_and_gravity_closed_form(ref: ReferenceDynamics) -> None:
    """H_11 = m I, H_12 = -m [r_c]x and, at rest, b = (-m g, r_c x -m g, ...)."""
    m = MARI2.total_mass  # Appendix A: 86 kg, not read from the URDF
    rng = np.random.default_rng(6)
    for _ in range(10):
        state = ref.make_state(
            p_B=rng.normal(size=3),
            R_B=pin.exp3(rng.normal(size=3)),
            theta=rng.uniform(-np.pi, np.pi, ref.n_joints),
        )
        H = ref.mass_matrix(state)
        np.testing.assert_allclose(H[0:3, 0:3], m * np.eye(3), rtol=0, atol=1e-12)
        # Linear momentum m (v_B + w_B x r_c), r_c = com - p_B (world): H_12 = -m [r_c]x.
        r_c = com_from_urdf(ref, state) - state.p_B
        np.testing.assert_allclose(H[0:3, 3:6], -m * skew(r_c), atol=1e-12)
        b = ref.bias(state)
        np.testing.assert_allclose(b[0:3], -m * GRAVITY, rtol=0, atol=1e-11)
        np.testing.assert_allclose(b[3:6], np.cross(r_c, -m * GRAVITY), atol=1e-10)
        # Gravity is a base acceleration -g (3.19): b at rest = H [-g; 0; 0].
        np.testing.assert_allclose(b, H[:, 0:3] @ -GRAVITY, atol=1e-10)


def test_single_rigid_body_closed_form(tmp_path: Path) -> None:
    """One free body: Newton-Euler about its origin by hand."""
    path = tmp_path / "body.urdf"
    path.write_text(
        '<robot name="b"><link name="b"><inertial><origin xyz="0.1 0.2 -0.3" rpy="0 0 0"/>'
        '<mass value="3"/><inertia ixx="0.2" ixy="0.01" ixz="0" iyy="0.3" iyz="0" izz="0.4"/>'
        "</inertial></link></robot>"
    )
    ref = ReferenceDynamics(path)
    assert ref.nv == 6 and ref.joint_names == []
    rng = np.random.default_rng(7)
    m, s = 3.0, np.array([0.1, 0.2, -0.3])
    J = np.array([[0.2, 0.01, 0.0], [0.01, 0.3, 0.0], [0.0, 0.0, 0.4]])
    R = pin.exp3(rng.normal(size=3))
    v_B, w, a_B, dw = (rng.normal(size=3) for _ in range(4))
    state = ref.make_state(p_B=rng.normal(size=3), R_B=R, v_B=v_B, w_B=w)
    r, J_w = R @ s, R @ J @ R.T
    a_c = a_B + np.cross(dw, r) + np.cross(w, np.cross(w, r))
    f = m * (a_c - GRAVITY)
    n = np.cross(r, f) + J_w @ dw + np.cross(w, J_w @ w)
    u = ref.inverse_dynamics(state, a_B, dw, [], gravity=GRAVITY)
    np.testing.assert_allclose(u, np.r_[f, n], rtol=1e-13, atol=1e-13)


def test_external_force_sign_and_k(ref: ReferenceDynamics) -> None:
    """A force on the robot: u = H dv + b - K f, and at rest f_B = -f, n_B = -(r x f)."""
    rng = np.random.default_rng(8)
    state = ref.make_state(
        p_B=rng.normal(size=3),
        R_B=pin.exp3(rng.normal(size=3)),
        theta=rng.uniform(-1.0, 1.0, ref.n_joints),
        v_B=rng.normal(size=3),
        w_B=rng.normal(size=3),
        theta_dot=rng.normal(size=ref.n_joints),
    )
    point = np.array([0.01, 0.02, -0.03])
    force = np.array([10.0, -20.0, 300.0])
    a_B, dw_B, qdd = rng.normal(size=3), rng.normal(size=3), rng.normal(size=ref.n_joints)
    u_free = ref.inverse_dynamics(state, a_B, dw_B, qdd)
    u = ref.inverse_dynamics(state, a_B, dw_B, qdd, external=[("l_corner_2", point, force)])
    K = ref.contact_jacobian_transpose(state, [("l_corner_2", point)])
    np.testing.assert_allclose(u, u_free - K @ force, atol=1e-9)
    rest = ref.make_state(p_B=state.p_B, R_B=state.R_B, theta=state.theta)
    zero = np.zeros(3)
    u0 = ref.inverse_dynamics(
        rest, zero, zero, np.zeros(ref.n_joints), zero, external=[("l_corner_2", point, force)]
    )
    r = ref.frame_placement(rest, "l_corner_2") @ np.r_[point, 1.0]
    np.testing.assert_allclose(u0[0:3], -force, atol=1e-10)
    np.testing.assert_allclose(u0[3:6], -np.cross(r[:3] - rest.p_B, force), atol=1e-10)
    # A moment alone: the wrench columns' moment part.
    moment = np.array([1.0, 2.0, -3.0])
    u_m = ref.inverse_dynamics(
        rest,
        zero,
        zero,
        np.zeros(ref.n_joints),
        zero,
        external=[("l_sole", zero, zero, moment)],
    )
    K_fc = ref.wrench_jacobian_transpose(rest, ["l_sole"])
    np.testing.assert_allclose(u_m, -K_fc[:, 3:6] @ moment, atol=1e-10)


def test_damping_is_viscous_and_off_by_default(ref: ReferenceDynamics) -> None:
    damped = ReferenceDynamics(URDF_PATH, damping="urdf")
    np.testing.assert_array_equal(ref.damping, np.zeros(12))
    np.testing.assert_allclose(damped.damping, MARI2.joint_friction)
    rng = np.random.default_rng(9)
    theta_dot = rng.normal(size=12)
    state = ref.make_state(theta=rng.uniform(-1.0, 1.0, 12), theta_dot=theta_dot)
    diff = damped.bias(state) - ref.bias(state)
    np.testing.assert_allclose(diff, np.r_[np.zeros(6), 5.0 * theta_dot], atol=1e-12)
    np.testing.assert_array_equal(damped.mass_matrix(state), ref.mass_matrix(state))


# -- bad input -------------------------------------------------------------------------------
def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    return path


JOINT = (
    '<joint name="{n}" type="revolute"><parent link="{p}"/><child link="{c}"/>'
    '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('<robot name="x"><link name="a"><inertial></link></robot>', "malformed URDF"),
        ("not xml at all", "malformed URDF"),
        ('<model name="x"/>', "root element <model>"),
        ('<robot name="x"><link name="a"><inertial/></link></robot>', "without <mass>"),
        ('<robot name="x"></robot>', "no <link>: no root link"),
        (
            '<robot name="x"><link name="a"/><link name="b"/>'
            + JOINT.format(n="j1", p="a", c="b")
            + JOINT.format(n="j2", p="b", c="a")
            + "</robot>",
            "child of two joints|cannot find the root link",
        ),
        (
            '<robot name="x"><link name="a"/><link name="b"/><link name="c"/>'
            + JOINT.format(n="j1", p="a", c="b")
            + "</robot>",
            r"cannot find the root link: 2 links .*\(a, c\)",
        ),
        (
            '<robot name="x"><link name="a"/><link name="b"/><link name="c"/>'
            + JOINT.format(n="j1", p="a", c="b")
            + JOINT.format(n="j2", p="b", c="c")
            + JOINT.format(n="j3", p="c", c="b")
            + "</robot>",
            "link 'b' is the child of two joints",
        ),
        (
            '<robot name="x"><link name="a"/>' + JOINT.format(n="j1", p="a", c="zz") + "</robot>",
            "joint 'j1' has child link 'zz', not a <link>",
        ),
        (
            '<robot name="x"><link name="a"/><link name="b"/><joint name="j" type="planar">'
            '<parent link="a"/><child link="b"/></joint></robot>',
            "type 'planar' is not supported",
        ),
    ],
)
def test_bad_urdf_raises_clear_error(tmp_path: Path, text: str, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ReferenceDynamics(write(tmp_path, text))


def test_missing_urdf(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="URDF not found"):
        ReferenceDynamics(tmp_path / "nope.urdf")


def test_cycle_without_root(tmp_path: Path) -> None:
    text = (
        '<robot name="x"><link name="a"/><link name="b"/>'
        + JOINT.format(n="j1", p="a", c="b")
        + JOINT.format(n="j2", p="b", c="a")
        + "</robot>"
    )
    with pytest.raises(ValueError, match="cannot find the root link: 0 links .*cycle"):
        ReferenceDynamics(write(tmp_path, text))


def test_bad_state_raises_clear_error(ref: ReferenceDynamics) -> None:
    good = ref.make_state()
    zero = np.zeros(3)
    with pytest.raises(ValueError, match=r"state.theta has shape \(11,\), expected \(12,\)"):
        ref.mass_matrix(State(zero, np.eye(3), np.zeros(11), zero, zero, np.zeros(12)))
    with pytest.raises(ValueError, match=r"state.R_B has shape \(4,\)"):
        ref.bias(State(zero, np.zeros(4), np.zeros(12), zero, zero, np.zeros(12)))
    with pytest.raises(ValueError, match="state.R_B is not a rotation"):
        ref.make_state(R_B=2.0 * np.eye(3))
    with pytest.raises(ValueError, match="state.v_B is not finite"):
        ref.make_state(v_B=[0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match=r"theta_ddot has shape \(3,\), expected \(12,\)"):
        ref.inverse_dynamics(good, zero, zero, zero)
    with pytest.raises(ValueError, match=r"a_B has shape \(2,\)"):
        ref.inverse_dynamics(good, [0.0, 0.0], zero, np.zeros(12))
    with pytest.raises(ValueError, match="state must be a State"):
        ref.bias((zero, np.eye(3)))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="no link 'r_toe'"):
        ref.contact_jacobian_transpose(good, [("r_toe", zero)])
    with pytest.raises(ValueError, match=r"point on 'r_foot' has shape \(2,\)"):
        ref.contact_jacobian_transpose(good, [("r_foot", [0.0, 0.0])])
    with pytest.raises(ValueError, match=r"force on 'r_foot' has shape \(2,\)"):
        ref.inverse_dynamics(good, zero, zero, np.zeros(12), external=[("r_foot", zero, [1, 2])])
    with pytest.raises(ValueError, match="an external load is"):
        ref.inverse_dynamics(good, zero, zero, np.zeros(12), external=[("r_foot",)])
    with pytest.raises(ValueError, match="state.theta is not numeric"):
        State(zero, np.eye(3), "twelve", zero, zero, np.zeros(12))  # type: ignore[arg-type]
    # Plain lists are accepted and become arrays.
    listed = State([0.0] * 3, np.eye(3).tolist(), [0.0] * 12, [0.0] * 3, [0.0] * 3, [0.0] * 12)
    np.testing.assert_array_equal(ref.bias(listed), ref.bias(good))
    with pytest.raises(ValueError, match=r"damping has shape \(3,\), expected \(12,\)"):
        ReferenceDynamics(URDF_PATH, damping=[1.0, 2.0, 3.0])


def test_cycle_detached_from_root(tmp_path: Path) -> None:
    text = (
        '<robot name="x"><link name="a"/><link name="b"/><link name="c"/>'
        + JOINT.format(n="j1", p="b", c="c")
        + JOINT.format(n="j2", p="c", c="b")
        + "</robot>"
    )
    with pytest.raises(ValueError, match="links b, c are not connected to the root link 'a'"):
        ReferenceDynamics(write(tmp_path, text))
