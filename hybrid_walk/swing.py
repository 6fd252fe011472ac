"""Swing-leg laws: virtual gravity (ch. 5), hybrid selection-matrix law (ch. 6), stiff baseline.

A swing law maps the robot's state to the 6 torques of the swing leg, D-H joints 1..6.
Any object with the :class:`SwingLaw` call signature can be plugged into the controller.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from hybrid_walk.mari2 import MARI2
from hybrid_walk.model import RobotModel
from hybrid_walk.references import TrunkTarget
from hybrid_walk.trunk_control import orientation_error

SIDE_INDEX = {"r": 0, "l": 1}


@dataclass(frozen=True)
class SwingState:
    """What a swing law is told each tick, beside the updated model."""

    side: str  # swinging leg, 'r' or 'l'
    t: float  # [s]
    swing_start: float  # t_r or t_l of (7.6), (7.10): entry into the current single support [s]
    first_step_done: bool  # rho_1 of (7.3)
    target: TrunkTarget  # trunk reference at t
    direction: float  # +1 walking forward, -1 backward


class SwingLaw(Protocol):
    """Torques [N m] of the swing leg's D-H joints 1..6; also the virtual gravity used."""

    def __call__(self, model: RobotModel, state: SwingState) -> tuple[np.ndarray, np.ndarray]:
        """Return (tau (6,), virtual gravity (3,) in the thesis's sign: g = (0, 0, 9.81) real)."""
        ...


def decaying_gravity(t: float, swing_start: float, g_high: float, hold: float) -> float:
    """g_z of (7.6) and (7.10): g_high for ``hold`` seconds of swing, then g_high e^-(t - ...)."""
    elapsed = t - swing_start - hold
    return g_high if elapsed < 0.0 else g_high * float(np.exp(-elapsed))


def virtual_gravity_torques(model: RobotModel, side: str, gravity_thesis: np.ndarray) -> np.ndarray:
    """Gravity compensation for a virtual gravity: b-hat_3 of (5.1), (6.10), swing rows.

    ``gravity_thesis`` is the thesis's g, the opposite of the gravity vector: (0, 0, 9.81)
    compensates the real gravity, a larger g_z lifts the leg.
    """
    b_hat = model.bias_with_gravity(-np.asarray(gravity_thesis, dtype=float))
    return b_hat[model.leg_v_indices(side)]


@dataclass(frozen=True)
class VirtualGravitySwing:
    """Swing leg by virtual gravity only (chapter 5), functions (7.2)-(7.6)."""

    gx_first: float = 0.2  # gamma_x before the end of the first step [m/s^2] (7.2)
    gx_after: float = 0.4  # gamma_x after it [m/s^2]
    gy_amplitude: float = 0.08  # (7.4) [m/s^2]
    gz_high: float = 12.0  # (7.6) [m/s^2]
    gz_hold: float = 0.3  # (7.6) [s]

    def gravity(self, state: SwingState) -> np.ndarray:
        """(gamma_x, gamma_y, gamma_z) of (7.2)-(7.6), thesis sign."""
        gx = state.direction * (self.gx_after if state.first_step_done else self.gx_first)
        rho_l_minus_rho_r = 1.0 if state.side == "l" else -1.0  # (7.5): the swinging foot's
        t = state.t
        gy = self.gy_amplitude * rho_l_minus_rho_r * np.cos(0.3 * t) * np.exp(-0.15 * t + 0.02)
        gz = decaying_gravity(t, state.swing_start, self.gz_high, self.gz_hold)
        return np.array([gx, gy, gz])

    def __call__(self, model: RobotModel, state: SwingState) -> tuple[np.ndarray, np.ndarray]:
        """Torques b-hat_3(gamma) of the swing leg (5.1)."""
        g = self.gravity(state)
        return virtual_gravity_torques(model, state.side, g), g


