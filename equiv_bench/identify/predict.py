"""What the flight arm will do, from what its prototype did: a measured log mapped by the scale factors, with a bound.

The experiment's system 1 is the flight arm, system 2 the prototype's design; the log is the
prototype running the experiment (its controller, reference and duration; system 2's gains).

- **Prediction.** The log in nondimensional form (``tau = Omega_2 t``, ``q``, ``qd / Omega_2``,
  ``tau / (m1 k1^2 Omega^2)_2``) *is* the flight arm's predicted motion; in the flight arm's own
  units: time divided by the time scale, angles equal, torques divided by the torque scale.
- **The comparison** with the flight arm's own simulation (its own MJCF, simulated by ``run``'s
  code) is ``run``'s: :func:`~equiv_bench.experiment.runner.evaluate`, the same channels, tolerance
  and verdict, so a measured log and a simulation are judged alike.
- **The bound** on ``|y_log - y_flight|`` (per channel, joint and tau), from the identification:

  * first order (Sec. IV.A): ``|sum_j S_j dp_j| + sum_j |S_j| h_j + 5 sigma_noise``, with
    ``S_j`` the sensitivities at the as-built point (:func:`~equiv_bench.identify.flight.sensitivities`),
    ``dp_j`` the identified deviations from the design, ``h_j`` their intervals, ``sigma_noise``
    the log's noise (angles: the identification's residual; velocities and torques: from the
    log's second differences, a robust estimate);
  * Monte Carlo: ``N`` prototypes drawn from the identified distribution (Gaussian with the
    statistical covariance, plus the step error uniform within its width), each simulated with
    the identified delay and its law reading sensors at the log's rate with the log's noise;
    ``|mean| + 4 std`` of their deviation from the flight arm's simulation (the true motion,
    and the commanded torque), plus ``5 sigma_noise`` for the angles and velocities (a log
    measures them: quantisation is not random across draws of the same motion);
  * either plus the prototype model's own step error, sensor timing included (twice the
    change when its step is halved: Euler and the sample instants are first order).

  The stated bound is the larger of the two. The prediction is *within its bound* when
  ``|y_log - y_flight| <= bound`` at every instant of every channel.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.experiment.compare import resample
from equiv_bench.experiment.files import Experiment
from equiv_bench.experiment.runner import Prepared, RunResult, evaluate, prepare, simulate_side
from equiv_bench.experiment.simulate import Trajectory
from equiv_bench.experiment.verdict import decide
from equiv_bench.identify.designs import load_design
from equiv_bench.identify.flight import CHANNELS, Identified, pi_group_table, seen_base, sensitivities
from equiv_bench.identify.identify import Identification
from equiv_bench.identify.logs import Log
from equiv_bench.identify.prototype import run_prototype
from equiv_bench.identify.timing import Sensor
from equiv_bench.similitude.scaling import differing_groups

NOISE_SIGMAS = 5.0
MC_SIGMAS = 4.0
DEFAULT_SAMPLES = 32


def noise_sigma(values: np.ndarray) -> np.ndarray:
    """Per column: the white-noise std from second differences, ``median|d2 x| / (0.6745 sqrt 6)``."""
    if len(values) < 3:
        return np.zeros(values.shape[1])
    d2 = values[2:] - 2 * values[1:-1] + values[:-2]
    return np.median(np.abs(d2), axis=0) / (0.6745 * math.sqrt(6))


def stamp_precision(t: np.ndarray) -> float:
    """The resolution the log's time stamps were written with (s): the decimal digit the stamps end at (9-digit
    stamps of a 12 s log: 1e-8 s), or the floats' own spacing."""
    t = np.asarray(t, dtype=float)
    if not len(t):
        return 0.0
    for d in range(0, 16):
        scaled = t * 10.0**d
        if np.all(np.abs(scaled - np.round(scaled)) <= 1e-3):
            return 10.0**-d
    return float(np.spacing(np.max(np.abs(t))))


def pairing_tolerance(stamps: np.ndarray, period: float) -> float:
    """How close an instant must be to a command's stamp to be its instant: twice the stamps' precision (and at
    least a millionth of the period), at most a quarter of the period."""
    return float(min(max(2.0 * stamp_precision(stamps), 1e-6 * period), 0.25 * period))


