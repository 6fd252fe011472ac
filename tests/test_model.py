"""Mari-2's URDF and model layer against independent references.

References: Appendix A's numbers (mass, D-H table), a direct D-H forward kinematics,
finite differences on the configuration manifold, Pinocchio's own RNEA.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from hybrid_walk.mari2 import (
    MARI2,
    URDF_PATH,
    corner_frames,
    dh_transform,
    joint_name,
    joint_names,
)
from hybrid_walk.model import ModelError, RobotModel, load_model, to_thesis_convention
from hybrid_walk.urdf import AXES_AT_STANCE, mari2_urdf

N_STATES = 50
# Finite differences with step 1e-6 on quantities of order 1: truncation ~1e-6 * |second
# derivative| (order 1), rounding ~1e-16 / 1e-6; 1e-5 leaves a margin of ten.
FD_STEP, FD_TOL = 1e-6, 1e-5


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


def random_state(model: pin.Model, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    q = pin.neutral(model)
    q[0:3] = rng.uniform(-1.0, 1.0, 3)
    q[3:7] = pin.Quaternion(pin.exp3(rng.normal(size=3))).coeffs()
    q[7:] = rng.uniform(-1.0, 1.0, model.nq - 7)
    return q, rng.normal(size=model.nv)


def test_committed_urdf_is_generated() -> None:
    assert URDF_PATH.read_text() == mari2_urdf(), "run robots/generate_urdf.py"


def test_total_mass_is_86_kg(robot: RobotModel) -> None:
    assert MARI2.total_mass == pytest.approx(86.0)
    assert robot.mass == pytest.approx(86.0, abs=1e-12)
    urdf = yourdfpy.URDF.load(str(URDF_PATH), load_meshes=False)
    masses = [link.inertial.mass for link in urdf.robot.links if link.inertial is not None]
    assert sum(masses) == pytest.approx(86.0, abs=1e-12)


def test_joint_names_and_axes_at_stance(robot: RobotModel) -> None:
    model, data = robot.model, robot.data
    assert sorted(model.names[2:]) == sorted(joint_names())
    pin.forwardKinematics(model, data, pin.neutral(model))
    for side in ("r", "l"):
        for i in range(6):
            joint = model.getJointId(joint_name(side, i + 1))
            axis_in_body = data.oMi[joint].rotation[:, 2]
            np.testing.assert_allclose(axis_in_body, AXES_AT_STANCE[i], atol=1e-12)


def test_stance_feet_flat_below_hips(robot: RobotModel) -> None:
    q = robot.stance_configuration(base_height=0.0)
    robot.update(q, np.zeros(robot.model.nv))
    for k, side in enumerate(("r", "l")):
        np.testing.assert_allclose(
            robot.sole_in_world[k], np.array(MARI2.hip_offset[side]) - [0, 0, 0.577], atol=1e-12
        )
        np.testing.assert_allclose(robot.sole_rotation[k], np.eye(3), atol=1e-12)
    corners = robot.corner_in_world
    assert np.allclose(corners[:, 2], -0.577)
    # Sole spans 5 cm behind and 15 cm ahead of the foot centre, +-3.8 cm sideways.
    assert corners[:, 0].min() == pytest.approx(-0.0503)
    assert corners[:, 0].max() == pytest.approx(0.1503)


def dh_leg_fk(side: str, q_leg: np.ndarray) -> np.ndarray:
    """Sole placement in the body frame by the D-H table alone (independent of the URDF)."""
    T = np.eye(4)
    T[0:3, 3] = MARI2.hip_offset[side]
    for link, qi in zip(MARI2.leg, q_leg, strict=True):
        T = T @ dh_transform(link.a, link.alpha, link.d, link.theta_stance + qi)
    return T


def test_urdf_kinematics_equal_dh(robot: RobotModel) -> None:
    rng = np.random.default_rng(1)
    model, data = robot.model, robot.data
    for _ in range(N_STATES):
        q = pin.neutral(model)
        q[7:] = rng.uniform(-1.5, 1.5, 12)
        pin.framesForwardKinematics(model, data, q)
        for side in ("r", "l"):
            q_leg = q[robot.leg_q_indices(side)]
            T_dh6 = dh_leg_fk(side, q_leg)
            oMsole = data.oMf[model.getFrameId(f"{side}_sole")]
            np.testing.assert_allclose(oMsole.translation, T_dh6[0:3, 3], atol=1e-12)
            # Sole axes: x = z6 (forward), y = y6, z = -x6 (up).
            R6 = T_dh6[0:3, 0:3]
            np.testing.assert_allclose(
                oMsole.rotation, np.column_stack([R6[:, 2], R6[:, 1], -R6[:, 0]]), atol=1e-12
            )
            for frame, c in zip(corner_frames(side), MARI2.corners, strict=True):
                p = data.oMf[model.getFrameId(frame)].translation
                np.testing.assert_allclose(p, T_dh6[0:3, 0:3] @ c + T_dh6[0:3, 3], atol=1e-12)


def test_jacobians_by_finite_differences_on_the_manifold(robot: RobotModel) -> None:
    rng = np.random.default_rng(2)
    model = robot.model
    data = model.createData()  # independent of the model layer's own data
    for _ in range(10):
        q, _ = random_state(model, rng)
        robot.update(q, np.zeros(model.nv))
        pin.framesForwardKinematics(model, data, q)
        soles0 = [data.oMf[f].copy() for f in robot.sole_ids]
        corners0 = np.array([data.oMf[f].translation for f in robot.corner_ids])
        com0 = pin.centerOfMass(model, data, q)
        for j in range(model.nv):
            dq = np.zeros(model.nv)
            dq[j] = FD_STEP
            q1 = pin.integrate(model, q, dq)
            pin.framesForwardKinematics(model, data, q1)
            corners1 = np.array([data.oMf[f].translation for f in robot.corner_ids])
            fd = ((corners1 - corners0) / FD_STEP).ravel()
            np.testing.assert_allclose(robot.J_corners[:, j], fd, atol=FD_TOL)
            for k, f in enumerate(robot.sole_ids):
                local = pin.log6(soles0[k].actInv(data.oMf[f])).vector / FD_STEP
                R = soles0[k].rotation
                fd6 = np.concatenate([R @ local[0:3], R @ local[3:6]])
                np.testing.assert_allclose(robot.J_soles[6 * k : 6 * k + 6, j], fd6, atol=FD_TOL)
            fd_com = (pin.centerOfMass(model, data, q1) - com0) / FD_STEP
            np.testing.assert_allclose(robot.Jcom[:, j], fd_com, atol=FD_TOL)
        np.testing.assert_allclose(robot.corner_in_world, corners0, atol=1e-12)


def test_foot_jacobians_equal_pinocchio_frame_jacobians(robot: RobotModel) -> None:
    """The two-product path of update against Pinocchio's own frame Jacobians, v != 0."""
    rng = np.random.default_rng(5)
    model = robot.model
    data = model.createData()  # independent of the model layer's own data
    lwa = pin.LOCAL_WORLD_ALIGNED
    for _ in range(N_STATES):
        q, v = random_state(model, rng)
        robot.update(q, v)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for k, fid in enumerate(robot.sole_ids):
            J = pin.getFrameJacobian(model, data, fid, lwa)
            np.testing.assert_allclose(robot.J_soles[6 * k : 6 * k + 6], J, atol=1e-12)
            np.testing.assert_allclose(
                robot.sole_in_world[k], data.oMf[fid].translation, atol=1e-12
            )
            np.testing.assert_allclose(robot.sole_rotation[k], data.oMf[fid].rotation, atol=1e-12)
        for c, fid in enumerate(robot.corner_ids):
            J = pin.getFrameJacobian(model, data, fid, lwa)[0:3]
            np.testing.assert_allclose(robot.J_corners[3 * c : 3 * c + 3], J, atol=1e-12)
            np.testing.assert_allclose(
                robot.corner_in_world[c], data.oMf[fid].translation, atol=1e-12
            )


