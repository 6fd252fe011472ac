"""The steps of a push along the walk (issue 12, :mod:`hybrid_walk.push_steps`).

The descent gate against its distance and wait; the follow-up step's choice; the trunk
reference's weight shift and the narrow capture step in a controller tick, against the
soles' positions by Pinocchio's own forward kinematics; the parameters' checks; the
controller bit-identical with them off in a pushed single support; and the measured push
along the walk that ``ROBUST_RUN`` catches and ``HOLD`` without it does not.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hybrid_walk.capture import StepAdjustmentParams
from hybrid_walk.controller import ControllerParams, WalkingController
from hybrid_walk.model import RobotModel
from hybrid_walk.phase import Phase
from hybrid_walk.posture import stand_configuration
from hybrid_walk.push_steps import (
    DescentGate,
    PushStepParams,
    descent_ready,
    follow_up_swing,
)
from hybrid_walk.references import WalkReference, scaled_lateral
from hybrid_walk.runner import run
from hybrid_walk.scenarios import (
    NO_LANDING,
    ROBUST_INSET,
    ROBUST_REACH,
    ROBUST_REACH2,
    ROBUST_RUN,
    ROBUST_TOE,
    hold_without,
    scenario,
    with_overrides,
)
from hybrid_walk.swing import HybridSwing

ALONG = np.array([0.1, 0.01])  # a DCM error along the walk [m]


def test_the_descent_waits_for_the_foot_or_for_its_longest_wait() -> None:
    params = PushStepParams(descent_reach=0.04, descent_wait=0.2)
    target = np.array([0.4, -0.08])
    near = target + np.array([0.03, -0.02])  # 3.6 cm away: within 4 cm
    far = target + np.array([-0.03, 0.03])  # 4.2 cm away
    assert descent_ready(near, target, 1.0, 1.05, params)
    assert not descent_ready(far, target, 1.0, 1.05, params)
    assert not descent_ready(far, target, 1.0, 1.1999, params)
    assert descent_ready(far, target, 1.0, 1.25, params)  # the longest wait
    assert descent_ready(far, target, 1.0, 1.0, PushStepParams())  # off: at the call
    gate = DescentGate(params)
    assert gate.descent(1.0, 1.05, far, target) is None
    assert gate.descent(1.0, 1.08, near, target) == 1.08  # released, then latched
    assert gate.descent(1.0, 1.10, far, target) == 1.08
    assert gate.descent(2.0, 2.01, far, target) is None  # a new call: a new latch


def test_the_foot_that_did_not_land_follows_a_pushed_touchdown() -> None:
    params = PushStepParams(follow_error=0.03, follow_steps=2)
    assert follow_up_swing("r", 0, ALONG, params) == "l"
    assert follow_up_swing("l", 1, -ALONG, params) == "r"
    assert follow_up_swing("l", 2, ALONG, params) is None  # at most follow_steps
    assert follow_up_swing("r", 0, np.array([0.03, 0.2]), params) is None  # sideways
    assert follow_up_swing("r", 0, ALONG, PushStepParams(follow_error=0.03)) is None


def test_weight_shift_moves_the_share_back_from_the_foot() -> None:
    """y' = y_n + share (y - y_n) about the foot's y_n = -0.08 (a reference at y = 0.09)."""

    def weight_shift_y(reference_y: float, landed_y: float, share: float) -> float:
        target = WalkReference(y0=reference_y, sway=0.0)(0.0)
        return float(scaled_lateral(target, landed_y, share).position[1])

    assert weight_shift_y(0.09, -0.08, 0.0) == -0.08
    assert weight_shift_y(0.09, -0.08, 1.0) == pytest.approx(0.09, abs=1e-15)
    assert weight_shift_y(0.09, -0.08, 0.5) == pytest.approx(0.005, abs=1e-15)


def test_push_step_parameters_are_checked_by_name() -> None:
    for bad in (
        {"descent_reach": -0.01},
        {"descent_wait": -1.0},
        {"follow_error": -0.03},
        {"weight_shift": -0.5},
        {"capture_width": -0.1},
    ):
        with pytest.raises(ValueError, match=next(iter(bad))):
            PushStepParams(**bad)
    for steps in (-1, 1.5, True):
        with pytest.raises(ValueError, match="follow_steps"):
            PushStepParams(follow_steps=steps)
    with pytest.raises(ValueError, match="weight_shift must be in"):
        PushStepParams(follow_error=0.03, weight_shift=1.5)
    with pytest.raises(ValueError, match="capture_width must be > 0"):
        PushStepParams(follow_error=0.03, capture_width=0.0)
    for name, value in (("capture_width", 0.12), ("weight_shift", 0.5)):
        with pytest.raises(ValueError, match=f"{name} needs push_steps.follow_error"):
            PushStepParams(**{name: value})
    with pytest.raises(ValueError, match="weight_shift_swing needs push_steps.follow_error"):
        PushStepParams(weight_shift=None, weight_shift_swing=True)
    with pytest.raises(ValueError, match="weight_shift_swing needs push_steps.weight_shift"):
        PushStepParams(follow_error=0.03, weight_shift_swing=True)
    for bad in ({"descent_reach": 0.05}, {"follow_error": 0.03}):
        with pytest.raises(ValueError, match="descent_along needs push_steps.follow_error"):
            PushStepParams(descent_along=True, **bad)
    with pytest.raises(ValueError, match="along_from_double needs push_steps.follow_error"):
        PushStepParams(along_from_double=False)
    for gain in (0.0, -1.0, float("inf"), float("nan")):
        with pytest.raises(ValueError, match="reach_gain must be > 0"):
            PushStepParams(follow_error=0.03, reach_gain=gain)
    with pytest.raises(ValueError, match="reach_gain needs push_steps.follow_error"):
        PushStepParams(reach_gain=1.0)


def test_push_steps_need_the_step_adjustment_and_the_recovery() -> None:
    for name, value in (("follow_error", 0.03), ("descent_reach", 0.04)):
        with pytest.raises(ValueError, match=f"push_steps.{name} needs controller.step_adj"):
            ControllerParams(push_steps=PushStepParams(**{name: value}))
    step = StepAdjustmentParams(enabled=True)
    with pytest.raises(ValueError, match="follow_steps > 0 needs"):
        ControllerParams(step_adjustment=step, push_steps=PushStepParams(follow_steps=1))
    with pytest.raises(ValueError, match="follow_steps > 0 needs.*recovery.enabled"):
        ControllerParams(
            step_adjustment=step, push_steps=PushStepParams(follow_error=0.03, follow_steps=1)
        )


def _sole(model: RobotModel, q: np.ndarray, side: str) -> np.ndarray:
    """A sole's world position by Pinocchio's own frame kinematics."""
    data = model.model.createData()
    pin.framesForwardKinematics(model.model, data, q)
    return data.oMf[model.model.getFrameId(f"{side}_sole")].translation.copy()


RUN = PushStepParams(
    follow_error=0.03, weight_shift=0.5, weight_shift_swing=True, capture_width=0.12
)


def _pushed_left_support(push: PushStepParams, ticks: int = 2, called: float = 0.9):
    """Ticks of a left single support pushed forward (trunk at 0.5 m/s, the swing called
    early at ``called`` [s]), from 1 s."""
    model = RobotModel()
    q = stand_configuration(model)
    v = np.zeros(model.model.nv)
    v[0] = 0.5  # DCM error ~ 0.5 / omega ~ 0.12 m along x
    params = ControllerParams(step_adjustment=StepAdjustmentParams(enabled=True), push_steps=push)
    controller = WalkingController(WalkReference(), params=params)
    logic, adjuster = controller.phase_logic, controller.step_adjuster
    logic.phase, logic.trigger_2, logic.ls_time = Phase.LEFT, True, 0.5  # right foot swinging
    adjuster.early, adjuster.early_since = True, called
    forces = np.concatenate((np.zeros(4), np.full(4, 100.0)))  # the right foot in the air
    outs = [controller.compute(1.0 + 0.0005 * k, q, v, forces) for k in range(ticks)]
    return controller, model, q, outs


def test_a_pushed_swing_steps_narrow_and_the_reference_shifts_onto_its_foothold() -> None:
    controller, model, q, outs = _pushed_left_support(RUN)
    adjuster = controller.step_adjuster
    assert [out.phase for out in outs] == [Phase.LEFT, Phase.LEFT]
    assert adjuster.error[0] > RUN.follow_error  # a push along the walk
    # The foothold: 12 cm beside the stance (left) sole's centre, on the right.
    left = _sole(model, q, "l")
    foothold_y = controller._nominal_foothold[1] + adjuster.shift[1]
    assert foothold_y == pytest.approx(left[1] - 0.12, abs=1e-12)
    # The first tick has no foothold yet (the swing computes it after the reference):
    # the sway's reference, not a foothold left from an earlier swing.
    first = WalkReference()(1.0)
    assert outs[0].target.position[1] == pytest.approx(
        first.position[1] + adjuster.offset[1], abs=1e-12
    )
    # The second tick's reference y: half-way from the foothold to the sway's, its
    # velocity and acceleration the sway's times the share (d/dt of the blend).
    sway = WalkReference()(1.0005)
    reference_y = sway.position[1] + adjuster.offset[1]
    assert outs[1].target.position[1] == pytest.approx(
        0.5 * reference_y + 0.5 * foothold_y, abs=1e-12
    )
    assert abs(sway.velocity[1]) > 1e-5 and abs(sway.acceleration[1]) > 1e-3  # both moving
    assert outs[1].target.velocity[1] == pytest.approx(0.5 * sway.velocity[1], abs=1e-15)
    assert outs[1].target.acceleration[1] == pytest.approx(0.5 * sway.acceleration[1], abs=1e-15)
    # Off (the default), the reference is the sway's.
    _, _, _, plain = _pushed_left_support(PushStepParams())
    assert plain[1].target.position[1] == pytest.approx(reference_y, abs=1e-12)


def _pushed_touchdown(push: PushStepParams):
    """The tick the right foot lands from a pushed left support (trunk at 0.5 m/s)."""
    model = RobotModel()
    q = stand_configuration(model)  # the trunk between the feet: back inside the left edge
    v = np.zeros(model.model.nv)
    v[0] = 0.5
    params = ControllerParams(step_adjustment=StepAdjustmentParams(enabled=True), push_steps=push)
    controller = WalkingController(WalkReference(), params=params)
    logic, adjuster = controller.phase_logic, controller.step_adjuster
    logic.phase, logic.trigger_2, logic._lifted = Phase.LEFT, True, True
    adjuster.early, adjuster.early_since = True, 0.9
    controller._nominal_foothold = np.array([0.3, -0.2])  # the landing swing's
    out = controller.compute(1.0, q, v, np.full(8, 100.0))  # the right foot down
    assert out.phase == Phase.DOUBLE and logic.touchdowns == [(1.0, "r")]
    # Forgotten at the touchdown: the next swing's first tick must not shift onto it.
    assert controller._nominal_foothold is None
    return out, model, q, WalkReference()(1.0).position[1] + adjuster.offset[1]


def test_after_a_pushed_touchdown_the_reference_is_on_the_landed_foot() -> None:
    out, model, q, reference_y = _pushed_touchdown(RUN)
    right = _sole(model, q, "r")
    assert out.target.position[1] == pytest.approx(0.5 * reference_y + 0.5 * right[1], abs=1e-12)
    # A DCM error along x within follow_error: the sway's reference.
    within = PushStepParams(follow_error=1.0, weight_shift=0.5)
    out, _, _, reference_y = _pushed_touchdown(within)
    assert out.target.position[1] == pytest.approx(reference_y, abs=1e-12)


def test_controller_is_bit_identical_with_push_steps_off() -> None:
    """In a pushed single support (the swing called early, where every option acts), the
    default PushStepParams against all options on with thresholds nothing reaches
    (|e_x| ~ 0.12 m against follow_error = 10 m; the descent released at the call, the
    sole within descent_reach = 10 m): the same torques and reference. The options
    reached (``RUN``) change them, so the comparison can fail."""
    unreached = PushStepParams(
        follow_error=10.0, weight_shift=0.5, weight_shift_swing=True, capture_width=0.12,
        descent_reach=10.0,
    )  # fmt: skip
    runs = [
        _pushed_left_support(push, ticks=3, called=1.0)
        for push in (PushStepParams(), unreached, RUN)
    ]
    for controller, _, _, outs in runs:
        assert controller.step_adjuster.early and [o.phase for o in outs] == [Phase.LEFT] * 3
    (_, _, _, off), (_, _, _, on), (_, _, _, reached) = runs
    for a, b in zip(off, on, strict=True):
        np.testing.assert_array_equal(a.tau, b.tau)
        np.testing.assert_array_equal(a.target.position, b.target.position)
        np.testing.assert_array_equal(a.target.velocity, b.target.velocity)
    assert not np.array_equal(off[-1].tau, reached[-1].tau)


def test_a_push_along_the_walk_is_caught_with_robust_run() -> None:
    """30 N s forward in the first left support, ``HOLD`` before the landing joined it
    (``NO_LANDING``) and without ``ROBUST_TOE`` (which holds ``ROBUST_RUN``): forward
    falls, with ROBUST_RUN walks.

    Measured (sim, ``HOLD`` before ``ROBUST_TOE``, ``ROBUST_PAYLOAD``, ``ROBUST_RAMP`` and
    ``ROBUST_RATE`` joined it): forward-hold fell at 4.27 s, sideways, both feet on one
    toe corner each; with ROBUST_RUN it walked (to 32.5 N s).
    """
    push = {
        "push.impulse": "30",
        "push.direction": "0",
        "push.phase": "single",
        "push.stance": "left",
        "push.step": "1",
        "run.duration": "5.5",
    }
    results = {}
    hold = hold_without(ROBUST_TOE, ROBUST_REACH2, ROBUST_INSET)  # reach_gain needs TOE's
    for name, extra in (("hold", {}), ("run", ROBUST_RUN)):
        s = with_overrides(scenario("forward"), {**hold, **push, **NO_LANDING, **extra})
        s = s.resolved()
        controller, plant = s.build()
        results[name] = run(controller, plant, s.run, sensor=s.contact_sensor())
    assert not results["hold"].ok and "fell" in results["hold"].message
    assert results["run"].ok, results["run"].message


def _pushed_swing_tau(push: PushStepParams, v_base: tuple[float, float]) -> np.ndarray:
    """The swing leg's torques of the second tick of a left single support from 0.95 s
    pushed at the trunk's (x, y) speed ``v_base`` [m/s], the swing called early at 0.96 s,
    from 1 s: (7.10)'s hold still on, so only the call starts the profile's descent."""
    model = RobotModel()
    q = stand_configuration(model)
    v = np.zeros(model.model.nv)
    v[0:2] = v_base
    params = ControllerParams(step_adjustment=StepAdjustmentParams(enabled=True), push_steps=push)
    swing = HybridSwing(landing="profile", gz_clock="support_start")  # (7.10) from 0.95 s
    controller = WalkingController(WalkReference(), swing_law=swing, params=params)
    logic, adjuster = controller.phase_logic, controller.step_adjuster
    logic.phase, logic.trigger_2, logic.ls_time = Phase.LEFT, True, 0.95  # (7.10)'s hold on
    adjuster.early, adjuster.early_since = True, 0.96
    forces = np.concatenate((np.zeros(4), np.full(4, 100.0)))
    outs = [controller.compute(1.0 + 0.0005 * k, q, v, forces) for k in range(2)]
    assert outs[-1].phase == Phase.LEFT
    return outs[-1].tau[controller._joint["r"]]


def test_descent_along_holds_only_the_swing_of_a_push_along_the_walk() -> None:
    """With ``descent_along`` the gate (still waiting: 0.04 s of its 0.2 after the call, the
    foot 0.1 m or more from its foothold) holds a swing pushed along x (|e_x| > 0.03 m)
    as the gate alone does, and a swing pushed sideways (e_x ~ 0) descends at the call,
    bit-identical to no gate at all; the gate changes the along swing's torques."""
    follow = {"follow_error": 0.03}
    gate = {"descent_reach": 0.01, "descent_wait": 0.2}
    # The standing robot lags the reference at 1 s by 7.5 cm: 0.3 m/s along x cancels it.
    for v_base in ((0.8, 0.0), (0.3, -0.5)):
        taus = {
            name: _pushed_swing_tau(PushStepParams(**follow, **extra), v_base)
            for name, extra in (
                ("none", {}),
                ("gate", gate),
                ("along", {**gate, "descent_along": True}),
            )
        }
        if v_base[0] > 0.3:  # along the walk (e_x ~ 0.12 m): gated as by the gate alone
            np.testing.assert_array_equal(taus["along"], taus["gate"])
            assert np.abs(taus["gate"] - taus["none"]).max() > 1e-3
        else:  # sideways: not gated
            np.testing.assert_array_equal(taus["along"], taus["none"])
            assert np.abs(taus["gate"] - taus["none"]).max() > 1e-3


