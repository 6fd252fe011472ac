"""The reference clock that waits for a late swing (hybrid_walk.gait_clock): its definition."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hybrid_walk.gait_clock import GaitClock, GaitClockParams
from hybrid_walk.references import WalkReference
from hybrid_walk.scenarios import (
    ROBUST_CENTRE,
    ROBUST_DWELL,
    ROBUST_SOFT4,
    STAIRS_CLOCK,
    STAIRS_EDGES,
    STAIRS_RISER_WAIT,
    STAIRS_WITHOUT,
    hold_without,
    scenario,
    with_overrides,
)

H = 0.0005  # tick [s]
CLOCK = {"controller.gait_clock.enabled": "true"}


def _drive(clock: GaitClock, times, single, load, lead):
    """(s_x, s_y) per tick, with the phase, swing load and lead given per tick."""
    out = []
    for k, t in enumerate(times):
        out.append(clock.advance(float(t)))
        clock.decide(float(t), single[k], load[k], lead[k])
    return np.array(out)


def test_no_wait_is_the_wall_clock_bit_for_bit():
    times = np.arange(4000) * H
    n = len(times)
    s = _drive(GaitClock(), times, [False] * n, [0.0] * n, [1.0] * n)
    assert np.array_equal(s[:, 0], times) and np.array_equal(s[:, 1], times)


@pytest.mark.parametrize("rate", [0.0, 0.25])
@pytest.mark.parametrize("coupled", [True, False])
def test_sway_clock_waits_while_the_swing_foot_is_up(rate, coupled):
    """Single support from 1 s, foot down at 3 s: s_y = t until 1 + late_after, then
    advances at ``rate`` until the touchdown, then at 1 again; s_x with it if coupled
    (``ramp_waits_with_sway``), else never waits (the lead is below ``max_lead``)."""
    p = GaitClockParams(enabled=True, late_after=0.5, rate=rate, ramp_waits_with_sway=coupled)
    times = np.arange(int(4.0 / H) + 1) * H
    single = [1.0 <= t < 3.5 for t in times]
    load = [0.0 if t < 3.0 else 50.0 for t in times]
    s = _drive(GaitClock(p), times, single, load, [-1.0] * len(times))
    start, end = 1.0 + 0.5, 3.0  # the wait, wall time (to a tick)
    expected = np.where(
        times <= start, times, np.where(times <= end, start + rate * (times - start), 0.0)
    )
    after = times > end
    expected[after] = times[after] - (1.0 - rate) * (end - start)
    np.testing.assert_allclose(s[:, 1], expected, atol=2 * H)
    np.testing.assert_array_equal(s[:, 0], s[:, 1] if coupled else times)


def test_ramp_clock_waits_while_the_reference_leads_the_stance_sole():
    p = GaitClockParams(enabled=True, late_after=10.0, max_lead=0.01)
    times = np.arange(2000) * H
    lead = [0.02 if 200 <= k < 800 else 0.0 for k in range(len(times))]
    s = _drive(GaitClock(p), times, [True] * len(times), [0.0] * len(times), lead)
    waited = times[800] - times[200]
    assert s[-1, 0] == pytest.approx(times[-1] - waited, abs=1e-12)
    assert np.ptp(s[201:801, 0]) == pytest.approx(0.0, abs=1e-12)  # held
    np.testing.assert_array_equal(s[:, 1], times)


def test_a_touching_swing_foot_stops_the_wait():
    p = GaitClockParams(enabled=True, late_after=0.0, max_lead=0.0, contact_force=1.0)
    times = np.arange(100) * H
    n = len(times)
    s = _drive(GaitClock(p), times, [True] * n, [1.5] * n, [1.0] * n)
    np.testing.assert_array_equal(s, np.stack([times, times], axis=1))


def test_scaled_rates_are_the_derivatives_of_the_reference_on_the_clock():
    """v(t) = d/dt ref(s(t)) by finite differences, while the clocks run at 0.3 and 0.6."""
    ref = WalkReference(speed=0.06, sway=0.095)
    clock = GaitClock(GaitClockParams(enabled=True, rate=0.3))
    clock.advance(2.0)
    clock.rate_x, clock.rate_y = 0.3, 0.6
    h = 1e-6
    s_x, s_y = 2.0 - clock.lag_x, 2.0 - clock.lag_y
    target = clock.combined(ref(s_x), ref(s_y))
    x = lambda t: ref(s_x + 0.3 * (t - 2.0)).position[0]  # noqa: E731
    y = lambda t: ref(s_y + 0.6 * (t - 2.0)).position[1]  # noqa: E731
    assert target.velocity[0] == pytest.approx((x(2 + h) - x(2 - h)) / (2 * h), rel=1e-6)
    assert target.velocity[1] == pytest.approx((y(2 + h) - y(2 - h)) / (2 * h), rel=1e-6)
    ay = (y(2 + h) - 2 * y(2.0) + y(2 - h)) / h**2
    assert target.acceleration[1] == pytest.approx(ay, rel=1e-3)


@pytest.mark.parametrize(
    "field, value, message",
    [("rate", 1.5, "rate"), ("late_after", -1.0, "late_after"), ("max_lead", np.inf, "max_lead")],
)
def test_bad_parameters_are_refused(field, value, message):
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(GaitClockParams(), **{field: value})


def test_time_going_back_is_refused():
    clock = GaitClock()
    clock.advance(1.0)
    with pytest.raises(ValueError, match="went back"):
        clock.advance(0.5)


def test_walk_reference_holds_while_the_clock_waits():
    """forward-hold (without ``ROBUST_DWELL``, whose clock keeps its single-support waits
    off) with the clock, 3.5 s flat: the sway waits at its extreme for the swing foot;
    while it waits the logged y reference does not move and the swing foot senses < 1 N."""
    base = with_overrides(scenario("forward"), hold_without(ROBUST_DWELL))
    s = with_overrides(base, {**CLOCK, "run.duration": "3.5"})
    s = s.resolved()
    controller, plant = s.build()
    from hybrid_walk.runner import run

    log = run(controller, plant, dataclasses.replace(s.run, log_every=1)).log
    waits = [w for w in controller.gait_clock.waits["y"] if w[1] - w[0] > 0.1]
    assert waits, "the sway never waited"
    t, ref, phase = log["t"], log["trunk_ref"], log["phase"]
    forces = log["corner_force"][..., 2]
    for a, b in waits:
        inside = (t > a + 1e-9) & (t < b - 1e-9)  # b: the tick the foot touched
        assert np.ptp(ref[inside, 1]) < 1e-12
        swing = np.where(phase[inside, None] == 1, forces[inside, 4:8], forces[inside, 0:4])
        assert np.linalg.norm(swing, axis=1).max() < 1.0 + 1e-9


@pytest.mark.slow
def test_forward_hold_crosses_the_first_stair_edge_with_the_clock():
    """5 x 5 cm stairs from x = 0.5 m, 17.5 s on sim, ``STAIRS_EDGES`` + ``STAIRS_CLOCK``
    and the riser fixes (``benchmarks/stairs.py``'s ``riser-wait``): the robot stands with
    both feet on the first tread (0.05 m, the terrain's own height under the soles), every
    touchdown clean; with the clock alone (on today's ``HOLD``) it has fallen by 14.5 s."""
    from hybrid_walk.metrics import walk_figures
    from hybrid_walk.perturbations import terrain_height

    stairs = {
        "terrain.kind": "stairs",
        "terrain.height": "0.05",
        "terrain.count": "5",
        "run.min_trunk_height": "0.05",
        "run.duration": "17.5",
    }
    clock = with_overrides(scenario("forward-hold"), {**stairs, **STAIRS_EDGES, **STAIRS_CLOCK})
    assert clock.execute().outcome == "fell"
    s = with_overrides(clock, STAIRS_RISER_WAIT)
    result = s.execute()
    assert result.outcome == "ok"
    log = result.log
    sole = log["sole_pos"][-1]
    np.testing.assert_allclose(terrain_height(s.terrain, sole[:, 0], sole[:, 1]), 0.05)
    np.testing.assert_allclose(sole[:, 2], 0.05, atol=0.005)
    assert log["corner_contact"][-1].reshape(2, 4).any(axis=1).all()
    f = walk_figures(log, s.direction)
    assert f.touchdowns >= 6 and f.clean_steps == f.touchdowns


@pytest.mark.parametrize("double_max_lead", [None, 0.0])
def test_ramp_clock_waits_in_double_support_past_the_leading_toe(double_max_lead):
    """Double support throughout: the reference leads the leading toe by 2 cm over ticks
    200-800. With ``double_max_lead`` = 0 the ramp's s_x is held there (t minus the 0.3 s
    wait after it), the sway's never; None (default) runs both on the wall clock."""
    p = GaitClockParams(enabled=True, double_max_lead=double_max_lead)
    times = np.arange(2000) * H
    n = len(times)
    lead = [0.02 if 200 <= k < 800 else -0.05 for k in range(n)]
    s = _drive(GaitClock(p), times, [False] * n, [0.0] * n, lead)
    np.testing.assert_array_equal(s[:, 1], times)
    if double_max_lead is None:
        np.testing.assert_array_equal(s[:, 0], times)
    else:
        waited = times[800] - times[200]
        assert s[-1, 0] == pytest.approx(times[-1] - waited, abs=1e-12)
        assert np.ptp(s[201:801, 0]) == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError, match="double_max_lead"):
        GaitClockParams(double_max_lead=float("nan"))


@pytest.mark.parametrize("double_late_after", [None, 0.8])
def test_sway_clock_waits_in_a_long_double_support(double_late_after):
    """Single support (swing foot loaded: no wait) to 1 s, double support 1-3 s, then
    single again. With ``double_late_after`` = 0.8 s the sway's s_y is t up to 1.8 s, held
    to 3 s, then t - 1.2 s; the ramp's never waits. None (default): both are t."""
    p = GaitClockParams(enabled=True, double_late_after=double_late_after)
    times = np.arange(int(4.0 / H) + 1) * H
    n = len(times)
    single = [not (1.0 <= t < 3.0) for t in times]
    s = _drive(GaitClock(p), times, single, [50.0] * n, [-1.0] * n)
    np.testing.assert_array_equal(s[:, 0], times)
    if double_late_after is None:
        np.testing.assert_array_equal(s[:, 1], times)
        return
    expected = np.clip(times, None, 1.8)
    expected[times >= 3.0] = times[times >= 3.0] - 1.2
    np.testing.assert_allclose(s[:, 1], expected, atol=2 * H)
    for bad in (float("nan"), -0.1):
        with pytest.raises(ValueError, match="double_late_after"):
            GaitClockParams(double_late_after=bad)


@pytest.mark.parametrize("double_ramp_after", [None, 0.8])
def test_ramp_clock_waits_in_a_long_double_support_after_a_step(double_ramp_after):
    """Closed form. Double support to 1 s (the walk's first: never held, though longer
    than 0.8 s), single support 1-1.5 s (its swing foot up: the single-support waits
    off), double support 1.5-3.5 s, then single. With ``double_ramp_after`` = 0.8 s the
    ramp's s_x is t up to 2.3 s, held to 3.5 s, then t - 1.2 s; the sway's s_y never
    waits. None (default): both are t."""
    p = GaitClockParams(enabled=True, single_waits=False, double_ramp_after=double_ramp_after)
    times = np.arange(int(4.0 / H) + 1) * H
    n = len(times)
    single = [1.0 <= t < 1.5 or t >= 3.5 for t in times]
    s = _drive(GaitClock(p), times, single, [0.0] * n, [1.0] * n)
    np.testing.assert_array_equal(s[:, 1], times)
    if double_ramp_after is None:
        np.testing.assert_array_equal(s[:, 0], times)
        return
    expected = np.clip(times, None, 2.3)
    expected[times >= 3.5] = times[times >= 3.5] - 1.2
    np.testing.assert_allclose(s[:, 0], expected, atol=2 * H)
    assert np.array_equal(s[times <= 2.3, 0], times[times <= 2.3])  # bit for bit before
    for bad in (float("nan"), -0.1, float("inf")):
        with pytest.raises(ValueError, match="double_ramp_after"):
            GaitClockParams(double_ramp_after=bad)


def test_single_waits_off_leaves_a_late_swing_on_the_wall_clock():
    """A swing foot up 2.5 s in single support (late by ``late_after`` and leading the
    stance sole by ``max_lead``): with ``single_waits`` false neither clock waits."""
    p = GaitClockParams(enabled=True, single_waits=False)
    times = np.arange(int(3.0 / H) + 1) * H
    n = len(times)
    s = _drive(GaitClock(p), times, [t >= 0.5 for t in times], [0.0] * n, [1.0] * n)
    np.testing.assert_array_equal(s[:, 0], times)
    np.testing.assert_array_equal(s[:, 1], times)


def test_dwell_cannot_fire_in_the_flat_walk():
    """``forward-hold`` without ``ROBUST_DWELL`` and with it (the preset), 3.6 s flat on sim
    (the first step and double support, 0.8 s): the same log, bit for bit (its rule waits
    for a double support after a step of 1 s)."""
    without = {**hold_without(ROBUST_DWELL), "run.duration": "3.6"}
    base = with_overrides(scenario("forward"), without)
    a = base.execute().log
    b = with_overrides(base, ROBUST_DWELL).execute().log
    for key in ("q", "tau", "trunk_ref", "phase"):
        np.testing.assert_array_equal(a[key], b[key])


def _pushed_forward(extra: dict[str, str]):
    """``forward-hold`` on MuJoCo without ``ROBUST_DWELL``, ``ROBUST_CENTRE`` and
    ``ROBUST_SOFT4`` (the base the dwell was measured on) + ``extra``, 40 N s at 0 deg in
    the first left single support, 10 s after the push."""
    o = {
        **hold_without(ROBUST_DWELL, ROBUST_CENTRE, ROBUST_SOFT4),
        "plant": "mujoco",
        **extra,
        "push.impulse": "40",
        "push.direction": "0",
        "push.phase": "single",
        "push.step": "1",
        "push.stance": "left",
        "run.duration": "40",
    }
    s = with_overrides(scenario("forward"), o).resolved()
    return with_overrides(s, {"run.duration": str(s.push.time + 10.0)}), s.push.time


@pytest.mark.slow
def test_dwell_walks_on_after_a_forward_push_that_fells_the_walk_late():
    """MuJoCo, ``ROBUST_SWAY``, 40 N s along +x in single support: without ``ROBUST_DWELL``
    the walk stands 4 s after the push and falls before 10 s (7.99 s); with it, it walks
    10 s, at least 4 touchdowns after the push, no double support after the push over 2.5 s
    (the one that fell lasted 2.4 s with the ramp running)."""
    pytest.importorskip("mujoco")

    s, t_push = _pushed_forward({})
    r = s.execute()
    assert r.outcome == "fell" and t_push + 4.0 < r.log["t"][-1] < t_push + 10.0
    s, t_push = _pushed_forward(ROBUST_DWELL)
    r = s.execute()
    assert r.outcome == "ok"
    t, phase = r.log["t"], r.log["phase"]
    changes = np.flatnonzero(np.diff(phase)) + 1
    events = [(t[i], int(phase[i])) for i in changes if t[i] > t_push]
    ends = [*events[1:], (t[-1], -1)]  # (the last phase runs to the end)
    doubles = [b - a for (a, p), (b, _) in zip(events, ends, strict=True) if p == 0]
    assert sum(1 for _, p in events if p == 0) >= 4
    assert max(doubles) < 2.5


def test_the_stair_dicts_take_hold_without_the_parts_stairs_do_not_take():
    """``STAIRS_EDGES`` sets the keys of ``STAIRS_WITHOUT`` (``ROBUST_SWAY``,
    ``ROBUST_CENTRE``, ``ROBUST_DWELL``, ``ROBUST_SOFT4``: each felled or stalled a stair
    case) back to the base walk's, so the stair walks' controller and swing law on
    ``forward-hold`` are the ones on ``HOLD`` without them; the clock off with its
    defaults, the thesis's sway amplitude, the landing without the touch."""
    bare = with_overrides(scenario("forward"), hold_without(*STAIRS_WITHOUT))
    for stairs in ({}, STAIRS_RISER_WAIT):
        on_hold = with_overrides(scenario("forward-hold"), {**STAIRS_EDGES, **stairs})
        on_bare = with_overrides(bare, {**STAIRS_EDGES, **stairs})
        assert on_hold.controller == on_bare.controller
        assert on_hold.swing == on_bare.swing
    swing = with_overrides(scenario("forward-hold"), STAIRS_EDGES).swing
    assert not swing.landing_sensed_ground and swing.landing_settle_time is None
    clock = with_overrides(scenario("forward-hold"), STAIRS_EDGES).controller
    assert not clock.gait_clock.enabled and clock.gait_clock.double_ramp_after is None
    assert clock.sway_width.gain == 0.0 and clock.sway_width.centre_rate is None
    assert not clock.sway_width.enabled
