"""Replay and figures of run logs (``.npz``, see DEVELOPERS.md "Log format").

- :func:`replay`, :func:`write_html`, :class:`Replay`: the run in Meshcat (live, or one
  self-contained page written without a server).
- :func:`write_figures`, :func:`make_figure`, :func:`figure_data`: the thesis's chapter 7
  figures as PNG files.
- :mod:`viz.studies`: survival polar plots and outcome maps of studies.

Public names are imported on first use (PEP 562): the figures do not bring in meshcat,
nor the replay matplotlib.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS: dict[str, str] = {
    "FIGURES": "plots",
    "FigureData": "plots",
    "Panel": "plots",
    "Series": "plots",
    "figure_data": "plots",
    "make_figure": "plots",
    "write_figures": "plots",
    "DEFAULT_FPS": "replay",
    "Replay": "replay",
    "ReplayStyle": "replay",
    "frame_samples": "replay",
    "replay": "replay",
    "write_html": "replay",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'viz' has no attribute '{name}'")
    return getattr(importlib.import_module(f"viz.{_EXPORTS[name]}"), name)


def __dir__() -> list[str]:
    return __all__
