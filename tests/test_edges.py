"""Terrain beyond the ground plane (issue 12): the ground ahead, edge planes, stair edges.

Closed forms: the highest ground over a swing's path on a plane; the swing lift raised by
the rise ahead, at the bound's equilibrium; a sole straddling a stair edge (its fitted
ramp atan(rise / length) rejected for the level of its upper corners, a real slope
kept); footholds moved clear of an edge; the edge memory against constructed contact
patterns. The defaults are off in every preset; one closed-loop walk backward up 5 deg
(slow: 12 s).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hybrid_walk.controller import ControllerParams
from hybrid_walk.edges import EdgeMemory, EdgeParams, clear_of_edge
from hybrid_walk.ground import GroundEstimate, GroundParams
from hybrid_walk.metrics import walk_figures
from hybrid_walk.model import RobotModel
from hybrid_walk.posture import stand_configuration
from hybrid_walk.references import WalkReference
from hybrid_walk.scenarios import (
    ROBUST_SLOPE,
    SCENARIOS,
    STAIRS_CLOCK,
    STAIRS_CROSS,
    STAIRS_DOWN,
    STAIRS_DROP,
    STAIRS_EDGES,
    STAIRS_RISER,
    STAIRS_RISER_WAIT,
    STAIRS_TOE,
    STAIRS_WAIT,
    scenario,
    stairs,
    with_overrides,
)
from hybrid_walk.swing import HybridSwing, SwingState

BACK, FRONT = 0.0503, 0.1503  # Mari-2's sole: heel and toe corners from its centre [m]


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


def _sole(x: float, y: float, heel_z: float, toe_z: float) -> np.ndarray:
    """Four corners (heel, toe, heel, toe) of a sole centred at (x, y), as Mari-2's."""
    return np.array(
        [
            [x - BACK, y + 0.038, heel_z],
            [x + FRONT, y + 0.038, toe_z],
            [x - BACK, y - 0.038, heel_z],
            [x + FRONT, y - 0.038, toe_z],
        ]
    )


def _load_right(ground: GroundEstimate, right: np.ndarray, support=("r",)) -> None:
    """``ground`` updated with the right sole's corners ``right`` loaded (50 N each), the
    left sole far above and unloaded."""
    left = _sole(0.3, 0.085, 1.0, 1.0)  # far above: not loaded
    forces = np.r_[np.full(4, 50.0), np.zeros(4)]
    ground.update(0.0, support, np.vstack((right, left)), forces, np.zeros(2))


def _stand(ground: GroundEstimate, z0: float, slope: float, support=("r",)) -> None:
    """The right sole on the plane z = z0 + slope x (centred at x = 0), loaded."""
    _load_right(ground, _sole(0.0, -0.085, z0 - slope * BACK, z0 + slope * FRONT), support)


def test_height_ahead_is_the_highest_end_of_the_path() -> None:
    ground = GroundEstimate(GroundParams(enabled=True, ahead=True))
    slope = -math.tan(math.radians(5.0))  # rising toward -x: walking backward, uphill
    _stand(ground, 0.02, slope)
    x, dx = -0.1, -0.24
    up = ground.height_ahead(x, 0.0, dx, 0.0)  # backward, uphill: the ground at the target
    assert up == pytest.approx(0.02 + slope * (x + dx), abs=1e-12)
    down = ground.height_ahead(x, 0.0, -dx, 0.0)  # forward, downhill: the ground under it
    assert down == pytest.approx(0.02 + slope * x, abs=1e-12)
    assert up - down == pytest.approx(slope * dx, abs=1e-12)  # tan(5 deg) 0.24 m: 2.1 cm


def test_swing_lift_rises_with_the_ground_ahead(robot) -> None:
    """A sole at rest max_height above the ground at its target, uphill: g_z = g (and the
    damper on the target's climb);
    above the ground under it alone, the bound would pull it down, g - k (rise ahead)."""
    q = stand_configuration(robot)
    q[robot.joint_q_index("l_knee")] -= 0.3
    q[robot.joint_q_index("l_hip_pitch")] += 0.15
    robot.update(q, np.zeros(robot.model.nv))
    sole = robot.sole_in_world[1]
    law = HybridSwing(max_height=0.04, gz_high=50.0)  # (7.10)'s lift far above the bound
    target = WalkReference()(0.1)
    probe = SwingState("l", 0.1, 0.0, True, target, 1.0, 0.0, 5e-4, {})
    p_ref, p_ref_dot = law.foot_reference(robot, probe)
    slope = -0.15 if p_ref[0] < sole[0] else 0.15  # rising toward the target
    rise = slope * (p_ref[0] - sole[0])
    assert rise > 0.004
    gravity = robot.robot.gravity
    # Above the ground at the target, the height's rate is z' - s x'_target: the target
    # moves with the trunk reference (6 cm/s), so the bound's damper adds c s x'_target.
    moving = law.height_damping * slope * p_ref_dot[0]
    assert abs(moving) > 0.05
    cases = ((True, gravity + moving), (False, gravity - law.height_stiffness * rise))
    for ahead, expected in cases:
        ground = GroundEstimate(GroundParams(enabled=True, ahead=ahead))
        # The plane 4 cm + rise below the sole under it, so 4 cm below it at the target.
        z0 = sole[2] - 0.04 - rise - slope * sole[0]
        _stand(ground, z0, slope)
        assert ground.foot_height("r", 0.0, 0.0) == pytest.approx(z0, abs=1e-12)
        state = dataclasses.replace(probe, ground=ground, memory={})
        # The target's z is on the plane: the rise ahead seen from the sole.
        p, _ = law.foot_reference(robot, state)
        assert p[2] - ground.height(sole[0], sole[1]) == pytest.approx(rise, abs=1e-12)
        assert law.gravity(robot, state)[2] == pytest.approx(expected, abs=1e-9)


