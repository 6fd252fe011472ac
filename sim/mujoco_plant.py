"""MuJoCo as a second plant: the same URDF, the same :class:`sim.plant.Plant` protocol.

The model is :func:`sim.mjcf.mjcf_from_pinocchio` of the URDF (same masses, inertias,
joint damping, friction and gravity as :class:`sim.Simulator`; corner spheres at the
corner frames; the URDF's position ranges and effort limits). Joints are mapped by name.

State conversion, exact (no approximation beyond round-off):

- ``qpos = (x, y, z, qw, qx, qy, qz, joints)`` against Pinocchio's ``(x, y, z, qx, qy,
  qz, qw, joints)``;
- MuJoCo's free joint velocity is (linear velocity of the trunk origin **in the world**,
  angular velocity in the trunk frame), Pinocchio's is (both in the trunk frame):
  ``qvel[0:3] = R v[0:3]``, ``qvel[3:6] = v[3:6]``, R the trunk's rotation.

A step (``dt = substeps`` MuJoCo steps) uses MuJoCo's split ``mj_step2`` (torque, then
acceleration, constraint forces, integration) and ``mj_step1`` (kinematics and contacts
at the new state); with ``forces_at = "state"`` one more ``mj_forwardSkip`` solves the
constraints at the new state with the torque held, so that ``corner_force`` holds at the
current state as :mod:`sim.plant` says. Torques are clipped at the URDF effort limits
(:attr:`MujocoPlant.saturated` says which were). Failures raise :class:`MujocoDiverged`.

MuJoCo is an optional extra: ``pip install -e ".[mujoco]"``.
"""

from __future__ import annotations

import math
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pinocchio as pin

try:
    import mujoco
except ImportError as exc:  # pragma: no cover - exercised in a subprocess by the tests
    raise ImportError(
        'sim.mujoco_plant needs MuJoCo, an optional extra: pip install -e ".[mujoco]"'
    ) from exc

from hybrid_walk.mari2 import SIDES, corner_frames, joint_names
from sim.mjcf import ROOT_JOINT, TRUNK_BODY, MujocoParams, mjcf_from_pinocchio
from sim.plant import PlantFailure
from sim.simulator import N_CORNERS, Push
from sim.terrain import Flat, Terrain

_STATE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


class MujocoDiverged(PlantFailure):
    """The MuJoCo plant cannot go on: bad torque, non-finite state or too deep a corner.

    Attributes:
        time: simulation time [s] (start of the refused step for a bad torque).
        cause: ``"torque"``, ``"state"`` or ``"penetration"``.
        detail: what was wrong.
        q, v: the offending state, Pinocchio's conventions (None for a bad torque).
    """

    def __init__(
        self,
        time: float,
        cause: str,
        detail: str,
        q: np.ndarray | None = None,
        v: np.ndarray | None = None,
    ) -> None:
        super().__init__(f"MuJoCo plant failed at t = {time:.6f} s ({cause}): {detail}")
        self.time = time
        self.cause = cause
        self.detail = detail
        self.q = q
        self.v = v


def _as_slice(index: np.ndarray) -> slice | np.ndarray:
    """A slice for a contiguous increasing index (faster to read with), else the index."""
    if len(index) and np.array_equal(index, np.arange(index[0], index[0] + len(index))):
        return slice(int(index[0]), int(index[0]) + len(index))
    return index


