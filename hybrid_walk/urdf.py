"""Generate Mari-2's URDF from :mod:`hybrid_walk.mari2`.

URDF link i of a leg has its frame at joint i: D-H frame i-1 turned by Rz(theta_i).
D-H frame i is then link i * Tz(d_i) Tx(a_i) Rx(alpha_i), a fixed offset, so that the
joint origins, inertials and visuals below are all D-H frames written in URDF terms.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pinocchio as pin

from hybrid_walk.mari2 import (
    LEG_LINKS,
    MARI2,
    SIDES,
    URDF_PATH,
    Mari2,
    box_inertia,
    corner_frames,
    joint_name,
    sole_frame,
)

#: Rotation of the sole frame (x forward, z up when flat) in D-H frame 6 (x down, z forward).
R_SOLE_IN_DH6 = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])

#: Axes of the joints at q = 0 in the body frame (+z, -y, +x, -y, -y, +x), for checks.
AXES_AT_STANCE = np.array(
    [[0, 0, 1], [0, -1, 0], [1, 0, 0], [0, -1, 0], [0, -1, 0], [1, 0, 0]], dtype=float
)


def _dh_offset(a: float, alpha: float, d: float) -> pin.SE3:
    """Tz(d) Tx(a) Rx(alpha): D-H frame i in URDF link i's frame."""
    rot = pin.utils.rotate("x", alpha)
    return pin.SE3(rot, np.array([a, 0.0, d]))


def _origin(placement: pin.SE3) -> str:
    xyz = " ".join(f"{x:.17g}" for x in _clean(placement.translation))
    rpy = " ".join(f"{x:.17g}" for x in _clean(pin.rpy.matrixToRpy(placement.rotation)))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _clean(x: np.ndarray) -> np.ndarray:
    """Drop floating-point dust around zero so the file reads cleanly."""
    x = np.asarray(x, dtype=float).copy()
    x[np.abs(x) < 1e-15] = 0.0  # no -0 or 1e-17 from the rotation algebra
    return x


def _box(name: str, placement: pin.SE3, size: tuple[float, float, float], rgba: str) -> str:
    dims = " ".join(f"{s:.17g}" for s in size)
    return (
        f'    <visual name="{name}">{_origin(placement)}'
        f'<geometry><box size="{dims}"/></geometry>'
        f'<material name="{name}_material"><color rgba="{rgba}"/></material></visual>\n'
        f"    <collision>{_origin(placement)}"
        f'<geometry><box size="{dims}"/></geometry></collision>\n'
    )


def _inertial(mass: float, placement: pin.SE3, inertia: np.ndarray) -> str:
    ixx, iyy, izz = (f"{inertia[k, k]:.17g}" for k in range(3))
    return (
        f'    <inertial>{_origin(placement)}<mass value="{mass:.17g}"/>'
        f'<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>\n'
    )


def _fixed_frame(name: str, parent: str, placement: pin.SE3) -> str:
    return (
        f'  <link name="{name}"/>\n'
        f'  <joint name="{name}_joint" type="fixed">{_origin(placement)}'
        f'<parent link="{parent}"/><child link="{name}"/></joint>\n'
    )


def _leg(robot: Mari2, side: str) -> str:
    out: list[str] = []
    parent = "trunk"
    # Joint 1's frame in the trunk: D-H frame 0 (parallel to the body, at the hip).
    joint_origin = pin.SE3(np.eye(3), np.array(robot.hip_offset[side]))
    lim = robot.limits
    for i, link in enumerate(robot.leg, start=1):
        name = f"{side}_{LEG_LINKS[i - 1]}"
        placement = joint_origin * pin.SE3(pin.utils.rotate("z", link.theta_stance), np.zeros(3))
        out.append(
            f'  <joint name="{joint_name(side, i)}" type="revolute">{_origin(placement)}'
            f'<parent link="{parent}"/><child link="{name}"/><axis xyz="0 0 1"/>'
            f'<limit lower="{lim.lower[i - 1]:.17g}" upper="{lim.upper[i - 1]:.17g}" '
            f'velocity="{lim.velocity[i - 1]:.17g}" effort="{lim.effort[i - 1]:.17g}"/>'
            f'<dynamics damping="{robot.joint_friction:.17g}"/></joint>\n'
        )
        dh_i = _dh_offset(link.a, link.alpha, link.d)  # D-H frame i in this link's frame
        com = dh_i * pin.SE3(np.eye(3), link.com)
        block = dh_i * pin.SE3(np.eye(3), np.array(link.block_center))
        rgba = "0.25 0.45 0.8 1" if side == "r" else "0.8 0.45 0.25 1"
        out.append(
            f'  <link name="{name}">\n'
            + _inertial(link.mass, com, link.inertia)
            + _box(name, block, link.size, rgba)
            + "  </link>\n"
        )
        parent, joint_origin = name, dh_i
    # Foot frames on the last link: joint_origin is now D-H frame 6 in the foot link.
    dh6 = joint_origin
    sole = dh6 * pin.SE3(R_SOLE_IN_DH6, np.zeros(3))
    out.append(_fixed_frame(sole_frame(side), parent, sole))
    for frame, corner in zip(corner_frames(side), robot.corners, strict=True):
        out.append(_fixed_frame(frame, parent, dh6 * pin.SE3(R_SOLE_IN_DH6, np.array(corner))))
    return "".join(out)


def _payload(robot: Mari2) -> str:
    """A fixed ``payload`` link on the trunk (Pinocchio merges its inertia into the trunk)."""
    if robot.payload_mass == 0.0:
        return ""
    placement = pin.SE3(np.eye(3), np.array(robot.payload_position))
    inertia = box_inertia(robot.payload_mass, robot.payload_size)
    return (
        '  <link name="payload">\n'
        + _inertial(robot.payload_mass, pin.SE3.Identity(), inertia)
        + _box("payload", pin.SE3.Identity(), robot.payload_size, "0.3 0.3 0.3 1")
        + "  </link>\n"
        f'  <joint name="payload_joint" type="fixed">{_origin(placement)}'
        '<parent link="trunk"/><child link="payload"/></joint>\n'
    )


def mari2_urdf(robot: Mari2 = MARI2) -> str:
    """Mari-2's URDF text, root link ``trunk`` at the thesis's body frame."""
    trunk_com = pin.SE3(np.eye(3), np.array(robot.trunk_com))
    body = (
        '<?xml version="1.0"?>\n'
        "<!-- Generated by robots/generate_urdf.py from hybrid_walk/mari2.py: do not edit. -->\n"
        '<robot name="mari2">\n'
        '  <link name="trunk">\n'
        + _inertial(robot.trunk_mass, trunk_com, robot.trunk_inertia)
        + _box("trunk", trunk_com, robot.trunk_size, "0.7 0.7 0.7 1")
        + "  </link>\n"
        + "".join(_leg(robot, side) for side in SIDES)
        + _payload(robot)
        + "</robot>\n"
    )
    return body


@contextmanager
def urdf_file(robot: Mari2 = MARI2) -> Iterator[Path]:
    """A URDF file of ``robot``: the committed one for Mari-2, else a temporary one.

    The temporary file (generated by :func:`mari2_urdf`, never by editing URDF text) is
    removed on leaving the ``with`` block: load the models inside it.
    """
    if robot == MARI2:
        yield URDF_PATH
        return
    fd, name = tempfile.mkstemp(prefix="mari2-", suffix=".urdf")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(mari2_urdf(robot))
        yield Path(name)
    finally:
        os.unlink(name)
