"""The latency compensation (issue 12): the state predictor of :mod:`hybrid_walk.latency`.

Against an independent integration (the KKT system of the sole-constrained dynamics built
from Pinocchio's M, b, Jacobians and drift, solved by NumPy), against the plant's own
trajectory over the delay in a closed loop, zero delay as the identity, bad input, and a
walk that the baseline falls under with the torques 20 ms late.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hybrid_walk.controller import ControllerParams, WalkingController
from hybrid_walk.latency import LatencyParams, StatePredictor
from hybrid_walk.metrics import _roll_pitch, walk_figures
from hybrid_walk.model import RobotModel
from hybrid_walk.phase import Phase
from hybrid_walk.posture import stand_pose
from hybrid_walk.references import WalkReference
from hybrid_walk.scenarios import ROBUST_LATENCY, SCENARIOS, scenario, with_overrides

FRICTION = 5.0  # [N m s/rad], Appendix A's D


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


def _soles(robot: RobotModel) -> dict[str, int]:
    return dict(zip(robot.sides, robot.sole_ids, strict=True))


def _standing_state(robot: RobotModel, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The stand pose, and a random velocity that keeps both soles still (J v = 0)."""
    model, data = robot.model, robot.model.createData()
    q = stand_pose(model, 0.53, 0.0)
    J = np.vstack(
        [pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL) for fid in robot.sole_ids]
    )
    rng = np.random.default_rng(seed)
    v = rng.normal(scale=0.2, size=model.nv)
    v -= np.linalg.pinv(J) @ (J @ v)  # onto J's null space
    return q, v


