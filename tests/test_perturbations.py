"""Perturbations as scenario parameters: each against a closed form or an independent path.

Pushes against the momentum they add (Pinocchio's centroidal momentum), the push by phase
against the unperturbed walk's support phases, terrains against their geometry, model
mismatch against hand-computed masses and inertias (parallel axes), the delay against the
torque the controller commanded delay / dt steps earlier.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from hybrid_walk.mari2 import MARI2, SIDES, box_inertia, corner_frames
from hybrid_walk.perturbations import Mismatch, Push, mismatched_robot, support_intervals
from hybrid_walk.phase import Phase
from hybrid_walk.runner import NoisyForceSensor
from hybrid_walk.scenarios import parameter_keys, scenario, with_overrides
from hybrid_walk.urdf import mari2_urdf, urdf_file
from sim import Stairs

G = MARI2.gravity


def short(name: str = "forward", **overrides: str):
    return with_overrides(scenario(name), {"run.duration": "0.2", **overrides})


def test_perturbations_have_dotted_names_and_parse_together() -> None:
    keys = set(parameter_keys(scenario("forward")))
    expected = {
        "push.impulse",
        "push.direction",
        "push.time",
        "push.phase",
        "push.step",
        "push.stance",
        "push.duration",
        "push.point",
        "terrain.kind",
        "terrain.angle",
        "terrain.height",
        "terrain.edge",
        "terrain.tread",
        "terrain.count",
        "mismatch.trunk_mass",
        "mismatch.leg_mass",
        "mismatch.payload_mass",
        "mismatch.payload_offset",
        "mismatch.com_offset",
        "mismatch.controller_knows",
        "sensor.noise",
        "sensor.dead_band",
        "sensor.seed",
        "run.delay",
    }
    assert expected <= keys and "pushes" not in keys
    # An impulse alone is refused (no time, no phase); with its phase, one group, it is not.
    with pytest.raises(ValueError, match="push.time or push.phase"):
        short(**{"push.impulse": "10"})
    s = short(**{"push.impulse": "10", "push.phase": "double", "push.point": "0,0,0.3"})
    assert s.push.phase == "double" and s.push.point == (0.0, 0.0, 0.3)
    with pytest.raises(ValueError, match="terrain.kind"):
        short(**{"terrain.kind": "ice"})
    with pytest.raises(KeyError, match="unknown parameter 'push.size'"):
        short(**{"push.size": "1"})


def test_push_adds_its_impulse_along_its_direction() -> None:
    """Floating, no gravity, zero torques: the trunk push is all the momentum change."""
    s = short(**{"push.impulse": "12", "push.direction": "135", "push.time": "0.01"})
    s = dataclasses.replace(s, sim=dataclasses.replace(s.sim, gravity=0.0))
    _, plant = s.build()
    plant.reset(plant.standing_configuration(clearance=1.0))
    data = plant.model.createData()
    p0 = pin.computeCentroidalMomentum(plant.model, data, plant.q, plant.v).linear.copy()
    for _ in range(400):  # 0.2 s: the push (0.01 .. 0.11 s) and after
        plant.step(np.zeros(12))
    p = pin.computeCentroidalMomentum(plant.model, data, plant.q, plant.v).linear
    expected = 12.0 * np.array([math.cos(math.radians(135)), math.sin(math.radians(135)), 0])
    assert not plant.corner_contact.any()
    # To O(h), as sim's own push test (the body turns during the push, and the momentum
    # is read at the semi-implicit step's new q): 3e-3 N s of 12 (found: 1.8e-3).
    np.testing.assert_allclose(p - p0, expected, rtol=0, atol=3e-3)
    assert np.linalg.norm(p - p0) == pytest.approx(12.0, rel=1e-4)


def test_support_intervals_of_a_phase_sequence() -> None:
    t = np.arange(12) * 0.5
    codes = [0, 0, 1, 1, 1, 0, 2, 2, 0, 0, 1, 1]
    found = support_intervals(t, np.array(codes))
    # The start's double support and the unfinished last support are left out.
    assert found == [(1, 1.0, 2.5), (0, 2.5, 3.0), (2, 3.0, 4.0), (0, 4.0, 5.0)]


def test_push_by_phase_is_centred_on_that_support_of_the_unpushed_walk() -> None:
    pushed = short(**{"push.impulse": "5", "push.phase": "single", "push.stance": "left"})
    resolved = pushed.resolved()
    push = resolved.push
    assert push.phase == "" and push.time is not None
    middle = push.time + 0.5 * push.duration
    walk = with_overrides(scenario("forward"), {"run.duration": str(middle + 1.0)}).execute()
    t, phase = walk.log["t"], walk.log["phase"]
    # The first left support (phase LEFT) of the same walk holds the middle; the middle is
    # equidistant from its ends to a log sample and a plant step.
    lefts = [(a, b) for code, a, b in support_intervals(t, phase) if code == Phase.LEFT]
    a, b = lefts[0]
    assert a < middle < b
    dt_log = t[1] - t[0]
    assert abs((middle - a) - (b - middle)) <= dt_log + pushed.sim.dt
    assert not any(code == Phase.LEFT for code, *_ in support_intervals(t[t < a], phase[t < a]))
    # meta records the resolved push.
    meta = with_overrides(pushed, {"push.impulse": "0"}).resolved()
    assert meta.push.time is None


def test_meta_records_the_perturbations_and_resolved_pushes() -> None:
    s = short(**{"push.impulse": "3", "push.time": "0.05", "mismatch.payload_mass": "2"})
    s = dataclasses.replace(s, pushes=(Push(impulse=1.0, direction=90.0, time=0.1),))
    log = s.execute().log
    assert log.meta["parameters"]["mismatch"]["payload_mass"] == 2.0
    times = [p["time"] for p in log.meta["pushes"]]
    assert times == [0.05, 0.1]


def test_stairs_heights() -> None:
    stairs = Stairs(rise=0.04, tread=0.25, count=3, edge=0.5)
    x = np.array([0.0, 0.49, 0.5, 0.74, 0.75, 1.0, 1.24, 5.0])
    np.testing.assert_allclose(stairs.height(x, 0.0), [0, 0, 0.04, 0.04, 0.08, 0.12, 0.12, 0.12])


@pytest.mark.parametrize("kind,angle", [("slope", 4.0), ("slope", -3.0), ("stairs", 0.0)])
def test_start_posture_stands_on_the_ground(kind: str, angle: float) -> None:
    """Every corner the clearance above the ground, along its normal; trunk level."""
    s = short(**{"terrain.kind": kind, "terrain.angle": str(angle), "terrain.edge": "-1.0"})
    controller, plant = s.build()
    clearance = s.initial.clearance
    # On the ground plane the corners are at distance clearance cos(angle) (lifted
    # vertically by clearance).
    a = math.radians(angle)
    depth, _ = plant.terrain.penetration(plant.corner_position)
    np.testing.assert_allclose(-depth, clearance * math.cos(a), atol=1e-9)
    np.testing.assert_allclose(plant.q[3:7], [0, 0, 0, 1], atol=1e-12)
    # The trunk height reference is the nominal plus the ground under the feet.
    ground = plant.terrain.height(s.initial.foot_x, 0.0)
    assert controller.reference.height == pytest.approx(s.reference.height + float(ground))


def test_mismatched_plant_robot_masses_and_inertia() -> None:
    """Generated from the changed description: masses, trunk CoM and inertia by hand."""
    m = Mismatch(
        trunk_mass=1.2,
        leg_mass=0.9,
        payload_mass=8.0,
        payload_offset=(0.05, 0.0, 0.1),
        com_offset=(0.01, 0.0, -0.02),
    )
    s = dataclasses.replace(short(), mismatch=m)
    controller, plant = s.build()
    legs = 2 * sum(link.mass for link in MARI2.leg)
    trunk = 1.2 * MARI2.trunk_mass
    assert plant.mass == pytest.approx(trunk + 0.9 * legs + 8.0, rel=1e-12)
    assert controller.model.mass == pytest.approx(MARI2.total_mass, rel=1e-12)
    # The trunk body (payload merged by Pinocchio): CoM and inertia by parallel axes.
    c_trunk = np.add(MARI2.trunk_com, m.com_offset)
    c_load = np.add(MARI2.trunk_com, m.payload_offset)
    c = (trunk * c_trunk + 8.0 * c_load) / (trunk + 8.0)
    inertia = plant.model.inertias[1]

    def shifted(mass: float, inertia: np.ndarray, r: np.ndarray) -> np.ndarray:
        return inertia + mass * (r @ r * np.eye(3) - np.outer(r, r))

    expected = shifted(trunk, box_inertia(trunk, MARI2.trunk_size), c_trunk - c)
    expected += shifted(8.0, box_inertia(8.0, MARI2.payload_size), c_load - c)
    np.testing.assert_allclose(inertia.lever, c, atol=1e-12)
    np.testing.assert_allclose(inertia.inertia, expected, atol=1e-10)
    knows = dataclasses.replace(s, mismatch=dataclasses.replace(m, controller_knows=True))
    assert knows.build()[0].model.mass == pytest.approx(plant.mass, rel=1e-12)


def test_nominal_robot_uses_the_committed_urdf() -> None:
    assert mismatched_robot(MARI2, Mismatch()) is MARI2
    with urdf_file(MARI2) as path:
        assert path.read_text() == mari2_urdf()
    changed = mismatched_robot(MARI2, Mismatch(payload_mass=1.0))
    with urdf_file(changed) as path:
        assert "payload" in path.read_text()
    assert not path.exists()


def test_corners_of_the_start_posture_are_the_feet() -> None:
    s = short(**{"terrain.kind": "slope", "terrain.angle": "5"})
    _, plant = s.build()
    data = plant.model.createData()
    pin.framesForwardKinematics(plant.model, data, plant.q)
    for side in SIDES:
        z = [data.oMf[plant.model.getFrameId(n)].translation for n in corner_frames(side)]
        heel, toe = z[0], z[1]  # corners 1 and 2: heel and toe of the outer edge
        assert (toe[2] - heel[2]) / (toe[0] - heel[0]) == pytest.approx(math.tan(0.0873), 1e-3)


def test_sensor_parameters_make_the_noisy_sensor() -> None:
    s = short(**{"sensor.noise": "3", "sensor.dead_band": "2", "sensor.seed": "5"})
    sensor = s.contact_sensor()
    assert isinstance(sensor, NoisyForceSensor)
    forces = np.zeros((8, 3))
    forces[:, 2] = 100.0
    noise = np.random.default_rng(5).normal(scale=3.0, size=8)
    np.testing.assert_array_equal(sensor(forces), 100.0 + noise)


@pytest.mark.parametrize("control_every", [1, 3])
def test_delay_gives_the_plant_the_torque_of_delay_over_dt_steps_earlier(
    control_every: int,
) -> None:
    s = short(**{"run.delay": "0.005", "run.control_every": str(control_every)})
    s = with_overrides(s, {"run.duration": "0.05"})
    controller, plant = s.build()
    commanded, applied = [], []
    compute, step = controller.compute, plant.step

    def record_compute(*args):
        out = compute(*args)
        commanded.append(out.tau.copy())
        return out

    def record_step(tau):
        applied.append(np.array(tau))
        return step(tau)

    controller.compute, plant.step = record_compute, record_step
    from hybrid_walk.runner import run

    assert run(controller, plant, s.run).ok
    n = 10  # 5 ms at 0.5 ms
    held = [commanded[k // control_every] for k in range(len(applied))]  # zero-order hold
    for k, tau in enumerate(applied):
        np.testing.assert_array_equal(tau, held[max(k - n, 0)])
    with pytest.raises(ValueError, match="multiple of the step"):
        run(controller, plant, dataclasses.replace(s.run, delay=0.0012))


@pytest.mark.parametrize("rise", [0.05, -0.04])
def test_one_stair_is_a_step(rise: float) -> None:
    """Stairs of one step against sim's Step (its own riser law), at random points."""
    from sim import Step

    rng = np.random.default_rng(4)
    points = rng.uniform([-0.2, -0.1, -0.08], [0.6, 0.1, 0.08], size=(5000, 3))
    stairs = Stairs(rise=rise, tread=0.3, count=1, edge=0.2)
    depth, n = stairs.penetration(points)
    depth_step, n_step = Step(rise=rise, edge=0.2).penetration(points)
    np.testing.assert_array_equal(depth, depth_step)
    np.testing.assert_array_equal(n, n_step)


def test_stair_risers_push_back() -> None:
    stairs = Stairs(rise=0.04, tread=0.25, count=3, edge=0.5)
    # On the second tread (0.75 .. 1.0, level 0.08), 1 cm past its edge and 2 cm below its
    # level (above the first tread's 0.04): the riser behind is nearer, normal -x.
    depth, n = stairs.penetration(np.array([[0.76, 0.0, 0.06]]))
    assert depth[0] == pytest.approx(0.01) and n[0].tolist() == [-1.0, 0.0, 0.0]
    # Going down, the riser of the tread ahead faces +x.
    down = Stairs(rise=-0.04, tread=0.25, count=3, edge=0.5)
    depth, n = down.penetration(np.array([[0.74, 0.0, -0.06]]))  # tread 1 at -0.04
    assert depth[0] == pytest.approx(0.01) and n[0].tolist() == [1.0, 0.0, 0.0]
