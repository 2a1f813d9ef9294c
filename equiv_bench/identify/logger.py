"""A real robot's data logger, simulated: what it writes of a run, with its own imperfections.

The controller reads its sensors on time (:mod:`~equiv_bench.identify.timing`); the logger that
records the run is another process on the robot's computer, and what it writes is what a
prototype's log looks like (a recipe's ``logger:`` section, :mod:`~equiv_bench.identify.synthetic`):

- **rows** at a median period ``1 / rate``, each period jittered by ``+-jitter`` of itself and,
  with probability ``late``, a late row after up to ``late_max`` (the scheduler was busy);
- **stale rows**: with probability ``stale`` a row repeats the previous row's values under its new
  time stamp (nothing new had arrived);
- **gaps**: nothing written from each of ``gaps`` (s) for ``gap`` (s);
- the **angles** as the encoders read them (their offset, noise and resolution, as the
  controller's sensor), the **velocities** if asked;
- the **torque**: the controller's latest command (``commanded``) or what joint torque sensors
  measure (``measured``): the torque each joint transmits to its link, ``M_link(q) qdd + c(q, qd)``
  without the rotor's inertia (armature) and the gearbox's friction, which act before the
  sensor (or, ``friction_seen``, with the joints' damping and friction: sensors before the
  bearings); with its noise, resolution and a bias per joint.

Every row's values come from the true run at that instant (the physics step containing it).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from equiv_bench.identify.logs import Channel, Log
from equiv_bench.identify.timing import Sensor


@dataclass(frozen=True)
class Logger:
    """What the logger writes (module docstring); every time in s, SI values."""

    rate: float  #: Hz, median
    jitter: float = 0.0  #: +- relative jitter of each period
    late: float = 0.0  #: probability of a late row
    late_max: float = 0.0  #: s, at most this late
    stale: float = 0.0  #: probability of a stale row
    gaps: tuple[float, ...] = ()  #: s, where a gap starts
    gap: float = 0.0  #: s, each gap's length
    torque: str = "commanded"  #: or "measured"
    torque_noise: float = 0.0  #: N m std (measured)
    torque_resolution: float = 0.0  #: N m (measured)
    torque_bias: tuple[float, ...] = ()  #: N m per joint (measured)
    friction_seen: bool = False  #: measured: the sensors see the joints' damping and friction too
    velocities: bool = False

    def instants(self, t0: float, t1: float, rng: np.random.Generator) -> np.ndarray:
        """The rows' time stamps in ``[t0, t1]``."""
        period = 1.0 / self.rate
        out, t = [], t0
        while t <= t1:
            out.append(t)
            step = period * (1 + rng.uniform(-self.jitter, self.jitter)) if self.jitter else period
            if self.late and rng.uniform() < self.late:
                step = rng.uniform(period, max(self.late_max, period))
            t += step
        stamps = np.array(out)
        for start in self.gaps:
            stamps = stamps[(stamps < start) | (stamps >= start + self.gap)]
        return stamps

    def write(self, t: np.ndarray, q: np.ndarray, qd: np.ndarray, command_t: np.ndarray, command_u: np.ndarray,
              link_torque: np.ndarray | None, sensor: Sensor, rng: np.random.Generator, source: str) -> Log:  # fmt: skip
        """The log of a run whose true state is ``q``, ``qd`` at the physics instants ``t`` (the step's start)."""
        stamps = self.instants(float(t[0]), float(t[-1]), rng)
        k = np.clip(np.searchsorted(t, stamps, side="right") - 1, 0, len(t) - 1)
        q_read = np.stack([sensor.read(q[i], rng) for i in k])
        qd_read = qd[k] + 0.0
        if self.torque == "measured":
            assert link_torque is not None
            tau = link_torque[k] + (np.asarray(self.torque_bias)[None, :] if self.torque_bias else 0.0)
            if self.torque_noise > 0:
                tau = tau + rng.normal(0.0, self.torque_noise, tau.shape)
            if self.torque_resolution > 0:
                tau = np.round(tau / self.torque_resolution) * self.torque_resolution
        else:
            c = np.clip(np.searchsorted(command_t, stamps, side="right") - 1, 0, len(command_t) - 1)
            tau = command_u[c]
        if self.stale:
            for i in np.flatnonzero(rng.uniform(size=len(stamps)) < self.stale):
                if i > 0:
                    q_read[i], qd_read[i], tau[i] = q_read[i - 1], qd_read[i - 1], tau[i - 1]
        qd_channel = Channel(stamps, qd_read) if self.velocities else None
        return Log(source=source, q=Channel(stamps, q_read), tau=Channel(stamps, np.asarray(tau, dtype=float)), qd=qd_channel)


def link_torques(model: mujoco.MjModel, joints: object, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """``(N, n)`` what joint torque sensors measure: the rigid-body inverse dynamics without armature, damping and friction."""
    import copy

    from equiv_bench.identify.inverse import Kinematics, inverse_torque

    m = copy.copy(model)
    m.dof_armature[:] = 0.0
    m.dof_damping[:] = 0.0
    return inverse_torque(m, joints, Kinematics(np.arange(len(q)), q, qd, qdd, q * 0, q * 0))
