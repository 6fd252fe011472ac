"""Scenarios of chapter 7, as dataclasses: reference, swing law, controller, plant, run.

Top layer (with :mod:`hybrid_walk.runner` and the command line): the only place besides
them that knows both the controller and ``sim``. Every parameter has a dotted name
(``reference.sway``, ``swing.damping``, ``controller.qp.solver``, ``contact.stiffness``,
``run.duration`` ...) that :func:`with_overrides` and ``hybrid-walk run --set`` change.
"""

from __future__ import annotations

import dataclasses
import json
import math
import typing
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

import sim
from hybrid_walk.controller import ControllerParams, WalkingController
from hybrid_walk.force_distribution import ForceQPParams
from hybrid_walk.mari2 import MARI2, SIDES, Mari2, corner_frames
from hybrid_walk.model import RobotModel
from hybrid_walk.perturbations import (
    Mismatch,
    Push,
    SensorParams,
    TerrainParams,
    mismatched_robot,
    support_middle,
)
from hybrid_walk.posture import stand_pose
from hybrid_walk.references import StepReference, WalkReference
from hybrid_walk.runner import (
    ContactSensor,
    IdealForceSensor,
    NoisyForceSensor,
    RunParams,
    RunResult,
    run,
)
from hybrid_walk.swing import HybridSwing, VirtualGravitySwing, stiff_swing
from hybrid_walk.urdf import urdf_file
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
    """Everything one run needs, by value.

    Perturbations are parameter groups too: ``push`` (one push by dotted names; more in
    ``pushes``, Python API only), ``terrain``, ``mismatch`` (the plant's robot against the
    controller's model), ``sensor`` (the contact sensor) and ``run.delay``.
    """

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
    push: Push = field(default_factory=Push)
    #: Further pushes (not settable by dotted name).
    pushes: tuple[Push, ...] = field(default=(), metadata={"dotted": False})
    terrain: TerrainParams = field(default_factory=TerrainParams)
    mismatch: Mismatch = field(default_factory=Mismatch)
    sensor: SensorParams = field(default_factory=SensorParams)

    def __post_init__(self) -> None:
        if self.plant not in PLANTS:
            raise ValueError(f"plant must be one of {PLANTS}, got {self.plant!r}")

    @property
    def direction(self) -> float:
        """+1 forward, -1 backward."""
        return -1.0 if getattr(self.reference, "speed", 0.0) < 0 else 1.0

    @property
    def active_pushes(self) -> tuple[Push, ...]:
        """``push`` and ``pushes``, those with an impulse."""
        return tuple(p for p in (self.push, *self.pushes) if p.active)

    def resolved(self) -> Scenario:
        """This scenario with every push by phase given its start time instead.

        A push by phase is centred on the middle of its support (start = middle -
        duration / 2, rounded to the plant step), the support found in the log of the
        same scenario run without pushes (every other perturbation kept), long enough to
        complete it. Those runs are deterministic and cached per process.

        Raises:
            ValueError: the walk without pushes ends (falls) before that support.
        """
        pushes = (self.push, *self.pushes)
        if not any(p.active and p.phase for p in pushes):
            return self
        dt = self.sim.dt
        timed = []
        for p in pushes:
            if p.active and p.phase:
                middle = _support_middle(self, p)
                p = p.at(round((middle - 0.5 * p.duration) / dt) * dt)
            timed.append(p)
        return dataclasses.replace(self, push=timed[0], pushes=tuple(timed[1:]))

    def build(self, robot: Mari2 = MARI2) -> tuple[WalkingController, Plant]:
        """A controller (own model and data) and a plant (own model and data).

        ``robot`` is the nominal description: the controller's model, and the plant's
        robot unless ``mismatch`` changes it (``mismatch.controller_knows``: the
        controller's model is the changed one too). The start posture stands on the
        terrain (soles tilted with a slope).
        """
        s = self.resolved()
        plant_robot = mismatched_robot(robot, s.mismatch)
        model_robot = plant_robot if s.mismatch.controller_knows else robot
        with urdf_file(model_robot) as path:
            model = RobotModel(path, model_robot)
        terrain = make_terrain(s.terrain)
        q0 = start_configuration(model.model, s.initial, s.terrain, terrain)
        reference = _reference_on(s.reference, terrain, s.initial, robot)
        controller = WalkingController(reference, s.swing, s.controller, model, s.direction)
        plant = make_plant(s, plant_robot, terrain, s.active_pushes, q0)
        return controller, plant

    def contact_sensor(self) -> ContactSensor:
        """The controller's contact sensor: exact, or ``sensor``'s noise and dead band."""
        if self.sensor.ideal:
            return IdealForceSensor()
        return NoisyForceSensor(self.sensor.noise, self.sensor.dead_band, self.sensor.seed)

    def execute(self, robot: Mari2 = MARI2, **kwargs: Any) -> RunResult:
        """Build and run; keyword arguments go to :func:`hybrid_walk.runner.run`.

        The log's ``meta`` holds every parameter, and under ``pushes`` the pushes with
        their start times resolved.
        """
        s = self.resolved()
        controller, plant = s.build(robot)
        meta: dict[str, Any] = {"scenario": self.name, "parameters": dataclasses.asdict(self)}
        meta["pushes"] = [dataclasses.asdict(p) for p in s.active_pushes]
        meta["plant"] = plant_meta(plant)
        if robot != MARI2:
            meta["robot"] = dataclasses.asdict(robot)
        kwargs.setdefault("sensor", s.contact_sensor())
        return run(controller, plant, s.run, meta=meta, **kwargs)


def make_terrain(params: TerrainParams) -> sim.Terrain:
    """The simulator's terrain for ``terrain.*`` (slopes and stairs rise along +x)."""
    if params.kind == "slope":
        return sim.Slope(angle=math.radians(params.angle))
    if params.kind == "step":
        return sim.Step(rise=params.height, edge=params.edge)
    if params.kind == "stairs":
        return sim.Stairs(
            rise=params.height, tread=params.tread, count=params.count, edge=params.edge
        )
    return sim.Flat()


def make_plant(
    scenario: Scenario,
    robot: Mari2,
    terrain: sim.Terrain,
    pushes: tuple[Push, ...],
    q0: np.ndarray,
) -> Plant:
    """The plant ``scenario.plant`` names: ``robot`` (possibly mismatched) on ``terrain``.

    ``pushes`` must have their times (:meth:`Scenario.resolved`). A robot other than the
    committed Mari-2 is loaded from its generated URDF (a temporary file).
    """
    with urdf_file(robot) as path:
        if scenario.plant == "mujoco":
            from sim.mujoco_plant import MujocoPlant  # MuJoCo is an optional extra

            params = scenario.mujoco
            if robot != MARI2:
                params = dataclasses.replace(params, urdf_path=path)
            plant: Plant = MujocoPlant(params, q=q0, terrain=terrain)
        else:
            params = scenario.sim
            if robot != MARI2:
                params = dataclasses.replace(params, urdf_path=path)
            plant = Simulator(params, scenario.contact, terrain, q=q0)
    for p in pushes:
        if p.time is None:
            raise ValueError(f"push without a time (resolve its phase first): {p}")
        plant.add_push(sim.Push(p.force, p.point, p.time, p.duration))
    return plant


def build_plant(s: Scenario, q0: Any) -> Plant:
    """The plant of scenario ``s`` at configuration q0: its robot, terrain and pushes."""
    s = s.resolved()
    return make_plant(s, mismatched_robot(MARI2, s.mismatch), make_terrain(s.terrain),
                      s.active_pushes, q0)  # fmt: skip


def start_configuration(
    model: pin.Model, initial: Initial, params: TerrainParams, terrain: sim.Terrain
) -> np.ndarray:
    """The stand-up posture on the terrain, lowest corner ``initial.clearance`` above it.

    On a slope the soles are turned with it (about y); on flat ground the posture is the
    thesis's, soles on z = 0.
    """
    pitch = -math.radians(params.angle) if params.kind == "slope" else 0.0
    q = stand_pose(model, initial.height, initial.foot_x, sole_pitch=pitch)
    if params.kind == "flat":
        q[2] += initial.clearance
        return q
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    ids = [model.getFrameId(n) for side in SIDES for n in corner_frames(side)]
    corners = np.array([data.oMf[i].translation for i in ids])
    ground = terrain.height(corners[:, 0], corners[:, 1])
    q[2] += float(np.max(ground - corners[:, 2])) + initial.clearance
    return q


def _reference_on(
    reference: WalkReference | StepReference, terrain: sim.Terrain, initial: Initial, robot: Mari2
) -> WalkReference | StepReference:
    """The trunk height reference raised by the ground's height under the starting soles."""
    ys = [robot.hip_offset[side][1] for side in SIDES]
    z = float(np.mean(terrain.height(np.full(2, initial.foot_x), np.array(ys))))
    if z == 0.0:
        return reference
    if isinstance(reference, WalkReference):
        return dataclasses.replace(reference, height=reference.height + z)
    x, y, h = reference.origin
    return dataclasses.replace(reference, origin=(x, y, h + z))


#: Support logs of walks without pushes, by their parameters: (t, phase) per process.
_SUPPORT_LOGS: dict[str, tuple[np.ndarray, np.ndarray]] = {}


