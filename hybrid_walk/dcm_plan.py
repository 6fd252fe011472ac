"""A DCM trunk reference over the actual footholds after a capture step (issue 12; off by default).

The linear inverted pendulum (LIPM) of constant height z_c, c_ddot = omega^2 (c - p),
omega = sqrt(g / z_c), splits into the divergent component of motion (DCM)
xi = c + c_dot / omega, xi_dot = omega (xi - p), and the CoM's stable first-order lag
c_dot = omega (xi - c) (Englsberger, Ott, Albu-Schaeffer, "Three-dimensional bipedal
walking control based on divergent component of motion", IEEE T-RO 31(2), 2015;
Englsberger et al., "Bipedal walking control based on capture point dynamics", IROS
2011). With a constant virtual repellent point (VRP) p_k over a step of duration T_k,
the step's DCM runs xi(tau) = p_k + exp(omega tau) (xi_ini,k - p_k), and the plan is the
backward recursion from the last planned foothold, the DCM at rest on it (T-RO 2015's
end-of-step and initial DCMs):

    xi_eos,N-1 = p_N-1,   xi_ini,k = p_k + exp(-omega T_k) (xi_eos,k - p_k),
    xi_eos,k-1 = xi_ini,k.

:func:`dcm_recursion` is that recursion; :class:`DcmTrajectory` the plan with its CoM
integrated in closed form from c_dot = omega (xi - c) (each step c = p + A e^(omega tau)
+ B e^(-omega tau), A = (xi_ini - p) / 2), its acceleration c_ddot = omega^2 (c - p).

The trunk reference of the walks (Appendix B's ramp and sinusoid, :mod:`references`)
is itself a LIPM trajectory: its lateral sinusoid is the response to a sinusoidal VRP of
amplitude A (1 + (2 pi / T)^2 / omega^2), 11 cm for the 9.5 cm sway, over the nominal
footholds. The LIPM is linear, so the reference over the ACTUAL footholds is that
reference plus the LIPM response to the footholds' deviations from the nominal ones,
constant over each support: :class:`DcmReference` plans exactly that deviation. After a
touchdown it plans the supports of the next ``steps`` half-periods of the sway (the
support on each foot from one zero crossing of the sway to the next, where the nominal
VRP crosses between the feet): the foot that has not stepped yet where it stands, the
landed foot where it landed (along x too from the touchdown, ``along_touchdown``), every
later foothold the gait's nominal one with the reference's offset after the touchdown
(the re-anchoring of :mod:`capture`, which then acts through the plan instead of as a
jump of the reference). The supports' times are re-anchored to the touchdown as the
footholds are (``retime``): the sway's clock moves so that it crosses toward the landed
foot as in the nominal walk, 0.33 s after the touchdown, and the gait goes on from the
step that was taken rather than from the clock's. The plan's CoM starts at the measured
trunk (``start``), its DCM the recursion's; the deviation's DCM comes to rest on the
offset's change, its CoM follows within a few 1 / omega; a quintic blend over
``handback_time`` then hands back to the offset reference with position, velocity and
acceleration continuous. The trunk frame stands for the CoM, as in (4.10) and the step
adjuster's DCM error.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from hybrid_walk.capture import lipm_omega
from hybrid_walk.checks import require_nonnegative
from hybrid_walk.references import TrunkTarget

#: Which touchdowns start a plan (``DcmPlanParams.trigger``).
DCM_TRIGGERS = ("capture", "always")
#: Where a plan's CoM starts (``DcmPlanParams.start``).
DCM_STARTS = ("measured", "reference")


@dataclass(frozen=True)
class DcmPlanParams:
    """The DCM reference over the actual footholds (``controller.dcm_plan.*``); off by default."""

    enabled: bool = False
    #: "capture": a plan after a touchdown the step adjustment changed (a foothold shift,
    #: an early end, a recovery step); "always": after every touchdown.
    trigger: str = "capture"
    #: Supports planned after the touchdown (half-periods of the sway) [-], >= 2: the
    #: current one and the landed foot's, then nominal footholds.
    steps: int = 3
    #: z_c of omega = sqrt(g / z_c) [m]; 0: the measured CoM height at the touchdown.
    com_height: float = 0.0
    #: The blend back to the offset reference after the last planned support [s].
    handback_time: float = 0.5
    #: Along x (the walk), the landed foot's VRP from the touchdown on, not from its
    #: support's start on the sway's clock: in the double support after the touchdown the
    #: support polygon already holds both feet, and a push along the walk needs the CoP
    #: ahead at once. False: x on the sway's supports, as y. Measured (``ROBUST_DCM``,
    #: sim, 4 and 10 s after the push): False loses forward double 0 deg 40 N s (falls at
    #: 5.27 s) and at 10 s backward single 270 deg 45 (10.54 s), True loses at 10 s
    #: backward single 180 deg 32.5 (8.5 s: the step after the capture step lands 14 cm
    #: short of its foothold; on MuJoCo at 10.30 s), False holds MuJoCo's 16 cells at 10 s.
    along_touchdown: bool = True
    #: The supports' times re-anchored to the touchdown as the footholds are to where it
    #: landed, when the sway heads away from the landed foot at the touchdown (a step
    #: before the standing foot's sway peak, T / 4 before the crossing, or after the
    #: landed one's: the trunk would go back over the standing foot and the landed foot
    #: lift again): the sway's clock (its y only; the ramp's x keeps t) moved so that its
    #: zero crossing toward the landed foot comes ``touchdown_lead`` after the touchdown,
    #: as in the nominal walk, the nearest such crossing (the clock moves by at most
    #: T / 2). A touchdown with the sway heading toward the landed foot keeps the clock.
    #: False: the sway's own clock always.
    retime: bool = True
    #: The nominal walk's time from a touchdown to the sway's zero crossing toward the
    #: landed foot [s] (``forward-hold``, ``backward-hold``: 0.33 s on both plants).
    touchdown_lead: float = 0.33
    #: Where the plan's CoM starts at the touchdown: "measured", the trunk's measured x, y
    #: (the plan from the measured state, as Englsberger et al. 2015 replan each step: a
    #: push has carried the trunk toward the capture step's foothold, and a reference
    #: starting where the old one was runs back over it at omega times the distance);
    #: "reference", the reference's (continuous).
    start: str = "measured"

    def __post_init__(self) -> None:
        require_nonnegative(self, "dcm_plan", ("com_height", "handback_time", "touchdown_lead"))
        if self.start not in DCM_STARTS:
            raise ValueError(f"dcm_plan.start must be one of {DCM_STARTS}, got {self.start!r}")
        if self.trigger not in DCM_TRIGGERS:
            raise ValueError(
                f"dcm_plan.trigger must be one of {DCM_TRIGGERS}, got {self.trigger!r}"
            )
        if isinstance(self.steps, bool) or not isinstance(self.steps, int) or self.steps < 2:
            raise ValueError(f"dcm_plan.steps must be an integer >= 2, got {self.steps!r}")


def _check_plan(vrps: np.ndarray, durations: np.ndarray, omega: float) -> None:
    """Raise ValueError naming what is wrong with a plan's VRPs, durations or omega."""
    if not (math.isfinite(omega) and omega > 0.0):
        raise ValueError(f"DCM plan: omega must be finite and > 0, got {omega}")
    if vrps.ndim != 2 or vrps.shape[0] == 0:
        raise ValueError(f"DCM plan: VRPs must be a non-empty (n, d) array, got {vrps.shape}")
    if durations.shape != (vrps.shape[0],):
        raise ValueError(
            f"DCM plan: {durations.shape} durations for {vrps.shape[0]} VRPs (one per step)"
        )
    if not np.all(np.isfinite(vrps)):
        raise ValueError("DCM plan: the VRPs must be finite")
    if not (np.all(np.isfinite(durations)) and np.all(durations >= 0.0)):
        raise ValueError(f"DCM plan: step durations must be finite and >= 0, got {durations}")


