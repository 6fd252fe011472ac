"""Change the selection matrix of the hybrid swing law and compare the landings.

The thesis's S = diag(0.3, 1, 0, 0.6, 0.3, 1) leaves z to virtual gravity; S = I is the
stiff, position-controlled baseline. Prints, per touchdown, the peak normal force and its
peak rate within 30 ms of the first contact, and the sole's speed at that contact.

    python examples/compare_selection.py [--duration 8]
"""

import argparse
import dataclasses

from hybrid_walk.metrics import walk_figures
from hybrid_walk.scenarios import scenario, with_overrides

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--duration", type=float, default=8.0)
args = parser.parse_args()

base = with_overrides(
    scenario("forward"), {"run.duration": str(args.duration), "run.log_every": "1"}
)
variants = {
    "thesis S": base,
    "z half stiff": dataclasses.replace(
        base, swing=dataclasses.replace(base.swing, selection=(0.3, 1, 0.5, 0.6, 0.3, 1))
    ),
    "stiff (S = I)": with_overrides(
        scenario("forward-stiff"), {"run.duration": str(args.duration), "run.log_every": "1"}
    ),
}
for name, s in variants.items():
    result = s.execute()
    f = walk_figures(result.log)
    landed = [st for st in f.steps if st.touchdown is not None]
    peaks = ", ".join(
        f"{st.peak_force:.0f} N, {st.peak_rate / 1e3:.0f} kN/s, {st.landing_speed:.2f} m/s"
        for st in landed
    )
    print(f"{name:14s} {result.outcome:5s} {f.touchdowns} touchdowns: {peaks}")