def test_edge_plane_rejects_a_straddled_sole() -> None:
    """Toe on a 5 cm tread, heel on the one below: the fit reads atan(0.05 / 0.2) = 14 deg;
    with max_slope it is the level of the upper corners. A 5 deg slope is kept."""
    forces = np.r_[np.full(4, 50.0), np.zeros(4)]
    far = _sole(0.3, 0.085, 1.0, 1.0)
    straddle = np.vstack((_sole(0.0, -0.085, 0.0, 0.05), far))
    plain = GroundEstimate(GroundParams(enabled=True))
    plain.update(0.0, ("r",), straddle, forces, np.zeros(2))
    assert plain.gradient()[0] == pytest.approx(0.05 / (BACK + FRONT), abs=1e-12)
    assert math.degrees(math.atan(plain.gradient()[0])) == pytest.approx(14.0, abs=0.1)
    edge = GroundEstimate(GroundParams(enabled=True, max_slope=10.0))
    edge.update(0.0, ("r",), straddle, forces, np.zeros(2))
    np.testing.assert_array_equal(edge.gradient(), [0.0, 0.0])
    assert edge.foot_height("r", 0.7, -0.3) == pytest.approx(0.05, abs=1e-15)
    t5 = math.tan(math.radians(5.0))
    slope = np.vstack((_sole(0.0, -0.085, -t5 * BACK, t5 * FRONT), far))
    edge.update(0.1, ("r",), slope, forces, np.zeros(2))
    assert edge.gradient()[0] == pytest.approx(t5, abs=1e-12)


def test_footholds_move_clear_of_an_edge() -> None:
    edge, m = 0.5, 0.04
    # Straddling: the heel moves beyond the edge walking forward, the toe before it backward.
    assert clear_of_edge(0.45, edge, BACK, FRONT, m, 1.0) == pytest.approx(edge + m + BACK)
    assert clear_of_edge(0.45, edge, BACK, FRONT, m, -1.0) == pytest.approx(edge - m - FRONT)
    # Within the margin counts as straddling; clear of it, the target stays.
    assert clear_of_edge(edge - FRONT - 0.01, edge, BACK, FRONT, m, 1.0) > edge + BACK
    assert clear_of_edge(edge - FRONT - m, edge, BACK, FRONT, m, 1.0) == edge - FRONT - m
    assert clear_of_edge(edge + BACK + m, edge, BACK, FRONT, m, -1.0) == edge + BACK + m
    for x in np.linspace(0.2, 0.8, 61):
        moved = clear_of_edge(float(x), edge, BACK, FRONT, m, 1.0)
        assert moved + FRONT <= edge - m + 1e-12 or moved - BACK >= edge + m - 1e-12
        assert moved >= x  # forward: never a shorter step


def test_edge_memory_takes_the_first_touch_above_the_support() -> None:
    memory = EdgeMemory(EdgeParams(enabled=True))
    ground = np.zeros(4)
    # Toe corners against a riser 3 cm up, sensing friction downward (negative z force).
    toe_at_riser = _sole(0.35, 0.085, 0.03, 0.03)
    forces = np.array([0.0, -20.0, 0.0, -8.0])
    # At the support's level (a scuff) or unloaded: no edge.
    assert not memory.observe(1.0, 1.0, _sole(0.35, 0.085, 0.005, 0.005), forces, ground)
    assert not memory.observe(1.0, 1.0, toe_at_riser, np.zeros(4), ground)
    assert memory.edge is None and memory.floor(1.0) is None
    assert memory.observe(1.1, 1.0, toe_at_riser, forces, ground)
    assert memory.edge == pytest.approx(0.35 + FRONT)
    assert memory.side == 1.0 and memory.rise == pytest.approx(0.03)
    assert memory.floor(memory.edge + 0.01) == pytest.approx(0.03)
    assert memory.floor(memory.edge - 0.01) is None
    # A later touch in the same swing (the tread beyond) does not move it; a new swing does.
    beyond = _sole(0.6, 0.085, 0.05, 0.05)
    assert not memory.observe(1.2, 1.0, beyond, np.full(4, 30.0), ground)
    assert memory.edge == pytest.approx(0.35 + FRONT)
    assert memory.observe(3.0, 2.9, beyond, np.full(4, 30.0), ground)
    assert memory.edge == pytest.approx(0.6 + (FRONT - BACK) / 2)
    # The swing target: clear of the edge, and a swing that felt it in flight stops short.
    assert memory.foothold(0.3, 0.1, 4.0, 1.0, BACK, FRONT) == (0.3, False)  # before it
    assert memory.foothold(0.9, 0.3, 4.0, 1.0, BACK, FRONT) == (0.9, True)  # across it
    assert memory.foothold(0.55, 0.3, 4.0, -1.0, BACK, FRONT) == (0.55, False)  # backward
    x, crossing = memory.foothold(memory.edge, 0.3, 4.0, 1.0, BACK, FRONT)
    assert crossing and x - BACK == pytest.approx(memory.edge + memory.params.margin)
    x, crossing = memory.foothold(memory.edge, 0.3, 2.9, 1.0, BACK, FRONT)
    assert not crossing and x + FRONT == pytest.approx(memory.edge - memory.params.margin / 2)


