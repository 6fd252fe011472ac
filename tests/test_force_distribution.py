"""Force distribution (4.19) against its constraints, exact wrenches and the uniqueness (4.21)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import qpsolvers

from hybrid_walk.force_distribution import (
    FALLBACK,
    ForceDistributionError,
    ForceDistributor,
    ForceQPParams,
    build_force_qp,
    check_solution,
    friction_pyramid,
    solve_force_qp,
    weighted_rows,
)
from hybrid_walk.model import RobotModel

MU_EFF = 0.7 * np.sqrt(2.0) / 2.0
OTHER_SOLVERS = [
    s for s in ("daqp", "quadprog", "proxqp", "piqp") if s in qpsolvers.available_solvers
]


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel()


def standing_state(robot: RobotModel, rng: np.random.Generator) -> np.ndarray:
    """Near-stance configuration with random bent joints and base pose."""
    q = robot.stance_configuration()
    q[0:3] += rng.uniform(-0.05, 0.05, 3)
    q[3:7] = pin.Quaternion(pin.exp3(rng.uniform(-0.1, 0.1, 3))).coeffs()
    q[7:] = rng.uniform(-0.3, 0.3, 12)
    return q


def feasible_forces(rng: np.random.Generator, n: int, margin: float = 0.9) -> np.ndarray:
    f = np.zeros((n, 3))
    f[:, 2] = rng.uniform(20.0, 200.0, n)
    f[:, 0:2] = rng.uniform(-margin, margin, (n, 2)) * MU_EFF * f[:, 2:3]
    return f.ravel()


@pytest.mark.parametrize("corners", [slice(0, 24), slice(0, 12), slice(12, 24)])
def test_solution_meets_constraints_and_reproduces_feasible_wrench(robot, corners) -> None:
    rng = np.random.default_rng(10)
    distributor = ForceDistributor(ForceQPParams(regularization=0.0))  # thesis's (4.19)
    default = ForceDistributor(ForceQPParams())
    for _ in range(20):
        robot.update(standing_state(robot, rng), np.zeros(robot.model.nv))
        K_base = robot.J_corners[corners, 0:6].T
        n = K_base.shape[1] // 3
        wrench = K_base @ feasible_forces(rng, n)
        solution = distributor.solve(K_base, wrench)
        f = solution.forces.reshape(-1, 3)
        scale = np.abs(f).max()
        assert f[:, 2].min() >= -1e-7 * scale  # (4.15)
        assert (np.abs(f[:, 0:2]) - MU_EFF * f[:, 2:3]).max() <= 1e-7 * scale  # (4.17)
        # A wrench the pyramid can produce is reproduced exactly (to the solver's tolerance).
        np.testing.assert_allclose(
            K_base @ solution.forces, wrench, atol=1e-7 * np.abs(wrench).max()
        )
        # The default min-norm regularization (eps = 1e-6) moves it by less than 1e-4 relative.
        regularized = default.solve(K_base, wrench).forces
        np.testing.assert_allclose(K_base @ regularized, wrench, atol=1e-4 * np.abs(wrench).max())


def test_minimum_normal_force_is_kept(robot) -> None:
    """With min_normal_force, (4.15) keeps its rows: every f_z stays above it, even when the
    wrench asks for less (two corners of each foot at 2 N)."""
    rng = np.random.default_rng(13)
    f_min = 15.0
    distributor = ForceDistributor(ForceQPParams(min_normal_force=f_min))
    for corners in (slice(0, 24), slice(0, 12)):
        for _ in range(10):
            robot.update(standing_state(robot, rng), np.zeros(robot.model.nv))
            K_base = robot.J_corners[corners, 0:6].T
            f_asked = np.zeros((K_base.shape[1] // 3, 3))
            f_asked[:, 2] = 150.0
            f_asked[0::4, 2] = f_asked[1::4, 2] = 2.0
            f = distributor.solve(K_base, K_base @ f_asked.ravel()).forces
            assert f.reshape(-1, 3)[:, 2].min() >= f_min - 1e-7 * np.abs(f).max()


def test_single_support_torques_are_unique(robot) -> None:
    """(4.21)-(4.22): any two force sets giving the wrench give the same stance torques."""
    rng = np.random.default_rng(11)
    for _ in range(20):
        robot.update(standing_state(robot, rng), np.zeros(robot.model.nv))
        J = robot.J_corners[0:12]  # right foot
        K_base, K_joints = J[:, 0:6].T, J[:, 6:].T
        f1 = feasible_forces(rng, 4)
        null = np.linalg.svd(K_base)[2][6:]  # 6 directions with K' n = 0
        f2 = f1 + null.T @ rng.normal(scale=50.0, size=6)
        np.testing.assert_allclose(K_base @ f2, K_base @ f1, atol=1e-9)
        np.testing.assert_allclose(K_joints @ f2, K_joints @ f1, atol=1e-9 * np.abs(f2).max())


@pytest.mark.skipif(not OTHER_SOLVERS, reason="no second QP solver installed")
@pytest.mark.parametrize("solver", OTHER_SOLVERS)
def test_two_solvers_give_the_same_single_support_torques(robot, solver) -> None:
    rng = np.random.default_rng(12)
    clarabel = ForceDistributor(ForceQPParams(solver="clarabel"))
    other = ForceDistributor(ForceQPParams(solver=solver))
    for _ in range(10):
        robot.update(standing_state(robot, rng), np.zeros(robot.model.nv))
        J = robot.J_corners[12:24]  # left foot
        K_base, K_joints = J[:, 0:6].T, J[:, 6:].T
        # A wrench the foot can only partly give: the least-squares optimum is still unique
        # in foot wrench, hence in torques, whatever forces each solver picks.
        wrench = K_base @ feasible_forces(rng, 4, margin=1.5)
        tau_a = K_joints @ clarabel.solve(K_base, wrench).forces
        tau_b = K_joints @ other.solve(K_base, wrench).forces
        np.testing.assert_allclose(tau_a, tau_b, atol=1e-5 * np.abs(tau_a).max())


def test_qp_problem_matches_the_thesis_objective(robot) -> None:
    """The Problem's cost is 1/2 |K' f - w|^2 up to a constant (and the tiny regularization)."""
    rng = np.random.default_rng(13)
    robot.update(standing_state(robot, rng), np.zeros(robot.model.nv))
    K_base = robot.J_corners[:, 0:6].T
    wrench = rng.normal(size=6) * 100
    params = ForceQPParams(regularization=0.0)
    problem = build_force_qp(K_base, wrench, params)
    for _ in range(5):
        f = rng.normal(size=24)
        cost = 0.5 * f @ problem.P @ f + problem.q @ f + 0.5 * wrench @ wrench
        assert cost == pytest.approx(0.5 * np.sum((K_base @ f - wrench) ** 2), rel=1e-12)
    G, h = friction_pyramid(8, 0.7, np.sqrt(2) / 2)
    np.testing.assert_array_equal(problem.G, G)
    solution = solve_force_qp(problem, K_base, wrench, ForceQPParams())
    assert solution.forces.shape == (24,)


def test_bad_inputs_and_failures(robot, monkeypatch) -> None:
    robot.update(robot.stance_configuration(), np.zeros(robot.model.nv))
    K_base = robot.J_corners[:, 0:6].T
    with pytest.raises(ValueError, match="not installed"):
        ForceQPParams(solver="no-such-solver")
    with pytest.raises(ValueError, match="6 x 3M"):
        build_force_qp(K_base[:, :5], np.zeros(6))
    with pytest.raises(ValueError, match="not finite"):
        build_force_qp(K_base, np.array([0, 0, np.nan, 0, 0, 0]))
    problem = build_force_qp(K_base, np.zeros(6))
    with pytest.raises(ForceDistributionError, match="violates") as info:
        check_solution(problem, np.tile([0.0, 0.0, -1.0], 8), 1e-7)
    assert info.value.problem is problem
    # A solver that fails: the documented fallback, flagged, inside the pyramid.
    distributor = ForceDistributor()
    weight = np.array([0.0, 0.0, 843.0, 0.0, 0.0, 0.0])
    monkeypatch.setattr(
        distributor,
        "solve",
        lambda *a: (_ for _ in ()).throw(ForceDistributionError("forced failure", problem)),
    )
    solution = distributor.solve_or_fallback(K_base, weight)
    assert solution.status == FALLBACK
    f = solution.forces.reshape(-1, 3)
    assert f[:, 2].min() >= 0.0 and (np.abs(f[:, 0:2]) <= MU_EFF * f[:, 2:3] + 1e-12).all()
    assert f[:, 2].sum() == pytest.approx(843.0, rel=1e-9)


def test_weighted_rows_take_moments_about_the_point() -> None:
    """T K', T w of :func:`weighted_rows` against the closed form n_r = n_o - r x F."""
    rng = np.random.default_rng(21)
    K_base = rng.normal(size=(6, 12))
    wrench = rng.normal(size=6)
    lever = rng.uniform(-0.3, 0.3, 3)
    weights = rng.uniform(0.1, 2.0, 6)
    K_t, w_t = weighted_rows(K_base, wrench, lever, weights)
    for A, B in ((K_t, K_base), (w_t[:, None], wrench[:, None])):
        moment = B[3:6] - np.cross(lever, B[0:3], axis=0)
        np.testing.assert_allclose(A, weights[:, None] * np.vstack((B[0:3], moment)), atol=1e-12)


