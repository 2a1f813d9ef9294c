"""Plots of a run (PNG): the nondimensional overlays, each system in its own units, and the error.

System 1 is drawn as a wide translucent line, system 2 as a thin dashed line on top: equivalent
systems show one curve. Titles name the experiment and the quantity; a paper's figure number
belongs in a caption (the HTML report's), never in a title. Lines are decimated to at most
:data:`MAX_POINTS` points (a line cannot show more at these sizes); the error plot draws each
channel's running maximum, relative to the channel's scale, beside the channel's tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from equiv_bench.experiment.runner import RunResult
from equiv_bench.experiment.verdict import CHANNEL_LABELS

#: Most points drawn per line.
MAX_POINTS = 1500
#: Floor of the log-scale error plot (a difference of exactly 0 has no logarithm).
FLOOR = 1e-18
#: A nondimensional channel whose scale is outside this range is drawn relative to its scale.
READABLE = (1e-2, 1e2)
_TAU = r"nondimensional time $\tau = \Omega t$"


@dataclass(frozen=True)
class Plot:
    """A written plot: file, what it shows, and the paper figure it reproduces (for captions)."""

    path: Path
    caption: str
    paper_figure: str | None = None


def decimated(x: np.ndarray, *ys: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray, ...]:
    """Every ``k``-th row (and the last) so that at most about ``max_points`` remain."""
    n = len(x)
    if n <= max_points:
        return (x, *ys)
    idx = np.unique(np.append(np.arange(0, n, int(np.ceil(n / max_points))), n - 1))
    return (x[idx], *(y[idx] for y in ys))


def running_max(values: np.ndarray) -> np.ndarray:
    """The envelope of a non-negative signal: its largest value so far."""
    return np.maximum.accumulate(values) if len(values) else values


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path


def _finish(ax: plt.Axes, title: str, xlabel: str, ylabel: str, *, outside: bool = False) -> None:
    ax.set_title(title, fontsize=11)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    if outside:  # the legend beside the axes, off the data
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    else:
        ax.legend(fontsize=8)


class _Plotter:
    def __init__(self, result: RunResult, folder: Path) -> None:
        self.r, self.folder = result, folder
        self.exp = result.prepared.experiment.name
        self.names = {label: side.name for label, side in result.prepared.sides.items()}
        self.figures = result.prepared.experiment.paper_figures

    def plot(self, name: str, caption: str, fig: plt.Figure) -> Plot:
        return Plot(_save(fig, self.folder / f"{name}.png"), caption, self.figures.get(name))

    def overlay(self, name: str, channel: str, quantity: str, ylabel: str, components: list[str]) -> Plot:
        nd1, nd2 = self.r.nondimensional["system1"], self.r.nondimensional["system2"]
        scale = self.r.comparison.errors[channel].scale if channel in self.r.comparison.errors else 1.0
        relative = channel == "torque" and scale > 0 and not READABLE[0] <= scale <= READABLE[1]
        k = 1.0 / scale if relative else 1.0
        if relative:
            ylabel = f"{ylabel} / {scale:.3g} (its scale)"
        fig, ax = plt.subplots(figsize=(8.5, 4.2))
        x1, y1 = decimated(nd1["tau"], nd1[channel])
        x2, y2 = decimated(nd2["tau"], nd2[channel])
        for c, comp in enumerate(components):
            (line,) = ax.plot(x1, k * y1[:, c], lw=3, alpha=0.45, label=f"{comp}: {self.names['system1']}")
            ax.plot(x2, k * y2[:, c], "--", color=line.get_color(), lw=1.1, label=f"{comp}: {self.names['system2']}")
        _finish(ax, f"{self.exp}: {quantity}", _TAU, ylabel, outside=True)
        what = f"{quantity} of both systems against tau (system 1 wide, system 2 dashed on top)"
        return self.plot(name, what + (f", relative to the channel's scale {scale:.3g}" if relative else ""), fig)

    def error(self) -> Plot:
        """Each channel's running maximum of |system 2 - system 1| / scale, with its tolerance."""
        comp, nd1 = self.r.comparison, self.r.nondimensional["system1"]
        keep = np.isin(nd1["tau"], comp.tau) if len(nd1["tau"]) != len(comp.tau) else slice(None)
        fig, ax = plt.subplots(figsize=(8.5, 4.2))
        colors: dict[str, str] = {}
        for channel, verdict in self.r.verdict.channels.items():
            v2, v1 = comp.system2_on_grid[channel], nd1[channel][keep]
            err = np.max(np.abs(v2 - v1).reshape(len(comp.tau), -1), axis=1) / max(verdict.scale, 1e-300)
            tau, env = decimated(comp.tau, np.maximum(running_max(err), FLOOR))
            (line,) = ax.semilogy(tau, env, lw=1.8, label=f"{CHANNEL_LABELS[channel]} (max {verdict.relative:.1e})")
            colors[channel] = line.get_color()
        by_tolerance: dict[float, list[str]] = {}
        for channel, verdict in self.r.verdict.channels.items():
            by_tolerance.setdefault(verdict.tolerance, []).append(channel)
        for tol, channels in by_tolerance.items():
            color = colors[channels[0]] if len(channels) == 1 else "0.25"
            which = CHANNEL_LABELS[channels[0]] if len(channels) == 1 else "every channel"
            ax.axhline(tol, color=color, ls=":", lw=1.3)
            ax.annotate(f"tolerance of {which}: {tol:g}", xy=(0.01, tol), xycoords=("axes fraction", "data"), xytext=(0, 3),
                        textcoords="offset points", fontsize=8, color=color, va="bottom")  # fmt: skip
        top = max(by_tolerance)
        ax.set_ylim(top=max(ax.get_ylim()[1], 30 * top))
        verdict = "EQUIVALENT" if self.r.equivalent else "NOT EQUIVALENT"
        _finish(ax, f"{self.exp}: largest error so far, relative to each channel's scale ({verdict})", _TAU,
                "running max |x2 - x1| / scale", outside=True)  # fmt: skip
        return self.plot("error", "each channel's running maximum of |system 2 - system 1| relative to its scale, with its tolerance (dotted)", fig)

    def dimensional_torques(self) -> Plot:
        """Each system's torque against its own time, in its own units."""
        fig, axes = plt.subplots(1, 2, figsize=(11, 4))
        for ax, label in zip(axes, ("system1", "system2"), strict=True):
            tr = self.r.trajectories[label]
            t, u = decimated(tr.t, tr.u)
            joints = self.r.prepared.sides[label].joints.names
            for c in range(u.shape[1]):
                ax.plot(t, u[:, c], label=joints[c])
            side = self.r.prepared.sides[label]
            _finish(ax, f"{self.names[label]} (g = {side.gravity:.4g} m/s$^2$)", "time, s", "actuator torque, N m")
        fig.suptitle(f"{self.exp}: actuator torques, each system in its own units", fontsize=11)
        return self.plot("torques_dimensional", "actuator torques of each system against its own time, in N m", fig)

    def compensation(self) -> Plot | None:
        """The compensation torques F_x = F - w of each compensated system (Eq. 26)."""
        labels = [label for label, tr in self.r.trajectories.items() if "compensation" in tr.extra]
        if not labels:
            return None
        fig, axes = plt.subplots(1, len(labels), figsize=(8.5 * len(labels), 4), squeeze=False)
        for ax, label in zip(axes[0], labels, strict=True):
            tr = self.r.trajectories[label]
            t, fx, w = decimated(tr.t, tr.extra["compensation"], tr.extra["inner"])
            for c in range(fx.shape[1]):
                ax.plot(t, fx[:, c], label=f"joint {c + 1}: $F_x$ (compensation)")
                ax.plot(t, w[:, c], ":", label=f"joint {c + 1}: $w$ (controller)")
            _finish(ax, f"{self.names[label]}: compensation torques (Eq. 26)", "time, s", "torque, N m")
        fig.suptitle(f"{self.exp}: compensation effort", fontsize=11)
        return self.plot("compensation", "the compensation torque F_x = F - w (Eq. 26) beside the controller's command w", fig)


