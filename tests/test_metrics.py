"""Impact figures and saturation counts of hybrid_walk.metrics against closed forms."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hybrid_walk.log import RunLog
from hybrid_walk.metrics import lowpass, walk_figures
from hybrid_walk.phase import Phase

DT = 5e-4  # log period [s]
F0 = 600.0  # settled normal force of the landing foot [N]
RAMP = 0.005  # its linear rise after contact [s]
T_CONTACT = 0.5  # first contact of the left foot [s]
V_SOLE = np.array([0.3, 0.0, -0.2])  # the left sole's velocity before contact [m/s]


def landing_log() -> RunLog:
    """One left swing: single support from 0.1 s, the sole falling at V_SOLE onto the
    ground at T_CONTACT (first loaded sample), its force rising linearly to F0 in RAMP,
    double support from 0.6 s. Joint 3 clipped in 7 of the plant steps."""
    names = [f"j{i}" for i in range(12)]
    log = RunLog(names, meta={"outcome": "ok", "saturated_steps": {"j3": 7}, "plant_steps": 2000})
    for k in range(2001):
        t = k * DT
        left = np.array([0.0, 0.1, 0.0]) + V_SOLE * min(t - T_CONTACT, 0.0)
        if t < 0.1:  # still on the ground before the swing starts
            left = np.array([0.0, 0.1, 0.0]) + V_SOLE * (0.1 - T_CONTACT)
            left[2] = 0.0
        _append_swing_sample(log, k, np.array([[0.1, -0.1, 0.0], left]))
    return log


def _append_swing_sample(
    log: RunLog, k: int, sole: np.ndarray, touches: tuple[tuple[float, float], ...] = ()
) -> None:
    """Sample k of the constructed left swings: right single support in [0.1, 0.6) s, the
    right foot standing on 200 N, the left's force rising linearly from T_CONTACT to F0 in
    RAMP, and 100 N on a left corner over each (start, duration) [s] of ``touches``."""
    t = k * DT
    q = np.zeros(19)
    q[2], q[6] = 0.5, 1.0
    force = np.zeros((8, 3))
    force[0:4, 2] = 200.0  # the right foot stands
    if k >= round(T_CONTACT / DT):
        force[4:8, 2] = F0 / 4 * min((t - T_CONTACT) / RAMP, 1.0) + 1e-9
    for start, duration in touches:
        if round(start / DT) <= k < round((start + duration) / DT):
            force[4, 2] = 100.0
    log.append(
        t=t,
        q=q,
        v=np.zeros(18),
        tau=np.zeros(12),
        trunk_ref=q[0:3],
        trunk_ref_vel=np.zeros(3),
        trunk_ref_rpy=np.zeros(3),
        corner_force=force,
        corner_contact=force[:, 2] > 0,
        phase=int(Phase.RIGHT if 0.1 <= t < 0.6 else Phase.DOUBLE),
        qp_status=0,
        qp_solve_time=0.0,
        swing_gravity=np.zeros(3),
        sole_pos=sole,
        saturated=np.zeros(12, dtype=int),
    )


def test_impact_figures_of_a_known_landing() -> None:
    f = walk_figures(landing_log())
    (step,) = [s for s in f.steps if s.side == "l"]
    assert step.contact == pytest.approx(T_CONTACT)
    assert step.landing_speed == pytest.approx(-V_SOLE[2], rel=1e-9)
    assert step.sole_speed == pytest.approx(float(np.linalg.norm(V_SOLE)), rel=1e-9)
    # Trapezoids are exact on a piecewise-linear force with breaks on the samples.
    assert step.impulse_10ms == pytest.approx(F0 * (RAMP / 2 + 0.010 - RAMP), rel=1e-6)
    assert step.impulse_30ms == pytest.approx(F0 * (RAMP / 2 + 0.030 - RAMP), rel=1e-6)
    assert step.peak_force == pytest.approx(F0, rel=1e-6)
    # A 50 Hz low-pass of a 5 ms ramp to F0: below F0 at first, then at most the zero-phase
    # overshoot; within 30 ms it reaches 0.9 F0 (the step response's rise time is ~8 ms).
    assert 0.9 * F0 < step.peak_force_lp < 1.1 * F0
    assert f.impacts["impulse_30ms"] == pytest.approx(step.impulse_30ms)
    assert set(f.as_dict()) >= {"impacts", "saturated_steps", "steps", "touchdowns"}


def test_saturation_is_reported() -> None:
    f = walk_figures(landing_log())
    assert f.saturated and f.saturated_steps["j3"] == 7 and f.saturated_steps["j0"] == 0
    assert f.saturated_fraction["j3"] == pytest.approx(7 / 2000)


@pytest.mark.parametrize("freq,gain", [(5.0, 1 / (1 + 0.1**4)), (50.0, 0.5), (200.0, None)])
def test_lowpass_is_a_zero_phase_butterworth(freq: float, gain: float | None) -> None:
    """Forward and backward through a 2nd-order Butterworth at 50 Hz: the gain is |H|^2,
    1 / (1 + (f / f_c)^4) for the analogue prototype, exactly 1/2 at the (pre-warped)
    cut-off, and no phase shift."""
    t = np.arange(0.0, 2.0, DT)
    x = np.sin(2 * math.pi * freq * t)
    y = lowpass(t, x)
    mid = slice(len(t) // 4, 3 * len(t) // 4)  # away from the ends
    fit = np.linalg.lstsq(
        np.c_[np.sin(2 * math.pi * freq * t[mid]), np.cos(2 * math.pi * freq * t[mid])],
        y[mid],
        rcond=None,
    )[0]
    if gain is None:
        assert np.hypot(*fit) < 0.01  # 1 / (1 + 4^4) = 0.004 for the prototype
    else:
        assert fit[0] == pytest.approx(gain, abs=2e-3 if freq < 50 else 1e-6)
        assert abs(fit[1]) < 1e-6  # zero phase
    assert np.isnan(lowpass(t[::4], x[::4])).all()  # 500 Hz logs are refused


def test_a_coarse_log_has_no_low_passed_peak_and_says_none() -> None:
    log = landing_log()
    coarse = RunLog(log.joint_names, dict(log.meta))
    coarse._rows = {k: rows[::10] for k, rows in log._rows.items()}  # 200 Hz
    f = walk_figures(coarse)
    assert math.isnan(f.impacts["peak_force_lp"])
    d = f.as_dict()
    assert d["impacts"]["peak_force_lp"] is None and d["steps"][0]["peak_force_lp"] is None
    json.dumps(d, allow_nan=False)  # strict JSON


def slope_log(
    angle: float, along: float, towards: float, touches: tuple[tuple[float, float], ...] = ()
) -> RunLog:
    """One left swing on a slope of ``angle`` [deg] (rising along +x): the sole moves at
    ``along`` [m/s] along the slope and ``towards`` [m/s] towards it along its normal,
    reaching it at T_CONTACT; the force as in landing_log, and 100 N on the foot over each
    (start, duration) [s] of ``touches`` before it."""
    a = math.radians(angle)
    tangent, normal = (
        np.array([math.cos(a), 0.0, math.sin(a)]),
        np.array([-math.sin(a), 0, math.cos(a)]),
    )
    velocity = along * tangent - towards * normal
    names = [f"j{i}" for i in range(12)]
    meta = {"outcome": "ok", "parameters": {"terrain": {"kind": "slope", "angle": angle}}}
    log = RunLog(names, meta=meta)
    for k in range(2001):
        t = k * DT
        left = np.array([0.0, 0.1, 0.0]) + velocity * (max(min(t, T_CONTACT), 0.1) - T_CONTACT)
        _append_swing_sample(log, k, np.array([[0.1, -0.1, math.tan(a) * 0.1], left]), touches)
    return log


@pytest.mark.parametrize("angle", [-5.0, 0.0, 5.0])
def test_landing_speed_is_along_the_slope_normal(angle: float) -> None:
    """On a slope the landing speed is the approach along the terrain's normal, whatever the
    foot's travel along it; the world-vertical speed is w cos(a) - u sin(a)."""
    u, w = 0.1, 0.015
    (step,) = [s for s in walk_figures(slope_log(angle, u, w)).steps if s.side == "l"]
    a = math.radians(angle)
    assert step.contact == pytest.approx(T_CONTACT)
    assert step.landing_speed == pytest.approx(w, rel=1e-9)
    assert step.vertical_speed == pytest.approx(w * math.cos(a) - u * math.sin(a), rel=1e-9)
    assert step.scuff_impulse == 0.0


