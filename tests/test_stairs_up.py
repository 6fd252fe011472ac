"""Stairs up (``STAIRS_UP``): the sway held over the upper foot for the capture point, the
trunk lowered to the legs' reach on their own treads."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hybrid_walk.capture import StepAdjustmentParams
from hybrid_walk.controller import ControllerParams, WalkingController
from hybrid_walk.gait_clock import GaitClock, GaitClockParams
from hybrid_walk.phase import Phase, PhaseLogic, PhaseParams
from hybrid_walk.posture import stand_configuration
from hybrid_walk.recovery import RecoveryParams
from hybrid_walk.references import TrunkTarget, WalkReference
from hybrid_walk.scenarios import (
    STAIRS_DROP,
    STAIRS_EDGES,
    STAIRS_RISER_WAIT,
    STAIRS_UP,
    scenario,
    stairs,
    with_overrides,
)

H = 0.0005  # tick [s]
#: The right foot behind (heel x = 0.52 m), the left foot ahead on the upper tread (heel
#: 0.83 m), as test_controller's x-condition cases.
CORNER_Y = np.array([-0.047, -0.047, -0.123, -0.123, 0.123, 0.123, 0.047, 0.047])
CORNER_X = np.array([0.52, 0.72, 0.52, 0.72, 0.83, 1.03, 0.83, 1.03])
LOADED = np.full(8, 100.0)


def test_phase_logic_names_the_single_support_the_capture_point_holds() -> None:
    """The trunk sways over the left foot (y past its inner edge, Appendix B's condition
    met): with the capture point behind its heel + ``support_x_margin`` the double support
    is kept and :attr:`x_held` is LEFT; past it left support starts and nothing is held;
    without the margin (Appendix B's) nothing is ever held."""
    margin = 0.03
    logic = PhaseLogic(PhaseParams(support_x_margin=margin))
    held = logic.update(0.5, 0.058, CORNER_Y, LOADED, along=(0.83 + margin - 1e-4, CORNER_X, 1))
    assert held == Phase.DOUBLE and logic.x_held == Phase.LEFT
    # The trunk back between the feet: no single support would start, so none is held.
    assert logic.update(0.6, 0.0, CORNER_Y, LOADED, along=(0.8, CORNER_X, 1.0)) == Phase.DOUBLE
    assert logic.x_held is None
    over = logic.update(0.7, 0.058, CORNER_Y, LOADED, along=(0.83 + margin + 1e-4, CORNER_X, 1))
    assert over == Phase.LEFT and logic.x_held is None
    thesis = PhaseLogic(PhaseParams())
    assert thesis.update(0.5, 0.058, CORNER_Y, LOADED, along=(0.8, CORNER_X, 1.0)) == Phase.LEFT
    assert thesis.x_held is None


def _drive(clock: GaitClock, times, single, load, held):
    """s_y per tick, with the phase, swing load and the held flag given per tick."""
    out = []
    for k, t in enumerate(times):
        out.append(clock.advance(float(t))[1])
        clock.decide(float(t), single[k], load[k], -1.0, None, held[k])
    return np.array(out)


@pytest.mark.parametrize("wait", [False, True])
def test_sway_waits_while_the_capture_point_holds_the_double_support(wait) -> None:
    """Single support (foot loaded) to 1 s, double support 1-3 s held for the capture
    point over 1.5-2.5 s, then single support with the swing foot up to 4 s.

    With ``double_wait_x`` s_y = t to 1.5 s, held to 2.5 s (1 s), t - 1 to 3 s, then held
    again from the single support's start to the touchdown at 4 s (its swing late at
    once), t - 2 after. Without it the flag is ignored: s_y = t until ``late_after``
    (0.55 s) into the single support, held to 4 s, t - 0.45 after."""
    p = GaitClockParams(enabled=True, double_wait_x=wait)
    times = np.arange(int(5.0 / H) + 1) * H
    single = [not (1.0 <= t < 3.0) for t in times]
    load = [0.0 if 3.0 <= t < 4.0 else 50.0 for t in times]
    held = [1.5 <= t < 2.5 for t in times]
    s_y = _drive(GaitClock(p), times, single, load, held)
    if wait:
        expected = np.where(times < 1.5, times, times - 1.0)
        expected[(times >= 1.5) & (times < 2.5)] = 1.5
        expected[(times >= 3.0) & (times < 4.0)] = 2.0
        expected[times >= 4.0] = times[times >= 4.0] - 2.0
    else:
        expected = np.minimum(times, 3.55)
        expected[times >= 4.0] = times[times >= 4.0] - 0.45
    np.testing.assert_allclose(s_y, expected, atol=2 * H)


def test_stairs_up_reaches_the_parameters_and_leaves_hold_alone() -> None:
    """``STAIRS_UP``'s keys reach the controller (no key misspelt); ``forward-hold`` keeps
    the defaults (the cap on the ground estimate, released at once, no x hold)."""
    c = with_overrides(scenario("forward-hold"), STAIRS_UP).controller
    assert c.gait_clock.double_wait_x
    assert c.phase.support_x_margin == pytest.approx(0.03)
    assert c.recovery.reach == pytest.approx(0.3)
    assert c.recovery.leg_reach == pytest.approx(0.97)
    assert c.recovery.leg_reach_ground == "corners"
    assert c.recovery.leg_reach_rate == pytest.approx(0.1)
    assert c.ground.step_clearance == pytest.approx(0.09)
    hold = scenario("forward-hold").controller
    assert not hold.gait_clock.double_wait_x
    assert hold.recovery.leg_reach_ground == "estimate" and hold.recovery.leg_reach_rate is None
    with pytest.raises(ValueError, match="leg_reach_ground"):
        RecoveryParams(leg_reach_ground="plane")
    with pytest.raises(ValueError, match="leg_reach_rate"):
        RecoveryParams(leg_reach_rate=-0.1)


@pytest.mark.parametrize(
    ("key", "value", "needs"),
    [
        ("controller.gait_clock.double_wait_x", "true", "phase.support_x_margin"),
        ("controller.recovery.leg_reach_ground", "corners", "recovery.leg_reach"),
        ("controller.recovery.leg_reach_rate", "0.1", "recovery.leg_reach"),
    ],
)
def test_stairs_up_parameters_without_what_they_act_on_are_refused(key, value, needs) -> None:
    """Each of ``STAIRS_UP``'s new keys alone would change nothing (no x hold for the sway
    to wait on, no leg-reach cap to take its ground or its rate): refused, naming both."""
    with pytest.raises(ValueError, match=f"{key.split('.', 1)[1]} needs controller.{needs}"):
        with_overrides(scenario("forward-hold"), {key: value})


@pytest.mark.slow
def test_forward_up_on_mujoco_stands_on_the_first_tread_with_stairs_up() -> None:
    """19 s of forward-hold up 5 x 5 cm stairs on MuJoCo with ``riser-drop``'s dicts and
    ``STAIRS_UP``: both feet stand on the first tread (5 cm up, past the edge at 0.5 m).
    Without ``STAIRS_UP`` the walk falls backward at 14.6 s (measured: a recovery step
    lifted the stretched trailing leg with the CoM 2.6 cm behind the upper heel)."""
    pytest.importorskip("mujoco", reason='MuJoCo is an optional extra: pip install -e ".[mujoco]"')
    overrides = {
        "plant": "mujoco",
        **stairs(0.05),
        "run.duration": "19",
        **STAIRS_EDGES,
        **STAIRS_RISER_WAIT,
        **STAIRS_DROP,
        **STAIRS_UP,
    }
    result = with_overrides(scenario("forward-hold"), overrides).execute()
    assert result.ok, result.message
    soles = result.log["sole_pos"][-1]
    heel = 0.0503
    assert (soles[:, 0] - heel > 0.5).all(), soles
    np.testing.assert_allclose(soles[:, 2], 0.05, atol=0.005)


def _capped_controller(**recovery) -> WalkingController:
    params = ControllerParams(
        step_adjustment=StepAdjustmentParams(enabled=True),
        recovery=RecoveryParams(enabled=True, leg_reach=0.97, **recovery),
    )
    return WalkingController(WalkReference(), params=params)


def _at_z(target: TrunkTarget, z: float) -> TrunkTarget:
    position = target.position.copy()
    position[2] = z
    return dataclasses.replace(target, position=position)


def test_a_released_leg_reach_cap_rises_at_most_at_its_rate() -> None:
    """``leg_reach_rate`` 0.1 m/s, ticks of 1 ms: a 4.5 cm cap released at once comes back
    as 4.5 cm - 0.1 m/s t (the rate-limited reference), a deeper cap acts at once, and
    without the rate the release is immediate."""
    dt, z = 0.001, 0.5
    target = _at_z(WalkReference()(0.0), z)
    limited = _capped_controller(leg_reach_rate=0.1)
    assert limited._reach_released(target, _at_z(target, z - 0.045), dt).position[2] == z - 0.045
    for k in range(1, 601):
        out = limited._reach_released(target, target, dt).position[2]
        assert out == pytest.approx(z - max(0.045 - 0.1 * k * dt, 0.0), abs=1e-12), k
    limited._reach_released(target, _at_z(target, z - 0.01), dt)  # a new cap: at once
    out = limited._reach_released(target, _at_z(target, z - 0.03), dt).position[2]
    assert out == pytest.approx(z - 0.03, abs=1e-15)
    plain = _capped_controller()
    plain._reach_released(target, _at_z(target, z - 0.045), dt)
    assert plain._reach_released(target, target, dt) is target


def test_the_leg_reach_cap_on_corners_stands_the_sole_on_its_tread() -> None:
    """The robot 5 cm above z = 0 (its left foot on a tread there), left support, no ground
    estimate: the cap from the sole's corners ("corners") is the cap from z = 0
    ("estimate") raised by the corners' lowest z (the hip's reach sphere moved up with the
    ankle, reach_height's z_sole term)."""
    tops = {}
    for ground in ("estimate", "corners"):
        c = _capped_controller(leg_reach_ground=ground)
        q = stand_configuration(c.model)
        q[2] += 0.05
        c.model.update(q, np.zeros(c.model.model.nv))
        target = _at_z(WalkReference()(0.0), 1.0)  # above both caps
        R = c.model.data.oMi[1].rotation
        tops[ground] = c._reach_target(target, Phase.LEFT, q, R, 0.97).position[2]
        tread = min(c.model.corner_in_world[4:8, 2].tolist())
    assert tread == pytest.approx(0.05, abs=2e-3)
    assert tops["estimate"] < 1.0
    assert tops["corners"] - tops["estimate"] == pytest.approx(tread, abs=1e-12)