def test_a_landing_on_the_known_tread_is_not_a_new_edge() -> None:
    """``tread_band``: the toe landing 2 cm above the riser's touch, beyond the known edge,
    is that tread (its height learned); a touch 4 cm above it, or anywhere without the
    band, is a new edge at the toe."""
    ground = np.zeros(4)
    toe_at_riser = _sole(0.35, 0.085, 0.03, 0.03)
    friction = np.array([0.0, -20.0, 0.0, -8.0])
    landing = _sole(0.6, 0.085, 0.07, 0.05)  # toe first on the tread, 2 cm above 0.03
    toe = np.array([0.0, 30.0, 0.0, 30.0])
    for band, new_edge in ((0.0, True), (0.03, False)):
        memory = EdgeMemory(EdgeParams(enabled=True, tread_band=band))
        assert memory.observe(1.1, 1.0, toe_at_riser, friction, ground)
        assert memory.observe(3.0, 2.9, landing, toe, ground) is new_edge
        if new_edge:
            assert memory.edge == pytest.approx(0.6 + FRONT)
        else:
            assert memory.edge == pytest.approx(0.35 + FRONT) and memory.top == pytest.approx(0.05)
    higher = _sole(0.6, 0.085, 0.09, 0.09)  # 6 cm above the riser's touch: a riser beyond
    assert memory.observe(5.0, 4.9, higher, np.full(4, 30.0), ground)


@pytest.mark.parametrize("trunk_ground, expected", [("mean", 0.025), ("lowest", 0.0)])
def test_trunk_ground_of_feet_on_two_treads(trunk_ground: str, expected: float) -> None:
    """Right sole on the floor, left on a 5 cm tread, both loaded: the trunk's ground is
    their planes' mean (2.5 cm) or the lower one (0); the low-pass's origin, then after
    10 time constants within e^-10 of it."""
    ground = GroundEstimate(GroundParams(enabled=True, trunk_ground=trunk_ground))
    feet = np.vstack((_sole(0.0, -0.085, 0.0, 0.0), _sole(0.3, 0.085, 0.05, 0.05)))
    forces = np.full(8, 50.0)
    for k in range(51):
        ground.update(0.1 * k, ("r", "l"), feet, forces, np.array([0.15, 0.0]))
    assert ground.filtered == pytest.approx(expected, abs=1e-6)
    with pytest.raises(ValueError, match="trunk_ground"):
        GroundParams(trunk_ground="highest")


def test_new_terrain_parameters_are_off_but_in_the_hold_presets() -> None:
    """Off by default and everywhere but ``-hold`` (``ROBUST_SLOPE``); the edges nowhere."""
    assert not GroundParams().ahead and GroundParams().max_slope is None
    assert not GroundParams().edges.enabled
    for s in SCENARIOS.values():
        g = s.controller.ground
        assert g.ahead == s.name.endswith("-hold"), s.name
        assert g.max_slope is None and not g.edges.enabled, s.name
        controller, _ = dataclasses.replace(s, plant="sim").build()
        assert controller.ground is None or controller.ground.edges is None


def test_bad_terrain_parameters_are_named() -> None:
    with pytest.raises(ValueError, match="max_slope"):
        GroundParams(max_slope=95.0)
    with pytest.raises(ValueError, match="ahead_stiffness"):
        GroundParams(ahead_stiffness=-1.0)
    with pytest.raises(ValueError, match="margin"):
        EdgeParams(margin=float("nan"))


@pytest.mark.slow
def test_walk_backward_up_5_deg_lifts_clear_of_the_ground_ahead() -> None:
    """12 s backward up 5 deg: with ROBUST_SLOPE every step clean and standing, where
    backward-hold falls at about 10 s (its foot clears the rising ground by 1.2 cm)."""
    s = with_overrides(
        scenario("backward-hold"),
        {"terrain.kind": "slope", "terrain.angle": "-5", "run.duration": "12", **ROBUST_SLOPE},
    )
    result = s.execute()
    assert result.ok
    f = walk_figures(result.log, s.direction)
    assert f.touchdowns >= 5 and f.clean_steps == f.touchdowns
    assert min(step.apex for step in f.steps if step.touchdown) > 0.015


