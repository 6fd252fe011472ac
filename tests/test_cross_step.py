"""Crossed capture steps (issue 12, :mod:`hybrid_walk.cross_step`).

The segment distance against a brute-force sampling of both segments; the call and the
foothold against their closed forms and the kinematic limits; the path rule against the
box it must keep clear; and, with Pinocchio's placements, the shanks' least distance
over a crossed swing of the right leg in front of the left, built by inverse kinematics
along the path the rule gives, against a bound (the shanks are 5 cm thick blocks).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from helpers import solve_sole

from hybrid_walk.controller import ControllerParams
from hybrid_walk.cross_step import (
    CrossStep,
    CrossStepParams,
    clear_waypoint,
    cross_call,
    crossed_foothold,
    landing_clear,
    lifted,
    predicted_capture,
    segment_distance,
    shank_clearance,
    uncrossed_x,
    uncrossed_y,
    unrolled,
)
from hybrid_walk.mari2 import MARI2
from hybrid_walk.model import RobotModel
from hybrid_walk.posture import stand_configuration
from hybrid_walk.references import TrunkTarget
from hybrid_walk.scenarios import (
    HOLD,
    ROBUST_CROSS,
    ROBUST_CROSS_RESUME,
    scenario,
    with_overrides,
)
from hybrid_walk.swing import HybridSwing, SwingState

PARAMS = CrossStepParams(enabled=True)
LEFT_Y = np.array([0.044, 0.044, 0.120, 0.120])  # a left stance foot's corners' y [m]
PUSHED = np.array([0.0, 0.06])  # a DCM error beyond min_error [m]


def _brute_distance(p0, p1, q0, q1, n: int = 401) -> float:
    s = np.linspace(0.0, 1.0, n)[:, None]
    a = p0 + s * (p1 - p0)
    b = q0 + s * (q1 - q0)
    return float(np.min(np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)))


def test_segment_distance_matches_sampling() -> None:
    rng = np.random.default_rng(7)
    for _ in range(50):
        p0, p1, q0, q1 = rng.normal(size=(4, 3))
        d = segment_distance(p0, p1, q0, q1)
        brute = _brute_distance(p0, p1, q0, q1)
        # The closed form is the true minimum: at or below the sampled one, within the
        # sampling's resolution (segments of length <~ 4, 400 intervals: 1e-2 apart).
        assert d <= brute + 1e-12
        assert brute - d < 2e-2
    # Parallel and degenerate segments.
    x = np.array([1.0, 0.0, 0.0])
    assert segment_distance(0 * x, x, np.array([0, 0.3, 0]), np.array([1, 0.3, 0])) == (
        pytest.approx(0.3)
    )
    assert segment_distance(0 * x, 0 * x, x, x) == pytest.approx(1.0)


def test_call_needs_the_capture_point_beyond_the_outer_edge_and_a_push() -> None:
    # margin -0.01: within 1 cm of the outer edge (y = 0.120) or beyond it.
    assert cross_call(0.115, LEFT_Y, 1.0, PUSHED, PARAMS)
    assert not cross_call(0.105, LEFT_Y, 1.0, PUSHED, PARAMS)
    assert not cross_call(0.13, LEFT_Y, 1.0, np.array([0.0, 0.03]), PARAMS)  # no push
    # The inner side does not call (a step of the swing foot on its own side catches it).
    assert not cross_call(0.02, LEFT_Y, 1.0, PUSHED, PARAMS)
    assert cross_call(0.02, LEFT_Y, -1.0, PUSHED, PARAMS)  # a right stance's outer side


def test_foothold_lands_at_the_predicted_capture_point_within_reach() -> None:
    omega = 4.3
    stance = np.array([0.08, 0.082])
    hip = np.array([0.2, 0.03])  # the right hip, the trunk pushed toward +y
    roll = MARI2.limits.upper[2]
    foothold = crossed_foothold(
        0.125, omega, stance, LEFT_Y, 1.0, 1.0, 0.0, hip, 0.44, roll, PARAMS
    )
    assert foothold is not None
    predicted = predicted_capture(0.125, 0.120, omega, PARAMS.travel_time)
    assert predicted == pytest.approx(0.120 + 0.005 * math.exp(omega * 0.3))
    assert foothold[0] == pytest.approx(0.08 + PARAMS.gap_x)  # past the stance foot
    assert foothold[1] == pytest.approx(predicted)  # 5.6 cm beyond: within min/max_cross
    near = crossed_foothold(0.1202, omega, stance, LEFT_Y, 1.0, 1.0, 0.0, hip, 0.44, roll, PARAMS)
    assert near is not None and near[1] == pytest.approx(stance[1] + PARAMS.min_cross)
    # Far out: the reach around the hip and the hip roll's limit bind.
    far = crossed_foothold(0.3, omega, stance, LEFT_Y, 1.0, 1.0, 0.0, hip, 0.44, roll, PARAMS)
    assert far is not None
    lateral = far[1] - hip[1]
    assert math.hypot(far[0] - hip[0], lateral) <= PARAMS.reach + 1e-12
    assert math.atan2(lateral, 0.44) <= roll - PARAMS.roll_margin + 1e-12
    # A hip too far behind to reach past the stance foot: no crossed step.
    behind = np.array([-0.2, 0.03])
    assert (
        crossed_foothold(0.3, omega, stance, LEFT_Y, 1.0, 1.0, 0.0, behind, 0.44, roll, PARAMS)
        is None
    )


def test_uncrossing_lands_on_its_own_side() -> None:
    # The left foot after a right foot crossed to y = 0.2: at least uncross_width beyond.
    assert uncrossed_y(0.1, 0.2, 1.0, PARAMS) == pytest.approx(0.2 + PARAMS.uncross_width)
    assert uncrossed_y(0.1, 0.2, 1.0, PARAMS, predicted_y=0.5, hip_y=0.25, lateral=0.15) == (
        pytest.approx(0.40)
    )


def _box_violation(sole: np.ndarray, stance: np.ndarray, params: CrossStepParams) -> bool:
    return abs(sole[0] - stance[0]) < params.pass_x - 1e-9 and abs(sole[1] - stance[1]) < (
        params.pass_y - 1e-9
    )


def _follow(start, target, stance, passing, params, steps=400, rate=0.03):
    """A foot moved a bounded step toward the waypoint each tick (a kinematic swing)."""
    path = [np.array(start, dtype=float)]
    for _ in range(steps):
        sole = path[-1]
        way = clear_waypoint(sole, target, stance, passing, params)
        d = way - sole
        n = float(np.linalg.norm(d))
        path.append(sole + (d if n <= rate * 0.1 else d / n * rate * 0.1))
    return np.array(path)


@pytest.mark.parametrize(
    "start, target, stance, passing, cuts",
    [
        ((0.0, -0.09), (0.30, 0.18), (0.08, 0.085), 1.0, True),  # the right foot, in front
        ((0.08, 0.085), (0.08, 0.34), (0.30, 0.20), -1.0, False),  # uncrossing, behind
        ((0.0, 0.09), (-0.22, -0.18), (0.0, -0.085), -1.0, True),  # backward, left foot
        ((0.1, 0.09), (0.35, 0.4), (0.3, 0.2), -1.0, True),  # uncrossing to the side
    ],
)
def test_path_keeps_out_of_the_stance_box_and_reaches_the_foothold(
    start, target, stance, passing, cuts
) -> None:
    stance = np.array(stance)
    target = np.array(target)
    path = _follow(start, target, stance, passing, PARAMS)
    assert not any(_box_violation(p, stance, PARAMS) for p in path)
    assert np.linalg.norm(path[-1] - target) < 1e-3
    assert landing_clear(path[-1], target, stance, PARAMS)
    # The straight line would have cut through the box (the rule is what keeps it out).
    line = np.linspace(start, target, 200)
    assert any(_box_violation(p, stance, PARAMS) for p in line) == cuts


def test_crossed_swing_keeps_the_shanks_apart() -> None:
    """Over the right foot's crossed swing in front of the left, the shanks stay >= 5 cm apart.

    The right sole follows the path rule's waypoints 3 cm above the ground, its leg's
    joints solved by inverse kinematics on Pinocchio's frame Jacobian, the left foot and
    the trunk fixed (moved as a push leaves it); each shank is the segment between its
    knee and ankle placements.
    A crossing beside the stance foot brings them closer than that.
    """
    model = RobotModel()
    q0 = stand_configuration(model)
    pin.framesForwardKinematics(model.model, model.data, q0)
    m, d = model.model, model.data
    right, left = model.sole_ids
    legs = model.leg_v_indices("r")
    stance = d.oMf[left].translation[0:2].copy()
    start = d.oMf[right].translation[0:2].copy()
    left_sole = d.oMf[left].translation.copy()
    # The trunk as a push leaves it: 10 cm ahead, 8 cm toward the stance side, 4 cm lower;
    # the left sole where it stood.
    q0[0:3] += np.array([0.1, 0.08, -0.04])
    q0, err = solve_sole(
        m, d, q0, left, model.leg_v_indices("l"), left_sole, iterations=300, tol=1e-5
    )
    assert err < 1e-4
    q0, err = solve_sole(m, d, q0, right, legs, np.array([*start, 0.0]), iterations=300, tol=1e-5)
    assert err < 1e-4
    target = stance + np.array([PARAMS.gap_x, 0.08])  # 8 cm beyond the left foot's centre
    lift = 0.03

    def clearance(path):
        q, least, worst = q0.copy(), math.inf, 0.0
        for p in path[::8]:
            q, err = solve_sole(
                m, d, q, right, legs, np.array([p[0], p[1], lift]), iterations=300, tol=1e-5
            )
            worst = max(worst, err)
            pin.forwardKinematics(m, d, q)
            least = min(least, shank_clearance(m, d))
        lo = np.array(MARI2.limits.lower * 2)
        hi = np.array(MARI2.limits.upper * 2)
        joints = q[7:]
        return least, worst, bool(np.all(joints >= lo - 1e-9) and np.all(joints <= hi + 1e-9))

    path = _follow(start, target, stance, 1.0, PARAMS, steps=1200)
    least, worst, within = clearance(path)
    assert worst < 1e-3  # the leg reached every waypoint
    assert within  # the joint limits of mari2.JointLimits hold
    assert least >= 0.05
    # The same crossing beside the stance foot (2 cm ahead of it, inside pass_x): the
    # bound fails, so it measures what the rule keeps.
    beside = np.linspace(start, stance + np.array([0.02, 0.08]), 150)
    tight, _, _ = clearance(beside)
    assert tight < 0.05


def test_state_latches_the_crossing_and_the_uncrossing() -> None:
    cross = CrossStep(PARAMS)
    cross.start(1.0, "r", 1.0, 1.0)
    assert cross.crossing == "r" and cross.calls == [(1.0, "r", 1.0)]
    cross.touchdown("r")
    assert cross.crossing is None and cross.uncrossing == "l"
    cross.touchdown("l")
    assert cross.uncrossing is None
    assert not cross.lands(1.0)  # no free path seen yet
    cross.clear = True
    assert cross.lands(PARAMS.min_swing) and not cross.lands(0.5 * PARAMS.min_swing)


def test_parameters_are_checked() -> None:
    with pytest.raises(ValueError, match="cross.reach"):
        CrossStepParams(reach=-0.1)
    with pytest.raises(ValueError, match="min_cross"):
        CrossStepParams(min_cross=0.3, max_cross=0.2)
    with pytest.raises(ValueError, match="pass_x"):
        CrossStepParams(pass_x=0.3, gap_x=0.2)
    with pytest.raises(ValueError, match="swing_gain"):
        CrossStepParams(swing_gain=0.0)
    for name in ("uncross_gain", "uncross_gz"):  # (inf: an infinite stiffness or g_high)
        with pytest.raises(ValueError, match=f"cross.{name} must be finite"):
            CrossStepParams(**{name: float("inf")})
    with pytest.raises(ValueError, match="controller.cross needs"):
        ControllerParams(cross=CrossStepParams(enabled=True))


def test_robust_cross_sits_on_hold() -> None:
    s = with_overrides(scenario("forward-hold"), ROBUST_CROSS)
    assert s.controller.cross.enabled and not s.controller.cross.double  # (measured: it loses)
    assert not scenario("forward-hold").controller.cross.enabled  # HOLD as it was
    assert not any(k.startswith("controller.cross") for k in HOLD)


RESUME = CrossStepParams(
    enabled=True, uncross_x="beside", uncross_ahead=0.03, land_x_tolerance=0.05, uncross_lift=0.02
)


def test_uncrossing_x_behind_or_beside_the_crossed_foot() -> None:
    # Behind: gap_x on the side the foot is on; beside: at the crossed x plus the lead
    # along the walk (backward walking: behind it along x).
    assert uncrossed_x(0.30, -1.0, 1.0, PARAMS) == pytest.approx(0.30 - PARAMS.gap_x)
    assert uncrossed_x(0.30, -1.0, 1.0, RESUME) == pytest.approx(0.33)
    assert uncrossed_x(-0.30, 1.0, -1.0, RESUME) == pytest.approx(-0.33)


def test_beside_uncrossing_path_goes_behind_then_forward_and_lands_on_x() -> None:
    stance = np.array([0.30, 0.20])  # the crossed right foot
    start = np.array([0.08, 0.085])  # the left foot, 0.22 m behind it
    target = np.array([uncrossed_x(0.30, -1.0, 1.0, RESUME), 0.20 + 0.16])
    path = _follow(start, target, stance, -1.0, RESUME)
    assert not any(_box_violation(p, stance, RESUME) for p in path)
    assert np.linalg.norm(path[-1] - target) < 1e-3
    # It passes behind: while within pass_y of the stance centre sideways, x stays at
    # least pass_x behind it.
    inside = [p for p in path if abs(p[1] - stance[1]) < RESUME.pass_y - 1e-9]
    assert inside and max(p[0] for p in inside) <= stance[0] - RESUME.pass_x + 1e-9
    # The touchdown counts on the foothold's x only: across but still behind, it waits.
    across_behind = np.array([0.08, target[1]])
    assert landing_clear(across_behind, target, stance, RESUME)  # without the x test
    assert not landing_clear(across_behind, target, stance, RESUME, RESUME.land_x_tolerance)
    assert landing_clear(path[-1], target, stance, RESUME, RESUME.land_x_tolerance)


def test_lift_gate_and_roll_return_closed_forms() -> None:
    assert not lifted(0.019, 0.1, RESUME) and lifted(0.02, 0.0, RESUME)
    assert lifted(0.0, RESUME.lift_time, RESUME)  # the time bound, foot held down
    # The roll moves step by step toward 0 and stops there: n = ceil(|roll| / step).
    roll, step, n = -0.3, 0.005, 0
    while roll != 0.0:
        roll, n = unrolled(roll, step), n + 1
        assert roll <= 0.0
    assert n == math.ceil(0.3 / 0.005 - 1e-9)
    assert unrolled(0.002, 0.005) == 0.0 and unrolled(0.2, 0.05) == pytest.approx(0.15)


def test_catch_up_state_holds_the_trunk_until_the_step_after_the_uncrossing() -> None:
    cross = CrossStep(CrossStepParams(enabled=True, catch_up=True))
    cross.start(1.0, "r", 1.0, 1.0)
    assert cross.active and cross.held is None  # crossing: nothing held yet
    cross.touchdown("r")
    assert cross.held == "l" and cross.active  # the left uncrosses, the right holds
    cross.follow = "l"  # (set by the controller at the uncrossing's touchdown)
    cross.touchdown("l")
    assert cross.held == "l" and cross.active  # its catch-up step is pending
    cross.follow, cross.catching = None, "l"  # requested
    cross.touchdown("r")  # (a touchdown of the other foot does not end it)
    assert cross.held == "l"
    cross.touchdown("l")
    assert cross.held is None and not cross.active


def test_lift_height_puts_the_z_row_under_position_control() -> None:
    """SwingState.lift_height: S e's z equals gain (z_ref + lift - z_sole) until the descent."""
    model = RobotModel()
    q = stand_configuration(model)
    model.update(q, np.zeros(model.model.nv))
    law = HybridSwing()
    target = TrunkTarget(
        q[0:3].copy(), np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3)
    )
    base = dict(
        side="r", t=1.0, swing_start=0.5, first_step_done=True, target=target, direction=1.0
    )
    z_sole = float(model.sole_in_world[0, 2])
    gain, lift = 3.0, 0.04
    plain = law.foot_errors(model, SwingState(**base, xy_gain=gain))[0]
    assert plain[2] == 0.0  # (6.9)'s S: z force-free
    lifted_state = SwingState(**base, xy_gain=gain, lift_height=lift, descent_start=1.2)
    e = law.foot_errors(model, lifted_state)[0]
    assert e[2] == pytest.approx(gain * (0.0 + lift - z_sole), abs=1e-12)
    assert np.allclose(e[[0, 1, 3, 4, 5]], plain[[0, 1, 3, 4, 5]], atol=1e-12)
    after = SwingState(**base, xy_gain=gain, lift_height=lift, descent_start=0.9)
    assert law.foot_errors(model, after)[0][2] == 0.0  # descending: the landing law's


