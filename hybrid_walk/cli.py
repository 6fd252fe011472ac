"""Command line: ``hybrid-walk run | replay | plot``.

Exit codes: 0 the run reached its duration; 1 bad usage or input; 3 the robot fell;
4 the simulation diverged; 5 the controller failed; 130 interrupted (Ctrl-C). A run that
ends early still writes its log, replay and figures, and says when and why on stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

EXIT = {"ok": 0, "usage": 1, "fell": 3, "diverged": 4, "failed": 5, "interrupted": 130}


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hybrid-walk", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scenario; writes log, replay page and figures")
    run.add_argument("scenario", nargs="?", help="scenario name (see --list)")
    run.add_argument("--list", action="store_true", help="list the scenarios and exit")
    run.add_argument("--duration", type=float, help="simulated time [s]")
    run.add_argument("--out", type=Path, help="output directory (default runs/SCENARIO)")
    run.add_argument("--solver", help="QP solver (qpsolvers name), default clarabel")
    run.add_argument(
        "--plant", choices=("sim", "mujoco"), help="plant to run on (default sim; mujoco: extra)"
    )
    run.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="set a parameter"
    )
    run.add_argument("--log-every", type=int, help="plant steps per log sample")
    run.add_argument("--no-replay", action="store_true", help="skip the replay page")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    replay = sub.add_parser("replay", help="replay a log in Meshcat")
    replay.add_argument("log", type=Path)
    replay.add_argument("--html", type=Path, help="write a self-contained page instead")
    plot = sub.add_parser("plot", help="write the figures of a log")
    plot.add_argument("log", type=Path)
    plot.add_argument("--out", type=Path, required=True)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hybrid-walk`` console script."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "run":
            return _run(args)
        if args.command == "replay":
            return _replay(args)
        return _plot(args)
    except (KeyError, ValueError, FileNotFoundError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"hybrid-walk: error: {message}", file=sys.stderr)
        return EXIT["usage"]


def _overrides(args: argparse.Namespace) -> dict[str, str]:
    overrides: dict[str, str] = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--set takes KEY=VALUE, got '{item}'")
        overrides[key.strip()] = value.strip()
    if args.duration is not None:
        overrides["run.duration"] = str(args.duration)
    if args.solver is not None:
        overrides["controller.qp.solver"] = args.solver
    if args.log_every is not None:
        overrides["run.log_every"] = str(args.log_every)
    if args.plant is not None:
        overrides["plant"] = args.plant
    return overrides


def _run(args: argparse.Namespace) -> int:
    from hybrid_walk.scenarios import SCENARIOS, scenario, with_overrides

    if args.list:
        for name, s in SCENARIOS.items():
            print(f"{name:16s} {s.description}")
        return EXIT["ok"]
    if not args.scenario:
        raise ValueError("run needs a SCENARIO (or --list)")
    chosen = with_overrides(scenario(args.scenario), _overrides(args))
    out = args.out or Path("runs") / chosen.name
    out.mkdir(parents=True, exist_ok=True)
    result = chosen.execute(progress=None if args.quiet else _progress(chosen.run.duration))
    _write_outputs(result, chosen, out, replay=not args.no_replay)
    summary = f"{result.outcome}: {result.message} (wall {result.wall_time:.1f} s)"
    print(summary, file=sys.stderr if result.outcome != "ok" else sys.stdout)
    return EXIT.get(result.outcome, EXIT["failed"])


def _progress(duration: float):  # noqa: ANN202 - a closure over tqdm
    from tqdm import tqdm

    bar = tqdm(total=duration, unit="s", bar_format="{l_bar}{bar}| {n:.2f}/{total:.1f} s {postfix}")
    start = time.perf_counter()

    def update(t: float, out: Any) -> None:
        bar.n = min(t, duration)
        rtf = t / max(time.perf_counter() - start, 1e-9)
        bar.set_postfix_str(f"RTF {rtf:.2f} phase {out.phase.name.lower()}")

    return update


def _write_outputs(result, chosen, out: Path, replay: bool) -> None:  # noqa: ANN001
    from hybrid_walk.metrics import walk_figures
    from viz import write_figures, write_html

    log_path = result.log.save(out / "log.npz")
    figures = walk_figures(result.log, chosen.direction)
    (out / "figures.json").write_text(json.dumps(figures.as_dict(), indent=1, default=_num))
    if figures.saturated:  # a walk that clips its torques says so
        clipped = ", ".join(
            f"{name} {n} ({100 * figures.saturated_fraction[name]:.2f} %)"
            for name, n in figures.saturated_steps.items()
            if n
        )
        print(f"torques clipped at the effort limits, plant steps: {clipped}", file=sys.stderr)
    write_figures(result.log, out / "figures")
    written = [log_path, out / "figures.json", out / "figures"]
    if replay and len(result.log):
        written.append(write_html(result.log, out / "replay.html"))
    for path in written:
        print(f"wrote {path}")


def _num(x: object) -> object:
    return x.item() if isinstance(x, np.generic) else str(x)


def _replay(args: argparse.Namespace) -> int:
    from hybrid_walk.log import RunLog
    from viz import replay, write_html

    log = RunLog.load(args.log)
    if args.html:
        print(f"wrote {write_html(log, args.html)}")
        return EXIT["ok"]
    url = replay(log)
    print(f"Meshcat replay at {url} (Ctrl-C to stop)")
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        return EXIT["ok"]


def _plot(args: argparse.Namespace) -> int:
    from hybrid_walk.log import RunLog
    from viz import write_figures

    paths = write_figures(RunLog.load(args.log), args.out)
    for path in paths.values() if isinstance(paths, dict) else paths:
        print(f"wrote {path}")
    return EXIT["ok"]


if __name__ == "__main__":
    sys.exit(main())
