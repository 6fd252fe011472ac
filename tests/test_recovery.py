"""N-step push recovery (issue 12, :mod:`hybrid_walk.recovery`).

The stepping foot's choice against the geometry of the feet and the capture point; the
legs' reach against its constraint (the hip-to-ankle distance); the phase logic's
requested single support; the pushed swing's landing against the nominal law with the
same numbers; the parameters' checks; and the controller bit-identical with it off.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from hybrid_walk.capture import StepAdjustmentParams
from hybrid_walk.controller import ControllerParams, WalkingController
from hybrid_walk.mari2 import MARI2
from hybrid_walk.model import RobotModel
from hybrid_walk.phase import Phase, PhaseLogic
from hybrid_walk.posture import stand_configuration
from hybrid_walk.recovery import (
    RecoveryParams,
    box_excess,
    lateral_stance,
    one_step_capturable,
    outward_excess,
    overreach_swing,
    reach_height,
    recovery_swing,
)
from hybrid_walk.references import WalkReference
from hybrid_walk.runner import run
from hybrid_walk.scenarios import (
    NO_LANDING,
    ROBUST_INSET,
    ROBUST_NSTEP,
    ROBUST_REACH2,
    ROBUST_TIMING,
    ROBUST_TOE,
    hold_without,
    scenario,
    with_overrides,
)
from hybrid_walk.swing import HybridSwing, SwingState

#: The feet side by side, 17 cm apart, 7.6 cm wide, 20 cm long (right 1..4, left 1..4);
#: the right foot's x from -0.05 to 0.15, the left one's shifted by ``ahead`` [m].
FOOT = np.array([[-0.05, 0.038], [0.15, 0.038], [-0.05, -0.038], [0.15, -0.038]])


def feet(ahead: float = 0.0) -> np.ndarray:
    """The 8 corners (x, y) of a right foot at y = -0.085 and a left one at 0.085."""
    right = FOOT + np.array([0.0, -0.085])
    left = FOOT + np.array([ahead, 0.085])
    return np.vstack((right, left))


PUSHED = np.array([0.1, 0.0])  # a DCM error beyond min_error
PARAMS = RecoveryParams(enabled=True, margin=0.02, min_error=0.04)


def test_box_excess_is_the_signed_distance_per_axis() -> None:
    corners = feet()  # x in [-0.05, 0.15], y in [-0.123, 0.123]
    assert box_excess(np.array([0.0, 0.0]), corners) == (0.0, 0.0)
    dx, dy = box_excess(np.array([0.25, -0.2]), corners)
    assert dx == pytest.approx(0.10) and dy == pytest.approx(-0.077)
    dx, dy = box_excess(np.array([-0.08, 0.15]), corners)
    assert dx == pytest.approx(-0.03) and dy == pytest.approx(0.027)


def test_a_capture_point_beyond_the_feet_sideways_steps_the_foot_on_its_side() -> None:
    """No crossing: beyond the left edge the left foot steps out, beyond the right the right."""
    corners = feet()
    assert recovery_swing(np.array([0.05, 0.16]), PUSHED, corners, PARAMS) == "l"
    assert recovery_swing(np.array([0.05, -0.16]), PUSHED, corners, PARAMS) == "r"
    # Within the margin, or a DCM error the nominal walk has (the sway): no step.
    assert recovery_swing(np.array([0.05, 0.14]), PUSHED, corners, PARAMS) is None
    assert recovery_swing(np.array([0.05, 0.16]), np.array([0.03, 0.0]), corners, PARAMS) is None


def test_along_the_walk_the_foot_the_capture_point_is_not_over_steps() -> None:
    """Beyond the toes: the stance is the foot the lateral capture point lies over."""
    corners = feet(ahead=0.1)  # the left foot ahead
    over_left = np.array([0.30, 0.06])  # past the left inner edge (0.047)
    over_right = np.array([0.30, -0.06])
    between = np.array([0.30, 0.0])
    assert recovery_swing(over_left, PUSHED, corners, PARAMS) == "r"
    assert recovery_swing(over_right, PUSHED, corners, PARAMS) == "l"
    assert recovery_swing(between, PUSHED, corners, PARAMS) is None  # wait for the sway
    assert lateral_stance(0.047 + 0.011, corners, 0.01) == "l"
    assert lateral_stance(0.047 + 0.009, corners, 0.01) is None
    assert lateral_stance(-0.047 - 0.011, corners, 0.01) == "r"


def test_a_foot_beyond_reach_steps_once_the_other_can_stand() -> None:
    """The rear foot 0.3 m behind the hips: it steps when xi is over the front foot."""
    params = dataclasses.replace(PARAMS, reach=0.2)
    corners = feet(ahead=0.2)  # left foot centre x 0.25, right 0.05
    inside = np.array([0.2, 0.06])  # within the box, over the left (front) foot
    small = np.zeros(2)  # no push: the reach alone
    assert recovery_swing(inside, small, corners, params, trunk_x=0.35) == "r"
    assert recovery_swing(inside, small, corners, params, trunk_x=0.2) is None  # 0.15 m
    # xi over the rear foot: it cannot lift: no step.
    assert recovery_swing(np.array([0.2, -0.06]), small, corners, params, 0.35) is None
    assert overreach_swing(0.35, (0.05, 0.25), params) == "r"
    assert overreach_swing(-0.2, (0.05, 0.25), params) == "l"  # walking backward: 0.45 m
    assert overreach_swing(0.35, (0.05, 0.25), PARAMS) is None  # reach off


def test_outward_excess_is_measured_from_the_stance_foots_outer_edge() -> None:
    corners = feet()
    left, right = corners[4:8], corners[0:4]
    assert outward_excess(0.15, left, "r") == pytest.approx(0.15 - 0.123)
    assert outward_excess(0.10, left, "r") == pytest.approx(0.10 - 0.123)
    assert outward_excess(-0.13, right, "l") == pytest.approx(0.007)


def test_reach_height_puts_the_ankle_on_the_legs_sphere() -> None:
    """Constraint residual: |hip - ankle| = leg at the returned height, hip above the ankle."""
    rng = np.random.default_rng(5)
    leg, ankle = MARI2.leg[2].a + MARI2.leg[3].a, MARI2.leg[5].a
    for _ in range(20):
        sole = np.r_[rng.uniform(-0.3, 0.3, 2), rng.uniform(-0.05, 0.05)]
        hip = np.r_[sole[0:2] + rng.uniform(-0.3, 0.3, 2), 0.0]
        z = reach_height(hip, sole, leg, ankle)
        d = math.hypot(*(hip[0:2] - sole[0:2]))
        if d < leg:
            residual = math.dist((hip[0], hip[1], z), (sole[0], sole[1], sole[2] + ankle)) - leg
            assert abs(residual) < 1e-12 and z > sole[2] + ankle
        else:
            assert z == sole[2] + ankle
    # Mari-2 at its stand height: the reach along x is ~0.215 m (the brief's figure).
    height = MARI2.stand_height - ankle
    assert math.sqrt(leg**2 - height**2) == pytest.approx(0.2157, abs=1e-3)


def test_a_requested_support_starts_latched_and_ends_after_a_liftoff() -> None:
    logic = PhaseLogic()
    corner_y = np.array([-0.123, -0.123, -0.047, -0.047, 0.047, 0.047, 0.123, 0.123])
    down, right_up = np.full(8, 100.0), np.concatenate((np.zeros(4), np.full(4, 100.0)))
    left_up = np.concatenate((np.full(4, 100.0), np.zeros(4)))
    # The trunk over the right foot: the sway alone would start right support...
    assert PhaseLogic().update(0.0, -0.07, corner_y, down) == Phase.RIGHT
    # ...a request (the left foot stands, the right steps) comes first.
    assert logic.update(0.0, -0.07, corner_y, down, request=Phase.LEFT) == Phase.LEFT
    assert logic.requested and logic.swing_start == 0.0
    # The swing foot has not lifted: its load is no touchdown, whatever the trunk does.
    assert logic.update(0.1, 0.0, corner_y, down) == Phase.LEFT
    assert logic.update(0.2, 0.0, corner_y, right_up) == Phase.LEFT  # lifted
    assert logic.update(0.3, 0.0, corner_y, down) == Phase.DOUBLE  # down: a touchdown
    assert logic.touchdowns == [(0.3, "r")] and not logic.requested
    # A request in single support changes nothing.
    assert logic.update(0.4, -0.07, corner_y, left_up) == Phase.RIGHT
    assert logic.update(0.5, -0.07, corner_y, left_up, request=Phase.LEFT) == Phase.RIGHT


def test_a_pushed_swing_lands_on_its_own_profile(robot: RobotModel) -> None:
    """A pushed state with push_landing_* is the nominal law with those numbers."""
    q = stand_configuration(robot)
    q[robot.joint_q_index("l_knee")] -= 0.3
    q[robot.joint_q_index("l_hip_pitch")] += 0.15
    q[robot.joint_q_index("l_ankle_pitch")] += 0.15
    v = np.zeros(robot.model.nv)
    v[robot.leg_v_indices("l")] = np.random.default_rng(3).normal(scale=0.3, size=6)
    robot.update(q, v)
    fast = dict(landing_speed=0.05, landing_time=0.05, landing_max_speed=0.3)
    pushed_law = HybridSwing(landing="profile", **{f"push_{k}": x for k, x in fast.items()})
    reference_law = HybridSwing(landing="profile", **fast)
    plain = HybridSwing(landing="profile")
    t, start = 2.3, 2.0  # 0.3 s into the descent: past the speed-up (a t = 0.3 m/s)

    def state(pushed: bool) -> SwingState:
        """Pushed: the descent called at ``start``; else (7.10)'s hold ending then."""
        return SwingState(
            side="l",
            t=t,
            swing_start=1.0,
            first_step_done=True,
            target=WalkReference()(t),
            direction=1.0,
            last_touchdown=start if pushed else start - plain.gz_hold,
            dt=5e-4,
            memory={},
            descent_start=start if pushed else None,
        )

    g_pushed = pushed_law.gravity(robot, state(True))[2]
    assert g_pushed == pytest.approx(reference_law.gravity(robot, state(False))[2], rel=1e-12)
    assert g_pushed != pytest.approx(plain.gravity(robot, state(False))[2], rel=1e-3)
    # The nominal swing keeps the soft landing; off (None), a pushed one lands as it does.
    assert pushed_law.gravity(robot, state(False))[2] == plain.gravity(robot, state(False))[2]
    assert plain.gravity(robot, state(True))[2] == plain.gravity(robot, state(False))[2]


