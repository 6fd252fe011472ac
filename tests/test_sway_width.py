"""The sway scaled to the measured stance width (hybrid_walk.sway_width): its definition."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_walk.references import WalkReference
from hybrid_walk.scenarios import (
    HOLD,
    ROBUST_CENTRE,
    ROBUST_DWELL,
    ROBUST_SOFT4,
    ROBUST_SWAY,
    hold_without,
    scenario,
    with_overrides,
)
from hybrid_walk.sway_width import SwayWidth, SwayWidthParams

H = 0.001  # controller tick [s]


def _soles(width: float) -> np.ndarray:
    return np.array([[0.0, -width / 2, 0.0], [0.2, width / 2, 0.0]])


def test_the_nominal_width_leaves_the_reference_as_it_is():
    sway = SwayWidth(SwayWidthParams(gain=1.34))
    ref = WalkReference()
    for k in range(3000):
        t = k * H
        assert sway.update(t, _soles(0.171), double=k % 2000 < 800) == 1.0
        target = ref(t)
        assert sway.apply(target, 0.0) is target


@pytest.mark.parametrize("gain", [1.0, 1.34])
def test_the_scale_ramps_at_its_rate_to_one_plus_gain_times_the_excess(gain):
    """w0 = 0.17, then 0.24 from t = 0.1 s: s = min(1 + rate (t - 0.1), 1 + k (0.24 / 0.17 - 1))
    (the first tick after the change already moves by one rate step)."""
    p = SwayWidthParams(gain=gain, rate=1.0)
    sway = SwayWidth(p)
    target = 1.0 + gain * (0.24 / 0.17 - 1.0)
    for k in range(1500):
        t = k * H
        s = sway.update(t, _soles(0.17 if t < 0.1 - H / 2 else 0.24), double=True)
        expected = min(1.0 + p.rate * max(t - 0.1 + H, 0.0), target) if t >= 0.1 - H / 2 else 1.0
        assert s == pytest.approx(expected, abs=1e-9), t


def test_a_narrower_stance_never_shrinks_the_sway_and_the_cap_holds():
    sway = SwayWidth(SwayWidthParams(gain=5.0, max_scale=1.5, rate=100.0))
    sway.update(0.0, _soles(0.2), double=True)
    assert sway.update(0.1, _soles(0.1), double=True) == 1.0
    assert sway.update(0.2, _soles(0.4), double=True) == 1.5


def test_the_width_is_held_in_single_support():
    """A swing foot's lateral motion is not the stance width: w is read in double support only."""
    sway = SwayWidth(SwayWidthParams(gain=1.0, rate=1000.0))
    sway.update(0.0, _soles(0.2), double=True)
    sway.update(0.01, _soles(0.3), double=True)
    assert sway.width == pytest.approx(0.3)
    sway.update(0.02, _soles(0.1), double=False)
    assert sway.width == pytest.approx(0.3) and sway.scale == pytest.approx(1.5)


def test_the_scaled_sway_is_the_reference_about_its_centre_times_s_with_its_derivatives():
    """y' - c = s (y - c); the lateral velocity and acceleration are the derivatives of y' for
    a constant s (central differences of the scaled reference), x and z untouched."""
    sway = SwayWidth(SwayWidthParams(gain=1.0, rate=1000.0))
    sway.update(0.0, _soles(0.2), double=True)
    sway.update(0.01, _soles(0.26), double=True)
    s, c, ref = sway.scale, 0.02, WalkReference(y0=0.02)
    assert s == pytest.approx(1.3)
    h = 1e-5
    for t in (0.3, 1.1, 2.7):
        a, b, m = sway.apply(ref(t - h), c), sway.apply(ref(t + h), c), sway.apply(ref(t), c)
        raw = ref(t)
        assert m.position[1] - c == pytest.approx(s * (raw.position[1] - c), abs=1e-12)
        assert np.array_equal(m.position[[0, 2]], raw.position[[0, 2]])
        assert m.velocity[1] == pytest.approx((b.position[1] - a.position[1]) / (2 * h), abs=1e-6)
        assert m.acceleration[1] == pytest.approx(
            (b.velocity[1] - a.velocity[1]) / (2 * h), abs=1e-5
        )


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("gain", -1.0),
        ("rate", -0.1),
        ("max_scale", 0.9),
        ("max_scale", float("inf")),
        ("gain", float("nan")),
        ("rate", 0.0),  # with a gain: s would never leave 1
    ],
)
def test_bad_parameters_are_named(key, value):
    with pytest.raises(ValueError, match=f"sway_width.{key}"):
        SwayWidthParams(**{"gain": 1.0, key: value})


def _soles_about(midpoint: float, width: float) -> np.ndarray:
    return _soles(width) + np.array([0.0, midpoint, 0.0])


def test_the_centre_moves_to_the_soles_midpoint_at_its_rate_and_holds_in_single_support():
    """Midpoint 0 until t = 0.1 s, then 0.05 m: the centre is min(rate (t - 0.1 + h), 0.05)
    (one rate step on the first tick after the change), and a single support's midpoint
    (a swing foot's y) does not move it."""
    sway = SwayWidth(SwayWidthParams(centre_rate=0.1))
    for k in range(1000):
        t = k * H
        midpoint = 0.0 if t < 0.1 - H / 2 else 0.05
        sway.update(t, _soles_about(midpoint, 0.17), double=True)
        expected = min(0.1 * max(t - 0.1 + H, 0.0), 0.05) if t >= 0.1 - H / 2 else 0.0
        assert sway.centre == pytest.approx(expected, abs=1e-12), t
    assert sway.scale == 1.0  # (no gain: the width does not scale the sway)
    sway.update(1.0 + H, _soles_about(0.3, 0.17), double=False)
    assert sway.midpoint == pytest.approx(0.05) and sway.centre == pytest.approx(0.05)


