"""Figures of a walk, measured from its log: tracking, steps, landings, impacts.

Impacts, per touchdown, from the swing foot's first loaded sample (its first contact):

- ``peak_force``, ``peak_rate``: the peak normal force of the landing foot and of its rate
  in the 30 ms after contact. Raw penalty-contact peaks: they depend on the step and the
  contact model (they need a log of every step, and do not converge with it);
- ``landing_speed`` (towards the ground, along its normal) and ``sole_speed`` (|v|): the sole
  centre's mean velocity over the 10 ms up to the last sample before contact, kinematic
  (from ``sole_pos``): the approach, not the sole's sinking into the contact under the load
  after it (which a log coarser than the contact's first milliseconds, e.g. every 5 ms,
  counted as landing speed: 4.1 cm/s for a 1.2 cm/s landing). On a slope the approach speed
  along the terrain's normal n, -(p(t_e) - p(t_e - 10 ms)) . n / 10 ms, is what the impact
  sees; the world-vertical speed (``Step.vertical_speed``, the figure before
  session 6) adds the foot's travel along the slope, |v_x| tan(angle) downhill. On level
  ground the two are the same number;
- ``impulse_10ms``, ``impulse_30ms``: the integral of the landing foot's normal force over
  the first 10 and 30 ms [N s] (trapezoids on the samples);
- ``peak_force_lp``: the peak over the first 30 ms of the normal force low-passed by a
  2nd-order Butterworth filter at 50 Hz, zero phase (forward and backward,
  ``scipy.signal.sosfiltfilt``): the force at the bandwidth the trunk feels.

The landing's first contact is the first loaded sample of the swing foot's last contact
after the swing's apex, contacts split where the foot is unloaded for more than
:data:`LANDING_GAP`: an earlier touch that the foot leaves again for longer (a corner of a
tilted sole grazing the ground mid-swing, a toe dragging) is a scuff, not the landing, while a
landing's bounce (a few ms) is part of it. The scuffs' normal force is integrated from
lift-off to the landing (``Step.scuff_impulse``); ``WalkFigures.scuffed_steps`` counts the
landed swings with more than :data:`SCUFF_IMPULSE`.

The last four converge with the step (``benchmarks/impacts.py``). They need a log sampled
finer than the filter: at least 1 kHz (``run.log_every`` <= 2 at 0.5 ms); coarser logs
give NaN for ``peak_force_lp``. ``benchmarks/`` logs every step.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin
from scipy.signal import butter, sosfiltfilt

from hybrid_walk.log import RunLog
from hybrid_walk.mari2 import FOOT_CORNERS
from hybrid_walk.perturbations import TerrainParams, terrain_height, terrain_normal
from hybrid_walk.phase import Phase
from hybrid_walk.references import StepReference

SIDES = ("r", "l")
#: Windows of the impulse figures after first contact [s].
IMPULSE_WINDOWS = (0.01, 0.03)
#: Low-pass of ``peak_force_lp``: Butterworth order, cut-off [Hz].
LOWPASS_ORDER, LOWPASS_HZ = 2, 50.0
#: Slowest log rate the low-passed figure accepts [Hz].
MIN_LOWPASS_RATE = 1000.0

#: A touch the swing foot leaves for longer than this [s] before touchdown is a scuff, not
#: the landing's first contact (a landing's bounces are shorter; the impact window is 30 ms).
LANDING_GAP = 0.05
#: A swing's scuff impulse above this [N s] counts it in ``WalkFigures.scuffed_steps``
#: (a 5 ms graze at 4 N).
SCUFF_IMPULSE = 0.02

#: The per-touchdown impact figures :func:`walk_figures` averages (``WalkFigures.impacts``).
IMPACT_FIGURES = (
    "peak_force",
    "peak_rate",
    "landing_speed",
    "sole_speed",
    "impulse_10ms",
    "impulse_30ms",
    "peak_force_lp",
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


@dataclass
class Step:
    """One swing, from lift-off (entry into single support) to touchdown."""

    side: str  # swinging foot
    start: float  # [s]
    touchdown: float | None  # [s], None if the run ended first
    apex: float  # highest sole z above the terrain under it during the swing [m]
    lift_x: float  # sole x at the start [m]
    land_x: float  # sole x at touchdown (or at the end) [m]
    other_x: float  # the stance sole's x at touchdown [m]
    contact: float | None  # first ground contact of the swing foot after it lifted [s]
    landing_speed: float  # the sole's approach speed along the terrain normal at contact [m/s]
    peak_force: float  # peak normal force of the landing foot in the impact window [N]
    peak_rate: float  # peak rate of that force in the window [N/s]
    sole_speed: float = 0.0  # |velocity| of the sole over 10 ms up to contact [m/s]
    impulse_10ms: float = 0.0  # normal-force impulse, first 10 ms after contact [N s]
    impulse_30ms: float = 0.0  # normal-force impulse, first 30 ms after contact [N s]
    peak_force_lp: float = 0.0  # peak of the force low-passed at 50 Hz, first 30 ms [N]
    vertical_speed: float = 0.0  # downward world-z speed of the sole at contact [m/s]
    scuff_impulse: float = 0.0  # swing foot's normal force from lift-off to the landing [N s]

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
    scuffed_steps: int = 0  # landed swings whose foot touched before landing (> SCUFF_IMPULSE)
    steps: list[Step] = field(default_factory=list)
    #: Plant steps in which each joint's torque was clipped at its effort limit.
    saturated_steps: dict[str, int] = field(default_factory=dict)
    #: The same as a share of the plant steps, per joint.
    saturated_fraction: dict[str, float] = field(default_factory=dict)
    #: Means over the touchdowns (contact and touchdown both seen) of each impact figure.
    impacts: dict[str, float] = field(default_factory=dict)

    @property
    def saturated(self) -> bool:
        """Whether any joint's torque was clipped."""
        return any(self.saturated_steps.values())

    def as_dict(self) -> dict:
        """Plain dict (for JSON; a figure the log cannot give, NaN here, is None there)."""
        return _nan_to_none(asdict(self))


