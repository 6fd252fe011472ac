"""The ground estimate and the terrain-relative references (``controller.ground``, issue 12).

The estimate against the terrain's closed-form height and slope, from standing on a slope
in closed loop; its low-pass and the references it shifts (trunk, swing height bound, sole
attitude) against closed forms; the metrics' terrain against the plant's; the default off
in every preset; and one short closed-loop walk on a slope whose height above the ground
stays where the absolute reference would let it drift.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import sim
from hybrid_walk.controller import ControllerParams
from hybrid_walk.ground import GroundEstimate, GroundParams
from hybrid_walk.metrics import walk_figures
from hybrid_walk.model import RobotModel
from hybrid_walk.perturbations import TerrainParams, terrain_height
from hybrid_walk.posture import stand_configuration
from hybrid_walk.references import WalkReference
from hybrid_walk.runner import run
from hybrid_walk.scenarios import (
    ROBUST_TERRAIN,
    SCENARIOS,
    make_terrain,
    scenario,
    with_overrides,
)
from hybrid_walk.swing import HybridSwing, SwingState
from hybrid_walk.trunk_control import orientation_error


def _corners_on_plane(z0: float, sx: float, sy: float, centre: tuple[float, float]) -> np.ndarray:
    """Eight corners of two 0.2 x 0.1 m soles lying on z = z0 + sx x + sy y."""
    cx, cy = centre
    xy = np.array([[cx + dx, cy + side + dy] for side in (-0.1, 0.1) for dx in (0.15, -0.05)
                   for dy in (-0.05, 0.05)])  # fmt: skip
    return np.column_stack((xy, z0 + sx * xy[:, 0] + sy * xy[:, 1]))


def test_plane_fit_is_the_plane_through_the_loaded_corners() -> None:
    ground = GroundEstimate(GroundParams(enabled=True))
    sx, sy = math.tan(math.radians(4.0)), -0.02
    corners = _corners_on_plane(0.03, sx, sy, (0.2, 0.0))
    forces = np.full(8, 50.0)
    forces[4] = 1.0  # the left foot has a corner unloaded: its plane is not refreshed
    ground.update(0.0, ("r", "l"), corners, forces, np.array([0.2, 0.0]))
    assert ground.planes["l"] is None
    x, y = 0.7, 0.3
    assert ground.foot_height("r", x, y) == pytest.approx(0.03 + sx * x + sy * y, abs=1e-12)
    np.testing.assert_allclose(ground.gradient(), [sx, sy], atol=1e-12)
    # The sole attitude: z along the plane's normal, x in the plane, right-handed.
    R = ground.rotation()
    n = np.array([-sx, -sy, 1.0]) / math.hypot(sx, sy, 1.0)
    np.testing.assert_allclose(R[:, 2], n, atol=1e-12)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    along = np.array([1.0, 0.0, 0.0]) - n[0] * n  # world x projected on the plane
    np.testing.assert_allclose(R[:, 0], along / np.linalg.norm(along), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    # Level planes only (slope = False): the corners' mean height.
    level = GroundEstimate(GroundParams(enabled=True, slope=False))
    level.update(0.0, ("r",), corners, np.full(8, 50.0), np.zeros(2))
    assert level.foot_height("r", 5.0, 5.0) == pytest.approx(corners[0:4, 2].mean())


def test_trunk_offset_is_a_first_order_lowpass_of_the_support_height() -> None:
    """A support 5 cm higher: the offset rises as 0.05 (1 - e^(-t/T)), the rate as its slope."""
    T, dt = 0.5, 1e-3
    ground = GroundEstimate(GroundParams(enabled=True, time_constant=T))
    forces = np.full(8, 50.0)
    ground.update(0.0, ("r", "l"), _corners_on_plane(0.0, 0.0, 0.0, (0, 0)), forces, np.zeros(2))
    high = _corners_on_plane(0.05, 0.0, 0.0, (0, 0))
    target = WalkReference()(0.0)
    for k in range(1, 701):
        ground.update(k * dt, ("r", "l"), high, forces, np.zeros(2))
        t = k * dt
        assert ground.offset == pytest.approx(0.05 * (1.0 - math.exp(-t / T)), abs=1e-12)
    shifted = ground.relative_target(target)
    assert shifted.position[2] - target.position[2] == pytest.approx(ground.offset)
    # The rate is (target - g_f) / T before the tick's update: the low-pass's slope.
    assert shifted.velocity[2] == pytest.approx(0.05 * math.exp(-0.699 / T) / T, rel=1e-6)


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


def test_height_bound_and_sole_attitude_are_relative_to_the_ground(robot) -> None:
    """At a sole max_height above the estimate, at rest, the bound leaves g_z = g exactly."""
    q = stand_configuration(robot)
    q[robot.joint_q_index("l_knee")] -= 0.3
    q[robot.joint_q_index("l_hip_pitch")] += 0.15
    v = np.zeros(robot.model.nv)
    robot.update(q, v)
    sole = robot.sole_in_world[1]
    law = HybridSwing(max_height=0.04)
    ground = GroundEstimate(GroundParams(enabled=True))
    slope = 0.05
    # A plane through the sole's footprint 4 cm below it.
    z0 = sole[2] - 0.04 - slope * sole[0]
    ground.update(0.0, ("r",), _corners_on_plane(z0, slope, 0.0, (0, 0)), np.full(8, 50.0),
                  np.zeros(2))  # fmt: skip
    target = WalkReference()(0.1)
    state = SwingState("l", 0.1, 0.0, True, target, 1.0, 0.0, 5e-4, {}, ground=ground)
    assert law.gravity(robot, state)[2] == pytest.approx(robot.robot.gravity, abs=1e-9)
    # Without the estimate the bound is above z = 0: g + k (h_max - z), capped by (7.10)'s 12.
    absolute = SwingState("l", 0.1, 0.0, True, target, 1.0, 0.0, 5e-4, {})
    expected = min(12.0, robot.robot.gravity + law.height_stiffness * (0.04 - sole[2]))
    assert abs(expected - robot.robot.gravity) > 0.1
    assert law.gravity(robot, absolute)[2] == pytest.approx(expected, abs=1e-9)
    # (6.1)'s z target on the plane; the attitude error against the plane's rotation.
    p, _ = law.foot_reference(robot, state)
    assert p[2] == pytest.approx(z0 + slope * p[0], abs=1e-12)
    eS, _, _ = law.foot_errors(robot, state)
    S = np.asarray(law.selection)
    expected = orientation_error(robot.sole_rotation[1], ground.rotation())
    np.testing.assert_allclose(eS[3:], S[3:] * expected, atol=1e-12)


@pytest.mark.parametrize(
    "params",
    [
        TerrainParams("slope", angle=-4.0),
        TerrainParams("step", height=0.03, edge=0.3),
        TerrainParams("stairs", height=-0.05, tread=0.3, count=5, edge=0.3),
    ],
)
def test_metrics_terrain_is_the_plants(params) -> None:
    x = np.linspace(-1.0, 3.0, 401)
    y = np.linspace(-0.2, 0.2, 401)
    np.testing.assert_allclose(terrain_height(params, x, y), make_terrain(params).height(x, y),
                               atol=1e-12)  # fmt: skip


def test_ground_estimate_is_off_in_every_preset_but_the_hold_ones() -> None:
    assert ControllerParams().ground == GroundParams() and not GroundParams().enabled
    for s in SCENARIOS.values():
        on = s.name.endswith("-hold")
        assert s.controller.ground.enabled == on, s.name
        controller, _ = dataclasses.replace(s, plant="sim").build()
        assert (controller.ground is not None) == on


def test_estimate_standing_on_a_slope_is_the_slope() -> None:
    """Standing 0.4 s on a 4 deg slope: each sole's plane is the terrain's, z = tan(a) x."""
    angle = 4.0
    s = with_overrides(
        scenario("forward-robust"),
        {"terrain.kind": "slope", "terrain.angle": str(angle), "run.duration": "0.4",
         **ROBUST_TERRAIN},
    )  # fmt: skip
    controller, plant = s.build()
    result = run(controller, plant, s.run)
    assert result.ok
    ground = controller.ground
    terrain = sim.Slope(angle=math.radians(angle))
    for side in ("r", "l"):
        centre, z, gradient = ground.planes[side]
        # The corners sink into the penalty contact by f / k (~0.1 mm): 0.3 mm.
        assert z == pytest.approx(float(terrain.height(centre[0], centre[1])), abs=3e-4)
        assert gradient[0] == pytest.approx(math.tan(math.radians(angle)), abs=2e-3)
        assert gradient[1] == pytest.approx(0.0, abs=2e-3)


def test_walk_down_a_slope_keeps_its_height_above_the_ground() -> None:
    """6 s down a 5 deg slope: the trunk's height above the terrain under it holds to 6 mm,
    where the absolute reference would let it drift by tan(5 deg) times the way walked."""
    s = with_overrides(
        scenario("forward-robust"),
        {"terrain.kind": "slope", "terrain.angle": "-5", "run.duration": "6", **ROBUST_TERRAIN},
    )
    result = s.execute()
    assert result.ok
    log = result.log
    q = log["q"]
    above = q[:, 2] - terrain_height(s.terrain, q[:, 0], q[:, 1])
    walked = q[-1, 0] - q[0, 0]
    assert walked * math.tan(math.radians(5.0)) > 0.02  # the drift it would have
    assert np.abs(above - above[0]).max() < 0.006
    f = walk_figures(log, s.direction)
    assert f.touchdowns >= 2 and f.clean_steps == f.touchdowns  # lifted above the ground


def test_bad_ground_parameters_are_named() -> None:
    with pytest.raises(ValueError, match="time_constant"):
        GroundParams(time_constant=0.0)
    with pytest.raises(ValueError, match="min_force"):
        GroundParams(min_force=-1.0)
    with pytest.raises(ValueError, match="step_clearance"):
        GroundParams(step_clearance=float("nan"))
    s = with_overrides(scenario("forward"), {"controller.ground.search_speed": "0.05"})
    assert s.controller.ground.search_speed == 0.05