@pytest.mark.parametrize("from_support", [False, True])
def test_a_riser_met_above_the_tread_the_foot_stands_on_is_a_new_edge(from_support) -> None:
    """Going up: the first riser felt at x = 0.5 m (its top 5 cm), the stance foot then on
    that tread. The next swing's toe meets the second riser 3.1 cm above the tread, at
    8.1 cm: within the tread band (5 + 3 cm) of the known top, it read as the landing on
    the tread; with ``tread_from_support`` the support's plane (5 cm, not below the known
    top) tells that it is a riser 3.1 cm above the stance tread. A landing from the lower
    tread (support at 0) stays a landing either way."""
    params = EdgeParams(enabled=True, tread_band=0.03, tread_from_support=from_support)
    memory = EdgeMemory(params)
    riser = np.array([0.0, -20.0, 0.0, -8.0])
    assert memory.observe(1.0, 0.9, _sole(0.35, 0.085, 0.03, 0.05), riser, np.zeros(4))
    assert memory.edge == pytest.approx(0.35 + FRONT)
    # The landing on the tread beyond, from the floor: its height learned, not an edge.
    landing = _sole(0.6, 0.085, 0.05, 0.05)
    assert not memory.observe(3.0, 2.9, landing, np.full(4, 30.0), np.zeros(4))
    assert memory.edge == pytest.approx(0.35 + FRONT) and memory.top == pytest.approx(0.05)
    # Standing on that tread (support plane 5 cm), the toe against the next riser.
    toe = _sole(0.65, 0.085, 0.076, 0.076)
    assert memory.observe(5.0, 4.9, toe, riser, np.full(4, 0.05)) is from_support
    if from_support:
        assert memory.edge == pytest.approx(0.65 + FRONT)
        assert memory.rise == pytest.approx(0.026) and memory.side == 1.0
    else:
        assert memory.edge == pytest.approx(0.35 + FRONT)


def test_clearance_lift_is_the_bound_spring_two_sided(robot) -> None:
    """A sole 2 cm above level ground in (7.10)'s hold, at rest: with ``clearance_lift``
    g_z = g + k (c - 0.02), the bound's spring (above (7.10)'s g_z_high = 12 for c = 7
    cm: 9.8 + 100 0.05 = 14.8); without, min(12, that) = 12; after the hold the
    landing law's, the same both ways."""
    q = stand_configuration(robot)
    robot.update(q, np.zeros(robot.model.nv))
    law = HybridSwing(max_height=0.04, landing="profile")
    target = WalkReference()(0.1)
    values = {}
    for lift in (False, True):
        ground = GroundEstimate(
            GroundParams(enabled=True, step_clearance=0.07, clearance_lift=lift)
        )
        z0 = robot.sole_in_world[1, 2] - 0.02  # the left sole 2 cm above the plane
        _stand(ground, z0, 0.0)
        for t, key in ((0.2, "hold"), (0.6, "after")):
            state = SwingState("l", t, 0.0, True, target, 1.0, 0.0, 5e-4, {}, ground=ground)
            values[lift, key] = law.gravity(robot, state)[2]
    g, k = robot.robot.gravity, law.height_stiffness
    assert values[True, "hold"] == pytest.approx(g + k * 0.05, abs=1e-9)
    assert values[False, "hold"] == pytest.approx(law.gz_high, abs=1e-12)
    assert values[True, "after"] == pytest.approx(values[False, "after"], abs=1e-12)


def test_clearance_lift_keeps_the_spring_on_the_rise_ahead(robot) -> None:
    """Up a 5 deg slope with ``ahead`` and ``clearance_lift``, in (7.10)'s hold: the
    two-sided bound spring and the spring on the rise ahead add, g_z(k_a) - g_z(0) =
    k_a (g_target - g_under), the ground at the swing target and under the sole."""
    q = stand_configuration(robot)
    robot.update(q, np.zeros(robot.model.nv))
    law = HybridSwing(max_height=0.04, landing="profile")
    target = WalkReference()(2.0)  # a step of ~7 cm (the clearance's share off)
    slope = math.tan(math.radians(5.0))
    gz = {}
    for stiffness in (0.0, 200.0):
        params = GroundParams(
            enabled=True,
            step_clearance=0.07,
            clearance_lift=True,
            clearance_share=False,
            ahead=True,
            ahead_stiffness=stiffness,
        )
        ground = GroundEstimate(params)
        _stand(ground, float(robot.sole_in_world[0, 2]), slope)
        state = SwingState("l", 2.2, 2.0, True, target, 1.0, 2.0, 5e-4, {}, ground=ground)
        gz[stiffness] = law.gravity(robot, state)[2]
    x, y = robot.sole_in_world[1, 0:2].tolist()
    aim = law.foot_reference(robot, state)[0]
    rise = ground.height(float(aim[0]), float(aim[1])) - ground.height(x, y)
    assert rise > 1e-3  # the target up the slope, ahead of the sole
    assert gz[200.0] - gz[0.0] == pytest.approx(200.0 * rise, abs=1e-9)


def _standing_swing(robot):
    """Mari-2 standing, the hybrid law and the reference at 2 s: (law, target, the left
    sole's lift-off x, (6.1)'s own x = x_ref + offset + d) [m], the two 5 cm or more apart."""
    q = stand_configuration(robot)
    robot.update(q, np.zeros(robot.model.nv))
    law = HybridSwing()
    target = WalkReference()(2.0)
    lift_x = float(robot.sole_in_world[1, 0])
    nominal = float(target.position[0]) + law.foot_x_offset + law.lead
    assert abs(nominal - lift_x) > 0.05  # the reference has moved on: a real step
    return law, target, lift_x, nominal


