"""Command line: ``hybrid-walk run | replay | plot | sweep | survival``.

Exit codes: 0 the run reached its duration; 1 bad usage or input; 3 the robot fell;
4 the simulation diverged; 5 the controller failed; 130 interrupted (Ctrl-C). A run that
ends early still writes its log, replay and figures, and says when and why on stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

import numpy as np

from hybrid_walk import study_cli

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
    study_cli.add_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hybrid-walk`` console script."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "run":
            return _run(args)
        if args.command == "replay":
            return _replay(args)
        if args.command == "sweep":
            return study_cli.run_sweep(args)
        if args.command == "survival":
            return study_cli.run_survival(args)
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
    figures = _FigureWriter()
    try:
        result = chosen.execute(progress=None if args.quiet else _progress(chosen.run.duration))
        _write_outputs(result, chosen, out, not args.no_replay, figures)
    finally:
        figures.close()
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


class _FigureWriter:
    """The figures, drawn by other processes on the cores the loop leaves idle.

    The closed loop is one thread: with two cores, one more process starts before the
    run, so that its imports (matplotlib) overlap the loop and its drawing the rest of
    the outputs (log, walk figures, replay page); with four or more, two, each drawing
    half of the figures. On one core they would take their CPU time from the loop
    itself: the figures are drawn in this process after it.
    """

    def __init__(self) -> None:
        import multiprocessing
        import os
        from concurrent.futures import ProcessPoolExecutor

        self._pool: Any = None
        cores = os.cpu_count() or 1
        self.parts = 2 if cores >= 4 else 1
        if cores < 2:
            return
        try:
            context = multiprocessing.get_context("forkserver")
            self._pool = ProcessPoolExecutor(self.parts, context, initializer=_import_figures)
            for _ in range(self.parts):
                self._pool.submit(int)  # start them now
        except (OSError, ValueError, RuntimeError):
            self._pool = None

    def submit(self, fn: Any, *args: Any) -> Any:
        """Start ``fn(*args)`` in another process; returns a callable that waits for it.

        It runs ``fn`` in this process if the others failed (an error of ``fn`` itself
        raises from the callable as it would here).
        """
        future = None
        if self._pool is not None:
            try:
                future = self._pool.submit(fn, *args)
            except RuntimeError:  # a broken or shut-down pool
                future = None

        def wait() -> Any:
            if future is not None:
                try:
                    return future.result()
                except BrokenProcessPool:
                    pass
            return fn(*args)

        return wait

    def close(self) -> None:
        """Stop the other processes."""
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)


def _import_figures() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is for the run, not its figures
    import hybrid_walk.metrics  # noqa: F401 - imported while the run goes on
    import viz.plots  # noqa: F401


def _walk_figures(log_path: Path, path: Path, direction: float) -> dict[str, Any]:
    """The walk figures of a saved log, written as JSON at ``path``; returns them."""
    from hybrid_walk.log import RunLog
    from hybrid_walk.metrics import walk_figures

    measured = walk_figures(RunLog.load(log_path), direction).as_dict()
    path.write_text(json.dumps(measured, indent=1, default=_num))
    return measured


def _write_figures(log_path: Path, out: Path, part: int = 0, parts: int = 1) -> Path:
    """Figures ``part``, ``part + parts`` ... of :data:`viz.plots.FIGURES` of a saved log."""
    from hybrid_walk.log import RunLog
    from viz.plots import FIGURES, write_figures

    write_figures(RunLog.load(log_path), out, list(FIGURES)[part::parts])
    return out


def _write_outputs(result, chosen, out: Path, replay: bool, figures: _FigureWriter) -> None:  # noqa: ANN001
    log_path = result.log.save(out / "log.npz")
    measured = figures.submit(_walk_figures, log_path, out / "figures.json", chosen.direction)
    drawn = [
        figures.submit(_write_figures, log_path, out / "figures", k, figures.parts)
        for k in range(figures.parts)
    ]
    written = [log_path, out / "figures.json"]
    if replay and len(result.log):
        from viz.replay import write_html

        written.append(write_html(result.log, out / "replay.html"))
    walk = measured()
    if any(walk["saturated_steps"].values()):  # a walk that clips its torques says so
        clipped = ", ".join(
            f"{name} {n} ({100 * walk['saturated_fraction'][name]:.2f} %)"
            for name, n in walk["saturated_steps"].items()
            if n
        )
        print(f"torques clipped at the effort limits, plant steps: {clipped}", file=sys.stderr)
    for wait in drawn:
        written.append(wait())
    for path in dict.fromkeys(written):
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
