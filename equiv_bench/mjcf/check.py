"""Both models from the same nondimensional state: the check that a scaled model moves like the original."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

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

    @property
    def equivalent(self) -> bool:
        return self.max_deviation <= self.tol and self.initial_deviation <= self.tol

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
            "verdict": "equivalent" if self.equivalent else "not equivalent",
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
) -> CheckResult:
    """Simulate both models from the same nondimensional state with scaled controls.

    Model 1 starts from ``qpos0`` (or keyframe ``key``), plus an optional Gaussian perturbation of
    nondimensional size ``perturb`` on hinge/slide positions and all velocities; model 2 starts
    from that state mapped by ``factors``. Controls are system-1 values (``controls[k]`` at step
    ``k``, zero if ``None``), multiplied by each actuator's ctrl factor for model 2. Both models
    take ``steps`` steps with their own timesteps; after every step the states are made
    nondimensional with :func:`reference_base` (model 2's reference is model 1's times the
    factors) and the largest absolute difference of any entry is recorded. Divergence raises
    :class:`SimulationError`.
    """
    from equiv_bench.models.timestep import check_healthy, disable_autoreset

    if model1.nq != model2.nq or model1.nv != model2.nv or model1.nu != model2.nu or model1.na != model2.na:
        raise InputError(
            "<models>",
            "structure",
            f"nq/nv/nu/na {model1.nq}/{model1.nv}/{model1.nu}/{model1.na} vs {model2.nq}/{model2.nv}/{model2.nu}/{model2.na}",
            "two models with the same joints and actuators",
        )
    m1, m2 = _copy_model(model1), _copy_model(model2)
    disable_autoreset(m1)
    disable_autoreset(m2)
    smap = StateMap.of(m1, units)
    ref1 = reference_base(m1, steps)
    ref2 = ScaleFactors(BASE_NAMES, BASE_DIMENSIONS, tuple(r * f for r, f in zip(ref1.ratios, factors.ratios, strict=True)))
    fq, fv, fa, fc = (smap.factors(factors, w) for w in ("qpos", "qvel", "act", "ctrl"))
    n1 = [smap.factors(ref1, w) for w in ("qpos", "qvel", "act")]
    n2 = [smap.factors(ref2, w) for w in ("qpos", "qvel", "act")]

    d1, d2 = mujoco.MjData(m1), mujoco.MjData(m2)
    if key is not None:
        if not 0 <= key < m1.nkey:
            raise InputError("<argument>", "--key", key, f"a keyframe index below {m1.nkey}")
        mujoco.mj_resetDataKeyframe(m1, d1, key)
        mujoco.mj_resetDataKeyframe(m2, d2, key)
    initial = float(np.max(np.abs(_nondim(d1, n1, ref1) - _nondim(d2, n2, ref2))))
    if perturb:
        rng = np.random.default_rng(seed)
        scalar = np.zeros(m1.nq, dtype=bool)
        for j in range(m1.njnt):
            if m1.jnt_type[j] in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
                scalar[m1.jnt_qposadr[j]] = True
        d1.qpos[scalar] += perturb * rng.standard_normal(int(scalar.sum())) * n1[0][scalar]
        d1.qvel[:] += perturb * rng.standard_normal(m1.nv) * n1[1]
    d2.time = d1.time * factors.time
    d2.qpos[:] = d1.qpos * fq
    d2.qvel[:] = d1.qvel * fv
    d2.act[:] = d1.act * fa
    d2.mocap_pos[:] = d1.mocap_pos * factors.length
    d2.mocap_quat[:] = d1.mocap_quat
    names = _entry_names(m1)
    worst, worst_step, max_dev, max_con, max_efc = "", 0, 0.0, 0, 0
    for k in range(steps):
        if controls is not None:
            u = controls(k) if callable(controls) else controls[k]
            d1.ctrl[:] = u
            d2.ctrl[:] = np.asarray(u, dtype=float) * fc
        mujoco.mj_step(m1, d1)
        mujoco.mj_step(m2, d2)
        check_healthy(m1, d1, "system 1")
        check_healthy(m2, d2, "system 2")
        max_con = max(max_con, d1.ncon, d2.ncon)
        max_efc = max(max_efc, d1.nefc, d2.nefc)
        diff = np.abs(_nondim(d1, n1, ref1) - _nondim(d2, n2, ref2))
        i = int(np.argmax(diff))
        if diff[i] > max_dev:
            max_dev, worst, worst_step = float(diff[i]), names[i], k + 1
    return CheckResult(steps, max_dev, initial, worst, worst_step, tol, ref1, factors, max_con, max_efc)


def random_controls(model: mujoco.MjModel, units: Sequence[ActuatorUnits], steps: int, seed: int) -> np.ndarray:
    """``(steps, nu)`` system-1 controls: uniform in ``ctrlrange`` where limited, else Gaussian
    with a tenth of the reference value of the control's dimension (:func:`reference_base`)."""
    rng = np.random.default_rng(seed)
    ref = reference_base(model, steps)
    out = np.empty((steps, model.nu))
    for i, u in enumerate(units):
        lo, hi = model.actuator_ctrlrange[i]
        if model.actuator_ctrllimited[i] and hi > lo:
            out[:, i] = rng.uniform(lo, hi, steps)
        else:
            out[:, i] = 0.1 * ref.factor(u.ctrl) * rng.standard_normal(steps)
    return out


def _copy_model(model: mujoco.MjModel) -> mujoco.MjModel:
    import copy

    return copy.copy(model)


def _nondim(d: mujoco.MjData, norms: Sequence[np.ndarray], ref: ScaleFactors) -> np.ndarray:
    return np.concatenate(([d.time / ref.time], d.qpos / norms[0], d.qvel / norms[1], d.act / norms[2]))