def log_trajectory(log: Log, t: np.ndarray | None = None, offsets: np.ndarray | None = None) -> Trajectory:
    """The log at the instants ``t`` (default: its angle samples): ``q`` and ``qd`` (logged, or the
    gradient of q) interpolated linearly, ``u`` the command held (zero-order hold: the latest
    command stamped at or before each instant, as a simulation's logged torque acts over its step).
    ``offsets``: the encoders' (identified), subtracted from the logged angles."""
    t = log.q.t if t is None else t
    q = resample(log.q.t, log.q.values, t)
    if offsets is not None:
        q = q - offsets[None, :]
    if log.qd is not None:
        qd = resample(log.qd.t, log.qd.values, t)
    else:
        qd = resample(log.q.t, np.gradient(log.q.values, log.q.t, axis=0), t)
    tol = pairing_tolerance(log.tau.t, log.tau.period)  # an instant equal to a command's stamp as the log writes it is that instant
    k = np.clip(np.searchsorted(log.tau.t, t + tol, side="right") - 1, 0, len(log.tau.t) - 1)
    return Trajectory(t=t, q=q, qd=qd, u=log.tau.values[k])


@dataclass
class Prediction:
    prepared: Prepared
    log: Log
    identified: Identified
    result: RunResult  #: the comparison and verdict, as ``run``'s
    bound: dict[str, np.ndarray]  #: channel -> (N, n) on the comparison's tau grid
    first_order: dict[str, np.ndarray]
    monte_carlo: dict[str, np.ndarray]
    error: dict[str, np.ndarray]  #: |y_log - y_flight| on the grid
    pi_groups: list[dict[str, Any]]
    samples: int
    seconds: float
    noise: dict[str, list[float]]
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def within(self) -> dict[str, bool]:
        return {c: bool(np.all(self.error[c] <= self.bound[c])) for c in self.bound}

    def to_dict(self) -> dict[str, Any]:
        exp = self.prepared.experiment
        s = self.prepared.scales
        channels = {}
        for c in self.bound:
            ratio = self.error[c] / np.where(self.bound[c] > 0, self.bound[c], np.inf)
            channels[c] = {
                "max_error": float(self.error[c].max()),
                "max_bound": float(self.bound[c].max()),
                "max_first_order_bound": float(self.first_order[c].max()),
                "max_monte_carlo_bound": float(self.monte_carlo[c].max()),
                "max_error_over_bound": float(ratio.max()),
                "within_bound": self.within[c],
                "noise_sigma": self.noise.get(c),
            }
        return {
            "experiment": exp.name,
            "source": exp.source,
            "log": self.log.summary(),
            "verdict": self.result.verdict.to_dict()
            | {"decided_on": "run's comparison and verdict (runner.evaluate): the measured prototype, nondimensional, against the flight arm's simulation"},
            "errors": {c: e.to_dict() for c, e in self.result.comparison.errors.items()},
            "prediction": {
                "flight_arm": self.prepared.sides["system1"].name,
                "time_scale_flight_over_prototype": 1 / s.time,
                "torque_scale_flight_over_prototype": 1 / s.torque,
                "within_bound": all(self.within.values()),
                "channels": channels,
                "bound": "max(first order: |sum S_j dp_j| + sum |S_j| h_j + 5 sigma_noise, Monte Carlo: |mean| + 4 std (+ 5 sigma_noise for q, qd)) + the prototype model's step error",
                "monte_carlo_samples": self.samples,
            },
            "pi_groups": self.pi_groups,
            "seconds": self.seconds,
        } | self.info


def _on_grid(nd: dict[str, np.ndarray], tau: np.ndarray) -> dict[str, np.ndarray]:
    return {c: resample(nd["tau"], nd[c], tau) for c in CHANNELS}


def _model_step_error(prepared: Prepared, ident: Identified, sensor_rate: float, tau: np.ndarray) -> dict[str, np.ndarray]:
    """The prototype model's own step error, sensor timing included: twice the change when its step is halved.

    The Monte Carlo and first-order estimates compare the prototype model with the flight arm at
    the same nondimensional step, so their discretisation cancels; what remains is how far the
    model at that step is from the continuous prototype, including where the sensor samples fall
    (the law reads the latest reading: its age is resolved only to the step). Euler and the
    sample instants are first order in the step."""
    plant = ident.plant_xml(prepared.sides["system2"])
    timing = ident.timing(sensor=Sensor(rate=sensor_rate))
    coarse, fine = (_on_grid(run_prototype(prepared, plant, timing, substeps=k).nondimensional, tau) for k in (1, 2))
    return {c: 2 * np.abs(coarse[c] - fine[c]) for c in CHANNELS}


