"""Issue 12's soft landing in time (``ROBUST_SOFT2``): the press's onset and the integral.

The press on the ground against its closed form p_max min(1, (t_g / T)^2) (and the linear
r t_g kept without T); the speed error's integral restarted at the sensed contact, tick by
tick against :func:`landing_gravity` on a foot resting 1 mm above the ground estimate; then
``forward-hold``'s flat walk on ``sim``: with ``ROBUST_SOFT`` its single supports end
~0.15 s after ``HOLD``'s, with ``ROBUST_SOFT2`` within 50 ms of them, each landing after the
first below the stiff baseline's 30 ms impulse.
"""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_walk.ground import GroundEstimate, GroundParams
from hybrid_walk.mari2 import MARI2
from hybrid_walk.metrics import walk_figures
from hybrid_walk.model import RobotModel
from hybrid_walk.posture import stand_configuration
from hybrid_walk.references import WalkReference
from hybrid_walk.scenarios import HOLD, ROBUST_SOFT, ROBUST_SOFT2, scenario, with_overrides
from hybrid_walk.swing import HybridSwing, SwingState, landing_gravity

SINK = 0.001  # the stance corners' depth below the surface [m]
DT = 1e-3  # the controller's period [s]
STIFF_IMPULSE = 0.157  # forward-stiff's 30 ms impulse, flat, sim (README) [N s]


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


def _state(robot, ground, memory, t, left_force):
    """The left foot at rest on z = 0, the right's corners (the estimate) SINK below it."""
    corners = robot.corner_in_world.copy()
    corners[0:4, 2] -= SINK
    forces = np.r_[[50.0] * 4, [left_force, 0.0, 0.0, 0.0]]
    ground.update(t, ("r",), corners, forces, np.zeros(2))
    return SwingState("l", t, 0.5, True, WalkReference()(t), 1.0, 0.5, DT, memory, ground=ground)


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    robot = RobotModel()
    robot.update(stand_configuration(robot), np.zeros(robot.model.nv))
    return robot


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


def test_soft2_parameters_are_checked() -> None:
    with pytest.raises(ValueError, match="landing_settle_time"):
        HybridSwing(landing_settle_time=0.0)
    with pytest.raises(ValueError, match="needs landing_sensed_ground"):
        HybridSwing(landing_touch_reset_integral=True)


def _flat_walk(overrides: dict[str, str]):
    overrides = {**overrides, "run.duration": "6", "run.log_every": "2"}  # 1 kHz log
    s = with_overrides(scenario("forward-hold"), overrides)
    result = s.execute()
    assert result.ok
    f = walk_figures(result.log, s.direction)
    landed = [st for st in f.steps if st.contact is not None and st.touchdown is not None]
    assert len(landed) == 3 and f.clean_steps == 3
    return landed


def test_soft2_ends_the_single_supports_when_hold_does() -> None:
    """Flat, sim, 6 s: ``ROBUST_SOFT``'s second and third touchdowns come > 0.1 s after
    ``HOLD``'s (its foot rests under the slow press); ``ROBUST_SOFT2``'s within 50 ms, its
    impulse below the stiff baseline's."""
    assert not {"swing.landing_settle_time", "swing.landing_touch_reset_integral"} & HOLD.keys()
    hold = _flat_walk({})
    soft = _flat_walk(ROBUST_SOFT)
    soft2 = _flat_walk(ROBUST_SOFT2)
    for h, s, s2 in zip(hold[1:], soft[1:], soft2[1:], strict=True):
        assert s.touchdown - h.touchdown > 0.1
        assert abs(s2.touchdown - h.touchdown) < 0.05  # (29, 38 ms; SOFT 166, 150 ms)
        assert s2.impulse_30ms < STIFF_IMPULSE
