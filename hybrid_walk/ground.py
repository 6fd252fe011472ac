"""Ground estimate from the stance feet's contact: terrain-relative references (issue 12).

The thesis's references are absolute world heights: the trunk at z = h, the swing foot
at z = 0 (6.1), the height bound and the landing law above z = 0. On a slope or stairs
they drift away from the ground. Without a terrain map, the ground under each foot is
known where that foot stands: a sole with its four corners loaded lies on the ground,
so the plane through its corners is the ground's plane there (height and slope). This
module keeps that plane per foot (:class:`GroundEstimate`, owned by the controller) and
makes the references relative to it, the way legged controllers with proprioceptive
terrain estimates do (e.g. Focchi et al., "Heuristic planning for rough terrain
locomotion in presence of external disturbances and variable perception quality",
2020, the plane fitted through the stance feet; Kajita et al., "Biped walking pattern
generation by using preview control of zero-moment point", ICRA 2003, heights relative
to the support):

- trunk height: h + g_f - g_0, g_f the support's ground under the trunk reference,
  low-passed over ``time_constant`` (no jump when the support changes on stairs), g_0
  its value at the start (so the reference starts where the scenario put it);
- the swing foot's z target of (6.1), its height bound and the landing law's height:
  above the stance foot's plane; the sole's reference attitude parallel to that plane;
- the landing ends on contact: below the estimate, an unloaded foot keeps descending at
  ``search_speed`` until its corners feel the ground (a step down), and a step up ends
  where the contact is felt.

The trunk's attitude reference stays level (the thesis's): pitching the trunk with the
slope would move its centre of mass (0.25 m above the body origin) along the slope, off
the support, by 0.25 sin(angle) (2.2 cm at 5 deg), and the legs take the slope anyway.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hybrid_walk.checks import require_nonnegative
from hybrid_walk.edges import EdgeMemory, EdgeParams
from hybrid_walk.mari2 import FOOT_CORNERS
from hybrid_walk.references import TrunkTarget


@dataclass(frozen=True)
class GroundParams:
    """Switch and parameters of the ground estimate (``controller.ground.*``); off by default."""

    enabled: bool = False  # False: every reference absolute, as the thesis (bit-identical)
    min_force: float = 5.0  # sensed corner normal force that counts as loaded [N]
    time_constant: float = 0.5  # low-pass of the trunk's ground height [s]
    slope: bool = True  # estimate the plane's slope (False: a level plane at the height)
    search_speed: float = 0.03  # landing: descent below the estimate until contact [m/s]
    #: Swing clearance above the estimate [m] for stairs: the height bound becomes at
    #: least this, and the foot's forward target advances with its height (the toes stay
    #: clear of a riser while it rises). 0: off.
    step_clearance: float = 0.0
    #: With ``step_clearance``: through (7.10)'s hold (and a crossing's longer one) g_z is
    #: the height bound's spring-damper itself, g + k (c - z) - c_d z' (z above the
    #: estimate), two-sided: a virtual spring that lifts the sole to the clearance, as the
    #: height springs of virtual model control (Pratt et al., "Virtual model control: an
    #: intuitive approach for bipedal locomotion", IJRR 2001), not only one that stops
    #: (7.10)'s rise there. Walking backward (7.10)'s g_z lifts the sole 2.5 cm in its
    #: hold, so the forward step, which waits for the rise, was a third of its length.
    #: False (default): the bound one-sided, as before.
    clearance_lift: bool = False
    #: With ``step_clearance``: the foot's forward target advances with its height (True,
    #: default). False: it goes to (6.1)'s target at once, and only a swing across an edge
    #: already felt (``edges``) waits for the rise (:meth:`EdgeMemory.foothold`): walking
    #: backward the lift is slow, and every step waiting for it was short (the reference
    #: then ran past the stance heel), on flat ground too.
    clearance_share: bool = True
    #: Swing clearance against the ground ahead (:meth:`GroundEstimate.height_ahead`): the
    #: height bound of (7.10)'s lift is taken above the higher of the plane under the foot
    #: and under its target, so walking up a slope the foot keeps clear of the ground it
    #: has still to pass over (False: the plane under the foot). The landing law stays
    #: above the plane under the foot.
    ahead: bool = False
    #: k_a [1/s^2]: with ``ahead``, (7.10)'s lift g_z is raised by k_a times the rise of
    #: the ground ahead over the ground under the foot (0 on level ground or downhill).
    ahead_stiffness: float = 100.0
    #: With ``ahead``: (7.10)'s hold goes on (for at most another ``swing.gz_hold``) while
    #: the ground at the swing target is more than this above the ground under the foot
    #: [m]; 0: the hold ends on its clock.
    ahead_rise: float = 0.0
    #: A foot's fitted plane steeper than this [deg] is an edge under the sole (a foot
    #: straddling a stair's edge), not a slope (:meth:`GroundEstimate.edge_plane`); None: off.
    max_slope: float | None = None
    #: Stair edges felt by the swing foot and footholds kept clear of them
    #: (:mod:`hybrid_walk.edges`); off by default.
    edges: EdgeParams = field(default_factory=EdgeParams)
    #: The ground the trunk's height is taken above: "mean" (default) of the support feet's
    #: planes under the trunk; "lowest" of them: on stairs the trunk stays at its height
    #: above the lower foot in double support, so the trailing leg is not stretched when
    #: it lifts (the leading one, a step higher, bends more), and going down it comes
    #: down with the leading foot. (The height stays relative to a stance foot's plane,
    #: as in Focchi et al. 2020 above; which foot is our choice, measured in
    #: benchmarks/stairs.py.)
    trunk_ground: str = "mean"
    #: With ``clearance_share`` and ``max_slope``: a swing whose stance foot stands across
    #: an edge with the lower level ahead (its fitted ramp falling in the walking
    #: direction, :meth:`GroundEstimate.falls_ahead`) takes (6.1)'s step at once: the
    #: ground falls away in front, there is no riser for the toes to clear. False
    #: (default): every step waits for the rise, so walking down from a foot straddling
    #: the first edge the swing (lifting 2-3 cm from it) made steps of 4-5 cm and the
    #: robot fell forward over both straddling feet (forward down on sim, 19.6 s). The
    #: swing height needed is the obstacle's ahead, not a fixed one (the terrain-relative
    #: swing heights of Focchi et al. 2020, above: the swing's apex above the ground to
    #: be crossed).
    share_down: bool = False

    def __post_init__(self) -> None:
        if self.trunk_ground not in ("mean", "lowest"):
            raise ValueError(
                f"ground.trunk_ground must be 'mean' or 'lowest', got {self.trunk_ground!r}"
            )
        if self.max_slope is not None and not (0.0 < self.max_slope < 90.0):
            raise ValueError(f"ground.max_slope must be in (0, 90) deg, got {self.max_slope}")
        require_nonnegative(
            self,
            "ground",
            (
                "min_force",
                "time_constant",
                "search_speed",
                "step_clearance",
                "ahead_stiffness",
                "ahead_rise",
            ),
        )
        if self.time_constant == 0.0:
            raise ValueError("ground.time_constant must be > 0 s")
        if self.share_down and self.max_slope is None:  # (no edge planes: it would do nothing)
            raise ValueError("ground.share_down needs ground.max_slope (the edge planes)")


class GroundEstimate:
    """The ground under each foot, from its loaded corners; the support's under the trunk.

    Each foot's plane z = z_c + s . ((x, y) - p_c), through the centre p_c of its corners,
    is refreshed at every tick its four corners are loaded (sensed normal force above
    ``min_force``): the least-squares plane through the corners' positions (exact for a
    flat sole), or a level plane at their mean height with ``slope = False``.
    """

    def __init__(self, params: GroundParams | None = None) -> None:
        self.params = GroundParams() if params is None else params
        #: Per foot with a plane: (x_c, y_c, z_c, s_x, s_y) as floats (:attr:`planes`).
        self._coefficients: dict[str, tuple[float, ...]] = {}
        #: The support's planes' coefficients (those with a plane), set by update.
        self._support_planes: list[tuple[float, ...]] = []
        slope = self.params.max_slope
        self._max_gradient = None if slope is None else math.tan(math.radians(slope))
        self.filtered: float | None = None  # g_f [m]
        self.rate = 0.0  # dg_f/dt [m/s]
        self.origin = 0.0  # g_0 [m]
        self.loaded = np.zeros(8, dtype=bool)  # corners loaded at the last update
        #: Per foot: the fitted dz/dx of its last plane if that was an edge plane (the
        #: sole across an edge, ``max_slope``), else 0.0.
        self.straddle: dict[str, float] = {"r": 0.0, "l": 0.0}
        self._last_t: float | None = None
        self._support: tuple[str, ...] = ("r", "l")
        self._swing_start = 0.0  # [s] entry into the current single support
        #: The edges felt by the swing foot (``params.edges``), None when off.
        self.edges = EdgeMemory(self.params.edges) if self.params.edges.enabled else None
        self._rotation: np.ndarray | None = None  # rotation() since the last update
        self._gradient: np.ndarray | None = None  # gradient() since the last update

    def update(
        self,
        t: float,
        support: tuple[str, ...],
        corners: np.ndarray,
        normal_forces: np.ndarray,
        trunk_xy: np.ndarray,
    ) -> None:
        """Refresh the feet's planes and the trunk's filtered ground height at time t [s].

        Args:
            t: time [s].
            support: the stance feet ("r", "l" or both).
            corners: the 8 corner positions, world [m] (right 1..4, left 1..4), (8, 3).
            normal_forces: their sensed normal forces [N] (8,).
            trunk_xy: where the trunk's ground height is taken, world (x, y) [m].
        """
        self.loaded = normal_forces > self.params.min_force
        self._rotation = self._gradient = None  # the support's plane may change: anew
        loaded = self.loaded.tolist()  # all() of a list: a fifth of ndarray.all's cost
        for side, rows in FOOT_CORNERS.items():
            if all(loaded[rows]):
                self._coefficients[side], edge_slope = self._fit(corners[rows])
                if self._max_gradient is not None:
                    self.straddle[side] = edge_slope
                    if self.edges is not None and self.straddle[side] != 0.0:
                        rest = FOOT_CORNERS["l" if side == "r" else "r"]
                        other = corners[rest] if all(loaded[rest]) else None
                        self.edges.observe_drop(corners[rows], self.straddle[side], other)
        if support != self._support and len(support) == 1:
            self._swing_start = t
        self._support = support
        coefficients = self._coefficients
        self._support_planes = [coefficients[side] for side in support if side in coefficients]
        if self.edges is not None and len(support) == 1:
            rows = FOOT_CORNERS["l" if support[0] == "r" else "r"]
            swing = corners[rows]
            ground = [self.foot_height(support[0], x, y) for x, y in swing[:, 0:2].tolist()]
            if ground[0] is not None:
                self.edges.observe(
                    t, self._swing_start, swing, normal_forces[rows], np.array(ground)
                )
        if self.params.trunk_ground == "lowest":
            under = self._support_heights(trunk_xy[0], trunk_xy[1])
            edges = self.edges
            if (
                edges is not None
                and edges.drop is not None
                and any(self.straddle[side] != 0.0 for side in support)
            ):  # edges.down_edges: a stance foot across it stands on its lower level too
                under.append(edges.drop_top)
            target = min(under) if under else None
        else:
            target = self.support_height(trunk_xy[0], trunk_xy[1])
        if target is None:
            return
        if self.filtered is None:
            self.filtered = self.origin = target
            self._last_t = t
            return
        dt = t - (self._last_t if self._last_t is not None else t)
        self._last_t = t
        self.rate = (target - self.filtered) / self.params.time_constant
        # Exact discretization of the first-order low-pass over dt.
        self.filtered += (target - self.filtered) * (
            1.0 - math.exp(-dt / self.params.time_constant)
        )

    @property
    def planes(self) -> dict[str, tuple[np.ndarray, float, np.ndarray] | None]:
        """Per foot: (centre (x, y), height z_c [m], gradient s = (dz/dx, dz/dy)), or None."""
        planes: dict[str, tuple[np.ndarray, float, np.ndarray] | None] = {"r": None, "l": None}
        for side, (x_c, y_c, z_c, s_x, s_y) in self._coefficients.items():
            planes[side] = (np.array([x_c, y_c]), z_c, np.array([s_x, s_y]))
        return planes

    def _fit(self, points: np.ndarray) -> tuple[tuple[float, ...], float]:
        """The plane of a foot's loaded corners, and its fitted dz/dx if taken for an edge.

        Returns its coefficients (x_c, y_c, z_c, s_x, s_y), and the fitted ramp's dz/dx
        if that was steeper than ``max_slope`` (:meth:`edge_plane` then), else 0.0.
        """
        # The centre: numpy's mean (the corners summed in order, then divided) on floats.
        rows = points.tolist()
        cx, cy, cz = rows[0]
        for x, y, z in rows[1:]:
            cx, cy, cz = cx + x, cy + y, cz + z
        n = len(rows)
        cx, cy, cz = cx / n, cy / n, cz / n
        if not self.params.slope:
            return (cx, cy, cz, 0.0, 0.0), 0.0
        d = points - np.array([cx, cy, cz])
        # Least squares z = c + s . (x, y) by its 2 x 2 normal equations (Cramer's rule):
        # the same solution as a general solver for the sole's 4 corners, a tenth of its cost.
        # (ndarray.dot: the same BLAS product as @, at half its call's cost.)
        a, b, z = d[:, 0], d[:, 1], d[:, 2]
        saa, sab, sbb = float(a.dot(a)), float(a.dot(b)), float(b.dot(b))
        det = saa * sbb - sab * sab
        if not det > 1e-12 * max(saa * sbb, 1e-300):  # corners on a line: no plane
            sx, sy = np.linalg.lstsq(d[:, 0:2], z, rcond=None)[0].tolist()
        else:
            saz, sbz = float(a.dot(z)), float(b.dot(z))
            sx, sy = (sbb * saz - sab * sbz) / det, (saa * sbz - sab * saz) / det
        if self._max_gradient is not None and math.hypot(sx, sy) > self._max_gradient:
            centre, z_edge, gradient = self.edge_plane(points)
            return (*centre.tolist(), z_edge, *gradient.tolist()), sx
        return (cx, cy, cz, sx, sy), 0.0

    @staticmethod
    def edge_plane(points: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
        """The plane of a foot across an edge: level, at its highest loaded corner.

        A sole whose corners stand on two levels (toe on a tread, heel on the one below,
        or the reverse) fits a ramp of atan(rise / foot length), 14 deg for 5 cm under a
        20 cm sole, that is not there. Planes steeper than ``max_slope`` are taken for
        such an edge: the ground is level there (stairs' treads are), and of the two
        levels the higher is the one the next swing must clear.
        """
        centre = points.mean(axis=0)
        return centre[0:2].copy(), float(points[:, 2].max()), np.zeros(2)

    def falls_ahead(self, side: str, direction: float) -> bool:
        """True if foot ``side`` stands across an edge with the lower level ahead.

        Its last plane was an edge plane (:meth:`edge_plane`) whose fitted ramp falls
        along ``direction`` (+1: +x): the sole's far corners on the lower tread.
        """
        return self.straddle[side] * direction < 0.0

    def foot_height(self, side: str, x: float, y: float) -> float | None:
        """The plane of foot ``side`` at (x, y) [m], or None before it first stood."""
        plane = self._coefficients.get(side)
        if plane is None:
            return None
        x_c, y_c, z, s_x, s_y = plane  # floats: the same arithmetic as on the arrays
        return z + s_x * (x - x_c) + s_y * (y - y_c)

    def height_ahead(self, x: float, y: float, dx: float, dy: float) -> float:
        """The highest ground over the segment from (x, y) to (x + dx, y + dy) [m].

        The support's plane (:meth:`height`) is linear along the segment, so its highest
        point is one of the two ends: max(g(x, y), g(x + dx, y + dy)). Walking up a slope
        that is the ground at the foot's target (the rise still to be passed over: tan(a)
        times the distance left); walking down, or on level ground, the ground under it.
        The clearance is then that of the swing path over the estimated terrain, not of
        the ground under the foot alone: the one-step-ahead form of the terrain-relative
        swing heights of the proprioceptive rough-terrain controllers (Focchi et al.
        2020, above, the swing height above the plane of the stance feet).
        """
        return max(self.height(x, y), self.height(x + dx, y + dy))

    def support_height(self, x: float, y: float) -> float | None:
        """Mean over the support's feet (those with a plane) of their planes at (x, y) [m]."""
        heights = self._support_heights(x, y)
        return sum(heights) / len(heights) if heights else None

    def _support_heights(self, x: float, y: float) -> list[float]:
        """:meth:`foot_height` of each support foot with a plane (kept by update, as floats)."""
        return [
            z + s_x * (x - x_c) + s_y * (y - y_c) for x_c, y_c, z, s_x, s_y in self._support_planes
        ]

    def heights_above(self, points: np.ndarray) -> list[float]:
        """Each point's height above :meth:`height` under it [m]; points world (n, 3) [m]."""
        ground = self.height if self.edges is not None else self._plane_height
        return [z - ground(x, y) for x, y, z in points.tolist()]

    def _plane_height(self, x: float, y: float) -> float:
        """:meth:`support_height`, 0 before any plane [m]: :meth:`height` without edges."""
        heights = self._support_heights(x, y)
        return sum(heights) / len(heights) if heights else 0.0

    def height(self, x: float, y: float) -> float:
        """The ground for the swing foot at (x, y) [m]: the support's plane (0 before any).

        With ``edges``, beyond the last edge felt at least the height touched there;
        with ``edges.down_edges``, beyond a down edge's bound the lower level's height.
        """
        h = self._plane_height(x, y)
        edges = self.edges
        if edges is None:
            return h
        if (floor := edges.floor(x)) is not None:
            h = max(h, floor)  # beyond a felt edge: at least the height touched there
        if (drop := edges.drop_floor(x)) is not None:
            h = drop  # beyond a down edge's bound: the lower level stood on (edges.down_edges)
        return h

    def gradient(self) -> np.ndarray:
        """The support's plane gradient (dz/dx, dz/dy), mean over its feet.

        Computed once per :meth:`update` (read-only: the planes change only there; the
        swing law reads it two or three times a tick).
        """
        if self._gradient is None:
            self._gradient = self._support_gradient()
            self._gradient.flags.writeable = False
        return self._gradient

    def _support_gradient(self) -> np.ndarray:
        """:meth:`gradient`, computed from the support's planes."""
        coefficients = self._coefficients
        grads = [np.array(c[3:5]) for side in self._support if (c := coefficients.get(side))]
        if not grads:
            return np.zeros(2)
        return grads[0] if len(grads) == 1 else 0.5 * (grads[0] + grads[1])

    def rotation(self) -> np.ndarray:
        """A sole attitude parallel to the support's plane (identity on level ground).

        Its z axis is the plane's normal, its x axis world x projected on the plane.
        Computed once per :meth:`update` (read-only: the planes change only there).
        """
        if self._rotation is None:
            self._rotation = self._plane_rotation()
        return self._rotation

    def _plane_rotation(self) -> np.ndarray:
        """:meth:`rotation`, computed from the support's plane gradient."""
        sx, sy = self.gradient().tolist()
        k = 1.0 / math.sqrt(sx * sx + sy * sy + 1.0)
        n0, n1, n2 = -sx * k, -sy * k, k  # the unit normal n
        x0, x1, x2 = 1.0 - n0 * n0, -n0 * n1, -n0 * n2  # world x minus its normal part
        r = 1.0 / math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        x0, x1, x2 = x0 * r, x1 * r, x2 * r
        y0, y1, y2 = n1 * x2 - n2 * x1, n2 * x0 - n0 * x2, n0 * x1 - n1 * x0  # n x x
        R = np.array([[x0, y0, n0], [x1, y1, n1], [x2, y2, n2]])
        R.flags.writeable = False
        return R

    @property
    def offset(self) -> float:
        """g_f - g_0: how far the ground under the trunk rose since the start [m]."""
        return 0.0 if self.filtered is None else self.filtered - self.origin

    def relative_target(self, target: TrunkTarget) -> TrunkTarget:
        """The trunk target raised by :attr:`offset`, its z velocity by dg_f/dt."""
        if self.filtered is None:
            return target
        position = target.position.copy()
        velocity = target.velocity.copy()
        position[2] += self.offset
        velocity[2] += self.rate
        return TrunkTarget(
            position=position,
            velocity=velocity,
            acceleration=target.acceleration,
            rotation=target.rotation,
            angular_velocity=target.angular_velocity,
            angular_acceleration=target.angular_acceleration,
        )
