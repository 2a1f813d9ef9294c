"""Overlay plots of a run (PNG): nondimensional angles, torques, tip signals, and the error.

System 1 is drawn solid, system 2 dashed on top: equivalent systems show one curve.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from equiv_bench.experiment.runner import RunResult

_TINY = 1e-18  # floor of the log-scale error plot


def _names(result: RunResult) -> dict[str, str]:
    return {label: side.name for label, side in result.prepared.sides.items()}


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _style(ax: plt.Axes, title: str, xlabel: str, ylabel: str, **legend: object) -> None:
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, **legend)


def _overlay(result: RunResult, channel: str, ylabel: str, title: str, path: Path, labels: list[str] | None = None) -> Path:
    nd1, nd2 = result.nondimensional["system1"], result.nondimensional["system2"]
    names = _names(result)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    n = nd1[channel].shape[1]
    for c in range(n):
        lab = labels[c] if labels else f"{channel} {c + 1}"
        (line,) = ax.plot(nd1["tau"], nd1[channel][:, c], lw=2.5, alpha=0.6, label=f"{lab}: {names['system1']}")
        ax.plot(nd2["tau"], nd2[channel][:, c], "--", color="k", lw=1.0, label=f"{lab}: {names['system2']}")
        line.set_zorder(1)
    _style(ax, title, r"nondimensional time $\tau = \Omega t$", ylabel, ncol=2)
    return _save(fig, path)


def _dimensional_torques(result: RunResult, path: Path) -> Path:
    """Paper Fig. 4: each system's torque against its own time, on its own axes."""
    names = _names(result)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, label in zip(axes, ("system1", "system2"), strict=True):
        tr = result.trajectories[label]
        for c in range(tr.u.shape[1]):
            ax.plot(tr.t, tr.u[:, c], label=f"joint {c + 1}")
        _style(ax, f"{names[label]} (g = {result.prepared.sides[label].gravity:.4g} m/s$^2$)", "time, s", "torque, N m")
    return _save(fig, path)


def _errors(result: RunResult, path: Path) -> Path:
    comp = result.comparison
    nd1 = result.nondimensional["system1"]
    keep = np.isin(nd1["tau"], comp.tau)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for name, v2 in comp.system2_on_grid.items():
        v1 = nd1[name][keep] if len(nd1[name]) != len(comp.tau) else nd1[name]
        err = np.max(np.abs(v2 - v1).reshape(len(comp.tau), -1), axis=1)
        ax.semilogy(comp.tau, np.maximum(err, _TINY), label=f"{name} (max {comp.errors[name].max_abs:.2e})")
    tol = result.prepared.experiment.channel_tolerances()["q"]
    ax.axhline(tol * comp.errors["q"].scale, color="r", ls=":", label="tolerance (joint angles)")
    verdict = "EQUIVALENT" if result.equivalent else "NOT equivalent"
    _style(ax, f"|system 2 - system 1|, nondimensional: {verdict}", r"$\tau$", "max abs error")
    return _save(fig, path)


def _compensation(result: RunResult, path: Path) -> Path | None:
    """Paper Fig. 10: the compensation torques F_x = F - w of each compensated system."""
    labels = [label for label, tr in result.trajectories.items() if "compensation" in tr.extra]
    if not labels:
        return None
    names = _names(result)
    fig, axes = plt.subplots(1, len(labels), figsize=(8 * len(labels), 4), squeeze=False)
    for ax, label in zip(axes[0], labels, strict=True):
        tr = result.trajectories[label]
        for c in range(tr.u.shape[1]):
            ax.plot(tr.t, tr.extra["compensation"][:, c], label=f"joint {c + 1}: $F_x$ (compensation)")
            ax.plot(tr.t, tr.extra["inner"][:, c], ":", label=f"joint {c + 1}: $w$ (controller)")
        _style(ax, f"{names[label]}: compensation torques (Eq. 26, Fig. 10)", "time, s", "torque, N m")
    return _save(fig, path)


def write_plots(result: RunResult, folder: Path) -> list[Path]:
    """All plots of a run; returns their paths."""
    paths = [
        _overlay(result, "q", r"joint angle $\hat q$, rad", "Joint angles (paper Fig. 3 / 8 / 9)", folder / "angles.png"),
        _overlay(
            result,
            "torque",
            r"torque $\hat H = H / (m_1 k_1^2 \Omega^2)$"
            if result.prepared.sides["system1"].nominal is not None and result.prepared.sides["system1"].nominal.kind == "rigid_arm"
            else r"torque $\hat H = H / (m l^2 \Omega^2)$"
            if result.prepared.sides["system1"].nominal is not None
            else r"torque $\hat H = H / (M L^2 \Omega^2)$",
            "Control torques, nondimensional (Fig. 4 / 7)",
            folder / "torques.png",
        ),
        _dimensional_torques(result, folder / "torques_dimensional.png"),
        _errors(result, folder / "error.png"),
    ]
    comp = _compensation(result, folder / "compensation.png")
    if comp is not None:
        paths.append(comp)
    nd1 = result.nondimensional["system1"]
    if "deflection" in nd1:
        xyz = ["x", "y", "z"]
        paths.append(
            _overlay(
                result,
                "deflection",
                "tip deflection / l (hub frame)",
                "Tip deflection (paper Fig. 5)",
                folder / "tip_deflection.png",
                ["axial", "horizontal", "vertical"],
            )
        )
        paths.append(_overlay(result, "tip", "tip position / l", "Tip position (paper Fig. 6)", folder / "tip_position.png", xyz))
    return paths
