"""Plots of a run (SVG): the nondimensional overlays, each system in its own units, and the error.

System 1 is drawn as a wide translucent line, system 2 as a thin dashed line of the same colour on
top: equivalent systems show one curve. Titles name the experiment and the quantity; a paper's
figure number belongs in a caption (the HTML report's, from the experiment's ``paper_figures``),
never in a title. The error plot draws each channel's running maximum, relative to the channel's
scale, with the channel's tolerance as a labelled line inside the axes and the legend outside
the data; a nondimensional torque whose scale is far from 1 is drawn relative to that scale.

What a run's plots cost is mostly text (tick labels, titles, legends), so they are drawn the
cheap way, as measured (benchmarks/front_door.py): SVG with the text kept as text (no glyph
rasterised; half the cost of PNG, and vector graphics for a paper); margins are fixed (a layout
engine measures every text a second time); labels are plain Unicode text, not mathtext; and a line is drawn through at most about :data:`MAX_LINE_POINTS` of its points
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
from matplotlib.backends.backend_svg import FigureCanvasSVG
from matplotlib.figure import Figure, SubFigure
from matplotlib.ticker import LogFormatter

from equiv_bench.experiment.runner import RunResult
from equiv_bench.experiment.verdict import CHANNEL_LABELS

#: Floor of the log-scale error plot (a difference of exactly 0 has no logarithm).
FLOOR = 1e-18
#: A line keeps the extremes of this many runs of samples (the plots are about 900 pixels wide).
MAX_LINE_POINTS = 1000
#: A nondimensional channel whose scale is outside this range is drawn relative to its scale.
READABLE = (1e-2, 1e2)
TAU = "nondimensional time τ = Ω t"
#: Fixed margins (fractions of a panel) for the title, the axis labels and tick labels of up to
#: about eight characters, and a legend beside the axes (a layout engine, ``tight_layout``,
#: measured every text twice and took a third of the plotting time).
MARGINS: dict[str, float] = {"left": 0.09, "right": 0.74, "bottom": 0.13, "top": 0.9, "wspace": 0.3}
#: Dots per inch of a figure (its SVG size in pixels: figsize x DPI).
DPI = 110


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


def running_max(values: np.ndarray) -> np.ndarray:
    """The envelope of a non-negative signal: its largest value so far."""
    return np.maximum.accumulate(values) if len(values) else values


def _line(ax: Axes, x: np.ndarray, y: np.ndarray, *args: object, **kwargs: object) -> Any:
    """``ax.plot`` of the :func:`thin` points of ``y`` against ``x``."""
    keep = thin(y)
    return ax.plot(x[keep], y[keep], *args, **kwargs)[0]


def _style(ax: Axes, title: str, xlabel: str, ylabel: str, *, outside: bool = True) -> None:
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    if outside:  # the legend beside the axes, off the data
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    else:
        ax.legend(fontsize=7)


@dataclass(frozen=True)
class Panel:
    """One PNG of a run: its name, its size in inches, what draws it on a sub-figure, and its caption."""

    name: str
    size: tuple[float, float]
    draw: Callable[[SubFigure], None]
    caption: str
    margins: dict[str, float] | None = None  #: default :data:`MARGINS`


@dataclass(frozen=True)
class Plot:
    """A written plot (SVG): its file, what it shows, and the paper figure it reproduces (for captions)."""

    path: Path
    caption: str
    paper_figure: str | None = None


class _Panels:
    """The plots of one run, each a :class:`Panel`."""

    def __init__(self, result: RunResult) -> None:
        self.r = result
        self.exp = result.prepared.experiment.name
        self.names = {label: side.name for label, side in result.prepared.sides.items()}
        self.joints = list(result.prepared.sides["system1"].joints.names)

    def overlay(self, name: str, channel: str, quantity: str, ylabel: str, components: list[str]) -> Panel:
        nd1, nd2 = self.r.nondimensional["system1"], self.r.nondimensional["system2"]
        scale = self.r.comparison.errors[channel].scale if channel in self.r.comparison.errors else 1.0
        relative = channel == "torque" and scale > 0 and not READABLE[0] <= scale <= READABLE[1]
        k = 1.0 / scale if relative else 1.0
        label = f"{ylabel} / {scale:.3g} (its scale)" if relative else ylabel

        def draw(fig: SubFigure) -> None:
            ax = fig.subplots()
            for c, comp in enumerate(components):
                line = _line(ax, nd1["tau"], k * nd1[channel][:, c], lw=3, alpha=0.45, label=f"{comp}: {self.names['system1']}")
                _line(ax, nd2["tau"], k * nd2[channel][:, c], "--", color=line.get_color(), lw=1.1, label=f"{comp}: {self.names['system2']}")
            _style(ax, f"{self.exp}: {quantity}", TAU, label)

        caption = f"{quantity} of both systems against tau (system 1 wide, system 2 dashed on top)"
        if relative:
            caption += f", relative to the channel's scale {scale:.3g}"
        return Panel(name, (9, 4.2), draw, caption)

    def error(self) -> Panel:
        """Each channel's running maximum of |system 2 - system 1| / scale, with its tolerance."""
        comp, nd1 = self.r.comparison, self.r.nondimensional["system1"]
        keep = np.isin(nd1["tau"], comp.tau) if len(nd1["tau"]) != len(comp.tau) else slice(None)
        channels = self.r.verdict.channels

        def draw(fig: SubFigure) -> None:
            ax = fig.subplots()
            colors: dict[str, Any] = {}
            for channel, verdict in channels.items():
                v2, v1 = comp.system2_on_grid[channel], nd1[channel][keep]
                err = np.max(np.abs(v2 - v1).reshape(len(comp.tau), -1), axis=1) / max(verdict.scale, 1e-300)
                env = np.maximum(running_max(err), FLOOR)
                colors[channel] = _line(ax, comp.tau, env, lw=1.8, label=f"{CHANNEL_LABELS[channel]} (max {verdict.relative:.1e})").get_color()
            ax.set_yscale("log")
            ax.yaxis.set_major_formatter(LogFormatter(labelOnlyBase=True))  # 1e-16: plain text (mathtext labels cost 0.08 s a plot)
            by_tolerance: dict[float, list[str]] = {}
            for channel, verdict in channels.items():
                by_tolerance.setdefault(verdict.tolerance, []).append(channel)
            for tol, chans in by_tolerance.items():
                color = colors[chans[0]] if len(chans) == 1 else "0.25"
                which = CHANNEL_LABELS[chans[0]] if len(chans) == 1 else "every channel"
                ax.axhline(tol, color=color, ls=":", lw=1.3)
                ax.annotate(f"tolerance of {which}: {tol:g}", xy=(0.01, tol), xycoords=("axes fraction", "data"), xytext=(0, 3),
                            textcoords="offset points", fontsize=7, color=color, va="bottom")  # fmt: skip
            ax.set_ylim(top=max(ax.get_ylim()[1], 30 * max(by_tolerance)))
            verdict = "EQUIVALENT" if self.r.equivalent else "NOT EQUIVALENT"
            _style(ax, f"{self.exp}: largest error so far, relative to each channel's scale ({verdict})", TAU, "running max |x2 - x1| / scale")

        return Panel("error", (9, 4.2), draw, "each channel's running maximum of |system 2 - system 1| relative to its scale, with its tolerance (dotted)")

    def difference(self) -> Panel:
        """The joint angles' difference q_hat_2 - q_hat_1 per joint, linear, with the tolerance band (tolerance x scale)."""
        comp, nd1 = self.r.comparison, self.r.nondimensional["system1"]
        keep = np.isin(nd1["tau"], comp.tau) if len(nd1["tau"]) != len(comp.tau) else slice(None)
        verdict = self.r.verdict.channels["q"]

        def draw(fig: SubFigure) -> None:
            ax = fig.subplots()
            diff = comp.system2_on_grid["q"] - nd1["q"][keep]
            for c in range(diff.shape[1]):
                _line(ax, comp.tau, diff[:, c], lw=1.4, label=f"{self.joints[c]} (max |.| {np.abs(diff[:, c]).max():.3g} rad)")
            band = verdict.tolerance * verdict.scale
            if band >= 1e-3 * max(float(np.abs(diff).max()), 1e-300):
                ax.axhspan(-band, band, color="0.85", zorder=0, label=f"tolerance ±{band:.3g} rad")
            ax.axhline(0.0, color="0.4", lw=0.8)
            _style(ax, f"{self.exp}: joint-angle difference, system 2 - system 1", TAU, "q_hat_2 - q_hat_1, rad")

        return Panel("difference", (9, 3.6), draw, "the joint angles' difference of system 2 from system 1 per joint (linear), with the tolerance band where it is visible")

    def dimensional_torques(self) -> Panel:
        """Each system's torque against its own time, in its own units."""

        def draw(fig: SubFigure) -> None:
            axes = fig.subplots(1, 2)
            for ax, label in zip(axes, ("system1", "system2"), strict=True):
                tr = self.r.trajectories[label]
                for c in range(tr.u.shape[1]):
                    _line(ax, tr.t, tr.u[:, c], label=self.joints[c])
                side = self.r.prepared.sides[label]
                _style(ax, f"{self.exp}: {self.names[label]} (g = {side.gravity:.4g} m/s²)", "time, s", "actuator torque, N m", outside=False)

        return Panel("torques_dimensional", (11, 4), draw, "actuator torques of each system against its own time, in N m",
                     {**MARGINS, "left": 0.07, "right": 0.98})  # fmt: skip

    def compensation(self) -> Panel | None:
        """The compensation torques F_x = F - w of each compensated system (Eq. 26)."""
        labels = [label for label, tr in self.r.trajectories.items() if "compensation" in tr.extra]
        if not labels:
            return None

        def draw(fig: SubFigure) -> None:
            axes = fig.subplots(1, len(labels), squeeze=False)
            for ax, label in zip(axes[0], labels, strict=True):
                tr = self.r.trajectories[label]
                for c in range(tr.u.shape[1]):
                    _line(ax, tr.t, tr.extra["compensation"][:, c], label=f"{self.joints[c]}: Fx (compensation)")
                    _line(ax, tr.t, tr.extra["inner"][:, c], ":", label=f"{self.joints[c]}: w (controller)")
                _style(ax, f"{self.exp}: {self.names[label]}, compensation torques (Eq. 26)", "time, s", "torque, N m")

        return Panel("compensation", (9 * len(labels), 4), draw, "the compensation torque F_x = F - w (Eq. 26) beside the controller's command w")


