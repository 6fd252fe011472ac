"""Model layer: Mari-2's dynamics terms over Pinocchio, in the thesis's conventions.

Velocity conventions. Pinocchio's free-flyer velocity is the base twist in the *base*
frame: ``v[:3]`` is the velocity of the base origin and ``v[3:6]`` the angular velocity,
both expressed in the base frame. The thesis's generalized velocity (3.2) holds the same
two vectors expressed in the *world* frame: ``v_w = T^-1 v`` with ``T = diag(R^T, R^T, I)``
and R the base orientation. The terms :class:`RobotModel` returns (``H``, ``b``, ``K``,
``K_fc``) are Pinocchio's, for Pinocchio's v, which is what the simulator and the
controller use: the QP (4.19) and the laws built on them are the same in either
convention, since the base block of T is a rotation. :func:`to_thesis_convention`
converts them to the thesis's (the tests hold them so against the reference
recursion). The joint part of every vector is in Pinocchio's joint order: find joints
by name (:meth:`RobotModel.leg_v_indices`), never by offset.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from hybrid_walk.mari2 import MARI2, SIDES, URDF_PATH, Mari2, corner_frames, joint_name
from hybrid_walk.mari2 import sole_frame as _sole_frame


class ModelError(ValueError):
    """A robot description or a state that the model layer cannot use."""


def load_model(urdf_path: str | Path = URDF_PATH, gravity: float = MARI2.gravity) -> pin.Model:
    """Load a floating-base model (``JointModelFreeFlyer``) from a URDF, with clear errors."""
    path = Path(urdf_path)
    if not path.is_file():
        raise ModelError(f"URDF not found: {path}")
    try:
        model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"malformed URDF {path}: {exc}") from exc
    model.gravity.linear = np.array([0.0, 0.0, -gravity])
    return model


def frame_id(model: pin.Model, name: str) -> int:
    """Id of frame ``name``, or a :class:`ModelError` listing what exists."""
    if not model.existFrame(name):
        known = ", ".join(f.name for f in model.frames)
        raise ModelError(f"frame '{name}' not in model '{model.name}' (frames: {known})")
    return model.getFrameId(name)


def check_state(model: pin.Model, q: np.ndarray, v: np.ndarray) -> None:
    """Raise :class:`ModelError` unless q, v are finite arrays of the model's sizes.

    The base quaternion q[3:7] must be of unit norm (to 1e-9): Pinocchio uses it as is.
    """
    if not (isinstance(q, np.ndarray) and isinstance(v, np.ndarray)):
        raise ModelError(
            f"q and v must be numpy arrays, got {type(q).__name__}, {type(v).__name__}"
        )
    if q.shape != (model.nq,) or v.shape != (model.nv,):
        raise ModelError(
            f"q, v have shapes {q.shape}, {v.shape}; expected ({model.nq},), ({model.nv},)"
        )
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
        raise ModelError(f"state is not finite: q = {q}, v = {v}")
    norm = float(np.linalg.norm(q[3:7]))
    if abs(norm - 1.0) > 1e-9:
        raise ModelError(f"base quaternion q[3:7] has norm {norm:.12g}, expected 1")


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (np.cross costs some 20 us per call; this, 1)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def skew(x: np.ndarray) -> np.ndarray:
    """Cross-product matrix [x]x."""
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def to_thesis_convention(
    q: np.ndarray, v: np.ndarray, H: np.ndarray, b: np.ndarray, J: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Convert H, b and a Jacobian J from Pinocchio's v to the thesis's (3.2).

    With v = T v_w, T = diag(R^T, R^T, I): H_w = T^T H T, J_w = J T and
    b_w = T^T (b + H Tdot v_w), where Tdot v_w = (-w_b x v_b, 0, 0) (base frame).
    """
    R = pin.Quaternion(q[3:7]).normalized().matrix()
    n = len(v)
    T = np.eye(n)
    T[0:3, 0:3] = R.T
    T[3:6, 3:6] = R.T
    tdot_v = np.zeros(n)
    tdot_v[0:3] = cross3(v[0:3], v[3:6])
    H_w = T.T @ H @ T
    b_w = T.T @ (b + H @ tdot_v)
    return H_w, b_w, (None if J is None else J @ T)


