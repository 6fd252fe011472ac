"""Controller pieces against closed forms: pose error (4.5), (4.10)-(4.11), swing errors, phases."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from hybrid_walk.controller import WalkingController
from hybrid_walk.model import RobotModel, to_thesis_convention
from hybrid_walk.phase import Phase, PhaseLogic, PhaseParams
from hybrid_walk.posture import stand_configuration
from hybrid_walk.references import StepReference, WalkReference
from hybrid_walk.swing import HybridSwing, SwingState, decaying_gravity
from hybrid_walk.trunk_control import (
    TrunkGains,
    desired_base_wrench,
    orientation_error,
    reference_acceleration,
)


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


def test_orientation_error_is_the_small_rotation_vector() -> None:
    """(4.8)-(4.9): for R_ref = exp(theta) R, the error is theta to second order."""
    rng = np.random.default_rng(20)
    for _ in range(20):
        R = pin.exp3(rng.normal(size=3))
        theta = rng.normal(size=3) * 1e-3
        error = orientation_error(R, pin.exp3(theta) @ R)
        np.testing.assert_allclose(error, theta, atol=2e-6 * np.linalg.norm(theta) * 1e3)


def test_walk_reference_derivatives_by_finite_differences() -> None:
    ref = WalkReference(speed=-0.05, sway=0.09, period=3.0)
    for t in np.linspace(0.25, 6.0, 12):  # away from the ramp start
        eps = 1e-6
        a, b = ref(t - eps), ref(t + eps)
        np.testing.assert_allclose(
            (b.position - a.position) / (2 * eps), ref(t).velocity, atol=1e-8
        )
        np.testing.assert_allclose(
            (b.velocity - a.velocity) / (2 * eps), ref(t).acceleration, atol=1e-7
        )
    assert ref(1.0).position[0] == pytest.approx(-0.05)
    assert WalkReference()(1.0).position[1] == pytest.approx(-0.075)  # Appendix B at t = 1 s


def test_desired_wrench_equals_the_thesis_world_form(robot) -> None:
    """(4.11) in Pinocchio's rows is T^-T of the thesis's world-frame (H nu + b)_base."""
    rng = np.random.default_rng(21)
    for _ in range(20):
        q = stand_configuration(robot)
        q[3:7] = pin.Quaternion(pin.exp3(rng.normal(size=3) * 0.3)).coeffs()
        v = rng.normal(size=robot.model.nv)
        robot.update(q, v)
        R = robot.data.oMi[1].rotation
        nu = rng.normal(size=6)
        wrench = desired_base_wrench(robot.H, robot.b, nu, R, v)
        H_w, b_w, _ = to_thesis_convention(q, v, robot.H, robot.b)
        nu_w = np.concatenate([nu, np.zeros(robot.model.nv - 6)])
        # The base rows of H_w nu_w + b_w, with joint accelerations neglected as (4.11) does.
        expected = (H_w @ nu_w + b_w)[0:6]
        np.testing.assert_allclose(np.r_[R @ wrench[0:3], R @ wrench[3:6]], expected, atol=1e-9)


def test_reference_acceleration_is_the_pd_law_of_4_10() -> None:
    gains = TrunkGains()
    target = WalkReference()(0.7)
    p = target.position + np.array([0.01, -0.02, 0.005])
    v = target.velocity + np.array([0.1, 0.0, -0.05])
    w = np.array([0.0, 0.2, 0.0])
    tilt = np.array([0.02, -0.01, 0.03])
    nu = reference_acceleration(gains, target, p, pin.exp3(-tilt), v, w)
    # The trunk rotated by -tilt from the level reference: the pose error is about +tilt.
    np.testing.assert_allclose(
        nu[3:], np.array(gains.K0[3:]) * tilt - np.array(gains.K1[3:]) * w, rtol=2e-3
    )
    expected_lin = (
        target.acceleration
        + np.array(gains.K0[:3]) * (target.position - p)
        + np.array(gains.K1[:3]) * (target.velocity - v)
    )
    np.testing.assert_allclose(nu[:3], expected_lin, atol=1e-12)
    with pytest.raises(ValueError, match="K0"):
        TrunkGains(K0=(1.0, 2.0))


def test_swing_joint_errors_invert_the_foot_jacobian(robot) -> None:
    """(6.8): with S = I, e_theta maps back through the leg Jacobian to the foot error."""
    law = HybridSwing(selection=(1.0,) * 6, damping=0.0)
    q = stand_configuration(robot)
    robot.update(q, np.zeros(robot.model.nv))
    state = SwingState("l", 0.5, 0.0, False, WalkReference()(0.5), 1.0)
    e_theta, _ = law.joint_errors(robot, state)
    p_ref, _ = law.foot_reference(robot, state)
    J = robot.J_soles[6:12][:, robot.leg_v_indices("l")]
    error = np.concatenate([p_ref - robot.sole_in_world[1], np.zeros(3)])
    np.testing.assert_allclose(J @ e_theta, error, atol=1e-12)
    # At a straight knee the plain inverse refuses; the damped one answers.
    straight = robot.stance_configuration()
    robot.update(straight, np.zeros(robot.model.nv))
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        law.joint_errors(robot, state)
    e_damped, _ = HybridSwing(damping=0.05).joint_errors(robot, state)
    assert np.all(np.isfinite(e_damped))


def test_decaying_gravity_of_7_10() -> None:
    assert decaying_gravity(1.3, 1.0, 12.0, 0.4) == 12.0
    assert decaying_gravity(2.4, 1.0, 12.0, 0.4) == pytest.approx(12.0 * np.exp(-1.0))


def test_phase_logic_follows_appendix_b() -> None:
    """Right support 1 cm past the right foot's inner edge, touchdown back inside it."""
    logic = PhaseLogic(PhaseParams())
    corner_y = np.array([-0.047, -0.047, -0.123, -0.123, 0.123, 0.123, 0.047, 0.047])
    loaded = np.full(8, 100.0)
    right_only = np.r_[np.full(4, 200.0), np.zeros(4)]
    assert logic.update(0.0, 0.0, corner_y, loaded) == Phase.DOUBLE
    assert logic.update(0.5, -0.058, corner_y, loaded) == Phase.RIGHT
    assert logic.rs_time == 0.5 and logic.swing_start == 0.5
    # Latched: stays in right support while the trunk is between the edges...
    assert logic.update(1.0, -0.05, corner_y, right_only) == Phase.RIGHT
    # ... and past the inner edge without a touchdown.
    assert logic.update(1.4, -0.04, corner_y, right_only) == Phase.RIGHT
    assert not logic.first_step_done
    assert logic.update(1.5, -0.04, corner_y, loaded) == Phase.DOUBLE
    assert logic.touchdowns == [(1.5, "l")] and logic.first_step_done
    assert logic.update(2.5, 0.058, corner_y, loaded) == Phase.LEFT
    assert logic.ls_time == 2.5


