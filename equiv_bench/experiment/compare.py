"""Nondimensional trajectories and their comparison on a common tau grid, channel by channel.

References (Sec. VI.A, VI.B): time by ``1/Omega`` (``tau = Omega t``); rates by ``Omega``;
torques by ``m1 k1^2 Omega^2`` for a rigid arm and ``m l^2 Omega^2`` for a flexible link
(``m`` the link mass); lengths by ``k1`` or ``l``. A model given as MJCF (any arm) uses its
reference mass ``M``, length ``L`` and time ``1/Omega`` (:mod:`equiv_bench.experiment.sources`):
a hinge's torque by ``M L^2 Omega^2``, a slide's position by ``L`` and its force by ``M L Omega^2``.

Every channel's error is reported absolute (nondimensional) and relative to the channel's
*scale* over the run: the larger of its range (max - min over time, largest over components)
and its peak magnitude, both on system 1. A nondimensional torque is of order 1e5 on the
flexible link, so only the relative error says whether two torques agree; the scale's peak
term keeps a torque that holds a load (a large constant) from looking noisy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from equiv_bench.experiment.objects import CONTACT, ORIENTATION, is_velocity_channel, object_channels, orientation_error
from equiv_bench.experiment.simulate import Trajectory
from equiv_bench.similitude.system import System


@dataclass(frozen=True)
class References:
    """Reference values that make a system's signals nondimensional.

    The controlled joints are hinges: their angles are dimensionless already.
    """

    Omega: float  #: 1/s
    length: float  #: m (k1, l, or an MJCF model's reference length)
    torque: float  #: N m

    @classmethod
    def of(cls, system: System) -> References:
        """The references of a system file's system (rigid arm or flexible link)."""
        Omega = system.value("Omega")
        if system.kind == "rigid_arm":
            length, mass = system.value("k1"), system.value("m1")
        else:
            length, mass = system.value("l"), system.value("m")
        return cls(Omega=Omega, length=length, torque=mass * length**2 * Omega**2)


def nondimensionalize(traj: Trajectory, refs: References, *, command: bool = False) -> dict[str, np.ndarray]:
    """Channels ``tau, q, qd, torque`` (and ``tip``, ``deflection``) made dimensionless.

    ``command``: also the controller's command, the inner law's output ``w`` under the
    compensation of Eq. 25 (logged as ``inner``), else the torque itself.
    """
    out = {
        "tau": traj.t * refs.Omega,
        "q": traj.q,
        "qd": traj.qd / refs.Omega,
        "torque": traj.u / refs.torque,
    }
    if command:
        out["command"] = traj.extra["inner"] / refs.torque if "inner" in traj.extra else out["torque"]
    if traj.tip is not None:
        out["tip"] = traj.tip / refs.length
    if traj.deflection is not None:
        out["deflection"] = traj.deflection / refs.length
    if traj.scene is not None and traj.qvel is not None and traj.qpos is not None:
        out |= object_channels(traj.scene, traj.qpos, traj.qvel, refs.length, refs.Omega)
        if traj.contact is not None:
            force = refs.torque / refs.length  # M L Omega^2
            for k, name in enumerate((*traj.scene.objects, "arm")):
                out[f"{CONTACT}{name}"] = traj.contact[:, k] / force
    return out


@dataclass(frozen=True)
class ChannelError:
    """One channel's error of system 2 against system 1 on the common grid."""

    max_abs: float  #: largest absolute nondimensional difference
    rms: float
    per_component_max: list[float]
    scale: float = 0.0  #: the channel's scale on system 1: max(range, peak magnitude)
    relative: float = 0.0  #: ``max_abs / scale`` (0 if both are 0, inf if only the scale is)
    at_tau: float = 0.0  #: where the largest difference occurs

    def to_dict(self) -> dict[str, object]:
        return {
            "max_abs": self.max_abs,
            "rms": self.rms,
            "per_component_max": self.per_component_max,
            "scale": self.scale,
            "relative": self.relative,
            "at_tau": self.at_tau,
        }


@dataclass(frozen=True)
class Comparison:
    """Errors of system 2 against system 1 on system 1's tau grid (inside the overlap)."""

    tau: np.ndarray
    system2_on_grid: dict[str, np.ndarray]
    errors: dict[str, ChannelError]

    def max_error(self, channel: str = "q") -> float:
        return self.errors[channel].max_abs

    def relative_error(self, channel: str) -> float:
        return self.errors[channel].relative