class RobotModel:
    """Dynamics terms of a floating-base biped at one state, with its own ``pin.Data``.

    Call :meth:`update` with (q, v) (Pinocchio's convention), then read:

    - ``H`` (nv x nv): mass matrix (CRBA).
    - ``b`` (nv): bias C v + g (3.13) with the model's gravity.
    - ``K`` (nv x 24): K of (3.34), the transpose of ``J_corners``, the Jacobians of the
      8 foot corners (right 1..4, then left 1..4) in world-aligned axes: u = K f maps
      forces on the robot at the corners [N], world-aligned, to generalized forces.
    - ``K_fc`` (nv x 12): K_fc of (4.22), the transpose of ``J_soles``, the 6 x nv
      Jacobians of the foot centres (right, left) in world-aligned axes (linear velocity
      of the sole origin, then angular velocity); maps a wrench (force [N], moment about
      the sole origin [N m], world-aligned) to generalized forces.
    - ``Jcom`` (3 x nv), ``com`` (3): centre of mass and its Jacobian, world.
    - ``sole_rotation`` (2 x 3 x 3), ``sole_in_world`` (2 x 3), ``corner_in_world``
      (8 x 3) [m]: placements.
    """

    def __init__(
        self,
        urdf_path: str | Path = URDF_PATH,
        robot: Mari2 = MARI2,
        sides: tuple[str, ...] = SIDES,
    ) -> None:
        self.robot = robot
        self.model = load_model(urdf_path, robot.gravity)
        self.data = self.model.createData()
        self.sides = sides
        model, nv, ns = self.model, self.model.nv, len(sides)
        self.mass = float(sum(inertia.mass for inertia in model.inertias))
        self.sole_ids = [frame_id(model, _sole_frame(s)) for s in sides]
        self.corner_ids = [frame_id(model, f) for s in sides for f in corner_frames(s)]
        # Corner positions in their sole frame (constant), and the constant map from a
        # sole's local twist to its own twist and its corners' velocities, all local:
        # v_c = v_sole - [c]x w_sole.
        self.corner_in_sole = np.array(
            [
                model.frames[self.sole_ids[k]]
                .placement.actInv(model.frames[cid].placement)
                .translation
                for k in range(ns)
                for cid in self.corner_ids[4 * k : 4 * k + 4]
            ]
        ).reshape(ns, 4, 3)
        self._A = np.zeros((ns, 18, 6))
        for k in range(ns):
            self._A[k, 0:6] = np.eye(6)
            for c in range(4):
                rows = slice(6 + 3 * c, 9 + 3 * c)
                self._A[k, rows, 0:3] = np.eye(3)
                self._A[k, rows, 3:6] = -skew(self.corner_in_sole[k, c])
        self._J_local = np.zeros((ns, 6, nv))
        self._R = np.zeros((ns, 1, 3, 3))
        self.sole_rotation = self._R[:, 0]
        self._Rt = self.sole_rotation.transpose(0, 2, 1)  # a view: follows _R
        self._gravity = model.gravity.linear.copy()
        self.sole_in_world = np.zeros((ns, 3))
        self._stacked = np.zeros((ns, 6, 3, nv))
        self.J_soles = np.zeros((6 * ns, nv))
        self.J_corners = np.zeros((12 * ns, nv))
        self.K = self.J_corners.T
        self.K_fc = self.J_soles.T
        self._J_soles_view = self.J_soles.reshape(ns, 2, 3, nv)
        self._J_corners_view = self.J_corners.reshape(ns, 4, 3, nv)
        q0 = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        pin.computeAllTerms(model, self.data, q0, np.zeros(nv))
        self._symmetrize = not np.allclose(self.data.M, self.data.M.T)  # Pinocchio < 4
        # H, b and Jcom are views on this model's own pin.Data, refreshed by update().
        self.H = np.zeros((nv, nv)) if self._symmetrize else self.data.M
        self.b = self.data.nle
        self.Jcom = self.data.Jcom
        self._q_shape, self._v_shape = (model.nq,), (nv,)
        self._leg_v: dict[str, np.ndarray] = {}
        self.q = pin.neutral(model)
        self.v = np.zeros(nv)

    # -- indices -----------------------------------------------------------------------
    def joint_v_index(self, name: str) -> int:
        """Index in v of joint ``name``."""
        if not self.model.existJointName(name):
            raise ModelError(f"joint '{name}' not in model")
        return self.model.joints[self.model.getJointId(name)].idx_v

    def joint_q_index(self, name: str) -> int:
        """Index in q of joint ``name``."""
        if not self.model.existJointName(name):
            raise ModelError(f"joint '{name}' not in model")
        return self.model.joints[self.model.getJointId(name)].idx_q

    def leg_v_indices(self, side: str) -> np.ndarray:
        """Indices in v of D-H joints 1..6 of leg ``side`` (a read-only array)."""
        if side not in self._leg_v:
            idx = np.array([self.joint_v_index(joint_name(side, i)) for i in range(1, 7)])
            idx.flags.writeable = False
            self._leg_v[side] = idx
        return self._leg_v[side]

    def leg_q_indices(self, side: str) -> np.ndarray:
        """Indices in q of D-H joints 1..6 of leg ``side``."""
        return np.array([self.joint_q_index(joint_name(side, i)) for i in range(1, 7)])

    def stance_configuration(self, base_height: float | None = None) -> np.ndarray:
        """Q = 0 joints, level trunk, soles on z = 0 (straight legs) unless a height is given."""
        q = pin.neutral(self.model)
        q[2] = self.robot.leg_length if base_height is None else base_height
        return q

    # -- terms -------------------------------------------------------------------------
    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """Compute H, b, K, K_fc, Jcom and placements at (q, v)."""
        try:  # fast path of check_state; any doubt goes to the full check, which raises
            quat = q[3:7] @ q[3:7]
            ok = (
                q.shape == self._q_shape
                and v.shape == self._v_shape
                and math.isfinite(q @ q + v @ v)
                and abs(quat - 1.0) < 2e-9
            )
        except (AttributeError, TypeError, ValueError):
            ok = False
        if not ok:
            check_state(self.model, q, v)
        model, data = self.model, self.data
        self.q, self.v = q, v
        pin.computeAllTerms(model, data, q, v)  # M, nle, joint Jacobians, com, Jcom
        pin.updateFramePlacements(model, data)
        if self._symmetrize:
            self.H[:] = np.triu(data.M) + np.triu(data.M, 1).T
        R, J_local = self._R, self._J_local
        for k, fid in enumerate(self.sole_ids):
            J_local[k] = pin.getFrameJacobian(model, data, fid, pin.LOCAL)
            oMf = data.oMf[fid]
            R[k, 0] = oMf.rotation
            self.sole_in_world[k] = oMf.translation
        # Local twists of the soles and velocities of their corners, rotated to world axes.
        np.matmul(R, (self._A @ J_local).reshape(self._stacked.shape), self._stacked)
        self._J_soles_view[:] = self._stacked[:, 0:2]
        self._J_corners_view[:] = self._stacked[:, 2:6]

    @property
    def corner_in_world(self) -> np.ndarray:
        """Positions of the 8 corners (right 1..4, left 1..4), world [m]."""
        corners = self.corner_in_sole @ self._Rt + self.sole_in_world[:, None, :]
        return corners.reshape(-1, 3)

    @property
    def com(self) -> np.ndarray:
        """Centre of mass, world [m]."""
        return self.data.com[0].copy()

    def bias_with_gravity(self, gravity: np.ndarray) -> np.ndarray:
        """B of (3.13) with another gravity vector [m/s^2], world (e.g. (0, 0, -g_z)).

        Gravity's generalized force is linear in the gravity vector, -m Jcom^T g, so
        b(g) = b - m Jcom^T (g - g_model): the swing laws' virtual gravity (5.1), (6.10).
        """
        dg = np.asarray(gravity, dtype=float) - self._gravity
        if dg.shape != (3,) or not math.isfinite(dg @ dg):
            raise ModelError(f"gravity must be a finite 3-vector [m/s^2], got {gravity!r}")
        return self.b - (self.mass * dg) @ self.Jcom

    def world_bias(self, gravity: np.ndarray | None = None) -> np.ndarray:
        """Bias at zero *world-frame* base acceleration, the thesis's b of (3.13), Pinocchio's rows.

        Pinocchio's b is the bias at zero base-frame spatial acceleration; the thesis's
        zeroes the world-frame one (3.2), which adds H[:, :3] (v_b x w_b) (see
        :func:`to_thesis_convention`). The joint rows are then the thesis's b_3 exactly.
        With ``gravity``, as :meth:`bias_with_gravity`.
        """
        b = self.b if gravity is None else self.bias_with_gravity(gravity)
        v = self.v
        return b + self.H[:, 0:3] @ cross3(v[0:3], v[3:6])

    # -- velocity conventions -----------------------------------------------------------
    @staticmethod
    def velocity_to_world(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Pinocchio's v (base twist in base frame) to the thesis's (3.2) (world frame)."""
        R = pin.Quaternion(q[3:7]).normalized().matrix()
        v_w = np.array(v, dtype=float)
        v_w[0:3] = R @ v[0:3]
        v_w[3:6] = R @ v[3:6]
        return v_w

    @staticmethod
    def velocity_from_world(q: np.ndarray, v_w: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`velocity_to_world`."""
        R = pin.Quaternion(q[3:7]).normalized().matrix()
        v = np.array(v_w, dtype=float)
        v[0:3] = R.T @ v_w[0:3]
        v[3:6] = R.T @ v_w[3:6]
        return v
