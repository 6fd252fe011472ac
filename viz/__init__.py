"""Replay and figures of run logs (``.npz``, see DEVELOPERS.md "Log format").

- :func:`replay`, :func:`write_html`, :class:`Replay`: the run in Meshcat (live, or one
  self-contained page written without a server).
- :func:`write_figures`, :func:`make_figure`, :func:`figure_data`: the thesis's chapter 7
  figures as PNG files.
- :mod:`viz.studies`: survival polar plots and outcome maps of studies (CSV rows).
"""

from viz.plots import FIGURES, FigureData, Panel, Series, figure_data, make_figure, write_figures
from viz.replay import DEFAULT_FPS, Replay, ReplayStyle, frame_samples, replay, write_html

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
