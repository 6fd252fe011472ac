"""The main command's overhead: ``hybrid-walk run SCENARIO`` against its closed loop.

Runs the command once in a fresh interpreter (``--quiet``), reads the loop's wall time from
the log it wrote, and prints the rest (start-up and outputs) beside it; then, in fresh
interpreters and in this one, the parts: imports, log, figures (the five PNGs), replay page.

    python benchmarks/overhead.py [--scenario forward] [--duration 40] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

IMPORTS = (
    "import time; s = time.perf_counter(); import hybrid_walk.cli, hybrid_walk.scenarios; "
    "a = time.perf_counter(); import hybrid_walk.metrics, viz; b = time.perf_counter(); "
    "print(a - s, b - a)"
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="forward")
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    from hybrid_walk.log import RunLog

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        command = [sys.executable, "-m", "hybrid_walk.cli", "run", args.scenario, "--quiet"]
        command += ["--duration", str(args.duration), "--out", str(out)]
        start = time.perf_counter()
        subprocess.run(command, check=False, capture_output=True)
        total = time.perf_counter() - start
        log = RunLog.load(out / "log.npz")
        loop = float(log.meta["wall_time"])
        done = subprocess.run([sys.executable, "-c", IMPORTS], capture_output=True, text=True)
        run_imports, output_imports = (float(x) for x in done.stdout.split())
        parts = {"imports (cli, scenarios)": run_imports, "imports (metrics, viz)": output_imports}
        from hybrid_walk.metrics import walk_figures
        from viz import write_figures, write_html

        for name, call in (
            ("log save", lambda: log.save(Path(tmp) / "again" / "log.npz")),
            ("walk figures", lambda: walk_figures(log)),
            ("five figures", lambda: write_figures(log, Path(tmp) / "again" / "figures")),
            ("replay page", lambda: write_html(log, Path(tmp) / "again" / "replay.html")),
        ):
            start = time.perf_counter()
            call()
            parts[name] = time.perf_counter() - start
    overhead = total - loop
    print(f"hybrid-walk run {args.scenario} --duration {args.duration:g}")
    print(f"{'command, wall':28s} {total:7.2f} s")
    print(f"{'closed loop':28s} {loop:7.2f} s")
    print(f"{'rest (start-up, outputs)':28s} {overhead:7.2f} s  ({100 * overhead / loop:.1f} %)")
    print("parts (fresh interpreter for imports; outputs in this one, warm):")
    for name, value in parts.items():
        print(f"  {name:26s} {value:7.2f} s")
    if args.json:
        figures = {"total": total, "loop": loop, "overhead": overhead, **parts}
        args.json.write_text(json.dumps(figures, indent=1))


if __name__ == "__main__":
    main()
