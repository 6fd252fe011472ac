"""Issue 12's touch (``ROBUST_TOUCH``): the landing profile's ground where the foot touches.

The landing law against its closed form at a foot resting on the ground ~1 mm above the
ground estimate (the stance corners sunk into the contact): before the first contact the
profile asks for h / tau more descent; once a corner is loaded the reference is 0 and stays
0 (latched), the press grows from the last tick in the air, and the next landing aims at
the height this one met the ground. Then ``forward-hold``'s flat walk: its 30 ms impulse
above the stiff baseline's (0.157 N s, the README's converged figure) without, below with.
``ROBUST_SOFT2``'s timing: the press against its closed form p_max min(1, (t_g / T)^2), the
speed error's integral restarted at the sensed contact tick by tick, and the flat walk's
touchdowns (``ROBUST_SOFT``'s ~0.15 s after ``HOLD``'s, ``ROBUST_SOFT2``'s within 50 ms).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import touch_state

from hybrid_walk.ground import GroundEstimate, GroundParams
from hybrid_walk.mari2 import MARI2
from hybrid_walk.metrics import walk_figures
from hybrid_walk.model import RobotModel
from hybrid_walk.posture import stand_configuration
from hybrid_walk.scenarios import (
    HOLD,
    ROBUST_SOFT,
    ROBUST_SOFT2,
    ROBUST_SOFT3,
    ROBUST_SOFT4,
    ROBUST_TOUCH,
    hold_without,
    scenario,
    with_overrides,
)
from hybrid_walk.swing import HybridSwing, descent_speed, landing_gravity

SINK = 0.001  # the stance corners' depth below the surface [m]
DT = 1e-3  # the controller's period [s]
STIFF_IMPULSE = 0.157  # forward-stiff's 30 ms impulse, flat, sim (README) [N s]


def _law(touch: bool) -> HybridSwing:
    return HybridSwing(
        landing="profile",
        landing_sensed_ground=touch,
        landing_contact_offset=0.003 if touch else 0.0,
    )


def _state(robot, ground, memory, t, left_force):
    """The left foot on z = 0 (its heel at ``left_force``), the right's corners SINK below."""
    return touch_state(robot, ground, memory, t, left_force, SINK)


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    robot = RobotModel()
    robot.update(stand_configuration(robot), np.zeros(robot.model.nv))
    return robot


@pytest.mark.parametrize("touch", [False, True])
def test_the_landing_law_on_a_foot_touching_above_the_estimate(robot, touch) -> None:
    """g_z tick by tick against landing_gravity with the reference worked out by hand.

    The foot at rest (z' = 0) SINK above the estimate, 0.5 s into the descent (the
    profile's field v_td + h / tau is the smallest term), its heel corner unloaded, then
    loaded (20 N), then at 3 N twice (below the sensor's 5 N).
    """
    law = _law(touch)
    b, r, p = law.landing_damping, law.landing_settle_rate, law.landing_press
    k_i = law.landing_integral
    field = -(law.landing_speed + SINK / law.landing_time)  # the profile at h = SINK
    ground, memory = GroundEstimate(GroundParams(enabled=True)), {}
    start = 1.0  # the descent's start [s]
    times = [start + 0.5 + DT * k for k in range(4)]
    forces = (0.0, 20.0, 3.0, 3.0)
    if touch:  # in the air, then on the ground for good: reference 0, press from times[0]
        refs, last_air = (field, 0.0, 0.0, 0.0), (times[0],) * 4
    else:  # the estimate's height throughout, and the threshold's chatter resets the press
        refs, last_air = (field,) * 4, (times[0], times[0], times[2], times[3])
    integral = 0.0
    for t, force, ref, air in zip(times, forces, refs, last_air, strict=True):
        state = _state(robot, ground, memory, t, force)
        assert min(ground.heights_above(robot.corner_in_world[4:8])) == pytest.approx(
            SINK, abs=1e-6
        )
        integral += k_i * ref * DT  # the integral of k_i (ref - z'), z' = 0
        expected = landing_gravity(MARI2.gravity, 0.0, ref, integral, t - air, b, r, p)
        assert law.landing_gz(robot, state, start) == pytest.approx(expected, abs=1e-6)
    if touch:
        assert memory["landing_offset"] == pytest.approx(SINK, abs=1e-6)
    else:
        assert "landing_offset" not in memory


