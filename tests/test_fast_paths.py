"""The controller tick's cheap paths equal the array forms they replace, bit for bit.

The tick's per-call bookkeeping on 2- and 3-vectors runs on Python floats, its clips as
np.minimum / np.maximum and its products as ndarray.dot (benchmarks/walk.py --scenarios
for the cost). Each is held here against the NumPy form it replaced (written out as the
reference) with exact equality, on seeded random inputs including the cases at the
limits, so that every preset's walk stays bit-identical (benchmarks/fingerprint.py
compares whole walks across branches).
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
    dcm_error,
    foot_placement,
    lipm_acceleration_bounds,
)
from hybrid_walk.force_distribution import (
    ForceDistributor,
    ForceQPParams,
    build_force_qp,
    check_solution,
    row_transform,
    weighted_rows,
)
from hybrid_walk.gait_clock import GaitClock, GaitClockParams
from hybrid_walk.ground import GroundEstimate, GroundParams
from hybrid_walk.phase import Phase
from hybrid_walk.recovery import along_stance, box_excess, feet_x, signed_excess
from hybrid_walk.references import TrunkTarget, WalkReference, scaled_lateral
from hybrid_walk.runner import RobotFell, RunParams, check_fall
from hybrid_walk.scenarios import scenario, with_overrides
from hybrid_walk.sway_width import SwayWidth, SwayWidthParams
from hybrid_walk.swing import HybridSwing, SwingState
from hybrid_walk.trunk_control import (
    TrunkGains,
    integrate_error,
    orientation_error,
    pose_error,
    reference_acceleration,
)
from sim.plant import PlantFailure

RNG_SEED = 12


def _foot_placement_arrays(nominal, error, stance, side, params):
    """The array form of foot_placement (before its float rewrite)."""
    e = np.asarray(error, dtype=float)
    shift = params.gain * (np.sign(e) * np.maximum(np.abs(e) - params.dead_band, 0.0))
    shift[0] = min(params.max_shift_x, max(-params.max_shift_x, shift[0]))
    shift[1] = min(params.max_shift_y, max(-params.max_shift_y, shift[1]))
    target = np.asarray(nominal, dtype=float)[0:2] + shift
    if shift[0] != 0.0:
        reach = params.max_step_x
        target[0] = min(stance[0] + reach, max(stance[0] - reach, target[0]))
    if shift[1] != 0.0:
        width = side * (target[1] - stance[1])
        width = min(params.max_width, max(params.min_width, width))
        target[1] = stance[1] + side * width
    return target


def _lipm_bounds_arrays(com, omega, corners, margin):
    """The array form of lipm_acceleration_bounds (before its float rewrite)."""
    lo_p = corners[:, 0:2].min(axis=0) + margin
    hi_p = corners[:, 0:2].max(axis=0) - margin
    middle = 0.5 * (corners[:, 0:2].min(axis=0) + corners[:, 0:2].max(axis=0))
    lo_p, hi_p = np.minimum(lo_p, middle), np.maximum(hi_p, middle)
    w2 = omega * omega
    return w2 * (com[0:2] - hi_p), w2 * (com[0:2] - lo_p)


def test_foot_placement_is_its_array_form() -> None:
    """Inside and beyond the dead band, at the shift, reach and width limits: equal bits."""
    rng = np.random.default_rng(RNG_SEED)
    params = StepAdjustmentParams(enabled=True, gain=1.3)
    limited = 0
    for _ in range(2000):
        nominal = rng.normal(scale=0.2, size=2)
        error = rng.normal(scale=0.1, size=2)
        stance = rng.normal(scale=0.2, size=2)
        side = float(rng.choice([-1.0, 1.0]))
        fast = foot_placement(nominal, error, stance, side, params)
        slow = _foot_placement_arrays(nominal, error, stance, side, params)
        np.testing.assert_array_equal(fast, slow)
        limited += bool(np.any(np.abs(error) < params.dead_band)) + bool(
            np.any(np.abs(error) > params.dead_band + params.max_shift_y)
        )
    assert limited > 500  # both the dead band and the clips were reached


def test_lipm_bounds_are_their_array_form() -> None:
    """Boxes wider and narrower than twice the margin (then shrunk to the middle)."""
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(2000):
        corners = rng.normal(scale=rng.choice([0.004, 0.1]), size=(int(rng.choice([4, 8])), 3))
        com = rng.normal(scale=0.1, size=3)
        omega, margin = rng.uniform(3.0, 6.0), rng.choice([0.0, 0.01])
        for fast, slow in zip(
            lipm_acceleration_bounds(com, omega, corners, margin),
            _lipm_bounds_arrays(com, omega, corners, margin),
            strict=True,
        ):
            np.testing.assert_array_equal(fast, slow)


def test_ground_planes_on_floats_are_the_array_planes() -> None:
    """The fit's centre is numpy's mean; heights are the planes' array arithmetic."""
    rng = np.random.default_rng(RNG_SEED)
    for slope in (True, False):
        ground = GroundEstimate(GroundParams(enabled=True, slope=slope))
        for _ in range(300):
            corners = rng.normal(scale=0.1, size=(8, 3))
            forces = np.where(rng.random(8) < 0.8, 50.0, 0.0)
            ground.update(0.0, ("r", "l"), corners, forces, np.zeros(3))
            for side, rows in (("r", slice(0, 4)), ("l", slice(4, 8))):
                plane = ground.planes[side]
                if plane is None:
                    continue
                centre, z, s = plane
                if forces[rows].min() > 0.0:  # refitted now: against the mean and lstsq
                    mean = corners[rows].mean(axis=0)
                    np.testing.assert_array_equal(np.r_[centre, z], mean)
                    if slope:
                        d = corners[rows] - mean
                        lstsq = np.linalg.lstsq(d[:, 0:2], d[:, 2], rcond=None)[0]
                        np.testing.assert_allclose(s, lstsq, rtol=1e-9, atol=1e-12)
                x, y = rng.normal(scale=0.3, size=2)
                expected = z + s[0] * (x - centre[0]) + s[1] * (y - centre[1])
                assert ground.foot_height(side, x, y) == expected


