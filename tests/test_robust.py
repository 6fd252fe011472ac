"""Issue 12's changes against closed forms and invariants, and the robust walks.

The soft landing (``swing.landing``): its speed profile, its g_z, its integral's clamp, and
the law at a robot state against Pinocchio's corner velocity. The trunk's integral action
(``controller.gains.Ki``): the clamped integral in a tick loop. The load-transfer weights
(``controller.load_transfer_time``). The presets, and short walks: alternate clean steps
landing at <= 2 cm/s, and no steady height error with a 20 % heavier trunk in the plant.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from hybrid_walk.controller import ControllerParams, WalkingController
from hybrid_walk.mari2 import MARI2
from hybrid_walk.metrics import walk_figures
from hybrid_walk.model import RobotModel
from hybrid_walk.phase import Phase
from hybrid_walk.posture import stand_configuration
from hybrid_walk.references import StepReference, WalkReference
from hybrid_walk.scenarios import (
    HOLD,
    ROBUST,
    ROBUST_PUSH,
    ROBUST_STANCE,
    SCENARIOS,
    scenario,
    with_overrides,
)
from hybrid_walk.swing import (
    HybridSwing,
    SwingState,
    clamped_integral,
    decaying_gravity,
    descent_speed,
    landing_gravity,
)
from hybrid_walk.trunk_control import TrunkGains, integrate_error, reference_acceleration


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


# -- the landing law -------------------------------------------------------------------
def test_descent_speed_is_the_clipped_profile() -> None:
    v_td, tau, v_max, a = 0.002, 0.1, 0.15, 1.0
    assert descent_speed(0.04, 0.05, v_td, tau, v_max, a) == pytest.approx(-0.05)  # a t
    assert descent_speed(0.04, 1.0, v_td, tau, v_max, a) == pytest.approx(-0.15)  # v_max
    assert descent_speed(0.005, 1.0, v_td, tau, v_max, a) == pytest.approx(-0.052)  # field
    assert descent_speed(-0.001, 1.0, v_td, tau, v_max, a) == pytest.approx(-v_td)  # below 0


def test_descent_profile_arrives_at_the_touchdown_speed_from_any_height() -> None:
    """Followed exactly, h' = -(v_td + h / tau): h(t) = (h0 + v_td tau) e^(-t/tau) - v_td tau.

    It reaches the ground at t* = tau ln(1 + h0 / (v_td tau)) with speed v_td, whatever h0.
    """
    v_td, tau = 0.002, 0.1
    for h0 in (0.005, 0.02, 0.06):
        h, t, dt = h0, 0.0, 1e-5
        while h > 0.0:  # Heun's method on the field
            k1 = descent_speed(h, 10.0, v_td, tau, 1e3, 1e3)
            k2 = descent_speed(h + dt * k1, 10.0, v_td, tau, 1e3, 1e3)
            h, t = h + 0.5 * dt * (k1 + k2), t + dt
        assert t == pytest.approx(tau * math.log(1.0 + h0 / (v_td * tau)), abs=2 * dt)
        assert -descent_speed(h, 10.0, v_td, tau, 1e3, 1e3) == pytest.approx(v_td, rel=1e-3)


def test_landing_gravity_is_its_formula() -> None:
    g, rate, ref, integral = 9.80621, -0.03, -0.05, -0.4
    b, r, p_max = 80.0, 20.0, 2.0
    expected = g + b * (ref - rate) + integral - r * 0.05
    assert landing_gravity(g, rate, ref, integral, 0.05, b, r, p_max) == pytest.approx(expected)
    # The press saturates at p_max after p_max / r on the ground.
    long = landing_gravity(g, rate, ref, integral, 10.0, b, r, p_max)
    assert long == pytest.approx(g + b * (ref - rate) + integral - p_max)


def test_clamped_integral_saturates_and_leaves_at_once() -> None:
    """Anti-windup by clamping: the term stops at its bound and turns with the error."""
    value, bound, dt = 0.0, 2.0, 5e-4
    for k in range(1, 3001):
        value = clamped_integral(value, -1000.0 * 0.01, dt, bound)  # k_i e = -10 m/s^3
        assert value == pytest.approx(max(-bound, -10.0 * dt * k))
    assert value == -bound
    # One step of the opposite sign leaves the bound by exactly that step (no stored excess).
    assert clamped_integral(value, 10.0, dt, bound) == pytest.approx(-bound + 10.0 * dt)


def _lifted_left_foot(robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """A stand posture with the left knee bent (the foot up a few cm) and a moving left leg."""
    q = stand_configuration(robot)
    q[robot.joint_q_index("l_knee")] -= 0.3
    q[robot.joint_q_index("l_hip_pitch")] += 0.15
    q[robot.joint_q_index("l_ankle_pitch")] += 0.2  # the toe down
    q[robot.joint_q_index("l_ankle_roll")] += 0.05  # and one side: one corner lowest
    v = np.zeros(robot.model.nv)
    rng = np.random.default_rng(12)
    v[robot.leg_v_indices("l")] = rng.normal(scale=0.3, size=6)
    v[0:6] = rng.normal(scale=0.05, size=6)
    return q, v


def test_profile_law_at_a_state_against_pinocchio(robot) -> None:
    """g_z of the law from the lowest left corner's height and speed, found independently."""
    law = HybridSwing(landing="profile")
    q, v = _lifted_left_foot(robot)
    robot.update(q, v)
    # Independent path: the corner frames' placements and velocities from Pinocchio.
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, q, v)
    pin.updateFramePlacements(model, data)
    corners = [f"l_corner_{k}" for k in range(1, 5)]
    ids = [model.getFrameId(name) for name in corners]
    heights = [data.oMf[i].translation[2] for i in ids]
    low = ids[int(np.argmin(heights))]
    rate = pin.getFrameVelocity(model, data, low, pin.LOCAL_WORLD_ALIGNED).linear[2]
    height = min(heights)
    assert height > 0.01 and sorted(heights)[1] - height > 1e-3  # in the air, one lowest
    start, t = 5.0, 5.0 + law.gz_hold + 0.08  # 0.08 s into the descent
    memory: dict = {}
    state = SwingState("l", t, start, True, WalkReference()(t), 1.0, start, 5e-4, memory)
    ref = descent_speed(
        height, 0.08, law.landing_speed, law.landing_time, law.landing_max_speed, 1.0
    )
    integral = 0.0
    if -ref < min(law.landing_max_speed, 0.08):  # the integral runs in the deceleration only
        integral = law.landing_integral * (ref - rate) * 5e-4
    expected = landing_gravity(
        MARI2.gravity,
        rate,
        ref,
        integral,
        0.0,
        law.landing_damping,
        law.landing_settle_rate,
        law.landing_press,
    )
    assert law.gravity(robot, state)[2] == pytest.approx(expected, rel=1e-9)
    # Before the hold ends, the law is (7.10) untouched, and so is the thesis's default.
    early = dataclasses.replace(state, t=start + 0.2)
    thesis = decaying_gravity(early.t, early.last_touchdown, law.gz_high, law.gz_hold)
    assert law.gravity(robot, early)[2] == thesis
    assert HybridSwing().gravity(robot, state)[2] == decaying_gravity(
        t, start, law.gz_high, law.gz_hold
    )