#: How much longer than the experiment a log may run (logging that went on after the motion).
LOG_OVERRUN = 0.1
#: How far (rad) a log's first angles may be from the experiment's start (encoder noise and
#: resolution are 1e-4 rad; a start further off is another motion).
START_TOLERANCE = 0.01


def check_log_of_experiment(log: Log, prepared: Prepared) -> None:
    """One error unless ``log`` can be the prototype running the experiment: it covers the
    prototype's span ``[0, duration]`` (to a sample period), runs on no more than
    :data:`LOG_OVERRUN` of it longer, starts where the experiment starts (:data:`START_TOLERANCE`),
    and, for a run's own output, comes from this experiment."""
    proto, exp = prepared.sides["system2"], prepared.experiment
    made_by = log.meta.get("experiment")
    if made_by is not None and made_by != exp.name:
        raise InputError(log.source, "<log>", f"a run of {made_by}", f"a log of the experiment {exp.name} ({exp.source})")
    first, end = max(log.q.t[0], log.tau.t[0]), min(log.q.t[-1], log.tau.t[-1])
    period = max(log.q.period, log.tau.period)
    start = np.asarray(prepared.reference.start, dtype=float)
    off = float(np.max(np.abs(log.q.values[0] - start)))
    if off > START_TOLERANCE:  # another motion: its gap to the flight arm would be blamed on the pi groups
        raise InputError(
            log.source, "column q, first row", np.round(log.q.values[0], 4).tolist(),
            f"the experiment's start {np.round(start, 4).tolist()} rad (within {START_TOLERANCE:g} rad): a log of this experiment",
        )  # fmt: skip
    span = f"{first:g} to {end:g} s"
    if first > period + 1e-12 or end < proto.duration - period - 1e-12:
        raise InputError(log.source, "column t", span, f"a log that covers the experiment: 0 to {proto.duration:g} s of {proto.name}")
    if end - first > (1 + LOG_OVERRUN) * proto.duration + period:
        raise InputError(
            log.source, "column t", span,
            f"a log of the experiment, 0 to {proto.duration:g} s of {proto.name} (this one runs {end - first:g} s: "
            "a different motion, or trim it to the experiment's span)",
        )  # fmt: skip


def measured_against_flight(prepared: Prepared, flight_traj: Trajectory, log: Log, ident: Identified) -> tuple[RunResult, dict[str, np.ndarray]]:
    """``run``'s comparison and verdict of the log against the flight arm's run, and ``|y_log - y_flight|`` per channel.

    The log is taken at the flight run's instants (mapped to the prototype's time) inside its span;
    the verdict names the pi groups of the identified prototype that differ from the flight arm's."""
    proto, flight = prepared.sides["system2"], prepared.sides["system1"]
    check_log_of_experiment(log, prepared)
    t2 = flight_traj.t * flight.Omega / proto.Omega
    first, end = max(log.q.t[0], log.tau.t[0]), log.q.t[-1]
    t2 = t2[(t2 >= first - 1e-12) & (t2 <= end + 1e-12)]
    result = evaluate(prepared, {"system1": flight_traj, "system2": log_trajectory(log, t2, ident.offsets)})
    if ident.system is not None and flight.nominal is not None:
        differing = differing_groups(flight.nominal, ident.system, base=seen_base(flight.nominal))
        result = replace(result, differing=differing, verdict=decide(prepared, result.comparison, differing))
    comp = result.comparison
    nd_flight = result.nondimensional["system1"]
    keep = np.isin(nd_flight["tau"], comp.tau)
    return result, {c: np.abs(comp.system2_on_grid[c] - nd_flight[c][keep]) for c in CHANNELS}


