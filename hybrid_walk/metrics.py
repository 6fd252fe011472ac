"""Figures of a walk, measured from its log: tracking, steps, landings, impacts."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
import pinocchio as pin

from hybrid_walk.log import RunLog
from hybrid_walk.phase import Phase
from hybrid_walk.references import StepReference

SIDES = ("r", "l")


@dataclass
class Step:
    """One swing, from lift-off (entry into single support) to touchdown."""

    side: str  # swinging foot
    start: float  # [s]
    touchdown: float | None  # [s], None if the run ended first
    apex: float  # highest sole z during the swing [m]
    lift_x: float  # sole x at the start [m]
    land_x: float  # sole x at touchdown (or at the end) [m]
    other_x: float  # the stance sole's x at touchdown [m]
    contact: float | None  # first ground contact of the swing foot after it lifted [s]
    landing_speed: float  # downward speed of the sole at that contact [m/s]
    peak_force: float  # peak normal force of the landing foot in the impact window [N]
    peak_rate: float  # peak rate of that force in the window [N/s]

    def lands_ahead(self, direction: float) -> bool:
        """True if the foot landed beyond the other foot in the walking direction."""
        return self.touchdown is not None and direction * (self.land_x - self.other_x) > 0


@dataclass
class WalkFigures:
    """The figures issue 4 asks of a walk."""

    outcome: str
    duration: float  # simulated [s]
    height_error_max: float  # max |z - z_ref| after the first second [m]
    tilt_max: float  # max |roll|, |pitch| [rad]
    x_rms: float  # RMS of trunk x error [m]
    y_rms: float  # RMS of trunk y error [m]
    touchdowns: int
    alternating: bool
    clean_steps: int  # swings that lifted >= 1 cm and landed ahead of the other foot
    fallback_ticks: int  # QP fallbacks logged
    steps: list[Step] = field(default_factory=list)

    def as_dict(self) -> dict:
        """Plain dict (for JSON)."""
        return asdict(self)


def _roll_pitch(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x, y, z, w = q[:, 3], q[:, 4], q[:, 5], q[:, 6]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    return roll, pitch


def foot_normal_force(log: RunLog, side: str) -> np.ndarray:
    """Total normal force under one foot [N] per sample."""
    corners = slice(0, 4) if side == "r" else slice(4, 8)
    return log["corner_force"][:, corners, 2].sum(axis=1)


def steps(log: RunLog, window: float = 0.03) -> list[Step]:
    """Swings, from the phase codes: single support begins a swing, double support ends it.

    The impact is measured over ``window`` seconds from the swing foot's first contact
    after its apex (the phase logic's touchdown can come later: it waits for the trunk).
    Rates need a log sampled every step (``run.log_every=1``) to mean much.
    """
    t, phase, sole = log["t"], log["phase"], log["sole_pos"]
    n = len(t)
    force = {side: foot_normal_force(log, side) for side in SIDES}
    rate = {side: np.gradient(f, t) if n > 1 else np.zeros(n) for side, f in force.items()}
    found: list[Step] = []
    k = 0
    while k < n:
        if phase[k] == Phase.DOUBLE:
            k += 1
            continue
        swing = "l" if phase[k] == Phase.RIGHT else "r"
        s, o = SIDES.index(swing), 1 - SIDES.index(swing)
        end = k
        while end < n and phase[end] == phase[k]:
            end += 1
        touched = end < n and phase[end] == Phase.DOUBLE
        last = min(end, n - 1)
        apex = k + int(np.argmax(sole[k:end, s, 2]))  # the landing comes after the apex
        first = _first_contact(force[swing][apex : last + 1])
        contact, speed, peak, peak_rate = None, 0.0, 0.0, 0.0
        if first is not None:
            c = apex + first
            after = slice(c, int(np.searchsorted(t, t[c] + window, side="right")))
            contact = float(t[c])
            speed = _landing_speed(t, sole[:, s, 2], c)
            peak = float(force[swing][after].max())
            peak_rate = float(rate[swing][after].max())
        found.append(
            Step(
                side=swing,
                start=float(t[k]),
                touchdown=float(t[end]) if touched else None,
                contact=contact,
                landing_speed=speed,
                apex=float(sole[k:end, s, 2].max()),
                lift_x=float(sole[k, s, 0]),
                land_x=float(sole[last, s, 0]),
                other_x=float(sole[last, o, 0]),
                peak_force=peak,
                peak_rate=peak_rate,
            )
        )
        k = end
    return found


def _landing_speed(t: np.ndarray, z: np.ndarray, c: int, before: float = 0.01) -> float:
    """Mean downward speed of the sole centre over ``before`` seconds up to contact [m/s]."""
    b = int(np.searchsorted(t, t[c] - before))
    return float(-(z[c] - z[b]) / (t[c] - t[b])) if c > b else 0.0


def _first_contact(force: np.ndarray) -> int | None:
    """Index of the first loaded sample, or None."""
    loaded = np.flatnonzero(force > 0.0)
    return int(loaded[0]) if len(loaded) else None


def walk_figures(log: RunLog, direction: float = 1.0, settle: float = 1.0) -> WalkFigures:
    """Measure a walk: tracking after ``settle`` seconds, steps, landings."""
    t, q, ref = log["t"], log["q"], log["trunk_ref"]
    late = t >= settle
    roll, pitch = _roll_pitch(q)
    found = steps(log)
    landed = [s for s in found if s.touchdown is not None]
    sides = [s.side for s in landed]
    return WalkFigures(
        outcome=str(log.meta.get("outcome", "unknown")),
        duration=float(t[-1]) if len(t) else 0.0,
        height_error_max=float(np.abs(q[late, 2] - ref[late, 2]).max()) if late.any() else 0.0,
        tilt_max=float(np.maximum(np.abs(roll), np.abs(pitch)).max()) if len(t) else 0.0,
        x_rms=float(np.sqrt(np.mean((q[:, 0] - ref[:, 0]) ** 2))) if len(t) else 0.0,
        y_rms=float(np.sqrt(np.mean((q[late, 1] - ref[late, 1]) ** 2))) if late.any() else 0.0,
        touchdowns=len(landed),
        alternating=all(a != b for a, b in zip(sides, sides[1:], strict=False)),
        clean_steps=sum(1 for s in landed if s.apex >= 0.01 and s.lands_ahead(direction)),
        fallback_ticks=int(np.sum(log["qp_status"] == 1)),
        steps=found,
    )


@dataclass
class StepResponse:
    """Response of the trunk to one step of a :class:`~hybrid_walk.references.StepReference`."""

    time: float  # step time [s]
    coordinate: str  # 'x', 'y', 'z', 'roll', 'pitch' or 'yaw'
    size: float  # step size [m] or [rad]
    settling_time: float  # last exit from +-band * size around the final value [s]
    reached: float  # final value's share of the step (1: no steady-state error)


def step_responses(log: RunLog, reference: StepReference, band: float = 0.05) -> list[StepResponse]:
    """Settling time and steady-state share of each step of a step reference."""
    t, q = log["t"], log["q"]
    names = ("x", "y", "z", "roll", "pitch", "yaw")
    pose = np.zeros((len(t), 6))
    pose[:, 0:3] = q[:, 0:3]
    pose[:, 3:6] = [pin.log3(pin.Quaternion(row[3:7]).matrix()) for row in q]
    ends = (*reference.times[1:], float(t[-1]))
    found = []
    for start, end in zip(reference.times, ends, strict=True):
        before, after = reference(start - 1e-9), reference(start)
        delta = np.r_[
            after.position - before.position, pin.log3(before.rotation.T @ after.rotation)
        ]
        axis = int(np.argmax(np.abs(delta)))
        size = float(delta[axis])
        window = (t >= start) & (t < end)
        y = pose[window, axis]
        y0 = pose[t < start, axis][-1] if np.any(t < start) else y[0]
        outside = np.flatnonzero(np.abs(y - y[-1]) > band * abs(size))
        settle = float(t[window][outside[-1]] - start) if len(outside) else 0.0
        found.append(StepResponse(start, names[axis], size, settle, float((y[-1] - y0) / size)))
    return found
