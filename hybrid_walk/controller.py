"""The walking controller: reactive force control of the trunk (chapter 4) plus a swing law.

Each tick: the model terms at (q, v); the phase (Appendix B); the trunk's reference
acceleration (4.10) and wrench (4.11); the corner forces (4.19) of the stance foot or feet;
the stance torques tau = b_3 - K'' f (4.20), Appendices C and D; the swing leg's torques
from a :class:`~hybrid_walk.swing.SwingLaw`.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from hybrid_walk.capture import (
    StepAdjuster,
    StepAdjustmentParams,
    error_growth_rate,
    lipm_acceleration_bounds,
)
from hybrid_walk.cross_step import (
    CrossStep,
    CrossStepParams,
    clear_waypoint,
    cross_call,
    crossed_foothold,
    landing_clear,
    lifted,
    outer_edge,
    predicted_capture,
    uncrossed_x,
    uncrossed_y,
    unrolled,
)
from hybrid_walk.dcm_plan import DcmPlanParams, DcmReference
from hybrid_walk.force_distribution import ForceDistributor, ForceQPParams
from hybrid_walk.gait_clock import GaitClock, GaitClockParams
from hybrid_walk.ground import GroundEstimate, GroundParams
from hybrid_walk.hip_strategy import HipStrategy, HipStrategyParams, rolled
from hybrid_walk.latency import LatencyParams, StatePredictor
from hybrid_walk.mari2 import FOOT_CORNERS, MARI2
from hybrid_walk.model import RobotModel
from hybrid_walk.phase import STANCE_SIDE, SWING_SIDE, Phase, PhaseLogic, PhaseParams
from hybrid_walk.push_steps import (
    DescentGate,
    PushStepParams,
    follow_up_swing,
    inside_width,
)
from hybrid_walk.recovery import RecoveryParams, outward_excess, reach_height, recovery_swing
from hybrid_walk.references import TrunkTarget, moved, scaled_lateral
from hybrid_walk.sway_width import SwayWidth, SwayWidthParams
from hybrid_walk.swing import HybridSwing, SwingLaw, SwingState, sole_span
from hybrid_walk.trunk_control import (
    TrunkGains,
    base_acceleration,
    desired_base_wrench,
    integrate_error,
    pose_error,
    reference_acceleration,
)

Reference = Callable[[float], TrunkTarget]

#: Which legs' bias rows carry the joint friction D q-dot (``ControllerParams.bias_friction``).
BIAS_FRICTION = ("none", "stance", "swing", "both")


@dataclass(frozen=True)
class ControllerParams:
    """Parameters of the walking controller, the thesis's by default."""

    gains: TrunkGains = field(default_factory=TrunkGains)
    qp: ForceQPParams = field(default_factory=ForceQPParams)
    phase: PhaseParams = field(default_factory=PhaseParams)
    #: Change: add the swing leg's reaction H[:6, swing] * qdd_swing to (4.11), with
    #: qdd_swing from the swing leg's own dynamics under its torques. The thesis (False)
    #: neglects all leg accelerations in (4.11).
    swing_reaction: bool = False
    #: Change: consistent inverse dynamics for the stance legs, (4.23) kept whole. The
    #: stance legs' joint accelerations follow from the trunk's nu with the feet fixed
    #: (J_foot a = 0); the wrench of (4.11) and the torques of (4.20) then include
    #: H a + b for all rows, not b alone. The thesis (False) neglects H31, H32, H33 terms.
    stance_feedforward: bool = False
    #: Reading of (3.31): the listings' global b includes the joints' viscous friction
    #: D q-dot, so b_3 (stance, (4.20)) and b-hat_3 (swing, (5.1), (6.10)) compensate it.
    #: "none" (default: Pinocchio's bias, no friction), "stance", "swing" or "both" (the
    #: listings). ``joint_friction`` is D [N m s/rad], Appendix A's 5.
    bias_friction: str = "none"
    joint_friction: float = MARI2.joint_friction  # [N m s/rad]
    #: Reading of ``stepdivider = 100`` (Appendix A's listing): H and b are recomputed
    #: every ``model_refresh`` controller ticks (plant steps at ``run.control_every`` = 1)
    #: and held in between, the bias of every row with them: the base rows of (4.11), the
    #: stance and swing rows, and the D q-dot of ``bias_friction``. Kinematics, Jacobians
    #: and the centre-of-mass Jacobian (so the virtual-gravity increment of (5.1), (6.10))
    #: are current. 1 (default): every tick.
    model_refresh: int = 1
    #: Change (issue 12): after a touchdown, the landed foot takes its share of (4.19)
    #: over this time [s] instead of at once (0: the thesis, at once): its forces are
    #: weighted in (4.19) by (1 - s) / s, s the elapsed share of the time (see
    #: ``WalkingController._load_scale``); whole-body QP controllers ramp the weights of
    #: new contacts alike (Koolen et al., "Design of a momentum-based control framework
    #: and application to the humanoid robot Atlas", IJHR 13(1), 2016).
    load_transfer_time: float = 0.0
    #: Change (issue 12): the load-transfer ramp only after a nominal touchdown: not after
    #: a swing the step adjustment moved (a foothold shift), the step timing ended early
    #: or the recovery started (``StepAdjuster.early``). A capture step must take the
    #: weight at once, the capture point beyond the old support (Koolen et al. 2012);
    #: the ramp's delay cost pushes on every survival map. False: every touchdown's.
    load_transfer_nominal_only: bool = False
    #: Change (issue 12): the actuation latency the controller assumes, compensated by
    #: predicting the state over it (:mod:`hybrid_walk.latency`); 0 s (default): none.
    latency: LatencyParams = field(default_factory=LatencyParams)
    #: Change (issue 12): terrain-relative references from a ground estimate of the
    #: stance feet's contact (:mod:`hybrid_walk.ground`); off by default (absolute z).
    ground: GroundParams = field(default_factory=GroundParams)
    #: Change (issue 12): capture-point step adjustment, step timing and the trunk
    #: reference re-anchored to the footholds (:mod:`hybrid_walk.capture`); off by default.
    step_adjustment: StepAdjustmentParams = field(default_factory=StepAdjustmentParams)
    #: Change (issue 12): the trunk reference's clock waits for a late swing
    #: (:mod:`hybrid_walk.gait_clock`); off by default (the reference at t).
    gait_clock: GaitClockParams = field(default_factory=GaitClockParams)
    #: Change (issue 12): the sway scaled to the measured stance width
    #: (:mod:`hybrid_walk.sway_width`); off by default (``gain`` 0).
    sway_width: SwayWidthParams = field(default_factory=SwayWidthParams)
    #: Change (issue 12): N-step recovery, a capture step started from double support
    #: when the capture point leaves it (:mod:`hybrid_walk.recovery`); off by default.
    recovery: RecoveryParams = field(default_factory=RecoveryParams)
    #: Change (issue 12): the hip strategy in roll, the trunk's roll reference against a
    #: lateral capture point beyond the support (:mod:`hybrid_walk.hip_strategy`); off.
    hip: HipStrategyParams = field(default_factory=HipStrategyParams)
    #: Change (issue 12): the steps of a push along the walk (:mod:`hybrid_walk.push_steps`),
    #: needing ``step_adjustment``: ``descent_reach`` / ``descent_wait``, a pushed swing's
    #: descent held until the foot nears its foothold; ``follow_error``, the DCM error
    #: along x above which a pushed swing is a capture step, decided at the step timing's
    #: call, and, for such a step, ``capture_width`` (its foothold that far beside the
    #: stance foot), ``weight_shift`` (the trunk reference's y onto the landed foot in the
    #: double support after it), ``weight_shift_swing`` (and onto the foothold during the
    #: swing), ``follow_steps`` (the other foot steps at once, needs ``recovery``),
    #: ``descent_along`` (the descent gate for a push along the walk only) and
    #: ``along_from_double`` (False: a step requested from double support is not one);
    #: all off by default.
    push_steps: PushStepParams = field(default_factory=PushStepParams)
    #: Change (issue 12): crossed capture steps, the swing foot placed across beyond the
    #: stance foot on a path clear of it, the next step uncrossing
    #: (:mod:`hybrid_walk.cross_step`); off by default; needs ``recovery``.
    cross: CrossStepParams = field(default_factory=CrossStepParams)
    #: Change (issue 12): after a capture step, the trunk reference's x, y from a DCM plan
    #: over the actual footholds, handed back to the offset reference
    #: (:mod:`hybrid_walk.dcm_plan`); off by default; needs ``step_adjustment``.
    dcm_plan: DcmPlanParams = field(default_factory=DcmPlanParams)

    def __post_init__(self) -> None:
        if self.dcm_plan.enabled and not self.step_adjustment.enabled:
            raise ValueError("controller.dcm_plan needs controller.step_adjustment.enabled")
        if self.dcm_plan.enabled and self.gait_clock.enabled:  # (its supports on t's sway)
            raise ValueError("controller.dcm_plan needs controller.gait_clock off")
        if self.cross.enabled and not self.step_adjustment.enabled:
            raise ValueError("controller.cross needs controller.step_adjustment.enabled")
        if self.cross.enabled and not self.recovery.enabled:  # (its requested steps)
            raise ValueError("controller.cross needs controller.recovery.enabled")
        if self.cross.enabled and self.cross.resume_x and self.dcm_plan.enabled:
            # (the plan would take the re-anchoring for the step's own deviation)
            raise ValueError("controller.cross.resume_x with controller.dcm_plan is not supported")
        if self.recovery.enabled and not self.step_adjustment.enabled:
            raise ValueError("controller.recovery needs controller.step_adjustment.enabled")
        if self.hip.enabled and not self.step_adjustment.enabled:
            raise ValueError("controller.hip needs controller.step_adjustment.enabled")
        push = self.push_steps
        for name in ("follow_error", "capture_width", "weight_shift", "descent_reach"):
            if getattr(push, name) is not None and not self.step_adjustment.enabled:
                raise ValueError(
                    f"controller.push_steps.{name} needs controller.step_adjustment.enabled"
                )
        if push.follow_steps > 0 and not (push.follows and self.recovery.enabled):
            raise ValueError(
                "controller.push_steps.follow_steps > 0 needs controller.push_steps.follow_error"
                " and controller.recovery.enabled"
            )
        if self.gait_clock.double_wait_x and self.phase.support_x_margin is None:
            raise ValueError(  # (the phase logic holds no double support for x without it)
                "controller.gait_clock.double_wait_x needs controller.phase.support_x_margin"
            )
        recovery = self.recovery
        if recovery.leg_reach is None and self.cross.leg_reach is None:  # no cap to act on
            if recovery.leg_reach_ground != "estimate":
                raise ValueError(
                    "controller.recovery.leg_reach_ground needs controller.recovery.leg_reach"
                    " (or controller.cross.leg_reach)"
                )
            if recovery.leg_reach_rate is not None:
                raise ValueError(
                    "controller.recovery.leg_reach_rate needs controller.recovery.leg_reach"
                    " (or controller.cross.leg_reach)"
                )
        if self.ground.edges.reanchor > 0.0 and not self.step_adjustment.enabled:
            raise ValueError(
                "controller.ground.edges.reanchor > 0 needs controller.step_adjustment.enabled"
            )
        if self.bias_friction not in BIAS_FRICTION:
            raise ValueError(
                f"bias_friction must be one of {BIAS_FRICTION}, got {self.bias_friction!r}"
            )
        if not (isinstance(self.model_refresh, int) and self.model_refresh >= 1):
            raise ValueError(f"model_refresh must be an integer >= 1, got {self.model_refresh!r}")
        if not (np.isfinite(self.joint_friction) and self.joint_friction >= 0.0):
            raise ValueError(f"joint_friction must be finite and >= 0, got {self.joint_friction}")
        if not (np.isfinite(self.load_transfer_time) and self.load_transfer_time >= 0.0):
            raise ValueError(
                f"load_transfer_time must be finite and >= 0, got {self.load_transfer_time}"
            )
        if self.load_transfer_nominal_only and not (
            self.load_transfer_time > 0.0 and self.step_adjustment.enabled
        ):  # (without either, the flag would change nothing)
            raise ValueError(
                "load_transfer_nominal_only needs load_transfer_time > 0 and "
                "controller.step_adjustment.enabled"
            )


