"""The DCM trunk reference after a capture step (hybrid_walk.dcm_plan) against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid_walk.controller import ControllerParams
from hybrid_walk.dcm_plan import (
    DcmPlanParams,
    DcmReference,
    DcmTrajectory,
    dcm_recursion,
    quintic_blend,
    support_side,
)
from hybrid_walk.references import StepReference, WalkReference
from hybrid_walk.scenarios import (
    ROBUST_CENTRE,
    ROBUST_DCM,
    ROBUST_DWELL,
    ROBUST_SOFT4,
    hold_without,
    scenario,
    with_overrides,
)

G = 9.80621
OMEGA = math.sqrt(G / 0.7)
#: Three supports and the rest: (x, y) VRPs [m] and durations [s] (a short first support
#: to the sway's zero crossing, as after a touchdown).
VRPS = np.array([[0.0, 0.01], [0.11, 0.054], [0.11, 0.027], [0.11, 0.027]])
DURATIONS = np.array([0.33, 2.0, 2.0, 0.0])


def _rk4_step(c: np.ndarray, v: np.ndarray, p: np.ndarray, dt: float) -> tuple:
    """One RK4 step of the LIPM c_ddot = omega^2 (c - p)."""

    def f(c, v):
        return v, OMEGA * OMEGA * (c - p)

    k1 = f(c, v)
    k2 = f(c + dt / 2 * k1[0], v + dt / 2 * k1[1])
    k3 = f(c + dt / 2 * k2[0], v + dt / 2 * k2[1])
    k4 = f(c + dt * k3[0], v + dt * k3[1])
    return (
        c + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
        v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]),
    )


def test_the_recursion_is_englsbergers_closed_form_and_ends_at_rest_on_the_last_vrp():
    """xi_eos,N-1 = p_N-1; xi_ini,k = p_k + e^(-w T_k) (xi_eos,k - p_k); written out for
    two steps: xi_ini,0 = p0 + e^(-w T0) (p1 - p0). Forward, xi(T) = p + e^(w T) (xi_ini - p)
    from the first step's xi_ini lands on each step's xi_eos and at rest on the last VRP."""
    p = np.array([[0.0, 0.0], [0.12, 0.17]])
    xi_ini, xi_eos = dcm_recursion(p, np.array([0.8, 1.0]), OMEGA)
    assert np.allclose(xi_ini[0], p[0] + math.exp(-OMEGA * 0.8) * (p[1] - p[0]), atol=1e-15)
    assert np.allclose(xi_eos[1], p[1]) and np.allclose(xi_ini[1], p[1])
    xi_ini, xi_eos = dcm_recursion(VRPS, DURATIONS, OMEGA)
    xi = xi_ini[0]
    for k, (vrp, duration) in enumerate(zip(VRPS, DURATIONS, strict=True)):
        xi = vrp + math.exp(OMEGA * duration) * (xi - vrp)
        assert np.allclose(xi, xi_eos[k], atol=1e-12), k
    assert np.allclose(xi, VRPS[-1], atol=1e-12)


def test_the_dcm_at_the_end_of_each_step_is_the_recursions():
    plan = DcmTrajectory(1.0, np.array([0.02, -0.01]), VRPS, DURATIONS, OMEGA)
    for k in range(len(DURATIONS) - 1):
        end = plan.starts[k + 1]
        assert np.allclose(plan(end - 1e-9)[3], plan.xi_eos[k], atol=1e-8), k
        assert np.allclose(plan(plan.starts[k])[3], plan.xi_ini[k], atol=1e-12), k
    assert np.allclose(plan(plan.end + 5.0)[3], VRPS[-1], atol=1e-15)


def test_the_com_reference_follows_the_planned_dcm_and_is_the_lipms():
    """c + c_dot / omega = xi (the CoM from c_dot = omega (xi - c)); c_ddot = omega^2 (c - p);
    velocity and acceleration the central differences of position and velocity; and each
    step's CoM the same as an RK4 integration of the LIPM from the step's start (per step:
    the LIPM's divergence grows a 1e-13 error to 1e-3 over 5 s)."""
    plan = DcmTrajectory(1.0, np.array([0.02, -0.01]), VRPS, DURATIONS, OMEGA)
    h = 1e-6
    for t in np.linspace(1.0 + 2 * h, plan.end + 1.0, 41):
        c, c_dot, c_ddot, xi = plan(t)
        k = min(int(np.searchsorted(plan.starts, t, side="right")) - 1, len(DURATIONS) - 1)
        assert np.allclose(c + c_dot / OMEGA, xi, atol=1e-12)
        assert np.allclose(c_ddot, OMEGA**2 * (c - VRPS[k]), atol=1e-10)
        if all(abs(t - s) > 2 * h for s in plan.starts):
            before, after = plan(t - h), plan(t + h)
            assert np.allclose(c_dot, (after[0] - before[0]) / (2 * h), atol=1e-7)
            assert np.allclose(c_ddot, (after[1] - before[1]) / (2 * h), atol=1e-6)
    for k in range(len(DURATIONS) - 1):
        c, v = plan(plan.starts[k])[0:2]
        n = 2000
        for _ in range(n):
            c, v = _rk4_step(c, v, VRPS[k], DURATIONS[k] / n)
        end = plan(plan.starts[k + 1] - 1e-12)
        assert np.allclose(c, end[0], atol=1e-9) and np.allclose(v, end[1], atol=1e-8), k
    assert np.allclose(plan(1.0)[0], [0.02, -0.01])  # c(t0) = c0


def test_the_position_and_velocity_are_continuous_at_every_step_boundary():
    plan = DcmTrajectory(1.0, np.array([0.02, -0.01]), VRPS, DURATIONS, OMEGA)
    for s in plan.starts[1:-1]:
        before, after = plan(s - 1e-9), plan(s + 1e-9)
        assert np.allclose(before[0], after[0], atol=1e-9)
        assert np.allclose(before[1], after[1], atol=1e-8)


def _reference(**params) -> DcmReference:
    return DcmReference(DcmPlanParams(enabled=True, **params), WalkReference(), G)


def test_the_hand_back_is_continuous_in_position_velocity_and_acceleration():
    """After the last support the correction is (1 - b) e, b the quintic blend over the
    hand-back time: its velocity and acceleration the differences of position and velocity
    within the blend, and all three go to 0 at its end (then no plan: the reference as is)."""
    ref = _reference(handback_time=0.5, start="reference")
    plan = ref.start(3.34, "r", np.array([0.11, 0.054]), np.array([0.0, 0.01]),
                     np.array([0.11, 0.027]), 0.7)  # fmt: skip
    h = 1e-6
    for t in np.linspace(plan.end - 0.2, plan.end + 0.5 - 2 * h, 23):
        e, e_dot, e_ddot = ref.correction(t)
        before, after = ref.correction(t - h), ref.correction(t + h)
        assert np.allclose(e_dot, (after[0] - before[0]) / (2 * h), atol=1e-7), t
        assert np.allclose(e_ddot, (after[1] - before[1]) / (2 * h), atol=1e-6), t
    e, e_dot, e_ddot = ref.correction(plan.end + 0.5 - 1e-4)
    assert np.abs(e).max() < 1e-9 and np.abs(e_dot).max() < 1e-6 and np.abs(e_ddot).max() < 1e-3
    assert ref.correction(plan.end + 0.5) is None and ref.plan is None


def test_a_plan_from_the_reference_starts_where_the_reference_was():
    """start "reference": nominal + new offset + correction = nominal + old offset (+ the
    last plan's correction) at the touchdown; the deviation's DCM that of the recursion."""
    ref = _reference(start="reference", retime=False)
    change = np.array([0.11, 0.027])
    plan = ref.start(3.34, "r", np.array([0.11, 0.054]), np.array([0.0, 0.01]), change, 0.7)
    e = ref.correction(3.34)[0]
    assert np.allclose(e + change, 0.0, atol=1e-15)
    assert np.allclose(plan(3.34)[3], plan.xi_ini[0])
    # The supports: the standing foot's to the zero crossing at 4 s, then the landed one's
    # (x on the landed foot from the touchdown: along_touchdown).
    assert np.allclose(plan.durations[:3], [0.66, 2.0, 2.0])
    assert np.allclose(plan.vrps[0], [0.11, 0.01]) and np.allclose(plan.vrps[1], [0.11, 0.054])
    assert np.allclose(plan.vrps[2:], change)


def test_a_plan_from_the_measured_state_starts_at_the_trunk():
    ref = _reference(retime=False)
    change = np.array([0.11, 0.027])
    measured, reference = np.array([0.40, 0.06]), np.array([0.33, 0.03])
    ref.start(3.34, "r", np.array([0.11, 0.054]), np.zeros(2), change, 0.7, measured, reference)
    # reference + change + correction = measured
    assert np.allclose(reference + change + ref.correction(3.34)[0], measured, atol=1e-15)


def test_the_retimed_sway_crosses_toward_the_landed_foot_a_lead_after_the_touchdown():
    """The sway y = -A sin(2 pi s / T) on its moved clock s = t + advance: a touchdown with
    the sway heading away from the landed foot moves the clock so that at t0 + lead the sway
    is at its centre heading toward the landed foot; the plan's start takes its jump (the
    reference continuous with start "reference"). A touchdown with the sway heading toward
    the landed foot (the nominal walk's: 1.67 s, left) keeps the clock."""
    walk = WalkReference()
    for t0, landed, moved in ((4.8, "l", True), (5.2, "r", True), (3.34, "r", False),
                              (1.67, "l", False)):  # fmt: skip
        ref = _reference(start="reference", touchdown_lead=0.33)
        before = ref.with_sway(walk(t0), t0).position[1]
        ref.start(t0, landed, np.zeros(2), np.zeros(2), np.zeros(2), 0.7)
        assert (ref.advance != 0.0) == moved and abs(ref.advance) <= walk.period / 2 + 1e-12
        after = ref.with_sway(walk(t0), t0).position[1] + ref.correction(t0)[0][1]
        assert after == pytest.approx(before, abs=1e-12), (t0, landed)
        if moved:
            at = ref.with_sway(walk(t0 + 0.33), t0 + 0.33)
            assert at.position[1] == pytest.approx(0.0, abs=1e-12)
            assert np.sign(at.velocity[1]) == (1.0 if landed == "l" else -1.0)
            assert support_side(t0 + 0.33 + 0.01 + ref.advance, walk.period) == landed


def test_the_quintic_blend():
    assert quintic_blend(0.0) == (0.0, 0.0, 0.0) and quintic_blend(1.0) == (1.0, 0.0, 0.0)
    b, db, ddb = quintic_blend(0.5)
    assert (b, db, ddb) == pytest.approx((0.5, 1.875, 0.0))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"steps": 1}, "dcm_plan.steps"),
        ({"steps": 2.5}, "dcm_plan.steps"),
        ({"trigger": "sometimes"}, "dcm_plan.trigger"),
        ({"start": "guess"}, "dcm_plan.start"),
        ({"handback_time": -0.1}, "dcm_plan.handback_time"),
        ({"com_height": float("nan")}, "dcm_plan.com_height"),
        ({"touchdown_lead": -1.0}, "dcm_plan.touchdown_lead"),
    ],
)
def test_bad_parameters_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        DcmPlanParams(**kwargs)