def predict(
    exp: Experiment,
    log: Log,
    ident: Identified,
    *,
    samples: int = DEFAULT_SAMPLES,
    seed: int = 0,
    progress: Any = None,
) -> Prediction:
    """Map the log to the flight arm, compare with its simulation as ``run`` does, and bound the difference."""
    start = time.perf_counter()
    if samples < 1:
        raise InputError("<argument>", "--samples", samples, "at least 1 Monte Carlo sample")
    prepared = prepare(exp)
    proto, flight = prepared.sides["system2"], prepared.sides["system1"]
    if (proto.nominal is None) != (ident.design.kind == "model"):
        raise InputError(exp.source, "system2", proto.name, f"a prototype of the kind identified ({'an MJCF model' if ident.design.kind == 'model' else 'a system file'})")
    if log.n_joints != proto.n_joints:
        raise InputError(log.source, "<header>", f"{log.n_joints} joints", f"the {proto.n_joints} joints of {proto.name}")
    ident.check_design(proto, exp.source)
    flight_traj = simulate_side(prepared, flight)
    result, error = measured_against_flight(prepared, flight_traj, log, ident)
    tau = result.comparison.tau
    nd_flight = result.nondimensional["system1"]
    keep = np.isin(nd_flight["tau"], tau)
    flight_on = {c: nd_flight[c][keep] for c in CHANNELS}

    step = _model_step_error(prepared, ident, 1.0 / log.q.period, tau)
    sens = sensitivities(prepared, ident, progress=progress)
    refs = proto.refs
    # Noise of the log, nondimensional: angles from the identification, the rest from the log itself.
    qd_log = log.qd.values if log.qd is not None else np.gradient(log.q.values, log.q.t, axis=0)
    noise = {
        "q": np.maximum(ident.residual_rms, noise_sigma(log.q.values)),
        "qd": noise_sigma(qd_log) / refs.Omega,
        "torque": noise_sigma(log.tau.values) / refs.torque,
    }
    first = {}
    for c in CHANNELS:
        e = resample(sens.tau, sens.effect(ident, c), tau)
        u = resample(sens.tau, sens.uncertainty(ident, c), tau)
        first[c] = np.abs(e) + u + NOISE_SIGMAS * noise[c][None, :] + step[c]
    mc = _monte_carlo(prepared, ident, log, flight_on, tau, samples, seed, noise, progress)
    mc = {c: mc[c] + step[c] for c in CHANNELS}
    bound = {c: np.maximum(first[c], mc[c]) for c in CHANNELS}
    table = pi_group_table(flight.nominal, ident, sens, prepared)
    # The verdict's causes: the groups (an MJCF arm's fields) that differ from the flight arm's by more than their interval.
    significant = [r for r in table if r.get("interval") is not None and r["deviation"] is not None and abs(r["deviation"]) > r["interval"]]
    if ident.system is not None:
        names = {r["group"].removeprefix("Pi_") for r in significant}
        differing = [m for m in result.differing if m.name in names]
        result = replace(result, differing=differing, verdict=decide(prepared, result.comparison, differing))
    elif not result.verdict.equivalent and significant:
        causes = tuple(_field_cause(r) for r in significant[:8]) + ((f"and {len(significant) - 8} more fields",) if len(significant) > 8 else ())
        result = replace(result, verdict=replace(result.verdict, causes=causes))
    return Prediction(
        prepared=prepared,
        log=log,
        identified=ident,
        result=result,
        bound=bound,
        first_order=first,
        monte_carlo=mc,
        error=error,
        pi_groups=table,
        samples=samples,
        seconds=time.perf_counter() - start,
        noise={c: [float(x) for x in v] for c, v in noise.items()},
        info={"sensitivity_runs": sens.runs, "delay_s": ident.delay},
    )


def _field_cause(row: dict[str, Any]) -> str:
    """``joint.joint2.damping +36.17% (identified; the flight arm's, scaled)`` for a significant row of the field table."""
    rel = row.get("relative_deviation")
    change = f"{rel:+.2%}" if rel is not None and math.isfinite(rel) else f"{row['flight']:.4g} -> {row['as_built']:.4g}"
    return f"{row['group']} {change} against the flight arm's, scaled (identified)"


