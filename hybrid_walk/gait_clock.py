"""A reference clock that waits for the gait: the trunk reference's time held while a swing is late.

Appendix B's trunk reference is a function of time (x = v t, y = -A sin(2 pi t / T)), and
the phase logic follows the trunk: a single support ends when the trunk is back inside
the stance foot's edge and the swing foot is down. When a swing takes longer than the
clock allows (on stairs: the foot lifted over a riser, or stopped short of it), the
reference moves on regardless: its sway carries the trunk back over the stance foot's
inner edge and on toward a foot still in the air, its ramp past the stance toe, and the
robot falls.

Here the reference is evaluated at reference times, phase variables, instead of t: the
sway's s_y and the ramp's s_x, with ds/dt = 1 (the thesis's clock) except while they
wait, ds/dt = ``rate`` (0: held). They wait only while the swing foot is in the air (its
corners' normal forces below ``contact_force``) in a single support: the sway once the
reference time spent in that single support exceeds ``late_after`` (about the sway's
extreme, the trunk over the stance foot), the ramp with it (``ramp_waits_with_sway``) or
whenever the reference leads the stance sole's far end by more than ``max_lead``. The
reference's velocity is scaled by ds/dt and its acceleration by (ds/dt)^2 (ds/dt
piecewise constant), and it goes on from where it was once the foot touches. It is the
time-scaling of a trajectory by a phase variable that the gait's state advances, as in
Westervelt, Grizzle and Koditschek, "Hybrid zero dynamics of planar biped walkers", IEEE
TAC 48(1), 2003 (a monotonic function of the state in place of time indexes the
reference); here the phase variable is time, stopped by the event "swing foot not yet
down" (our rule, measured in benchmarks/stairs.py).

In double support the rules ``double_*`` make the clocks wait by the gait's events there:
the ramp past the leading toe (``double_max_lead``) or once a double support after a
step outlasts its nominal length (``double_ramp_after``: the reference kept over the
feet while a wide capture step keeps the sway from starting the next single support),
the sway after a time or while the capture point is held behind the new stance foot.

Off by default (``controller.gait_clock.enabled = False``): s = t, bit for bit; and with
it on, s stays t exactly (the lag is 0.0) until the first late swing.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from hybrid_walk.checks import require_nonnegative
from hybrid_walk.references import TrunkTarget


@dataclass(frozen=True)
class GaitClockParams:
    """The reference clock that waits for a late swing (``controller.gait_clock.*``)."""

    enabled: bool = False
    #: The sway's clock: reference time into a single support after which a swing foot
    #: still in the air is late [s]. 0.55 s is about the sway's extreme (the trunk over
    #: the stance foot); the flat walks' feet touch 0.8-1.0 s (forward-hold) and 1.0-1.2 s
    #: (backward-hold) after the single support begins (it lasts 1.2-1.3 s), so there the
    #: sway waits 0.3-0.6 s a step; 1.25 s would leave the flat walks alone, but by then
    #: the trunk is back at the stance foot's inner edge, too late to wait there.
    late_after: float = 0.55
    #: The ramp's clock: the trunk reference may lead the stance sole's far end (its toe
    #: walking forward, its heel backward) by this much in the walking direction while the
    #: swing foot is in the air [m]; beyond, the ramp waits. The flat walks' references
    #: stay 0.5 cm (forward-hold) and 4.3 cm (backward-hold) short of it.
    max_lead: float = 0.01
    #: The ramp waits whenever the sway does (a single phase variable for a late swing);
    #: False: only on ``max_lead`` (walking backward, the ramp running on through the
    #: sway's wait carries the trunk past the stance heel: backward-hold falls at 5.2 s).
    ramp_waits_with_sway: bool = True
    #: The ramp's clock in double support: the ramp waits while the trunk reference leads
    #: the leading sole's far end (the most advanced foot's toe walking forward, its heel
    #: backward) by more than this [m]. On stairs a swing stopped short of a riser
    #: (:mod:`hybrid_walk.edges`) leaves both feet behind the clock's footholds, and the
    #: reference ran on past both toes in the double support before the crossing: the
    #: centre of mass left the support polygon (the reference kept over the support, as
    #: ZMP/CoM references are, Kajita et al., ICRA 2003). None (default): the ramp runs
    #: in double support.
    double_max_lead: float | None = None
    #: The sway's clock in double support: reference time into a double support after
    #: which the sway waits for the single support to begin [s]. A double support held
    #: on by the phase logic (``phase.support_x_margin``: the capture point not yet over
    #: the new stance foot) let the sway run through its extreme and back: on 5 x 5 cm
    #: stairs down the single support then began with the sway already returning toward
    #: the swing foot, and the trunk fell that way (forward down on sim, with
    #: ``edges.down_edges`` and ``down_edge_at = far``, at 17.3 s; 40 s with it). It costs
    #: the walks up (forward up on sim with ``STAIRS_WAIT``: 30.8 -> 12.6 s; not traced),
    #: so it is in no dict. The flat walks' double supports last 0.8 s. It is
    #: the same phase-variable rule as ``late_after`` (Westervelt et al. 2003, above): the
    #: sway indexed by the gait's event, here the start of the single support. None
    #: (default): the sway runs in double support.
    double_late_after: float | None = None
    #: The sway's clock in double support waits while the phase logic holds the double
    #: support for the capture point along the walk (``phase.support_x_margin``: the
    #: trunk's y past the new stance foot's inner edge, the capture point not yet past its
    #: heel), from the sway's extreme over that foot on: the trunk is held over the foot
    #: until the ramp brings the CoM onto it. On 5 x 5 cm stairs up the stride over a
    #: riser (0.29 m) left the capture point 9 cm behind the upper foot's heel at its
    #: touchdown; the sway ran on through its extreme over that foot and back, and a step
    #: was called with the capture point still 1.8 cm behind the heel (forward up on
    #: MuJoCo fell backward at 14.6 s); held at the inner edge instead, the single support
    #: began with no sway velocity and the CoM 1.2 cm inside the edge, and the trunk fell
    #: toward the swing foot. The single support that follows starts with the sway at its
    #: extreme, where ``late_after`` would hold it: its swing is late at once (else the
    #: sway resumed as the swing began and carried the trunk back over the inner edge with
    #: the foot still in the air over the riser). The same phase-variable rule as
    #: ``late_after`` (Westervelt et al. 2003): the sway indexed by the gait's event (the
    #: capture point over the stance foot, Pratt et al. 2006), not by time as
    #: ``double_late_after``. False (default): the sway runs.
    double_wait_x: bool = False
    #: The ramp's clock in a long double support: wall time into a double support that
    #: follows a single support (not the walk's first, which stands ~2.4 s before the
    #: first step) after which the ramp waits until the next single support begins [s].
    #: Traced (``forward-hold`` on MuJoCo, pushed +x: single support 40 N s, double
    #: 37.5 N s): a capture step widened the stance to 0.22-0.29 m, the sway no longer
    #: carried the trunk past the far foot's inner edge, and the walk stood 2.3-3.3 s in
    #: double support while the ramp ran on 17-27 cm: the CoM went 5-9 cm past the
    #: leading ankle, the trailing foot was unloaded, pivoted on a corner and slid 6-13 cm
    #: inward, and the single support that began then fell forward (5.98 / 8.58 s). The
    #: reference of a double support is kept over the support polygon, as ZMP/CoM
    #: references are (Kajita et al., ICRA 2003), and the ramp indexed by the gait's event
    #: (the single support's start) once the double support outlasts its nominal 0.8 s,
    #: the phase-variable rule of ``late_after`` (Westervelt et al. 2003). None (default):
    #: the ramp runs in double support.
    double_ramp_after: float | None = None
    #: The waits in single support (``late_after``, ``max_lead``); False: the clocks wait
    #: only by the double-support rules (``double_*``), and a walk whose double supports
    #: stay short of them is the wall clock's, bit for bit.
    single_waits: bool = True
    #: The reference clocks' rate ds/dt while they wait [-], in [0, 1): 0 holds them.
    rate: float = 0.0
    #: A swing foot whose corners' normal forces have a norm above this has touched [N]
    #: (the soft landing rests it lightly before the trunk loads it: not the 10 N of
    #: Appendix B's touchdown, which would wait for a load that the wait keeps away).
    contact_force: float = 1.0

    def __post_init__(self) -> None:
        require_nonnegative(self, "gait_clock", ("late_after", "rate", "contact_force"))
        if self.double_max_lead is not None and not math.isfinite(self.double_max_lead):
            raise ValueError(
                f"gait_clock.double_max_lead must be finite or None, got {self.double_max_lead}"
            )
        if self.double_late_after is not None and not (
            math.isfinite(self.double_late_after) and self.double_late_after >= 0.0
        ):
            raise ValueError(
                "gait_clock.double_late_after must be finite and >= 0 or None, "
                f"got {self.double_late_after}"
            )
        if self.double_ramp_after is not None and not (
            math.isfinite(self.double_ramp_after) and self.double_ramp_after >= 0.0
        ):
            raise ValueError(
                "gait_clock.double_ramp_after must be finite and >= 0 or None, "
                f"got {self.double_ramp_after}"
            )
        if not math.isfinite(self.max_lead):
            raise ValueError(f"gait_clock.max_lead must be finite, got {self.max_lead}")
        if self.rate >= 1.0:
            raise ValueError(
                f"gait_clock.rate must be in [0, 1) (1 never waits: use enabled = false), "
                f"got {self.rate}"
            )


class GaitClock:
    """Two reference times, the ramp's s_x(t) and the sway's s_y(t): t minus their waits.

    Each tick: :meth:`advance` gives (s_x, s_y) from the rates of the last interval; the
    controller evaluates the reference at them; :meth:`decide` sets the rates of the
    next interval from the phase, the swing foot's load and the reference's lead over
    the stance sole; :meth:`combined` scales the reference's rates by them.

    Args:
        params: :class:`GaitClockParams`.
    """

    def __init__(self, params: GaitClockParams | None = None) -> None:
        self.params = GaitClockParams() if params is None else params
        #: t - s_x, t - s_y [s]: the time each clock has waited so far (0.0 until it waits).
        self.lag_x = 0.0
        self.lag_y = 0.0
        #: ds/dt of each clock over the interval ahead [-].
        self.rate_x = 1.0
        self.rate_y = 1.0
        self._last_t: float | None = None
        self._single = False
        self._entry = 0.0  # the sway's reference time at the single support's start [s]
        self._double_entry = 0.0  # ... at the double support's start [s]
        self._double_start: float | None = None  # wall time a double support began [s]
        self._swing_start: float | None = None
        self._x_held = False  # the sway waited in this double support (``double_wait_x``)
        self._late_now = False  # this single support began after it: its swing late at once
        #: The waits of each clock, [start, end] in wall time [s].
        self.waits: dict[str, list[list[float]]] = {"x": [], "y": []}
        #: :meth:`decide` returns before its rules on a tick none of them can fire on while
        #: no wait runs: the rules' own result (False: every rule evaluated, as a reference).
        self.skip_quiet = True
        p = self.params
        self._double_quiet = p.double_max_lead is None and p.double_late_after is None

    @property
    def late(self) -> bool:
        """True while either clock waits."""
        return self.rate_x != 1.0 or self.rate_y != 1.0

    def advance(self, t: float) -> tuple[float, float]:
        """The reference times (s_x, s_y) at wall time t [s] (nondecreasing).

        Over the step from the last call each clock advanced at the rate :meth:`decide`
        set at its start, so s = t - lag with the lag piecewise linear, 0.0 until a wait.
        """
        if not math.isfinite(t):
            raise ValueError(f"gait clock: t must be finite, got {t}")
        if self._last_t is not None:
            if t < self._last_t:
                raise ValueError(f"gait clock: t went back from {self._last_t} to {t} s")
            h = t - self._last_t
            if self.rate_x != 1.0:
                self.lag_x += (1.0 - self.rate_x) * h
            if self.rate_y != 1.0:
                self.lag_y += (1.0 - self.rate_y) * h
        self._last_t = t
        return t - self.lag_x, t - self.lag_y

    def decide(
        self,
        t: float,
        single: bool,
        swing_load: float,
        lead: float,
        swing_start: float | None = None,
        x_held: bool = False,
    ) -> None:
        """Set the clocks' rates for the interval after t [s].

        Args:
            t: wall time [s] of the last :meth:`advance`.
            single: the gait is in single support (the phase of the last tick).
            swing_load: norm of the swing foot's corner normal forces [N] (0 in double).
            lead: how far the trunk reference at s_x leads the stance sole's far end in
                the walking direction [m]; in double support the leading sole's (read
                only with ``double_max_lead``).
            swing_start: the current single support's start [s] (the phase logic's): a
                new one restarts the lateness count also without a double support between.
            x_held: the phase logic holds the double support for the capture point and
                the sway is at or past its extreme over the held stance foot
                (:attr:`~hybrid_walk.phase.PhaseLogic.x_held`; read with ``double_wait_x``).
        """
        p = self.params
        s_y = t - self.lag_y
        if single and (not self._single or swing_start != self._swing_start):
            self._entry = s_y
            self._late_now, self._x_held = self._x_held, False
        if not single and self._single:
            self._double_entry = s_y
            self._double_start = t
        self._swing_start = swing_start
        self._single = single
        if (
            self.skip_quiet
            and self.rate_x == 1.0
            and self.rate_y == 1.0
            and self._quiet(t, single, x_held)
        ):
            return  # no wait runs and none can start: the rates stay 1, the waits as they are
        up = single and swing_load < p.contact_force and p.single_waits
        wait_y = up and (self._late_now or s_y - self._entry > p.late_after)
        if not single and p.double_late_after is not None:
            wait_y = s_y - self._double_entry > p.double_late_after
        if not single and p.double_wait_x and x_held:
            wait_y = self._x_held = True  # (the swing after it is late at once)
        wait_x = up and (lead > p.max_lead or (wait_y and p.ramp_waits_with_sway))
        if not single and p.double_max_lead is not None:
            wait_x = lead > p.double_max_lead
        if not single and p.double_ramp_after is not None and self._double_start is not None:
            wait_x = wait_x or t - self._double_start > p.double_ramp_after
        for axis, wait, rate in (("x", wait_x, self.rate_x), ("y", wait_y, self.rate_y)):
            waits = self.waits[axis]
            if wait and rate == 1.0:
                waits.append([t, t])
            elif rate != 1.0 and waits:
                waits[-1][1] = t
        self.rate_x = p.rate if wait_x else 1.0
        self.rate_y = p.rate if wait_y else 1.0

    def _quiet(self, t: float, single: bool, x_held: bool) -> bool:
        """True if no rule of :meth:`decide` can start a wait at t (its state already kept).

        In single support only ``late_after`` and ``max_lead`` can (with ``single_waits``);
        in double support only the ``double_*`` rules: ``double_ramp_after`` not before that
        long into a double support after a single one, ``double_wait_x`` only while held.
        """
        p = self.params
        if single:
            return not p.single_waits
        if not self._double_quiet or (p.double_wait_x and x_held):
            return False
        ramp, start = p.double_ramp_after, self._double_start
        return ramp is None or start is None or not t - start > ramp

    def combined(self, at_x: TrunkTarget, at_y: TrunkTarget | None) -> TrunkTarget:
        """The reference: x, z and attitude from s_x, y from s_y; rates times ds/dt.

        Velocities scale by ds/dt, accelerations by (ds/dt)^2 (ds/dt piecewise constant).
        ``at_y`` None: s_y = s_x, the same target. Unchanged (the same object) while
        neither clock waits.
        """
        if at_y is None and not self.late:
            return at_x
        rx, ry = self.rate_x, self.rate_y
        position = np.array(at_x.position, dtype=float)
        velocity = np.array(at_x.velocity, dtype=float)
        acceleration = np.array(at_x.acceleration, dtype=float)
        y = at_x if at_y is None else at_y
        position[1] = y.position[1]
        velocity[0] *= rx
        velocity[1] = ry * y.velocity[1]
        velocity[2] *= rx
        acceleration[0] *= rx * rx
        acceleration[1] = ry * ry * y.acceleration[1]
        acceleration[2] *= rx * rx
        return dataclasses.replace(
            at_x,
            position=position,
            velocity=velocity,
            acceleration=acceleration,
            angular_velocity=rx * np.asarray(at_x.angular_velocity),
            angular_acceleration=rx * rx * np.asarray(at_x.angular_acceleration),
        )