def test_trunk_law_products_are_the_matmul_forms() -> None:
    """Pose error passed in, clip as min / max, ndarray.dot for @: equal bits."""
    rng = np.random.default_rng(RNG_SEED)
    gains = TrunkGains(Ki=(10.0, 20.0, 1000.0, 2000.0, 2000.0, 0.0))
    K0, K1 = gains._K0, gains._K1
    for _ in range(500):
        R = np.asfortranarray(pin.exp3(rng.normal(size=3)))  # Eigen's layout, as oMi's
        target = TrunkTarget(
            position=rng.normal(size=3),
            velocity=rng.normal(size=3),
            acceleration=rng.normal(size=3),
            rotation=pin.exp3(rng.normal(scale=0.1, size=3)),
            angular_velocity=rng.normal(size=3),
            angular_acceleration=rng.normal(size=3),
        )
        p, v, w = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        error = pose_error(target, p, R)
        vee = (target.rotation @ R.T).ravel()
        expected = 0.5 * np.array([vee[7] - vee[5], vee[2] - vee[6], vee[3] - vee[1]])
        np.testing.assert_allclose(orientation_error(R, target.rotation), expected, atol=1e-15)
        rate = np.r_[target.velocity - v, target.angular_velocity - w]
        feedforward = np.r_[target.acceleration, target.angular_acceleration]
        nu = feedforward + K0 @ error + K1 @ rate
        np.testing.assert_array_equal(reference_acceleration(gains, target, p, R, v, w), nu)
        np.testing.assert_array_equal(
            reference_acceleration(gains, target, p, R, v, w, error=error), nu
        )
        integral = rng.normal(scale=2.0, size=6)
        np.testing.assert_array_equal(
            integrate_error(gains, integral, error, 0.01),
            np.clip(integral + gains._Ki * error * 0.01, -gains._limit, gains._limit),
        )


def _single_support_ticks(preset: str, duration: float):
    """(controller, plant, output) after each single-support tick of a closed-loop walk."""
    s = with_overrides(scenario(preset), {"run.duration": str(duration)})
    controller, plant = s.build()
    while plant.t < duration:
        out = controller.compute(plant.t, plant.q, plant.v, plant.corner_force[:, 2])
        plant.step(out.tau)
        if out.phase != Phase.DOUBLE:
            yield controller, plant, out


