"""Hip strategy in roll (issue 12, :mod:`hybrid_walk.hip_strategy`).

The excess and the demand against their closed forms; the roll about the trunk's CoM
against the invariant it must keep (the CoM's world position); the latch and the
return rate; the sides it acts on; the parameters' checks; the controller bit-identical
in a pushed single support when it does not act; and the measured gain on the outward
push it is for.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from helpers import pushed_left_support

from hybrid_walk.capture import StepAdjustmentParams
from hybrid_walk.controller import ControllerParams
from hybrid_walk.hip_strategy import (
    HipStrategy,
    HipStrategyParams,
    roll_demand,
    rolled,
)
from hybrid_walk.mari2 import MARI2
from hybrid_walk.recovery import signed_excess
from hybrid_walk.runner import run
from hybrid_walk.scenarios import (
    HOLD,
    NO_LANDING,
    ROBUST_CENTRE,
    ROBUST_DWELL,
    ROBUST_LATERAL,
    ROBUST_SOFT4,
    hold_without,
    scenario,
    with_overrides,
)

#: A left stance foot's corners' y: 7.6 cm wide, centred at 0.082 [m].
LEFT_Y = np.array([0.044, 0.044, 0.120, 0.120])
PUSHED = np.array([0.0, 0.06])  # a DCM error beyond min_error [m]


def test_lateral_excess_is_the_signed_distance_beyond_the_box() -> None:
    assert signed_excess(0.08, LEFT_Y) == 0.0
    assert signed_excess(0.135, LEFT_Y) == pytest.approx(0.015)
    assert signed_excess(0.03, LEFT_Y) == pytest.approx(-0.014)
    # margin < 0: counted from 1 cm inside the edges
    assert signed_excess(0.115, LEFT_Y, -0.01) == pytest.approx(0.005)
    assert signed_excess(0.115, LEFT_Y, 0.01) == 0.0


def test_roll_demand_turns_the_top_toward_the_push_and_saturates() -> None:
    p = HipStrategyParams(enabled=True, gain=15.0, max_roll=0.3)
    assert roll_demand(0.01, p) == pytest.approx(-0.15)
    assert roll_demand(-0.01, p) == pytest.approx(0.15)
    assert roll_demand(0.05, p) == pytest.approx(-0.3)
    assert roll_demand(0.0, p) == 0.0
    # A push along +y: the rolled trunk's z axis leans toward +y (its top toward the push).
    _, R = rolled(np.zeros(3), np.eye(3), roll_demand(0.01, p))
    assert R[1, 2] == pytest.approx(math.sin(0.15))


def test_rolled_about_the_com_keeps_the_trunk_com_where_it_was() -> None:
    """The invariant of the roll about the CoM: p + R c = p' + R' c, and R' = R_x R."""
    rng = np.random.default_rng(12)
    R = pin.rpy.rpyToMatrix(*rng.uniform(-0.2, 0.2, 3))
    p = rng.uniform(-0.5, 0.5, 3)
    c = np.asarray(MARI2.trunk_com)
    p2, R2 = rolled(p, R, -0.25, c)
    np.testing.assert_allclose(p2 + R2 @ c, p + R @ c, atol=1e-14)
    np.testing.assert_allclose(R2, pin.rpy.rpyToMatrix(-0.25, 0.0, 0.0) @ R, atol=1e-14)
    np.testing.assert_allclose(R2.T @ R2, np.eye(3), atol=1e-14)
    # About the trunk frame: the origin stays, the CoM moves by (R_x - I) R c.
    p3, R3 = rolled(p, R, -0.25)
    np.testing.assert_array_equal(p3, p)
    Rx = pin.rpy.rpyToMatrix(-0.25, 0.0, 0.0)
    np.testing.assert_allclose(p3 + R3 @ c - (p + R @ c), (Rx - np.eye(3)) @ R @ c, atol=1e-14)


def test_the_roll_latches_at_its_largest_and_returns_at_its_rate() -> None:
    p = HipStrategyParams(enabled=True, gain=15.0, max_roll=0.3, margin=0.0, return_rate=0.5)
    hip = HipStrategy(p)
    dt = 0.001
    assert hip.update(0.13, LEFT_Y, 1.0, PUSHED, dt) == pytest.approx(-0.15)
    # a smaller excess keeps the largest
    assert hip.update(0.125, LEFT_Y, 1.0, PUSHED, dt) == pytest.approx(-0.15)
    # back inside: toward level by return_rate dt per tick, never past it
    for k in range(1, 11):
        assert hip.update(0.10, LEFT_Y, 1.0, PUSHED, dt) == pytest.approx(-0.15 + k * 0.0005)
    for _ in range(400):
        roll = hip.update(0.10, None, 1.0, PUSHED, dt)
    assert roll == 0.0