def _support_middle(scenario: Scenario, push: Push) -> float:
    """Middle [s] of the support ``push`` names, in ``scenario`` run without pushes."""
    base = dataclasses.replace(scenario, push=Push(), pushes=())
    key = json.dumps(dataclasses.asdict(base), sort_keys=True, default=str)
    t, phase = _SUPPORT_LOGS.get(key, (np.zeros(0), np.zeros(0)))
    middle = support_middle(push, t, phase)
    duration = 4.0 * push.step + 2.0  # a sway period (4 s) holds two single supports
    while middle is None:
        if len(t) and t[-1] >= duration:
            duration = 2.0 * duration
            continue
        result = dataclasses.replace(base, run=dataclasses.replace(base.run, duration=duration))
        result = result.execute()
        t, phase = result.log["t"], result.log["phase"]
        _SUPPORT_LOGS[key] = (t, phase)
        middle = support_middle(push, t, phase)
        if middle is None and not result.ok:
            raise ValueError(
                f"no {push.phase} support number {push.step} {push.stance} to push in: "
                f"the walk without pushes ended first ({result.message})"
            )
        if duration > 400.0:
            raise ValueError(f"no {push.phase} support number {push.step} in 400 s of walk")
    return middle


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
#: swinging leg", with no numbers. With Appendix B's reference (``vg-forward-appendix-b``)
#: it makes one 8 mm step and falls at 3.9 s. Under the text's g_z clock no foot lifts
#: 1 cm whatever the reference (g_z has decayed below g when a swing starts), so
#: ``vg-forward`` takes the listing's clock (ASSUMED) and the best reference that
#: benchmarks/vg_reference.py found (ASSUMED, README "The virtual-gravity walk"): a 1 cm/s
#: ramp from t = 0, a 3 cm step at the end of the first single support (2.25 s), a 9 cm
#: sway of period 4.5 s. It walks 24.5 s (9 touchdowns, 7 clean), not 40.
VG_REFERENCE = {
    "speed": 0.01,
    "sway": 0.09,
    "period": 4.5,
    "step": 0.03,
    "step_time": 2.25,
}
VG_SWING = {"gz_clock": "support_start"}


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
#: Issue 12's latency compensation (:mod:`hybrid_walk.latency`), for a plant whose torques
#: arrive 20 ms late (``run.delay = 0.02``): the controller predicts the state 20 ms ahead
#: with its constrained forward dynamics, in 4 steps. It runs at 1 kHz (every other plant
#: step of 0.5 ms; the period must be ``run.control_every`` plant steps) so that the
#: real-time factor with Clarabel stays above 2 (2 kHz: 1.6, benchmarks/latency.py
#: --cost); the walks' figures are the same at 1 and 2 kHz. Set
#: ``controller.latency.delay`` to the plant's delay.
ROBUST_LATENCY = {
    "controller.latency.delay": "0.02",
    "controller.latency.substeps": "4",
    "controller.latency.period": "0.001",
    "run.control_every": "2",
}
#: Issue 12's terrain-relative references (:mod:`hybrid_walk.ground`): the trunk height,
#: the swing foot's z target and attitude, its height bound and the landing law above a
#: ground estimate from the stance feet's loaded corners, the landing ended on contact.
#: For stairs add ``controller.ground.step_clearance`` (0.07 m for 5 cm risers).
ROBUST_TERRAIN = {"controller.ground.enabled": "true"}
#: Issue 12's step adjustment (:mod:`hybrid_walk.capture`), on top of ``ROBUST``: the
#: swing target moved by the capture point's error (Pratt et al. 2006; Englsberger et al.
#: 2011), the trunk reference re-anchored to the footholds, and the horizontal demand of
#: (4.10) bounded to what the support's centre of pressure can give (the LIPM's), except
#: outward in single support, where no step can catch the push (bounded there, an outward
#: 15 N s push topples backward-push; left whole, it walks on, as backward-robust does).
ROBUST_PUSH = {
    "controller.step_adjustment.enabled": "true",
    "controller.step_adjustment.bound_acceleration": "true",
    "controller.step_adjustment.bound_outward": "false",
}
#: Issue 12's stance strategy (``forward-stance``, ``backward-stance``, on top of
#: ``ROBUST_PUSH``): (4.19)'s rows taken about the whole-body CoM, its moments (the rate of
#: the centroidal angular momentum) weighed 10 x the horizontal force rows, so that a push
#: beyond what the CoP can hold costs the CoM's horizontal demand (the step takes it)
#: rather than the trunk's attitude.
ROBUST_STANCE = {
    "controller.qp.moment_point": "com",
    "controller.qp.wrench_weights": "0.1,0.1,1,1,1,1",
}
#: Issue 12's step timing for pushes (:mod:`hybrid_walk.capture`, on top of
#: ``ROBUST_PUSH``; Khadiv et al. 2016): a swing ends at once when the DCM error exceeds
#: 4 cm (the nominal walks' stays below 2.2 cm in single support, so their swings keep
#: the thesis's timing), and its foothold takes the DCM error grown over the 0.3 s to
#: touchdown. Part of ``HOLD``: on MuJoCo it gains 2.5-17.5 N s in six single-support
#: cells of the survival maps and loses none; on ``sim`` it gains in four and loses one
#: cell whose survival is not monotonic in the impulse (the README's step-timing section).
ROBUST_TIMING = {
    "controller.step_adjustment.early_error": "0.04",
    "controller.step_adjustment.capture_duration": "0.3",
}
#: Issue 12's N-step push recovery (:mod:`hybrid_walk.recovery`), on top of
#: ``ROBUST_TIMING``: a pushed swing (ended early by the step timing, or a recovery step)
#: lands at 5 cm/s with a 0.05 s time constant and up to 0.3 m/s (the nominal soft
#: landing stays: 2 mm/s, 0.1 s, 0.15 m/s), the reference re-anchored to where it landed;
#: a step is started from double support when the capture point leaves both feet
#: (Koolen et al. 2012) or a foot is 0.2 m behind or ahead of the hips, if one step of
#: 0.3 s can reach the capture point within 0.35 m; an outward push in single support
#: brings the swing foot down at once. Part of ``HOLD``.
ROBUST_NSTEP = {
    "swing.push_landing_speed": "0.05",
    "swing.push_landing_time": "0.05",
    "swing.push_landing_max_speed": "0.3",
    "controller.recovery.enabled": "true",
    "controller.recovery.reach": "0.2",
    "controller.recovery.outward_margin": "0",
    "controller.recovery.reanchor_landed": "true",
    "controller.recovery.step_reach": "0.35",
}
#: Issue 12's hip strategy in roll (:mod:`hybrid_walk.hip_strategy`), part of ``HOLD``:
#: in single support, a capture point within 1 cm
#: of the stance foot's outer edge or beyond it, with |e| > 4 cm, rolls the trunk's
#: reference toward the push about the trunk's CoM (15 rad/m, at most 0.3 rad), so the
#: moment rows of (4.19) make the ground push the CoM back (Pratt et al. 2006's flywheel;
#: Stephens 2007). The README's lateral section has its ablation.
ROBUST_LATERAL = {"controller.hip.enabled": "true"}
#: Issue 12's steps of a push along the walk (:mod:`hybrid_walk.push_steps`), part of
#: ``HOLD`` through ``ROBUST_TOE``: a pushed swing (the step timing's, or a recovery step)
#: whose DCM error along x exceeds 3 cm lands 12 cm beside the stance foot's centre
#: (narrower than the gait's 16 cm, nearer the lateral capture point, which a push along
#: the walk leaves over the stance foot), and the trunk reference's y moves half-way onto
#: that foothold from the call, and onto the landed foot in the double support after it, so
#: the weight reaches the next support (a DCM reference from the planned footholds,
#: Englsberger et al. 2015, rather than the sway's clock). Without it, the capture step
#: lands with the CoM beyond the diagonal between the two feet's toe corners and the walk
#: falls sideways. Measured (bisection, first left support, on ``HOLD`` before
#: ``ROBUST_TOE`` and this joined it): ``sim`` forward +x single 25 -> 32.5 N s, the other
#: three cells along the walk unchanged (backward -x single 17.5, double 35 / 32.5), no
#: loss in the 12 other cells at their survived impulse; MuJoCo forward +x single 25,
#: unchanged, and two losses of one bisection step (forward double 0 deg 37.5 -> 35, single
#: 180 deg 47.5 -> 45). Each of its three parts alone fails at 30 N s. The nominal walks
#: are bit-identical (nothing fires).
ROBUST_RUN = {
    "controller.push_steps.follow_error": "0.03",
    "controller.push_steps.weight_shift": "0.5",
    "controller.push_steps.weight_shift_swing": "true",
    "controller.push_steps.capture_width": "0.12",
}
#: Issue 12's steps of a push along the walk with the capture step's descent held for its
#: foothold, part of ``HOLD``: ``ROBUST_RUN`` plus ``push_steps.descent_reach`` (the pushed
#: swing's descent waits until the sole is within 5 cm of its foothold, for at most
#: ``descent_wait`` 0.08 s after the step timing's call: the swing's duration bounded below
#: by what the foot can travel, Khadiv et al., "Step timing adjustment: a step toward
#: generating robust gaits", Humanoids 2016), only for a push along the walk
#: (``descent_along``), and a step requested from double support not taken for one
#: (``along_from_double`` false). Traced (``sim``, first left support): pushed backward at
#: 22.5 N s at 3.02 s, ``HOLD``'s capture step came down at 3.2 s, its ankle 19 cm short of
#: its foothold (3 cm of travel after the push), the feet on their heel corners and the
#: capture point 1 cm beyond the support polygon's edge between them (inside the box the
#: N-step recovery tests: no step followed). The QP's plan already loads only the corners
#: in contact there (planned and sensed normal forces within 10 % until the last 0.3 s); a
#: line contact in (4.19) (only the sensed-loaded corners) fells the nominal walk (3.1-4.7
#: s at a 0.5-20 N threshold: a lifted corner is no longer pressed back down), and testing
#: the recovery against the corners' convex hull changed no cell. Measured (bisection, 2.5
#: N s, first left support, ``HOLD`` before this, ``ROBUST_PAYLOAD``, ``ROBUST_RAMP`` and
#: ``ROBUST_RATE`` joined it -> with this): forward +x single 30 -> 37.5 (``sim``), 30 ->
#: 40 (MuJoCo); backward -x single 20 -> 22.5 on both; no loss at forward single 270 (45 /
#: 47.5), forward double 0 (40), backward single 0 (50), backward double 180 (32.5) on
#: either plant. Without those two switches (``sim``) forward single 270 falls at 45 and
#: forward double 0 at 40 (the gate alone fells both, ``ROBUST_RUN`` alone the latter;
#: ``ROBUST_RUN`` alone still falls backward at 22.5); with ``descent_wait`` 0.2 forward
#: single falls at 27.5 and 32.5. The nominal walks are bit-identical (nothing fires).
ROBUST_TOE = {
    **ROBUST_RUN,
    "controller.push_steps.descent_reach": "0.05",
    "controller.push_steps.descent_wait": "0.08",
    "controller.push_steps.descent_along": "true",
    "controller.push_steps.along_from_double": "false",
}
#: Issue 12's capture swing of a push along the walk in task space (experimental, in no
#: preset; on top of ``HOLD``): ``push_steps.reach_gain`` puts the x and y of the swing
#: called early by a push along the walk (``ROBUST_TOE``'s ``follow_error``) under
#: task-space position control at the swing law's stiffness (``SwingState.xy_gain`` = 1:
#: 400 N/m, 80 N s/m, as a crossed step's; an operational-space PD, Khatib 1987), instead
#: of (7.8)'s joint-space PD with x weighed 0.3. Traced (``sim``, ``backward-hold``,
#: 25 N s at 180 deg in the first left support, called at 3.07 s): under ``HOLD`` the foot,
#: 7 mm above the ground and sent 19-27 cm behind itself, travels 5 cm (at most 0.47 m/s)
#: by its touchdown at 3.22 s and lands 19 cm short of its foothold, and the walk falls;
#: with this, it travels 12 cm (at most 0.73 m/s) by 3.29 s and lands 11 cm short (at 3
#: times the stiffness: 23 cm, 1.3 m/s, 4 cm short at 3.39 s), and the walk holds.
#: Measured (bisection, 2.5 N s, first left support, ``HOLD`` -> this): backward -x
#: single 22.5 -> 27.5 (``sim``), 22.5 -> 30 (MuJoCo); forward +x single 37.5 -> 37.5
#: (``sim``), 40 -> 37.5 (MuJoCo: a loss of one step; its capture step lands 1.5 cm
#: wider, y now under the task-space gain, and the walk falls sideways at 4.8 s); no loss
#: at forward single 270 (45 ``sim`` / 47.5 MuJoCo), forward double 0 (40), backward
#: single 0 (50), backward double 180 (32.5) on either plant. Other gains (``sim``,
#: backward / forward): 0.7: 25 / 35 (MuJoCo 25 / 35), 1.5: 30 / 30, 2: 32.5 / 27.5,
#: 3: 32.5 / 25 (forward the capture step then lands on its foothold 33 cm ahead, the
#: next step is sent 20 cm back and the walk falls 2.5 s later). The nominal walks are
#: bit-identical (nothing fires). Not in ``HOLD`` (the lead's call: it trades one
#: bisection step forward on MuJoCo for 5-7.5 N s backward).
ROBUST_REACH = {"controller.push_steps.reach_gain": "1"}
#: Issue 12's capture swing in task space scheduled on the call (part of ``HOLD``, measured
#: on ``HOLD`` before it joined; instead of ``ROBUST_REACH``): ``push_steps.reach_gain`` 2
#: only for a capture swing whose lowest corner is below 2 cm at the step timing's call
#: (``push_steps.reach_below``): a foot already descending, which lands ~0.15 s later.
#: Traced (``sim``, 27.5 N s at 180 deg in ``backward-hold``'s first left support): the
#: push comes late in the right swing, the call at 3.07 s finds the foot 7 mm up, its
#: foothold 18-27 cm behind it; under ``HOLD`` it lands at 3.22 s 22 cm short, both feet
#: roll onto their heels with the capture point 5 cm inside the rear heel and diverging,
#: and when it leaves the feet at 3.5 s one step no longer reaches it (``step_reach``): no
#: step is taken. ``forward-hold``'s call on a push along +x comes in mid-swing (3.7 cm up,
#: 0.27 s to touchdown): it keeps the joint-space law, and its walk is bit-identical to
#: ``HOLD``'s (the same fall times at 40 / 42.5 N s on ``sim`` / MuJoCo). Measured
#: (bisection, 2.5 N s, first left support, ``HOLD`` -> this): backward single 180 deg
#: 22.5 -> 32.5 on both plants (``ROBUST_REACH``: 27.5 / 30); forward single 0 37.5 / 40
#: unchanged; every other cell checked still holds at ``HOLD``'s figure on both plants
#: (forward single 180 42.5, 270 45 / 47.5, double 0 40, double 90 30; backward single 0
#: 50, 270 45 / 50, double 90 27.5, double 180 32.5 / 35). Other gains with the schedule
#: (backward 180, ``sim`` / MuJoCo): 1: 27.5 / 30; 3: 32.5 / below 30 (30 falls). The x
#: alone in task space (``push_steps.reach_axes`` "x", y left to the joint-space law, no
#: schedule), gain 1: backward 27.5 / 30, forward 0 35 / 40 (``sim`` loses a step, the
#: capture step landing 2.5 cm longer and 1.2 cm narrower and the walk falling sideways
#: two steps later); gain 3: backward 32.5 / below 32.5, forward 37.5 / 37.5.
ROBUST_REACH2 = {
    "controller.push_steps.reach_gain": "2",
    "controller.push_steps.reach_below": "0.02",
}
#: Issue 12's capture step from double support started sooner (part of ``HOLD``; measured
#: on ``HOLD`` before it and ``ROBUST_REACH2`` joined): ``recovery.inset_x`` 3 cm counts
#: the N-step recovery's box (``recovery.margin`` beyond it) from 3 cm inside the feet's
#: front and back edges.
#: Traced (``sim``, ``backward-hold``, 35 N s at 180 deg in the first double support,
#: pushed at 2.01 s): under ``HOLD`` the CoP reaches the left heel (1-2 cm inside it, the
#: right foot still carrying 100-200 N) within 30 ms, the capture point creeps from
#: -0.160 to -0.186 m over 0.4 s, the nominal right step starts at 2.48 s and lands 0.55 s
#: later at -0.349 m with the capture point at -0.31 m; the load stays split (the CoP
#: 6 cm inside the right heel, the trunk reference 13 cm ahead of the CoM) and the walk
#: falls at 4.4 s. With this the right foot steps at 2.24 s, lands at 2.62 s 10 cm behind
#: the left with the capture point over it (-0.179 m), and the walk holds. Measured
#: (bisection, 2.5 N s, first double support, ``HOLD`` -> this): backward double 180 deg
#: 32.5 -> 35 (``sim``), 35 -> 35 (MuJoCo; 37.5 falls at 3.69 s with 0.03 and 0.05 alike);
#: no loss at forward double 0 / 180 (40), backward double 0 (40), double 90 (forward 30,
#: backward 27.5 / 30), forward single 0 (37.5 / 40), backward single 180 (22.5) on
#: either plant; with ``ROBUST_REACH2`` backward single 180 still 32.5 on both.
ROBUST_INSET = {"controller.recovery.inset_x": "0.03"}
#: Issue 12's swing clearance against the ground ahead (:mod:`hybrid_walk.ground`,
#: ``controller.ground.ahead``), part of ``HOLD``: the height bound is taken above the
#: higher of the ground under the swing foot and at its target, and (7.10)'s lift is
#: raised by ``ahead_stiffness`` times that rise, and (7.10)'s hold goes on while the
#: ground at the target is more than 1 cm above the ground under the foot: walking
#: backward up 5 deg the foot lifts clear of the ground still ahead and comes down over
#: its foothold (``backward-hold`` falls at 10 s without, 17.6 s with the bound and lift
#: alone). On level ground and downhill the rise ahead is nil: it changes little there.
ROBUST_SLOPE = {"controller.ground.ahead": "true", "controller.ground.ahead_rise": "0.01"}
#: Issue 12's support-slip following (:meth:`hybrid_walk.capture.StepAdjuster.follow_slip`),
#: part of ``HOLD``: the trunk reference, and with it the footholds,
#: moves with the stance feet's measured slip along x, counted while a foot stands on at
#: least two loaded corners (flat or on its heel). MuJoCo's soft friction lets a stance
#: foot creep 4-9 mm down a 3-5 deg slope in each stance (``sim``'s stick springs hold it
#: to 0.1 mm); walking backward uphill the footholds then fell behind the clock-driven
#: reference and the CoM passed the stance heel (5 cm behind the ankle): ``backward-hold``
#: fell at 20.6 s (-3 deg) and 30.4 s (-5 deg). With it, both walk 40 s.
ROBUST_SLIP = {
    "controller.step_adjustment.slip_x": "1",
    "controller.step_adjustment.slip_corners": "2",
}
#: Issue 12's landing on slopes, part of ``HOLD``: the soft landing's virtual damper
#: doubled (``swing.landing_damping`` 80 -> 160 1/s: the foot's vertical speed held closer
#: to the descent profile, virtual model control, Pratt et al., IJRR 2001), its
#: deceleration slowed (``swing.landing_time`` 0.1 -> 0.15 s), and the sole's pitch under
#: position control (``swing.selection``'s pitch row, (7.8)'s 0.3 -> 1: the hybrid law's
#: S, Raibert and Craig 1981, taking pitch as a position direction, as the thesis takes y
#: and yaw). With (7.8)'s weak pitch the sole lagged its reference parallel to the ground:
#: down 5 deg it landed heel first, its toe slapping down at 3.4-4.4 cm/s; walking
#: backward it pitched heel-up and swung on its trailing toe, scuffing in 18 of 20 swings
#: on every terrain. Costs (the README's "Landing on slopes" has the walks and the maps):
#: the forward 30 ms impulse, a few landings loading 255-378 N within 30 ms on 5 deg
#: slopes, and ``forward-hold`` with a 10 kg payload 20 cm aside falls on ``sim`` (12.3 s;
#: without the slower deceleration it walks, but the survival maps lose: MuJoCo forward
#: inward single support falls from 20 to 40 N s).
ROBUST_LANDING = {
    "swing.landing_damping": "160",
    "swing.landing_time": "0.15",
    "swing.selection": "0.3,1,0,0.6,1,1",
}
#: Issue 12's late step-timing call (``step_adjustment.late_call_height``), part of
#: ``HOLD`` (measured on ``HOLD`` before it joined it): a call made while the swing foot is
#: within 2.2 cm of landing, where the nominal profile decelerates ((v_max - v_td) tau, tau
#: 0.15 s), keeps the foothold on the current DCM error instead of the error predicted 0.3
#: s on (Khadiv et al. 2016: the step within what the time left allows). With a 10 kg
#: payload 20 cm aside the lateral DCM error of ``forward-hold`` reaches the call's 4 cm as
#: the foot lands: the predicted foothold jumped 9 cm sideways 1.5 cm above the ground,
#: (6.8)'s joint-space PD drove the foot down at 9-16 cm/s, and the walk fell (12.3 s on
#: sim, 8.4 s on MuJoCo). The README's model-error section has the walks and the push
#: cells.
ROBUST_PAYLOAD = {"controller.step_adjustment.late_call_height": "0.022"}
#: Issue 12's load-transfer ramp for nominal touchdowns (``controller.load_transfer_time``
#: 0.1 s with ``load_transfer_nominal_only``), experimental, not in ``HOLD``: the landed
#: foot takes its share of (4.19) over 0.1 s (Koolen et al. 2016), except after a swing the
#: step adjustment moved or ended early, whose capture step takes the weight at once. It
#: removes the 5 deg slopes' load spikes as the ramp at every touchdown does (forward up 5
#: deg, 30 ms impulse max 6.81 -> 0.24 N s on sim, 3.36 -> 0.39 on MuJoCo; backward down 5
#: deg on MuJoCo 7.84 -> 0.69) without its loss of the inward capture step (forward single
#: 270 deg 45 N s walks on both plants; with the ramp at every touchdown it falls). On top
#: of ``HOLD`` it undoes ``ROBUST_PAYLOAD`` (10 kg 20 cm aside: ``forward-hold`` falls at
#: 8.2 / 8.3 s on sim / MuJoCo, its second left landing at 12.8 cm/s and 1056 N; not
#: traced), and it costs the stairs (forward up with ``STAIRS_OVER`` on sim 23.1 -> 11.2
#: s). The README's landing section has the cells.
ROBUST_RAMP = {
    "controller.load_transfer_time": "0.1",
    "controller.load_transfer_nominal_only": "true",
}
#: ``ROBUST_LANDING``'s parameters at the swing law's defaults ((7.8)'s S): ``HOLD``'s landing
#: as it was before ``ROBUST_LANDING`` joined it (the parts that joined later stay:
#: ``ROBUST_PAYLOAD``, ``ROBUST_TOE``, ``ROBUST_RATE``), the base of the
#: ablations measured before (tests).
NO_LANDING = {
    "swing.landing_damping": "80",
    "swing.landing_time": "0.1",
    "swing.selection": "0.3,1,0,0.6,0.3,1",
}
#: Stairs without a map (:mod:`hybrid_walk.edges`), on top of ``HOLD``: the toe clearance,
#: edge planes (a sole across an edge is not read as a 14 deg ramp), and stair edges felt
#: by the swing foot, with footholds clear of them. Experimental: it does not climb the
#: 5 x 5 cm stairs (see the README's terrain section); not part of any preset. It sets
#: the gait clock back to its defaults (off, with its single-support waits, no ramp hold
#: in a long double support: ``ROBUST_DWELL``'s keys): the stair dicts on top run the
#: clock with their own waits, and their double supports are long by design (with
#: ``ROBUST_DWELL`` on ``HOLD`` every stair case fell, forward up at 8.6 s on both plants).
#: And it keeps the thesis's sway amplitude (``sway_width.gain`` 0, off ``HOLD``'s
#: ``ROBUST_SWAY``): the stair dicts' waits carry the trunk over the upper foot, and with
#: the scaled sway on top (the stance widening 0.170 -> 0.183 m over four steps up, 0.177
#: without; s 1.10) the trunk, waiting at the sway's extreme, stood 0.8 cm farther out:
#: forward up (``STAIRS_UP``) fell sideways at 42.8 s (sim, 3 of 5; 70 s and 5 of 5
#: without) and 50.9 s (MuJoCo, 4 of 5), and the walk onto the first tread with
#: ``STAIRS_RISER_WAIT`` fell (tests/test_gait_clock.py). The down walks and backward up
#: were the same with it (70 s). Nor the sway's centre on the measured footholds
#: (``ROBUST_CENTRE``, ``sway_width.centre_rate`` none): with it forward down
#: (``riser-drop``) fell at 47.5 s on sim, 4 of 5 steps (70 s, 5 of 5 without); forward
#: up (``riser-up``) climbed 5 of 5 with it. ``STAIRS_WITHOUT`` names the three parts.
#: The keys of ``STAIRS_WITHOUT`` (``ROBUST_SWAY``, ``ROBUST_CENTRE``, ``ROBUST_DWELL``) at
#: the base walk's values: for the walks measured on ``HOLD`` without them (the stair dicts,
#: ``ROBUST_DCM``).
HOLD_LATER_OFF = {
    "controller.sway_width.gain": "0",
    "controller.sway_width.centre_rate": "none",
    "controller.gait_clock.enabled": "false",
    "controller.gait_clock.single_waits": "true",
    "controller.gait_clock.double_ramp_after": "none",
}
#: ``ROBUST_SOFT4``'s keys at the base walk's values (the stair dicts; measured on the
#: stairs: its comment).
SOFT4_OFF = {
    "swing.landing_sensed_ground": "false",
    "swing.landing_contact_offset": "0",
    "controller.load_transfer_time": "0",
    "controller.load_transfer_nominal_only": "false",
    "controller.step_adjustment.late_call_growth": "none",
    "swing.landing_settle_time": "none",
    "swing.landing_touch_reset_integral": "false",
    "swing.landing_touch_nominal_only": "false",
}
STAIRS_EDGES = {
    "controller.ground.step_clearance": "0.07",
    "controller.ground.max_slope": "10",
    "controller.ground.edges.enabled": "true",
    **HOLD_LATER_OFF,
    **SOFT4_OFF,
}
#: Stairs, on top of ``STAIRS_EDGES`` (experimental, in no preset; benchmarks/stairs.py):
#: the trunk reference's clock waits for a late swing (:mod:`hybrid_walk.gait_clock`: the
#: sway at its extreme and the ramp with it, or at the stance toe, while the swing foot is
#: in the air); a landing on the tread beyond a known edge is not a new edge
#: (``edges.tread_band``); the trunk's height above the lower foot (``trunk_ground``), and
#: 2.7 cm lower (``reference.height``), so that the trailing leg is not stretched straight
#: (its knee singular) when it lifts to follow onto the tread.
STAIRS_CLOCK = {
    "controller.gait_clock.enabled": "true",
    "controller.ground.edges.tread_band": "0.03",
    "controller.ground.trunk_ground": "lowest",
    "reference.height": "0.5",
}
#: Stairs, on top of ``STAIRS_EDGES`` and ``STAIRS_CLOCK`` (experimental, in no preset;
#: benchmarks/stairs.py, variant ``riser``): a riser met by the toe a few cm above the
#: tread the stance foot stands on is felt as the next edge (``edges.tread_from_support``:
#: before, the tread band took it for the landing on the tread, and the second riser was
#: never felt), and in double support the ramp waits while the reference leads the
#: leading foot's toe (``gait_clock.double_max_lead``: after a swing stopped short of a
#: riser it ran on past both feet). 40 s, forward up: falls at 24.7 s on sim (22.7 s
#: before), one foot on the second tread; 24.9 s on MuJoCo (22.1 s); forward down
#: unchanged (40 s, 3 of 5 steps, all clean, both plants). With ``STAIRS_BACKWARD`` the
#: backward walks reach the first edge: up 12.9 / 13.2 s, down 16.3 / 16.9 s (sim /
#: MuJoCo; 5.7 and 6.1 s before), down one step.
STAIRS_RISER = {
    "controller.ground.edges.tread_from_support": "true",
    "controller.gait_clock.double_max_lead": "0",
}
#: Stairs up, on top of ``STAIRS_RISER`` (experimental; benchmarks/stairs.py, variant
#: ``riser-climb``): the reference re-anchored to the edge steps' footholds
#: (``edges.reanchor``, at 0.1 m/s), and the clearance raised to 9 cm, so that a crossing
#: waits until the sole is 0.8 of it, 7.2 cm, above the support, 2 cm over a 5 cm riser
#: (at 7 cm, 5.6 cm: the toe clipped the riser's top and was taken for a new edge).
STAIRS_CLIMB = {
    "controller.ground.edges.reanchor": "1",
    "controller.ground.step_clearance": "0.09",
}
#: Stairs walking backward, on top of ``STAIRS_RISER``: the step does not wait for the
#: foot's rise to ``step_clearance`` (``ground.clearance_share``): the backward swing
#: lifts 2.5-3.6 cm in (7.10)'s hold, so its steps were a third of their length and the
#: clock's reference ran past the stance heel on the flat floor before the first edge
#: (5.7-6.1 s). A crossing of an edge already felt still waits for the rise.
STAIRS_BACKWARD = {"controller.ground.clearance_share": "false"}
#: Issue 12's crossed capture steps (:mod:`hybrid_walk.cross_step`), on top of ``HOLD``: a
#: capture point beyond the stance foot's outer edge in single support (or beyond the outer
#: foot's edge toward the push in double support) with |e| > 4 cm sends the swing (or the
#: inner) foot across, in front of the stance foot along the walk, to land ``gap_x`` 0.22 m
#: past it, at the lateral capture point predicted at touchdown kept 4-20 cm
#: (``min_cross``..``max_cross``) beyond its centre toward the push, within the hip's reach
#: and roll limit; the step after it uncrosses (Pratt et al. 2006; Maki and McIlroy 1997;
#: Zaytsev et al. 2015). Not in ``HOLD`` (the lead's call).
ROBUST_CROSS = {
    "controller.cross.enabled": "true",
    "controller.cross.uncross_gain": "8",
}
#: Issue 12's crossed steps that resume the gait, on top of ``ROBUST_CROSS`` (experimental,
#: in no preset; :mod:`hybrid_walk.cross_step`): a crossing only for a push arriving in this
#: single support (``fresh_only``: forward double 90 deg at 30 N s and single 270 deg at
#: 45 N s walk again), the hip strategy's roll back to 0 while crossed (``hip_rate``), the
#: CoM carried 3 cm inside the crossed foot before the other lifts (``settle_*``), the
#: trunk lowered to the legs' reach (``leg_reach``, at most ``max_drop``), the uncrossing
#: at a third of the crossing's gain and 0.16 m wide, then the same foot's catch-up step
#: (``catch_up``) and 0.2 s of double support (``resettle``). Forward single 90 deg,
#: ``sim``: 17.5 and 20 N s upright 4 s after the push (15, 22.5, 25 fall), but the gait
#: does not resume: both fall 4.5 s after it (the uncrossing foot hangs 3-4 cm up, out of
#: its leg's reach, or the robot stands in double support); MuJoCo: 15-20 N s fall.
#: Not a walk that holds: the measures of a direction still open (README).
ROBUST_CROSS_RESUME = {
    **ROBUST_CROSS,
    "controller.cross.fresh_only": "true",
    "controller.cross.hip_rate": "5",
    "controller.cross.uncross_gain": "6",
    "controller.cross.uncross_width": "0.16",
    "controller.cross.catch_up": "true",
    "controller.cross.resettle": "0.2",
    "controller.cross.settle_margin": "-0.03",
    "controller.cross.settle_max": "0.6",
    "controller.cross.leg_reach": "0.95",
}
#: Issue 12's crossed steps that stop, then uncross with the crossed foot (experimental, in
#: no preset; :mod:`hybrid_walk.cross_step`), on top of ``ROBUST_CROSS_RESUME``: after the
#: crossed step the trunk is held over the rear (former stance) foot, 8 cm ahead of it
#: (``onto_x`` -0.08), until the capture point is 3 cm inside that foot (at most 0.6 s), then
#: the crossed foot itself steps back to its own side in front of the other
#: (``uncross_foot`` "crossed", the change-in-support of Maki and McIlroy 1997 undone by a
#: second step, Zaytsev et al. 2015) at a third of the crossing's gain (``uncross_gain`` 2),
#: and the gait's x goes on from the held x (``resume_x``: the trunk's x from the
#: footholds, not the clock). Crossed in front, that foot's hip leads the CoM and the foot
#: is 0.22 m ahead of the rear foot: within reach with the CoM over the rear foot, while
#: the rear foot was 0.24-0.30 m from its hip with the CoM over the crossed one. Forward
#: single 90 deg, 10 s after the push: 17.5 N s walks on both plants (``HOLD`` 15; 20 falls:
#: the crossed foot lands 0.12 m across, the capture point stays 9 cm outward of the rear
#: foot with each foot on one corner, the CoM cannot be brought back); backward 12.5 (15
#: falls: the push comes 0.22 s before the swing's touchdown, no crossing is called). With
#: ``ROBUST_SOFT4`` on top: forward 20 on ``sim`` (22.5 falls), 17.5 on MuJoCo (20 falls),
#: backward 15 (SOFT4's own). Without ``resume_x`` the x reference jumps 0.23 m forward at
#: the uncrossing's touchdown and 17.5 falls at 6.68 s.
ROBUST_CROSS2 = {
    **ROBUST_CROSS_RESUME,
    "controller.cross.catch_up": "false",
    "controller.cross.uncross_foot": "crossed",
    "controller.cross.uncross_gain": "2",
    "controller.cross.onto_x": "-0.08",
    "controller.cross.resume_x": "true",
}
#: Stairs up, on top of ``STAIRS_RISER`` (experimental, in no preset; benchmarks/stairs.py,
#: variant ``riser-passed``): a crossing swing whose sole has passed the edge stays passed
#: (``edges.keep_passed``): before, a foot drifting 2 cm back in its descent onto the tread
#: was sent back short of the edge and landed on the lower tread beside the stance foot
#: (forward up on sim fell at 14.5 s with ``HOLD`` before ``ROBUST_PAYLOAD``,
#: ``ROBUST_RAMP``, ``ROBUST_TOE`` and ``ROBUST_RATE`` joined it; 18.1 s with it, the
#: crossing foot on the tread).
STAIRS_CROSS = {"controller.ground.edges.keep_passed": "true"}
#: Stairs down, on top of ``STAIRS_RISER`` (experimental, in no preset;
#: benchmarks/stairs.py, variant ``riser-down``, with ``STAIRS_CROSS``): a swing whose
#: stance foot stands across an edge with the lower tread ahead (its fitted ramp falling
#: along the walk) takes its step at once, not as it rises (``ground.share_down``): before,
#: the swings from the foot straddling the first edge lifted 2-3 cm and stepped 4-5 cm, and
#: forward down fell at 19.6 s on sim with ``HOLD`` before ``ROBUST_PAYLOAD``,
#: ``ROBUST_RAMP``, ``ROBUST_TOE`` and ``ROBUST_RATE`` joined it.
STAIRS_DOWN = {"controller.ground.share_down": "true"}
#: Stairs, on top of ``STAIRS_RISER``, ``STAIRS_CROSS`` and ``STAIRS_DOWN`` (experimental, in
#: no preset; benchmarks/stairs.py, variant ``riser-over``): a swing that feels a riser
#: steps over it in that same swing (``edges.step_over``, the step reflex) instead of
#: ending short of it: before, the toe that met the first riser at its top came down on
#: the lip, and the trailing foot across the edge could not lift (forward up on sim fell
#: at 18.1 s; 23.1 s with it, one step up and the second riser felt). Backward up: 13.8
#: -> 26.2 s (sim) and 31.3 s (MuJoCo), one step up. It costs forward up on MuJoCo: 16.0
#: -> 13.6 s (not traced). Forward down and backward down unchanged.
STAIRS_OVER = {"controller.ground.edges.step_over": "true"}
#: Stairs, on top of ``STAIRS_RISER``, ``STAIRS_CROSS``, ``STAIRS_DOWN`` and ``STAIRS_OVER``
#: (experimental, in no preset; benchmarks/stairs.py, variant ``riser-wait``): the
#: trailing leg waits for the CoM. A single support starts only with the capture point
#: 2 cm past the new stance foot's rear edge along the walk (``phase.support_x_margin``;
#: Pratt et al. 2006: the capture point within the support). Sim: forward up without
#: the ramp (``controller.load_transfer_time`` 0) 23.1 -> 30.8 s (before, the trailing
#: leg lifted with the capture point 0.4 cm behind the new heel on the second tread);
#: with ``HOLD``'s ramp 11.2 s unchanged (that fall is not of this kind, see
#: ``STAIRS_TOE``); forward down, backward up and down unchanged (38.5, 26.6, 40 s).
#: MuJoCo, forward up: 13.6 -> 14.6 s.
STAIRS_WAIT = {"controller.phase.support_x_margin": "0.02"}
#: Stairs, on top of ``STAIRS_WAIT`` (experimental, in no preset; variant ``riser-toe``):
#: in single support the ramp's clock holds the reference 1 cm inside the stance toe,
#: not 1 cm beyond it (``gait_clock.max_lead``: through the 2 s swing over the first
#: riser the CoM stood at the stance toe, the foot rolled onto its toe corners and the
#: trunk fell sideways, forward up at 11.2 s with the ramp); no single support while the
#: capture point is more than 5 cm past the stance toe (``phase.support_x_reach``: the
#: sway toward the trailing foot made it the stance foot 12.7 cm behind the CoM), and a
#: recovery's requested single support waits like the others (``support_x_requests``).
#: Sim, forward up with the ramp: 11.2 -> 16.7 s (the foot on the first tread; the
#: 30 cm stride it leaves holds the trunk back); but without the ramp 30.8 -> 17.6 s and
#: forward down 38.5 -> 27.9 s; backward unchanged.
STAIRS_TOE = {
    "controller.phase.support_x_reach": "0.05",
    "controller.phase.support_x_requests": "true",
    "controller.gait_clock.max_lead": "-0.01",
}
#: Stairs down, on top of ``STAIRS_WAIT`` (experimental, in no preset; benchmarks/stairs.py,
#: variant ``riser-drop``): a stance foot standing across a down edge (its corners' ramp
#: steeper than ``ground.max_slope``, falling along the walk) tells that the edge lies
#: between its corners on the upper level (and the other foot's there) and those on the
#: lower one; the edge is taken at the midpoint, later footholds across it are moved 2 cm
#: beyond it, the swing's ground beyond it is the lower level and the trunk's ground the
#: lower level while a stance foot stands across (``edges.down_edges``,
#: ``down_edge_at``, ``down_margin``; :meth:`hybrid_walk.edges.EdgeMemory.observe_drop`).
#: 40 s: forward down on sim 38.5 s -> 40 s (13/13 clean), backward down 33.8 -> 40 s
#: (sim, 12/12) and 39.7 -> 40 s (MuJoCo, 12/12). The edge at the far bound instead
#: (``down_edge_at = far``, 4 cm): backward down 20.3 s (sim) and 30.1 s (MuJoCo), the
#: next foothold across the next edge; forward down on sim then needs the sway to wait
#: in the long double support that follows (``gait_clock.double_late_after = 1``; 17.3 s
#: without), which is not in this dict: it costs the walks up (forward up on sim 30.8
#: -> 12.6 s).
STAIRS_DROP = {
    "controller.ground.edges.down_edges": "true",
    "controller.ground.edges.down_edge_at": "middle",
    "controller.ground.edges.down_margin": "0.02",
}
#: Stairs up, on top of ``STAIRS_WAIT`` and ``STAIRS_DROP`` (experimental, in no preset;
#: benchmarks/stairs.py, variant ``riser-up``): the long double support after the stride
#: over a riser (0.29 m: the capture point 9 cm behind the upper foot's heel at its
#: touchdown) made whole. The sway waits at its extreme over the upper foot while the
#: double support is held for the capture point (``gait_clock.double_wait_x``), and
#: the single support after it begins with its swing late (the sway held to its
#: touchdown, as ``late_after``); the single support starts with the capture point 3 cm
#: past the upper heel (``phase.support_x_margin`` 0.03; at 2 cm the CoM rolled back over
#: the heel as the trunk rose, MuJoCo; at 4-5 cm, sim, the trunk was lowered to 0.40 m
#: for the trailing leg's reach before the CoM got there); the swing rises to 0.8 of 9
#: cm before it crosses a riser (``ground.step_clearance``, as ``STAIRS_CLIMB``: at 7 cm
#: the toe met the first riser's lip, sim); a foot 0.3 m, not 0.2 m, from the hips calls
#: a recovery step (``recovery.reach``: the trailing foot stands 0.24-0.26 m behind them
#: over the riser, and the step called for it lifted it with the CoM behind the upper
#: heel); the trunk lowered so that each support leg reaches its foot at 0.97 of its
#: length (``recovery.leg_reach``; Koolen et al. 2012), each foot's ground its own
#: lowest corner (``leg_reach_ground``: the estimate's plane lay 2.5 cm above the lower
#: tread), the drop given back at 0.1 m/s (``leg_reach_rate``). MuJoCo, forward up
#: (the fall traced: the trailing leg, stretched straight 0.25 m behind the trunk 0.5 m
#: above the lower tread, was lifted by a recovery step called for it, with the CoM 2.6
#: cm behind the upper heel; the trunk fell backward at 14.6 s). 40 s, forward up: MuJoCo
#: 14.6 s, 0 of 5 steps -> 40 s, 3 of 5, 11/11 clean; sim 30.8 s, 2 of 5 -> 40 s, 3 of
#: 5, 9/9 clean; 70 s: 5 of 5 on both plants, 20/20 (MuJoCo) and 17/17 (sim) clean.
#: Each part left out (forward up, 40 s, MuJoCo / sim): the sway's hold
#: 15.8 / 15.8 s, the cap (``leg_reach``) 16.7 / 17.7 s, its ground on the estimate
#: 25.8 / 16.1 s, the drop given back at once 15.8 / 16.4 s, ``reach`` 0.2 22.6 / 22.5
#: s, the clearance at 7 cm 40 s (3 of 5) / 14.1 s. Forward and backward down unchanged
#: (40 s, 3 of 5, 13/13 and 12/12 clean, both plants). It costs backward up: 40 s but
#: no step on either plant (5 touchdowns; on sim from 18 s the right swing hangs 8 cm
#: above the first tread, not traced; before: sim 26.2 s, 1 of 5, MuJoCo 40 s, 2 of 5);
#: with the clearance at 7 cm sim 26.5 s (1 of 5), MuJoCo 30.6 s (1 of 5). A dict for
#: the forward walk up.
STAIRS_UP = {
    "controller.gait_clock.double_wait_x": "true",
    "controller.phase.support_x_margin": "0.03",
    "controller.ground.step_clearance": "0.09",
    "controller.recovery.reach": "0.3",
    "controller.recovery.leg_reach": "0.97",
    "controller.recovery.leg_reach_ground": "corners",
    "controller.recovery.leg_reach_rate": "0.1",
}
#: Stairs walking backward up, on top of ``STAIRS_WAIT`` and ``STAIRS_DROP`` (experimental,
#: in no preset; benchmarks/stairs.py, variant ``riser-back``): a swing crossing a known
#: edge has its x under task-space position control at the law's stiffness
#: (``edges.crossing_x_gain`` 1: S's x row 1 instead of 0.3). Walking backward the sole
#: leads with its heel, so the crossing foothold lies 0.19 m beyond the edge (0.09 m
#: forward). Traced (``riser-drop``, sim): the first crossing stopped 2 cm short of it 7 cm
#: up and drifted 2 cm back in its descent, its toe landed on the lip it was to clear by
#: 4 cm and slid onto the lower tread; that foot stood across the edge with its toe
#: corners wedged under the lip and could not lift (its next swing dragged 1.3 s), the
#: reference ran past both heels and the walk fell at 26.2 s. With it both feet land
#: wholly on the first tread on both plants. The second crossing is then bounded by the
#: swing leg's reach: from a foot at the tread's near end the stride is 0.30 m, the trunk
#: stays 4 cm behind the stance ankle (the CoM over the foot, the swing leg's mass ahead),
#: and the leg reaches 0.47 of its 0.49 m 4.5 cm above the tread, is pulled 3.4 cm back as
#: it comes down and lands across the edge (sim 29.1 s, MuJoCo 28.3 s, 1 of 5). MuJoCo
#: without it walked to 45.0 s (2 of 5): its straddling foot could still lift and stepped
#: up to the second riser, from where that crossing was 0.24 m; the third, from the
#: tread's near end again, landed across. Backward down unchanged (70 s, 5 of 5, 21 (21)
#: on both plants). Not a walk that climbs: the measures of a direction still open.
STAIRS_BACK_UP = {"controller.ground.edges.crossing_x_gain": "1"}
#: Stairs walking backward up past the second riser, on top of ``STAIRS_WAIT``,
#: ``STAIRS_DROP`` and ``STAIRS_BACK_UP`` (experimental, in no preset; benchmarks/stairs.py,
#: variant ``riser-back2``). Traced (``riser-back``, sim): both feet stood on the first
#: tread with their centres 0.19 m past its near edge (a foothold clear of an edge by
#: the margin, walking backward), the second riser was felt there by the left heel, and
#: its step over was 0.30 m from the stance foot with the trunk reference waiting 4.4 cm
#: behind the stance ankle: the swing leg stretched to 0.47 of its 0.49 m 4 cm above the
#: second tread, was pulled back 3.4 cm as it came down and landed across the edge (fell
#: 29.1 s). Three parts:
#: - a riser felt beyond the swing leg's reach is not stepped over in that swing
#:   (``edges.over_reach`` 1.035: the foothold's ankle at the touched height, a lower
#:   bound of the tread, within 1.035 of the leg from the hip; measured at the touch:
#:   the first riser 1.015 / 0.99 (sim / MuJoCo, reached), the later ones 1.07-1.09 /
#:   1.06 (not)): the foot ends short of the riser, a step along the tread, and the
#:   other foot crosses from there, 0.26 m from the stance foot;
#: - the trunk reference kept 7 cm inside the stance heel in single support and inside
#:   the leading heel in double support (``gait_clock.max_lead`` and
#:   ``double_max_lead`` -0.07; Kajita et al. 2003: the reference kept over the support):
#:   with the stance foot at the tread's far end the reference ran to 1-4 cm inside its
#:   heel, and the CoM, 3-4 cm ahead of the trunk with the swing leg reaching out along
#:   the walk, passed the heel before the crossing foot came down (sim 24.5 s, 37.6 s);
#: - a touch beyond the known edge up to 4.5 cm above the riser's touched height is the
#:   landing on its tread (``edges.tread_band`` 0.045, 0.03 in ``STAIRS_CLOCK``): the heel
#:   meets a 5 cm riser 1.2-2.6 cm above the lower tread, and the crossing foot, landing
#:   3.8 cm above that, was read as a new edge at its own heel (before, the riser had
#:   been felt in the crossing swing itself, whose later touches do not count).
#: 70 s, bwd-up: 5 of 5 steps, 18 (18) clean touchdowns on both plants (``riser-back``
#: fell at 29.1 s / 28.3 s, 1 of 5); 85 s: 23 (23), walking on over the top tread; each
#: tread takes three steps (along, over, over), about 12.3 s. Any ``over_reach`` in
#: (1.015, 1.057) makes the same decisions, so the same walks. Each part left out (sim /
#: MuJoCo): ``over_reach`` 29.4 / 27.4 s, 1 of 5; the single-support lead at 0.01 25.8 / 25.8 s; the
#: double-support lead at 0 38.7 s (2 of 5) / 26.0 s; ``tread_band`` at 0.03 30.5 s / 70 s
#: (5 of 5). Backward down with it: sim 70 s, 5 of 5, 21 (21); MuJoCo falls at 60.6 s
#: (``riser-drop`` walks it): a dict for the walk up.
STAIRS_BACK_UP2 = {
    **STAIRS_BACK_UP,
    "controller.ground.edges.over_reach": "1.035",
    "controller.ground.edges.tread_band": "0.045",
    "controller.gait_clock.max_lead": "-0.07",
    "controller.gait_clock.double_max_lead": "-0.07",
}
#: The stair fixes that walk, on top of ``STAIRS_EDGES`` (``benchmarks/stairs.py``'s
#: ``riser-wait``): the clock, the riser felt, a passed edge kept passed, no wait for the
#: rise going down, the step over a felt riser, the single support waiting for the capture
#: point past the new stance heel. ``STAIRS_DROP`` (down) and ``STAIRS_UP`` (forward up)
#: go on top of it.
STAIRS_RISER_WAIT = {
    **STAIRS_CLOCK,
    **STAIRS_RISER,
    **STAIRS_CROSS,
    **STAIRS_DOWN,
    **STAIRS_OVER,
    **STAIRS_WAIT,
}


