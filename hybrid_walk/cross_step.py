"""Crossed capture steps: the swing foot placed across, beyond the stance foot (issue 12).

A push toward the stance side in single support moves the capture point
xi = c + c_dot / omega beyond the stance foot's outer edge (Pratt et al., "Capture point:
a step toward humanoid push recovery", Humanoids 2006; Englsberger et al., "Bipedal
walking control based on capture point dynamics", IROS 2011): the state is not 0-step
capturable (Koolen et al., IJRR 31(9), 2012), and no step of the swing foot on its own
side reaches xi. Humans then take a cross-over step: the swing leg passes in front of
(or behind) the stance leg and lands beyond it (the "crossover" lateral strategy:
Maki and McIlroy, "The role of limb movements in maintaining upright stance: the
'change-in-support' strategy", Phys. Ther. 77(5), 1997; Zaytsev, Hasaneini and Ruina,
"Two steps is enough: no need to plan far ahead for walking balance", ICRA 2015, the
step as the balance control). Stephens ("Humanoid push recovery", Humanoids 2007) names
stepping as the strategy after the ankle and the hip.

:class:`CrossStep` (owned by the controller, ``controller.cross``):

- the call: in single support, the capture point ``margin`` beyond the stance foot's
  outer edge with |e| > ``min_error``; in double support (``double``) beyond the outer
  foot's edge toward the push, the inner foot then the swing foot (:func:`cross_call`);
- the foothold (:func:`crossed_foothold`): beyond the stance foot toward the push, at the
  capture point predicted at touchdown xi_y(T) = p + (xi_y - p) e^(omega T) (p the
  stance foot's outer edge, T = ``travel_time``), ``gap_x`` ahead of the stance foot
  along the walk (the soles never overlap), within ``reach`` of the swing hip and the hip
  roll's limit (``hybrid_walk.mari2.JointLimits``) less ``roll_margin``;
- the path (:func:`clear_waypoint`): neither plant models leg-to-leg collision, so the
  swing foot is kept out of the box |x - x_s| < ``pass_x``, |y - y_s| < ``pass_y`` around
  the stance foot by geometry alone: it moves along x first and across only once it is
  ``pass_x`` past the stance foot (in front walking forward, behind walking backward);
- the uncrossing: the following step of the other foot lands on its own side of the
  crossed foot, ``uncross_width`` beside it or at the capture point predicted at its
  touchdown, ``gap_x`` from it along x on the side it is on (a step straight across,
  behind the crossed foot when that crossed in front), by the same path rule; the trunk
  reference's x is not re-anchored by it (it lands behind where (6.1) puts it).

:func:`segment_distance` and :func:`shank_clearance` measure the distance between the
two shanks (knee to ankle, Pinocchio's joint placements) for tests and reports.

Options for the steps after it (each off by default): ``fresh_only`` (a crossing only for
a push arriving in this single support), ``hip_rate`` (the hip strategy's roll back to 0
while crossed), ``uncross_x`` "beside" with ``land_x_tolerance``, ``uncross_freeze``,
``uncross_lift`` / ``uncross_height`` / ``uncross_gz`` (a lift before the foot moves
across), ``descent_clear``, ``onto_x``, ``settle_margin`` < 0, ``leg_reach`` /
``max_drop`` (the trunk lowered to the legs' reach: the feet 0.22 m apart along x and
0.1-0.13 m across are beyond the 0.216 m a leg reaches at the walk's height),
``catch_up`` (the uncrossed foot steps again), ``resettle``, ``uncross_foot`` "crossed"
(the crossed foot itself steps back to its own side, the trunk held over the other) and
``resume_x`` (the gait's x going on from the held x at the uncrossing's touchdown).

Off by default (``CrossStepParams.enabled = False``): no step crosses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from hybrid_walk.checks import require_nonnegative


@dataclass(frozen=True)
class CrossStepParams:
    """Crossed capture steps; off by default. Needs ``controller.step_adjustment``, ``recovery``."""

    enabled: bool = False
    #: The capture point this far beyond the stance foot's outer edge calls a crossed step [m].
    margin: float = -0.01
    #: ... with the DCM error's norm above this [m] (a push: the nominal |e| < 2.2 cm).
    min_error: float = 0.04
    #: Also from double support: the capture point ``margin`` beyond the outer foot's edge
    #: toward the push calls a crossed step of the inner foot.
    double: bool = False
    #: The capture step's time from the call to touchdown [s]: the foothold's prediction
    #: and the swing's descent (the descent starts at the call plus this).
    travel_time: float = 0.3
    #: The crossed foothold's lateral distance beyond the stance foot's centre: at least
    #: ``min_cross``, at most ``max_cross`` [m] (the predicted capture point within).
    min_cross: float = 0.04
    max_cross: float = 0.2
    #: Landing separation along x between the sole centres [m] (soles 0.20 m long), and
    #: at most this much more (the nominal foothold of (6.1) and the step adjustment's x
    #: beyond it: the further, the more the CoM lags behind the crossed foot) [m].
    gap_x: float = 0.22
    extra_x: float = 0.0
    #: The path: the swing foot may be within ``pass_y`` of the stance foot's centre
    #: sideways only while it is at least ``pass_x`` from it along x [m] (the feet are
    #: 0.12 m wide and 0.25 m long as blocks; 0.2 m between the sole frames' x keeps the
    #: shanks apart, the test and the report measure it).
    pass_x: float = 0.2
    pass_y: float = 0.13
    #: Horizontal reach of the swing hip to the foothold [m] (a straight leg at the walk's
    #: height reaches 0.216 m).
    reach: float = 0.2
    #: Hip roll margin below the joint limit for the foothold's adduction [rad].
    roll_margin: float = 0.1
    #: The uncrossing step's foothold beside the crossed foot, on its own side [m].
    uncross_width: float = 0.14
    #: The uncrossing swing's descent this long after its start [s] (its path is longer).
    uncross_time: float = 0.45
    #: At the uncrossing's touchdown, the trunk reference's lateral offset set to the
    #: feet's midpoint (the sway's centre of the nominal gait, y = 0, moved onto the new
    #: support), rather than the step adjustment's share of the steps' shifts.
    recentre: bool = True

    #: From the crossed step's touchdown to the uncrossing's, the trunk reference's y on
    #: the crossed foot (the sway would swing it toward that foot's usual side).
    onto: bool = True
    #: ... and its x this far behind the crossed foot along the walk [m] (None: the
    #: gait's x): the CoM between the feet, the rear foot within its leg's reach (0.21 m
    #: behind the hip, the uncrossing foot could not lift and dragged).
    onto_x: float | None = None
    #: The crossing and uncrossing swings' x, y under position control with S's x, y
    #: entries set to this (the stiffness at s = 1 times it, ``SwingState.xy_gain``;
    #: (7.8)'s S weighs x 0.3: at 1, the foot took 0.35 s to pass the stance foot);
    #: None: the law's S.
    swing_gain: float | None = 8.0
    #: ... and of the uncrossing swing (the stance foot, crossed, tips under a faster one).
    uncross_gain: float | None = 3.0
    #: A crossing or uncrossing swing's touchdown counts no sooner than this after its
    #: call [s], and only on the foothold's side of the stance foot.
    min_swing: float = 0.15
    #: ... and only across to within this of its foothold's y (:func:`landing_clear`) [m].
    land_tolerance: float = 0.05
    #: The double support after a crossed step's touchdown lasts at least this [s] (the
    #: crossed foot takes the load before the other lifts to uncross).
    settle: float = 0.2
    #: ... and until the capture point lies within ``settle_margin`` [m] of the crossed
    #: foot's box (the CoM carried over it along the walk too), at most ``settle_max`` [s]
    #: (a negative margin: that far inside the box).
    settle_margin: float = 0.0
    settle_max: float = 0.2
    #: Only for a push that arrives in this single support: a crossed step is called only
    #: if the DCM error's norm was at most ``min_error`` at the support's first tick (a
    #: state carried from before, such as a push in double support or the steps after a
    #: caught one, is left to the N-step recovery, ``recovery.outward_margin``, which
    #: catches those).
    fresh_only: bool = False
    #: The uncrossing step's foothold along x: "behind" (straight across, ``gap_x`` from
    #: the crossed foot on the side it is on) or "beside" (at the crossed foot's x plus
    #: ``uncross_ahead`` along the walk: the feet side by side, the CoM over both; the path
    #: still passes ``gap_x`` behind the crossed foot, then comes forward on its own side).
    uncross_x: str = "behind"
    uncross_ahead: float = 0.0
    #: ... its touchdown counts only within this of the foothold's x [m] (None: any x).
    land_x_tolerance: float | None = None
    #: The uncrossing foothold's y set once, at its swing's first tick, not re-predicted
    #: every tick (the predicted capture point ran away from the foot, which never landed).
    uncross_freeze: bool = False
    #: The uncrossing swing's x, y held where it lifted until its sole is this high above
    #: the ground [m] (or ``lift_time`` [s] has passed): the foot lifts before it moves
    #: across (0: no hold).
    uncross_lift: float = 0.0
    lift_time: float = 0.15
    #: The uncrossing swing's z under position control (at ``uncross_gain``) to this
    #: height [m] above the ground until its descent (``SwingState.lift_height``; None:
    #: force-free, (7.10)'s g_z).
    uncross_height: float | None = None
    #: The uncrossing swing's (7.10) g_high [m/s^2] (the swing law's 12 lifted the foot
    #: 1.5 cm, and it dragged); None: the law's.
    uncross_gz: float | None = None
    #: The uncrossing's descent starts no sooner than its path is free (its waypoint the
    #: foothold itself: across and out of the stance foot's band; with
    #: ``land_x_tolerance``, within it of the foothold's x), not only on the clock.
    descent_clear: bool = False
    #: While a crossed step is under way (call to the uncrossing's touchdown) the hip
    #: strategy's roll (``controller.hip``) goes back to 0 at this rate [rad/s]: the
    #: crossed foothold catches the push, and the roll's later return would carry the
    #: CoM outward beyond the crossed foot (measured: trunk roll -17 deg at the crossed
    #: touchdown, the foot then tipped). None: the hip strategy as it is.
    hip_rate: float | None = None
    #: While a crossed step is under way (``leg_reach_from``), the trunk reference no
    #: higher than each support leg reaches at this share of its hip-to-ankle length (the recovery's
    #: ``leg_reach`` cap, :func:`~hybrid_walk.recovery.reach_height`): the crossed foot
    #: lands 0.22 m ahead and 0.1-0.13 m across, beyond the 0.216 m a leg reaches
    #: horizontally at the walk's height; the rear knee straightened (-0.02 rad) and
    #: the CoM could not go over the crossed foot. None: no cap.
    leg_reach: float | None = None
    #: ... lowered by at most this [m] below the reference's height.
    max_drop: float = 0.1
    #: ... from the call ("call") or from the crossed step's touchdown ("touchdown").
    leg_reach_from: str = "call"
    #: After the uncrossing's touchdown, the same foot steps again (a requested step of
    #: the recovery, its foothold the step adjustment's): an uncrossing straight across
    #: lands ``gap_x`` behind the crossed foot, the CoM over that one, and the gait's
    #: next swing would stand on the rear foot with the CoM beyond its toe.
    catch_up: bool = False
    #: The double support after the uncrossing's touchdown lasts at least this [s] (the
    #: trunk re-centred over both feet before the gait's next swing; 0: none kept).
    resettle: float = 0.0
    #: Which foot uncrosses: "other" (the stance foot's step across behind the crossed
    #: one) or "crossed" (the crossed foot steps back to its own side, in front of the
    #: other, once the capture point is back over that foot: the trunk's y held on it,
    #: ``onto``). Crossed in front along the walk, the crossed foot's hip is ahead of the
    #: CoM and its foot only ``gap_x`` ahead of the other: with the CoM over the rear
    #: foot it is within reach, while the rear foot, with the CoM over the crossed one,
    #: is ``gap_x`` plus the hip's lead behind its hip (measured 0.24-0.30 m).
    uncross_foot: str = "other"
    #: At the uncrossing's touchdown, the gait reference's x re-anchored (the step
    #: adjustment's offset) so that it goes on from the x held while crossed
    #: (``onto_x``, needed) rather than jumping to the gait clock's, which ran on while
    #: the trunk was held (the trunk's x from the footholds; Englsberger et al. 2015
    #: plan the CoM over the footholds, not a clock).
    resume_x: bool = False

    def __post_init__(self) -> None:
        require_nonnegative(
            self,
            "cross",
            (
                "min_error",
                "travel_time",
                "min_cross",
                "max_cross",
                "gap_x",
                "extra_x",
                "pass_x",
                "pass_y",
                "reach",
                "roll_margin",
                "uncross_width",
                "uncross_time",
                "min_swing",
                "land_tolerance",
                "settle",
                "settle_max",
                "uncross_lift",
                "lift_time",
                "resettle",
                "max_drop",
            ),
        )
        if self.leg_reach_from not in ("call", "touchdown"):
            raise ValueError(
                f"cross.leg_reach_from must be 'call' or 'touchdown', got {self.leg_reach_from!r}"
            )
        if self.uncross_foot not in ("other", "crossed"):
            raise ValueError(
                f"cross.uncross_foot must be 'other' or 'crossed', got {self.uncross_foot!r}"
            )
        if self.uncross_x not in ("behind", "beside"):
            raise ValueError(
                f"cross.uncross_x must be 'behind' or 'beside', got {self.uncross_x!r}"
            )
        if self.land_x_tolerance is not None and not self.land_x_tolerance > 0.0:
            raise ValueError(
                f"cross.land_x_tolerance must be > 0 or None, got {self.land_x_tolerance}"
            )
        if not math.isfinite(self.settle_margin):
            raise ValueError(f"cross.settle_margin must be finite, got {self.settle_margin}")
        if not math.isfinite(self.margin):
            raise ValueError(f"cross.margin must be finite, got {self.margin}")
        if self.min_cross > self.max_cross:
            raise ValueError(
                f"cross.min_cross ({self.min_cross}) must be <= max_cross ({self.max_cross})"
            )
        if not math.isfinite(self.uncross_ahead):
            raise ValueError(f"cross.uncross_ahead must be finite, got {self.uncross_ahead}")
        if self.resume_x and (self.onto_x is None or not self.onto):
            raise ValueError("cross.resume_x needs cross.onto and cross.onto_x")
        if self.onto_x is not None and not math.isfinite(self.onto_x):
            raise ValueError(f"cross.onto_x must be finite or None, got {self.onto_x}")
        for name in (
            "swing_gain",
            "uncross_gain",
            "hip_rate",
            "uncross_height",
            "leg_reach",
            "uncross_gz",
        ):
            gain = getattr(self, name)
            if gain is not None and not (math.isfinite(gain) and gain > 0.0):
                raise ValueError(f"cross.{name} must be finite and > 0 or None, got {gain}")
        if self.pass_x > self.gap_x:
            raise ValueError(f"cross.pass_x ({self.pass_x}) must be <= gap_x ({self.gap_x})")


def cross_call(
    xi_y: float,
    stance_corners_y: np.ndarray,
    outward: float,
    error: np.ndarray,
    params: CrossStepParams,
) -> bool:
    """Whether the lateral capture point xi_y [m] calls a crossed step over this stance foot.

    ``stance_corners_y``: the stance foot's corners' y [m]; ``outward``: +1 if the push side
    (away from the swing foot) is +y, -1 if -y; ``error``: the DCM error (x, y) [m].
    """
    edge = outer_edge(stance_corners_y, outward)
    excess = outward * (xi_y - edge)
    pushed = math.hypot(float(error[0]), float(error[1])) > params.min_error
    return excess > params.margin and pushed


def outer_edge(corners_y: np.ndarray, outward: float) -> float:
    """A foot's edge toward ``outward`` (+1: its corners' largest y, -1: their least) [m]."""
    ys = np.asarray(corners_y, dtype=float).tolist()
    return max(ys) if outward > 0.0 else min(ys)


def crossed_foothold(
    xi_y: float,
    omega: float,
    stance: np.ndarray,
    stance_corners_y: np.ndarray,
    outward: float,
    direction: float,
    nominal_x: float,
    hip: np.ndarray,
    hip_height: float,
    roll_limit: float,
    params: CrossStepParams,
) -> np.ndarray | None:
    """The crossed step's foothold (x, y), world [m], or None if out of kinematic reach.

    Args:
        xi_y: the capture point's y [m].
        omega: the LIPM's omega [rad/s].
        stance: the stance sole's centre (x, y) [m].
        stance_corners_y: its corners' y [m].
        outward: +1 if the foothold lies at +y of the stance foot, -1 at -y.
        direction: the walk's direction along x (+1 forward, -1 backward): the foot
            crosses in front of the stance foot along it.
        nominal_x: the foothold x the step would take uncrossed [m].
        hip: the swing hip's position (x, y), world [m].
        hip_height: the hip's height above the ground [m].
        roll_limit: the hip roll joint's limit [rad] (``JointLimits``).
        params: :class:`CrossStepParams`.

    y: the capture point predicted at touchdown, p + (xi_y - p) e^(omega travel_time), p
    the stance foot's outer edge (the CoP held there), kept ``min_cross``..``max_cross``
    beyond the stance centre; x: the nominal's, kept ``gap_x``..``gap_x`` + ``extra_x`` past
    the stance centre along the walk.
    The foothold is then kept within ``reach`` of the hip horizontally and within the hip
    roll's adduction, |y - y_hip| <= h tan(roll_limit - roll_margin), shortening the
    cross first; None if even ``min_cross`` at ``gap_x`` is out of reach.
    """
    edge = outer_edge(stance_corners_y, outward)
    predicted = predicted_capture(xi_y, edge, omega, params.travel_time)
    sx, sy = float(stance[0]), float(stance[1])
    cross = min(params.max_cross, max(params.min_cross, outward * (predicted - sy)))
    x = sx + direction * max(params.gap_x, direction * (nominal_x - sx))
    x = min(x, sx + params.gap_x + params.extra_x) if direction > 0.0 else x
    x = max(x, sx - params.gap_x - params.extra_x) if direction < 0.0 else x
    hx, hy = float(hip[0]), float(hip[1])
    dx = x - hx
    lateral = hip_height * math.tan(max(roll_limit - params.roll_margin, 0.0))
    if abs(dx) > params.reach:
        return None
    lateral = min(lateral, math.sqrt(params.reach**2 - dx * dx))
    # y within [hy - lateral, hy + lateral]; the cross shortened to fit.
    y = sy + outward * cross
    y = min(hy + lateral, max(hy - lateral, y))
    if outward * (y - sy) < params.min_cross - 1e-12:
        return None
    return np.array([x, y])


def uncrossed_y(
    target_y: float,
    crossed_y: float,
    side: float,
    params: CrossStepParams,
    predicted_y: float | None = None,
    hip_y: float | None = None,
    lateral: float = math.inf,
) -> float:
    """The uncrossing step's y [m]: at least ``uncross_width`` beyond the crossed foot on ``side``.

    ``side``: +1 if the stepping foot is the left one (it belongs at +y of the other);
    ``target_y``: the step adjustment's foothold. With ``predicted_y``, the capture point
    predicted at touchdown, the foot lands at least there (Pratt et al. 2006), within
    ``lateral`` [m] of its hip's ``hip_y`` (never less than the ``uncross_width``).
    """
    y = crossed_y + side * max(params.uncross_width, side * (target_y - crossed_y))
    if predicted_y is not None and side * (predicted_y - y) > 0.0:
        y = predicted_y
        if hip_y is not None:
            y = min(hip_y + lateral, max(hip_y - lateral, y))
        y = crossed_y + side * max(params.uncross_width, side * (y - crossed_y))
    return y


def uncrossed_x(
    crossed_x: float, passing: float, direction: float, params: CrossStepParams
) -> float:
    """The uncrossing step's x [m] (``uncross_x``).

    "behind": ``gap_x`` from the crossed foot's x on the ``passing`` side (+1, -1) the
    foot is on; "beside": the crossed foot's x plus ``uncross_ahead`` along the walk
    (``direction`` +1 forward, -1 backward).
    """
    if params.uncross_x == "beside":
        return crossed_x + direction * params.uncross_ahead
    return crossed_x + passing * params.gap_x


def lifted(height: float, elapsed: float, params: CrossStepParams) -> bool:
    """Whether the uncrossing swing may move across (``uncross_lift``).

    Its sole ``height`` [m] above the ground at least ``uncross_lift``, or ``elapsed`` [s]
    since its start at least ``lift_time``.
    """
    return height >= params.uncross_lift or elapsed >= params.lift_time


def unrolled(roll: float, step: float) -> float:
    """The roll [rad] moved ``step`` [rad] toward 0, not past it."""
    return roll - math.copysign(min(step, abs(roll)), roll)


def predicted_capture(xi_y: float, edge: float, omega: float, duration: float) -> float:
    """The lateral capture point after ``duration`` [s], the CoP held at ``edge`` [m].

    xi_dot = omega (xi - p) (Englsberger et al. 2011): p + (xi - p) e^(omega duration).
    """
    return edge + (xi_y - edge) * math.exp(omega * duration)


def clear_waypoint(
    sole: np.ndarray,
    target: np.ndarray,
    stance: np.ndarray,
    passing: float,
    params: CrossStepParams,
) -> np.ndarray:
    """The swing foot's target (x, y) this tick on a path clear of the stance foot [m].

    The foot must stay out of the box |x - x_s| < ``pass_x``, |y - y_s| < ``pass_y``
    around the stance sole's centre ``stance``; ``passing`` (+1, -1) is the side along x
    it passes on. Already on the target's side and out of the band sideways: the target.
    Else, once ``pass_x`` past the stance foot on the passing side: across to the
    target's y with x held past it; before: along x to past it, y held on its own side
    out of the band.
    """
    x, y = float(sole[0]), float(sole[1])
    tx, ty = float(target[0]), float(target[1])
    sx, sy = float(stance[0]), float(stance[1])
    side_now = 1.0 if y >= sy else -1.0
    side_target = 1.0 if ty >= sy else -1.0
    if side_now == side_target and abs(y - sy) >= params.pass_y:
        return np.array([tx, ty])
    past = passing * (tx - sx) >= params.gap_x
    hold_x = tx if past else sx + passing * params.gap_x
    if passing * (x - sx) >= params.pass_x:
        return np.array([hold_x, ty])
    return np.array([hold_x, sy + side_now * max(params.pass_y, side_now * (y - sy))])


def landing_clear(
    sole: np.ndarray,
    foothold: np.ndarray,
    stance: np.ndarray,
    params: CrossStepParams,
    x_tolerance: float | None = None,
) -> bool:
    """Whether a crossing (or uncrossing) swing at ``sole`` (x, y) may land [m].

    On the foothold's side of the stance sole's centre ``stance``, out of the box
    |x - x_s| < ``pass_x``, |y - y_s| < ``pass_y`` around it, across at least to
    within ``land_tolerance`` of the foothold's y (or beyond it), and with ``x_tolerance``
    within it of the foothold's x.
    """
    x, y = float(sole[0]), float(sole[1])
    sx, sy = float(stance[0]), float(stance[1])
    fy = float(foothold[1])
    side = 1.0 if fy >= sy else -1.0
    if side * (y - sy) <= 0.0:
        return False
    if abs(x - sx) < params.pass_x and abs(y - sy) < params.pass_y:
        return False
    if x_tolerance is not None and abs(x - float(foothold[0])) > x_tolerance:
        return False
    return side * (y - fy) >= -params.land_tolerance


def segment_distance(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> float:
    """The least distance [m] between the segments p0-p1 and q0-q1 in 3D (closed form).

    The closest points minimize |p0 + s u - q0 - t w| over s, t in [0, 1] (the
    unconstrained minimum clamped to an edge, then the other parameter re-solved).
    """
    u, w, r = p1 - p0, q1 - q0, p0 - q0
    a, e, f = float(u @ u), float(w @ w), float(w @ r)
    eps = 1e-12
    if a <= eps and e <= eps:
        return float(np.linalg.norm(r))
    if a <= eps:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    else:
        c = float(u @ r)
        if e <= eps:
            t, s = 0.0, min(max(-c / a, 0.0), 1.0)
        else:
            b = float(u @ w)
            denom = a * e - b * b
            s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > eps else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t, s = 0.0, min(max(-c / a, 0.0), 1.0)
            elif t > 1.0:
                t, s = 1.0, min(max((b - c) / a, 0.0), 1.0)
    return float(np.linalg.norm(p0 + s * u - q0 - t * w))


def shank_clearance(model: pin.Model, data: pin.Data) -> float:
    """The least distance [m] between the two shanks, knee to ankle joint, after forward kinematics.

    Each shank the segment between its knee's and its ankle pitch's joint placements
    (``data.oMi``; Appendix A's L4 = 0.22 m): the axes of links 0.05 m thick.
    """
    ends = []
    for side in ("r", "l"):
        knee = data.oMi[model.getJointId(f"{side}_knee")].translation
        ankle = data.oMi[model.getJointId(f"{side}_ankle_pitch")].translation
        ends.append((knee, ankle))
    (a0, a1), (b0, b1) = ends
    return segment_distance(a0, a1, b0, b1)


class CrossStep:
    """The crossed step's state: which swing crosses, its passing side, the uncrossing.

    Args:
        params: :class:`CrossStepParams`.
    """

    def __init__(self, params: CrossStepParams) -> None:
        self.params = params
        #: The foot ('r', 'l') whose current swing crosses, or None.
        self.crossing: str | None = None
        #: The foot whose next swing uncrosses (the crossed foot's other), or None.
        self.uncrossing: str | None = None
        #: The passing side along x (+1, -1) of the current crossing or uncrossing.
        self.passing = 0.0
        #: The push's side (+1: +y) of the current crossing.
        self.outward = 0.0
        #: The crossed steps taken: (t of the call, swing foot, outward).
        self.calls: list[tuple[float, str, float]] = []
        #: The last crossed foothold (x, y) [m], held when the reach test fails later.
        self.foothold: np.ndarray | None = None
        #: Whether the swing's path was free at the last tick (its waypoint the foothold).
        self.clear = False
        #: The start of the swing whose passing side was last set (the uncrossing's) [s].
        self.swing_start: float | None = None
        #: The uncrossing's foothold (x, y) set at its first tick (``uncross_freeze``) [m].
        self.uncross_foothold: np.ndarray | None = None
        #: The uncrossing's touchdown time while its double support is kept (``resettle``).
        self.uncrossed_at: float | None = None
        #: The uncrossing swing's sole (x, y) at its first tick [m] and whether it has
        #: lifted (``uncross_lift``).
        self.lift_xy: np.ndarray | None = None
        self.up = False
        #: The uncrossing's first tick with its path free (``descent_clear``) [s].
        self.direct_since = math.inf
        #: The single support whose first tick's DCM error was at most ``min_error``
        #: (``fresh_only``): (its start [s], fresh).
        self.support: tuple[float, bool] = (-math.inf, False)
        #: The foot whose next step is requested after the uncrossing (``catch_up``).
        self.follow: str | None = None
        #: The foot of that requested step, from its request to its touchdown.
        self.catching: str | None = None

    @property
    def active(self) -> bool:
        """Whether a crossed step is under way.

        From its call to the uncrossing's touchdown, or with ``catch_up`` to the
        touchdown of the step after it.
        """
        return self.crossing is not None or self.held is not None

    @property
    def held(self) -> str | None:
        """The foot that steps while the other (crossed, or under the CoM) holds the trunk.

        The uncrossing foot, then with ``catch_up`` the same foot's next step; None after.
        """
        if self.uncrossing is not None:
            return self.uncrossing
        return self.follow if self.follow is not None else self.catching

    def lands(self, elapsed: float) -> bool:
        """Whether a crossing or uncrossing swing ``elapsed`` [s] after its call may land."""
        return self.clear and elapsed >= self.params.min_swing

    def start(self, t: float, swing: str, outward: float, passing: float) -> None:
        """A crossed step of ``swing`` toward ``outward`` (+-1 in y), passing at ``passing``."""
        self.crossing, self.outward, self.passing = swing, outward, passing
        self.uncrossing = None
        self.foothold = None
        self.clear = False
        self.calls.append((t, swing, outward))

    def touchdown(self, side: str) -> None:
        """A touchdown of ``side``: a crossed one leaves the other foot to uncross."""
        if self.crossing == side:
            self.crossing = None
            other = "l" if side == "r" else "r"
            self.uncrossing = side if self.params.uncross_foot == "crossed" else other
            self.clear = False
        elif self.uncrossing == side:
            self.uncrossing = None
        elif self.catching == side:
            self.catching = None
