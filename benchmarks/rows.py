"""The figures a walk benchmark records for every walk, one place for the scripts' rows.

``ablation.py``, ``latency.py`` and ``robust.py`` each add their own keys around these;
``terrain.py`` and ``stairs.py`` share :func:`landing_speeds`.
"""

from __future__ import annotations

import numpy as np

from hybrid_walk.metrics import WalkFigures
from hybrid_walk.runner import RunResult


def walk_row(result: RunResult, figures: WalkFigures) -> dict:
    """Outcome, message and the walk's figures of :func:`hybrid_walk.metrics.walk_figures`."""
    return {
        "outcome": result.outcome,
        "message": result.message,
        "stood": figures.duration,
        "touchdowns": figures.touchdowns,
        "clean_steps": figures.clean_steps,
        "height_error_max": figures.height_error_max,
        "tilt_max_deg": float(np.degrees(figures.tilt_max)),
        "x_rms": figures.x_rms,
        "y_rms": figures.y_rms,
    }


def landing_speeds(figures: WalkFigures) -> tuple[float, float]:
    """Mean and largest landing speed [m/s] of the walk's landed steps (0, 0 without any)."""
    landed = [x for x in figures.steps if x.contact is not None and x.touchdown is not None]
    speeds = [x.landing_speed for x in landed] or [0.0]
    return float(np.mean(speeds)), float(np.max(speeds))