def _nan_to_none(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _nan_to_none(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_nan_to_none(v) for v in x]
    return None if isinstance(x, float) and math.isnan(x) else x


def _roll_pitch(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x, y, z, w = q[:, 3], q[:, 4], q[:, 5], q[:, 6]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    return roll, pitch


def foot_normal_force(log: RunLog, side: str) -> np.ndarray:
    """Total normal force under one foot [N] per sample."""
    return log["corner_force"][:, FOOT_CORNERS[side], 2].sum(axis=1)


def steps(log: RunLog, window: float = 0.03) -> list[Step]:
    """Swings, from the phase codes: single support begins a swing, double support ends it.

    The impact is measured over ``window`` seconds from the swing foot's first contact
    after its apex (the phase logic's touchdown can come later: it waits for the trunk).
    Rates need a log sampled every step (``run.log_every=1``) to mean much.
    """
    t, phase, sole = log["t"], log["phase"], log["sole_pos"]
    n = len(t)
    clearance = sole[:, :, 2] - sole_ground(log)  # the soles' heights above the terrain
    normal = terrain_normal(log_terrain(log))
    force = {side: foot_normal_force(log, side) for side in SIDES}
    rate = {side: np.gradient(f, t) if n > 1 else np.zeros(n) for side, f in force.items()}
    smooth = {side: lowpass(t, f) for side, f in force.items()}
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
        if np.all(force[swing][k : last + 1] > 0.0):  # never unloaded: dragged throughout
            c = last  # the landing is the swing's last contact, the phase's touchdown
            scuff = _scuff_impulse(t, force[swing], k, c, lifted=False)
        else:
            first = _first_contact(force[swing][apex : last + 1], t[apex : last + 1])
            c = apex + first if first is not None else None
            scuff = _scuff_impulse(t, force[swing], k, last if c is None else c)
        contact, speed, peak, peak_rate = None, 0.0, 0.0, 0.0
        sole_speed, impulses, peak_lp, vertical = 0.0, [0.0, 0.0], 0.0, 0.0
        if c is not None:
            after = slice(c, int(np.searchsorted(t, t[c] + window, side="right")))
            contact = float(t[c])
            e = max(c - 1, k)  # the last sample before the contact
            speed = _landing_speed(t, sole[:, s], e, normal)
            vertical = _landing_speed(t, sole[:, s], e, _UP)
            sole_speed = _sole_speed(t, sole[:, s], e)
            peak = float(force[swing][after].max())
            peak_rate = float(rate[swing][after].max())
            impulses = [_impulse(t, force[swing], c, w) for w in IMPULSE_WINDOWS]
            peak_lp = float(smooth[swing][after].max())
        found.append(
            Step(
                side=swing,
                start=float(t[k]),
                touchdown=float(t[end]) if touched else None,
                contact=contact,
                landing_speed=speed,
                apex=float(clearance[k:end, s].max()),
                lift_x=float(sole[k, s, 0]),
                land_x=float(sole[last, s, 0]),
                other_x=float(sole[last, o, 0]),
                peak_force=peak,
                peak_rate=peak_rate,
                sole_speed=sole_speed,
                impulse_10ms=impulses[0],
                impulse_30ms=impulses[1],
                peak_force_lp=peak_lp,
                vertical_speed=vertical,
                scuff_impulse=scuff,
            )
        )
        k = end
    return found


def log_terrain(log: RunLog) -> TerrainParams:
    """The terrain a log's walk ran on (``meta["parameters"]["terrain"]``; flat if absent)."""
    given = log.meta.get("parameters", {}).get("terrain") or {}
    return TerrainParams(**given)


def sole_ground(log: RunLog) -> np.ndarray:
    """The terrain's height [m] under each sole centre, per sample, (n, 2).

    Zero on flat ground (or a log without terrain), so the figures stay those above z = 0.
    """
    terrain = log_terrain(log)
    sole = log["sole_pos"]
    if terrain.kind == "flat":
        return np.zeros(sole.shape[:2])
    return terrain_height(terrain, sole[:, :, 0], sole[:, :, 1])


_UP = np.array([0.0, 0.0, 1.0])


def _landing_speed(
    t: np.ndarray, p: np.ndarray, c: int, normal: np.ndarray, before: float = 0.01
) -> float:
    """Mean approach speed of the sole centre along ``normal`` up to sample ``c`` [m/s].

    -(p(t_c) - p(t_c - before)) . n / before, over ``before`` seconds.
    """
    b = int(np.searchsorted(t, t[c] - before))
    return float(-((p[c] - p[b]) @ normal) / (t[c] - t[b])) if c > b else 0.0


def _scuff_impulse(
    t: np.ndarray, force: np.ndarray, start: int, landing: int, lifted: bool = True
) -> float:
    """Normal-force impulse [N s] of a swing foot between lift-off and its landing contact.

    From the first unloaded sample after ``start`` (the foot has left the ground) to the
    sample before ``landing`` (trapezoids on the samples); 0 if it never unloads there.
    ``lifted=False`` (a foot that never unloaded, dragged through the whole swing): from
    ``start`` itself, the whole swing a scuff.
    """
    a = start
    if lifted:
        unloaded = np.flatnonzero(force[start:landing] <= 0.0)
        if not len(unloaded):
            return 0.0
        a = start + int(unloaded[0])
    ff, tt = force[a:landing], t[a:landing]
    return float(np.sum(0.5 * (ff[1:] + ff[:-1]) * np.diff(tt)))


def _sole_speed(t: np.ndarray, p: np.ndarray, c: int, before: float = 0.01) -> float:
    """|mean velocity| of the sole centre over ``before`` seconds up to sample ``c`` [m/s]."""
    b = int(np.searchsorted(t, t[c] - before))
    return float(np.linalg.norm(p[c] - p[b]) / (t[c] - t[b])) if c > b else 0.0


def _impulse(t: np.ndarray, force: np.ndarray, c: int, window: float) -> float:
    """Integral of ``force`` over [t[c], t[c] + window] [N s], trapezoids, the end cut."""
    end = t[c] + window
    e = int(np.searchsorted(t, end, side="right"))
    tt, ff = t[c:e], force[c:e]
    total = float(np.sum(0.5 * (ff[1:] + ff[:-1]) * np.diff(tt)))
    if e < len(t) and tt[-1] < end:  # the part of the next interval inside the window
        f_end = np.interp(end, t[e - 1 : e + 1], force[e - 1 : e + 1])
        total += 0.5 * (ff[-1] + f_end) * (end - tt[-1])
    return total


def lowpass(t: np.ndarray, x: np.ndarray, cutoff: float = LOWPASS_HZ) -> np.ndarray:
    """``x`` low-passed at ``cutoff`` [Hz]: Butterworth of order 2, zero phase.

    The samples must be evenly spaced (a run log is); a log slower than
    :data:`MIN_LOWPASS_RATE` or too short for the filter gives NaN.
    """
    n = len(t)
    if n < 16:
        return np.full(n, np.nan)
    dt = float(t[1] - t[0])
    if not (dt > 0.0 and np.allclose(np.diff(t), dt, rtol=1e-6, atol=1e-12)):
        return np.full(n, np.nan)
    if 1.0 / dt < MIN_LOWPASS_RATE * (1 - 1e-9):
        return np.full(n, np.nan)
    sos = butter(LOWPASS_ORDER, cutoff, fs=1.0 / dt, output="sos")
    return sosfiltfilt(sos, x)


def _first_contact(force: np.ndarray, t: np.ndarray) -> int | None:
    """Index of the landing's first loaded sample, or None.

    The first loaded sample of the last contact: after the last gap of more than
    :data:`LANDING_GAP` [s] (on the samples' times ``t``) between loaded samples (earlier
    touches are scuffs).
    """
    loaded = np.flatnonzero(force > 0.0)
    if not len(loaded):
        return None
    gaps = np.flatnonzero(np.diff(t[loaded]) > LANDING_GAP)
    return int(loaded[gaps[-1] + 1]) if len(gaps) else int(loaded[0])


def walk_figures(log: RunLog, direction: float = 1.0, settle: float = 1.0) -> WalkFigures:
    """Measure a walk: tracking after ``settle`` seconds, steps, landings."""
    t, q, ref = log["t"], log["q"], log["trunk_ref"]
    late = t >= settle
    roll, pitch = _roll_pitch(q)
    found = steps(log)
    landed = [s for s in found if s.touchdown is not None]
    sides = [s.side for s in landed]
    impacts = {}
    measured = [s for s in landed if s.contact is not None]
    for name in IMPACT_FIGURES:
        values = [getattr(s, name) for s in measured]
        impacts[name] = float(np.mean(values)) if values else 0.0
    clipped = {name: 0 for name in log.joint_names}
    if "saturated_steps" in log.meta:
        clipped.update({k: int(v) for k, v in log.meta["saturated_steps"].items()})
    elif len(t):
        clipped.update(zip(log.joint_names, log["saturated"].sum(axis=0).tolist(), strict=True))
    plant_steps = int(log.meta.get("plant_steps", 0)) or len(t) * int(
        log.meta.get("run", {}).get("log_every", 1)
    )
    share = {k: v / plant_steps if plant_steps else 0.0 for k, v in clipped.items()}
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
        scuffed_steps=sum(1 for s in landed if s.scuff_impulse > SCUFF_IMPULSE),
        steps=found,
        saturated_steps=clipped,
        saturated_fraction=share,
        impacts=impacts,
    )