def test_profile_law_presses_gradually_on_the_ground(robot) -> None:
    """At rest on the ground the press grows at r from the last tick in the air, to p_max."""
    law = HybridSwing(landing="profile", landing_integral=0.0)
    q = stand_configuration(robot)  # both soles on z = 0: the left counts as on the ground
    robot.update(q, np.zeros(robot.model.nv))
    memory: dict = {}
    start = 1.0 + law.gz_hold
    g = []
    for t in (start, start + 0.05, start + 0.5):
        state = SwingState("l", t, 1.0, True, WalkReference()(t), 1.0, 1.0, 5e-4, memory)
        g.append(law.gravity(robot, state)[2])
    # z' = 0, h = 0: the reference is 0 at the descent's start (a t), then -v_td.
    base = MARI2.gravity - law.landing_damping * law.landing_speed
    expected = [MARI2.gravity, base - law.landing_settle_rate * 0.05, base - law.landing_press]
    np.testing.assert_allclose(g, expected, atol=1e-9)


def test_landing_parameters_are_checked() -> None:
    with pytest.raises(ValueError, match="landing must be one of"):
        HybridSwing(landing="soft")
    with pytest.raises(ValueError, match="landing_time"):
        HybridSwing(landing_time=0.0)
    with pytest.raises(ValueError, match="landing_max_speed"):
        HybridSwing(landing_max_speed=0.001)


