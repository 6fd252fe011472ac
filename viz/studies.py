"""Figures of studies, from their CSV rows: survival polar plots and 2-D outcome maps.

The rows are plain dicts (as :mod:`csv` reads ``survival.csv`` and ``results.csv``), so
that these figures need neither the simulator nor the controller.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

PHASE_COLORS = {"single": "tab:orange", "double": "tab:blue"}


def _number(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def _phase_loop(
    rows: Sequence[dict[str, Any]], phase: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A phase's rows by direction as a closed polar loop: angle [rad], survived, fell [N s].

    The first direction is repeated at the end (+ 2 pi); a blank impulse is NaN.
    """
    mine = sorted(
        (r for r in rows if str(r["phase"]) == phase), key=lambda r: float(r["direction_deg"])
    )
    if not mine:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    angle = np.radians([float(r["direction_deg"]) for r in mine])
    survived = np.array([_number(r["survived_impulse"]) for r in mine])
    fell = np.array([_number(r["fell_impulse"]) for r in mine])
    return (
        np.r_[angle, angle[:1] + 2 * np.pi],
        np.r_[survived, survived[:1]],
        np.r_[fell, fell[:1]],
    )


def _save(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` as PNG at ``path`` (its folder made); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def survival_figure(rows: Sequence[dict[str, Any]], title: str = "") -> Figure:
    """Polar plot: survived impulse [N s] against push direction, one closed line per phase.

    The shaded band of each phase reaches the smallest impulse that felled it (the
    bisection's interval); a direction whose largest tried push was survived has none.
    """
    fig = Figure(figsize=(5.5, 5.5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="polar")
    for phase in dict.fromkeys(str(r["phase"]) for r in rows):
        angle, survived, fell = _phase_loop(rows, phase)
        color = PHASE_COLORS.get(phase, None)
        ax.plot(angle, survived, "o-", color=color, label=f"{phase} support")
        ax.fill_between(angle, survived, np.where(np.isnan(fell), survived, fell),
                        color=color, alpha=0.2, linewidth=0)  # fmt: skip
    ax.set_theta_zero_location("E")  # 0 deg = +x (forward) to the right, 90 deg = +y up
    heading = title or "largest survived push impulse [N s]"
    ax.set_title(
        f"{heading}\npush direction: 0° = +x (forward), 90° = +y (left)", fontsize="medium"
    )
    ax.legend(loc="lower left", bbox_to_anchor=(-0.1, -0.12), fontsize="small")
    fig.tight_layout()
    return fig


def write_survival(rows: Sequence[dict[str, Any]], path: str | Path, title: str = "") -> Path:
    """Write :func:`survival_figure` as PNG; returns the path."""
    return _save(survival_figure(rows, title), path)


def survival_comparison(maps: Mapping[str, Sequence[dict[str, Any]]], title: str = "") -> Figure:
    """Survival maps side by side: one polar axis per support phase, a closed line per map.

    ``maps`` maps a label (e.g. the preset's name) to its ``survival.csv`` rows; the
    lines of one axis are the maps' survived impulses [N s] against push direction.
    """
    phases = list(dict.fromkeys(str(r["phase"]) for rows in maps.values() for r in rows))
    fig = Figure(figsize=(5.0 * len(phases), 5.6))
    FigureCanvasAgg(fig)
    top = max((_number(r["survived_impulse"]) for rows in maps.values() for r in rows), default=1.0)
    for i, phase in enumerate(phases):
        ax = fig.add_subplot(1, len(phases), i + 1, projection="polar")
        for k, (label, rows) in enumerate(maps.items()):
            angle, survived, _ = _phase_loop(rows, phase)
            if len(angle):
                ax.plot(angle, survived, "o-", color=f"C{k}", label=label)
        ax.set_theta_zero_location("E")
        ax.set_ylim(0.0, 1.1 * top)
        ax.set_title(f"{phase} support", fontsize="medium", pad=14)
    handles = [
        Line2D([], [], color=f"C{k}", marker="o", label=label) for k, label in enumerate(maps)
    ]
    fig.legend(handles=handles, loc="lower center", ncol=len(maps), fontsize="small")
    fig.suptitle(
        title or "largest survived push impulse [N s]; 0° = +x (forward), 90° = +y (left)",
        fontsize="medium",
    )
    fig.tight_layout(rect=(0.0, 0.07, 1.0, 0.95))
    return fig


def write_survival_comparison(
    maps: Mapping[str, Sequence[dict[str, Any]]], path: str | Path, title: str = ""
) -> Path:
    """Write :func:`survival_comparison` as PNG; returns the path."""
    return _save(survival_comparison(maps, title), path)


def outcome_map(rows: Sequence[dict[str, Any]], x_key: str, y_key: str, title: str = "") -> Figure:
    """Share of runs that reached their duration over a 2-D grid of two swept keys.

    Each cell is coloured by the share of its runs (all other swept keys) with outcome
    ``ok`` (green 1, red 0) and labelled with it, or with the earliest fall time.
    """
    for key in (x_key, y_key):
        if rows and key not in rows[0]:
            raise ValueError(f"--map key {key!r} is not a column of the results")
    xs = _levels([r[x_key] for r in rows])
    ys = _levels([r[y_key] for r in rows])
    share = np.full((len(ys), len(xs)), np.nan)
    label = np.full((len(ys), len(xs)), "", dtype=object)
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            cell = [r for r in rows if r[x_key] == x and r[y_key] == y]
            if not cell:
                continue
            ok = [r["outcome"] == "ok" for r in cell]
            share[j, i] = np.mean(ok)
            if all(ok):
                label[j, i] = "ok"
            else:
                ends = [_number(r["end_time"]) for r in cell if r["outcome"] != "ok"]
                first = np.nanmin(ends) if not np.all(np.isnan(ends)) else math.nan
                text = "error" if math.isnan(first) else f"{first:.1f} s"
                label[j, i] = text if len(cell) == 1 else f"{share[j, i]:.0%}\n{text}"
    fig = Figure(figsize=(1.1 * len(xs) + 2.5, 0.7 * len(ys) + 2.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    image = ax.imshow(share, cmap="RdYlGn", vmin=0.0, vmax=1.0, origin="lower", aspect="auto")
    for j in range(len(ys)):
        for i in range(len(xs)):
            ax.text(i, j, label[j, i], ha="center", va="center", fontsize="small")
    ax.set_xticks(range(len(xs)), xs)
    ax.set_yticks(range(len(ys)), ys)
    ax.set_xlabel(x_key)
    ax.set_ylabel(y_key)
    ax.set_title(title or "outcome (share of runs that reached their duration)")
    fig.colorbar(image, ax=ax, label="share ok")
    fig.tight_layout()
    return fig


def write_map(
    rows: Sequence[dict[str, Any]], x_key: str, y_key: str, path: str | Path, title: str = ""
) -> Path:
    """Write :func:`outcome_map` as PNG; returns the path."""
    return _save(outcome_map(rows, x_key, y_key, title), path)


def _levels(values: Sequence[Any]) -> list[Any]:
    """Distinct values, numerically sorted where they are numbers."""
    distinct = list(dict.fromkeys(values))
    if all(not math.isnan(_number(v)) for v in distinct):
        return sorted(distinct, key=_number)
    return distinct


def margins_figure(
    sweeps: dict[tuple[str, ...], tuple[str, Sequence[dict[str, Any]]]], duration: float
) -> Figure:
    """Time walked against each swept perturbation: a panel per study, a line per run set.

    ``sweeps`` maps (walk, plant, study) to (swept key, rows). A filled marker reached
    ``duration`` [s] (outcome ``ok``); an open one fell at its ``end_time``.
    """
    names = list(dict.fromkeys(k[-1] for k in sweeps))
    columns = min(4, len(names))
    rows_n = -(-len(names) // columns)
    fig = Figure(figsize=(3.6 * columns, 2.8 * rows_n + 0.6))
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows_n, columns, squeeze=False)
    for ax in axes.flat[len(names) :]:
        ax.set_visible(False)
    for ax, name in zip(axes.flat, names, strict=False):
        swept_keys = dict.fromkeys(v[0] for k, v in sweeps.items() if k[-1] == name)
        for key, (swept, rows) in sweeps.items():
            if key[-1] != name:
                continue
            ordered = sorted(rows, key=lambda r: _number(r[swept]))
            x = np.array([_number(r[swept]) for r in ordered])
            t = np.array([_number(r["end_time"]) for r in ordered])
            ok = np.array([r["outcome"] == "ok" for r in ordered])
            (line,) = ax.plot(x, t, "-", lw=1, label=" ".join(key[:-1]))
            ax.plot(x[ok], t[ok], "o", color=line.get_color())
            ax.plot(x[~ok], t[~ok], "o", mfc="none", color=line.get_color())
            ax.set_xlabel(" / ".join(swept_keys), fontsize="small")  # e.g. each plant's own
        ax.set_ylim(0.0, 1.05 * duration)
        ax.set_title(name, fontsize="medium")
        ax.set_ylabel("walked [s]", fontsize="small")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncols=len(labels), fontsize="small")
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 1.0 - 0.5 / fig.get_figheight()))
    return fig


def write_margins(
    sweeps: dict[tuple[str, ...], tuple[str, Sequence[dict[str, Any]]]],
    path: str | Path,
    duration: float,
) -> Path:
    """Write :func:`margins_figure` as PNG; returns the path."""
    return _save(margins_figure(sweeps, duration), path)
