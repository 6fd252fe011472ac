"""Swing-leg laws: virtual gravity (ch. 5), hybrid selection-matrix law (ch. 6), stiff baseline.

A swing law maps the robot's state to the 6 torques of the swing leg, D-H joints 1..6.
Any object with the :class:`SwingLaw` call signature can be plugged into the controller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from scipy.linalg.lapack import dgesv, dposv

from hybrid_walk.mari2 import MARI2
from hybrid_walk.model import RobotModel
from hybrid_walk.references import TrunkTarget
from hybrid_walk.trunk_control import orientation_error

SIDE_INDEX = {"r": 0, "l": 1}
_LEVEL = np.eye(3)  # level sole: the reference rotation of (6.1)-(6.2), sole axes
_ZERO3 = np.zeros(3)


#: Readings of t_r, t_l in (7.6) and (7.10) (``gz_clock``). The text: "t_r is the time
#: when the last right support phase to time ends", so max(t_r, t_l) is the last
#: touchdown. The listing of Appendix B sets ``rs_time``/``ls_time`` on *entering* right
#: or left support: the start of the current swing.
GZ_CLOCKS = ("support_start", "last_touchdown")
#: Readings of e-dot in (6.7) (``error_rate``): the analytic rate from the sole's twist,
#: or Appendix D's finite difference (e - e_old) / steptime with e_old stored per foot
#: and kept across phases (a one-tick kick at each swing start).
ERROR_RATES = ("analytic", "finite_difference")
#: Landing laws for g_z (``landing``): "thesis", (7.10) throughout (with the height
#: bound); "profile", (7.10) until its hold ends, then a virtual damper to a
#: descent-speed profile of the foot's height (:func:`descent_speed`,
#: :func:`landing_gravity`).
LANDINGS = ("thesis", "profile")


@dataclass(frozen=True)
class SwingState:
    """What a swing law is told each tick, beside the updated model."""

    side: str  # swinging leg, 'r' or 'l'
    t: float  # [s]
    swing_start: float  # entry into the current single support (listing's rs/ls_time) [s]
    first_step_done: bool  # rho_1 of (7.3)
    target: TrunkTarget  # trunk reference at t
    direction: float  # +1 walking forward, -1 backward
    last_touchdown: float = 0.0  # end of the last single support (text's t_r, t_l), 0 before [s]
    dt: float = 0.0  # time since the controller's previous tick [s] (0 at the first)
    #: The controller's scratch memory for stateful laws (one dict per controller, so
    #: runs stay independent): e.g. Appendix D's stored previous error.
    memory: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)
    #: The controller's :class:`~hybrid_walk.ground.GroundEstimate` (``controller.ground``),
    #: None when off: the z references of (6.1), the height bound and the landing law
    #: are then above z = 0 and the sole's reference is level, as the thesis's.
    ground: Any = field(default=None, compare=False, repr=False)
    #: Step adjustment (:mod:`hybrid_walk.capture`): added to (6.1)'s target (x, y) [m];
    #: None: the thesis's target.
    foot_shift: np.ndarray | None = None
    #: Step timing (:mod:`hybrid_walk.capture`): the landing's descent starts at this time
    #: [s] if earlier than (7.10)'s hold; None: the hold's end.
    descent_start: float | None = None
    #: Crossed steps (:mod:`hybrid_walk.cross_step`): the x and y rows of (6.7)'s S e
    #: under position control with S's x, y entries set to this [-] (the stiffness at
    #: s = 1 times it: beyond (6.6)'s s_i in [0, 1]; (7.8)'s x is 0.3) and, unlike
    #: (6.7)'s one S, the rate rows' to its square root (the damping ratio kept), the PD
    #: in task space (``task_space``: z force-free, a stiff x, y then lifts no foot);
    #: None: S.
    xy_gain: float | None = None
    #: Crossed steps' uncrossing swing: (7.10)'s g_high for this swing [m/s^2] (a
    #: quicker lift under the same height bound), held until ``descent_start`` when
    #: that is set (rather than ``gz_hold`` after the clock); None: the law's ``gz_high``.
    gz_high: float | None = None
    #: Crossed steps' uncrossing swing (with ``xy_gain``): the z row of S e under position
    #: control too, at ``xy_gain``, to this height [m] above (6.1)'s z until
    #: ``descent_start`` (an explicit lift: force-free, the foot dragged); None: S's z.
    lift_height: float | None = None
    #: The rows ``xy_gain`` puts under task-space control: "xy" (x and y, as a crossed
    #: step's) or "x" (x alone at the gain; y and the other rows keep the law's own PD
    #: with its own S: (6.8)-(6.9)'s joint-space one, or the task-space one of a
    #: ``task_space`` law; issue 12's ``push_steps.reach_axes``).
    xy_axes: str = "xy"

    def gz_time(self, clock: str) -> float:
        """max(t_r, t_l) of (7.6), (7.10) under the reading ``clock`` (see GZ_CLOCKS) [s]."""
        if clock == "support_start":
            return self.swing_start
        if clock == "last_touchdown":
            return self.last_touchdown
        raise ValueError(f"gz_clock must be one of {GZ_CLOCKS}, got {clock!r}")


class SwingLaw(Protocol):
    """Torques [N m] of the swing leg's D-H joints 1..6; also the virtual gravity used."""

    def __call__(self, model: RobotModel, state: SwingState) -> tuple[np.ndarray, np.ndarray]:
        """Return (tau (6,), virtual gravity (3,) in the thesis's sign: g = (0, 0, 9.81) real)."""
        ...


def decaying_gravity(t: float, t_clock: float, g_high: float, hold: float) -> float:
    """g_z of (7.6), (7.10): g_high until ``hold`` s after max(t_r, t_l) = ``t_clock``, then decays.

    After the hold, g_high e^-(t - t_clock - hold); the reading of t_clock is ``gz_clock``.
    """
    elapsed = t - t_clock - hold
    return g_high if elapsed < 0.0 else g_high * math.exp(-elapsed)