def test_new_parameters_are_checked() -> None:
    with pytest.raises(ValueError, match="uncross_x"):
        CrossStepParams(uncross_x="front")
    with pytest.raises(ValueError, match="land_x_tolerance"):
        CrossStepParams(land_x_tolerance=0.0)
    with pytest.raises(ValueError, match="leg_reach_from"):
        CrossStepParams(leg_reach_from="push")
    with pytest.raises(ValueError, match="uncross_ahead"):
        CrossStepParams(uncross_ahead=math.inf)
    with pytest.raises(ValueError, match="hip_rate"):
        CrossStepParams(hip_rate=0.0)
    with pytest.raises(ValueError, match="cross.max_drop"):
        CrossStepParams(max_drop=-0.01)


def test_robust_cross_resume_sits_on_robust_cross_and_defaults_stay_off() -> None:
    s = with_overrides(scenario("forward-hold"), ROBUST_CROSS_RESUME)
    c = s.controller.cross
    assert c.enabled and c.fresh_only and c.catch_up and c.leg_reach == pytest.approx(0.95)
    assert ROBUST_CROSS.keys() <= ROBUST_CROSS_RESUME.keys()
    assert c.uncross_gain == pytest.approx(6.0)  # (ROBUST_CROSS's 8: the crossed foot tipped)
    d = CrossStepParams()
    assert not (d.fresh_only or d.catch_up or d.uncross_freeze or d.descent_clear)
    assert d.uncross_x == "behind" and d.hip_rate is None and d.leg_reach is None
    assert d.resettle == 0.0 and d.uncross_lift == 0.0 and d.uncross_height is None
