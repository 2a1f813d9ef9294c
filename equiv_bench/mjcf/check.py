"""Both models from the same nondimensional state: the check that a scaled model moves like the original."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.mjcf.dimensions import (
    BASE_DIMENSIONS,
    BASE_NAMES,
    SCALE_FIELDS,
    ActuatorUnits,
    model_factors,
    qpos_dimensions,
    qvel_dimensions,
)
from equiv_bench.similitude.scaling import ScaleFactors
from equiv_bench.similitude.units import (
    DIMENSIONLESS,
    Dimension,
)


# ------------------------------------------------------------------ checking
def read_scale_fields(model: mujoco.MjModel) -> tuple[float, float, float]:
    """``(mass, length, time)`` factors a model records from its unscaled ancestor (1 if absent)."""

    def get(fname: str) -> float:
        idx = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, fname)
        return float(model.numeric_data[model.numeric_adr[idx]]) if idx >= 0 else 1.0

    return get(SCALE_FIELDS["mass"]), get(SCALE_FIELDS["length"]), get(SCALE_FIELDS["time"])


def factors_between(model1: mujoco.MjModel, model2: mujoco.MjModel) -> ScaleFactors:
    """The transform from model 1 to model 2 recorded in their scale fields (B's over A's)."""
    m1, l1, t1 = read_scale_fields(model1)
    m2, l2, t2 = read_scale_fields(model2)
    return model_factors(m2 / m1, l2 / l1, t2 / t1)


def reference_base(model: mujoco.MjModel, steps: int) -> ScaleFactors:
    """Reference mass, length and time of model 1 that make its state nondimensional.

    Mass: the total mass (1 kg if massless); length: ``stat.extent``; time: ``1/Omega`` if the
    model records ``equiv_Omega``, else ``sqrt(extent/|g|)``, else the simulated duration.
    """
    mass = float(model.body_mass.sum()) or 1.0
    length = float(model.stat.extent) or 1.0
    idx = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, "equiv_Omega")
    g = float(np.linalg.norm(model.opt.gravity))
    if idx >= 0 and model.numeric_data[model.numeric_adr[idx]] > 0:
        time = 1.0 / float(model.numeric_data[model.numeric_adr[idx]])
    elif g > 0:
        time = math.sqrt(length / g)
    else:
        time = steps * float(model.opt.timestep)
    return ScaleFactors(BASE_NAMES, BASE_DIMENSIONS, (mass, length, time))


@dataclass(frozen=True)
class StateMap:
    """Per-entry dimensions of a model's state ``(time, qpos, qvel, act)`` and of its controls."""

    qpos: list[Dimension]
    qvel: list[Dimension]
    act: list[Dimension]
    ctrl: list[Dimension]

    @classmethod
    def of(cls, model: mujoco.MjModel, units: Sequence[ActuatorUnits]) -> StateMap:
        act: list[Dimension] = [DIMENSIONLESS] * model.na
        for i, u in enumerate(units):
            adr, num = int(model.actuator_actadr[i]), int(model.actuator_actnum[i])
            if adr >= 0 and u.act is not None:
                act[adr : adr + num] = [u.act] * num
        return cls(qpos_dimensions(model), qvel_dimensions(model), act, [u.ctrl for u in units])

    def factors(self, scales: ScaleFactors, which: str) -> np.ndarray:
        cache: dict[Dimension, float] = {}
        out = []
        for d in getattr(self, which):
            if d not in cache:
                cache[d] = scales.factor(d)
            out.append(cache[d])
        return np.asarray(out, dtype=float)


#: Largest nondimensional excursion of the state below which a check is "not exercised": models
#: that barely move agree whatever their scale (two unrelated models at rest, say).
MIN_EXCURSION = 1e-3
#: Size of the perturbation whose growth in model 1 alone measures how sensitive the dynamics are,
#: relative to the size of the nondimensional state it perturbs (``max(1, |x|)``).
PROBE = 1e-12
#: Machine epsilon: the relative rounding with which the scaled state starts and every step continues.
EPS = float(np.finfo(float).eps)
#: How far above :attr:`CheckResult.rounding` (rounding of the state, amplified as model 1 amplifies a
#: perturbation) a deviation may be and still be called "sensitive dynamics": a step rounds many
#: operations, not one, in every entry.
ROUNDING_MARGIN = 100.0
#: Relative size of the start perturbations of model 1's ensemble (a few dozen roundings of the state).
FLOOR_PROBE = 1e-14
#: Members of that ensemble by default (random directions).
ENSEMBLE = 6


