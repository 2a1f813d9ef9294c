"""Experiments on any MJCF arm: the two models, the controlled joints, the actuation, the references.

An MJCF model (``system1: {model: arm.xml}``) is used as it is (:func:`model_pair`): system 2
is another model file or the MJCF similitude transform of system 1's (``system2: {scale:
{gravity: 1.62 m/s^2, length: 2, mass: 8}}``).

For a model, the controller drives named hinge joints (``controller.joints``, default every
hinge). A torque law acts through the model's own plain torque motors on those joints, or
through torque motors the runner adds (``controller.actuators``); the added motors replace the
model's actuators on those joints, which are kept in the model with zero force so every index
(``ctrl``, keyframes) stays as written. ``position_servo`` writes the reference angle to the
model's own position servos. Both the plant and the controller's design model (the nominal
model) get the same edits.

A model's reference mass, length and time (which make its signals nondimensional) are those of
:func:`equiv_bench.mjcf.check.reference_base` for system 1: its total mass, ``stat.extent``
and ``1 / equiv_Omega`` or ``sqrt(extent / |g|)``; system 2's are system 1's times the factors,
so the comparison measures exactly the departure from the declared similitude. What breaks it
is listed as the model fields whose values differ from the transform of system 1's
(:func:`field_mismatches`): the pi groups of a general model.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np

from equiv_bench.control.joints import JointMap
from equiv_bench.control.native_pd import is_plain_motor
from equiv_bench.errors import InputError
from equiv_bench.experiment.compare import References
from equiv_bench.experiment.files import Experiment, ScaleChoice, SystemRef
from equiv_bench.experiment.sources import LABELS, SPATIAL_FIELDS, FieldMismatch, ModelPair, ModelPlant, ModelSide, experiment_dir
from equiv_bench.mjcf import factors_between, load_spec, model_gravity, read_scale_fields, resolve_factors, scale_spec, scaled_xml
from equiv_bench.mjcf.check import reference_base
from equiv_bench.mjcf.fields import FieldAddress, FieldError, element_label, parse_address, read_field, write_field
from equiv_bench.similitude.scaling import ScaleFactors
from equiv_bench.similitude.units import ACCELERATION, parse_quantity


def _compile(spec: mujoco.MjSpec, where: str, key: str) -> mujoco.MjModel:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return spec.copy().compile()
        except ValueError as exc:
            raise InputError(where, key, " ".join(str(exc).split())[:200], "an MJCF model MuJoCo compiles") from None


def model_address(exp: Experiment, key: str, text: str, value: object) -> FieldAddress:
    """An ``errors`` or ``tolerances.parameters`` key parsed (:func:`equiv_bench.mjcf.fields.parse_address`), or the error naming it."""
    try:
        return parse_address(text)
    except FieldError as exc:
        raise InputError(exp.source, key, value, exc.expected) from None


def read_model_field(spec: mujoco.MjSpec, addr: FieldAddress, exp: Experiment, key: str, value: object, *, nonzero: bool = True) -> np.ndarray:
    """The values an address names in ``spec`` (:func:`~equiv_bench.mjcf.fields.read_field`), or the error naming the key."""
    try:
        return read_field(spec, addr, nonzero=nonzero)
    except FieldError as exc:
        raise InputError(exp.source, key, value, exc.expected) from None


def apply_model_errors(spec: mujoco.MjSpec, errors: dict[str, float], exp: Experiment, label: str) -> None:
    """Multiply each addressed attribute by ``1 + e`` (``body.forearm.mass: 0.05`` is 5% heavy; a whole
    vector is scaled as one, ``body.forearm.ipos[2]`` is one component), in place."""
    for key, err in errors.items():
        where = f"{label}.errors.{key}"
        addr = model_address(exp, where, key, err)
        values = read_model_field(spec, addr, exp, where, err)
        write_field(spec, addr, values * (1 + err))


def _scale_choice(choice: ScaleChoice, exp: Experiment, spec1: mujoco.MjSpec) -> ScaleFactors:
    gravity = None
    if choice.gravity is not None:
        q = parse_quantity(choice.gravity, file=exp.source, key="system2.scale.gravity")
        if q.dimension != ACCELERATION or not q.value > 0:
            raise InputError(exp.source, "system2.scale.gravity", choice.gravity, "a positive acceleration with units, e.g. '1.62 m/s^2'")
        gravity = q.value
    return resolve_factors(
        length=choice.length,
        mass=choice.mass,
        time=choice.time,
        gravity=gravity,
        model_gravity=model_gravity(spec1),
        source=exp.source,
        key="system2.scale",
    )


def _hinges(model: mujoco.MjModel) -> list[str]:
    return [
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        for j in range(model.njnt)
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
    ]


def controlled_joints(exp: Experiment, model: mujoco.MjModel) -> list[str]:
    """``controller.joints``, checked: named hinge joints of the model (default: every named hinge)."""
    names = exp.controller.joints if exp.controller.joints is not None else _hinges(model)
    if not names:
        raise InputError(exp.source, "controller.joints", exp.controller.joints, "hinge joints of the model to control (it has none)")
    for i, name in enumerate(names):
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j < 0:
            raise InputError(exp.source, f"controller.joints[{i}]", name, f"a joint of the model: {', '.join(_hinges(model))}")
        if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            raise InputError(exp.source, f"controller.joints[{i}]", name, "a hinge joint (the laws act on joint angles)")
    if len(set(names)) != len(names):
        raise InputError(exp.source, "controller.joints", names, "each joint once")
    return list(names)


def _actuators_on(model: mujoco.MjModel, joint: str) -> list[int]:
    j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
    return [a for a in range(model.nu) if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and model.actuator_trnid[a, 0] == j]


def is_position_servo(model: mujoco.MjModel, a: int) -> bool:
    """``force = kp (ctrl - q) - kv qd``: fixed gain ``kp``, affine bias ``(0, -kp, -kv)``, no dynamics."""
    g, b = model.actuator_gainprm[a], model.actuator_biasprm[a]
    return bool(
        model.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
        and model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE
        and model.actuator_dyntype[a] == mujoco.mjtDyn.mjDYN_NONE
        and g[0] != 0
        and g[0] == -b[1]
        and b[0] == 0
    )


def choose_actuation(exp: Experiment, model: mujoco.MjModel, joints: Sequence[str], output: str) -> tuple[str, list[int]]:
    """``(actuation, actuator per joint)``; ``actuation`` is ``model`` (the model's own) or ``motors`` (to add)."""
    want = exp.controller.actuators
    suits = is_position_servo if output == "position" else is_plain_motor
    kind = "position servo" if output == "position" else "plain torque motor (gear 1, force = ctrl)"
    own: list[int] = []
    for name in joints:
        acts = _actuators_on(model, name)
        if len(acts) == 1 and suits(model, acts[0]):
            own.append(acts[0])
        elif want == "model" or output == "position":
            found = ", ".join(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"#{a}" for a in acts) or "none"
            raise InputError(exp.source, "controller.actuators", want, f"one {kind} on joint {name} (the model has: {found})")
    if output == "position":
        if want == "motors":
            raise InputError(exp.source, "controller.actuators", want, "model (position_servo drives the model's own position servos)")
        return "model", own
    if want == "model" or (want == "auto" and len(own) == len(joints)):
        return "model", own
    return "motors", [model.nu + j for j in range(len(joints))]


def add_motors(spec: mujoco.MjSpec, model: mujoco.MjModel, joints: Sequence[str]) -> None:
    """Torque motors ``equiv_motor_<joint>`` (gear 1, unlimited); the model's actuators on those joints give zero force."""
    for name in joints:
        for a in _actuators_on(model, name):
            act = spec.actuators[a]  # the spec's order is the compiled order
            act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
            act.gainprm = [0.0] * 10
            act.biastype = mujoco.mjtBias.mjBIAS_NONE
            act.biasprm = [0.0] * 10
    for name in joints:
        motor = spec.add_actuator(name=f"equiv_motor_{name}", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        motor.set_to_motor()
        motor.gear = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE


#: Compiled fields compared between system 2 and the transform of system 1 (the physics; not
#: derived quantities such as subtree masses or invweights, nor visuals).
COMPARED_FIELDS: dict[str, mujoco.mjtObj] = {
    "body_pos": mujoco.mjtObj.mjOBJ_BODY,
    "body_quat": mujoco.mjtObj.mjOBJ_BODY,
    "body_ipos": mujoco.mjtObj.mjOBJ_BODY,
    "body_iquat": mujoco.mjtObj.mjOBJ_BODY,
    "body_mass": mujoco.mjtObj.mjOBJ_BODY,
    "body_inertia": mujoco.mjtObj.mjOBJ_BODY,
    "body_gravcomp": mujoco.mjtObj.mjOBJ_BODY,
    "jnt_pos": mujoco.mjtObj.mjOBJ_JOINT,
    "jnt_axis": mujoco.mjtObj.mjOBJ_JOINT,
    "jnt_range": mujoco.mjtObj.mjOBJ_JOINT,
    "jnt_stiffness": mujoco.mjtObj.mjOBJ_JOINT,
    "dof_damping": mujoco.mjtObj.mjOBJ_DOF,
    "dof_armature": mujoco.mjtObj.mjOBJ_DOF,
    "dof_frictionloss": mujoco.mjtObj.mjOBJ_DOF,
    "geom_size": mujoco.mjtObj.mjOBJ_GEOM,
    "geom_pos": mujoco.mjtObj.mjOBJ_GEOM,
    "geom_friction": mujoco.mjtObj.mjOBJ_GEOM,
    "site_pos": mujoco.mjtObj.mjOBJ_SITE,
    "actuator_gear": mujoco.mjtObj.mjOBJ_ACTUATOR,
    "actuator_gainprm": mujoco.mjtObj.mjOBJ_ACTUATOR,
    "actuator_biasprm": mujoco.mjtObj.mjOBJ_ACTUATOR,
    "actuator_ctrlrange": mujoco.mjtObj.mjOBJ_ACTUATOR,
    "actuator_forcerange": mujoco.mjtObj.mjOBJ_ACTUATOR,
    "tendon_stiffness": mujoco.mjtObj.mjOBJ_TENDON,
    "tendon_damping": mujoco.mjtObj.mjOBJ_TENDON,
}
#: Relative difference above which a field breaks the common scale (values agree to rounding otherwise).
FIELD_RTOL = 1e-9


def _element(model: mujoco.MjModel, obj: mujoco.mjtObj, i: int) -> str:
    """``body 'forearm'``, or ``geom #4`` for an element without a name (the address ``geom.#4``)."""
    if obj == mujoco.mjtObj.mjOBJ_DOF:
        obj, i = mujoco.mjtObj.mjOBJ_JOINT, int(model.dof_jntid[i])
    kind = obj.name.removeprefix("mjOBJ_").lower()
    return element_label(kind, mujoco.mj_id2name(model, obj, i) or "", i)


def field_mismatches(expected: mujoco.MjModel, actual: mujoco.MjModel, rtol: float = FIELD_RTOL) -> list[FieldMismatch]:
    """Fields of ``actual`` that differ from ``expected`` (the transform of system 1), plus gravity and step."""
    out: list[FieldMismatch] = []
    for name, obj in COMPARED_FIELDS.items():
        a, b = np.asarray(getattr(expected, name), dtype=float), np.asarray(getattr(actual, name), dtype=float)
        if a.shape != b.shape:
            out.append(FieldMismatch(name, "the model's structure", 0, float(a.size), float(b.size)))
            continue
        if a.size == 0:
            continue
        a2, b2 = a.reshape(a.shape[0], -1), b.reshape(b.shape[0], -1)
        bad = np.abs(a2 - b2) > rtol * np.maximum(np.abs(a2), np.abs(b2))
        spatial = name in SPATIAL_FIELDS
        for i, k in zip(*np.nonzero(bad), strict=True):
            vectors = (tuple(map(float, a2[i])), tuple(map(float, b2[i]))) if spatial else ((), ())
            out.append(FieldMismatch(name, _element(expected, obj, int(i)), int(k), float(a2[i, k]), float(b2[i, k]), a2.shape[1] == 1, *vectors))
    for name, a, b in (("opt_gravity", expected.opt.gravity, actual.opt.gravity), ("opt_timestep", [expected.opt.timestep], [actual.opt.timestep])):
        a1, b1 = np.atleast_1d(a).astype(float), np.atleast_1d(b).astype(float)
        vectors = (tuple(map(float, a1)), tuple(map(float, b1))) if name in SPATIAL_FIELDS else ((), ())
        for k, (x, y) in enumerate(zip(a1, b1, strict=True)):
            if abs(x - y) > rtol * max(abs(x), abs(y)):
                out.append(FieldMismatch(name, "option", k, float(x), float(y), a1.size == 1, *vectors))
    return out


def _model_spec(ref: SystemRef, exp: Experiment, label: str) -> mujoco.MjSpec:
    path = experiment_dir(exp) / str(ref.model)
    if not path.is_file():
        raise InputError(exp.source, f"{label}.model", ref.model, f"an existing MJCF file (relative to {experiment_dir(exp)})")
    return load_spec(path)


def model_pair(exp: Experiment) -> ModelPair:
    """Both MJCF systems of an experiment: nominal and as-built models, joints, actuation, references."""
    r1, r2 = exp.system1, exp.system2
    if r1.scale is not None:
        raise InputError(exp.source, "system1.scale", "...", "a model for system 1 (scale: is system 2's transform of it)")
    nominal1 = _model_spec(r1, exp, "system1")
    m1 = _compile(nominal1, exp.source, "system1.model")
    if r2.model is not None:
        nominal2 = _model_spec(r2, exp, "system2")
        m2 = _compile(nominal2, exp.source, "system2.model")
        if r2.scale is not None:
            factors = _scale_choice(r2.scale, exp, nominal1)
        elif read_scale_fields(m1) != read_scale_fields(m2):
            factors = factors_between(m1, m2)
        else:
            raise InputError(
                exp.source, "system2.scale", None, "the scale from system 1's model to system 2's ({gravity:, length:, mass:}, any three), "
                "or a system 2 written by 'equiv-bench scale' (its equiv_scale_* fields record it)"
            )
    else:
        factors = _scale_choice(r2.scale, exp, nominal1)  # type: ignore[arg-type]
        nominal2 = nominal1.copy()
        scale_spec(nominal2, factors, source=exp.source, compiled=m1)
    nominals = {"system1": nominal1, "system2": nominal2}
    plants = {}
    for label, ref in (("system1", r1), ("system2", r2)):
        plants[label] = nominals[label].copy()
        apply_model_errors(plants[label], ref.errors, exp, label)
    # The pi groups of a general model: system 2's fields against the transform of system 1's.
    expected = plants["system1"].copy()
    scale_spec(expected, factors, source=exp.source, compiled=_compile(plants["system1"], exp.source, "system1.errors"))
    mismatches = field_mismatches(_compile(expected, exp.source, "system1"), _compile(plants["system2"], exp.source, "system2"))

    from equiv_bench.control import load_controller_class  # the controller decides the actuation

    output = load_controller_class(exp.controller.kind, file=exp.source).OUTPUT
    joints = controlled_joints(exp, m1)
    ref1 = reference_base(m1, 1)
    sides: dict[str, ModelSide] = {}
    for label in LABELS:
        model = _compile(nominals[label], exp.source, f"{label}.model")
        controlled_joints(exp, model)  # both models have the joints
        actuation, actuators = choose_actuation(exp, model, joints, output)
        edited = {}
        for which, spec in (("design", nominals[label].copy()), ("plant", plants[label].copy())):
            if actuation == "motors":
                add_motors(spec, model, joints)
            edited[which] = spec
        design_model = _compile(edited["design"], exp.source, f"{label}.model")
        f = factors.ratios if label == "system2" else (1.0, 1.0, 1.0)
        mass, length, time = (r * k for r, k in zip(ref1.ratios, f, strict=True))
        refs = References(Omega=1.0 / time, length=length, torque=mass * length**2 / time**2)
        ref = getattr(exp, label)
        name = Path(str(ref.model)).stem if ref.model is not None else f"{Path(str(r1.model)).stem}_scaled"
        sides[label] = ModelSide(
            name=name + ("_as_built" if ref.errors else ""),
            xml=scaled_xml(edited["plant"]),
            design_xml=scaled_xml(edited["design"]),
            refs=refs,
            joints=JointMap.of_model(design_model, joints, actuators),
            actuation=actuation,
            errors=dict(ref.errors),
            gravity=float(np.linalg.norm(design_model.opt.gravity)),
            spec=edited["plant"],
        )
    return ModelPair(sides, factors, mismatches)


def model_variant(
    side: ModelSide, changes: Sequence[tuple[FieldAddress, np.ndarray]], name: str, values: tuple[tuple[str, float], ...] = ()
) -> ModelPlant:
    """The side's as-built plant with each addressed field set to the values given (its MJCF, written
    from a copy of the plant's spec: the model file's own attributes, as ``errors:`` edits them);
    ``values`` record what was drawn, by address."""
    if side.spec is None:
        raise ValueError(f"{side.name}: the plant's spec is not in this process (model variants are made where the experiment was prepared)")
    spec = side.spec.copy()
    for addr, v in changes:
        write_field(spec, addr, v)
    return ModelPlant(name, scaled_xml(spec), values)
