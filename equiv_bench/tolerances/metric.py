"""The deviation of a sampled run from the other system: the one metric of sweeps, Sobol indices and allocation.

A run's channels are made dimensionless as ``run`` makes them (:func:`~equiv_bench.experiment.compare.nondimensionalize`:
``tau = Omega t``, ``q``, ``qd / Omega``, ``torque / (m k^2 Omega^2)``, the *nominal* system's
references) and compared with the other system's on the common tau grid exactly as
:func:`~equiv_bench.experiment.compare.compare` compares them (system 1's grid; system 2
interpolated onto it where the grids differ). Every channel of :data:`CHANNELS` that the runs
log gets its largest absolute difference per joint, and its scale (``compare``'s: system 1's
``max(range, peak)`` over the compared rows, so each sample's own when system 1 is sampled);
:func:`deviation` turns the joint angles' into the one number the yield counts against the
budget, and :func:`verdict_passes` decides ``run``'s verdict on every channel from both.

Runs on ``mujoco.batch`` hand their rows over in blocks as they are logged
(:class:`DeviationMeter`), so a sweep of any length holds one block, not every trajectory; the
result equals :func:`compare` on the whole trajectories bit for bit (a maximum does not depend on
how the rows are grouped, and linear interpolation at a point reads only its two neighbours;
tested).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from equiv_bench.experiment.compare import References, channel_scale
from equiv_bench.experiment.files import Experiment
from equiv_bench.experiment.verdict import MOTION_CHANNELS, VERDICT_CHANNELS

#: The channels a sampled run is compared on, when it logs them (``deflection``: a flexible link).
CHANNELS: tuple[str, ...] = ("q", "qd", "torque", "deflection")
#: compare()'s tolerance for taking two tau grids as one.
_SAME_GRID = 1e-12


def deviation(errors: Mapping[str, np.ndarray]) -> np.ndarray:
    """The yield's metric from per-channel, per-joint maxima ``(..., n)``: the largest joint-angle one
    (Sec. IV.A: the deviation of the trajectory that a tolerance causes), counted against the budget."""
    return np.max(errors["q"], axis=-1)


#: Confidence level of the intervals of a yield (a sweep's, an allocation's verification).
CONFIDENCE = 0.95


def clopper_pearson(k: int, n: int, level: float = CONFIDENCE) -> tuple[float, float]:
    """The exact binomial interval of ``k`` successes in ``n``."""
    from scipy.stats import beta

    a = (1 - level) / 2
    lo = 0.0 if k == 0 else float(beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a, k + 1, n - k))
    return lo, hi


def budget_of(exp: Experiment, reference: Mapping[str, np.ndarray]) -> float:
    """The joint-angle deviation (rad) a sampled arm may have: ``tolerances.budget``, or the
    experiment's joint-angle tolerance (relative to the channel's scale, as ``run`` judges) times
    the joint angles' scale on the other system's run ``reference``."""
    if exp.tolerances is not None and exp.tolerances.budget is not None:
        return float(exp.tolerances.budget)
    return exp.channel_tolerances()["q"] * channel_scale(reference["q"])


def verdict_channels(exp: Experiment, logged: Iterable[str]) -> list[str]:
    """The channels ``run``'s verdict judges: every logged one, or the motion's under ``expect_equivalent: motion``."""
    judged = MOTION_CHANNELS if exp.expect_equivalent == "motion" else VERDICT_CHANNELS
    return [c for c in judged if c in logged]


def verdict_passes(exp: Experiment, channels: Mapping[str, np.ndarray], scales: Mapping[str, np.ndarray]) -> np.ndarray:
    """``(N,)`` whether each sampled arm passes ``run``'s verdict (:func:`verdict_channels`): every
    judged channel's largest difference ``(N, n)``, relative to its scale ``(N,)`` (as ``compare``
    takes it), within the experiment's tolerance for it."""
    tolerances = exp.channel_tolerances()
    ok = np.ones(len(next(iter(channels.values()))), dtype=bool) if channels else np.zeros(0, dtype=bool)
    for c in verdict_channels(exp, channels):
        worst = np.max(channels[c], axis=-1)
        scale = np.asarray(scales[c], dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.where(scale > 0, worst / np.where(scale > 0, scale, 1.0), np.where(worst > 0, np.inf, 0.0))
        ok &= rel <= tolerances[c]
    return ok


def nondimensional_rows(t: np.ndarray, channels: Mapping[str, np.ndarray], refs: References) -> dict[str, np.ndarray]:
    """``tau`` and the channels of logged rows made dimensionless, as ``nondimensionalize`` makes a trajectory's."""
    scale = {"q": None, "qd": refs.Omega, "torque": refs.torque, "deflection": refs.length}
    out = {"tau": t * refs.Omega}
    for name, values in channels.items():
        out[name] = values if scale[name] is None else values / scale[name]
    return out


class DeviationMeter:
    """Per-channel, per-joint ``max |run - other|`` of ``nsim`` runs, fed their rows in order.

    Parameters
    ----------
    reference
        The other system's nondimensional ``tau`` and channels (:func:`reference_of`'s).
    label
        The runs' system: ``system2`` compares on the reference's grid, ``system1`` on the runs'.
    tau
        The runs' tau grid (their logged rows; compared against the reference grid once, as compare() does).
    nsim
        Runs fed at once (each block's channels are ``(rows, nsim, n)``).
    """

    def __init__(self, reference: Mapping[str, np.ndarray], label: str, tau: np.ndarray, nsim: int) -> None:
        self.reference, self.label, self.nsim = reference, label, nsim
        tau_ref = reference["tau"]
        grid1, grid2 = (tau_ref, tau) if label == "system2" else (tau, tau_ref)
        self.same = grid1.shape == grid2.shape and bool(np.allclose(grid1, grid2, rtol=_SAME_GRID, atol=_SAME_GRID))
        self._tau = tau
        self._lo, self._hi = grid2[0] - _SAME_GRID, grid2[-1] + _SAME_GRID  # compare()'s overlap, on grid 1
        if label == "system2" and not self.same:
            keep = (tau_ref >= self._lo) & (tau_ref <= self._hi)
            self._x = tau_ref[keep]  # where the runs are interpolated
            self._at = {c: reference[c][keep] for c in reference if c != "tau"}
            self._done = 0  # points of _x measured so far
            self._last: dict[str, np.ndarray] | None = None  # the previous block's last row
        self.max: dict[str, np.ndarray] = {}
        self._high: dict[str, np.ndarray] = {}  # system 1 sampled: each run's largest and smallest compared value
        self._low: dict[str, np.ndarray] = {}
        if label == "system2":  # the reference is system 1: one scale for every run, over the compared rows
            keep = slice(None) if self.same else (tau_ref >= self._lo) & (tau_ref <= self._hi)
            self._scale = {c: channel_scale(reference[c][keep]) for c in reference if c != "tau"}
        self.rows = 0

    def add(self, rows: Mapping[str, np.ndarray], *, final: bool = False) -> None:
        """Rows ``self.rows ..`` of every run: ``tau`` ``(rows,)`` and channels ``(rows, nsim, n)``, nondimensional."""
        tau = rows["tau"]
        start, self.rows = self.rows, self.rows + len(tau)
        if not np.array_equal(tau, self._tau[start : self.rows]):
            raise ValueError(f"rows {start}..{self.rows} are not on the grid the meter was made for")
        channels = [c for c in rows if c != "tau" and c in self.reference]
        if self.label == "system1":  # the runs are system 1: their own compared rows give the scale
            kept = slice(None) if self.same else (tau >= self._lo) & (tau <= self._hi)
            for c in channels:
                self._extremes(c, rows[c][kept])
        if self.same:
            for c in channels:
                self._update(c, np.abs(rows[c] - self.reference[c][start : self.rows, None]))
        elif self.label == "system1":  # the reference interpolated onto the runs' rows
            keep = (tau >= self._lo) & (tau <= self._hi)
            for c in channels:
                ref = self.reference[c]
                on = np.stack([np.interp(tau[keep], self.reference["tau"], ref[:, j]) for j in range(ref.shape[1])], axis=1)
                self._update(c, np.abs(on[:, None] - rows[c][keep]))
        else:  # the runs interpolated onto the reference's rows, from the rows around each point
            self._interpolate(rows, channels, final)

    def _interpolate(self, rows: Mapping[str, np.ndarray], channels: list[str], final: bool) -> None:
        tau = rows["tau"]
        if self._last is not None:
            tau = np.concatenate([self._last["tau"], tau])
            rows = {c: np.concatenate([self._last[c], rows[c]]) for c in ["tau", *channels]}
        end = len(self._x) if final else int(np.searchsorted(self._x, tau[-1], side="right"))
        x = self._x[self._done : end]
        if len(x):
            for c in channels:
                values = rows[c]  # (rows, nsim, n)
                flat = values.reshape(len(tau), -1)
                on = np.stack([np.interp(x, tau, flat[:, i]) for i in range(flat.shape[1])], axis=1).reshape(len(x), *values.shape[1:])
                self._update(c, np.abs(on - self._at[c][self._done : end, None]))
        self._done = end
        self._last = {c: rows[c][-1:] for c in ["tau", *channels]}

    def _update(self, channel: str, diff: np.ndarray) -> None:
        if not len(diff):
            return
        worst = np.max(diff, axis=0)
        if channel in self.max:
            np.maximum(self.max[channel], worst, out=self.max[channel])
        else:
            self.max[channel] = worst

    def _extremes(self, channel: str, values: np.ndarray) -> None:
        if not len(values):
            return
        high, low = values.max(axis=0), values.min(axis=0)  # (nsim, n)
        if channel in self._high:
            np.maximum(self._high[channel], high, out=self._high[channel])
            np.minimum(self._low[channel], low, out=self._low[channel])
        else:
            self._high[channel], self._low[channel] = high, low

    def scales(self) -> dict[str, np.ndarray]:
        """``{channel: (nsim,)}`` the scale each run's differences are judged against: ``channel_scale``
        of system 1's compared rows (the reference's, or each run's own)."""
        if self.label == "system2":
            return {c: np.full(self.nsim, self._scale[c]) for c in self.max}
        out = {}
        for c, high in self._high.items():
            low = self._low[c]
            spread = np.max(high - low, axis=-1)
            peak = np.max(np.maximum(np.abs(high), np.abs(low)), axis=-1)
            out[c] = np.maximum(spread, peak)
        return out

    def errors(self) -> dict[str, np.ndarray]:
        """``{channel: (nsim, n)}`` the largest absolute difference per run and joint."""
        if self.rows != len(self._tau):
            raise ValueError(f"{self.rows} rows fed of {len(self._tau)}")
        return self.max
