"""Mari-2's numbers, from Appendix A of the thesis: the single source.

Everything that needs a number of the robot (the URDF generator, the reference
recursion, the controller defaults, the tests) reads it from here.

Conventions (conventional Denavit-Hartenberg, thesis Table 3.2):
- D-H frame 0 of each leg is parallel to the body frame, at the hip.
- Joint i turns about z_{i-1}; frame i = frame i-1 * Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i).
- The project's joint angle is q_i = theta_i - theta_i^stance, so that q = 0 is the
  straight-legged stance with the feet flat.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Root of the repository (where ``robots/`` lives).
REPO_ROOT = Path(__file__).resolve().parent.parent

#: The committed URDF, generated from this module by ``robots/generate_urdf.py``.
URDF_PATH = REPO_ROOT / "robots" / "mari2.urdf"

#: Joint names of one leg, D-H joints 1..6 (Table 3.2), without the side prefix.
LEG_JOINTS: tuple[str, ...] = (
    "hip_yaw",
    "hip_pitch",
    "hip_roll",
    "knee",
    "ankle_pitch",
    "ankle_roll",
)

#: Link names of one leg: the link each D-H joint i moves.
LEG_LINKS: tuple[str, ...] = (
    "hip_yaw_link",
    "hip_pitch_link",
    "thigh",
    "shank",
    "ankle_link",
    "foot",
)

SIDES: tuple[str, ...] = ("r", "l")
"""Right leg first, as in the thesis's matrices (Pinocchio's order may differ)."""


def box_inertia(mass: float, size: tuple[float, float, float]) -> np.ndarray:
    """Inertia [kg m^2] of a homogeneous block of extent (L, W, H) along (x, y, z) [m]."""
    lx, ly, lz = size
    return (mass / 12.0) * np.diag([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2])


@dataclass(frozen=True)
class DHLink:
    """One leg link: its D-H row, mass and block, centre of mass in D-H frame i."""

    a: float  # [m]
    alpha: float  # [rad]
    d: float  # [m]
    theta_stance: float  # [rad], D-H angle at q = 0
    mass: float  # [kg]
    size: tuple[float, float, float]  # block (L, W, H) along D-H frame i axes [m]
    block_center: tuple[float, float, float]  # block centre in D-H frame i [m]

    @property
    def com(self) -> np.ndarray:
        """Centre of mass in D-H frame i [m]: (-a_i/6, 0, 0) as Appendix A."""
        return np.array([-self.a / 6.0, 0.0, 0.0])

    @property
    def inertia(self) -> np.ndarray:
        """Block inertia about the centre of mass, in D-H frame i [kg m^2]."""
        return box_inertia(self.mass, self.size)


def _leg_links() -> tuple[DHLink, ...]:
    half_pi = np.pi / 2
    # Appendix A: a = (0, 0, L3, L4, 0, L6), alpha = (pi/2, -pi/2, pi/2, 0, -pi/2, 0), d = 0.
    return (
        DHLink(0.0, half_pi, 0.0, 0.0, 5.0, (0.1, 0.1, 0.1), (0.0, 0.0, 0.0)),
        DHLink(0.0, -half_pi, 0.0, -half_pi, 3.0, (0.1, 0.1, 0.1), (0.0, 0.0, 0.0)),
        DHLink(0.27, half_pi, 0.0, 0.0, 4.0, (0.27, 0.05, 0.1), (-0.135, 0.0, 0.0)),
        DHLink(0.22, 0.0, 0.0, 0.0, 0.5, (0.22, 0.05, 0.1), (-0.11, 0.0, 0.0)),
        DHLink(0.0, -half_pi, 0.0, 0.0, 0.5, (0.1, 0.1, 0.1), (0.0, 0.0, 0.0)),
        # Foot: 0.087 high along x6 (down), 0.12 wide, 0.25 long along z6 (forward); the
        # block's sole is the plane x6 = 0 and it spans the corners' z6 range (-0.05..0.15)
        # with equal margins.
        DHLink(0.087, 0.0, 0.0, 0.0, 5.0, (0.087, 0.12, 0.25), (-0.0435, 0.0, 0.05)),
    )


@dataclass(frozen=True)
class JointLimits:
    """Joint limits of one leg, in the project's q (q = 0 at stance).

    The thesis gives none. Ranges follow human-like bipeds of this size (HRP-2, Johnnie):
    about +-45 deg of hip yaw and roll, hip and ankle pitch over about +-90 deg, a knee
    that bends one way only. Velocity 8 rad/s and efforts of 300 N m (pitch joints) and
    150 N m (yaw, roll) are round figures above what an 86 kg biped needs to walk slowly
    (the thigh and trunk above a bent knee need about 100 N m).
    """

    lower: tuple[float, ...] = (-0.8, -1.6, -0.6, -2.4, -1.2, -0.6)  # [rad]
    upper: tuple[float, ...] = (0.8, 1.6, 0.6, 0.05, 1.2, 0.6)  # [rad]
    velocity: tuple[float, ...] = (8.0,) * 6  # [rad/s]
    effort: tuple[float, ...] = (150.0, 300.0, 150.0, 300.0, 300.0, 150.0)  # [N m]


@dataclass(frozen=True)
class Mari2:
    """Mari-2 as Appendix A describes it."""

    trunk_mass: float = 50.0  # [kg]
    trunk_size: tuple[float, float, float] = (0.2, 0.4, 0.5)  # (L, W, H) [m]
    trunk_com: tuple[float, float, float] = (-0.05, 0.0, 0.25)  # in body frame [m]
    #: Hip (D-H frame 0) origins in the body frame [m]; frame 0 is parallel to the body.
    hip_offset: dict[str, tuple[float, float, float]] = field(
        default_factory=lambda: {"r": (0.0, -0.085, 0.0), "l": (0.0, 0.085, 0.0)}
    )
    leg: tuple[DHLink, ...] = field(default_factory=_leg_links)
    #: Foot corners A0nc1..A0nc4 in the foot's D-H frame 6 (x down, z forward) [m].
    corners: tuple[tuple[float, float, float], ...] = (
        (0.0, 0.038, -0.0503),
        (0.0, 0.038, 0.1503),
        (0.0, -0.038, -0.0503),
        (0.0, -0.038, 0.1503),
    )
    joint_friction: float = 5.0  # viscous, every joint [N m s/rad]
    gravity: float = 9.80621  # [m/s^2]
    limits: JointLimits = field(default_factory=JointLimits)
    #: Trunk height of the thesis's stand-up posture, L3 + L4 + L6 - 0.05 [m].
    stand_height: float = 0.27 + 0.22 + 0.087 - 0.05
    #: Foot centre behind the body origin in the stand-up posture [m] (TRight, TLeft).
    stand_foot_x: float = -0.05
    #: A load fixed to the trunk (none on Mari-2): a homogeneous block of this mass [kg],
    #: centred at ``payload_position`` in the body frame [m], ``payload_size`` (L, W, H) [m].
    payload_mass: float = 0.0
    payload_position: tuple[float, float, float] = (-0.05, 0.0, 0.25)
    payload_size: tuple[float, float, float] = (0.1, 0.1, 0.1)

    @property
    def total_mass(self) -> float:
        """Total mass [kg]."""
        return self.trunk_mass + self.payload_mass + 2 * sum(link.mass for link in self.leg)

    @property
    def leg_length(self) -> float:
        """Hip to sole with straight legs [m]."""
        return sum(link.a for link in self.leg)

    @property
    def trunk_inertia(self) -> np.ndarray:
        """Trunk block inertia about its centre of mass, body axes [kg m^2]."""
        return box_inertia(self.trunk_mass, self.trunk_size)


def joint_name(side: str, i: int) -> str:
    """Name of D-H joint i (1..6) of leg ``side`` ('r' or 'l')."""
    return f"{side}_{LEG_JOINTS[i - 1]}"


def joint_names() -> list[str]:
    """All 12 joint names, right leg first (the thesis's order)."""
    return [joint_name(s, i) for s in SIDES for i in range(1, 7)]


def sole_frame(side: str) -> str:
    """Foot-centre frame name."""
    return f"{side}_sole"


def corner_frames(side: str) -> list[str]:
    """Corner frame names of one foot, A0nc1..A0nc4."""
    return [f"{side}_corner_{k}" for k in range(1, 5)]


#: Each foot's rows in the 8-corner arrays (positions, forces, the log's ``corner_force``):
#: the feet in ``SIDES`` order, each foot's corners 1..4 (:func:`corner_frames`).
FOOT_CORNERS: dict[str, slice] = {s: slice(4 * k, 4 * k + 4) for k, s in enumerate(SIDES)}


def dh_transform(a: float, alpha: float, d: float, theta: float) -> np.ndarray:
    """Conventional D-H transform Rz(theta) Tz(d) Tx(a) Rx(alpha), 4x4."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


MARI2 = Mari2()
"""The default robot."""
