"""A controller as a built prototype runs it: its own sample period, encoder readings, a transport delay.

:class:`Timed` wraps any :class:`~equiv_bench.control.Controller` and is called at every physics
step (``sample_steps = 1``). Each step it

1. samples the sensors when their instant has come (angle: true angle plus Gaussian noise, then
   rounded to the encoder's resolution; velocity: true velocity plus noise), holding the last
   reading in between;
2. runs the law on the latest readings when its own sample instant has come, and records the
   command with its time stamp (what a log's ``tau`` columns hold);
3. applies the command delayed by the transport delay ``d`` (before the first command: the
   first, as if the law had held the arm at rest before the log began), averaged over the step:
   ``u_k = (1/h) int_{t_k}^{t_k + h} u_cmd(s - d) ds`` (exact for a held command, any ``d``;
   the identification model applies the logged command the same way, :mod:`~equiv_bench.identify.fit`).

The readings and commands it records are the log (:meth:`Timed.log`).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from equiv_bench.control.base import Controller, Target
from equiv_bench.identify.logs import Channel, Log


def _next_instant(instant: float, period: float, now: float) -> float:
    """The first of ``instant + k period`` (k = 1, 2, ...) after ``now``: the next sample instant
    on the same grid, found in one step however many periods ``now`` is past ``instant``."""
    k = max(1, math.floor((now - instant) / period) + 1)
    nxt = instant + k * period
    while nxt <= now:  # rounding of the floor
        nxt += period
    return nxt


@dataclass(frozen=True)
class Sensor:
    """A sampled measurement: ``rate`` (Hz; 0 = every physics step), Gaussian ``noise`` (SI std), ``resolution``
    (0 = none), a constant ``offset`` per joint (an encoder zeroed off: the reading minus the true value)."""

    rate: float = 0.0
    noise: float = 0.0
    resolution: float = 0.0
    phase: float = 0.0  #: s, the first sample instant
    offset: tuple[float, ...] = ()  #: per joint (empty: none)

    def read(self, true: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        value = true + np.asarray(self.offset) if self.offset else true
        value = value + rng.normal(0.0, self.noise, true.shape) if self.noise > 0 else value.copy()
        if self.resolution > 0:
            value = np.round(value / self.resolution) * self.resolution
        return value


@dataclass(frozen=True)
class Timing:
    """A prototype's controller hardware: law sample period (s; ``None``: every physics step), delay (s), sensors."""

    period: float | None = None
    delay: float = 0.0
    q: Sensor | None = None  #: ``None``: the law reads the exact angle
    qd: Sensor | None = None  #: ``None``: the exact velocity (sampled with ``q`` when both are given)


class Timed(Controller):
    """``inner`` at its own period, on sensor readings, its command acting ``delay`` later (module docstring)."""

    PARAMS: ClassVar = {}
    OPTIONAL: ClassVar = {}
    logged: ClassVar[tuple[str, ...]] = ("command",)

    def __init__(self, inner: Controller, timing: Timing, h: float, rng: np.random.Generator | None = None) -> None:
        self.inner = inner
        self.timing = timing
        self.h = h
        self.rng = rng if rng is not None else np.random.default_rng(0)
        super().__init__({}, inner.n_joints, joints=inner.joints)

    def reset(self) -> None:
        if not hasattr(self, "inner"):
            return
        self.inner.reset()
        n = self.n_joints
        self.cmd_t: list[float] = []
        self.cmd_u: list[np.ndarray] = []
        self.q_t: list[float] = []
        self.q_v: list[np.ndarray] = []
        self.qd_v: list[np.ndarray] = []
        q = self.timing.q
        self._next_sensor = q.phase if q is not None else 0.0
        self._next_cmd = 0.0
        self._q_read = np.zeros(n)
        self._qd_read = np.zeros(n)
        self.last = {"command": np.zeros(n)}

    def _sense(self, t: float, q: np.ndarray, qd: np.ndarray) -> None:
        qs, qds = self.timing.q, self.timing.qd
        if qs is None:
            self._q_read = q.copy()
            self._qd_read = qd.copy() if qds is None else qds.read(qd, self.rng)
            return
        tol = 1e-9 * max(self.h, 1e-12)
        if t >= self._next_sensor - tol:
            self._q_read = qs.read(q, self.rng)
            self._qd_read = qds.read(qd, self.rng) if qds is not None else qd.copy()
            self.q_t.append(t)
            self.q_v.append(self._q_read)
            self.qd_v.append(self._qd_read)
            period = 1.0 / qs.rate if qs.rate > 0 else self.h
            self._next_sensor = _next_instant(self._next_sensor, period, t + tol)

    def _held_average(self, a: float, b: float) -> np.ndarray:
        """Mean of the held command over ``[a, b]``; before the first command, the first (the law
        ran before the log began: the arm was held at rest where it starts)."""
        k = bisect.bisect_right(self.cmd_t, a) - 1
        if k + 1 >= len(self.cmd_t) or self.cmd_t[k + 1] >= b:  # one command over the whole step (nearly always)
            return self.cmd_u[max(k, 0)]
        out = np.zeros(self.n_joints)
        s = a
        while s < b:
            end = self.cmd_t[k + 1] if k + 1 < len(self.cmd_t) else np.inf
            e = min(b, end)
            out += self.cmd_u[max(k, 0)] * (e - s)
            s, k = e, k + 1
        return out / (b - a)

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        self._sense(t, q, qd)
        tol = 1e-9 * max(self.h, 1e-12)
        period = self.timing.period or self.h
        if t >= self._next_cmd - tol:
            u = np.array(self.inner(t, self._q_read, self._qd_read, target, period), dtype=float)
            self.cmd_t.append(t)
            self.cmd_u.append(u)
            self.last = {"command": u}
            self._next_cmd = _next_instant(self._next_cmd, period, t + tol)
        d = self.timing.delay
        return self._held_average(t - d, t - d + self.h)

    def log(self, source: str) -> Log:
        """What the prototype's logger recorded: the sensor readings and the commands, with their time stamps."""
        tau = Channel(np.array(self.cmd_t), np.array(self.cmd_u))
        if self.timing.q is None:
            raise ValueError("no sensors: nothing was logged")
        q = Channel(np.array(self.q_t), np.array(self.q_v))
        qd = Channel(q.t, np.array(self.qd_v)) if self.timing.qd is not None else None
        return Log(source=source, q=q, tau=tau, qd=qd)