def test_phase_logic_can_require_a_liftoff() -> None:
    corner_y = np.array([-0.047] * 2 + [-0.123] * 2 + [0.123] * 2 + [0.047] * 2)
    loaded = np.full(8, 100.0)
    strict = PhaseLogic(PhaseParams(require_liftoff=True))
    thesis = PhaseLogic(PhaseParams())
    for logic in (strict, thesis):
        logic.update(0.5, -0.06, corner_y, loaded)
        logic.update(1.4, -0.04, corner_y, loaded)  # trunk back, swing foot never lifted
    assert thesis.phase == Phase.DOUBLE  # the thesis accepts the shuffle
    assert strict.phase == Phase.RIGHT


def test_double_support_tick_balances_the_weight(robot) -> None:
    """At rest on the stand posture with a step reference, the planned forces carry m g."""
    controller = WalkingController(StepReference(), model=RobotModel())
    q = stand_configuration(controller.model)
    out = controller.compute(0.0, q, np.zeros(18), np.full(8, 100.0))
    assert out.phase == Phase.DOUBLE and out.qp_status == 0
    weight = controller.model.mass * controller.model.robot.gravity
    assert out.forces[:, 2].sum() == pytest.approx(weight, rel=1e-4)
    # Mirror symmetry: right corners 1..4 face left corners 3, 4, 1, 2 across the midplane.
    mirror = out.forces[4:][[2, 3, 0, 1]]
    np.testing.assert_allclose(out.forces[:4, [0, 2]], mirror[:, [0, 2]], atol=1e-3)
    np.testing.assert_allclose(out.forces[:4, 1], -mirror[:, 1], atol=1e-3)


