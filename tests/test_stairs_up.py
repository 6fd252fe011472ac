"""Stairs up (``STAIRS_UP``): the sway held over the upper foot for the capture point, the
trunk lowered to the legs' reach on their own treads."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_walk.gait_clock import GaitClock, GaitClockParams
from hybrid_walk.phase import Phase, PhaseLogic, PhaseParams
from hybrid_walk.recovery import RecoveryParams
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