def test_the_next_landing_aims_at_the_height_the_last_one_touched(robot) -> None:
    """With the offset stored, a foot SINK above the estimate is at the profile's ground:
    the reference is -v_td (not -(v_td + SINK / tau)); the offset is clipped to its bound."""
    law = _law(True)
    ground, memory = GroundEstimate(GroundParams(enabled=True)), {"landing_offset": SINK}
    state = _state(robot, ground, memory, 3.0, 0.0)
    g = law.landing_gz(robot, state, 2.0)
    ref = descent_speed(0.0, 1.0, law.landing_speed, law.landing_time, 0.15, 1.0)
    assert ref == -law.landing_speed
    i = law.landing_integral * ref * DT
    assert g == pytest.approx(
        landing_gravity(MARI2.gravity, 0.0, ref, i, 0.0, law.landing_damping, 10.0, 2.0)
    )
    # A contact found 5 cm above the estimate (a step up) stores the bound, 3 mm.
    memory = {}
    high = dataclasses.replace(state, memory=memory, t=4.0)
    corners = robot.corner_in_world.copy()
    corners[0:4, 2] -= 0.05
    ground.update(4.0, ("r",), corners, np.r_[[50.0] * 4, [20.0, 0, 0, 0]], np.zeros(2))
    law.landing_gz(robot, high, 3.5)
    assert memory["landing_offset"] == law.landing_contact_offset


def test_touch_parameters_are_checked() -> None:
    with pytest.raises(ValueError, match="landing_contact_offset"):
        HybridSwing(landing_contact_offset=-0.001, landing_sensed_ground=True)
    with pytest.raises(ValueError, match="needs landing_sensed_ground"):
        HybridSwing(landing_contact_offset=0.003)
    with pytest.raises(ValueError, match="landing_sensed_ground needs landing 'profile'"):
        HybridSwing(landing_sensed_ground=True)  # (the default landing has no profile)


#: ``HOLD`` before ``ROBUST_SOFT4`` joined it: the base the touch and SOFT2 were measured on.
BEFORE_SOFT4 = hold_without(ROBUST_SOFT4)


def _flat_walk(changes: dict[str, str], base: dict[str, str] = BEFORE_SOFT4):
    """``forward`` with ``base`` (``HOLD`` without ``ROBUST_SOFT4``) and ``changes``, 6 s
    flat on sim, the log at 1 kHz (impulses): the three landed steps, all clean."""
    overrides = {**base, **changes, "run.duration": "6", "run.log_every": "2"}
    s = with_overrides(scenario("forward"), overrides)
    result = s.execute()
    assert result.ok
    f = walk_figures(result.log, s.direction)
    landed = [st for st in f.steps if st.contact is not None and st.touchdown is not None]
    assert len(landed) == 3 and f.clean_steps == 3
    return landed


def test_forward_hold_lands_with_less_impulse_than_the_stiff_baseline_with_touch() -> None:
    """Flat, sim: without, each landing's 30 ms impulse is ~0.3 N s (the foot pressed into
    the ground); with ``ROBUST_TOUCH`` the landings after the first (which has no stored
    contact height) take less than the stiff baseline's, and land slower."""
    assert not ROBUST_TOUCH.keys() & BEFORE_SOFT4.keys()
    before = _flat_walk({})
    assert all(st.impulse_30ms > 0.25 for st in before)
    after = _flat_walk(ROBUST_TOUCH)
    assert all(st.impulse_30ms < STIFF_IMPULSE for st in after[1:])
    assert all(st.landing_speed <= 0.01 for st in after[1:])
    assert all(st.landing_speed > 0.01 for st in before)