def test_world_bias_follows_each_update(robot: RobotModel) -> None:
    """World_bias is RNEA at zero world-frame base acceleration, a_base = (v_b x w_b, 0)."""
    rng = np.random.default_rng(6)
    data = robot.model.createData()
    for _ in range(N_STATES):
        q, v = random_state(robot.model, rng)
        robot.update(q, v)
        a = np.zeros(robot.model.nv)
        a[0:3] = np.cross(v[0:3], v[3:6])
        np.testing.assert_allclose(
            robot.world_bias(), pin.rnea(robot.model, data, q, v, a), atol=1e-9
        )


def test_failed_update_keeps_the_last_state(robot: RobotModel) -> None:
    rng = np.random.default_rng(7)
    q, v = random_state(robot.model, rng)
    robot.update(q, v)
    kept = [x.copy() for x in (robot.H, robot.b, robot.J_corners, robot.world_bias(), robot.q)]
    q2, v2 = random_state(robot.model, rng)
    for bad_q, bad_v, match in [
        (q2.astype(complex), v2, "real arrays"),
        (q2, np.full(robot.model.nv, np.nan), "not finite"),
        (q2[:-1], v2, "shape"),
    ]:
        with pytest.raises(ModelError, match=match):
            robot.update(bad_q, bad_v)
        now = (robot.H, robot.b, robot.J_corners, robot.world_bias(), robot.q)
        for before, after in zip(kept, now, strict=True):
            np.testing.assert_array_equal(after, before)