def stairs(height: float, count: int = 5, edge: float = 0.5, tread: float = 0.3) -> dict:
    """Overrides for ``count`` stairs of ``height`` [m] each (negative: down).

    The first edge at x = ``edge`` [m], treads ``tread`` [m] long; falls told by the tilt
    (the trunk may stand 0.25 m above z = 0 on the top tread).
    """
    return {
        "terrain.kind": "stairs",
        "terrain.height": repr(float(height)),
        "terrain.edge": repr(float(edge)),
        "terrain.tread": repr(float(tread)),
        "terrain.count": str(count),
        "run.min_trunk_height": "0.05",
    }


#: Issue 12's controller rate for the walks that hold: the controller every other plant
#: step of 0.5 ms (1 kHz; the plant stays at the thesis's 2 kHz), as ``ROBUST_LATENCY``
#: does, so that the real-time factor with Clarabel stays above 2 (the hold controller at
#: 2 kHz: about 1.65 on a quiet machine, benchmarks/walk.py). Measured on the hold presets
#: before it joined them: the survival maps of ``forward-hold`` and ``backward-hold`` on
#: ``sim`` are the same cell for cell at 1 and 2 kHz (16 cells each), and the 40 s walk's
#: figures the same to a digit. Part of ``HOLD``.
ROBUST_RATE = {"run.control_every": "2"}
#: Issue 12's touch, experimental, on top of ``HOLD`` (not in it): the landing profile's
#: ground is where the foot touches, not the ground estimate's plane
#: (``swing.landing_sensed_ground``, ``swing.landing_contact_offset``). The estimate lies
#: at the stance feet's loaded corners, sunk ~1 mm into the contact (``sim``), so the
#: landing foot met the surface with the profile still asking for h / tau ~ 6 mm/s more
#: descent, and after the first contact its damper pressed the foot into the ground at
#: ~10 N for the 50 ms to the phase's touchdown. With it the first contact latches the
#: foot on the ground (reference 0, the press loads it) and the next landings aim at the
#: height the last one met the ground (at most 3 mm above the estimate). 40 s, log at
#: 1 kHz, 30 ms impulse mean / max: ``forward-hold`` flat 0.31 / 0.32 -> 0.09 / 0.16 N s
#: (``sim``), 0.39 / 0.43 -> 0.08 / 0.14 (MuJoCo; the stiff baseline's 0.157 / 0.141),
#: landing 1.4 -> 0.6 cm/s mean. Costs: its landings come ~0.1 s later, and the
#: payload-aside walk falls (16.2 / 8.2 s, sim / MuJoCo: a step timing call then comes
#: above ``ROBUST_PAYLOAD``'s window); downhill (``forward-hold`` -5 deg on MuJoCo,
#: ``backward-hold`` +5 deg) the phase's touchdown follows the first contact within 30
#: ms and the stance QP's load transfer lands in the window (13-15 N s; with
#: ``ROBUST_RAMP`` 0.13-0.19). Push cells unchanged (forward single 0 / 270 deg at 37.5
#: / 45 N s, double 90 deg at 30; ``sim``).
ROBUST_TOUCH = {
    "swing.landing_sensed_ground": "true",
    "swing.landing_contact_offset": "0.003",
}
#: Issue 12's soft landing, experimental, on top of ``HOLD`` (not in it): ``ROBUST_TOUCH``
#: (the landing on the sensed ground, its contact offset at most 0.7 mm), ``ROBUST_RAMP``
#: over 0.05 s, and the late call by the DCM error's growth
#: (``step_adjustment.late_call_growth`` 1: a call whose error grows slower than omega
#: keeps its foothold on the current error, whatever the foot's height). With TOUCH and
#: the ramp the payload-aside walk's call comes above ``ROBUST_PAYLOAD``'s 2.2 cm (3.3
#: cm, its error creeping at 0.7 1/s; a push's grows at 25-33 1/s) and its predicted
#: foothold jumped 9.6 cm sideways (next landing 13 cm/s, 1287 N; fell at 8.2 s on sim).
#: The offset 3 mm with the ramp loses ``forward-hold`` +5 deg on sim (its landings
#: ~0.3 s later; falls at 30.7 s with the ramp at 0.05 or 0.1 s; 1 mm: 8.6 s), 0 mm loses
#: the forward flat impulse on MuJoCo (0.18 N s); the ramp at 0.1 s makes forward flat on
#: MuJoCo call steps (hard landings, 24.7 N s). 40 s, log at 1 kHz, 30 ms impulse mean /
#: max [N s] (sim; MuJoCo): forward flat 0.098 / 0.163; 0.135 / 0.146 (stiff baseline
#: 0.157; 0.141), backward flat 0.084 / 0.121; 0.079 / 0.137, forward +5 deg 0.065 /
#: 0.129; 0.080 / 0.125, backward +5 deg 0.135 / 0.143; 0.086 / 0.124, landings <= 1.3
#: cm/s, every walk clean. Push cells (one each): forward single 0 deg 37.5, 270 deg 45,
#: double 90 deg 30, backward single 180 deg 22.5, 0 deg 50 hold on sim; forward single 0
#: deg 40 on MuJoCo falls (6.9 s; holds with the 3 mm offset). The payload-aside walk
#: holds 40 s on sim, falls on MuJoCo at 23.4 s (``HOLD`` holds 40 s): TOUCH's later
#: landings let the lateral error reach the call in every step, each landing a pushed
#: one (18-28 N s). Not ready for ``HOLD``.
ROBUST_SOFT = {
    **ROBUST_TOUCH,
    **ROBUST_RAMP,
    "swing.landing_contact_offset": "0.0007",
    "controller.load_transfer_time": "0.05",
    "controller.step_adjustment.late_call_growth": "1.0",
}
#: Issue 12's soft landing in time, experimental, on top of ``HOLD`` (not in it; measured
#: on ``HOLD`` before ``ROBUST_SWAY`` joined it):
#: ``ROBUST_SOFT`` with the landing's deceleration back to tau 0.12 s
#: (``swing.landing_time``; ``HOLD``'s 0.15), the press on the ground rising as
#: (t_g / 0.08 s)^2 (``swing.landing_settle_time``) and the speed error's integral
#: restarted at the sensed contact (``swing.landing_touch_reset_integral``). Traced on
#: MuJoCo: ``ROBUST_SOFT``'s nominal landings come ~60 ms later (the 0.7 mm offset's
#: slower last millimetre) and its foot, resting on the ground under the press alone,
#: reaches the phase's 10 N touchdown ~0.13 s after the contact (r 10 m/s^3): every
#: single support ends ~0.14 s later. The payload-aside walk's second left landing came
#: 0.12 s later, its left swings then called by the step timing too (pushed landings,
#: 18-28 N s), and it fell at 23.4 s; the push cell forward single 0 deg 40 N s, pushed
#: at the middle of the first left single support, was pushed 82 ms later (3.1025 s;
#: ``HOLD`` 3.02 s), where ``HOLD`` falls too (pushed at 3.09-3.115 s: falls at
#: 4.65-4.85 s; ``ROBUST_SOFT`` pushed at 3.075 or 3.09 s walks). With these three the
#: first contact and the phase's touchdown come back to ``HOLD``'s times (within 30-40
#: ms on sim, tests/test_touch.py). Each part alone does not: tau 0.12 alone holds the
#: payload walk but its impulse is 0.157 N s (MuJoCo, 12 s); the quadratic press alone
#: keeps the impulse (0.121) and the cell, the payload walk falls (23.4 s); the descent
#: started sooner (``gz_hold`` 0.33) with it holds the payload walk and loses the cell
#: (4.65 s; on ``HOLD`` too). 40 s, log at 1 kHz, 30 ms impulse mean / max [N s], sim;
#: MuJoCo: forward flat 0.101 / 0.162; 0.127 / 0.154 (stiff 0.157; 0.141), backward flat
#: 0.056 / 0.089; 0.017 / 0.056, forward +5 deg 0.066 / 0.140; 0.093 / 0.146, forward -5
#: deg 0.141 / 0.180; 0.176 / 0.192 (``ROBUST_SOFT`` 0.197, ``HOLD`` 0.51), landings <= 1.5
#: cm/s. MuJoCo: forward single 0 deg 40 N s walks (4 s), 270 deg 45 walks, the payload
#: walks 10 kg 20 cm aside and ahead hold 40 s (aside on sim too); sim: single 0 deg 37.5
#: and 270 deg 45 walk. With ``ROBUST_SWAY`` (today's ``HOLD``) the MuJoCo cell single 0
#: deg 40 falls (5.65 s, with ``ROBUST_DWELL`` too; ``HOLD`` walks it), the payload walks
#: hold and forward flat is 0.104 / 0.126 N s. The README's landing section has the figures.
ROBUST_SOFT2 = {
    **ROBUST_SOFT,
    "swing.landing_time": "0.12",
    "swing.landing_settle_time": "0.08",
    "swing.landing_touch_reset_integral": "true",
}
#: Issue 12's soft landing for the nominal steps only, experimental, on top of ``HOLD`` +
#: ``ROBUST_CENTRE`` + ``ROBUST_DWELL`` (not in ``HOLD``): ``ROBUST_SOFT2`` with
#: ``swing.landing_touch_nominal_only`` (a pushed swing's landing, one the step timing or
#: a recovery step calls, lands as ``HOLD``'s: no latched touch, no contact offset, no
#: integral restart, the linear press). Of SOFT2's parts ``ROBUST_TOUCH``'s latch alone
#: costs ``sim`` forward single 180 deg 42.5 N s (without TOUCH it walks, TOUCH alone
#: falls; the swing law's docstring has the trace: the step timing called a swing whose
#: foot had touched and lost its load, and the latched foot never pressed back). ``sim``,
#: 4 s after the push, on HOLD + CENTRE + DWELL (without -> SOFT2 -> this): forward single
#: 180 deg 42.5 walks -> falls at 6.86 s -> walks; single 0 deg 37.5 and double 0 deg 40
#: walk -> fall (6.86, 4.37 s) -> fall (6.87, 4.34 s): not pushed landings, see
#: ``ROBUST_SOFT4``. Single 270 deg 45, double 90 deg 30, 180 deg 40, 270 deg 50 and
#: MuJoCo single 0 deg 40 walk in all three. A flat walk has no pushed swing: its 40 s
#: 30 ms impulse is SOFT2's, mean / max 0.103 / 0.156 N s (``sim``), 0.127 / 0.140
#: (MuJoCo; stiff 0.157; 0.141); its touchdowns within 25 ms of HOLD's. The payload-aside
#: walk (10 kg 20 cm, MuJoCo) holds 40 s, its landings all step-timing calls (9.3 / 18.8
#: N s).
ROBUST_SOFT3 = {**ROBUST_SOFT2, "swing.landing_touch_nominal_only": "true"}
#: ``ROBUST_SOFT3`` with ``HOLD``'s landing deceleration (``swing.landing_time`` 0.15 s,
#: not ``ROBUST_SOFT2``'s 0.12), experimental, on top of ``HOLD`` + ``ROBUST_CENTRE`` +
#: ``ROBUST_DWELL``. The 0.12 s tau alone on HOLD + CENTRE + DWELL loses ``sim`` forward
#: double 0 deg 40 N s (falls at 4.10 s; 0.15 with each other part alone walks): the
#: nominal landings before the push, sooner, put the left foot 4 mm shorter (x 0.074 m,
#: not 0.078), and in the recovery step's swing that stance foot, on its toe corners,
#: let the capture point run from 0.265 to 0.326 m (``HOLD``'s tau: 0.257 -> 0.233) and
#: the walk fell; with SOFT3 single 0 deg 37.5 walks without the 0.12 s tau (or without
#: the integral restart; not traced). SOFT2 took 0.12 s to bring its landings back to
#: ``HOLD``'s times, for MuJoCo single 0 deg 40 N s and the payload-aside walk, measured
#: before ``ROBUST_SWAY`` and ``ROBUST_CENTRE``; with them both hold without it. ``sim``,
#: 4 s after the push: forward single 0 deg 37.5, 180 deg 42.5, 270 deg 45, double 0 deg
#: 40, 90 deg 30, 180 deg 40, 270 deg 50 walk (HOLD + CENTRE + DWELL's figures), MuJoCo
#: single 0 deg 40 walks. 40 s flat, log at 1 kHz, 30 ms impulse mean / max [N s]
#: (``sim``; MuJoCo): forward 0.072 / 0.138; 0.098 / 0.139 (stiff 0.157; 0.141), backward
#: 0.061 / 0.104; 0.037 / 0.071, all clean, landings <= 1.33 cm/s. The payload-aside
#: walk holds 40 s on both plants (10.1 / 20.5 N s, 9.9 / 20.4: step-timing calls). Its
#: cost: the touchdowns come later (6 s flat ``sim``: the second and third 143 / 100 ms
#: after HOLD's, the first contacts 97 / 75 ms), as ``ROBUST_SOFT``'s did. In ``HOLD``
#: (its ``swing.landing_time`` is ``ROBUST_LANDING``'s, not set here). Not on the stairs
#: (``STAIRS_WITHOUT``; sim, 70 s, each case's stair dict with it): forward up
#: (``riser-up``) 5 of 5, 21 (21) clean, landings 4.2 / 16.6 cm/s; backward up
#: (``riser-back2``) and backward down (``riser-drop``) stand after the first step (1 of
#: 5, 6 and 5 touchdowns in 70 s); forward down (``riser-drop``) fell at 48.2 s, 4 of 5.
ROBUST_SOFT4 = {k: v for k, v in ROBUST_SOFT3.items() if k != "swing.landing_time"}
#: ``ROBUST_SOFT4`` with the touch held, experimental, on top of ``HOLD`` (measured on
#: ``HOLD`` + ``ROBUST_SOFT4`` before it joined ``HOLD``): on the latched
#: ground the landing damper only resists a rise (``swing.landing_touch_one_sided``) and
#: the integral is held at its contact value, not restarted
#: (``swing.landing_touch_hold``): no pull off the ground at the contact. Traced (MuJoCo,
#: torques 20 ms late, ``ROBUST_LATENCY``): SOFT4's latch stepped g_z up at the contact by
#: 1.0-1.2 m/s^2 forward (the damper braking a 1-1.5 cm/s descent the ground had stopped)
#: and 1.7-2.3 backward (the restart of an integral at -1.56 m/s^2, the other rows' pull
#: it held); the foot left the ground again after its first 7-11 ms and re-touched in
#: 2-3 ms contacts until the press outgrew the step: unloaded 70 / 139 ms of the 99 / 170
#: ms from the contact to the touchdown (forward / backward). The 200 Hz log of the sweeps
#: misses those short contacts and splits the landing: its "scuffs" (4 / 10 of 20) are
#: that first touch (0 / 0 at 1 kHz). With both parts, 40 s: unloaded 47 / 49 ms, to the
#: touchdown 96 / 73 ms, 200 Hz scuffs 1 / 0 (the first landing, as ``HOLD``'s), the walk
#: figures the same (0.17 cm, 0.19 deg; 0.08 cm, 0.15 deg). Cost, flat without delay,
#: log at 1 kHz, 30 ms impulse mean / max [N s] (SOFT4 -> this): forward 0.072 / 0.138 ->
#: 0.096 / 0.168 (``sim``), 0.098 / 0.139 -> 0.138 / 0.185 (MuJoCo; the stiff
#: baseline's 0.157; 0.141), backward 0.061 / 0.104 -> 0.095 / 0.123, 0.037 / 0.071 ->
#: 0.098 / 0.146 (``HOLD``'s 0.12; 0.13). The one-sided damper alone (the integral still
#: restarted) mends forward (200 Hz scuffs 0, impulse MuJoCo 0.117 / 0.156) but not
#: backward (4 of 20; unloaded 96 ms). The README's landing section has the table.
ROBUST_SOFT5 = {
    **ROBUST_SOFT4,
    "swing.landing_touch_reset_integral": "false",
    "swing.landing_touch_hold": "true",
    "swing.landing_touch_one_sided": "true",
}
#: Issue 12's sway scaled to the measured stance width (:mod:`hybrid_walk.sway_width`), in
#: ``HOLD``: the sway about its centre scaled by
#: 1 + 1.34 (w / w0 - 1), w the soles' lateral distance in double support, w0 at the start
#: (1.34: the whole excess half-width added to the trunk's reach). Traced (MuJoCo,
#: ``forward-hold``, 15 N s at 270 deg in the first left single support, 10 s after the
#: push): the capture step lands 2.4 cm outward and slides 0.7 cm further out after its
#: touchdown (0.1 cm on ``sim``), the single support starts 0.14 s late, the step timing
#: moves the next foothold 3.9 cm outward (0.237 m wide, nominal 0.171); the sway, its
#: centre re-anchored but not its amplitude, brings the trunk to 7.5 cm, 2.2 cm short of
#: the left foot's inner edge plus Appendix B's 1 cm: no single support for 2.1 s while
#: the ramp runs on (x error -5.7 cm), and the right foot, on one corner (190 N), pivots
#: 35 deg and slides 9.5 cm inward; the walk falls at 8.45 s. With it the walk resumes
#: its 2 s steps at 0.171-0.188 m. MuJoCo, 10 s after the push (``HOLD`` -> this):
#: single 270 deg 15 / 20 / 40 N s fall at 8.45 / 6.33 / 7.13 s -> walk; double 0 deg
#: 37.5 falls at 5.98 s -> walks (40 falls at 6.57 s, 6.69 before); single 0 deg 40 falls
#: (8.58 -> 7.90 s; the narrow capture step then a 0.29 m one, not this mechanism).
#: Single 270 deg on MuJoCo with it: 10-45 N s walk 10 s (checked 10, 12.5, 15, 20, 25,
#: 30, 35, 40, 42.5, 45), 47.5 falls at 8.66 s. ``sim``: single 270 deg 45 (falls at
#: 8.48 s -> walks) and double 0 deg 37.5 (6.07 s -> walks); 15, 20, 40 at 270 and double
#: 0 deg 40 walk, single 0 deg 40 falls at 4.77 s, as before. The 4 s cells at ``HOLD``'s
#: figures all still hold on both plants (forward single 180 42.5, 270 45, double 90 30;
#: backward single 180 32.5, 0 50, double 90 27.5). Nominal walks (20 s, both plants,
#: both directions): every figure of ``walk_figures`` the same to 4 digits. Before it
#: joined ``HOLD`` (on ``HOLD`` then, with and without it): the eight 4 s survival maps the
#: same cell for cell (64 cells), the model-error walks within 0.01 cm / 0.01 deg, the 20
#: slope walks (-5..+5 deg, 40 s) all clean, the 20 ms delay walks 40 s, the stairs the
#: same but forward up, which fell (the stair dicts take the thesis's sway: ``STAIRS_EDGES``).
#: A review found the velocity leaves out s-dot (y - c) while s ramps; with the term
#: MuJoCo forward double 0 deg 37.5 N s falls at 4.58 s (it walks 10 s without), so the
#: reference stays as measured.
ROBUST_SWAY = {"controller.sway_width.gain": "1.34"}
#: Issue 12's sway centred on the measured footholds (in ``HOLD``;
#: :mod:`hybrid_walk.sway_width`, ``sway_width.centre_rate``): the sway's centre moves at
#: most 0.1 m/s toward the soles' lateral midpoint read in double support, instead of the
#: reference's own centre re-anchored by half of each adjusted step's shift. Traced
#: (MuJoCo, ``forward-hold`` + ``ROBUST_SOFT2``, 40 N s at 0 deg in the first left single
#: support): the double support after the capture step lasts ~1 s, the left foot, on one
#: corner, steps 0.10 m outward in it (a step the adjuster does not re-anchor: the midpoint
#: 0.085 m, the centre 0.0), the sway scaled to the 0.224 m stance carries the reference
#: to y = -0.089, 2.4 cm beyond the right stance foot's outer edge; the foot rolls over it
#: (17 deg) and the walk falls at 5.65 s. With it the walk holds (also with
#: ``ROBUST_DWELL``: its lost cell, ``sim`` single 270 deg 45 N s 10 s after the push,
#: walks). Measured on ``HOLD`` before it joined (4 s maps, 64 cells): three cells move
#: by one or three bisection steps (``sim`` forward double 180 deg 42.5 -> 40, 270 deg
#: 42.5 -> 50; MuJoCo backward single 270 deg 50 -> 47.5; the 180 deg cell traced: both
#: feet on their heels, the centre's y within 1 mm of ``HOLD``'s, a bifurcation at the
#: boundary), cells at 40 N s or more the same (9 / 10 of 16). With ``ROBUST_DWELL`` too
#: (both joined ``HOLD`` together) the README's table has every figure.
ROBUST_CENTRE = {"controller.sway_width.centre_rate": "0.1"}
#: Issue 12's ramp held in a long double support after a step (in ``HOLD``, with
#: ``ROBUST_CENTRE``; :mod:`hybrid_walk.gait_clock`, ``gait_clock.double_ramp_after``):
#: once a double support after a step outlasts 1 s (the flat walks' last 0.80-0.81 s), the trunk
#: reference's x (the ramp) waits until the next single support begins; the clock's
#: single-support waits stay off (``single_waits`` false), so it cannot fire in the flat
#: walks (bit-identical). Traced on ``forward-hold`` (MuJoCo, pushed +x in single support
#: at 40 N s, in double support at 37.5 and 40 N s): a capture step widened the stance
#: to 0.22-0.29 m, the sway no longer carried the trunk past the far foot's inner edge,
#: and the walk stood 2.4-3.3 s in double support while the ramp ran on 17-27 cm; the
#: CoM passed the leading ankle, the unloaded trailing foot pivoted and slid 6-13 cm
#: inward under the trunk, the phase logic started a single support on it (the same foot
#: as the last one, behind the CoM: the capture point 1 cm behind its toe), and the walk
#: fell forward 4-6 s after the push. With ``ROBUST_SWAY`` (the sway wide enough to end
#: the double support) all three walk on 10 s after the push; without it the ramp's wait
#: alone saves double 40 N s and delays the other two falls (README, dwell section).
#: Alone it loses ``sim`` single 270 deg 45 N s (falls at 9.33 s, walks 10 s without;
#: with ``sway_width.gain`` 0 too: 8.23 s against a walk), which ``ROBUST_CENTRE`` (or
#: ``ROBUST_DWELL2``'s rule) walks. Traced: the left foot
#: stepped 11.7 cm inward (stance 0.11 m), the double support 4.02-6.10 s was held from
#: 5.02 s (lag 1.08 s), the left single support then began with the capture point 1.6
#: cm (not 7.6) ahead of that ankle, and the sway (centre moved 7 cm) carried the
#: capture point to 3.75 cm outward of the sole's centre (3.60 without; half-width 3.8
#: cm): the DCM error reached the step timing's 4 cm, the single support ended at the
#: right foot's first touch (7.42 s), that foot bounced off (0-7 N for 1.5 s) and the
#: trunk tipped outward over the left sole's outer edge. The same hold on MuJoCo (47.5
#: N s, a gain) peaks at 3.49 cm; neither a capture-point condition on the hold nor a
#: stance-width one separates the two (measured, README).
ROBUST_DWELL = {
    "controller.gait_clock.enabled": "true",
    "controller.gait_clock.single_waits": "false",
    "controller.gait_clock.double_ramp_after": "1.0",
}
#: ``ROBUST_DWELL`` with the step timing kept off an outward error the stance foot holds
#: (experimental, in no preset; ``step_adjustment.early_outward_inside`` 0,
#: :func:`hybrid_walk.capture.catchable_error`): the DCM error's outward lateral part
#: (away from the swing foot) does not count toward ``early_error`` while the capture
#: point xi and the reference's DCM xi - e both lie within the stance sole. Traced on the
#: cell ``ROBUST_DWELL`` loses (``sim`` single 270 deg 45 N s, falls at 9.33 s): at the
#: call (7.42 s) xi stood 5.4 mm inside the left sole's outer edge (y velocity -1.2 cm/s,
#: inward) while the sway's reference moved on inward, the error growing at 3.0 1/s
#: (omega 4.0) to 4.0 cm along +y; the early end loaded the inner foot, which bounced
#: off. With the rule that call waits until xi - e passes the inner edge (7.66 s) and the
#: cell walks 10 s. Measured (10 s after the push unless noted): the three MuJoCo gains of
#: ``ROBUST_DWELL`` (single 0 deg 40, single 270 47.5, double 0 40) and ``sim`` backward
#: double 270 deg 50 (4 s) walk; 20 neighbouring cells on both plants the same as
#: ``HOLD``'s maps; flat walks (12 s, both walks, both plants), the payload aside and the
#: 20 ms delay walk bit-identical to ``HOLD`` / ``ROBUST_DWELL`` (README).
ROBUST_DWELL2 = {
    **ROBUST_DWELL,
    "controller.step_adjustment.early_outward_inside": "0",
}
#: Issue 12's DCM trunk reference over the actual footholds after a capture step
#: (experimental, in no preset; :mod:`hybrid_walk.dcm_plan`), on top of ``HOLD``: after a
#: touchdown the step adjustment changed, the trunk reference's x, y for the next three
#: supports is the offset reference plus the LIPM response (Englsberger et al., IEEE T-RO
#: 2015: the DCM recursion with a constant VRP per support) to the footholds' deviations
#: from the nominal ones, from the measured trunk, the sway's clock re-anchored to the
#: touchdown when the sway heads away from the landed foot, handed back over 0.5 s (the
#: re-anchoring's jump goes through it); a single support starts only with the capture
#: point 2 cm past the new stance foot's rear edge (``phase.support_x_margin``, as the
#: stair dicts; without it sim forward double 180 deg 42.5 N s falls at 5.35 s: the
#: retimed sway lifted the front foot with the CoM moving back past the stance heel); and
#: the sway's width scale off (``ROBUST_SWAY``'s role: the plan puts the sway on the
#: actual footholds; with both, MuJoCo forward single 0 deg 37.5 N s fell at 7.39 s, the
#: sway scaled 1.85 on a 0.28 m stance sending the trunk 4 cm past the stance foot's
#: centre). Measured (first left single support / first double support, ``HOLD``'s map
#: cells): sim 4 s, the 16 cells at ``HOLD``'s figures all hold, none below 40 N s rises
#: (forward single 0 deg 40, 90 deg 17.5, double 90 deg 32.5; backward single 90 deg
#: 15, 180 deg 35, double 90 deg 30 fall 0.2-1.8 s after the push, at or before the
#: capture step's touchdown, where the reference after it cannot act); sim 10 s, 15 of
#: 16 (backward single 180 deg 32.5 falls at 8.52 s); MuJoCo 10 s, 15 of 16 (the same
#: cell falls at 10.30 s; with ``dcm_plan.along_touchdown`` false all 16 hold, but sim
#: loses forward double 0 deg 40 at 4 s), and forward single 0 deg 40 walks (``HOLD``
#: falls at 7.99 s; 42.5 falls at 4.6 s), forward double 0 deg 42.5 walks (40 falls at
#: 5.39 s, ``HOLD`` at 6.57 s). The nominal walks (12 s, both plants): ``walk_figures``
#: within 0.01 cm and 0.01 deg of ``HOLD``'s (nothing fires; the phase margin and the
#: sway's scale are the difference). Measured on ``HOLD`` before ``ROBUST_CENTRE`` and
#: ``ROBUST_DWELL`` joined it: it sets their keys back (the plan needs the gait clock off).
ROBUST_DCM = {
    "controller.dcm_plan.enabled": "true",
    "controller.phase.support_x_margin": "0.02",
    **HOLD_LATER_OFF,
}
#: Issue 12's capture step of a push along the walk narrowed until its sole holds the
#: lateral capture point (experimental, in no preset; on top of ``HOLD``):
#: ``push_steps.capture_inside`` 1 cm (:func:`hybrid_walk.push_steps.inside_width`, Koolen
#: et al., IJRR 31(9), 2012, 0-step capturability on the landed foot; Pratt et al. 2006's
#: step onto the capture point), no narrower than ``capture_min_width`` 8 cm between the
#: soles' centres (the feet's lateral clearance, 4 mm). Traced (``sim``, ``backward-hold``,
#: 35 N s at 180 deg in the first left support, pushed at 3.02 s): the step timing calls
#: at 3.06 s with the lateral capture point 7.4 cm (0.5 cm inside the stance sole's
#: centre), and ``ROBUST_RUN``'s 12 cm capture step lands at 3.32 s at x -0.384 (on the
#: capture point, -0.386; 6.4 cm short of its foothold) but with its inner edge 2.6 cm
#: inside the capture point (y 0.003 against 0.029). The front foot then unloads for
#: 0.2 s (its leg stretched 17 cm ahead of the hips; it slides 4 cm back), the landed foot
#: alone carries the DCM, whose y runs to 0.07 m (omega (xi - p) with the CoP at most on the
#: sole's inner edge), onto the support polygon's edge between the two feet's heel
#: corners; both feet end on one corner each and the robot tips over that edge 2.2 s
#: later (5.54 s). Every call in the measured cells puts the step at the 8 cm bound. Only
#: a foothold at least ``capture_apart`` 0.2 m (a sole's length) from the stance sole
#: along x is narrowed: on every foothold, MuJoCo ``forward-hold`` pushed 42.5 N s at
#: 180 deg in double support (its capture step 14.5 cm behind, the capture point between
#: the two soles) fell at 4.23 s (``HOLD`` walks). Measured (bisection, 2.5 N s, first
#: left support, 4 s after the push, ``HOLD`` -> this, ``sim`` / MuJoCo): backward single
#: 180 deg 32.5 -> 37.5 / 32.5 -> 40; forward single 0 deg 37.5 -> 40 / 40 -> 42.5;
#: backward double 180 deg 35 / 35 unchanged (a step from double support along the walk is
#: not taken, ``along_from_double``); the four gained cells also walk 10 s after the push;
#: the 14 other cells of both walks hold at the maps'
#: values on both plants; the 12 s nominal walks are bit-identical (nothing fires). With
#: ``ROBUST_SOFT4`` on top (its maps -> with this): backward single 180 deg 35 -> 40 on
#: both plants; forward single 0 deg 37.5 -> 35 on ``sim`` (37.5 falls at 6.93 s: after
#: the narrow capture step the N-step recovery's next step lands 25 cm wide and the gait
#: falls sideways two steps later), 40 -> 42.5 on MuJoCo.
ROBUST_ALONG = {"controller.push_steps.capture_inside": "0.01"}
#: The walks that hold (``forward-hold``, ``backward-hold``): the robust presets with the
#: step adjustment, the stance strategy, the terrain-relative references, the ground
#: ahead, the slip following, the step timing on the push, the N-step recovery, the hip
#: strategy in roll, the landing on slopes, the late step-timing calls, the steps of a
#: push along the walk with their descent (``ROBUST_TOE``, which holds ``ROBUST_RUN``), the
#: controller at 1 kHz, the capture swing's reach on a low call (``ROBUST_REACH2``), the
#: sooner capture step from double support (``ROBUST_INSET``), the sway scaled to the
#: stance width (``ROBUST_SWAY``) and centred on the measured footholds (``ROBUST_CENTRE``),
#: the ramp held in a long double support after a step (``ROBUST_DWELL``), and the soft
#: landing of the nominal steps (``ROBUST_SOFT4``).
#: ``ROBUST_LATENCY`` is not in
#: them: it is for a plant whose torques arrive late, with its delay; nor ``ROBUST_RAMP``
#: (it undoes ``ROBUST_PAYLOAD``; ``ROBUST_SOFT4`` holds its nominal-only ramp at 0.05 s),
#: ``ROBUST_SOFT2``, ``ROBUST_DWELL2``, ``ROBUST_CROSS`` or
#: ``STAIRS_*`` (experimental; the README has their measures).
HOLD = {
    **ROBUST,
    **ROBUST_PUSH,
    **ROBUST_STANCE,
    **ROBUST_TERRAIN,
    **ROBUST_SLOPE,
    **ROBUST_SLIP,
    **ROBUST_TIMING,
    **ROBUST_NSTEP,
    **ROBUST_LATERAL,
    **ROBUST_LANDING,
    **ROBUST_PAYLOAD,
    **ROBUST_TOE,
    **ROBUST_RATE,
    **ROBUST_REACH2,
    **ROBUST_INSET,
    **ROBUST_SWAY,
    **ROBUST_CENTRE,
    **ROBUST_DWELL,
    **ROBUST_SOFT4,
}
#: The parts of ``HOLD`` the stair dicts do not take: ``STAIRS_EDGES`` sets their keys back
#: to the base walk's (each measured on the stairs: its comment).
STAIRS_WITHOUT = (ROBUST_SWAY, ROBUST_CENTRE, ROBUST_DWELL, ROBUST_SOFT4)