@dataclass(frozen=True, repr=False)
class CheckResult:
    """Outcome of :func:`check_scaled`."""

    steps: int
    max_deviation: float
    initial_deviation: float
    worst: str  #: which state entry deviated most
    worst_step: int
    tol: float
    reference: ScaleFactors
    factors: ScaleFactors
    max_contacts: int
    max_constraints: int = 0  #: largest number of constraint rows (contacts, limits, equalities, friction loss)
    excursion: float = 0.0  #: largest nondimensional change of model 1's state from its start
    deviation: np.ndarray | None = None  #: (steps,) largest nondimensional deviation after each step
    growth: np.ndarray | None = None  #: (steps,) deviation of model 1 from itself started ``probe`` away
    size: np.ndarray | None = None  #: (steps,) largest ``max(1, |x|)`` of model 1's nondimensional state so far
    probe: float = PROBE  #: size of the perturbation of model 1's twin: PROBE times its starting state's size
    min_excursion: float = MIN_EXCURSION
    exact_solver_deviation: float | None = None  #: the same check with the constraint solver run to convergence
    floor: np.ndarray | None = None  #: (steps,) largest spread of model 1's ensemble (``FLOOR_PROBE`` perturbations) from model 1
    ensemble: int = 0  #: members of that ensemble

    @property
    def exercised(self) -> bool:
        """Whether the models moved enough for the check to mean anything."""
        return self.excursion >= self.min_excursion

    @property
    def amplification(self) -> float:
        """How much model 1 alone amplifies a small relative perturbation of its state, by the end (max over time)."""
        return float(self.growth.max() / self.probe) if self.growth is not None and len(self.growth) else 1.0

    @property
    def rounding(self) -> np.ndarray | None:
        """``(steps,)`` what rounding alone can grow to by each step ``k``: the larger of
        ``eps |x|_k A_k sum_{j<=k} 1/A_j`` and the spread of model 1's ensemble so far (:attr:`floor`).

        Every step rounds the nondimensional state to ``eps`` of its size, and what step ``j``
        rounds is amplified by ``A_k / A_j`` until step ``k``. ``|x|_k`` is the largest size
        ``max(1, |x|)`` of the state so far and ``A_k = max(1, max_{j<=k} growth_j / probe)`` how
        much model 1 alone has amplified a perturbation so far. Without amplification this is
        ``k eps |x|``, the sum of ``k`` roundings; with exponential growth the first steps dominate.
        """
        if self.growth is None or self.size is None:
            return None
        amp = np.maximum(np.maximum.accumulate(np.nan_to_num(self.growth, nan=np.inf)) / self.probe, 1.0)
        with np.errstate(invalid="ignore"):
            linear = EPS * np.maximum.accumulate(self.size) * amp * np.cumsum(1.0 / amp)
        if self.floor is None:
            return linear
        # Where contact makes the dynamics nonlinear, one direction's linear growth underestimates what
        # rounding can do; the ensemble's spread (perturbations of a few dozen roundings) measures it.
        return np.maximum(linear, np.maximum.accumulate(np.nan_to_num(self.floor, nan=np.inf)))

    @property
    def rounding_ratio(self) -> float:
        """Largest ratio of the deviation to :attr:`rounding` over the steps (at most ROUNDING_MARGIN: sensitive dynamics)."""
        rounding = self.rounding
        if rounding is None or self.deviation is None or not len(self.deviation):
            return math.inf
        with np.errstate(invalid="ignore"):
            ratio = self.deviation / rounding
        return float(np.max(np.nan_to_num(ratio, nan=0.0)))

    @property
    def sensitive(self) -> bool:
        """The deviation stays, at every step, within ROUNDING_MARGIN times what rounding of the state
        amplified by the dynamics alone can explain (:attr:`rounding`)."""
        return self.rounding_ratio <= ROUNDING_MARGIN

    @property
    def state_size(self) -> float:
        """Largest ``max(1, |x|)`` of model 1's nondimensional state over the run."""
        return float(self.size.max()) if self.size is not None and len(self.size) else 1.0

    @property
    def equivalent(self) -> bool:
        return self.exercised and self.max_deviation <= self.tol and self.initial_deviation <= self.tol

    @property
    def verdict(self) -> str:
        if not self.exercised:
            return "not exercised"
        return "equivalent" if self.equivalent else "not equivalent"

    def explanation(self) -> str:
        """One sentence on what the deviation means."""
        if not self.exercised:
            return (
                f"the models barely moved (largest nondimensional change of the state {self.excursion:.1e} < {self.min_excursion:g}): "
                "excite them (--perturb, random controls) before calling them equivalent"
            )
        amp = f"model 1 alone amplifies a {PROBE:g} relative perturbation {self.amplification:.3g}-fold"
        if self.floor is not None and len(self.floor):
            amp += f", and {self.ensemble} perturbations of it by {FLOOR_PROBE:g} spread by up to {float(np.max(self.floor)):.2g}"
        if self.equivalent:
            return f"the deviation stays at rounding level ({amp})"
        if self.exact_solver_deviation is not None and self.exact_solver_deviation <= self.tol:
            return (
                f"with the constraint solver run to convergence (tolerance 0) the deviation is {self.exact_solver_deviation:.1e}: "
                "the scale is right; the difference comes from the solver's early termination, whose stopping test is not "
                "scale-invariant (docs/scaling_models.md)"
            )
        within = f"the deviation stays within {self.rounding_ratio:.2g} x the rounding of a state of size {self.state_size:.3g} so amplified"
        if self.sensitive:
            return f"{amp} and {within}: sensitive (chaotic or contact) dynamics, not necessarily a bad scale"
        return (
            f"{amp}, but the deviation reaches {self.rounding_ratio:.2g} x the rounding of a state of size {self.state_size:.3g} so amplified "
            f"(at most {ROUNDING_MARGIN:g} is rounding): the models are not a scaled copy of each other"
        )

    def __repr__(self) -> str:
        verdict = "equivalent" if self.equivalent else "NOT equivalent"
        return (
            f"CheckResult({verdict}: max nondimensional deviation {self.max_deviation:.3e} (tol {self.tol:g}) over {self.steps} steps, "
            f"worst {self.worst or '-'} at step {self.worst_step})"
        )

    def to_dict(self) -> dict[str, object]:
        return {
            "steps": self.steps,
            "max_nondimensional_deviation": self.max_deviation,
            "initial_deviation": self.initial_deviation,
            "worst_entry": self.worst,
            "worst_step": self.worst_step,
            "tol": self.tol,
            "verdict": self.verdict,
            "explanation": self.explanation(),
            "excursion": self.excursion,
            "min_excursion": self.min_excursion,
            "amplification_of_1e-12": self.amplification,
            "state_size": self.state_size,
            "rounding_ratio": self.rounding_ratio,
            "sensitive_dynamics": self.sensitive,
            "exact_solver_deviation": self.exact_solver_deviation,
            "ensemble": self.ensemble,
            "ensemble_spread": float(np.max(self.floor)) if self.floor is not None and len(self.floor) else None,
            "max_contacts": self.max_contacts,
            "max_constraint_rows": self.max_constraints,
            "reference": {"mass": self.reference.mass, "length": self.reference.length, "time": self.reference.time},
            "factors": {"mass": self.factors.mass, "length": self.factors.length, "time": self.factors.time},
        }


