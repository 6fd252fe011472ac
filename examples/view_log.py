"""Figures and replay of a run log (``.npz``).

python examples/view_log.py run.npz out/           # out/figures/*.png, out/replay.html
python examples/view_log.py run.npz out/ --live    # also a live Meshcat viewer
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hybrid_walk.log import RunLog
from viz import DEFAULT_FPS, replay, write_figures, write_html


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("log", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--fps", type=float, default=DEFAULT_FPS)
    parser.add_argument("--live", action="store_true", help="serve a live viewer until Enter")
    args = parser.parse_args()
    log = RunLog.load(args.log)
    for name, path in write_figures(log, args.out / "figures").items():
        print(f"{name}: {path}")
    page = write_html(log, args.out / "replay.html", fps=args.fps)
    print(f"replay page: {page} ({page.stat().st_size / 1e6:.1f} MB)")
    if args.live:
        replay(log, fps=args.fps)
        input("press Enter to stop the viewer\n")


if __name__ == "__main__":
    main()