def descent_speed(
    height: float,
    elapsed: float,
    touchdown_speed: float,
    time_constant: float,
    max_speed: float,
    acceleration: float,
) -> float:
    """Vertical speed reference of the landing profile [m/s] (negative: down).

    z_dot_des = -min(a t, v_max, v_td + max(h, 0) / tau), t [s] since the descent began:
    the foot speeds up at a to at most v_max and decelerates exponentially (time
    constant tau) to v_td at the ground. The last term is the field of a virtual
    spring-damper on the height whose rest point lies v_td tau below the ground, so the
    foot arrives at v_td from whatever height it falls.
    """
    return -min(
        acceleration * max(elapsed, 0.0),
        max_speed,
        touchdown_speed + max(height, 0.0) / time_constant,
    )


def landing_gravity(
    gravity: float,
    rate: float,
    reference: float,
    integral: float,
    on_ground: float,
    damping: float,
    settle_rate: float,
    max_press: float,
    settle_time: float | None = None,
) -> float:
    """The landing law's g_z [m/s^2], thesis sign: a virtual damper to a speed reference.

    g_z = g + b (z_dot_des - z_dot) + I - min(p_max, r t_g), a virtual model (Pratt et
    al., "Virtual model control: an intuitive approach for bipedal locomotion", IJRR
    20(2), 2001) on the foot's vertical motion: g compensates the leg's weight, the
    damper b [1/s] (per unit of the leg's mass) pulls the foot's vertical speed z_dot
    [m/s] to the reference z_dot_des (:func:`descent_speed`), I [m/s^2] is the integral
    of k_i (z_dot_des - z_dot) (:func:`clamped_integral`), which takes out the steady
    pull of the other directions' PD on the leg, and after t_g [s] on the ground the
    foot presses, the press growing at r [m/s^3] to p_max [m/s^2], so that it loads
    gradually until the phase logic's touchdown. With ``settle_time`` T [s] the press is
    p_max min(1, (t_g / T)^2) instead: the same virtual model with its press set point
    rising quadratically, at zero rate at the contact, to p_max at T.
    """
    if settle_time is None:
        press = min(max_press, settle_rate * on_ground)
    else:
        press = max_press * min(1.0, (on_ground / settle_time) ** 2)
    return gravity + damping * (reference - rate) + integral - press


def clamped_integral(value: float, rate: float, dt: float, bound: float) -> float:
    """One step of an integral with anti-windup by clamping: clip(I + rate dt, -bound, bound)."""
    return min(bound, max(-bound, value + rate * dt))


def virtual_gravity_torques(model: RobotModel, side: str, gravity_thesis: np.ndarray) -> np.ndarray:
    """Gravity compensation for a virtual gravity: b-hat_3 of (5.1), (6.10), swing rows.

    ``gravity_thesis`` is the thesis's g, the opposite of the gravity vector: (0, 0, 9.81)
    compensates the real gravity, a larger g_z lifts the leg. The bias is the thesis's, at
    zero world-frame base acceleration (:meth:`RobotModel.world_bias`), as in the stance rows.
    """
    return model.world_bias(-gravity_thesis)[model.leg_v_indices(side)]


@dataclass(frozen=True)
class VirtualGravitySwing:
    """Swing leg by virtual gravity only (chapter 5), functions (7.2)-(7.6)."""

    gx_first: float = 0.2  # gamma_x before the end of the first step [m/s^2] (7.2)
    gx_after: float = 0.4  # gamma_x after it [m/s^2]
    gy_amplitude: float = 0.08  # (7.4) [m/s^2]
    gz_high: float = 12.0  # (7.6) [m/s^2]
    gz_hold: float = 0.3  # (7.6) [s]
    gz_clock: str = "last_touchdown"  # t_r, t_l of (7.6): the text's reading (GZ_CLOCKS)

    def __post_init__(self) -> None:
        if self.gz_clock not in GZ_CLOCKS:
            raise ValueError(f"gz_clock must be one of {GZ_CLOCKS}, got {self.gz_clock!r}")

    def gravity(self, state: SwingState) -> np.ndarray:
        """(gamma_x, gamma_y, gamma_z) of (7.2)-(7.6), thesis sign."""
        gx = state.direction * (self.gx_after if state.first_step_done else self.gx_first)
        rho_l_minus_rho_r = 1.0 if state.side == "l" else -1.0  # (7.5): the swinging foot's
        t = state.t
        gy = self.gy_amplitude * rho_l_minus_rho_r * np.cos(0.3 * t) * np.exp(-0.15 * t + 0.02)
        gz = decaying_gravity(t, state.gz_time(self.gz_clock), self.gz_high, self.gz_hold)
        return np.array([gx, gy, gz])

    def __call__(self, model: RobotModel, state: SwingState) -> tuple[np.ndarray, np.ndarray]:
        """Torques b-hat_3(gamma) of the swing leg (5.1)."""
        g = self.gravity(state)
        return virtual_gravity_torques(model, state.side, g), g


