"""Support-phase logic of Appendix B (``controller.m``): double, right and left support."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np


class Phase(IntEnum):
    """Support phase; the values are the run log's ``phase`` codes."""

    DOUBLE = 0
    RIGHT = 1  # right foot supports, left foot swings
    LEFT = 2  # left foot supports, right foot swings


AFTER_CROSSING = ("control", "hold")

SWING_SIDE = {Phase.RIGHT: "l", Phase.LEFT: "r"}
STANCE_SIDE = {Phase.RIGHT: "r", Phase.LEFT: "l"}


@dataclass(frozen=True)
class PhaseParams:
    """Thresholds of Appendix B and the switchable changes to it."""

    margin: float = 0.01  # trunk y beyond a foot's inner edge that starts single support [m]
    touchdown_force: float = 10.0  # norm of the swing foot's normal forces ending it [N]
    #: Change: a touchdown counts only once the swing foot has been off the ground
    #: (all its normal forces below ``touchdown_force``) in this swing. The thesis
    #: (False) accepts a foot that never lifted, which lets the feet shuffle.
    require_liftoff: bool = False
    #: Reading of Appendix B between the trunk crossing back over the stance foot's inner
    #: edge and the touchdown: "control" keeps the single-support control running (the
    #: default, our reading); "hold" computes no new torque and holds the last one, as
    #: the listing does (its branch calls no control routine).
    after_crossing: str = "control"
    #: Change (issue 12, stairs): a single support starts only once the capture point
    #: xi_x = c_x + c_x-dot / omega lies at least this far [m] beyond the new stance
    #: foot's rear edge along the walk (its heel corners walking forward, its toe ones
    #: backward): the trailing leg does not lift while the CoM is still behind the foot
    #: it would stand on (5 x 5 cm stairs up: the foot landed on the second tread 7 cm
    #: ahead of the trunk, the trailing leg lifted with the capture point 0.4 cm behind
    #: the new heel and the trunk fell backward). The capture point must lie within the
    #: support for a single support to be balanced without a step (Pratt et al.,
    #: "Capture point: a step toward humanoid push recovery", Humanoids 2006), as the
    #: phase machines of stair-climbing walkers wait for the weight over the upper foot
    #: before lifting the lower one. None (default): Appendix B's y condition alone.
    support_x_margin: float | None = None
    #: With ``support_x_margin``: a single support requested from double support
    #: (``update``'s ``request``, :mod:`hybrid_walk.recovery`) also waits for it (the
    #: request is dropped while the capture point is behind the requested stance foot:
    #: on stairs up a recovery step lifted the trailing foot with the capture point 2.7 cm
    #: behind the upper foot's heel, and the trunk fell backward). False (default): a
    #: request starts its single support at once.
    support_x_requests: bool = False
    #: With ``support_x_margin``: nor while the capture point lies more than this [m]
    #: beyond the stance foot's front edge along the walk (its toe corners walking
    #: forward): the trailing foot is not taken as the stance foot once the CoM has gone
    #: on past it (stairs up: after a double support that let the CoM onto the upper
    #: foot, the sway toward the lower one started its support with the capture point
    #: 12.7 cm past its toe, and the trunk fell forward). The flat walks start a single
    #: support with the CoM at the stance toe. None (default): no front bound.
    support_x_reach: float | None = None

    def __post_init__(self) -> None:
        for name in ("support_x_margin", "support_x_reach"):
            value = getattr(self, name)
            if value is not None and not math.isfinite(value):
                raise ValueError(f"phase.{name} must be finite, got {value}")
        if self.support_x_margin is None:  # (both read only with it: they would do nothing)
            if self.support_x_reach is not None:
                raise ValueError("phase.support_x_reach needs phase.support_x_margin")
            if self.support_x_requests:
                raise ValueError("phase.support_x_requests needs phase.support_x_margin")
        if self.after_crossing not in AFTER_CROSSING:
            raise ValueError(
                f"after_crossing must be one of {AFTER_CROSSING}, got {self.after_crossing!r}"
            )