def test_it_acts_only_on_the_outer_side_of_a_pushed_single_support() -> None:
    p = HipStrategyParams(enabled=True, margin=0.0)
    # left stance (outer side +y): an excess toward the swing foot (-y) asks nothing
    assert HipStrategy(p).update(0.03, LEFT_Y, 1.0, PUSHED, 0.001) == 0.0
    # double support: nothing
    assert HipStrategy(p).update(0.13, None, 1.0, PUSHED, 0.001) == 0.0
    # no push (|e| below min_error): nothing
    assert HipStrategy(p).update(0.13, LEFT_Y, 1.0, np.array([0.0, 0.01]), 0.001) == 0.0
    # a right stance (outer side -y) beyond its outer edge: a positive roll
    right_y = -LEFT_Y
    assert HipStrategy(p).update(-0.13, right_y, -1.0, PUSHED, 0.001) > 0.0


def test_hip_parameters_are_checked_by_name() -> None:
    with pytest.raises(ValueError, match="hip.gain"):
        HipStrategyParams(gain=-1.0)
    with pytest.raises(ValueError, match="hip.margin"):
        HipStrategyParams(margin=math.nan)
    with pytest.raises(ValueError, match="hip.return_rate must be > 0"):
        HipStrategyParams(return_rate=0.0)  # a roll latched for ever
    with pytest.raises(ValueError, match="controller.hip needs"):
        ControllerParams(hip=HipStrategyParams(enabled=True))


def _pushed_left_support(hip: HipStrategyParams, ticks: int = 3) -> list:
    """Ticks of a left single support pushed outward (+y at 0.8 m/s: the capture point
    7 cm beyond the left foot's outer edge), the swing called early, from 1 s."""
    params = ControllerParams(step_adjustment=StepAdjustmentParams(enabled=True), hip=hip)
    return pushed_left_support(params, (0.05, 0.8), ticks)[3]


def test_controller_is_bit_identical_when_it_does_not_act() -> None:
    """In a pushed single support, the capture point beyond the stance foot's outer edge
    (where it acts): off against enabled with a DCM error threshold nothing reaches
    (min_error = 10 m): the same torques and reference. Enabled as the walks use it, the
    roll changes them, so the comparison can fail."""
    off = _pushed_left_support(HipStrategyParams())
    unreached = _pushed_left_support(HipStrategyParams(enabled=True, min_error=10.0))
    acting = _pushed_left_support(HipStrategyParams(enabled=True))
    for a, b in zip(off, unreached, strict=True):
        np.testing.assert_array_equal(a.tau, b.tau)
        np.testing.assert_array_equal(a.target.rotation, b.target.rotation)
        np.testing.assert_array_equal(a.target.position, b.target.position)
    assert not np.array_equal(off[-1].target.rotation, acting[-1].target.rotation)
    assert not np.array_equal(off[-1].tau, acting[-1].tau)


def test_an_outward_push_in_single_support_is_held_with_the_hip_strategy() -> None:
    """15 N s outward in the first left support, ``HOLD`` before the landing, the sway's
    centre, the dwell and the soft landing joined it (``NO_LANDING``; without
    ``ROBUST_CENTRE``, ``ROBUST_DWELL`` and ``ROBUST_SOFT4``: with the first two, or with
    the last, the walk without the hip strategy reaches 5.5 s too):
    without ROBUST_LATERAL (part of ``HOLD``) it falls, with it walks.

    Measured: the trunk's reference rolls by about 0.06 rad, the capture point comes back
    inside the stance foot and the walk goes on (17.5 N s still fells it).
    """
    push = {
        "push.impulse": "15",
        "push.direction": "90",
        "push.phase": "single",
        "push.stance": "left",
        "push.step": "1",
        "run.duration": "5.5",
    }
    outcomes = {}
    assert ROBUST_LATERAL.items() <= HOLD.items()
    for name, extra in (("hold", {"controller.hip.enabled": "false"}), ("lateral", {})):
        before = hold_without(ROBUST_CENTRE, ROBUST_DWELL, ROBUST_SOFT4)
        base = with_overrides(scenario("forward"), before)
        s = with_overrides(base, {**push, **NO_LANDING, **extra}).resolved()
        controller, plant = s.build()
        result = run(controller, plant, s.run, sensor=s.contact_sensor())
        outcomes[name] = (result, controller)
    hold, _ = outcomes["hold"]
    lateral, controller = outcomes["lateral"]
    assert not hold.ok and "fell" in hold.message
    assert lateral.ok, lateral.message
    assert controller.hip is not None and controller.hip.roll == 0.0  # back to level