@pytest.mark.parametrize("offset_y", [0.0, 0.03, -0.02])
def test_the_scaled_sway_is_about_the_soles_midpoint_after_the_step_adjusters_offset(offset_y):
    """With the adjuster's offset added after, the target is m + s (y - c): the reference's
    sway about its own centre c, scaled, moved onto the soles' midpoint m."""
    sway = SwayWidth(SwayWidthParams(gain=1.0, rate=1000.0, centre_rate=1000.0))
    sway.update(0.0, _soles_about(0.04, 0.2), double=True)
    sway.update(0.01, _soles_about(0.04, 0.26), double=True)
    s, c, ref = sway.scale, 0.02, WalkReference(y0=0.02)
    assert s == pytest.approx(1.3) and sway.centre == pytest.approx(0.04)
    for t in (0.3, 1.1, 2.7):
        raw, out = ref(t), sway.apply(ref(t), c, offset_y)
        y = out.position[1] + offset_y
        assert y - 0.04 == pytest.approx(s * (raw.position[1] - c), abs=1e-12)
        assert out.velocity[1] == pytest.approx(s * raw.velocity[1], abs=1e-12)


@pytest.mark.parametrize("value", [0.0, -0.1, float("nan"), float("inf")])
def test_a_bad_centre_rate_is_named(value):
    with pytest.raises(ValueError, match="sway_width.centre_rate"):
        SwayWidthParams(centre_rate=value)


def test_off_by_default_and_on_with_its_dict_and_in_hold():
    base = with_overrides(scenario("forward"), hold_without(ROBUST_SWAY, ROBUST_CENTRE))
    controller, _ = base.resolved().build()
    assert controller.sway_width is None
    controller, _ = with_overrides(base, ROBUST_SWAY).resolved().build()
    assert controller.sway_width is not None and controller.sway_width.params.gain == 1.34
    controller, _ = scenario("forward-hold").resolved().build()
    assert controller.sway_width is not None and controller.sway_width.params.gain == 1.34


def _inward_push_on_mujoco(hold: dict[str, str]):
    """``forward`` with ``hold`` on MuJoCo pushed 15 N s inward (270 deg) in its first left
    single support, walked 10 s after the push."""
    push = {"push.impulse": "15", "push.direction": "270", "push.phase": "single"}
    o = {**hold, "plant": "mujoco", **push, "push.stance": "left"}
    s = with_overrides(scenario("forward"), o)
    s = s.resolved()
    return with_overrides(s, {"run.duration": str(s.push.time + 10.0)}).execute()


@pytest.mark.slow
def test_the_late_fall_after_an_inward_capture_step_on_mujoco_is_gone_with_it() -> None:
    """Without the scaled sway (``HOLD`` as it was before it joined: without ``ROBUST_SWAY``
    and the ``ROBUST_CENTRE``, ``ROBUST_DWELL``, ``ROBUST_SOFT4`` that joined after it;
    with the first two alone, or the third, the walk holds too) the capture step's wide
    stance leaves the trunk short of the
    far foot's inner edge, no single support starts and the walk falls at 8.45 s (4.4 s
    after the push, past the survival maps' 4 s horizon); with it the walk resumes its
    steps: at least three single supports start in the last 8 s, and the last stance width
    is within 2 cm of nominal (0.171 m)."""
    pytest.importorskip("mujoco", reason='MuJoCo is an optional extra: pip install -e ".[mujoco]"')
    before = hold_without(ROBUST_SWAY, ROBUST_CENTRE, ROBUST_DWELL, ROBUST_SOFT4)
    without = _inward_push_on_mujoco(before)
    assert not without.ok and 7.5 < without.log["t"][-1] < 9.5, without.message
    result = _inward_push_on_mujoco(HOLD)
    assert result.ok, result.message
    t, phase = result.log["t"], result.log["phase"]
    starts = (phase[1:] != 0) & (phase[:-1] == 0) & (t[1:] > t[-1] - 8.0)
    assert starts.sum() >= 3, t[1:][starts]
    width = abs(result.log["sole_pos"][-1][1, 1] - result.log["sole_pos"][-1][0, 1])
    assert width == pytest.approx(0.171, abs=0.02)


def _inward_push_on_sim(base):
    """``base`` on sim pushed 45 N s inward (270 deg) in its first left single support, to
    9.6 s (``ROBUST_DWELL``'s lost cell of the survival maps, 10 s horizon)."""
    o = {"push.impulse": "45", "push.direction": "270", "push.phase": "single"}
    o |= {"push.step": "1", "push.stance": "left", "run.duration": "9.6"}
    return with_overrides(base, o).execute()


def test_the_hold_walks_the_inward_push_the_dwell_lost():
    """``forward-hold`` (``ROBUST_DWELL`` with the sway centred on the measured footholds,
    ``ROBUST_CENTRE``) walks the cell ``ROBUST_DWELL`` alone loses (9.33 s: the slow test
    below): its left foot lands 11.7 cm inward and the centre follows the stance's midpoint,
    so the sway no longer carries the capture point to the left sole's outer edge."""
    result = _inward_push_on_sim(scenario("forward-hold"))
    assert result.ok, result.message


@pytest.mark.slow
def test_without_the_centre_the_dwell_loses_the_inward_push():
    """``forward-hold`` without ``ROBUST_CENTRE`` (and ``ROBUST_SOFT4``, which joined later: with
    it the walk without the centre holds) falls at 9.33 s in the cell above."""
    before = hold_without(ROBUST_CENTRE, ROBUST_SOFT4)
    result = _inward_push_on_sim(with_overrides(scenario("forward"), before))
    assert not result.ok and 9.0 < result.log["t"][-1] < 9.6, result.message
