"""Contact advisor: natural frequency, damping ratio and stable step of a penalty contact.

A corner carrying mass m on a spring k and damper c, integrated as the simulator does
(semi-implicit Euler, the force evaluated at the start of the step):

    v+ = v + h (-k x - c v) / m,    x+ = x + h v+.

With a = omega h, omega = sqrt(k / m), zeta = c / (2 sqrt(k m)), the step matrix on (x, v)
has trace 2 - a^2 - 2 zeta a and determinant 1 - 2 zeta a. Both eigenvalues lie inside
the unit circle (Jury: |det| < 1 and |trace| < 1 + det) iff

    a < 2 / (sqrt(1 + zeta^2) + zeta),   that is   4 m > h^2 k + 2 h c,

so ``h_max = (sqrt(c^2 + 4 k m) - c) / k`` and, at a given h, the lightest stable corner is
``m_min = h (h k + 2 c) / 4``. For c = 0 this is the familiar h < 2 / omega; damping,
being explicit, lowers the bound. At h = h_max an eigenvalue sits at -1 (a period-two
oscillation that neither grows nor decays).

The same bound holds for a joint-limit spring (k [N m/rad], c [N m s/rad], both
explicit, the joint friction D adding to c) on a joint of effective inertia
I = 1 / (M^-1)_jj [kg m^2], the inertia a torque on that joint alone moves:
:func:`advise_limits`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

from sim.contact import ContactParams


class ContactStabilityWarning(UserWarning):
    """The integration step exceeds the stable step of a contact or joint-limit spring."""


@dataclass(frozen=True)
class ContactAdvice:
    """Stability figures of one spring-damper (per corner, one direction) at step ``dt``.

    For a joint-limit spring read N m/rad, N m s/rad and kg m^2 for N/m, N s/m and kg.
    """

    stiffness: float  # k [N/m]
    damping: float  # c [N s/m]
    mass: float  # mass the corner carries [kg]
    dt: float  # integration step [s]
    natural_frequency: float  # omega = sqrt(k / m) [rad/s]
    damping_ratio: float  # zeta = c / (2 sqrt(k m))
    max_dt: float  # largest stable step [s]
    min_mass: float  # lightest corner mass stable at dt [kg]

    @classmethod
    def of(cls, stiffness: float, damping: float, mass: float, dt: float) -> ContactAdvice:
        """Figures for spring ``stiffness`` [N/m], damper ``damping`` [N s/m], ``mass`` [kg]."""
        k, c, m, h = float(stiffness), float(damping), float(mass), float(dt)
        if not (k > 0.0 and c >= 0.0 and m > 0.0 and h > 0.0):
            raise ValueError(f"need k > 0, c >= 0, m > 0, dt > 0; got {k}, {c}, {m}, {h}")
        return cls(
            stiffness=k,
            damping=c,
            mass=m,
            dt=h,
            natural_frequency=math.sqrt(k / m),
            damping_ratio=c / (2.0 * math.sqrt(k * m)),
            max_dt=(math.sqrt(c * c + 4.0 * k * m) - c) / k,
            min_mass=h * (h * k + 2.0 * c) / 4.0,
        )

    @property
    def frequency_hz(self) -> float:
        """Natural frequency [Hz]."""
        return self.natural_frequency / (2.0 * math.pi)

    @property
    def stable(self) -> bool:
        """Whether the step is below the stability bound."""
        return self.dt < self.max_dt

    @property
    def margin(self) -> float:
        """max_dt / dt: above 1 is stable."""
        return self.max_dt / self.dt

    def __str__(self) -> str:
        return (
            f"k={self.stiffness:.3g} N/m, c={self.damping:.3g} N s/m, m={self.mass:.3g} kg: "
            f"{self.frequency_hz:.1f} Hz, zeta={self.damping_ratio:.2f}, "
            f"h_max={self.max_dt * 1e3:.3f} ms vs h={self.dt * 1e3:.3f} ms "
            f"({'stable' if self.stable else 'UNSTABLE'}, margin {self.margin:.2f}; "
            f"lightest stable corner {self.min_mass:.3g} kg)"
        )


def advise(
    params: ContactParams, corner_mass: float, dt: float, *, warn: bool = True
) -> tuple[ContactAdvice, ContactAdvice]:
    """Advice for the normal and tangential springs of ``params`` at step ``dt`` [s].

    Args:
        params: contact parameters.
        corner_mass: mass each corner carries [kg] (total mass / corners in contact for
            the whole robot; less for a foot rocking on its corners).
        dt: integration step [s].
        warn: emit a :class:`ContactStabilityWarning` when dt exceeds either bound.

    Returns:
        (normal, tangential) advice.
    """
    normal = ContactAdvice.of(params.stiffness, params.damping, corner_mass, dt)
    tangent = ContactAdvice.of(params.tangent_stiffness, params.tangent_damping, corner_mass, dt)
    if warn:
        for name, adv in (("normal", normal), ("tangential", tangent)):
            if not adv.stable:
                warnings.warn(
                    f"{name} contact unstable at this step: {adv}",
                    ContactStabilityWarning,
                    stacklevel=2,
                )
    return normal, tangent


def advise_limits(
    stiffness: float,
    damping: float,
    inertias: dict[str, float],
    dt: float,
    *,
    warn: bool = True,
) -> list[ContactAdvice]:
    """Advice for a joint-limit spring on each joint, at its effective inertia.

    Args:
        stiffness: limit spring k [N m/rad].
        damping: explicit damping at the limit, limit damper plus joint friction
            [N m s/rad].
        inertias: effective inertia of each joint by name [kg m^2], 1 / (M^-1)_jj.
        dt: integration step [s].
        warn: emit a :class:`ContactStabilityWarning` for each joint where dt exceeds
            the bound.

    Returns:
        One advice per joint, in the order of ``inertias``.
    """
    found = []
    for name, inertia in inertias.items():
        adv = ContactAdvice.of(stiffness, damping, inertia, dt)
        if warn and not adv.stable:
            warnings.warn(
                f"joint limit of {name} unstable at this step: {adv} "
                "(units: N m/rad, N m s/rad, kg m^2)",
                ContactStabilityWarning,
                stacklevel=2,
            )
        found.append(adv)
    return found
