"""Impact figures that converge: the walks at plant steps of 0.5, 0.25 and 0.125 ms.

For ``forward``, ``backward`` and ``forward-stiff``, the controller at its 2 kHz throughout
(``run.control_every`` = 0.5 ms / dt) and every plant step logged, prints per walk and
plant step the mean over touchdowns of each impact figure of :mod:`hybrid_walk.metrics`
(raw peak force and rate in the first 30 ms, the sole's landing speed (down) and speed,
the normal-force impulse over 10 and 30 ms, the peak of the force low-passed at 50 Hz, and
at 20 Hz),
then each figure's spread over the steps, (max - min) / mean in %, and how far the trunk
paths are apart (max over the common samples of |trunk position - the 0.125 ms run's|).

    python benchmarks/impacts.py [--duration 40] [--json impacts.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hybrid_walk.metrics import (
    IMPACT_FIGURES,
    IMPULSE_WINDOWS,
    foot_normal_force,
    lowpass,
    walk_figures,
)
from hybrid_walk.scenarios import scenario, with_overrides

WALKS = ("forward", "backward", "forward-stiff")
STEPS = (5e-4, 2.5e-4, 1.25e-4)  # plant steps [s]
CONTROL_PERIOD = 5e-4  # the controller's [s]
#: (figure, column head, scale to the printed unit)
COLUMNS = [
    ("peak_force", "peak N", 1.0),
    ("peak_rate", "kN/s", 1e-3),
    ("landing_speed", "v_z m/s", 1.0),
    ("sole_speed", "|v| m/s", 1.0),
    ("impulse_10ms", "J10 N s", 1.0),
    ("impulse_30ms", "J30 N s", 1.0),
    ("peak_force_lp", "F50 N", 1.0),
    ("peak_force_lp20", "F20 N", 1.0),
]
assert {c[0] for c in COLUMNS} == set(IMPACT_FIGURES) | {"peak_force_lp20"}
#: The extra column: the same low-passed peak at a 20 Hz bandwidth (how much the 50 Hz
#: figure owes to its bandwidth).
EXTRA_HZ = 20.0


def measure(name: str, dt: float, duration: float) -> dict:
    """One walk at plant step ``dt``: its impact figures and trunk path (every 0.5 ms)."""
    every = int(round(CONTROL_PERIOD / dt))
    s = with_overrides(
        scenario(name),
        {
            "sim.dt": repr(dt),
            "run.duration": str(duration),
            "run.control_every": str(every),
            "run.log_every": "1",
        },
    )
    result = s.execute()
    log = result.log
    f = walk_figures(log, s.direction)
    t, peaks = log["t"], []
    smooth = {side: lowpass(t, foot_normal_force(log, side), EXTRA_HZ) for side in ("r", "l")}
    for st in f.steps:
        if st.contact is not None and st.touchdown is not None:
            c = int(np.searchsorted(t, st.contact))
            e = int(np.searchsorted(t, st.contact + IMPULSE_WINDOWS[-1], side="right"))
            peaks.append(float(smooth[st.side][c:e].max()))
    f.impacts["peak_force_lp20"] = float(np.mean(peaks)) if peaks else 0.0
    return {
        "walk": name,
        "dt": dt,
        "outcome": result.outcome,
        "message": result.message,
        "touchdowns": f.touchdowns,
        "clean_steps": f.clean_steps,
        "saturated_steps": sum(f.saturated_steps.values()),
        "impacts": f.impacts,
        "trunk": log["q"][::every, 0:3].tolist(),
    }


def spread(values: list[float]) -> float:
    """(max - min) / |mean| [%]."""
    mean = float(np.mean(values))
    return 100.0 * (max(values) - min(values)) / abs(mean) if mean else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    heads = " ".join(f"{h:>8s}" for _, h, _ in COLUMNS)
    print(f"{'walk':14s} {'dt ms':>6s} {'outcome':8s} {'TD':>3s} {'sat':>4s} {heads}")
    rows, table = [], {}
    for name in WALKS:
        runs = []
        for dt in STEPS:
            r = measure(name, dt, args.duration)
            runs.append(r)
            cells = " ".join(f"{r['impacts'][key] * k:8.3f}" for key, _, k in COLUMNS)
            print(
                f"{name:14s} {dt * 1e3:6.3f} {r['outcome']:8s} {r['touchdowns']:3d} "
                f"{r['saturated_steps']:4d} {cells}",
                flush=True,
            )
            if r["outcome"] != "ok":
                print(f"{'':14s} {r['message']}")
        spreads = {key: spread([r["impacts"][key] for r in runs]) for key, _, _ in COLUMNS}
        finest = np.array(runs[-1]["trunk"])
        apart = 0.0
        for r in runs[:-1]:
            path = np.array(r["trunk"])
            n = min(len(path), len(finest))
            apart = max(apart, float(np.max(np.linalg.norm(path[:n] - finest[:n], axis=1))))
        cells = " ".join(f"{spreads[key]:7.1f}%" for key, _, _ in COLUMNS)
        print(f"{name:14s} {'spread':>6s} {'':8s} {'':3s} {'':4s} {cells}")
        print(f"{'':14s} trunk paths within {apart * 1e3:.2f} mm of the 0.125 ms run's")
        table[name] = {"spread_percent": spreads, "trunk_apart": apart}
        for r in runs:
            r.pop("trunk")
        rows += runs
    if args.json:
        args.json.write_text(json.dumps({"runs": rows, "spreads": table}, indent=1))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
