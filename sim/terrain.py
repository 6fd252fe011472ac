"""Terrains: ground height and unit normal at horizontal positions (x, y).

Every terrain answers :meth:`Terrain.height` and :meth:`Terrain.normal` (vectorized over
arrays of x and y) and :meth:`Terrain.penetration`, the depth of points below the ground
and the normal there, which is what the contact law uses. Planar terrains (:class:`Flat`,
:class:`Slope`) also publish their plane (``n . p = offset``) so that the simulator can
take a fast path (one matrix product for the eight corners).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

_UP = np.array([0.0, 0.0, 1.0])


class Terrain:
    """Ground as a height field z = height(x, y) with normal(x, y) (unit, pointing up)."""

    #: ``(n, offset)`` of a planar terrain: the ground is ``{p : n . p = offset}``; else None.
    plane: tuple[np.ndarray, float] | None = None
    #: The normal, where it is the same everywhere (planes, levels of a step); else None.
    constant_normal: np.ndarray | None = None

    def frame(self) -> np.ndarray | None:
        """Rotation (rows t1, t2, n) from world to the terrain frame, if the normal is constant.

        t1 is the steepest ascent in the plane (world x on level ground), t2 = n x t1.
        """
        n = self.constant_normal
        if n is None:
            return None
        n = np.asarray(n, dtype=float) / np.linalg.norm(n)
        t1 = np.array([1.0, 0.0, 0.0]) - n[0] * n  # x projected on the plane
        if np.linalg.norm(t1) < 1e-9:
            t1 = np.array([0.0, 1.0, 0.0]) - n[1] * n
        if abs(n[2]) < 1.0 - 1e-15:  # steepest ascent: -(n_x, n_y, 0) projected
            up = np.array([-n[0], -n[1], 0.0])
            t1 = up - (up @ n) * n
        t1 /= np.linalg.norm(t1)
        return np.array([t1, np.cross(n, t1), n])

    def height(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Ground height [m] at (x, y) [m], broadcast over x and y."""
        raise NotImplementedError

    def normal(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Unit ground normal at (x, y), shape ``broadcast(x, y).shape + (3,)``."""
        raise NotImplementedError

    def penetration(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Depth [m] of ``points`` (..., 3) below the ground (> 0 inside) and the normal there.

        For a height field the depth is measured along the normal, ``(height - z) n_z``:
        exact for a plane, first order in the slope change otherwise.
        """
        x, y, z = points[..., 0], points[..., 1], points[..., 2]
        n = self.normal(x, y)
        return (self.height(x, y) - z) * n[..., 2], n


@dataclass(frozen=True)
class Flat(Terrain):
    """Horizontal ground at height ``z0``."""

    z0: float = 0.0  # [m]

    def __post_init__(self) -> None:
        object.__setattr__(self, "plane", (_UP.copy(), float(self.z0)))
        object.__setattr__(self, "constant_normal", _UP.copy())

    def height(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Ground height [m]: z0 everywhere."""
        return np.full(np.broadcast(np.asarray(x), np.asarray(y)).shape, self.z0)

    def normal(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Unit normal: +z everywhere."""
        shape = np.broadcast(np.asarray(x), np.asarray(y)).shape
        return np.broadcast_to(_UP, shape + (3,)).copy()


@dataclass(frozen=True)
class Slope(Terrain):
    """Plane through (0, 0, z0) rising at ``angle`` along the horizontal ``heading``.

    Heading 0 rises along +x: z = z0 + tan(angle) (x cos(heading) + y sin(heading)).
    """

    angle: float = 0.0  # inclination [rad], |angle| < pi/2
    heading: float = 0.0  # horizontal direction of steepest ascent, from +x [rad]
    z0: float = 0.0  # height at the origin [m]

    def __post_init__(self) -> None:
        if not abs(self.angle) < math.pi / 2:
            raise ValueError(f"slope angle must be in (-pi/2, pi/2), got {self.angle}")
        sa, ca = math.sin(self.angle), math.cos(self.angle)
        n = np.array([-sa * math.cos(self.heading), -sa * math.sin(self.heading), ca])
        object.__setattr__(self, "plane", (n, float(self.z0 * ca)))
        object.__setattr__(self, "constant_normal", n.copy())

    @property
    def uphill(self) -> np.ndarray:
        """Unit vector along the steepest ascent, in the plane."""
        sa, ca = math.sin(self.angle), math.cos(self.angle)
        return np.array([ca * math.cos(self.heading), ca * math.sin(self.heading), sa])

    def height(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Ground height [m] of the plane."""
        t = math.tan(self.angle)
        return self.z0 + t * (
            np.asarray(x) * math.cos(self.heading) + np.asarray(y) * math.sin(self.heading)
        )

    def normal(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Unit normal of the plane, the same everywhere."""
        shape = np.broadcast(np.asarray(x), np.asarray(y)).shape
        assert self.plane is not None
        return np.broadcast_to(self.plane[0], shape + (3,)).copy()


def _riser_contact(
    at_riser: np.ndarray,
    d_side: np.ndarray,
    d_floor: np.ndarray,
    d_top: np.ndarray,
    side: float,
    heading: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Depth [m] and normal (..., 3) where a level meets a riser (Step's and Stairs' law).

    ``d_side`` is the depth into the block from the riser, ``d_floor`` below the lower
    level, ``d_top`` below the point's own level; ``at_riser`` marks the points whose
    block has a riser. Below the lower level the riser is no face (the floor's solid
    meets the block's): there the floor's depth holds, so that depth is continuous across
    the edge. Near the foot of the riser, max(d_side, d_floor) stands for the distance
    to the concave corner, along whichever face is farther.
    """
    inner = np.maximum(d_side, d_floor)
    riser = at_riser & (inner < d_top) & (d_side >= d_floor)
    depth = np.where(at_riser, np.minimum(d_top, inner), d_top)
    n = np.broadcast_to(_UP, depth.shape + (3,)).copy()
    n[riser] = (-side * heading[0], -side * heading[1], 0.0)
    return depth, n


@dataclass(frozen=True)
class Step(Terrain):
    """Flat ground at ``z0`` with a level ``rise`` higher beyond an edge, and its riser.

    The edge is the vertical plane through (edge, 0) facing ``heading`` (0: the step up
    lies at x >= edge). The riser is a contact surface: a point inside the step's block
    (beyond the edge, below its top; for a step down, before the edge below the upper
    level) is as deep as the nearer of the block's two faces, the top (normal +z) or the
    riser (normal horizontal, facing the lower side), except below the lower level, where
    the riser ends and the floor's depth holds (depth stays continuous across the edge).
    A toe that runs into the riser is pushed back, not up onto the step.
    """

    rise: float = 0.05  # step height [m] (negative: a step down)
    edge: float = 0.5  # distance of the edge from the origin along the heading [m]
    heading: float = 0.0  # direction in which the ground steps [rad]
    z0: float = 0.0  # ground height before the edge [m]
    _dir: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        vals = (self.rise, self.edge, self.heading, self.z0)
        if not all(map(math.isfinite, vals)):
            raise ValueError(f"step needs finite rise, edge, heading, z0, got {vals}")
        object.__setattr__(self, "_dir", np.array([math.cos(self.heading), math.sin(self.heading)]))

    def height(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Ground height [m]: z0 before the edge, z0 + rise beyond it."""
        s = np.asarray(x) * self._dir[0] + np.asarray(y) * self._dir[1]
        return np.where(s >= self.edge, self.z0 + self.rise, self.z0)

    def normal(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Unit normal of the levels: +z (the riser's is in :meth:`penetration`)."""
        shape = np.broadcast(np.asarray(x), np.asarray(y)).shape
        return np.broadcast_to(_UP, shape + (3,)).copy()

    def penetration(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Depth [m] below the nearest surface (level or riser) and its normal (..., 3)."""
        x, y, z = points[..., 0], points[..., 1], points[..., 2]
        s = x * self._dir[0] + y * self._dir[1]
        side = 1.0 if self.rise >= 0.0 else -1.0  # the block lies at side * (s - edge) >= 0
        top = self.z0 + max(self.rise, 0.0)  # the block's top
        floor = self.z0 + min(self.rise, 0.0)  # the level beside it
        d_side = side * (s - self.edge)  # > 0 inside the block, horizontally
        d_floor = floor - z  # > 0 below the lower level
        in_block = d_side >= 0.0
        d_top = np.where(in_block, top, floor) - z
        return _riser_contact(in_block, d_side, d_floor, d_top, side, self._dir)


@dataclass(frozen=True)
class Stairs(Terrain):
    """``count`` steps of ``rise`` each, ``tread`` long, the first edge at ``edge``.

    Along the horizontal ``heading`` (0: up along +x) the ground is at ``z0`` before
    ``edge``, at ``z0 + k rise`` on the k-th tread (k = 1..count) and stays at the top
    level after the last one. The risers are contact surfaces as :class:`Step`'s: a point
    below its tread's level is as deep as the nearer of that tread's top and the riser
    it rose over (going up: the edge behind; going down: the edge ahead), except below
    the lower level, where that level's depth holds.
    """

    rise: float = 0.05  # height of each step [m] (negative: stairs down)
    tread: float = 0.3  # length of each tread [m]
    count: int = 3  # number of steps
    edge: float = 0.5  # distance of the first edge from the origin along the heading [m]
    heading: float = 0.0  # direction in which the stairs go [rad]
    z0: float = 0.0  # ground height before the first edge [m]
    _dir: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not (self.tread > 0.0 and self.count >= 1):
            raise ValueError(f"stairs need tread > 0 and count >= 1, got {self}")
        object.__setattr__(self, "_dir", np.array([math.cos(self.heading), math.sin(self.heading)]))

    def _tread(self, s: np.ndarray) -> np.ndarray:
        """Index of the tread at distance s along the heading (0 before the first edge)."""
        return np.clip(np.floor((s - self.edge) / self.tread) + 1.0, 0.0, self.count)

    def height(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Ground height [m]: z0 plus the rise of every edge passed."""
        s = np.asarray(x) * self._dir[0] + np.asarray(y) * self._dir[1]
        return self.z0 + self.rise * self._tread(s)

    def normal(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Unit normal: +z on every level."""
        shape = np.broadcast(np.asarray(x), np.asarray(y)).shape
        return np.broadcast_to(_UP, shape + (3,)).copy()

    def penetration(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Depth [m] below the nearest surface (tread or riser) and its normal (..., 3).

        :class:`Step`'s law at each point's own edge: the riser between its tread and
        the lower neighbour.
        """
        x, y, z = points[..., 0], points[..., 1], points[..., 2]
        s = x * self._dir[0] + y * self._dir[1]
        k = self._tread(s)
        up = self.rise >= 0.0
        side = 1.0 if up else -1.0
        j = k if up else k + 1.0  # the edge of the riser: behind (up) or ahead (down)
        has_riser = (j >= 1.0) & (j <= self.count)
        edge = self.edge + (j - 1.0) * self.tread
        top = self.z0 + self.rise * (j if up else j - 1.0)  # this tread's level
        floor = top - abs(self.rise)  # the lower neighbour's
        d_side = side * (s - edge)  # >= 0: into this tread's block, from its riser
        d_floor = floor - z
        d_top = self.z0 + self.rise * k - z
        return _riser_contact(has_riser, d_side, d_floor, d_top, side, self._dir)
