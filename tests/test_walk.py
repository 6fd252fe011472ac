"""Closed-loop scenarios of chapter 7 against the figures issue 4 asks of them.

The short runs are CI-sized; the thesis's 40 s walks are marked slow (``pytest -m slow``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hybrid_walk.mari2 import URDF_PATH
from hybrid_walk.metrics import step_responses, walk_figures
from hybrid_walk.references import StepReference
from hybrid_walk.scenarios import scenario, with_overrides


def test_stand_steps_settle_within_a_second_with_every_corner_down() -> None:
    """7.1: each step of the trunk pose settles within 1 s, the feet flat throughout."""
    result = with_overrides(scenario("stand-steps"), {"run.log_every": "1"}).execute()
    assert result.ok, result.message
    t = result.log["t"]
    # Every corner touches once the 0.2 mm initial drop has closed (a few ms).
    assert result.log["corner_contact"][t > 0.01].all()
    responses = step_responses(result.log, StepReference())
    assert len(responses) == len(StepReference().times)
    for r in responses:
        # Within 5 % of its final value after 1 s; no integral action, so the final value
        # falls short of the reference by a few percent: at least 95 % of the step.
        assert r.settling_time < 1.0, f"{r.coordinate} step at {r.time} s: {r.settling_time} s"
        assert r.reached > 0.95, f"{r.coordinate} step at {r.time} s reached {r.reached:.3f}"


def test_short_forward_walk_steps_alternately() -> None:
    """A CI-sized forward walk: two alternating touchdowns, each landing ahead, no fall."""
    result = with_overrides(scenario("forward"), {"run.duration": "4.2"}).execute()
    assert result.ok, result.message
    figures = walk_figures(result.log, direction=1.0)
    assert figures.touchdowns >= 2 and figures.alternating
    landed = [s for s in figures.steps if s.touchdown is not None]
    for step in landed:
        assert step.apex >= 0.01, f"{step.side} lifted only {step.apex * 100:.1f} cm"
        assert step.lands_ahead(1.0), f"{step.side} landed at {step.land_x:.3f} m"
    assert figures.height_error_max < 0.02
    assert figures.tilt_max < np.radians(3.0)


@pytest.mark.slow
@pytest.mark.parametrize("plant", ["sim", "mujoco"])
@pytest.mark.parametrize("name,direction", [("forward", 1.0), ("backward", -1.0)])
def test_forty_second_walks_meet_the_issue_figures(name: str, direction: float, plant: str) -> None:
    if plant == "mujoco":
        pytest.importorskip("mujoco", reason="MuJoCo plant needs the mujoco extra")
    result = with_overrides(scenario(name), {"plant": plant}).execute()
    assert result.ok, result.message
    f = walk_figures(result.log, direction)
    assert f.height_error_max < 0.02
    assert f.tilt_max < np.radians(3.0)
    assert f.x_rms < 0.02 and f.y_rms < 0.015
    assert f.touchdowns >= 18 and f.alternating
    assert f.clean_steps == f.touchdowns


def test_thesis_backward_walk_falls_as_the_notes_say() -> None:
    """Backward as written: the centre of mass passes behind the stance heel within 5 s."""
    result = with_overrides(scenario("backward-thesis"), {"run.duration": "6"}).execute()
    assert result.outcome == "fell"
    assert "pitch" in result.message
    # Falling, it asks for more than the knees can give; the log says so. A sample whose
    # commanded torque exceeds an effort limit starts a clipped step, counted in the next
    # sample's interval; the meta's totals add the steps after the last sample.
    log = result.log
    effort = pin.buildModelFromUrdf(str(URDF_PATH), pin.JointModelFreeFlyer()).effortLimit[6:]
    over = np.abs(log["tau"][:-1]) > effort
    counts = log["saturated"]
    assert over.any() and np.all(counts[1:][over] >= 1)
    assert np.all(counts <= log.meta["run"]["log_every"])
    totals = np.array([log.meta["saturated_steps"][n] for n in log.joint_names])
    assert np.all(totals >= counts.sum(axis=0)) and totals.sum() > 0
    assert walk_figures(log, -1.0).saturated


def test_closed_loop_runs_are_bit_identical() -> None:
    """Same inputs, same outputs: the whole loop (QP included) is deterministic."""
    runs = [
        with_overrides(scenario("forward"), {"run.duration": "0.8"}).execute() for _ in range(2)
    ]
    for key in ("q", "v", "tau", "corner_force"):
        np.testing.assert_array_equal(runs[0].log[key], runs[1].log[key])


def test_force_sensors() -> None:
    from hybrid_walk.runner import IdealForceSensor, NoisyForceSensor

    forces = np.zeros((8, 3))
    forces[:, 2] = np.arange(8) * 10.0
    np.testing.assert_array_equal(IdealForceSensor()(forces), forces[:, 2])
    a, b = NoisyForceSensor(sigma=2.0, seed=3), NoisyForceSensor(sigma=2.0, seed=3)
    sensed = a(forces)
    np.testing.assert_array_equal(sensed, b(forces))  # seeded
    assert sensed[0] == 0.0 or sensed[0] > 1.0  # the dead band cuts small readings
    assert np.abs(sensed[2:] - forces[2:, 2]).max() < 10.0  # 5 sigma