def test_adjusted_swing_state_is_the_replaced_state() -> None:
    """The swing state of the step adjustment, built twice, is the one of two replaces."""
    compared = 0
    for controller, plant, out in _single_support_ticks("forward-hold", 2.0):
        logic, adjuster = controller.phase_logic, controller.step_adjuster
        adjuster.early, adjuster.early_since = bool(compared % 2), plant.t  # both descents
        fields = dict(
            side="l" if out.phase == Phase.RIGHT else "r",
            t=plant.t,
            swing_start=logic.swing_start,
            first_step_done=logic.first_step_done,
            target=out.target,
            direction=controller.direction,
            last_touchdown=logic.last_touchdown,
            dt=plant.dt,
            memory=controller._swing_memory,
            ground=controller.ground,
        )
        fast = controller._adjusted_swing(dict(fields), out.phase)
        # The form it replaced: the state, then dataclasses.replace twice.
        state = SwingState(**fields)
        lateral = np.array([0.0, adjuster.offset[1]])
        nominal = controller.swing_law.foot_reference(
            controller.model, dataclasses.replace(state, foot_shift=lateral)
        )[0]
        k = 0 if out.phase == Phase.RIGHT else 1
        side = 1.0 if state.side == "l" else -1.0
        stance = controller.model.sole_in_world[k, 0:2]
        shift = adjuster.swing_shift(nominal[0:2], stance, side, plant.t)
        descent = adjuster.early_since if adjuster.early else None
        slow = dataclasses.replace(state, foot_shift=lateral + shift, descent_start=descent)
        np.testing.assert_array_equal(fast.foot_shift, slow.foot_shift)
        assert dataclasses.replace(fast, foot_shift=None) == dataclasses.replace(
            slow, foot_shift=None
        )
        adjuster.early = False
        compared += 1
    assert compared > 500


def _foot_reference_arrays(law, model, state):
    """The array form of HybridSwing's (6.1) reference (before its float rewrite), no clearance."""
    p = np.array(
        [
            state.target.position[0] + law.foot_x_offset + state.direction * law.lead,
            model.robot.hip_offset[state.side][1],
            0.0,
        ]
    )
    if state.foot_shift is not None:
        p[0:2] += state.foot_shift
    p_dot = np.array([state.target.velocity[0], 0.0, 0.0])
    if state.ground is not None:
        p[2] = state.ground.height(p[0], p[1])
    if law.height_profile > 0.0:
        s = (state.t - state.swing_start) / law.swing_duration
        if 0.0 <= s <= 1.0:
            p[2] = law.height_profile * np.sin(np.pi * s)
            p_dot[2] = law.height_profile * np.pi / law.swing_duration * np.cos(np.pi * s)
    return p, p_dot


def _support_height_form(ground, x, y):
    """The support's height as it was: the mean of foot_height over the support's feet."""
    heights = [h for side in ground._support if (h := ground.foot_height(side, x, y)) is not None]
    return sum(heights) / len(heights) if heights else None


def test_foot_reference_on_floats_is_the_array_form_and_computed_once() -> None:
    """(6.1)'s target on floats against the arrays' steps, on a forward-hold walk's states
    (ground, foot shift) and with a height profile; a second call on the same state gives
    the first's arrays, a new state is computed anew."""
    profile = HybridSwing(height_profile=0.04, swing_duration=0.9)
    rng = np.random.default_rng(RNG_SEED)
    compared = 0
    for controller, plant, out in _single_support_ticks("forward-hold", 2.0):
        law, model = controller.swing_law, controller.model
        logic = controller.phase_logic
        state = SwingState(
            "l" if out.phase == Phase.RIGHT else "r",
            plant.t,
            logic.swing_start,
            logic.first_step_done,
            out.target,
            controller.direction,
            memory={},
            ground=controller.ground,
            foot_shift=rng.normal(scale=0.05, size=2) if compared % 2 else None,
        )
        for swing in (law, profile):
            fast = swing.foot_reference(model, state)
            for a, b in zip(fast, _foot_reference_arrays(swing, model, state), strict=True):
                np.testing.assert_array_equal(a, b)
            # the step adjuster's nominal foothold: the same x, y without the ground's z
            fields = {f.name: getattr(state, f.name) for f in dataclasses.fields(state)}
            shift = fields.pop("foot_shift")
            for name in ("descent_start", "xy_gain", "gz_high", "lift_height", "xy_axes"):
                del fields[name]  # (the controller's fields: the adjusted swing's own aside)
            assert swing.foothold_xy(model, fields, shift) == tuple(fast[0][0:2].tolist())
            state = dataclasses.replace(state)  # a new state: profile's is computed anew
        again = profile.foot_reference(model, state)
        assert all(a is b for a, b in zip(again, profile.foot_reference(model, state), strict=True))
        compared += 1
    assert compared > 500


