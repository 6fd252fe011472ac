"""Figures of a run log, after the thesis's chapter 7, as PNG files (matplotlib, Agg).

Each figure is built in two steps: :func:`figure_data` picks the plotted series out of the
log (a :class:`FigureData`), :func:`make_figure` draws them. Every panel has the support
phases shaded: right support blue, left support orange (the legs' colours in the replay),
double support unshaded.

=================== ==================================================================
name                what
=================== ==================================================================
``trunk_position``  trunk reference and actual x, y, z (Fig. 7.3, 7.7, 7.9)
``feet``            sole centres' x, y, z with the swing law's virtual gravity
                    (Fig. 7.4-7.6, 7.8, 7.10)
``trunk_pose``      trunk position and roll, pitch, yaw against their references (Fig. 7.2;
                    the attitude reference is level unless the log has ``trunk_ref_rpy``)
``contact_forces``  sum of the corners' normal forces per foot
``qp``              force-distribution QP (4.19) status and solve time
=================== ==================================================================
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from hybrid_walk.log import SAMPLE_KEYS, RunLog
from hybrid_walk.mari2 import MARI2
from hybrid_walk.metrics import foot_normal_force
from hybrid_walk.phase import Phase

AXES = ("x", "y", "z")
RPY = ("roll", "pitch", "yaw")
#: Log key of the trunk's attitude reference (roll, pitch, yaw [rad]), if the log has it.
ATTITUDE_REFERENCE_KEY = "trunk_ref_rpy"
SIDE_NAMES = {"r": "right", "l": "left"}
SIDE_COLORS = {"r": "tab:blue", "l": "tab:orange"}
#: Shading of the support phases (double support is left blank).
PHASE_SHADES = {Phase.RIGHT: ("#d3e2f6", "right support"), Phase.LEFT: ("#fbe0cc", "left support")}
QP_STATUS = {-1: "no QP", 0: "solved", 1: "fallback"}
ACTUAL, REFERENCE, GRAVITY = "black", "tab:red", "tab:purple"


@dataclass(frozen=True)
class Series:
    """One plotted line."""

    label: str
    y: np.ndarray
    color: str = ACTUAL
    style: str = "-"
    twin: bool = False  # on the panel's right-hand axis


@dataclass(frozen=True)
class Panel:
    """One axes: its lines and labels."""

    ylabel: str
    series: tuple[Series, ...]
    twin_ylabel: str = ""
    steps: bool = False  # draw as a step function (held values)
    yticks: dict[float, str] | None = None


@dataclass(frozen=True)
class FigureData:
    """What a figure shows: panels over the log's time, with its phases."""

    title: str
    t: np.ndarray  # [s]
    phase: np.ndarray
    panels: tuple[Panel, ...]
    columns: int = 1


def phase_intervals(t: np.ndarray, phase: np.ndarray) -> list[tuple[int, float, float]]:
    """(phase code, start, end) [s] of each run of equal phase; a run ends where the next starts."""
    change = np.flatnonzero(np.diff(phase)) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [len(t) - 1]])
    return [(int(phase[s]), float(t[s]), float(t[e])) for s, e in zip(starts, ends, strict=True)]