@pytest.mark.parametrize(
    ("vrps", "durations", "omega", "match"),
    [
        (VRPS, DURATIONS[:2], OMEGA, "durations for 4 VRPs"),
        (VRPS, -DURATIONS, OMEGA, "durations must be finite and >= 0"),
        (VRPS, DURATIONS, 0.0, "omega must be finite and > 0"),
        (VRPS * np.nan, DURATIONS, OMEGA, "VRPs must be finite"),
        (np.zeros((0, 2)), np.zeros(0), OMEGA, "non-empty"),
    ],
)
def test_a_bad_plan_is_named(vrps, durations, omega, match):
    with pytest.raises(ValueError, match=match):
        dcm_recursion(vrps, durations, omega)


def test_bad_uses_are_named():
    with pytest.raises(ValueError, match="sway period"):
        DcmReference(DcmPlanParams(enabled=True), StepReference(), G)
    with pytest.raises(ValueError, match="landed foot"):
        _reference().start(1.0, "x", np.zeros(2), np.zeros(2), np.zeros(2), 0.7)
    with pytest.raises(ValueError, match="measured"):
        _reference().start(1.0, "l", np.zeros(2), np.zeros(2), np.zeros(2), 0.7)
    with pytest.raises(ValueError, match="c0 must be finite"):
        DcmTrajectory(0.0, np.array([np.nan, 0.0]), VRPS, DURATIONS, OMEGA)
    with pytest.raises(ValueError, match="needs controller.step_adjustment"):
        ControllerParams(dcm_plan=DcmPlanParams(enabled=True))