#: Issue 12's presets, each ``forward``/``backward`` plus its changes: (name suffix,
#: overrides, description with ``{}`` for the base's name).
CHANGE_PRESETS = (
    ("robust", ROBUST, "{} with issue 12's soft landing and integral action"),
    (
        "push",
        {**ROBUST, **ROBUST_PUSH},
        "{}-robust with issue 12's capture-point step adjustment",
    ),
    (
        "stance",
        {**ROBUST, **ROBUST_PUSH, **ROBUST_STANCE},
        "{}-push with issue 12's stance strategy (the attitude before the CoM's push)",
    ),
    ("hold", HOLD, "{}-stance with issue 12's terrain-relative references and ground ahead"),
)


def with_reading(s: Scenario, name: str) -> Scenario:
    """The scenario with the reading ``name`` of READINGS (keys it does not have skipped).

    The virtual-gravity law has no S or e-dot: those keys are skipped for it. On MuJoCo
    the ``sim.*`` keys (our plant's ``stepdivider``) have no effect.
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
            VirtualGravitySwing(**VG_SWING),
            "7.2: virtual gravity swing, ASSUMED reference and the listing's g_z clock",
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
                with_overrides(base, changes),
                name=f"{base.name}-{suffix}",
                description=description.format(base.name),
            )
            for suffix, changes, description in CHANGE_PRESETS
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


def hold_without(*parts: dict[str, str]) -> dict[str, str]:
    """``HOLD`` but the keys of ``parts``, left at the base walk's own (an ablation).

    On ``forward`` / ``backward`` this is ``forward-hold`` / ``backward-hold`` without the
    changes ``parts``. Raises ``ValueError`` for a part that is not in ``HOLD``.
    """
    for part in parts:
        if not part.items() <= HOLD.items():
            extra = sorted(k for k, v in part.items() if HOLD.get(k) != v)
            raise ValueError(f"not in HOLD as given: {', '.join(extra)}")
    keys = set().union(*(part.keys() for part in parts))
    return {key: value for key, value in HOLD.items() if key not in keys}


def parameter_keys(obj: Any, prefix: str = "") -> list[str]:
    """Dotted names of every settable parameter of a dataclass tree."""
    keys: list[str] = []
    for f in dataclasses.fields(obj):
        if not _dotted(f):
            continue
        value = getattr(obj, f.name)
        key = prefix + f.name
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            keys.extend(parameter_keys(value, key + "."))
        else:
            keys.append(key)
    return keys


def _dotted(f: dataclasses.Field) -> bool:
    """True for a field settable by dotted name."""
    return f.init and not f.name.startswith("_") and f.metadata.get("dotted", True)


def with_overrides(obj: Any, overrides: dict[str, str]) -> Any:
    """Copy of a dataclass tree with dotted-name parameters set from strings.

    The parameters of one group are set together (``push.impulse`` with ``push.phase``),
    so that a group's checks see all of its new values at once.

    Raises:
        KeyError: an unknown key, with the list of valid ones.
        ValueError: a value that does not parse as the parameter's type.
    """
    changes: dict[str, dict[str, str]] = {}
    for key, text in overrides.items():
        head, _, rest = key.partition(".")
        changes.setdefault(head, {})[rest] = text
    return _set(obj, changes, "", obj)


def _set(obj: Any, changes: dict[str, dict[str, str]], prefix: str, root: Any) -> Any:
    """``obj`` with ``changes`` (field -> {rest of the key: text}, "" for the field itself)."""
    names = {f.name for f in dataclasses.fields(obj) if _dotted(f)}
    new: dict[str, Any] = {}
    for name, inner in changes.items():
        key = prefix + name + (f".{next(iter(inner))}" if next(iter(inner)) else "")
        if name not in names:
            raise KeyError(f"unknown parameter '{key}'; valid: {', '.join(parameter_keys(root))}")
        value = getattr(obj, name)
        if "" in inner:
            if dataclasses.is_dataclass(value):
                raise KeyError(
                    f"'{prefix + name}' is a group; set one of its parameters: "
                    f"{', '.join(parameter_keys(value, prefix + name + '.'))}"
                )
            hint = typing.get_type_hints(type(obj)).get(name, type(value))
            new[name] = _parse(inner[""], value, hint, prefix + name)
            continue
        if not dataclasses.is_dataclass(value):
            raise KeyError(f"unknown parameter '{key}'; valid: {', '.join(parameter_keys(root))}")
        sub: dict[str, dict[str, str]] = {}
        for rest, text in inner.items():
            head, _, tail = rest.partition(".")
            sub.setdefault(head, {})[tail] = text
        new[name] = _set(value, sub, prefix + name + ".", root)
    return dataclasses.replace(obj, **new)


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