def trunk_rpy(q: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw [rad] of the trunk, (n, 3), Pinocchio's convention (R = Rz Ry Rx)."""
    return np.array([pin.rpy.matrixToRpy(pin.Quaternion(x).toRotationMatrix()) for x in q[:, 3:7]])


def _reference_pairs(
    actual: np.ndarray, reference: np.ndarray, names: Iterable[str], unit: str
) -> tuple[Panel, ...]:
    """One panel per column: actual (solid) against reference (dashed)."""
    return tuple(
        Panel(
            f"{name} [{unit}]",
            (
                Series(name, actual[:, i]),
                Series(f"{name} ref", reference[:, i], REFERENCE, "--"),
            ),
        )
        for i, name in enumerate(names)
    )


def attitude_reference(log: RunLog) -> np.ndarray:
    """Trunk roll, pitch, yaw reference [rad] (n, 3): the log's ``trunk_ref_rpy``, else level.

    The log format has no attitude reference yet; without one the reference drawn is the
    level trunk of the walks (Appendix B).
    """
    if ATTITUDE_REFERENCE_KEY in SAMPLE_KEYS:
        return log[ATTITUDE_REFERENCE_KEY]
    return np.zeros((len(log), 3))


def _trunk_position(log: RunLog) -> FigureData:
    panels = _reference_pairs(log["q"][:, 0:3], log["trunk_ref"], AXES, "m")
    return FigureData("Trunk reference and actual position", log["t"], log["phase"], panels)


def _feet(log: RunLog) -> FigureData:
    sole, gravity = log["sole_pos"], log["swing_gravity"]
    panels = tuple(
        Panel(
            f"sole {axis} [m]",
            tuple(
                Series(f"{SIDE_NAMES[s]} sole {axis}", sole[:, k, i], SIDE_COLORS[s])
                for k, s in enumerate(("r", "l"))
            )
            + (Series(f"swing gravity {axis}", gravity[:, i], GRAVITY, ":", twin=True),),
            twin_ylabel=f"g_{axis} [m/s²]",
        )
        for i, axis in enumerate(AXES)
    )
    return FigureData("Foot centres and virtual gravity", log["t"], log["phase"], panels)


def _trunk_pose(log: RunLog) -> FigureData:
    q = log["q"]
    position = _reference_pairs(q[:, 0:3], log["trunk_ref"], AXES, "m")
    rpy = np.degrees(trunk_rpy(q))
    attitude = _reference_pairs(rpy, np.degrees(attitude_reference(log)), RPY, "deg")
    panels = tuple(p for pair in zip(position, attitude, strict=True) for p in pair)
    return FigureData("Trunk pose", log["t"], log["phase"], panels, columns=2)


def _contact_forces(log: RunLog) -> FigureData:
    right, left = foot_normal_force(log, "r"), foot_normal_force(log, "l")
    weight = np.full(len(right), MARI2.total_mass * MARI2.gravity)
    series = (
        Series("right foot", right, SIDE_COLORS["r"]),
        Series("left foot", left, SIDE_COLORS["l"]),
        Series("total", right + left, "grey", "--"),
        Series("m g", weight, "grey", ":"),
    )
    panel = Panel("normal force [N]", series)
    return FigureData("Contact forces per foot", log["t"], log["phase"], (panel,))


def _qp(log: RunLog) -> FigureData:
    status = Panel(
        "QP status",
        (Series("status", log["qp_status"].astype(float)),),
        steps=True,
        yticks={float(k): v for k, v in QP_STATUS.items()},
    )
    time = Panel("solve time [ms]", (Series("solve time", 1e3 * log["qp_solve_time"]),))
    return FigureData("Force distribution QP", log["t"], log["phase"], (status, time))


FIGURES: dict[str, Callable[[RunLog], FigureData]] = {
    "trunk_position": _trunk_position,
    "feet": _feet,
    "trunk_pose": _trunk_pose,
    "contact_forces": _contact_forces,
    "qp": _qp,
}


def figure_data(name: str, log: RunLog) -> FigureData:
    """The series figure ``name`` plots (see :data:`FIGURES`)."""
    if name not in FIGURES:
        raise KeyError(f"no figure '{name}'; figures: {', '.join(FIGURES)}")
    if len(log) == 0:
        raise ValueError("empty log: nothing to plot")
    return FIGURES[name](log)


def shade_phases(ax: Axes, t: np.ndarray, phase: np.ndarray) -> None:
    """Shade right and left support on ``ax``: one bar collection per phase, gid ``phase-<code>``.

    One collection per phase rather than a patch per support (a 40 s walk has 40 of
    them on each of 15 panels): the same picture at a tenth of the drawing's cost.
    """
    spans: dict[int, list[tuple[float, float]]] = {}
    for code, start, end in phase_intervals(t, phase):
        if code in PHASE_SHADES:
            spans.setdefault(code, []).append((start, end - start))
    for code, ranges in spans.items():
        color, _ = PHASE_SHADES[Phase(code)]
        bars = ax.broken_barh(
            ranges, (0.0, 1.0), color=color, lw=0, zorder=0, transform=ax.get_xaxis_transform()
        )
        bars.set_gid(f"phase-{code}")


def _draw_panel(ax: Axes, data: FigureData, panel: Panel) -> None:
    shade_phases(ax, data.t, data.phase)
    twin = ax.twinx() if any(s.twin for s in panel.series) else None
    drawstyle = "steps-post" if panel.steps else "default"
    for s in panel.series:
        target = twin if s.twin else ax
        target.plot(data.t, s.y, s.style, color=s.color, label=s.label, drawstyle=drawstyle, lw=1)
    ax.set_ylabel(panel.ylabel)
    if panel.yticks:
        ax.set_yticks(list(panel.yticks), list(panel.yticks.values()))
        ax.set_ylim(min(panel.yticks) - 0.3, max(panel.yticks) + 0.3)
    handles, labels = ax.get_legend_handles_labels()
    if twin is not None:
        twin.set_ylabel(panel.twin_ylabel, color=GRAVITY)
        more = twin.get_legend_handles_labels()
        handles, labels = handles + more[0], labels + more[1]
    ax.legend(
        handles,
        labels,
        loc="lower left",
        bbox_to_anchor=(0.0, 1.0),
        fontsize="small",
        ncols=len(labels),
        frameon=False,
        borderaxespad=0.1,
    )
    ax.margins(x=0)


#: Fixed margins of a figure [in]: drawn once, without a layout engine's extra draw.
MARGINS = {"left": 0.85, "right": 0.25, "twin_right": 1.0, "bottom": 0.5, "top": 0.85}
PANEL_GAP = (0.45, 1.0)  # between rows (a panel's legend) and columns (labels) [in]


def draw(data: FigureData) -> Figure:
    """Draw ``data`` on a new figure (Agg canvas, no pyplot state, a fixed layout)."""
    rows = -(-len(data.panels) // data.columns)
    width, height = 7.0 * data.columns, 1.1 + 2.0 * rows
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    twin = any(s.twin for p in data.panels for s in p.series)
    m, (gap_h, gap_w) = MARGINS, PANEL_GAP
    right = m["twin_right"] if twin else m["right"]
    panel_h = (height - m["top"] - m["bottom"] - gap_h * (rows - 1)) / rows
    panel_w = (width - m["left"] - right - gap_w * (data.columns - 1)) / data.columns
    fig.subplots_adjust(
        left=m["left"] / width,
        right=1.0 - right / width,
        bottom=m["bottom"] / height,
        top=1.0 - m["top"] / height,
        hspace=gap_h / panel_h,
        wspace=gap_w / panel_w,
    )
    axes = fig.subplots(rows, data.columns, sharex=True, squeeze=False)
    for ax, panel in zip(axes.flat, data.panels, strict=True):
        _draw_panel(ax, data, panel)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    shades = [Patch(color=c, label=label) for c, label in PHASE_SHADES.values()]
    fig.legend(
        handles=shades, loc="upper right", bbox_to_anchor=(1.0, 1.0), ncols=2, fontsize="small"
    )
    fig.suptitle(data.title, x=0.02, y=1.0 - 0.12 / height, ha="left", va="top")
    return fig


def make_figure(name: str, log: RunLog) -> Figure:
    """Figure ``name`` of ``log`` (see :data:`FIGURES`)."""
    return draw(figure_data(name, log))


def write_figures(
    log: RunLog, out_dir: str | Path, names: Iterable[str] | None = None, dpi: int = 110
) -> dict[str, Path]:
    """Write the figures (all of :data:`FIGURES` by default) as ``<out_dir>/<name>.png``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    for name in names or FIGURES:
        paths[name] = out / f"{name}.png"
        make_figure(name, log).savefig(paths[name], dpi=dpi)
    return paths