def _landed_behind(result, push_time: float) -> float:
    """How far behind the left sole the right one stands at the first touchdown after the
    push [m] (the capture step's length), from the log."""
    t, phase, sole = result.log["t"], result.log["phase"], result.log["sole_pos"]
    after = np.flatnonzero((t > push_time) & (phase == int(Phase.DOUBLE)))[0]
    return float(sole[after, 1, 0] - sole[after, 0, 0])


def _backward_push_walks(name: str, base: dict, impulse: str, duration: str, variants: dict):
    """Walk ``name`` with ``base``, pushed ``impulse`` N s along -x in its first left single
    support, once per variant (label: overrides): each run's result and capture step."""
    push = {
        "push.impulse": impulse,
        "push.direction": "180",
        "push.phase": "single",
        "push.stance": "left",
        "push.step": "1",
        "run.duration": duration,
    }
    results, steps = {}, {}
    for label, extra in variants.items():
        s = with_overrides(scenario(name), {**base, **push, **extra}).resolved()
        controller, plant = s.build()
        results[label] = run(controller, plant, s.run, sensor=s.contact_sensor())
        steps[label] = _landed_behind(results[label], s.push.time)
    return results, steps, s


def test_a_push_against_the_backward_walk_is_caught_with_robust_toe() -> None:
    """22.5 N s along -x in backward-hold's first left support: ``HOLD`` without
    ``ROBUST_TOE`` falls (its capture step comes down 7 cm behind the left sole, 19 cm
    short of its foothold, and the feet roll onto their heels), with it (``HOLD``) it
    walks, its capture step longer.

    Measured (sim, on ``HOLD`` before ``ROBUST_TOE``, ``ROBUST_PAYLOAD``, ``ROBUST_RAMP``
    and ``ROBUST_RATE`` joined it): it fell at 4.36 s; ROBUST_TOE walked to 22.5 N s
    (fell at 25).
    """
    before = hold_without(ROBUST_TOE, ROBUST_REACH2, ROBUST_INSET)  # HOLD before them
    results, steps, s = _backward_push_walks(
        "backward", before, "22.5", "5.5", {"hold": {}, "toe": ROBUST_TOE}
    )
    assert not results["hold"].ok and "fell" in results["hold"].message
    assert results["toe"].ok, results["toe"].message
    assert steps["toe"] > steps["hold"] + 0.02, steps