def test_recovery_parameters_are_checked_by_name() -> None:
    with pytest.raises(ValueError, match="recovery.margin"):
        RecoveryParams(margin=-0.01)
    with pytest.raises(ValueError, match="recovery.reach"):
        RecoveryParams(reach=math.inf)
    with pytest.raises(ValueError, match="push_landing_time"):
        HybridSwing(push_landing_time=0.0)
    with pytest.raises(ValueError, match="needs controller.step_adjustment"):
        ControllerParams(recovery=RecoveryParams(enabled=True))


def test_controller_is_bit_identical_when_no_step_is_needed() -> None:
    """Enabled with margins nothing reaches: the same torques as the adjustment alone."""
    model = RobotModel()
    q = stand_configuration(model)
    v = np.zeros(model.model.nv)
    v[0:2] = (0.05, -0.03)
    forces = np.full(8, 100.0)  # double support
    step = StepAdjustmentParams(enabled=True)
    far = RecoveryParams(enabled=True, margin=10.0, reach=10.0, outward_margin=10.0)
    outputs = []
    for recovery in (RecoveryParams(), far):
        params = ControllerParams(step_adjustment=step, recovery=recovery)
        controller = WalkingController(WalkReference(), params=params)
        for k in range(3):
            out = controller.compute(0.5 + 0.001 * k, q, v, forces)
        outputs.append(out)
    assert outputs[0].phase == outputs[1].phase == Phase.DOUBLE
    np.testing.assert_array_equal(outputs[0].tau, outputs[1].tau)


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