def _entry_names(model: mujoco.MjModel) -> list[str]:
    names = ["time"]
    for part, n, adr_of in (("qpos", model.nq, model.jnt_qposadr), ("qvel", model.nv, model.jnt_dofadr)):
        labels = [f"{part}[{i}]" for i in range(n)]
        for j in range(model.njnt):
            jn = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"
            start = int(adr_of[j])
            end = int(adr_of[j + 1]) if j + 1 < model.njnt else n
            for i in range(start, end):
                labels[i] = f"{part}[{i}] ({jn})"
        names += labels
    names += [f"act[{i}]" for i in range(model.na)]
    return names


def _scalar_qpos(model: mujoco.MjModel) -> np.ndarray:
    """Mask of the ``qpos`` entries of hinge and slide joints (quaternions and free positions excluded)."""
    scalar = np.zeros(model.nq, dtype=bool)
    for j in range(model.njnt):
        if model.jnt_type[j] in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            scalar[model.jnt_qposadr[j]] = True
    return scalar


def check_scaled(
    model1: mujoco.MjModel,
    model2: mujoco.MjModel,
    units: Sequence[ActuatorUnits],
    factors: ScaleFactors,
    *,
    steps: int = 1000,
    key: int | None = None,
    perturb: float = 0.0,
    seed: int = 0,
    controls: np.ndarray | Callable[[int], np.ndarray] | None = None,
    tol: float = 1e-8,
    min_excursion: float = MIN_EXCURSION,
    exact_solver: bool = True,
    names: tuple[str, str] = ("system 1", "system 2"),
    ensemble: int = ENSEMBLE,
) -> CheckResult:
    """Simulate both models from the same nondimensional state with scaled controls.

    Model 1 starts from ``qpos0`` (or keyframe ``key``), plus an optional Gaussian perturbation of
    nondimensional size ``perturb`` on hinge/slide positions and all velocities; model 2 starts
    from that state mapped by ``factors``. Controls are system-1 values (``controls[k]`` at step
    ``k``, zero if ``None``), multiplied by each actuator's ctrl factor for model 2. Both models
    take ``steps`` steps with their own timesteps; after every step the states are made
    nondimensional with :func:`reference_base` (model 2's reference is model 1's times the
    factors) and the largest absolute difference of any entry is recorded. A third run, model 1
    again from a state ``PROBE`` times its size away, measures how much the dynamics alone amplify
    a small difference, and ``ensemble`` more copies of model 1, each ``FLOOR_PROBE`` times its size
    away in a random direction, how far rounding can spread where one direction's linear growth
    underestimates it (contact); a deviation within ``ROUNDING_MARGIN`` times the larger of the two, at
    every step, is sensitive dynamics (:attr:`CheckResult.rounding`,
    :attr:`CheckResult.sensitive`), one above it a bad scale. A run whose state changes by less than
    ``min_excursion`` is "not exercised". When the pair fails with constraints active and
    ``exact_solver``, the check is repeated with the constraint solver run to convergence
    (tolerance 0), whose stopping test is then out of play (:attr:`CheckResult.exact_solver_deviation`).
    Divergence raises :class:`SimulationError` naming the model by ``names`` (the CLI: its file).
    """
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise InputError("<argument>", "steps", steps, "a whole number of steps >= 1")
    if model1.nq != model2.nq or model1.nv != model2.nv or model1.nu != model2.nu or model1.na != model2.na:
        raise InputError(
            "<models>",
            "structure",
            f"nq/nv/nu/na {model1.nq}/{model1.nv}/{model1.nu}/{model1.na} vs {model2.nq}/{model2.nv}/{model2.nu}/{model2.na}",
            "two models with the same joints and actuators",
        )
    if key is not None and not 0 <= key < model1.nkey:
        raise InputError("<argument>", "--key", key, f"a keyframe index below {model1.nkey}")
    if isinstance(ensemble, bool) or not isinstance(ensemble, int) or ensemble < 0:
        raise InputError("<argument>", "ensemble", ensemble, "a whole number of perturbed copies >= 0")
    run = _Pair(model1, model2, units, factors, steps, key, perturb, seed, controls, names=names, ensemble=ensemble)
    result = run.simulate()
    result = replace(result, tol=tol, min_excursion=min_excursion)
    if exact_solver and not result.equivalent and result.exercised and result.max_constraints > 0 and model1.opt.tolerance > 0:
        exact = _Pair(model1, model2, units, factors, steps, key, perturb, seed, controls, solver_tol=0.0, names=names).simulate()
        result = replace(result, exact_solver_deviation=exact.max_deviation)
    return result


