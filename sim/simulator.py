"""The plant: Mari-2 on penalty foot-corner contacts, semi-implicit Euler at 0.5 ms.

Scheme (thesis (3.8)-(3.14), with the updated velocity in the position step): with the
contact forces f, the joint-limit torques and the friction evaluated at (q, v),

    a  = FD(q, v, tau - D qdot_joints + tau_limit, f)   forward dynamics (3.12): ABA with
                                                         f as external forces on the feet
    v+ = v + h a                                         (3.11)
    q+ = q (+) h v+                                      (3.8)-(3.10), (3.14):
                                                         ``pin.integrate``, the exponential
                                                         map on SE(3) x R^12

The base orientation moves by the exact rotation of angle h |omega| (3.14), as in the
thesis; unlike (3.8) the position uses the *updated* velocity (semi-implicit, or
symplectic, Euler). That name is earned only for a separable Hamiltonian with a constant
mass matrix (a particle on springs, a penalty corner alone): there the scheme conserves a
shadow energy within O(h) of the true one, and it is what keeps the penalty springs
stable up to the step :mod:`sim.advisor` computes. For the robot, whose M(q) depends on
the configuration, taking the acceleration from ABA at (q, v) and moving q with v+ is a
first-order explicit method: not symplectic, and momentum and energy drift as O(h), halving
with h (``tests/test_sim.py::test_flight_momentum``). :meth:`Simulator.ledger` accounts
for every joule: work in, each dissipation by name, and the O(h) residual of the scheme.

Limits of the URDF, honoured: torques are clipped at the effort limits
(``SimParams.saturate``; :attr:`Simulator.saturated` names the clipped joints of the last
step) and each joint position limit is a stiff one-sided spring-damper
(``SimParams.limit_stiffness``, ``limit_damping``; :attr:`Simulator.limit_active`), whose
stability at the joint's effective inertia the advisor checks.

After every step the simulator evaluates the kinematics, the contact law and the limit
springs at the new state, so that ``t``, ``q``, ``v``, ``corner_force``,
``corner_contact``, ``limit_active`` all describe the same instant; those forces act
during the next step. ``saturated`` describes the step just taken.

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
from sim.advisor import ContactAdvice, advise, advise_limits
from sim.contact import ContactParams, CornerContacts
from sim.plant import PlantFailure
from sim.terrain import Flat, Terrain

#: Number of foot corners: right 1..4, then left 1..4.
N_CORNERS = 8


@dataclass(frozen=True)
class SimParams:
    """Integrator and plant parameters.

    Joint limits (not in the thesis; the URDF's, from :mod:`hybrid_walk.mari2`): beyond a
    position limit by d > 0 the joint feels ``max(k d + c d', 0)`` back towards the range,
    a one-sided spring-damper like a corner's normal contact. k = 5e4 N m/rad holds the
    full 300 N m effort 6 mrad (0.34 deg) beyond the limit; a joint arriving with the
    energy that 200 N m puts in over the knee's 0.05 rad of travel overshoots by at most
    (tau + sqrt(tau^2 + 2 k tau travel)) / k = 24 mrad (1.4 deg), less with damping. Both
    dampers are explicit, so the advisor's bound 4 I > h^2 k + 2 h (c + D) applies at the
    joint's effective inertia I = 1 / (M^-1)_jj: at the lightest, the ankle roll's
    0.0124 kg m^2, k = 5e4 and c = 10 N m s/rad (with D = 5) give h_max = 0.74 ms, 1.5
    times the step (:attr:`Simulator.limit_advice`).

    ``max_speed`` tells a state that ran away from a hard landing: a 30 m/s drop onto the
    soles spins the feet at 300 rad/s, a constant 1e6 N m (unsaturated) at 3e4 after one
    step; the URDF's velocity limit is 8 rad/s.
    """

    dt: float = 5e-4  # step h [s] (thesis: 0.5 ms)
    joint_friction: float = MARI2.joint_friction  # viscous, every joint [N m s/rad]
    gravity: float = MARI2.gravity  # [m/s^2], along -z
    dynamics: str = "aba"  # forward dynamics: "aba" (with fext) or "crba" (Cholesky)
    mass_refresh: int = 1  # "crba": H and the bias recomputed every N steps [steps]
    saturate: bool = True  # clip torques at the URDF's effort limits
    limit_stiffness: float = 5.0e4  # joint position limit spring [N m/rad]
    limit_damping: float = 10.0  # joint position limit damper [N m s/rad]
    max_speed: float = 1.0e3  # any |v| entry beyond: a blow-up [m/s, rad/s] (see above)
    energy_ledger: bool = False  # keep :meth:`Simulator.ledger` (about doubles a step)
    history_length: int = 4000  # most recent states kept for SimulationDiverged [steps]
    advisor_corner_mass: float | None = None  # [kg] for the stability warning; None: m / 8
    urdf_path: Path = URDF_PATH

    def __post_init__(self) -> None:
        def finite(name: str, low: float, strict: bool) -> None:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise TypeError(f"SimParams.{name} must be a real number, got {value!r}")
            ok = math.isfinite(value) and (value > low if strict else value >= low)
            if not ok:
                bound = ">" if strict else ">="
                raise ValueError(f"SimParams.{name} must be finite and {bound} {low}, got {value}")

        finite("dt", 0.0, True)
        finite("joint_friction", 0.0, False)
        finite("gravity", -math.inf, True)
        finite("limit_stiffness", 0.0, True)
        finite("limit_damping", 0.0, False)
        finite("max_speed", 0.0, True)
        if self.advisor_corner_mass is not None:
            finite("advisor_corner_mass", 0.0, True)
        if self.dynamics not in ("aba", "crba"):
            raise ValueError(f"dynamics must be 'aba' or 'crba', got {self.dynamics!r}")
        for name in ("history_length", "mass_refresh"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"SimParams.{name} must be an integer >= 1, got {value!r}")
        if self.mass_refresh > 1 and self.dynamics != "crba":
            raise ValueError(
                f"SimParams.mass_refresh = {self.mass_refresh} needs dynamics='crba' "
                f"(ABA has no mass matrix to hold), got dynamics={self.dynamics!r}"
            )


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
    limit: float = 0.0  # stored in the joint-limit springs

    @property
    def total(self) -> float:
        """Kinetic plus potential (gravity, contact and joint-limit springs) [J]."""
        return self.kinetic + self.gravity + self.elastic + self.limit


#: Terms of :class:`EnergyLedger`, in its field order.
LEDGER_TERMS = (
    "torque_work",
    "push_work",
    "joint_friction",
    "limit_damping",
    "normal_damping",
    "tangent_damping",
    "slip",
    "liftoff",
)


@dataclass(frozen=True)
class EnergyLedger:
    """Where the energy went [J], summed over steps (or of one step).

    Over a step from (q, v) to (q+, v+), every force acts as evaluated at (q, v), and its
    work is counted on the mean velocity (v + v+) / 2 (for a constant mass matrix the
    kinetic energy changes by exactly h F . (v + v+) / 2). Each corner force and joint-limit
    torque is split into its spring part (k d, k_t e: stored, in :meth:`Simulator.energy`)
    and the rest, whose negative work is the named damper's dissipation. Anchors that move
    drop tangential spring energy: at a slip (the Coulomb limit puts the anchor where the
    spring alone gives mu f_n, which is how the law dissipates by sliding) and at a
    lift-off (the spring of a corner that leaves the ground is forgotten).

    ``E(end) - E(start) = work_in - dissipated + residual``, where the residual is the
    scheme's own O(h) error (conservative forces evaluated at the start of the step, M(q)
    changing over it): it halves with h.
    """

    torque_work: float = 0.0  # joint torques (after saturation), in
    push_work: float = 0.0  # pushes on the trunk, in
    joint_friction: float = 0.0  # viscous joint friction D, dissipated
    limit_damping: float = 0.0  # joint-limit dampers (and the limit force's clip at 0)
    normal_damping: float = 0.0  # corner normal dampers (and the clip at f_n >= 0)
    tangent_damping: float = 0.0  # corner tangential dampers while sticking
    slip: float = 0.0  # tangential spring energy dropped when anchors move (Coulomb; < 0 at
    # a touchdown whose damper force exceeds mu f_n: the anchor lands behind the corner)
    liftoff: float = 0.0  # tangential spring energy dropped when corners lift off
    throughput: float = 0.0  # sum over steps of |each term|, the scale of the balance

    @property
    def work_in(self) -> float:
        """Work of the joint torques and the pushes [J]."""
        return self.torque_work + self.push_work

    @property
    def dissipated(self) -> float:
        """Sum of the named losses [J]."""
        return (
            self.joint_friction
            + self.limit_damping
            + self.normal_damping
            + self.tangent_damping
            + self.slip
            + self.liftoff
        )

    def residual(self, e_start: float, e_end: float) -> float:
        """``(e_end - e_start) - (work_in - dissipated)`` [J]: the scheme's own error."""
        return (e_end - e_start) - (self.work_in - self.dissipated)


@dataclass(frozen=True)
class StepReport:
    """A snapshot of the plant after a step (copies)."""

    t: float  # [s]
    q: np.ndarray  # (19,)
    v: np.ndarray  # (18,)
    corner_force: np.ndarray  # (8, 3) [N], on the robot, world, right 1..4 then left 1..4
    corner_contact: np.ndarray  # (8,) bool
    energy: EnergyTerms = field(repr=False)


def _load_urdf(path: Path | str) -> pin.Model:
    """A free-floating model of the URDF at ``path``, with errors that name the path."""
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"URDF path {path} is a directory, not a URDF file")
    if not path.is_file():
        raise FileNotFoundError(f"URDF file not found: {path}")
    try:
        return pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    except (RuntimeError, ValueError) as exc:
        raise ValueError(f"{path} is not a valid URDF model: {exc}") from exc