def test_a_forward_push_in_single_support_is_caught_with_the_pushed_landing() -> None:
    """25 N s forward in the first left support, ``HOLD`` before the landing joined it
    (``NO_LANDING``) and without ``ROBUST_TOE`` (whose steps of a push along the walk
    catch this push without the N-step recovery): without ROBUST_NSTEP it falls, with
    it walks.

    The capture step lands 0.24 s after the push (0.5 s with the soft landing), and the
    walk goes on (measured: the same push at 30 N s still fells it).
    """
    push = {
        "push.impulse": "25",
        "push.direction": "0",
        "push.phase": "single",
        "push.stance": "left",
        "push.step": "1",
        "run.duration": "5.5",
    }
    outcomes = {}
    hold = hold_without(ROBUST_TOE, ROBUST_REACH2, ROBUST_INSET)  # reach_gain needs TOE's
    without = {k: v for k, v in hold.items() if k not in ROBUST_NSTEP}
    assert ROBUST_TIMING.items() <= without.items()
    for name, extra in (("timing", without), ("nstep", hold)):
        s = with_overrides(scenario("forward"), {**push, **extra, **NO_LANDING}).resolved()
        controller, plant = s.build()
        result = run(controller, plant, s.run, sensor=s.contact_sensor())
        outcomes[name] = (result, controller.phase_logic.touchdowns)
    timing, _ = outcomes["timing"]
    nstep, touchdowns = outcomes["nstep"]
    assert not timing.ok and "fell" in timing.message
    assert nstep.ok, nstep.message
    push_time = s.push.time  # the first left support's (resolved)
    first = min(t for t, _ in touchdowns if t > push_time)
    assert first - push_time < 0.3