def test_stance_feedforward_keeps_the_feet_still(robot) -> None:
    """The feedforward's accelerations keep moving-but-planted soles at rest, to O(dt)."""
    rng = np.random.default_rng(22)
    controller = WalkingController(StepReference(), model=RobotModel())
    m = controller.model
    q = stand_configuration(m)
    m.update(q, np.zeros(m.model.nv))
    # A velocity that leaves both soles still: the trunk moves, the legs follow.
    null = np.linalg.svd(m.J_soles)[2][12:]
    v = null.T @ rng.normal(size=6)
    m.update(q, v)
    np.testing.assert_allclose(m.J_soles @ v, 0.0, atol=1e-12)
    base = rng.normal(size=6)
    a = controller._stance_acceleration(Phase.DOUBLE, base)
    np.testing.assert_allclose(a[0:6], base)
    dt = 1e-6
    q1 = pin.integrate(m.model, q, v * dt)
    v1 = v + a * dt
    m.update(q1, v1)
    # Sole twists after dt: zero to O(dt^2), so their rate is zero to O(dt).
    np.testing.assert_allclose(m.J_soles @ v1 / dt, 0.0, atol=1e-4)
    # Without the drift term Jdot v the soles would accelerate: the test can fail.
    m.update(q, v)
    a_right = controller._stance_acceleration(Phase.RIGHT, base)
    np.testing.assert_array_equal(a_right[m.leg_v_indices("l")], 0.0)  # swing leg: none


def test_swing_reaction_is_the_base_wrench_of_the_leg_motion(robot) -> None:
    """The reaction equals Pinocchio's RNEA for the leg accelerating under its torques.

    Base at zero world-frame acceleration (Pinocchio's base acceleration (v_b x w_b, 0)),
    the other leg still; the leg's accelerations solve RNEA's leg rows = tau.
    """
    rng = np.random.default_rng(23)
    controller = WalkingController(WalkReference(), model=RobotModel())
    m = controller.model
    q = stand_configuration(m)
    v = rng.normal(size=m.model.nv) * 0.1
    m.update(q, v)
    tau = rng.normal(size=6) * 10.0
    legs = m.leg_v_indices("l")
    reaction = controller._swing_reaction("l", tau)
    data = m.model.createData()
    a0 = np.zeros(m.model.nv)
    a0[0:3] = np.cross(v[0:3], v[3:6])
    rnea0 = pin.rnea(m.model, data, q, v, a0)
    H = pin.crba(m.model, data, q)
    qdd = np.linalg.solve(H[np.ix_(legs, legs)], tau - rnea0[legs])
    a = a0.copy()
    a[legs] = qdd
    rnea = pin.rnea(m.model, data, q, v, a)
    np.testing.assert_allclose(rnea[legs], tau, atol=1e-9)
    np.testing.assert_allclose(reaction, (rnea - rnea0)[0:6], atol=1e-9)