@dataclass
class _Pair:
    """One run of :func:`check_scaled`: model 1, model 2 and model 1's twin, stepped together."""

    model1: mujoco.MjModel
    model2: mujoco.MjModel
    units: Sequence[ActuatorUnits]
    factors: ScaleFactors
    steps: int
    key: int | None
    perturb: float
    seed: int
    controls: np.ndarray | Callable[[int], np.ndarray] | None
    solver_tol: float | None = None
    names: tuple[str, str] = ("system 1", "system 2")
    ensemble: int = 0

    def simulate(self) -> CheckResult:
        from equiv_bench.models.timestep import check_healthy, disable_autoreset

        factors, steps, controls = self.factors, self.steps, self.controls
        m1, m2, mp = _copy_model(self.model1), _copy_model(self.model2), _copy_model(self.model1)
        for m in (m1, m2, mp):
            disable_autoreset(m)
            if self.solver_tol is not None:
                m.opt.tolerance = self.solver_tol
        smap = StateMap.of(m1, self.units)
        ref1 = reference_base(m1, steps)
        ref2 = ScaleFactors(BASE_NAMES, BASE_DIMENSIONS, tuple(r * f for r, f in zip(ref1.ratios, factors.ratios, strict=True)))
        fq, fv, fa, fc = (smap.factors(factors, w) for w in ("qpos", "qvel", "act", "ctrl"))
        n1 = [smap.factors(ref1, w) for w in ("qpos", "qvel", "act")]
        n2 = [smap.factors(ref2, w) for w in ("qpos", "qvel", "act")]

        d1, d2, dp = mujoco.MjData(m1), mujoco.MjData(m2), mujoco.MjData(mp)
        if self.key is not None:
            for m, d in ((m1, d1), (m2, d2), (mp, dp)):
                mujoco.mj_resetDataKeyframe(m, d, self.key)
        initial = float(np.max(np.abs(_nondim(d1, n1, ref1) - _nondim(d2, n2, ref2))))
        scalar = _scalar_qpos(m1)
        rng = np.random.default_rng(self.seed)
        if self.perturb:
            d1.qpos[scalar] += self.perturb * rng.standard_normal(int(scalar.sum())) * n1[0][scalar]
            d1.qvel[:] += self.perturb * rng.standard_normal(m1.nv) * n1[1]
        d2.time = d1.time * factors.time
        d2.qpos[:] = d1.qpos * fq
        d2.qvel[:] = d1.qvel * fv
        d2.act[:] = d1.act * fa
        d2.mocap_pos[:] = d1.mocap_pos * factors.length
        d2.mocap_quat[:] = d1.mocap_quat
        start = _nondim(d1, n1, ref1)
        # The twin of model 1, PROBE times the state's size away in a random nondimensional direction of
        # its hinges, slides and velocities (an absolute 1e-12 would be lost in the rounding of a large state).
        probe = PROBE * _size(start)
        dp.time, dp.act[:] = d1.time, d1.act
        dp.qpos[:], dp.qvel[:] = d1.qpos, d1.qvel
        direction = np.concatenate([rng.standard_normal(int(scalar.sum())), rng.standard_normal(m1.nv)])
        direction *= probe / max(float(np.max(np.abs(direction))), 1e-300)
        dp.qpos[scalar] += direction[: int(scalar.sum())] * n1[0][scalar]
        dp.qvel[:] += direction[int(scalar.sum()) :] * n1[1]

        twins = []
        for _ in range(self.ensemble):  # model 1's ensemble: FLOOR_PROBE times the state's size away, random directions
            mt = _copy_model(m1)
            dt = mujoco.MjData(mt)
            dt.time, dt.act[:], dt.qpos[:], dt.qvel[:] = d1.time, d1.act, d1.qpos, d1.qvel
            dt.mocap_pos[:], dt.mocap_quat[:] = d1.mocap_pos, d1.mocap_quat
            step = np.concatenate([rng.standard_normal(int(scalar.sum())), rng.standard_normal(m1.nv)])
            step *= FLOOR_PROBE * _size(start) / max(float(np.max(np.abs(step))), 1e-300)
            dt.qpos[scalar] += step[: int(scalar.sum())] * n1[0][scalar]
            dt.qvel[:] += step[int(scalar.sum()) :] * n1[1]
            twins.append((mt, dt))
        names = _entry_names(m1)
        deviation, growth, size = np.empty(steps), np.empty(steps), np.empty(steps)
        floor = np.zeros(steps)
        worst, worst_step, max_dev, max_con, max_efc, excursion = "", 0, 0.0, 0, 0, 0.0
        for k in range(steps):
            if controls is not None:
                u = controls(k) if callable(controls) else controls[k]
                d1.ctrl[:] = dp.ctrl[:] = u
                d2.ctrl[:] = np.asarray(u, dtype=float) * fc
                for _, dt in twins:
                    dt.ctrl[:] = u
            mujoco.mj_step(m1, d1)
            mujoco.mj_step(m2, d2)
            mujoco.mj_step(mp, dp)
            check_healthy(m1, d1, self.names[0])
            check_healthy(m2, d2, self.names[1])
            max_con = max(max_con, d1.ncon, d2.ncon)
            max_efc = max(max_efc, d1.nefc, d2.nefc)
            x1 = _nondim(d1, n1, ref1)
            diff = np.abs(x1 - _nondim(d2, n2, ref2))
            i = int(np.argmax(diff))
            deviation[k] = diff[i]
            growth[k] = float(np.max(np.abs(x1[1:] - _nondim(dp, n1, ref1)[1:]))) if np.isfinite(dp.qpos).all() else np.inf
            for mt, dt in twins:
                mujoco.mj_step(mt, dt)
                spread = float(np.max(np.abs(x1[1:] - _nondim(dt, n1, ref1)[1:]))) if np.isfinite(dt.qpos).all() else np.inf
                floor[k] = max(floor[k], spread)
            size[k] = _size(x1)
            excursion = max(excursion, float(np.max(np.abs(x1[1:] - start[1:]), initial=0.0)))
            if diff[i] > max_dev:
                max_dev, worst, worst_step = float(diff[i]), names[i], k + 1
        return CheckResult(
            steps, max_dev, initial, worst, worst_step, 0.0, ref1, factors, max_con, max_efc,
            excursion=excursion, deviation=deviation, growth=growth, size=size, probe=probe,
            floor=floor if twins else None, ensemble=len(twins),
        )  # fmt: skip