def test_one_step_capturability_against_the_integrated_lipm() -> None:
    """The capture point after the step time, by RK4 on c'' = w^2 (c - p), and the reach."""
    w, step_time = 4.09, 0.3
    stance = FOOT + np.array([0.0, 0.085])  # the left foot alone
    for xi0 in (np.array([0.3, 0.1]), np.array([0.05, 0.2]), np.array([0.0, -0.1])):
        lo, hi = stance.min(axis=0), stance.max(axis=0)
        p = np.clip(xi0, lo, hi)  # the CoP at the foot's point nearest xi
        c, v = p.copy(), (xi0 - p) * w  # a CoM over p moving so that its DCM is xi0
        n = 3000
        h = step_time / n
        for _ in range(n):

            def f(state: np.ndarray, p: np.ndarray = p) -> np.ndarray:
                return np.r_[state[2:4], w * w * (state[0:2] - p)]

            y = np.r_[c, v]
            k1 = f(y)
            k2 = f(y + 0.5 * h * k1)
            k3 = f(y + 0.5 * h * k2)
            k4 = f(y + h * k3)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            c, v = y[0:2], y[2:4]
        distance = float(np.hypot(*(c + v / w - stance.mean(axis=0))))
        assert one_step_capturable(xi0, stance, w, step_time, distance + 1e-6)
        assert not one_step_capturable(xi0, stance, w, step_time, distance - 1e-6)


def test_a_recovery_step_that_cannot_reach_the_capture_point_is_not_started() -> None:
    """Beyond the left edge the left foot steps out, if a 0.1 s step lands within 0.35 m.

    From the right foot's inner edge (y -0.047), xi at 0.15 is at 0.296 after 0.1 s
    (e^0.409 = 1.505), 0.334 m from that foot's centre; xi at 0.30 at 0.475 (0.56 m). With
    a 0.3 s step (e^1.227 = 3.41) even the first is out of reach (0.71 m).
    """
    params = dataclasses.replace(PARAMS, step_reach=0.35, step_time=0.1)
    corners, w = feet(), 4.09
    near, far = np.array([0.05, 0.15]), np.array([0.05, 0.30])
    assert recovery_swing(near, PUSHED, corners, params, omega=w) == "l"
    assert recovery_swing(far, PUSHED, corners, params, omega=w) is None
    assert recovery_swing(far, PUSHED, corners, PARAMS, omega=w) == "l"  # no test
    slow = dataclasses.replace(params, step_time=0.3)
    assert recovery_swing(near, PUSHED, corners, slow, omega=w) is None


