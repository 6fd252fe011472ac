"""Issue 12's held touch (``swing.landing_touch_hold``, ``ROBUST_SOFT5``).

The landing law against its closed form for a foot coming down at a known speed (the whole
robot moving vertically: every corner at the base's z'), unloaded, then loaded: with the
hold the integral is kept at its contact value and the damper on the ground only resists
a rise, so g_z does not step up at the contact (``ROBUST_SOFT4``'s restart and brake step it
up by b |z'| - I). Then the walk the hold was made for: ``backward-hold`` on MuJoCo with the
torques 20 ms late (``ROBUST_LATENCY``), where ``ROBUST_SOFT4``'s landing foot, lifted off
again at the contact, chatters on the ground for most of the time to the touchdown.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import touch_state

from hybrid_walk.ground import GroundEstimate, GroundParams
from hybrid_walk.log import SAMPLE_KEYS, RunLog
from hybrid_walk.mari2 import MARI2
from hybrid_walk.metrics import SCUFF_IMPULSE, foot_normal_force, walk_figures
from hybrid_walk.model import RobotModel
from hybrid_walk.posture import stand_configuration
from hybrid_walk.scenarios import (
    HOLD,
    ROBUST_LATENCY,
    ROBUST_SOFT4,
    ROBUST_SOFT5,
    scenario,
    with_overrides,
)
from hybrid_walk.swing import HybridSwing, landing_gravity

DT = 1e-3  # the controller's period [s]
SINK = 0.001  # the stance corners' depth below the surface [m]


def _robot(z_dot: float) -> RobotModel:
    """Mari-2 standing, the whole robot moving at z_dot [m/s] (the free flyer's linear z
    velocity, base level: every corner's vertical speed is z_dot)."""
    robot = RobotModel()
    q = stand_configuration(robot)
    v = np.zeros(robot.model.nv)
    v[2] = z_dot
    robot.update(q, v)
    return robot


def _state(robot, ground, memory, t, left_force):
    """The left foot on z = 0 (its heel at ``left_force``), the right's corners SINK below."""
    return touch_state(robot, ground, memory, t, left_force, SINK)


def _law(hold: bool) -> HybridSwing:
    """``ROBUST_SOFT4``'s touch (the integral restarted) or ``ROBUST_SOFT5``'s (held)."""
    return HybridSwing(
        landing="profile",
        landing_sensed_ground=True,
        landing_settle_time=0.08,
        landing_touch_reset_integral=not hold,
        landing_touch_hold=hold,
        landing_touch_one_sided=hold,
    )


@pytest.mark.parametrize("z_dot", [-0.015, 0.01])
@pytest.mark.parametrize("hold", [False, True])
def test_the_held_touch_against_its_closed_form(hold, z_dot) -> None:
    """Three ticks unloaded at z' (the integral winds k_i (ref - z') dt), three loaded
    (20 N, latched: reference 0). Held: I stays at its last value in the air and the damper
    is b (0 - max(z', 0)); restarted: I from 0, integrating k_i (0 - z') dt, the damper
    b (0 - z'). Descending at 1.2 cm/s, the restart's g_z steps up at the contact by
    b |z'| (1.2 m/s^2) less the air's damper term, the held one's does not rise; a rising
    foot (1 cm/s) is pushed down by both (b z' = 0.8 m/s^2)."""
    robot = _robot(z_dot)
    law = _law(hold)
    b, k_i, p = law.landing_damping, law.landing_integral, law.landing_press
    field = -(law.landing_speed + SINK / law.landing_time)  # the profile at h = SINK
    ground, memory = GroundEstimate(GroundParams(enabled=True)), {}
    start = 1.0
    times = [start + 0.5 + DT * k for k in range(6)]
    integral, air, values = 0.0, times[0], []
    for k, t in enumerate(times):
        loaded = k >= 3
        state = _state(robot, ground, memory, t, 20.0 if loaded else 0.0)
        if not loaded:
            ref, rate, air = field, z_dot, t
            integral = float(np.clip(integral + k_i * (ref - z_dot) * DT, -p, p))
        elif hold:
            ref, rate = 0.0, max(z_dot, 0.0)
        else:
            ref, rate = 0.0, z_dot
            integral = (0.0 if k == 3 else integral) + k_i * (0.0 - z_dot) * DT
        expected = landing_gravity(MARI2.gravity, rate, ref, integral, t - air, b, 10.0, p, 0.08)
        value = law.landing_gz(robot, state, start)
        assert value == pytest.approx(expected, abs=1e-9)
        values.append(value)
    step = values[3] - values[2]  # across the contact
    if z_dot < 0.0:
        if hold:  # the air's damper term b (ref - z') gone, the press from zero
            assert -0.3 < step < 0.0
        else:  # the brake b |z'| against the ground, less the air's damper term
            assert step > 0.9
    else:  # a rise pushed down by both
        assert all(v < MARI2.gravity + integral - 0.7 for v in values[3:])


def test_touch_hold_is_checked_and_off_by_default() -> None:
    assert not HybridSwing().landing_touch_hold
    assert "swing.landing_touch_hold" not in HOLD
    assert not HybridSwing().landing_touch_one_sided
    assert "swing.landing_touch_one_sided" not in HOLD
    assert ROBUST_SOFT5 == {
        **ROBUST_SOFT4,
        "swing.landing_touch_reset_integral": "false",
        "swing.landing_touch_hold": "true",
        "swing.landing_touch_one_sided": "true",
    }
    for name in ("landing_touch_hold", "landing_touch_one_sided"):
        with pytest.raises(ValueError, match=f"{name} needs landing_sensed_ground"):
            HybridSwing(landing="profile", **{name: True})
    with pytest.raises(ValueError, match="excludes landing_touch_reset_integral"):
        HybridSwing(
            landing="profile",
            landing_sensed_ground=True,
            landing_touch_reset_integral=True,
            landing_touch_hold=True,
        )


def _every_fifth(log: RunLog) -> RunLog:
    """The log at a fifth of its rate (1 kHz -> 200 Hz, the sweeps' default log)."""
    coarse = RunLog(log.joint_names, dict(log.meta))
    for k in range(0, len(log), 5):
        coarse.append(**{key: log[key][k] for key in SAMPLE_KEYS})
    return coarse


def _delayed_backward(soft: dict[str, str]):
    """``backward-hold`` + ``soft`` on MuJoCo, the torques 20 ms late (``ROBUST_LATENCY``),
    6 s, the log at 1 kHz: the second and third landings (those with a stored contact
    height), with the foot's unloaded time between contact and touchdown [s]."""
    overrides = {**soft, **ROBUST_LATENCY, "plant": "mujoco", "run.delay": "0.02"}
    overrides |= {"run.duration": "6", "run.log_every": "2"}
    s = with_overrides(scenario("backward-hold"), overrides)
    result = s.execute()
    assert result.ok, result.message
    log = result.log
    t, found = log["t"], walk_figures(log, s.direction).steps
    landed = [st for st in found if st.touchdown is not None and st.contact is not None]
    assert len(landed) == 3
    coarse = walk_figures(_every_fifth(log), s.direction).steps
    rows = []
    for st, st5 in zip(landed[1:], coarse[1:3], strict=True):
        a, b = np.searchsorted(t, [st.contact, st.touchdown])
        unloaded = float(np.sum(foot_normal_force(log, st.side)[a:b] <= 0.0) * (t[1] - t[0]))
        rows.append((st, unloaded, st5.scuff_impulse))
    return rows


def test_the_held_touch_keeps_the_delayed_backward_landing_on_the_ground() -> None:
    """MuJoCo, 20 ms late torques: with ``ROBUST_SOFT4`` the landing foot, pulled up at the
    contact, is unloaded 140 / 159 ms of the 170 / 192 ms to the touchdown, and the 200 Hz
    log (every fifth sample) splits the landing and counts its first touch a scuff (0.18 /
    0.15 N s); with ``ROBUST_SOFT5`` 42 / 52 of 60 / 73 ms, no scuff, the touchdown
    ~0.1 s sooner."""
    pytest.importorskip("mujoco", reason='MuJoCo is an optional extra: pip install -e ".[mujoco]"')
    soft4 = _delayed_backward(ROBUST_SOFT4)
    soft5 = _delayed_backward(ROBUST_SOFT5)
    for (st4, unloaded4, scuff4), (st5, unloaded5, scuff5) in zip(soft4, soft5, strict=True):
        assert unloaded4 > 0.12 and scuff4 > SCUFF_IMPULSE
        assert unloaded5 < 0.07 and scuff5 <= SCUFF_IMPULSE
        assert st4.touchdown - st5.touchdown > 0.08