@pytest.mark.parametrize("share", [True, False])
def test_clearance_share_holds_the_step_until_the_foot_rises(robot, share) -> None:
    """A sole resting on the ground (rise 0) at the start of its swing: with the share
    (default) (6.1)'s target x stays at the lift-off x; without it, it is (6.1)'s own
    x = x_ref + offset + d, the same as with no clearance at all."""
    law, target, lift_x, nominal = _standing_swing(robot)
    ground = GroundEstimate(GroundParams(enabled=True, step_clearance=0.07, clearance_share=share))
    _stand(ground, float(robot.sole_in_world[1, 2]), 0.0)
    state = SwingState("l", 2.0, 2.0, True, target, 1.0, 0.0, 5e-4, {}, ground=ground)
    x = law.foot_reference(robot, state)[0][0]
    assert x == pytest.approx(lift_x if share else nominal, abs=1e-12)


def test_reanchoring_moves_the_offset_at_its_rate_limit() -> None:
    """A pending 5 cm share: each tick of dt moves the reference's x offset by
    reanchor_rate dt (1 cm in 0.1 s at 0.1 m/s) until none is left, never past it."""
    s = with_overrides(
        scenario("forward-hold"),
        {**STAIRS_EDGES, "controller.ground.edges.reanchor": "1"},
    )
    controller, _ = dataclasses.replace(s, plant="sim").build()
    adjuster = controller.step_adjuster
    start = adjuster.offset.copy()
    controller._edge_pending = 0.05
    controller._reanchor_step(0.1)
    assert adjuster.offset[0] - start[0] == pytest.approx(0.01, abs=1e-15)
    assert controller._edge_pending == pytest.approx(0.04, abs=1e-15)
    for _ in range(10):
        controller._reanchor_step(0.1)
    assert adjuster.offset[0] - start[0] == pytest.approx(0.05, abs=1e-15)
    assert controller._edge_pending == 0.0 and adjuster.offset[1] == start[1]
    with pytest.raises(ValueError, match="reanchor_rate"):
        EdgeParams(reanchor_rate=-1.0)


def test_reanchoring_needs_a_rate_and_the_step_adjustment() -> None:
    with pytest.raises(ValueError, match="reanchor_rate > 0"):
        EdgeParams(reanchor=1.0, reanchor_rate=0.0)
    EdgeParams(reanchor=0.0, reanchor_rate=0.0)  # off: any rate
    edges = GroundParams(enabled=True, edges=EdgeParams(enabled=True, reanchor=1.0))
    with pytest.raises(ValueError, match="edges.reanchor > 0 needs controller.step_adjustment"):
        ControllerParams(ground=edges)


@pytest.mark.parametrize("keep", [False, True])
def test_a_crossing_that_passed_the_edge_stays_passed(robot, keep) -> None:
    """A crossing swing already descending over the tread (its descent's start known)
    with its heel drifted back to 1 cm beyond the edge, inside the half margin, low over
    the support: without ``keep_passed`` the target goes back short of the edge (toe
    ``margin`` / 2 before it, :meth:`EdgeMemory.short_of`); with it, it stays the
    foothold beyond the edge (:meth:`EdgeMemory.foothold`)."""
    q = stand_configuration(robot)
    robot.update(q, np.zeros(robot.model.nv))
    law = HybridSwing()
    target = WalkReference()(2.0)
    x_sole = float(robot.sole_in_world[1, 0])
    edge = x_sole - BACK - 0.01  # the heel 1 cm beyond it: not passed by margin / 2 = 2 cm
    params = GroundParams(
        enabled=True,
        step_clearance=0.07,
        edges=EdgeParams(enabled=True, keep_passed=keep),
    )
    ground = GroundEstimate(params)
    _stand(ground, float(robot.sole_in_world[1, 2]), 0.0)  # the sole at the support's height
    memory = ground.edges
    memory.edge, memory.side, memory.top, memory.swing = edge, 1.0, 0.05, "an earlier swing"
    assert not memory.passed(x_sole, BACK, FRONT)
    lift_x = edge - FRONT - 0.05  # lifted with its toe 5 cm before the edge: a crossing
    state_memory = {"clearance_l": [2.0, lift_x, 1.0], "edge_l": [2.0, True, 2.4]}
    state = SwingState("l", 2.5, 2.0, True, target, 1.0, 0.0, 5e-4, state_memory, ground=ground)
    x = law.foot_reference(robot, state)[0][0]
    nominal = law.clock_foot_x(float(target.position[0]), 1.0)
    beyond, crossing = memory.foothold(nominal, lift_x, 2.0, 1.0, BACK, FRONT)
    assert crossing and beyond - BACK >= edge + memory.params.margin - 1e-12
    expected = beyond if keep else edge - FRONT - 0.5 * memory.params.margin
    assert x == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize(
    ("heel", "toe", "forward", "backward"),
    [
        (0.0, -0.05, True, False),  # toe on the lower tread: the ground falls away at +x
        (-0.05, 0.0, False, True),  # heel on the lower tread: it falls away at -x
        (0.0, -0.01, False, False),  # a 2.9 deg slope, below max_slope: no edge
    ],
)
def test_a_sole_across_an_edge_tells_where_the_ground_falls(heel, toe, forward, backward):
    """A loaded sole with its heel and toe corners on two levels 5 cm apart fits a ramp of
    atan(0.05 / 0.2) = 14 deg > max_slope: an edge, whose lower level lies on the side of
    the lower corners; a real slope of 1 cm over the sole is none."""
    ground = GroundEstimate(GroundParams(enabled=True, max_slope=10.0))
    right = _sole(0.0, -0.085, heel, toe)
    _load_right(ground, right)
    assert ground.falls_ahead("r", 1.0) is forward
    assert ground.falls_ahead("r", -1.0) is backward
    assert not ground.falls_ahead("l", 1.0) and not ground.falls_ahead("l", -1.0)