def test_ground_support_planes_are_the_feet_planes() -> None:
    """The support's height from the planes kept by update is the mean of the feet's;
    the cached sole attitude is the one computed from this update's planes."""
    rng = np.random.default_rng(RNG_SEED)
    for max_slope in (None, 10.0):
        ground = GroundEstimate(GroundParams(enabled=True, max_slope=max_slope))
        assert ground.support_height(0.1, 0.2) is None
        for _ in range(300):
            corners = rng.normal(scale=0.1, size=(8, 3))
            forces = np.where(rng.random(8) < 0.8, 50.0, 0.0)
            support = (("r", "l"), ("r",), ("l",))[int(rng.integers(3))]
            ground.update(0.0, support, corners, forces, np.zeros(3))
            for x, y in rng.normal(scale=0.3, size=(3, 2)).tolist():
                assert ground.support_height(x, y) == _support_height_form(ground, x, y)
            np.testing.assert_array_equal(ground.rotation(), ground._plane_rotation())
            np.testing.assert_array_equal(ground.gradient(), ground._support_gradient())
            assert ground.gradient() is ground.gradient()  # (kept until the next update)


def test_row_transform_is_the_dual_action_product() -> None:
    """T of the stance strategy's rows against W pin.SE3(I, r).inverse().toDualActionMatrix()."""
    rng = np.random.default_rng(RNG_SEED)
    for k in range(1000):
        lever = rng.normal(scale=0.1, size=3)
        lever[k % 4 : k % 4 + 1] = 0.0 if k % 5 == 0 else lever[k % 4 : k % 4 + 1]
        weights = rng.uniform(0.05, 2.0, size=6)
        X = pin.SE3(np.eye(3), lever).inverse().toDualActionMatrix()
        np.testing.assert_array_equal(row_transform(lever, weights), weights[:, None] * X)


def test_solution_check_on_floats_is_the_array_check() -> None:
    """check_solution's scale and violation as Python max: the arrays' max, so the same
    solutions pass and fail; the weighted QP's residual is the one in (4.11)'s rows."""
    rng = np.random.default_rng(RNG_SEED)
    K = rng.normal(size=(6, 12))
    problem = build_force_qp(K, rng.normal(size=6))
    for _ in range(500):
        x = rng.normal(scale=50.0, size=12)
        x[2::3] = np.abs(x[2::3]) * rng.uniform(1.0, 2.0)
        scale = max(1.0, float(np.abs(x).max()))
        violation = float((problem.G @ x - problem.h).max())
        tolerance = abs(violation) / scale * rng.uniform(0.5, 1.5)
        passes = violation <= tolerance * scale
        try:
            check_solution(problem, x, tolerance)
            assert passes
        except RuntimeError:
            assert not passes
    params = ForceQPParams(moment_point="com", wrench_weights=(0.1, 0.1, 1.0, 1.0, 1.0, 1.0))
    distributor = ForceDistributor(params)
    for _ in range(20):
        K_base, wrench = rng.normal(size=(6, 12)), np.r_[0.0, 0.0, 300.0, rng.normal(size=3)]
        solution = distributor.solve(K_base, wrench, rng.normal(scale=0.05, size=3))
        np.testing.assert_array_equal(solution.wrench_residual, K_base @ solution.forces - wrench)


