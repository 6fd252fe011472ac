"""Stairs backward up past the second riser (``STAIRS_BACK_UP2``): a riser felt beyond the
swing leg's reach is not stepped over in that swing (``edges.over_reach``), a step along
the tread instead; the geometry of the reach, the latched decision, the keys, and (slow)
the walk onto the second tread against the walk that steps over from the tread's near end."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid_walk.edges import EdgeMemory, EdgeParams, within_reach
from hybrid_walk.model import RobotModel
from hybrid_walk.scenarios import (
    STAIRS_BACK_UP2,
    STAIRS_BACKWARD,
    STAIRS_DROP,
    STAIRS_EDGES,
    STAIRS_RISER_WAIT,
    scenario,
    stairs,
    with_overrides,
)

BACK, FRONT = 0.0503, 0.1503  # Mari-2's sole: heel and toe corners from its centre [m]
ANKLE, LEG = 0.087, 0.49  # Mari-2's L6 and L3 + L4 [m]
EDGE, TREAD = -0.8, -0.20  # the second riser walking backward up, the tread before it [m]
TOUCH = 0.012  # the heel meets the riser 1.2 cm above that tread (sim, traced)


def test_within_reach_is_the_hip_to_ankle_distance() -> None:
    """A 3-4-5 triangle: an ankle 0.3 m along and 0.4 m below the hip is 0.5 m from it."""
    hip = np.array([1.0, 2.0, 0.5])
    ankle = hip + np.array([0.3, 0.0, -0.4])
    assert within_reach(hip, ankle, 0.5 + 1e-12)
    assert not within_reach(hip, ankle, 0.5 - 1e-9)
    assert within_reach(hip, hip + np.array([0.0, 0.12, -0.35]), math.hypot(0.12, 0.35) + 1e-12)


def _heel_touch(over_reach: float | None) -> EdgeMemory:
    """Walking backward (-x), a level sole 1.2 cm above the tread whose heel corners meet
    the riser at x = -0.8 m (loaded 20 N): the edge felt there, its top 1.2 cm up."""
    memory = EdgeMemory(EdgeParams(enabled=True, step_over=True, over_reach=over_reach))
    memory.direction = -1.0
    x, y, z = EDGE + BACK, 0.07, TREAD + TOUCH
    corners = np.array(
        [
            [x - BACK, y + 0.038, z],
            [x + FRONT, y + 0.038, z],
            [x - BACK, y - 0.038, z],
            [x + FRONT, y - 0.038, z],
        ]
    )
    forces = np.array([20.0, 0.0, 20.0, 0.0])  # (heel, toe, heel, toe)
    assert memory.observe(21.4, "swing", corners, forces, np.full(4, TREAD))
    assert memory.edge == pytest.approx(EDGE) and memory.side == -1.0
    assert memory.top == pytest.approx(TREAD + TOUCH)
    return memory


#: The swing hip as the riser was felt (sim, traced): behind the stance foot at the
#: tread's near end (far), or over the stance foot after a step along the tread (near).
FAR_HIP = np.array([-0.644, -0.005, 0.30])
NEAR_HIP = np.array([-0.73, -0.005, 0.30])


def _reach(hip: np.ndarray) -> tuple[np.ndarray, float, float, float]:
    return hip, 0.07, ANKLE, LEG


def test_a_riser_beyond_the_leg_s_reach_is_not_stepped_over() -> None:
    """The foothold over the riser is its toe 4 cm beyond it, -0.8 - 0.04 - 0.1503 m, its
    ankle at the touched height (L6 above -0.188 m). From FAR_HIP that ankle is
    sqrt(0.346^2 + 0.075^2 + 0.401^2) = 0.535 m away, 1.09 of the leg (> 1.035): the
    swing ends with its heel margin / 2 short of the riser, -0.8 + 0.0503 + 0.02 m, no
    crossing. From NEAR_HIP it is 0.484 m, 0.99 of the leg: the step over."""
    over = EDGE - 0.04 - FRONT
    ankle = np.array([over, 0.07, TREAD + TOUCH + ANKLE])
    assert np.linalg.norm(ankle - FAR_HIP) / LEG == pytest.approx(1.092, abs=0.002)
    assert np.linalg.norm(ankle - NEAR_HIP) / LEG == pytest.approx(0.988, abs=0.002)
    far = _heel_touch(1.035)
    x, crossing = far.foothold(-0.95, -0.74, "swing", -1.0, BACK, FRONT, _reach(FAR_HIP))
    assert not crossing and x == pytest.approx(EDGE + BACK + 0.02, abs=1e-12)
    near = _heel_touch(1.035)
    x, crossing = near.foothold(-0.95, -0.74, "swing", -1.0, BACK, FRONT, _reach(NEAR_HIP))
    assert crossing and x == pytest.approx(over, abs=1e-12)


def test_the_reach_is_decided_once_and_a_known_edge_is_crossed() -> None:
    """The decision is latched for the swing that felt the riser (the hip coming nearer
    later does not send a foot held short over the riser, nor back); the next swing,
    the edge known, crosses it whatever the reach; a new edge decides again."""
    memory = _heel_touch(1.035)
    assert not memory.foothold(-0.95, -0.74, "swing", -1.0, BACK, FRONT, _reach(FAR_HIP))[1]
    assert not memory.foothold(-0.95, -0.74, "swing", -1.0, BACK, FRONT, _reach(NEAR_HIP))[1]
    x, crossing = memory.foothold(-0.95, -0.69, "next", -1.0, BACK, FRONT, _reach(FAR_HIP))
    assert crossing and x == pytest.approx(EDGE - 0.04 - FRONT, abs=1e-12)
    memory = _heel_touch(1.035)
    assert memory.foothold(-0.95, -0.74, "swing", -1.0, BACK, FRONT, _reach(NEAR_HIP))[1]


def test_without_over_reach_every_riser_felt_is_stepped_over() -> None:
    """Default None: the far hip's riser is stepped over as before (``STAIRS_OVER``)."""
    memory = _heel_touch(None)
    x, crossing = memory.foothold(-0.95, -0.74, "swing", -1.0, BACK, FRONT, _reach(FAR_HIP))
    assert crossing and x == pytest.approx(EDGE - 0.04 - FRONT, abs=1e-12)
    memory = _heel_touch(None)  # and with no reach given
    assert memory.foothold(-0.95, -0.74, "swing", -1.0, BACK, FRONT)[1]