@dataclass
class ControlOutput:
    """What one tick computed."""

    tau: np.ndarray  # joint torques [N m], Pinocchio's joint order
    phase: Phase
    forces: np.ndarray  # planned corner forces on the robot, world [N], (8, 3), 0 off-support
    qp_status: int
    qp_solve_time: float  # [s]
    wrench: np.ndarray  # u_E,ref of (4.11), base-frame rows
    wrench_residual: np.ndarray  # K' f - u_E,ref
    swing_gravity: np.ndarray  # thesis-sign virtual gravity of the swing law (3,)
    target: TrunkTarget


#: The force columns of K' of each foot in double support (3 per corner, right first).
CORNER_COLUMNS = {"r": slice(0, 12), "l": slice(12, 24)}
#: The corners (right 1..4, left 1..4) of each support.
CORNERS = {Phase.DOUBLE: slice(0, 8), Phase.RIGHT: slice(0, 4), Phase.LEFT: slice(4, 8)}


class WalkingController:
    """Thesis controller over a :class:`RobotModel` (its own ``pin.Data``).

    Args:
        reference: trunk reference, t -> :class:`TrunkTarget` (world).
        swing_law: torques of the swing leg; :class:`HybridSwing` (chapter 6) by default.
        params: gains, QP and phase parameters.
        model: the controller's model; a new :class:`RobotModel` by default.
        walk_direction: +1 forward, -1 backward (sign of d in (6.1)); from the reference
            if it has a ``speed``.

    """

    def __init__(
        self,
        reference: Reference,
        swing_law: SwingLaw | None = None,
        params: ControllerParams | None = None,
        model: RobotModel | None = None,
        walk_direction: float | None = None,
    ) -> None:
        self.reference = reference
        self.swing_law: SwingLaw = HybridSwing() if swing_law is None else swing_law
        self.params = ControllerParams() if params is None else params
        self.model = RobotModel() if model is None else model
        self.phase_logic = PhaseLogic(self.params.phase)
        self._drift_data = self.model.model.createData()  # for Jdot v (stance_feedforward)
        self.distributor = ForceDistributor(self.params.qp)
        speed = getattr(reference, "speed", 0.0)
        self.direction = (
            walk_direction if walk_direction is not None else (-1.0 if speed < 0 else 1.0)
        )
        m = self.model
        self._legs = {s: m.leg_v_indices(s) for s in ("r", "l")}
        self._joint = {s: self._legs[s] - 6 for s in ("r", "l")}  # indices in tau
        #: Wall time [s] summed over ticks: model terms, QP build, QP solve, swing law, the
        #: latency's state prediction, all.
        self.timing = dict.fromkeys(
            ("model", "qp_build", "qp_solve", "swing", "predict", "total", "ticks"), 0.0
        )
        # Rows of J_corners (3 per corner) of each support: slices, so no copies.
        self._rows = {p: slice(3 * c.start, 3 * c.stop) for p, c in CORNERS.items()}
        self._ticks = 0
        self._last_t: float | None = None
        self._last: ControlOutput | None = None
        self._swing_memory: dict = {}  # stateful swing laws' memory, this controller's own
        #: The integral term of (4.10) (``gains.Ki``), world [m/s^2], [rad/s^2].
        self.trunk_integral = np.zeros(6)
        friction = self.params.bias_friction
        self._friction_stance = friction in ("stance", "both")
        self._friction_swing = friction in ("swing", "both")
        self._held = self.params.model_refresh > 1
        self._about_com = self.params.qp.moment_point == "com"
        self._v_bias = np.zeros(self.model.model.nv)  # v of the last H, b refresh
        latency = self.params.latency
        #: The state predictor over the assumed actuation latency (``params.latency``).
        self.predictor = (
            StatePredictor(
                self.model.model,
                dict(zip(m.sides, m.sole_ids, strict=True)),
                latency,
                self.params.joint_friction,
            )
            if latency.active
            else None
        )
        #: The ground under the feet (``params.ground``), None when off.
        self.ground = GroundEstimate(self.params.ground) if self.params.ground.enabled else None
        if self.ground is not None and self.ground.edges is not None:  # (edges.down_edges)
            self.ground.edges.direction = self.direction
        #: Capture-point step adjustment (``params.step_adjustment``), None when off.
        self.step_adjuster: StepAdjuster | None = None
        if self.params.step_adjustment.enabled:
            if not hasattr(self.swing_law, "foothold_xy"):
                raise ValueError(
                    "controller.step_adjustment needs a swing law with a foot target "
                    f"(foothold_xy), not {type(self.swing_law).__name__}"
                )
            self.step_adjuster = StepAdjuster(self.params.step_adjustment, self.model.robot.gravity)
        #: The reference clock that waits for late swings (``params.gait_clock``), None when off.
        self.gait_clock = (
            GaitClock(self.params.gait_clock) if self.params.gait_clock.enabled else None
        )
        #: The sway scaled to the stance width (``params.sway_width``), None when off.
        self.sway_width = (
            SwayWidth(self.params.sway_width) if self.params.sway_width.enabled else None
        )
        self._sole_span = sole_span(self.model)  # the sole's heel and toe [m]
        self._sole_half_width = max(abs(c[1]) for c in self.model.robot.corners)  # [m]
        #: The DCM reference after capture steps (``params.dcm_plan``), None when off.
        self.dcm: DcmReference | None = None
        if self.params.dcm_plan.enabled:
            self.dcm = DcmReference(self.params.dcm_plan, reference, self.model.robot.gravity)
        #: The hip strategy in roll (``params.hip``), None when off.
        self.hip = HipStrategy(self.params.hip) if self.params.hip.enabled else None
        #: Crossed capture steps (``params.cross``), None when off.
        self.cross = CrossStep(self.params.cross) if self.params.cross.enabled else None
        #: The last swing's nominal foothold (x, y) with the reference's offset [m].
        self._nominal_foothold: np.ndarray | None = None
        #: The share of edge steps' excess not yet in the reference's offset [m].
        self._edge_pending = 0.0
        #: The pushed swing's descent gate (``params.push_steps``), None when off.
        self._descent_gate = (
            DescentGate(self.params.push_steps) if self.params.push_steps.gates_descent else None
        )
        #: Whether the last touchdown ended a pushed swing, and the follow-up steps since
        #: the push (``push_steps.follow_error``).
        self._landed_pushed = False
        self._follow_chain = 0
        #: The step timing's call (``adjuster.early_since``) the push's decision belongs
        #: to, and the decision: |e_x| > ``push_steps.follow_error`` at that call.
        self._along_call: float | None = None
        self._along = False
        #: The last call in single support and its swing's lowest corner then [s, m].
        self._call_height = (-math.inf, math.inf)
        #: The swing foot's highest lowest corner in this swing, keyed on its start
        #: ([swing start, height] [s, m]), and the step timing's call (``early_since``)
        #: found late, within ``step_adjustment.late_call_height`` of landing.
        self._swing_peak = [-math.inf, 0.0]
        self._late_call: float | None = None
        #: The DCM errors of the last ``late_call_window`` in single support ([t, e], [s,
        #: m]), for ``late_call_growth`` (kept only with it set).
        self._error_history: collections.deque = collections.deque()
        #: Whether the last touchdown ended a swing the step adjustment changed.
        self._adjusted_touchdown = False
        self._reach_drop = 0.0  # the leg-reach cap's drop below the reference [m]

    def compute(
        self, t: float, q: np.ndarray, v: np.ndarray, normal_forces: np.ndarray
    ) -> ControlOutput:
        """Joint torques at time t [s] from (q, v) and the sensed corner normal forces [N] (8,).

        With an assumed latency d (``params.latency``) the torques are those for the state
        predicted at t + d, when they act (:class:`~hybrid_walk.latency.StatePredictor`).
        """
        predictor = self.predictor
        if predictor is None:
            return self._compute(t, q, v, normal_forces)
        # The feet held over the delay: the last tick's support, and a swinging foot that
        # already touches the ground (the soft landing's light contact before touchdown).
        phase = Phase.DOUBLE if self._last is None else self._last.phase
        held = self.params.latency.contact_force
        stance = tuple(
            side
            for side, corners in FOOT_CORNERS.items()
            if phase == Phase.DOUBLE
            or STANCE_SIDE[phase] == side
            or normal_forces[corners].sum() > held
        )
        start = time.perf_counter()
        q, v = predictor.predict(q, v, stance)
        predicted = time.perf_counter() - start
        lead = self.params.latency.delay if self.params.latency.reference_ahead else 0.0
        out = self._compute(t, q, v, normal_forces, lead)
        predictor.record(t, out.tau)
        self.timing["predict"] += predicted
        self.timing["total"] += predicted
        return out

    def _compute(
        self, t: float, q: np.ndarray, v: np.ndarray, normal_forces: np.ndarray, lead: float = 0.0
    ) -> ControlOutput:
        """The tick at (q, v); the trunk reference at t + lead [s]."""
        clock = time.perf_counter
        start = clock()
        m = self.model
        refresh = self._ticks % self.params.model_refresh == 0
        m.update(q, v, dynamics=refresh)
        if refresh:  # the listing's b holds its D q-dot with the rest (bias_friction)
            self._v_bias = v
        self._ticks += 1
        dt = 0.0 if self._last_t is None else t - self._last_t
        self._last_t = t
        after_model = clock()
        R = m.data.oMi[1].rotation
        logic = self.phase_logic
        if self.gait_clock is None:
            target = self.reference(t + lead)
            if self.dcm is not None:  # the sway's y on the plan's clock (dcm_plan.retime)
                target = self.dcm.with_sway(target, t + lead)
        else:
            target = self._waiting_reference(t, normal_forces, lead)
        if self.sway_width is not None:  # about the sway's own centre, before the offset
            self.sway_width.update(t, m.sole_in_world, logic.phase == Phase.DOUBLE)
            offset_y = 0.0 if self.step_adjuster is None else float(self.step_adjuster.offset[1])
            centre = float(getattr(self.reference, "y0", 0.0))
            target = self.sway_width.apply(target, centre, offset_y)
        adjuster = self.step_adjuster
        early, request = False, None
        if adjuster is not None:  # (x, y): the reference re-anchored to the footholds
            if self._edge_pending != 0.0:  # the edge steps' share (edges.reanchor)
                self._reanchor_step(dt)
            if adjuster.follows_slip:  # and moved with their slip
                last = logic.phase
                stance = (last != Phase.LEFT, last != Phase.RIGHT)
                adjuster.follow_slip(m.sole_in_world, normal_forces, stance)
            target, early = self._adjust_step(t, target, R, v)
            watch = adjuster.params.late_call_height is not None
            watch = watch or adjuster.params.late_call_growth is not None
            watch = watch or self.params.push_steps.reach_below is not None
            if watch and logic.phase != Phase.DOUBLE:
                self._watch_late_call(t, logic.phase)
            if self.params.recovery.enabled and logic.phase == Phase.DOUBLE:
                request = self._recovery_request(t)
        if logic.keep == Phase.DOUBLE and self._cross_settled(t):
            logic.keep = None  # the double support after a crossed step ends: uncrossing
        touchdowns = len(logic.touchdowns)
        along = None
        if logic.params.support_x_margin is not None:  # the CoM over the new stance foot
            xi_x = float(adjuster.xi[0]) if adjuster is not None else float(m.com[0])
            along = (xi_x, m.corner_in_world[:, 0], self.direction)
        phase = logic.update(t, q[1], m.corner_in_world[:, 1], normal_forces, early, request, along)
        if request is not None and phase == request:  # a requested step: a pushed swing
            adjuster.early, adjuster.early_since = True, t
        if adjuster is not None and adjuster.early and self.params.push_steps.follows:
            self._pushed_along()  # decided once, at the step timing's call
        if adjuster is not None and len(logic.touchdowns) > touchdowns:
            side = logic.touchdowns[-1][1]
            # This touchdown ends an adjusted swing (its foothold moved, or ended early).
            self._adjusted_touchdown = adjuster.early or any(adjuster.shift.tolist())
            push = self.params.push_steps
            if push.follows:
                self._landed_pushed = adjuster.early
                if not adjuster.early:
                    self._follow_chain = 0
                    self._along = False
            if self.params.recovery.reanchor_landed and self._nominal_foothold is not None:
                # The reference takes the foothold's shift where the foot landed, not
                # where it was sent (a pushed swing may land short of its target).
                landed = m.sole_in_world[0 if side == "r" else 1, 0:2]
                if any(adjuster.shift.tolist()):
                    adjuster.shift = landed - self._nominal_foothold
            edge_moved = self._swing_memory.pop(f"edge_moved_{side}", None)  # this swing's
            if edge_moved is not None and edge_moved == logic.swing_start:
                self._reanchor_to_edge_step(target, side)
            cross = self.cross
            if (
                cross is not None
                and side == cross.uncrossing
                and cross.params.uncross_x == "behind"
            ):
                adjuster.shift = np.array([0.0, float(adjuster.shift[1])])
            if self.dcm is not None:  # (the plan's deviations: the adjuster before the touchdown)
                dcm_before = (adjuster.offset.copy(), adjuster.shift.copy(), self._nominal_foothold)
            adjuster.touchdown(t, side)
            if self.cross is not None:
                crossed = self.cross.crossing == side
                uncrossed = self.cross.uncrossing == side
                if uncrossed and self.params.cross.recentre:
                    # the sway's centre (y = 0 with the offset) on the feet's midpoint
                    adjuster.offset[1] = float(m.sole_in_world[0:2, 1].mean())
                if uncrossed and self.params.cross.resume_x:  # the gait's x from the held x
                    back = self.params.cross.onto_x
                    held = float(m.sole_in_world[self._holding_index(), 0])
                    delta = held - self.direction * back - float(target.position[0])
                    adjuster.offset[0] += delta
                    position = target.position.copy()  # this tick's target moves with it
                    position[0] += delta
                    target = moved(target, position)
                if uncrossed and self.params.cross.catch_up:
                    self.cross.follow = side  # the rear foot steps again, to the front
                if uncrossed and self.params.cross.resettle > 0.0:
                    self.cross.uncrossed_at = t  # both feet loaded before the next swing
                self.cross.touchdown(side)
                kept = crossed or self.cross.uncrossed_at is not None
                logic.keep = Phase.DOUBLE if kept else None  # the crossed foot loaded
            if self.dcm is not None and (
                self._adjusted_touchdown or self.params.dcm_plan.trigger == "always"
            ):
                self._start_dcm_plan(t, side, *dcm_before, target.position[0:2])
            self._nominal_foothold = None  # the next swing's, once it has computed it
        if self.params.push_steps.weight_shift is not None:
            target = self._weight_shift(target, phase)
        if self.cross is not None and self.cross.held is not None and self.params.cross.onto:
            target = self._onto_crossed(target)
        if self.ground is not None:  # z: the trunk's height above the estimated ground
            support = ("r", "l") if phase == Phase.DOUBLE else (STANCE_SIDE[phase],)
            self.ground.update(t, support, m.corner_in_world, normal_forces, target.position)
            target = self.ground.relative_target(target)
        if self.hip is not None:  # the trunk rolled toward a sideways push,
            # before the leg-reach cap, which sees the rolled trunk's position
            single = phase != Phase.DOUBLE  # the stance foot's corners' y, its outer side
            stance_y = m.corner_in_world[CORNERS[phase], 1] if single else None
            outward = 1.0 if single and STANCE_SIDE[phase] == "l" else -1.0
            cross = self.cross
            if cross is not None and cross.params.hip_rate is not None and cross.active:
                # a crossed step under way catches the push: the roll back to 0
                roll = self.hip.roll = unrolled(self.hip.roll, cross.params.hip_rate * dt)
            else:
                xi_y = float(adjuster.xi[1])
                roll = self.hip.update(xi_y, stance_y, outward, adjuster.error, dt)
            if roll != 0.0:
                com = self.model.robot.trunk_com if self.params.hip.about_com else None
                position, rotation = rolled(target.position, target.rotation, roll, com)
                target = dataclasses.replace(target, position=position, rotation=rotation)
        reach = self.params.recovery.leg_reach if self.params.recovery.enabled else None
        cross = self.cross
        floor = -math.inf
        if (
            cross is not None
            and cross.params.leg_reach is not None
            and (
                cross.held is not None
                if cross.params.leg_reach_from == "touchdown"
                else cross.active
            )
        ):
            reach = cross.params.leg_reach  # the feet 0.22 m apart along x: the trunk lower
            floor = float(target.position[2]) - cross.params.max_drop
        if reach is not None:
            capped = self._reach_target(target, phase, q, R, reach, floor)
            target = self._reach_released(target, capped, dt)
        if logic.holding and self.params.phase.after_crossing == "hold" and self._last:
            # Appendix B between crossing back and touchdown: no new torque, the last held.
            last = self._last
            return dataclasses.replace(last, tau=last.tau.copy(), phase=phase, target=target)
        # (4.10), (4.11): trunk reference acceleration and the wrench the ground must give.
        gains = self.params.gains
        integral = error = None
        if gains.has_integral:
            error = pose_error(target, q[0:3], R)
            self.trunk_integral = integral = integrate_error(gains, self.trunk_integral, error, dt)
        nu = reference_acceleration(
            gains, target, q[0:3], R, R.dot(v[0:3]), R.dot(v[3:6]), integral, error
        )
        if adjuster is not None and adjuster.params.bound_acceleration:
            corners = m.corner_in_world[CORNERS[phase]]
            lo, hi = lipm_acceleration_bounds(
                m.com_view, adjuster.omega, corners, adjuster.params.cop_margin
            )
            bounded = np.minimum(np.maximum(nu[0:2], lo), hi)  # np.clip, a third of its cost
            if adjuster.params.bound_when_pushed:
                pushed = np.abs(adjuster.error) > adjuster.params.dead_band
                bounded = np.where(pushed, bounded, nu[0:2])
            if not adjuster.params.bound_outward and phase != Phase.DOUBLE:
                toward_swing = 1.0 if SWING_SIDE[phase] == "l" else -1.0
                if adjuster.error[1] * toward_swing < 0.0:
                    bounded[1] = nu[1]
            nu[0:2] = bounded
        if self.params.stance_feedforward:
            # H a + b with the base's part of a in Pinocchio's terms: (4.23) whole.
            generalized = m.H @ self._stance_acceleration(phase, base_acceleration(nu, R, v)) + m.b
            wrench = generalized[0:6]
        else:
            generalized = m.world_bias()  # the thesis's b: its joint rows are b_3
            if self._held:  # H and b held (model_refresh): the base rows' bias held too
                nu_base = (nu.reshape(2, 3) @ R).ravel()
                wrench = m.H[0:6, 0:6] @ nu_base + generalized[0:6]
            else:  # the same, the velocity term at this v (bit-identical to before)
                wrench = desired_base_wrench(m.H, m.b, nu, R, v)
        swing_tau = np.zeros(6)
        swing_g = np.zeros(3)
        if phase != Phase.DOUBLE:
            swing = SWING_SIDE[phase]
            fields = dict(
                side=swing,
                t=t,
                swing_start=logic.swing_start,
                first_step_done=logic.first_step_done,
                target=target,
                direction=self.direction,
                last_touchdown=logic.last_touchdown,
                dt=dt,
                memory=self._swing_memory,
                ground=self.ground,
            )
            if logic.requested:  # a step from double support lifts on its own (7.10) clock
                fields["last_touchdown"] = logic.swing_start
            if adjuster is None:
                state = SwingState(**fields)
            else:
                state = self._adjusted_swing(fields, phase)
            before_swing = clock()
            swing_tau, swing_g = self.swing_law(m, state)
            self.timing["swing"] += clock() - before_swing
            if self._friction_swing:  # b-hat_3 with (3.31)'s D q-dot
                swing_tau = swing_tau + self.params.joint_friction * self._v_bias[self._legs[swing]]
            if self.params.swing_reaction:
                wrench = wrench + self._swing_reaction(swing, swing_tau)
        # (4.19): corner forces of the support; (4.20): stance torques b_3 - K'' f.
        J_support = m.J_corners[self._rows[phase]]  # (3M, nv), K = J^T
        K_base = J_support[:, 0:6].T
        scale = self._load_scale(t, phase)
        if scale is not None:
            K_base = K_base * scale
        lever = None  # (4.19)'s moments about the CoM (qp.moment_point): its offset, base frame
        if self._about_com:
            lever = (m.com_view - q[0:3]) @ R
        solution = self.distributor.solve_or_fallback(K_base, wrench, lever)
        if scale is not None:
            solution.forces = solution.forces * scale
        tau = generalized[6:] - J_support[:, 6:].T @ solution.forces
        if self._friction_stance:  # b_3 with (3.31)'s D q-dot
            tau = tau + self.params.joint_friction * self._v_bias[6:]
        if phase != Phase.DOUBLE:
            tau[self._joint[SWING_SIDE[phase]]] = swing_tau
        timing = self.timing
        timing["model"] += after_model - start
        timing["qp_build"] += solution.build_time
        timing["qp_solve"] += solution.solve_time
        timing["total"] += clock() - start
        timing["ticks"] += 1
        forces = np.zeros((8, 3))
        forces[CORNERS[phase]] = solution.forces.reshape(-1, 3)
        self._last = ControlOutput(
            tau=tau,
            phase=phase,
            forces=forces,
            qp_status=solution.status,
            qp_solve_time=solution.solve_time,
            wrench=wrench,
            wrench_residual=solution.wrench_residual,
            swing_gravity=swing_g,
            target=target,
        )
        return self._last

    def _reanchor_to_edge_step(self, target: TrunkTarget, side: str) -> None:
        """The reference's x offset moved by ``edges.reanchor`` times the edge step's excess.

        The excess is the landed sole's x minus the clock's foothold of (6.1) now (the
        reference with its offset, plus (6.1)'s offset and lead, plus the step's shift).
        """
        ground, adjuster = self.ground, self.step_adjuster
        assert adjuster is not None
        if ground is None or ground.edges is None or ground.edges.params.reanchor <= 0.0:
            return
        law = self.swing_law
        clock_x = law.clock_foot_x(  # type: ignore[attr-defined]
            float(target.position[0]), self.direction
        ) + float(adjuster.shift[0])
        landed = float(self.model.sole_in_world[0 if side == "r" else 1, 0])
        self._edge_pending += ground.edges.params.reanchor * (landed - clock_x)

    def _reanchor_step(self, dt: float) -> None:
        """Move the reference's x offset toward the edge steps' pending share [m].

        At most ``edges.reanchor_rate`` dt per tick (a 12 cm jump at once flung the
        trunk forward as the trailing leg lifted).
        """
        adjuster, ground = self.step_adjuster, self.ground
        assert adjuster is not None and ground is not None and ground.edges is not None
        limit = ground.edges.params.reanchor_rate * dt
        step = min(max(self._edge_pending, -limit), limit)
        self._edge_pending -= step
        offset = adjuster.offset.copy()
        offset[0] += step
        adjuster.offset = offset

    def _waiting_reference(self, t: float, normal_forces: np.ndarray, lead: float) -> TrunkTarget:
        """The trunk reference on the gait clock's times (:mod:`hybrid_walk.gait_clock`) + lead.

        The clocks see the last tick's phase, the swing foot's sensed load now, and the
        lead of the reference (with the step adjuster's offset) over the stance sole's
        far end in the walking direction.
        """
        clock = self.gait_clock
        assert clock is not None
        s_x, s_y = clock.advance(t)
        at_x = self.reference(s_x + lead)
        at_y = None if s_y == s_x else self.reference(s_y + lead)
        phase = self.phase_logic.phase
        single = phase != Phase.DOUBLE
        load = ahead = 0.0
        # The load and the lead are read only by the waits in single support (with
        # ``single_waits``) and by ``double_max_lead`` in double: computed only for them.
        rules = clock.params
        reads_load_lead = rules.single_waits if single else rules.double_max_lead is not None
        if single and reads_load_lead:
            f = normal_forces[FOOT_CORNERS[SWING_SIDE[phase]]]
            load = math.sqrt(f @ f)
        if reads_load_lead:
            back, front = self._sole_span
            reach = front if self.direction > 0 else back
            x = float(at_x.position[0])
            if self.step_adjuster is not None:
                x += float(self.step_adjuster.offset[0])
            if single:  # the stance sole's far end
                k = 0 if STANCE_SIDE[phase] == "r" else 1
                sole_x = self.direction * float(self.model.sole_in_world[k, 0])
            else:  # the leading sole's far end
                sole_x = max(self.direction * float(p[0]) for p in self.model.sole_in_world)
            ahead = self.direction * x - sole_x - reach
        held = self.phase_logic.x_held
        hold_y = False
        if held is not None and clock.params.double_wait_x:  # at or past the sway's extreme
            outward = -1.0 if held == Phase.RIGHT else 1.0
            hold_y = float((at_x if at_y is None else at_y).velocity[1]) * outward <= 0.0
        clock.decide(t, single, load, ahead, self.phase_logic.swing_start, hold_y)
        return clock.combined(at_x, at_y)

    def _adjust_step(
        self, t: float, target: TrunkTarget, R: np.ndarray, v: np.ndarray
    ) -> tuple[TrunkTarget, bool]:
        """The reference with the step adjuster's offset, its DCM error, the step timing's call.

        Returns the re-anchored target and whether a touchdown may end the current single
        support early (:meth:`StepAdjuster.wants_early_touchdown`).
        """
        m, adjuster = self.model, self.step_adjuster
        assert adjuster is not None
        if any(adjuster.offset.tolist()):  # np.any(offset != 0) at a tenth of its cost
            position = target.position.copy()
            position[0:2] += adjuster.offset
            target = moved(target, position)
        if self.dcm is not None:  # (the DCM error then against the plan's reference)
            target = self.dcm.apply(t, target)
        com = m.com_view
        com_velocity = m.Jcom.dot(v)
        adjuster.measure(m.q[0:3], target.position, com, com_velocity, target.velocity)
        phase = self.phase_logic.phase
        if phase == Phase.DOUBLE or not adjuster.params.step_timing:
            return target, False
        k = 0 if STANCE_SIDE[phase] == "r" else 1
        xi, stance = adjuster.xi, m.corner_in_world[4 * k : 4 * k + 4]
        if self.cross is not None:  # (also over the step timing's early swing)
            self._cross_call(t, phase, xi, stance)
        recovery = self.params.recovery
        if recovery.enabled and recovery.outward_margin is not None and not adjuster.early:
            out = outward_excess(float(xi[1]), stance, SWING_SIDE[phase])
            if out > recovery.outward_margin and (
                math.hypot(*adjuster.error.tolist()) > recovery.min_error
            ):  # pushed outward: no step of the swing foot reaches xi; it comes down
                adjuster.early, adjuster.early_since = True, t
        if adjuster.params.late_call_growth is not None:
            self._note_error(t)  # (in single support)
        early = adjuster.wants_early_touchdown(
            t, self.phase_logic.swing_start, xi, stance, SWING_SIDE[phase]
        )
        if self.cross is not None and SWING_SIDE[phase] in (
            self.cross.crossing,
            self.cross.uncrossing,
        ):  # held to its touchdown, which counts only on a free path after its least time
            self.phase_logic.keep = phase
            early = early and self.cross.lands(t - adjuster.early_since)
        return target, early

    def _start_dcm_plan(
        self,
        t: float,
        side: str,
        offset: np.ndarray,
        shift: np.ndarray,
        nominal: np.ndarray | None,
        reference: np.ndarray,
    ) -> None:
        """A DCM plan from this touchdown of foot ``side`` (:class:`DcmReference.start`).

        ``offset``, ``shift``, ``nominal``: the adjuster's offset and shift and the swing's
        nominal foothold before the touchdown; ``reference``: this tick's trunk reference
        (x, y) [m]. The landed foot's deviation: where it
        landed less its nominal foothold (the shift without one); the standing foot's: 0
        along x, its sole's y less its nominal y of (6.1) (hip y plus the offset's).
        """
        m, adjuster = self.model, self.step_adjuster
        assert self.dcm is not None and adjuster is not None
        k = 0 if side == "r" else 1
        landed = m.sole_in_world[k, 0:2]
        deviation = shift if nominal is None else landed - nominal
        other = "l" if side == "r" else "r"
        nominal_y = m.robot.hip_offset[other][1] + float(offset[1])
        standing = np.array([0.0, float(m.sole_in_world[1 - k, 1]) - nominal_y])
        change = adjuster.offset - offset
        com_z = float(m.com_view[2])
        self.dcm.start(t, side, deviation, standing, change, com_z, m.q[0:2], reference)

    def _watch_late_call(self, t: float, phase: Phase) -> None:
        """Note a step timing's call made while the swing foot lands (``late_call_height``).

        Tracks the swing foot's lowest corner above the ground estimate (or z = 0) over
        the swing; a call (``adjuster.early_since`` = t) with the foot, once above the
        height, back below it is late: :meth:`_adjusted_swing` then places its foothold on
        the current DCM error, without ``capture_duration``'s prediction (it still ends
        early and lands by ``swing.push_landing_*``). With ``late_call_growth``, a call
        whose DCM error grows slower than that share of omega is late too, at any height.
        """
        adjuster = self.step_adjuster
        assert adjuster is not None
        k = 1 if SWING_SIDE[phase] == "l" else 0
        corners = self.model.corner_in_world[4 * k : 4 * k + 4]
        ground = self.ground  # the heights above it, or above z = 0 without one
        height = min(corners[:, 2].tolist() if ground is None else ground.heights_above(corners))
        peak, start = self._swing_peak, self.phase_logic.swing_start
        if peak[0] != start:
            peak[0], peak[1] = start, height
        peak[1] = max(peak[1], height)
        limit = adjuster.params.late_call_height
        growth = adjuster.params.late_call_growth
        if adjuster.early and adjuster.early_since == t:
            self._call_height = (t, height)  # (push_steps.reach_below)
            late = limit is not None and peak[1] > limit > height
            if growth is not None and not late:  # (late_call_growth: whatever the height)
                late = self._error_growth() < growth * adjuster.omega
            if limit is not None or growth is not None:
                self._late_call = t if late else None

    def _note_error(self, t: float) -> None:
        """Keep the DCM error at t [s] and the last one ``late_call_window`` old or more.

        Both of this single support: an older support's error is no growth of this one's.
        """
        adjuster = self.step_adjuster
        assert adjuster is not None
        history = self._error_history
        start = self.phase_logic.swing_start
        while history and history[0][0] < start:
            history.popleft()
        history.append((t, adjuster.error.copy()))
        since = t - adjuster.params.late_call_window
        while len(history) > 2 and history[1][0] <= since:
            history.popleft()

    def _error_growth(self) -> float:
        """The DCM error's growth rate over ``late_call_window`` (:func:`error_growth_rate`).

        +inf (a diverging error: the call predicts) without two samples yet.
        """
        history = self._error_history
        if len(history) < 2:
            return math.inf
        (t0, e0), (t1, e1) = history[0], history[-1]
        if not t1 > t0:
            return math.inf
        return error_growth_rate(e1, e0, t1 - t0)

    def _reach_target(
        self,
        target: TrunkTarget,
        phase: Phase,
        q: np.ndarray,
        R: np.ndarray,
        reach: float,
        floor: float = -math.inf,
    ) -> TrunkTarget:
        """The trunk target no higher than every support leg reaches at the share ``reach``.

        :func:`~hybrid_walk.recovery.reach_height` of each support foot, its hip at the
        trunk frame's origin plus its offset (Appendix A), its hip-to-ankle length the
        thigh and shank (L3 + L4) times ``leg_reach``, its ankle L6 above the sole taken
        on the ground (z = 0, or the ground estimate): a foot rolled onto its toe raises
        its sole frame, not the reach its leg needs.
        """
        m = self.model
        robot = m.robot
        ankle = robot.leg[-1].a
        leg = reach * (robot.leg_length - ankle)
        sides = ("r", "l") if phase == Phase.DOUBLE else (STANCE_SIDE[phase],)
        top = math.inf
        for side in sides:
            k = 0 if side == "r" else 1
            hip = q[0:3] + R @ np.asarray(robot.hip_offset[side])
            sole = m.sole_in_world[k].copy()  # on the ground: a foot rolled on its toe
            if self.params.recovery.leg_reach_ground == "corners":  # its own tread
                sole[2] = min(m.corner_in_world[4 * k : 4 * k + 4, 2].tolist())
            else:
                sole[2] = 0.0 if self.ground is None else self.ground.height(sole[0], sole[1])
            top = min(top, reach_height(hip, sole, leg, ankle))
        if top >= target.position[2]:
            return target
        position = target.position.copy()
        position[2] = max(top, floor)  # (no lower than ``floor`` [m])
        return dataclasses.replace(target, position=position)

    def _reach_released(self, target: TrunkTarget, capped: TrunkTarget, dt: float) -> TrunkTarget:
        """``capped`` (:meth:`_reach_target`) with its drop given back at a bounded rate.

        With ``recovery.leg_reach_rate`` r [m/s], the drop below ``target``'s z is
        d_k = max(cap_k, d_(k-1) - r dt) (dt [s] since the last tick): a new cap acts at
        once, a released one rises at most at r. None: ``capped`` as it is.
        """
        rate = self.params.recovery.leg_reach_rate
        if rate is None:
            return capped
        z = float(target.position[2])
        cap = z - float(capped.position[2])  # this tick's drop
        drop = self._reach_drop = max(cap, self._reach_drop - rate * dt)
        if drop > cap:
            position = target.position.copy()
            position[2] = z - drop
            capped = dataclasses.replace(target, position=position)
        return capped

    def _pushed_along(self) -> bool:
        """Whether the pushed swing is a push along the walk (``push_steps.follow_error``).

        |e_x| > ``follow_error`` at the step timing's call, decided once per call (keyed
        on ``adjuster.early_since``: re-testing it every tick chattered as |e_x| crossed
        the threshold) and kept for that swing and the double support after it; a
        touchdown that was not early resets it.
        """
        adjuster, follow = self.step_adjuster, self.params.push_steps.follow_error
        assert adjuster is not None
        if follow is None:
            return False
        if adjuster.early and self._along_call != adjuster.early_since:
            self._along_call = adjuster.early_since
            self._along = abs(float(adjuster.error[0])) > follow
            if self.phase_logic.requested and not self.params.push_steps.along_from_double:
                self._along = False  # a step from double support (along_from_double)
        return self._along

    def _weight_shift(self, target: TrunkTarget, phase: Phase) -> TrunkTarget:
        """The trunk reference's y on the next support (``push_steps.weight_shift``).

        y = y_n + share (y_ref - y_n) (:func:`~hybrid_walk.references.scaled_lateral`),
        for a push along the walk (:meth:`_pushed_along`, decided at the step timing's
        call). In single support (``weight_shift_swing``), while the swing ends early:
        y_n is the pushed swing's foothold (its nominal foothold plus the adjuster's
        shift), from the swing's second tick on (the first has no foothold yet). In the
        double support after a pushed touchdown: y_n is the landed sole's y; ended by the
        next single support. With y_n fixed, the velocity and acceleration along y are the
        reference's times the share (the derivative of the blend).
        """
        params, adjuster = self.params.push_steps, self.step_adjuster
        assert adjuster is not None and params.weight_shift is not None
        if phase != Phase.DOUBLE:
            self._landed_pushed = False
            foothold = self._nominal_foothold
            if not (params.weight_shift_swing and adjuster.early) or foothold is None:
                return target
            onto = float(foothold[1] + adjuster.shift[1])
        elif self._landed_pushed:
            landed = self.phase_logic.touchdowns[-1][1]
            onto = float(self.model.sole_in_world[0 if landed == "r" else 1, 1])
        else:
            return target
        if not self._pushed_along():
            return target
        return scaled_lateral(target, onto, params.weight_shift)

    def _recovery_request(self, t: float) -> Phase | None:
        """In double support, the single support a capture step needs, or None.

        :func:`~hybrid_walk.recovery.recovery_swing` on the adjuster's capture point and
        DCM error of this tick and the trunk's x, no sooner than ``recovery.delay`` after
        the last touchdown; the stepping foot's other is the stance.
        """
        m, adjuster, logic = self.model, self.step_adjuster, self.phase_logic
        assert adjuster is not None
        if logic.touchdowns and t - logic.last_touchdown < self.params.recovery.delay:
            return None
        params = self.params.recovery
        swing = None
        if self._landed_pushed:  # the step after a capture step, at once (push_steps)
            swing = follow_up_swing(
                logic.touchdowns[-1][1],
                self._follow_chain,
                adjuster.error,
                self.params.push_steps,
            )
            if swing is not None:
                self._landed_pushed = False
                self._follow_chain += 1
        cross = self.cross
        if swing is None and cross is not None:
            if cross.uncrossing is not None:  # the step after a crossed one, requested
                swing = cross.uncrossing
            elif cross.follow is not None and logic.keep is None:  # (after ``resettle``)
                # the uncrossed foot again (``catch_up``)
                swing, cross.follow, cross.catching = cross.follow, None, cross.follow
            elif self.params.cross.double:
                swing = self._cross_call_double(t)
            if swing is not None:  # its stance may be the support that just ended early
                logic.allow(Phase.RIGHT if swing == "l" else Phase.LEFT)
        if swing is None:
            swing = recovery_swing(
                adjuster.xi,
                adjuster.error,
                m.corner_in_world,
                params,
                float(m.q[0]),
                adjuster.omega,
            )
        if swing is None:
            return None
        return Phase.RIGHT if swing == "l" else Phase.LEFT

    def _adjusted_swing(self, fields: dict, phase: Phase) -> SwingState:
        """The swing state of ``fields`` with the capture-point shift and the step timing's descent.

        The shift is placed from the nominal target with the reference's lateral offset only
        (:meth:`HybridSwing.foothold_xy`, no state built for it; the state built once: a
        third of the cost of dataclasses.replace).
        """
        m, adjuster = self.model, self.step_adjuster
        assert adjuster is not None
        lateral = np.array([0.0, adjuster.offset[1]])
        # (6.1)'s x, y with the lateral offset: its z (a ground height) is not needed here.
        nominal = np.array(self.swing_law.foothold_xy(m, fields, lateral))  # type: ignore[attr-defined]
        k = 0 if STANCE_SIDE[phase] == "r" else 1
        side = 1.0 if fields["side"] == "l" else -1.0
        self._nominal_foothold = nominal  # (it holds the lateral offset)
        # A call made as the foot lands (late_call_height): no prediction of its foothold.
        late = adjuster.early and self._late_call == adjuster.early_since
        shift = adjuster.swing_shift(
            nominal[0:2], m.sole_in_world[k, 0:2], side, fields["t"], predict=not late
        )
        push = self.params.push_steps
        if push.capture_width is not None and adjuster.early and self._pushed_along():
            width, stance_y = push.capture_width, float(m.sole_in_world[k, 1])
            apart = abs(float(nominal[0] + shift[0] - m.sole_in_world[k, 0]))
            if push.capture_inside is not None and apart >= push.capture_apart:
                half = self._sole_half_width  # the landed sole holds xi_y (inside_width)
                width = inside_width(float(adjuster.xi[1]), stance_y, side, half, push)
            y = stance_y + side * width  # a push along
            shift = np.array([shift[0], y - float(nominal[1])])  # the walk: a narrow step
            adjuster.shift = shift
        descent = adjuster.early_since if adjuster.early else None
        if descent is not None and self.phase_logic.requested:  # it lifts first
            descent += self.params.recovery.lift_time
        cross, xy_gain, xy_axes = self.cross, None, "xy"
        gz_high, lift_height = None, None
        if push.reach_gain is not None and adjuster.early and self._pushed_along():
            call, height = self._call_height  # (a call from double support: not low)
            low = push.reach_below is None or (
                call == adjuster.early_since and height < push.reach_below
            )
            if low:  # (reach_below: a swing called low, near its touchdown, only)
                xy_gain = push.reach_gain  # the capture swing's x, y in task space
                xy_axes = push.reach_axes
        if cross is not None and fields["side"] in (cross.crossing, cross.uncrossing):
            params = self.params.cross
            xy_gain = params.swing_gain if cross.crossing else params.uncross_gain
            xy_axes = "xy"
            shift = self._cross_shift(nominal[0:2], shift, phase, fields["side"])
            if not cross.crossing:
                gz_high, lift_height = params.uncross_gz, params.uncross_height
            if adjuster.early:  # (the uncrossing's call comes on its swing's second tick)
                lift = params.travel_time if cross.crossing else params.uncross_time
                descent = adjuster.early_since + lift
                if cross.uncrossing and params.descent_clear:  # and over its foothold
                    descent = max(descent, cross.direct_since)
        edge_gain = self.params.ground.edges.crossing_x_gain
        if edge_gain is not None and xy_gain is None and self._crossing(fields):
            xy_gain, xy_axes = edge_gain, "x"  # (edges.crossing_x_gain)
        gate = self._descent_gate
        if gate is not None and push.descent_along and not self._pushed_along():
            gate = None  # only a push along the walk's swings wait (descent_along)
        if descent is not None and gate is not None and fields["t"] >= descent:
            swing_k = 1 - k  # the descent waits for the foot to near its foothold
            foothold = nominal[0:2] + shift
            descent = gate.descent(descent, fields["t"], m.sole_in_world[swing_k, 0:2], foothold)
        return SwingState(
            **fields,
            foot_shift=lateral + shift,
            descent_start=descent,
            xy_gain=xy_gain,
            gz_high=gz_high,
            lift_height=lift_height,
            xy_axes=xy_axes,
        )

    @staticmethod
    def _crossing(fields: dict) -> bool:
        """True if this tick's swing crosses a known edge (the swing law's edge plan)."""
        plan = fields["memory"].get(f"edge_{fields['side']}")
        return plan is not None and plan[0] == fields["swing_start"] and bool(plan[1])

    def _cross_foothold(
        self, stance_side: str, swing: str, outward: float, nominal_x: float | None = None
    ) -> np.ndarray | None:
        """:func:`~hybrid_walk.cross_step.crossed_foothold` for this tick's state, or None."""
        m, adjuster = self.model, self.step_adjuster
        assert adjuster is not None
        k = 0 if stance_side == "r" else 1
        sole = m.sole_in_world[k]
        hip = self._hip(swing)
        return crossed_foothold(
            float(adjuster.xi[1]),
            adjuster.omega,
            sole[0:2],
            m.corner_in_world[4 * k : 4 * k + 4, 1],
            outward,
            self.direction,
            float(sole[0]) if nominal_x is None else nominal_x,
            hip[0:2],
            float(hip[2] - sole[2]),
            m.robot.limits.upper[2],
            self.params.cross,
        )

    def _hip(self, side: str) -> np.ndarray:
        """The hip (D-H frame 0) of leg ``side`` at this tick's state, world [m]."""
        m = self.model
        return m.q[0:3] + m.data.oMi[1].rotation @ np.asarray(m.robot.hip_offset[side])

    def _holding_index(self) -> int:
        """The index (0: right, 1: left) of the foot under the trunk while a foot uncrosses.

        The crossed foot; with ``cross.uncross_foot`` "crossed" the rear one.
        """
        assert self.cross is not None and self.cross.held is not None
        return 1 if self.cross.held == "r" else 0

    def _onto_crossed(self, target: TrunkTarget) -> TrunkTarget:
        """The trunk reference's y on the holding foot until the uncrossing lands (``cross.onto``).

        The sway of the thesis's reference swings the trunk toward each stance foot's own
        side; a crossed foot stands on the other, so the reference's y is the holding
        sole's (:meth:`_holding_index`: the crossed one, or the rear one when the crossed
        foot uncrosses), at rest (the DCM reference on the planned foothold, Englsberger et al.,
        IEEE T-RO 2015).
        """
        k = self._holding_index()
        position, velocity = target.position.copy(), target.velocity.copy()
        acceleration = target.acceleration.copy()
        position[1] = float(self.model.sole_in_world[k, 1])
        velocity[1] = acceleration[1] = 0.0
        back = self.params.cross.onto_x
        if back is not None:  # and its x behind the crossed foot: the rear foot in reach
            position[0] = float(self.model.sole_in_world[k, 0]) - self.direction * back
            velocity[0] = acceleration[0] = 0.0
        return dataclasses.replace(
            target, position=position, velocity=velocity, acceleration=acceleration
        )

    def _cross_settled(self, t: float) -> bool:
        """Whether the double support after a crossed step may end (``cross.settle*``).

        After ``settle``, once the capture point lies within ``settle_margin`` of the
        crossed foot's box (the other foot then lifts with the CoM over the crossed one),
        or after ``settle_max``.
        """
        params, adjuster = self.params.cross, self.step_adjuster
        assert self.cross is not None and adjuster is not None
        elapsed = t - self.phase_logic.last_touchdown
        if self.cross.uncrossed_at is not None:  # after the uncrossing (``resettle``)
            done = t - self.cross.uncrossed_at >= params.resettle
            if done:
                self.cross.uncrossed_at = None
            return done
        if elapsed < params.settle:
            return False
        if elapsed >= params.settle_max or self.cross.uncrossing is None:
            return True
        k = self._holding_index()
        corners = self.model.corner_in_world[4 * k : 4 * k + 4, 0:2]
        lo, hi = (
            corners.min(axis=0) - params.settle_margin,
            corners.max(axis=0) + params.settle_margin,
        )
        xi = adjuster.xi
        return bool(np.all(xi >= lo) and np.all(xi <= hi))

    def _cross_call(self, t: float, phase: Phase, xi: np.ndarray, stance: np.ndarray) -> None:
        """In single support: a crossed step called (the step timing's early swing), or none."""
        cross, adjuster, m = self.cross, self.step_adjuster, self.model
        assert cross is not None and adjuster is not None
        swing, stance_side = SWING_SIDE[phase], STANCE_SIDE[phase]
        if cross.uncrossing == swing:  # the uncrossing step: a pushed swing
            if not adjuster.early:
                adjuster.early, adjuster.early_since = True, t
            return
        if cross.crossing is not None:
            return
        start = self.phase_logic.swing_start
        if cross.support[0] != start:  # this support's first tick: was the state at rest?
            cross.support = (start, math.hypot(*adjuster.error.tolist()) <= cross.params.min_error)
        if cross.params.fresh_only and not cross.support[1]:
            return  # a state carried from before: the N-step recovery's
        k = 0 if stance_side == "r" else 1
        outward = 1.0 if m.sole_in_world[k, 1] > m.sole_in_world[1 - k, 1] else -1.0
        if not cross_call(float(xi[1]), stance[:, 1], outward, adjuster.error, cross.params):
            return
        if self._cross_foothold(stance_side, swing, outward) is None:
            return
        cross.start(t, swing, outward, self.direction)
        adjuster.early, adjuster.early_since = True, t

    def _cross_call_double(self, t: float) -> str | None:
        """In double support: the inner foot's crossed step ('r', 'l') if one is called, or None."""
        cross, adjuster, m = self.cross, self.step_adjuster, self.model
        assert cross is not None and adjuster is not None
        if cross.crossing is not None or cross.uncrossing is not None:
            return None
        xi_y = float(adjuster.xi[1])
        right, left = float(m.sole_in_world[0, 1]), float(m.sole_in_world[1, 1])
        corners = m.corner_in_world[:, 1]
        if xi_y > max(corners.tolist()):
            outward = 1.0
        elif xi_y < min(corners.tolist()):
            outward = -1.0
        else:
            return None
        outer = "l" if (left > right) == (outward > 0.0) else "r"
        inner = "r" if outer == "l" else "l"
        k = 0 if outer == "r" else 1
        if not cross_call(xi_y, corners[4 * k : 4 * k + 4], outward, adjuster.error, cross.params):
            return None
        if self._cross_foothold(outer, inner, outward) is None:
            return None
        cross.start(t, inner, outward, self.direction)
        return inner

    def _cross_shift(
        self, nominal: np.ndarray, shift: np.ndarray, phase: Phase, swing: str
    ) -> np.ndarray:
        """The swing's shift toward this tick's waypoint of a crossing or uncrossing step.

        The adjuster's shift (the re-anchoring's) is set to the final foothold's.
        """
        cross, adjuster, m = self.cross, self.step_adjuster, self.model
        assert cross is not None and adjuster is not None
        stance_side = STANCE_SIDE[phase]
        k = 0 if stance_side == "r" else 1
        stance = m.sole_in_world[k, 0:2]
        sole = m.sole_in_world[1 - k, 0:2]
        target = np.asarray(nominal, dtype=float) + shift
        if cross.crossing == swing:
            foothold = self._cross_foothold(stance_side, swing, cross.outward, float(target[0]))
            if foothold is None:
                foothold = cross.foothold if cross.foothold is not None else target
            cross.foothold = foothold
        else:  # uncrossing: on its own side of the crossed (stance) foot
            first = cross.swing_start != self.phase_logic.swing_start
            if first:  # passing on its side
                cross.swing_start = self.phase_logic.swing_start
                dx = float(sole[0] - stance[0])
                cross.passing = math.copysign(1.0, dx) if dx != 0.0 else self.direction
                cross.lift_xy = sole.copy()
                cross.direct_since = math.inf
            side = 1.0 if swing == "l" else -1.0
            params = cross.params
            if params.uncross_freeze and not first and cross.uncross_foothold is not None:
                foothold = cross.uncross_foothold
            else:
                x = uncrossed_x(float(stance[0]), cross.passing, self.direction, params)
                # the crossed foot's edge toward it
                edge = outer_edge(m.corner_in_world[4 * k : 4 * k + 4, 1], side)
                duration = max(adjuster.early_since + params.travel_time - self._last_t, 0.0)
                predicted = predicted_capture(float(adjuster.xi[1]), edge, adjuster.omega, duration)
                hip = self._hip(swing)
                lateral = math.sqrt(max(params.reach**2 - (x - float(hip[0])) ** 2, 0.0))
                y = uncrossed_y(
                    float(target[1]),
                    float(stance[1]),
                    side,
                    params,
                    predicted,
                    float(hip[1]),
                    lateral,
                )
                foothold = cross.uncross_foothold = np.array([x, y])
            if params.uncross_lift > 0.0:
                z = float(m.sole_in_world[1 - k, 2])
                if self.ground is not None:
                    z -= self.ground.height(float(sole[0]), float(sole[1]))
                elapsed = self._last_t - self.phase_logic.swing_start
                cross.up = not first and (cross.up or lifted(z, elapsed, params))
                if not cross.up:
                    cross.clear = False
                    adjuster.shift = foothold - nominal
                    return cross.lift_xy - nominal  # x, y held where it lifted
        waypoint = clear_waypoint(sole, foothold, stance, cross.passing, cross.params)
        if cross.crossing != swing and cross.direct_since == math.inf:
            near = cross.params.land_x_tolerance  # (and within it of the foothold's x)
            near = near is None or abs(float(sole[0] - foothold[0])) <= near
            if near and bool(np.all(waypoint == foothold)):  # the path free: straight to it
                cross.direct_since = self._last_t
        x_tolerance = cross.params.land_x_tolerance if cross.crossing != swing else None
        cross.clear = landing_clear(sole, foothold, stance, cross.params, x_tolerance)
        adjuster.shift = foothold - nominal
        return waypoint - nominal

    def _load_scale(self, t: float, phase: Phase) -> np.ndarray | None:
        """Column scales alpha of K' during a load transfer (``load_transfer_time``), or None.

        In double support within the transfer time T of the last touchdown (with
        ``load_transfer_nominal_only``, of a swing the step adjustment left as it was), the landed
        foot's 12 force columns get alpha = sqrt(eps / rho), rho = eps + (1 - s) / s,
        s = elapsed / T; the other foot's stay 1. (4.15)-(4.17) are homogeneous, so
        f = alpha f' keeps the pyramid, and (4.19)'s regularization of the landed foot
        becomes rho: a weight (1 - s) / s against the wrench's unit weight, so it gives
        about the share s of what the other foot cannot, and shares the rest as eps.
        """
        duration = self.params.load_transfer_time
        logic = self.phase_logic
        if duration <= 0.0 or phase != Phase.DOUBLE or not logic.touchdowns:
            return None
        if self.params.load_transfer_nominal_only and self._adjusted_touchdown:
            return None  # a capture step's foot takes its load at once
        landed_at, side = logic.touchdowns[-1]
        s = (t - landed_at) / duration
        if s >= 1.0:
            return None
        scale = np.ones(24)
        if s > 0.0:
            eps = max(self.params.qp.regularization, 1e-12)
            scale[CORNER_COLUMNS[side]] = math.sqrt(eps / (eps + (1.0 - s) / s))
        else:
            scale[CORNER_COLUMNS[side]] = 0.0
        return scale

    def _stance_acceleration(self, phase: Phase, base: np.ndarray) -> np.ndarray:
        """Generalized acceleration: the base's; the stance legs' keep their soles still.

        J_foot a + Jdot_foot v = 0 for each stance foot (world-aligned classical sole
        acceleration zero); the swing leg's joint accelerations are left at zero.
        """
        m = self.model
        a = np.zeros(m.model.nv)
        a[0:6] = base
        sides = ("r", "l") if phase == Phase.DOUBLE else (STANCE_SIDE[phase],)
        model, data = m.model, self._drift_data
        pin.forwardKinematics(model, data, m.q, m.v, np.zeros(model.nv))
        for side in sides:
            k = 0 if side == "r" else 1
            J = m.J_soles[6 * k : 6 * k + 6]
            drift = pin.getFrameClassicalAcceleration(
                model, data, m.sole_ids[k], pin.LOCAL_WORLD_ALIGNED
            )
            legs = self._legs[side]
            a[legs] = -np.linalg.solve(J[:, legs], J[:, 0:6] @ base + drift.vector)
        return a

    def _swing_reaction(self, side: str, swing_tau: np.ndarray) -> np.ndarray:
        """H[:6, swing] qdd_swing, qdd_swing = H_ss^-1 (tau_swing - b_s): the leg's own motion.

        b_s is the thesis's (zero world-frame base acceleration), as in the stance rows.
        """
        m = self.model
        legs = self._legs[side]
        qdd = np.linalg.solve(m.H[np.ix_(legs, legs)], swing_tau - m.world_bias()[legs])
        return m.H[0:6, legs] @ qdd
