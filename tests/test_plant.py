"""The plant protocol without MuJoCo: failures caught by type, the plant chosen by name,
MuJoCo's settings checked and settable, and a missing extra named."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from hybrid_walk.runner import DIVERGED, FAILED, run
from hybrid_walk.scenarios import PLANTS, parameter_keys, scenario, with_overrides
from sim import MujocoParams, PlantFailure, SimulationDiverged, Simulator, Step, mjcf_from_pinocchio


class _Broken(PlantFailure):
    def __init__(self) -> None:
        super().__init__("plant broke")
        self.time, self.cause, self.detail = 0.0, "state", "plant broke"


class _FailingSim(Simulator):
    """sim that fails after three steps, with a PlantFailure or another error."""

    def __init__(self, error: Exception) -> None:
        super().__init__()
        self._error, self._k = error, 0

    def step(self, tau: np.ndarray) -> None:
        self._k += 1
        if self._k > 3:
            raise self._error
        super().step(tau)


@pytest.mark.parametrize("error,outcome", [(_Broken(), DIVERGED), (RuntimeError("x"), FAILED)])
def test_runner_ends_a_plant_failure_as_diverged(error: Exception, outcome: str) -> None:
    """By type: any PlantFailure subclass is "diverged", another error "failed"."""
    controller, _ = scenario("forward").build()
    result = run(controller, _FailingSim(error))
    assert result.outcome == outcome and len(result.log) == 1
    assert type(error).__name__ in result.message


def test_sim_failure_is_a_plant_failure() -> None:
    assert issubclass(SimulationDiverged, PlantFailure)
    s = Simulator()
    with pytest.raises(PlantFailure) as err:
        s.step(np.full(12, np.nan))
    assert err.value.cause == "torque" and err.value.time == 0.0


def test_mujoco_plant_without_mujoco_names_the_extra() -> None:
    code = (
        "import sys; sys.modules['mujoco'] = None\n"
        "try:\n    import sim.mujoco_plant\nexcept ImportError as e:\n    print(e)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert 'pip install -e ".[mujoco]"' in done.stdout, done.stdout + done.stderr


def test_plant_is_chosen_by_name_and_checked() -> None:
    assert PLANTS == ("sim", "mujoco")
    s = with_overrides(scenario("forward"), {"plant": "mujoco", "mujoco.solref": "0.01,1"})
    assert s.plant == "mujoco" and s.mujoco.solref == (0.01, 1.0)
    keys = parameter_keys(s)
    for key in ("plant", "mujoco.cone", "mujoco.solimp", "mujoco.noslip", "mujoco.substeps"):
        assert key in keys
    with pytest.raises(ValueError, match="plant must be one of"):
        with_overrides(scenario("forward"), {"plant": "bullet"})


@pytest.mark.parametrize(
    "field,value,words",
    [
        ("cone", "round", "cone"),
        ("integrator", "leapfrog", "integrator"),
        ("solref", (0.0005, 1.0), "2 timesteps"),
        ("solimp", (0.9, 1.5, 0.001), "impedances"),
        ("solimp", (0.9, 0.95), "3 or 5"),
        ("substeps", 0, "integer >= 1"),
        ("dt", float("nan"), "finite"),
        ("friction", -0.1, ">= 0"),
        ("forces_at", "later", "forces_at"),
    ],
)
def test_mujoco_settings_refuse_bad_values(field: str, value: object, words: str) -> None:
    with pytest.raises(ValueError, match=words) as err:
        MujocoParams(**{field: value})
    assert f"MujocoParams.{field}" in str(err.value)


def test_cli_plant_option_sets_the_scenarios_plant(capsys) -> None:
    from hybrid_walk.cli import _overrides, _parser

    args = _parser().parse_args(["run", "forward", "--plant", "mujoco"])
    assert _overrides(args)["plant"] == "mujoco"
    with pytest.raises(SystemExit):
        _parser().parse_args(["run", "forward", "--plant", "bullet"])
    assert "invalid choice" in capsys.readouterr().err


def test_mjcf_has_limits_in_radians_and_a_riser() -> None:
    """The MJCF states angles in radians (MuJoCo's default is degrees) and a step is a box."""
    import pinocchio as pin

    from hybrid_walk.mari2 import URDF_PATH

    model = pin.buildModelFromUrdf(str(URDF_PATH), pin.JointModelFreeFlyer())
    xml = mjcf_from_pinocchio(model, MujocoParams(), Step(rise=0.05))
    assert 'angle="radian"' in xml and 'range="-2.3999999999999999 0.050000000000000003"' in xml
    assert 'name="step" type="box"' in xml
