"""Scenarios of chapter 7, as dataclasses: reference, swing law, controller, plant, run.

Top layer (with :mod:`hybrid_walk.runner` and the command line): the only place besides
them that knows both the controller and ``sim``. Every parameter has a dotted name
(``reference.sway``, ``swing.damping``, ``controller.qp.solver``, ``contact.stiffness``,
``run.duration`` ...) that :func:`with_overrides` and ``hybrid-walk run --set`` change.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from typing import Any

from hybrid_walk.controller import ControllerParams, WalkingController
from hybrid_walk.force_distribution import ForceQPParams
from hybrid_walk.mari2 import MARI2
from hybrid_walk.model import RobotModel
from hybrid_walk.posture import stand_configuration
from hybrid_walk.references import StepReference, WalkReference
from hybrid_walk.runner import RunParams, RunResult, run
from hybrid_walk.swing import HybridSwing, VirtualGravitySwing, stiff_swing
from sim import ContactParams, MujocoParams, Plant, SimParams, Simulator

#: The plants a scenario can run on (``Scenario.plant``, ``hybrid-walk run --plant``).
PLANTS = ("sim", "mujoco")


@dataclass(frozen=True)
class Initial:
    """Initial posture: the stand-up posture of Appendix A."""

    height: float = MARI2.stand_height  # trunk height [m]
    foot_x: float = MARI2.stand_foot_x  # sole centres relative to the body origin [m]
    clearance: float = 0.0002  # soles above the ground at t = 0 [m]


@dataclass(frozen=True)
class Scenario:
    """Everything one run needs, by value."""

    name: str
    description: str
    reference: WalkReference | StepReference
    swing: HybridSwing | VirtualGravitySwing
    controller: ControllerParams = field(default_factory=ControllerParams)
    contact: ContactParams = field(default_factory=ContactParams)
    sim: SimParams = field(default_factory=SimParams)
    run: RunParams = field(default_factory=RunParams)
    initial: Initial = field(default_factory=Initial)
    plant: str = "sim"  # which plant: "sim" (sim.Simulator) or "mujoco" (MuJoCo, an extra)
    mujoco: MujocoParams = field(default_factory=MujocoParams)

    def __post_init__(self) -> None:
        if self.plant not in PLANTS:
            raise ValueError(f"plant must be one of {PLANTS}, got {self.plant!r}")

    @property
    def direction(self) -> float:
        """+1 forward, -1 backward."""
        return -1.0 if getattr(self.reference, "speed", 0.0) < 0 else 1.0

    def build(self) -> tuple[WalkingController, Plant]:
        """A controller (own model and data) and the plant ``plant`` names (its own)."""
        model = RobotModel()
        controller = WalkingController(
            self.reference, self.swing, self.controller, model, self.direction
        )
        q0 = stand_configuration(model, self.initial.height, self.initial.foot_x)
        q0[2] += self.initial.clearance
        return controller, build_plant(self, q0)

    def execute(self, **kwargs: Any) -> RunResult:
        """Build and run; keyword arguments go to :func:`hybrid_walk.runner.run`."""
        controller, plant = self.build()
        meta = {
            "scenario": self.name,
            "parameters": dataclasses.asdict(self),
            "plant": plant_meta(plant),
        }
        return run(controller, plant, self.run, meta=meta, **kwargs)


def build_plant(s: Scenario, q0: Any) -> Plant:
    """The plant of scenario ``s`` (``s.plant``) at configuration q0, at rest."""
    if s.plant == "mujoco":
        from sim.mujoco_plant import MujocoPlant  # MuJoCo is an optional extra

        return MujocoPlant(s.mujoco, q=q0)
    return Simulator(s.sim, s.contact, q=q0)


def plant_meta(plant: Plant) -> dict[str, Any]:
    """Which plant ran, its settings and (MuJoCo) its version, for a log's ``meta``."""
    if isinstance(plant, Simulator):
        settings = {"sim": dataclasses.asdict(plant.params)}
        settings["contact"] = dataclasses.asdict(plant.contact_params)
        return {"name": "sim", "settings": settings, "terrain": repr(plant.terrain)}
    describe = getattr(plant, "describe", None)
    return describe() if describe is not None else {"name": type(plant).__name__}