@pytest.mark.parametrize("reset", [False, True])
def test_the_integral_restarts_at_the_sensed_contact(robot, reset) -> None:
    """Three ticks in the air (the integral winds up at k_i v_ref, z' = 0), then loaded
    (20 N): with the reset the integral restarts from 0 there (reference 0, z' = 0: it
    stays 0), without it keeps what it wound; the press counts from the last tick in the
    air, quadratic at T = 0.08 s."""
    law = HybridSwing(
        landing="profile",
        landing_sensed_ground=True,
        landing_settle_time=0.08,
        landing_touch_reset_integral=reset,
    )
    b, r, p, k_i = law.landing_damping, law.landing_settle_rate, law.landing_press, 200.0
    field = -(law.landing_speed + SINK / law.landing_time)  # the profile at h = SINK
    ground, memory = GroundEstimate(GroundParams(enabled=True)), {}
    start = 1.0
    times = [start + 0.5 + DT * k for k in range(6)]
    forces = (0.0, 0.0, 0.0, 20.0, 20.0, 20.0)
    integral, air = 0.0, times[0]
    for t, force in zip(times, forces, strict=True):
        state = _state(robot, ground, memory, t, force)
        if force == 0.0:
            ref, air = field, t
            integral += k_i * ref * DT
        else:
            ref = 0.0
            if reset and t == times[3]:
                integral = 0.0
        expected = landing_gravity(MARI2.gravity, 0.0, ref, integral, t - air, b, r, p, 0.08)
        assert law.landing_gz(robot, state, start) == pytest.approx(expected, abs=1e-9)
    wound = 3 * k_i * field * DT
    assert memory["landing_l"][2] == pytest.approx(0.0 if reset else wound, abs=1e-12)


# ROBUST_SOFT2: the press's onset, the integral's restart (above), the touchdowns' timing.


def test_the_press_rises_quadratically_to_its_bound() -> None:
    """g + b (ref - z') + I - p_max min(1, (t / T)^2); its secant slope from the contact
    p_max dt / T^2 (zero rate at t = 0), where the linear press's is r."""
    g, rate, ref, integral, b, r, p_max, T = 9.81, -0.004, -0.002, -0.3, 160.0, 10.0, 2.0, 0.08
    base = g + b * (ref - rate) + integral
    for t in (0.0, 0.01, 0.03, 0.05, 0.08, 0.2):
        press = p_max * min(1.0, (t / T) ** 2)
        value = landing_gravity(g, rate, ref, integral, t, b, r, p_max, T)
        assert value == pytest.approx(base - press, abs=1e-12)
        linear = landing_gravity(g, rate, ref, integral, t, b, r, p_max)
        assert linear == pytest.approx(base - min(p_max, r * t), abs=1e-12)
    dt = 1e-3
    slope = (base - landing_gravity(g, rate, ref, integral, dt, b, r, p_max, T)) / dt
    assert slope == pytest.approx(p_max * dt / T**2, rel=1e-9)  # 0.3 m/s^3, the linear 10
    # At 30 ms (the impulse window) both presses are ~0.3 m/s^2; the quadratic one
    # reaches the linear one's 1.5 m/s^2 at T sqrt(0.75) = 69 ms instead of 150 ms.
    assert p_max * (0.03 / T) ** 2 == pytest.approx(r * 0.03, rel=0.1)


def test_soft2_parameters_are_checked() -> None:
    with pytest.raises(ValueError, match="landing_settle_time"):
        HybridSwing(landing_settle_time=0.0)
    with pytest.raises(ValueError, match="needs landing_sensed_ground"):
        HybridSwing(landing_touch_reset_integral=True)


def test_soft2_ends_the_single_supports_when_hold_does() -> None:
    """Flat, sim, 6 s: ``ROBUST_SOFT``'s second and third touchdowns come > 0.1 s after
    ``HOLD``'s (its foot rests under the slow press); ``ROBUST_SOFT2``'s within 50 ms, its
    impulse below the stiff baseline's."""
    soft2 = {"swing.landing_settle_time", "swing.landing_touch_reset_integral"}
    assert not soft2 & BEFORE_SOFT4.keys()
    hold = _flat_walk({})
    soft = _flat_walk(ROBUST_SOFT)
    soft2 = _flat_walk(ROBUST_SOFT2)
    for h, s, s2 in zip(hold[1:], soft[1:], soft2[1:], strict=True):
        assert s.touchdown - h.touchdown > 0.1
        assert abs(s2.touchdown - h.touchdown) < 0.05  # (29, 38 ms; SOFT 166, 150 ms)
        assert s2.impulse_30ms < STIFF_IMPULSE