class MujocoPlant:
    """Mari-2 in MuJoCo: ``step(tau)`` advances (t, q, v) by ``params.dt``.

    Outputs as :class:`sim.plant.Plant`: :attr:`t`, :attr:`q`, :attr:`v`,
    :attr:`corner_force` (8, 3), :attr:`corner_contact` (8,), :attr:`saturated` (12,); also
    :attr:`corner_position`, :attr:`corner_depth`. MuJoCo's own model and data are
    :attr:`mj_model` and :attr:`mj_data`; :attr:`pin_model` is the Pinocchio model it was
    written from. After a failure every further :meth:`step` raises it again until
    :meth:`reset`.
    """

    def __init__(
        self,
        params: MujocoParams | None = None,
        terrain: Terrain | None = None,
        q: np.ndarray | None = None,
        v: np.ndarray | None = None,
    ) -> None:
        self.params = params = params if params is not None else MujocoParams()
        self.terrain = terrain if terrain is not None else Flat()
        path = Path(params.urdf_path)
        if not path.is_file():
            what = "is a directory, not a URDF file" if path.is_dir() else "not found"
            raise FileNotFoundError(f"MujocoParams.urdf_path {what}: {path}")
        model = pin.buildModelFromUrdf(str(params.urdf_path), pin.JointModelFreeFlyer())
        model.gravity.linear = np.array([0.0, 0.0, -params.gravity])
        self.pin_model = model
        self.joint_names: list[str] = [model.names[j] for j in range(2, model.njoints)]
        if sorted(self.joint_names) != sorted(joint_names()):
            raise ValueError(f"URDF joints {self.joint_names} are not Mari-2's {joint_names()}")
        self.mjcf = mjcf_from_pinocchio(model, params, self.terrain)
        m = self.mj_model = mujoco.MjModel.from_xml_string(self.mjcf)
        self.mj_data = mujoco.MjData(m)
        self.mujoco_version: str = mujoco.__version__
        self.mass = float(sum(inertia.mass for inertia in model.inertias))
        # Joints, actuators and corners by name.
        root = m.joint(ROOT_JOINT)
        self._root_q, self._root_v = int(root.qposadr[0]), int(root.dofadr[0])
        self._qadr = np.array([m.joint(n).qposadr[0] for n in self.joint_names])
        self._vadr = np.array([m.joint(n).dofadr[0] for n in self.joint_names])
        self._act = np.array([m.actuator(n).id for n in self.joint_names])
        self._qadr, self._vadr, self._act = map(_as_slice, (self._qadr, self._vadr, self._act))
        self.effort_limit = np.array(
            [model.effortLimit[model.joints[model.getJointId(n)].idx_v] for n in self.joint_names]
        )
        self.corner_names = [n for s in SIDES for n in corner_frames(s)]
        self._site = np.array([m.site(n).id for n in self.corner_names])
        # Signed corner incidence of a geom pair (g1, g2), row g1 * ngeom + g2.
        onehot = np.zeros((m.ngeom, N_CORNERS))
        for k, name in enumerate(self.corner_names):
            onehot[m.geom(name).id, k] = 1.0
        self._incidence = (onehot[None, :, :] - onehot[:, None, :]).reshape(-1, N_CORNERS)
        self._pair = np.array([m.ngeom, 1])
        self._trunk = m.body(TRUNK_BODY).id
        first, last = int(_STATE_WARNINGS[0]), int(_STATE_WARNINGS[-1])
        assert last - first == len(_STATE_WARNINGS) - 1, "MuJoCo's warning codes moved"
        self._at_state = params.forces_at == "state"
        self._max_depth = params.max_penetration
        self._split = params.integrator != "RK4"  # mj_step1/mj_step2 exclude RK4
        mu = params.friction  # every contact's (both geoms have it)
        if m.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL:  # 4 pyramid edges -> (n, t1, t2)
            self._rows = np.arange(4)
            self._decode = np.array([[1, mu, 0], [1, -mu, 0], [1, 0, mu], [1, 0, -mu]], float)
        else:
            self._rows, self._decode = np.arange(3), np.eye(3)
        self._R = np.zeros(9)
        # Outputs at the current state.
        self._q, self._q_last = np.zeros(model.nq), np.zeros(model.nq)
        self._v, self._v_last = np.zeros(model.nv), np.zeros(model.nv)
        self._force = np.zeros((N_CORNERS, 3))
        self._contact = np.zeros(N_CORNERS, dtype=bool)
        self._depth = np.zeros(N_CORNERS)
        self._saturated = np.zeros(12, dtype=bool)
        self._tau = np.zeros(12)
        self._lo, self._hi = -self.effort_limit, self.effort_limit.copy()
        self.pushes: list[Push] = []
        self._pushed = False
        self.reset(q, v)

    # -- state conversion ----------------------------------------------------------------
    def to_mujoco(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(qpos, qvel) of a Pinocchio state (q, v); exact up to round-off."""
        m = self.mj_model
        qpos, qvel = np.zeros(m.nq), np.zeros(m.nv)
        a, b = self._root_q, self._root_v
        qpos[a : a + 3] = q[0:3]
        qpos[a + 3] = q[6]
        qpos[a + 4 : a + 7] = q[3:6]
        qpos[self._qadr] = q[7:]
        qvel[b : b + 3] = self._rotation(qpos[a + 3 : a + 7]) @ v[0:3]
        qvel[b + 3 : b + 6] = v[3:6]
        qvel[self._vadr] = v[6:]
        return qpos, qvel

    def from_mujoco(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio's (q, v) of a MuJoCo state (qpos, qvel); exact up to round-off."""
        q, v = np.zeros(self.pin_model.nq), np.zeros(self.pin_model.nv)
        self._read_state(qpos, qvel, q, v)
        return q, v

    def _read_state(self, qpos: np.ndarray, qvel: np.ndarray, q: np.ndarray, v: np.ndarray) -> None:
        a, b = self._root_q, self._root_v
        q[0:3] = qpos[a : a + 3]
        q[3:6] = qpos[a + 4 : a + 7]
        q[6] = qpos[a + 3]
        q[7:] = qpos[self._qadr]
        v[0:3] = qvel[b : b + 3] @ self._rotation(qpos[a + 3 : a + 7])  # R^T v_world
        v[3:6] = qvel[b + 3 : b + 6]
        v[6:] = qvel[self._vadr]

    def _rotation(self, quat_wxyz: np.ndarray) -> np.ndarray:
        """Rotation matrix of a unit quaternion (w, x, y, z), MuJoCo's ``mju_quat2Mat``."""
        mujoco.mju_quat2Mat(self._R, quat_wxyz)
        return self._R.reshape(3, 3)

    def velocity_map(self, q: np.ndarray) -> np.ndarray:
        """T (nv_mj, 18) with ``qvel = T v`` at configuration q."""
        m = self.mj_model
        T = np.zeros((m.nv, self.pin_model.nv))
        b = self._root_v
        T[b : b + 3, 0:3] = self._rotation(np.r_[q[6], q[3:6]])
        T[b + 3 : b + 6, 3:6] = np.eye(3)
        T[np.arange(m.nv)[self._vadr], np.arange(6, 18)] = 1.0
        return T

    # -- set-up ----------------------------------------------------------------------------
    def standing_configuration(self, clearance: float = 0.0) -> np.ndarray:
        """Straight legs, level trunk at the origin, lowest corner ``clearance`` [m] up."""
        model = self.pin_model
        data = model.createData()
        q = pin.neutral(model)
        pin.framesForwardKinematics(model, data, q)
        p = np.array([data.oMf[model.getFrameId(n)].translation for n in self.corner_names])
        q[2] += float(np.max(self.terrain.height(p[:, 0], p[:, 1]) - p[:, 2])) + clearance
        return q

    def reset(self, q: np.ndarray | None = None, v: np.ndarray | None = None) -> None:
        """Start again at t = 0 from (q, v) (default: standing 1 mm above the ground).

        Keeps the pushes; forgets any failure; the held torque is zero.
        """
        q = self.standing_configuration(1e-3) if q is None else np.array(q, dtype=float)
        v = np.zeros(self.pin_model.nv) if v is None else np.array(v, dtype=float)
        nq, nv = self.pin_model.nq, self.pin_model.nv
        if q.shape != (nq,) or v.shape != (nv,):
            raise ValueError(f"q, v must have shapes ({nq},), ({nv},): {q.shape}, {v.shape}")
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            raise ValueError(f"q, v must be finite: q = {q}, v = {v}")
        nquat = float(np.linalg.norm(q[3:7]))
        if abs(nquat - 1.0) > 1e-6:
            raise ValueError(f"base quaternion q[3:7] must be unit, |q[3:7]| = {nquat}")
        q[3:7] /= nquat
        m, d = self.mj_model, self.mj_data
        first_warning, last_warning = int(_STATE_WARNINGS[0]), int(_STATE_WARNINGS[-1])
        mujoco.mj_resetData(m, d)  # also clears MuJoCo's warning counts
        self._warnings = d.warning.number[first_warning : last_warning + 1]  # a view
        d.qpos[:], d.qvel[:] = self.to_mujoco(q, v)
        self._n = 0
        self._failed: MujocoDiverged | None = None
        self._tau[:] = 0.0
        self._saturated[:] = False
        self._pushed = False
        mujoco.mj_forward(m, d)
        self._q[:], self._v[:] = q, v
        self._read_contacts()
        self._check_depth()

    # -- pushes ----------------------------------------------------------------------------
    def add_push(self, push: Push) -> None:
        """Schedule an external force on the trunk."""
        self.pushes.append(push)

    def clear_pushes(self) -> None:
        """Remove all scheduled pushes."""
        self.pushes.clear()
        self.mj_data.xfrc_applied[self._trunk] = 0.0
        self._pushed = False

    def _apply_pushes(self, t: float) -> None:
        """Trunk wrench of the pushes active at t, at the trunk's centre of mass, world."""
        d = self.mj_data
        force, torque = np.zeros(3), np.zeros(3)
        R = d.xmat[self._trunk].reshape(3, 3)
        com = d.xipos[self._trunk]
        for p in self.pushes:
            if p.start <= t < p.start + p.duration:
                f = np.asarray(p.force, float)
                point = d.xpos[self._trunk] + R @ np.asarray(p.point, float)
                force += f
                torque += np.cross(point - com, f)
        d.xfrc_applied[self._trunk, 0:3] = force
        d.xfrc_applied[self._trunk, 3:6] = torque
        self._pushed = bool(np.any(force))

    # -- the step --------------------------------------------------------------------------
    def step(self, tau: np.ndarray) -> None:
        """Advance by dt with joint torques ``tau`` (12,) [N m], Pinocchio's joint order.

        Torques beyond a joint's URDF effort limit are clipped to it (:attr:`saturated`).

        Raises:
            MujocoDiverged: bad torque (wrong shape, not real, boolean, NaN or infinite; the
                state is left as it was), a state MuJoCo finds bad (rolled back to the last
                good one), or a corner deeper than ``MujocoParams.max_penetration``.
        """
        if self._failed is not None:
            raise self._failed
        if (
            type(tau) is not np.ndarray
            or tau.dtype != np.float64
            or tau.shape != (12,)
            or not math.isfinite(tau @ tau)
        ):
            tau = self._check_torque(tau)
        m, d, p = self.mj_model, self.mj_data, self.params
        np.clip(tau, self._lo, self._hi, out=self._tau)
        np.not_equal(self._tau, tau, out=self._saturated)
        d.ctrl[self._act] = self._tau
        if self.pushes or self._pushed:
            self._apply_pushes(self._n * p.dt)
        at_state = self._at_state
        if self._split:
            for i in range(p.substeps):
                if i:
                    mujoco.mj_step1(m, d)
                mujoco.mj_step2(m, d)
            if not at_state:
                self._read_contacts()
            mujoco.mj_step1(m, d)
            if at_state:
                mujoco.mj_forwardSkip(m, d, mujoco.mjtStage.mjSTAGE_VEL, 1)
                self._read_contacts()
        else:
            for _ in range(p.substeps):
                if not at_state:
                    mujoco.mj_forward(m, d)
                    self._read_contacts()
                mujoco.mj_step(m, d)
            mujoco.mj_forward(m, d)
            if at_state:
                self._read_contacts()
        self._n += 1
        d.time = self._n * p.dt
        np.copyto(self._q_last, self._q)
        np.copyto(self._v_last, self._v)
        self._read_state(d.qpos, d.qvel, self._q, self._v)
        # MuJoCo resets the data when it finds a bad state (and counts a warning); a reset
        # of the plant clears the counts, and the first one ends the run.
        bad = self._warnings.any()
        if bad or not (math.isfinite(self._q @ self._q) and math.isfinite(self._v @ self._v)):
            names = [w.name for w in _STATE_WARNINGS if d.warning[w].number > 0]
            self._diverge_state(names, self._q_last.copy(), self._v_last.copy())
        if self._depth.max() > self._max_depth:
            self._check_depth()

    def _read_contacts(self) -> None:
        """Corner forces on the robot (world), contacts and depths from mjData's contacts.

        Each contact's force is decoded from its constraint rows (``efc_force``) as
        ``mj_contactForce`` does (pyramid edges: normal = their sum, tangent i =
        mu (f_2i - f_2i+1); elliptic: the rows themselves), turned to the world by the
        contact frame (rows: normal from geom1 to geom2, then the tangents) and signed as
        the force on the corner's sphere. Only corner spheres meet the terrain, and with
        zero margin every contact (dist < 0) has its constraint rows.
        """
        d = self.mj_data
        n = d.ncon
        if n == 0:
            self._force[:] = 0.0
            self._contact[:] = False
            self._depth[:] = 0.0
            return
        con = d.contact
        # Signed incidence (n, 8) of the contacts on the corners: +1 where the corner's
        # sphere is geom2, -1 where it is geom1.
        S = self._incidence[con.geom @ self._pair]
        rows = d.efc_force[con.efc_address[:, None] + self._rows]
        local = rows @ self._decode  # (n, 3) in the contact frame
        world = np.matmul(local[:, None, :], con.frame.reshape(n, 3, 3))
        np.matmul(S.T, world[:, 0, :], out=self._force)
        A = np.abs(S)
        np.matmul(-con.dist, A, out=self._depth)  # one contact per corner: its depth
        np.greater(self._depth, 0.0, out=self._contact)
        if n > np.count_nonzero(self._contact):  # a sphere on two geoms (a step's edge)
            np.max(A * -con.dist[:, None], axis=0, out=self._depth)

    def _check_depth(self) -> None:
        worst = int(np.argmax(self._depth))
        if self._depth[worst] > self.params.max_penetration:
            self._fail(
                "penetration",
                f"corner {self.corner_names[worst]} is {self._depth[worst] * 1e3:.2f} mm deep, "
                f"beyond the {self.params.max_penetration * 1e3:.1f} mm bound of "
                "MujocoParams.max_penetration",
                q=self.q,
                v=self.v,
            )

    # -- failing loudly ------------------------------------------------------------------
    def _check_torque(self, tau: object) -> np.ndarray:
        """Slow path of the torque check: convert, or raise naming the fault."""
        raw = np.asarray(tau)
        if raw.dtype.kind == "b":
            self._fail("torque", f"torque is boolean, not numbers [N m]: {tau!r}", fatal=False)
        if raw.dtype.kind == "c":
            self._fail("torque", f"torque is complex, not real [N m]: {tau!r}", fatal=False)
        try:
            arr = np.asarray(raw, dtype=float)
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

    def _diverge_state(self, warnings: list[str], q_last: np.ndarray, v_last: np.ndarray) -> None:
        """Roll back to the last good state and raise."""
        q_bad, v_bad, t_bad = self._q.copy(), self._v.copy(), self.t
        self._q[:], self._v[:] = q_last, v_last
        self._n -= 1
        d = self.mj_data
        d.qpos[:], d.qvel[:] = self.to_mujoco(q_last, v_last)
        d.time = self.t
        mujoco.mj_forward(self.mj_model, d)
        self._read_contacts()
        what = f"MuJoCo found it bad ({', '.join(warnings)})" if warnings else "not finite"
        self._fail(
            "state",
            f"state {what} after the step (|v|_max of the last good state "
            f"{np.max(np.abs(v_last)):.3g})",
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
        q: np.ndarray | None = None,
        v: np.ndarray | None = None,
        time: float | None = None,
    ) -> None:
        err = MujocoDiverged(self.t if time is None else time, cause, detail, q, v)
        if fatal:
            self._failed = err
        raise err

    # -- outputs -----------------------------------------------------------------------------
    @property
    def dt(self) -> float:
        """Plant step [s]."""
        return self.params.dt

    @property
    def t(self) -> float:
        """Time [s]."""
        return self._n * self.params.dt

    @property
    def q(self) -> np.ndarray:
        """Configuration (19,), Pinocchio's layout, a copy."""
        return self._q.copy()

    @property
    def v(self) -> np.ndarray:
        """Velocity (18,), Pinocchio's convention (base twist in the base frame), a copy."""
        return self._v.copy()

    @property
    def corner_force(self) -> np.ndarray:
        """Force on the robot at each corner (8, 3) [N], world-aligned (copy)."""
        return self._force.copy()

    @property
    def corner_contact(self) -> np.ndarray:
        """Whether each corner sphere touches the ground (8,) (copy)."""
        return self._contact.copy()

    @property
    def corner_depth(self) -> np.ndarray:
        """Depth of each corner sphere in the ground (8,) [m] (> 0 inside), a copy."""
        return self._depth.copy()

    @property
    def corner_position(self) -> np.ndarray:
        """Corner frame positions (8, 3) [m], world (the sites; copy)."""
        return self.mj_data.site_xpos[self._site].copy()

    @property
    def saturated(self) -> np.ndarray:
        """Which joint torques the last step clipped at the effort limit (12,) (copy)."""
        return self._saturated.copy()

    @property
    def failed(self) -> MujocoDiverged | None:
        """The failure that stopped the plant, if any."""
        return self._failed

    def describe(self) -> dict:
        """The plant, its settings and MuJoCo's version (for a log's meta)."""
        return {
            "name": "mujoco",
            "mujoco_version": self.mujoco_version,
            "settings": asdict(self.params),
            "terrain": repr(self.terrain),
        }