class PhaseLogic:
    """Appendix B's phase selection with its latches ``trigger_1``, ``trigger_2``.

    Right support starts when the trunk's y passes 1 cm beyond the right foot's inner
    edge (the largest y of its corners) and holds, latched, until the trunk is back
    inside that edge and the left foot's corner forces exceed 10 N; left support
    likewise. ``rs_time``/``ls_time`` are set on entering right/left support, as the
    listing does (:attr:`swing_start`); :attr:`last_touchdown` is the end of the last
    single support, the text's reading of max(t_r, t_l) in (7.6), (7.10). The swing laws
    choose between them (``gz_clock``). :attr:`holding` is true where the listing computes
    no control at all (trunk back, no touchdown yet): the controller then either keeps the
    single-support control running or holds the last torque (``after_crossing``).
    """

    def __init__(self, params: PhaseParams = PhaseParams()) -> None:
        self.params = params
        self.phase = Phase.DOUBLE
        self.trigger_1 = False  # latched right support
        self.trigger_2 = False  # latched left support
        self.rs_time = 0.0
        self.ls_time = 0.0
        self.touchdowns: list[tuple[float, str]] = []
        self.holding = False  # trunk back inside the stance edge, swing foot not down yet
        self._lifted = False
        #: A single support ended early (``accept_touchdown``) is not entered again until
        #: the trunk has come back inside that foot's edge.
        self._ended_early: Phase | None = None
        #: True while the current single support was requested (``update``'s ``request``,
        #: :mod:`hybrid_walk.recovery`): its touchdown then counts only after a liftoff.
        self.requested = False
        #: A phase held whatever the trunk's y and the feet's order in y (a crossed step,
        #: :mod:`hybrid_walk.cross_step`): a single support until its touchdown, or the
        #: double support after the crossed step's until the controller clears it; None:
        #: Appendix B's.
        self.keep: Phase | None = None
        #: The single support the last :meth:`update` kept from starting, in double
        #: support, for the capture point behind its stance foot (``support_x_margin``:
        #: the trunk's y would have started it); None: none held.
        self.x_held: Phase | None = None

    def allow(self, phase: Phase) -> None:
        """Let ``phase``, ended early before, be entered again now (a requested crossed step)."""
        if self._ended_early == phase:
            self._ended_early = None

    @property
    def swing_start(self) -> float:
        """Entry into the current single support: the listing's max(t_r, t_l) [s]."""
        return max(self.rs_time, self.ls_time)

    @property
    def last_touchdown(self) -> float:
        """End of the last single support (the text's max(t_r, t_l)), 0 before any [s]."""
        return self.touchdowns[-1][0] if self.touchdowns else 0.0

    @property
    def first_step_done(self) -> bool:
        """rho_1 of (7.3)."""
        return bool(self.touchdowns)

    def update(
        self,
        t: float,
        trunk_y: float,
        corner_y: np.ndarray,
        normal_forces: np.ndarray,
        accept_touchdown: bool = False,
        request: Phase | None = None,
        along: tuple[float, np.ndarray, float] | None = None,
    ) -> Phase:
        """Phase at t from the trunk's y, the corners' y (8, right then left) [m] and forces [N].

        ``normal_forces`` are the 8 corners' sensed normal forces, right 1..4 then left 1..4.
        ``accept_touchdown`` (step timing, :mod:`hybrid_walk.capture`): a touchdown ends
        the single support without the trunk back inside the stance foot's edge.
        ``request`` (a step from double support, :mod:`hybrid_walk.recovery`): in double
        support, that single support starts now, latched, whatever the trunk's y (before
        the sway's: a capture point beyond the feet sideways needs the foot on its side to
        step); its touchdown counts once the swing foot has lifted. None: the thesis's.
        ``along`` (with ``support_x_margin``): the capture point's x [m], the 8 corners'
        x [m] and the walking direction (+1 / -1); a single support not yet latched
        starts only with the capture point ``support_x_margin`` beyond the stance foot's
        rear edge. None: no x condition.
        """
        p = self.params
        right_edge = max(corner_y[0:4].tolist())  # (lists: half the cost of ndarray.max here)
        left_edge = min(corner_y[4:8].tolist())
        right, left = normal_forces[0:4], normal_forces[4:8]
        right_load = math.sqrt(right @ right)
        left_load = math.sqrt(left @ left)
        self.holding = False
        in_right = self.trigger_1 or trunk_y < right_edge - p.margin
        in_left = self.trigger_2 or trunk_y > left_edge + p.margin
        if self._ended_early == Phase.RIGHT:
            in_right = False  # (trigger_1 is off) until the trunk is back inside
            if trunk_y > right_edge:
                self._ended_early = None
        elif self._ended_early == Phase.LEFT:
            in_left = False
            if trunk_y < left_edge:
                self._ended_early = None
        if along is not None and p.support_x_margin is not None:
            xi_x, corner_x, direction = along
            held = None
            if not self.trigger_1 and not self._ahead_of(xi_x, corner_x[0:4], direction):
                held = Phase.RIGHT if in_right else None
                in_right = False  # the CoM still behind the right foot: no lift of the left
            if not self.trigger_2 and not self._ahead_of(xi_x, corner_x[4:8], direction):
                held = Phase.LEFT if in_left and held is None else held
                in_left = False
            self.x_held = held if self.phase == Phase.DOUBLE else None
            if p.support_x_requests and request in (Phase.RIGHT, Phase.LEFT):
                foot = corner_x[0:4] if request == Phase.RIGHT else corner_x[4:8]
                if not self._ahead_of(xi_x, foot, direction):
                    request = None  # the capture point is not over the requested stance foot
        keeping = self.keep is not None and self.phase == self.keep
        if keeping:  # a crossing swing: its touchdown counts only as accept_touchdown's
            in_right, in_left = self.keep == Phase.RIGHT, self.keep == Phase.LEFT
            request = None
        if self.phase == Phase.DOUBLE and request in (Phase.RIGHT, Phase.LEFT):
            in_right, in_left = request == Phase.RIGHT, request == Phase.LEFT
            self._enter(request, t)
            self.requested = True
        if not in_right and not in_left:
            self._enter(Phase.DOUBLE, t)
        elif in_right:
            back = trunk_y > right_edge and not keeping
            self._single(t, Phase.RIGHT, back, left_load, accept_touchdown)
        else:
            back = trunk_y < left_edge and not keeping
            self._single(t, Phase.LEFT, back, right_load, accept_touchdown)
        return self.phase

    def _ahead_of(self, xi_x: float, corner_x: np.ndarray, direction: float) -> bool:
        """True if xi_x lies over the foot along the walk (``support_x_margin``, ``_reach``).

        At least ``support_x_margin`` past its rear edge and, with ``support_x_reach``,
        at most that far past its front edge.
        """
        p = self.params
        lo, hi = min(corner_x.tolist()), max(corner_x.tolist())
        rear, front = (lo, hi) if direction >= 0.0 else (hi, lo)
        assert p.support_x_margin is not None
        if direction * (xi_x - rear) < p.support_x_margin:
            return False
        return p.support_x_reach is None or direction * (xi_x - front) <= p.support_x_reach

    def _single(
        self, t: float, phase: Phase, trunk_back: bool, swing_load: float, early: bool = False
    ) -> None:
        if self.phase != phase:
            self._enter(phase, t)
        if swing_load < self.params.touchdown_force:
            self._lifted = True
        touched = swing_load > self.params.touchdown_force
        lifted = self._lifted or not (self.params.require_liftoff or self.requested)
        if (trunk_back or early) and touched and lifted:
            if not trunk_back:
                self._ended_early = phase
            self.touchdowns.append((t, SWING_SIDE[phase]))
            if phase == Phase.RIGHT:
                self.trigger_1 = False
            else:
                self.trigger_2 = False
            self._enter(Phase.DOUBLE, t)
            return
        self.holding = trunk_back
        if phase == Phase.RIGHT:
            self.trigger_1 = True
        else:
            self.trigger_2 = True

    def _enter(self, phase: Phase, t: float) -> None:
        if phase == self.phase:
            return
        if phase == Phase.RIGHT:
            self.rs_time = t
        elif phase == Phase.LEFT:
            self.ls_time = t
        self._lifted = False
        self.requested = False
        self.phase = phase
