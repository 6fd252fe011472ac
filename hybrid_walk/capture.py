"""Step adjustment from the measured state: capture-point foot placement (issue 12).

The linear inverted pendulum (LIPM) of constant centre-of-mass height z_c has
c_ddot = omega^2 (c - p), omega = sqrt(g / z_c), p the centre of pressure. Its divergent
component of motion (DCM), the instantaneous capture point xi = c + c_dot / omega (Pratt
et al., "Capture point: a step toward humanoid push recovery", Humanoids 2006, the
LIPM's capture point; Englsberger et al., "Bipedal walking control based on capture point
dynamics", IROS 2011, its dynamics), obeys xi_dot = omega (xi - p): it diverges from
the CoP, and stepping onto it brings the pendulum to rest. A push shifts xi by
Delta v / omega at once.

:class:`StepAdjuster` (owned by the controller, ``controller.step_adjustment``):

- the DCM error e = xi - xi_ref of the measured whole-body CoM against the trunk
  reference's nominal DCM, xi_ref = c_ref + v_ref / omega with c_ref the reference trunk
  position plus the CoM's measured offset from the trunk frame, so
  e = (p_trunk - p_ref) + (c_dot - v_ref) / omega (:func:`dcm_error`);
- the swing foot's target (6.1) shifted by gain * e beyond a dead band, within reach
  limits around the stance foot and a minimum width that keeps the legs from crossing
  (:func:`foot_placement`);
- the trunk reference re-anchored at each touchdown to where the robot stepped: a
  reference offset, the controller's own, that takes the step's adjustment, so the trunk
  law no longer pulls back to a reference outside the new support (x: the whole shift;
  y: half, the feet's midpoint, which the sway is centred on);
- the horizontal demand of (4.10) bounded to what the LIPM gets from a CoP inside the
  support (:func:`lipm_acceleration_bounds`), so that a push leaves a position error for
  the step to take instead of a demand the stance foot cannot meet;
- step timing (Khadiv et al., "Step timing adjustment: a step toward generating robust
  gaits", Humanoids 2016): where the capture point leaves the stance foot by
  ``early_margin`` and / or the DCM error exceeds ``early_error`` (a push), the swing
  descends at once and the phase logic accepts its touchdown without waiting for the
  trunk to cross back; the foothold then takes the error predicted at touchdown
  (``capture_duration``, :meth:`StepAdjuster.predicted_error`);
- the trunk reference following the stance feet's measured slip (``slip_x``, ``slip_y``,
  :meth:`StepAdjuster.follow_slip`).

Off by default (``enabled = False``): the controller is then bit-identical to the thesis's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid_walk.checks import require_nonnegative

#: Axes along which the capture step's predicted error grows (``capture_axes``).
CAPTURE_AXES = ("all", "outside")


@dataclass(frozen=True)
class StepAdjustmentParams:
    """Capture-point step adjustment; off by default (the thesis's fixed footholds).

    ``hybrid_walk.scenarios.ROBUST_PUSH`` turns on ``enabled`` and ``bound_acceleration``.
    """

    enabled: bool = False
    #: k of the placement law: the target moves by k e [-]; k >= 1 places the foot at or
    #: beyond the capture point's shift (Pratt et al. 2006).
    gain: float = 1.0
    #: z_c of omega = sqrt(g / z_c) [m]; 0: the measured CoM height each tick.
    com_height: float = 0.0
    #: DCM errors within this band (per axis) leave the step as it is [m]: the nominal
    #: walks' own errors reach 1.5 / 2.0 cm (x / y) after the first 3 s, 3.7 cm in y at
    #: the start (the sway's reference starts at full speed); a 20 N s push gives 5.7 cm.
    dead_band: float = 0.03
    #: Largest shift of the target from the nominal (6.1), forward/backward and sideways [m].
    max_shift_x: float = 0.2
    max_shift_y: float = 0.15
    #: Reach around the stance foot's centre: at most ``max_step_x`` ahead or behind [m] and
    #: at most ``max_width`` to the side [m]; at least ``min_width`` to the side, on the swing
    #: foot's own side (no leg crossing; the feet are 7.6 cm wide, the hips 17 cm apart).
    max_step_x: float = 0.35
    max_width: float = 0.35
    min_width: float = 0.12
    #: Re-anchor the trunk reference at each touchdown by these shares of the step's
    #: adjustment (x, y) [-]: in x the whole (the gait moves with the foot); in y a half,
    #: since the sway's centre is the feet's midpoint, which moves by half of one foot's
    #: shift (the whole would swing the trunk past a foot moved outward). 0: off.
    reanchor_x: float = 1.0
    reanchor_y: float = 0.5
    #: Step timing: the swing ends early when the capture point is this far beyond the
    #: stance foot's edge [m] (the foot descends at once, its touchdown is accepted with
    #: the trunk still outside), and |e| > ``early_error`` if that is set; None: no box
    #: test (``early_error`` alone, or the thesis's timing if that is None too).
    early_margin: float | None = None
    #: Step timing on the push itself: the swing ends early only once the DCM error's
    #: norm |e| also exceeds this [m] (a push detector against the nominal DCM: the
    #: nominal sway's own DCM passes 3.3 cm beyond the stance foot's inner edge, and its
    #: |e| stays below 2.2 cm in single support). With ``early_margin`` None, the error
    #: alone; both None: the thesis's timing.
    early_error: float | None = None
    #: ``early_error``'s test leaves out the DCM error's outward lateral part (away from
    #: the swing foot) while the capture point xi and the reference's DCM xi - e both lie
    #: at least this far inside the stance foot's lateral extent [m]
    #: (:func:`catchable_error`): the stance foot's CoP then carries xi back to the
    #: reference and holds it (0-step capturable along y, Koolen et al. 2012), and an early
    #: end moves the CoP inward, away from xi, onto a foot landing on the other side
    #: (Khadiv et al. 2016 adapt the timing only within what keeps the gait viable).
    #: Traced (``ROBUST_DWELL``'s lost ``sim`` cell): such a call, xi 5 mm inside the outer
    #: edge, ended the single support and the inner foot bounced off. With xi beyond the
    #: outer edge ``recovery.outward_margin`` ends the swing; with xi - e beyond the inner
    #: edge (an outward error of 17-20 cm after an inward push) the swing foot is needed.
    #: None (default): the whole error.
    early_outward_inside: float | None = None
    #: Earliest end of a swing after its start under ``early_margin`` / ``early_error`` [s].
    early_min_swing: float = 0.2
    #: The capture step's expected duration from the step timing's call to touchdown [s]:
    #: while a swing ends early, the foothold takes the DCM error predicted at touchdown
    #: (:meth:`StepAdjuster.predicted_error`), grown as e exp(omega tau) over the time
    #: left (the DCM error's own dynamics from the nominal CoP, Englsberger et al. 2011),
    #: so the foot heads for where the capture point will be when it lands.
    #: 0: the current error (off).
    capture_duration: float = 0.0
    #: Which axes the prediction grows (CAPTURE_AXES): "all"; or "outside", only those
    #: along which the capture point has left the stance foot's extent (along the others
    #: its CoP holds it: 0-step capturable there, Koolen et al. 2012).
    capture_axes: str = "all"
    #: A step timing's call that comes while the swing foot is already landing: its
    #: lowest corner, having risen above this height [m] in the swing, back below it
    #: (above the ground estimate, or z = 0). Such a call still ends the single support
    #: at the touchdown and lands by ``swing.push_landing_*``, but its foothold keeps the
    #: current error's shift, without the ``capture_duration`` prediction: that
    #: prediction (e exp(omega 0.3), 2.4-3.8 e) places the foot where the capture point
    #: will be 0.3 s on, while a foot this low lands within 0.1 s; the jump of the
    #: target (9 cm sideways, 1.5 cm above the ground, with a 10 kg payload 20 cm aside)
    #: drags the foot along the ground, and (6.8)'s joint-space PD turns the lateral
    #: error into a push down (9-16 cm/s landings). Khadiv et al. 2016 keep an adapted
    #: step within what the swing foot can reach in the time left. 2.2 cm is where the
    #: nominal landing profile decelerates, (v_max - v_td) tau with tau = 0.15 s.
    #: None: every call predicts.
    late_call_height: float | None = None
    #: A step timing's call is also late, whatever the swing foot's height, when its DCM
    #: error does not diverge: the error's measured growth rate (:func:`error_growth_rate`
    #: over ``late_call_window``) below this share of omega [-]. ``capture_duration``'s
    #: prediction e exp(omega tau) is the error's own divergence from the nominal CoP
    #: (Englsberger et al. 2011); an error that creeps to the call (a 10 kg payload 20
    #: cm aside: 0.6-3.8 1/s at the calls, omega 4.1 1/s) is one the stance foot's CoP
    #: holds, and predicting it jumped the foothold 9.6 cm sideways with the foot landing.
    #: A push's error grows at 25-33 1/s at its call (the push still acting): it
    #: predicts. Khadiv et al. 2016 adapt a step's location and timing together from the
    #: measured state, with bounded changes. None: off.
    late_call_growth: float | None = None
    #: The window of ``late_call_growth``'s measured rate [s].
    late_call_window: float = 0.02
    #: Bound the horizontal trunk acceleration of (4.10) to what the LIPM can get from a
    #: centre of pressure inside the support's corners shrunk by ``cop_margin`` [m]
    #: (:func:`lipm_acceleration_bounds`): a push then leaves a position error for the
    #: step to take, instead of a demand that the stance foot cannot meet and that the
    #: QP (4.19) trades against the trunk's attitude.
    bound_acceleration: bool = False
    cop_margin: float = 0.01
    #: Bound only the axes whose DCM error is beyond ``dead_band`` (a push), leaving the
    #: nominal walk's demand as it is.
    bound_when_pushed: bool = False
    #: In single support, bound y also when the DCM error points away from the swing foot
    #: (outward), where no step can catch it; False leaves that demand whole, for the
    #: stance foot and the trunk's rotation to do what they can.
    bound_outward: bool = True
    #: Follow the support's slip: each tick the trunk reference's offset (and with it the
    #: footholds of (6.1)) moves by these shares (x, y) [-] of the support's measured
    #: displacement, the mean over the planted feet of their soles' motion since the last
    #: tick (:meth:`StepAdjuster.follow_slip`). A stance foot that creeps down a slope
    #: then carries the gait with it, as the re-anchoring carries it with a step's shift,
    #: instead of the clock-driven reference walking the CoM off its heel. 0: off.
    slip_x: float = 0.0
    slip_y: float = 0.0
    #: A stance foot is planted (its slip counted) while at least ``slip_corners`` of its
    #: corners sense more than ``slip_min_force`` [N]: 4, flat on the ground; 2, also on
    #: an edge (a heel rolling on the ground moves its sole's centre along the ground only
    #: to second order in its roll angle).
    slip_min_force: float = 5.0
    slip_corners: int = 4

    def __post_init__(self) -> None:
        require_nonnegative(
            self,
            "step_adjustment",
            (
                "gain",
                "com_height",
                "dead_band",
                "max_shift_x",
                "max_shift_y",
                "max_step_x",
                "max_width",
                "min_width",
                "early_min_swing",
                "capture_duration",
                "cop_margin",
                "reanchor_x",
                "reanchor_y",
                "slip_x",
                "slip_y",
                "slip_min_force",
                "late_call_window",
            ),
        )
        if self.min_width > self.max_width:
            raise ValueError(
                f"step_adjustment.min_width ({self.min_width}) must be <= "
                f"max_width ({self.max_width})"
            )
        corners = self.slip_corners
        if isinstance(corners, bool) or not isinstance(corners, int) or not 1 <= corners <= 4:
            raise ValueError(f"step_adjustment.slip_corners must be 1-4, got {corners!r}")
        for name in ("slip_x", "slip_y"):
            if getattr(self, name) > 1.0:
                raise ValueError(
                    f"step_adjustment.{name} is a share in [0, 1], got {getattr(self, name)}"
                )
        if self.capture_duration > 2.0:  # exp(omega tau) of the prediction stays finite
            raise ValueError(
                f"step_adjustment.capture_duration must be <= 2 s, got {self.capture_duration}"
            )
        if self.capture_axes not in CAPTURE_AXES:
            raise ValueError(
                f"step_adjustment.capture_axes must be one of {CAPTURE_AXES}, "
                f"got {self.capture_axes!r}"
            )
        for name in (
            "early_margin",
            "early_error",
            "late_call_height",
            "late_call_growth",
            "early_outward_inside",
        ):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"step_adjustment.{name} must be finite and >= 0, got {value}")

    @property
    def step_timing(self) -> bool:
        """Whether a swing may end early (``early_margin`` or ``early_error`` set)."""
        return self.early_margin is not None or self.early_error is not None


def lipm_omega(gravity: float, com_height: float) -> float:
    """The LIPM's omega = sqrt(g / z_c) [rad/s]."""
    if not (com_height > 0.0 and gravity > 0.0):
        raise ValueError(f"LIPM needs g > 0 and z_c > 0, got g = {gravity}, z_c = {com_height}")
    return math.sqrt(gravity / com_height)


def dcm(c: np.ndarray, c_dot: np.ndarray, omega: float) -> np.ndarray:
    """Divergent component of motion xi = c + c_dot / omega (capture point) [m]."""
    return np.asarray(c) + np.asarray(c_dot) / omega


def dcm_error(
    trunk: np.ndarray,
    trunk_ref: np.ndarray,
    com_velocity: np.ndarray,
    velocity_ref: np.ndarray,
    omega: float,
) -> np.ndarray:
    """The DCM error xi - xi_ref = (p - p_ref) + (c_dot - v_ref) / omega, horizontal (2,) [m].

    xi from the measured CoM c; xi_ref = c_ref + v_ref / omega, c_ref = p_ref + (c - p):
    the reference's CoM is the measured CoM carried with the trunk's tracking error.
    """
    # On floats (each step as on the (2,) arrays): a third of their cost.
    px, py = trunk[0:2].tolist()
    rx, ry = trunk_ref[0:2].tolist()
    vx, vy = com_velocity[0:2].tolist()
    wx, wy = velocity_ref[0:2].tolist()
    return np.array([(px - rx) + (vx - wx) / omega, (py - ry) + (vy - wy) / omega])


def error_growth_rate(error: np.ndarray, past_error: np.ndarray, dt: float) -> float:
    """The DCM error's growth rate along itself, (e_dot . e) / |e|^2 [1/s].

    e_dot = (e - e_past) / dt, a backward difference over dt [s] > 0. For the LIPM's
    free divergence e(t) = e_0 exp(omega t) it is (1 - exp(-omega dt)) / dt, omega as
    dt -> 0 (Englsberger et al. 2011); 0 for a held error, negative for one shrinking.
    An error of zero gives 0.
    """
    if not dt > 0.0:
        raise ValueError(f"error_growth_rate needs dt > 0, got {dt}")
    e = np.asarray(error, dtype=float)[0:2]
    norm2 = float(e @ e)
    if norm2 == 0.0:
        return 0.0
    rate = (e - np.asarray(past_error, dtype=float)[0:2]) / dt
    return float(rate @ e) / norm2


def dead_zone(e: np.ndarray, band: float) -> np.ndarray:
    """Per axis: 0 within +-band, e -+ band beyond (continuous)."""
    return np.sign(e) * np.maximum(np.abs(e) - band, 0.0)


def _clamp(x: float, bound: float) -> float:
    """The value x clamped to [-bound, bound]."""
    return min(bound, max(-bound, x))


def foot_placement(
    nominal: np.ndarray,
    error: np.ndarray,
    stance: np.ndarray,
    side: float,
    params: StepAdjustmentParams,
) -> np.ndarray:
    """Swing foot's target (x, y) [m]: the nominal (6.1) shifted by k e, within the limits.

    Args:
        nominal: the nominal target (x, y) of (6.1) (with the reference's offset).
        error: DCM error e (x, y) [m] (:func:`dcm_error`).
        stance: stance foot centre (x, y) [m], world.
        side: +1 if the swing foot is the left one (its y above the stance foot's), -1 right.
        params: gain, dead band and limits.

    The shift k dead_zone(e) is clipped to +-``max_shift_x``, +-``max_shift_y``; then the
    target to x within ``max_step_x`` of the stance foot and the lateral distance
    side (y - y_stance) to [``min_width``, ``max_width``]. A nominal target already
    outside those limits is only clipped where the shift moves it (the thesis's walk
    keeps its own footholds when e is within the dead band).
    """
    # On floats (each step as dead_zone's and the clips' on arrays): a third of their cost.
    band = params.dead_band
    ex, ey = np.asarray(error, dtype=float)[0:2].tolist()
    shift_x = params.gain * math.copysign(max(abs(ex) - band, 0.0), ex)  # dead_zone(e)
    shift_y = params.gain * math.copysign(max(abs(ey) - band, 0.0), ey)
    shift_x, shift_y = _clamp(shift_x, params.max_shift_x), _clamp(shift_y, params.max_shift_y)
    nominal_x, nominal_y = np.asarray(nominal, dtype=float)[0:2].tolist()
    x, y = nominal_x + shift_x, nominal_y + shift_y
    stance_x, stance_y = float(stance[0]), float(stance[1])
    if shift_x != 0.0:
        reach = params.max_step_x
        x = min(stance_x + reach, max(stance_x - reach, x))
    if shift_y != 0.0:
        width = min(params.max_width, max(params.min_width, side * (y - stance_y)))
        y = stance_y + side * width
    return np.array([x, y])


def beyond_support(xi: np.ndarray, corners: np.ndarray) -> float:
    """How far the point xi (x, y) lies outside the box of a foot's corners (4, >= 2) [m].

    0 inside; the distance to the axis-aligned box of the corners outside (the soles
    stay level and aligned in these walks).
    """
    lo = corners[:, 0:2].min(axis=0)
    hi = corners[:, 0:2].max(axis=0)
    d = np.maximum(np.maximum(lo - xi[0:2], xi[0:2] - hi), 0.0)
    return float(math.hypot(d[0], d[1]))


def catchable_error(
    error: np.ndarray, xi: np.ndarray, corners: np.ndarray, swing: str, inside: float
) -> np.ndarray:
    """The DCM error (x, y) [m] for the step timing: without an outward e_y the stance holds.

    The outward direction is away from the swing foot (``swing`` 'r': +y, 'l': -y). An
    outward e_y = xi_y - xi_ref_y is set to 0 while both the capture point xi and the
    reference's DCM xi_ref = xi - e lie at least ``inside`` [m] within the stance foot's
    lateral extent (its corners (4, >= 2)): a CoP on the sole outward of xi moves xi
    inward, toward xi_ref (xi_dot = omega (xi - p), Englsberger et al. 2011), and one at
    xi_ref holds it there, so the error is 0-step capturable along y (Koolen et al. 2012),
    while the swing foot lands on the other side, away from xi. With xi_ref beyond the
    inner edge (the reference's sway already toward the swing foot), the swing foot's
    support is needed to follow it, and the error stays whole; so it does with xi beyond
    the outer edge, and for an inward or zero e_y.
    """
    ex, ey = np.asarray(error, dtype=float)[0:2].tolist()
    if swing not in ("r", "l"):
        raise ValueError(f"catchable_error: swing must be 'r' or 'l', got {swing!r}")
    outward = 1.0 if swing == "r" else -1.0
    edges = corners[:, 1].tolist()
    lo, hi = min(edges) + inside, max(edges) - inside
    xi_y = float(xi[1])
    if ey * outward > 0.0 and lo <= xi_y <= hi and lo <= xi_y - ey <= hi:
        ey = 0.0
    return np.array([ex, ey])


def lipm_acceleration_bounds(
    com: np.ndarray, omega: float, corners: np.ndarray, margin: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal CoM accelerations (lo, hi) (2,) the LIPM reaches with a CoP in the support.

    c_ddot = omega^2 (c - p) with p in the box of the support's corners (M, >= 2)
    shrunk by ``margin`` [m] (to its centre if the box is narrower than 2 margin).
    """
    w2 = omega * omega
    lo, hi = np.empty(2), np.empty(2)
    for axis in (0, 1):  # on floats: a third of the cost of the same on (2,) arrays
        edges = corners[:, axis].tolist()
        low, high = min(edges), max(edges)
        middle = 0.5 * (low + high)
        c = float(com[axis])
        lo[axis] = w2 * (c - max(high - margin, middle))
        hi[axis] = w2 * (c - min(low + margin, middle))
    return lo, hi


class StepAdjuster:
    """The controller's step adjustment state: the reference offset and the current shift.

    Args:
        params: :class:`StepAdjustmentParams`.
        gravity: g [m/s^2] of omega.
    """

    def __init__(self, params: StepAdjustmentParams, gravity: float) -> None:
        self.params = params
        self.gravity = gravity
        #: Offset of the trunk reference (x, y), world [m]: the sum of the steps' adjustments.
        self.offset = np.zeros(2)
        #: The swing target's current shift from the nominal (x, y) [m] (0 off a swing).
        self.shift = np.zeros(2)
        #: Last DCM error (x, y) [m] and omega [rad/s], for the log and tests.
        self.error = np.zeros(2)
        self.omega = 0.0
        #: The capture point xi = c + c_dot / omega (x, y) of the last :meth:`measure` [m],
        #: and the stance foot's box (lo, hi) of the last single-support tick
        #: (:meth:`wants_early_touchdown`, with ``capture_axes = "outside"``).
        self.xi = np.zeros(2)
        self.support_lo = np.zeros(2)
        self.support_hi = np.zeros(2)
        #: True while the step timing has ended the current swing early.
        self.early = False
        self.early_since = 0.0  # [s]
        #: Adjustments taken by the reference at touchdowns: (t, side, dx, dy).
        self.steps: list[tuple[float, str, float, float]] = []
        #: The support's slip followed so far (x, y), world [m] (``slip_x``, ``slip_y``).
        self.slip = np.zeros(2)
        self._planted: list[tuple[float, float] | None] = [None, None]  # soles' last (x, y)

    @property
    def follows_slip(self) -> bool:
        """Whether the reference follows the support's slip (``slip_x`` or ``slip_y``)."""
        return self.params.slip_x > 0.0 or self.params.slip_y > 0.0

    def follow_slip(
        self, soles: np.ndarray, normal_forces: np.ndarray, stance: tuple[bool, bool] = (True, True)
    ) -> None:
        """Move the reference's offset with the planted feet's slip since the last tick.

        A stance foot is planted while ``slip_corners`` of its corners sense more than
        ``slip_min_force``; its
        displacement since the previous tick it was planted is its slip (a planted sole
        does not move on a plant whose friction holds). The support's slip is the mean
        over the planted feet, and the offset takes the shares (``slip_x``, ``slip_y``)
        of it. The reference of the LIPM walks is tied to the actual footholds (Kajita
        et al., ICRA 2003, the ZMP reference on the footholds; Englsberger et al.,
        "Three-dimensional bipedal walking control based on divergent component of motion",
        IEEE T-RO 2015, the DCM plan recomputed from the measured footholds at each step):
        a foothold that slides moves the support the CoM must stay over.

        Args:
            soles: the soles' centres (x, y), world [m], (2, >= 2), right then left.
            normal_forces: the 8 corners' sensed normal forces [N], right 1..4, left 1..4.
            stance: whether each foot (right, left) is a stance foot of the phase (a
                swinging foot that scuffs or lands is not yet standing).
        """
        loaded = (normal_forces > self.params.slip_min_force).tolist()
        dx = dy = 0.0
        count = 0
        for k in (0, 1):
            if stance[k] and sum(loaded[4 * k : 4 * k + 4]) >= self.params.slip_corners:
                x, y = float(soles[k][0]), float(soles[k][1])
                last = self._planted[k]
                if last is not None:
                    dx, dy, count = dx + x - last[0], dy + y - last[1], count + 1
                self._planted[k] = (x, y)
            else:
                self._planted[k] = None
        if count:
            # On floats, each step as on the (2,) arrays (slip + s, offset + share * s).
            sx, sy = dx / count, dy / count
            slip_x, slip_y = self.slip.tolist()
            self.slip = np.array([slip_x + sx, slip_y + sy])
            ox, oy = self.offset.tolist()
            p = self.params
            self.offset = np.array([ox + p.slip_x * sx, oy + p.slip_y * sy])

    def omega_at(self, com_z: float) -> float:
        """The LIPM's omega from ``com_height``, or from the measured CoM height if it is 0."""
        z = self.params.com_height if self.params.com_height > 0.0 else com_z
        return lipm_omega(self.gravity, z)

    def measure(
        self,
        trunk: np.ndarray,
        trunk_ref: np.ndarray,
        com: np.ndarray,
        com_velocity: np.ndarray,
        velocity_ref: np.ndarray,
    ) -> np.ndarray:
        """The DCM error of this tick (stored in :attr:`error`) [m]."""
        self.omega = self.omega_at(float(com[2]))
        omega = self.omega
        self.error = dcm_error(trunk, trunk_ref, com_velocity, velocity_ref, omega)
        cx, cy = com[0:2].tolist()  # xi = c + c_dot / omega, on floats (the arrays' steps)
        vx, vy = com_velocity[0:2].tolist()
        self.xi = np.array([cx + vx / omega, cy + vy / omega])
        return self.error

    def swing_shift(
        self, nominal: np.ndarray, stance: np.ndarray, side: float, t: float, predict: bool = True
    ) -> np.ndarray:
        """Shift (x, y) [m] of the swing target from its nominal: :func:`foot_placement`.

        While the swing ends early with ``capture_duration`` > 0 (and ``predict``), the
        placement takes :meth:`predicted_error` at the controller's time t [s] in place of
        the current error.
        """
        error = self.error
        if predict and self.early and self.params.capture_duration > 0.0:
            error = self.predicted_error(t)
        target = foot_placement(nominal, error, stance, side, self.params)
        self.shift = target - np.asarray(nominal, dtype=float)[0:2]
        return self.shift

    def predicted_error(self, t: float) -> np.ndarray:
        """The DCM error predicted at the capture step's touchdown (x, y) [m].

        e exp(omega tau), tau = max(t_early + ``capture_duration`` - t, 0): the error's
        own divergence e_dot = omega e from the nominal CoP (Englsberger et al. 2011).
        With ``capture_axes = "outside"`` only along the axes where the capture point xi
        lies beyond the stance foot's box; e along the others (there the foot's CoP can
        hold xi: 0-step capturable along it, Koolen et al. 2012).
        """
        left = max(self.early_since + self.params.capture_duration - t, 0.0)
        grown = self.error * math.exp(self.omega * left)
        if self.params.capture_axes == "all":
            return grown
        outside = (self.xi < self.support_lo) | (self.xi > self.support_hi)
        return np.where(outside, grown, self.error)

    def wants_early_touchdown(
        self,
        t: float,
        swing_start: float,
        xi: np.ndarray,
        corners: np.ndarray,
        swing: str | None = None,
    ) -> bool:
        """Step timing: the capture point xi (x, y) beyond the stance foot's corners.

        True once xi = c + c_dot / omega lies ``early_margin`` [m] outside the stance
        foot's corners (4, 3) and the DCM error of :meth:`measure` exceeds
        ``early_error`` [m] in norm (each test only if set), no sooner than
        ``early_min_swing`` after the swing's start; latched for the rest of the swing
        (:attr:`early`, since :attr:`early_since`). With ``early_outward_inside`` set,
        the error's test takes :func:`catchable_error` of the swing foot ``swing``
        ('r' or 'l'; required then).
        """
        p = self.params
        if not p.step_timing:
            return False
        self.xi = np.asarray(xi, dtype=float)[0:2]
        if p.capture_axes == "outside":  # the box only predicted_error reads
            self.support_lo = corners[:, 0:2].min(axis=0)
            self.support_hi = corners[:, 0:2].max(axis=0)
        if not self.early and t - swing_start >= p.early_min_swing:
            out = p.early_margin is None or beyond_support(xi, corners) > p.early_margin
            error = self.error
            if p.early_outward_inside is not None and p.early_error is not None:
                if swing is None:
                    raise ValueError("step_adjustment.early_outward_inside needs the swing side")
                error = catchable_error(error, xi, corners, swing, p.early_outward_inside)
            pushed = p.early_error is None or math.hypot(*error.tolist()) > p.early_error
            if out and pushed:
                self.early, self.early_since = True, t
        return self.early

    def touchdown(self, t: float, side: str) -> None:
        """A touchdown: the reference takes its share of the step's shift (``reanchor_*``)."""
        if np.any(self.shift != 0.0):
            share = np.array([self.params.reanchor_x, self.params.reanchor_y])
            self.offset = self.offset + share * self.shift
            self.steps.append((t, side, float(self.shift[0]), float(self.shift[1])))
        self.shift = np.zeros(2)
        self.early = False