#: The two coherent readings of the thesis's ambiguous passages (README, "Reading the
#: thesis"), as dotted parameter names. "text": the equations and definitions of
#: chapters 3-7; "listing": Appendices A-D's MATLAB code where it says otherwise.
#:
#: - t_r, t_l of (7.6), (7.10): the text defines them as the time the last right (left)
#:   support phase *ends*, so max(t_r, t_l) is the last touchdown; the listing sets
#:   ``rs_time`` on *entering* right support (``swing.gz_clock``).
#: - S's first entry: 0.3 in (7.8), 0.4 in Appendix D (``swing.selection``).
#: - e-dot of (6.7): the error's time derivative (analytic, from the sole's twist), or
#:   Appendix D's finite difference with ``sfl_err_old`` kept across phases
#:   (``swing.error_rate``).
#: - b of (3.13) is C v + g, without friction; (3.31) and the listings' b add D q-dot
#:   (``controller.bias_friction``).
#: - H and b: the text recomputes them each step; the listing's ``stepdivider = 100``, for
#:   the controller (``controller.model_refresh``) and the plant (``sim.mass_refresh``,
#:   which holds the plant's H and bias over 100 steps; it implies ``sim.dynamics = crba``).
#: - Between the trunk crossing back and touchdown Appendix B computes no torque, so
#:   the last is held; the text's phases keep single-support control to the touchdown
#:   (``controller.phase.after_crossing``).
#: Contact: both keep the default penalty contact (1e6 N/m, ``sim/contact.py``), since
#: Appendix A's plain 2e4 N/m sits beside its adaptive scheme's bounds of 1e6-1e7 N/m.
READINGS: dict[str, dict[str, str]] = {
    "text": {
        "swing.gz_clock": "last_touchdown",
        "swing.selection": "0.3,1,0,0.6,0.3,1",
        "swing.error_rate": "analytic",
        "controller.bias_friction": "none",
        "controller.model_refresh": "1",
        "controller.phase.after_crossing": "control",
        "sim.dynamics": "aba",
        "sim.mass_refresh": "1",
    },
    "listing": {
        "swing.gz_clock": "support_start",
        "swing.selection": "0.4,1,0,0.6,0.3,1",
        "swing.error_rate": "finite_difference",
        "controller.bias_friction": "both",
        "controller.model_refresh": "100",
        "controller.phase.after_crossing": "hold",
        "sim.dynamics": "crba",
        "sim.mass_refresh": "100",
    },
}
#: ``forward-thesis`` and ``backward-thesis`` are the text's reading: the text states
#: its definitions (t_r, b, e-dot) where the listings are partial (the left-support code,
#: ``i_kine_analytic`` and ``treeinitializer`` are not listed, and where ``stepdivider``
#: acts is not shown). ``*-listing`` are the other reading.
THESIS_READING = "text"

#: The changes to the thesis that make the walk real (issue 4), each switchable by its
#: parameter; benchmarks/ablation.py measures each (README, "How the results compare").
#: They were made on the listing's clock (``swing.gz_clock = support_start``), which
#: ``forward``/``backward`` keep so that they stay the baseline they were.
#: Forward: the swing height bounded (without it the second swing rises 22 cm, lands late
#: and the robot falls at 4.4 s) and the sway matched to the mass distribution (9.5 cm:
#: the legs' 36 kg pull the centre of mass to the swing side; at 7.5 cm the trunk tilts
#: 2.0 degrees and lands nine times harder). The damped inverse (``swing.damping``) and the
#: touchdown that waits for a lift-off (``controller.phase.require_liftoff``) are there
#: but off: they changed no figure of these walks.
IMPROVED_SWING = {"max_height": 0.04, "gz_clock": "support_start"}
IMPROVED_REFERENCE = {"sway": 0.095}
#: Walking backward, the trunk moves towards the heel, which reaches 5 cm behind the foot
#: centre against 15 cm ahead. The swing foot lands where the centre of mass (about 3 cm
#: behind the trunk frame) spends its next single support (0.8 to 2.1 s after landing,
#: 1.45 s on average) over the sole's middle (5 cm ahead of the foot centre):
#: x_foot - x_ref = v 1.45 s - 0.03 - 0.05 = -0.167 m, so (6.1)'s -0.05 becomes -0.134 with
#: d = -0.03 (forward, the same rule gives +0.007: the thesis's -0.02 is close). The ramp
#: starts after the first step, which the feet, level at the start, cannot otherwise
#: survive; and the PD of (6.9) acts in task space, since in joint space pulling the foot
#: backward presses it into the ground and it never lifts.
BACKWARD_SWING = {"foot_x_offset": -0.134, "task_space": True}
BACKWARD_REFERENCE = {"ramp_start": 1.7}

