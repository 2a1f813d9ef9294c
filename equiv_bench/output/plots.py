"""Overlay plots of a run (PNG): nondimensional angles, torques, tip signals, and the error.

System 1 is drawn solid, system 2 dashed on top: equivalent systems show one curve.

What a run's plots cost is mostly text (tick labels, titles, legends), so they are drawn the
cheap way, as measured (benchmarks/front_door.py): every plot of a run is a panel of one
matplotlib figure, drawn once by Agg and cut into one PNG per panel; margins are fixed (a
layout engine measures every text a second time); labels are plain Unicode text, not mathtext;
and a line is drawn through at most about :data:`MAX_LINE_POINTS` of its points
(:func:`thin`): in each of that many equal runs of samples, the first, the lowest, the highest
and the last, which is what a line some 700 pixels wide can show of a 20,000-row run (the full
resolution is in ``trajectories.npz``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure, SubFigure
from matplotlib.ticker import LogFormatter
from PIL import Image

from equiv_bench.experiment.runner import RunResult

_TINY = 1e-18  # floor of the log-scale error plot
#: A line keeps the extremes of this many runs of samples (the plots are about 900 pixels wide).
MAX_LINE_POINTS = 1000


def thin(y: np.ndarray, buckets: int = MAX_LINE_POINTS) -> np.ndarray:
    """Indices of ``y`` (1-D) that draw the same line at a resolution of ``buckets`` columns: in
    each of ``buckets`` equal runs of samples its first, lowest, highest and last one (in order)."""
    n = len(y)
    if n <= 4 * buckets:
        return np.arange(n)
    edges = np.linspace(0, n, buckets + 1).astype(int)
    starts, ends = edges[:-1], edges[1:] - 1
    width = int(np.max(ends - starts + 1))
    # pad every run to the widest with its own last value, then take argmin/argmax per row
    cols = np.minimum(starts[:, None] + np.arange(width)[None, :], ends[:, None])
    block = y[cols]
    lo = cols[np.arange(buckets), np.argmin(block, axis=1)]
    hi = cols[np.arange(buckets), np.argmax(block, axis=1)]
    return np.unique(np.concatenate([starts, lo, hi, ends]))


def _line(ax: Axes, x: np.ndarray, y: np.ndarray, *args: object, **kwargs: object) -> Any:
    """``ax.plot`` of the :func:`thin` points of ``y`` against ``x``."""
    keep = thin(y)
    return ax.plot(x[keep], y[keep], *args, **kwargs)[0]


def _names(result: RunResult) -> dict[str, str]:
    return {label: side.plant.name for label, side in result.prepared.sides.items()}


#: Fixed margins (fractions of a panel) for the title, the axis labels and tick labels of up to
#: about eight characters (matplotlib switches to an offset or powers of ten beyond that); a
#: layout engine (``tight_layout``) measured every text twice and took a third of the plotting time.
MARGINS: dict[str, float] = {"left": 0.1, "right": 0.97, "bottom": 0.12, "top": 0.92, "wspace": 0.28}
#: Pixels per inch of the PNG files.
DPI = 110


def _style(ax: Axes, title: str, xlabel: str, ylabel: str, **legend: object) -> None:
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, **legend)


def _overlay(result: RunResult, channel: str, ylabel: str, title: str, fig: SubFigure, labels: list[str] | None = None) -> None:
    nd1, nd2 = result.nondimensional["system1"], result.nondimensional["system2"]
    names = _names(result)
    ax = fig.subplots()
    n = nd1[channel].shape[1]
    for c in range(n):
        lab = labels[c] if labels else f"{channel} {c + 1}"
        line = _line(ax, nd1["tau"], nd1[channel][:, c], lw=2.5, alpha=0.6, label=f"{lab}: {names['system1']}")
        _line(ax, nd2["tau"], nd2[channel][:, c], "--", color="k", lw=1.0, label=f"{lab}: {names['system2']}")
        line.set_zorder(1)
    _style(ax, title, "nondimensional time τ = Ω t", ylabel, ncol=2)


def _dimensional_torques(result: RunResult, fig: SubFigure) -> None:
    """Paper Fig. 4: each system's torque against its own time, on its own axes."""
    names = _names(result)
    axes = fig.subplots(1, 2)
    for ax, label in zip(axes, ("system1", "system2"), strict=True):
        tr = result.trajectories[label]
        for c in range(tr.u.shape[1]):
            _line(ax, tr.t, tr.u[:, c], label=f"joint {c + 1}")
        _style(ax, f"{names[label]} (g = {result.prepared.sides[label].plant.value('g'):.4g} m/s²)", "time, s", "torque, N m")