def test_dcm_error_on_floats_is_its_array_form() -> None:
    """(p - p_ref) + (c_dot - v_ref) / omega on floats against the (2,) arrays' steps."""
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(2000):
        trunk, ref, c_dot, v_ref = rng.normal(scale=0.2, size=(4, 3))
        omega = float(rng.uniform(3.0, 6.0))
        slow = (trunk[0:2] - ref[0:2]) + (c_dot[0:2] - v_ref[0:2]) / omega
        np.testing.assert_array_equal(dcm_error(trunk, ref, c_dot, v_ref, omega), slow)
        # and the adjuster's capture point xi = c + c_dot / omega (c 1 m above the trunk)
        adjuster = StepAdjuster(StepAdjustmentParams(enabled=True), 9.81)
        com = trunk + np.array([0.0, 0.0, 1.0])
        adjuster.measure(trunk, ref, com, c_dot, v_ref)
        np.testing.assert_array_equal(adjuster.xi, com[0:2] + c_dot[0:2] / adjuster.omega)


def test_distributor_rows_with_its_kept_transform_are_weighted_rows() -> None:
    """The distributor's T, rewritten in place tick after tick, gives weighted_rows' rows."""
    rng = np.random.default_rng(RNG_SEED)
    weights = (0.1, 0.1, 1.0, 1.0, 1.0, 1.0)
    distributor = ForceDistributor(ForceQPParams(moment_point="com", wrench_weights=weights))
    for _ in range(200):
        K_base, wrench = rng.normal(size=(6, 12)), rng.normal(size=6)
        lever = rng.normal(scale=0.05, size=3)
        fast = distributor.rows(K_base, wrench, lever)
        slow = weighted_rows(K_base, wrench, lever, np.array(weights))
        for a, b in zip(fast, slow, strict=True):
            np.testing.assert_array_equal(a, b)


def _sway_apply_two_copies(sway, target, centre, offset_y):
    """SwayWidth.apply before its one-copy form: scaled_lateral's copy, then the centre's."""
    out = target if sway.scale == 1.0 else scaled_lateral(target, centre, sway.scale)
    if sway.centre is None:
        return out
    position = out.position.copy()
    position[1] += sway.centre - offset_y - centre
    return dataclasses.replace(out, position=position)


@pytest.mark.parametrize("centred", [True, False])
def test_sway_apply_with_one_copy_is_the_scaled_then_centred_target(centred) -> None:
    rng = np.random.default_rng(RNG_SEED)
    ref = WalkReference(y0=0.01)
    params = SwayWidthParams(gain=1.34, centre_rate=0.1 if centred else None)
    for k in range(300):
        sway = SwayWidth(params)
        sway.scale = 1.0 if k % 3 == 0 else float(rng.uniform(1.0, 2.0))
        sway.centre = float(rng.normal(0.0, 0.05)) if centred else None
        target = ref(float(rng.uniform(0.0, 40.0)))
        before = [a.copy() for a in (target.position, target.velocity, target.acceleration)]
        centre, offset_y = ref.y0, float(rng.normal(0.0, 0.03)) if k % 2 else 0.0
        got = sway.apply(target, centre, offset_y)
        want = _sway_apply_two_copies(sway, target, centre, offset_y)
        for field in dataclasses.fields(TrunkTarget):
            assert np.array_equal(getattr(got, field.name), getattr(want, field.name)), field
        for a, b in zip(
            before, (target.position, target.velocity, target.acceleration), strict=True
        ):
            assert np.array_equal(a, b)  # the input target is left as it was