def test_phase_logic_waits_for_the_capture_point_over_the_new_stance_foot() -> None:
    """``support_x_margin``: no lift of the trailing leg with the CoM behind its new foot.

    The left foot stands ahead, its corners at x = 0.83..1.03 m (heel at 0.83); the
    trunk sways over it (Appendix B's y condition met). Walking forward, left support
    starts only once the capture point is 2 cm past that heel; walking backward the rear
    edge is the toe (1.03 m), so the same capture points are judged from there.
    """
    corner_y = np.array([-0.047, -0.047, -0.123, -0.123, 0.123, 0.123, 0.047, 0.047])
    corner_x = np.array([0.58, 0.78, 0.58, 0.78, 0.83, 1.03, 0.83, 1.03])
    loaded = np.full(8, 100.0)
    margin = 0.02
    cases = [  # (capture point x [m], walking direction, left support expected)
        (0.82, 1.0, False),  # behind the heel: the trunk would fall back
        (0.83 + margin - 1e-4, 1.0, False),
        (0.83 + margin + 1e-4, 1.0, True),
        (1.03 - margin + 1e-4, -1.0, False),  # walking backward: the toe is the rear edge
        (1.03 - margin - 1e-4, -1.0, True),
    ]
    for xi_x, direction, expected in cases:
        logic = PhaseLogic(PhaseParams(support_x_margin=margin))
        phase = logic.update(0.5, 0.058, corner_y, loaded, along=(xi_x, corner_x, direction))
        assert (phase == Phase.LEFT) == expected, (xi_x, direction)
        thesis = PhaseLogic(PhaseParams())  # Appendix B's: the y condition alone
        thesis_phase = thesis.update(
            0.5, 0.058, corner_y, loaded, along=(xi_x, corner_x, direction)
        )
        assert thesis_phase == Phase.LEFT
    # Once latched the x condition no longer ends the single support.
    logic = PhaseLogic(PhaseParams(support_x_margin=margin))
    logic.update(0.5, 0.058, corner_y, loaded, along=(0.9, corner_x, 1.0))
    left_only = np.r_[np.zeros(4), np.full(4, 200.0)]
    assert logic.update(0.6, 0.058, corner_y, left_only, along=(0.7, corner_x, 1.0)) == Phase.LEFT
    with pytest.raises(ValueError, match="support_x_margin"):
        PhaseParams(support_x_margin=float("nan"))


def test_phase_logic_x_condition_bounds_the_front_and_gates_requests() -> None:
    """``support_x_reach`` bounds the capture point past the toe; ``support_x_requests``
    drops a recovery's requested single support while it is behind that foot's heel."""
    corner_y = np.array([-0.047, -0.047, -0.123, -0.123, 0.123, 0.123, 0.047, 0.047])
    corner_x = np.array([0.52, 0.72, 0.52, 0.72, 0.22, 0.42, 0.22, 0.42])  # left behind
    loaded = np.full(8, 100.0)
    params = PhaseParams(support_x_margin=0.02, support_x_reach=0.05)
    for xi_x, expected in ((0.42 + 0.05 - 1e-4, Phase.LEFT), (0.42 + 0.05 + 1e-4, Phase.DOUBLE)):
        logic = PhaseLogic(params)  # the trunk sways over the trailing (left) foot
        assert logic.update(0.5, 0.058, corner_y, loaded, along=(xi_x, corner_x, 1.0)) == expected
    # A request for right support with the capture point 2.7 cm behind the right heel:
    # kept without support_x_requests, dropped with it, kept again once xi is past it.
    behind = (0.493, corner_x, 1.0)
    plain = PhaseLogic(params)
    assert plain.update(0.5, 0.0, corner_y, loaded, request=Phase.RIGHT, along=behind) == (
        Phase.RIGHT
    )
    gated = PhaseLogic(dataclasses.replace(params, support_x_requests=True))
    assert gated.update(0.5, 0.0, corner_y, loaded, request=Phase.RIGHT, along=behind) == (
        Phase.DOUBLE
    )
    over = (0.55, corner_x, 1.0)
    assert gated.update(0.6, 0.0, corner_y, loaded, request=Phase.RIGHT, along=over) == (
        Phase.RIGHT
    )
    with pytest.raises(ValueError, match="support_x_reach"):
        PhaseParams(support_x_reach=float("inf"))
    # Without support_x_margin the x condition is never evaluated: both would do nothing.
    with pytest.raises(ValueError, match="support_x_reach needs phase.support_x_margin"):
        PhaseParams(support_x_reach=0.05)
    with pytest.raises(ValueError, match="support_x_requests needs phase.support_x_margin"):
        PhaseParams(support_x_requests=True)