#: Chapter 5's walk (7.2): its trunk reference is "a combination of a ramp with a step
#: function" in x and a sinusoid "synchronized with the gravity compensation phases of the
#: swinging leg", with no numbers. Appendix B's (the hybrid walk's) reference does not
#: walk it: (7.4)'s y gravity pushes the swing foot out, the 7.5 cm sway never crosses the
#: far foot's inner edge and one support never begins. ``vg-forward`` uses the reference
#: found by the search of benchmarks/vg_reference.py (README, "The virtual-gravity walk"):
#: ASSUMED, not the thesis's. ``vg-forward-appendix-b`` keeps Appendix B's reference.
VG_REFERENCE = {"sway": 0.095}


#: Issue 12's changes, on top of ``forward``/``backward`` (each switchable, measured by
#: benchmarks/robust.py). The soft landing: after (7.10)'s hold, g_z is a virtual damper
#: to a descent-speed profile of the swing foot's lowest corner (``swing.landing``), so
#: the foot lands at about 1-2 cm/s. Integral action on the trunk law (4.10)
#: (``controller.gains.Ki``, clamped at ``controller.gains.integral_limit``): in z by
#: pole placement keeping (4.10)'s double pole at -10 rad/s and adding one at -10
#: ((s + 10)^3: K0 = 300, K1 = 30, Ki = 1000), in roll and pitch Ki = 2000 on (4.10)'s
#: own PD (poles -28, -5.8 +- 6.1j), so that a wrong trunk mass or a payload leaves no
#: steady height or tilt error.
ROBUST_SWING = {"swing.landing": "profile"}
ROBUST_CONTROLLER = {
    "controller.gains.K0": "36,36,300,400,400,1600",
    "controller.gains.K1": "12,12,30,40,40,80",
    "controller.gains.Ki": "0,0,1000,2000,2000,0",
}
ROBUST = {**ROBUST_SWING, **ROBUST_CONTROLLER}


def with_reading(s: Scenario, name: str) -> Scenario:
    """The scenario with the reading ``name`` of READINGS (keys it does not have skipped).

    The virtual-gravity law has no S, e-dot or hold of its own: those keys are skipped.
    """
    if name not in READINGS:
        raise KeyError(f"no reading '{name}'; readings: {', '.join(READINGS)}")
    keys = set(parameter_keys(s))
    return with_overrides(s, {k: v for k, v in READINGS[name].items() if k in keys})


def _walk(
    name: str,
    speed: float,
    swing: Any,
    description: str,
    read: str | None = None,
    improved: bool = False,
    reference: dict[str, Any] | None = None,
) -> Scenario:
    """A walk: the thesis's laws with one reading (``read``) or with the changes."""
    ref = dataclasses.replace(WalkReference(speed=speed), **(reference or {}))
    if improved:
        ref = dataclasses.replace(ref, **IMPROVED_REFERENCE)
        if isinstance(swing, HybridSwing):
            swing = dataclasses.replace(swing, **IMPROVED_SWING)
        if speed < 0 and isinstance(swing, HybridSwing):
            swing = dataclasses.replace(swing, **BACKWARD_SWING)
            ref = dataclasses.replace(ref, **BACKWARD_REFERENCE)
    walk = Scenario(name, description, ref, swing)
    return walk if read is None else with_reading(walk, read)


