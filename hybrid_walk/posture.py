"""Initial postures: the thesis's stand-up posture by inverse kinematics on the manifold."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from hybrid_walk.mari2 import MARI2
from hybrid_walk.model import RobotModel


def stand_configuration(
    model: RobotModel,
    height: float = MARI2.stand_height,
    foot_x: float = MARI2.stand_foot_x,
    foot_y: tuple[float, float] | None = None,
    iterations: int = 100,
    tolerance: float = 1e-12,
) -> np.ndarray:
    """Configuration with the trunk level at ``height`` [m] over flat feet on z = 0.

    The soles are at x = ``foot_x`` (TRight, TLeft of Appendix A: 5 cm behind the body
    origin) and under the hips unless ``foot_y`` (right, left) is given. The knees bend
    forward. Damped Newton steps on the two sole placements (``pin.log6`` errors).

    Raises:
        RuntimeError: if the posture is out of the legs' reach.

    """
    m, data = model.model, model.model.createData()
    ys = foot_y or (model.robot.hip_offset["r"][1], model.robot.hip_offset["l"][1])
    targets = [pin.SE3(np.eye(3), np.array([foot_x, y, 0.0])) for y in ys]
    q = model.stance_configuration(base_height=height)
    for side in ("r", "l"):  # start from bent knees: the straight leg is singular
        legs = model.leg_q_indices(side)
        q[legs[[1, 3, 4]]] = (0.4, -0.8, 0.4)
    legs_v = np.concatenate([model.leg_v_indices(s) for s in ("r", "l")])
    for _ in range(iterations):
        pin.computeJointJacobians(m, data, q)
        pin.updateFramePlacements(m, data)
        errors, jacobians = [], []
        for fid, target in zip(model.sole_ids, targets, strict=True):
            error = pin.log6(data.oMf[fid].actInv(target)).vector
            J = pin.getFrameJacobian(m, data, fid, pin.LOCAL)
            errors.append(error)
            jacobians.append(pin.Jlog6(data.oMf[fid].actInv(target)) @ J)
        e = np.concatenate(errors)
        if e @ e < tolerance:
            return q
        J = np.vstack(jacobians)[:, legs_v]
        dq = np.zeros(m.nv)
        dq[legs_v] = np.linalg.solve(J.T @ J + 1e-10 * np.eye(len(legs_v)), J.T @ e)
        q = pin.integrate(m, q, dq)
    raise RuntimeError(
        f"stand posture at height {height} m, feet at x = {foot_x} m is out of reach "
        f"(residual {np.sqrt(e @ e):.3g})"
    )
