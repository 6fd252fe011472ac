"""Closed loop: a controller against a plant, with a run log that survives failures.

The controller sees what a real robot's would: (q, v), the time, and contact only through
a named sensor model; it runs at its own rate (every ``control_every`` plant steps, torques
held in between) on its own Pinocchio data.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from hybrid_walk.controller import ControlOutput, WalkingController
from hybrid_walk.log import RunLog
from sim.plant import Plant, PlantFailure

OK, FELL, DIVERGED, FAILED, INTERRUPTED = "ok", "fell", "diverged", "failed", "interrupted"


class ContactSensor(Protocol):
    """Maps the plant's corner forces (8, 3) [N] to what the controller is told (8,) [N]."""

    def __call__(self, corner_force: np.ndarray) -> np.ndarray:
        """Sensed normal forces of the 8 corners."""
        ...


@dataclass(frozen=True)
class IdealForceSensor:
    """Each corner's exact normal force, as the thesis's controller reads ``fE``."""

    def __call__(self, corner_force: np.ndarray) -> np.ndarray:
        """Normal (z) components [N]."""
        return corner_force[:, 2].copy()


@dataclass
class NoisyForceSensor:
    """Normal forces with seeded Gaussian noise [N] and a dead band, clipped at 0."""

    sigma: float = 2.0  # [N]
    dead_band: float = 1.0  # [N]
    seed: int = 0
    _rng: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)

    def __call__(self, corner_force: np.ndarray) -> np.ndarray:
        """Noisy normal components [N]."""
        f = corner_force[:, 2] + self._rng.normal(scale=self.sigma, size=len(corner_force))
        return np.where(f > self.dead_band, f, 0.0)


@dataclass(frozen=True)
class RunParams:
    """Closed-loop settings."""

    duration: float = 40.0  # [s]
    control_every: int = 1  # plant steps per control tick
    log_every: int = 10  # plant steps per log sample
    min_trunk_height: float = 0.30  # below this the robot has fallen [m]
    max_tilt: float = 0.6  # trunk roll or pitch beyond which it has fallen [rad]
    #: Latency of the torques [s], a whole number of plant steps: the plant receives at
    #: step k the torque commanded at step k - delay / dt (the first one before that).
    delay: float = 0.0

    def __post_init__(self) -> None:
        if self.duration <= 0 or self.control_every < 1 or self.log_every < 1:
            raise ValueError(f"invalid run parameters: {self}")
        if not (math.isfinite(self.delay) and self.delay >= 0.0):
            raise ValueError(f"run.delay must be >= 0 s, got {self.delay}")

    def delay_steps(self, dt: float) -> int:
        """The delay in plant steps of ``dt`` [s]; raises unless it is a whole number."""
        n = round(self.delay / dt)
        if abs(n * dt - self.delay) > 1e-9 * max(1.0, self.delay):
            raise ValueError(f"run.delay = {self.delay} s is not a multiple of the step {dt} s")
        return n


class RobotFell(RuntimeError):
    """The trunk went below its height bound or tilted too far."""

    def __init__(self, t: float, reason: str) -> None:
        super().__init__(f"robot fell at t = {t:.3f} s: {reason}")
        self.t = t
        self.reason = reason


@dataclass
class RunResult:
    """The log and how the run ended."""

    log: RunLog
    outcome: str  # OK, FELL, DIVERGED, FAILED or INTERRUPTED
    message: str
    wall_time: float  # [s]

    @property
    def ok(self) -> bool:
        """True if the run reached its duration."""
        return self.outcome == OK


def check_fall(t: float, q: np.ndarray, params: RunParams) -> None:
    """Raise :class:`RobotFell` if the trunk is too low or tilted.

    Raises :class:`sim.plant.PlantFailure` naming the values if the trunk's height or
    orientation is not finite (a NaN compares False with every bound).
    """
    height, x, y, z, w = q[2:7].tolist()  # (Python floats: NumPy scalars' arithmetic is slower)
    if not math.isfinite(height + x + y + z + w):
        raise PlantFailure(
            f"trunk state not finite at t = {t:.4f} s: z {height}, quaternion {q[3:7]}"
        )
    if height < params.min_trunk_height:
        raise RobotFell(t, f"trunk height {height:.3f} m < {params.min_trunk_height} m")
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    if max(abs(roll), abs(pitch)) > params.max_tilt:
        raise RobotFell(t, f"trunk tilt roll {roll:.2f}, pitch {pitch:.2f} rad")