# ROBUST_SOFT3: the soft parts for the nominal landings only.


@pytest.mark.parametrize("case", ["nominal", "pushed", "pushed, everywhere"])
def test_a_pushed_landing_lands_without_the_soft_parts(robot, case) -> None:
    """``ROBUST_SOFT2``'s law with ``landing_touch_nominal_only``, the foot at rest SINK
    above the estimate, unloaded, loaded (20 N), then at 3 N twice (below the sensor's
    5 N), as in the first test. A nominal swing (no ``descent_start``), or a pushed one
    without the rule, latches at the contact: reference 0, the integral restarted, the
    quadratic press from the first tick. A pushed swing (the step timing's
    ``descent_start``) lands as without the touch: the estimate's height throughout
    (the profile's field at h = SINK, no offset stored), the integral kept, the press
    linear and restarted by the threshold's chatter."""
    pushed = case != "nominal"
    law = HybridSwing(
        landing="profile",
        landing_sensed_ground=True,
        landing_contact_offset=0.0007,
        landing_settle_time=0.08,
        landing_touch_reset_integral=True,
        landing_touch_nominal_only=case != "pushed, everywhere",
    )
    b, r, p, k_i = law.landing_damping, law.landing_settle_rate, law.landing_press, 200.0
    field = -(law.landing_speed + SINK / law.landing_time)  # the profile at h = SINK
    ground, memory = GroundEstimate(GroundParams(enabled=True)), {}
    start = 1.0
    times = [start + 0.5 + DT * k for k in range(4)]
    forces = (0.0, 20.0, 3.0, 3.0)
    soft = case != "pushed"
    if soft:
        refs, last_air, settle = (field, 0.0, 0.0, 0.0), (times[0],) * 4, 0.08
    else:
        refs, last_air, settle = (field,) * 4, (times[0], times[0], times[2], times[3]), None
    integral = 0.0
    for k, (t, force, ref, air) in enumerate(zip(times, forces, refs, last_air, strict=True)):
        state = dataclasses.replace(
            _state(robot, ground, memory, t, force), descent_start=start if pushed else None
        )
        if soft and k == 1:
            integral = 0.0  # restarted at the contact
        integral += k_i * ref * DT
        expected = landing_gravity(MARI2.gravity, 0.0, ref, integral, t - air, b, r, p, settle)
        assert law.landing_gz(robot, state, start) == pytest.approx(expected, abs=1e-9)
    assert memory["landing_l"][3] == soft  # latched on the ground or not
    assert ("landing_offset" in memory) == soft


def test_nominal_only_is_checked_and_off_by_default() -> None:
    assert not HybridSwing().landing_touch_nominal_only
    assert "swing.landing_touch_nominal_only" not in BEFORE_SOFT4
    assert ROBUST_SOFT3 == {**ROBUST_SOFT2, "swing.landing_touch_nominal_only": "true"}
    assert {**ROBUST_SOFT4, "swing.landing_time": "0.12"} == ROBUST_SOFT3
    assert ROBUST_SOFT4.items() <= HOLD.items() and HOLD["swing.landing_time"] == "0.15"
    with pytest.raises(ValueError, match="landing_touch_nominal_only needs landing_sensed"):
        HybridSwing(landing="profile", landing_touch_nominal_only=True)


def test_forward_hold_lands_below_the_stiff_baseline() -> None:
    """With ``ROBUST_SOFT4`` in ``HOLD`` (flat, sim, 6 s): every landing after the first
    (which has no stored contact height) takes less than the stiff baseline's 30 ms impulse
    and lands at 2 cm/s or less; the same walk without it presses ~0.3 N s into the
    ground (the first test). Measured: 40 s, 0.072 / 0.138 N s mean / max (the README)."""
    landed = _flat_walk({}, base=HOLD)
    assert all(st.impulse_30ms < STIFF_IMPULSE for st in landed[1:])
    assert all(st.landing_speed <= 0.02 for st in landed)
