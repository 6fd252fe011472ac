"""Issue 12's late call by the DCM error's growth (``step_adjustment.late_call_growth``,
``ROBUST_SOFT``).

The growth rate against the LIPM's closed-form divergence, the controller's detection on
a constructed error history (the foot high, where the height rule calls nothing late),
and the payload-aside walk with ``ROBUST_TOUCH`` and ``ROBUST_RAMP``, whose landing after
the predicted call's foothold jump is a hard one without it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid_walk.capture import StepAdjustmentParams, error_growth_rate
from hybrid_walk.controller import ControllerParams, WalkingController
from hybrid_walk.metrics import walk_figures
from hybrid_walk.phase import Phase
from hybrid_walk.posture import stand_configuration
from hybrid_walk.references import WalkReference
from hybrid_walk.scenarios import (
    HOLD,
    ROBUST_RAMP,
    ROBUST_SOFT,
    ROBUST_SOFT4,
    ROBUST_TOUCH,
    SCENARIOS,
    hold_without,
    scenario,
    with_overrides,
)

PAYLOAD = {"mismatch.payload_mass": "10", "mismatch.payload_offset": "0,0.2,0"}


@pytest.mark.parametrize("omega", [2.0, 4.09, 30.0])
@pytest.mark.parametrize("dt", [0.001, 0.02])
def test_the_growth_rate_of_a_free_divergence_is_its_closed_form(omega: float, dt: float) -> None:
    """e(t) = e_0 exp(omega t): (e_dot . e) / |e|^2 = (1 - exp(-omega dt)) / dt exactly."""
    e0 = np.array([0.01, -0.03])
    t = 0.37
    now, past = e0 * math.exp(omega * t), e0 * math.exp(omega * (t - dt))
    rate = error_growth_rate(now, past, dt)
    assert rate == pytest.approx((1.0 - math.exp(-omega * dt)) / dt, rel=1e-12)
    assert rate == pytest.approx(omega, rel=omega * dt)  # -> omega as dt -> 0


def test_the_growth_rate_of_a_held_turning_or_shrinking_error() -> None:
    """0 for a held error and for a turn at constant |e| (to first order: the rate of
    |e|^2 / 2 over |e|^2); negative for a shrinking one; 0 at e = 0; dt <= 0 raises."""
    e = np.array([0.0, -0.04])
    assert error_growth_rate(e, e, 0.02) == 0.0
    turned = np.array([0.04 * math.sin(1e-4), -0.04 * math.cos(1e-4)])
    assert abs(error_growth_rate(turned, e, 0.02)) < 1e-6
    assert error_growth_rate(0.5 * e, e, 0.02) == pytest.approx(-50.0)  # (0.5 - 1) / 0.5 / dt
    assert error_growth_rate(np.zeros(2), e, 0.02) == 0.0
    with pytest.raises(ValueError, match="dt > 0"):
        error_growth_rate(e, e, 0.0)


def test_bad_growth_parameters_raise() -> None:
    with pytest.raises(ValueError, match="late_call_growth"):
        StepAdjustmentParams(late_call_growth=-1.0)
    with pytest.raises(ValueError, match="late_call_window"):
        StepAdjustmentParams(late_call_window=-0.01)


def _controller(growth: float | None) -> WalkingController:
    sa = StepAdjustmentParams(
        enabled=True, early_error=0.04, late_call_height=0.022, late_call_growth=growth
    )
    return WalkingController(WalkReference(speed=0.06), params=ControllerParams(step_adjustment=sa))


def _call_after(controller: WalkingController, errors: list[np.ndarray], dt: float) -> float:
    """Feed the DCM errors dt [s] apart in left support (the right foot 5 cm up, the height
    rule's peak = its height: never late by height), then a call at the last one."""
    model, adjuster = controller.model, controller.step_adjuster
    q = stand_configuration(model)
    model.update(q, np.zeros(18))
    q[2] += 0.05 - float(model.corner_in_world[0:4, 2].min())
    model.update(q, np.zeros(18))
    controller.phase_logic.ls_time = 1.0
    controller._error_history.clear()  # (each sequence from t = 1.5 s again)
    t = 1.5
    for e in errors:
        t += dt
        adjuster.error = np.asarray(e, dtype=float)
        controller._note_error(t)
        controller._watch_late_call(t, Phase.LEFT)
    adjuster.early, adjuster.early_since = True, t
    controller._watch_late_call(t, Phase.LEFT)
    adjuster.early = False
    return t


def test_a_call_on_a_creeping_error_is_late_on_a_diverging_one_not() -> None:
    """The same 4 cm error at the call, the foot 5 cm up: late after a creep (0.7 1/s, a
    payload aside's) with the share 1 of omega (4.09 1/s, z_c 0.586 m); not after a
    push's 25 1/s; without ``late_call_growth`` neither (the height rule: the foot high).
    Only the last ``late_call_window`` (20 ms) counts: a creep after an old fast rise is
    late."""
    dt = 0.002
    controller = _controller(1.0)
    controller.step_adjuster.omega = math.sqrt(9.81 / 0.586)  # (measured each tick)

    def ramp(rate: float, n: int = 40) -> list[np.ndarray]:
        end = np.array([0.0, -0.04])
        return [end * math.exp(-rate * dt * (n - 1 - i)) for i in range(n)]

    t = _call_after(controller, ramp(0.7), dt)
    assert controller._late_call == t
    growth = controller._error_growth()
    assert growth == pytest.approx((1 - math.exp(-0.7 * 0.02)) / 0.02, rel=1e-9)
    t = _call_after(controller, ramp(25.0), dt)
    assert controller._late_call is None
    fast_then_held = ramp(25.0) + [np.array([0.0, -0.04])] * 15
    t = _call_after(controller, fast_then_held, dt)
    assert controller._late_call == t
    plain = _controller(None)
    _call_after(plain, ramp(0.7), dt)
    assert plain._late_call is None


def test_the_growth_is_this_single_supports_own() -> None:
    """A support's error creeping at 0.7 1/s, then 0.8 s later the next single support's
    growing at 25 1/s, called at its third tick: over the two supports the growth would be
    about 1 1/s, under omega (late); of this support alone there are three samples 4 ms
    apart, the growth 25 1/s (the call predicts)."""
    dt = 0.002
    controller = _controller(1.0)
    controller.step_adjuster.omega = math.sqrt(9.81 / 0.586)
    _call_after(controller, [np.array([0.0, -0.005])] * 250, dt)
    controller.phase_logic.ls_time = 3.0  # the next left support
    adjuster, t = controller.step_adjuster, 3.0
    for k in range(3):
        t += dt
        adjuster.error = np.array([0.0, -0.04 * math.exp(-25.0 * dt * (2 - k))])
        controller._note_error(t)
    assert controller._error_history[0][0] >= 3.0
    assert controller._error_growth() == pytest.approx(
        error_growth_rate(adjuster.error, adjuster.error * math.exp(-25.0 * 2 * dt), 2 * dt)
    )
    assert controller._error_growth() > controller.step_adjuster.omega


def _second_left(growth: bool) -> tuple[float, float]:
    """``forward-hold`` without ``ROBUST_SWAY`` (the base the rule was measured on; with it
    the walk without the rule lands that step softly too) + ``ROBUST_SOFT``, the payload."""
    overrides = {**ROBUST_SOFT, "controller.sway_width.gain": "0"}
    if not growth:
        overrides["controller.step_adjustment.late_call_growth"] = "none"
    s = with_overrides(scenario("forward-hold"), {**overrides, **PAYLOAD, "run.duration": "6"})
    result = s.execute()
    assert result.ok
    steps = [st for st in walk_figures(result.log, s.direction).steps if st.contact is not None]
    step = [st for st in steps if st.side == "l"][1]
    return step.landing_speed, step.peak_force


def test_with_a_payload_aside_the_growth_rule_keeps_the_soft_landings() -> None:
    """``forward-hold`` (without ``ROBUST_SWAY``) + ``ROBUST_SOFT``, 10 kg 20 cm aside
    (``sim``, 6 s). Without the growth rule the right swing's call (3.11 s, its lowest
    corner 3.3 cm up, above ``ROBUST_PAYLOAD``'s 2.2 cm; the error growing at 0.7 1/s)
    predicts: the foothold jumps 9.6 cm sideways and the next, left, landing comes down
    at 13.0 cm/s, 1287 N (the 40 s walk falls at 8.2 s). With it that landing is a
    nominal one (measured 1.3 cm/s, 10 N; the walk holds 40 s on ``sim``)."""
    speed, force = _second_left(growth=False)
    assert speed > 0.05 and force > 500.0
    speed, force = _second_left(growth=True)
    assert speed < 0.02 and force < 50.0


def test_soft_is_touch_ramp_and_the_growth_rule_in_the_hold_presets_only() -> None:
    """``ROBUST_SOFT`` sets ``ROBUST_TOUCH``'s and ``ROBUST_RAMP``'s keys and the growth
    rule only; of the presets only the hold ones set the rule (through ``ROBUST_SOFT4``)."""
    extra = {"controller.step_adjustment.late_call_growth"}
    assert ROBUST_SOFT.keys() == ROBUST_TOUCH.keys() | ROBUST_RAMP.keys() | extra
    assert ROBUST_SOFT.keys() <= ROBUST_SOFT4.keys() and ROBUST_SOFT4.items() <= HOLD.items()
    assert not ROBUST_SOFT.keys() & hold_without(ROBUST_SOFT4).keys()
    for name, s in SCENARIOS.items():
        hold = name in ("forward-hold", "backward-hold")
        assert s.controller.step_adjustment.late_call_growth == (1.0 if hold else None)
