"""Issue 12's late step-timing call (``step_adjustment.late_call_height``, ``ROBUST_PAYLOAD``)
and the load-transfer ramp for nominal touchdowns only (``load_transfer_nominal_only``).

A call made as the swing foot lands keeps its foothold on the current DCM error: the
closed form of the placement with and without the prediction, the controller's detection
on a constructed state (the feet lifted by a known height), and the walk with a 10 kg
payload 20 cm aside, whose landings the late calls' predicted footholds ruin without it.
The ramp's skip after an adjusted touchdown, on the controller's weights.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hybrid_walk.capture import StepAdjuster, StepAdjustmentParams, foot_placement
from hybrid_walk.controller import ControllerParams, WalkingController
from hybrid_walk.metrics import walk_figures
from hybrid_walk.phase import Phase
from hybrid_walk.posture import stand_configuration
from hybrid_walk.references import WalkReference
from hybrid_walk.scenarios import (
    HOLD,
    ROBUST_CENTRE,
    ROBUST_DWELL,
    ROBUST_PAYLOAD,
    ROBUST_RAMP,
    ROBUST_SOFT4,
    ROBUST_SWAY,
    SCENARIOS,
    hold_without,
    scenario,
    with_overrides,
)

G = 9.80621
PAYLOAD = {"mismatch.payload_mass": "10", "mismatch.payload_offset": "0,0.2,0"}


def test_a_late_call_places_the_foot_on_the_current_error() -> None:
    """predict=False: (6.1)'s target moved by k dead_zone(e); predict=True: by e exp(omega T).

    The lateral error of the payload walk at its late calls, 4 cm: the prediction over
    the 0.3 s capture duration grows it 3.8-fold (omega = 4.43 rad/s), a 12 cm shift
    beyond the dead band (clipped at 15 cm), against 1 cm on the current error.
    """
    params = StepAdjustmentParams(enabled=True, early_error=0.04, capture_duration=0.3)
    adjuster = StepAdjuster(params, G)
    adjuster.omega = w = math.sqrt(G / 0.5)
    adjuster.error = np.array([0.0, -0.04])
    adjuster.early, adjuster.early_since = True, 1.0
    nominal, stance = np.array([0.2, -0.085]), np.array([0.1, 0.085])
    predicted = adjuster.swing_shift(nominal, stance, -1.0, 1.0)
    current = adjuster.swing_shift(nominal, stance, -1.0, 1.0, predict=False)
    band = params.dead_band
    assert predicted[1] == pytest.approx(-(0.04 * math.exp(0.3 * w) - band))
    assert current[1] == pytest.approx(-(0.04 - band))
    expected = foot_placement(nominal, adjuster.error, stance, -1.0, params) - nominal
    np.testing.assert_allclose(current, expected, atol=1e-15)
    with pytest.raises(ValueError, match="late_call_height"):
        StepAdjustmentParams(late_call_height=-0.01)


def _lift(controller: WalkingController, q0: np.ndarray, height: float) -> float:
    """The model at q0 with the base raised so the right sole's lowest corner is at ``height``."""
    controller.model.update(q0, np.zeros(18))
    q = q0.copy()
    q[2] += height - float(controller.model.corner_in_world[0:4, 2].min())
    controller.model.update(q, np.zeros(18))
    return float(controller.model.corner_in_world[0:4, 2].min())


