"""Penalty contact at the foot corners: spring-damper normal, anchored tangential spring.

Per corner, with depth d > 0 below the ground and n the ground normal (Appendix A's
contact model, a plain spring-damper with a tangential spring and a Coulomb limit):

- normal force ``f_n = max(k d + c d', 0)`` along n (never pulling), zero when d <= 0;
- tangential force ``f_t = -(k_t e + c_t v)_t``, with e the corner's displacement from its
  anchor (where it touched down) and v its velocity, both projected on the tangent plane;
- Coulomb limit ``|f_t| <= mu f_n``: beyond it f_t is scaled back onto the limit and the
  anchor slides to where the spring alone gives that force (slip); below it, the anchor
  stays (stick).

The law is vectorized over arrays of corners of any leading shape (the simulator uses
(2, 4): feet right, left, then corners 1..4), writes into preallocated buffers and does
not allocate per call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid_walk.mari2 import MARI2


@dataclass(frozen=True)
class ContactParams:
    """Contact law parameters, per corner.

    Defaults: k = 1e6 N/m, the low end of Appendix A's adaptive range (``minimumKspring``
    .. ``maximumKspring`` = 1e6 .. 1e7 N/m) and the first reproduction attempt's stiffness,
    with which its gait held; c = 1000 N s/m; a 1e5 N/m, 1000 N s/m tangential spring and
    damper (the first attempt's, with which the stance foot held still).

    Why, by :mod:`sim.advisor` (a corner of mass m under semi-implicit Euler is stable iff
    ``4 m > h^2 k + 2 h c``) at h = 0.5 ms:

    - standing on 8 corners, m = 86 / 8 = 10.75 kg: omega = 305 rad/s (48.5 Hz), damping
      ratio 0.15, h_max = 5.6 ms;
    - but the stiffest mode of the standing robot is a foot rocking on its corners about
      the ankle pitch joint, with 0.60 kg per corner (k over the largest generalized
      eigenvalue of the normal contact stiffness against the mass matrix, stand-up
      posture): omega = 1290 rad/s, damping ratio 0.65, h_max = 0.84 ms, 1.7 times the
      step. The simulator warns with this mass (:attr:`Simulator.rocking_corner_mass`).

    Explicit damping, not the spring, limits the step: the first attempt's 5000 N s/m (or
    Appendix A's 2000) puts the rocking mode's bound at 0.23 ms (0.53 ms, and the
    tangential coupling takes the rest: the linearized step's spectral radius is 1.03
    with free joints) and the standing robot chatters at 0.5 ms; a stiffer 1e7 N/m spring
    gives 0.40 ms. Critical damping of the standing mode
    (c = 2 sqrt(k m) = 6.6e3 N s/m) is out of reach for the same reason. 1000 N s/m keeps
    the linearized standing robot stable up to h = 0.75 ms with free joints and up to
    0.55 ms under a stiff 2e4 N m/rad joint PD.
    """

    stiffness: float = 1.0e6  # normal spring k [N/m]
    damping: float = 1000.0  # normal damper c [N s/m]
    tangent_stiffness: float = 1.0e5  # tangential spring k_t [N/m]
    tangent_damping: float = 1000.0  # tangential damper c_t [N s/m]
    mu: float = 0.7  # Coulomb friction coefficient (Appendix A)
    max_penetration: float = 0.02  # deepest corner the simulator accepts [m]

    def __post_init__(self) -> None:
        for name in ("stiffness", "damping", "tangent_stiffness", "tangent_damping", "mu"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"ContactParams.{name} must be finite and >= 0, got {value}")
        if self.tangent_stiffness <= 0.0:
            raise ValueError(
                "ContactParams.tangent_stiffness must be > 0 (the anchor law needs it)"
            )
        if not (np.isfinite(self.max_penetration) and self.max_penetration > 0.0):
            raise ValueError(
                f"ContactParams.max_penetration must be finite and > 0, got {self.max_penetration}"
            )

    @classmethod
    def appendix_a(cls) -> ContactParams:
        """Appendix A's plain values: 20000 N/m, 2000 N s/m, 1000 N/m tangential, mu 0.7.

        ``Bhorizontalfriction`` = 0.1 N s/m is read as the tangential damper. Too soft to
        walk on (thesis notes): the stance foot slides by centimetres. Static sinkage is
        about 5 mm per corner standing, so the penetration bound is raised to 5 cm.
        """
        return cls(
            stiffness=20000.0,
            damping=2000.0,
            tangent_stiffness=1000.0,
            tangent_damping=0.1,
            mu=0.7,
            max_penetration=0.05,
        )

    @classmethod
    def first_attempt(cls) -> ContactParams:
        """The first reproduction attempt's values: 1e6, 5000 N s/m; 1e5, 1000 N s/m."""
        return cls(stiffness=1.0e6, damping=5000.0)


#: Joint viscous friction of Appendix A [N m s/rad], every joint.
JOINT_FRICTION: float = MARI2.joint_friction


class CornerContacts:
    """The penalty law of :class:`ContactParams` over the 8 corners, with stick/slip state.

    Two forms of the same law:

    - :meth:`update` in a *terrain frame* (x, y tangent, z along a normal common to all
      corners: flat ground, a slope, the levels of a step). Arrays are component-major,
      ``(3, 2, 4)`` = (x y z, foot right/left, corner 1..4), and the normal and tangential
      parts share one spring-damper expression: ``f = K (a - p) - C v`` with
      K = (k_t, k_t, k), C = (c_t, c_t, c) and a = (anchor x, anchor y, ground height).
      Outputs: ``force`` (3, 2, 4) [N] in the terrain frame, ``touch`` (2, 4).
    - :meth:`update_general` in the world frame with a normal per corner (any height
      field), arrays ``(2, 4, 3)``; output ``force_world`` (2, 4, 3).

    Both write into preallocated buffers and do not allocate.
    """

    def __init__(self, params: ContactParams) -> None:
        self.params = params
        kt, k = params.tangent_stiffness, params.stiffness
        self._K = np.array([kt, kt, k])[:, None, None]
        self._C = np.array([params.tangent_damping, params.tangent_damping, params.damping])[
            :, None, None
        ]
        self.force = np.zeros((3, 2, 4))
        self.touch = np.zeros((2, 4), dtype=bool)
        #: (anchor x, anchor y, ground height) per corner, terrain frame [m].
        self.anchor = np.zeros((3, 2, 4))
        self.depth = np.zeros((2, 4))
        self._t3 = np.zeros((3, 2, 4))
        self._t2 = np.zeros((2, 2, 4))
        self._nrm = np.zeros((2, 4))
        self._lim = np.zeros((2, 4))
        self._slip = np.zeros((2, 4), dtype=bool)
        # World-frame form (general terrain).
        self.force_world = np.zeros((2, 4, 3))
        self.anchor_world = np.zeros((2, 4, 3))
        self._was = np.zeros((2, 4), dtype=bool)
        self._g_new = np.zeros((2, 4), dtype=bool)
        self._g_vn = np.zeros((2, 4))
        self._g_fn = np.zeros((2, 4))
        self._g_s1 = np.zeros((2, 4))
        self._g_s2 = np.zeros((2, 4))
        self._g_v1 = np.zeros((2, 4, 3))
        self._g_v2 = np.zeros((2, 4, 3))
        self._g_ft = np.zeros((2, 4, 3))
        self._g_n: np.ndarray = np.array([0.0, 0.0, 1.0])

        # Inputs of update(): positions and velocities, terrain frame, component-major.
        self.state = np.zeros((2, 3, 2, 4))
        self.pos = self.state[0]
        self.vel = self.state[1]
        self._views = (
            self.force,
            self.anchor,
            self.pos,
            self.vel,
            self._K,
            self._C,
            self._t3,
            self._t2,
            self.depth,
            self.touch,
            self._nrm,
            self._lim,
            self._slip,
            self.force[0],
            self.force[1],
            self.force[2],
            self.force[0:2],
            self.anchor[0:2],
            self.pos[0:2],
            params.mu,
            1.0 / params.tangent_stiffness,
            self._was,
            self._g_new,
        )

    def reset(self) -> None:
        """Forget all contacts: no corner touching, forces zero, anchors set anew."""
        self.force[:] = 0.0
        self.force_world[:] = 0.0
        self.touch[:] = False
        self._was[:] = False

    def update(self) -> None:
        """Forces at the corners of :attr:`pos`, :attr:`vel` (3, 2, 4), terrain frame.

        The caller fills ``pos``, ``vel``, ``anchor[2]`` (ground height under each corner,
        terrain frame) and ``depth`` = ``anchor[2] - pos[2]``. A corner's anchor is set
        where it is at the first step it is found below the ground.
        """
        (f, a, p, v, K, C, t3, t2, depth, touch, nrm, lim, slip, fx, fy, fn, ft, a_t, p_t, mu,
         inv_kt, was, new) = self._views  # fmt: skip
        np.greater(depth, 0.0, out=touch)
        np.greater(touch, was, out=new)  # touchdown: anchor where the corner touched
        np.copyto(a_t, p_t, where=new)
        np.copyto(was, touch)
        # Trial spring-damper force, normal and tangential at once: K (a - p) - C v.
        np.subtract(a, p, out=f)
        np.multiply(f, K, out=f)
        np.multiply(v, C, out=t3)
        np.subtract(f, t3, out=f)
        np.maximum(fn, 0.0, out=fn)  # never pulling
        np.multiply(fn, touch, out=fn)  # zero off the ground
        # Coulomb limit: f_t *= mu f_n / max(|f_t|, mu f_n), which is exactly 1 when sticking.
        np.hypot(fx, fy, out=nrm)
        np.multiply(fn, mu, out=lim)
        np.maximum(nrm, lim, out=nrm)
        np.maximum(nrm, 1e-300, out=nrm)
        np.divide(lim, nrm, out=lim)
        np.multiply(ft, lim, out=ft)
        # Slip (or zero normal force): the anchor slides to where the spring alone gives f_t.
        np.less(lim, 1.0, out=slip)
        np.multiply(ft, inv_kt, out=t2)
        np.add(t2, p_t, out=t2)
        np.copyto(a_t, t2, where=slip)

    def update_general(
        self, p: np.ndarray, v: np.ndarray, depth: np.ndarray, n: np.ndarray
    ) -> None:
        """World-frame form: positions, velocities (2, 4, 3), ``depth`` (2, 4), normals n.

        Args:
            p: corner positions (2, 4, 3) [m], world.
            v: corner velocities (2, 4, 3) [m/s], world.
            depth: penetration below the ground (2, 4) [m], > 0 inside.
            n: unit ground normals (2, 4, 3) (or (3,)).
        """
        prm = self.params
        self._g_n = n
        touch, was, new = self.touch, self._was, self._g_new
        fn, vn, s1, s2 = self._g_fn, self._g_vn, self._g_s1, self._g_s2
        v1, v2, ft, anchor = self._g_v1, self._g_v2, self._g_ft, self.anchor_world
        self.depth[:] = depth
        np.greater(depth, 0.0, out=touch)
        np.greater(touch, was, out=new)  # touchdown: anchor where the corner is
        np.copyto(anchor, p, where=new[..., None])
        np.vecdot(v, n, out=vn)
        np.multiply(depth, prm.stiffness, out=fn)
        np.multiply(vn, prm.damping, out=s1)
        np.subtract(fn, s1, out=fn)
        np.maximum(fn, 0.0, out=fn)
        np.multiply(fn, touch, out=fn)
        np.subtract(p, anchor, out=v1)
        np.multiply(v1, prm.tangent_stiffness, out=v1)
        np.multiply(v, prm.tangent_damping, out=v2)
        np.add(v1, v2, out=v1)
        np.vecdot(v1, n, out=s1)
        np.multiply(s1[..., None], n, out=v2)
        np.subtract(v2, v1, out=ft)
        np.vecdot(ft, ft, out=s1)
        np.sqrt(s1, out=s1)
        np.multiply(fn, prm.mu, out=s2)
        np.maximum(s1, s2, out=s1)
        np.maximum(s1, 1e-300, out=s1)
        np.divide(s2, s1, out=s2)
        np.multiply(ft, s2[..., None], out=ft)
        slip = s2 < 1.0
        slip &= touch
        np.multiply(ft, 1.0 / prm.tangent_stiffness, out=v1)
        np.add(v1, p, out=v1)
        np.copyto(anchor, v1, where=slip[..., None])
        np.multiply(fn[..., None], n, out=self.force_world)
        np.add(self.force_world, ft, out=self.force_world)
        np.copyto(was, touch)

    def elastic_energy(self, p: np.ndarray, general: bool = False) -> float:
        """Energy [J] in the springs of the touching corners (allocates).

        ``1/2 k d^2 + 1/2 k_t |e_t|^2`` over the corners with d > 0, with the anchors of the
        last update; ``p`` as that update's (terrain frame (3, 2, 4), or world (2, 4, 3)
        with ``general``).
        """
        prm, touch, depth = self.params, self.touch, self.depth
        if general:
            e = p - self.anchor_world
            n = self._g_n
            e_t = e - np.sum(e * n, axis=-1, keepdims=True) * n
            e2 = np.sum(e_t * e_t, axis=-1)
        else:
            e2 = np.sum((p[0:2] - self.anchor[0:2]) ** 2, axis=0)
        per = 0.5 * prm.stiffness * depth**2 + 0.5 * prm.tangent_stiffness * e2
        return float(np.sum(per[touch]))
