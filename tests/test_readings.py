"""The named readings of the thesis's ambiguous passages, each against a closed form.

README, "Reading the thesis": t_r, t_l (``swing.gz_clock``), e-dot (``swing.error_rate``),
friction in b (``controller.bias_friction``), the H, b refresh (``controller.model_refresh``),
the hold after crossing (``controller.phase.after_crossing``), and the presets built on them.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from hybrid_walk.controller import ControllerParams, WalkingController
from hybrid_walk.metrics import walk_figures
from hybrid_walk.model import ModelError, RobotModel
from hybrid_walk.phase import Phase, PhaseLogic, PhaseParams
from hybrid_walk.posture import stand_configuration
from hybrid_walk.references import WalkReference
from hybrid_walk.scenarios import READINGS, SCENARIOS, THESIS_READING, scenario, with_overrides
from hybrid_walk.swing import HybridSwing, SwingState, VirtualGravitySwing

CORNER_Y = np.array([-0.047, -0.047, -0.123, -0.123, 0.123, 0.123, 0.047, 0.047])
LOADED = np.full(8, 100.0)
RIGHT_ONLY = np.r_[np.full(4, 200.0), np.zeros(4)]


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


def _state(t: float, **kw) -> SwingState:
    base = dict(side="l", t=t, swing_start=5.0, first_step_done=True, direction=1.0)
    base.update(kw)
    return SwingState(target=WalkReference()(t), **base)


def test_gz_clock_readings_of_7_10(robot) -> None:
    """g_z holds 0.4 s after max(t_r, t_l): the swing's start, or the last touchdown."""
    q = stand_configuration(robot)
    robot.update(q, np.zeros(robot.model.nv))
    state = _state(5.5, swing_start=5.0, last_touchdown=4.8)
    text = HybridSwing(gz_clock="last_touchdown").gravity(robot, state)[2]
    listing = HybridSwing(gz_clock="support_start").gravity(robot, state)[2]
    assert listing == pytest.approx(12.0 * np.exp(-(5.5 - 5.0 - 0.4)))
    assert text == pytest.approx(12.0 * np.exp(-(5.5 - 4.8 - 0.4)))
    state = _state(5.3, swing_start=5.0, last_touchdown=4.8)
    assert HybridSwing(gz_clock="support_start").gravity(robot, state)[2] == 12.0
    vg_text = VirtualGravitySwing(gz_clock="last_touchdown").gravity(state)[2]
    assert vg_text == pytest.approx(12.0 * np.exp(-(5.3 - 4.8 - 0.3)))
    with pytest.raises(ValueError, match="gz_clock"):
        HybridSwing(gz_clock="touchdown")


def test_phase_logic_gives_both_clocks_and_the_hold() -> None:
    logic = PhaseLogic(PhaseParams())
    assert logic.last_touchdown == 0.0
    logic.update(0.5, -0.058, CORNER_Y, LOADED)  # right support
    assert logic.swing_start == 0.5 and logic.last_touchdown == 0.0
    assert not logic.holding
    logic.update(1.4, -0.04, CORNER_Y, RIGHT_ONLY)  # trunk back, left foot not down: hold
    assert logic.phase == Phase.RIGHT and logic.holding
    logic.update(1.5, -0.04, CORNER_Y, LOADED)  # touchdown
    assert logic.phase == Phase.DOUBLE and not logic.holding
    assert logic.last_touchdown == 1.5 and logic.swing_start == 0.5
    logic.update(2.5, 0.058, CORNER_Y, LOADED)  # left support
    assert logic.swing_start == 2.5 and logic.last_touchdown == 1.5
    with pytest.raises(ValueError, match="after_crossing"):
        PhaseParams(after_crossing="freeze")


def test_finite_difference_error_rate_keeps_the_old_error_across_phases(robot) -> None:
    """Appendix D: e-dot = (e - e_old) / h, e_old the foot's last error, even from a past swing."""
    law = HybridSwing(error_rate="finite_difference", selection=(1.0,) * 6)
    analytic = HybridSwing(selection=(1.0,) * 6)
    rng = np.random.default_rng(31)
    q = stand_configuration(robot)
    memory: dict = {}
    v = rng.normal(size=robot.model.nv) * 0.05
    robot.update(q, v)
    first = _state(1.0, dt=5e-4, memory=memory)
    e0, rate0, _ = law.foot_errors(robot, first)
    np.testing.assert_allclose(rate0, e0 / 5e-4)  # e_old starts at zero: the kick
    # One step later along v: the difference quotient approaches the analytic rate.
    h = 1e-6
    q1 = pin.integrate(robot.model, q, v * h)
    robot.update(q1, v)
    second = _state(1.0 + h, dt=h, memory=memory)
    e1, rate1, _ = law.foot_errors(robot, second)
    _, exact, _ = analytic.foot_errors(robot, second)
    np.testing.assert_allclose(rate1, (e1 - e0) / h)
    np.testing.assert_allclose(rate1, exact, atol=1e-4)
    # The other foot has its own memory; this foot's persists into its next swing.
    assert set(memory) == {"error_old_l"}
    np.testing.assert_array_equal(memory["error_old_l"], e1)


