"""hybrid-walk: the walking controller of Ayhan (2004) on Pinocchio, for the Mari-2 biped.

The model, references and controllers live here and know nothing of the simulator; the
closed loop (:mod:`hybrid_walk.runner`), the scenarios (:mod:`hybrid_walk.scenarios`) and
the command line (:mod:`hybrid_walk.cli`) join them with :mod:`sim`.

Public names are imported on first use (PEP 562), so that ``import hybrid_walk.mari2`` (as
``sim`` does) brings in the robot's numbers and nothing else.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS: dict[str, str] = {
    "ControllerParams": "controller",
    "ControlOutput": "controller",
    "WalkingController": "controller",
    "ForceDistributionError": "force_distribution",
    "ForceDistributor": "force_distribution",
    "ForceQPParams": "force_distribution",
    "ForceSolution": "force_distribution",
    "build_force_qp": "force_distribution",
    "solve_force_qp": "force_distribution",
    "RunLog": "log",
    "MARI2": "mari2",
    "URDF_PATH": "mari2",
    "Mari2": "mari2",
    "step_responses": "metrics",
    "walk_figures": "metrics",
    "ModelError": "model",
    "RobotModel": "model",
    "to_thesis_convention": "model",
    "Phase": "phase",
    "PhaseLogic": "phase",
    "PhaseParams": "phase",
    "stand_configuration": "posture",
    "ReferenceDynamics": "reference_dynamics",
    "StepReference": "references",
    "TrunkTarget": "references",
    "WalkReference": "references",
    "HybridSwing": "swing",
    "SwingLaw": "swing",
    "SwingState": "swing",
    "VirtualGravitySwing": "swing",
    "stiff_swing": "swing",
    "TrunkGains": "trunk_control",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'hybrid_walk' has no attribute '{name}'")
    return getattr(importlib.import_module(f"hybrid_walk.{_EXPORTS[name]}"), name)


def __dir__() -> list[str]:
    return __all__