def test_a_touch_left_again_is_a_scuff_not_the_landing() -> None:
    """A 5 ms touch 0.2 s before the landing is a scuff: the landing's contact and speed
    stay those of the real landing, and the touch's impulse, 100 N over 5 ms, is the
    scuff's; a touch 5 ms before the landing (a bounce-length gap) is the landing's start."""
    scuffed = walk_figures(slope_log(-5.0, 0.1, 0.015, touches=((0.3, 0.005),)))
    (step,) = [s for s in scuffed.steps if s.side == "l"]
    assert step.contact == pytest.approx(T_CONTACT)
    assert step.landing_speed == pytest.approx(0.015, rel=1e-9)
    # Ten loaded samples at 100 N between unloaded ones: trapezoids give 100 N x 10 DT.
    assert step.scuff_impulse == pytest.approx(100.0 * 0.005, rel=1e-9)
    assert scuffed.scuffed_steps == 1
    early = walk_figures(slope_log(-5.0, 0.1, 0.015, touches=((T_CONTACT - 0.01, 0.005),)))
    (step,) = [s for s in early.steps if s.side == "l"]
    assert step.contact == pytest.approx(T_CONTACT - 0.01)
    assert early.scuffed_steps == 0


def test_a_foot_dragged_through_its_swing_is_a_scuff_from_the_start() -> None:
    """A foot that never unloads (100 N from the swing's start at 0.1 s until the
    landing's ramp at T_CONTACT): the whole swing, to the sample before the touchdown at
    0.6 s, is the scuff, and the landing is the swing's last contact (the touchdown), not
    its apex."""
    dragged = walk_figures(slope_log(0.0, 0.1, 0.015, touches=((0.1, T_CONTACT - 0.1),)))
    (step,) = [s for s in dragged.steps if s.side == "l"]
    assert step.contact == pytest.approx(0.6)
    # 100 N from 0.1 s to the last sample before T_CONTACT, half a sample down to the
    # ramp's start, F0 over the ramp (half) and after it to the sample before 0.6 s.
    drag = 100.0 * (T_CONTACT - DT - 0.1) + 0.5 * 100.0 * DT
    landing = F0 * (RAMP / 2 + (0.6 - DT - T_CONTACT) - RAMP)
    assert step.scuff_impulse == pytest.approx(drag + landing, rel=1e-6)
    assert dragged.scuffed_steps == 1


def test_the_landing_speed_of_a_coarse_log_is_the_approach_not_the_sinking() -> None:
    """A log every 5 ms: the sole approaches at 1.2 cm/s, touches 3.5 ms before the first
    loaded sample and sinks 1 mm into the contact in the 2 ms after (the load's spike).
    The landing speed is the approach's, 1.2 cm/s; the 10 ms up to the loaded sample
    itself would give (0.0065 w + 0.001) / 0.01 = 10.8 cm/s."""
    w, touch, sink = 0.012, T_CONTACT - 0.0035, 0.001
    names = [f"j{i}" for i in range(12)]
    log = RunLog(names, meta={"outcome": "ok"})
    for k in range(0, 2001, 10):  # every 5 ms
        t = k * DT
        z = -w * (min(max(t, 0.1), touch) - touch) - sink * min(max(t - touch, 0.0) / 0.002, 1)
        _append_swing_sample(log, k, np.array([[0.1, -0.1, 0.0], [0.0, 0.1, z]]))
    (step,) = [s for s in walk_figures(log).steps if s.side == "l"]
    assert step.contact == pytest.approx(T_CONTACT)
    assert step.landing_speed == pytest.approx(w, rel=1e-9)