def test_bias_with_gravity_equals_rnea_with_that_gravity(robot: RobotModel) -> None:
    rng = np.random.default_rng(3)
    other = robot.model.copy()
    data = other.createData()
    for _ in range(N_STATES):
        q, v = random_state(robot.model, rng)
        g = rng.normal(scale=10.0, size=3)
        other.gravity.linear = g
        robot.update(q, v)
        expected = pin.rnea(other, data, q, v, np.zeros(other.nv))
        np.testing.assert_allclose(robot.bias_with_gravity(g), expected, atol=1e-9)


def test_thesis_convention_preserves_power_and_energy(robot: RobotModel) -> None:
    """v_w^T H_w v_w is twice the kinetic energy, velocities and K map back and forth.

    (b_w against the hand-written recursion: tests/test_reference_dynamics.py.)
    """
    rng = np.random.default_rng(4)
    data = robot.model.createData()
    for _ in range(N_STATES):
        q, v = random_state(robot.model, rng)
        robot.update(q, v)
        H_w, b_w, K_w = to_thesis_convention(q, v, robot.H, robot.b, robot.J_corners)
        v_w = robot.velocity_to_world(q, v)
        np.testing.assert_allclose(robot.velocity_from_world(q, v_w), v, atol=1e-12)
        energy = pin.computeKineticEnergy(robot.model, data, q, v)
        assert 0.5 * v_w @ H_w @ v_w == pytest.approx(energy, rel=1e-12)
        np.testing.assert_allclose(K_w @ v_w, robot.J_corners @ v, atol=1e-12)


def test_bad_inputs_raise(robot: RobotModel, tmp_path) -> None:
    with pytest.raises(ModelError, match="not found"):
        load_model(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(ModelError, match="malformed"):
        load_model(bad)
    no_feet = tmp_path / "no_feet.urdf"
    no_feet.write_text(mari2_urdf().replace('"r_sole"', '"r_heel"'))
    with pytest.raises(ModelError, match="frame 'r_sole'"):
        RobotModel(no_feet)
    q = robot.stance_configuration()
    v = np.zeros(robot.model.nv)
    with pytest.raises(ModelError, match="shape"):
        robot.update(q[:-1], v)
    q_nan = q.copy()
    q_nan[9] = np.nan
    with pytest.raises(ModelError, match="not finite"):
        robot.update(q_nan, v)
    q_bad = q.copy()
    q_bad[3:7] = (0.0, 0.0, 0.0, 2.0)
    with pytest.raises(ModelError, match="quaternion"):
        robot.update(q_bad, v)
    with pytest.raises(ModelError, match="numpy arrays"):
        robot.update(list(q), v)
    with pytest.raises(ModelError, match="gravity"):
        robot.bias_with_gravity(np.array([0.0, np.inf, 1.0]))
    with pytest.raises(ModelError, match="joint 'x_knee'"):
        robot.joint_v_index("x_knee")