def _scenarios() -> list[Scenario]:
    fwd, bwd = 0.06, -0.06
    thesis = THESIS_READING
    return [
        Scenario(
            "stand-steps",
            "7.1: step references of the trunk pose in double support",
            StepReference(),
            HybridSwing(),
            ControllerParams(qp=ForceQPParams(min_normal_force=10.0)),
            run=RunParams(duration=18.5),
        ),
        _walk(
            "vg-forward",
            fwd,
            VirtualGravitySwing(),
            "7.2: virtual gravity swing, text's reading, ASSUMED reference (VG_REFERENCE)",
            read=thesis,
            reference=VG_REFERENCE,
        ),
        _walk(
            "vg-forward-appendix-b",
            fwd,
            VirtualGravitySwing(),
            "7.2: virtual gravity swing, text's reading, Appendix B's reference",
            read=thesis,
        ),
        _walk(
            "forward",
            fwd,
            HybridSwing(),
            "7.3 hybrid law, forward, with the changes",
            improved=True,
        ),
        _walk(
            "backward",
            bwd,
            HybridSwing(),
            "7.3 hybrid law, backward, with the changes",
            improved=True,
        ),
        _walk("forward-thesis", fwd, HybridSwing(), f"7.3 as written ({thesis}), forward", thesis),
        _walk(
            "backward-thesis", bwd, HybridSwing(), f"7.3 as written ({thesis}), backward", thesis
        ),
        _walk("forward-text", fwd, HybridSwing(), "7.3, the text's reading, forward", "text"),
        _walk("backward-text", bwd, HybridSwing(), "7.3, the text's reading, backward", "text"),
        _walk(
            "forward-listing", fwd, HybridSwing(), "7.3, the listings' reading, forward", "listing"
        ),
        _walk(
            "backward-listing",
            bwd,
            HybridSwing(),
            "7.3, the listings' reading, backward",
            "listing",
        ),
        _walk(
            "forward-stiff",
            fwd,
            stiff_swing(damping=0.05),
            "baseline: position-controlled swing (S = I), real gravity compensated",
            improved=True,
        ),
        *(
            dataclasses.replace(
                with_overrides(base, ROBUST),
                name=f"{base.name}-robust",
                description=f"{base.name} with issue 12's soft landing and integral action",
            )
            for base in (
                _walk("forward", fwd, HybridSwing(), "", improved=True),
                _walk("backward", bwd, HybridSwing(), "", improved=True),
            )
        ),
    ]


def scenario(name: str) -> Scenario:
    """The scenario called ``name``."""
    if name not in SCENARIOS:
        raise KeyError(f"no scenario '{name}'; scenarios: {', '.join(SCENARIOS)}")
    return SCENARIOS[name]


def parameter_keys(obj: Any, prefix: str = "") -> list[str]:
    """Dotted names of every settable parameter of a dataclass tree."""
    keys: list[str] = []
    for f in dataclasses.fields(obj):
        if f.name.startswith("_") or not f.init:
            continue
        value = getattr(obj, f.name)
        key = prefix + f.name
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            keys.extend(parameter_keys(value, key + "."))
        else:
            keys.append(key)
    return keys


def with_overrides(obj: Any, overrides: dict[str, str]) -> Any:
    """Copy of a dataclass tree with dotted-name parameters set from strings.

    Raises:
        KeyError: an unknown key, with the list of valid ones.
        ValueError: a value that does not parse as the parameter's type.
    """
    for key, text in overrides.items():
        obj = _set(obj, key.split("."), text, key, obj)
    return obj


def _set(obj: Any, path: list[str], text: str, key: str, root: Any) -> Any:
    names = {f.name for f in dataclasses.fields(obj) if f.init and not f.name.startswith("_")}
    if path[0] not in names:
        raise KeyError(f"unknown parameter '{key}'; valid: {', '.join(parameter_keys(root))}")
    value = getattr(obj, path[0])
    if len(path) > 1:
        if not dataclasses.is_dataclass(value):
            raise KeyError(f"unknown parameter '{key}'; valid: {', '.join(parameter_keys(root))}")
        new = _set(value, path[1:], text, key, root)
    else:
        if dataclasses.is_dataclass(value):
            raise KeyError(
                f"'{key}' is a group; set one of its parameters: "
                f"{', '.join(parameter_keys(value, key + '.'))}"
            )
        hint = typing.get_type_hints(type(obj)).get(path[0], type(value))
        new = _parse(text, value, hint, key)
    return dataclasses.replace(obj, **{path[0]: new})


def _parse(text: str, current: Any, hint: Any, key: str) -> Any:
    try:
        if isinstance(current, bool):
            if text.lower() not in ("true", "false", "1", "0", "yes", "no"):
                raise ValueError(text)
            return text.lower() in ("true", "1", "yes")
        if isinstance(current, tuple):
            items = [float(x) for x in text.strip("()[] ").split(",") if x.strip()]
            if current and len(items) != len(current):
                raise ValueError(f"{len(items)} values, expected {len(current)}")
            return tuple(items)
        if isinstance(current, int):
            return int(text)
        if isinstance(current, float) or current is None:
            return None if text.lower() == "none" else float(text)
        return type(current)(text)
    except ValueError as exc:
        raise ValueError(f"bad value '{text}' for {key} ({hint}): {exc}") from exc


#: Every named scenario (built last: the readings use the dotted-name machinery above).
SCENARIOS: dict[str, Scenario] = {s.name: s for s in _scenarios()}