@pytest.mark.parametrize("share_down", [False, True])
def test_no_wait_for_the_rise_from_a_foot_across_a_step_down(robot, share_down) -> None:
    """The stance (right) foot across an edge, its toe 5 cm lower (a step down ahead),
    the left sole resting on the edge plane (its rise 0): without ``share_down`` (6.1)'s
    target x stays at the lift-off x; with it, it is (6.1)'s own, x_ref + offset + d."""
    law, target, lift_x, nominal = _standing_swing(robot)
    params = GroundParams(enabled=True, step_clearance=0.07, max_slope=10.0, share_down=share_down)
    ground = GroundEstimate(params)
    z = float(robot.sole_in_world[1, 2])  # the edge plane: level at the highest corner
    right = _sole(0.0, -0.085, z, z - 0.05)
    _load_right(ground, right)
    assert ground.height(lift_x, 0.085) == pytest.approx(z, abs=1e-12)
    state = SwingState("l", 2.0, 2.0, True, target, 1.0, 0.0, 5e-4, {}, ground=ground)
    x = law.foot_reference(robot, state)[0][0]
    assert x == pytest.approx(nominal if share_down else lift_x, abs=1e-12)
    if share_down:
        with pytest.raises(ValueError, match="share_down needs ground.max_slope"):
            dataclasses.replace(params, max_slope=None)


@pytest.mark.slow
@pytest.mark.parametrize("share_down", [False, True])
def test_forward_down_the_first_edge_steps_onto_the_lower_tread(share_down) -> None:
    """16 s forward-hold down 5 x 5 cm stairs (first edge x = 0.5 m) with the STAIRS_*
    fixes: the left foot stands across the first edge (its toe lower) by 14.3 s; the
    right foot's next step, from the upper tread, with ``STAIRS_DOWN`` lands with its
    heel beyond the edge (the sole wholly on the lower tread, 5 cm down); without it,
    it stops with its heel on the upper tread, short of the edge (measured: 0.417 m)."""
    overrides = {
        "terrain.kind": "stairs",
        "terrain.height": "-0.05",
        "terrain.edge": "0.5",
        "terrain.tread": "0.3",
        "terrain.count": "5",
        "run.min_trunk_height": "0.05",
        "run.duration": "16",
        **STAIRS_EDGES,
        **STAIRS_CLOCK,
        **STAIRS_RISER,
        **STAIRS_CROSS,
        **(STAIRS_DOWN if share_down else {}),
    }
    result = with_overrides(scenario("forward-hold"), overrides).execute()
    assert result.ok
    log = result.log
    t, sole = log["t"], log["sole_pos"]
    straddle = sole[np.searchsorted(t, 14.3), 1, 0]  # the left foot across the edge
    assert straddle - BACK < 0.5 < straddle + FRONT
    heel = float(sole[-1, 0, 0]) - BACK  # the right heel at the end
    if share_down:
        assert heel > 0.5
    else:
        assert heel < 0.5


@pytest.mark.parametrize("step_over", [False, True])
def test_a_riser_felt_in_the_swing_is_stepped_over(step_over) -> None:
    """A level sole 3 cm up whose toe corners meet a riser at x = 0.5 m (loaded 20 N)
    marks the edge there; the same swing's target, (6.1)'s 0.45 m (its sole across the
    edge): without ``step_over`` the toe margin / 2 short of the edge, 0.5 - 0.1503 -
    0.02 m, no crossing; with it the heel margin beyond it, 0.5 + 0.04 + 0.0503 m, a
    crossing (its descent then waits until the sole has passed)."""
    memory = EdgeMemory(EdgeParams(enabled=True, step_over=step_over))
    centre = 0.5 - FRONT  # the toe corners at the riser
    forces = np.array([0.0, 20.0, 0.0, 20.0])  # (heel, toe, heel, toe)
    assert memory.observe(9.3, "swing", _sole(centre, 0.085, 0.03, 0.03), forces, np.zeros(4))
    assert memory.edge == pytest.approx(0.5) and memory.rise == pytest.approx(0.03)
    x, crossing = memory.foothold(0.45, 0.2, "swing", 1.0, BACK, FRONT)
    if step_over:
        assert crossing and x == pytest.approx(0.5 + 0.04 + BACK)
    else:
        assert not crossing and x == pytest.approx(0.5 - FRONT - 0.02)
    # Another swing, the edge known: a crossing either way (lifted before the edge).
    assert memory.foothold(0.45, 0.2, "next", 1.0, BACK, FRONT) == (
        pytest.approx(0.5 + 0.04 + BACK),
        True,
    )


