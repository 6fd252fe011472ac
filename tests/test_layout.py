"""The one-way dependencies of DEVELOPERS.md, checked in fresh interpreters."""

from __future__ import annotations

import subprocess
import sys

import pytest

CASES = [
    # (import, modules that must not come with it)
    ("hybrid_walk", ["sim", "viz", "hybrid_walk.runner", "hybrid_walk.scenarios"]),
    ("hybrid_walk.controller", ["sim", "viz"]),
    # issue 12's changes: controller-side, no plant, no scenarios.
    *(
        (m, ["sim", "viz", "hybrid_walk.scenarios", "hybrid_walk.controller"])
        for m in (
            "hybrid_walk.capture",
            "hybrid_walk.edges",
            "hybrid_walk.gait_clock",
            "hybrid_walk.ground",
            "hybrid_walk.hip_strategy",
            "hybrid_walk.latency",
            "hybrid_walk.push_steps",
            "hybrid_walk.recovery",
        )
    ),
    ("sim", ["hybrid_walk.model", "hybrid_walk.controller", "viz"]),
    ("viz", ["sim", "hybrid_walk.controller"]),
    ("viz.studies", ["sim", "hybrid_walk.controller"]),
    ("viz.replay", ["matplotlib"]),
    ("hybrid_walk.perturbations", ["sim", "viz", "hybrid_walk.controller"]),
    ("hybrid_walk.cli", ["sim", "viz", "hybrid_walk.controller", "matplotlib"]),
    ("hybrid_walk.reference_dynamics", ["pinocchio"]),
    # MuJoCo is an optional extra: only sim.mujoco_plant imports it.
    ("hybrid_walk.scenarios", ["mujoco", "sim.mujoco_plant"]),
]


@pytest.mark.parametrize("module,forbidden", CASES)
def test_imports_go_one_way(module: str, forbidden: list[str]) -> None:
    code = (
        f"import sys, {module}; "
        f"bad = [m for m in {forbidden!r} if m in sys.modules]; "
        "print(','.join(bad)); sys.exit(1 if bad else 0)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, f"importing {module} also imported {done.stdout.strip()}"