def resample(tau_from: np.ndarray, values: np.ndarray, tau_to: np.ndarray) -> np.ndarray:
    """Linear interpolation of every column onto ``tau_to`` (exact where the grids coincide)."""
    if values.ndim == 1:
        return np.interp(tau_to, tau_from, values)
    return np.stack([np.interp(tau_to, tau_from, values[:, c]) for c in range(values.shape[1])], axis=1)


def channel_scale(values: np.ndarray) -> float:
    """``max(range, peak |x|)`` of a channel: the largest over its components."""
    flat = values.reshape(len(values), -1)
    if flat.size == 0:
        return 0.0
    spread = float(np.max(flat.max(axis=0) - flat.min(axis=0)))
    return max(spread, float(np.max(np.abs(flat))))


def relative_to(error: float, scale: float) -> float:
    """``error / scale``, 0 when both vanish and inf when only the scale does."""
    if scale > 0:
        return error / scale
    return 0.0 if error == 0 else float("inf")


def channel_scales(nd: dict[str, np.ndarray]) -> dict[str, float]:
    """Each channel's scale on a run (:func:`channel_scale`); an uncontrolled joint's orientation 1 rad,
    its velocities at least the arm's joint-velocity scale, a contact force at least the arm's torque
    scale over the length (an object at rest would otherwise be judged against its own rounding)."""
    out = {}
    arm_qd = channel_scale(nd["qd"]) if "qd" in nd else 0.0
    arm_force = channel_scale(nd["torque"]) if "torque" in nd else 0.0
    for name, v in nd.items():
        if name == "tau":
            continue
        if name.endswith(ORIENTATION):
            out[name] = 1.0
        elif is_velocity_channel(name):
            out[name] = max(channel_scale(v), arm_qd)
        elif name.startswith(CONTACT):
            out[name] = max(channel_scale(v), arm_force)
        else:
            out[name] = channel_scale(v)
    return out


def compare(nd1: dict[str, np.ndarray], nd2: dict[str, np.ndarray], scales: dict[str, float] | None = None) -> Comparison:
    """Put system 2 on system 1's tau grid and measure every shared channel's error (an orientation's as
    the angle between the two, :func:`~equiv_bench.experiment.objects.orientation_error`), each relative to
    its scale on system 1 (``scales``: :func:`channel_scales` of ``nd1``, or given, e.g. of a whole run
    when ``nd1`` is a part of it)."""
    tau1, tau2 = nd1["tau"], nd2["tau"]
    # Grids that agree to rounding are taken as the same grid (no interpolation error).
    same = tau1.shape == tau2.shape and np.allclose(tau1, tau2, rtol=1e-12, atol=1e-12)
    keep = np.ones_like(tau1, dtype=bool) if same else (tau1 >= tau2[0] - 1e-12) & (tau1 <= tau2[-1] + 1e-12)
    tau = tau1[keep]
    if scales is None:
        scales = channel_scales({name: v if name == "tau" else v[keep] for name, v in nd1.items()})
    on_grid, errors = {}, {}
    for name, v1 in nd1.items():
        if name == "tau" or name not in nd2:
            continue
        v2 = nd2[name] if same else resample(tau2, nd2[name], tau)
        if name.endswith(ORIENTATION):
            v2 = v2 / np.linalg.norm(v2, axis=1, keepdims=True)
            diff = orientation_error(v1[keep], v2)[:, None]
        else:
            diff = v2 - v1[keep]
        on_grid[name] = v2
        flat = diff.reshape(len(tau), -1)
        if flat.size:
            row_max = np.max(np.abs(flat), axis=1)
            worst = int(np.argmax(row_max))
            max_abs, at = float(row_max[worst]), float(tau[worst])
        else:
            max_abs, at = 0.0, 0.0
        scale = scales[name]
        errors[name] = ChannelError(
            max_abs=max_abs,
            rms=float(np.sqrt(np.mean(flat**2))) if flat.size else 0.0,
            per_component_max=[float(x) for x in np.max(np.abs(flat), axis=0)] if flat.size else [],
            scale=scale,
            relative=relative_to(max_abs, scale),
            at_tau=at,
        )
    return Comparison(tau=tau, system2_on_grid=on_grid, errors=errors)