def panels(result: RunResult) -> list[Panel]:
    """The plots of a run, in the order they decide: the error against the tolerance, the
    difference per joint, the overlays, then the compensation and tip signals it has."""
    p = _Panels(result)
    kind = result.prepared.sides["system1"].nominal.kind if result.prepared.sides["system1"].nominal is not None else "mjcf"
    torque_ref = {"rigid_arm": "m1 k1² Ω²", "flexible_link": "m l² Ω²"}.get(kind, "M L² Ω²")
    out = [
        p.error(),
        p.difference(),
        p.overlay("angles", "q", "joint angles", "joint angle q, rad", p.joints),
        p.overlay("torques", "torque", "actuator torques, nondimensional", f"torque H / ({torque_ref})", p.joints),
        p.dimensional_torques(),
    ]
    comp = p.compensation()
    if comp is not None:
        out.append(comp)
    if "deflection" in result.nondimensional["system1"]:
        out.append(p.overlay("tip_deflection", "deflection", "tip deflection in the hub frame", "tip deflection / l", ["axial", "horizontal", "vertical"]))
        out.append(p.overlay("tip_position", "tip", "tip position", "tip position / l", ["x", "y", "z"]))
    return out


def draw_panels(items: list[Panel], folder: Path) -> list[Path]:
    """Draw each panel on a figure of its own and write it as ``<name>.svg``.

    SVG with text kept as text (``svg.fonttype: none``): no glyph is rasterised, so a plot costs
    half of a PNG (benchmarks/front_door.py), stays sharp at any size in a paper, and a browser
    shows it as it is (the HTML page embeds it)."""
    import matplotlib

    paths = []
    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": "equiv-bench"}):
        for p in items:
            fig = Figure(figsize=p.size, dpi=DPI)
            p.draw(fig)
            fig.subplots_adjust(**(p.margins or MARGINS))
            path = folder / f"{p.name}.svg"
            FigureCanvasSVG(fig).print_svg(path, metadata={"Date": None})
            paths.append(path)
    return paths


def write_plots(result: RunResult, folder: Path) -> list[Plot]:
    """All plots of a run (:func:`panels`), written into ``folder``."""
    items = panels(result)
    figures = result.prepared.experiment.paper_figures
    return [Plot(path, p.caption, figures.get(p.name)) for p, path in zip(items, draw_panels(items, folder), strict=True)]
