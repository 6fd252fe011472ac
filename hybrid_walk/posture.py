"""Initial postures: the thesis's stand-up posture by inverse kinematics on the manifold.

Needs only a Pinocchio model of Mari-2 and the names of :mod:`hybrid_walk.mari2`, so that
the simulator, which may not use the model layer, solves the same posture with it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from hybrid_walk.mari2 import MARI2, SIDES, joint_name, sole_frame

if TYPE_CHECKING:
    from hybrid_walk.model import RobotModel


def stand_pose(
    model: pin.Model,
    height: float = MARI2.stand_height,
    foot_x: float = MARI2.stand_foot_x,
    foot_y: tuple[float, float] | None = None,
    sole_pitch: float = 0.0,
    iterations: int = 100,
    tolerance: float = 1e-12,
) -> np.ndarray:
    """Configuration with the trunk level at ``height`` [m] over soles on z = 0.

    The soles are at x = ``foot_x`` (TRight, TLeft of Appendix A: 5 cm behind the body
    origin) and under the hips unless ``foot_y`` (right, left) is given, level unless
    ``sole_pitch`` [rad] turns them about the world y axis (positive: toes down). The
    knees bend forward. Damped Newton steps on the two sole placements (``pin.log6``
    errors) until every error component is below ``tolerance``.

    Raises:
        RuntimeError: if the posture is out of the legs' reach.
    """
    data = model.createData()
    ys = foot_y or tuple(MARI2.hip_offset[s][1] for s in SIDES)
    rotation = pin.utils.rotate("y", sole_pitch)
    targets = [pin.SE3(rotation, np.array([foot_x, y, 0.0])) for y in ys]
    sole_ids = [model.getFrameId(sole_frame(s)) for s in SIDES]
    q = pin.neutral(model)
    q[2] = height
    legs_v = []
    for side in SIDES:  # start from bent knees: the straight leg is singular
        joints = [model.joints[model.getJointId(joint_name(side, i))] for i in range(1, 7)]
        for joint, angle in zip((joints[1], joints[3], joints[4]), (0.4, -0.8, 0.4), strict=True):
            q[joint.idx_q] = angle
        legs_v.extend(joint.idx_v for joint in joints)
    e = np.full(12, np.inf)
    for _ in range(iterations):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        errors, jacobians = [], []
        for fid, target in zip(sole_ids, targets, strict=True):
            offset = data.oMf[fid].actInv(target)
            errors.append(pin.log6(offset).vector)
            jacobians.append(pin.Jlog6(offset) @ pin.getFrameJacobian(model, data, fid, pin.LOCAL))
        e = np.concatenate(errors)
        if np.abs(e).max() < tolerance:
            return q
        J = np.vstack(jacobians)[:, legs_v]
        dq = np.zeros(model.nv)
        dq[legs_v] = np.linalg.solve(J.T @ J + 1e-10 * np.eye(len(legs_v)), J.T @ e)
        q = pin.integrate(model, q, dq)
    raise RuntimeError(
        f"stand posture at height {height} m, feet at x = {foot_x} m is out of reach "
        f"(residual {np.abs(e).max():.3g})"
    )


def stand_configuration(
    model: RobotModel,
    height: float = MARI2.stand_height,
    foot_x: float = MARI2.stand_foot_x,
    foot_y: tuple[float, float] | None = None,
) -> np.ndarray:
    """:func:`stand_pose` for a :class:`~hybrid_walk.model.RobotModel`."""
    return stand_pose(model.model, height, foot_x, foot_y)