@pytest.mark.parametrize(
    "rules",
    [
        dict(double_ramp_after=0.4),  # HOLD's dwell (ROBUST_DWELL): single_waits off
        dict(double_ramp_after=0.4, double_late_after=0.5),
        dict(double_ramp_after=0.4, double_max_lead=0.01),
        dict(single_waits=True),
        dict(double_wait_x=True),  # (STAIRS_UP's: while the phase logic holds for x)
        dict(),
    ],
)
def test_gait_clock_skipped_on_quiet_ticks_is_the_computed_clock(rules) -> None:
    """decide returns early on ticks where no rule can start a wait and none runs (and the
    controller then computes no load nor lead): held, state for state, against a clock that
    evaluates every rule each tick, over alternating supports of random lengths (the long
    double supports' waits running on into the single support after them)."""
    rng = np.random.default_rng(RNG_SEED)
    params = GaitClockParams(enabled=True, late_after=0.2, single_waits=False)
    params = dataclasses.replace(params, **rules)
    skipped, computed = GaitClock(params), GaitClock(params)
    computed.skip_quiet = False
    t, single, start, n_skipped = 0.0, False, 0.0, 0
    for _ in range(40):  # alternating supports of random lengths, 1 ms ticks
        hold_from = float(rng.uniform(0.0, 0.9)) if not single and rng.random() < 0.5 else None
        for _ in range(int(rng.integers(50, 900))):
            t += 0.001
            assert skipped.advance(t) == computed.advance(t)
            load, lead = float(rng.uniform(0.0, 5.0)), float(rng.normal(0.0, 0.05))
            x_held = hold_from is not None and t - start > hold_from  # held for x, from then
            n_skipped += skipped.rate_x == skipped.rate_y == 1.0 and skipped._quiet(
                t, single, x_held
            )
            # The controller computes the load and the lead only for the rules that read them.
            reads = params.single_waits if single else params.double_max_lead is not None
            swing = start if single else None
            skipped.decide(t, single, load if reads else 0.0, lead if reads else 0.0, swing, x_held)
            computed.decide(t, single, load, lead, swing, x_held)
            assert {k: v for k, v in vars(skipped).items() if k != "skip_quiet"} == {
                k: v for k, v in vars(computed).items() if k != "skip_quiet"
            }
        single, start = not single, t
    waits = len(skipped.waits["x"]) + len(skipped.waits["y"])
    assert n_skipped > 1000 and (waits > 3 or not rules)  # both paths taken


def test_slip_following_on_floats_is_its_array_form() -> None:
    """The offset and slip of follow_slip against the (2,) array steps they replaced."""
    rng = np.random.default_rng(RNG_SEED)
    adjuster = StepAdjuster(StepAdjustmentParams(enabled=True, slip_x=1.0, slip_y=0.37), 9.81)
    slip, offset, planted, moved = np.zeros(2), np.zeros(2), [None, None], 0
    share = np.array([1.0, 0.37])
    for _ in range(2000):
        soles = rng.normal(scale=0.1, size=(2, 3))
        forces = np.where(rng.random(8) < 0.85, 50.0, 0.0)
        stance = (bool(rng.random() < 0.8), bool(rng.random() < 0.8))
        adjuster.follow_slip(soles, forces, stance)
        loaded = forces > adjuster.params.slip_min_force
        d, count = np.zeros(2), 0
        for k in (0, 1):
            if stance[k] and loaded[4 * k : 4 * k + 4].sum() >= adjuster.params.slip_corners:
                if planted[k] is not None:
                    d, count = d + soles[k, 0:2] - planted[k], count + 1
                planted[k] = soles[k, 0:2].copy()
            else:
                planted[k] = None
        if count:
            slip = slip + d / count
            offset = offset + share * (d / count)
            moved += 1
        np.testing.assert_array_equal(adjuster.slip, slip)
        np.testing.assert_array_equal(adjuster.offset, offset)
    assert moved > 500


def _box_excess_arrays(xi, corners, inset):
    """box_excess before its float rewrite."""
    excess = []
    for axis in (0, 1):
        values = corners[:, axis]
        if inset[axis] > 0.0:
            lo, hi = float(values.min()), float(values.max())
            cut = min(inset[axis], 0.5 * (hi - lo))
            values = np.array([lo + cut, hi - cut])
        excess.append(signed_excess(float(xi[axis]), values))
    return excess[0], excess[1]


def _along_stance_arrays(xi_x, corners):
    """along_stance before its float rewrite."""
    right = float(corners[0:4, 0].min()) <= xi_x <= float(corners[0:4, 0].max())
    left = float(corners[4:8, 0].min()) <= xi_x <= float(corners[4:8, 0].max())
    return None if right == left else ("r" if right else "l")


def test_recovery_boxes_on_floats_are_their_array_forms() -> None:
    """The capture point's box excess, the foot whose x range holds it and the feet's mean x
    on floats against the array forms (numpy's min, max and mean of the corners)."""
    rng = np.random.default_rng(RNG_SEED)
    for k in range(20000):
        corners = rng.normal(scale=0.1, size=(8, 3)) + rng.normal(scale=1.0, size=3)
        if k % 7 == 0:
            corners[4:8] = corners[0:4]  # the same x ranges: neither foot alone
        xi = corners[int(rng.integers(8)), 0:2] + rng.normal(scale=0.05, size=2)
        inset = ((0.0, 0.0), (0.03, 0.0), (0.03, 0.02), (0.5, 0.5))[k % 4]
        assert box_excess(xi, corners, inset) == _box_excess_arrays(xi, corners, inset)
        assert along_stance(float(xi[0]), corners) == _along_stance_arrays(float(xi[0]), corners)
        right, left = feet_x(corners)
        assert right == float(corners[0:4, 0].mean()) and left == float(corners[4:8, 0].mean())