def _monte_carlo(
    prepared: Prepared,
    ident: Identified,
    log: Log,
    flight_on: dict[str, np.ndarray],
    tau: np.ndarray,
    samples: int,
    seed: int,
    noise: dict[str, np.ndarray],
    progress: Any,
) -> dict[str, np.ndarray]:
    """``|mean| + 4 std`` over ``samples`` drawn prototypes of their logs' deviation from the flight arm."""
    rng = np.random.default_rng(seed)
    side = prepared.sides["system2"]
    refs = side.refs
    free = ident.free
    lam, V = np.linalg.eigh(ident.covariance) if free else (np.zeros(0), np.zeros((0, 0)))
    L = V * np.sqrt(np.maximum(lam, 0.0))[None, :]  # covariance = L L^T
    lows = {name: ident.bounds.get(name, (0.0, math.inf))[0] for name in free}
    q_noise = float(np.sqrt(np.mean(ident.residual_rms**2)))
    qd_noise = float(np.mean(noise["qd"]) * refs.Omega)
    sensor_rate = 1.0 / log.q.period
    devs = {c: [] for c in CHANNELS}
    for _ in range(samples):
        dp = L @ rng.standard_normal(len(free)) + rng.uniform(-1, 1, len(free)) * np.array([ident.step_error[k] for k in free])
        vals = dict(ident.values)
        for k, d in zip(free, dp, strict=True):
            vals[k] = max(vals[k] + d, lows[k])
        timing = replace(ident.timing(vals, Sensor(rate=sensor_rate, noise=q_noise)), qd=Sensor(noise=qd_noise))
        try:
            run = run_prototype(prepared, ident.plant_xml(side, vals), timing, rng=rng)
        except (InputError, ValueError) as exc:  # a draw MuJoCo refuses (a bound): a draw the arm cannot have; a divergence is its own error
            raise InputError("<identification>", "covariance", str(exc), "intervals narrow enough that every draw is a physical arm") from None
        # The motion: the draw's true states (its measurement error is bounded apart); the torque: its commands.
        on = _on_grid(run.nondimensional, tau)
        for c in CHANNELS:
            devs[c].append(on[c] - flight_on[c])
        if progress is not None:
            progress(1)
    out = {}
    for c in CHANNELS:
        a = np.stack(devs[c])
        out[c] = np.abs(a.mean(axis=0)) + MC_SIGMAS * (a.std(axis=0, ddof=1) if samples > 1 else 0.0)
        if c != "torque":  # a logged command has no measurement error; a logged angle or velocity has
            out[c] = out[c] + NOISE_SIGMAS * noise[c][None, :]
    return out


def identified_of(ident: Identification) -> Identified:
    """What an :class:`Identification` says, as :class:`Identified` (what load_identified reads back)."""
    ok = ident.identified
    return Identified(
        design=ident.design,
        values=ident.values(),
        intervals={e.unknown.name: e.interval for e in ok},
        statistical={e.unknown.name: e.statistical for e in ok},
        step_error={e.unknown.name: e.step_error for e in ok},
        covariance=ident.covariance,
        free=list(ident.free),
        scales={e.unknown.name: e.unknown.scale for e in ident.estimates},
        residual_rms=ident.residual_rms if ident.problem.kind == "commanded" else np.array(ident.problem.angle_noise()),
        bounds={e.unknown.name: (e.unknown.lower, e.unknown.upper) for e in ident.estimates},
        designs={e.unknown.name: e.unknown.design for e in ident.estimates},
        dimensions={e.unknown.name: e.unknown.dimension for e in ident.estimates},
    )


def load_identified(folder: str | Path) -> Identified:
    """An ``identify`` output folder: its ``identification.json`` and the design it names."""
    from equiv_bench.similitude.units import Dimension

    p = Path(folder)
    f = p / "identification.json"
    try:
        data = json.loads(f.read_text())
    except FileNotFoundError:
        raise InputError(p, "identification.json", str(f), "an identify output folder (with identification.json)") from None
    except (OSError, ValueError) as exc:
        raise InputError(f, "<file>", str(f), f"readable JSON ({type(exc).__name__})") from None
    try:
        joints = data.get("joints") if data.get("design_kind") == "model" else None
        design = load_design(_resolve(p, data["design"]), joints)
        params = data["parameters"]
        values = {r["parameter"]: (r["identified"] if r["identifiable"] else r["held_at"]) for r in params}
        ok = [r for r in params if r["identifiable"]]
        cov = data["covariance_statistical"]
        free = list(cov["order"])
        return Identified(
            design=design,
            values=values,
            intervals={r["parameter"]: r["interval"] for r in ok},
            statistical={r["parameter"]: r["interval_statistical"] for r in ok},
            step_error={r["parameter"]: r["interval_step_error"] for r in ok},
            covariance=np.array(cov["matrix"], dtype=float).reshape(len(free), len(free)),
            free=free,
            scales={r["parameter"]: r.get("scale", 0.0) for r in params},
            residual_rms=np.array(list((data["fit"].get("residual_rms_rad") or data["fit"]["angle_noise_rad"]).values()), dtype=float),
            bounds={r["parameter"]: (r["lower"], r["upper"]) for r in params if "lower" in r},
            designs={r["parameter"]: r["design"] for r in params},
            dimensions={r["parameter"]: Dimension.parse(r["dimension"]) for r in params if "dimension" in r},
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f, str(exc), None, "identification.json as equiv-bench identify writes it") from None


def _resolve(folder: Path, design: str) -> Path:
    """The design path as written (relative to the folder, or absolute, or relative to the working directory)."""
    p = Path(design)
    if not p.is_absolute() and (folder / p).exists():
        return folder / p
    return p