# -- integral action on (4.10) ---------------------------------------------------------
def test_integral_term_adds_to_4_10_and_saturates() -> None:
    gains = TrunkGains(Ki=(0.0, 0.0, 1000.0, 2000.0, 0.0, 0.0))
    target = WalkReference()(0.7)
    p = target.position + np.array([0.0, 0.0, -0.01])
    error = np.r_[target.position - p, 0.004, 0.0, 0.0]
    integral = np.zeros(6)
    for k in range(1, 1001):
        integral = integrate_error(gains, integral, error, 5e-4)
        expected = np.minimum(np.array(gains.Ki) * error * 5e-4 * k, gains.integral_limit)
        np.testing.assert_allclose(integral, expected, atol=1e-12)
    assert integral[2] == gains.integral_limit[2] and integral[3] == gains.integral_limit[3]
    R = np.eye(3)
    v, w = target.velocity, np.zeros(3)
    nu = reference_acceleration(gains, target, p, R, v, w, integral)
    np.testing.assert_allclose(nu - reference_acceleration(gains, target, p, R, v, w), integral)
    with pytest.raises(ValueError, match="Ki"):
        TrunkGains(Ki=(1.0, 2.0))
    with pytest.raises(ValueError, match="integral_limit"):
        TrunkGains(integral_limit=(-1.0,) * 6)


def test_controller_integrates_the_pose_error_each_tick() -> None:
    """Held still 1 cm below a step reference: I = Ki e t until the clamp, then the bound."""
    gains = TrunkGains(Ki=(0.0, 0.0, 100.0, 0.0, 0.0, 0.0), integral_limit=(1.0,) * 6)
    controller = WalkingController(StepReference(), params=ControllerParams(gains=gains))
    q = stand_configuration(controller.model)
    q[2] = MARI2.stand_height - 0.01
    dt = 5e-4
    for k in range(1200):
        controller.compute(k * dt, q, np.zeros(18), np.full(8, 100.0))
        expected = min(1.0, 100.0 * 0.01 * dt * k)  # no step at the first tick (dt = 0)
        assert controller.trunk_integral[2] == pytest.approx(expected, abs=1e-9)
    np.testing.assert_array_equal(controller.trunk_integral[[0, 1, 3, 4, 5]], 0.0)


# -- load transfer -----------------------------------------------------------------------
def test_load_transfer_weights() -> None:
    """alpha = sqrt(eps / (eps + (1 - s) / s)) on the landed foot's columns, none after T."""
    params = ControllerParams(load_transfer_time=0.1)
    controller = WalkingController(StepReference(), params=params)
    controller.phase_logic.touchdowns.append((2.0, "l"))
    assert controller._load_scale(2.05, Phase.RIGHT) is None  # single support: no transfer
    assert controller._load_scale(2.1, Phase.DOUBLE) is None  # after T
    eps = params.qp.regularization
    scale = controller._load_scale(2.03, Phase.DOUBLE)
    np.testing.assert_array_equal(scale[0:12], 1.0)
    np.testing.assert_allclose(scale[12:], math.sqrt(eps / (eps + 0.7 / 0.3)))
    np.testing.assert_array_equal(controller._load_scale(2.0, Phase.DOUBLE)[12:], 0.0)
    # At s = 0 the landed foot carries nothing; the pyramid holds whatever the scale.
    q = stand_configuration(controller.model)
    out = controller.compute(2.0, q, np.zeros(18), np.full(8, 100.0))
    assert out.phase == Phase.DOUBLE
    np.testing.assert_array_equal(out.forces[4:], 0.0)
    assert out.forces[:4, 2].min() >= 0.0
    with pytest.raises(ValueError, match="load_transfer_time"):
        ControllerParams(load_transfer_time=-1.0)


# -- presets and walks -----------------------------------------------------------------
def test_robust_presets_are_the_baselines_with_the_changes() -> None:
    for d in ("forward", "backward"):
        push = {**ROBUST, **ROBUST_PUSH}
        for suffix, changes in (("robust", ROBUST), ("push", push), ("hold", HOLD),
                                ("stance", {**push, **ROBUST_STANCE})):  # fmt: skip
            preset = SCENARIOS[f"{d}-{suffix}"]
            again = with_overrides(SCENARIOS[d], changes)
            base = dataclasses.replace(preset, name=d, description=SCENARIOS[d].description)
            assert base == again
        hold = SCENARIOS[f"{d}-hold"].controller
        assert hold.ground.enabled and hold.step_adjustment.enabled
        assert hold.latency == SCENARIOS[d].controller.latency  # latency: only with a delay
    for name in ("forward", "backward", "forward-thesis", "backward-thesis", "forward-stiff"):
        s = SCENARIOS[name]
        assert s.swing.landing == "thesis" and s.controller.gains == TrunkGains()
        assert s.controller.load_transfer_time == 0.0
        c = s.controller
        assert not (c.ground.enabled or c.step_adjustment.enabled or c.latency.active)
        assert c.qp.moment_point == "base" and c.qp.wrench_weights == (1.0,) * 6
    assert SCENARIOS["vg-forward"].controller.gains == TrunkGains()