def _skew(x: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


class Simulator:
    """Mari-2 on a terrain: ``step(tau)`` advances the state (q, v, t) by ``params.dt``.

    ``tau`` is the 12 joint torques [N m] in Pinocchio's joint order (:attr:`joint_names`,
    left leg first). Read-only outputs after each step: :attr:`t`, :attr:`q`, :attr:`v`,
    :attr:`corner_force` (8, 3), :attr:`corner_contact` (8,), :attr:`corner_position`,
    :attr:`saturated` (12,), :attr:`limit_active` (12,), :meth:`energy`, :meth:`report`,
    :meth:`ledger`. The URDF's limits: :attr:`position_lower`, :attr:`position_upper`,
    :attr:`effort_limit`. Errors raise :class:`SimulationDiverged`; after a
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
        model = _load_urdf(params.urdf_path)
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
        # URDF limits of the 12 joints, in v[6:] order.
        self.position_lower = model.lowerPositionLimit[7:].copy()  # [rad]
        self.position_upper = model.upperPositionLimit[7:].copy()  # [rad]
        self.effort_limit = model.effortLimit[6:].copy()  # [N m]
        if not np.all(self.position_lower < self.position_upper):
            raise ValueError(
                f"{params.urdf_path}: joint limits lower {self.position_lower} not below "
                f"upper {self.position_upper}"
            )
        if not np.all(self.effort_limit > 0.0):
            raise ValueError(f"{params.urdf_path}: effort limits {self.effort_limit} not > 0")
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
        #: Effective inertia of each joint [kg m^2], 1 / (M^-1)_jj at the stand-up posture:
        #: what a limit spring on that joint alone moves.
        self.joint_inertia = self._joint_inertia()
        #: Advice for each joint's limit spring (k, c + D) at that inertia; warns when unstable.
        self.limit_advice: list[ContactAdvice] = advise_limits(
            params.limit_stiffness,
            params.limit_damping + params.joint_friction,
            dict(zip(self.joint_names, self.joint_inertia, strict=True)),
            params.dt,
        )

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
        self._normal: np.ndarray = np.array([0.0, 0.0, 1.0])  # general law: normals (2, 4, 3)
        self._max_speed2 = self.params.max_speed**2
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
        # Torques, saturation and joint limits.
        self._tau_cmd = np.zeros(12)  # the applied joint torque (after saturation) [N m]
        self._saturated = np.zeros(12, dtype=bool)
        self._saturated_ro = self._saturated.view()
        self._saturated_ro.flags.writeable = False
        self._effort_low = -self.effort_limit
        self._limit_mid = 0.5 * (self.position_upper + self.position_lower)
        self._limit_half = 0.5 * (self.position_upper - self.position_lower)
        self._d_up = np.zeros(12)
        self._d_lo = np.zeros(12)
        self._tau_limit = np.zeros(12)
        self._tau_limit_spring = np.zeros(12)
        self._limit_depth = np.zeros(12)
        self._limit_active = np.zeros(12, dtype=bool)
        self._limit_active_ro = self._limit_active.view()
        self._limit_active_ro.flags.writeable = False
        self._limit_any = False
        # Energy ledger: what the step needs of the state it starts from.
        self._ledger = np.zeros(len(LEDGER_TERMS) + 1)  # cumulative, + throughput
        self._ledger_step = np.zeros(len(LEDGER_TERMS) + 1)
        self._l_v = np.zeros(self.nv)
        self._l_fric = np.zeros(12)
        self._l_lim_rest = np.zeros(12)
        self._l_push = np.zeros(6)
        shape = (2, 4, 3) if self._general else (3, 2, 4)
        self._l_vel = np.zeros(shape)  # corner velocities at the start
        self._l_rest = np.zeros(shape)  # corner force minus its spring part at the start
        self._l_drop = np.zeros(2)  # anchor drops of the last contact update: slip, lift-off
        # Zero-gravity copy for J^T f alone (dynamics="crba" with mass_refresh > 1).
        self._model0 = self.model.copy()
        self._model0.gravity.linear = np.zeros(3)
        self._data0 = self._model0.createData()
        self._nle = np.zeros(nv)
        self._M_held = np.zeros((nv, nv))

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
        self._saturated[:] = False
        self._ledger[:] = 0.0
        self._ledger_step[:] = 0.0
        self._sense()
        self._sense_limits()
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

    def _joint_inertia(self) -> np.ndarray:
        model = self.model
        M = pin.crba(model, model.createData(), self.stand_up_configuration())
        M = np.triu(M) + np.triu(M, 1).T
        return 1.0 / np.diag(np.linalg.inv(M))[6:]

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

        With ``SimParams.saturate`` the torques are clipped at the URDF's effort limits
        first (:attr:`saturated` says which were).

        Raises:
            SimulationDiverged: bad torque (wrong shape or type, boolean, complex, NaN or
                infinite; the state is left as it was), a state that turned non-finite
                (rolled back to the last finite one) or ran away (a velocity beyond
                ``SimParams.max_speed``), or a corner deeper than
                ``ContactParams.max_penetration``.
        """
        if self._failed is not None:
            raise self._failed
        if (
            type(tau) is not np.ndarray
            or tau.dtype.kind != "f"
            or tau.shape != (12,)
            or not math.isfinite(tau @ tau)
        ):
            tau = self._check_torque(tau)
        model, data, q, v, prm = self.model, self.data, self._q, self._v, self.params
        h = prm.dt
        cmd = self._tau_cmd
        if prm.saturate:
            np.minimum(tau, self.effort_limit, out=cmd)
            np.maximum(cmd, self._effort_low, out=cmd)
            np.not_equal(cmd, tau, out=self._saturated)
        else:
            cmd[:] = tau
        tj = self._tj
        np.multiply(self._vj, -prm.joint_friction, out=tj)
        if prm.energy_ledger:
            self._ledger_start(tj)
        np.add(tj, cmd, out=tj)
        if self._limit_any:
            np.add(tj, self._tau_limit, out=tj)
        if self.pushes or self._root_pushed:
            self._apply_pushes(self._n * h)
        if prm.dynamics == "aba":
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
        if not v @ v <= self._max_speed2:  # also NaN; q is finite while v is
            if not np.all(np.isfinite(x)):
                self._diverge_state()
            self._runaway()
        self._sense()
        self._sense_limits()
        if prm.energy_ledger:
            self._ledger_end()
        self._record()

    def _crba_acceleration(self) -> np.ndarray:
        """Acceleration M^-1 (tau - (b - J^T f)) by CRBA and Pinocchio's sparse Cholesky.

        With ``mass_refresh`` N > 1 (the thesis's ``stepdivider``), M (its factor) and the
        bias b = nle(q, v) are those of the last step that was a multiple of N; J^T f (the
        contacts and pushes) is always that of the current state.
        """
        model, data = self.model, self.data
        n_refresh = self.params.mass_refresh
        if n_refresh == 1:
            rhs = self._tau - pin.rnea(model, data, self._q, self._v, self._zeros, self._fext)
            pin.crba(model, data, self._q)
            pin.cholesky.decompose(model, data)
            return pin.cholesky.solve(model, data, rhs)
        if self._n % n_refresh == 0:
            self._nle[:] = pin.nonLinearEffects(model, data, self._q, self._v)
            M = pin.crba(model, data, self._q)
            self._M_held[:] = np.triu(M) + np.triu(M, 1).T
            pin.cholesky.decompose(model, data)
        # -J^T f: inverse dynamics of the zero-gravity model at rest, external forces only.
        ext = pin.rnea(self._model0, self._data0, self._q, self._zeros, self._zeros, self._fext)
        return pin.cholesky.solve(model, data, self._tau - self._nle - ext)

    @property
    def mass_matrix(self) -> np.ndarray:
        """The mass matrix H (18, 18) the last ``dynamics="crba"`` step used (a copy)."""
        if self.params.mass_refresh > 1:
            return self._M_held.copy()
        M = self.data.M
        return np.triu(M) + np.triu(M, 1).T

    def _sense_limits(self) -> None:
        """Joint-limit torques at (q, v): ``max(k d + c d', 0)`` back into the range."""
        qj, vj, up, lo = self._q[7:], self._vj, self._d_up, self._d_lo
        np.subtract(qj, self._limit_mid, out=up)  # |q - mid| - half: > 0 beyond a limit
        np.abs(up, out=up)
        np.subtract(up, self._limit_half, out=up)
        if max(up.tolist()) <= 0.0:
            if self._limit_any:
                self._tau_limit[:] = 0.0
                self._tau_limit_spring[:] = 0.0
                self._limit_depth[:] = 0.0
                self._limit_active[:] = False
                self._limit_any = False
            return
        k, c = self.params.limit_stiffness, self.params.limit_damping
        np.subtract(qj, self.position_upper, out=up)
        np.subtract(self.position_lower, qj, out=lo)
        upper = up > 0.0
        depth = np.where(upper, up, np.maximum(lo, 0.0))  # one side at most is > 0
        active = depth > 0.0
        sign = np.where(upper, -1.0, 1.0)  # towards the range
        rate = -sign * vj  # d', > 0 going deeper
        magnitude = np.maximum(k * depth + c * rate, 0.0) * active
        self._tau_limit[:] = sign * magnitude
        self._tau_limit_spring[:] = sign * k * depth
        self._limit_depth[:] = depth
        self._limit_active[:] = active
        self._limit_any = True

    def _runaway(self) -> None:
        """A velocity beyond ``max_speed``: the state ran away; raise naming the torques."""
        v = self._v
        i = int(np.argmax(np.abs(v)))
        names = ["base vx", "base vy", "base vz", "base wx", "base wy", "base wz"]
        names += self.joint_names
        unit = "m/s" if i < 3 else "rad/s"
        j = int(np.argmax(np.abs(self._tau_cmd)))
        detail = (
            f"velocity blow-up: |v| = {abs(v[i]):.3g} {unit} at {names[i]}, beyond "
            f"SimParams.max_speed = {self.params.max_speed:g}; the step's joint torque was "
            f"up to {abs(self._tau_cmd[j]):.3g} N m at {self.joint_names[j]}"
        )
        if not self.params.saturate:
            detail += " (saturate=False: effort limits not applied)"
        self._fail("state", detail, with_current=True)

    # -- energy ledger -----------------------------------------------------------------
    def _ledger_start(self, friction: np.ndarray) -> None:
        """Keep what the ledger needs of the state the step starts from."""
        self._l_v[:] = self._v
        self._l_fric[:] = friction
        np.subtract(self._tau_limit, self._tau_limit_spring, out=self._l_lim_rest)
        c, prm = self._contacts, self.contact_params
        if self._general:
            n = np.broadcast_to(self._normal, (2, 4, 3))
            e = self._P - c.anchor_world
            e_t = e - np.sum(e * n, axis=-1, keepdims=True) * n
            spring = prm.stiffness * c.depth[..., None] * n - prm.tangent_stiffness * e_t
            spring *= c.touch[..., None]
            np.subtract(c.force_world, spring, out=self._l_rest)
            self._l_vel[:] = self._V
        else:
            spring = np.empty((3, 2, 4))
            spring[0:2] = -prm.tangent_stiffness * (c.pos[0:2] - c.anchor[0:2])
            spring[2] = prm.stiffness * c.depth
            spring *= c.touch
            np.subtract(c.force, spring, out=self._l_rest)
            self._l_vel[:] = c.vel
        self._l_push[:] = self._fext_root

    def _ledger_end(self) -> None:
        """Add the step just taken to the ledger."""
        h, step = self.params.dt, self._ledger_step
        v_mid = 0.5 * (self._l_v + self._v)
        vj = v_mid[6:]
        step[0] = h * float(self._tau_cmd @ vj)
        step[1] = h * float(self._l_push @ v_mid[0:6])
        step[2] = -h * float(self._l_fric @ vj)
        step[3] = -h * float(self._l_lim_rest @ vj)
        c, rest = self._contacts, self._l_rest
        if self._general:
            vel = 0.5 * (self._l_vel + self._V)
            n = np.broadcast_to(self._normal, (2, 4, 3))  # O(h): the normal at the end
            rest_n = np.sum(rest * n, axis=-1)
            power = np.sum(rest * vel, axis=-1)
            power_n = rest_n * np.sum(vel * n, axis=-1)
            step[4] = -h * float(np.sum(power_n))
            step[5] = -h * float(np.sum(power - power_n))
        else:
            vel = 0.5 * (self._l_vel + c.vel)
            step[4] = -h * float(np.sum(rest[2] * vel[2]))
            step[5] = -h * float(np.sum(rest[0:2] * vel[0:2]))
        step[6:8] = self._l_drop
        self._l_drop[:] = 0.0
        step[8] = float(np.sum(np.abs(step[:8])))
        self._ledger += step

    def _anchor_drops(self, before: np.ndarray, was: np.ndarray) -> None:
        """Tangential spring energy dropped by the last contact update (slip, lift-off).

        ``before``: each corner's tangential spring energy at the new positions with the
        anchors of the previous update (2, 4) [J]; ``was``: touching before that update.
        """
        c = self._contacts
        after = self._tangent_energy()
        touch = c.touch
        # A corner touching down with a tangential speed whose damper force exceeds
        # mu f_n gets its anchor behind it: energy stored, a negative entry.
        self._l_drop[0] += float(np.sum((before * was - after)[touch]))
        self._l_drop[1] += float(np.sum(before[was & ~touch]))

    def _tangent_energy(self) -> np.ndarray:
        """Tangential spring energy per corner (2, 4) [J] with the current anchors."""
        c, kt = self._contacts, self.contact_params.tangent_stiffness
        if self._general:
            n = np.broadcast_to(self._normal, (2, 4, 3))
            e = self._P - c.anchor_world
            e_t = e - np.sum(e * n, axis=-1, keepdims=True) * n
            return 0.5 * kt * np.sum(e_t * e_t, axis=-1)
        e = c.pos[0:2] - c.anchor[0:2]
        return 0.5 * kt * np.sum(e * e, axis=0)

    def ledger(self) -> EnergyLedger:
        """The energy ledger since :meth:`reset` [J] (``SimParams.energy_ledger``)."""
        if not self.params.energy_ledger:
            raise RuntimeError("the energy ledger is off: SimParams(energy_ledger=True)")
        return EnergyLedger(*self._ledger.tolist())

    def last_step_ledger(self) -> EnergyLedger:
        """The energy ledger of the last step alone [J]."""
        if not self.params.energy_ledger:
            raise RuntimeError("the energy ledger is off: SimParams(energy_ledger=True)")
        return EnergyLedger(*self._ledger_step.tolist())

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
            if self.params.energy_ledger:
                before, was = self._tangent_energy(), contacts._was.copy()
                contacts.update()
                self._anchor_drops(before, was)
            else:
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
        self._normal = n
        if self.params.energy_ledger:
            before, was = self._tangent_energy(), contacts._was.copy()
            contacts.update_general(self._P, self._V, depth, n)
            self._anchor_drops(before, was)
        else:
            contacts.update_general(self._P, self._V, depth, n)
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
            raw = np.asarray(tau)
        except (TypeError, ValueError) as exc:
            self._fail("torque", f"torque is not numeric: {tau!r} ({exc})", fatal=False)
        if raw.dtype.kind == "c":
            self._fail(
                "torque",
                f"torque is complex ({raw.dtype}); joint torques are real [N m]",
                fatal=False,
            )
        if raw.dtype.kind == "b":
            self._fail(
                "torque",
                "torque is a boolean array; joint torques are numbers [N m]",
                fatal=False,
            )
        if raw.dtype.kind not in "iuf":
            self._fail("torque", f"torque is not numeric (dtype {raw.dtype}): {tau!r}", fatal=False)
        arr = raw.astype(float)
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
    def saturated(self) -> np.ndarray:
        """Joints whose torque the last step clipped at the effort limit (12,) (read-only)."""
        return self._saturated_ro

    @property
    def limit_active(self) -> np.ndarray:
        """Joints beyond a position limit at the current state (12,) (read-only view)."""
        return self._limit_active_ro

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
        d = self._limit_depth
        limit = 0.5 * self.params.limit_stiffness * float(d @ d)
        return EnergyTerms(float(kinetic), float(gravity), elastic, limit)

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
