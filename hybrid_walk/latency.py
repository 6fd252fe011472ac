"""Compensation of a known actuation latency by state prediction (a Smith predictor).

A torque commanded at time t acts on the robot from t + d on, d the actuation latency. The
controller holds the torques it has sent that have not yet acted (those of the last d
seconds) and predicts the state at t + d by integrating its own model over the delay under
those torques, the stance soles held by rigid contact constraints (Pinocchio's
``constraintDynamics``, a KKT solve of M a + b = S^T tau + J^T lambda, J a + Jdot v = 0),
on the manifold (``pin.integrate``, semi-implicit Euler). The controller then computes
its torques for that predicted state, as if there were no delay.

This is the Smith predictor (O. J. M. Smith, "Closer control of loops with dead time",
Chem. Eng. Prog. 53(5), 1957) in its model-based state-prediction form for unstable plants
(predict the state over the dead time and feed it back: A. Z. Manitius and A. W. Olbrot,
"Finite spectrum assignment problem for systems with delays", IEEE TAC 24(4), 1979), as
used on legged robots, whose control loops predict the state forward over their known
actuation and estimation latencies.

Beyond the thesis, which assumes the torque acts at once. Off by default
(``LatencyParams.delay = 0``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

#: ``LatencyParams.predictor``: "dynamic" (constrained forward dynamics of the model) or
#: "kinematic" (q moved along the measured v over the delay, v held: a constant-velocity
#: prediction, no model).
PREDICTORS = ("dynamic", "kinematic")


@dataclass(frozen=True)
class LatencyParams:
    """The actuation latency the controller assumes, and how it predicts over it.

    Separate from the plant's ``run.delay`` (the latency the plant has), so that a
    mismatch can be studied.
    """

    delay: float = 0.0  # assumed actuation latency d [s]; 0: no prediction (the thesis)
    period: float = 5e-4  # the controller's tick period [s] (plant dt x run.control_every)
    predictor: str = "dynamic"  # one of PREDICTORS
    substeps: int = 4  # integration steps over the delay (dynamic predictor)
    #: The trunk reference evaluated at t + d, the instant the torque acts (False: at t).
    reference_ahead: bool = True
    #: A swinging foot whose sensed normal force exceeds this [N] is held over the delay
    #: too (it touches the ground: the soft landing's light contact before touchdown).
    contact_force: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.delay) and self.delay >= 0.0):
            raise ValueError(f"latency.delay must be finite and >= 0 s, got {self.delay}")
        if not (math.isfinite(self.period) and self.period > 0.0):
            raise ValueError(f"latency.period must be finite and > 0 s, got {self.period}")
        n = round(self.delay / self.period)
        if abs(n * self.period - self.delay) > 1e-9 * max(1.0, self.delay):
            raise ValueError(
                f"latency.delay = {self.delay} s is not a multiple of the control period "
                f"latency.period = {self.period} s"
            )
        if self.predictor not in PREDICTORS:
            raise ValueError(
                f"latency.predictor must be one of {PREDICTORS}, got {self.predictor!r}"
            )
        if not (math.isfinite(self.contact_force) and self.contact_force >= 0.0):
            raise ValueError(
                f"latency.contact_force must be finite and >= 0 N, got {self.contact_force}"
            )
        if not (isinstance(self.substeps, int) and self.substeps >= 1):
            raise ValueError(f"latency.substeps must be an integer >= 1, got {self.substeps!r}")

    @property
    def ticks(self) -> int:
        """The delay in control periods."""
        return round(self.delay / self.period)

    @property
    def active(self) -> bool:
        """True if the controller predicts (a delay of at least one period)."""
        return self.ticks > 0


class StatePredictor:
    """Predicts (q, v) at t + d from (q, v) at t and the torques sent in [t - d, t).

    The model is the controller's, with the actuation the plant applies: each torque
    clipped at the model's effort limits, and the joints' viscous friction -D q-dot
    (Appendix A's 5), taken implicitly (as an armature h D added to the joints' diagonal
    of M, so that a step h of several milliseconds stays stable for light links).

    Args:
        model: the controller's Pinocchio model (copied: copies hold the armature).
        sole_frames: frame ids of the soles, by side name (e.g. ``{"r": id, "l": id}``).
        params: the assumed delay and the predictor.
        joint_friction: viscous joint friction D [N m s/rad] the plant has.

    """

    def __init__(
        self,
        model: pin.Model,
        sole_frames: dict[str, int],
        params: LatencyParams,
        joint_friction: float = 0.0,
    ) -> None:
        if not params.active:
            raise ValueError(f"latency.delay = {params.delay} s: nothing to predict")
        if not (math.isfinite(joint_friction) and joint_friction >= 0.0):
            raise ValueError(f"joint_friction must be finite and >= 0, got {joint_friction}")
        self.model = model
        self.params = params
        self.n = params.ticks
        self.joint_friction = joint_friction
        self._limit = model.effortLimit[6:].copy()  # tau is v[6:]'s order
        #: Torques sent and not yet acted, oldest first, one row per period [N m].
        self.pending = np.zeros((self.n, model.nv - 6))
        self._started = False  # a torque was recorded
        self._last_t: float | None = None
        self._contacts: dict[tuple, tuple] = {}
        self._models: dict[float, pin.Model] = {}
        self._sole_frames = dict(sole_frames)
        self._settings = pin.ProximalSettings(1e-12, 1e-10, 1)  # accuracy, mu, iterations
        # Near-equal chunks of whole periods, one per substep (never more substeps than n).
        k = min(params.substeps, self.n)
        chunks = np.array_split(np.arange(self.n), k)
        self._average = np.zeros((k, self.n))  # the mean torque of each substep
        for i, c in enumerate(chunks):
            self._average[i, c] = 1.0 / len(c)
        self._steps = [len(c) * params.period for c in chunks]
        self.time = 0.0  # wall time spent predicting [s]

    def _model(self, h: float) -> pin.Model:
        """The model with the implicit friction of a step h [s] as armature."""
        if h not in self._models:
            model = pin.Model(self.model)
            armature = model.armature.copy()
            armature[6:] += h * self.joint_friction
            model.armature = armature
            self._models[h] = model
        return self._models[h]

    def _constraints(self, h: float, stance: Sequence[str]) -> tuple:
        """Model, data and 6D sole constraints for a step h [s] and a stance (cached)."""
        key = (h, *stance)
        if key not in self._contacts:
            model = self._model(h)
            cmodels = pin.StdVec_RigidConstraintModel()
            cdatas = pin.StdVec_RigidConstraintData()
            for side in stance:
                frame = model.frames[self._sole_frames[side]]
                cm = pin.RigidConstraintModel(
                    pin.ContactType.CONTACT_6D,
                    model,
                    frame.parentJoint,
                    frame.placement,
                    pin.ReferenceFrame.LOCAL,
                )
                cmodels.append(cm)
                cdatas.append(cm.createData())
            data = model.createData()  # one per key: its memory is sized for its constraints
            if len(cmodels):
                pin.initConstraintDynamics(model, data, cmodels, cdatas)
            self._contacts[key] = (model, data, cmodels, cdatas)
        return self._contacts[key]

    def record(self, t: float, tau: np.ndarray) -> None:
        """Hold the torque sent at time t [s]; it acts from t + d on.

        Raises:
            ValueError: ticks are not ``latency.period`` apart (the history would not
                cover the delay).
        """
        if self._last_t is not None:
            gap = t - self._last_t
            if abs(gap - self.params.period) > 1e-6 * self.params.period + 1e-12:
                raise ValueError(
                    f"controller ticks are {gap} s apart, latency.period is "
                    f"{self.params.period} s: set latency.period to the control period"
                )
        self._last_t = t
        if not self._started:  # the plant's delay line starts full of the first torque
            self.pending[:] = tau
            self._started = True
        else:
            self.pending[:-1] = self.pending[1:]
            self.pending[-1] = tau

    def predict(
        self, q: np.ndarray, v: np.ndarray, stance: Sequence[str]
    ) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) at t + d; the measured (q, v) before any torque was sent."""
        if not self._started:
            return q, v
        start = time.perf_counter()
        if self.params.predictor == "kinematic":
            q_pred = pin.integrate(self.model, q, v * self.params.delay)
            self.time += time.perf_counter() - start
            return q_pred, v
        q_pred, v_pred = self.rollout(q, v, self.pending, stance)
        self.time += time.perf_counter() - start
        return q_pred, v_pred

    def rollout(
        self,
        q: np.ndarray,
        v: np.ndarray,
        torques: np.ndarray,
        stance: Sequence[str],
    ) -> tuple[np.ndarray, np.ndarray]:
        """Integrate the model from (q, v) under ``torques`` (n, 12), one per period, soles held.

        Semi-implicit Euler on the manifold over ``substeps`` steps, each of a whole number
        of periods under the mean of its (clipped) torques: v += h a; q = q (+) h v, with
        (M + h D) a = tau - D v - b + J^T lambda and J a + Jdot v = 0 (no swing foot
        touches down within the delay).
        """
        if torques.shape != self.pending.shape:
            raise ValueError(f"torques must have shape {self.pending.shape}, got {torques.shape}")
        clipped = np.minimum(np.maximum(torques, -self._limit), self._limit)  # as the plant
        means = self._average @ clipped
        tau = np.zeros(self.model.nv)
        friction = self.joint_friction
        for h, mean in zip(self._steps, means, strict=True):
            model, data, cmodels, cdatas = self._constraints(h, stance)
            tau[6:] = mean - friction * v[6:]
            if len(cmodels):
                a = pin.constraintDynamics(model, data, q, v, tau, cmodels, cdatas, self._settings)
            else:
                a = pin.aba(model, data, q, v, tau)
            v = v + h * a
            q = pin.integrate(model, q, h * v)
        return q, v
