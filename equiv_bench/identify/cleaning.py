"""Logs as a real prototype writes them: jittered time stamps, stale repeated rows, gaps, quantised values.

:func:`clean` takes what :func:`~equiv_bench.identify.logs.read_log` read and makes it fit to
identify from, saying what it did (:class:`LogReport`, printed by ``identify`` and kept in
``identification.json``); nothing is dropped or changed silently:

- **Stale rows.** A logger that re-sends its last sample when no new one has come writes the same
  values again under a new time stamp. A row whose angles (and velocities) *and* torques all equal
  the row before's, to the last digit, is dropped as stale (an arm at rest with a quantised
  encoder still has a torque that moves; if it does not, dropping the copy loses nothing).
- **Gaps.** Where no sample came for more than :data:`GAP_PERIODS` median periods, the log is cut
  in two: identification never bridges a gap (a command held across it, a derivative through it).
  Pieces too short to use (:data:`MIN_SEGMENT` median periods) are dropped, and said.
- **Jitter** (irregular stamps) needs nothing: windows use the samples' own instants, and the
  measured-torque path resamples to a uniform grid at the median period (linear interpolation),
  said in the report.
- **Quantisation** is measured (the smallest step a column makes) and reported; the noise floor
  of the fit's checks takes it into account (:func:`equiv_bench.identify.identify.angle_noise`).
- **Values that cannot be what their unit says**: joint angles of more than :data:`MAX_ANGLE`
  rad in magnitude (a log in degrees labelled ``[rad]`` reads 90 "rad") are one error, before anything else.
- **Sampling too slow for the dynamics**: commands logged so seldom that they change by over
  :data:`HOLD_ERROR` of their range from one stamp to the next (:func:`hold_error`: a 50 Hz log of a
  1 kHz controller) cannot be held between stamps as the arm got them: one error before the fit
  (commanded torques; measured ones are interpolated, and their smoothing window must hold enough
  samples).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.identify.logs import Channel, Log

#: A pause of more than this many median sample periods is a gap: the log is cut there (shorter
#: ones, a late row after 8.8 periods at 1 kHz, are irregular sampling: interpolated over).
GAP_PERIODS = 20.0
#: A piece between gaps shorter than this many median periods is too short to use.
MIN_SEGMENT = 50
#: Largest joint angle (rad, in magnitude) a log's angle may be: 4 pi (two turns each way).
MAX_ANGLE = 4 * math.pi
#: Largest change of a logged command from one stamp to the next, relative to its range (:func:`hold_error`).
HOLD_ERROR = 0.1


@dataclass
class LogReport:
    """What :func:`clean` did to one log, in words and figures."""

    source: str
    rows: int
    stale_rows: int = 0
    gaps: list[tuple[float, float]] = field(default_factory=list)
    dropped_pieces: int = 0
    periods: tuple[float, float, float] = (math.nan, math.nan, math.nan)  #: min, median, max sample period of the angles (s)
    quantisation: dict[str, list[float]] = field(default_factory=dict)  #: the smallest step of each column (SI; 0: none seen)

    @property
    def jittered(self) -> bool:
        lo, med, hi = self.periods
        return math.isfinite(med) and (hi - lo) > 0.05 * med

    def lines(self) -> list[str]:
        lo, med, hi = self.periods
        out = [f"{self.source}: {self.rows} rows; angles every {med * 1e3:.3g} ms"
               + (f" (jittered: {lo * 1e3:.3g} to {hi * 1e3:.3g} ms)" if self.jittered else "")]  # fmt: skip
        if self.stale_rows:
            out.append(f"  {self.stale_rows} stale rows dropped (the same values again under a new time stamp)")
        if self.gaps:
            shown = ", ".join(f"{a:.4g}-{b:.4g} s" for a, b in self.gaps[:4]) + (f" and {len(self.gaps) - 4} more" if len(self.gaps) > 4 else "")
            out.append(f"  {len(self.gaps)} gap{'s' * (len(self.gaps) > 1)} of over {GAP_PERIODS:g} periods, where the log is cut: {shown}"
                       + (f"; {self.dropped_pieces} piece(s) too short to use dropped" if self.dropped_pieces else ""))  # fmt: skip
        steps = {k: v for k, v in self.quantisation.items() if any(x > 0 for x in v)}
        if steps:
            out.append("  quantised: " + "; ".join(f"{k} in steps of {min(x for x in v if x > 0):.3g}" for k, v in steps.items()))
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "source": self.source, "rows": self.rows, "stale_rows_dropped": self.stale_rows,
            "gaps_s": [list(g) for g in self.gaps], "pieces_dropped": self.dropped_pieces,
            "angle_period_s": {"min": self.periods[0], "median": self.periods[1], "max": self.periods[2]},
            "jittered": self.jittered, "quantisation": self.quantisation,
        }  # fmt: skip


def _stale(log: Log) -> np.ndarray:
    """``(N,)`` of the angle samples: whether each repeats the one before in every channel (and its torque)."""
    q = log.q.values
    same = np.zeros(len(q), dtype=bool)
    same[1:] = np.all(q[1:] == q[:-1], axis=1)
    if log.qd is not None and np.array_equal(log.qd.t, log.q.t):
        same[1:] &= np.all(log.qd.values[1:] == log.qd.values[:-1], axis=1)
    if np.array_equal(log.tau.t, log.q.t):  # a row is a sample of both
        same[1:] &= np.all(log.tau.values[1:] == log.tau.values[:-1], axis=1)
    else:  # the torque at the angle's instants: stale when no new torque came between them either
        k = np.searchsorted(log.tau.t, log.q.t, side="right") - 1
        same[1:] &= k[1:] == k[:-1]
    return same


def _drop(channel: Channel, keep: np.ndarray) -> Channel:
    return Channel(channel.t[keep], channel.values[keep])


def _step(values: np.ndarray) -> list[float]:
    """Per column, the smallest nonzero change between samples (a quantisation step, where there is one)."""
    out = []
    for col in np.diff(values, axis=0).T:
        nz = np.abs(col[col != 0])
        out.append(float(nz.min()) if nz.size else 0.0)
    return out


def check_values(log: Log) -> None:
    """One error for angles that cannot be angles in radians (a log in degrees labelled [rad])."""
    worst = float(np.max(np.abs(log.q.values)))
    if worst > MAX_ANGLE:
        j = int(np.argmax(np.max(np.abs(log.q.values), axis=0)))
        raise InputError(
            log.source, f"column q{j + 1}", f"{worst:.4g} rad",
            f"joint angles of at most {MAX_ANGLE:.3g} rad in magnitude (two turns): a log in degrees needs its unit written [deg]",
        )  # fmt: skip


def hold_error(log: Log) -> float:
    """How far a command held between the log's torque stamps is from a smooth one: the torque's change
    from one stamp to the next, noise taken out, relative to its range (RMS over joints and samples).

    A torque of content up to ``f`` sampled at ``F`` changes by about ``2 pi f / F`` of its range a
    sample: 0.016 for a 1.3 Hz multi-sine at 500 Hz, 0.16 at 50 Hz."""
    tau = log.tau.values
    if len(tau) < 8:
        return 0.0
    d1 = np.diff(tau, axis=0)
    d2 = tau[2:] - 2 * tau[1:-1] + tau[:-2]
    noise = np.median(np.abs(d2), axis=0) / (0.6745 * math.sqrt(6))
    signal = np.sqrt(np.maximum(np.mean(d1**2, axis=0) - 2 * noise**2, 0.0))
    spread = np.sqrt(np.mean((tau - tau.mean(axis=0)) ** 2, axis=0))
    ok = spread > 0
    return float(np.sqrt(np.mean((signal[ok] / spread[ok]) ** 2))) if ok.any() else 0.0


def check_rate(log: Log) -> None:
    """One error when the commanded torque is logged too seldom for a command held between its stamps
    to be the one the prototype got (:func:`hold_error` over :data:`HOLD_ERROR`)."""
    e = hold_error(log)
    if e > HOLD_ERROR:
        raise InputError(
            log.source, "column t", f"torques every {log.tau.period * 1e3:.3g} ms ({1 / log.tau.period:.3g} Hz)",
            f"torques logged at the controller's own rate: here they change by {e:.0%} of their range from one stamp to the "
            f"next (over {HOLD_ERROR:.0%}), so the command held between stamps is not what the arm got; the delay and the "
            "inertias would be wrong (or identify measured joint torques with --torque measured)",
        )  # fmt: skip


#: Fewest samples the measured-torque path's smoothing window may hold (its cubic fit and two derivatives).
MIN_WINDOW_SAMPLES = 11


def check_rate_measured(log: Log, smoothing: float) -> None:
    """One error when the angles are sampled too seldom for the smoothing derivative of measured torques: its
    window of ``smoothing`` seconds must hold :data:`MIN_WINDOW_SAMPLES` samples."""
    period = log.q.period
    if smoothing / period < MIN_WINDOW_SAMPLES:
        raise InputError(
            log.source, "column t", f"angles every {period * 1e3:.3g} ms ({1 / period:.3g} Hz)",
            f"angles sampled at {MIN_WINDOW_SAMPLES / smoothing:.3g} Hz or faster: the accelerations come from a "
            f"{smoothing:.3g} s smoothing derivative that needs {MIN_WINDOW_SAMPLES} samples in its window (here "
            f"{smoothing / period:.3g}); log the arm at its controller's rate",
        )  # fmt: skip


def clean(log: Log) -> tuple[list[Log], LogReport]:
    """The log's usable pieces (stale rows dropped, cut at gaps) and what was done (module docstring)."""
    check_values(log)
    report = LogReport(log.source, len(np.union1d(log.q.t, log.tau.t)))
    stale = _stale(log)
    report.stale_rows = int(stale.sum())
    keep = ~stale
    q = _drop(log.q, keep)
    qd = _drop(log.qd, keep) if log.qd is not None and np.array_equal(log.qd.t, log.q.t) else log.qd
    tau = log.tau
    if np.array_equal(log.tau.t, log.q.t):
        tau = _drop(log.tau, keep)
    periods = np.diff(q.t)
    if periods.size:
        report.periods = (float(periods.min()), float(np.median(periods)), float(periods.max()))
    report.quantisation = {"q": _step(q.values), "tau": _step(tau.values)}
    med = report.periods[1]
    cuts = np.flatnonzero(periods > GAP_PERIODS * med) if math.isfinite(med) else np.zeros(0, dtype=int)
    report.gaps = [(float(q.t[i]), float(q.t[i + 1])) for i in cuts]
    bounds = [q.t[0] - 1.0, *[(q.t[i] + q.t[i + 1]) / 2 for i in cuts], q.t[-1] + 1.0]
    pieces = []
    for a, b in itertools.pairwise(bounds):
        piece = _piece(log, q, qd, tau, a, b)
        if piece is None or len(piece.q.t) < MIN_SEGMENT:
            report.dropped_pieces += 1
            continue
        pieces.append(piece)
    if not pieces:
        raise InputError(log.source, "<rows>", f"{len(q.t)} angle samples in {len(cuts) + 1} pieces", f"a stretch of at least {MIN_SEGMENT} samples without a gap")
    return pieces, report


def _piece(log: Log, q: Channel, qd: Channel | None, tau: Channel, a: float, b: float) -> Log | None:
    def cut(c: Channel) -> Channel:
        m = (c.t > a) & (c.t < b)
        return Channel(c.t[m], c.values[m])

    qc, tc = cut(q), cut(tau)
    if len(qc.t) < 2 or len(tc.t) < 2:
        return None
    return replace(log, q=qc, tau=tc, qd=cut(qd) if qd is not None else None)


def clean_all(logs: list[Log]) -> tuple[list[Log], list[LogReport]]:
    pieces, reports = [], []
    for lg in logs:
        p, r = clean(lg)
        pieces += p
        reports.append(r)
    return pieces, reports
