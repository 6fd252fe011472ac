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
the lateral capture point lies beyond the stance foot's outer edge (``margin`` from it),
the roll reference is
theta = -sign(excess) min(``gain`` |excess|, ``max_roll``), latched at its largest;
once the capture point is back within the box the reference returns to level at
``return_rate``. Only in single support and only on the stance foot's outer side: toward
the swing foot the step catches the push (measured: acting there, or in double support,
loses the inward single-support cell at 42.5 N s). (4.10)'s roll PD then demands the
angular acceleration, and the force QP (4.19), with its moments about the CoM weighed
above the horizontal force (``ROBUST_STANCE``), makes the ground give it.

Off by default (``HipStrategyParams.enabled = False``): the trunk's attitude reference is
the walk's own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from hybrid_walk.checks import require_nonnegative
from hybrid_walk.recovery import signed_excess


@dataclass(frozen=True)
class HipStrategyParams:
    """The trunk's roll reference against a lateral capture point beyond the support."""

    enabled: bool = False
    #: Roll per metre of the capture point's excess beyond the stance foot's edge [rad/m].
    gain: float = 15.0
    #: Largest roll of the reference [rad] (the hip roll joints reach +-0.6 rad).
    max_roll: float = 0.3
    #: The excess counts beyond this margin outside the box [m]; < 0: from inside its
    #: edges (a capture point held at the edge by the CoP is at the edge of falling).
    margin: float = -0.01
    #: ... and only while the DCM error's norm exceeds this [m] (a push, not the sway:
    #: the nominal walks' |e| stays below 2.2 cm in single support).
    min_error: float = 0.04
    #: The reference's return to level once the capture point is back [rad/s].
    return_rate: float = 0.5
    #: Roll the trunk about its own centre of mass rather than about the trunk frame (the
    #: hips): the trunk's position reference moves by -(R_x(theta) - I) R c_trunk, so the
    #: hips swing in as the top rolls out, as the hip strategy's upper body turns about
    #: the CoM (Stephens 2007); about the hips a roll of 0.3 rad would carry the trunk's
    #: CoM 7 cm toward the push.
    about_com: bool = True

    def __post_init__(self) -> None:
        require_nonnegative(self, "hip", ("gain", "max_roll", "min_error", "return_rate"))
        if self.return_rate <= 0.0:  # 0: a roll latched for ever
            raise ValueError(f"hip.return_rate must be > 0, got {self.return_rate}")
        if not math.isfinite(self.margin):
            raise ValueError(f"hip.margin must be finite, got {self.margin}")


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

    def update(
        self,
        xi_y: float,
        corners_y: np.ndarray | None,
        outward: float,
        error: np.ndarray,
        dt: float,
    ) -> float:
        """The roll [rad] for this tick from the capture point's y [m] and the stance foot.

        ``corners_y``: the stance foot's corners' y [m], None in double support (no demand:
        the roll returns to level); ``outward``: +1 if the stance foot's outer side is +y
        (the left foot), -1 if -y: only an excess on that side counts (toward the swing
        foot the step catches it); ``error``: the DCM error (x, y) [m]; ``dt``: the time
        since the last tick [s].
        """
        p = self.params
        want = 0.0
        if corners_y is not None and math.hypot(float(error[0]), float(error[1])) > p.min_error:
            excess = signed_excess(xi_y, corners_y, p.margin)
            if excess * outward > 0.0:
                want = roll_demand(excess, p)
        if want != 0.0 and (self.roll == 0.0 or want * self.roll > 0.0):
            if abs(want) >= abs(self.roll):  # latched at its largest
                self.roll = want
            return self.roll
        step = p.return_rate * dt  # back toward level (or toward a demand of the other sign)
        self.roll = self.roll - math.copysign(min(step, abs(self.roll)), self.roll)
        return self.roll


def rolled(
    position: np.ndarray, rotation: np.ndarray, roll: float, com: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The trunk pose (position [m], body-to-world rotation) turned by ``roll`` about world x.

    About the trunk frame's origin if ``com`` is None; else about the point ``com`` (3,)
    of the body frame (the trunk's CoM): the origin then moves by -(R_x - I) R com.
    """
    Rx = pin.utils.rotate("x", roll)
    turned = Rx @ rotation
    if com is None:
        return position, turned
    arm = rotation @ np.asarray(com, dtype=float)
    return position - (Rx @ arm - arm), turned
