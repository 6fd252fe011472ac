"""The trunk's sway scaled to the measured stance width (issue 12; off by default).

Appendix B's sway y = y0 - A sin(2 pi t / T) carries the trunk 1 cm past each foot's inner
edge, which starts that foot's single support. A lateral capture step widens the stance
(0.20-0.29 m after a push, 0.171 m nominal), and the step adjuster moves the sway's
centre by half of the step's shift (``step_adjustment.reanchor_y``), but not its
amplitude: the trunk, reaching ~0.064 m from the centre (the sway's 0.095 m less the
tracking lag), no longer passes the inner edge of a foot more than ~1.3 cm farther out
than nominal, no single support starts, and the walk stands in double support while the
ramp runs on (on MuJoCo the lightly loaded foot pivots on one corner, 35-41 deg, and
slides 9-11 cm: the falls 3-5 s after the survival maps' 4 s horizon).

Here the sway about its centre is scaled by s = 1 + ``gain`` (w / w0 - 1) (s >= 1,
at most ``max_scale``), w the soles' lateral distance measured in double support (held in
single support) and w0 the distance at the first tick; s moves toward its target at most
``rate`` per second (a jump at a touchdown would jerk the trunk), and the reference's
lateral velocity and acceleration are scaled with it. The sway kept on the measured
footholds as the ZMP / DCM references are (Kajita et al., "Biped walking pattern
generation by using preview control of zero-moment point", ICRA 2003: the reference on
the footholds; Englsberger et al., "Three-dimensional bipedal walking control based on
divergent component of motion", IEEE T-RO 31(2), 2015: the plan recomputed from the
measured footholds at each step).

With ``centre_rate`` the sway's centre is on the measured footholds too: the soles' lateral
midpoint m, read in double support like w, and the centre moving toward it at most
``centre_rate`` [m/s]. Without it the centre is the reference's own, re-anchored by the
step adjuster by half of each step's shift; a step the adjuster does not take (a recovery
step from double support, a foot that slides) leaves it off the stance's midpoint, and the
scaled sway then carries the trunk beyond the outer foot (traced below in the README).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid_walk.checks import require_nonnegative
from hybrid_walk.references import TrunkTarget, moved, scaled_lateral


@dataclass(frozen=True)
class SwayWidthParams:
    """The sway scaled to the measured stance width (``controller.sway_width.*``)."""

    #: Gain k of s = 1 + k (w / w0 - 1) [-]; 0: off (the thesis's sway). 1.34 = w0 / 2 /
    #: 0.064 adds the whole excess half-width to the trunk's reach (0.064 m from the
    #: centre on ``forward-hold``).
    gain: float = 0.0
    #: Largest scale s [-].
    max_scale: float = 2.0
    #: Largest change of s per second [1/s].
    rate: float = 1.0
    #: Largest speed of the sway's centre toward the soles' measured lateral midpoint
    #: [m/s]; None: the reference's own centre (with the step adjuster's offset).
    centre_rate: float | None = None

    def __post_init__(self) -> None:
        require_nonnegative(self, "sway_width", ("gain", "rate"))
        if not (math.isfinite(self.max_scale) and self.max_scale >= 1.0):
            raise ValueError(f"sway_width.max_scale must be finite and >= 1, got {self.max_scale}")
        if self.gain > 0.0 and self.rate == 0.0:  # (s would stay 1: the gain would do nothing)
            raise ValueError("sway_width.rate must be > 0 with sway_width.gain > 0")
        c = self.centre_rate
        if c is not None and not (math.isfinite(c) and c > 0.0):
            raise ValueError(f"sway_width.centre_rate must be finite and > 0, got {c}")

    @property
    def enabled(self) -> bool:
        """Whether the sway is scaled (``gain`` > 0) or centred on the soles."""
        return self.gain > 0.0 or self.centre_rate is not None


class SwayWidth:
    """The scale of the sway from the soles' measured lateral distance."""

    def __init__(self, params: SwayWidthParams) -> None:
        self.params = params
        self.nominal: float | None = None  # w0 [m]
        self.width: float | None = None  # w, last measured in double support [m]
        self.scale = 1.0  # s [-]
        self.midpoint: float | None = None  # m, last measured in double support, world y [m]
        self.centre: float | None = None  # the sway's centre moving toward m, world y [m]
        self._t: float | None = None

    def update(self, t: float, soles: np.ndarray, double: bool) -> float:
        """Measure w (in double support) and move s toward its target; returns s.

        Args:
            t: the controller's time [s].
            soles: the soles' centres, world [m], (2, >= 2), right then left.
            double: whether both feet support (the last tick's phase).
        """
        right, left = float(soles[0][1]), float(soles[1][1])
        w = abs(left - right)
        if self.nominal is None:
            self.nominal = w
        if double or self.width is None:
            self.width, self.midpoint = w, 0.5 * (left + right)
        p = self.params
        target = min(max(1.0 + p.gain * (self.width / self.nominal - 1.0), 1.0), p.max_scale)
        dt = 0.0 if self._t is None else max(t - self._t, 0.0)
        self._t = t
        step = p.rate * dt
        self.scale += min(max(target - self.scale, -step), step)
        if p.centre_rate is not None:
            assert self.midpoint is not None
            if self.centre is None:
                self.centre = self.midpoint
            step = p.centre_rate * dt
            self.centre += min(max(self.midpoint - self.centre, -step), step)
        return self.scale

    def apply(self, target: TrunkTarget, centre: float, offset_y: float = 0.0) -> TrunkTarget:
        """The target with its sway about ``centre`` [m] (world y) scaled by s.

        y' = c + s (y - c), y'-dot = s y-dot, y'-ddot = s y-ddot: the derivatives for a
        constant s; while s moves (at most ``rate``), y'-dot leaves out s-dot (y - c).
        With ``centre_rate``, y' is moved by m' - offset_y - c, m' the centre on the
        soles' midpoint: with the offset ``offset_y`` [m] the step adjuster adds after,
        the sway is about m'. (y'-dot leaves out m'-dot, at most ``centre_rate``.)
        """
        shift = None if self.centre is None else self.centre - offset_y - centre
        if self.scale != 1.0:  # scaled (and centred): one copy of the target serves both
            return scaled_lateral(target, centre, self.scale, shift)
        if shift is None:
            return target
        position = target.position.copy()
        position[1] += shift
        return moved(target, position)
