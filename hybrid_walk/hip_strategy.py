"""Hip strategy in roll: the trunk's angular momentum against a sideways push (issue 12).

A capture point xi = c + c_dot / omega beyond the support's outer edge cannot be held by
the centre of pressure (the LIPM's 0-step capture region is the support, Koolen et al.,
IJRR 31(9), 2012). A rotating body adds to what the CoP gives: the rate of the
centroidal angular momentum L_dot = sum (p_i - c) x f_i lets the ground push the CoM
back with a horizontal force beyond omega^2 (c - p) m, the flywheel of Pratt et al.
("Capture point: a step toward humanoid push recovery", Humanoids 2006, section IV:
the capture region grows by the flywheel's torque times its time) and the hip strategy
of Stephens ("Humanoid push recovery", Humanoids 2007). About x, a horizontal force
f_y < 0 (toward -y) at the sole, h below the CoM, gives L_dot_x = h f_y < 0: the trunk
rolls with its top toward the push (a negative roll for a push along +y).

:class:`HipStrategy` (owned by the controller, ``controller.hip``) turns that into the
trunk's roll reference of (4.10): while the DCM error shows a push (``min_error``) and
the lateral capture point lies beyond the support's box (the stance foot's in single
support, both feet's in double), the roll reference is
theta = -sign(excess) min(``gain`` |excess|, ``max_roll``), latched at its largest;
once the capture point is back within the box the reference returns to level at
``return_rate``. (4.10)'s roll PD then demands the angular acceleration, and the force
QP (4.19), with its moments about the CoM weighed above the horizontal force
(``ROBUST_STANCE``), makes the ground give it.

Off by default (``HipStrategyParams.enabled = False``): the trunk's attitude reference is
the walk's own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid_walk.checks import require_nonnegative


@dataclass(frozen=True)
class HipStrategyParams:
    """The trunk's roll reference against a lateral capture point beyond the support."""

    enabled: bool = False
    #: Roll per metre of the capture point's excess beyond the support's box [rad/m].
    gain: float = 4.0
    #: Largest roll of the reference [rad] (the hip roll joints reach +-0.6 rad).
    max_roll: float = 0.3
    #: The excess counts beyond this margin outside the box [m]; < 0: from inside its
    #: edges (a capture point held at the edge by the CoP is at the edge of falling).
    margin: float = 0.0
    #: ... and only while the DCM error's norm exceeds this [m] (a push, not the sway:
    #: the nominal walks' |e| stays below 2.2 cm in single support).
    min_error: float = 0.04
    #: The reference's return to level once the capture point is back [rad/s].
    return_rate: float = 0.5

    def __post_init__(self) -> None:
        require_nonnegative(self, "hip", ("gain", "max_roll", "min_error", "return_rate"))
        if not math.isfinite(self.margin):
            raise ValueError(f"hip.margin must be finite, got {self.margin}")


def lateral_excess(xi_y: float, corners_y: np.ndarray, margin: float = 0.0) -> float:
    """Signed excess [m] of the lateral capture point beyond the box of ``corners_y``.

    > 0 above the largest y plus ``margin``, < 0 below the smallest minus it, 0 between.
    """
    ys = np.asarray(corners_y, dtype=float).tolist()
    high, low = max(ys) + margin, min(ys) - margin
    if xi_y > high:
        return xi_y - high
    if xi_y < low:
        return xi_y - low
    return 0.0


def roll_demand(excess: float, params: HipStrategyParams) -> float:
    """The roll reference [rad] for a lateral excess [m]: -sign(excess) min(k |excess|, max)."""
    if excess == 0.0:
        return 0.0
    return -math.copysign(min(params.gain * abs(excess), params.max_roll), excess)


class HipStrategy:
    """The roll reference's state: latched at its largest, returned at ``return_rate``.

    Args:
        params: :class:`HipStrategyParams`.
    """

    def __init__(self, params: HipStrategyParams) -> None:
        self.params = params
        #: The current roll of the trunk's reference about world x [rad].
        self.roll = 0.0

    def update(self, xi_y: float, corners_y: np.ndarray, error: np.ndarray, dt: float) -> float:
        """The roll [rad] for this tick from the capture point's y [m], the support's corners' y.

        ``error``: the DCM error (x, y) [m]; ``dt``: the time since the last tick [s].
        """
        p = self.params
        want = 0.0
        if math.hypot(float(error[0]), float(error[1])) > p.min_error:
            want = roll_demand(lateral_excess(xi_y, corners_y, p.margin), p)
        if want != 0.0 and (self.roll == 0.0 or want * self.roll > 0.0):
            if abs(want) >= abs(self.roll):  # latched at its largest
                self.roll = want
            return self.roll
        step = p.return_rate * dt  # back toward level (or toward a demand of the other sign)
        self.roll = self.roll - math.copysign(min(step, abs(self.roll)), self.roll)
        return self.roll


def rolled(rotation: np.ndarray, roll: float) -> np.ndarray:
    """The body-to-world ``rotation`` turned by ``roll`` [rad] about world x: R_x(roll) R."""
    c, s = math.cos(roll), math.sin(roll)
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    return Rx @ rotation
