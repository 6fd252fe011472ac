"""What a plant is: the protocol the closed loop drives, and how a plant says it cannot go on.

Two plants meet it: :class:`sim.Simulator` (penalty corners, semi-implicit Euler) and
:class:`sim.mujoco_plant.MujocoPlant` (MuJoCo's soft constraints, the optional extra
``mujoco``). The runner (:mod:`hybrid_walk.runner`) knows only this protocol.

Conventions (DEVELOPERS.md):

- ``q`` (19,): Pinocchio's free flyer (x, y, z, qx, qy, qz, qw) of the trunk frame in the
  world, then the 12 joint angles [rad] in Pinocchio's joint order (left leg first).
- ``v`` (18,): Pinocchio's free-flyer velocity, the base twist **in the base frame**
  (linear velocity of the trunk frame's origin [m/s], then angular velocity [rad/s], both
  in trunk axes), then the 12 joint rates [rad/s].
- Corners: right foot corners 1..4, then left 1..4 (:func:`hybrid_walk.mari2.corner_frames`).
- ``tau`` (12,) [N m]: joint torques in Pinocchio's joint order.

**The instant.** After :meth:`Plant.reset` and after every :meth:`Plant.step`, every output
(``t``, ``q``, ``v``, ``corner_force``, ``corner_contact``) describes one and the same
instant, the current state: ``corner_force`` and ``corner_contact`` are *evaluated at
(t, q, v)* and are the contact forces that act during the next step. For a plant whose
contact forces also depend on the torque (MuJoCo's constraint solver finds them together
with the acceleration), they are evaluated with the last step's torque held (zero after a
reset). ``saturated`` is the exception: it describes the step just taken.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

if TYPE_CHECKING:
    from sim.simulator import Push
    from sim.terrain import Terrain


class PlantFailure(RuntimeError):
    """A plant cannot go on (bad torque, non-finite state, too deep a penetration).

    Every plant raises a subclass (:class:`sim.SimulationDiverged`,
    :class:`sim.mujoco_plant.MujocoDiverged`); the runner catches this class and ends the
    run as ``"diverged"``. Subclasses set:

    Attributes:
        time: simulation time at which it happened [s].
        cause: ``"torque"``, ``"state"`` or ``"penetration"``.
        detail: what was wrong, in words.
    """

    time: float
    cause: str
    detail: str


class Plant(Protocol):
    """A simulated Mari-2 the runner can drive (see the module docstring for the instant).

    Attributes:
        t: time of the current state [s] (``n * dt`` after n steps).
        q: configuration (19,), Pinocchio's layout (a copy).
        v: velocity (18,), Pinocchio's free flyer: base twist in the base frame (a copy).
        dt: the step [s] that :meth:`step` advances by.
        corner_force: (8, 3) [N], world-aligned, the force *on the robot* at each corner,
            evaluated at the current state (t, q, v): the forces of the next step.
        corner_contact: (8,) bool, which corners touch the ground at the current state.
        saturated: (12,) bool, which joints' torques the last :meth:`step` clipped at the
            URDF effort limit (all False after a reset).
        terrain: the ground (:mod:`sim.terrain`).
    """

    t: float
    q: np.ndarray
    v: np.ndarray
    dt: float
    corner_force: np.ndarray
    corner_contact: np.ndarray
    saturated: np.ndarray
    terrain: Terrain

    def step(self, tau: np.ndarray) -> Any:
        """Advance by ``dt`` with joint torques ``tau`` (12,) [N m], held over the step.

        Raises:
            PlantFailure: a bad torque (the state is left as it was), a state that turned
                non-finite, or a corner too deep in the ground.
        """
        ...

    def reset(self, q: np.ndarray | None = None, v: np.ndarray | None = None) -> None:
        """Start again at t = 0 from (q, v); keeps the pushes, forgets any failure."""
        ...

    def add_push(self, push: Push) -> None:
        """Schedule an external force on the trunk (:class:`sim.Push`, world-aligned)."""
        ...

    def clear_pushes(self) -> None:
        """Remove all scheduled pushes."""
        ...