def run(
    controller: WalkingController,
    plant: Plant,
    params: RunParams = RunParams(),
    sensor: ContactSensor | None = None,
    progress: Callable[[float, ControlOutput], None] | None = None,
    meta: dict[str, Any] | None = None,
) -> RunResult:
    """Run the closed loop for ``params.duration``; failures end the run, not the log.

    A fall, a diverged simulation, a controller error or Ctrl-C stops the loop; the result
    then holds every sample logged so far, the outcome and the message naming time and cause.
    """
    sensor = IdealForceSensor() if sensor is None else sensor
    log = RunLog(list(controller.model.model.names)[2:])
    log.meta.update(meta or {})
    log.meta["run"] = asdict(params)
    steps = int(round(params.duration / plant.dt))
    delay = params.delay_steps(plant.dt)
    #: Torques on their way to the plant, oldest first (run.delay); None: no latency.
    fifo: deque[np.ndarray] | None = deque(maxlen=delay + 1) if delay else None
    out: ControlOutput | None = None
    outcome, message = OK, f"ran {params.duration} s"
    # Steps in which each joint's torque was clipped: since the last sample, and in all.
    clipped, clipped_all = np.zeros(12, dtype=int), np.zeros(12, dtype=int)
    start = time.perf_counter()
    try:
        for k in range(steps):
            t, q, v = plant.t, plant.q, plant.v
            if k % params.control_every == 0:
                out = controller.compute(t, q, v, sensor(plant.corner_force))
            assert out is not None
            if k % params.log_every == 0:
                _log_sample(log, plant, out, controller, clipped)
                clipped_all += clipped
                clipped[:] = 0
            if fifo is None:
                plant.step(out.tau)
            else:
                if not fifo:
                    fifo.extend([out.tau] * delay)
                fifo.append(out.tau)
                plant.step(fifo[0])
            saturated = getattr(plant, "saturated", None)
            if saturated is not None:
                np.add(clipped, saturated, out=clipped)
            check_fall(plant.t, plant.q, params)
            if progress is not None and k % 200 == 0:
                progress(plant.t, out)
    except RobotFell as exc:
        outcome, message = FELL, str(exc)
    except KeyboardInterrupt:  # Ctrl-C keeps what was computed
        outcome, message = INTERRUPTED, f"interrupted at t = {plant.t:.4f} s"
    except PlantFailure as exc:  # the plant cannot go on
        outcome, message = DIVERGED, f"{type(exc).__name__} at t = {plant.t:.4f} s: {exc}"
    except Exception as exc:  # noqa: BLE001 - every failure ends the run with its log
        outcome, message = FAILED, f"{type(exc).__name__} at t = {plant.t:.4f} s: {exc}"
    wall = time.perf_counter() - start
    clipped_all += clipped
    log.meta.update(outcome=outcome, message=message, wall_time=wall, sim_time=plant.t)
    log.meta["saturated_steps"] = dict(zip(log.joint_names, clipped_all.tolist(), strict=True))
    log.meta["plant_steps"] = int(round(plant.t / plant.dt))
    return RunResult(log, outcome, message, wall)


def _log_sample(
    log: RunLog,
    plant: Plant,
    out: ControlOutput,
    controller: WalkingController,
    saturated: np.ndarray,
) -> None:
    log.append(
        saturated=saturated,
        t=plant.t,
        q=plant.q,
        v=plant.v,
        tau=out.tau,
        trunk_ref=out.target.position,
        trunk_ref_vel=out.target.velocity,
        trunk_ref_rpy=pin.rpy.matrixToRpy(out.target.rotation),
        corner_force=plant.corner_force,
        corner_contact=plant.corner_contact,
        phase=int(out.phase),
        qp_status=out.qp_status,
        qp_solve_time=out.qp_solve_time,
        swing_gravity=out.swing_gravity,
        sole_pos=controller.model.sole_in_world,
    )