def test_stairs_back_up2_keys_and_bad_input() -> None:
    """The dict's keys reach the controller; ``backward-hold`` keeps the defaults; bad
    values and ``over_reach`` without ``step_over`` are named."""
    c = with_overrides(
        scenario("backward-hold"), {**STAIRS_EDGES, **STAIRS_RISER_WAIT, **STAIRS_BACK_UP2}
    ).controller
    assert c.ground.edges.over_reach == pytest.approx(1.035)
    assert c.ground.edges.crossing_x_gain == pytest.approx(1.0)
    assert c.ground.edges.tread_band == pytest.approx(0.045)
    assert c.gait_clock.max_lead == pytest.approx(-0.07)
    assert c.gait_clock.double_max_lead == pytest.approx(-0.07)
    assert scenario("backward-hold").controller.ground.edges.over_reach is None
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="over_reach"):
            EdgeParams(step_over=True, over_reach=bad)
    with pytest.raises(ValueError, match="over_reach needs ground.edges.step_over"):
        EdgeParams(over_reach=1.0)


def _corners(q: np.ndarray) -> np.ndarray:
    """The 8 sole corners (right 1..4, left 1..4), world [m], at configuration q."""
    model = RobotModel()
    model.update(q, np.zeros(model.model.nv))
    return model.corner_in_world.copy()


@pytest.mark.slow
@pytest.mark.parametrize("over_reach", [False, True])
def test_backward_up_a_foot_stands_wholly_on_the_second_tread(over_reach) -> None:
    """28.5 s of ``backward-hold`` up 5 x 5 cm stairs on sim (risers at x = -0.5, -0.8 m,
    treads at z = -0.20, -0.15 m) with ``riser-drop``'s dicts and ``STAIRS_BACK_UP2``.
    With ``over_reach`` the left foot, which felt the second riser from the tread's near
    end, stepped along the tread; the right crossed from there: in the double support at
    28.5 s the right sole stands wholly on the second tread and the left on the first.
    Without it (measured) the left stepped over from 0.30 m behind its foothold and
    stands across the second edge, corners on both treads."""
    overrides = {
        **stairs(-0.05, edge=-1.7),
        "run.duration": "28.5",
        **STAIRS_EDGES,
        **STAIRS_RISER_WAIT,
        **STAIRS_DROP,
        **STAIRS_BACKWARD,
        **STAIRS_BACK_UP2,
    }
    if not over_reach:
        overrides["controller.ground.edges.over_reach"] = "none"
    result = with_overrides(scenario("backward-hold"), overrides).execute()
    corners = _corners(result.log["q"][-1])
    right, left = corners[0:4], corners[4:8]
    if over_reach:
        assert result.ok, result.message
        np.testing.assert_allclose(right[:, 2], -0.15, atol=0.004)
        assert (right[:, 0] < EDGE).all(), right[:, 0]
        np.testing.assert_allclose(left[:, 2], -0.20, atol=0.004)
        assert ((left[:, 0] > EDGE) & (left[:, 0] < -0.5)).all(), left[:, 0]
    else:
        assert (left[:, 0] < EDGE).any() and (left[:, 0] > EDGE).any(), left[:, 0]
