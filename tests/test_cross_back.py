"""Crossed steps undone by the crossed foot (``cross.uncross_foot``, ``resume_x``).

The experimental dict ``ROBUST_CROSS2``.

The state machine's latch against the rule; the reach argument behind the rule on
Pinocchio's kinematics (inverse kinematics of the stepping leg in the two states the
closed loop measured, against the hip-to-sole distance a leg spans); and (slow) the
closed-loop cell the rule gains, with the gait's x reference continuous across the
uncrossing's touchdown (``resume_x``) and without it a jump.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from helpers import solve_sole

from hybrid_walk.capture import StepAdjustmentParams
from hybrid_walk.controller import ControllerParams
from hybrid_walk.cross_step import CrossStep, CrossStepParams, shank_clearance
from hybrid_walk.dcm_plan import DcmPlanParams
from hybrid_walk.mari2 import MARI2
from hybrid_walk.model import RobotModel
from hybrid_walk.phase import Phase
from hybrid_walk.posture import stand_configuration
from hybrid_walk.recovery import RecoveryParams
from hybrid_walk.scenarios import (
    ROBUST_CROSS2,
    ROBUST_CROSS_RESUME,
    ROBUST_SOFT4,
    hold_without,
    scenario,
    with_overrides,
)


def test_the_crossed_foot_uncrosses_itself() -> None:
    """``uncross_foot`` "crossed": the crossed foot's next swing uncrosses; "other": the other's."""
    assert CrossStepParams().uncross_foot == "other" and not CrossStepParams().resume_x
    for rule, expected in (("other", "l"), ("crossed", "r")):
        cross = CrossStep(CrossStepParams(enabled=True, uncross_foot=rule))
        cross.start(1.0, "r", 1.0, 1.0)
        cross.touchdown("r")
        assert cross.crossing is None and cross.uncrossing == expected
        assert cross.held == expected and cross.active
        cross.touchdown("l" if expected == "r" else "r")  # the holding foot: nothing ends
        assert cross.uncrossing == expected
        cross.touchdown(expected)
        assert cross.uncrossing is None and not cross.active


def test_parameters_are_checked() -> None:
    with pytest.raises(ValueError, match="cross.uncross_foot"):
        CrossStepParams(uncross_foot="left")
    with pytest.raises(ValueError, match="resume_x needs cross.onto and cross.onto_x"):
        CrossStepParams(resume_x=True)
    with pytest.raises(ValueError, match="resume_x needs cross.onto and cross.onto_x"):
        CrossStepParams(resume_x=True, onto_x=-0.08, onto=False)
    with pytest.raises(ValueError, match="cross.resume_x with controller.dcm_plan"):
        ControllerParams(
            step_adjustment=StepAdjustmentParams(enabled=True),
            recovery=RecoveryParams(enabled=True),
            cross=CrossStepParams(enabled=True, resume_x=True, onto_x=-0.08),
            dcm_plan=DcmPlanParams(enabled=True),
        )
    assert CrossStepParams(resume_x=True, onto_x=-0.08).resume_x


def _crossed_state(base, right, left, lifted):
    """The robot with its base at ``base``, its soles at ``right``, ``left`` (x, y).

    The ``lifted`` foot ('r', 'l') 2 cm above the ground; each leg by inverse kinematics.
    Returns (model, q, each leg's residual [m], the hip's distance to the lifted sole's goal
    [m], which a straight leg spans at most: ``leg_length``).
    """
    model = RobotModel()
    m, d = model.model, model.data
    q = stand_configuration(model)
    q[0:3] = base
    ids = dict(zip(("r", "l"), model.sole_ids, strict=True))
    residual, goal = {}, {}
    for side, xy in (("r", right), ("l", left)):
        goal[side] = np.array([*xy, 0.02 if side == lifted else 0.0])
        q, residual[side] = solve_sole(m, d, q, ids[side], model.leg_v_indices(side), goal[side])
    pin.forwardKinematics(m, d, q)
    hip = d.oMi[m.getJointId(f"{lifted}_hip_yaw")].translation
    span = float(np.linalg.norm(goal[lifted] - hip))  # (the hip fixed by the base alone)
    return model, q, residual, span


def test_the_crossed_foot_is_in_reach_where_the_rear_foot_is_not() -> None:
    """The two uncrossings at the walk's trunk height (0.527 m), in the closed loop's states.

    Forward 17.5 N s, ``sim``: the right foot crossed 0.22 m ahead of the left and
    0.10-0.12 m beyond it. With the trunk over the left foot (``ROBUST_CROSS2`` at the
    uncrossing's lift-off, base x, y (0.172, 0.121)) the right sole, 2 cm up, is solved by
    the right leg within 1e-5 m and the joint limits, 0.20 m from its hip horizontally,
    the shanks more than 5 cm apart. With the trunk over the crossed foot
    (``ROBUST_CROSS_RESUME`` at its lift-off, base x, y (0.318, 0.193)) the left sole is
    0.30 m from its hip horizontally and no joint angles lift it 2 cm (residual > 1 cm):
    ``leg_reach`` lowered the trunk 7.5 cm for it.
    """

    def horizontal(q, side, model, sole):  # the hip to the sole's place on the ground
        m, d = model.model, model.data
        pin.forwardKinematics(m, d, q)
        hip = d.oMi[m.getJointId(f"{side}_hip_yaw")].translation
        return float(np.linalg.norm(np.asarray(sole) - hip[0:2]))

    model, q, residual, span = _crossed_state(
        np.array([0.172, 0.121, 0.527]), (0.297, 0.194), (0.079, 0.097), "r"
    )
    assert residual["l"] < 1e-5 and residual["r"] < 1e-5
    lo, hi = np.array(MARI2.limits.lower), np.array(MARI2.limits.upper)
    for side in ("r", "l"):
        joints = q[7:13] if side == "r" else q[13:19]
        assert np.all(joints >= lo - 1e-9) and np.all(joints <= hi + 1e-9), side
    assert horizontal(q, "r", model, (0.297, 0.194)) == pytest.approx(0.20, abs=0.01)
    assert span < MARI2.leg_length  # within a leg's span: the closed form
    pin.forwardKinematics(model.model, model.data, q)
    assert shank_clearance(model.model, model.data) > 0.05  # the 5 cm links apart
    model, q, residual, span = _crossed_state(
        np.array([0.318, 0.193, 0.527]), (0.292, 0.217), (0.078, 0.099), "l"
    )
    assert residual["r"] < 1e-5  # the stance leg stands
    assert residual["l"] > 0.01  # the lifted sole out of reach
    assert span > MARI2.leg_length  # beyond a straight leg: the closed form
    assert horizontal(q, "l", model, (0.078, 0.099)) > 0.26


def test_robust_cross2_sits_on_robust_cross_resume() -> None:
    s = with_overrides(scenario("forward-hold"), ROBUST_CROSS2)
    c = s.controller.cross
    assert ROBUST_CROSS_RESUME.keys() <= ROBUST_CROSS2.keys()
    assert c.uncross_foot == "crossed" and c.resume_x and not c.catch_up
    assert c.onto_x == pytest.approx(-0.08) and c.uncross_gain == pytest.approx(2.0)


def _cell(preset: str, impulse: float, overrides: dict, horizon: float = 10.0):
    """``preset`` (a hold preset) without ``ROBUST_SOFT4`` (the base the rule was measured
    on) pushed at 90 deg in the first left single support, the log at every tick (1 kHz)."""
    o = {
        **hold_without(ROBUST_SOFT4),
        "push.impulse": str(impulse),
        "push.direction": "90",
        "push.phase": "single",
        "push.step": "1",
        "push.stance": "left",
        "run.duration": "40",
        "run.log_every": "2",
        **overrides,
    }
    s = with_overrides(scenario(preset.removesuffix("-hold")), o).resolved()
    s = with_overrides(s, {"run.duration": str(s.push.time + horizon)})
    return s, s.execute()


@pytest.mark.slow
def test_robust_cross2_walks_an_outward_push_robust_cross_resume_does_not() -> None:
    """Forward single 90 deg 17.5 N s, ``sim``, 10 s after the push (README figures).

    ``ROBUST_CROSS2`` walks on, the crossed (right) foot landing again on its own side
    (y below the left sole's) and the shanks at least 5 cm apart; ``ROBUST_CROSS_RESUME``
    falls (7.83 s measured: the rear foot out of its leg's reach).
    """
    s, r = _cell("forward-hold", 17.5, ROBUST_CROSS2)
    log = r.log
    assert r.outcome == "ok" and log["t"][-1] >= s.push.time + 10.0 - 0.01
    t, soles = log["t"], log["sole_pos"]
    after = t > s.push.time
    crossed = after & (soles[:, 0, 1] > soles[:, 1, 1] + 0.05)  # right beyond the left
    assert crossed.any()
    end = int(np.nonzero(crossed)[0][-1])
    assert soles[-1, 0, 1] < soles[-1, 1, 1] - 0.1  # uncrossed, the gait resumed
    assert float(log["q"][-1, 0]) > float(log["q"][end, 0]) + 0.2  # and walking forward
    model = RobotModel()
    least = math.inf
    for i in np.nonzero(after)[0][::10]:
        pin.forwardKinematics(model.model, model.data, log["q"][i])
        least = min(least, shank_clearance(model.model, model.data))
    assert least > 0.05
    assert _reference_step(log, s.push.time) < 0.005  # resume_x: the x reference goes on
    s, r = _cell("forward-hold", 17.5, {**ROBUST_CROSS2, "controller.cross.resume_x": "false"})
    assert _reference_step(r.log, s.push.time) > 0.1  # the clock's x: 0.23 m measured
    _, r = _cell("forward-hold", 17.5, ROBUST_CROSS_RESUME)
    assert r.outcome != "ok"


def _reference_step(log, push_time: float) -> float:
    """|x_ref| change [m] over the uncrossing's touchdown: the second LEFT -> DOUBLE after the push.

    (The first ends the crossed swing; under ``ROBUST_CROSS2`` the right foot swings again.)
    """
    t, phase, ref = log["t"], log["phase"], log["trunk_ref"]
    left, double = int(Phase.LEFT), int(Phase.DOUBLE)
    after = t > push_time
    ends = [i for i in range(1, len(t)) if after[i] and phase[i - 1] == left and phase[i] == double]
    assert len(ends) >= 2, f"no uncrossing touchdown after the push: {t[ends]}"
    i = ends[1]  # the largest change from tick to tick around it (the log at every tick)
    return float(np.abs(np.diff(ref[i - 3 : i + 4, 0])).max())
