"""Trunk tracking of chapter 4: pose error (4.5), reference acceleration (4.10), wrench (4.11)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hybrid_walk.model import cross3
from hybrid_walk.references import TrunkTarget


def _diag6(values: tuple[float, ...], name: str) -> np.ndarray:
    gains = np.asarray(values, dtype=float)
    if gains.shape == (6,):
        gains = np.diag(gains)
    if gains.shape != (6, 6) or not np.all(np.isfinite(gains)):
        raise ValueError(f"{name} must be 6 gains or a 6x6 matrix, got shape {gains.shape}")
    return gains


@dataclass(frozen=True)
class TrunkGains:
    """K0 on the pose error, K1 on the velocity error of (4.10), Appendix A's values.

    The text at (7.1) swaps the labels; Appendix A (``K0``, ``K1`` in ``parat.m``) is
    followed: critically damped, natural frequencies 6, 6, 10, 20, 20, 40 rad/s.
    """

    K0: tuple[float, ...] = (36.0, 36.0, 100.0, 400.0, 400.0, 1600.0)  # [1/s^2]
    K1: tuple[float, ...] = (12.0, 12.0, 20.0, 40.0, 40.0, 80.0)  # [1/s]
    #: Change (issue 12): integral gains on the pose error of (4.10) [1/s^3], so that a
    #: wrong mass or a payload leaves no steady error; 0 (the thesis): none. Each
    #: component's integral term is clamped to +-``integral_limit`` (anti-windup).
    Ki: tuple[float, ...] = (0.0,) * 6  # [1/s^3]
    integral_limit: tuple[float, ...] = (1.0, 1.0, 3.0, 3.0, 3.0, 3.0)  # [m/s^2], [rad/s^2]
    _K0: np.ndarray = field(init=False, repr=False, compare=False)
    _K1: np.ndarray = field(init=False, repr=False, compare=False)
    _Ki: np.ndarray = field(init=False, repr=False, compare=False)
    _limit: np.ndarray = field(init=False, repr=False, compare=False)
    _has_integral: bool = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_K0", _diag6(self.K0, "K0"))
        object.__setattr__(self, "_K1", _diag6(self.K1, "K1"))
        for name in ("Ki", "integral_limit"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (6,) or not np.all(np.isfinite(value)) or np.any(value < 0):
                raise ValueError(f"TrunkGains.{name} must be 6 finite numbers >= 0, got {value!r}")
            object.__setattr__(self, "_" + ("limit" if name == "integral_limit" else name), value)
        object.__setattr__(self, "_has_integral", bool(np.any(self._Ki)))  # asked every tick

    @property
    def has_integral(self) -> bool:
        """True if any integral gain is set."""
        return self._has_integral


# vee(P - P^T) / 2 as a map on P's entries (row-major): (P21 - P12, P02 - P20, P10 - P01) / 2.
_HALF_VEE = np.zeros((3, 9))
_HALF_VEE[[0, 1, 2], [7, 2, 3]] = 0.5
_HALF_VEE[[0, 1, 2], [5, 6, 1]] = -0.5


def orientation_error(R: np.ndarray, R_ref: np.ndarray) -> np.ndarray:
    """Small-angle orientation error 0.5 (n x n_ref + s x s_ref + a x a_ref) (4.5), world."""
    # sum_i R e_i x R_ref e_i = vee(R_ref R^T - R R_ref^T); ndarray.dot in this module's
    # per-tick products: the same BLAS calls as @, at half their calls' cost.
    return _HALF_VEE.dot(R_ref.dot(R.T).ravel())


def pose_error(target: TrunkTarget, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """The pose error of (4.5), world: (position [m], small-angle orientation [rad])."""
    return np.concatenate(
        (target.position - position, orientation_error(rotation, target.rotation))
    )


def integrate_error(
    gains: TrunkGains, integral: np.ndarray, error: np.ndarray, dt: float
) -> np.ndarray:
    """The integral term of (4.10) one step on, with anti-windup by clamping.

    I+ = clip(I + Ki e dt, -limit, limit) per component [m/s^2], [rad/s^2]: the term
    itself is integrated and clamped, so it never exceeds its bound and leaves it as
    soon as the error changes sign (Astrom and Hagglund, "Advanced PID control", 2006,
    ch. 3.5, clamping).
    """
    # np.clip's result, at a third of its cost on a 6-vector.
    return np.minimum(np.maximum(integral + gains._Ki * error * dt, -gains._limit), gains._limit)


def reference_acceleration(
    gains: TrunkGains,
    target: TrunkTarget,
    position: np.ndarray,
    rotation: np.ndarray,
    velocity: np.ndarray,
    angular_velocity: np.ndarray,
    integral: np.ndarray | None = None,
    error: np.ndarray | None = None,
) -> np.ndarray:
    """Trunk reference acceleration nu of (4.10), world: (linear [m/s^2], angular [rad/s^2]).

    Arguments are the trunk's actual pose and world-frame twist (3.2); ``integral`` is
    the integral term Ki int e dt (:func:`integrate_error`), added to (4.10) if given;
    ``error`` the pose error of (4.5) if already computed (:func:`pose_error`).
    """
    if error is None:
        error = pose_error(target, position, rotation)
    error_rate = np.concatenate(
        (target.velocity - velocity, target.angular_velocity - angular_velocity)
    )
    feedforward = np.concatenate((target.acceleration, target.angular_acceleration))
    nu = feedforward + gains._K0.dot(error) + gains._K1.dot(error_rate)
    return nu if integral is None else nu + integral


def base_acceleration(nu_world: np.ndarray, R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Pinocchio's base acceleration for the world-frame nu of (4.10).

    nu_pin = T nu + Tdot v_w = (R^T nu_lin - w_b x v_b, R^T nu_ang), base frame.
    """
    nu = nu_world.reshape(2, 3).dot(R).ravel()  # R^T on both halves
    nu[0:3] -= cross3(v[3:6], v[0:3])
    return nu


def desired_base_wrench(
    H: np.ndarray, b: np.ndarray, nu_world: np.ndarray, R: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """Desired ground wrench on the trunk (4.11), in Pinocchio's base-frame convention.

    The thesis writes (H11 H12; H21 H22) nu + (b1; b2) with world-frame velocities. With
    Pinocchio's v = T v_w, T = diag(R^T, R^T, I), the thesis's wrench is T^T, that is
    diag(R, R), times H[:6, :6] nu_pin + b[:6] (see :func:`base_acceleration`): the same
    equation, its rows rotated to the base frame, so (4.19)'s least squares is unchanged.

    Args:
        H: Pinocchio mass matrix at q.
        b: Pinocchio bias at (q, v).
        nu_world: reference acceleration of (4.10), world.
        R: base orientation, base to world.
        v: Pinocchio velocity.

    Returns:
        The 6-vector u_E,ref of (4.11), base-frame rows (force [N], moment [N m]).
    """
    return H[0:6, 0:6] @ base_acceleration(nu_world, R, v) + b[0:6]
