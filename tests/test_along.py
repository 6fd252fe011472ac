"""The capture step of a push along the walk narrowed to hold the lateral capture point.

(:func:`hybrid_walk.push_steps.inside_width`, ``push_steps.capture_inside``,
``scenarios.ROBUST_ALONG``.) The rule against its closed form on both sides and at both
bounds; in a controller tick, the foothold against the capture point and the stance sole
computed by Pinocchio's own kinematics; the parameters' checks; and the measured push
against the backward walk that ``HOLD`` does not catch and ``ROBUST_ALONG`` does.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import pushed_left_support

from hybrid_walk.capture import StepAdjustmentParams
from hybrid_walk.controller import ControllerParams
from hybrid_walk.mari2 import Mari2
from hybrid_walk.model import RobotModel
from hybrid_walk.push_steps import PushStepParams, inside_width
from hybrid_walk.scenarios import (
    ROBUST_ALONG,
    ROBUST_SOFT4,
    hold_without,
    scenario,
    with_overrides,
)

ALONG = PushStepParams(
    follow_error=0.03,
    weight_shift=0.5,
    weight_shift_swing=True,
    capture_width=0.12,
    capture_inside=0.01,
)
HALF = 0.038  # Mari-2's sole half width [m] (Appendix A's corners at y = +-0.038)


def test_the_sole_half_width_is_mari2s() -> None:
    assert max(abs(c[1]) for c in Mari2().corners) == HALF


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_the_landed_sole_holds_the_capture_point_within_the_bounds(side: float) -> None:
    stance_y = 0.3 * side  # anywhere: the rule is relative to the stance sole
    # Unclamped: the inner edge u_f - h is m inside the capture point u_xi.
    for u_xi in (0.055, 0.07, 0.09):
        xi_y = stance_y + side * u_xi
        u_f = inside_width(xi_y, stance_y, side, HALF, ALONG)
        assert u_f == pytest.approx(u_xi + HALF - 0.01, abs=1e-12)
        inner = stance_y + side * (u_f - HALF)  # the landed sole's inner edge, world y
        assert side * (xi_y - inner) == pytest.approx(0.01, abs=1e-12)  # m inside it
    # A capture point over the stance foot (a push along the walk): the clearance bound.
    assert inside_width(stance_y, stance_y, side, HALF, ALONG) == 0.08
    assert inside_width(stance_y - side * 0.05, stance_y, side, HALF, ALONG) == 0.08
    # Far out on the swing side: no wider than capture_width.
    assert inside_width(stance_y + side * 0.3, stance_y, side, HALF, ALONG) == 0.12


def test_the_inside_rule_is_checked() -> None:
    for bad in ({"capture_inside": -0.01}, {"capture_min_width": 0.0}, {"capture_apart": -1}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            PushStepParams(follow_error=0.03, capture_width=0.12, **{"capture_inside": 0.01, **bad})
    with pytest.raises(ValueError, match="capture_min_width must be in"):
        PushStepParams(follow_error=0.03, capture_width=0.1, capture_inside=0.01,
                       capture_min_width=0.11)  # fmt: skip
    with pytest.raises(ValueError, match="capture_inside needs push_steps.capture_width"):
        PushStepParams(follow_error=0.03, capture_inside=0.01)
    with pytest.raises(ValueError, match="inside_width needs"):
        inside_width(0.0, 0.1, -1.0, HALF, PushStepParams())


def _sole(model: RobotModel, q: np.ndarray, side: str) -> np.ndarray:
    """A sole's world position by Pinocchio's own frame kinematics."""
    data = model.model.createData()
    pin.framesForwardKinematics(model.model, data, q)
    return data.oMf[model.model.getFrameId(f"{side}_sole")].translation.copy()


def _pushed_left_support(push: PushStepParams, vy: float = 0.0):
    """Two ticks of a left single support pushed forward (trunk at 0.5 m/s along x, vy
    along y), the right swing called early at 0.9 s."""
    params = ControllerParams(step_adjustment=StepAdjustmentParams(enabled=True), push_steps=push)
    controller, model, q, _ = pushed_left_support(params, (0.5, vy), ticks=2)
    return controller, model, q


@pytest.mark.parametrize(
    ("vy", "width"),
    [(0.0, None), (0.25, 0.08), (-0.3, 0.12)],  # unclamped, the clearance, capture_width
)
def test_the_pushed_swings_foothold_holds_the_capture_point(vy: float, width) -> None:
    anywhere = PushStepParams(**{**ALONG.__dict__, "capture_apart": 0.0})  # the rule at once
    controller, model, q = _pushed_left_support(anywhere, vy)
    adjuster = controller.step_adjuster
    assert adjuster.error[0] > ALONG.follow_error  # a push along the walk
    left = _sole(model, q, "l")
    foothold_y = controller._nominal_foothold[1] + adjuster.shift[1]
    xi_y = float(adjuster.xi[1])
    u_xi = left[1] - xi_y  # the right foot lands at -y: u = -(y - y_stance)
    u_f = left[1] - foothold_y
    if width is None:  # the stand's CoM is between the feet: u_xi ~ 0.085 m
        assert 0.08 < u_xi + HALF - 0.01 < 0.12
        assert u_f == pytest.approx(u_xi + HALF - 0.01, abs=1e-12)
    else:
        assert u_f == pytest.approx(width, abs=1e-12)
    # capture_width alone, or a foothold nearer than capture_apart along x: 12 cm whatever
    # the capture point.
    plain = PushStepParams(**{**ALONG.__dict__, "capture_inside": None})
    near = PushStepParams(**{**ALONG.__dict__, "capture_apart": 10.0})
    for push in (plain, near):
        controller, _, _ = _pushed_left_support(push, vy)
        foothold = controller._nominal_foothold + controller.step_adjuster.shift
        assert abs(foothold[0] - left[0]) < 10.0
        assert left[1] - foothold[1] == pytest.approx(0.12, abs=1e-12)


def _cell(extra: dict[str, str], duration: float, plant: str = "sim") -> object:
    """``backward-hold`` without ``ROBUST_SOFT4`` (the ``HOLD`` the rule was measured on;
    with it the walk catches 35 N s without the rule, 37.5 falls, and with the rule 40
    walks) pushed 35 N s at 180 deg in the first left single support."""
    push = {
        "push.impulse": "35",
        "push.direction": "180",
        "push.phase": "single",
        "push.stance": "left",
        "push.step": "1",
        "run.duration": str(duration),
        "plant": plant,
    }
    base = with_overrides(scenario("backward"), hold_without(ROBUST_SOFT4))
    return with_overrides(base, {**push, **extra}).execute()


def test_a_push_against_the_backward_walk_is_caught_with_robust_along() -> None:
    """35 N s at 180 deg (along the backward walk) in the first left support.

    Measured (``sim``): ``backward-hold`` lands its 12 cm capture step with the lateral
    capture point 2.6 cm beyond the landed sole's inner edge and falls sideways at 5.54 s;
    with ``ROBUST_ALONG`` (the step at 8 cm) it walks (to 37.5 N s, 4 s after the push).
    """
    hold = _cell({}, 6.0)
    assert hold.outcome == "fell" and 5.0 < hold.log["t"][-1] < 6.0
    along = _cell(ROBUST_ALONG, 6.0)
    assert along.outcome == "ok"


@pytest.mark.slow
def test_mujoco_a_push_against_the_backward_walk_is_caught_with_robust_along() -> None:
    """The same cell on MuJoCo (measured: ``HOLD`` falls at 5.89 s; with ``ROBUST_ALONG``
    it walks, to 40 N s, 4 s after the push)."""
    pytest.importorskip("mujoco")
    hold = _cell({}, 7.0, "mujoco")
    assert hold.outcome == "fell" and 5.0 < hold.log["t"][-1] < 7.0
    assert _cell(ROBUST_ALONG, 7.0, "mujoco").outcome == "ok"