def test_reach_gain_puts_only_a_push_along_the_walk_in_task_space() -> None:
    """With ``reach_gain`` the swing pushed along x (|e_x| > 0.03 m) gets the task-space
    law's torques J^T (Kx S' e + Dx S'_rate e_dot) (S' with x, y at the gain), computed
    here from the swing law's own foot errors for that state, not the joint-space PD's;
    a swing pushed sideways (e_x ~ 0) is bit-identical to no reach gain."""
    follow = {"follow_error": 0.03}
    for v_base in ((0.8, 0.0), (0.3, -0.5)):
        taus = {
            name: _pushed_swing_tau(PushStepParams(**follow, **extra), v_base)
            for name, extra in (("none", {}), ("reach", {"reach_gain": 2.0}))
        }
        if v_base[0] > 0.3:
            assert np.abs(taus["reach"] - taus["none"]).max() > 1e-2
        else:
            np.testing.assert_array_equal(taus["reach"], taus["none"])


def test_a_push_against_the_backward_walk_is_caught_with_robust_reach() -> None:
    """25 N s along -x in backward-hold's first left support: ``HOLD`` falls (its capture
    step, sent 19-27 cm behind itself, travels 5 cm under (7.8)'s joint-space PD and lands
    19 cm short of its foothold), with ``ROBUST_REACH`` it walks, its capture step longer.

    Measured (sim): HOLD falls at 4.48 s, its capture step 10.4 cm long; with
    ROBUST_REACH the foot travels 12 cm, the step is 18.4 cm long and the walk holds (to
    27.5 N s).
    """
    before = hold_without(ROBUST_REACH2, ROBUST_INSET)  # HOLD before they joined it
    results, steps, _ = _backward_push_walks(
        "backward", before, "25", "6", {"hold": {}, "reach": ROBUST_REACH}
    )
    assert not results["hold"].ok and "fell" in results["hold"].message
    assert results["reach"].ok, results["reach"].message
    assert steps["reach"] > steps["hold"] + 0.05, steps