def write_plots(result: RunResult, folder: Path) -> list[Plot]:
    """All plots of a run, written into ``folder``."""
    p = _Plotter(result, folder)
    joints = list(result.prepared.sides["system1"].joints.names)
    kind = result.prepared.sides["system1"].nominal.kind if result.prepared.sides["system1"].nominal is not None else "mjcf"
    torque_ref = {"rigid_arm": r"$m_1 k_1^2 \Omega^2$", "flexible_link": r"$m l^2 \Omega^2$"}.get(kind, r"$M L^2 \Omega^2$")
    plots = [
        p.overlay("angles", "q", "joint angles", r"joint angle $\hat q$, rad", joints),
        p.overlay("torques", "torque", "actuator torques, nondimensional", rf"torque $\hat H = H$ / {torque_ref}", joints),
        p.dimensional_torques(),
        p.error(),
    ]
    comp = p.compensation()
    if comp is not None:
        plots.append(comp)
    if "deflection" in result.nondimensional["system1"]:
        plots.append(p.overlay("tip_deflection", "deflection", "tip deflection in the hub frame", "tip deflection / l", ["axial", "horizontal", "vertical"]))
        plots.append(p.overlay("tip_position", "tip", "tip position", "tip position / l", ["x", "y", "z"]))
    return plots
