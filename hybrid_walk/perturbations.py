"""Perturbations of a walk as parameters: pushes, terrain, model mismatch, contact sensor.

Each group is a typed dataclass of a :class:`~hybrid_walk.scenarios.Scenario` (``push``,
``terrain``, ``mismatch``, ``sensor``) and so has dotted names for ``--set`` and the
sweeps (``push.impulse``, ``terrain.angle``, ``mismatch.trunk_mass``, ``sensor.noise``
...). This module holds only descriptions and the pure functions on them (the robot
description a mismatch gives, the support intervals of a log); the scenarios turn them
into a plant (terrain, pushes) and a sensor.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from hybrid_walk.mari2 import Mari2
from hybrid_walk.phase import Phase

#: Values of :attr:`Push.phase`: "" (the push is at :attr:`Push.time`), or a support.
PUSH_PHASES = ("", "single", "double")
#: Values of :attr:`Push.stance` for single support: any, the left foot's, the right one's.
STANCES = ("", "left", "right")
TERRAINS = ("flat", "slope", "step", "stairs")


@dataclass(frozen=True)
class Push:
    """A push on the trunk: a constant horizontal force for ``duration`` seconds.

    The force is ``impulse / duration`` along ``direction`` in the ground plane (world
    x-y; 0 deg = +x, forward; 90 deg = +y, to the left), applied at ``point`` of the
    trunk frame (its centre of mass by default). It starts at ``time``, or, with
    ``phase`` set, it is centred on the middle of the ``step``-th support of that phase
    (single supports of ``stance`` only, if given). Support times come from the same walk
    run without pushes (see :func:`hybrid_walk.scenarios.Scenario.resolved`); the double
    support of the start, before the first lift-off, is not counted.
    """

    impulse: float = 0.0  # [N s]; 0: no push
    direction: float = 0.0  # [deg] in the ground plane, 0 = +x, 90 = +y
    time: float | None = None  # start [s]
    phase: str = ""  # "single" or "double": push at the middle of a support instead
    step: int = 1  # which support of that phase (1: the first)
    stance: str = ""  # single support: "left" or "right" stance only ("": either)
    duration: float = 0.1  # [s]
    point: tuple[float, float, float] = (-0.05, 0.0, 0.25)  # trunk frame [m] (its CoM)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.impulse) and math.isfinite(self.direction)):
            raise ValueError(f"push impulse and direction must be finite, got {self}")
        if not (math.isfinite(self.duration) and self.duration > 0.0):
            raise ValueError(f"push.duration must be > 0 s, got {self.duration}")
        if self.phase not in PUSH_PHASES:
            raise ValueError(f"push.phase must be 'single', 'double' or '', got {self.phase!r}")
        if self.stance not in STANCES:
            raise ValueError(f"push.stance must be 'left', 'right' or '', got {self.stance!r}")
        if self.step < 1:
            raise ValueError(f"push.step counts supports from 1, got {self.step}")
        if len(self.point) != 3 or not all(map(math.isfinite, self.point)):
            raise ValueError(f"push.point must be a finite 3-vector, got {self.point}")
        if self.time is not None and not (math.isfinite(self.time) and self.time >= 0.0):
            raise ValueError(f"push.time must be >= 0 s, got {self.time}")
        if self.active and self.time is None and not self.phase:
            raise ValueError("a push needs push.time or push.phase (single / double)")
        if self.time is not None and self.phase:
            raise ValueError("give push.time or push.phase, not both")

    @property
    def active(self) -> bool:
        """True if the push does anything."""
        return self.impulse != 0.0

    @property
    def force(self) -> tuple[float, float, float]:
        """Force on the trunk, world-aligned [N]."""
        a = math.radians(self.direction)
        f = self.impulse / self.duration
        return (f * math.cos(a), f * math.sin(a), 0.0)

    def at(self, time: float) -> Push:
        """The same push starting at ``time`` [s] (its phase resolved)."""
        return dataclasses.replace(self, time=time, phase="")


@dataclass(frozen=True)
class TerrainParams:
    """The ground: flat, a slope rising along +x, a step or stairs up along +x."""

    kind: str = "flat"  # "flat", "slope", "step", "stairs"
    angle: float = 0.0  # slope inclination [deg], positive rising along +x
    height: float = 0.05  # step rise, or each stair's rise [m] (negative: down)
    edge: float = 0.5  # x of the (first) edge [m]
    tread: float = 0.3  # stairs: length of each tread [m]
    count: int = 3  # stairs: number of steps

    def __post_init__(self) -> None:
        if self.kind not in TERRAINS:
            raise ValueError(f"terrain.kind must be one of {TERRAINS}, got {self.kind!r}")
        if not abs(self.angle) < 90.0:
            raise ValueError(f"terrain.angle must be in (-90, 90) deg, got {self.angle}")
        if self.kind == "stairs" and (self.tread <= 0.0 or self.count < 1):
            raise ValueError(f"stairs need tread > 0 and count >= 1, got {self}")


def terrain_height(params: TerrainParams, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Ground height [m] of ``terrain.*`` at (x, y) [m], as the plants build it.

    For the figures of a log (:mod:`hybrid_walk.metrics`), which may know the terrain;
    the controller does not. The same heights as :func:`hybrid_walk.scenarios.make_terrain`'s
    terrain (slopes and stairs rise along +x, through z = 0 at x = 0; the ground level
    before a step's or the stairs' first edge).
    """
    x = np.asarray(x, dtype=float)
    shape = np.broadcast(x, np.asarray(y)).shape
    if params.kind == "slope":
        z = math.tan(math.radians(params.angle)) * x
    elif params.kind == "step":
        z = np.where(x >= params.edge, params.height, 0.0)
    elif params.kind == "stairs":
        treads = np.clip(np.floor((x - params.edge) / params.tread) + 1.0, 0.0, params.count)
        z = params.height * treads
    else:
        z = np.zeros_like(x)
    return np.broadcast_to(z, shape).astype(float)