@dataclass(frozen=True)
class HybridSwing:
    """Selection-matrix hybrid law (chapter 6): (6.1)-(6.11) with the gains of (7.8)-(7.10).

    ``damping`` = 0 is the thesis's plain inverse of K_fc^T in (6.8), which fails at a
    straight knee; a positive value is the damped least-squares inverse
    J^T (J J^T + damping^2 I)^-1.
    """

    selection: tuple[float, ...] = (0.3, 1.0, 0.0, 0.6, 0.3, 1.0)  # S of (7.8)
    Kp: tuple[float, ...] = (100.0,) * 6  # (7.9) [N m/rad]
    Kd: tuple[float, ...] = (20.0, 20.0, 20.0, 4.0, 4.0, 4.0)  # (7.9) [N m s/rad]
    lead: float = 0.03  # d of (6.1)-(6.2) [m], signed by the walking direction
    foot_x_offset: float = MARI2.stand_foot_x  # -0.05 of (6.1) [m]
    gz_high: float = 12.0  # (7.10) [m/s^2]
    gz_hold: float = 0.4  # (7.10) [s]
    damping: float = 0.0  # damped inverse in (6.8), 0 = plain inverse (thesis)
    height_profile: float = 0.0  # stiff baseline only: swing apex [m] (0: z = 0 reference)
    swing_duration: float = 0.9  # stiff baseline only: duration of the apex bump [s]
    real_gravity_only: bool = False  # stiff baseline: compensate the real g, no virtual g
    #: Change: bound the swing height. The virtual g_z is capped by
    #: g + k (h_max - z) - c z', a one-sided virtual spring on the sole height: it never
    #: lifts more than (7.10) does, it only stops the rise near h_max. None: thesis.
    max_height: float | None = None  # [m]
    #: Change: the PD of (6.9) in task space, tau = K_fc (S (Kx e + Dx e_dot)), instead of
    #: joint space. Joint gains on e_theta = K_fc^-T S e give the foot a non-diagonal
    #: Cartesian stiffness K_fc^-1 Kp K_fc^-T: a horizontal error then also pushes along
    #: z, which s_3 = 0 was meant to leave free. In task space z is force-free by
    #: construction (and no inverse is needed). Gains: Kp, Kd over a 0.5 m lever.
    task_space: bool = False
    Kx: tuple[float, ...] = (400.0, 400.0, 400.0, 100.0, 100.0, 100.0)  # [N/m], [N m/rad]
    Dx: tuple[float, ...] = (80.0, 80.0, 80.0, 4.0, 4.0, 4.0)  # [N s/m], [N m s/rad]
    height_stiffness: float = 100.0  # k [1/s^2]
    height_damping: float = 20.0  # c [1/s]
    gz_clock: str = "last_touchdown"  # t_r, t_l of (7.10): the text's reading (GZ_CLOCKS)
    error_rate: str = "analytic"  # reading of e-dot in (6.7): see ERROR_RATES
    #: Change (issue 12): the landing law (LANDINGS). "profile" keeps g_z of (7.10) (and
    #: the height bound) through its hold, ``gz_hold`` after max(t_r, t_l); then g_z is
    #: :func:`landing_gravity` on the swing foot's lowest corner (height above z = 0 and
    #: vertical speed), so the foot comes down on a speed profile and lands at
    #: ``landing_speed``. "thesis": (7.10) throughout.
    landing: str = "thesis"
    landing_speed: float = 0.002  # v_td, speed at the ground [m/s]
    landing_time: float = 0.1  # tau, time constant of the deceleration [s]
    landing_max_speed: float = 0.15  # v_max, fastest descent [m/s]
    landing_acceleration: float = 1.0  # a, speed-up of the reference from the hold's end [m/s^2]
    landing_damping: float = 80.0  # b [1/s]
    #: k_i [1/s^2] of the speed error's integral, run where the profile decelerates,
    #: clamped to |I| <= p_max (anti-windup); 0: none.
    landing_integral: float = 200.0
    landing_settle_rate: float = 10.0  # r, growth of the press on the ground [m/s^3]
    landing_press: float = 2.0  # p_max, largest press [m/s^2]
    #: Change (issue 12, ``ROBUST_SOFT2``): the press on the ground p_max (t_g / T)^2 up
    #: to p_max at this T [s] (:func:`landing_gravity`), a load onset at zero rate; None:
    #: the linear r t_g. With the touch the foot rests on the ground under the press
    #: alone and the phase's touchdown waits for its 10 N: r 10 m/s^3 reaches them
    #: ~0.15 s after the contact; (t / 0.08)^2 at ~70 ms, with the same ~0.3 m/s^2 at 30
    #: ms (the 30 ms impulse window) as r t.
    landing_settle_time: float | None = None  # [s]
    landing_contact_height: float = 1e-4  # corner height that counts as on the ground [m]
    #: Change (issue 12): a pushed swing's landing (one the step timing or a recovery
    #: step ends early, ``SwingState.descent_start`` set) comes down faster than the soft
    #: nominal one: its v_td [m/s], tau [s] and v_max [m/s]; None: the nominal's. The
    #: soft landing trades time for impact, but a capture step that lands late lands
    #: where the capture point was (its error grows as e^(omega t), Englsberger et al.
    #: 2011): 4 cm from 2 mm/s with tau 0.1 s takes ~0.5 s.
    push_landing_speed: float | None = None
    push_landing_time: float | None = None
    push_landing_max_speed: float | None = None
    #: Change (issue 12, ``ROBUST_TOUCH``): once the foot is on the ground (a corner
    #: sensed loaded, or at the estimate), the landing profile's height is 0: the sensed
    #: contact overrides the ground estimate's plane. The estimate lies at the stance
    #: feet's corners, sunk under their load (0.8-1 mm on ``sim``), so a foot that touches
    #: the unloaded surface reads ~1 mm above it, and the profile's h / tau term asked it to
    #: go on descending at ~8 mm/s: the damper then pressed it into the ground (the 30 ms
    #: impulse). False: the estimate's height throughout.
    landing_sensed_ground: bool = False
    #: Change (issue 12, ``ROBUST_TOUCH``, with ``landing_sensed_ground``): the largest
    #: height [m] above the ground estimate at which a landing's first contact is taken
    #: as the ground for the next landings (0: none). Each landing stores where its
    #: lowest corner met the ground, clipped to [0, this]; the next profile's h is the
    #: height above that, so the foot arrives at v_td where it will touch, not ~1 mm
    #: short of the estimate's plane (an adaptive contact height, as the sunk stance
    #: corners give the estimate's: Bledt et al., "Contact model fusion for event-based
    #: locomotion in unstructured terrains", ICRA 2018, fuse such contact evidence).
    landing_contact_offset: float = 0.0  # [m]
    #: Change (issue 12, ``ROBUST_SOFT2``, with ``landing_sensed_ground``): at the sensed
    #: contact the speed error's integral I restarts from zero. I winds up in the
    #: deceleration to press the foot down the profile; on the ground the profile's
    #: reference is 0 and that stored press loads the foot at once, inside the 30 ms
    #: impulse window, before the press of :func:`landing_gravity` (MuJoCo, forward flat,
    #: 12 s, tau 0.12 s and T 0.1 s: 30 ms impulse mean 0.147 -> 0.124 N s). False: I kept.
    landing_touch_reset_integral: bool = False
    #: Change (issue 12, ``ROBUST_SOFT3``, with ``landing_sensed_ground``): a pushed
    #: swing's landing (one the step timing or a recovery step ends early,
    #: ``SwingState.descent_start`` set, as ``push_landing_*``, also when the call comes
    #: after the foot touched) lands without the soft parts: the ground estimate's
    #: height, no latched touch, no stored contact offset, the integral kept (not
    #: restarted) and the linear press (``landing_settle_time`` not applied). A capture
    #: step lands firmly where the capture point is (its error grows as e^(omega t),
    #: Englsberger et al. 2011); the soft touch is for the nominal steps' impact. Traced
    #: (``sim``, ``forward-hold`` + ``ROBUST_CENTRE`` + ``ROBUST_DWELL`` +
    #: ``ROBUST_SOFT2``, 42.5 N s at 180 deg in the first left single support): the left
    #: foot of the step after the capture step touched 0.7 s before the trunk came back
    #: over the right stance foot's edge (the phase's touchdown waits for it), latched at
    #: reference speed 0 under the press alone; its load faded (0 N from 5.9 s, its lowest
    #: corner still within 0.3 mm of where it rested) as the right foot rolled onto one
    #: corner, the step timing called the swing (6.24 s) and the latched foot never
    #: pressed back: no touchdown, the walk fell at 6.85 s. False: the soft parts at
    #: every landing.
    landing_touch_nominal_only: bool = False
    #: Change (issue 12, ``ROBUST_SOFT5``, with ``landing_sensed_ground``): on the latched
    #: ground (reference 0) the landing damper only resists a rise, b min(0, -z_dot): it
    #: never pulls the foot off the ground. At the contact the descent still runs at
    #: ~1-1.5 cm/s, and b (0 - z_dot) braked it with an upward ~1 m/s^2 that the ground,
    #: which stops the descent itself, made a pull off it: with the torques 20 ms late it
    #: came once the foot had stopped, and lifted it (MuJoCo). The ground is a constraint
    #: on the foot's descent; along it the law is a force law, the press (hybrid control:
    #: Raibert and Craig, "Hybrid position/force control of manipulators", ASME J. Dyn.
    #: Syst. Meas. Control 103, 1981). False: the two-sided damper.
    landing_touch_one_sided: bool = False
    #: Change (issue 12, with ``landing_sensed_ground``; excludes
    #: ``landing_touch_reset_integral``): on the latched ground the speed error's integral
    #: I is held at its value at the contact (not restarted, not integrated on). In the
    #: deceleration I settles to what holds the foot on its profile against the other
    #: rows' steady pull on the leg (MuJoCo: -1.56 m/s^2 walking backward, -0.16..-0.23
    #: forward), so restarting it at 0 steps g_z up by that much at the contact and lifts
    #: the foot until the press, rising from zero, outgrows it (~60 ms): the
    #: integrator's state carried over the switch instead (bumpless transfer: Astrom and
    #: Hagglund, "PID Controllers: Theory, Design and Tuning", 1995, sec. 3.5). False: as
    #: ``landing_touch_reset_integral`` says.
    landing_touch_hold: bool = False

    def __post_init__(self) -> None:
        if self.gz_clock not in GZ_CLOCKS:
            raise ValueError(f"gz_clock must be one of {GZ_CLOCKS}, got {self.gz_clock!r}")
        if self.error_rate not in ERROR_RATES:
            raise ValueError(f"error_rate must be one of {ERROR_RATES}, got {self.error_rate!r}")
        if self.landing not in LANDINGS:
            raise ValueError(f"landing must be one of {LANDINGS}, got {self.landing!r}")
        for name in (
            "landing_speed",
            "landing_time",
            "landing_max_speed",
            "landing_acceleration",
            "landing_damping",
            "landing_integral",
            "landing_settle_rate",
            "landing_press",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0) or (
                name == "landing_time" and value == 0
            ):
                raise ValueError(
                    f"HybridSwing.{name} must be finite and >= 0 (time > 0), got {value}"
                )
        for name in (
            "push_landing_speed",
            "push_landing_time",
            "push_landing_max_speed",
        ):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"HybridSwing.{name} must be finite and > 0 or None, got {value}")
        offset = self.landing_contact_offset
        if not (math.isfinite(offset) and offset >= 0.0):
            raise ValueError(
                f"HybridSwing.landing_contact_offset must be finite and >= 0, got {offset}"
            )
        if offset > 0.0 and not self.landing_sensed_ground:
            raise ValueError("HybridSwing.landing_contact_offset > 0 needs landing_sensed_ground")
        if self.landing_sensed_ground and self.landing != "profile":  # (read by landing_gz)
            raise ValueError(
                f"HybridSwing.landing_sensed_ground needs landing 'profile', got {self.landing!r}"
            )
        settle = self.landing_settle_time
        if settle is not None and not (math.isfinite(settle) and settle > 0.0):
            raise ValueError(
                f"HybridSwing.landing_settle_time must be finite and > 0, got {settle}"
            )
        if self.landing_touch_reset_integral and not self.landing_sensed_ground:
            raise ValueError("HybridSwing.landing_touch_reset_integral needs landing_sensed_ground")
        if self.landing_touch_nominal_only and not self.landing_sensed_ground:
            raise ValueError("HybridSwing.landing_touch_nominal_only needs landing_sensed_ground")
        if self.landing_touch_hold and not self.landing_sensed_ground:
            raise ValueError("HybridSwing.landing_touch_hold needs landing_sensed_ground")
        if self.landing_touch_one_sided and not self.landing_sensed_ground:
            raise ValueError("HybridSwing.landing_touch_one_sided needs landing_sensed_ground")
        if self.landing_touch_hold and self.landing_touch_reset_integral:
            raise ValueError(
                "HybridSwing.landing_touch_hold holds the integral at the contact: "
                "it excludes landing_touch_reset_integral"
            )
        if self.landing_max_speed < self.landing_speed:
            raise ValueError(
                f"landing_max_speed ({self.landing_max_speed}) must be >= "
                f"landing_speed ({self.landing_speed})"
            )
        arrays = {}
        for name in ("selection", "Kp", "Kd", "Kx", "Dx"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (6,) or not np.all(np.isfinite(value)):
                raise ValueError(f"HybridSwing.{name} must be 6 finite numbers, got {value!r}")
            arrays[name] = value
        object.__setattr__(self, "_arrays", arrays)
        # (state, model, (p_ref, p_ref_dot)) of the last foot_reference, one per state: one
        # tuple, replaced whole and read once, so laws shared by runs never mix them.
        object.__setattr__(self, "_reference_cache", (None, None, None))

    def foot_reference(self, model: RobotModel, state: SwingState) -> tuple[np.ndarray, np.ndarray]:
        """p_ref and its rate of (6.1)-(6.2), world; the sole's reference rotation is level.

        Computed once per state: the ground-ahead bound of :meth:`gravity` and
        :meth:`foot_errors` share it (the law keeps the last one with its state).
        """
        cached_state, cached_model, reference = self._reference_cache
        if cached_state is state and cached_model is model:
            return reference
        reference = self._foot_reference(model, state)
        object.__setattr__(self, "_reference_cache", (state, model, reference))
        return reference

    def foothold_xy(
        self, model: RobotModel, fields: dict[str, Any], foot_shift: np.ndarray | None = None
    ) -> tuple[float, float]:
        """(6.1)'s target (x, y) [m] of ``SwingState(**fields, foot_shift=foot_shift)``.

        :meth:`foot_reference`'s x, y without its z: the step adjuster's nominal foothold
        needs no ground height. By the same float steps, the state not even built (its
        construction costs about 2 us), unless ``ground.step_clearance`` is set: then x
        follows the clearance rule, which keeps the swing's lift in the memory, and it is
        :meth:`foot_reference`'s own.
        """
        ground = fields.get("ground")
        if ground is not None and ground.params.step_clearance > 0.0:
            p = self.foot_reference(model, SwingState(**fields, foot_shift=foot_shift))[0]
            return float(p[0]), float(p[1])
        return self._shifted_xy(
            model, fields["target"], fields["direction"], fields["side"], foot_shift
        )

    def _shifted_xy(
        self,
        model: RobotModel,
        target: TrunkTarget,
        direction: float,
        side: str,
        foot_shift: np.ndarray | None,
    ) -> tuple[float, float]:
        """(6.1)'s foothold (x, y) [m], world: the clock's x, the hip's y, plus the shift."""
        x = self.clock_foot_x(target.position.tolist()[0], direction)
        y = model.robot.hip_offset[side][1]
        if foot_shift is not None:
            shift_x, shift_y = foot_shift.tolist()
            x, y = x + shift_x, y + shift_y
        return x, y

    def clock_foot_x(self, trunk_x: float, direction: float) -> float:
        """(6.1)'s foothold x [m] before any shift: trunk x + offset + direction * lead."""
        return trunk_x + self.foot_x_offset + direction * self.lead

    def _foot_reference(
        self, model: RobotModel, state: SwingState
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`foot_reference`, computed (on floats: the same steps as on the arrays)."""
        target = state.target
        x, y = self._shifted_xy(model, target, state.direction, state.side, state.foot_shift)
        z, x_dot, z_dot = 0.0, target.velocity.tolist()[0], 0.0
        ground = state.ground
        if ground is not None:  # (6.1)'s z = 0 becomes the ground estimate under the target
            clearance = ground.params.step_clearance > 0.0
            if clearance:
                share = self._clearance_share(model, state)
                start = state.memory[f"clearance_{state.side}"][1]
                if ground.edges is not None:
                    x, x_dot = self._edge_target(model, state, x, x_dot, start)
            z = ground.height(x, y)
            if clearance and ground.params.clearance_share:
                x = start + share * (x - start)
                x_dot *= share
        if self.height_profile > 0.0:
            s = (state.t - state.swing_start) / self.swing_duration
            if 0.0 <= s <= 1.0:
                z = self.height_profile * np.sin(np.pi * s)
                z_dot = self.height_profile * np.pi / self.swing_duration * np.cos(np.pi * s)
        return np.array([x, y, z]), np.array([x_dot, 0.0, z_dot])

    def _edge_target(
        self, model: RobotModel, state: SwingState, x: float, x_dot: float, lift_x: float
    ) -> tuple[float, float]:
        """(6.1)'s target x and rate with the edges felt (:mod:`hybrid_walk.edges`).

        The target moves clear of a known edge (:meth:`EdgeMemory.foothold`); a swing
        that crosses it keeps its sole short of the edge until the sole is 0.8 of
        ``ground.step_clearance`` above the support (the height bound's spring settles
        near the clearance), so the toe passes over the riser instead of into it.
        With ``edges.over_reach`` the memory is given the swing leg's hip and length, so
        that a riser felt beyond the leg's reach is not stepped over. Records the crossing
        for :meth:`_over_edge`.
        """
        edges = state.ground.edges
        back, front = sole_span(model)
        reach = None
        if edges.params.over_reach is not None:  # the swing leg's hip, the sole's y, L6, L3 + L4
            robot = model.robot
            hip = model.q[0:3] + model.data.oMi[1].rotation @ np.asarray(
                robot.hip_offset[state.side]
            )
            sole_y = float(model.sole_in_world[SIDE_INDEX[state.side], 1])
            ankle = robot.leg[-1].a
            reach = (hip, sole_y, ankle, robot.leg_length - ankle)
        target, crossing = edges.foothold(
            x, lift_x, state.swing_start, state.direction, back, front, reach
        )
        plan = state.memory.get(f"edge_{state.side}")
        if plan is None or plan[0] != state.swing_start:
            state.memory[f"edge_{state.side}"] = [state.swing_start, crossing]
        else:  # the same swing: keep the descent's start that _over_edge has found
            plan[1] = crossing
        if target != x:
            x, x_dot = target, 0.0
            # For the re-anchoring at this swing's touchdown: the swing it belongs to.
            state.memory[f"edge_moved_{state.side}"] = state.swing_start
        if crossing:
            k = SIDE_INDEX[state.side]
            sole = model.sole_in_world[k]
            base = state.ground.support_height(sole[0], sole[1])
            low = base is not None and sole[2] - base < 0.8 * state.ground.params.step_clearance
            plan = state.memory[f"edge_{state.side}"]
            over = edges.params.keep_passed and len(plan) > 2 and plan[2] != math.inf
            if low and not over and not edges.passed(float(sole[0]), back, front):
                x, x_dot = edges.short_of(back, front), 0.0
        return x, x_dot

    def _ground_below(
        self, model: RobotModel, state: SwingState, x: float, y: float, xy_dot: np.ndarray
    ) -> tuple[float, np.ndarray, float]:
        """The ground estimate a point (x, y) of the swing foot is kept above, and its speed.

        The plane under the point; with ``ground.ahead`` the highest ground on its way to
        the swing target (:meth:`~hybrid_walk.ground.GroundEstimate.height_ahead`), the
        point carried by the target's offset from the sole. Returns that height [m] and
        the horizontal velocity [m/s] along which its rate s . (x', y') is taken: the
        point's own, or the target's when the ground there is the higher; third, the
        ground under the point itself [m].
        """
        ground = state.ground
        under = ground.height(x, y)
        if not ground.params.ahead:
            return under, xy_dot, under
        k = SIDE_INDEX[state.side]
        p_ref, p_ref_dot = self.foot_reference(model, state)
        dx, dy = (p_ref[0:2] - model.sole_in_world[k, 0:2]).tolist()
        there = ground.height(x + dx, y + dy)
        return (under, xy_dot, under) if under >= there else (there, p_ref_dot[0:2], under)

    def _clearance_share(self, model: RobotModel, state: SwingState) -> float:
        """Share of (6.1)'s forward step the foot may take: its rise over the clearance.

        max over this swing of clip((z - g) / c, 0, 1), z the sole's height, g the ground
        estimate under it, c = ``ground.step_clearance``: the foot advances from where it
        lifted only as it rises, so its toes clear a riser up to c (a swing-clearance
        rule without a map; latched, so the landing does not pull it back).
        """
        k = SIDE_INDEX[state.side]
        ground = state.ground
        sole = model.sole_in_world[k]
        key = f"clearance_{state.side}"
        memory = state.memory.get(key)
        if memory is None or memory[0] != state.swing_start:  # [swing start, x at lift, share]
            memory = state.memory[key] = [state.swing_start, float(sole[0]), 0.0]
        rise = (sole[2] - ground.height(sole[0], sole[1])) / ground.params.step_clearance
        if ground.params.share_down and ground.falls_ahead(
            "l" if state.side == "r" else "r", state.direction
        ):
            rise = 1.0  # the stance foot across an edge, the ground falling away ahead
        memory[2] = max(memory[2], min(max(rise, 0.0), 1.0))
        return memory[2]

    def foot_errors(
        self, model: RobotModel, state: SwingState
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Selected foot errors S e, S e_dot of (6.3), (6.7) (world) and the leg's 6x6 Jacobian."""
        k = SIDE_INDEX[state.side]
        p_ref, p_ref_dot = self.foot_reference(model, state)
        J = model.J_soles[6 * k : 6 * k + 6]  # world-aligned, (6, nv)
        twist = J @ model.v  # sole's linear and angular velocity, world
        R_ref = _LEVEL if state.ground is None else state.ground.rotation()  # along the ground
        error = np.concatenate(
            (p_ref - model.sole_in_world[k], orientation_error(model.sole_rotation[k], R_ref))
        )
        if self.error_rate == "finite_difference":
            error_rate = _finite_difference(error, state)
        else:
            error_rate = np.concatenate((p_ref_dot, _ZERO3)) - twist  # the reference is level
        S = self._arrays["selection"]
        if state.xy_gain is None:
            return S * error, S * error_rate, J[:, model.leg_v_indices(state.side)]
        S, S_rate = S.copy(), S.copy()  # S's x, y rows at the gain, their rates at its root
        rows = slice(0, 1) if state.xy_axes == "x" else slice(0, 2)
        S[rows], S_rate[rows] = state.xy_gain, math.sqrt(state.xy_gain)
        lift = state.lift_height
        if lift is not None and (state.descent_start is None or state.t < state.descent_start):
            error[2] += lift  # the reference raised by the lift, z under position control
            S[2], S_rate[2] = state.xy_gain, math.sqrt(state.xy_gain)
        return S * error, S_rate * error_rate, J[:, model.leg_v_indices(state.side)]

    def joint_errors(self, model: RobotModel, state: SwingState) -> tuple[np.ndarray, np.ndarray]:
        """(e_theta, e_theta_dot) of (6.8): the selected foot errors through K_fc^-T."""
        e_S, e_S_dot, J_leg = self.foot_errors(model, state)  # J_leg = K_fc^T's leg block
        return self._through_jacobian(e_S, e_S_dot, J_leg, state)

    def _through_jacobian(
        self, e_S: np.ndarray, e_S_dot: np.ndarray, J_leg: np.ndarray, state: SwingState
    ) -> tuple[np.ndarray, np.ndarray]:
        """(6.8)'s e_theta = K_fc^-T S e and its rate, from the selected foot errors."""
        rhs = np.empty((6, 2))
        rhs[:, 0] = e_S
        rhs[:, 1] = e_S_dot
        if self.damping > 0.0:
            gram = J_leg @ J_leg.T
            gram.flat[::7] += self.damping**2
            _, y, info = dposv(gram, rhs)  # LAPACK: 1.9 us against numpy's 7.6 for 6 x 6
            e = J_leg.T @ y
        else:
            lu, _, e, info = dgesv(J_leg, rhs)
            pivots = [abs(pivot) for pivot in lu.diagonal().tolist()]
            # The LU's pivot ratio: a free singularity test (1 / ratio bounds cond from below).
            if info != 0 or min(pivots) < 1e-8 * max(pivots):
                raise np.linalg.LinAlgError(
                    f"swing Jacobian of leg '{state.side}' is singular at t = {state.t:.4f} s "
                    "(straight knee?): use HybridSwing(damping=...)"
                )
        if info != 0:
            raise np.linalg.LinAlgError(f"swing Jacobian solve failed (LAPACK info {info})")
        return e[:, 0], e[:, 1]

    def gravity(self, model: RobotModel, state: SwingState) -> np.ndarray:
        """Virtual (0, 0, g_z) of (7.10), thesis sign; the real g for the stiff baseline.

        With ``landing = "profile"``, g_z after (7.10)'s hold is :meth:`landing_gz`.
        """
        g_real = model.robot.gravity
        if self.real_gravity_only:
            return np.array([0.0, 0.0, g_real])
        t_clock = state.gz_time(self.gz_clock)
        descent = t_clock + self.gz_hold
        if state.descent_start is not None:
            descent = min(descent, state.descent_start)
            if state.gz_high is not None:  # (an uncrossing: its lift held to its descent)
                descent = state.descent_start
        ground = state.ground
        over = None if ground is None else self._over_edge(model, state, descent)
        if over is None and ground is not None and ground.params.ahead_rise > 0.0:
            over = self._ahead_descent(model, state, descent)
        if over is not None:
            descent = over
        if self.landing == "profile" and state.t >= descent:
            return np.array([0.0, 0.0, self.landing_gz(model, state, descent)])
        if over is not None and state.t >= t_clock + self.gz_hold:
            gz = self.gz_high  # the hold goes on: the foot has not yet passed the edge
        else:
            g_high, hold = self.gz_high, self.gz_hold
            if state.gz_high is not None:
                g_high, hold = state.gz_high, max(hold, descent - t_clock)
            gz = decaying_gravity(state.t, t_clock, g_high, hold)
        bound = self.max_height
        if ground is not None and ground.params.step_clearance > 0.0:
            bound = max(bound or 0.0, ground.params.step_clearance)
        if bound is not None:
            k = SIDE_INDEX[state.side]
            x, y, z = model.sole_in_world[k].tolist()
            z_dot = model.J_soles[6 * k + 2] @ model.v
            spring = 0.0
            if ground is not None:  # the bound above the ground estimate under the sole
                xy_dot = model.J_soles[6 * k : 6 * k + 2] @ model.v
                below, xy_dot, under = self._ground_below(model, state, x, y, xy_dot)
                if ground.params.ahead:
                    # (7.10)'s lift raised by a virtual spring on the rise still ahead,
                    # k_a (g_ahead - g_under): up a slope the foot lifts with the ground.
                    spring = ground.params.ahead_stiffness * (below - under)
                    gz += spring
                z -= below
                z_dot -= ground.gradient() @ xy_dot  # and its rate: z' - s . (x', y')
            rise = self.height_stiffness * (bound - z) - self.height_damping * z_dot
            if ground is not None and ground.params.clearance_lift and state.t < descent:
                # The bound's spring two-sided (a lift to the clearance), the spring on
                # the rise ahead added to it.
                gz = g_real + rise + spring
            else:
                gz = min(gz, g_real + rise)
        return np.array([0.0, 0.0, gz])

    def _ahead_descent(self, model: RobotModel, state: SwingState, descent: float) -> float:
        """The descent's start with ``ground.ahead_rise`` [s]: (7.10)'s hold goes on uphill.

        From the hold's end, the foot keeps (7.10)'s lift (under the height bound) while
        the ground at its target is more than ``ahead_rise`` above the ground under it,
        for at most another ``gz_hold``: up a slope it comes down over its foothold, not
        onto the rising ground short of it. Level ground or downhill: the hold's end.
        """
        key = f"ahead_{state.side}"
        memory = state.memory.get(key)
        if memory is None or memory[0] != state.swing_start:  # [swing start, descent, held]
            memory = state.memory[key] = [state.swing_start, math.inf, False]
        if memory[1] == math.inf and state.t >= descent:
            ground = state.ground
            k = SIDE_INDEX[state.side]
            x, y = model.sole_in_world[k, 0], model.sole_in_world[k, 1]
            below, _, under = self._ground_below(model, state, x, y, _ZERO3[0:2])
            rise = below - under
            if rise <= ground.params.ahead_rise or state.t >= descent + self.gz_hold:
                memory[1] = state.t if memory[2] else descent  # not held: the clock's end
            else:
                memory[2] = True
        return memory[1]

    def _over_edge(self, model: RobotModel, state: SwingState, descent: float) -> float | None:
        """The descent's start in a swing that crosses an edge [s] (inf until over), or None.

        A swing across a known edge (:meth:`_edge_target`) comes down only once its sole,
        heel to toe, has passed the edge by half the margin (a swing's descent begins
        over its foothold); until then (7.10)'s hold goes on. None for any other swing
        (the descent as before).
        """
        edges = state.ground.edges
        plan = state.memory.get(f"edge_{state.side}")
        if edges is None or plan is None or plan[0] != state.swing_start or not plan[1]:
            return None
        if len(plan) == 2:
            plan.append(math.inf)  # the descent's start, once over the edge
        if plan[2] == math.inf:
            x = float(model.sole_in_world[SIDE_INDEX[state.side], 0])
            if edges.passed(x, *sole_span(model)):
                plan[2] = max(state.t, descent)
        return plan[2]

    def landing_gz(self, model: RobotModel, state: SwingState, descent_start: float) -> float:
        """:func:`landing_gravity` at the swing foot's lowest corner, thesis sign [m/s^2].

        The height is the corner's z above the ground plane z = 0 (as (6.1)'s z
        reference); the time on the ground counts from the last tick that corner was
        above ``landing_contact_height`` in this swing (or from ``descent_start`` [s]);
        it and the integral are kept in the controller's swing memory, from zero at each
        descent's start. With a ground estimate (``state.ground``) the height is above the
        estimate's plane (its rate too: z' - s . (x', y'), s the plane's gradient), and the
        foot is on the ground once one of its corners is loaded (sensed) or at the estimate
        (within ``landing_contact_height``): below it
        an unloaded foot keeps descending, the height taken as its depth below it, at most
        ``(search_speed - landing_speed) landing_time``.
        """
        k = SIDE_INDEX[state.side]
        ground = state.ground
        speed, tau, top = self.landing_speed, self.landing_time, self.landing_max_speed
        if state.descent_start is not None:  # a pushed swing (push_landing_*)
            speed = speed if self.push_landing_speed is None else self.push_landing_speed
            tau = tau if self.push_landing_time is None else self.push_landing_time
            top = top if self.push_landing_max_speed is None else self.push_landing_max_speed
        corners = model.corner_in_world[4 * k : 4 * k + 4]
        # above the ground estimate, or z = 0 without one
        heights = corners[:, 2].tolist() if ground is None else ground.heights_above(corners)
        c = 4 * k + heights.index(min(heights))
        height = min(heights)
        rate = model.J_corners[3 * c + 2] @ model.v
        in_air = height > self.landing_contact_height
        if ground is not None:
            # The rate of the height above the plane: z' - s . (x', y').
            rate -= ground.gradient() @ (model.J_corners[3 * c : 3 * c + 2] @ model.v)
            # Contact-triggered: on the ground once a corner feels it; below the estimate
            # (a step down) an unloaded foot keeps descending, at up to the search speed.
            in_air = not any(ground.loaded[4 * k : 4 * k + 4].tolist()) and (
                abs(height) > self.landing_contact_height
            )
            if in_air and height < 0.0:
                reach = max(ground.params.search_speed - speed, 0.0)
                height = min(-height, reach * tau)
        key = f"landing_{state.side}"
        memory = state.memory.get(key)
        if memory is None or memory[0] != descent_start:  # [start, last in the air, I, touched]
            memory = state.memory[key] = [descent_start, descent_start, 0.0, False]
        touched = False
        # (landing_touch_nominal_only: a pushed swing lands without the soft parts)
        soft = not (self.landing_touch_nominal_only and state.descent_start is not None)
        if self.landing_sensed_ground and soft:
            # On the ground from the first contact on (latched: a foot loaded near the
            # sensor's threshold would otherwise chatter on it).
            if not memory[3] and not in_air and ground is not None:
                # Where this foot met the ground, above the estimate: the next profile's zero.
                state.memory["landing_offset"] = min(
                    max(min(heights), 0.0), self.landing_contact_offset
                )
            if not memory[3] and not in_air and self.landing_touch_reset_integral:
                memory[2] = 0.0  # the descent's integral ends at the contact
            memory[3] = touched = memory[3] or not in_air
            in_air = in_air and not touched
        if in_air:
            memory[1] = state.t  # the last tick in the air
            if self.landing_contact_offset > 0.0 and height > 0.0 and soft:
                height = max(height - state.memory.get("landing_offset", 0.0), 0.0)
        elapsed = state.t - descent_start
        if touched:  # v_td is the speed at the ground: on it, none (the press loads it)
            reference = 0.0
        else:
            reference = descent_speed(height, elapsed, speed, tau, top, self.landing_acceleration)
        if touched and self.landing_touch_one_sided:  # (touched: soft and sensed)
            rate = max(rate, 0.0)  # the damper against a rise only: no pull off the ground
        held = touched and self.landing_touch_hold  # the integral held at its contact value
        if not held and -reference < min(top, self.landing_acceleration * elapsed):
            # In the profile's deceleration only (below v_max tau): not the speed-up's lag.
            memory[2] = clamped_integral(
                memory[2], self.landing_integral * (reference - rate), state.dt, self.landing_press
            )
        return landing_gravity(
            model.robot.gravity,
            rate,
            reference,
            memory[2],
            state.t - memory[1],
            self.landing_damping,
            self.landing_settle_rate,
            self.landing_press,
            self.landing_settle_time if soft else None,
        )

    def __call__(self, model: RobotModel, state: SwingState) -> tuple[np.ndarray, np.ndarray]:
        """tau_swing = Kp e_theta + Kd e_theta_dot + b-hat_3(g_z) (6.9)-(6.11)."""
        g = self.gravity(model, state)
        if not self.task_space and state.xy_gain is not None and state.xy_axes == "x":
            # x in task space at the gain, y and the rest through (6.8)'s joint-space PD
            e_S, e_S_dot, J_leg = self.foot_errors(model, state)
            f = np.zeros(6)
            f[0] = self._arrays["Kx"][0] * e_S[0] + self._arrays["Dx"][0] * e_S_dot[0]
            e_S[0] = e_S_dot[0] = 0.0
            e, e_dot = self._through_jacobian(e_S, e_S_dot, J_leg, state)
            tau = J_leg.T @ f + self._arrays["Kp"] * e + self._arrays["Kd"] * e_dot
        elif self.task_space or state.xy_gain is not None:  # (a crossed step's: task space)
            e_S, e_S_dot, J_leg = self.foot_errors(model, state)
            tau = J_leg.T @ (self._arrays["Kx"] * e_S + self._arrays["Dx"] * e_S_dot)
        else:
            e, e_dot = self.joint_errors(model, state)
            tau = self._arrays["Kp"] * e + self._arrays["Kd"] * e_dot
        return tau + virtual_gravity_torques(model, state.side, g), g


def sole_span(model: RobotModel) -> tuple[float, float]:
    """The sole's contact span behind and ahead of its frame, heel and toe corners [m]."""
    along = [c[2] for c in model.robot.corners]  # D-H frame 6's z: along the foot
    return -min(along), max(along)


def _finite_difference(error: np.ndarray, state: SwingState) -> np.ndarray:
    """Appendix D's e-dot: (e - e_old) / steptime, e_old stored per foot across phases.

    ``sfl_err_old`` starts at zero and is overwritten only while that foot swings, so the
    first tick of each swing differences against the last error of the previous one.
    """
    key = f"error_old_{state.side}"
    previous = state.memory.get(key, np.zeros(6))
    state.memory[key] = error
    if state.dt <= 0.0:
        return np.zeros(6)
    return (error - previous) / state.dt


def stiff_swing(height: float = 0.04, duration: float = 0.9, **kwargs: float) -> HybridSwing:
    """Baseline: position control in every direction (S = I), real gravity compensated.

    The foot follows the hybrid law's reference with a sine bump of ``height`` [m] over
    ``duration`` [s] in z, so that it lifts; landing is then position-controlled, which is
    what the thesis's soft-landing claim is measured against.
    """
    return HybridSwing(
        selection=(1.0,) * 6,
        height_profile=height,
        swing_duration=duration,
        real_gravity_only=True,
        **kwargs,
    )
