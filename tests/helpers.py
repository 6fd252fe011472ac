"""Helpers shared by several test files (not tests themselves)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from hybrid_walk.references import WalkReference
from hybrid_walk.swing import SwingState

DT = 1e-3  # the controller's period [s]


def solve_sole(model, data, q, fid, legs, target, iterations: int = 400, tol: float = 1e-6):
    """Damped least squares on the sole's position (world), the leg's joints only.

    Returns the configuration and its residual [m], both of the last iterate.
    """
    for _ in range(iterations):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        error = target - data.oMf[fid].translation
        if np.linalg.norm(error) < tol:
            break
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[0:3, legs]
        dq = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(3), error)
        v = np.zeros(model.nv)
        v[legs] = dq
        q = pin.integrate(model, q, v)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    return q, float(np.linalg.norm(target - data.oMf[fid].translation))


def touch_state(robot, ground, memory, t: float, left_force: float, sink: float) -> SwingState:
    """The left foot on z = 0 (its heel corner at ``left_force`` [N]), the right's corners
    (the ground estimate's support) ``sink`` [m] below it: a left swing state at ``t``."""
    corners = robot.corner_in_world.copy()
    corners[0:4, 2] -= sink
    forces = np.r_[[50.0] * 4, [left_force, 0.0, 0.0, 0.0]]
    ground.update(t, ("r",), corners, forces, np.zeros(2))
    return SwingState("l", t, 0.5, True, WalkReference()(t), 1.0, 0.5, DT, memory, ground=ground)