def _errors(result: RunResult, fig: SubFigure) -> None:
    comp = result.comparison
    nd1 = result.nondimensional["system1"]
    keep = np.isin(nd1["tau"], comp.tau)
    ax = fig.subplots()
    for name, v2 in comp.system2_on_grid.items():
        v1 = nd1[name][keep] if len(nd1[name]) != len(comp.tau) else nd1[name]
        err = np.max(np.abs(v2 - v1).reshape(len(comp.tau), -1), axis=1)
        _line(ax, comp.tau, np.maximum(err, _TINY), label=f"{name} (max {comp.errors[name].max_abs:.2e})")
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(LogFormatter(labelOnlyBase=True))  # 1e-16: plain text (mathtext labels cost 0.08 s a plot)
    ax.axhline(result.prepared.experiment.tolerance, color="r", ls=":", label="tolerance (joint angles)")
    verdict = "EQUIVALENT" if result.equivalent else "NOT equivalent"
    _style(ax, f"|system 2 - system 1|, nondimensional: {verdict}", "τ", "max abs error")


def _compensated(result: RunResult) -> list[str]:
    return [label for label, tr in result.trajectories.items() if "compensation" in tr.extra]


def _compensation(result: RunResult, fig: SubFigure) -> None:
    """Paper Fig. 10: the compensation torques F_x = F - w of each compensated system."""
    labels = _compensated(result)
    names = _names(result)
    axes = fig.subplots(1, len(labels), squeeze=False)
    for ax, label in zip(axes[0], labels, strict=True):
        tr = result.trajectories[label]
        for c in range(tr.u.shape[1]):
            _line(ax, tr.t, tr.extra["compensation"][:, c], label=f"joint {c + 1}: Fx (compensation)")
            _line(ax, tr.t, tr.extra["inner"][:, c], ":", label=f"joint {c + 1}: w (controller)")
        _style(ax, f"{names[label]}: compensation torques (Eq. 26, Fig. 10)", "time, s", "torque, N m")


@dataclass(frozen=True)
class Panel:
    """One PNG of a run: its file name, its size in inches and what draws it on a sub-figure."""

    name: str
    size: tuple[float, float]
    draw: Callable[[SubFigure], None]


def panels(result: RunResult) -> list[Panel]:
    """The plots of a run, in order: what every run shows, then the compensation and tip signals it has."""
    rigid = result.prepared.sides["system1"].nominal.kind == "rigid_arm"
    torque_label = "torque H / (m1 k1² Ω²)" if rigid else "torque H / (m l² Ω²)"
    out = [
        Panel("angles.png", (8, 4.5), lambda f: _overlay(result, "q", "joint angle q, rad", "Joint angles (paper Fig. 3 / 8 / 9)", f)),
        Panel(
            "torques.png", (8, 4.5), lambda f: _overlay(result, "torque", torque_label, "Control torques, nondimensional (Fig. 4 / 7)", f)
        ),
        Panel("torques_dimensional.png", (10, 4), lambda f: _dimensional_torques(result, f)),
        Panel("error.png", (8, 4.5), lambda f: _errors(result, f)),
    ]
    if _compensated(result):
        out.append(Panel("compensation.png", (8 * len(_compensated(result)), 4), lambda f: _compensation(result, f)))
    if "deflection" in result.nondimensional["system1"]:
        axes = ["axial", "horizontal", "vertical"]
        out.append(
            Panel(
                "tip_deflection.png",
                (8, 4.5),
                lambda f: _overlay(result, "deflection", "tip deflection / l (hub frame)", "Tip deflection (paper Fig. 5)", f, axes),
            )
        )
        out.append(
            Panel(
                "tip_position.png",
                (8, 4.5),
                lambda f: _overlay(result, "tip", "tip position / l", "Tip position (paper Fig. 6)", f, list("xyz")),
            )
        )
    return out


def draw_panels(items: list[Panel], folder: Path) -> list[Path]:
    """Draw ``items`` stacked on one figure, render it once, and write each panel's pixels as its own PNG."""
    width = max(p.size[0] for p in items)
    fig = Figure(figsize=(width, sum(p.size[1] for p in items)), dpi=DPI)
    rows = fig.subfigures(len(items), 1, height_ratios=[p.size[1] for p in items], squeeze=False)[:, 0]
    regions: list[SubFigure] = []
    for p, row in zip(items, rows, strict=True):
        region = row if p.size[0] == width else row.subfigures(1, 2, width_ratios=[p.size[0], width - p.size[0]])[0]
        p.draw(region)
        region.subplots_adjust(**MARGINS)
        regions.append(region)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    pixels = np.asarray(canvas.buffer_rgba())
    height = pixels.shape[0]
    paths = []
    for p, region in zip(items, regions, strict=True):
        x0, y0, x1, y1 = (round(v) for v in region.bbox.extents)  # display pixels, origin bottom left
        path = folder / p.name
        Image.fromarray(pixels[height - y1 : height - y0, x0:x1, :3]).save(path)
        paths.append(path)
    return paths


def write_plots(result: RunResult, folder: Path) -> list[Path]:
    """All plots of a run (:func:`panels`); returns their paths."""
    return draw_panels(panels(result), folder)