def _short_walk(name: str, duration: float, **overrides: str):
    s = with_overrides(scenario(name), {"run.duration": str(duration), **overrides})
    s = dataclasses.replace(s, run=dataclasses.replace(s.run, log_every=1))
    result = s.execute()
    assert result.ok, result.message
    return s, result


@pytest.mark.parametrize("name", ["forward-robust", "backward-robust"])
def test_robust_walk_steps_alternately_and_lands_softly(name: str) -> None:
    """CI-sized: three alternate clean steps, each landing at <= 2 cm/s with < 40 N."""
    s, result = _short_walk(name, 6.2)
    f = walk_figures(result.log, s.direction)
    landed = [st for st in f.steps if st.touchdown is not None]
    assert len(landed) >= 3 and f.alternating and f.clean_steps == len(landed)
    for step in landed:
        assert step.contact is not None and step.contact < step.touchdown  # down first
        assert step.landing_speed <= 0.02
        assert step.peak_force < 40.0  # the thesis's law: 130-150 N forward, 1.4 kN backward


def test_integral_action_removes_the_height_error_of_a_heavier_trunk() -> None:
    """Plant trunk 20 % heavier, controller nominal: (4.10)'s PD alone sags by about
    Delta m g / (m K0_z) (10 kg of 96 at K0_z = 100: 1.0 cm); with the integral, no sag."""
    assert MARI2.trunk_mass == 50.0  # so that 1.2 adds the 10 kg of the closed form
    sags = {}
    for name in ("forward", "forward-robust"):
        _, result = _short_walk(name, 5.0, **{"mismatch.trunk_mass": "1.2"})
        t, z, ref = result.log["t"], result.log["q"][:, 2], result.log["trunk_ref"][:, 2]
        late = t >= 3.0
        sags[name] = float(np.mean(ref[late] - z[late]))
    closed_form = 10.0 * MARI2.gravity / (96.0 * 100.0)
    assert sags["forward"] == pytest.approx(closed_form, rel=0.3)
    assert abs(sags["forward-robust"]) < 0.05 * closed_form


@pytest.mark.slow
@pytest.mark.parametrize("name", ["forward-robust", "backward-robust"])
def test_robust_walks_forty_seconds(name: str) -> None:
    """40 s: every landing at <= 2 cm/s, impacts below the stiff baseline's 24 N mean."""
    s, result = _short_walk(name, 40.0)
    f = walk_figures(result.log, s.direction)
    landed = [st for st in f.steps if st.touchdown is not None]
    assert f.touchdowns >= 18 and f.alternating and f.clean_steps == f.touchdowns
    assert max(st.landing_speed for st in landed) <= 0.02
    assert np.mean([st.peak_force for st in landed]) < 24.0
    assert f.height_error_max < 0.005 and f.tilt_max < np.radians(0.7)


def test_the_stance_strategy_keeps_the_trunk_upright_under_a_push() -> None:
    """40 N s backward in the first left support of the forward walk (a step can catch it).

    ``forward-push`` survives it, but (4.19)'s plain least squares gives up the attitude
    for the horizontal force the CoP cannot give: the trunk tilts beyond 8 deg. With
    ``ROBUST_STANCE``'s moment rows about the CoM weighted first, the tilt stays below 3
    deg (the tilt from the log's quaternions, an independent read of the same run).
    """
    push = {"push.impulse": "40", "push.direction": "180", "push.time": "3.0225"}
    tilts = {}
    for name in ("forward-push", "forward-stance"):
        s = with_overrides(scenario(name), {**push, "run.duration": "5.0"})
        result = s.execute()
        assert result.ok, result.message
        R = [pin.Quaternion(q[3:7]).matrix() for q in result.log["q"]]
        tilts[name] = max(math.degrees(math.acos(min(1.0, r[2, 2]))) for r in R)
    assert tilts["forward-push"] > 8.0
    assert tilts["forward-stance"] < 3.0