def test_off_by_default_and_on_with_its_dict():
    controller, _ = scenario("forward-hold").resolved().build()
    assert controller.dcm is None
    controller, _ = with_overrides(scenario("forward-hold"), ROBUST_DCM).resolved().build()
    assert controller.dcm is not None and controller.dcm.period == 4.0


def _walk(overrides: dict[str, str], duration: float):
    s = with_overrides(scenario("forward-hold"), {**overrides, "run.duration": str(duration)})
    return s.execute()


def test_without_a_capture_step_the_walk_is_bit_identical():
    """No capture step, no plan (trigger "capture"): the walk with the plan on is the same
    walk bit for bit as with it off (the first nominal touchdown at 1.67 s included)."""
    off = {**ROBUST_DCM, "controller.dcm_plan.enabled": "false"}
    a, b = _walk(ROBUST_DCM, 2.2).log, _walk(off, 2.2).log
    assert len(a["t"]) == len(b["t"]) and np.array_equal(a["q"], b["q"])
    assert np.array_equal(a["trunk_ref"], b["trunk_ref"])


def _pushed_forward_on_mujoco(overrides: dict[str, str]):
    """``forward-hold`` without ``ROBUST_CENTRE``, ``ROBUST_DWELL`` and ``ROBUST_SOFT4`` (the
    ``HOLD`` the plan was measured on; with the first two the walk holds too, and the third
    moves the push's time) on MuJoCo pushed 40 N s along +x in its first left single
    support, walked 10 s after the push."""
    push = {"push.impulse": "40", "push.direction": "0", "push.phase": "single"}
    before = hold_without(ROBUST_CENTRE, ROBUST_DWELL, ROBUST_SOFT4)
    base = with_overrides(scenario("forward"), before)
    s = with_overrides(base, {**push, "push.stance": "left", **overrides})
    s = s.resolved()
    return with_overrides(s, {"run.duration": str(s.push.time + 10.0)}).execute()


@pytest.mark.slow
def test_the_late_fall_after_a_push_along_the_walk_on_mujoco_is_gone_with_it() -> None:
    """``HOLD`` falls 5 s after the push (7.99 s: the capture steps widen the stance to
    0.29 m and the walk stands 3 s in double support); with the DCM plan the walk resumes
    its 2 s steps: it walks the 10 s, with at least three touchdowns in the last 6 s."""
    pytest.importorskip("mujoco", reason='MuJoCo is an optional extra: pip install -e ".[mujoco]"')
    without = _pushed_forward_on_mujoco({"plant": "mujoco"})
    assert not without.ok and 7.0 < without.log["t"][-1] < 9.0, without.message
    result = _pushed_forward_on_mujoco({"plant": "mujoco", **ROBUST_DCM})
    assert result.ok, result.message
    t, phase = result.log["t"], result.log["phase"]
    touchdowns = (phase[1:] == 0) & (phase[:-1] != 0) & (t[1:] > t[-1] - 6.0)
    assert touchdowns.sum() >= 3, t[1:][touchdowns]
