"""Studies: the same rows whatever runs them, resumed sweeps, failing runs, bisection.

The executor test starts its own Dask scheduler and two worker processes on 127.0.0.1
(``distributed.LocalCluster(processes=True)``) beside local worker pools of one and two.
"""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hybrid_walk import studies
from hybrid_walk.scenarios import scenario
from hybrid_walk.studies import (
    ERROR,
    InlineExecutor,
    LocalExecutor,
    RunSpec,
    grid_points,
    latin_hypercube,
    run_key,
    sweep,
)

#: Four short runs: a push of two sizes in two directions at 0.2 s, 0.5 s walks.
GRID = {"push.impulse": [0, 30], "push.direction": [0, 90]}
FIXED = {"push.time": 0.2, "run.duration": 0.5}


def rows_without_wall_time(path: Path) -> list[dict[str, str]]:
    """The CSV's rows as text, wall time (which differs between runs) left out."""
    with path.open(newline="") as f:
        return [{k: v for k, v in row.items() if k != "wall_time"} for row in csv.DictReader(f)]


def _worker_settings(dask_worker) -> tuple[str | None, bool, dict[str, float]]:
    """What a Dask worker runs with: its trim threshold, profiler, periodic wake-ups [ms]."""
    import os

    import dask

    wakeups = {
        name: dask_worker.periodic_callbacks[name].callback_time
        for name in ("tick", "memory_monitor", "monitor")
    }
    return (
        os.environ.get("MALLOC_TRIM_THRESHOLD_"),
        dask.config.get("distributed.worker.profile.enabled"),
        wakeups,
    )


def test_dask_worker_settings_file_matches_the_module() -> None:
    """examples/dask-study.yaml (for ``dask worker``) holds DASK_STUDY_CONFIG's settings."""
    yaml = pytest.importorskip("yaml")  # Dask's own dependency

    text = (Path(__file__).parents[1] / "examples" / "dask-study.yaml").read_text()
    flat = dict(_flatten(yaml.safe_load(text)))
    assert flat == studies.DASK_STUDY_CONFIG