def test_bias_friction_adds_d_qdot_to_the_chosen_legs(robot) -> None:
    """(3.31): the stance rows and/or the swing rows carry D q-dot, nothing else changes."""
    rng = np.random.default_rng(32)
    q = stand_configuration(robot)
    v = rng.normal(size=robot.model.nv) * 0.2
    forces = RIGHT_ONLY.copy()
    outs = {}
    for mode in ("none", "stance", "swing", "both"):
        c = WalkingController(WalkReference(), params=ControllerParams(bias_friction=mode))
        c.phase_logic.trigger_1 = True  # right support: the left leg swings
        outs[mode] = c.compute(1.0, q, v, forces)
        assert outs[mode].phase == Phase.RIGHT
    m = RobotModel()
    right = m.leg_v_indices("r") - 6
    left = m.leg_v_indices("l") - 6
    D = 5.0
    diff = outs["stance"].tau - outs["none"].tau
    np.testing.assert_allclose(diff[right], D * v[6:][right], atol=1e-9)
    np.testing.assert_allclose(diff[left], 0.0, atol=1e-9)
    diff = outs["swing"].tau - outs["none"].tau
    np.testing.assert_allclose(diff[left], D * v[6:][left], atol=1e-9)
    np.testing.assert_allclose(diff[right], 0.0, atol=1e-9)
    np.testing.assert_allclose(outs["both"].tau - outs["none"].tau, D * v[6:], atol=1e-9)
    with pytest.raises(ValueError, match="bias_friction"):
        ControllerParams(bias_friction="all")


def test_model_refresh_holds_h_and_b_and_keeps_kinematics_fresh() -> None:
    rng = np.random.default_rng(33)
    held, fresh = RobotModel(), RobotModel()
    with pytest.raises(ModelError, match="earlier update"):
        held.update(pin.neutral(held.model), np.zeros(18), dynamics=False)
    q0 = stand_configuration(held)
    v0 = rng.normal(size=18) * 0.1
    held.update(q0, v0)
    H0, b0, wb0 = held.H.copy(), held.b.copy(), held.world_bias().copy()
    q1 = pin.integrate(held.model, q0, rng.normal(size=18) * 0.05)
    v1 = rng.normal(size=18) * 0.1
    held.update(q1, v1, dynamics=False)
    fresh.update(q1, v1)
    np.testing.assert_array_equal(held.H, H0)
    np.testing.assert_array_equal(held.b, b0)
    np.testing.assert_array_equal(held.world_bias(), wb0)
    assert np.abs(fresh.H - H0).max() > 1e-3  # the state moved enough to tell
    np.testing.assert_allclose(held.J_corners, fresh.J_corners, atol=1e-14)
    np.testing.assert_allclose(held.sole_in_world, fresh.sole_in_world, atol=1e-14)
    with pytest.raises(ValueError, match="model_refresh"):
        ControllerParams(model_refresh=0)


def test_controller_refreshes_every_n_ticks() -> None:
    params = ControllerParams(model_refresh=3)
    c = WalkingController(WalkReference(), params=params)
    q = stand_configuration(c.model)
    rng = np.random.default_rng(34)
    Hs = []
    for k in range(5):
        qk = pin.integrate(c.model.model, q, rng.normal(size=18) * 0.02)
        c.compute(1e-3 * k, qk, np.zeros(18), LOADED)
        Hs.append(c.model.H.copy())
    np.testing.assert_array_equal(Hs[0], Hs[1])
    np.testing.assert_array_equal(Hs[0], Hs[2])
    assert np.abs(Hs[3] - Hs[2]).max() > 0.0
    np.testing.assert_array_equal(Hs[3], Hs[4])


def test_hold_after_crossing_repeats_the_last_torque() -> None:
    params = ControllerParams(phase=PhaseParams(after_crossing="hold"))
    c = WalkingController(WalkReference(), params=params)
    control = WalkingController(WalkReference())
    q = stand_configuration(c.model)
    rng = np.random.default_rng(35)
    v = rng.normal(size=18) * 0.1
    for ctl in (c, control):
        ctl.phase_logic.trigger_1 = True
    # Trunk y at the stand posture is 0: beyond the right foot's inner edge, so "back".
    first = c.compute(1.0, q, v, RIGHT_ONLY)
    assert c.phase_logic.holding
    again = c.compute(1.0005, q, 2 * v, RIGHT_ONLY)
    assert again.phase == Phase.RIGHT
    np.testing.assert_array_equal(again.tau, first.tau)
    control.compute(1.0, q, v, RIGHT_ONLY)
    live = control.compute(1.0005, q, 2 * v, RIGHT_ONLY)
    assert np.abs(live.tau - first.tau).max() > 1.0  # control would have changed it


