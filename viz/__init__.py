"""Replay and figures of run logs (``.npz``, see DEVELOPERS.md "Log format").

- :func:`replay`, :func:`write_html`, :class:`Replay`: the run in Meshcat (live, or one
  self-contained page written without a server).
- :func:`write_figures`, :func:`make_figure`, :func:`figure_data`: the thesis's chapter 7
  figures as PNG files.
- :mod:`viz.studies`: survival polar plots and outcome maps of studies (CSV rows).
"""

from __future__ import annotations

import importlib
from typing import Any

from viz.replay import DEFAULT_FPS, Replay, ReplayStyle, frame_samples, replay, write_html

#: Names of :mod:`viz.plots`, imported on first use (PEP 562): a replay needs no matplotlib.
_PLOTS = ("FIGURES", "FigureData", "Panel", "Series", "figure_data", "make_figure", "write_figures")

__all__ = [
    "DEFAULT_FPS",
    "FIGURES",
    "FigureData",
    "Panel",
    "Replay",
    "ReplayStyle",
    "Series",
    "figure_data",
    "frame_samples",
    "make_figure",
    "replay",
    "write_figures",
    "write_html",
]


def __getattr__(name: str) -> Any:
    if name not in _PLOTS:
        raise AttributeError(f"module 'viz' has no attribute '{name}'")
    return getattr(importlib.import_module("viz.plots"), name)
