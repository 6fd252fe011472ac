"""Reference inverse dynamics: the thesis's recursive Newton-Euler (3.15)-(3.33), no Pinocchio.

A plain-NumPy Luh-Walker-Paul recursion on the kinematic tree of a URDF (read by yourdfpy),
with the root link as floating base. It is the independent check of the model layer
(:mod:`hybrid_walk.model`, over Pinocchio): the two share only the URDF file.

Conventions are the thesis's (3.1)-(3.3):

- generalized velocity ``[v_B, w_B, theta_dot]``: velocity of the base origin and angular
  velocity of the base, both in *world* axes, then the joint rates in :attr:`joint_names`
  order; the generalized acceleration is its time derivative ``[a_B, dw_B, theta_ddot]``;
- generalized force ``[f_B, n_B, tau]``: force at the base origin and moment about it, world
  axes, then the joint torques (forces for prismatic joints).

External forces are the forces *on the robot* (world axes), so that the equation of motion
reads ``H dv + b = u + K f`` and :meth:`ReferenceDynamics.contact_jacobian_transpose`
returns ``K = J^T``. The thesis's own signs are muddled: (3.29) adds ``f_E`` to what the
inner link must supply, as if it were the force the robot exerts on the ground, while
(3.30) subtracts its moment ``c x f_E``, as for a force on the robot, and (3.7) puts
``u_E`` on the left-hand side. Here the force on the robot is used throughout (both
(3.29) and (3.30) subtract it), so the thesis's ``u_E`` of (3.7), (3.34) is ``-K f``.

The recursion runs in link coordinates as (3.19)-(3.30), with the URDF joint as the
generalization of the D-H step (3.18), (3.28): link i's frame is its parent's frame moved by
the joint origin (``^{i-1}A_i``, ``p_i^*``) and then by the joint motion about or along the
joint axis ``z`` (expressed in link i's frame, as ``z_0`` in (3.22)-(3.23)). Links attached
by fixed joints are merged into their parent body (mass, centre of mass and inertia), and
keep their placement for :meth:`ReferenceDynamics.frame_in_link`.
"""

from __future__ import annotations

import importlib.metadata
import math
import xml.etree.ElementTree as ElementTree
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yourdfpy

#: Gravitational acceleration of the thesis's simulations, Appendix A [m/s^2].
GRAVITY: tuple[float, float, float] = (0.0, 0.0, -9.80621)

_MOVING = ("revolute", "continuous", "prismatic")
_ROTATION_TOL = 1e-8  # on |R^T R - I| and |det R - 1| of a base orientation


class ReferenceDynamicsError(ValueError):
    """A URDF, a state or an input that the reference recursion cannot use."""


def skew(x: np.ndarray) -> np.ndarray:
    """Return the cross-product matrix [x]x: its product with y is x x y."""
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def example_robot_data_dir() -> Path:
    """Return the ``robots`` directory of the installed example-robot-data package."""
    dist = importlib.metadata.distribution("example-robot-data")
    path = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not path.is_dir():
        raise ReferenceDynamicsError(f"example-robot-data robots not found at {path}")
    return path


@dataclass(frozen=True)
class State:
    """Floating-base state (3.1)-(3.2), world axes.

    Attributes:
        p_B: base-link origin [m], (3,).
        R_B: base-link orientation A_B (base axes in world), (3, 3).
        theta: joint positions [rad or m], (N,), in ``joint_names`` order.
        v_B: velocity of the base origin [m/s], (3,).
        w_B: angular velocity of the base [rad/s], (3,).
        theta_dot: joint rates, (N,).

    """

    p_B: np.ndarray
    R_B: np.ndarray
    theta: np.ndarray
    v_B: np.ndarray
    w_B: np.ndarray
    theta_dot: np.ndarray

    def __post_init__(self) -> None:
        for name in ("p_B", "R_B", "theta", "v_B", "w_B", "theta_dot"):
            try:
                value = np.asarray(getattr(self, name), dtype=float)
            except (TypeError, ValueError) as exc:
                raise ReferenceDynamicsError(f"state.{name} is not numeric: {exc}") from exc
            object.__setattr__(self, name, value)


