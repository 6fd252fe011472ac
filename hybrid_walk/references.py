"""Trunk references: position, velocity and acceleration of the body frame, world.

The attitude reference is level (identity) with zero angular velocity throughout, as in
the thesis; step references may add a roll-pitch-yaw offset (section 7.1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from hybrid_walk.mari2 import MARI2


@dataclass(frozen=True)
class TrunkTarget:
    """Trunk reference at one instant, world frame."""

    position: np.ndarray  # [m]
    velocity: np.ndarray  # [m/s]
    acceleration: np.ndarray  # [m/s^2]
    rotation: np.ndarray  # 3x3, body to world
    angular_velocity: np.ndarray  # [rad/s]
    angular_acceleration: np.ndarray  # [rad/s^2]


def scaled_lateral(
    target: TrunkTarget, centre: float, scale: float, shift: float | None = None
) -> TrunkTarget:
    """``target`` with its world y scaled by ``scale`` [-] about ``centre`` [m].

    y' = c + s (y - c), its velocity and acceleration along y times s: the derivatives for
    a constant c and s; then y' moved by ``shift`` [m] if given (a centre held constant
    over the tick). x, z and the attitude as they are.
    """
    position, velocity = target.position.copy(), target.velocity.copy()
    acceleration = target.acceleration.copy()
    position[1] = centre + scale * (position[1] - centre)
    if shift is not None:
        position[1] += shift
    velocity[1] *= scale
    acceleration[1] *= scale
    return moved(target, position, velocity, acceleration)


def moved(
    target: TrunkTarget,
    position: np.ndarray,
    velocity: np.ndarray | None = None,
    acceleration: np.ndarray | None = None,
) -> TrunkTarget:
    """``target`` with a new position (and velocity, acceleration if given), attitude kept.

    ``dataclasses.replace(target, position=...)`` built directly: the same target at half
    its cost (it walks the fields each call), for the per-tick re-anchorings.
    """
    return TrunkTarget(
        position,
        target.velocity if velocity is None else velocity,
        target.acceleration if acceleration is None else acceleration,
        target.rotation,
        target.angular_velocity,
        target.angular_acceleration,
    )


def _constant(x: np.ndarray) -> np.ndarray:
    x.flags.writeable = False
    return x


_ZERO3 = _constant(np.zeros(3))
_LEVEL = _constant(np.eye(3))


@dataclass(frozen=True)
class WalkReference:
    """Ramp and sinusoid of Appendix B: x = v t, y = -A sin(2 pi t / T), z = h, level.

    A negative ``speed`` walks backward. An optional step in x (7.2's "ramp with a step").
    """

    speed: float = 0.06  # [m/s]
    sway: float = 0.075  # lateral amplitude A [m]
    period: float = 4.0  # sway period T [s] (sin(pi t / 2) in Appendix B)
    height: float = MARI2.stand_height  # [m]
    x0: float = 0.0  # [m]
    y0: float = 0.0  # [m]
    #: Change: the ramp starts at this time [s] (0: the thesis's ramp from t = 0).
    ramp_start: float = 0.0
    #: The step of 7.2's "ramp with a step function": x jumps by ``step`` [m] at
    #: ``step_time`` [s] (0: no step, Appendix B's reference).
    step: float = 0.0
    step_time: float = 0.0

    def __post_init__(self) -> None:
        if self.period <= 0.0:
            raise ValueError(f"sway period must be positive, got {self.period} s")

    def __call__(self, t: float) -> TrunkTarget:
        """Reference at time t [s]."""
        w = 2.0 * math.pi / self.period
        s, c = math.sin(w * t), math.cos(w * t)
        ramp = max(0.0, t - self.ramp_start)
        speed = self.speed if t >= self.ramp_start else 0.0
        x = self.x0 + self.speed * ramp + (self.step if t >= self.step_time else 0.0)
        return TrunkTarget(
            position=np.array([x, self.y0 - self.sway * s, self.height]),
            velocity=np.array([speed, -self.sway * w * c, 0.0]),
            acceleration=np.array([0.0, self.sway * w * w * s, 0.0]),
            rotation=_LEVEL,
            angular_velocity=_ZERO3,
            angular_acceleration=_ZERO3,
        )


@dataclass(frozen=True)
class StepReference:
    """Sequence of step references in double support (section 7.1).

    Each step holds from its time on: a trunk position offset [m] from ``origin`` and a
    roll-pitch-yaw offset [rad]. Velocity and acceleration references are zero.
    """

    origin: tuple[float, float, float] = (0.0, 0.0, MARI2.stand_height)
    # One coordinate at a time, out and back, 1.5 s apart: x and z by 2 cm, y by 1.5 cm, then
    # pitch, roll and yaw by 0.01 rad (larger steps lift a corner for a few milliseconds).
    times: tuple[float, ...] = tuple(0.5 + 1.5 * k for k in range(12))  # [s]
    offsets: tuple[tuple[float, float, float], ...] = (
        (0.02, 0.0, 0.0),
        (0.0, 0.0, 0.0),
        (0.0, 0.015, 0.0),
        (0.0, 0.0, 0.0),
        (0.0, 0.0, -0.02),
    ) + ((0.0, 0.0, 0.0),) * 7
    rpy: tuple[tuple[float, float, float], ...] = ((0.0, 0.0, 0.0),) * 6 + (
        (0.0, 0.01, 0.0),
        (0.0, 0.0, 0.0),
        (0.01, 0.0, 0.0),
        (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.01),
        (0.0, 0.0, 0.0),
    )
    _rotations: list[np.ndarray] = field(default_factory=list, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not (len(self.times) == len(self.offsets) == len(self.rpy)):
            raise ValueError("step reference: times, offsets and rpy must have equal lengths")
        if list(self.times) != sorted(self.times):
            raise ValueError(f"step reference: times must increase, got {self.times}")
        self._rotations.extend(pin.rpy.rpyToMatrix(*r) for r in self.rpy)

    def active_step(self, t: float) -> int:
        """Index of the step in force at t, -1 before the first."""
        return int(np.searchsorted(self.times, t, side="right")) - 1

    def __call__(self, t: float) -> TrunkTarget:
        """Reference at time t [s]."""
        k = self.active_step(t)
        offset = np.zeros(3) if k < 0 else np.array(self.offsets[k])
        rotation = _LEVEL if k < 0 else self._rotations[k]
        return TrunkTarget(
            position=np.array(self.origin) + offset,
            velocity=_ZERO3,
            acceleration=_ZERO3,
            rotation=rotation,
            angular_velocity=_ZERO3,
            angular_acceleration=_ZERO3,
        )