def dcm_recursion(
    vrps: np.ndarray, durations: np.ndarray, omega: float
) -> tuple[np.ndarray, np.ndarray]:
    """The DCM at the start and end of each step, (xi_ini, xi_eos), each (n, d) [m].

    Englsberger et al. 2015's backward recursion with a constant VRP p_k per step of
    duration T_k [s]: xi_eos of the last step is its VRP (the DCM at rest on the last
    foothold); xi_ini,k = p_k + exp(-omega T_k) (xi_eos,k - p_k); xi_eos,k-1 = xi_ini,k.

    Raises:
        ValueError: VRPs not (n, d) finite, durations not n finite values >= 0, or omega
            not finite and > 0.
    """
    vrps = np.asarray(vrps, dtype=float)
    durations = np.asarray(durations, dtype=float)
    _check_plan(vrps, durations, omega)
    n = vrps.shape[0]
    xi_ini, xi_eos = np.empty_like(vrps), np.empty_like(vrps)
    xi_eos[n - 1] = vrps[n - 1]
    for k in range(n - 1, -1, -1):
        if k < n - 1:
            xi_eos[k] = xi_ini[k + 1]
        xi_ini[k] = vrps[k] + math.exp(-omega * durations[k]) * (xi_eos[k] - vrps[k])
    return xi_ini, xi_eos