def _flatten(tree: dict, prefix: str = ""):
    for key, value in tree.items():
        if isinstance(value, dict):
            yield from _flatten(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def test_rows_are_identical_on_one_two_workers_and_dask(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    results = {}
    for name, make in (
        ("one", lambda: LocalExecutor(1)),
        ("two", lambda: LocalExecutor(2)),
    ):
        pool = make()
        try:
            sweep("forward", tmp_path / name, GRID, fixed=FIXED, pool=pool, progress=False)
        finally:
            pool.close()
        results[name] = rows_without_wall_time(tmp_path / name / "results.csv")
    import dask

    with dask.config.set(studies.DASK_STUDY_CONFIG):  # the workers' settings reach them
        cluster = distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        )
    try:
        pool = studies.executor(scheduler=cluster.scheduler_address)
        try:
            seen = pool.client.run(_worker_settings)
            wakeups = {"tick": 1000, "memory_monitor": 1000, "monitor": 2000}
            assert list(seen.values()) == [(None, False, wakeups)] * 2
            sweep("forward", tmp_path / "dask", GRID, fixed=FIXED, pool=pool, progress=False)
        finally:
            pool.close()
    finally:
        cluster.close()
    results["dask"] = rows_without_wall_time(tmp_path / "dask" / "results.csv")
    one = results["one"]
    assert len(one) == 4 and {r["outcome"] for r in one} <= {"ok", "fell"}
    assert [(r["push.impulse"], r["push.direction"]) for r in one] == [
        ("0", "0"),
        ("0", "90"),
        ("30", "0"),
        ("30", "90"),
    ]
    assert results["two"] == one and results["dask"] == one
    # The push moved the trunk: the pushed rows differ from the unpushed ones.
    assert one[2]["tilt_max"] != one[0]["tilt_max"] and one[0]["tilt_max"] == one[1]["tilt_max"]
    pd = pytest.importorskip("pandas")
    frame = pd.read_csv(tmp_path / "one" / "results.csv")
    assert frame["push.impulse"].tolist() == [0, 0, 30, 30]
    assert frame["end_time"].dtype.kind == "f" and frame["touchdowns"].dtype.kind == "i"


def test_a_restarted_sweep_does_not_redo_finished_runs(tmp_path: Path, monkeypatch) -> None:
    grid = {"push.impulse": [0, 30]}
    done = RunSpec(
        "forward", (("push.time", "0.2"), ("run.duration", "0.5"), ("push.impulse", "0"))
    )
    key = run_key(done.build())
    out = tmp_path / "resume"
    out.mkdir()
    columns = ["push.impulse", "key", "outcome", "end_time", "reason"]
    with (out / "results.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, columns)
        writer.writeheader()
        writer.writerow({"push.impulse": "0", "key": key, "outcome": "ok", "reason": "before"})
    ran: list[RunSpec] = []
    real = studies.run_one

    def counting(spec: RunSpec) -> dict:
        ran.append(spec)
        return real(spec)

    monkeypatch.setattr(studies, "run_one", counting)
    result = sweep("forward", out, grid, fixed=FIXED, pool=InlineExecutor(), progress=False)
    assert [dict(s.overrides)["push.impulse"] for s in ran] == ["30"]
    assert result.rows[0]["key"] == key and result.rows[0]["reason"] == "before"
    rows = rows_without_wall_time(out / "results.csv")
    assert [r["reason"] for r in rows][0] == "before" and len(rows) == 2
    ran.clear()
    sweep("forward", out, grid, fixed=FIXED, pool=InlineExecutor(), progress=False)
    assert ran == []


def test_a_failing_run_is_a_row_with_its_error(tmp_path: Path) -> None:
    # 0.3 ms is no whole number of 0.5 ms steps: the run raises, the sweep goes on.
    grid = {"run.delay": [0.0, 0.0003]}
    result = sweep(
        "forward",
        tmp_path,
        grid,
        fixed={"run.duration": 0.2},
        pool=InlineExecutor(),
        progress=False,
    )
    ok, failed = result.rows
    assert ok["outcome"] == "ok"
    assert failed["outcome"] == ERROR and "multiple of the step" in failed["reason"]
    assert len(rows_without_wall_time(result.path)) == 2


def test_grid_is_the_product_and_the_hypercube_stratifies() -> None:
    points = grid_points({"a": [1, 2], "b": ["x", "y", "z"]})
    assert points == [{"a": str(a), "b": b} for a in (1, 2) for b in "xyz"]
    base = scenario("forward")
    ranges = {"mismatch.trunk_mass": (0.8, 1.2), "terrain.count": (1.0, 9.0)}
    rows = latin_hypercube(ranges, 8, seed=3, base=base)
    assert rows == latin_hypercube(ranges, 8, seed=3, base=base)  # seeded
    mass = np.array([float(r["mismatch.trunk_mass"]) for r in rows])
    # One sample in each of the 8 equal strata of the range (a Latin hypercube).
    strata = np.floor((mass - 0.8) / 0.4 * 8).astype(int)
    assert sorted(strata) == list(range(8))
    assert all(r["terrain.count"].isdigit() for r in rows)  # an integer parameter


def test_survival_bisection_brackets_the_threshold(tmp_path: Path, monkeypatch) -> None:
    """With a known threshold per direction, bisection ends within the tolerance of it."""

    def threshold(direction: float) -> float:
        return 10.0 + direction / 10.0  # 10, 19, 28, 37 N s

    def fake_run(spec: RunSpec) -> dict:
        o = dict(spec.overrides)
        ok = float(o["push.impulse"]) <= threshold(float(o["push.direction"]))
        return {**o, "outcome": "ok" if ok else "fell", "end_time": 1.0, "reason": ""}

    monkeypatch.setattr(studies, "run_one", fake_run)
    monkeypatch.setattr(studies, "push_start", lambda spec: 2.0)
    rows = studies.survival(
        "forward",
        tmp_path,
        directions=(0.0, 90.0, 180.0, 270.0),
        phases=("single",),
        max_impulse=30.0,
        tolerance=1.0,
        pool=InlineExecutor(),
        progress=False,
    )
    for row in rows:
        t = threshold(row["direction_deg"])
        if t >= 30.0:
            assert row["survived_impulse"] == 30.0 and row["fell_impulse"] == ""
        else:
            assert row["survived_impulse"] <= t < row["fell_impulse"]
            assert row["fell_impulse"] - row["survived_impulse"] <= 1.0
    with (tmp_path / "survival.csv").open() as f:
        assert next(csv.reader(f))[:4] == list(studies.SURVIVAL_COLUMNS)


def test_a_run_in_a_study_starts_no_server_and_writes_no_page(tmp_path: Path) -> None:
    code = (
        "import sys; from hybrid_walk.studies import RunSpec, run_one; "
        "row = run_one(RunSpec('forward', (('run.duration', '0.1'),), logs=sys.argv[1])); "
        "assert row['outcome'] == 'ok', row; "
        "bad = [m for m in ('meshcat', 'viz', 'matplotlib') if m in sys.modules]; "
        "print(','.join(bad)); sys.exit(1 if bad else 0)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout + done.stderr
    written = sorted(p.name for p in tmp_path.rglob("*") if p.is_file())
    assert written == ["figures.json", "log.npz"]


def test_outcome_map_and_survival_plot_show_the_rows() -> None:
    from viz.studies import outcome_map, survival_comparison, survival_figure

    rows = [
        {"a": "1", "b": "10", "outcome": "ok", "end_time": "2.0"},
        {"a": "2", "b": "10", "outcome": "fell", "end_time": "1.5"},
        {"a": "1", "b": "20", "outcome": "fell", "end_time": "0.5"},
        {"a": "2", "b": "20", "outcome": "ok", "end_time": "2.0"},
    ]
    image = outcome_map(rows, "a", "b").axes[0].images[0]
    np.testing.assert_array_equal(image.get_array(), [[1.0, 0.0], [0.0, 1.0]])
    texts = {t.get_text() for t in outcome_map(rows, "a", "b").axes[0].texts}
    assert {"ok", "1.5 s", "0.5 s"} <= texts
    survival = [
        {"direction_deg": d, "phase": "single", "survived_impulse": s, "fell_impulse": s + 2.5}
        for d, s in ((0.0, 20.0), (90.0, 15.0), (180.0, 35.0), (270.0, 17.5))
    ]
    (line,) = survival_figure(survival).axes[0].lines
    np.testing.assert_allclose(line.get_ydata(), [20.0, 15.0, 35.0, 17.5, 20.0])
    np.testing.assert_allclose(line.get_xdata()[:4], np.radians([0, 90, 180, 270]))
    double = [dict(r, phase="double", survived_impulse=30.0) for r in survival]
    after = [dict(r, survived_impulse=r["survived_impulse"] + 5.0) for r in survival]
    axes = survival_comparison({"before": survival + double, "after": after}).axes
    assert [ax.get_title() for ax in axes] == ["single support", "double support"]
    before_line, after_line = axes[0].lines
    np.testing.assert_allclose(after_line.get_ydata(), [25.0, 20.0, 40.0, 22.5, 25.0])
    assert before_line.get_label() == "before" and len(axes[1].lines) == 1


def test_study_file_and_options_make_the_same_sweep(tmp_path: Path) -> None:
    from hybrid_walk.cli import EXIT, main

    study = tmp_path / "study.toml"
    study.write_text(
        'scenario = "forward"\nduration = 0.2\nworkers = 0\nmap = ["push.impulse", "sensor.seed"]\n'
        '[grid]\n"push.impulse" = [0, 20]\n"sensor.seed" = [1]\n[set]\n"push.time" = 0.1\n'
    )
    assert main(["sweep", "--study", str(study), "--out", str(tmp_path / "a"), "--quiet"]) == 0
    argv = ["sweep", "forward", "--grid", "push.impulse=0,20", "--grid", "sensor.seed=1"]
    argv += ["--set", "push.time=0.1", "--duration", "0.2", "--workers", "0", "--quiet"]
    assert main([*argv, "--out", str(tmp_path / "b")]) == 0
    a = rows_without_wall_time(tmp_path / "a" / "results.csv")
    assert a == rows_without_wall_time(tmp_path / "b" / "results.csv") and len(a) == 2
    assert (tmp_path / "a" / "map.png").is_file()
    bad = ["sweep", "forward", "--out", str(tmp_path / "c"), "--workers", "0"]
    assert main([*bad, "--range", "mismatch.trunk_mass=0.8:1.2"]) == EXIT["usage"]
    assert main([*bad, "--grid", "push.impulse=1,2", "--map", "push.impulse,x"]) == EXIT["usage"]
    assert main([*bad, "--grid", "push.nope=1"]) == EXIT["usage"]
