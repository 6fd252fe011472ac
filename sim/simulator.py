"""The plant: Mari-2 on penalty foot-corner contacts, semi-implicit Euler at 0.5 ms.

Scheme (thesis (3.8)-(3.14), made symplectic): with the contact forces f evaluated at
(q, v),

    a  = FD(q, v, tau - D qdot_joints, f)      forward dynamics (3.12): ABA with f as
                                                external forces on the foot joints
    v+ = v + h a                               (3.11)
    q+ = q (+) h v+                            (3.8)-(3.10), (3.14): ``pin.integrate``,
                                                the exponential map on SE(3) x R^12

The base orientation moves by the exact rotation of angle h |omega| (3.14), as in the
thesis; unlike (3.8) the position uses the *updated* velocity (semi-implicit), which is
what makes the scheme symplectic and the penalty springs stable up to the step that
:mod:`sim.advisor` computes.

After every step the simulator evaluates the kinematics and the contact law at the new
state, so that ``t``, ``q``, ``v``, ``corner_force``, ``corner_contact`` all describe the
same instant; those forces act during the next step.

The simulator owns its ``pin.Model`` and ``pin.Data`` (built from the URDF; never the
controller's) and knows the robot only through :mod:`hybrid_walk.mari2` (URDF path, frame
and joint names, friction, gravity). Joints are found by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from hybrid_walk.mari2 import MARI2, SIDES, URDF_PATH, corner_frames, joint_names
from hybrid_walk.posture import stand_pose
from sim.advisor import ContactAdvice, advise
from sim.contact import ContactParams, CornerContacts
from sim.plant import PlantFailure
from sim.terrain import Flat, Terrain

#: Number of foot corners: right 1..4, then left 1..4.
N_CORNERS = 8


@dataclass(frozen=True)
class SimParams:
    """Integrator and plant parameters."""

    dt: float = 5e-4  # step h [s] (thesis: 0.5 ms)
    joint_friction: float = MARI2.joint_friction  # viscous, every joint [N m s/rad]
    gravity: float = MARI2.gravity  # [m/s^2], along -z
    dynamics: str = "aba"  # forward dynamics: "aba" (with fext) or "crba" (Cholesky)
    history_length: int = 4000  # most recent states kept for SimulationDiverged [steps]
    advisor_corner_mass: float | None = None  # [kg] for the stability warning; None: m / 8
    urdf_path: Path = URDF_PATH

    def __post_init__(self) -> None:
        if not (math.isfinite(self.dt) and self.dt > 0.0):
            raise ValueError(f"dt must be finite and > 0, got {self.dt}")
        if not (math.isfinite(self.joint_friction) and self.joint_friction >= 0.0):
            raise ValueError(f"joint_friction must be finite and >= 0, got {self.joint_friction}")
        if self.dynamics not in ("aba", "crba"):
            raise ValueError(f"dynamics must be 'aba' or 'crba', got {self.dynamics!r}")
        if self.history_length < 1:
            raise ValueError(f"history_length must be >= 1, got {self.history_length}")


@dataclass(frozen=True)
class Push:
    """An external force on the trunk, held constant over [start, start + duration)."""

    force: tuple[float, float, float]  # world-aligned [N]
    point: tuple[float, float, float] = (-0.05, 0.0, 0.25)  # in the trunk frame [m] (its CoM)
    start: float = 0.0  # [s]
    duration: float = 0.1  # [s]

    def __post_init__(self) -> None:
        vals = (*self.force, *self.point, self.start, self.duration)
        if len(self.force) != 3 or len(self.point) != 3 or not all(map(math.isfinite, vals)):
            raise ValueError(f"push needs finite 3-vectors and times, got {self}")
        if self.duration < 0.0:
            raise ValueError(f"push duration must be >= 0, got {self.duration}")


@dataclass(frozen=True)
class StateHistory:
    """Consecutive states, oldest first."""

    t: np.ndarray  # (n,) [s]
    q: np.ndarray  # (n, 19)
    v: np.ndarray  # (n, 18)

    def __len__(self) -> int:
        return len(self.t)


class SimulationDiverged(PlantFailure):
    """The plant cannot go on: bad torque, non-finite state, or too deep a penetration.

    Attributes:
        time: simulation time at which it happened [s] (start of the refused step for a
            bad torque, the reached state otherwise).
        cause: ``"torque"``, ``"state"`` or ``"penetration"``.
        history: the states up to that point (the last ``history_length``), oldest first;
            for ``"penetration"`` it ends with the offending state, for ``"state"`` with the
            last finite one.
        q, v: the offending state (None for a bad torque).
    """

    def __init__(
        self,
        time: float,
        cause: str,
        detail: str,
        history: StateHistory,
        q: np.ndarray | None = None,
        v: np.ndarray | None = None,
    ) -> None:
        super().__init__(f"simulation diverged at t = {time:.6f} s ({cause}): {detail}")
        self.time = time
        self.cause = cause
        self.detail = detail
        self.history = history
        self.q = q
        self.v = v


@dataclass(frozen=True)
class EnergyTerms:
    """Energy of the plant [J]."""

    kinetic: float
    gravity: float  # m g z_com (zero at z_com = 0)
    elastic: float  # stored in the contact springs (normal and tangential)

    @property
    def total(self) -> float:
        """Kinetic plus potential (gravity and contact springs) [J]."""
        return self.kinetic + self.gravity + self.elastic


@dataclass(frozen=True)
class StepReport:
    """A snapshot of the plant after a step (copies)."""

    t: float  # [s]
    q: np.ndarray  # (19,)
    v: np.ndarray  # (18,)
    corner_force: np.ndarray  # (8, 3) [N], on the robot, world, right 1..4 then left 1..4
    corner_contact: np.ndarray  # (8,) bool
    energy: EnergyTerms = field(repr=False)


def _skew(x: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


class Simulator:
    """Mari-2 on a terrain: ``step(tau)`` advances the state (q, v, t) by ``params.dt``.

    ``tau`` is the 12 joint torques [N m] in Pinocchio's joint order (:attr:`joint_names`,
    left leg first). Read-only outputs after each step: :attr:`t`, :attr:`q`, :attr:`v`,
    :attr:`corner_force` (8, 3), :attr:`corner_contact` (8,), :attr:`corner_position`,
    :meth:`energy`, :meth:`report`. Errors raise :class:`SimulationDiverged`; after a
    divergence every further :meth:`step` raises it again until :meth:`reset`.
    """

    def __init__(
        self,
        params: SimParams | None = None,
        contact: ContactParams | None = None,
        terrain: Terrain | None = None,
        q: np.ndarray | None = None,
        v: np.ndarray | None = None,
    ) -> None:
        self.params = params = params if params is not None else SimParams()
        self.contact_params = contact = contact if contact is not None else ContactParams()
        self.terrain = terrain if terrain is not None else Flat()
        model = pin.buildModelFromUrdf(str(params.urdf_path), pin.JointModelFreeFlyer())
        model.gravity.linear = np.array([0.0, 0.0, -params.gravity])
        self.model = model
        self.data = model.createData()
        self._data_e = model.createData()  # for energies: never disturbs the stepping data
        self.nq, self.nv = model.nq, model.nv
        self.mass = float(sum(inertia.mass for inertia in model.inertias))
        # Joints by name; the 12 revolute joints fill v[6:] in model order.
        self.joint_names: list[str] = [model.names[j] for j in range(2, model.njoints)]
        if sorted(self.joint_names) != sorted(joint_names()):
            raise ValueError(f"URDF joints {self.joint_names} are not Mari-2's {joint_names()}")
        for name in self.joint_names:
            jm = model.joints[model.getJointId(name)]
            if jm.nv != 1 or jm.idx_v != 6 + self.joint_names.index(name):
                raise ValueError(f"joint {name} is not a 1-dof joint in model order")
        # Feet (right, left): the joint carrying each foot's corners, and the corner offsets
        # in that joint's frame (constant).
        self._foot_joint: list[int] = []
        offsets = np.zeros((2, 4, 3))
        for f, side in enumerate(SIDES):
            parents = set()
            for c, name in enumerate(corner_frames(side)):
                if not model.existFrame(name):
                    raise ValueError(f"frame {name} not in {params.urdf_path}")
                frame = model.frames[model.getFrameId(name)]
                parents.add(frame.parentJoint)
                offsets[f, c] = frame.placement.translation
            if len(parents) != 1:
                raise ValueError(f"corners of foot {side} hang on several joints: {parents}")
            self._foot_joint.append(parents.pop())
        self.corner_offsets = offsets
        self._build_buffers()
        self.pushes: list[Push] = []
        self.reset(q, v)
        #: Mass per corner standing on all eight [kg]: m / 8.
        self.static_corner_mass = self.mass / N_CORNERS
        #: Mass per corner of the stiffest contact mode [kg], a foot rocking on its corners:
        #: 1 / (largest generalized eigenvalue of sum_c n n^T-Jacobian products against M),
        #: stand-up posture, all corners touching.
        self.rocking_corner_mass = self._rocking_corner_mass()
        mass = params.advisor_corner_mass
        if mass is None:
            mass = min(self.static_corner_mass, self.rocking_corner_mass)
        #: (normal, tangential) advice at ``dt`` for that corner mass; warns when unstable.
        self.advice: tuple[ContactAdvice, ContactAdvice] = advise(contact, mass, params.dt)

    # -- set-up ------------------------------------------------------------------------
    def _build_buffers(self) -> None:
        model, data = self.model, self.data
        nq, nv = self.nq, self.nv
        self._x = np.zeros(1 + nq + nv)  # (t, q, v): one row of the history
        self._q = self._x[1 : 1 + nq]
        self._v = self._x[1 + nq :]
        self._vj = self._v[6:]
        self._tau = np.zeros(nv)
        self._tj = self._tau[6:]
        self._dv = np.zeros(nv)
        self._dq = np.zeros(nv)
        self._zeros = np.zeros(nv)
        self._fext = pin.StdVec_Force()
        for _ in range(model.njoints):
            self._fext.append(pin.Force.Zero())
        self._fext_root = self._fext[1].vector  # a view into the C++ force
        self._fext_foot = [self._fext[j].vector for j in self._foot_joint]
        self._R = [data.oMi[j].rotation for j in self._foot_joint]  # views, follow fk
        self._RT = [r.T for r in self._R]
        self._p = [data.oMi[j].translation for j in self._foot_joint]
        self._twist = [data.v[j].vector for j in self._foot_joint]
        self._R_root = data.oMi[1].rotation
        # Corner offsets and local corner velocities, per foot: (8, 3) = (4 positions
        # relative to the joint, 4 velocities), local axes; v_c = v_o + w x r = A twist.
        self._local = np.zeros((2, 8, 3))
        self._local[:, :4] = self.corner_offsets
        self._local_vel = [self._local[f, 4:].reshape(12) for f in range(2)]
        self._A = np.zeros((2, 12, 6))
        self._B = np.zeros((2, 6, 12))  # local corner forces (x row, y row, z row) -> wrench
        for f in range(2):
            for c in range(4):
                r = self.corner_offsets[f, c]
                self._A[f, 3 * c : 3 * c + 3, 0:3] = np.eye(3)
                self._A[f, 3 * c : 3 * c + 3, 3:6] = -_skew(r)
                for k in range(3):
                    e = np.zeros(3)
                    e[k] = 1.0
                    self._B[f, 0:3, 4 * k + c] = e
                    self._B[f, 3:6, 4 * k + c] = np.cross(r, e)
        self._world = np.zeros((2, 8, 3))  # per foot: 4 corner positions, 4 velocities
        self._P = self._world[:, :4]  # corner positions (2, 4, 3), world
        self._V = self._world[:, 4:]  # corner velocities (2, 4, 3), world
        # Terrain frame (rows t1, t2, n) and the component-major copy the law works on:
        # _soa[0] = positions (3, 2, 4), _soa[1] = velocities, terrain frame.
        frame = self.terrain.frame()
        self._general = frame is None
        self._frame = np.eye(3) if frame is None else frame
        self._rotate = not np.array_equal(self._frame, np.eye(3))
        self._frameT = self._frame.T.copy()
        self._world_t = np.zeros((2, 8, 3))
        src = self._world_t if self._rotate else self._world
        self._soa_src = src.reshape(2, 2, 4, 3).transpose(1, 3, 0, 2)  # a view
        self._contacts = CornerContacts(self.contact_params)
        plane = self.terrain.plane
        self._plane_offset = None if plane is None else float(plane[1])
        if self._plane_offset is not None:
            self._contacts.anchor[2] = self._plane_offset
        self._M = np.zeros((2, 3, 3))  # terrain frame -> foot joint frame, per foot
        self._flocal = np.zeros((2, 3, 4))  # corner forces in the foot joint frames
        self._flocal_flat = [self._flocal[f].reshape(12) for f in range(2)]
        c = self._contacts
        self._soa = c.state
        self._sense_views = (
            [self._A[f] for f in range(2)],
            self._twist,
            self._local_vel,
            [self._local[f] for f in range(2)],
            self._RT,
            [self._world[f] for f in range(2)],
            [self._P[f] for f in range(2)],
            self._p,
            self._general,
            self._rotate,
            self._world,
            self._world_t,
            self._frameT,
            c.state,
            self._soa_src,
            c,
            c.anchor[2],
            c.anchor[0:2],
            c.pos[2],
            c.pos[0:2],
            c.depth,
            c.depth.reshape(N_CORNERS),
            self._plane_offset,
            [self._M[f] for f in range(2)],
            [c.force[:, f] for f in range(2)],
            [self._flocal[f] for f in range(2)],
            self._flocal_flat,
            [self._B[f] for f in range(2)],
            self._fext_foot,
        )
        self._corner_contact_ro = self._contacts.touch.reshape(N_CORNERS).view()
        self._corner_contact_ro.flags.writeable = False
        n = self.params.history_length
        self._hist = np.zeros((n, self._x.size))

    def reset(self, q: np.ndarray | None = None, v: np.ndarray | None = None) -> None:
        """Start again at t = 0 from (q, v) (default: standing pose 1 mm above the ground).

        Clears the contacts (anchors set anew), the history and any divergence; keeps the
        pushes.
        """
        if q is None:
            q = self.standing_configuration(clearance=1e-3)
        if v is None:
            v = np.zeros(self.nv)
        q = np.array(q, dtype=float)
        v = np.array(v, dtype=float)
        if q.shape != (self.nq,) or v.shape != (self.nv,):
            raise ValueError(
                f"q, v must have shapes ({self.nq},), ({self.nv},): {q.shape}, {v.shape}"
            )
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            raise ValueError(f"q, v must be finite: q = {q}, v = {v}")
        nquat = float(np.linalg.norm(q[3:7]))
        if abs(nquat - 1.0) > 1e-6:
            raise ValueError(f"base quaternion q[3:7] must be unit, |q[3:7]| = {nquat}")
        q[3:7] /= nquat
        self._n = 0
        self._x[0] = 0.0
        self._q[:] = q
        self._v[:] = v
        self._failed: SimulationDiverged | None = None
        self._hist_i = 0
        self._hist_n = 0
        self._contacts.reset()
        for wrench in self._fext_foot:
            wrench[:] = 0.0
        self._in_contact = False  # anchors set where the corners are at the first contact
        self._root_pushed = False
        self._sense()
        self._record()

    def standing_configuration(
        self, clearance: float = 0.0, x: float = 0.0, y: float = 0.0
    ) -> np.ndarray:
        """Straight legs (joints 0), level trunk at (x, y), lowest corner ``clearance`` [m] up."""
        q = pin.neutral(self.model)
        q[0], q[1] = x, y
        return self._lift(q, clearance)

    def stand_up_configuration(
        self,
        height: float = MARI2.stand_height,
        foot_x: float = MARI2.stand_foot_x,
        clearance: float = 0.0,
        sole_pitch: float = 0.0,
    ) -> np.ndarray:
        """The thesis's stand-up posture: level trunk ``height`` [m] above flat soles.

        Soles level, their centres ``foot_x`` [m] ahead of the body origin (negative:
        behind) under the hips; solved by Newton steps on the two sole poses. The whole
        pose is then lifted so that the lowest corner is ``clearance`` [m] above the
        terrain. ``sole_pitch`` [rad] turns the soles about the world y axis (positive:
        toes down; -angle fits a slope rising along +x). (``TRight``, ``TLeft`` of
        Appendix A: 0.527 m, feet 0.05 m behind.)
        """
        try:
            q = stand_pose(self.model, height, foot_x, sole_pitch=sole_pitch)
        except RuntimeError as exc:
            raise ValueError(f"no stand-up posture: {exc}") from exc
        return self._lift(q, clearance)

    def _lift(self, q: np.ndarray, clearance: float) -> np.ndarray:
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, q)
        ids = [self.model.getFrameId(n) for s in SIDES for n in corner_frames(s)]
        corners = np.array([data.oMf[i].translation for i in ids])
        ground = self.terrain.height(corners[:, 0], corners[:, 1])
        q = q.copy()
        q[2] += float(np.max(ground - corners[:, 2])) + clearance
        return q

    def _rocking_corner_mass(self) -> float:
        model = self.model
        data = model.createData()
        q = self.stand_up_configuration()
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        rows = [
            pin.getFrameJacobian(model, data, model.getFrameId(n), pin.LOCAL_WORLD_ALIGNED)[2]
            for s in SIDES
            for n in corner_frames(s)
        ]
        Jn = np.array(rows)
        lam = float(np.max(np.linalg.eigvals(np.linalg.solve(M, Jn.T @ Jn)).real))
        return 1.0 / lam

    # -- pushes ------------------------------------------------------------------------
    def add_push(self, push: Push) -> None:
        """Schedule an external force on the trunk."""
        self.pushes.append(push)

    def clear_pushes(self) -> None:
        """Remove all scheduled pushes."""
        self.pushes.clear()
        self._fext_root[:] = 0.0
        self._root_pushed = False

    def _apply_pushes(self, t: float) -> None:
        """Root-joint wrench (local frame) of the pushes active at t."""
        wrench = np.zeros(6)
        RT = self._R_root.T
        for p in self.pushes:
            if p.start <= t < p.start + p.duration:
                f_local = RT @ np.asarray(p.force, float)
                wrench[0:3] += f_local
                wrench[3:6] += np.cross(np.asarray(p.point, float), f_local)
        self._fext_root[:] = wrench
        self._root_pushed = bool(np.any(wrench))

    # -- the step ----------------------------------------------------------------------
    def step(self, tau: np.ndarray) -> None:
        """Advance by dt with joint torques ``tau`` (12,) [N m], Pinocchio's joint order.

        Raises:
            SimulationDiverged: bad torque (wrong shape, NaN or infinite; the state is left
                as it was), a state that turned non-finite (rolled back to the last finite
                one), or a corner deeper than ``ContactParams.max_penetration``.
        """
        if self._failed is not None:
            raise self._failed
        if type(tau) is not np.ndarray or tau.shape != (12,) or not math.isfinite(tau @ tau):
            tau = self._check_torque(tau)
        model, data, q, v, h = self.model, self.data, self._q, self._v, self.params.dt
        tj = self._tj
        np.multiply(self._vj, -self.params.joint_friction, out=tj)
        np.add(tj, tau, out=tj)
        if self.pushes or self._root_pushed:
            self._apply_pushes(self._n * h)
        if self.params.dynamics == "aba":
            a = pin.aba(model, data, q, v, self._tau, self._fext)
        else:
            a = self._crba_acceleration()
        dv = self._dv
        np.multiply(a, h, out=dv)
        np.add(v, dv, out=v)
        np.multiply(v, h, out=dv)
        q[:] = pin.integrate(model, q, dv)
        self._n += 1
        x = self._x
        x[0] = self._n * h
        if not math.isfinite(x @ x):
            self._diverge_state()
        self._sense()
        self._record()

    def _crba_acceleration(self) -> np.ndarray:
        """Acceleration M^-1 (tau - (b - J^T f)) by CRBA and Pinocchio's sparse Cholesky."""
        model, data = self.model, self.data
        rhs = self._tau - pin.rnea(model, data, self._q, self._v, self._zeros, self._fext)
        pin.crba(model, data, self._q)
        pin.cholesky.decompose(model, data)
        return pin.cholesky.solve(model, data, rhs)

    def _sense(self) -> None:
        """Kinematics, corner positions and velocities, contact law, foot wrenches at (q, v)."""
        pin.forwardKinematics(self.model, self.data, self._q, self._v)
        (A, tw, lv, local, RT, world, P, p, general, rotate, world_all, world_t, frameT, state,
         state_src, contacts, anchor_n, anchor_t, pos_n, pos_t, depth, depth_list, plane,
         M, F_feet, fl, flf, B, fext) = self._sense_views  # fmt: skip
        for f in (0, 1):  # v_c = R (v + w x r), p_c = p + R r, local twist of the foot joint
            np.dot(A[f], tw[f], out=lv[f])
            np.dot(local[f], RT[f], out=world[f])
            np.add(P[f], p[f], out=P[f])
        if general:
            self._sense_general()
            return
        if rotate:
            np.matmul(world_all, frameT, out=world_t)
        np.copyto(state, state_src)
        if plane is None:  # levels of a step: ground height under each corner
            anchor_n[:] = self.terrain.height(self._P[..., 0], self._P[..., 1])
        np.subtract(anchor_n, pos_n, out=depth)
        dmax = max(depth_list.tolist())
        if dmax > 0.0 or self._in_contact:
            contacts.update()
            self._in_contact = dmax > 0.0
            for f in (0, 1):
                if rotate:
                    np.dot(RT[f], frameT, out=M[f])
                    np.dot(M[f], F_feet[f], out=fl[f])
                else:
                    np.dot(RT[f], F_feet[f], out=fl[f])
                np.dot(B[f], flf[f], out=fext[f])
        if dmax > self.contact_params.max_penetration:
            self._penetration_failure(dmax)

    def _sense_general(self) -> None:
        """The world-frame contact law, for a terrain whose normal varies."""
        contacts = self._contacts
        depth, n = self.terrain.penetration(self._P)
        contacts.update_general(self._P, self._V, depth, n)
        self._normal = n
        Fw, fl, flf, B, fext, RT = (
            contacts.force_world,
            self._flocal,
            self._flocal_flat,
            self._B,
            self._fext_foot,
            self._RT,
        )
        for f in (0, 1):
            np.matmul(RT[f], Fw[f].T, out=fl[f])
            np.matmul(B[f], flf[f], out=fext[f])
        dmax = float(np.max(depth))
        if dmax > self.contact_params.max_penetration:
            self._penetration_failure(dmax)

    def _penetration_failure(self, dmax: float) -> None:
        worst = int(np.argmax(self._contacts.depth))
        name = corner_frames(SIDES[worst // 4])[worst % 4]
        self._fail(
            "penetration",
            f"corner {name} is {dmax * 1e3:.2f} mm deep, beyond the "
            f"{self.contact_params.max_penetration * 1e3:.1f} mm bound of ContactParams",
            with_current=True,
        )

    def _record(self) -> None:
        hist = self._hist
        hist[self._hist_i] = self._x
        self._hist_i += 1
        if self._hist_i == len(hist):
            self._hist_i = 0
        if self._hist_n < len(hist):
            self._hist_n += 1

    # -- failing loudly ----------------------------------------------------------------
    def _check_torque(self, tau: object) -> np.ndarray:
        """Slow path of the torque check: convert, or raise naming the fault."""
        try:
            arr = np.asarray(tau, dtype=float)
        except (TypeError, ValueError) as exc:
            self._fail("torque", f"torque is not numeric: {tau!r} ({exc})", fatal=False)
        if arr.shape != (12,):
            self._fail(
                "torque",
                f"torque has shape {arr.shape}, expected (12,) in joint order {self.joint_names}",
                fatal=False,
            )
        bad = ~np.isfinite(arr)
        if bad.any():
            names = [self.joint_names[i] for i in np.flatnonzero(bad)]
            self._fail("torque", f"torque not finite at {names}: {arr}", fatal=False)
        return arr

    def _diverge_state(self) -> None:
        """Roll back to the last finite state and raise."""
        q_bad, v_bad, t_bad = self._q.copy(), self._v.copy(), self.t
        bad_v = [i for i in range(self.nv) if not math.isfinite(v_bad[i])]
        what = "not finite" if bad_v or not np.all(np.isfinite(q_bad)) else "overflowing"
        last = (self._hist_i - 1) % len(self._hist)
        self._x[:] = self._hist[last]
        self._n -= 1
        self._fail(
            "state",
            f"state {what} after the step (entries {bad_v} of v; "
            f"|v|_max of the last finite state = {np.max(np.abs(self._v)):.3g})",
            q=q_bad,
            v=v_bad,
            time=t_bad,
        )

    def _fail(
        self,
        cause: str,
        detail: str,
        *,
        fatal: bool = True,
        with_current: bool = False,
        q: np.ndarray | None = None,
        v: np.ndarray | None = None,
        time: float | None = None,
    ) -> None:
        if with_current:
            self._record()
            q, v = self._q.copy(), self._v.copy()
        err = SimulationDiverged(
            self.t if time is None else time, cause, detail, self.history(), q, v
        )
        if fatal:
            self._failed = err
        raise err

    # -- outputs -----------------------------------------------------------------------
    @property
    def dt(self) -> float:
        """Integration step h [s]."""
        return self.params.dt

    @property
    def t(self) -> float:
        """Time [s]."""
        return self._n * self.params.dt

    @property
    def q(self) -> np.ndarray:
        """Configuration (19,), a copy."""
        return self._q.copy()

    @property
    def v(self) -> np.ndarray:
        """Velocity (18,), Pinocchio's convention, a copy."""
        return self._v.copy()

    @property
    def corner_force(self) -> np.ndarray:
        """Force on the robot at each corner (8, 3) [N], world; right 1..4, left 1..4 (copy)."""
        c = self._contacts
        if self._general:
            return c.force_world.reshape(N_CORNERS, 3).copy()
        return (self._frameT @ c.force.reshape(3, N_CORNERS)).T.copy()

    @property
    def corner_contact(self) -> np.ndarray:
        """Whether each corner touches (8,); a read-only view, refreshed by each step."""
        return self._corner_contact_ro

    @property
    def corner_position(self) -> np.ndarray:
        """Corner positions (8, 3) [m], world (copy)."""
        return np.array(self._P).reshape(N_CORNERS, 3)

    @property
    def corner_depth(self) -> np.ndarray:
        """Corner depths below the ground (8,) [m] (> 0 inside), a copy."""
        return self._contacts.depth.reshape(N_CORNERS).copy()

    @property
    def failed(self) -> SimulationDiverged | None:
        """The divergence that stopped the simulator, if any."""
        return self._failed

    def energy(self) -> EnergyTerms:
        """Kinetic, gravitational and contact-spring energy of the current state [J]."""
        model, data = self.model, self._data_e
        kinetic = pin.computeKineticEnergy(model, data, self._q, self._v)
        gravity = pin.computePotentialEnergy(model, data, self._q)
        if self._general:
            elastic = self._contacts.elastic_energy(self._P, general=True)
        else:
            elastic = self._contacts.elastic_energy(self._soa[0])
        return EnergyTerms(float(kinetic), float(gravity), elastic)

    def report(self) -> StepReport:
        """A snapshot (copies) of time, state, corner forces and contacts, and energy."""
        return StepReport(
            t=self.t,
            q=self.q,
            v=self.v,
            corner_force=self.corner_force,
            corner_contact=self._contacts.touch.reshape(N_CORNERS).copy(),
            energy=self.energy(),
        )

    def history(self) -> StateHistory:
        """The last ``history_length`` states, oldest first (copies)."""
        n, i, hist = self._hist_n, self._hist_i, self._hist
        rows = hist[:n] if n < len(hist) else np.concatenate([hist[i:], hist[:i]])
        rows = rows.copy()
        nq = self.nq
        return StateHistory(t=rows[:, 0], q=rows[:, 1 : 1 + nq], v=rows[:, 1 + nq :])

    def joint_v_index(self, name: str) -> int:
        """Index in v (and 6 + index in tau) of joint ``name``."""
        if not self.model.existJointName(name):
            raise ValueError(f"joint '{name}' not in model")
        return int(self.model.joints[self.model.getJointId(name)].idx_v)

    def joint_q_index(self, name: str) -> int:
        """Index in q of joint ``name``."""
        if not self.model.existJointName(name):
            raise ValueError(f"joint '{name}' not in model")
        return int(self.model.joints[self.model.getJointId(name)].idx_q)