def terrain_normal(params: TerrainParams) -> np.ndarray:
    """The unit normal of ``terrain.*`` under a sole, world (3,): a slope's, else vertical.

    The geometry of :func:`terrain_height`: a slope z = tan(angle) x; steps' and stairs'
    treads are level (a riser is not ground a sole lands on).
    """
    if params.kind != "slope":
        return np.array([0.0, 0.0, 1.0])
    s = math.tan(math.radians(params.angle))  # z = s x
    return np.array([-s, 0.0, 1.0]) / math.hypot(s, 1.0)


@dataclass(frozen=True)
class Mismatch:
    """The plant's robot against the controller's model (the controller keeps the nominal).

    The plant's description is the nominal one with the trunk's and the legs' masses
    scaled (inertias with them), the trunk's centre of mass moved by ``com_offset`` and a
    payload block of ``payload_mass`` at the trunk's centre of mass plus
    ``payload_offset``.
    """

    trunk_mass: float = 1.0  # scale of the trunk's mass
    leg_mass: float = 1.0  # scale of every leg link's mass
    payload_mass: float = 0.0  # [kg]
    payload_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # from the trunk CoM [m]
    com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # trunk CoM shift, trunk frame [m]
    controller_knows: bool = False  # True: the controller's model is the plant's robot

    def __post_init__(self) -> None:
        if not (self.trunk_mass > 0.0 and self.leg_mass > 0.0 and self.payload_mass >= 0.0):
            raise ValueError(f"mass scales must be > 0 and the payload >= 0 kg, got {self}")
        if len(self.payload_offset) != 3 or len(self.com_offset) != 3:
            raise ValueError(f"mismatch offsets must be 3-vectors, got {self}")

    @property
    def any(self) -> bool:
        """True if the plant's robot differs from the nominal."""
        return self != Mismatch(controller_knows=self.controller_knows)


@dataclass(frozen=True)
class SensorParams:
    """The contact sensor of the controller: exact, or Gaussian noise and a dead band."""

    noise: float = 0.0  # standard deviation of each corner's normal force [N]
    dead_band: float = 0.0  # readings at or below this are 0 [N]
    seed: int = 0

    def __post_init__(self) -> None:
        if self.noise < 0.0 or self.dead_band < 0.0:
            raise ValueError(f"sensor noise and dead band must be >= 0 N, got {self}")

    @property
    def ideal(self) -> bool:
        """True for the exact sensor."""
        return self.noise == 0.0 and self.dead_band == 0.0


def mismatched_robot(robot: Mari2, mismatch: Mismatch) -> Mari2:
    """The robot description ``mismatch`` makes of ``robot`` (``robot`` itself if none)."""
    if not mismatch.any:
        return robot
    com = np.add(robot.trunk_com, mismatch.com_offset)
    legs = tuple(dataclasses.replace(k, mass=k.mass * mismatch.leg_mass) for k in robot.leg)
    changes: dict = {
        "trunk_mass": robot.trunk_mass * mismatch.trunk_mass,
        "trunk_com": tuple(float(x) for x in com),
        "leg": legs,
    }
    if mismatch.payload_mass > 0.0:
        where = np.add(robot.trunk_com, mismatch.payload_offset)
        changes["payload_mass"] = robot.payload_mass + mismatch.payload_mass
        changes["payload_position"] = tuple(float(x) for x in where)
    return dataclasses.replace(robot, **changes)


def support_intervals(t: np.ndarray, phase: np.ndarray) -> list[tuple[int, float, float]]:
    """Completed support intervals of a log: (phase code, start [s], end [s]), in order.

    An interval ends where the next one begins; the last, unfinished, is left out, and so
    is the double support of the start (before the first single support).
    """
    t, phase = np.asarray(t), np.asarray(phase)
    if len(t) == 0:
        return []
    edges = np.flatnonzero(np.diff(phase) != 0) + 1
    starts = np.r_[0, edges]
    found = []
    for a, b in zip(starts[:-1], starts[1:], strict=True):
        code = int(phase[a])
        if a == 0 and code == Phase.DOUBLE:
            continue
        found.append((code, float(t[a]), float(t[b])))
    return found


def support_middle(push: Push, t: np.ndarray, phase: np.ndarray) -> float | None:
    """Middle [s] of the support ``push`` names, from a log's ``t``, ``phase``; None if absent."""
    if push.phase == "double":
        codes = {int(Phase.DOUBLE)}
    else:
        stance = {"left": {int(Phase.LEFT)}, "right": {int(Phase.RIGHT)}}
        codes = stance.get(push.stance, {int(Phase.LEFT), int(Phase.RIGHT)})
    chosen = [(a, b) for code, a, b in support_intervals(t, phase) if code in codes]
    if len(chosen) < push.step:
        return None
    a, b = chosen[push.step - 1]
    return 0.5 * (a + b)