@dataclass
class _Body:
    """A rigid body of the tree: one moving link plus the links fixed to it."""

    name: str
    parent: int  # index of the parent body, -1 for the base
    joint: str  # joint name, "" for the base
    kind: str  # "revolute" (also continuous), "prismatic" or "base"
    axis: np.ndarray  # unit joint axis z in this body's frame
    origin_R: np.ndarray  # ^{i-1}A_i at zero joint position
    origin_p: np.ndarray  # p_i^* at zero joint position, parent frame [m]
    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))  # s_i [m]
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))  # about com
    children: list[int] = field(default_factory=list)


@dataclass
class _Kinematics:
    """Per-body results of the outward pass at one state."""

    A: list[np.ndarray]  # ^{i-1}A_i, the body's rotation in its parent's frame
    pstar: list[np.ndarray]  # p_i^*, its origin in its parent's frame [m]
    S_pstar: list[np.ndarray]  # [p_i^*]x
    R: list[np.ndarray]  # world rotation (3.15)
    # Velocity-product terms, body axes; empty when v = 0 (steps 2 and 4).
    dw_vel: dict[int, np.ndarray] = field(default_factory=dict)  # of (3.23)
    a_vel: dict[int, np.ndarray] = field(default_factory=dict)  # of (3.24)
    F_vel: dict[int, np.ndarray] = field(default_factory=dict)  # w x (w x m s), (3.25)
    N_vel: dict[int, np.ndarray] = field(default_factory=dict)  # w x (J w), (3.27)


def _check_well_formed(path: Path) -> None:
    """Raise if ``path`` is not a file of well-formed XML with a <robot> root."""
    if not path.is_file():
        raise ReferenceDynamicsError(f"URDF not found: {path}")
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as exc:
        raise ReferenceDynamicsError(f"malformed URDF {path}: {exc}") from exc
    if root.tag != "robot":
        raise ReferenceDynamicsError(f"malformed URDF {path}: root element <{root.tag}>")


