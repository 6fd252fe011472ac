"""The steps of a push: a capture step that lands where it is sent (issue 12).

The step timing of :mod:`hybrid_walk.capture` ends a pushed swing at once (Khadiv et al.,
"Step timing adjustment: a step toward generating robust gaits", Humanoids 2016): the
foot starts its descent at the call, and lands wherever it is then. Along the walk the
call comes when the foot is still far from its new foothold (measured: a 30 N s push
forward in left single support sends the right foot to x = 0.39 m, it lands at 0.22 m,
12 cm short of the capture point, and the walk falls sideways 1 s later from a double
support in which neither foot can step). In Khadiv et al.'s step timing the swing's
duration is a decision variable bounded below by what the swing foot can travel: the
touchdown cannot come before the foot reaches its foothold.

:func:`descent_ready` is that bound: the pushed swing's descent waits until the sole is
within ``descent_reach`` [m] of its target (x, y), or for at most ``descent_wait`` [s]
after the call; :class:`DescentGate` latches the time it was released, so the
landing law's descent starts once, at that time.

:func:`follow_up_swing` plans the step after a capture step (N-step capturability,
Koolen et al., "Capturability-based analysis and control of legged locomotion, Part 1",
IJRR 31(9), 2012; the footstep-driven DCM of Englsberger et al., "Three-dimensional
bipedal walking control based on divergent component of motion", IEEE T-RO 31(2), 2015):
a pushed swing that lands with the DCM error along the walk still above
``follow_error`` leaves the other foot, the trailing one, behind the hips at its reach
(measured: 0.26 m behind, on its toe). Rather than wait for the sway's clock to shift the
weight onto the landed foot, that foot steps at once (Khadiv et al. 2016's shortened
double support), its foothold placed on the DCM error predicted at its touchdown, and so
on for up to ``follow_steps`` steps while the error stays above ``follow_error``.

Off by default (``PushStepParams.descent_reach = None``, ``follow_error = None``): the
descent starts at the call, and no step follows a capture step but the recovery's own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid_walk.checks import require_nonnegative


@dataclass(frozen=True)
class PushStepParams:
    """The pushed swing's descent held until its foot nears the foothold; off by default.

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

    def __post_init__(self) -> None:
        require_nonnegative(self, "push_steps", ("descent_wait",))
        for name in ("descent_reach", "follow_error", "weight_shift", "capture_width"):
            if getattr(self, name) is not None:
                require_nonnegative(self, "push_steps", (name,))
        steps = self.follow_steps
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise ValueError(f"push_steps.follow_steps must be an integer >= 0, got {steps!r}")

    @property
    def active(self) -> bool:
        """Whether the descent waits for the foot (``descent_reach`` set)."""
        return self.descent_reach is not None

    @property
    def follows(self) -> bool:
        """Whether a step follows a capture step (``follow_error`` set)."""
        return self.follow_error is not None


def weight_shift_y(reference_y: float, landed_y: float, share: float) -> float:
    """The trunk reference's y [m] on the landed foot: landed + share (reference - landed)."""
    return landed_y + share * (reference_y - landed_y)


def follow_up_swing(
    landed: str, pushed: bool, chain: int, error: np.ndarray, params: PushStepParams
) -> str | None:
    """The foot ('r', 'l') that steps at once after the touchdown of ``landed``, or None.

    Args:
        landed: the foot that last touched down ('r', 'l').
        pushed: whether that swing was a pushed one (ended early, or a recovery step).
        chain: how many follow-up steps this push has had so far.
        error: the DCM error (x, y) now [m].
        params: ``follow_error`` (None: never), ``follow_steps``.

    The other foot steps when the landing was pushed, |e_x| > ``follow_error`` (the
    landed foot alone cannot hold the DCM, Koolen et al. 2012: not 0-step capturable
    along the walk) and ``chain`` < ``follow_steps``.
    """
    if params.follow_error is None or not pushed or chain >= params.follow_steps:
        return None
    if abs(float(error[0])) <= params.follow_error:
        return None
    return "l" if landed == "r" else "r"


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
