"""MuJoCo's model of Mari-2, written from the same URDF through Pinocchio (no MuJoCo needed).

:func:`mjcf_from_pinocchio` writes an MJCF string from a Pinocchio free-flyer model: one
body per joint with Pinocchio's joint placement, mass, centre of mass and inertia; hinges
about the joint axis, with the URDF's position range (``limited``), effort limit (a motor
with that ``ctrlrange`` and ``forcerange``) and the joint damping; a sphere of radius
``sphere_radius`` at each foot corner, its lowest point on the corner when the sole is
level, and a site exactly at each corner frame; the terrain of :mod:`sim.terrain` as
geoms (:func:`terrain_geoms`). Joints, sites and corner geoms carry Pinocchio's names.

:class:`MujocoParams` is the parameter group ``mujoco.*`` of a scenario; its defaults are
MuJoCo's own contact settings (soft contacts, pyramidal cone, Newton solver).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from hybrid_walk.mari2 import MARI2, SIDES, URDF_PATH, corner_frames
from sim.terrain import Flat, Slope, Stairs, Step, Terrain

INTEGRATORS = ("Euler", "implicitfast", "implicit", "RK4")
CONES = ("pyramidal", "elliptic")
SOLVERS = ("Newton", "CG", "PGS")
FORCES_AT = ("state", "step")
TRUNK_BODY = "trunk"
ROOT_JOINT = "root"


@dataclass(frozen=True)
class MujocoParams:
    """Settings of the MuJoCo plant (``--set mujoco.NAME=VALUE``); contacts as MuJoCo's defaults.

    ``forces_at`` says at which instant ``corner_force`` and ``corner_contact`` hold:
    ``"state"`` (the :class:`sim.plant.Plant` meaning) evaluates them at the new state,
    with the last torque held, by one more constraint solve per step; ``"step"`` reports
    those of the step just taken (what ``mj_step`` leaves in ``mjData``), one step older.

    ``max_penetration`` is larger than sim's 2 cm: MuJoCo's default contacts (time
    constant 20 ms) let a corner that lands at w sink about ``w tc`` (2 cm at 1 m/s, a
    foot slammed down in a fall) without anything having diverged; the walks sink 5 to 8 mm.

    Joint position limits are MuJoCo soft constraints too, made stiffer than MuJoCo's
    default (0.02 s, impedance 0.9..0.95), with which a joint pushed by a constant torque
    rests ``(1 - d_max) a0 tc^2`` beyond its limit (a0 the unconstrained acceleration:
    0.11 rad for 200 N m on a knee in flight): time constant 2 ms (4 steps of 0.5 ms;
    MuJoCo needs >= 2 timesteps) and impedance 0.95..0.99 leave that knee 6e-4 rad beyond
    at rest and stop a joint hitting its limit at speed w within about ``w tc / e``
    (critically damped: 0.013 rad for that knee).
    """

    dt: float = 5e-4  # plant step [s] (the thesis's 0.5 ms)
    substeps: int = 1  # MuJoCo steps per plant step; MuJoCo's timestep is dt / substeps
    integrator: str = "Euler"  # MuJoCo's: semi-implicit Euler, joint damping implicit
    cone: str = "pyramidal"  # friction cone: "pyramidal" or "elliptic"
    solref: tuple[float, float] = (0.02, 1.0)  # contact (time constant [s], damping ratio)
    solimp: tuple[float, float, float, float, float] = (0.9, 0.95, 0.001, 0.5, 2.0)  # contact
    limit_solref: tuple[float, float] = (0.002, 1.0)  # joint position limits (see above)
    limit_solimp: tuple[float, float, float, float, float] = (0.95, 0.99, 0.001, 0.5, 2.0)
    noslip: int = 0  # noslip solver iterations (0: off)
    impratio: float = 1.0  # ratio of frictional to normal impedance (elliptic cones)
    solver: str = "Newton"  # constraint solver: "Newton", "CG" or "PGS"
    iterations: int = 100  # constraint solver iterations
    tolerance: float = 1e-8  # constraint solver tolerance
    friction: float = 0.7  # sliding friction coefficient (Appendix A's mu)
    gravity: float = MARI2.gravity  # [m/s^2], along -z
    joint_damping: float = MARI2.joint_friction  # viscous, every joint [N m s/rad]
    sphere_radius: float = 0.005  # corner spheres [m]
    max_penetration: float = 0.05  # deepest corner the plant accepts [m] (see above)
    forces_at: str = "state"  # "state" or "step" (see above)
    urdf_path: Path = URDF_PATH

    def __post_init__(self) -> None:
        def bad(name: str, why: str) -> ValueError:
            return ValueError(f"MujocoParams.{name} {why}, got {getattr(self, name)!r}")

        for name in ("dt", "tolerance", "sphere_radius", "max_penetration", "impratio"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise bad(name, "must be finite and > 0")
        for name in ("friction", "gravity", "joint_damping"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise bad(name, "must be finite and >= 0")
        for name in ("substeps", "iterations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise bad(name, "must be an integer >= 1")
        if isinstance(self.noslip, bool) or not isinstance(self.noslip, int) or self.noslip < 0:
            raise bad("noslip", "must be an integer >= 0")
        for name, choices in (
            ("integrator", INTEGRATORS),
            ("cone", CONES),
            ("solver", SOLVERS),
            ("forces_at", FORCES_AT),
        ):
            if getattr(self, name) not in choices:
                raise bad(name, f"must be one of {choices}")
        for name, sizes in (
            ("solref", (2,)),
            ("limit_solref", (2,)),
            ("solimp", (3, 5)),
            ("limit_solimp", (3, 5)),
        ):
            value = tuple(getattr(self, name))
            if len(value) not in sizes or not all(math.isfinite(x) for x in value):
                raise bad(name, f"must hold {' or '.join(map(str, sizes))} finite numbers")
        for name in ("solref", "limit_solref"):
            tc = getattr(self, name)[0]
            if 0 < tc < 2 * self.timestep:  # MuJoCo would silently raise it to 2 timesteps
                raise bad(name, f"time constant must be >= 2 timesteps ({2 * self.timestep} s)")
        for name in ("solimp", "limit_solimp"):
            d0, dmax = getattr(self, name)[:2]
            if not (0 < d0 < 1 and 0 < dmax < 1):
                raise bad(name, "must have its first two entries (impedances) in (0, 1)")

    @property
    def timestep(self) -> float:
        """MuJoCo's timestep [s]: ``dt / substeps``."""
        return self.dt / self.substeps


