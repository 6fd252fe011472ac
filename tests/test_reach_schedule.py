"""The capture swing's reach (issue 12): x alone in task space, the schedule on the call's
height, and the recovery's inset box with its stance along x (``ROBUST_REACH2``).

The x-alone law against its two parts computed separately (the joint-space law with x
free, plus a task-space spring on x from the sole's position and velocity); the inset box
and the stance along x against hand-computed boxes; the parameters' checks; and the
measured backward push that ``ROBUST_REACH2`` catches while leaving a forward push's
walk bit-identical to ``HOLD``'s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid_walk.model import RobotModel
from hybrid_walk.posture import stand_configuration
from hybrid_walk.push_steps import PushStepParams
from hybrid_walk.recovery import RecoveryParams, along_stance, box_excess, recovery_swing
from hybrid_walk.references import WalkReference
from hybrid_walk.runner import run
from hybrid_walk.scenarios import (
    ROBUST_INSET,
    ROBUST_REACH2,
    ROBUST_SOFT4,
    hold_without,
    scenario,
    with_overrides,
)
from hybrid_walk.swing import HybridSwing, SwingState

# Two soles 0.2 m long (5 cm behind the ankle), the right 0.1 m behind the left.
RIGHT = np.array([[-0.15, -0.1], [-0.15, -0.02], [0.05, -0.1], [0.05, -0.02]])
LEFT = np.array([[-0.05, 0.02], [-0.05, 0.1], [0.15, 0.02], [0.15, 0.1]])
CORNERS = np.vstack((RIGHT, LEFT))


def test_x_alone_in_task_space_is_the_joint_space_law_without_x_plus_an_x_spring() -> None:
    """(6.9) with ``xy_axes`` "x": tau = J^T (Kx_x g e_x + Dx_x sqrt(g) e_x') (x row of the
    sole's error from its reference, its rate from J v) plus (6.8)-(6.9)'s joint-space PD
    with S's x row 0; y stays the joint-space law's, unlike ``xy_axes`` "xy"."""
    robot = RobotModel()
    q = stand_configuration(robot)
    v = np.zeros(robot.model.nv)
    v[6:18] = np.linspace(-0.3, 0.4, 12)  # some joint motion: a nonzero rate term
    robot.update(q, v)
    law = HybridSwing()
    gain = 2.0
    shift = np.array([-0.12, 0.03])  # the foothold 12 cm behind, 3 cm aside

    def state(**extra) -> SwingState:
        reference = WalkReference()(0.5)
        return SwingState("l", 0.5, 0.0, False, reference, 1.0, foot_shift=shift, **extra)

    tau_x, _ = law(robot, state(xy_gain=gain, xy_axes="x"))
    tau_xy, _ = law(robot, state(xy_gain=gain))
    free_x = HybridSwing(selection=(0.0, *law.selection[1:]))
    tau_free, _ = free_x(robot, state())
    p_ref, p_ref_dot = law.foot_reference(robot, state())
    J = robot.J_soles[6:12]
    rate_x = float(J[0] @ v)
    force_x = law.Kx[0] * gain * (p_ref[0] - robot.sole_in_world[1, 0])
    force_x += law.Dx[0] * math.sqrt(gain) * (p_ref_dot[0] - rate_x)
    J_leg = J[:, robot.leg_v_indices("l")]
    np.testing.assert_allclose(tau_x, tau_free + J_leg[0] * force_x, rtol=1e-10, atol=1e-10)
    assert abs(force_x) > 10.0  # the x spring is there (12 cm at 800 N/m)
    assert np.abs(tau_x - tau_xy).max() > 1e-2  # y (and the rest) not in task space


def test_the_reach_parameters_are_checked() -> None:
    follow = {"follow_error": 0.03}
    with pytest.raises(ValueError, match="reach_axes must be one of"):
        PushStepParams(**follow, reach_gain=1.0, reach_axes="y")
    with pytest.raises(ValueError, match="reach_axes needs push_steps.reach_gain"):
        PushStepParams(**follow, reach_axes="x")
    with pytest.raises(ValueError, match="reach_below needs push_steps.reach_gain"):
        PushStepParams(**follow, reach_below=0.02)
    with pytest.raises(ValueError, match="reach_below"):
        PushStepParams(**follow, reach_gain=1.0, reach_below=-0.01)
    for name in ("inset_x", "inset_y"):
        with pytest.raises(ValueError, match=name):
            RecoveryParams(**{name: -0.01})


def test_the_inset_box_counts_from_inside_the_corners() -> None:
    """The box x [-0.15, 0.15], y [-0.1, 0.1] shrunk by 5 cm / 2 cm; never past its centre."""
    xi = np.array([-0.12, 0.0])
    assert box_excess(xi, CORNERS) == (0.0, 0.0)  # over the right heel: inside
    dx, dy = box_excess(xi, CORNERS, (0.05, 0.0))
    assert dx == pytest.approx(-0.12 - (-0.10)) and dy == 0.0
    dx, dy = box_excess(np.array([0.0, 0.09]), CORNERS, (0.0, 0.02))
    assert dx == 0.0 and dy == pytest.approx(0.09 - 0.08)
    dx, _ = box_excess(np.array([0.01, 0.0]), CORNERS, (1.0, 0.0))  # cut at the centre
    assert dx == pytest.approx(0.01)


def test_the_stance_along_x_is_the_foot_whose_x_range_alone_holds_xi() -> None:
    """xi behind the left heel over the right foot: the right stands, the left steps, though
    xi lies on the left laterally (the lateral rule's stance: the left)."""
    assert along_stance(-0.12, CORNERS) == "r"
    assert along_stance(0.1, CORNERS) == "l"
    assert along_stance(0.0, CORNERS) is None  # both
    assert along_stance(-0.3, CORNERS) is None  # neither
    xi, error = np.array([-0.12, 0.03]), np.array([-0.1, 0.0])
    lateral = RecoveryParams(enabled=True, inset_x=0.05)
    along = RecoveryParams(enabled=True, inset_x=0.05, stance_along=True)
    assert recovery_swing(xi, error, CORNERS, RecoveryParams(enabled=True)) is None  # inside
    assert recovery_swing(xi, error, CORNERS, lateral) == "r"  # the left stands
    assert recovery_swing(xi, error, CORNERS, along) == "l"  # the right stands


def _cell(name: str, impulse: str, direction: str, extra: dict, phase: str = "single") -> tuple:
    push = {
        "push.impulse": impulse,
        "push.direction": direction,
        "push.phase": phase,
        "push.step": "1",
        "run.duration": "6",
    }
    if phase == "single":
        push["push.stance"] = "left"
    s = with_overrides(scenario(name), {**push, **extra}).resolved()
    controller, plant = s.build()
    return run(controller, plant, s.run, sensor=s.contact_sensor()), s


def test_robust_reach2_catches_a_backward_push_hold_does_not() -> None:
    """``backward-hold``, 30 N s along -x in its first left support (the call with the
    foot 7 mm up, its foothold 18-27 cm behind it): ``HOLD`` falls (its capture step lands
    short), ``ROBUST_REACH2`` walks, its capture step longer.

    Measured (sim, bisection at 2.5 N s): backward single 180 deg holds to 22.5 N s under
    HOLD, to 32.5 with ROBUST_REACH2.
    """
    before = hold_without(ROBUST_REACH2)
    held = {
        label: _cell("backward", "30", "180", {**before, **extra})[0]
        for label, extra in (("hold", {}), ("reach2", ROBUST_REACH2))
    }
    assert not held["hold"].ok and "fell" in held["hold"].message
    assert held["reach2"].ok, held["reach2"].message


@pytest.mark.slow
def test_robust_reach2_leaves_a_forward_push_bit_identical() -> None:
    """``forward-hold``, 37.5 N s along +x in its first left support: the step timing's
    call comes in mid-swing (the foot 3.7 cm up, 0.27 s to touchdown), above
    ``reach_below``, so the walk is ``HOLD``'s to the bit (``ROBUST_REACH`` changes it:
    on MuJoCo it then falls at 40 N s, which HOLD holds)."""
    before = hold_without(ROBUST_REACH2)
    forward = [
        _cell("forward", "37.5", "0", {**before, **extra})[0] for extra in ({}, ROBUST_REACH2)
    ]
    assert forward[0].ok
    np.testing.assert_array_equal(forward[0].log["q"], forward[1].log["q"])
    np.testing.assert_array_equal(forward[0].log["tau"], forward[1].log["tau"])


def test_robust_inset_catches_a_backward_push_in_double_support_hold_does_not() -> None:
    """``backward-hold``, 35 N s along -x in its first double support: ``HOLD`` waits for the
    nominal step (at 2.48 s) and falls; ``ROBUST_INSET`` starts the step 3 cm before the
    capture point leaves the feet (at 2.24 s) and walks.

    Measured (sim, bisection at 2.5 N s): backward double 180 deg 32.5 under HOLD, 35 with
    ROBUST_INSET (MuJoCo: 35 both). On ``HOLD`` before ``ROBUST_SOFT4`` joined it: with it
    the walk without ``ROBUST_INSET`` walks the 35 N s too.
    """
    before = hold_without(ROBUST_INSET, ROBUST_REACH2, ROBUST_SOFT4)
    held = {
        label: _cell("backward", "35", "180", {**before, **extra}, phase="double")[0]
        for label, extra in (("hold", {}), ("inset", ROBUST_INSET))
    }
    assert not held["hold"].ok and "fell" in held["hold"].message
    assert held["inset"].ok, held["inset"].message


@pytest.mark.slow
@pytest.mark.parametrize("name", ["forward-hold", "backward-hold"])
def test_the_nominal_walks_are_bit_identical_with_robust_reach2_and_robust_inset(name) -> None:
    """Unpushed, the DCM error stays below ``recovery.min_error`` and no call comes: 8 s of
    each hold walk are HOLD's to the bit with both dicts."""
    logs = []
    base = {"forward-hold": "forward", "backward-hold": "backward"}[name]
    before = hold_without(ROBUST_REACH2, ROBUST_INSET)
    for extra in ({}, {**ROBUST_REACH2, **ROBUST_INSET}):
        overrides = {**before, "run.duration": "8", **extra}
        s = with_overrides(scenario(base), overrides).resolved()
        controller, plant = s.build()
        result = run(controller, plant, s.run, sensor=s.contact_sensor())
        assert result.ok, result.message
        logs.append(result.log)
    np.testing.assert_array_equal(logs[0]["q"], logs[1]["q"])
    np.testing.assert_array_equal(logs[0]["tau"], logs[1]["tau"])


def test_hold_without_leaves_out_the_parts_and_refuses_what_hold_does_not_hold() -> None:
    """``hold_without`` is ``HOLD`` minus the parts' keys; on ``backward`` with the parts put
    back it is ``backward-hold``'s controller; a part not in ``HOLD`` as given raises."""
    from hybrid_walk.scenarios import HOLD, ROBUST_REACH

    before = hold_without(ROBUST_REACH2, ROBUST_INSET)
    assert set(before) == set(HOLD) - set(ROBUST_REACH2) - set(ROBUST_INSET)
    back = with_overrides(scenario("backward"), {**before, **ROBUST_REACH2, **ROBUST_INSET})
    assert back.controller == scenario("backward-hold").controller
    with pytest.raises(ValueError, match="reach_gain"):
        hold_without(ROBUST_REACH)  # reach_gain 1: HOLD holds 2
