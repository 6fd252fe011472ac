"""Write a new swing law and plug it into the controller.

A swing law is any callable (model, state) -> (tau (6,), virtual gravity (3,)). This one
keeps the thesis's hybrid law and adds a lift bump: an upward force at the sole, J^T f,
over the first 0.4 s of each swing, instead of a larger virtual gravity.

    python examples/custom_swing_law.py [--duration 6]
"""

import argparse
import dataclasses

import numpy as np

from hybrid_walk.metrics import walk_figures
from hybrid_walk.model import RobotModel
from hybrid_walk.scenarios import scenario, with_overrides
from hybrid_walk.swing import SIDE_INDEX, HybridSwing, SwingState


@dataclasses.dataclass(frozen=True)
class LiftBumpSwing:
    """HybridSwing with g_z = g, plus a half-sine upward force on the swing sole."""

    base: HybridSwing
    force: float = 40.0  # peak upward force [N]
    duration: float = 0.4  # [s]

    def __call__(self, model: RobotModel, state: SwingState) -> tuple[np.ndarray, np.ndarray]:
        tau, g = self.base(model, state)
        s = (state.t - state.swing_start) / self.duration
        if 0.0 <= s <= 1.0:
            k = SIDE_INDEX[state.side]
            J_lin = model.J_soles[6 * k : 6 * k + 3][:, model.leg_v_indices(state.side)]
            tau = tau + J_lin.T @ np.array([0.0, 0.0, self.force * np.sin(np.pi * s)])
        return tau, g


parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--duration", type=float, default=6.0)
args = parser.parse_args()

walk = with_overrides(scenario("forward"), {"run.duration": str(args.duration)})
hybrid = dataclasses.replace(walk.swing, gz_high=9.80621)  # no extra lift from g_z
custom = dataclasses.replace(walk, name="lift-bump", swing=LiftBumpSwing(hybrid))
result = custom.execute()
f = walk_figures(result.log)
print(
    f"{result.outcome}: {f.touchdowns} touchdowns, apexes "
    + ", ".join(f"{100 * s.apex:.1f} cm" for s in f.steps)
)
