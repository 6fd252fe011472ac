"""Capture-point step adjustment (issue 12, :mod:`hybrid_walk.capture`).

The DCM of a LIPM against its analytic solution and its capture property; the placement
law's output for a given state and its limits; the LIPM's acceleration bounds; the step
timing's phase logic; the controller bit-identical when the adjustment does nothing; and
one short walk that a push topples without the adjustment and not with it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from hybrid_walk.capture import (
    StepAdjuster,
    StepAdjustmentParams,
    beyond_support,
    catchable_error,
    dcm,
    dcm_error,
    dead_zone,
    foot_placement,
    lipm_acceleration_bounds,
    lipm_omega,
)
from hybrid_walk.controller import ControllerParams, WalkingController
from hybrid_walk.metrics import walk_figures
from hybrid_walk.model import RobotModel
from hybrid_walk.phase import Phase, PhaseLogic
from hybrid_walk.posture import stand_configuration
from hybrid_walk.references import WalkReference
from hybrid_walk.runner import run
from hybrid_walk.scenarios import (
    HOLD,
    ROBUST_PUSH,
    ROBUST_SLIP,
    ROBUST_SOFT4,
    SCENARIOS,
    hold_without,
    scenario,
    with_overrides,
)

G = 9.80621


def lipm(c0: np.ndarray, v0: np.ndarray, p: np.ndarray, w: float, t: float):
    """Closed form of c'' = w^2 (c - p): c = p + (c0 - p) cosh(w t) + v0 / w sinh(w t)."""
    c = p + (c0 - p) * math.cosh(w * t) + v0 / w * math.sinh(w * t)
    v = (c0 - p) * w * math.sinh(w * t) + v0 * math.cosh(w * t)
    return c, v


def test_omega_is_the_pendulum_frequency_and_refuses_bad_heights() -> None:
    assert lipm_omega(G, 0.6) == pytest.approx(math.sqrt(G / 0.6))
    with pytest.raises(ValueError, match="z_c > 0"):
        lipm_omega(G, 0.0)


def test_dcm_of_a_lipm_diverges_as_its_closed_form() -> None:
    """xi(t) = p + (xi0 - p) e^(w t) (Englsberger et al. 2011, (5)-(6)) along the LIPM."""
    w = lipm_omega(G, 0.62)
    c0, v0, p = np.array([0.02, -0.01]), np.array([0.3, 0.1]), np.array([0.05, 0.0])
    xi0 = dcm(c0, v0, w)
    for t in (0.0, 0.1, 0.35, 0.8):
        c, v = lipm(c0, v0, p, w, t)
        np.testing.assert_allclose(dcm(c, v, w), p + (xi0 - p) * math.exp(w * t), atol=1e-12)


def test_a_cop_on_the_capture_point_brings_the_pendulum_to_rest() -> None:
    """Pratt et al. 2006: with p = xi0 the LIPM converges to p, c -> p, c_dot -> 0."""
    w = lipm_omega(G, 0.62)
    c0, v0 = np.array([0.0, 0.0]), np.array([0.46, -0.2])  # 40 N s on 86 kg, and some y
    p = dcm(c0, v0, w)
    c, v = lipm(c0, v0, p, w, 3.0)
    np.testing.assert_allclose(c, p, atol=1e-5)
    np.testing.assert_allclose(v, 0.0, atol=1e-4)
    # And the error of :func:`dcm_error` is xi - xi_ref for the same CoM offset from the trunk.
    offset = np.array([-0.03, 0.01, 0.1])
    trunk, ref = np.array([0.1, 0.02, 0.5]), np.array([0.08, 0.0, 0.5])
    c_dot, v_ref = np.array([0.2, -0.1, 0.0]), np.array([0.06, 0.0, 0.0])
    xi = dcm((trunk + offset)[0:2], c_dot[0:2], w)
    xi_ref = dcm((ref + offset)[0:2], v_ref[0:2], w)
    np.testing.assert_allclose(dcm_error(trunk, ref, c_dot, v_ref, w), xi - xi_ref, atol=1e-15)


def test_placement_moves_the_target_by_the_gain_times_the_error_beyond_the_dead_band() -> None:
    params = StepAdjustmentParams(enabled=True, gain=1.5, dead_band=0.01)
    nominal, stance = np.array([0.20, -0.085]), np.array([0.10, 0.085])
    error = np.array([0.05, -0.03])  # pushed forward and to the right (the swing side)
    target = foot_placement(nominal, error, stance, -1.0, params)
    np.testing.assert_allclose(target, nominal + 1.5 * np.array([0.04, -0.02]), atol=1e-15)
    # Within the dead band: the nominal target, exactly.
    quiet = foot_placement(nominal, np.array([0.009, -0.01]), stance, -1.0, params)
    np.testing.assert_array_equal(quiet, nominal)
    np.testing.assert_array_equal(dead_zone(np.array([-0.02, 0.005]), 0.01), [-0.01, 0.0])


def test_placement_honours_its_limits() -> None:
    params = StepAdjustmentParams(
        enabled=True, max_shift_x=0.1, max_shift_y=0.08, max_step_x=0.25, min_width=0.12
    )
    stance = np.array([0.0, 0.085])
    nominal = np.array([0.05, -0.085])  # the right foot swings (side -1)
    # A huge forward, inward error: x shift clipped at 0.1; y clipped to min_width, no crossing.
    target = foot_placement(nominal, np.array([1.0, 0.5]), stance, -1.0, params)
    assert target[0] == pytest.approx(0.15)
    assert stance[1] - target[1] == pytest.approx(0.12)
    # Reach: a stance foot far behind limits x to max_step_x ahead of it.
    target = foot_placement(np.array([0.3, -0.085]), np.array([1.0, 0.0]), stance, -1.0, params)
    assert target[0] == pytest.approx(0.25)
    # Outward: the shift clipped at max_shift_y, within max_width.
    target = foot_placement(nominal, np.array([0.0, -1.0]), stance, -1.0, params)
    assert target[1] == pytest.approx(-0.085 - 0.08)
    wide = dataclasses.replace(params, max_width=0.2)
    target = foot_placement(nominal, np.array([0.0, -1.0]), stance, -1.0, wide)
    assert stance[1] - target[1] == pytest.approx(0.2)


def test_bad_parameters_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match="gain"):
        StepAdjustmentParams(gain=-1.0)
    with pytest.raises(ValueError, match="min_width"):
        StepAdjustmentParams(min_width=0.5, max_width=0.3)


def test_acceleration_bounds_keep_the_lipm_cop_in_the_support() -> None:
    """a in omega^2 (c - [p_max, p_min]): the CoP c - a / omega^2 of any clipped a is inside."""
    w = lipm_omega(G, 0.6)
    corners = np.array([[-0.05, 0.047, 0], [0.15, 0.047, 0], [-0.05, 0.123, 0], [0.15, 0.123, 0]])
    com = np.array([0.03, 0.09, 0.6])
    lo, hi = lipm_acceleration_bounds(com, w, corners, margin=0.01)
    np.testing.assert_allclose(lo, w * w * (com[0:2] - [0.14, 0.113]))
    np.testing.assert_allclose(hi, w * w * (com[0:2] - [-0.04, 0.057]))
    rng = np.random.default_rng(1)
    for a in rng.normal(0.0, 5.0, (50, 2)):
        p = com[0:2] - np.clip(a, lo, hi) / w**2
        assert np.all(p >= [-0.04 - 1e-12, 0.057 - 1e-12]) and np.all(p <= [0.14, 0.113])
    assert beyond_support(np.array([0.03, 0.1]), corners) == 0.0
    assert beyond_support(np.array([0.18, 0.02]), corners) == pytest.approx(math.hypot(0.03, 0.027))


def test_adjuster_reference_takes_its_shares_of_the_shift_at_touchdown() -> None:
    adjuster = StepAdjuster(StepAdjustmentParams(enabled=True, dead_band=0.0), G)
    adjuster.error = np.array([0.04, -0.02])
    shift = adjuster.swing_shift(np.array([0.2, -0.085]), np.array([0.1, 0.085]), -1.0, 0.5)
    np.testing.assert_allclose(shift, [0.04, -0.02])
    adjuster.touchdown(1.0, "r")
    np.testing.assert_allclose(adjuster.offset, [0.04, -0.01])  # x whole, y half
    np.testing.assert_array_equal(adjuster.shift, 0.0)


def test_early_touchdown_ends_single_support_and_waits_for_the_trunk() -> None:
    """Step timing: the touchdown accepted with the trunk outside; no re-entry until back."""
    logic = PhaseLogic()
    corner_y = np.array([-0.123, -0.123, -0.047, -0.047, 0.047, 0.047, 0.123, 0.123])
    down, up = np.full(8, 100.0), np.concatenate((np.full(4, 100.0), np.zeros(4)))
    assert logic.update(0.0, -0.07, corner_y, up) == Phase.RIGHT
    assert logic.update(0.1, -0.07, corner_y, down) == Phase.RIGHT  # trunk still outside
    assert logic.update(0.2, -0.07, corner_y, down, accept_touchdown=True) == Phase.DOUBLE
    assert logic.touchdowns == [(0.2, "l")]
    assert logic.update(0.3, -0.07, corner_y, down) == Phase.DOUBLE  # not re-entered
    assert logic.update(0.4, -0.03, corner_y, down) == Phase.DOUBLE  # back inside
    assert logic.update(0.5, -0.07, corner_y, up) == Phase.RIGHT  # a new right support


def test_predicted_error_is_the_lipm_error_at_the_capture_steps_touchdown() -> None:
    """Along an axis the capture point has left the foot: the LIPMs' error at touchdown.

    A pushed LIPM and its reference share the nominal CoP p, so their DCM difference
    diverges as e_dot = omega e (closed form): along x, where the pushed capture point is
    beyond the toe, the prediction made at any t <= t_e + T is the error at t_e + T; along
    y, within the foot's extent, the error is kept (the foot's CoP holds it).
    """
    w = lipm_omega(G, 0.585)
    params = StepAdjustmentParams(
        enabled=True, early_error=0.04, capture_duration=0.3, capture_axes="outside"
    )
    adjuster = StepAdjuster(params, G)
    adjuster.omega, adjuster.early, adjuster.early_since = w, True, 1.0  # latched at 1 s
    every_axis = StepAdjuster(dataclasses.replace(params, capture_axes="all"), G)
    every_axis.omega, every_axis.early, every_axis.early_since = w, True, 1.0
    corners = np.array([[-0.05, 0.047, 0], [0.15, 0.047, 0], [-0.05, 0.123, 0], [0.15, 0.123, 0]])
    p = np.array([0.05, 0.085])
    c0, v_ref0, v0 = np.array([0.1, 0.08]), np.array([0.06, 0.0]), np.array([0.25, 0.02])

    def state(t: float) -> tuple[np.ndarray, np.ndarray]:  # xi, xi - xi_ref, t s after 1 s
        c, v = lipm(c0, v0, p, w, t - 1.0)
        c_ref, v_ref = lipm(c0, v_ref0, p, w, t - 1.0)
        return dcm(c, v, w), dcm(c, v, w) - dcm(c_ref, v_ref, w)

    for t in (1.0, 1.1, 1.25):
        xi, adjuster.error = state(t)
        assert xi[0] > 0.15 and 0.047 < xi[1] < 0.123  # beyond the toe, within the sides
        adjuster.wants_early_touchdown(t, 0.5, xi, corners)
        predicted = adjuster.predicted_error(t)
        assert predicted[0] == pytest.approx(state(1.3)[1][0], rel=1e-12)
        assert predicted[1] == adjuster.error[1]
        every_axis.error = adjuster.error  # "all": both axes, as the two LIPMs diverge
        np.testing.assert_allclose(every_axis.predicted_error(t), state(1.3)[1], rtol=1e-12)
    xi, adjuster.error = state(1.4)
    np.testing.assert_array_equal(adjuster.predicted_error(1.4), adjuster.error)  # time is up
    # The placement takes the prediction only while the swing ends early.
    nominal, stance = np.array([0.2, -0.085]), np.array([0.1, 0.085])
    xi, adjuster.error = state(1.1)
    adjuster.wants_early_touchdown(1.1, 0.5, xi, corners)
    shift = adjuster.swing_shift(nominal, stance, -1.0, 1.1)
    adjuster.early = False
    current = adjuster.swing_shift(nominal, stance, -1.0, 1.1)
    band = params.dead_band
    assert shift[0] == pytest.approx(state(1.3)[1][0] - band)
    assert current[0] == pytest.approx(adjuster.error[0] - band)


def test_catchable_error_drops_an_outward_error_the_stance_cop_carries_back_and_holds() -> None:
    """``early_outward_inside``: an outward e_y is left out where the sole's CoP captures it.

    The stance sole of ``ROBUST_DWELL``'s lost cell (sim, single 270 deg 45 N s: the left
    foot, y in [-7.07, 0.67] cm, the right foot swinging, outward +y). Reference, the
    LIPM's closed form over 10 ms: a CoP on the sole (its outer edge) moves xi inward, and
    one at xi_ref = xi - e holds xi_ref at rest, exactly where the outward e_y is dropped
    (xi and xi_ref both within the sole); an inward error, the x error, xi beyond the outer
    edge and xi_ref beyond the inner edge keep the whole error. The cell's call (xi 5 mm
    inside, e = (-0.55, 3.97) cm) is refused; its earlier one (the right stance, xi 8 mm
    inside, e_y -16.7 cm: xi_ref 11 cm beyond the inner edge) is not.
    """
    w = lipm_omega(G, 0.6)
    corners = np.array(
        [[0.2091, -0.0707, 0], [0.4103, -0.0707, 0], [0.2091, 0.0067, 0], [0.4103, 0.0067, 0]]
    )
    lo, hi = -0.0707, 0.0067

    def moved(point: float, cop: float) -> float:  # xi_y after 10 ms over a CoP at rest
        c, v = lipm(np.array([0.3, point]), np.zeros(2), np.array([0.3, cop]), w, 0.01)
        return float(dcm(c, v, w)[1]) - point

    for xi_y in np.linspace(-0.09, 0.02, 56):  # across both edges, at 2 mm steps
        for ey in (0.005, 0.0397, 0.06, 0.1):
            xi, e = np.array([0.3677, xi_y]), np.array([-0.0055, ey])
            ref = xi_y - ey
            back = moved(xi_y, hi) < 0.0 or xi_y == hi  # the outer edge's CoP turns xi in
            holds = moved(ref, min(max(ref, lo), hi)) == 0.0  # a CoP on the sole at xi_ref
            dropped = catchable_error(e, xi, corners, "r", 0.0)
            assert dropped[0] == e[0]
            assert dropped[1] == (0.0 if back and holds else ey), (xi_y, ey)
            inward = catchable_error(-e, xi, corners, "r", 0.0)  # toward the swing foot
            np.testing.assert_array_equal(inward, -e)
    e = np.array([-0.0055, 0.0397])
    xi = np.array([0.3677, 0.0013])  # the cell's call: 5.4 mm inside the outer edge
    np.testing.assert_array_equal(catchable_error(e, xi, corners, "r", 0.0), [e[0], 0.0])
    np.testing.assert_array_equal(catchable_error(e, xi, corners, "r", 0.006), e)  # margin
    right = np.array(
        [[0.1308, -0.1726, 0], [0.3328, -0.1726, 0], [0.1308, -0.1072, 0], [0.3328, -0.1072, 0]]
    )
    earlier = np.array([-0.0036, -0.1672])
    np.testing.assert_array_equal(
        catchable_error(earlier, np.array([0.2059, -0.1646]), right, "l", 0.0), earlier
    )
    mirrored = corners * np.array([1.0, -1.0, 1.0])  # a right stance, the left foot swinging
    flip = np.array([1.0, -1.0])
    np.testing.assert_array_equal(
        catchable_error(e * flip, xi * flip, mirrored, "l", 0.0), [e[0], 0.0]
    )
    with pytest.raises(ValueError, match="swing"):
        catchable_error(e, xi, corners, "x", 0.0)
    # In the step timing: the call refused there, made with the rule off, or xi beyond.
    params = StepAdjustmentParams(enabled=True, early_error=0.04, early_outward_inside=0.0)
    ruled, whole = (
        StepAdjuster(params, G),
        StepAdjuster(StepAdjustmentParams(enabled=True, early_error=0.04), G),
    )
    ruled.error = whole.error = e
    assert not ruled.wants_early_touchdown(7.42, 6.1, xi, corners, "r")
    assert whole.wants_early_touchdown(7.42, 6.1, xi, corners, "r")
    assert ruled.wants_early_touchdown(7.43, 6.1, np.array([0.3677, 0.0077]), corners, "r")
    forward = StepAdjuster(params, G)  # a push along x with an outward part: x alone > 4 cm
    forward.error = np.array([0.045, 0.02])
    assert forward.wants_early_touchdown(7.42, 6.1, xi, corners, "r")
    with pytest.raises(ValueError, match="swing side"):
        StepAdjuster(params, G).wants_early_touchdown(7.42, 6.1, xi, corners)
    with pytest.raises(ValueError, match="early_outward_inside"):
        StepAdjustmentParams(early_outward_inside=-0.01)


def test_step_timing_on_the_dcm_error_latches_past_its_threshold() -> None:
    """``early_error``: early once |e| > threshold and the swing is ``early_min_swing`` old."""
    params = StepAdjustmentParams(enabled=True, early_error=0.04, early_min_swing=0.2)
    adjuster = StepAdjuster(params, G)
    inside = np.zeros(2)  # the capture point inside the stance foot: the box test is off
    corners = np.array([[-0.05, 0.047, 0], [0.15, 0.047, 0], [-0.05, 0.123, 0], [0.15, 0.123, 0]])
    adjuster.error = np.array([0.03, 0.03])  # |e| = 4.2 cm
    assert not adjuster.wants_early_touchdown(1.1, 1.0, inside, corners)  # too early a swing
    adjuster.error = np.array([0.03, 0.02])  # 3.6 cm
    assert not adjuster.wants_early_touchdown(1.3, 1.0, inside, corners)
    adjuster.error = np.array([0.03, 0.03])
    assert adjuster.wants_early_touchdown(1.3, 1.0, inside, corners)
    assert adjuster.early_since == 1.3
    adjuster.error = np.zeros(2)
    assert adjuster.wants_early_touchdown(1.4, 1.0, inside, corners)  # latched for the swing
    adjuster.touchdown(1.5, "r")
    assert not adjuster.early
    assert not StepAdjuster(StepAdjustmentParams(), G).wants_early_touchdown(
        1.3, 1.0, inside, corners
    )
    # With early_margin too, both: a push the stance foot still holds keeps the timing.
    both = StepAdjuster(dataclasses.replace(params, early_margin=0.02), G)
    both.error = np.array([0.05, 0.0])
    assert not both.wants_early_touchdown(1.3, 1.0, np.array([0.165, 0.08]), corners)  # 1.5 cm out
    assert both.wants_early_touchdown(1.31, 1.0, np.array([0.18, 0.08]), corners)  # 3 cm out
    both = StepAdjuster(dataclasses.replace(params, early_margin=0.02), G)
    both.error = np.array([0.03, 0.0])
    assert not both.wants_early_touchdown(1.3, 1.0, np.array([0.2, 0.08]), corners)  # no push
    with pytest.raises(ValueError, match="early_error"):
        StepAdjustmentParams(early_error=math.nan)
    with pytest.raises(ValueError, match="capture_duration"):
        StepAdjustmentParams(capture_duration=-0.1)
    with pytest.raises(ValueError, match="capture_axes"):
        StepAdjustmentParams(capture_axes="some")
    with pytest.raises(ValueError, match="capture_duration"):
        StepAdjustmentParams(capture_duration=1000.0)
    with pytest.raises(ValueError, match="early_error"):
        StepAdjustmentParams(early_error=-0.01)
    with pytest.raises(ValueError, match="slip_corners"):
        StepAdjustmentParams(slip_corners=True)
    with pytest.raises(ValueError, match="slip_x"):
        StepAdjustmentParams(slip_x=1.5)


def test_controller_is_bit_identical_when_the_adjustment_does_nothing() -> None:
    """Enabled with a dead band no error reaches and no bound: the same torques as off."""
    model = RobotModel()
    q = stand_configuration(model, foot_y=(-0.085 + 0.07, 0.085 + 0.07))  # trunk over right
    v = np.zeros(model.model.nv)
    v[0:2] = (0.05, -0.03)
    forces = np.concatenate((np.full(4, 100.0), np.zeros(4)))  # right support
    inert = ControllerParams(step_adjustment=StepAdjustmentParams(enabled=True, dead_band=1e3))
    outputs = []
    for params in (ControllerParams(), inert):
        controller = WalkingController(WalkReference(sway=0.095), params=params)
        for k in range(3):
            out = controller.compute(0.5 + 0.001 * k, q, v, forces)
        outputs.append(out)
    assert outputs[0].phase == outputs[1].phase == Phase.RIGHT
    np.testing.assert_array_equal(outputs[0].tau, outputs[1].tau)


def test_a_push_the_robust_walk_falls_under_is_survived_with_step_adjustment() -> None:
    """25 N s to the right (inward) in the first left support (baseline survives 17.5 N s).

    forward-robust falls before 5 s; with ``ROBUST_PUSH`` the right foot steps wider (the
    adjuster's logged shift) and the walk stands at 5 s with the trunk tilt below 25 deg.
    """
    push = {"push.impulse": "25", "push.direction": "270", "push.time": "3.0225"}
    results = {}
    for name, extra in (("base", {}), ("push", ROBUST_PUSH)):
        s = with_overrides(scenario("forward-robust"), {**push, **extra, "run.duration": "5.0"})
        controller, plant = s.build()
        results[name] = (run(controller, plant, s.run, sensor=s.contact_sensor()), controller)
    base, (pushed, controller) = results["base"][0], results["push"]
    assert not base.ok and "fell" in base.message
    assert pushed.ok, pushed.message
    (_, side, dx, dy), *_ = controller.step_adjuster.steps
    assert side == "r" and dy < -0.03  # the right foot stepped at least 3 cm wider
    tilt = [math.degrees(math.acos(pin.Quaternion(q[3:7]).matrix()[2, 2])) for q in pushed.log["q"]]
    assert max(tilt) < 25.0


def test_reference_follows_the_planted_feet_slip_and_not_the_steps() -> None:
    """The offset takes the shares of the mean slip of the planted feet, nothing in flight.

    Double support: the right sole slides by d, the left stays: the support slips by d / 2.
    Single support: the stance sole's whole slide. A foot that lifts, moves 0.24 m and
    lands again has stepped: its first planted tick is a new anchor, not a slip.
    """
    params = StepAdjustmentParams(enabled=True, slip_x=1.0, slip_y=0.5)
    adjuster = StepAdjuster(params, G)
    assert adjuster.follows_slip and not StepAdjuster(StepAdjustmentParams(), G).follows_slip
    both, right = np.full(8, 100.0), np.concatenate((np.full(4, 100.0), np.zeros(4)))
    soles = np.array([[0.10, -0.09], [-0.02, 0.09]])
    adjuster.follow_slip(soles, both)  # first tick: anchors only
    np.testing.assert_array_equal(adjuster.offset, 0.0)
    soles[0] += (0.004, 0.002)  # the right sole slides, both planted
    adjuster.follow_slip(soles, both)
    np.testing.assert_allclose(adjuster.slip, [0.002, 0.001])
    np.testing.assert_allclose(adjuster.offset, [0.002, 0.0005])
    soles[0] += (0.006, -0.002)  # right support: the left lifts and swings 0.24 m back
    soles[1] += (-0.24, 0.0)
    adjuster.follow_slip(soles, right)
    np.testing.assert_allclose(adjuster.slip, [0.008, -0.001])
    soles[1] += (-0.001, 0.0)  # the left lands (anchor) and later slides 1 mm
    adjuster.follow_slip(soles, both)
    np.testing.assert_allclose(adjuster.slip, [0.008, -0.001])
    soles[1] += (0.001, 0.0)
    adjuster.follow_slip(soles, both)
    np.testing.assert_allclose(adjuster.slip, [0.0085, -0.001])
    np.testing.assert_allclose(adjuster.offset, [0.0085, -0.0005])
    light = both.copy()
    light[5] = 4.0  # a left corner below slip_min_force: that foot is not planted
    soles[1] += (0.05, 0.0)
    adjuster.follow_slip(soles, light)
    np.testing.assert_allclose(adjuster.slip, [0.0085, -0.001])
    with pytest.raises(ValueError, match="slip_x"):
        StepAdjustmentParams(slip_x=-1.0)
    with pytest.raises(ValueError, match="slip_corners"):
        StepAdjustmentParams(slip_corners=0)


def test_slip_following_is_in_the_hold_presets_only() -> None:
    """``ROBUST_SLIP`` is part of ``HOLD``; every other preset keeps the reference's clock."""
    for s in SCENARIOS.values():
        p = s.controller.step_adjustment
        if s.name.endswith("-hold"):
            assert p.slip_x == 1.0 and p.slip_y == 0.0 and p.slip_corners == 2, s.name
        else:
            assert p.slip_x == 0.0 and p.slip_y == 0.0, s.name
    assert ROBUST_SLIP.items() <= HOLD.items()


def test_slip_counts_stance_feet_only_and_edges_with_two_corners() -> None:
    """A swinging foot that scuffs is not standing; with slip_corners = 2 a heel edge is."""
    adjuster = StepAdjuster(StepAdjustmentParams(enabled=True, slip_x=1.0, slip_corners=2), G)
    heel_only = np.array([100.0, 0.0, 100.0, 0.0, 100.0, 100.0, 100.0, 100.0])
    soles = np.array([[0.10, -0.09], [-0.02, 0.09]])
    adjuster.follow_slip(soles, heel_only, (True, False))  # right stance (on its heel)
    soles += 0.003  # both move: the right slips on its heel, the left swings
    adjuster.follow_slip(soles, heel_only, (True, False))
    np.testing.assert_allclose(adjuster.slip, [0.003, 0.003])
    four = StepAdjuster(StepAdjustmentParams(enabled=True, slip_x=1.0), G)
    four.follow_slip(soles, heel_only, (True, True))
    soles[0] += 0.003
    four.follow_slip(soles, heel_only, (True, True))
    np.testing.assert_allclose(four.slip, [0.0, 0.0])  # the right is not flat: the left only


def _planted_slip(log, min_force: float = 5.0) -> float:
    """Sum over both feet of their soles' x motion while all four corners are loaded [m]."""
    total = 0.0
    for k in (0, 1):
        planted = np.all(log["corner_force"][:, 4 * k : 4 * k + 4, 2] > min_force, axis=1)
        both = planted[1:] & planted[:-1]
        total += float(np.diff(log["sole_pos"][:, k, 0])[both].sum())
    return total


@pytest.mark.slow
def test_backward_up_5_deg_on_mujoco_holds_when_the_reference_follows_the_feet_slip() -> None:
    """MuJoCo, 40 s backward up 5 deg: without ``ROBUST_SLIP`` ``backward-hold``'s planted
    feet creep downhill and the reference does not follow them: the walk now holds (the
    later ``HOLD`` dicts catch what fell at 30.4 s), but 10 of its 20 swings scuff the
    ground; with it none does. Measured on ``HOLD`` without ``ROBUST_SWAY`` (with it the
    walk without ``ROBUST_SLIP`` scuffs none either) and ``ROBUST_SOFT4`` (with it the
    preset scuffs one swing of 20)."""
    pytest.importorskip("mujoco", reason='MuJoCo is an optional extra: pip install -e ".[mujoco]"')
    s = with_overrides(
        scenario("backward"),
        {
            **hold_without(ROBUST_SOFT4),
            "plant": "mujoco",
            "terrain.kind": "slope",
            "terrain.angle": "-5",
        },
    )
    no_sway = {"controller.sway_width.gain": "0"}
    without = with_overrides(s, {"controller.step_adjustment.slip_x": "0", **no_sway}).execute()
    assert walk_figures(without.log, s.direction).scuffed_steps >= 5
    result = s.execute()
    assert result.ok
    f = walk_figures(result.log, s.direction)
    assert f.touchdowns == 20 and f.clean_steps == 20 and f.scuffed_steps == 0
    assert f.height_error_max < 0.005 and f.tilt_max < math.radians(1.0)
    # The cause, from the log alone: the planted soles slide downhill (+x), 10 cm in all
    # (about 5 mm a stance; sim's stick springs: 0.5 cm in all).
    assert _planted_slip(result.log) > 0.05
