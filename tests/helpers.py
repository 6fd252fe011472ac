"""Helpers shared by several test files (not tests themselves)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from hybrid_walk.controller import ControllerParams, WalkingController
from hybrid_walk.model import RobotModel
from hybrid_walk.phase import Phase
from hybrid_walk.posture import stand_configuration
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


def pushed_left_support(
    params: ControllerParams, trunk_velocity_xy: tuple[float, float], ticks: int
):
    """``ticks`` controller ticks from 1 s of a left single support (the right swing
    called early at 0.9 s), the robot standing with its trunk at ``trunk_velocity_xy``
    [m/s], world-aligned. Returns (controller, model, q, the ticks' outputs), each tick
    checked to stay in left support."""
    model = RobotModel()
    q = stand_configuration(model)
    v = np.zeros(model.model.nv)
    v[0:2] = trunk_velocity_xy
    controller = WalkingController(WalkReference(), params=params)
    logic, adjuster = controller.phase_logic, controller.step_adjuster
    logic.phase, logic.trigger_2, logic.ls_time = Phase.LEFT, True, 0.5  # right foot swinging
    adjuster.early, adjuster.early_since = True, 0.9
    forces = np.concatenate((np.zeros(4), np.full(4, 100.0)))  # the right foot in the air
    outs = [controller.compute(1.0 + 0.0005 * k, q, v, forces) for k in range(ticks)]
    assert [out.phase for out in outs] == [Phase.LEFT] * ticks
    return controller, model, q, outs
