"""Command line of the studies: ``hybrid-walk sweep`` and ``hybrid-walk survival``.

Light at import (the parsers only); :mod:`hybrid_walk.studies` comes with the command.
A study file (TOML, ``--study``) holds the same settings as the options, which extend or
override it::

    scenario = "forward"
    out = "runs/pushes"
    duration = 8.0              # run.duration of every run [s]
    workers = 2                 # or scheduler = "tcp://HOST:8786"
    map = ["push.impulse", "push.direction"]
    samples = 0                 # Latin hypercube samples of [range]
    seed = 0
    [grid]
    "push.impulse" = [10, 20, 30]
    "push.direction" = [0, 90, 180, 270]
    [range]
    "mismatch.trunk_mass" = [0.8, 1.2]
    [set]
    "push.phase" = "double"
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path
from typing import Any


def add_commands(sub: Any) -> None:
    """Add ``sweep`` and ``survival`` to the ``hybrid-walk`` subcommands."""
    sweep = sub.add_parser("sweep", help="many runs over a grid or Latin hypercube -> CSV")
    sweep.add_argument("scenario", nargs="?", help="scenario name (or in --study)")
    sweep.add_argument("--study", type=Path, help="TOML study file (options extend it)")
    sweep.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,...")
    sweep.add_argument("--samples", type=int, help="Latin hypercube samples of the --range")
    sweep.add_argument("--range", action="append", default=[], metavar="KEY=LO:HI")
    sweep.add_argument("--seed", type=int, help="seed of the Latin hypercube (0)")
    sweep.add_argument("--map", metavar="KEY1,KEY2", help="draw the outcome over two keys")
    sweep.add_argument("--keep-logs", action="store_true", help="keep each run's log")
    _common(sweep)
    surv = sub.add_parser("survival", help="largest survived push per direction and phase")
    surv.add_argument("scenario", help="scenario name")
    surv.add_argument("--directions", type=int, default=4, help="directions from 0 deg (4)")
    surv.add_argument("--phases", default="single,double", help="single,double")
    surv.add_argument("--max-impulse", type=float, default=80.0, help="[N s] (80)")
    surv.add_argument("--tolerance", type=float, default=2.5, help="bisection's end [N s]")
    surv.add_argument(
        "--horizon", type=float, default=4.0, help="walk this long after the push [s] (4)"
    )
    surv.add_argument("--stance", default="left", help="single support's stance (left)")
    surv.add_argument("--step", type=int, default=1, help="which support of the phase (1)")
    _common(surv)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--duration", type=float, help="run.duration of every run [s]")
    p.add_argument("--workers", type=int, help="local worker processes (core count)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler, tcp://HOST:PORT")
    p.add_argument("--out", type=Path, help="output directory")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _pairs(items: list[str], option: str) -> dict[str, str]:
    found = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"{option} takes KEY=VALUE, got '{item}'")
        found[key.strip()] = value.strip()
    return found


def _study_file(path: Path | None) -> dict[str, Any]:
    if path is None:
        return {}
    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib
    if not path.is_file():
        raise FileNotFoundError(f"study file not found: {path}")
    with path.open("rb") as f:
        try:
            return tomllib.load(f)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{path}: {exc}") from exc


def run_sweep(args: argparse.Namespace) -> int:
    """``hybrid-walk sweep``."""
    study = _study_file(args.study)
    name = args.scenario or study.get("scenario")
    out = args.out or (Path(study["out"]) if "out" in study else None)
    if not name or out is None:
        raise ValueError("sweep needs a SCENARIO and --out DIR (or both in --study)")
    grid = {k: list(v) if isinstance(v, list) else [v] for k, v in study.get("grid", {}).items()}
    for key, values in _pairs(args.grid, "--grid").items():
        grid[key] = [v for v in values.split(",") if v.strip()]
    ranges = {k: (float(v[0]), float(v[1])) for k, v in study.get("range", {}).items()}
    for key, text in _pairs(args.range, "--range").items():
        lo, sep, hi = text.partition(":")
        if not sep:
            raise ValueError(f"--range takes KEY=LO:HI, got '{key}={text}'")
        ranges[key] = (float(lo), float(hi))
    fixed = dict(study.get("set", {}))
    fixed.update(_pairs(args.set, "--set"))
    duration = args.duration if args.duration is not None else study.get("duration")
    if duration is not None:
        fixed["run.duration"] = duration
    samples = args.samples if args.samples is not None else int(study.get("samples", 0))
    if ranges and not samples:
        raise ValueError("--range needs --samples N")
    seed = args.seed if args.seed is not None else int(study.get("seed", 0))
    map_keys = args.map.split(",") if args.map else study.get("map")
    if map_keys is not None and len(map_keys) != 2:
        raise ValueError(f"--map takes two keys KEY1,KEY2, got {map_keys}")
    if map_keys is not None and not set(map_keys) <= set(grid) | set(ranges):
        raise ValueError(f"--map keys must be swept keys ({', '.join([*grid, *ranges])})")
    from hybrid_walk import studies

    pool = _executor(args, study)
    print(f"sweep {name} on {pool}", file=sys.stderr)
    try:
        result = studies.sweep(
            name, out, grid, ranges, samples, seed, fixed, pool,
            keep_logs=args.keep_logs or bool(study.get("keep_logs", False)),
            progress=not args.quiet,
        )  # fmt: skip
    finally:
        pool.close()
    outcomes: dict[str, int] = {}
    for row in result.rows:
        outcomes[row["outcome"]] = outcomes.get(row["outcome"], 0) + 1
    print(f"{len(result.rows)} runs: " + ", ".join(f"{n} {k}" for k, n in outcomes.items()))
    print(f"wrote {result.path}")
    if map_keys is not None:
        from viz.studies import write_map

        print(f"wrote {write_map(result.rows, map_keys[0], map_keys[1], Path(out) / 'map.png')}")
    return 0


def run_survival(args: argparse.Namespace) -> int:
    """``hybrid-walk survival``."""
    if args.out is None:
        raise ValueError("survival needs --out DIR")
    if args.directions < 1:
        raise ValueError(f"--directions must be >= 1, got {args.directions}")
    phases = [p.strip() for p in args.phases.split(",") if p.strip()]
    directions = [360.0 * k / args.directions for k in range(args.directions)]
    fixed: dict[str, Any] = _pairs(args.set, "--set")
    if args.duration is not None:
        raise ValueError("survival sets run.duration itself (push time + --horizon)")
    from hybrid_walk import studies
    from viz.studies import write_survival

    pool = _executor(args, {})
    print(f"survival {args.scenario} on {pool}", file=sys.stderr)
    try:
        rows = studies.survival(
            args.scenario, args.out, directions, phases, args.max_impulse, args.tolerance,
            args.horizon, args.stance, args.step, fixed, pool, progress=not args.quiet,
        )  # fmt: skip
    finally:
        pool.close()
    writer = csv.writer(sys.stdout, delimiter="\t", lineterminator="\n")
    writer.writerow(studies.SURVIVAL_COLUMNS)
    for row in rows:
        writer.writerow([row[c] for c in studies.SURVIVAL_COLUMNS])
    title = f"{args.scenario}: largest survived {fixed.get('push.duration', 0.1)} s push [N s]"
    if "single" in phases:
        title += f", single support: {args.stance} stance"
    print(f"wrote {Path(args.out) / 'survival.csv'}")
    print(f"wrote {write_survival(rows, Path(args.out) / 'survival.png', title)}")
    return 0


def _executor(args: argparse.Namespace, study: dict[str, Any]) -> Any:
    from hybrid_walk.studies import executor

    workers = args.workers if args.workers is not None else study.get("workers")
    return executor(workers, args.scheduler or study.get("scheduler"))
