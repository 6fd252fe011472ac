"""The MuJoCo plant against independent references: Pinocchio (kinematics, mass matrix),
Newton's law (impulse against momentum), closed forms of MuJoCo's soft constraints, the
URDF, the terrains of sim.terrain, and the other plant (sim) on the same walk.

Skipped without the optional extra (pip install -e ".[mujoco]")."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

EXTRA = 'MuJoCo is an optional extra: pip install -e ".[mujoco]"'
mujoco = pytest.importorskip("mujoco", reason=EXTRA)

from hybrid_walk.mari2 import MARI2, SIDES, corner_frames  # noqa: E402
from hybrid_walk.metrics import walk_figures  # noqa: E402
from hybrid_walk.model import RobotModel  # noqa: E402
from hybrid_walk.posture import stand_configuration  # noqa: E402
from hybrid_walk.scenarios import scenario, with_overrides  # noqa: E402
from sim import Flat, MujocoParams, PlantFailure, Push, Slope, Stairs, Step  # noqa: E402
from sim.mujoco_plant import MujocoDiverged, MujocoPlant  # noqa: E402

G = MARI2.gravity
CORNERS = [n for s in SIDES for n in corner_frames(s)]


@pytest.fixture(scope="module")
def plant() -> MujocoPlant:
    return MujocoPlant()


@pytest.fixture(scope="module")
def q_stand() -> np.ndarray:
    q = stand_configuration(RobotModel(), MARI2.stand_height, MARI2.stand_foot_x)
    q[2] += 0.002  # a 2 mm drop onto the ground
    return q


def random_state(p: MujocoPlant, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    model = p.pin_model
    q = np.zeros(model.nq)
    q[0:3] = rng.uniform(-1, 1, 3) + [0.0, 0.0, 5.0]  # in flight
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] = rng.uniform(model.lowerPositionLimit[7:], model.upperPositionLimit[7:])
    return q, rng.normal(size=model.nv)


def pd_hold(p: MujocoPlant, q_ref: np.ndarray) -> np.ndarray:
    return 5000.0 * (q_ref[7:] - p.q[7:]) - 30.0 * p.v[6:]


# -- the model and the state conversion ---------------------------------------------------
def test_state_round_trip_is_exact(plant: MujocoPlant) -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        q, v = random_state(plant, rng)
        plant.reset(q, v)
        np.testing.assert_allclose(plant.q, q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(plant.v, v, rtol=0, atol=1e-12)
        # qpos carries the quaternion w first, qvel the linear velocity in the world.
        d = plant.mj_data
        np.testing.assert_allclose(d.qpos[3:7], np.r_[q[6], q[3:6]], rtol=0, atol=1e-15)
        R = pin.Quaternion(q[6], *q[3:6]).matrix()
        np.testing.assert_allclose(d.qvel[0:3], R @ v[0:3], rtol=0, atol=1e-12)


def test_mass_matrix_through_the_velocity_map_is_crba(plant: MujocoPlant) -> None:
    """Kinetic energy is the same in both coordinates: T^T M_mj T = M_pin."""
    rng = np.random.default_rng(1)
    model = plant.pin_model
    data = model.createData()
    m, d = plant.mj_model, plant.mj_data
    for _ in range(10):
        q, v = random_state(plant, rng)
        plant.reset(q, v)
        M_mj = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M_mj)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        T = plant.velocity_map(q)
        np.testing.assert_allclose(T.T @ M_mj @ T, M, rtol=0, atol=1e-10 * np.abs(M).max())


def test_corner_sites_move_as_pinocchio_frames(plant: MujocoPlant) -> None:
    rng = np.random.default_rng(2)
    model = plant.pin_model
    data = model.createData()
    ids = [model.getFrameId(n) for n in CORNERS]
    m, d = plant.mj_model, plant.mj_data
    vel = np.zeros(6)
    for _ in range(10):
        q, v = random_state(plant, rng)
        plant.reset(q, v)
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        np.testing.assert_allclose(
            plant.corner_position, [data.oMf[i].translation for i in ids], rtol=0, atol=1e-12
        )
        for name, i in zip(CORNERS, ids, strict=True):
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, m.site(name).id, vel, 0)
            ref = pin.getFrameVelocity(model, data, i, pin.LOCAL_WORLD_ALIGNED)
            np.testing.assert_allclose(vel[3:6], ref.linear, rtol=0, atol=1e-12)
            np.testing.assert_allclose(vel[0:3], ref.angular, rtol=0, atol=1e-12)


def test_model_carries_the_urdf(plant: MujocoPlant) -> None:
    """Masses, limits, efforts, damping, friction and gravity, joint by joint by name."""
    model, m = plant.pin_model, plant.mj_model
    assert m.body_mass.sum() == pytest.approx(MARI2.total_mass, rel=1e-12)
    np.testing.assert_allclose(m.opt.gravity, [0.0, 0.0, -G], rtol=0, atol=0)
    for name in plant.joint_names:
        jm = model.joints[model.getJointId(name)]
        j = m.joint(name)
        assert j.limited[0] == 1
        np.testing.assert_allclose(
            j.range,
            [model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]],
            rtol=0,
            atol=1e-15,
        )
        effort = model.effortLimit[jm.idx_v]
        np.testing.assert_allclose(m.actuator(name).ctrlrange, [-effort, effort], rtol=0, atol=0)
        assert m.dof_damping[j.dofadr[0]] == MARI2.joint_friction
    for name in CORNERS:
        assert m.geom(name).friction[0] == 0.7


# -- contact forces -----------------------------------------------------------------------
@pytest.mark.parametrize(
    "settings",
    [
        {},
        {"cone": "elliptic", "impratio": 10.0},
        {"integrator": "RK4"},
        {"integrator": "implicitfast", "substeps": 2},
        {"noslip": 10, "forces_at": "step"},
    ],
    ids=["defaults", "elliptic", "rk4", "implicitfast-2", "noslip-step"],
)
def test_standing_forces_sum_to_mg(q_stand: np.ndarray, settings: dict) -> None:
    p = MujocoPlant(MujocoParams(**settings), q=q_stand)
    model = p.pin_model
    data = model.createData()

    def v_com() -> np.ndarray:
        pin.centerOfMass(model, data, p.q, p.v)
        return data.vcom[0].copy()

    for _ in range(3600):  # 1.8 s under a joint PD
        p.step(pd_hold(p, q_stand))
    v0, mean = v_com(), np.zeros(3)
    for _ in range(400):  # then 0.2 s measured
        mean += p.corner_force.sum(axis=0) / 400
        p.step(pd_hold(p, q_stand))
    a_com = (v_com() - v0) / (400 * p.dt)
    f = p.corner_force
    mg = p.mass * G
    assert p.corner_contact.all()
    # Newton over the last 0.2 s: the forces carry the weight and the (small, the robot
    # settles) acceleration of the centre of mass; the weight alone to 1 %.
    np.testing.assert_allclose(mean, p.mass * a_com + [0, 0, mg], rtol=0, atol=2e-4 * mg)
    assert f[:, 2].sum() == pytest.approx(mg, rel=1e-2)
    # The decoded corner forces are MuJoCo's own (mj_contactForce, contact frame).
    if p.params.forces_at == "step":
        return  # mjData holds the next state's contacts, the plant the last step's
    m, d = p.mj_model, p.mj_data
    ref, buf = np.zeros((8, 3)), np.zeros(6)
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, buf)
        c = d.contact[i]
        k = CORNERS.index(m.geom(c.geom2).name)
        ref[k] += buf[:3] @ c.frame.reshape(3, 3)
    np.testing.assert_allclose(f, ref, rtol=0, atol=1e-9 * mg)


def test_landing_impulse_is_the_momentum_change(q_stand: np.ndarray) -> None:
    """Newton: sum of corner forces h - m g T = m (v_com(T) - v_com(0)) over a landing."""
    p = MujocoPlant(q=q_stand)
    model = p.pin_model
    data = model.createData()

    def momentum() -> np.ndarray:
        pin.centerOfMass(model, data, p.q, p.v)
        return p.mass * data.vcom[0].copy()

    tau = pd_hold(p, q_stand)
    p0, impulse, peak = momentum(), np.zeros(3), 0.0
    n = 1000  # 0.5 s: the drop, the landing, the settling
    for _ in range(n):
        impulse += p.corner_force.sum(axis=0) * p.dt  # the forces of the coming step
        peak = max(peak, p.corner_force[:, 2].sum())
        p.step(tau)
    gravity = np.array([0.0, 0.0, p.mass * G * n * p.dt])
    assert peak > 0.9 * p.mass * G  # the robot landed
    # The discrete momentum balance holds up to the change of the mass matrix over a step
    # (O(h) per step, summed): 1e-3 of the weight's impulse.
    np.testing.assert_allclose(impulse, momentum() - p0 + gravity, rtol=0, atol=1e-3 * gravity[2])


def test_forces_hold_at_the_current_state(q_stand: np.ndarray) -> None:
    """``forces_at="state"``: the forces reported after step k are those step k+1 applies,
    i.e. what ``forces_at="step"`` reports one step later, on the same trajectory."""
    now, then = (MujocoPlant(MujocoParams(forces_at=f), q=q_stand) for f in ("state", "step"))
    tau = pd_hold(now, q_stand)
    moved = 0.0
    for _ in range(200):
        before = now.corner_force
        now.step(tau)
        then.step(tau)
        np.testing.assert_array_equal(then.q, now.q)
        np.testing.assert_allclose(then.corner_force, before, rtol=0, atol=1e-9)
        moved = max(moved, np.abs(now.corner_force - before).max())
    assert moved > 100.0  # the forces changed by a lot within a step: the test can tell


# -- limits -------------------------------------------------------------------------------
def test_knee_limit_holds_in_flight(plant: MujocoPlant) -> None:
    """+200 N m on r_knee for 1 s in flight: the knee stops at its URDF upper limit.

    A soft limit (time constant tc, impedance d0..dmax) stops a joint that hits it at
    speed w like a critically damped spring, overshooting by at most w tc / e, and rests
    at most (1 - d0) a0 tc^2 beyond it (a0: the acceleration the torque alone gives)."""
    q0 = plant.standing_configuration(clearance=5.0)
    plant.reset(q0)
    i = plant.joint_names.index("r_knee")
    hi = plant.pin_model.upperPositionLimit[7 + i]
    tau = np.zeros(12)
    tau[i] = 200.0
    knee, rate = [], []
    for _ in range(2000):
        plant.step(tau)
        knee.append(plant.q[7 + i])
        rate.append(plant.v[6 + i])
    knee, rate = np.array(knee), np.array(rate)
    assert not plant.saturated.any()  # 200 < 300 N m
    tc, dr = plant.params.limit_solref
    d0 = plant.params.limit_solimp[0]
    hit = int(np.argmax(knee > hi))
    M = pin.crba(plant.pin_model, plant.pin_model.createData(), plant.q)
    M = np.triu(M) + np.triu(M, 1).T
    a0 = 200.0 * np.linalg.inv(M)[6 + i, 6 + i]
    rest = (1 - d0) * a0 * (tc * dr) ** 2
    overshoot = rate[hit - 1] * tc / math.e
    assert knee.max() - hi <= 1.25 * overshoot + rest  # 25 %: 4 steps per time constant
    assert knee.max() - hi < 0.02  # [rad], about 1 degree
    assert 0.0 < knee[-1] - hi <= rest


def test_torque_saturates_at_the_effort_limit(plant: MujocoPlant) -> None:
    """-3000 N m on r_knee (limit 300) moves the robot exactly as -300 N m does."""
    q0 = plant.standing_configuration(clearance=5.0)
    i = plant.joint_names.index("r_knee")
    assert plant.effort_limit[i] == 300.0 == MARI2.limits.effort[3]
    effort = plant.effort_limit[i]
    runs = {}
    for value in (3000.0, effort, 299.0):
        plant.reset(q0)
        tau = np.zeros(12)
        tau[i], tau[0] = -value, 1000.0  # knee away from its limits; l_hip_yaw at 150 N m
        for _ in range(40):
            plant.step(tau)
        runs[value] = (plant.q, plant.saturated)
    np.testing.assert_array_equal(runs[3000.0][0], runs[effort][0])
    assert np.flatnonzero(runs[3000.0][1]).tolist() == [0, i]
    assert np.flatnonzero(runs[effort][1]).tolist() == [0]  # 300 is at, not beyond, the limit
    assert np.abs(runs[299.0][0] - runs[effort][0]).max() > 1e-4


# -- failures -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "tau,words",
    [
        (np.zeros(12, dtype=complex), "complex"),
        (np.zeros(12, dtype=bool), "boolean"),
        ([True] * 12, "boolean"),
        (np.zeros(11), r"shape \(11,\)"),
        (np.r_[np.nan, np.zeros(11)], "not finite"),
        (np.r_[np.zeros(11), np.inf], "not finite"),
        (["a"] * 12, "not numeric"),
    ],
)
def test_bad_torque_is_refused_naming_it(plant: MujocoPlant, tau: object, words: str) -> None:
    plant.reset()
    q = plant.q
    with pytest.raises(MujocoDiverged, match=words) as err:
        plant.step(tau)  # type: ignore[arg-type]
    assert isinstance(err.value, PlantFailure) and err.value.cause == "torque"
    np.testing.assert_array_equal(plant.q, q)  # the state is left as it was
    plant.step(np.zeros(12))  # not fatal


def test_too_deep_a_corner_ends_the_run(q_stand: np.ndarray) -> None:
    p = MujocoPlant(MujocoParams(max_penetration=1e-4), q=q_stand)
    with pytest.raises(MujocoDiverged, match="deep") as err:
        for _ in range(400):
            p.step(pd_hold(p, q_stand))
    assert err.value.cause == "penetration" and 0.0 < err.value.time < 0.2
    with pytest.raises(MujocoDiverged):  # fatal until reset
        p.step(np.zeros(12))
    p.reset(q_stand)
    p.step(np.zeros(12))


def test_a_state_mujoco_finds_bad_rolls_back_and_ends_the_run(monkeypatch, tmp_path) -> None:  # noqa: ANN001
    """A 1e300 N push: MuJoCo finds the acceleration bad (and would reset its data)."""
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warning to ./MUJOCO_LOG.TXT
    p = MujocoPlant()
    q0 = p.q
    p.add_push(Push(force=(1e300, 0.0, 0.0), start=0.0, duration=1.0))
    with pytest.raises(MujocoDiverged, match="BADQACC") as err:
        p.step(np.zeros(12))
    assert err.value.cause == "state" and err.value.time == p.dt
    np.testing.assert_array_equal(p.q, q0)  # back at the last good state, t = 0
    assert p.t == 0.0
    with pytest.raises(MujocoDiverged):
        p.step(np.zeros(12))


def test_a_urdf_path_that_is_no_file_is_named(tmp_path) -> None:  # noqa: ANN001
    with pytest.raises(FileNotFoundError, match="is a directory"):
        MujocoPlant(MujocoParams(urdf_path=tmp_path))
    with pytest.raises(FileNotFoundError, match="not found"):
        MujocoPlant(MujocoParams(urdf_path=tmp_path / "none.urdf"))


# -- terrain and pushes -------------------------------------------------------------------
@pytest.mark.parametrize(
    "terrain",
    [
        Flat(0.03),
        Slope(0.1, 0.5, 0.02),
        Step(0.05, 0.4, 0.3),
        Step(-0.04, 0.6, -0.2, 0.01),
        Stairs(0.05, 0.3, 5, 0.3),
        Stairs(-0.05, 0.3, 5, -0.6, 0.4, 0.01),
    ],
    ids=["flat", "slope", "step-up", "step-down", "stairs-up", "stairs-down"],
)
def test_terrain_geoms_are_sim_terrains(terrain) -> None:  # noqa: ANN001
    """Rays cast down onto MuJoCo's geoms find sim.terrain's heights; along the heading at
    mid-rise they find the riser of a step at its edge."""
    p = MujocoPlant(terrain=terrain, q=None)
    m, d = p.mj_model, p.mj_data
    d.qpos[2] = 50.0  # the robot out of the way
    mujoco.mj_forward(m, d)
    rng = np.random.default_rng(3)
    gid = np.zeros(1, dtype=np.int32)
    for x, y in rng.uniform(-2, 2, (50, 2)):
        dist = mujoco.mj_ray(m, d, np.array([x, y, 10.0]), np.array([0, 0, -1.0]), None, 1, -1, gid)
        assert 10.0 - dist == pytest.approx(float(terrain.height(x, y)), abs=1e-9)
    if isinstance(terrain, Step | Stairs):
        u = np.array([math.cos(terrain.heading), math.sin(terrain.heading), 0.0])
        z = terrain.z0 + terrain.rise / 2
        start = (terrain.edge - np.sign(terrain.rise) * 1.0) * u + [0, 0, z]
        ray = u * np.sign(terrain.rise)
        dist = mujoco.mj_ray(m, d, start, ray, None, 1, -1, gid)
        assert dist == pytest.approx(1.0, abs=1e-9)


def test_push_changes_momentum_by_its_impulse() -> None:
    """In flight, a push of F held over steps changes the momentum by F T_push + m g T."""
    p = MujocoPlant()
    q0 = p.standing_configuration(clearance=5.0)
    p.reset(q0)
    force = (40.0, -25.0, 10.0)
    p.add_push(Push(force=force, start=0.01, duration=0.05))
    model = p.pin_model
    data = model.createData()

    def momentum() -> np.ndarray:
        pin.centerOfMass(model, data, p.q, p.v)
        return p.mass * data.vcom[0].copy()

    p0 = momentum()
    for _ in range(200):
        p.step(np.zeros(12))
    T = 200 * p.dt
    held = sum(1 for n in range(200) if 0.01 <= n * p.dt < 0.01 + 0.05) * p.dt  # per step
    assert abs(held - 0.05) <= 1.5 * p.dt  # the step at the end may count
    expected = np.array(force) * held + np.array([0.0, 0.0, -p.mass * G * T])
    # Exact but for the change of the mass matrix over each step (the push spins the robot).
    np.testing.assert_allclose(momentum() - p0, expected, rtol=0, atol=1e-4)
    p.clear_pushes()
    assert not p.mj_data.xfrc_applied.any()


# -- closed loop --------------------------------------------------------------------------
def test_short_walk_on_mujoco_steps_alternately_on_sims_path() -> None:
    """A CI-sized forward walk on MuJoCo: alternating clean steps, the trunk within 1 mm of
    the path it takes on sim; the log names the plant and MuJoCo's version."""
    runs = {
        name: with_overrides(scenario("forward"), {"run.duration": "5.5", "plant": name}).execute()
        for name in ("mujoco", "sim")
    }
    result = runs["mujoco"]
    assert result.ok, result.message
    f = walk_figures(result.log, 1.0)
    assert f.touchdowns >= 2 and f.alternating and f.clean_steps == f.touchdowns
    assert f.height_error_max < 0.02 and f.tilt_max < np.radians(3.0)
    gap = np.linalg.norm(result.log["q"][:, :3] - runs["sim"].log["q"][:, :3], axis=1).max()
    assert gap < 1e-3, f"trunk paths {gap * 1e3:.2f} mm apart"
    meta = result.log.meta["plant"]
    assert meta["name"] == "mujoco" and meta["mujoco_version"] == mujoco.__version__
    assert meta["settings"]["solref"] == MujocoParams().solref
    assert runs["sim"].log.meta["plant"]["name"] == "sim"


# The 40 s walks on MuJoCo: tests/test_walk.py, test_forty_second_walks_meet_the_issue_figures.
