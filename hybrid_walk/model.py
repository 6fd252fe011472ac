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
    if q.dtype.kind not in "fiu" or v.dtype.kind not in "fiu":
        raise ModelError(f"q and v must be real arrays, got dtypes {q.dtype}, {v.dtype}")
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
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def skew(x: np.ndarray) -> np.ndarray:
    """Cross-product matrix [x]x."""
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def _point_rows(p: np.ndarray, one: float = 1.0) -> np.ndarray:
    """[I, -[p]x]: a point p's velocity from a world spatial twist (v at the origin, w)."""
    return np.hstack([one * np.eye(3), -skew(p)])


class _FootPoints:
    """World-aligned Jacobians and positions of the soles and corners, in two products.

    ``pin.jacobianCenterOfMass`` leaves ``data.J``: the joint Jacobians as world spatial twists
    (velocity of the point at the world origin, angular velocity). Point p of a foot moves
    at v_O - [p]x w, over the joints that support the foot. The rows W of that map, for
    the soles (with their angular rows) and for the corners p_c = R c + p, are affine in
    the entries of the soles' placements T = [[R, p], [0, 1]]; so are the corner
    positions. One product with a constant map gives them from T, a second W data.J gives
    all Jacobian rows, and a constant mask keeps each foot's supporting columns.
    """

    def __init__(self, model: pin.Model, sole_ids: list[int], corner_in_sole: np.ndarray) -> None:
        ns, nc = corner_in_sole.shape[0], corner_in_sole.shape[1]
        self.T = np.zeros((ns, 4, 4))  # sole placements, world, homogeneous
        self.rows = 6 * ns + 3 * nc * ns  # soles (6 each), then corners (3 each)

        def derived(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            R, p, one = T[:, 0:3, 0:3], T[:, 0:3, 3], T[:, 3, 3]  # one = 1 in a placement
            corners = corner_in_sole @ R.transpose(0, 2, 1) + p[:, None, :]
            W = np.zeros((self.rows, 6))
            for k in range(ns):
                W[6 * k : 6 * k + 3] = _point_rows(p[k], one[k])
                W[6 * k + 3 : 6 * k + 6, 3:6] = one[k] * np.eye(3)
                for c in range(nc):
                    r = 6 * ns + 3 * (nc * k + c)
                    W[r : r + 3] = _point_rows(corners[k, c], one[k])
            return corners.ravel(), W.ravel()

        # Columns of the affine map: its value at each unit placement entry.
        images = [derived(E) for E in np.eye(16 * ns).reshape(16 * ns, ns, 4, 4)]
        corner_map = np.column_stack([c for c, _ in images])
        W_map = np.column_stack([w for _, w in images])
        ones = [16 * k + 15 for k in range(ns)]  # entries T_k[3, 3]
        self.W = (W_map[:, ones].sum(axis=1)).reshape(self.rows, 6)  # constant part
        self._W_flat = self.W.reshape(-1)
        self._varying = np.flatnonzero(np.abs(np.delete(W_map, ones, axis=1)).sum(axis=1))
        self.map = np.vstack([corner_map, W_map[self._varying]])
        self._out = np.zeros(self.map.shape[0])
        self.corner_in_world = self._out[0 : 3 * nc * ns].reshape(nc * ns, 3)
        self._W_values = self._out[3 * nc * ns :]
        self._T_flat = self.T.reshape(-1)
        # Columns of v that move each foot: its parent joint's supports (the universe aside).
        self.mask = np.zeros((self.rows, model.nv))
        for k, fid in enumerate(sole_ids):
            joints = [model.joints[j] for j in model.supports[model.frames[fid].parentJoint]]
            cols = [i for jm in joints[1:] for i in range(jm.idx_v, jm.idx_v + jm.nv)]
            self.mask[np.ix_(range(6 * k, 6 * k + 6), cols)] = 1.0
            first = 6 * ns + 3 * nc * k
            self.mask[np.ix_(range(first, first + 3 * nc), cols)] = 1.0
        self.J = np.zeros((self.rows, model.nv))  # soles' rows, then corners'

    def update(self, J_world: np.ndarray) -> None:
        """Positions and Jacobians from ``T`` (set by the caller) and data.J."""
        np.dot(self.map, self._T_flat, out=self._out)
        self._W_flat[self._varying] = self._W_values
        np.dot(self.W, J_world, out=self.J)
        np.multiply(self.J, self.mask, out=self.J)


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
      (8 x 3) [m]: placements, world.

    These (``com`` aside, a copy) are buffers that the next :meth:`update` overwrites: copy
    what you keep. ``q``, ``v`` are the arrays of the last update, kept, not copied. Of
    the model's ``data``, the joint placements ``oMi`` and the soles' ``oMf`` are current;
    other frames' ``oMf`` are not.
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
        # Corner positions in their sole frame [m] (constant).
        self.corner_in_sole = np.array(
            [
                model.frames[self.sole_ids[k]]
                .placement.actInv(model.frames[cid].placement)
                .translation
                for k in range(ns)
                for cid in self.corner_ids[4 * k : 4 * k + 4]
            ]
        ).reshape(ns, 4, 3)
        self._feet = _FootPoints(model, self.sole_ids, self.corner_in_sole)
        self.sole_rotation = self._feet.T[:, 0:3, 0:3]
        self.sole_in_world = self._feet.T[:, 0:3, 3]
        self.corner_in_world = self._feet.corner_in_world
        self.J_soles = self._feet.J[0 : 6 * ns]
        self.J_corners = self._feet.J[6 * ns :]
        self.K = self.J_corners.T
        self.K_fc = self.J_soles.T
        self._gravity = model.gravity.linear.copy()
        q0 = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        pin.crba(model, self.data, q0)
        self._symmetrize = not np.allclose(self.data.M, self.data.M.T)  # Pinocchio < 4
        # H, b and Jcom are views on this model's own pin.Data, refreshed by update().
        self.H = np.zeros((nv, nv)) if self._symmetrize else self.data.M
        self.b = self.data.nle
        self.Jcom = self.data.Jcom
        self._J_world = self.data.J  # joint Jacobians, world spatial twists
        self._q_shape, self._v_shape = (model.nq,), (nv,)
        self._leg_v: dict[str, np.ndarray] = {}
        self.q = pin.neutral(model)
        self.v = np.zeros(nv)
        self._world_term: np.ndarray | None = None  # H[:, :3] (v_b x w_b), see world_bias
        #: Centre of mass, world [m]: ``data.com[0]`` of the last update (a view into ``data``:
        #: never write to it).
        self.com_view = self.data.com[0]
        self._has_dynamics = False  # H and b computed at least once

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
    def update(self, q: np.ndarray, v: np.ndarray, dynamics: bool = True) -> None:
        """Compute H, b, K, K_fc, Jcom and placements at (q, v).

        With ``dynamics`` False, H, b and the world-bias term keep the values of the last
        update that computed them (the listing's ``stepdivider``); the kinematic terms
        (placements, K, K_fc, Jcom) are still computed at (q, v).
        """
        try:  # fast path of check_state; any doubt goes to the full check, which raises
            quat, size = q[3:7], q.dot(q) + v.dot(v)
            ok = (
                q.shape == self._q_shape
                and v.shape == self._v_shape
                and isinstance(size, float)  # float64 arrays (np.float64 is a float)
                and math.isfinite(size)
                and abs(quat.dot(quat) - 1.0) < 2e-9
            )
        except (AttributeError, TypeError, ValueError):
            ok = False
        if not ok:
            check_state(self.model, q, v)
        if not (dynamics or self._has_dynamics):
            raise ModelError("update(dynamics=False) needs an earlier update with dynamics")
        model, data, T = self.model, self.data, self._feet.T
        # Three passes: 1 us less than computeAllTerms, which adds what is not used here.
        try:
            if dynamics:
                pin.crba(model, data, q)  # M
                pin.nonLinearEffects(model, data, q, v)  # nle
            pin.jacobianCenterOfMass(model, data, q)  # com, Jcom, joint placements, data.J
        except Exception:
            check_state(self.model, q, v)  # names what the fast path let through
            raise
        self.com_view = data.com[0]  # (fetched once: each data.com[0] costs about 1 us)
        if dynamics:
            self._world_term = None  # computed on first use, from this update's v
            self._has_dynamics = True
        elif self._world_term is None:  # held with H and b: from the v they were computed at
            self.world_bias()
        self.q, self.v = q, v  # kept, not copied (0.5 us): do not change them in place
        if dynamics and self._symmetrize:
            self.H[:] = np.triu(data.M) + np.triu(data.M, 1).T
        for k, fid in enumerate(self.sole_ids):
            T[k] = pin.updateFramePlacement(model, data, fid).homogeneous
        self._feet.update(self._J_world)

    @property
    def com(self) -> np.ndarray:
        """Centre of mass, world [m]."""
        return self.data.com[0].copy()

    def bias_with_gravity(self, gravity: np.ndarray) -> np.ndarray:
        """B of (3.13) with another gravity vector [m/s^2], world (e.g. (0, 0, -g_z)).

        Gravity's generalized force is linear in the gravity vector, -m Jcom^T g, so
        b(g) = b - m Jcom^T (g - g_model): the swing laws' virtual gravity (5.1), (6.10).
        """
        try:
            dg = gravity - self._gravity  # a (3,) array, or a sequence numpy converts
            ok = dg.shape == (3,) and math.isfinite(dg.dot(dg))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ModelError(f"gravity must be a finite 3-vector [m/s^2], got {gravity!r}")
        return self.b - (self.mass * dg).dot(self.Jcom)

    def world_bias(self, gravity: np.ndarray | None = None) -> np.ndarray:
        """Bias at zero *world-frame* base acceleration, the thesis's b of (3.13), Pinocchio's rows.

        Pinocchio's b is the bias at zero base-frame spatial acceleration; the thesis's
        zeroes the world-frame one (3.2), which adds H[:, :3] (v_b x w_b) (see
        :func:`to_thesis_convention`). The joint rows are then the thesis's b_3 exactly.
        With ``gravity``, as :meth:`bias_with_gravity`.
        """
        b = self.b if gravity is None else self.bias_with_gravity(gravity)
        if self._world_term is None:  # once per update: the stance and swing rows share it
            v = self.v
            self._world_term = self.H[:, 0:3].dot(cross3(v[0:3], v[3:6]))  # .dot: @, cheaper
        return b + self._world_term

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
