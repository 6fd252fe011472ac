"""The plant (issue 3): each test against an independent reference (closed forms,
conservation laws, Pinocchio's centroidal momentum, linear algebra), not against itself."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pinocchio as pin
import pytest

from hybrid_walk.mari2 import MARI2, corner_frames
from sim import (
    ContactAdvice,
    ContactParams,
    ContactStabilityWarning,
    Flat,
    Push,
    SimParams,
    SimulationDiverged,
    Simulator,
    Slope,
    Step,
    Terrain,
)

G = MARI2.gravity
H = 5e-4
# Joint PD holding a posture. Its damping is bounded by the lightest joint-space mode, the
# ankle roll (about 0.013 kg m^2): explicit damping is stable iff 4 I > h^2 kp + 2 h d
# (sim.advisor), so kd + friction = 35 N m s/rad < 52; kp = 5000 N m/rad.
KP, KD = 5000.0, 30.0


@pytest.fixture(scope="module")
def sim() -> Simulator:
    with warnings.catch_warnings():
        warnings.simplefilter("error", ContactStabilityWarning)  # defaults must be stable
        return Simulator()


def pd(s: Simulator, q_ref: np.ndarray) -> np.ndarray:
    return KP * (q_ref[7:] - s.q[7:]) - KD * s.v[6:]


def momentum(s: Simulator, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    data = s.model.createData()
    hg = pin.computeCentroidalMomentum(s.model, data, q, v)
    return hg.linear.copy(), hg.angular.copy()


def com(s: Simulator, q: np.ndarray) -> np.ndarray:
    return pin.centerOfMass(s.model, s.model.createData(), q).copy()


# -- flight -------------------------------------------------------------------------------
def test_free_fall_is_g_t2_over_2(sim: Simulator) -> None:
    q0 = sim.standing_configuration(clearance=2.0)
    sim.reset(q0)
    n = 400
    for _ in range(n):
        sim.step(np.zeros(12))
    t = sim.t
    assert not sim.corner_contact.any()
    # Semi-implicit Euler under constant g: z_n = z_0 - g h^2 n (n + 1) / 2 exactly, which
    # is the continuous g t^2 / 2 plus g h t / 2 (first order in h).
    drop = q0[2] - sim.q[2]
    assert drop == pytest.approx(G * H * H * n * (n + 1) / 2, rel=1e-12)
    assert abs(drop - G * t * t / 2) <= G * H * t / 2 * (1 + 1e-9)
    assert np.allclose(sim.q[3:], q0[3:], atol=1e-12)  # nothing turns


@pytest.mark.parametrize("h", [H])
def test_flight_momentum(sim: Simulator, h: float) -> None:
    """Linear momentum changes by m g t only; angular momentum about the CoM is constant.

    Both to O(h): the errors at h and h/2 shrink by half (first order), and are small.
    """
    rng = np.random.default_rng(7)
    v0 = np.zeros(18)
    v0[6:] = rng.uniform(-2.0, 2.0, 12)  # random joint velocities [rad/s]
    q0 = sim.standing_configuration(clearance=3.0)
    errs = []
    for dt in (h, h / 2):
        s = Simulator(SimParams(dt=dt))  # joint friction on: internal, conserves momentum
        s.reset(q0, v0)
        p0, l0 = momentum(s, q0, v0)
        n = int(round(0.1 / dt))
        e_p = e_l = 0.0
        for _ in range(n):
            s.step(np.zeros(12))
            p, ang = momentum(s, s.q, s.v)
            e_p = max(e_p, np.linalg.norm(p - p0 - s.mass * np.array([0, 0, -G]) * s.t))
            e_l = max(e_l, np.linalg.norm(ang - l0))
        errs.append((e_p, e_l))
        assert not s.corner_contact.any()
    (p1, l1), (p2, l2) = errs
    scale_p = s.mass * G * 0.1  # momentum gravity adds over the run [N s]
    assert p1 < 1e-3 * scale_p and l1 < 1e-2 * np.linalg.norm(l0)
    assert 0.4 < p2 / p1 < 0.6 and 0.4 < l2 / l1 < 0.6  # first order in h


def test_push_adds_its_impulse(sim: Simulator) -> None:
    q0 = sim.standing_configuration(clearance=2.0)
    sim.reset(q0)
    sim.add_push(Push(force=(30.0, -20.0, 10.0), point=(0.1, 0.0, 0.3), start=0.01, duration=0.02))
    p0, _ = momentum(sim, sim.q, sim.v)
    for _ in range(100):
        sim.step(np.zeros(12))
    p, _ = momentum(sim, sim.q, sim.v)
    sim.clear_pushes()
    impulse = np.array([30.0, -20.0, 10.0]) * 0.02 + sim.mass * np.array([0, 0, -G]) * sim.t
    # To O(h), as the flight momentum (the body turns during the push): 1e-3 N s of 0.72.
    assert np.allclose(p - p0, impulse, rtol=0, atol=1e-3)


# -- standing -----------------------------------------------------------------------------
def test_standing_rest(sim: Simulator) -> None:
    """Dropped from 2 cm, joints held by a PD: rests on m g, CoPs in the soles, no drift."""
    q_ref = sim.stand_up_configuration(clearance=0.02)
    sim.reset(q_ref)
    for _ in range(int(3.0 / H)):
        sim.step(pd(sim, q_ref))
    corners0 = sim.corner_position
    for _ in range(int(0.5 / H)):
        sim.step(pd(sim, q_ref))
    f = sim.corner_force
    assert sim.corner_contact.all()
    assert f[:, 2].sum() == pytest.approx(MARI2.total_mass * G, rel=1e-3)
    # Sole rectangle of each foot from Appendix A's corners (foot frame: y across, z along).
    half_w = max(c[1] for c in MARI2.corners)
    zs = [c[2] for c in MARI2.corners]
    pos = sim.corner_position
    for k in range(2):
        idx = slice(4 * k, 4 * k + 4)
        cop = (f[idx, 2] @ pos[idx]) / f[idx, 2].sum()
        centre = pos[idx].mean(axis=0)
        assert abs(cop[1] - centre[1]) <= half_w  # level feet: foot y is world y
        assert abs(cop[0] - centre[0]) <= (max(zs) - min(zs)) / 2
    drift = np.linalg.norm((sim.corner_position - corners0)[:, :2], axis=1)
    assert drift.max() < 1e-5  # 10 um in 0.5 s: the corners hold


# -- friction -----------------------------------------------------------------------------
def slope_run(angle: float, duration: float) -> tuple[Simulator, list[float], list[float]]:
    s = Simulator(terrain=Slope(angle))
    q_ref = s.stand_up_configuration(clearance=0.0, sole_pitch=-angle)
    s.reset(q_ref)
    up = s.terrain.uphill
    c0 = com(s, s.q)
    ts, along = [], []
    for _ in range(int(duration / H)):
        s.step(pd(s, q_ref))
        ts.append(s.t)
        along.append(float((com(s, s.q) - c0) @ up))
    return s, ts, along


def test_slope_below_friction_angle_holds() -> None:
    angle = 0.8 * math.atan(0.7)  # 28 deg
    s, _, along = slope_run(angle, 2.5)
    window = np.array(along[int(0.5 / H) :])  # 2 s after landing
    assert np.ptp(window) < 1e-3
    # No corner slides either: the anchors stay within the elastic deflection of the
    # tangential spring, m g sin / (8 k_t) per corner.
    load = s.mass * G * math.sin(angle) / 8
    assert np.max(np.abs(np.array(along))) < 1e-3 + 4 * load / s.contact_params.tangent_stiffness


def test_slope_above_friction_angle_slides() -> None:
    # 37.8 deg > atan(0.7) = 35 deg. (At 40 deg the stand-up posture would need an ankle
    # pitch of 1.224 rad, beyond the URDF's 1.2, whose limit spring now holds it.)
    angle = 0.66
    s, ts, along = slope_run(angle, 0.8)
    # A block sliding down an incline: a = g (sin - mu cos). Fit the CoM's distance along
    # the slope over 0.3 .. 0.8 s (after the landing's rocking has died out).
    t, x = np.array(ts), np.array(along)
    window = (t >= 0.3) & (t <= 0.8)
    accel = -2.0 * np.polyfit(t[window], x[window], 2)[0]
    assert x[-1] < -0.2  # slid by more than 20 cm
    assert accel == pytest.approx(G * (math.sin(angle) - 0.7 * math.cos(angle)), rel=0.02)


# -- energy -------------------------------------------------------------------------------
def test_energy_never_rises_through_impacts() -> None:
    """tau = 0, joint friction off: kinetic + gravity + spring energy is non-increasing.

    Semi-implicit Euler conserves a shadow energy that differs from E by O(h): for a spring
    f = -k x, E - E~ = (h/2) f . v. The tolerance is therefore (h/2) sum_c |f_c . v_c|,
    the largest over the run (a bound, computed from the run's forces and velocities).
    """
    s = Simulator(SimParams(joint_friction=0.0))
    q0 = s.standing_configuration(clearance=0.02)  # straight legs: lands, then tips slowly
    rng = np.random.default_rng(3)
    v0 = np.zeros(18)
    v0[6:] = rng.uniform(-0.2, 0.2, 12)
    s.reset(q0, v0)
    energies, power = [], []
    impacts = 0
    was = s.corner_contact.copy()
    for _ in range(int(0.4 / H)):
        s.step(np.zeros(12))
        energies.append(s.energy().total)
        v_world = s._contacts.state[1]  # corner velocities, terrain (= world) frame
        f = s._contacts.force
        power.append(float(np.sum(np.abs(np.sum(f * v_world, axis=0)))))
        impacts += int(np.sum(s.corner_contact & ~was))
        was = s.corner_contact.copy()
    e = np.array(energies)
    rise = e - np.minimum.accumulate(e)
    tol = H / 2 * max(power) * 2  # both ends of the interval
    assert impacts >= 8 and s.corner_contact.any()  # it landed and rests on corners
    assert e[-1] < e[0]  # the dampers took energy
    assert rise.max() <= tol, (rise.max(), tol)


# -- determinism --------------------------------------------------------------------------
def test_bit_identical_runs() -> None:
    def run() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s = Simulator()
        q_ref = s.stand_up_configuration(clearance=0.01)
        s.reset(q_ref)
        rng = np.random.default_rng(11)
        forces = []
        for _ in range(600):
            s.step(pd(s, q_ref) + rng.normal(0.0, 5.0, 12))
            forces.append(s.corner_force)
        h = s.history()
        return h.q, h.v, np.array(forces)

    a, b = run(), run()
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)


# -- forward dynamics ---------------------------------------------------------------------
def test_aba_and_crba_agree() -> None:
    q_ref = Simulator().stand_up_configuration(clearance=0.0)
    runs = []
    for dyn in ("aba", "crba"):
        s = Simulator(SimParams(dynamics=dyn))
        s.reset(q_ref)
        for _ in range(300):
            s.step(pd(s, q_ref))
        runs.append(s.v)
    assert np.allclose(runs[0], runs[1], rtol=0, atol=1e-8)


# -- terrains -----------------------------------------------------------------------------
class _GeneralSlope(Terrain):
    """A slope that hides its plane: drives the world-frame (per-corner normal) law."""

    def __init__(self, angle: float) -> None:
        self._s = Slope(angle)

    def height(self, x, y):  # noqa: ANN001, ANN201
        return self._s.height(x, y)

    def normal(self, x, y):  # noqa: ANN001, ANN201
        return self._s.normal(x, y)


def test_general_terrain_law_matches_plane_law() -> None:
    angle = 0.2
    out = []
    for terrain in (Slope(angle), _GeneralSlope(angle)):
        s = Simulator(terrain=terrain)
        q_ref = s.stand_up_configuration(clearance=0.005, sole_pitch=-angle)
        s.reset(q_ref)
        for _ in range(600):
            s.step(pd(s, q_ref))
        out.append((s.q, s.corner_force, s.energy().total))
    assert np.allclose(out[0][0], out[1][0], atol=1e-9)
    assert np.allclose(out[0][1], out[1][1], atol=1e-5)
    assert out[0][2] == pytest.approx(out[1][2], abs=1e-6)


def test_standing_on_a_step_and_running_into_it() -> None:
    step = Step(rise=0.05, edge=-0.3)  # everything at x > -0.3 is 5 cm up
    s = Simulator(terrain=step)
    q_ref = s.stand_up_configuration(clearance=0.002)
    s.reset(q_ref)
    assert s.corner_position[:, 2].min() == pytest.approx(0.052)
    for _ in range(int(1.0 / H)):
        s.step(pd(s, q_ref))
    assert s.corner_force[:, 2].sum() == pytest.approx(s.mass * G, rel=2e-2)
    # Feet straddling the edge, placed at the lower level: the front corners are inside
    # the step's block, 5 cm below its top (nearer than the riser, 8 cm behind them),
    # beyond the 2 cm bound.
    s2 = Simulator(terrain=Step(rise=0.05, edge=0.05))
    q = s2.standing_configuration(clearance=0.0)
    q[2] -= 0.05
    with pytest.raises(SimulationDiverged) as err:
        s2.reset(q)
    assert err.value.cause == "penetration"


def test_the_riser_pushes_a_toe_back_not_up() -> None:
    """The robot moving at 0.5 m/s, 1 cm up, toes 5 mm short of a 5 cm step, 0.3 s: the corners
    that meet the riser feel its normal (-x), with vertical and lateral parts no larger
    than friction's mu |f_x|, and stay below the step's top (the old law measured them
    from the top, 4 cm deep, and threw the foot up or ended the run)."""
    probe = Simulator()
    q_ref = probe.stand_up_configuration(clearance=0.01)
    probe.reset(q_ref)
    edge = probe.corner_position[:, 0].max() + 0.005
    s = Simulator(SimParams(energy_ledger=True), terrain=Step(rise=0.05, edge=edge))
    v0 = np.zeros(18)
    v0[0] = 0.5
    s.reset(q_ref, v0)
    e0 = s.energy().total
    mu, hits, reach = s.contact_params.mu, 0, []
    for _ in range(int(0.3 / H)):  # hits the riser in 10 ms, lands, stands
        s.step(pd(s, q_ref))
        reach.append(s.corner_position[:, 0].max() - edge)
        at_riser = s.corner_contact & (s.corner_position[:, 0] > edge)
        for f, p in zip(s.corner_force[at_riser], s.corner_position[at_riser], strict=True):
            hits += f[0] < -1.0
            assert f[0] <= 0.0  # pushed back (or, leaving, zero: the damper never pulls)
            assert abs(f[2]) <= mu * abs(f[0]) * (1 + 1e-9) + 1e-9  # friction only
            assert abs(f[1]) <= mu * abs(f[0]) * (1 + 1e-9) + 1e-9
            assert p[2] < 0.05  # not on the step
    assert hits > 10
    assert 0.0 < max(reach) < 0.005  # into the riser, and held: < 5 mm (the 0.5 m/s foot)
    ledger = s.ledger()  # the world-frame law's ledger closes too (measured: 8e-4)
    assert abs(ledger.residual(e0, s.energy().total)) < 5e-3 * ledger.throughput
    # Depth is continuous across the edge below the lower level (the riser ends there).
    below = np.array([[edge - 1e-7, 0.0, -5e-4], [edge + 1e-7, 0.0, -5e-4]])
    depth, n = s.terrain.penetration(below)
    assert np.allclose(depth, 5e-4) and np.allclose(n, [0.0, 0.0, 1.0])
    depth, n = s.terrain.penetration(np.array([[edge + 0.003, 0.0, 0.02], [edge + 0.03, 0, 0.045]]))
    assert np.allclose(depth, [0.003, 0.005]) and np.allclose(n, [[-1, 0, 0], [0, 0, 1]])
    down = Step(rise=-0.05, edge=0.0)  # a step down: its riser faces +x
    depth, n = down.penetration(np.array([[-0.004, 0.0, -0.02], [0.1, 0.0, -0.06]]))
    assert np.allclose(depth, [0.004, 0.01]) and np.allclose(n, [[1, 0, 0], [0, 0, 1]])


# -- advisor ------------------------------------------------------------------------------
@pytest.mark.parametrize("k,c,m", [(1e6, 1000.0, 0.6), (1e6, 0.0, 10.75), (2e4, 2000.0, 3.0)])
def test_advisor_bound_is_the_unit_circle(k: float, c: float, m: float) -> None:
    """The advised h_max puts an eigenvalue of the semi-implicit Euler step on |z| = 1."""
    adv = ContactAdvice.of(k, c, m, H)

    def radius(h: float) -> float:
        step = np.array([[1 - h * h * k / m, h * (1 - h * c / m)], [-h * k / m, 1 - h * c / m]])
        return float(np.max(np.abs(np.linalg.eigvals(step))))

    assert radius(adv.max_dt * 0.999) < 1.0 + 1e-12
    assert radius(adv.max_dt * 1.001) > 1.0 + 1e-6
    assert adv.natural_frequency == pytest.approx(math.sqrt(k / m))
    assert adv.damping_ratio == pytest.approx(c / (2 * math.sqrt(k * m)))
    assert ContactAdvice.of(k, c, adv.min_mass, H).max_dt == pytest.approx(H)


def _stiffest_corner_mass(s: Simulator, q: np.ndarray) -> float:
    """k / omega_max^2 of an isotropic contact (stiffness k on all axes) at all 8 corners."""
    model, data = s.model, s.model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    JtJ = np.zeros((18, 18))
    for side in ("r", "l"):
        for name in corner_frames(side):
            J = pin.getFrameJacobian(model, data, model.getFrameId(name), pin.LOCAL_WORLD_ALIGNED)
            JtJ += J[:3].T @ J[:3]
    return 1.0 / float(np.max(np.linalg.eigvals(np.linalg.solve(M, JtJ)).real))


def test_advisor_bound_confirmed_by_running_above_and_below() -> None:
    """Isotropic contact, free joints: damping is then proportional to stiffness and the
    linearized robot splits into independent mass-spring-damper modes; the stiffest mode's
    mass per corner (generalized eigenproblem, plain linear algebra) goes to the advisor.
    Just below its h_max the plant rings down; just above, it chatters (the period-two
    mode grows until corners lift off: the second difference of v stays large)."""
    k, c = 1e6, 1000.0
    iso = ContactParams(stiffness=k, damping=c, tangent_stiffness=k, tangent_damping=c)
    probe = Simulator(contact=iso)
    q0 = probe.standing_configuration(clearance=0.0)
    h_max = ContactAdvice.of(k, c, _stiffest_corner_mass(probe, q0), H).max_dt
    rng = np.random.default_rng(0)
    v0 = np.zeros(18)
    v0[6:] = rng.normal(0.0, 0.01, 12)
    ringing = {}
    for factor in (0.95, 1.05):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ContactStabilityWarning)
            # The collapsing straight knees reach their 0.05 rad stop in the last 20
            # steps: a soft stop (100 N m/rad) keeps the joints free, as the linearization
            # assumes; the stiff default's jolt would swamp the measure.
            prm = SimParams(
                dt=factor * h_max, joint_friction=0.0, limit_stiffness=100.0, limit_damping=0.0
            )
            s = Simulator(prm, contact=iso)
        s.reset(q0, v0)
        vs = []
        for _ in range(int(0.1 / s.params.dt)):
            s.step(np.zeros(12))
            vs.append(s.v)
        v = np.array(vs[-12:])
        ringing[factor] = float(np.max(np.abs(v[2:] - 2 * v[1:-1] + v[:-2])))
    assert ringing[0.95] < 1e-2
    assert ringing[1.05] > 0.1


def test_advisor_warns_above_the_bound() -> None:
    with pytest.warns(ContactStabilityWarning):
        Simulator(contact=ContactParams(damping=5000.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error", ContactStabilityWarning)
        Simulator(contact=ContactParams.appendix_a())  # soft: stable at 0.5 ms


# -- failing loudly -----------------------------------------------------------------------
@pytest.mark.parametrize(
    "tau",
    [np.full(12, np.nan), np.r_[np.zeros(11), np.inf], np.zeros(11), np.zeros((12, 1)), "x"],
)
def test_bad_torque_raises_and_keeps_state(sim: Simulator, tau: object) -> None:
    sim.reset()
    for _ in range(10):
        sim.step(np.zeros(12))
    q, t = sim.q, sim.t
    with pytest.raises(SimulationDiverged) as err:
        sim.step(tau)  # type: ignore[arg-type]
    assert err.value.cause == "torque" and err.value.time == t
    assert np.array_equal(sim.q, q) and len(err.value.history) == 11
    sim.step(np.zeros(12))  # a bad torque is refused, not fatal


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning")
def test_state_blowing_up_raises_with_history() -> None:
    sim = Simulator(SimParams(saturate=False))  # saturated, 1e308 N m would be 300
    sim.reset()
    for _ in range(5):
        sim.step(np.zeros(12))
    with pytest.raises(SimulationDiverged) as err:
        for _ in range(100):
            sim.step(np.full(12, 1e308))  # M^-1 tau overflows: inf in v
    e = err.value
    assert e.cause == "state" and "not finite" in str(e)
    assert np.all(np.isfinite(e.history.q)) and np.all(np.isfinite(e.history.v))
    assert e.history.t[-1] == pytest.approx(e.time - H)
    assert np.all(np.isfinite(sim.q))  # rolled back to the last finite state
    with pytest.raises(SimulationDiverged):
        sim.step(np.zeros(12))  # stays failed until reset
    sim.reset()
    sim.step(np.zeros(12))


def test_deep_penetration_raises(sim: Simulator) -> None:
    v = np.zeros(18)
    v[2] = -30.0  # 15 mm per step: through the 20 mm bound in two steps
    sim.reset(sim.standing_configuration(clearance=1e-3), v)
    with pytest.raises(SimulationDiverged) as err:
        for _ in range(10):
            sim.step(np.zeros(12))
    e = err.value
    assert e.cause == "penetration" and "mm deep" in str(e)
    assert e.history.t[-1] == pytest.approx(e.time)
    assert np.array_equal(e.history.q[-1], e.q)


def test_bad_state_is_refused(sim: Simulator) -> None:
    q = sim.standing_configuration()
    with pytest.raises(ValueError):
        sim.reset(q[:-1])
    q_nan = q.copy()
    q_nan[9] = np.nan
    with pytest.raises(ValueError):
        sim.reset(q_nan)
    sim.reset()


def test_flat_is_z0(sim: Simulator) -> None:
    flat = Flat(0.1)
    assert np.all(flat.height(np.zeros(3), np.ones(3)) == 0.1)
    assert np.allclose(flat.normal(0.0, 0.0), [0, 0, 1])


# -- URDF limits --------------------------------------------------------------------------
def test_knee_limit_holds_in_flight() -> None:
    """+200 N m on r_knee for 1 s in flight: the knee stops at its 0.05 rad limit.

    Bound by energy: in free flight gravity does no work on the relative motion, so the
    limit spring's energy at the deepest overshoot d is at most the torque's work,
    k d^2 / 2 <= tau (travel + d), whence d <= (tau + sqrt(tau^2 + 2 k tau travel)) / k
    (24 mrad for k = 5e4; dampers only lower it). At rest the spring alone holds the
    torque: d = tau / k (4 mrad).
    """
    s = Simulator()
    knee = s.joint_names.index("r_knee")
    lower, upper = s.position_lower[knee], s.position_upper[knee]
    s.reset(s.standing_configuration(clearance=6.0))  # 1 s of fall: 4.9 m
    tau = np.zeros(12)
    tau[knee] = 200.0
    k = s.params.limit_stiffness
    travel = upper - s.q[7 + knee]
    tol = (200.0 + math.sqrt(200.0**2 + 2 * k * 200.0 * travel)) / k
    qs = []
    for _ in range(int(1.0 / H)):
        s.step(tau)
        qs.append(s.q[7 + knee])
    qs = np.array(qs)
    assert not s.corner_contact.any()
    assert qs.max() > upper  # it did reach the limit
    assert lower - tol <= qs.min() and qs.max() <= upper + tol * 1.01  # 1 %: the O(h) shadow
    assert qs.max() - upper > 0.5 * tol  # the bound is not loose by more than 2
    assert s.limit_active[knee] and s.limit_active.sum() == 1
    assert qs[-1] - upper == pytest.approx(200.0 / k, rel=1e-3)
    assert not s.saturated.any()  # 200 < 300 N m


def test_torque_saturates_at_the_effort_limit() -> None:
    """3000 N m on r_knee (effort 300) moves the robot exactly as 300 N m does."""
    runs = {}
    for value in (3000.0, 300.0, -3000.0, -300.0):
        s = Simulator()
        knee = s.joint_names.index("r_knee")
        assert s.effort_limit[knee] == 300.0
        s.reset(s.stand_up_configuration(clearance=1.0))
        tau = np.zeros(12)
        tau[knee] = value
        flags = []
        for _ in range(200):
            s.step(tau)
            flags.append(s.saturated.copy())
        runs[value] = (s.history().q, np.array(flags))
    for big, limit in ((3000.0, 300.0), (-3000.0, -300.0)):
        assert np.array_equal(runs[big][0], runs[limit][0])
        assert runs[big][1][:, knee].all() and runs[big][1].sum() == 200
        assert not runs[limit][1].any()  # at the limit is not beyond it
    assert not np.array_equal(runs[300.0][0], runs[-300.0][0])
    # Unsaturated, the same 3000 N m moves it differently (the clip did act).
    s = Simulator(SimParams(saturate=False))
    s.reset(s.stand_up_configuration(clearance=1.0))
    tau = np.zeros(12)
    tau[knee] = 3000.0
    for _ in range(200):
        s.step(tau)
    assert not np.allclose(s.history().q, runs[3000.0][0]) and not s.saturated.any()


def test_limit_advisor_bound_confirmed_by_running() -> None:
    """A limit spring on the ankle roll, pressed in flight by a constant torque: just below
    the advised h_max (at the joint's effective inertia 1 / (M^-1)_jj, damping c + D) it
    rings down to tau / k; just above, the period-two mode grows."""
    probe = Simulator()
    j = probe.joint_names.index("r_ankle_roll")
    k, c = 5.0e4, 10.0
    inertia = 1.0 / np.linalg.inv(_mass_matrix(probe, probe.stand_up_configuration()))[6 + j, 6 + j]
    assert inertia == pytest.approx(probe.joint_inertia[j], rel=1e-12)
    h_max = ContactAdvice.of(k, c + MARI2.joint_friction, inertia, H).max_dt
    assert probe.limit_advice[j].max_dt == pytest.approx(h_max, rel=1e-12)
    assert probe.limit_advice[j].stable  # the defaults at 0.5 ms
    spread = {}
    for factor in (0.9, 1.1):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ContactStabilityWarning)
            s = Simulator(SimParams(dt=factor * h_max, limit_stiffness=k, limit_damping=c))
        q0 = s.stand_up_configuration(clearance=2.0)
        q0[7 + j] = s.position_upper[j]  # at the limit
        s.reset(q0)
        tau = np.zeros(12)
        tau[j] = 20.0
        depth = []
        for _ in range(int(0.1 / s.params.dt)):
            s.step(tau)
            depth.append(s.q[7 + j] - s.position_upper[j])
        spread[factor] = float(np.ptp(depth[-20:]))
    assert spread[0.9] < 1e-2 * 20.0 / k
    assert spread[1.1] > 20.0 / k


def _mass_matrix(s: Simulator, q: np.ndarray) -> np.ndarray:
    M = pin.crba(s.model, s.model.createData(), q)
    return np.triu(M) + np.triu(M, 1).T


def test_limit_advisor_warns_above_the_bound() -> None:
    with pytest.warns(ContactStabilityWarning, match="joint limit of .*ankle_roll"):
        Simulator(SimParams(limit_stiffness=2e5))


# -- clear errors -------------------------------------------------------------------------
def test_huge_torque_is_named_a_velocity_blow_up() -> None:
    """1e6 N m unsaturated: named as a runaway state with its torque, not as a penetration
    of 1e17 mm; saturated (the default), the same command is clipped and runs."""
    s = Simulator(SimParams(saturate=False))
    with pytest.raises(SimulationDiverged) as err:
        for _ in range(10):
            s.step(np.full(12, 1e6))
    msg = str(err.value)
    assert err.value.cause == "state" and "velocity blow-up" in msg and "1e+06 N m" in msg
    assert "penetration" not in msg and "mm deep" not in msg
    assert err.value.time == pytest.approx(H)  # found at the first step
    s = Simulator()
    s.reset(s.stand_up_configuration(clearance=1.0))
    for _ in range(10):
        s.step(np.full(12, 1e6))
    assert s.saturated.all()


@pytest.mark.parametrize(
    "tau,word",
    [
        (np.zeros(12, dtype=complex), "complex"),
        (np.zeros(12) + 1e-3j, "complex"),
        (np.ones(12, dtype=bool), "boolean"),
        ([True] * 12, "boolean"),
        (np.array(["1"] * 12), "not numeric"),
    ],
)
def test_torque_types_are_named(sim: Simulator, tau: object, word: str) -> None:
    sim.reset()
    with pytest.raises(SimulationDiverged, match=word) as err:
        sim.step(tau)  # type: ignore[arg-type]
    assert err.value.cause == "torque"
    sim.step(np.zeros(12, dtype=int))  # integers are numbers
    sim.step(np.zeros(12, dtype=np.float32))


def test_urdf_path_errors_name_the_path(tmp_path) -> None:
    missing = tmp_path / "missing.urdf"
    with pytest.raises(FileNotFoundError, match="missing.urdf"):
        Simulator(SimParams(urdf_path=missing))
    with pytest.raises(IsADirectoryError, match=str(tmp_path)):
        Simulator(SimParams(urdf_path=tmp_path))
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(ValueError, match="bad.urdf"):
        Simulator(SimParams(urdf_path=bad))


@pytest.mark.parametrize(
    "field,value",
    [
        ("gravity", math.nan),
        ("gravity", math.inf),
        ("dt", math.inf),
        ("joint_friction", math.nan),
        ("limit_stiffness", math.nan),
        ("limit_stiffness", 0.0),
        ("limit_damping", -1.0),
        ("max_speed", math.inf),
        ("advisor_corner_mass", math.nan),
        ("mass_refresh", 0),
        ("mass_refresh", 2.5),
    ],
)
def test_non_finite_sim_params_are_refused(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        SimParams(**{field: value})


@pytest.mark.parametrize(
    "field",
    ["stiffness", "damping", "tangent_stiffness", "tangent_damping", "mu", "max_penetration"],
)
def test_non_finite_contact_params_are_refused(field: str) -> None:
    for value in (math.nan, math.inf):
        with pytest.raises(ValueError, match=field):
            ContactParams(**{field: value})


# -- energy ledger ------------------------------------------------------------------------
def ledger_run(dt: float, dampers: bool, duration: float) -> tuple[float, object, float]:
    """1 cm drop of the stand-up posture held by a PD, knee torques and a push.

    Returns (change of energy().total, ledger, residual)."""
    if dampers:
        prm, contact, kd = SimParams(dt=dt, energy_ledger=True), ContactParams(), KD
    else:
        prm = SimParams(dt=dt, energy_ledger=True, joint_friction=0.0, limit_damping=0.0)
        contact, kd = ContactParams(damping=0.0, tangent_damping=0.0), 0.0
    s = Simulator(prm, contact)
    q_ref = s.stand_up_configuration(clearance=0.01)
    s.reset(q_ref)
    if dampers:
        s.add_push(Push(force=(0.0, 150.0, 0.0), start=0.3, duration=0.1))
    knees = [s.joint_names.index(n) for n in ("l_knee", "r_knee")]
    e0 = s.energy().total
    for _ in range(int(round(duration / dt))):
        tau = KP * (q_ref[7:] - s.q[7:]) - kd * s.v[6:]
        if dampers:  # the knees pumped: work in and out, feet rocking and slipping
            tau[knees[0]] += 200.0 * math.sin(6 * math.pi * s.t)
            tau[knees[1]] += 400.0 * math.sin(4 * math.pi * s.t)
        s.step(tau)
    ledger = s.ledger()
    de = s.energy().total - e0
    return de, ledger, ledger.residual(e0, e0 + de)


def test_energy_balance_closes_to_first_order() -> None:
    """Work of torques and pushes minus each named dissipation is the change of energy().

    The residual is the scheme's own error (forces held over the step, M(q) moving): O(h),
    so it must at least halve with h, and be small against the energy moved through the
    ledger (the sum over steps of every term's magnitude). Measured: 5.0e-3 of it at
    0.5 ms, 1.9e-3 at 0.25 ms."""
    rel = {}
    for dt in (H, H / 2):
        de, ledger, res = ledger_run(dt, dampers=True, duration=1.0)
        terms = [ledger.torque_work, ledger.push_work, ledger.joint_friction]
        terms += [ledger.normal_damping, ledger.tangent_damping, ledger.slip]
        assert all(abs(x) > 0.1 for x in terms)  # each mechanism at work
        assert ledger.push_work == pytest.approx(-0.98, abs=0.02)  # pushed against its drift
        assert ledger.joint_friction > 0 and ledger.normal_damping > 0
        assert ledger.tangent_damping > 0
        rel[dt] = abs(res) / ledger.throughput
    assert rel[H] < 1e-2 and rel[H / 2] < 1e-2
    assert rel[H / 2] / rel[H] < 0.6  # first order (or better) in h


def test_drop_without_dampers_loses_what_the_anchors_drop() -> None:
    """Every damper at zero (contacts, joint friction, limits, no D in the PD), a 1 cm drop
    of the PD-held robot: about 9 J go in 1 s, to the tangential springs forgotten at
    lift-offs and anchor resets (the slip ledger); the rest is the scheme's O(h) residual.

    Undamped, the corners chatter (about 480 lift-offs in the second) and each contact
    event costs the scheme an O(h) error: measured, the residual is 1.5 J of the 8.1 J
    lost at 0.5 ms and 0.41 J of 9.0 J at 0.25 ms (the bounds: 25 % and 10 %)."""
    res = {}
    for dt, bound in ((H, 0.25), (H / 2, 0.10)):
        de, ledger, r = ledger_run(dt, dampers=False, duration=1.0)
        for name in ("normal_damping", "tangent_damping", "joint_friction", "limit_damping"):
            assert abs(getattr(ledger, name)) < 1e-9  # round-off of spring part vs force
        assert de < -5.0
        dropped = ledger.slip + ledger.liftoff
        assert dropped > 0.8 * -de
        assert r == pytest.approx(de - (ledger.torque_work - dropped), abs=1e-9)
        assert abs(r) < bound * -de
        res[dt] = abs(r)
    assert res[H / 2] / res[H] < 0.6


# -- held mass matrix (the thesis's stepdivider) ------------------------------------------
def test_mass_refresh_one_is_aba_and_refresh_n_holds_h() -> None:
    """mass_refresh = 1: the CRBA path is ABA to 1e-10 on a standing run with contacts.
    mass_refresh = 100: H is the CRBA of the last refresh step's q (not of the current
    one), and each step's acceleration is H_held^-1 (tau - b_held + J^T f) with J^T f
    of the current state (one RNEA of the model without gravity, external forces only)."""
    q_ref = Simulator().stand_up_configuration(clearance=0.0)
    runs = {}
    for dyn, n in (("aba", 1), ("crba", 1), ("crba", 100)):
        s = Simulator(SimParams(dynamics=dyn, mass_refresh=n))
        s.reset(q_ref)
        for _ in range(150):
            s.step(pd(s, q_ref))
        runs[dyn, n] = s
    aba, crba = runs["aba", 1].history(), runs["crba", 1].history()
    assert np.allclose(aba.q, crba.q, rtol=0, atol=1e-10)
    assert np.allclose(aba.v, crba.v, rtol=0, atol=1e-10)
    held = runs["crba", 100]
    hist = held.history()
    q_refresh, v_refresh = hist.q[100], hist.v[100]  # the state at step 100
    M_refresh = _mass_matrix(held, q_refresh)
    assert np.allclose(held.mass_matrix, M_refresh, rtol=0, atol=1e-12)
    assert not np.allclose(held.mass_matrix, _mass_matrix(held, held.q), rtol=0, atol=1e-6)
    # Replay the last step from the history: q, v before it, tau and the contact wrench.
    s = Simulator(SimParams(dynamics="crba", mass_refresh=100))
    s.reset(hist.q[-2], hist.v[-2])  # senses the contacts of that state (fresh anchors)
    b = pin.nonLinearEffects(s.model, s.model.createData(), q_refresh, v_refresh)
    model0 = s.model.copy()
    model0.gravity.linear = np.zeros(3)
    z = np.zeros(18)
    ext = pin.rnea(model0, model0.createData(), hist.q[-2], z, z, s._fext)
    tau = np.zeros(18)
    tau[6:] = pd(s, q_ref) - s.params.joint_friction * hist.v[-2][6:]
    a = np.linalg.solve(M_refresh, tau - b - ext)
    s._n = 149  # not a refresh step: H and b stay those given below
    s._M_held[:] = M_refresh
    pin.crba(s.model, s.data, q_refresh)
    pin.cholesky.decompose(s.model, s.data)
    s._nle[:] = b
    s.step(pd(s, q_ref))
    assert np.allclose((s.v - hist.v[-2]) / H, a, rtol=1e-9, atol=1e-6)


def test_energy_balance_at_a_joint_limit() -> None:
    """No gravity, +200 N m on r_knee for 0.3 s: the knee hits its stop and rings down;
    the ledger names the limit damper's share and closes to O(h)."""
    rel = {}
    for dt in (H, H / 2):
        s = Simulator(SimParams(dt=dt, gravity=0.0, energy_ledger=True))
        knee = s.joint_names.index("r_knee")
        s.reset(s.standing_configuration(clearance=1.0))
        e0 = s.energy().total
        tau = np.zeros(12)
        tau[knee] = 200.0
        for _ in range(int(round(0.3 / dt))):
            s.step(tau)
        ledger, e = s.ledger(), s.energy()
        assert s.limit_active[knee] and e.limit == pytest.approx(0.5 * 200.0**2 / 5e4, rel=1e-3)
        assert ledger.limit_damping > 0.1 * ledger.torque_work > 0.0
        rel[dt] = abs(ledger.residual(e0, e.total)) / ledger.throughput
    # The stop rings at omega = sqrt(k / I) = 1180 rad/s (straight knee in flight, 0.036 kg
    # m^2): omega h = 0.59 at 0.5 ms, and the scheme's shadow energy is off by ~omega h / 2
    # of the ringing's (measured: 1.4e-2 of the throughput at 0.5 ms, 1.0e-3 at 0.25 ms).
    assert rel[H] < 2e-2 and rel[H / 2] / rel[H] < 0.6