def test_the_call_is_late_once_the_foot_has_risen_and_come_back_below_the_height() -> None:
    """The swing foot's lowest corner (z, no ground estimate) against late_call_height.

    The same call at 1.5 cm is late after a rise to 5 cm in this swing, not while the
    foot is still lifting (no rise above 2.2 cm yet), nor at 3 cm; a new swing starts
    its own peak.
    """
    sa = StepAdjustmentParams(enabled=True, early_error=0.04, late_call_height=0.022)
    controller = WalkingController(
        WalkReference(speed=0.06), params=ControllerParams(step_adjustment=sa)
    )
    q0 = stand_configuration(controller.model)
    adjuster = controller.step_adjuster
    logic = controller.phase_logic
    logic.ls_time = 1.0  # left support since 1 s: the right foot swings

    def call(t: float, height: float) -> None:
        assert _lift(controller, q0, height) == pytest.approx(height, abs=1e-12)
        adjuster.early, adjuster.early_since = True, t
        controller._watch_late_call(t, Phase.LEFT)
        adjuster.early = False

    call(1.1, 0.015)  # lifting, not yet above the height
    assert controller._late_call is None
    _lift(controller, q0, 0.05)
    controller._watch_late_call(1.3, Phase.LEFT)  # no call: the peak only
    call(1.5, 0.03)
    assert controller._late_call is None  # above the height
    call(1.6, 0.015)
    assert controller._late_call == 1.6  # risen to 5 cm, back at 1.5 cm: late
    logic.ls_time = 3.0  # the next swing: its own peak
    call(3.1, 0.015)
    assert controller._late_call is None


def _payload_walk(late: bool, ramp: bool = False, sway: bool = False):
    """``forward`` with ``HOLD`` and the payload, the landed steps' figures: without
    ``ROBUST_PAYLOAD`` unless ``late``, with ``ROBUST_RAMP`` if ``ramp``, without
    ``ROBUST_SWAY``, ``ROBUST_CENTRE`` and ``ROBUST_DWELL`` (the base the late call was
    measured on; with the sway's centre on the footholds the landing without the late call
    is a soft one too: 1.94 cm/s) unless ``sway``; always without ``ROBUST_SOFT4`` (it
    joined ``HOLD`` later, with a nominal-only ramp of its own)."""
    assert ROBUST_PAYLOAD.items() <= HOLD.items()
    assert not ROBUST_RAMP.keys() & hold_without(ROBUST_SOFT4).keys()
    later = [ROBUST_SWAY, ROBUST_CENTRE, ROBUST_DWELL]
    parts = ([] if late else [ROBUST_PAYLOAD]) + ([] if sway else later) + [ROBUST_SOFT4]
    hold = hold_without(*parts) | (ROBUST_RAMP if ramp else {})
    s = with_overrides(scenario("forward"), {**hold, **PAYLOAD, "run.duration": "6"})
    result = s.execute()
    assert result.ok
    f = walk_figures(result.log, s.direction)
    return [st for st in f.steps if st.contact is not None]


def _second_left(steps) -> tuple[float, float]:
    """The second left landing's speed [m/s] and peak force [N]."""
    step = [st for st in steps if st.side == "l"][1]
    return step.landing_speed, step.peak_force


def test_with_a_payload_aside_the_late_calls_keep_the_landings_nominal() -> None:
    """``HOLD`` (without ``ROBUST_RAMP`` and ``ROBUST_SWAY``, the base the late call was
    measured on) with 10 kg 20 cm aside (``sim``, 6 s, three landings).

    Without ``ROBUST_PAYLOAD`` the right foot's late call (its DCM error reaching the
    step timing's 4 cm 1.5 cm above the ground) sends it to the foothold predicted 0.3 s
    on, 9 cm outward: it lands askew and the next, left, landing comes down at 11.9 cm/s
    and loads 1077 N (the walk falls at 12.3 s; measured before ``ROBUST_TOE`` and
    ``ROBUST_RATE`` joined ``HOLD``). With it that left landing is a nominal soft one,
    under 2 cm/s and 50 N (measured 1.7 cm/s, 26 N; the walk holds 40 s).
    """
    speed, force = _second_left(_payload_walk(late=False))
    assert speed > 0.05 and force > 500.0
    speed, force = _second_left(_payload_walk(late=True))
    assert speed < 0.02 and force < 50.0


def test_with_the_scaled_sway_the_payload_walk_lands_softly_with_or_without_the_ramp() -> None:
    """On today's ``HOLD`` (with ``ROBUST_SWAY``) the same landing is a soft one without
    ``ROBUST_PAYLOAD`` (measured 1.46 cm/s) and with ``ROBUST_RAMP`` on top (1.49 cm/s, 19
    N): the scaled sway reaches the late foothold's wider stance."""
    for late, ramp in ((False, False), (True, True)):
        speed, force = _second_left(_payload_walk(late=late, ramp=ramp, sway=True))
        assert speed < 0.02 and force < 50.0, (late, ramp)


