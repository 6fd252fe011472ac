"""Run a short forward walk, save its log, read it back and print what it holds.

python examples/walk_and_read_log.py [--duration 6]
"""

import argparse

import numpy as np

from hybrid_walk.log import RunLog
from hybrid_walk.metrics import walk_figures
from hybrid_walk.scenarios import scenario, with_overrides

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--duration", type=float, default=6.0)
args = parser.parse_args()

result = with_overrides(scenario("forward"), {"run.duration": str(args.duration)}).execute()
path = result.log.save("forward.npz")
log = RunLog.load(path)  # or numpy.load(path)
print(f"{result.outcome}: {result.message}; {len(log)} samples in {path}")
print("keys:", ", ".join(["t", "q", "v", "tau", "corner_force", "phase", "..."]))
t, q = log["t"], log["q"]
print(f"trunk travelled {q[-1, 0] - q[0, 0]:.3f} m in {t[-1]:.1f} s")
knee = log.joint_names.index("r_knee")
print(f"right knee angle from {q[0, 7 + knee]:.3f} to {q[-1, 7 + knee]:.3f} rad")
f = walk_figures(log)
for step in f.steps:
    print(
        f"  {step.side} swing at {step.start:5.2f} s: apex {100 * step.apex:.1f} cm, "
        f"landed at x = {step.land_x:.3f} m"
    )
print(f"largest tau {np.abs(log['tau']).max():.1f} N m")