def random_controls(
    model: mujoco.MjModel, units: Sequence[ActuatorUnits], steps: int, seed: int, hold: int = 1
) -> np.ndarray:
    """``(steps, nu)`` system-1 controls, piecewise constant over ``hold`` steps (equal nondimensional
    time on both models, whose steps scale): uniform in ``ctrlrange`` where limited, else Gaussian
    with a tenth of the reference value of the control's own dimension (:func:`reference_base`):
    a motor's a force or torque, a position servo's a length or an angle (0.1 rad) about ``qpos0``."""
    if hold < 1:
        raise InputError("<argument>", "--hold", hold, "a whole number of steps >= 1")
    rng = np.random.default_rng(seed)
    ref = reference_base(model, steps)
    segments = -(-steps // hold)
    out = np.empty((segments, model.nu))
    for i, u in enumerate(units):
        lo, hi = model.actuator_ctrlrange[i]
        if model.actuator_ctrllimited[i] and hi > lo:
            out[:, i] = rng.uniform(lo, hi, segments)
        else:
            centre = 0.0
            if u.ctrl == u.length and model.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_JOINT:  # a position servo on a joint
                centre = float(model.qpos0[model.jnt_qposadr[model.actuator_trnid[i, 0]]])
            out[:, i] = centre + 0.1 * ref.factor(u.ctrl) * rng.standard_normal(segments)
    return np.repeat(out, hold, axis=0)[:steps]


def _copy_model(model: mujoco.MjModel) -> mujoco.MjModel:
    import copy

    return copy.copy(model)


def _nondim(d: mujoco.MjData, norms: Sequence[np.ndarray], ref: ScaleFactors) -> np.ndarray:
    return np.concatenate(([d.time / ref.time], d.qpos / norms[0], d.qvel / norms[1], d.act / norms[2]))


def _size(x: np.ndarray) -> float:
    """``max(1, |x|)`` of a nondimensional state ``(time, qpos, qvel, act)``, time included: each entry is carried to ``eps`` of it."""
    return max(1.0, float(np.max(np.abs(x), initial=0.0))) if np.isfinite(x).all() else math.inf