@dataclass(frozen=True)
class HybridSwing:
    """Selection-matrix hybrid law (chapter 6): (6.1)-(6.11) with the gains of (7.8)-(7.10).

    ``damping`` = 0 is the thesis's plain inverse of K_fc^T in (6.8), which fails at a
    straight knee; a positive value is the damped least-squares inverse
    J^T (J J^T + damping^2 I)^-1.
    """

    selection: tuple[float, ...] = (0.3, 1.0, 0.0, 0.6, 0.3, 1.0)  # S of (7.8)
    Kp: tuple[float, ...] = (100.0,) * 6  # (7.9) [N m/rad]
    Kd: tuple[float, ...] = (20.0, 20.0, 20.0, 4.0, 4.0, 4.0)  # (7.9) [N m s/rad]
    lead: float = 0.03  # d of (6.1)-(6.2) [m], signed by the walking direction
    foot_x_offset: float = MARI2.stand_foot_x  # -0.05 of (6.1) [m]
    gz_high: float = 12.0  # (7.10) [m/s^2]
    gz_hold: float = 0.4  # (7.10) [s]
    damping: float = 0.0  # damped inverse in (6.8), 0 = plain inverse (thesis)
    height_profile: float = 0.0  # stiff baseline only: swing apex [m] (0: z = 0 reference)
    swing_duration: float = 0.9  # stiff baseline only: duration of the apex bump [s]
    real_gravity_only: bool = False  # stiff baseline: compensate the real g, no virtual g

    def foot_reference(self, model: RobotModel, state: SwingState) -> tuple[np.ndarray, np.ndarray]:
        """p_ref and its rate of (6.1)-(6.2), world; the sole's reference rotation is level."""
        hip_y = model.robot.hip_offset[state.side][1]
        p = np.array(
            [
                state.target.position[0] + self.foot_x_offset + state.direction * self.lead,
                hip_y,
                0.0,
            ]
        )
        p_dot = np.array([state.target.velocity[0], 0.0, 0.0])
        if self.height_profile > 0.0:
            s = (state.t - state.swing_start) / self.swing_duration
            if 0.0 <= s <= 1.0:
                p[2] = self.height_profile * np.sin(np.pi * s)
                p_dot[2] = self.height_profile * np.pi / self.swing_duration * np.cos(np.pi * s)
        return p, p_dot

    def joint_errors(self, model: RobotModel, state: SwingState) -> tuple[np.ndarray, np.ndarray]:
        """(e_theta, e_theta_dot) of (6.3)-(6.8)."""
        k = SIDE_INDEX[state.side]
        legs = model.leg_v_indices(state.side)
        p_ref, p_ref_dot = self.foot_reference(model, state)
        J = model.J_soles[6 * k : 6 * k + 6]  # world-aligned, (6, nv)
        twist = J @ model.v  # sole's linear and angular velocity, world
        R = model.sole_rotation[k]
        error = np.concatenate([p_ref - model.sole_in_world[k], orientation_error(R, np.eye(3))])
        error_rate = np.concatenate([p_ref_dot - twist[0:3], -twist[3:6]])
        S = np.asarray(self.selection)
        J_leg = J[:, legs]  # K_fc^T of (6.8): the swing leg's block
        if self.damping > 0.0:
            inverse = J_leg.T @ np.linalg.inv(J_leg @ J_leg.T + self.damping**2 * np.eye(6))
        else:
            if np.linalg.cond(J_leg) > 1e8:
                raise np.linalg.LinAlgError(
                    f"swing Jacobian of leg '{state.side}' is singular at t = {state.t:.4f} s "
                    "(straight knee?): use HybridSwing(damping=...)"
                )
            inverse = np.linalg.inv(J_leg)
        return inverse @ (S * error), inverse @ (S * error_rate)

    def gravity(self, state: SwingState) -> np.ndarray:
        """Virtual (0, 0, g_z) of (7.10), thesis sign; the real g for the stiff baseline."""
        if self.real_gravity_only:
            return np.array([0.0, 0.0, MARI2.gravity])
        return np.array(
            [0.0, 0.0, decaying_gravity(state.t, state.swing_start, self.gz_high, self.gz_hold)]
        )

    def __call__(self, model: RobotModel, state: SwingState) -> tuple[np.ndarray, np.ndarray]:
        """tau_swing = Kp e_theta + Kd e_theta_dot + b-hat_3(g_z) (6.9)-(6.11)."""
        e, e_dot = self.joint_errors(model, state)
        g = self.gravity(state)
        tau = np.asarray(self.Kp) * e + np.asarray(self.Kd) * e_dot
        return tau + virtual_gravity_torques(model, state.side, g), g


def stiff_swing(height: float = 0.04, duration: float = 0.9, **kwargs: float) -> HybridSwing:
    """Baseline: position control in every direction (S = I), real gravity compensated.

    The foot follows the hybrid law's reference with a sine bump of ``height`` [m] over
    ``duration`` [s] in z, so that it lifts; landing is then position-controlled, which is
    what the thesis's soft-landing claim is measured against.
    """
    return HybridSwing(
        selection=(1.0,) * 6,
        height_profile=height,
        swing_duration=duration,
        real_gravity_only=True,
        **kwargs,
    )