def test_the_reference_takes_the_landed_foothold_with_reanchor_landed() -> None:
    """A touchdown in a tick: the step's shift is the left sole's landed (x, y) - nominal."""
    model = RobotModel()
    q = stand_configuration(model)  # the trunk between the feet: back inside the right edge
    v = np.zeros(model.model.nv)
    recovery = RecoveryParams(enabled=True, reanchor_landed=True)
    params = ControllerParams(step_adjustment=StepAdjustmentParams(enabled=True), recovery=recovery)
    controller = WalkingController(WalkReference(), params=params)
    logic, adjuster = controller.phase_logic, controller.step_adjuster
    logic.phase, logic.trigger_1, logic._lifted = Phase.RIGHT, True, True  # left swinging
    nominal = np.array([0.02, 0.1])
    controller._nominal_foothold = nominal
    adjuster.shift = np.array([0.08, 0.06])  # where it was sent: not where it landed
    out = controller.compute(1.0, q, v, np.full(8, 100.0))
    assert out.phase == Phase.DOUBLE and logic.touchdowns == [(1.0, "l")]
    data = model.model.createData()
    pin.framesForwardKinematics(model.model, data, q)
    sole = data.oMf[model.model.getFrameId("l_sole")].translation
    (_, side, dx, dy), *_ = adjuster.steps
    assert side == "l"
    np.testing.assert_allclose([dx, dy], sole[0:2] - nominal, atol=1e-12)
    np.testing.assert_allclose(adjuster.offset, [1.0, 0.5] * (sole[0:2] - nominal), atol=1e-12)


def _pushed_sideways(recovery: RecoveryParams, touchdown: float | None = None):
    """One double-support tick at 0.5 s, the trunk between the feet moving at 0.6 m/s to +y.

    xi_y = c_y + 0.6 / omega ~ 0.15 m, beyond the left foot's outer edge (0.123) by more
    than 2 cm, and the DCM error ~ 0.15 m: a step of the left foot is due.
    """
    model = RobotModel()
    q = stand_configuration(model)
    v = np.zeros(model.model.nv)
    v[1] = 0.6
    params = ControllerParams(step_adjustment=StepAdjustmentParams(enabled=True), recovery=recovery)
    controller = WalkingController(WalkReference(), params=params)
    if touchdown is not None:
        controller.phase_logic.touchdowns.append((touchdown, "r"))
    out = controller.compute(0.5, q, v, np.full(8, 100.0))
    return controller, out


def test_the_controller_requests_the_step_and_lifts_the_foot_on_a_fresh_clock() -> None:
    recovery = RecoveryParams(enabled=True, lift_time=0.15)
    controller, out = _pushed_sideways(recovery)
    logic, adjuster = controller.phase_logic, controller.step_adjuster
    xi_y = controller.model.data.com[0][1] + 0.6 / adjuster.omega
    assert xi_y > 0.123 + recovery.margin
    assert out.phase == Phase.RIGHT and logic.requested  # the left foot steps out
    assert adjuster.early and adjuster.early_since == 0.5  # a pushed swing from now
    # (7.10)'s lift from the request (g_z = 12 until the lift time's end), not from the
    # last touchdown (0: long decayed by 0.5 s).
    assert out.swing_gravity[2] == pytest.approx(HybridSwing().gz_high)
    # No step within ``delay`` of the last touchdown; none either with the feature off.
    assert _pushed_sideways(recovery, touchdown=0.45)[1].phase == Phase.DOUBLE
    assert _pushed_sideways(RecoveryParams(), touchdown=None)[1].phase == Phase.DOUBLE
