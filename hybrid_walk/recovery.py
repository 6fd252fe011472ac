"""N-step push recovery: a capture step started from double support (issue 12).

The thesis's phase logic (Appendix B) starts a single support only from the trunk's
lateral sway, so after one capture step (:mod:`hybrid_walk.capture`) the robot never
takes a second one, whatever its capture point does. A state is N-step capturable when
N steps can bring it to rest (Koolen et al., "Capturability-based analysis and control
of legged locomotion, Part 1: Theory and application to three simple gait models", IJRR
31(9), 2012): in the LIPM the 0-step capture region is the support polygon, and a
capture point xi = c + c_dot / omega outside it means that a step must be taken
(Pratt et al., "Capture point: a step toward humanoid push recovery", Humanoids 2006).

:func:`recovery_swing` is that test in double support: when xi lies ``margin`` beyond
both feet's support and the DCM error exceeds ``min_error`` (a push, not the sway), or a
foot is beyond ``reach`` of the hips, it names the foot that steps, chosen so that no leg
crosses the other: beyond the support sideways, the foot on the capture point's side
steps out; otherwise the foot the lateral capture point is not over steps
(:func:`lateral_stance`), so the single support does not fall toward its swing foot.
With ``step_reach`` the step is started only if it can land on the capture point
(:func:`one_step_capturable`, the 1-step capture region). The controller then starts that
single support (``PhaseLogic.update``'s ``request``); the swing lifts on a fresh (7.10)
clock for ``lift_time`` and comes down on the step timing's descent, its foothold placed
by :func:`~hybrid_walk.capture.foot_placement` on the DCM error predicted at touchdown.
In single support, ``outward_margin`` brings the swing foot down at once when the
capture point leaves the stance foot's outer edge (:func:`outward_excess`);
``reanchor_landed`` re-anchors the trunk reference to where a foot landed rather than
to where it was sent; ``leg_reach`` lowers the trunk so that every support leg reaches
its foot (:func:`reach_height`; measured, it gains nothing here).

Off by default (``RecoveryParams.enabled = False``): the walks are the thesis's or the
step adjustment's as before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid_walk.checks import require_nonnegative


@dataclass(frozen=True)
class RecoveryParams:
    """A step from double support when the capture point leaves the support; off by default.

    Needs ``controller.step_adjustment.enabled`` (the placement and the DCM error).
    """

    enabled: bool = False
    #: The capture point this far beyond the box of both feet's corners starts a step [m].
    margin: float = 0.02
    #: ... and the DCM error's norm above this [m] (a push: the nominal walks' |e| stays
    #: below 2.2 cm in single support, 3.7 cm at the start).
    min_error: float = 0.04
    #: Earliest such step after the last touchdown [s] (the landed foot takes the load).
    delay: float = 0.1
    #: The swing lifts under (7.10)'s g_z for this long before its descent [s].
    lift_time: float = 0.15
    #: A foot whose sole centre lies more than this behind or ahead of the trunk frame's
    #: origin (at the hips), along x, steps too [m] (:func:`overreach_swing`): after a long
    #: capture step the rear leg is at its reach (measured: 0.3 m behind at the 0.53 m
    #: trunk height, reach there ~0.215 m; it stands on its toe and the walk falls
    #: sideways 1 s later), a kinematic limit of the step rather than the LIPM's; None: off.
    reach: float | None = None
    #: Along x, the stance of a step is the foot the lateral capture point lies this far
    #: beyond the inner edge of [m] (:func:`lateral_stance`).
    lateral_margin: float = 0.0
    #: In single support, a capture point this far beyond the stance foot's outer edge
    #: (away from the swing foot) [m], with |e| > ``min_error``, ends the swing at once
    #: (no ``early_min_swing``): no step of the swing foot reaches it without crossing,
    #: so the swing foot comes down and the stance foot then steps out from double
    #: support; None: off (the step timing's own call).
    outward_margin: float | None = None
    #: Lower the trunk's height reference so that every support leg reaches its sole
    #: with its hip-to-ankle length shortened to this share [-] (:func:`reach_height`):
    #: a long capture step leaves the rear leg short of its foot at the nominal height
    #: (the leg's reach sqrt(l^2 - z^2) shrinks with the hip's height z; Koolen et al.
    #: 2012 bound the step by it), and the foot then stands on its toe; None: off.
    leg_reach: float | None = None
    #: With ``leg_reach`` (or ``controller.cross.leg_reach``, the same cap): the ground
    #: each support sole stands on, from the ground estimate at the sole ("estimate")
    #: or from the sole's own lowest corner ("corners": the foot is on the ground where
    #: it is loaded). On stairs the estimate's plane through both feet lies 2.5 cm above
    #: the lower tread under the trailing foot (a riser between them), so the cap let
    #: the trunk stay 0.5 m up and the trailing leg stretched straight, 0.26 m behind
    #: the trunk (forward up on MuJoCo); the sole's corners sit on the tread itself.
    leg_reach_ground: str = "estimate"
    #: With ``leg_reach`` (or ``controller.cross.leg_reach``): the cap's drop below the
    #: trunk's height reference is given back at most at this rate [m/s] (None: at
    #: once). When the stretched trailing leg lifts, the cap (on the stance leg alone)
    #: let go of a 4.5 cm drop in one tick on stairs up: the reference rose 4.5 cm at
    #: once and the stance leg's 1370 N push unloaded the foot (forward up on MuJoCo).
    #: The rise then follows as a rate-limited reference does (Kajita et al. 2003: the
    #: CoM height reference smooth).
    leg_reach_rate: float | None = None
    #: At a touchdown, the trunk reference is re-anchored by the shift of the foothold
    #: where the foot landed from its nominal (6.1), rather than by the shift it was sent
    #: to (``step_adjustment.reanchor_*``): a pushed swing landing fast may land short of
    #: its target, and the sway centred on the target then swings the trunk past the foot.
    reanchor_landed: bool = False
    #: One-step capturability of a requested step (Koolen et al. 2012, the 1-step
    #: capture region): with the centre of pressure held at the stance foot's point
    #: nearest the capture point, the capture point after ``step_time`` [s],
    #: p + (xi - p) e^(omega step_time), must lie within ``step_reach`` [m] of the stance
    #: foot's centre; else no step is started (the other foot cannot land there: a step
    #: out from a capture point beyond a foot already on it only hastens the fall).
    #: None: no test.
    step_reach: float | None = None
    step_time: float = 0.3
    #: The box of both feet's corners that ``margin`` counts from, shrunk by this much at
    #: its front and back (x) and at its sides (y) [m]: a step is started while the
    #: capture point is still over the feet, before it leaves them. Traced (``sim``,
    #: ``backward-hold``, 27.5 N s at 180 deg): a capture step that lands short leaves
    #: both feet on their heel edges, the CoP short of the rear edge, and the capture
    #: point diverges from 5 cm inside the box; when it leaves it one step no longer
    #: reaches it (``step_reach``) and no step is taken. 0: the box itself (as before).
    inset_x: float = 0.0
    inset_y: float = 0.0
    #: The stance of a requested step is the foot whose corners' x range holds the
    #: capture point when the other's does not (:func:`along_stance`; the lateral rule
    #: otherwise): after a short capture step the capture point lies over the landed rear
    #: foot along x and still over the front foot laterally, and the lateral rule's
    #: stance (the front foot) leaves no capturable step (``step_reach``). False: the
    #: lateral rule alone (as before).
    stance_along: bool = False

    def __post_init__(self) -> None:
        require_nonnegative(
            self,
            "recovery",
            (
                "margin",
                "min_error",
                "delay",
                "lift_time",
                "lateral_margin",
                "step_time",
                "inset_x",
                "inset_y",
            ),
        )
        if self.leg_reach_ground not in ("estimate", "corners"):
            raise ValueError(
                "recovery.leg_reach_ground must be 'estimate' or 'corners', "
                f"got {self.leg_reach_ground!r}"
            )
        for name in ("reach", "outward_margin", "leg_reach", "step_reach", "leg_reach_rate"):
            if getattr(self, name) is not None:
                require_nonnegative(self, "recovery", (name,))


def signed_excess(x: float, values: np.ndarray | list[float], margin: float = 0.0) -> float:
    """Signed excess [m] of x beyond the interval of ``values`` widened by ``margin``.

    0 inside [min - margin, max + margin]; x - (max + margin) above it (> 0);
    x - (min - margin) below it (< 0). A negative margin counts from inside the edges.
    """
    edges = values if isinstance(values, list) else np.asarray(values, dtype=float).tolist()
    high, low = max(edges) + margin, min(edges) - margin
    if x > high:
        return x - high
    if x < low:
        return x - low
    return 0.0


def box_excess(
    xi: np.ndarray, corners: np.ndarray, inset: tuple[float, float] = (0.0, 0.0)
) -> tuple[float, float]:
    """Signed excess (dx, dy) [m] of the point xi (x, y) beyond the box of the corners (M, >= 2).

    Per axis (:func:`signed_excess`): 0 inside [lo, hi]; xi - hi above it; xi - lo below it;
    the box shrunk by ``inset`` (x, y) [m] on each side first (not past its centre).
    """
    excess = []
    for axis in (0, 1):
        values = corners[:, axis].tolist()  # (min, max on floats: the arrays' own values)
        if inset[axis] > 0.0:
            lo, hi = min(values), max(values)
            cut = min(inset[axis], 0.5 * (hi - lo))
            values = [lo + cut, hi - cut]
        excess.append(signed_excess(float(xi[axis]), values))
    return excess[0], excess[1]


def feet_x(corners: np.ndarray) -> tuple[float, float]:
    """The mean x [m] of each foot's 4 corners (``corners`` (8, >= 1), right then left).

    On floats, as numpy's mean of 4 computes it (summed in order, then divided by 4).
    """
    r1, r2, r3, r4, l1, l2, l3, l4 = corners[:, 0].tolist()
    return (((r1 + r2) + r3) + r4) / 4, (((l1 + l2) + l3) + l4) / 4


def along_stance(xi_x: float, corners: np.ndarray) -> str | None:
    """The foot ('r', 'l') whose corners' x range alone holds xi_x [m], or None.

    ``corners`` (8, >= 1) right then left; None when both feet's ranges hold xi_x or
    neither does. The CoP can then hold xi along x under that foot alone (the 0-step
    capture region of its support, Koolen et al. 2012).
    """
    x = corners[:, 0].tolist()  # (min, max on floats: the arrays' own values)
    right = min(x[0:4]) <= xi_x <= max(x[0:4])
    left = min(x[4:8]) <= xi_x <= max(x[4:8])
    if right == left:
        return None
    return "r" if right else "l"


def lateral_stance(xi_y: float, corners: np.ndarray, margin: float) -> str | None:
    """The foot ('r', 'l') that can stand alone for the lateral capture point xi_y [m], or None.

    The left once xi_y lies ``margin`` [m] beyond its inner edge (the smallest y of its
    corners, ``corners`` (8, >= 2) right then left), the right once below its inner edge
    (the largest y of its corners) by ``margin``: the LIPM's lateral motion is then
    captured over that foot (its capture point inside or beyond its inner edge), as the
    thesis's sway starts single support from the trunk's y (Appendix B).
    """
    if xi_y > min(corners[4:8, 1].tolist()) + margin:
        return "l"
    if xi_y < max(corners[0:4, 1].tolist()) - margin:
        return "r"
    return None


def recovery_swing(
    xi: np.ndarray,
    error: np.ndarray,
    corners: np.ndarray,
    params: RecoveryParams,
    trunk_x: float | None = None,
    omega: float = 0.0,
) -> str | None:
    """The foot ('r' or 'l') that must step from double support now, or None.

    Args:
        xi: capture point (x, y), world [m].
        error: DCM error (x, y) [m] (:func:`~hybrid_walk.capture.dcm_error`).
        corners: the 8 corners (right 1..4, left 1..4), world, (8, >= 2) [m].
        params: :class:`RecoveryParams`.
        trunk_x: the trunk frame's x [m], for ``reach`` (:func:`overreach_swing`).
        omega: the LIPM's omega [rad/s], for ``step_reach`` (:func:`one_step_capturable`).

    A step is needed when xi lies more than ``margin`` beyond the box of all 8 corners
    (shrunk by ``inset_x``, ``inset_y``: :func:`box_excess`) and |error| > ``min_error``
    (N-step capturability: not 0-step capturable), or a foot is beyond ``reach``. Beyond
    the box sideways: the foot on xi's side steps out at once (no step of the other foot
    can reach xi without crossing). Otherwise the foot that stands is the one whose x
    range alone holds xi (:func:`along_stance`, with ``stance_along``), else the one the
    lateral capture point is over (:func:`lateral_stance`, ``lateral_margin``), and the
    other steps, so the single support does not fall toward the swing foot; None until
    xi is over one (the sway or the push brings it), and None while the foot beyond
    reach would be the stance.
    """
    dx, dy = box_excess(xi, corners, (params.inset_x, params.inset_y))
    outside = (
        math.hypot(dx, dy) > params.margin
        and math.hypot(float(error[0]), float(error[1])) > params.min_error
    )
    if outside and dy != 0.0:
        swing = "l" if dy > 0.0 else "r"
        return swing if _capturable(xi, corners, swing, params, omega) else None
    far = None
    if trunk_x is not None:
        far = overreach_swing(trunk_x, feet_x(corners), params)
    if not outside and far is None:
        return None
    stance = along_stance(float(xi[0]), corners) if params.stance_along else None
    if stance is None:
        stance = lateral_stance(float(xi[1]), corners, params.lateral_margin)
    if stance is None or stance == far:
        return None
    swing = "r" if stance == "l" else "l"
    return swing if _capturable(xi, corners, swing, params, omega) else None


def _capturable(
    xi: np.ndarray, corners: np.ndarray, swing: str, params: RecoveryParams, omega: float
) -> bool:
    """:func:`one_step_capturable` on the stance foot of ``swing`` (True with no ``step_reach``)."""
    if params.step_reach is None:
        return True
    stance = corners[4:8] if swing == "r" else corners[0:4]
    return one_step_capturable(xi, stance, omega, params.step_time, params.step_reach)


def one_step_capturable(
    xi: np.ndarray, stance: np.ndarray, omega: float, step_time: float, reach: float
) -> bool:
    """Whether a step of ``step_time`` [s] can land on the capture point (Koolen et al. 2012).

    The centre of pressure p held at the stance foot's point nearest xi (its corners'
    box, ``stance`` (4, >= 2)), the capture point at the touchdown is
    p + (xi - p) e^(omega step_time) (xi_dot = omega (xi - p)); capturable when that lies
    within ``reach`` [m] of the stance foot's centre.
    """
    lo = stance[:, 0:2].min(axis=0)
    hi = stance[:, 0:2].max(axis=0)
    p = np.minimum(np.maximum(xi[0:2], lo), hi)
    landing = p + (xi[0:2] - p) * math.exp(omega * step_time)
    centre = stance[:, 0:2].mean(axis=0)
    return float(np.hypot(*(landing - centre))) <= reach


def overreach_swing(
    trunk_x: float, sole_x: tuple[float, float], params: RecoveryParams
) -> str | None:
    """The foot ('r' or 'l') beyond ``reach`` along x from the trunk [m], the farther one; or None.

    Args:
        trunk_x: the trunk frame's x (at the hips), world [m].
        sole_x: the right and the left sole centre's x, world [m].
        params: :class:`RecoveryParams` (``reach`` None: never).
    """
    if params.reach is None:
        return None
    right, left = abs(trunk_x - sole_x[0]), abs(trunk_x - sole_x[1])
    if max(right, left) <= params.reach:
        return None
    return "r" if right >= left else "l"


def outward_excess(xi_y: float, stance_corners: np.ndarray, swing: str) -> float:
    """How far the lateral capture point xi_y lies beyond the stance foot's outer edge [m].

    ``stance_corners`` (4, >= 2): the stance foot's; ``swing``: the swing foot ('r', 'l').
    The outer edge is the one away from the swing foot: the left foot's largest y when
    the right swings, the right foot's smallest y when the left swings; <= 0 inside.
    """
    edges = stance_corners[:, 1].tolist()
    return xi_y - max(edges) if swing == "r" else min(edges) - xi_y


def reach_height(hip: np.ndarray, sole: np.ndarray, leg: float, ankle: float) -> float:
    """The highest hip z [m] at which a leg of hip-to-ankle length ``leg`` [m] reaches its sole.

    The ankle lies ``ankle`` [m] above the (level) sole point ``sole`` (3,), world; the hip
    at ``hip`` (3,) (its x, y): z = z_sole + ankle + sqrt(leg^2 - d^2), d the hip's
    horizontal distance from the ankle; at d >= leg, the ankle's height.
    """
    d2 = float((hip[0] - sole[0]) ** 2 + (hip[1] - sole[1]) ** 2)
    return float(sole[2]) + ankle + math.sqrt(max(leg * leg - d2, 0.0))