def test_with_a_payload_aside_the_ramp_undoes_the_late_calls() -> None:
    """Why ``ROBUST_RAMP`` is not in ``HOLD``: with it (and ``ROBUST_PAYLOAD``) the payload
    walk's second left landing is a hard one again (measured 12.8 cm/s, 1056 N at 5.33 s;
    the 40 s walk falls at 8.2 s on sim, 8.3 s on MuJoCo; without the ramp it holds 40 s),
    on ``HOLD`` without ``ROBUST_SWAY``; with it the landing is soft (the test above)."""
    speed, force = _second_left(_payload_walk(late=True, ramp=True))
    assert speed > 0.05 and force > 500.0


def test_late_call_is_in_the_hold_presets_only_and_the_ramp_in_none() -> None:
    """``ROBUST_PAYLOAD`` is part of ``HOLD``, no other preset sets it; ``ROBUST_RAMP`` is
    in no preset: the hold presets ramp the nominal touchdowns over ``ROBUST_SOFT4``'s
    0.05 s, not its 0.1 s; the others not at all."""
    assert ROBUST_PAYLOAD.items() <= HOLD.items()
    for name, s in SCENARIOS.items():
        hold = name in ("forward-hold", "backward-hold")
        assert s.controller.step_adjustment.late_call_height == (0.022 if hold else None)
        assert s.controller.load_transfer_nominal_only is hold
        assert s.controller.load_transfer_time == (0.05 if hold else 0.0)


def test_the_ramp_skips_a_touchdown_the_step_adjustment_changed() -> None:
    """``load_transfer_nominal_only``: alpha as before after a nominal touchdown, none after
    an adjusted one; without it, alpha after either."""
    for only in (False, True):
        params = ControllerParams(
            load_transfer_time=0.1,
            load_transfer_nominal_only=only,
            step_adjustment=StepAdjustmentParams(enabled=True),
        )
        controller = WalkingController(WalkReference(speed=0.06), params=params)
        controller.phase_logic.touchdowns.append((2.0, "l"))
        eps = params.qp.regularization
        for adjusted in (False, True):
            controller._adjusted_touchdown = adjusted
            scale = controller._load_scale(2.03, Phase.DOUBLE)
            if only and adjusted:
                assert scale is None
            else:
                np.testing.assert_allclose(scale[12:], math.sqrt(eps / (eps + 0.7 / 0.3)))
                np.testing.assert_array_equal(scale[0:12], 1.0)
    for bad in ({"load_transfer_time": 0.0}, {"step_adjustment": StepAdjustmentParams()}):
        with pytest.raises(ValueError, match="load_transfer_nominal_only needs"):
            dataclasses.replace(params, **bad)


def _inward_push(ramp: dict) -> bool:
    """``forward-hold`` pushed 45 N s inward (270 deg) in its first left single support."""
    push = {"push.impulse": "45", "push.direction": "270", "push.phase": "single"}
    s = with_overrides(scenario("forward-hold"), {**push, "push.stance": "left", **ramp})
    s = s.resolved()
    s = with_overrides(s, {"run.duration": str(s.push.time + 4.0)})
    return s.execute().ok


def test_the_ramp_for_nominal_touchdowns_keeps_the_inward_capture_step() -> None:
    """A 45 N s inward push in single support (``sim``, 4 s after it): with the ramp at
    every touchdown (0.1 s) the capture step's foot takes its load too slowly and the walk
    falls (4.05 s); with the ramp for nominal touchdowns only (``ROBUST_RAMP``, on top of
    ``HOLD``) it walks."""
    assert ROBUST_RAMP["controller.load_transfer_nominal_only"] == "true"
    assert not _inward_push({**ROBUST_RAMP, "controller.load_transfer_nominal_only": "false"})
    assert _inward_push(ROBUST_RAMP)