def test_stairs_wait_sets_the_phase_logic_and_clock() -> None:
    """``STAIRS_WAIT``, ``STAIRS_TOE`` reach the controller's parameters (no key misspelt)."""
    s = with_overrides(scenario("forward-hold"), {**STAIRS_WAIT, **STAIRS_TOE})
    phase = s.controller.phase
    assert phase.support_x_margin == pytest.approx(0.02)
    assert phase.support_x_reach == pytest.approx(0.05)
    assert phase.support_x_requests
    assert s.controller.gait_clock.max_lead == pytest.approx(-0.01)
    assert scenario("forward-hold").controller.phase.support_x_margin is None  # HOLD's


@pytest.mark.slow
def test_forward_up_steps_onto_the_first_tread_with_the_legs_waiting() -> None:
    """12.5 s forward-hold up 5 x 5 cm stairs (first edge x = 0.5 m) with the STAIRS_*
    fixes, ``STAIRS_WAIT`` and ``STAIRS_TOE``: the right foot steps over the first riser and stands
    wholly on the first tread (heel beyond the edge, sole 5 cm up); without
    them the walk falls sideways at 11.2 s (measured), the reference held at
    the stance toe through the long swing over the riser."""
    overrides = {
        **stairs(0.05),
        "run.duration": "12.5",
        **STAIRS_EDGES,
        **STAIRS_RISER_WAIT,
        **STAIRS_TOE,
    }
    result = with_overrides(scenario("forward-hold"), overrides).execute()
    assert result.ok, result.message
    right = result.log["sole_pos"][-1, 0]
    assert right[0] - BACK > 0.5
    assert right[2] == pytest.approx(0.05, abs=0.005)


def _straddled(
    down_edges: bool, heel: float, toe: float, x: float = 0.425, direction: float = 1.0
) -> GroundEstimate:
    """A ground estimate (edge planes, edges, ``down_edges``, walking along ``direction``)
    after the right sole, centred at x, stood loaded with its heel corners at ``heel`` and
    its toe corners at ``toe``."""
    edges = EdgeParams(enabled=True, down_edges=down_edges)
    ground = GroundEstimate(GroundParams(enabled=True, max_slope=10.0, edges=edges))
    ground.edges.direction = direction
    _load_right(ground, _sole(x, -0.085, heel, toe))
    return ground


@pytest.mark.parametrize("down_edges", [False, True])
def test_a_sole_across_a_down_edge_bounds_it_and_moves_the_footholds(down_edges) -> None:
    """The right sole (centre x = 0.425 m) across a down edge, toe corners 5 cm lower: the
    edge lies before the toe corners, x = 0.425 + 0.1503. With ``down_edges`` a forward
    target across that bound (0.55 m) moves to bound + margin + heel span, a target short
    of it (toe margin before) stays, the ground beyond the bound is the lower level (-5
    cm) and before it the edge plane (0); a backward walk's targets are not moved. Off:
    nothing is kept, the target stays and the ground is the edge plane's."""
    ground = _straddled(down_edges, 0.0, -0.05)
    edges = ground.edges
    m = edges.params.margin
    bound = 0.425 + FRONT
    x, crossing = edges.foothold(0.55, 0.3, 1.0, 1.0, BACK, FRONT)
    assert not crossing
    assert edges.foothold(0.2, 0.1, 1.0, -1.0, BACK, FRONT)[0] == 0.2
    short = bound - m - FRONT
    assert edges.foothold(short, 0.1, 1.0, 1.0, BACK, FRONT)[0] == short
    assert ground.height(bound - 0.01, 0.085) == pytest.approx(0.0, abs=1e-15)
    if down_edges:
        assert edges.drop == pytest.approx(bound, abs=1e-12) and edges.drop_side == 1.0
        assert x == pytest.approx(bound + m + BACK, abs=1e-12)
        assert ground.height(bound + 0.01, 0.085) == pytest.approx(-0.05, abs=1e-12)
    else:
        assert edges.drop is None and x == 0.55
        assert ground.height(bound + 0.01, 0.085) == pytest.approx(0.0, abs=1e-15)


def test_a_down_edge_walking_backward_is_bounded_by_the_heel_corners() -> None:
    """Heel corners 5 cm lower (the ground falls at -x): the bound is the heel corners' x,
    0.425 - 0.0503; a backward target across it moves to bound - margin - toe span; a
    forward one stays; the level is -5 cm at x < bound. Walking forward the same sole
    stands across a riser met going up: no down edge is taken."""
    assert _straddled(True, -0.05, 0.0).edges.drop is None
    ground = _straddled(True, -0.05, 0.0, direction=-1.0)
    edges = ground.edges
    bound = 0.425 - BACK
    assert edges.drop == pytest.approx(bound, abs=1e-12) and edges.drop_side == -1.0
    x = edges.foothold(0.35, 0.5, 1.0, -1.0, BACK, FRONT)[0]
    assert x == pytest.approx(bound - edges.params.margin - FRONT, abs=1e-12)
    assert edges.foothold(0.35, 0.2, 1.0, 1.0, BACK, FRONT)[0] == 0.35
    assert ground.height(bound - 0.01, -0.085) == pytest.approx(-0.05, abs=1e-12)
    assert ground.edges.observe_drop(_sole(0.4, 0.0, 0.0, 0.0), 0.0) is False  # no ramp