class DcmTrajectory:
    """The planned DCM and the CoM from c_dot = omega (xi - c), from t0 with c(t0) = c0.

    Args:
        t0: the plan's start [s].
        c0: the CoM at t0 (d,) [m].
        vrps: one constant VRP per step (n, d) [m].
        durations: the steps' durations (n,) [s]; after the last, the DCM rests on its VRP.
        omega: the LIPM's omega [rad/s].
    """

    def __init__(
        self, t0: float, c0: np.ndarray, vrps: np.ndarray, durations: np.ndarray, omega: float
    ) -> None:
        self.vrps = np.asarray(vrps, dtype=float)
        self.durations = np.asarray(durations, dtype=float)
        self.omega = float(omega)
        self.xi_ini, self.xi_eos = dcm_recursion(self.vrps, self.durations, self.omega)
        c0 = np.asarray(c0, dtype=float)
        if c0.shape != self.vrps.shape[1:] or not np.all(np.isfinite(c0)):
            raise ValueError(f"DCM plan: c0 must be finite of shape {self.vrps.shape[1:]}")
        if not math.isfinite(t0):
            raise ValueError(f"DCM plan: t0 must be finite, got {t0}")
        self.t0 = float(t0)
        #: Each step's start time [s] (n + 1: the last is the plan's end) and its CoM.
        self.starts = self.t0 + np.concatenate(([0.0], np.cumsum(self.durations)))
        self.c_starts = np.empty((len(self.durations) + 1, *c0.shape))
        self.c_starts[0] = c0
        for k, duration in enumerate(self.durations):
            self.c_starts[k + 1] = self._com(k, duration)[0]

    @property
    def end(self) -> float:
        """The end of the last planned step [s]."""
        return float(self.starts[-1])

    def _segment(self, t: float) -> tuple[int, float]:
        """The step index at t (n: after the last) and the time tau into it [s]."""
        k = int(np.searchsorted(self.starts, t, side="right")) - 1
        k = min(max(k, 0), len(self.durations))
        return k, max(t - float(self.starts[k]), 0.0)

    def _com(self, k: int, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """c, c_dot, c_ddot and xi at tau into step k (n: the rest after the last step)."""
        w = self.omega
        if k >= len(self.durations):  # the DCM at rest on the last VRP
            p = self.vrps[-1]
            a0 = np.zeros_like(p)
        else:
            p = self.vrps[k]
            a0 = 0.5 * (self.xi_ini[k] - p)  # A of c = p + A e^(w tau) + B e^(-w tau)
        a = a0 * math.exp(w * tau)
        xi = p + 2.0 * a
        b = self.c_starts[k] - p - a0
        decay = b * math.exp(-w * tau)
        c = p + a + decay
        c_dot = w * (a - decay)
        c_ddot = w * w * (a + decay)
        return c, c_dot, c_ddot, xi

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """c, c_dot, c_ddot and xi at t [s] (before t0: as at t0)."""
        k, tau = self._segment(t)
        return self._com(k, tau)


def quintic_blend(s: float) -> tuple[float, float, float]:
    """b(s) = 10 s^3 - 15 s^4 + 6 s^5 on [0, 1] with db/ds, d2b/ds2 (0 and 1 outside)."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    return (
        s**3 * (10.0 - 15.0 * s + 6.0 * s * s),
        30.0 * s * s * (1.0 - s) ** 2,
        60.0 * s * (1.0 - s) * (1.0 - 2.0 * s),
    )


def support_side(t: float, period: float) -> str:
    """The foot the sway y = y0 - A sin(2 pi t / T) leans on at t [s]: 'r' or 'l'.

    The half-period k = floor(2 t / T): even ('r', y below y0), odd ('l').
    """
    return "r" if math.floor(2.0 * t / period) % 2 == 0 else "l"


class DcmReference:
    """The correction of the offset reference's (x, y) by a DCM plan after touchdowns.

    The plan is of the deviation delta = reference - (nominal + offset before the
    touchdown); the correction added to (nominal + current offset) is delta - d_o, d_o
    the offset's change at the touchdown, blended to 0 over ``handback_time`` after the
    plan's last support.

    Args:
        params: :class:`DcmPlanParams`.
        reference: the nominal trunk reference, t -> :class:`TrunkTarget`, with the sway's
            ``period`` T [s] (its zero crossings end the supports).
        gravity: g [m/s^2].
    """

    def __init__(
        self, params: DcmPlanParams, reference: Callable[[float], TrunkTarget], gravity: float
    ) -> None:
        period = getattr(reference, "period", None)
        if period is None or not (math.isfinite(period) and period > 0.0):
            raise ValueError(
                f"dcm_plan needs a reference with a sway period > 0, got {type(reference).__name__}"
                f" with period {period}"
            )
        self.params = params
        self.reference = reference
        self.period = float(period)
        self.gravity = gravity
        self.plan: DcmTrajectory | None = None
        self.offset_change = np.zeros(2)  # d_o [m]
        #: The sway's clock's advance over t [s] (``retime``): its y is the reference's at
        #: t + advance.
        self.advance = 0.0
        #: Plans started: (t, landed side, VRP deviations (n, 2), durations (n,)).
        self.starts: list[tuple[float, str, np.ndarray, np.ndarray]] = []

    def omega(self, com_z: float) -> float:
        """The LIPM's omega = sqrt(g / z_c), z_c ``com_height`` or the CoM height ``com_z``."""
        z = self.params.com_height if self.params.com_height > 0.0 else com_z
        return lipm_omega(self.gravity, z)

    def correction(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The correction's (x, y) position, velocity, acceleration at t [s], or None (none)."""
        plan = self.plan
        if plan is None:
            return None
        h = self.params.handback_time
        s = (t - plan.end) / h if h > 0.0 else (1.0 if t >= plan.end else 0.0)
        if s >= 1.0:
            self.plan = None
            return None
        c, c_dot, c_ddot, _ = plan(t)
        e = c - self.offset_change
        b, db, ddb = quintic_blend(s)
        if b == 0.0:
            return e, c_dot, c_ddot
        db, ddb = db / h, ddb / (h * h)
        return (
            (1.0 - b) * e,
            (1.0 - b) * c_dot - db * e,
            (1.0 - b) * c_ddot - 2.0 * db * c_dot - ddb * e,
        )

    def with_sway(self, target: TrunkTarget, t: float) -> TrunkTarget:
        """``target`` (the reference at t [s]) with its y from the sway's clock, t + advance."""
        if self.advance == 0.0:
            return target
        at = self.reference(t + self.advance)
        position, velocity = target.position.copy(), target.velocity.copy()
        acceleration = target.acceleration.copy()
        position[1], velocity[1], acceleration[1] = (
            at.position[1],
            at.velocity[1],
            at.acceleration[1],
        )
        return replace(target, position=position, velocity=velocity, acceleration=acceleration)

    def retimed(self, t: float, landed: str) -> float:
        """The advance that puts the sway's crossing toward ``landed`` ``touchdown_lead`` after t.

        The crossings toward the right foot are at the sway's times 2 m (T / 2), toward
        the left at (2 m + 1) (T / 2); the nearest to t + advance + lead is taken.
        """
        half = 0.5 * self.period
        lead = self.params.touchdown_lead
        parity = 0 if landed == "r" else 1
        wanted = (t + self.advance + lead) / half
        m = 2 * round((wanted - parity) / 2.0) + parity
        return m * half - t - lead

    def apply(self, t: float, target: TrunkTarget) -> TrunkTarget:
        """``target`` with the correction at t [s] on its x, y (as it is without a plan)."""
        out = self.correction(t)
        if out is None:
            return target
        position, velocity = target.position.copy(), target.velocity.copy()
        acceleration = target.acceleration.copy()
        position[0:2] += out[0]
        velocity[0:2] += out[1]
        acceleration[0:2] += out[2]
        return replace(target, position=position, velocity=velocity, acceleration=acceleration)

    def start(
        self,
        t: float,
        landed: str,
        landed_deviation: np.ndarray,
        standing_deviation: np.ndarray,
        offset_change: np.ndarray,
        com_z: float,
        measured: np.ndarray | None = None,
        reference: np.ndarray | None = None,
    ) -> DcmTrajectory:
        """A plan from the touchdown of foot ``landed`` ('r', 'l') at t [s].

        Args:
            t: the touchdown's time [s].
            landed: the landed foot.
            landed_deviation: its foothold's deviation from its nominal one (x, y) [m],
                the offset before the touchdown.
            standing_deviation: the other foot's, where it stands (x, y) [m].
            offset_change: d_o, the reference offset's change at the touchdown (x, y) [m].
            com_z: the CoM's height [m] (omega without ``com_height``).
            measured: the trunk's measured (x, y) [m] (``start`` "measured").
            reference: the trunk reference's (x, y) at this tick, with the offset before
                the touchdown and the correction [m] (``start`` "measured").

        The supports (``retime``: on the sway's clock moved to the touchdown, its jump in
        y taken by the plan's start): from t to the sway's next zero crossing, then one
        per half-period,
        ``steps`` in all, each on the foot the sway leans on then: the standing foot's
        deviation until the landed foot's first support, the landed foot's there, d_o
        after it (both feet on the nominal footholds with the new offset). The plan's
        deviation starts at the current correction (the reference continuous).
        """
        if landed not in ("r", "l"):
            raise ValueError(f"dcm_plan: landed foot must be 'r' or 'l', got {landed!r}")
        offset_change = np.asarray(offset_change, dtype=float)[0:2]
        now = self.correction(t)  # the reference continuous: delta(t) = the correction now
        c0 = np.zeros(2) if now is None else now[0].copy()
        if self.params.start == "measured":
            if measured is None or reference is None:
                raise ValueError("dcm_plan.start 'measured' needs the measured and reference x, y")
            c0 += np.asarray(measured, dtype=float)[0:2] - np.asarray(reference, dtype=float)[0:2]
        toward = 1.0 if landed == "l" else -1.0
        heading = float(self.reference(t + self.advance).velocity[1]) * toward
        if self.params.retime and heading < 0.0:  # and less the sway's jump with its clock
            advance = self.retimed(t, landed)
            if advance != self.advance:
                before = float(self.reference(t + self.advance).position[1])
                c0[1] -= float(self.reference(t + advance).position[1]) - before
                self.advance = advance
        half = 0.5 * self.period
        k0 = math.floor((t + self.advance) / half)
        boundaries = [t] + [(k0 + j) * half - self.advance for j in range(1, self.params.steps + 1)]
        vrps, landed_seen = [], False
        for j in range(self.params.steps):
            middle = 0.5 * (boundaries[j] + boundaries[j + 1]) + self.advance
            side = support_side(middle, self.period)
            if side == landed and not landed_seen:
                vrps.append(np.asarray(landed_deviation, dtype=float)[0:2])
                landed_seen = True
            elif not landed_seen:
                vrps.append(np.asarray(standing_deviation, dtype=float)[0:2])
            else:
                vrps.append(offset_change)
        vrps.append(offset_change)  # the nominal footholds with the new offset, at rest
        if self.params.along_touchdown:  # x on the landed foot until its support ends
            landed_x = float(np.asarray(landed_deviation, dtype=float)[0])
            for j in range(self.params.steps):
                if vrps[j] is offset_change:
                    break
                vrps[j] = np.array([landed_x, vrps[j][1]])
        durations = np.append(np.diff(boundaries), 0.0)
        omega = self.omega(com_z)
        self.plan = DcmTrajectory(t, c0, np.array(vrps), durations, omega)
        self.offset_change = offset_change
        self.starts.append((t, landed, self.plan.vrps, durations))
        return self.plan