def _f(*xs: float) -> str:
    return " ".join(f"{float(x):.17g}" for x in xs)


_AXES = {"RX": (1.0, 0.0, 0.0), "RY": (0.0, 1.0, 0.0), "RZ": (0.0, 0.0, 1.0)}


def _hinge_axis(model: pin.Model, j: int) -> tuple[float, ...]:
    joint = model.joints[j]
    name = joint.shortname()
    for key, axis in _AXES.items():
        if name == f"JointModel{key}":
            return axis
    if name == "JointModelRevoluteUnaligned":
        return tuple(float(x) for x in joint.extract().axis)
    raise ValueError(f"joint {model.names[j]} is a {name}: the MJCF writer takes revolute joints")


def sole_up_in_foot(model: pin.Model, joint: int) -> np.ndarray:
    """World +z in the frame of ``joint`` at the neutral configuration (level soles)."""
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    return data.oMi[joint].rotation.T @ np.array([0.0, 0.0, 1.0])


def terrain_geoms(terrain: Terrain, params: MujocoParams, indent: str = "    ") -> str:
    """Geoms of a :class:`Flat`, :class:`Slope`, :class:`Step` or :class:`Stairs` terrain.

    A step is the lower level's plane and a box whose top is the upper level: its side
    at the edge is the riser, a contact surface with its normal along the heading. Stairs
    are the lowest level's plane and one such box per higher level. Static, world.
    """
    common = (
        f'contype="1" conaffinity="2" condim="3" friction="{_f(params.friction, 0.005, 0.0001)}" '
        f'solref="{_f(*params.solref)}" solimp="{_f(*params.solimp)}"'
    )

    def plane(name: str, z: float, normal: np.ndarray | None = None) -> str:
        axis = "" if normal is None else f' zaxis="{_f(*normal)}"'
        return (
            f'{indent}<geom name="{name}" type="plane" size="0 0 0.05" pos="0 0 {_f(z)}"'
            f"{axis} {common}/>"
        )

    if isinstance(terrain, Flat):
        return plane("ground", terrain.z0)
    if isinstance(terrain, Slope):
        assert terrain.plane is not None
        return plane("ground", terrain.z0, terrain.plane[0])
    if isinstance(terrain, Step):
        if terrain.rise == 0.0:
            return plane("ground", terrain.z0)
        half, depth = 50.0, 1.0  # box half-length and lateral half-width [m]; below the ground [m]
        up = terrain.rise > 0.0
        lower = terrain.z0 if up else terrain.z0 + terrain.rise
        top = terrain.z0 + max(terrain.rise, 0.0)
        s = terrain.edge + (half if up else -half)  # box centre along the heading
        hz = 0.5 * (abs(terrain.rise) + depth)
        c, sn = math.cos(terrain.heading), math.sin(terrain.heading)
        quat = (math.cos(terrain.heading / 2), 0.0, 0.0, math.sin(terrain.heading / 2))
        box = (
            f'{indent}<geom name="step" type="box" size="{_f(half, half, hz)}" '
            f'pos="{_f(s * c, s * sn, top - hz)}" quat="{_f(*quat)}" {common}/>'
        )
        return plane("ground", lower) + "\n" + box
    if isinstance(terrain, Stairs):
        # One box per level above the lowest, each reaching from its edge to far beyond
        # (up: ahead; down: behind); their union is the stairs, each box's side a riser.
        half, depth = 50.0, 1.0
        up = terrain.rise > 0.0
        c, sn = math.cos(terrain.heading), math.sin(terrain.heading)
        quat = (math.cos(terrain.heading / 2), 0.0, 0.0, math.sin(terrain.heading / 2))
        lowest = terrain.z0 + min(terrain.count * terrain.rise, 0.0)
        geoms = [plane("ground", lowest)]
        levels = range(1, terrain.count + 1) if up else range(terrain.count)
        for k in levels:
            top = terrain.z0 + k * terrain.rise
            edge = terrain.edge + (k - 1 if up else k) * terrain.tread
            centre = edge + (half if up else -half)
            hz = 0.5 * (top - lowest + depth)
            geoms.append(
                f'{indent}<geom name="stair_{k}" type="box" size="{_f(half, half, hz)}" '
                f'pos="{_f(centre * c, centre * sn, top - hz)}" quat="{_f(*quat)}" {common}/>'
            )
        return "\n".join(geoms)
    raise ValueError(
        "the MuJoCo plant models Flat, Slope, Step and Stairs terrains, "
        f"not {type(terrain).__name__}"
    )


