"""The steps of a push along the walk (issue 12).

A push along the walk in single support (``forward-hold``, 30 N s forward in the first
left support) is called by the step timing of :mod:`hybrid_walk.capture` late in the
swing (Khadiv et al., "Step timing adjustment: a step toward generating robust gaits",
Humanoids 2016): the right foot lands 0.15 m ahead of the left at its nominal width, the
CoM still over the left foot laterally. Measured: both feet then tip onto their toes, the
support shrinks to the diagonal between the right foot's inner and the left foot's outer
toe corner, the CoM passes beyond it on the left 0.2 s later, and the walk falls sideways
from a double support in which neither foot can step (the sway's clock would bring the
weight onto the landed foot only ~0.5 s later).

A pushed swing whose DCM error along x exceeds ``follow_error`` is a capture step the
walk must follow (N-step capturability, Koolen et al., "Capturability-based analysis and
control of legged locomotion, Part 1", IJRR 31(9), 2012). The steps after it are planned
from the footholds, not the sway's clock (the footstep-driven DCM reference of
Englsberger et al., "Three-dimensional bipedal walking control based on divergent
component of motion", IEEE T-RO 31(2), 2015):

- ``capture_width``: the capture step lands that far beside the stance foot's centre,
  narrower than the gait, nearer the lateral capture point (the push left it over the
  stance foot), so the CoM stays inside the two feet's support;
- ``weight_shift`` (:func:`~hybrid_walk.references.scaled_lateral` about the next
  support, by the share), ``weight_shift_swing``: the trunk reference's
  y moves onto the next support, the capture step's foothold from the call and the
  landed foot in the double support after it, so the weight reaches the foot that is to
  stand next;
- ``follow_steps`` (:func:`follow_up_swing`): the other foot steps at once after the
  touchdown (Khadiv et al. 2016's shortened double support). Measured: it falls sideways
  (the CoM over the lifted foot), not in ``ROBUST_RUN``;
- ``descent_reach`` (:func:`descent_ready`, :class:`DescentGate`): the pushed swing's
  descent waits until the sole is near its foothold (the swing's duration bounded below by
  what the foot can travel, as in Khadiv et al.'s step timing), for at most
  ``descent_wait``. Measured: it helps backward, loses forward; not in ``ROBUST_RUN``.
- ``reach_gain``: the capture swing's x and y under task-space position control
  (operational-space PD, Khatib, IEEE J. Robot. Autom. 3(1), 1987), S's x, y entries at
  ``reach_gain`` (a multiple of the stiffness at s = 1). Traced (``backward-hold``, 25 N s
  at 180 deg in the first left support): the step timing's call sends the foot 19 cm
  behind where it is, and under (7.8)'s joint-space PD (x weighed 0.3) it travels 5 cm
  in the 0.15 s to touchdown (at most 0.47 m/s), landing 19 cm short.

Off by default (``follow_error = None``, ``descent_reach = None``): the controller is
bit-identical to the step adjustment and the recovery alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid_walk.checks import require_nonnegative

#: The rows of the capture swing ``reach_gain`` takes into task space (``reach_axes``).
REACH_AXES = ("xy", "x")


@dataclass(frozen=True)
class PushStepParams:
    """The steps of a push along the walk (see the module); off by default.

    Needs ``controller.step_adjustment`` with its step timing (``early_error``).
    """

    #: The descent of a pushed swing starts once the sole's centre is within this
    #: horizontal distance of its target [m]; None: at the step timing's call.
    descent_reach: float | None = None
    #: ... or at the latest this long after the call [s].
    descent_wait: float = 0.2
    #: A pushed swing's touchdown with the DCM error along x above this [m] is a capture
    #: step the walk must follow (``follow_steps``, ``weight_shift``); None: off.
    follow_error: float | None = None
    #: After it, the other foot steps at once (:func:`follow_up_swing`), at most this
    #: many times after one push [-]; 0: no such step (the recovery's own only).
    follow_steps: int = 0
    #: After a pushed swing's touchdown with |e_x| above ``follow_error``, the trunk
    #: reference's y moves onto the landed foot (its sole's y plus this share [-] of the
    #: way back to the reference's) until the next single support, so the weight goes onto
    #: the landed foot and the trailing foot can step (the DCM reference from the planned
    #: footholds, Englsberger et al. 2015, rather than the sway's clock); None: off.
    weight_shift: float | None = None
    #: ... and from the step timing's call on, in the pushed swing itself, onto its
    #: foothold (the DCM plan ends the swing over the next support).
    weight_shift_swing: bool = False
    #: The pushed swing's foothold this far to the side of the stance foot's centre [m]
    #: (narrower than the gait's, nearer the lateral capture point, which the push along
    #: the walk leaves over the stance foot); None: the placement's own.
    capture_width: float | None = None
    #: Whether a step requested from double support (the N-step recovery) can be a push
    #: along the walk (True: as the step timing's calls in single support); False: only
    #: the latter. The traced cause of the narrow step and the weight shift (the CoM left
    #: over the stance foot laterally) is a single support's; after a push in double
    #: support the CoM is between the feet.
    along_from_double: bool = True
    #: Whether the descent gate (``descent_reach``) holds only the swings of a push along
    #: the walk (needs ``follow_error``), not the pushed swings of a sideways push, whose
    #: foot has little to travel along x (False: every pushed swing, as before).
    descent_along: bool = False
    #: The capture swing of a push along the walk (``follow_error``) tracks its foothold's
    #: x and y in task space with S's x, y entries set to this [-] (the stiffness at
    #: s = 1 times it, ``SwingState.xy_gain``, as a crossed step's), instead of (7.8)'s
    #: joint-space PD with x weighed 0.3; None: the swing law's own (off).
    reach_gain: float | None = None
    #: The rows ``reach_gain`` takes into task space (``SwingState.xy_axes``): "xy" (x and
    #: y, as before) or "x" (x alone; y keeps (7.8)'s joint-space PD, so the capture step's
    #: width stays the joint-space law's). Needs ``reach_gain`` when not "xy".
    reach_axes: str = "xy"
    #: ``reach_gain`` holds only a capture swing whose sole's lowest corner is below this
    #: height above the ground at the step timing's call [m]: a foot already descending
    #: lands within ~0.15 s, too soon for (7.8)'s x weighed 0.3 to carry it to its
    #: foothold (traced: ``backward-hold``'s at 7 mm), while a call in mid-swing
    #: (``forward-hold``'s at 3.7 cm, 0.27 s to touchdown) keeps the joint-space law: a
    #: gain scheduled on the time left to touchdown. None: every capture swing of a push
    #: along the walk (as before). Needs ``reach_gain``.
    reach_below: float | None = None
    #: The capture step's foothold (``capture_width`` on) narrowed so that its sole holds
    #: the lateral capture point this far inside its inner edge [m] (:func:`inside_width`:
    #: the widest step, at most ``capture_width``, whose landed foot alone can hold the DCM
    #: laterally); None: ``capture_width`` as it is (off).
    capture_inside: float | None = None
    #: ... but no narrower than this between the soles' centres [m]: the feet's lateral
    #: clearance (the soles, 2 x 3.8 cm wide on Mari-2, must not overlap while the swing
    #: foot passes the stance foot; the plants do not collide the feet).
    capture_min_width: float = 0.08
    #: ``capture_inside`` acts only on a foothold at least this far from the stance sole's
    #: centre along x [m] (Mari-2's sole is 0.2 m heel to toe): the soles then cannot
    #: overlap along x, and the capture point, at the foothold's x, lies beyond the stance
    #: sole, so that any load on it drives the DCM on along x and the landed foot alone
    #: must hold it. A shorter step keeps ``capture_width`` (the two soles hold the DCM).
    capture_apart: float = 0.2

    def __post_init__(self) -> None:
        require_nonnegative(self, "push_steps", ("descent_wait",))
        for name in ("descent_reach", "follow_error", "weight_shift", "capture_width"):
            if getattr(self, name) is not None:
                require_nonnegative(self, "push_steps", (name,))
        steps = self.follow_steps
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise ValueError(f"push_steps.follow_steps must be an integer >= 0, got {steps!r}")
        if self.weight_shift is not None and self.weight_shift > 1.0:
            raise ValueError(f"push_steps.weight_shift must be in [0, 1], got {self.weight_shift}")
        if self.capture_width is not None and self.capture_width <= 0.0:
            raise ValueError(f"push_steps.capture_width must be > 0, got {self.capture_width}")
        if self.follow_error is None:
            for name in ("capture_width", "weight_shift", "weight_shift_swing"):
                if getattr(self, name) not in (None, False):
                    raise ValueError(f"push_steps.{name} needs push_steps.follow_error")
        if self.descent_along and (self.follow_error is None or self.descent_reach is None):
            raise ValueError(
                "push_steps.descent_along needs push_steps.follow_error and descent_reach"
            )
        if not self.along_from_double and self.follow_error is None:
            raise ValueError("push_steps.along_from_double needs push_steps.follow_error")
        if self.weight_shift_swing and self.weight_shift is None:
            raise ValueError("push_steps.weight_shift_swing needs push_steps.weight_shift")
        if self.reach_gain is not None:
            if not (math.isfinite(self.reach_gain) and self.reach_gain > 0.0):
                raise ValueError(
                    f"push_steps.reach_gain must be > 0 and finite, got {self.reach_gain}"
                )
            if self.follow_error is None:
                raise ValueError("push_steps.reach_gain needs push_steps.follow_error")
        if self.reach_axes not in REACH_AXES:
            raise ValueError(
                f"push_steps.reach_axes must be one of {REACH_AXES}, got {self.reach_axes!r}"
            )
        if self.reach_axes != "xy" and self.reach_gain is None:
            raise ValueError("push_steps.reach_axes needs push_steps.reach_gain")
        if self.capture_inside is not None:
            require_nonnegative(self, "push_steps", ("capture_inside",))
            if self.capture_width is None:
                raise ValueError("push_steps.capture_inside needs push_steps.capture_width")
            require_nonnegative(self, "push_steps", ("capture_apart",))
            if not (0.0 < self.capture_min_width <= self.capture_width):
                raise ValueError(
                    "push_steps.capture_min_width must be in (0, capture_width], got "
                    f"{self.capture_min_width}"
                )
        if self.reach_below is not None:
            require_nonnegative(self, "push_steps", ("reach_below",))
            if self.reach_gain is None:
                raise ValueError("push_steps.reach_below needs push_steps.reach_gain")

    @property
    def gates_descent(self) -> bool:
        """Whether the descent waits for the foot (``descent_reach`` set)."""
        return self.descent_reach is not None

    @property
    def follows(self) -> bool:
        """Whether a step follows a capture step (``follow_error`` set)."""
        return self.follow_error is not None


def follow_up_swing(
    landed: str, chain: int, error: np.ndarray, params: PushStepParams
) -> str | None:
    """The foot ('r', 'l') that steps at once after the pushed touchdown of ``landed``, or None.

    Args:
        landed: the foot that last touched down ('r', 'l'), ending a pushed swing (ended
            early, or a recovery step: the caller's to tell).
        chain: how many follow-up steps this push has had so far.
        error: the DCM error (x, y) now [m].
        params: ``follow_error`` (None: never), ``follow_steps``.

    The other foot steps when |e_x| > ``follow_error`` (the landed foot alone cannot
    hold the DCM, Koolen et al. 2012: not 0-step capturable along the walk) and
    ``chain`` < ``follow_steps``.
    """
    if params.follow_error is None or chain >= params.follow_steps:
        return None
    if abs(float(error[0])) <= params.follow_error:
        return None
    return "l" if landed == "r" else "r"


def inside_width(
    xi_y: float, stance_y: float, side: float, half_width: float, params: PushStepParams
) -> float:
    """The capture step's foothold's lateral distance from the stance sole's centre [m].

    Args:
        xi_y: the capture point's y, world [m] (c_y + c-dot_y / omega).
        stance_y: the stance sole's centre's y, world [m].
        side: +1 if the swing foot is the left one (it lands at +y of the stance), else -1.
        half_width: the landed sole's half width [m].
        params: ``capture_width``, ``capture_inside`` (the margin m), ``capture_min_width``.

    A push along the walk leaves the lateral capture point over the stance foot, and after
    the capture step's touchdown the other foot unloads (its leg stretched behind or ahead):
    the landed foot alone must then hold the DCM, which a CoP on it does only if the capture
    point lies in it (0-step capturability, Koolen et al., "Capturability-based analysis and
    control of legged locomotion, Part 1", IJRR 31(9), 2012, Sec. 6; the foot placed at
    the capture point, Pratt et al., Humanoids 2006). With u = side (y - stance_y) the
    lateral coordinate toward the swing side, the landed sole covers [u_f - h, u_f + h],
    and its inner edge is ``m`` inside the capture point u_xi when u_f = u_xi + h - m.
    The step is that, within [``capture_min_width``, ``capture_width``]:
    u_f = clip(u_xi + h - m, w_min, w).
    """
    if params.capture_width is None or params.capture_inside is None:
        raise ValueError("inside_width needs push_steps.capture_width and capture_inside")
    u_xi = side * (xi_y - stance_y)
    u = u_xi + half_width - params.capture_inside
    return min(params.capture_width, max(params.capture_min_width, u))


def descent_ready(
    sole: np.ndarray, target: np.ndarray, called: float, t: float, params: PushStepParams
) -> bool:
    """Whether a pushed swing may start its descent at t [s].

    Args:
        sole: the swing sole's centre (x, y), world [m].
        target: its foothold (x, y), world [m].
        called: the step timing's call (the swing ended early) [s].
        t: now [s].
        params: ``descent_reach`` (None: at once) and ``descent_wait``.
    """
    if params.descent_reach is None or t - called >= params.descent_wait:
        return True
    dx, dy = float(sole[0] - target[0]), float(sole[1] - target[1])
    return math.hypot(dx, dy) <= params.descent_reach


class DescentGate:
    """The latched start of a pushed swing's descent (:func:`descent_ready`)."""

    def __init__(self, params: PushStepParams) -> None:
        self.params = params
        self._called: float | None = None  # the call the latch belongs to [s]
        self.start: float | None = None  # the released descent's start [s]

    def descent(
        self, called: float, t: float, sole: np.ndarray, target: np.ndarray
    ) -> float | None:
        """The descent's start [s] for the call at ``called``, or None while it waits."""
        if self._called != called:
            self._called, self.start = called, None
        if self.start is None and descent_ready(sole, target, called, t, self.params):
            self.start = t
        return self.start
