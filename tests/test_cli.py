"""The command line end to end on short runs: files written, exit codes, --set errors."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from hybrid_walk.cli import EXIT, main
from hybrid_walk.log import RunLog
from hybrid_walk.scenarios import SCENARIOS, parameter_keys, scenario, with_overrides


def test_list_names_every_scenario(capsys) -> None:
    assert main(["run", "--list"]) == EXIT["ok"]
    out = capsys.readouterr().out
    for name in SCENARIOS:
        assert name in out


def test_short_run_writes_log_replay_and_figures(tmp_path, capsys) -> None:
    out = tmp_path / "fwd"
    code = main(["run", "forward", "--duration", "0.6", "--out", str(out), "--quiet"])
    assert code == EXIT["ok"]
    log = RunLog.load(out / "log.npz")
    assert log.meta["scenario"] == "forward" and log.meta["outcome"] == "ok"
    assert log["t"][-1] == pytest.approx(0.6, abs=0.01)
    assert log["q"].shape[1] == 19
    assert (out / "replay.html").stat().st_size > 100_000
    for name in ("trunk_position", "feet", "trunk_pose", "contact_forces", "qp"):
        assert (out / "figures" / f"{name}.png").is_file()
    figures = json.loads((out / "figures.json").read_text())
    assert figures["outcome"] == "ok"
    # plot and replay --html on the written log
    assert main(["plot", str(out / "log.npz"), "--out", str(tmp_path / "again")]) == 0
    assert (tmp_path / "again" / "feet.png").is_file()
    assert main(["replay", str(out / "log.npz"), "--html", str(tmp_path / "r.html")]) == 0
    assert (tmp_path / "r.html").is_file()


def test_a_fall_exits_nonzero_and_keeps_what_was_computed(tmp_path, capsys) -> None:
    out = tmp_path / "fall"
    # A trunk-height bound above the stand posture: "fallen" on the first step.
    argv = ["run", "forward", "--out", str(out), "--quiet", "--no-replay"]
    code = main([*argv, "--set", "run.min_trunk_height=0.6"])
    assert code == EXIT["fell"]
    err = capsys.readouterr().err
    assert "fell at t = " in err and "trunk height" in err
    log = RunLog.load(out / "log.npz")
    assert log.meta["outcome"] == "fell" and len(log) >= 1


def test_a_diverged_simulation_exits_with_its_own_code(tmp_path, capsys) -> None:
    out = tmp_path / "div"
    argv = ["run", "stand-steps", "--out", str(out), "--quiet", "--no-replay"]
    code = main([*argv, "--set", "contact.max_penetration=1e-6"])
    assert code == EXIT["diverged"]
    assert "penetration" in capsys.readouterr().err
    assert RunLog.load(out / "log.npz").meta["outcome"] == "diverged"


def test_set_errors_name_the_valid_keys(tmp_path, capsys) -> None:
    base = ["run", "forward", "--out", str(tmp_path), "--quiet"]
    assert main([*base, "--set", "swing.no_such=1"]) == EXIT["usage"]
    err = capsys.readouterr().err
    assert "unknown parameter 'swing.no_such'" in err and "swing.damping" in err
    assert main([*base, "--set", "swing.damping=soft"]) == EXIT["usage"]
    assert "bad value 'soft' for swing.damping" in capsys.readouterr().err
    assert main([*base, "--set", "swing"]) == EXIT["usage"]
    assert "KEY=VALUE" in capsys.readouterr().err
    assert main(["run", "no-such-scenario"]) == EXIT["usage"]
    assert "scenarios:" in capsys.readouterr().err


def test_overrides_reach_every_parameter() -> None:
    s = scenario("backward")
    keys = parameter_keys(s)
    assert {"reference.sway", "swing.selection", "controller.qp.solver", "contact.mu"} <= set(keys)
    changed = with_overrides(s, {"swing.selection": "1,1,0,1,1,1", "contact.mu": "0.5"})
    assert changed.swing.selection == (1.0, 1.0, 0.0, 1.0, 1.0, 1.0)
    assert changed.contact.mu == 0.5 and s.contact.mu == 0.7
    np.testing.assert_array_equal(changed.swing._arrays["selection"], [1, 1, 0, 1, 1, 1])


@pytest.mark.skipif(shutil.which("hybrid-walk") is None, reason="console script not installed")
def test_console_script_is_installed() -> None:
    done = subprocess.run(
        ["hybrid-walk", "run", "--list"], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0 and "forward" in done.stdout
    done = subprocess.run(
        [sys.executable, "-m", "hybrid_walk.cli", "run", "x"], capture_output=True, text=True
    )
    assert done.returncode == EXIT["usage"]


def test_an_interrupted_run_keeps_its_log(tmp_path, monkeypatch, capsys) -> None:
    """Ctrl-C in a long run: the outputs are still written, exit code 130."""
    import sim

    calls = {"n": 0}
    step = sim.Simulator.step

    def interrupt_later(self, tau):
        calls["n"] += 1
        if calls["n"] == 300:
            raise KeyboardInterrupt
        return step(self, tau)

    monkeypatch.setattr(sim.Simulator, "step", interrupt_later)
    out = tmp_path / "int"
    code = main(["run", "forward", "--out", str(out), "--quiet", "--no-replay"])
    assert code == EXIT["interrupted"]
    log = RunLog.load(out / "log.npz")
    assert log.meta["outcome"] == "interrupted" and len(log) == 30  # every 10th of 300 steps