def _independent(
    robot: RobotModel, q: np.ndarray, v: np.ndarray, torques: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """Semi-implicit Euler, both soles held, friction implicit, by NumPy's KKT solve.

    [[M + h D, -J^T], [J, 0]] [a; lambda] = [S^T tau - D v - b; -gamma], with J the soles'
    local Jacobians and gamma their local spatial acceleration at a = 0.
    """
    model, data = robot.model, robot.model.createData()
    nv = model.nv
    D = np.diag(np.r_[np.zeros(6), np.full(nv - 6, FRICTION)])
    limit = model.effortLimit[6:]
    for tau in torques:
        pin.forwardKinematics(model, data, q, v, np.zeros(nv))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        b = pin.nle(model, data, q, v)
        J = np.vstack([pin.getFrameJacobian(model, data, f, pin.LOCAL) for f in robot.sole_ids])
        gamma = np.concatenate(
            [pin.getFrameAcceleration(model, data, f, pin.LOCAL).vector for f in robot.sole_ids]
        )
        rhs = np.r_[np.zeros(6), np.clip(tau, -limit, limit)] - D @ v - b
        kkt = np.block([[M + h * D, -J.T], [J, np.zeros((12, 12))]])
        a = np.linalg.solve(kkt, np.r_[rhs, -gamma])[:nv]
        v = v + h * a
        q = pin.integrate(model, q, h * v)
    return q, v


def test_rollout_matches_an_independent_integration(robot: RobotModel) -> None:
    """One substep per period: the same scheme, another path; agreement to 1e-7.

    The torques: random ones of 30 N m around zero, one joint beyond its effort limit (the
    clip); 20 ms, 40 periods. Pinocchio's proximal solve (mu = 1e-10) is the only
    difference in the scheme: 1e-7 in q and v leaves a margin of some 100 over what it gives.
    """
    q, v = _standing_state(robot)
    params = LatencyParams(delay=0.02, substeps=40)
    predictor = StatePredictor(robot.model, _soles(robot), params, FRICTION)
    rng = np.random.default_rng(1)
    torques = rng.normal(scale=30.0, size=(40, 12))
    torques[:, 3] = 1e4  # beyond any effort limit: clipped
    q_pred, v_pred = predictor.rollout(q, v, torques, ("r", "l"))
    q_ref, v_ref = _independent(robot, q, v, torques, params.period)
    assert np.linalg.norm(pin.difference(robot.model, q_ref, q_pred)) < 1e-7
    assert np.linalg.norm(v_pred - v_ref) < 1e-7
    assert np.linalg.norm(v_pred - v) > 0.1  # the torques did move it


def test_rollout_holds_the_stance_soles(robot: RobotModel) -> None:
    """The constraint residual: soles still at t + d to 0.1 mm, 1 mrad (20 ms in 4 steps).

    J v = 0 at the start and J a + Jdot v = 0 throughout: only Euler's error in the
    drift term moves a sole, O(h d |v|^2) ~ 1e-5 m here.
    """
    q, v = _standing_state(robot)
    predictor = StatePredictor(robot.model, _soles(robot), LatencyParams(delay=0.02), FRICTION)
    torques = np.random.default_rng(2).normal(scale=30.0, size=(40, 12))
    q_pred, _ = predictor.rollout(q, v, torques, ("r", "l"))
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    before = [data.oMf[f].copy() for f in robot.sole_ids]
    pin.framesForwardKinematics(robot.model, data, q_pred)
    for f, placement in zip(robot.sole_ids, before, strict=True):
        error = pin.log6(placement.inverse() * data.oMf[f]).vector
        assert np.linalg.norm(error[0:3]) < 1e-4
        assert np.linalg.norm(error[3:6]) < 1e-3


def test_zero_delay_is_the_identity(robot: RobotModel) -> None:
    """latency.delay = 0: no predictor, torques bit-identical to the default controller's."""
    reference = WalkReference(speed=0.06)
    params = ControllerParams(latency=LatencyParams(delay=0.0, substeps=3))
    plain = WalkingController(reference, model=RobotModel())
    zero = WalkingController(reference, params=params, model=RobotModel())
    assert zero.predictor is None
    q, v = _standing_state(robot)
    forces = np.full(8, 100.0)
    for k in range(5):
        t = 5e-4 * k
        assert np.array_equal(plain.compute(t, q, v, forces).tau, zero.compute(t, q, v, forces).tau)


def test_every_preset_is_uncompensated() -> None:
    """The presets stay today's: no assumed latency, no predictor built."""
    for s in SCENARIOS.values():
        assert s.controller.latency == LatencyParams(), s.name
    assert with_overrides(scenario("forward"), ROBUST_LATENCY).controller.latency.delay == 0.02


def test_prediction_before_any_torque_is_the_measured_state(robot: RobotModel) -> None:
    q, v = _standing_state(robot)
    predictor = StatePredictor(robot.model, _soles(robot), LatencyParams(delay=0.01))
    q_pred, v_pred = predictor.predict(q, v, ("r", "l"))
    assert q_pred is q and v_pred is v


def test_bad_input_raises(robot: RobotModel) -> None:
    with pytest.raises(ValueError, match="latency.delay must be finite and >= 0"):
        LatencyParams(delay=-0.01)
    with pytest.raises(ValueError, match="not a multiple of the control period"):
        LatencyParams(delay=0.0012, period=5e-4)
    with pytest.raises(ValueError, match="latency.period"):
        LatencyParams(period=0.0)
    with pytest.raises(ValueError, match="latency.predictor"):
        LatencyParams(predictor="smith")
    with pytest.raises(ValueError, match="latency.substeps"):
        LatencyParams(substeps=0)
    with pytest.raises(ValueError, match="latency.contact_force"):
        LatencyParams(contact_force=-1.0)
    with pytest.raises(ValueError, match="nothing to predict"):
        StatePredictor(robot.model, _soles(robot), LatencyParams(delay=0.0))
    predictor = StatePredictor(robot.model, _soles(robot), LatencyParams(delay=0.01))
    with pytest.raises(ValueError, match="torques must have shape"):
        predictor.rollout(*_standing_state(robot), np.zeros((3, 12)), ("r", "l"))
    predictor.record(0.0, np.zeros(12))
    with pytest.raises(ValueError, match="set latency.period to the control period"):
        predictor.record(1e-3, np.zeros(12))  # ticks 1 ms apart, 0.5 ms assumed


# -- closed loop ------------------------------------------------------------------------
def _delayed(walk: str, duration: float, compensated: bool, every: int = 2):
    """``walk`` with the torques 20 ms late, the controller every ``every`` plant steps."""
    overrides = {**ROBUST_LATENCY} if compensated else {}
    overrides |= {
        "run.delay": "0.02",
        "run.duration": str(duration),
        "run.control_every": str(every),
        "controller.latency.period": str(every * 5e-4),
    }
    return with_overrides(scenario(walk), overrides)


def test_prediction_against_the_plant_trajectory() -> None:
    """The state the controller predicted at t against the plant's at t + 20 ms.

    Forward walk, torques 20 ms late, the compensated controller, 1.5 s (double support
    and the first single support), RMS over ticks: the trunk position moves 1.8-2.8 mm
    in 20 ms, the prediction misses it by 0.02 mm (bound: 1/20 of the motion); the trunk
    attitude turns 0.08-0.32 mrad, the prediction misses it by 0.05-0.06 mrad (bound: less
    than the motion, and 0.1 mrad). The plant's penalty contacts against the model's rigid
    soles leave this floor.
    """
    s = _delayed("forward", 1.5, compensated=True, every=1)
    controller, plant = s.build()
    model, n = controller.model.model, 40
    states, predicted, phases = [], [], []
    delay_line: list[np.ndarray] = []
    for _ in range(int(round(1.5 / plant.dt))):
        q, v = plant.q, plant.v
        out = controller.compute(plant.t, q, v, plant.corner_force[:, 2])
        states.append(q)
        predicted.append(controller.model.q.copy())  # the state the tick was computed at
        phases.append(out.phase)
        delay_line = delay_line or [out.tau] * n
        delay_line.append(out.tau)
        plant.step(delay_line.pop(0))
    for single in (False, True):
        hold, pred = [], []
        for k in range(n, len(states) - n, 10):
            if (phases[k] != Phase.DOUBLE) != single:
                continue
            truth = states[k + n]
            hold.append(pin.difference(model, states[k], truth)[0:6])
            pred.append(pin.difference(model, predicted[k], truth)[0:6])
        hold_rms = np.sqrt(np.mean(np.square(hold), axis=0))
        pred_rms = np.sqrt(np.mean(np.square(pred), axis=0))
        assert len(hold) > 20
        assert np.linalg.norm(pred_rms[0:3]) < 0.05 * np.linalg.norm(hold_rms[0:3])
        assert np.linalg.norm(pred_rms[3:6]) < min(1e-4, np.linalg.norm(hold_rms[3:6]))


def test_a_20ms_delay_the_baseline_falls_under_is_walked() -> None:
    """Forward, torques 20 ms late, the controller at 1 kHz (``ROBUST_LATENCY``).

    Today's controller falls within 1.2 s; compensated, it walks 2.5 s (its first step
    landed) with the nominal walk's figures: tilt below 0.5 deg (0.20 deg without delay),
    height error below 1 cm (0.52 cm).
    """
    base = _delayed("forward", 1.2, compensated=False).execute()
    assert base.outcome == "fell"
    s = _delayed("forward", 2.5, compensated=True)
    result = s.execute()
    assert result.ok, result.message
    roll, pitch = _roll_pitch(result.log["q"])
    assert np.degrees(np.max(np.abs(np.r_[roll, pitch]))) < 0.5
    t, z = result.log["t"], result.log["q"][:, 2]
    z_ref = result.log["trunk_ref"][:, 2]
    assert np.max(np.abs(z - z_ref)[t > 1.0]) < 0.01
    figures = walk_figures(result.log, s.direction)
    assert figures.touchdowns >= 1 and figures.clean_steps == figures.touchdowns