def test_presets_are_the_readings() -> None:
    """Each *-text / *-listing preset carries its reading; *-thesis is the text's."""
    for direction in ("forward", "backward"):
        for name, reading in READINGS.items():
            s = SCENARIOS[f"{direction}-{name}"]
            again = with_overrides(s, reading)
            assert again == s, f"{direction}-{name} is not the {name} reading"
        thesis = dataclasses.replace(SCENARIOS[f"{direction}-thesis"], name="x", description="")
        same = dataclasses.replace(
            SCENARIOS[f"{direction}-{THESIS_READING}"], name="x", description=""
        )
        assert thesis == same
    # The walks with the changes keep the listing's clock they were made on.
    assert scenario("forward").swing.gz_clock == "support_start"
    assert scenario("backward").swing.gz_clock == "support_start"


def test_text_reading_forward_steps_alternately() -> None:
    """CI-sized: the text's forward reading lifts and lands each foot ahead, alternately."""
    result = with_overrides(scenario("forward-text"), {"run.duration": "6.2"}).execute()
    assert result.ok, result.message
    f = walk_figures(result.log, 1.0)
    landed = [s for s in f.steps if s.touchdown is not None]
    assert len(landed) >= 3 and f.alternating
    assert [s.side for s in landed[:3]] in (["l", "r", "l"], ["r", "l", "r"])
    for step in landed:
        assert step.apex >= 0.01 and step.lands_ahead(1.0)


@pytest.mark.slow
def test_text_reading_forward_walks_forty_seconds() -> None:
    """The thesis's forward walk as the text defines t_r, t_l: 40 s, alternating, on the ramp."""
    result = scenario("forward-text").execute()
    assert result.ok, result.message
    f = walk_figures(result.log, 1.0)
    assert f.touchdowns >= 18 and f.alternating and f.clean_steps == f.touchdowns
    assert result.log["q"][-1, 0] == pytest.approx(0.06 * 40.0, abs=0.05)
    assert f.height_error_max < 0.02 and f.tilt_max < np.radians(3.0)


def test_plant_refresh_needs_the_crba_path() -> None:
    """sim.mass_refresh > 1 holds the plant's H: ABA has none, so the pair is refused."""
    from sim import SimParams

    with pytest.raises(ValueError, match="needs dynamics='crba'"):
        SimParams(mass_refresh=100)
    assert scenario("forward-listing").sim == SimParams(dynamics="crba", mass_refresh=100)


def test_held_bias_is_held_in_every_row() -> None:
    """Between refreshes the wrench's base rows, b_3 and D q-dot all use the refresh's v."""
    from hybrid_walk.trunk_control import reference_acceleration

    rng = np.random.default_rng(36)
    ref = WalkReference()
    q = stand_configuration(RobotModel())
    v0, v1 = rng.normal(size=18) * 0.2, rng.normal(size=18) * 0.2
    outs = {}
    for mode in ("none", "stance"):
        c = WalkingController(ref, params=ControllerParams(model_refresh=2, bias_friction=mode))
        c.compute(1.0, q, v0, LOADED)
        outs[mode] = c.compute(1.0005, q, v1, LOADED)  # held tick: H, b of (q, v0)
    fresh = RobotModel()
    fresh.update(q, v0)
    R = fresh.data.oMi[1].rotation
    nu = reference_acceleration(
        ControllerParams().gains, ref(1.0005), q[0:3], R, R @ v1[0:3], R @ v1[3:6]
    )
    nu_base = (nu.reshape(2, 3) @ R).ravel()
    expected = fresh.H[0:6, 0:6] @ nu_base + fresh.world_bias()[0:6]
    np.testing.assert_allclose(outs["none"].wrench, expected, atol=1e-9)
    np.testing.assert_allclose(outs["stance"].tau - outs["none"].tau, 5.0 * v0[6:], atol=1e-9)
    # Refreshed every tick, that form is the wrench of (4.11) at the current v.
    every = WalkingController(ref)
    out = every.compute(1.0005, q, v1, LOADED)
    fresh.update(q, v1)
    nu_base = (nu.reshape(2, 3) @ R).ravel()
    np.testing.assert_allclose(
        out.wrench, fresh.H[0:6, 0:6] @ nu_base + fresh.world_bias()[0:6], atol=1e-9
    )
