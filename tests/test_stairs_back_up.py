"""Stairs backward up (``STAIRS_BACK_UP``): a swing crossing a known edge with its x under
position control, so that its foothold clear of the edge is reached."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_walk.controller import WalkingController
from hybrid_walk.edges import EdgeParams, clear_of_edge
from hybrid_walk.ground import GroundEstimate, GroundParams
from hybrid_walk.model import RobotModel
from hybrid_walk.posture import stand_configuration
from hybrid_walk.references import WalkReference
from hybrid_walk.scenarios import (
    STAIRS_BACK_UP,
    STAIRS_BACKWARD,
    STAIRS_DROP,
    STAIRS_EDGES,
    STAIRS_RISER_WAIT,
    scenario,
    stairs,
    with_overrides,
)
from hybrid_walk.swing import HybridSwing, SwingState

BACK, FRONT = 0.0503, 0.1503  # Mari-2's sole: heel and toe corners from its centre [m]


def test_the_backward_crossing_foothold_lies_a_sole_length_beyond_the_edge() -> None:
    """Clear of an edge by ``margin``, the sole's centre lies margin + heel (0.09 m) beyond
    it walking forward, margin + toe (0.19 m) walking backward: the backward stride over a
    riser from a foot standing by it is 0.1 m longer."""
    margin, edge = 0.04, -0.5
    forward = clear_of_edge(-edge - 0.05, -edge, BACK, FRONT, margin, 1.0)
    backward = clear_of_edge(edge + 0.05, edge, BACK, FRONT, margin, -1.0)
    assert forward - (-edge) == pytest.approx(margin + BACK, abs=1e-12)
    assert edge - backward == pytest.approx(margin + FRONT, abs=1e-12)


def test_crossing_is_read_from_this_swing_s_edge_plan() -> None:
    """The swing law's plan [swing start, crossing, ...] names a crossing for this swing
    only: another swing's plan, or a plan that does not cross, is none."""
    fields = {"side": "l", "swing_start": 2.0, "memory": {"edge_l": [2.0, True, 2.4]}}
    assert WalkingController._crossing(fields)
    assert not WalkingController._crossing({**fields, "swing_start": 3.0})
    assert not WalkingController._crossing({**fields, "memory": {"edge_l": [2.0, False]}})
    assert not WalkingController._crossing({**fields, "side": "r"})


@pytest.mark.parametrize("task_space", [False, True])
def test_the_crossing_gain_puts_the_x_row_at_the_law_s_stiffness(task_space) -> None:
    """With ``xy_gain`` g on the x row alone, the selected foot error's x is g (p_ref_x -
    x_sole) and its other rows are (7.8)'s S e, as without (S's x row 0.3)."""
    robot = RobotModel()
    robot.update(stand_configuration(robot), np.zeros(robot.model.nv))
    law = HybridSwing(task_space=task_space)
    target = WalkReference()(2.0)
    base = SwingState("l", 2.5, 2.0, True, target, 1.0, 0.0, 5e-4, {})
    gained = SwingState("l", 2.5, 2.0, True, target, 1.0, 0.0, 5e-4, {}, xy_gain=1.0, xy_axes="x")
    e0 = law.foot_errors(robot, base)[0]
    e1 = law.foot_errors(robot, gained)[0]
    p_ref = law.foot_reference(robot, gained)[0]
    dx = float(p_ref[0] - robot.sole_in_world[1, 0])
    assert abs(dx) > 0.01  # a real error to scale
    assert e1[0] == pytest.approx(1.0 * dx, abs=1e-12)
    assert e0[0] == pytest.approx(0.3 * dx, abs=1e-12)
    np.testing.assert_allclose(e1[1:], e0[1:], atol=1e-12)


def test_stairs_back_up_reaches_the_parameter_and_leaves_hold_alone() -> None:
    """The dict's key reaches the controller; ``backward-hold`` keeps None; bad gains named."""
    c = with_overrides(scenario("backward-hold"), {**STAIRS_EDGES, **STAIRS_BACK_UP}).controller
    assert c.ground.edges.crossing_x_gain == pytest.approx(1.0)
    assert scenario("backward-hold").controller.ground.edges.crossing_x_gain is None
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="crossing_x_gain"):
            EdgeParams(crossing_x_gain=bad)
    GroundEstimate(GroundParams(enabled=True, edges=EdgeParams(enabled=True, crossing_x_gain=1)))


def _corners(q: np.ndarray) -> np.ndarray:
    """The 8 sole corners (right 1..4, left 1..4), world [m], at configuration q."""
    model = RobotModel()
    model.update(q, np.zeros(model.model.nv))
    return model.corner_in_world.copy()


@pytest.mark.slow
@pytest.mark.parametrize("back_up", [False, True])
def test_backward_up_both_feet_land_wholly_on_the_first_tread(back_up) -> None:
    """20 s of ``backward-hold`` up 5 x 5 cm stairs on sim (the first riser at x = -0.5 m,
    the first tread at z = -0.20 m above the floor's -0.25) with ``riser-drop``'s dicts.
    With ``STAIRS_BACK_UP`` both feet stand on the first tread, all 8 corners at its height
    and behind the edge. Without it (measured) the first crossing's toe lands on the lip,
    slides off, and the left foot stands across the edge, its toe corners on the floor
    (the walk falls at 26.2 s)."""
    overrides = {
        **stairs(-0.05, edge=-1.7),
        "run.duration": "20",
        **STAIRS_EDGES,
        **STAIRS_RISER_WAIT,
        **STAIRS_DROP,
        **STAIRS_BACKWARD,
        **(STAIRS_BACK_UP if back_up else {}),
    }
    result = with_overrides(scenario("backward-hold"), overrides).execute()
    assert result.ok, result.message
    corners = _corners(result.log["q"][-1])
    left_toes = corners[[5, 7]]  # l_corner_2, l_corner_4: the toe corners (+x)
    if back_up:
        np.testing.assert_allclose(corners[:, 2], -0.20, atol=0.004)
        assert (corners[:, 0] < -0.5).all(), corners[:, 0]
    else:
        np.testing.assert_allclose(left_toes[:, 2], -0.25, atol=0.004)