def _inertial(link: yourdfpy.Link, path: Path) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass and inertia about it, link frame, of one URDF link."""
    inertial = link.inertial
    if inertial is None:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    if inertial.mass is None or inertial.inertia is None:
        raise ReferenceDynamicsError(
            f"malformed URDF {path}: link '{link.name}' has an <inertial> without "
            "<mass> or <inertia>"
        )
    origin = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, float)
    R = origin[:3, :3]
    return float(inertial.mass), origin[:3, 3].copy(), R @ np.asarray(inertial.inertia) @ R.T


def _merge(body: _Body, mass: float, com: np.ndarray, inertia: np.ndarray) -> None:
    """Add a rigid mass (com and inertia about it in ``body``'s frame) to ``body``."""
    total = body.mass + mass
    if total <= 0.0:
        return
    c = (body.mass * body.com + mass * com) / total
    d_body, d_new = body.com - c, com - c
    body.inertia = (
        body.inertia
        + inertia
        - body.mass * skew(d_body) @ skew(d_body)
        - mass * skew(d_new) @ skew(d_new)
    )
    body.mass, body.com = total, c


def _find_root(robot: yourdfpy.Robot, path: Path) -> str:
    """Return the one link that is no joint's child, with clear errors otherwise."""
    names = [link.name for link in robot.links]
    if not names:
        raise ReferenceDynamicsError(f"URDF {path} has no <link>: no root link")
    for kind, items in (("link", names), ("joint", [j.name for j in robot.joints])):
        repeated = sorted({x for x in items if items.count(x) > 1})
        if repeated:
            raise ReferenceDynamicsError(f"URDF {path}: {kind} names repeated: {repeated}")
    known = set(names)
    children: dict[str, str] = {}
    for joint in robot.joints:
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in known:
                raise ReferenceDynamicsError(
                    f"URDF {path}: joint '{joint.name}' has {role} link '{link}', not a <link>"
                )
        if joint.child in children:
            raise ReferenceDynamicsError(
                f"URDF {path}: link '{joint.child}' is the child of two joints "
                f"('{children[joint.child]}', '{joint.name}'): not a tree"
            )
        children[joint.child] = joint.name
    roots = [name for name in names if name not in children]
    if len(roots) != 1:
        raise ReferenceDynamicsError(
            f"URDF {path}: cannot find the root link: {len(roots)} links are no joint's "
            f"child ({', '.join(roots) or 'none: the joints form a cycle'})"
        )
    return roots[0]


class ReferenceDynamics:
    """Recursive Newton-Euler inverse dynamics (3.15)-(3.33) of a floating-base tree.

    Args:
        urdf_path: URDF file; its root link is the floating base.
        damping: viscous joint damping D_i of (3.31) [N m s/rad]: ``None`` (default, off),
            ``"urdf"`` (each joint's ``<dynamics damping>``), a number for every joint or
            one per joint in :attr:`joint_names` order.
        ignore_mimic: treat mimic joints as independent joints (what Pinocchio's URDF
            parser does by default) instead of rejecting the URDF.

    Attributes:
        joint_names: the actuated joints, in this class's order (depth first from the
            root, children in URDF order): the order of ``theta`` and of ``u[6:]``.
        nv: 6 + number of joints.
        link_names: every URDF link, including massless ones on fixed joints.
        mass: total mass [kg].
        damping: D_i of (3.31), one per joint.

    """

    def __init__(
        self,
        urdf_path: str | Path,
        damping: str | float | Sequence[float] | None = None,
        ignore_mimic: bool = False,
    ) -> None:
        path = Path(urdf_path)
        _check_well_formed(path)
        try:
            urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
        except (ValueError, TypeError, KeyError, AttributeError) as exc:
            raise ReferenceDynamicsError(f"malformed URDF {path}: {exc}") from exc
        self.path = path
        self._bodies: list[_Body] = []
        self._frames: dict[str, tuple[int, np.ndarray]] = {}
        self._urdf_damping: list[float] = []
        self._build(urdf.robot, path, ignore_mimic)
        self.joint_names: list[str] = [b.joint for b in self._bodies[1:]]
        self.n_joints = len(self.joint_names)
        self.nv = 6 + self.n_joints
        self.link_names: list[str] = list(self._frames)
        self.mass = float(sum(b.mass for b in self._bodies))
        self.damping = self._damping(damping)
        self._prepare()

    # -- tree ----------------------------------------------------------------------------
    def _build(self, robot: yourdfpy.Robot, path: Path, ignore_mimic: bool) -> None:
        """Bodies in depth-first order from the root; fixed-joint links merged."""
        root = _find_root(robot, path)
        links = {link.name: link for link in robot.links}
        by_parent: dict[str, list[yourdfpy.Joint]] = {}
        for joint in robot.joints:
            by_parent.setdefault(joint.parent, []).append(joint)
        base = _Body(root, -1, "", "base", np.zeros(3), np.eye(3), np.zeros(3))
        self._add_link(base, 0, links[root], np.eye(4), path)
        self._bodies.append(base)
        # Depth first, children in URDF order: (joint, parent body, parent link in body).
        stack = [(joint, 0, np.eye(4)) for joint in reversed(by_parent.get(root, []))]
        while stack:
            joint, body_index, placement = stack.pop()
            name, index, child_placement = self._child(
                joint, body_index, placement, links, path, ignore_mimic
            )
            stack.extend((j, index, child_placement) for j in reversed(by_parent.get(name, [])))
        unreached = [name for name in links if name not in self._frames]
        if unreached:
            raise ReferenceDynamicsError(
                f"URDF {path}: links {', '.join(unreached)} are not connected to the root "
                f"link '{root}' (their joints form a cycle)"
            )

    def _child(
        self,
        joint: yourdfpy.Joint,
        body_index: int,
        placement: np.ndarray,
        links: dict[str, yourdfpy.Link],
        path: Path,
        ignore_mimic: bool,
    ) -> tuple[str, int, np.ndarray]:
        """Add the child link of ``joint``: merged if fixed, a new body if it moves."""
        origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, float)
        link = links[joint.child]
        if joint.type == "fixed":
            child_placement = placement @ origin
            self._add_link(self._bodies[body_index], body_index, link, child_placement, path)
            return joint.child, body_index, child_placement
        if joint.type not in _MOVING:
            raise ReferenceDynamicsError(
                f"URDF {path}: joint '{joint.name}' of type '{joint.type}' is not supported "
                "(revolute, continuous, prismatic, fixed)"
            )
        if joint.mimic is not None and not ignore_mimic:
            raise ReferenceDynamicsError(
                f"URDF {path}: joint '{joint.name}' mimics '{joint.mimic.joint}': mimic "
                "joints are not supported (pass ignore_mimic=True to treat them as "
                "independent joints)"
            )
        axis = np.array([1.0, 0.0, 0.0]) if joint.axis is None else np.asarray(joint.axis)
        norm = float(np.linalg.norm(axis))
        if not norm > 0.0:
            raise ReferenceDynamicsError(f"URDF {path}: joint '{joint.name}' has a zero axis")
        # The joint's origin placed in the parent *body* (which may hold merged links).
        in_body = placement @ origin
        kind = "prismatic" if joint.type == "prismatic" else "revolute"
        body = _Body(
            link.name, body_index, joint.name, kind, axis / norm, in_body[:3, :3], in_body[:3, 3]
        )
        index = len(self._bodies)
        self._bodies.append(body)
        self._bodies[body_index].children.append(index)
        dynamics = joint.dynamics
        damping = 0.0 if dynamics is None or dynamics.damping is None else dynamics.damping
        self._urdf_damping.append(float(damping))
        self._add_link(body, index, link, np.eye(4), path)
        return link.name, index, np.eye(4)

    def _add_link(
        self, body: _Body, index: int, link: yourdfpy.Link, placement: np.ndarray, path: Path
    ) -> None:
        """Record ``link``'s frame in ``body`` and merge its inertia into it."""
        self._frames[link.name] = (index, placement)
        mass, com, inertia = _inertial(link, path)
        R, p = placement[:3, :3], placement[:3, 3]
        _merge(body, mass, R @ com + p, R @ inertia @ R.T)

    def _damping(self, damping: str | float | Sequence[float] | None) -> np.ndarray:
        """D_i of (3.31), one per joint."""
        if damping is None:
            return np.zeros(self.n_joints)
        if isinstance(damping, str):
            if damping != "urdf":
                raise ReferenceDynamicsError(f"damping must be None, 'urdf' or numbers: {damping}")
            return np.array(self._urdf_damping)
        values = np.asarray(damping, dtype=float)
        if values.ndim == 0:
            values = np.full(self.n_joints, float(values))
        return _check_array("damping", values, (self.n_joints,))

    def _prepare(self) -> None:
        """Constant per-body matrices of the recursion."""
        bodies = self._bodies
        self._S_axis = [skew(b.axis) for b in bodies]
        self._S_axis2 = [s @ s for s in self._S_axis]
        self._S_com = [skew(b.com) for b in bodies]
        self._m_com = [b.mass * b.com for b in bodies]
        self._S_mcom = [b.mass * s for b, s in zip(bodies, self._S_com, strict=True)]
        self._S_origin = [skew(b.origin_p) for b in bodies]
        self._parents = [b.parent for b in bodies]

    # -- frames --------------------------------------------------------------------------
    def frame_in_link(self, name: str) -> tuple[str, np.ndarray]:
        """Return (moving link, 4x4 placement of URDF link ``name`` in that link's frame)."""
        index, placement = self._frame(name)
        return self._bodies[index].name, placement.copy()

    def _frame(self, name: str) -> tuple[int, np.ndarray]:
        try:
            return self._frames[name]
        except KeyError:
            raise ReferenceDynamicsError(
                f"no link '{name}' in {self.path.name} (links: {', '.join(self.link_names)})"
            ) from None

    def frame_placement(self, state: State, name: str) -> np.ndarray:
        """4x4 world placement of URDF link ``name`` at ``state`` (3.15)."""
        self.check_state(state)
        kin = self._kinematics(state, with_velocity=False)
        index, placement = self._frame(name)
        world = np.eye(4)
        world[:3, :3] = kin.R[index]
        world[:3, 3] = self._origin_in_world(state, kin, index)
        return world @ placement

    def _origin_in_world(self, state: State, kin: _Kinematics, index: int) -> np.ndarray:
        """World position of body ``index``'s origin."""
        p = np.zeros(3)
        while index > 0:
            parent = self._parents[index]
            p = kin.pstar[index] + kin.A[index] @ p
            index = parent
        return state.p_B + state.R_B @ p

    # -- states --------------------------------------------------------------------------
    def make_state(
        self,
        p_B: Sequence[float] | np.ndarray | None = None,
        R_B: Sequence[Sequence[float]] | np.ndarray | None = None,
        theta: Sequence[float] | np.ndarray | None = None,
        v_B: Sequence[float] | np.ndarray | None = None,
        w_B: Sequence[float] | np.ndarray | None = None,
        theta_dot: Sequence[float] | np.ndarray | None = None,
    ) -> State:
        """Build a checked :class:`State`; what is not given is zero (R_B: identity)."""

        def vec(x: Sequence[float] | np.ndarray | None, n: int) -> np.ndarray:
            return np.zeros(n) if x is None else np.asarray(x, dtype=float)

        state = State(
            vec(p_B, 3),
            np.eye(3) if R_B is None else np.asarray(R_B, dtype=float),
            vec(theta, self.n_joints),
            vec(v_B, 3),
            vec(w_B, 3),
            vec(theta_dot, self.n_joints),
        )
        self.check_state(state)
        return state

    def check_state(self, state: State) -> None:
        """Raise :class:`ReferenceDynamicsError` naming a field of wrong shape, or bad R_B."""
        if not isinstance(state, State):
            raise ReferenceDynamicsError(f"state must be a State, got {type(state).__name__}")
        n = self.n_joints
        for name, shape in (
            ("p_B", (3,)),
            ("R_B", (3, 3)),
            ("theta", (n,)),
            ("v_B", (3,)),
            ("w_B", (3,)),
            ("theta_dot", (n,)),
        ):
            _check_array(f"state.{name}", getattr(state, name), shape)
        R = state.R_B
        if (
            np.abs(R.T @ R - np.eye(3)).max() > _ROTATION_TOL
            or abs(np.linalg.det(R) - 1.0) > _ROTATION_TOL
        ):
            raise ReferenceDynamicsError(f"state.R_B is not a rotation matrix: {R.tolist()}")

    # -- the recursion -------------------------------------------------------------------
    def _kinematics(self, state: State, with_velocity: bool = True) -> _Kinematics:
        """Outward pass of placements (3.15) and of the velocity terms (3.20)-(3.27).

        Without velocity (H and K, steps 2 and 4) the velocity terms are left out.
        """
        bodies = self._bodies
        kin = _Kinematics([np.eye(3)], [np.zeros(3)], [np.zeros((3, 3))], [state.R_B])
        w = [state.R_B.T @ state.w_B]  # (3.20)
        for i in range(1, len(bodies)):
            body = bodies[i]
            q = float(state.theta[i - 1])
            if body.kind == "revolute":
                S = self._S_axis[i]
                A = body.origin_R @ (
                    np.eye(3) + math.sin(q) * S + (1.0 - math.cos(q)) * self._S_axis2[i]
                )
                pstar, S_pstar = body.origin_p, self._S_origin[i]
            else:  # prismatic: the origin slides along the axis, (3.28) with d = q
                A = body.origin_R
                pstar = body.origin_p + A @ (body.axis * q)
                S_pstar = skew(pstar)
            kin.A.append(A)
            kin.pstar.append(pstar)
            kin.S_pstar.append(S_pstar)
            kin.R.append(kin.R[body.parent] @ A)
            if with_velocity:
                w.append(self._velocity_terms(kin, i, w, float(state.theta_dot[i - 1])))
        if with_velocity:
            self._body_velocity_terms(kin, w)
        return kin

    def _velocity_terms(
        self, kin: _Kinematics, i: int, w: list[np.ndarray], qd: float
    ) -> np.ndarray:
        """Body i's angular velocity (3.22) and the velocity parts of (3.23)-(3.24)."""
        body, A = self._bodies[i], kin.A[i]
        wl = w[body.parent]
        S_wl = skew(wl)
        w_in = A.T @ wl
        z = body.axis
        a_vel = A.T @ (S_wl @ (S_wl @ kin.pstar[i]))  # w x (w x p*), (3.24)
        if body.kind == "revolute":
            w_i = w_in + z * qd
            kin.dw_vel[i] = -qd * (self._S_axis[i] @ w_in)  # (A w) x z qd, (3.23)
        else:  # a prismatic joint adds the Coriolis acceleration 2 w x z qd
            w_i = w_in
            a_vel = a_vel - 2.0 * qd * (self._S_axis[i] @ w_i)
        kin.a_vel[i] = a_vel
        return w_i

    def _body_velocity_terms(self, kin: _Kinematics, w: list[np.ndarray]) -> None:
        """Velocity parts of (3.25)-(3.27): w x (w x m s) and w x (J w)."""
        for i, body in enumerate(self._bodies):
            S_w = skew(w[i])
            kin.F_vel[i] = S_w @ (S_w @ self._m_com[i])
            kin.N_vel[i] = S_w @ (body.inertia @ w[i])

    def _newton_euler(
        self,
        kin: _Kinematics,
        a0: np.ndarray,
        dw0: np.ndarray,
        qdd: np.ndarray,
        loads: dict[int, tuple[np.ndarray, np.ndarray]],
    ) -> np.ndarray:
        """Inverse dynamics (3.19)-(3.33) for k acceleration columns at once.

        Args:
            kin: placements and velocity terms (none for H and K, steps 2 and 4).
            a0: (3, k) base-origin acceleration minus gravity, base axes (3.19).
            dw0: (3, k) base angular acceleration, base axes (3.21).
            qdd: (N, k) joint accelerations.
            loads: body index -> (force, moment about the body origin), (3, k) each, body
                axes: external loads on the robot (3.29)-(3.30).

        Returns:
            (nv, k) generalized forces [f_B, n_B, tau] (3.31)-(3.33), without damping.

        """
        bodies = self._bodies
        dw, acc = [dw0], [a0]
        for i in range(1, len(bodies)):  # (3.22)-(3.24), a URDF joint for the D-H step
            body = bodies[i]
            lam, At = body.parent, kin.A[i].T
            dw_i = At @ dw[lam]
            a_i = At @ (acc[lam] - kin.S_pstar[i] @ dw[lam])  # a + dw x p*
            if body.kind == "revolute":
                dw_i += np.outer(body.axis, qdd[i - 1])
            else:
                a_i += np.outer(body.axis, qdd[i - 1])
            if i in kin.dw_vel:
                dw_i += kin.dw_vel[i][:, None]
            if i in kin.a_vel:
                a_i += kin.a_vel[i][:, None]
            dw.append(dw_i)
            acc.append(a_i)
        # (3.25)-(3.27): m times the centre-of-mass acceleration, and the Euler moment.
        F = [b.mass * acc[i] - self._S_mcom[i] @ dw[i] for i, b in enumerate(bodies)]
        N = [b.inertia @ dw[i] for i, b in enumerate(bodies)]
        for i in kin.F_vel:
            F[i] += kin.F_vel[i][:, None]
            N[i] += kin.N_vel[i][:, None]
        return self._inward(kin, F, N, loads, a0.shape[1])

    def _inward(
        self,
        kin: _Kinematics,
        F: list[np.ndarray],
        N: list[np.ndarray],
        loads: dict[int, tuple[np.ndarray, np.ndarray]],
        k: int,
    ) -> np.ndarray:
        """Inward force pass (3.29)-(3.30) and projection (3.31)-(3.33)."""
        bodies = self._bodies
        f = [Fi.copy() for Fi in F]
        n = [Ni + self._S_com[i] @ Fi for i, (Fi, Ni) in enumerate(zip(F, N, strict=True))]
        for i, (force, moment) in loads.items():
            f[i] -= force  # the load acts on the robot: the inner link supplies less
            n[i] -= moment
        u = np.empty((self.nv, k))
        for i in range(len(bodies) - 1, 0, -1):
            body = bodies[i]
            u[5 + i] = body.axis @ (n[i] if body.kind == "revolute" else f[i])
            A, lam = kin.A[i], body.parent
            Af = A @ f[i]
            f[lam] += Af
            n[lam] += A @ n[i] + kin.S_pstar[i] @ Af
        R0 = kin.R[0]
        u[0:3] = R0 @ f[0]  # (3.32)
        u[3:6] = R0 @ n[0]  # (3.33)
        return u

    # -- public terms --------------------------------------------------------------------
    def inverse_dynamics(
        self,
        state: State,
        a_B: Sequence[float] | np.ndarray,
        dw_B: Sequence[float] | np.ndarray,
        theta_ddot: Sequence[float] | np.ndarray,
        gravity: Sequence[float] | np.ndarray = GRAVITY,
        external: Sequence[tuple] | None = None,
    ) -> np.ndarray:
        """Generalized force u (3.3) that gives the accelerations (3.15)-(3.33).

        Args:
            state: positions and velocities (3.1)-(3.2).
            a_B: acceleration of the base origin, world [m/s^2] (the derivative of v_B).
            dw_B: angular acceleration of the base, world [rad/s^2].
            theta_ddot: joint accelerations, ``joint_names`` order.
            gravity: gravitational acceleration, world [m/s^2]; enters as (3.19).
            external: loads *on the robot*, (3.29)-(3.30): tuples (link name, point in that
                link's frame [m], force [N] world) or (link, point, force, moment [N m]
                world).

        Returns:
            u = H dv + b - K f (3.7), (nv,): [f_B, n_B (about the base origin), tau],
            with the damping D theta_dot of (3.31) in tau.

        """
        self.check_state(state)
        a_B = _check_array("a_B", a_B, (3,))
        dw_B = _check_array("dw_B", dw_B, (3,))
        qdd = _check_array("theta_ddot", theta_ddot, (self.n_joints,))
        g = _check_array("gravity", gravity, (3,))
        kin = self._kinematics(state)
        loads = self._loads(kin, [_check_load(item) for item in external or []])
        Rt = state.R_B.T
        u = self._newton_euler(
            kin, (Rt @ (a_B - g))[:, None], (Rt @ dw_B)[:, None], qdd[:, None], loads
        )[:, 0]
        u[6:] += self.damping * state.theta_dot
        return u

    def mass_matrix(self, state: State) -> np.ndarray:
        """H(x) of (3.7), column j by unit acceleration e_j with v = 0, g = 0 (step 2)."""
        self.check_state(state)
        kin = self._kinematics(state, with_velocity=False)
        n, nv = self.n_joints, self.nv
        Rt = state.R_B.T
        a0 = np.zeros((3, nv))
        dw0 = np.zeros((3, nv))
        a0[:, 0:3] = Rt
        dw0[:, 3:6] = Rt
        qdd = np.zeros((n, nv))
        qdd[:, 6:] = np.eye(n)
        return self._newton_euler(kin, a0, dw0, qdd, {})

    def bias(self, state: State, gravity: Sequence[float] | np.ndarray = GRAVITY) -> np.ndarray:
        """Bias b = C v + g of (3.13) by zero acceleration (step 3), with damping (3.31)."""
        n = self.n_joints
        return self.inverse_dynamics(state, np.zeros(3), np.zeros(3), np.zeros(n), gravity)

    def contact_jacobian_transpose(
        self, state: State, points: Sequence[tuple[str, Sequence[float] | np.ndarray]]
    ) -> np.ndarray:
        """K of (3.34) for points (link name, point in that link's frame), step 4.

        Columns 3j..3j+2 are the generalized forces of a unit world force on the robot
        along x, y, z at point j, with v = 0, g = 0 and zero acceleration: u = K f. The
        recursion returns the u that *balances* the load, -K f, hence the sign.
        """
        loads = [(name, point, np.eye(3), None) for name, point in points]
        return -self._unit_loads(state, loads)

    def wrench_jacobian_transpose(self, state: State, frames: Sequence[str]) -> np.ndarray:
        """K_fc of (4.22): 6 columns per frame, unit world force at its origin, then moment.

        u = K_fc w for a wrench w = (force, moment about the frame origin), world axes,
        on the robot (the transpose of the frame's world-aligned Jacobian).
        """
        loads = []
        for name in frames:
            loads.append((name, np.zeros(3), np.eye(3), np.zeros((3, 3))))
            loads.append((name, np.zeros(3), np.zeros((3, 3)), np.eye(3)))
        return -self._unit_loads(state, loads)

    def _unit_loads(self, state: State, loads: list[tuple]) -> np.ndarray:
        """Generalized forces balancing loads of 3 columns each, v = 0, g = 0, dv = 0."""
        self.check_state(state)
        kin = self._kinematics(state, with_velocity=False)
        k = 3 * len(loads)
        columns: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for j, load in enumerate(loads):
            for i, (force, moment) in self._loads(kin, [load]).items():
                if i not in columns:
                    columns[i] = (np.zeros((3, k)), np.zeros((3, k)))
                columns[i][0][:, 3 * j : 3 * j + 3] += force
                columns[i][1][:, 3 * j : 3 * j + 3] += moment
        zero = np.zeros((3, k))
        return self._newton_euler(kin, zero, zero, np.zeros((self.n_joints, k)), columns)

    def _loads(
        self, kin: _Kinematics, external: Sequence[tuple]
    ) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """External loads as body-axes (force, moment about the body origin) per body.

        Each item is (link, point, force, moment or None); force and moment are (3, k)
        blocks of columns (k = 1 for :meth:`inverse_dynamics`).
        """
        loads: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for name, point, force, moment in external:
            index, placement = self._frame(name)
            c = placement[:3, :3] @ _check_array(f"point on '{name}'", point, (3,))
            c += placement[:3, 3]
            Rt = kin.R[index].T
            f_body = Rt @ force
            n_body = skew(c) @ f_body  # (3.30): c_j x f_Ej
            if moment is not None:
                n_body = n_body + Rt @ moment
            if index in loads:
                f_old, n_old = loads[index]
                f_body, n_body = f_old + f_body, n_old + n_body
            loads[index] = (f_body, n_body)
        return loads


def _check_array(name: str, x: object, shape: tuple[int, ...]) -> np.ndarray:
    """``x`` as a finite float array of ``shape``, or an error naming it."""
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ReferenceDynamicsError(f"{name} is not numeric: {exc}") from exc
    if arr.shape != shape:
        raise ReferenceDynamicsError(f"{name} has shape {arr.shape}, expected {shape}")
    if not np.isfinite(arr).all():
        raise ReferenceDynamicsError(f"{name} is not finite: {arr.tolist()}")
    return arr


def _check_load(item: tuple) -> tuple:
    """One external load of :meth:`ReferenceDynamics.inverse_dynamics`, checked.

    Returns (link, point, force as a (3, 1) column, moment as a column or None).
    """
    if not isinstance(item, tuple | list) or len(item) not in (3, 4):
        raise ReferenceDynamicsError(
            f"an external load is (link, point, force) or (link, point, force, moment), "
            f"got {item!r}"
        )
    name = str(item[0])
    force = _check_array(f"force on '{name}'", item[2], (3,))[:, None]
    moment = None
    if len(item) == 4 and item[3] is not None:
        moment = _check_array(f"moment on '{name}'", item[3], (3,))[:, None]
    return name, item[1], force, moment