def test_a_down_edge_taken_midway_between_its_bounds_is_latched() -> None:
    """``down_edge_at = middle``: the right sole (centre 0.425 m) across a down edge, toe
    corners 5 cm lower, the left sole loaded beside it on the upper level with its toe
    at 0.25 + 0.1503 m: the edge is taken midway between the right toe corners' x (far)
    and the left toe's (near, beyond the right heel corners); once the left foot lifts
    (unloaded) the near bound stays; the footholds clear it by ``down_margin``."""
    edges = EdgeParams(enabled=True, down_edges=True, down_edge_at="middle", down_margin=0.02)
    ground = GroundEstimate(GroundParams(enabled=True, max_slope=10.0, edges=edges))
    right, left = _sole(0.425, -0.085, 0.0, -0.05), _sole(0.25, 0.085, 0.0, 0.0)
    ground.update(0.0, ("r", "l"), np.vstack((right, left)), np.full(8, 50.0), np.zeros(2))
    expected = 0.5 * ((0.425 + FRONT) + (0.25 + FRONT))
    assert ground.edges.drop == pytest.approx(expected, abs=1e-12)
    lifted = np.vstack((right, _sole(0.3, 0.085, 0.05, 0.05)))
    ground.update(0.1, ("r",), lifted, np.r_[np.full(4, 50.0), np.zeros(4)], np.zeros(2))
    assert ground.edges.drop == pytest.approx(expected, abs=1e-12)
    x = ground.edges.foothold(0.5, 0.3, 1.0, 1.0, BACK, FRONT)[0]
    assert x == pytest.approx(expected + 0.02 + BACK, abs=1e-12)
    with pytest.raises(ValueError, match="down_edge_at"):
        EdgeParams(down_edge_at="near")
    with pytest.raises(ValueError, match="down_margin"):
        EdgeParams(down_margin=-0.01)
    for alone in ({"down_edge_at": "middle"}, {"down_margin": 0.02}):  # nothing to act on
        with pytest.raises(ValueError, match="need ground.edges.down_edges"):
            EdgeParams(enabled=True, **alone)


@pytest.mark.parametrize(("down_edges", "expected"), [(False, 0.0), (True, -0.05)])
def test_the_trunk_ground_of_a_foot_across_a_down_edge(down_edges, expected) -> None:
    """``trunk_ground = lowest``, the right sole standing across a down edge (toe corners 5
    cm lower): its edge plane is level at the upper corners (0); with ``down_edges`` the
    trunk's ground is the lower level the toe corners stand on; after 10 time constants
    of the low-pass within e^-10 of it."""
    edges = EdgeParams(enabled=True, down_edges=down_edges)
    params = GroundParams(enabled=True, max_slope=10.0, edges=edges, trunk_ground="lowest")
    ground = GroundEstimate(params)
    feet = np.vstack((_sole(0.0, -0.085, 0.0, -0.05), _sole(0.3, 0.085, 0.0, 0.0)))
    forces = np.full(8, 50.0)
    ground.update(0.0, ("r", "l"), feet, forces, np.array([0.15, 0.0]))  # the origin: 0
    for k in range(1, 52):
        ground.update(0.1 * k, ("r",), feet, forces, np.array([0.15, 0.0]))
    assert ground.filtered == pytest.approx(expected, abs=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("drop", [False, True])
def test_forward_down_the_foot_after_a_straddle_lands_beyond_the_edge(drop) -> None:
    """14.5 s forward-hold down 5 x 5 cm stairs (first edge x = 0.5 m) with the STAIRS_*
    fixes up to ``STAIRS_WAIT``: the right foot lands across the first edge at 11.1 s
    (toe 2.7 cm beyond it, measured); the left foot's step after it, with ``STAIRS_DROP``,
    lands wholly on the lower tread (heel beyond the edge, sole 5 cm down; measured: 1.7
    cm beyond at 14.1 s); without it,
    across the edge too (measured: heel 4.3 cm short)."""
    overrides = {
        **stairs(-0.05),
        "run.duration": "14.5",
        **STAIRS_EDGES,
        **STAIRS_RISER_WAIT,
        **(STAIRS_DROP if drop else {}),
    }
    result = with_overrides(scenario("forward-hold"), overrides).execute()
    assert result.ok, result.message
    log = result.log
    right = log["sole_pos"][np.searchsorted(log["t"], 11.3), 0, 0]
    assert right - BACK < 0.5 < right + FRONT  # the right foot across the edge
    left = log["sole_pos"][-1, 1]
    if drop:
        assert left[0] - BACK > 0.5
        assert left[2] == pytest.approx(-0.05, abs=0.005)
    else:
        assert left[0] - BACK < 0.5 < left[0] + FRONT