def test_centroidal_weights_trade_force_for_moment(robot) -> None:
    """An unreachable wrench: the weighted QP as the same QP built by hand, its priorities kept.

    A horizontal force that one foot's CoP cannot balance about the CoM: with the moment
    rows (about the CoM) weighted 10 x the horizontal force rows, the moment residual
    about the CoM is smaller and the force residual larger than with the thesis's unit
    weights. The solution matches a dense QP (P = K'^T T^T T K') solved by another
    backend, built from the closed-form moment transfer, not from :func:`weighted_rows`.
    """
    rng = np.random.default_rng(22)
    robot.update(standing_state(robot, rng), np.zeros(robot.model.nv))
    K_base = robot.J_corners[12:24, 0:6].T  # left foot
    R = robot.data.oMi[1].rotation
    lever = (robot.data.com[0] - robot.q[0:3]) @ R
    weight = robot.mass * 9.81
    force = R.T @ np.array([0.4 * weight, 0.0, weight])  # 0.4 g forward: beyond the CoP
    wrench = np.r_[force, np.cross(lever, force)]  # no moment about the CoM
    weights = np.array([0.1, 0.1, 1.0, 1.0, 1.0, 1.0])
    plain = ForceDistributor(ForceQPParams()).solve(K_base, wrench).forces
    weighted = ForceDistributor(ForceQPParams(wrench_weights=tuple(weights), moment_point="com"))
    f = weighted.solve(K_base, wrench, lever).forces

    def about_com(f: np.ndarray) -> np.ndarray:
        r = K_base @ f - wrench
        return np.r_[r[0:3], r[3:6] - np.cross(lever, r[0:3])]

    assert np.linalg.norm(about_com(f)[3:]) < 0.2 * np.linalg.norm(about_com(plain)[3:])
    assert np.linalg.norm(about_com(f)[0:2]) > np.linalg.norm(about_com(plain)[0:2])
    skew = np.array([[0, -lever[2], lever[1]], [lever[2], 0, -lever[0]], [-lever[1], lever[0], 0]])
    T = np.diag(weights) @ np.block([[np.eye(3), np.zeros((3, 3))], [-skew, np.eye(3)]])
    A, b = T @ K_base, T @ wrench
    P = A.T @ A + 1e-6 * np.eye(12)
    G, h = friction_pyramid(4, 0.7, np.sqrt(2.0) / 2.0)
    solver = OTHER_SOLVERS[0] if OTHER_SOLVERS else "clarabel"
    reference = qpsolvers.solve_qp(P, -A.T @ b, G, h, solver=solver)
    np.testing.assert_allclose(f, reference, atol=1e-3 * weight)


def test_wrench_weights_are_checked() -> None:
    with pytest.raises(ValueError, match="qp.wrench_weights"):
        ForceQPParams(wrench_weights=(1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="qp.wrench_weights"):
        ForceQPParams(wrench_weights=(1.0, 1.0, 1.0, 1.0, 1.0, 0.0))
    with pytest.raises(ValueError, match="qp.moment_point"):
        ForceQPParams(moment_point="hip")
    about_com = ForceDistributor(ForceQPParams(moment_point="com"))
    with pytest.raises(ValueError, match="CoM's offset"):
        about_com.solve(np.ones((6, 12)), np.zeros(6))  # no lever given
