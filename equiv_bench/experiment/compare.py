"""Nondimensional trajectories and their comparison on a common tau grid.

References (Sec. VI.A, VI.B): time by ``1/Omega`` (``tau = Omega t``); rates by ``Omega``;
torques by ``m1 k1^2 Omega^2`` for a rigid arm and ``m l^2 Omega^2`` for a flexible link
(``m`` the link mass); lengths by ``k1`` or ``l``. Two systems are equivalent when their
nondimensional joint angles agree to the tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from equiv_bench.experiment.simulate import Trajectory
from equiv_bench.similitude.system import System


@dataclass(frozen=True)
class References:
    """Reference values that make a system's signals nondimensional."""

    Omega: float  #: 1/s
    length: float  #: m (k1 or l)
    torque: float  #: N m

    @classmethod
    def of(cls, system: System) -> References:
        Omega = system.value("Omega")
        if system.kind == "rigid_arm":
            length, mass = system.value("k1"), system.value("m1")
        else:
            length, mass = system.value("l"), system.value("m")
        return cls(Omega=Omega, length=length, torque=mass * length**2 * Omega**2)


def nondimensionalize(traj: Trajectory, refs: References) -> dict[str, np.ndarray]:
    """Channels ``tau, q, qd, torque`` (and ``tip``, ``deflection``) made dimensionless."""
    out = {
        "tau": traj.t * refs.Omega,
        "q": traj.q,
        "qd": traj.qd / refs.Omega,
        "torque": traj.u / refs.torque,
    }
    if traj.tip is not None:
        out["tip"] = traj.tip / refs.length
    if traj.deflection is not None:
        out["deflection"] = traj.deflection / refs.length
    return out


@dataclass(frozen=True)
class ChannelError:
    max_abs: float
    rms: float
    per_component_max: list[float]


@dataclass(frozen=True)
class Comparison:
    """Errors of system 2 against system 1 on system 1's tau grid (inside the overlap)."""

    tau: np.ndarray
    system2_on_grid: dict[str, np.ndarray]
    errors: dict[str, ChannelError]

    def max_error(self, channel: str = "q") -> float:
        return self.errors[channel].max_abs


def resample(tau_from: np.ndarray, values: np.ndarray, tau_to: np.ndarray) -> np.ndarray:
    """Linear interpolation of every column onto ``tau_to`` (exact where the grids coincide)."""
    if values.ndim == 1:
        return np.interp(tau_to, tau_from, values)
    return np.stack([np.interp(tau_to, tau_from, values[:, c]) for c in range(values.shape[1])], axis=1)


def compare(nd1: dict[str, np.ndarray], nd2: dict[str, np.ndarray]) -> Comparison:
    """Put system 2 on system 1's tau grid and measure every shared channel's error."""
    tau1, tau2 = nd1["tau"], nd2["tau"]
    # Grids that agree to rounding are taken as the same grid (no interpolation error).
    same = tau1.shape == tau2.shape and np.allclose(tau1, tau2, rtol=1e-12, atol=1e-12)
    keep = np.ones_like(tau1, dtype=bool) if same else (tau1 >= tau2[0] - 1e-12) & (tau1 <= tau2[-1] + 1e-12)
    tau = tau1[keep]
    on_grid, errors = {}, {}
    for name, v1 in nd1.items():
        if name == "tau" or name not in nd2:
            continue
        v2 = nd2[name] if same else resample(tau2, nd2[name], tau)
        diff = v2 - v1[keep]
        on_grid[name] = v2
        flat = diff.reshape(len(tau), -1)
        errors[name] = ChannelError(
            max_abs=float(np.max(np.abs(flat))) if flat.size else 0.0,
            rms=float(np.sqrt(np.mean(flat**2))) if flat.size else 0.0,
            per_component_max=[float(x) for x in np.max(np.abs(flat), axis=0)],
        )
    return Comparison(tau=tau, system2_on_grid=on_grid, errors=errors)