def mjcf_from_pinocchio(
    model: pin.Model, params: MujocoParams | None = None, terrain: Terrain | None = None
) -> str:
    """MJCF of a Pinocchio free-flyer tree of revolute joints, corner spheres on the feet.

    Args:
        model: Pinocchio model with a free-flyer root (joint 1) and Mari-2's corner frames.
        params: MuJoCo settings (timestep, contact and limit softness, friction, damping).
        terrain: the ground (default flat at z = 0).
    """
    params = params if params is not None else MujocoParams()
    terrain = terrain if terrain is not None else Flat()
    if model.joints[1].shortname() != "JointModelFreeFlyer":
        raise ValueError("the MJCF writer needs a model with a free-flyer root joint")
    children: dict[int, list[int]] = {}
    for j in range(2, model.njoints):
        children.setdefault(model.parents[j], []).append(j)
    corners: dict[int, list[tuple[str, np.ndarray]]] = {}
    for side in SIDES:
        for name in corner_frames(side):
            if not model.existFrame(name):
                raise ValueError(f"frame {name} is not in the model")
            fr = model.frames[model.getFrameId(name)]
            corners.setdefault(fr.parentJoint, []).append((name, fr.placement.translation))
    r = params.sphere_radius
    contact = (
        f'contype="2" conaffinity="1" condim="3" friction="{_f(params.friction, 0.005, 0.0001)}" '
        f'solref="{_f(*params.solref)}" solimp="{_f(*params.solimp)}"'
    )
    limits = f'solreflimit="{_f(*params.limit_solref)}" solimplimit="{_f(*params.limit_solimp)}"'

    def inertial(j: int) -> str:
        y = model.inertias[j]
        i = y.inertia
        return (
            f'<inertial pos="{_f(*y.lever)}" mass="{_f(y.mass)}" '
            f'fullinertia="{_f(i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])}"/>'
        )

    def body(j: int, indent: str) -> str:
        placement = model.jointPlacements[j]
        quat = pin.Quaternion(placement.rotation)
        iq = model.joints[j].idx_q
        lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
        rng = f' range="{_f(lo, hi)}" {limits}' if np.isfinite(lo) and np.isfinite(hi) else ""
        out = [
            f'{indent}<body name="{model.names[j]}_body" pos="{_f(*placement.translation)}" '
            f'quat="{_f(quat.w, quat.x, quat.y, quat.z)}">',
            f'{indent}  <joint name="{model.names[j]}" type="hinge" '
            f'axis="{_f(*_hinge_axis(model, j))}" damping="{_f(params.joint_damping)}"{rng}/>',
            f"{indent}  {inertial(j)}",
        ]
        if j in corners:
            up = sole_up_in_foot(model, j)
            for name, p in corners[j]:
                out.append(f'{indent}  <site name="{name}" pos="{_f(*p)}" size="0.002"/>')
                out.append(
                    f'{indent}  <geom name="{name}" type="sphere" size="{_f(r)}" '
                    f'pos="{_f(*(p + r * up))}" {contact}/>'
                )
        for k in children.get(j, []):
            out.append(body(k, indent + "  "))
        out.append(f"{indent}</body>")
        return "\n".join(out)

    motors = []
    for j in range(2, model.njoints):
        effort = float(model.effortLimit[model.joints[j].idx_v])
        if not (np.isfinite(effort) and effort > 0):
            raise ValueError(f"joint {model.names[j]} has no effort limit ({effort})")
        motors.append(
            f'    <motor name="{model.names[j]}" joint="{model.names[j]}" gear="1" '
            f'ctrlrange="{_f(-effort, effort)}" forcerange="{_f(-effort, effort)}"/>'
        )
    trunk = "\n".join(body(k, "      ") for k in children.get(1, []))
    return f"""<mujoco model="mari2">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{_f(params.timestep)}" gravity="0 0 {_f(-params.gravity)}"
          integrator="{params.integrator}" cone="{params.cone}" solver="{params.solver}"
          iterations="{params.iterations}" tolerance="{_f(params.tolerance)}"
          noslip_iterations="{params.noslip}" impratio="{_f(params.impratio)}"/>
  <worldbody>
{terrain_geoms(terrain, params)}
    <body name="{TRUNK_BODY}" pos="0 0 1">
      <freejoint name="{ROOT_JOINT}"/>
      {inertial(1)}
{trunk}
    </body>
  </worldbody>
  <actuator>
{chr(10).join(motors)}
  </actuator>
</mujoco>
"""