def _height_form(ground, x, y):
    """GroundEstimate.height before its inlined form: through support_height."""
    h = ground.support_height(x, y)
    h = 0.0 if h is None else h
    if ground.edges is not None and (floor := ground.edges.floor(x)) is not None:
        h = max(h, floor)
    if ground.edges is not None and (drop := ground.edges.drop_floor(x)) is not None:
        h = drop
    return h


def test_ground_heights_inlined_are_the_support_heights() -> None:
    """height and heights_above (inlined without edges) against support_height's path."""
    rng = np.random.default_rng(RNG_SEED)
    for edges in (False, True):
        params = GroundParams(enabled=True, max_slope=10.0 if edges else None)
        if edges:
            params = dataclasses.replace(
                params, edges=dataclasses.replace(params.edges, enabled=True)
            )
        ground = GroundEstimate(params)
        points = rng.normal(scale=0.2, size=(4, 3))
        assert ground.heights_above(points) == points[:, 2].tolist()  # no plane yet: z = 0
        for _ in range(500):
            corners = rng.normal(scale=0.1, size=(8, 3))
            forces = np.where(rng.random(8) < 0.8, 50.0, 0.0)
            support = (("r", "l"), ("r",), ("l",))[int(rng.integers(3))]
            ground.update(0.0, support, corners, forces, np.zeros(3))
            points = rng.normal(scale=0.2, size=(4, 3))
            assert ground.heights_above(points) == [
                z - _height_form(ground, x, y) for x, y, z in points.tolist()
            ]
            for x, y in points[:, 0:2].tolist():
                assert ground.height(x, y) == _height_form(ground, x, y)


def _check_fall_scalars(t, q, params):
    """check_fall before its float form: NumPy scalars' arithmetic."""
    if q[2] < params.min_trunk_height:
        raise RobotFell(t, f"trunk height {q[2]:.3f} m < {params.min_trunk_height} m")
    x, y, z, w = q[3:7]
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    if max(abs(roll), abs(pitch)) > params.max_tilt:
        raise RobotFell(t, f"trunk tilt roll {roll:.2f}, pitch {pitch:.2f} rad")


def _fall_message(check, q, params):
    try:
        check(1.0, q, params)
    except RobotFell as exc:
        return str(exc)
    return None


def test_fall_check_on_floats_is_its_scalar_form() -> None:
    """The same verdict and message, on trunks low, high and tilted near the bound."""
    rng = np.random.default_rng(RNG_SEED)
    params, fell = RunParams(), 0
    for k in range(5000):
        q = np.zeros(19)
        q[2] = rng.uniform(0.5 * params.min_trunk_height, 2.0 * params.min_trunk_height)
        axis = rng.normal(size=3)
        angle = rng.uniform(0.0, 2.0 * params.max_tilt) if k % 2 else rng.uniform(0.0, np.pi)
        q[3:6] = np.sin(angle / 2) * axis / np.linalg.norm(axis)
        q[6] = np.cos(angle / 2)
        message = _fall_message(check_fall, q, params)
        assert message == _fall_message(_check_fall_scalars, q, params)
        fell += message is not None
    assert 1000 < fell < 4000  # both verdicts reached


@pytest.mark.parametrize("index", [2, 3, 6])
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_fall_check_names_a_trunk_state_that_is_not_finite(index: int, bad: float) -> None:
    """A NaN passes every comparison: the check raises on it, naming the state."""
    q = np.zeros(19)
    q[2], q[6] = 0.5, 1.0
    check_fall(0.0, q, RunParams())  # upright: no fall
    q[index] = bad
    with pytest.raises(PlantFailure, match="trunk state not finite at t = 1.0000 s"):
        check_fall(1.0, q, RunParams())


if __name__ == "__main__":
    pytest.main([__file__])
