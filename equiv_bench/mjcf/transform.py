"""The similitude transform of a MuJoCo model, and the check that both models move alike.

Three ratios of system 2 to system 1 fix the transform: ``s_M`` (mass), ``s_L`` (length) and
``s_T`` (time). A quantity of dimension ``M^a L^b T^c`` becomes

    q2 = s_M^a s_L^b s_T^c q1

(:class:`equiv_bench.similitude.scaling.ScaleFactors` with the base ``(M, L, T)`` computes every factor).
Angles and dimensionless coefficients are untouched. Two models related this way obey the same
nondimensional equations of motion, and with the timestep scaled too, MuJoCo's discrete
dynamics are the same map on the nondimensional state: the trajectories agree to rounding
(as long as no constraint solver with a dimensional stopping rule is involved, see
``docs/scaling_models.md``).

The transform edits an :class:`mujoco.MjSpec` element by element. For every element kind it knows
which attributes it scales (by which dimension) and which are dimensionless; any other attribute
whose value differs from MuJoCo's default, and every feature it cannot scale (plugins, flexes,
muscles, user data, ...), is collected and reported as one :class:`InputError`: nothing
dimensional is ever copied silently.

Generalised coordinates. A joint's coordinate ``Q`` is a length for slide joints and an angle
(dimensionless) for hinge and ball joints; its generalised force is ``F_Q = E / Q`` with
``E = M L^2 T^-2`` (a force for slides, a torque for hinges). Joint stiffness ``F_Q/Q``,
damping ``F_Q T/Q``, armature ``F_Q T^2/Q``, frictionloss ``F_Q``, ranges, ``ref`` and
``springref`` ``Q``. A fixed tendon takes the ``Q`` of its joints (coefficients dimensionless), a
spatial tendon is a length.

Actuators. ``gear`` is dimensionless for joint, tendon, slider-crank and body transmissions (so
the actuator length has the ``Q`` of its target and its force is ``F_Q``); for site and free-joint
transmissions ``gear[3:6]`` is a length (torque = force * gear). The control ``ctrl`` has the
dimension of what it commands: a position setpoint ``Q`` (``input="pos"`` or a fixed-gain servo with
``gainprm[0] == -biasprm[1]``), a velocity setpoint ``Q/T``, a pressure ``F_Q/L^2`` (cylinder), and
otherwise (a motor: ``force = gainprm[0] * ctrl``) the actuator force ``F_Q`` itself, so a motor's
``gainprm[0]`` stays 1 and ``ctrl`` is the joint torque (the convention of ``equiv_bench.models``).
An affine-gain command (a damper) is dimensionless. The gain carries ``F_Q / [input]``.
"""

from __future__ import annotations

import math
import os
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from equiv_bench.errors import InputError, OutputExistsError
from equiv_bench.similitude.scaling import ScaleFactors
from equiv_bench.similitude.units import (
    ACCELERATION,
    DIMENSIONLESS,
    FORCE,
    FREQUENCY,
    INERTIA,
    LENGTH,
    MASS,
    TIME,
    TORQUE,
    Dimension,
    parse_quantity,
)

# ------------------------------------------------------------------ dimensions
ENERGY = TORQUE  #: ``M L^2 T^-2``: a generalised force times its coordinate
VELOCITY = Dimension.of(L=1, T=-1)
DENSITY = Dimension.of(M=1, L=-3)
AREAL_DENSITY = Dimension.of(M=1, L=-2)
VISCOSITY = Dimension.of(M=1, L=-1, T=-1)
ANGULAR_MOMENTUM = Dimension.of(M=1, L=2, T=-1)
PRESSURE = Dimension.of(M=1, L=-1, T=-2)

#: Base of every model transform: mass, length, time.
BASE_NAMES: tuple[str, str, str] = ("M", "L", "T")
BASE_DIMENSIONS: tuple[Dimension, Dimension, Dimension] = (MASS, LENGTH, TIME)

#: ``<custom><numeric>`` fields the transform writes: the factors from the first unscaled
#: ancestor of the model (absent = 1). ``check-scaled A B`` divides B's by A's.
SCALE_FIELDS: dict[str, str] = {"time": "equiv_scale_time", "length": "equiv_scale_length", "mass": "equiv_scale_mass"}

#: Relative tolerance below which two factors count as equal (free-joint parameters).
_SAME = 1e-12


def model_factors(mass: float, length: float, time: float) -> ScaleFactors:
    """Scale factors of a model transform from the ratios ``s_M, s_L, s_T`` (system 2 / system 1)."""
    for name, v in (("mass", mass), ("length", length), ("time", time)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InputError("<argument>", f"--{name}", v, "a positive, finite scale ratio")
    return ScaleFactors(BASE_NAMES, BASE_DIMENSIONS, (float(mass), float(length), float(time)))


def parse_gravity(text: str, key: str = "--gravity") -> float:
    """Magnitude in m/s^2 of a target gravity written with units, e.g. ``'9.81 m/s^2'``."""
    q = parse_quantity(text, file="<argument>", key=key)
    if q.dimension != ACCELERATION:
        raise InputError("<argument>", key, text, "an acceleration with units, e.g. '9.81 m/s^2' (a bare number has no unit)")
    if not q.value > 0:
        raise InputError("<argument>", key, text, "a positive gravity magnitude")
    return q.value


def resolve_factors(
    *,
    length: float | None = None,
    mass: float | None = None,
    time: float | None = None,
    gravity: float | None = None,
    model_gravity: float | None = None,
    source: str = "<argument>",
) -> ScaleFactors:
    """The transform fixed by exactly three independent choices.

    ``gravity`` is the target magnitude ``|g2|`` (m/s^2) and ``model_gravity`` the model's ``|g1|``.
    Gravity scales as ``L/T^2``, so it gives ``s_T = sqrt(s_L |g1| / |g2|)`` with a length ratio or
    ``s_L = s_T^2 |g2| / |g1|`` with a time ratio; length, time and gravity together are dependent
    (and leave mass free), so they are an error, as is any other count than three.
    """
    given = {k: v for k, v in (("length", length), ("mass", mass), ("time", time), ("gravity", gravity)) if v is not None}
    flags = ", ".join(f"--{k}" for k in given) or "none"
    if len(given) != 3:
        raise InputError(
            source,
            "scale choices",
            flags,
            "exactly three of --length, --mass, --time, --gravity (e.g. --gravity '9.81 m/s^2' --length 0.5 --mass 2)",
        )
    for k, v in given.items():
        if not (math.isfinite(v) and v > 0):
            raise InputError(source, f"--{k}", v, "a positive, finite value")
    if gravity is None:
        return model_factors(mass, length, time)  # type: ignore[arg-type]
    if mass is None:
        raise InputError(
            source,
            "scale choices",
            flags,
            "independent choices: gravity fixes length/time^2, so --length, --time and --gravity over-determine it and leave mass free",
        )
    if model_gravity is None or not model_gravity > 0:
        raise InputError(source, "--gravity", gravity, "a model with nonzero gravity (this model's gravity is zero: choose --time instead)")
    if length is not None:
        return model_factors(mass, length, math.sqrt(length * model_gravity / gravity))
    assert time is not None
    return model_factors(mass, time**2 * gravity / model_gravity, time)


# --------------------------------------------------------------- coordinates
def joint_coordinate(jtype: mujoco.mjtJoint) -> Dimension | None:
    """``Q`` of a joint: a length for slide, an angle (1) for hinge and ball, ``None`` (mixed) for free."""
    if jtype == mujoco.mjtJoint.mjJNT_SLIDE:
        return LENGTH
    if jtype in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_BALL):
        return DIMENSIONLESS
    return None


def generalized_force(q: Dimension) -> Dimension:
    """``F_Q = E / Q``: force for a length coordinate, torque for an angle."""
    return ENERGY / q


def qpos_dimensions(model: mujoco.MjModel) -> list[Dimension]:
    """Dimension of every ``qpos`` entry (free-joint and slide positions are lengths)."""
    dims = [DIMENSIONLESS] * model.nq
    for j in range(model.njnt):
        adr, t = int(model.jnt_qposadr[j]), model.jnt_type[j]
        if t == mujoco.mjtJoint.mjJNT_FREE:
            dims[adr : adr + 3] = [LENGTH] * 3
        elif t == mujoco.mjtJoint.mjJNT_SLIDE:
            dims[adr] = LENGTH
    return dims


def qvel_dimensions(model: mujoco.MjModel) -> list[Dimension]:
    """Dimension of every ``qvel`` entry: ``L/T`` for translations, ``1/T`` for rotations."""
    dims = [FREQUENCY] * model.nv
    for j in range(model.njnt):
        adr, t = int(model.jnt_dofadr[j]), model.jnt_type[j]
        if t == mujoco.mjtJoint.mjJNT_FREE:
            dims[adr : adr + 3] = [VELOCITY] * 3
        elif t == mujoco.mjtJoint.mjJNT_SLIDE:
            dims[adr] = VELOCITY
    return dims


# ------------------------------------------------------------------ actuators
@dataclass(frozen=True)
class ActuatorUnits:
    """Dimensions of one actuator's signals (see the module docstring for the conventions)."""

    name: str
    length: Dimension  #: actuator length ``Q_a`` (the target's coordinate; gear dimensionless)
    ctrl: Dimension  #: what ``ctrl`` must be multiplied by the factor of
    act: Dimension | None  #: activation, or ``None`` without activation dynamics
    gear_length: bool = False  #: ``gear[3:6]`` is a length (site and free-joint transmissions)
    dampratio: bool = False  #: ``biasprm[2] > 0`` is a damping ratio (position servo), not ``-kv``

    @property
    def force(self) -> Dimension:
        return generalized_force(self.length)

    @property
    def input(self) -> Dimension:
        """What the gain multiplies: ``act`` with activation dynamics, else ``ctrl``."""
        return self.act if self.act is not None else self.ctrl

    @property
    def gain(self) -> Dimension:
        return self.force / self.input


_DYN_SUPPORTED = (mujoco.mjtDyn.mjDYN_NONE, mujoco.mjtDyn.mjDYN_INTEGRATOR, mujoco.mjtDyn.mjDYN_FILTER, mujoco.mjtDyn.mjDYN_FILTEREXACT)
_GAIN_SUPPORTED = (mujoco.mjtGain.mjGAIN_FIXED, mujoco.mjtGain.mjGAIN_AFFINE)
_BIAS_SUPPORTED = (mujoco.mjtBias.mjBIAS_NONE, mujoco.mjtBias.mjBIAS_AFFINE)
_INPUT_POS, _INPUT_VEL, _INPUT_PRESSURE = (
    int(mujoco.mjtCtrlInput.mjINPUT_POS),
    int(mujoco.mjtCtrlInput.mjINPUT_VEL),
    int(mujoco.mjtCtrlInput.mjINPUT_PRESSURE),
)


def _is_position_servo(act: mujoco.MjsActuator) -> bool:
    g, b = act.gainprm, act.biasprm
    return act.gaintype == mujoco.mjtGain.mjGAIN_FIXED and act.biastype == mujoco.mjtBias.mjBIAS_AFFINE and g[0] != 0 and g[0] == -b[1]


def actuator_units(act: mujoco.MjsActuator, q: Dimension, gear_length: bool, label: str, problems: list[str]) -> ActuatorUnits:
    """Dimensions of an actuator acting on a target with coordinate ``q``; unsupported types go to ``problems``."""
    name = act.name or label
    for kind, value, supported in (
        ("dyntype", act.dyntype, _DYN_SUPPORTED),
        ("gaintype", act.gaintype, _GAIN_SUPPORTED),
        ("biastype", act.biastype, _BIAS_SUPPORTED),
    ):
        if value not in supported:
            problems.append(
                f"{label}: {kind} {value.name.split('_', 1)[1].lower()} (only none/integrator/filter dynamics, fixed/affine gain and bias)"
            )
    force = generalized_force(q)
    spec_in = int(act.ctrlspec)
    dyn = act.dyntype
    integrates = dyn == mujoco.mjtDyn.mjDYN_INTEGRATOR
    has_act = dyn != mujoco.mjtDyn.mjDYN_NONE
    servo = _is_position_servo(act)
    if spec_in in (_INPUT_POS, _INPUT_VEL, _INPUT_PRESSURE):
        ctrl = {_INPUT_POS: q, _INPUT_VEL: q / TIME, _INPUT_PRESSURE: force / LENGTH**2}[spec_in]
        u = ctrl * TIME if integrates else ctrl
    elif spec_in == 0:
        g, b = act.gainprm, act.biasprm
        if servo:
            u = q
        elif (
            act.gaintype == mujoco.mjtGain.mjGAIN_FIXED
            and act.biastype == mujoco.mjtBias.mjBIAS_AFFINE
            and b[1] == 0
            and g[0] != 0
            and g[0] == -b[2]
        ):
            u = q / TIME
        elif act.gaintype == mujoco.mjtGain.mjGAIN_AFFINE:
            u = DIMENSIONLESS
        else:
            u = force
        ctrl = u / TIME if integrates else u
    else:
        problems.append(f"{label}: input signature {spec_in} (pid/dcmotor/so3 inputs are not supported)")
        ctrl = u = force
    return ActuatorUnits(
        name=name,
        length=q,
        ctrl=ctrl,
        act=u if has_act else None,
        gear_length=gear_length,
        dampratio=servo and act.biasprm[2] > 0,
    )


# ------------------------------------------------------------------ the scaler
def _values(v: object) -> object:
    """A comparable form of an attribute value."""
    if isinstance(v, (str, bytes, bool, int, float)) or v is None:
        return v
    if isinstance(v, np.ndarray):
        return v
    try:
        return np.asarray(list(v), dtype=float)  # type: ignore[call-overload]
    except (TypeError, ValueError):
        pass
    try:
        return [str(x) for x in v]  # type: ignore[attr-defined]
    except TypeError:
        return v


def _same(a: object, b: object) -> bool:
    a, b = _values(a), _values(b)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a_arr, b_arr = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        return a_arr.shape == b_arr.shape and bool(np.array_equal(a_arr, b_arr, equal_nan=True))
    try:
        return bool(a == b)
    except Exception:  # objects without comparison
        return False


def _short(v: object) -> str:
    v = _values(v)
    if isinstance(v, np.ndarray):
        return "[" + " ".join(f"{x:g}" for x in v[:6]) + (" ..." if v.size > 6 else "") + "]"
    return repr(v)


def _label(kind: str, obj: object, index: int | None = None) -> str:
    name = getattr(obj, "name", "") or ""
    return f"{kind} '{name}'" if name else f"{kind} #{index}" if index is not None else kind


@dataclass
class _Scaler:
    """Applies ``q2 = factor(dimension) q1`` to spec attributes and collects what it cannot scale."""

    factors: ScaleFactors
    problems: list[str] = field(default_factory=list)
    _cache: dict[Dimension, float] = field(default_factory=dict)

    def k(self, dim: Dimension | None) -> float:
        if dim is None:
            return 1.0
        if dim not in self._cache:
            self._cache[dim] = self.factors.factor(dim)
        return self._cache[dim]

    def scale(self, obj: object, attr: str, *dims: Dimension | None) -> None:
        """Multiply ``obj.attr`` (scalar or vector) entry by entry; one dimension applies to all entries."""
        v = getattr(obj, attr)
        if isinstance(v, (int, float)):
            setattr(obj, attr, float(v) * self.k(dims[0]))
            return
        vals = list(v)
        if len(dims) == 1:
            new = [float(x) * self.k(dims[0]) for x in vals]
        else:
            new = [float(x) * self.k(dims[i]) if i < len(dims) else float(x) for i, x in enumerate(vals)]
        setattr(obj, attr, new)

    def scale_unless_nan(self, obj: object, attr: str, *dims: Dimension | None) -> None:
        v = getattr(obj, attr)
        first = v if isinstance(v, float) else (next(iter(v)) if len(v) else 0.0)
        if not math.isnan(first):
            self.scale(obj, attr, *dims)

    def solref(self, obj: object, attr: str) -> None:
        """``(timeconst, dampratio)`` if ``solref[0] > 0`` (``T, 1``); ``(-stiffness, -damping)`` if negative (``T^-2, T^-1``)."""
        v = list(getattr(obj, attr))
        if v[0] > 0:
            self.scale(obj, attr, TIME, DIMENSIONLESS)
        elif v[0] < 0:
            self.scale(obj, attr, TIME**-2, TIME**-1)

    def solimp(self, obj: object, attr: str, width: Dimension) -> None:
        """``(dmin, dmax, width, midpoint, power)``: only the width has a dimension, that of the constraint violation."""
        self.scale(obj, attr, DIMENSIONLESS, DIMENSIONLESS, width, DIMENSIONLESS, DIMENSIONLESS)

    def require_default(self, label: str, obj: object, attr: str, pristine: object, why: str) -> None:
        if not _same(getattr(obj, attr), getattr(pristine, attr)):
            self.problems.append(f"{label}: {attr} = {_short(getattr(obj, attr))} ({why})")

    def leftovers(self, label: str, obj: object, classified: Iterable[str], pristine: object) -> None:
        """Every attribute neither scaled nor known to be dimensionless must keep MuJoCo's default."""
        known = set(classified) | _COMMON
        for attr in dir(obj):
            if attr.startswith("_") or attr in known or not isinstance(getattr(type(obj), attr, None), property):
                continue
            value = getattr(obj, attr)
            if callable(value):
                continue
            if not _same(value, getattr(pristine, attr, None)):
                self.problems.append(f"{label}: {attr} = {_short(value)} (an attribute the transform does not know)")


_COMMON = frozenset({"name", "info", "id", "signature", "classname", "compiler", "frame", "parent", "plugin", "userdata"})


def _check_plugin_and_user(sc: _Scaler, label: str, obj: object) -> None:
    plugin = getattr(obj, "plugin", None)
    if plugin is not None and (plugin.active or plugin.plugin_name):
        sc.problems.append(f"{label}: plugin '{plugin.plugin_name or plugin.name}' (plugins have no known dimensions)")
    user = getattr(obj, "userdata", None)
    if user is not None and len(user) and any(x != 0 for x in user):
        sc.problems.append(f"{label}: user data {_short(user)} (user parameters have no known dimension)")


# ---------------------------------------------------------------- pristine
class _Pristine:
    """Default-valued elements of each kind, to tell set attributes from defaults."""

    def __init__(self) -> None:
        s = mujoco.MjSpec()
        self._spec = s
        b = s.worldbody.add_body()
        self.body, self.frame = b, b.add_frame()
        self.geom, self.site, self.joint = b.add_geom(), b.add_site(), b.add_joint()
        self.camera, self.light = b.add_camera(), b.add_light()
        self.actuator, self.tendon, self.equality = s.add_actuator(), s.add_tendon(), s.add_equality()
        self.sensor, self.key, self.mesh, self.hfield = s.add_sensor(), s.add_key(), s.add_mesh(), s.add_hfield()
        self.material, self.texture, self.pair, self.exclude = s.add_material(), s.add_texture(), s.add_pair(), s.add_exclude()
        self.numeric, self.text, self.tuple, self.skin = s.add_numeric(), s.add_text(), s.add_tuple(), s.add_skin()
        self.option, self.compiler, self.stat = s.option, s.compiler, s.stat


# ------------------------------------------------------------ element rules
def _scale_body(sc: _Scaler, label: str, b: mujoco.MjsBody, p: _Pristine) -> None:
    """pos, ipos ``L``; mass ``M``; inertia, fullinertia ``M L^2``; orientations and gravcomp dimensionless."""
    sc.scale(b, "pos", LENGTH)
    sc.scale_unless_nan(b, "ipos", LENGTH)
    sc.scale(b, "mass", MASS)
    sc.scale(b, "inertia", INERTIA)
    sc.scale_unless_nan(b, "fullinertia", INERTIA)
    _check_plugin_and_user(sc, label, b)
    kept = {"quat", "alt", "iquat", "ialt", "gravcomp", "mocap", "explicitinertial", "childclass", "sleep", "fuse", "simple"}
    kept |= {"bodies", "geoms", "sites", "joints", "cameras", "lights", "frames"}
    sc.leftovers(label, b, kept | {"pos", "ipos", "mass", "inertia", "fullinertia"}, p.body)


def _scale_frame(sc: _Scaler, label: str, f: mujoco.MjsFrame, p: _Pristine) -> None:
    """pos ``L``; a frame's own ``scale``/``massscale`` are ratios, kept."""
    sc.scale(f, "pos", LENGTH)
    sc.leftovers(label, f, {"pos", "quat", "alt", "childclass", "scale", "massscale", "scaling"}, p.frame)


def _scale_geom(sc: _Scaler, label: str, g: mujoco.MjsGeom, p: _Pristine) -> None:
    """pos, size, fromto, margin, gap ``L``; mass ``M``; density ``M L^-3`` (``M L^-2`` for shells);
    friction ``(1, L, L)``; solref by its sign; solimp width ``L``; surfacevel ``L/T`` x3, ``1/T`` x3;
    adhesion a force."""
    sc.scale(g, "pos", LENGTH)
    sc.scale(g, "size", LENGTH)
    sc.scale_unless_nan(g, "fromto", LENGTH)
    sc.scale_unless_nan(g, "mass", MASS)
    shell = g.typeinertia == mujoco.mjtGeomInertia.mjINERTIA_SHELL
    sc.scale(g, "density", AREAL_DENSITY if shell else DENSITY)
    sc.scale(g, "friction", DIMENSIONLESS, LENGTH, LENGTH)
    sc.scale(g, "margin", LENGTH)
    sc.scale(g, "gap", LENGTH)
    sc.solref(g, "solref")
    sc.solimp(g, "solimp", LENGTH)
    sc.scale(g, "surfacevel", VELOCITY, VELOCITY, VELOCITY, FREQUENCY, FREQUENCY, FREQUENCY)
    sc.scale(g, "adhesion", FORCE)
    _check_plugin_and_user(sc, label, g)
    scaled = {"pos", "size", "fromto", "mass", "density", "friction", "margin", "gap", "solref", "solimp", "surfacevel", "adhesion"}
    kept = {"quat", "alt", "type", "contype", "conaffinity", "condim", "priority", "solmix", "group", "rgba", "material", "castshadow"}
    kept |= {"fluid_coefs", "fluid_ellipsoid", "fitscale", "typeinertia", "meshname", "hfieldname"}
    sc.leftovers(label, g, scaled | kept, p.geom)


def _scale_site(sc: _Scaler, label: str, s: mujoco.MjsSite, p: _Pristine) -> None:
    """pos, size, fromto ``L``."""
    sc.scale(s, "pos", LENGTH)
    sc.scale(s, "size", LENGTH)
    sc.scale_unless_nan(s, "fromto", LENGTH)
    _check_plugin_and_user(sc, label, s)
    sc.leftovers(label, s, {"pos", "size", "fromto", "quat", "alt", "type", "group", "rgba", "material", "meshname"}, p.site)


_JOINT_Q_ATTRS = ("ref", "springref", "springyield", "range", "margin", "stiffness", "damping", "armature", "frictionloss", "actfrcrange")


#: The joint parameters MuJoCo applies to a free joint (to all six dofs at once).
_FREE_JOINT_ATTRS = ("stiffness", "damping", "armature", "frictionloss")


def _joint_q_dims(q: Dimension) -> dict[str, tuple[Dimension, ...]]:
    f = generalized_force(q)
    return {
        "ref": (q,),
        "springref": (q,),
        "springyield": (q,),
        "range": (q,),
        "margin": (q,),
        "stiffness": (f / q, f / q**2, f / q**3),
        "damping": (f * TIME / q, f * TIME**2 / q**2, f * TIME**3 / q**3),
        "armature": (f * TIME**2 / q,),
        "frictionloss": (f,),
        "actfrcrange": (f,),
    }


def _scale_joint(sc: _Scaler, label: str, j: mujoco.MjsJoint, p: _Pristine) -> None:
    """pos ``L``; ref, springref, springyield, range, margin ``Q``; stiffness ``F_Q/Q^k``, damping
    ``F_Q T^k/Q^k`` (k = 1, 2, 3: the polynomial terms); armature ``F_Q T^2/Q``; frictionloss and
    actuatorfrcrange ``F_Q``; solref by its sign, solimp width ``Q``; springdamper ``(T, 1)``.

    A free joint mixes translations and rotations: its damping, armature, frictionloss and
    stiffness act on both, so they scale only if both factors agree (``s_L = 1``) or they are zero;
    its range, margin, ref, springref, springyield and actuatorfrcrange are ignored by MuJoCo
    and kept.
    """
    sc.scale(j, "pos", LENGTH)
    q = joint_coordinate(j.type)
    if q is None:
        lin, rot = _joint_q_dims(LENGTH), _joint_q_dims(DIMENSIONLESS)
        for attr in _FREE_JOINT_ATTRS:  # range, margin, ref, springref, springyield, actuatorfrcrange: ignored by MuJoCo
            v = getattr(j, attr)
            vals = [float(v)] if isinstance(v, (int, float)) else [float(x) for x in v]
            if not any(vals):
                continue
            ka, kb = (np.array([sc.k(d) for d in dims]) for dims in (lin[attr], rot[attr]))
            if np.allclose(ka, kb, rtol=_SAME, atol=0):
                sc.scale(j, attr, *lin[attr])
            else:
                sc.problems.append(
                    f"{label}: free-joint {attr} = {_short(v)} (acts on translations and rotations at once; no single dimension)"
                )
        width = LENGTH
    else:
        for attr, dims in _joint_q_dims(q).items():
            sc.scale(j, attr, *dims)
        width = q
    for attr in ("solref_limit", "solref_friction"):
        sc.solref(j, attr)
    for attr in ("solimp_limit", "solimp_friction"):
        sc.solimp(j, attr, width)
    sc.scale(j, "springdamper", TIME, DIMENSIONLESS)
    _check_plugin_and_user(sc, label, j)
    scaled = {"pos", *_JOINT_Q_ATTRS, "solref_limit", "solref_friction", "solimp_limit", "solimp_friction", "springdamper"}
    sc.leftovers(label, j, scaled | {"axis", "type", "limited", "actfrclimited", "actgravcomp", "align", "group"}, p.joint)


def _scale_camera(sc: _Scaler, label: str, c: mujoco.MjsCamera, p: _Pristine) -> None:
    """pos, ipd, focal and principal lengths, sensor size, intrinsic ``L``; fovy is an angle, or a
    length for an orthographic camera; pixel quantities and resolution are kept."""
    for attr in ("pos", "ipd", "focal_length", "principal_length", "sensor_size", "intrinsic"):
        sc.scale(c, attr, LENGTH)
    if c.proj == mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC:
        sc.scale(c, "fovy", LENGTH)
    _check_plugin_and_user(sc, label, c)
    kept = {"quat", "alt", "mode", "targetbody", "resolution", "focal_pixel", "principal_pixel", "output", "proj", "fovy"}
    sc.leftovers(label, c, kept | {"pos", "ipd", "focal_length", "principal_length", "sensor_size", "intrinsic"}, p.camera)


def _scale_light(sc: _Scaler, label: str, li: mujoco.MjsLight, p: _Pristine) -> None:
    """pos, bulbradius, range ``L``; attenuation ``(1, 1/L, 1/L^2)``; colours, cutoff angle and
    photometric intensity are kept (not mechanics)."""
    sc.scale(li, "pos", LENGTH)
    sc.scale(li, "bulbradius", LENGTH)
    sc.scale(li, "range", LENGTH)
    sc.scale(li, "attenuation", DIMENSIONLESS, LENGTH**-1, LENGTH**-2)
    kept = {
        "dir",
        "active",
        "ambient",
        "diffuse",
        "specular",
        "castshadow",
        "cutoff",
        "exponent",
        "softness",
        "intensity",
        "mode",
        "targetbody",
    }
    sc.leftovers(label, li, kept | {"texture", "type", "pos", "bulbradius", "range", "attenuation"}, p.light)


def _scale_actuator(sc: _Scaler, label: str, a: mujoco.MjsActuator, u: ActuatorUnits, p: _Pristine) -> None:
    """gear ``1`` (``gear[3:6]`` ``L`` for site/free transmissions); ctrlrange ``[ctrl]``; actrange
    ``[act]``; forcerange, ffrange ``F_a``; lengthrange ``Q_a``; velrange ``Q_a/T``; gainprm
    ``[gain] = F_a/[input]`` (affine: ``[gain], [gain]/Q_a, [gain] T/Q_a``); biasprm affine
    ``F_a, F_a/Q_a, F_a T/Q_a`` (a positive ``biasprm[2]`` of a position servo is a damping ratio);
    dynprm[0] of a filter ``T``; damping ``F_a T^k/Q_a^k``; armature ``F_a T^2/Q_a``;
    cranklength ``L``; delay ``T``."""
    q, f = u.length, u.force
    sc.scale(a, "gear", *([DIMENSIONLESS] * 3 + [LENGTH if u.gear_length else DIMENSIONLESS] * 3))
    sc.scale(a, "ctrlrange", u.ctrl)
    if u.act is not None:
        sc.scale(a, "actrange", u.act)
    else:
        sc.require_default(label, a, "actrange", p.actuator, "an activation range without activation dynamics")
    for attr, dim in (
        ("forcerange", f),
        ("ffrange", f),
        ("lengthrange", q),
        ("velrange", q / TIME),
        ("cranklength", LENGTH),
        ("delay", TIME),
    ):
        sc.scale(a, attr, dim)
    sc.scale(a, "damping", f * TIME / q, f * TIME**2 / q**2, f * TIME**3 / q**3)
    sc.scale(a, "armature", f * TIME**2 / q)
    gain = u.gain

    def used(attr: str, n: int, dims: Sequence[Dimension]) -> None:
        vals = list(getattr(a, attr))
        if any(x != 0 for x in vals[n:]):
            sc.problems.append(f"{label}: {attr}[{n}:] = {_short(vals[n:])} (parameters the {attr[:-3]} type does not use)")
        if dims:
            sc.scale(a, attr, *dims, *([DIMENSIONLESS] * (len(vals) - len(dims))))

    if a.gaintype == mujoco.mjtGain.mjGAIN_AFFINE:
        used("gainprm", 3, (gain, gain / q, gain * TIME / q))
    else:
        used("gainprm", 1, (gain,))
    if a.biastype == mujoco.mjtBias.mjBIAS_AFFINE:
        used("biasprm", 3, (f, f / q, DIMENSIONLESS if u.dampratio else f * TIME / q))
    else:
        used("biasprm", 0, ())
    if a.dyntype in (mujoco.mjtDyn.mjDYN_FILTER, mujoco.mjtDyn.mjDYN_FILTEREXACT):
        used("dynprm", 1, (TIME,))
    elif a.dyntype in (mujoco.mjtDyn.mjDYN_NONE, mujoco.mjtDyn.mjDYN_INTEGRATOR):
        used("dynprm", 1, ())  # dynprm[0] is unused by these dynamics
    _check_plugin_and_user(sc, label, a)
    scaled = {
        "gear",
        "ctrlrange",
        "actrange",
        "forcerange",
        "ffrange",
        "lengthrange",
        "velrange",
        "cranklength",
        "delay",
        "damping",
        "armature",
    }
    scaled |= {"gainprm", "biasprm", "dynprm"}
    kept = {"trntype", "target", "refsite", "slidersite", "type", "ctrlspec", "dyntype", "gaintype", "biastype", "ctrllimited"}
    kept |= {"forcelimited", "actlimited", "actearly", "actdim", "group", "nsample", "interp", "inheritrange"}
    sc.leftovers(label, a, scaled | kept, p.actuator)


def _scale_tendon(sc: _Scaler, label: str, t: mujoco.MjsTendon, q: Dimension, p: _Pristine) -> None:
    """range, margin, springlength, springyield ``Q_t``; stiffness, damping, armature, frictionloss,
    actuatorfrcrange as for a joint of coordinate ``Q_t``; width ``L`` (visual)."""
    for attr, dims in _joint_q_dims(q).items():
        if attr in ("ref", "springref"):
            continue
        sc.scale(t, attr, *dims)
    if list(t.springlength) != [-1.0, -1.0]:  # (-1, -1): computed from qpos_spring
        sc.scale(t, "springlength", q)
    for attr in ("solref_limit", "solref_friction"):
        sc.solref(t, attr)
    for attr in ("solimp_limit", "solimp_friction"):
        sc.solimp(t, attr, q)
    sc.scale(t, "width", LENGTH)
    _check_plugin_and_user(sc, label, t)
    scaled = set(_JOINT_Q_ATTRS) - {"ref", "springref"} | {
        "springlength",
        "solref_limit",
        "solref_friction",
        "solimp_limit",
        "solimp_friction",
        "width",
    }
    sc.leftovers(label, t, scaled | {"limited", "actfrclimited", "group", "material", "rgba", "path"}, p.tendon)


def _scale_equality(
    sc: _Scaler, label: str, e: mujoco.MjsEquality, q1: Dimension, q2: Dimension, p: _Pristine, default: bool = False
) -> None:
    """connect: anchors ``L``; weld: anchor, relpose position and torquescale ``L``; joint/tendon:
    polycoef ``p_k ~ Q1 / Q2^k``; solref by its sign; solimp width that of the violation.

    A default class holds only active, solref and solimp of an equality (``default=True``)."""
    t = e.type
    one = DIMENSIONLESS
    if default:
        width = LENGTH
    elif t == mujoco.mjtEq.mjEQ_CONNECT:
        sc.scale(e, "data", *([LENGTH] * 6 + [one] * 6))
        width = LENGTH
    elif t == mujoco.mjtEq.mjEQ_WELD:
        sc.scale(e, "data", *([LENGTH] * 6 + [one] * 4 + [LENGTH, one]))
        width = LENGTH
    elif t in (mujoco.mjtEq.mjEQ_JOINT, mujoco.mjtEq.mjEQ_TENDON):
        sc.scale(e, "data", *[q1 / q2**k for k in range(5)], *([one] * 7))
        width = q1
    else:
        sc.problems.append(f"{label}: equality type {t.name.split('_', 1)[1].lower()} (flex equalities are not supported)")
        width = LENGTH
    sc.solref(e, "solref")
    sc.solimp(e, "solimp", width)
    sc.leftovers(label, e, {"data", "solref", "solimp", "active", "name1", "name2", "objtype", "type"}, p.equality)


def _scale_pair(sc: _Scaler, label: str, pr: mujoco.MjsPair, p: _Pristine) -> None:
    """friction ``(1, 1, L, L, L)``; margin, gap ``L``; solref, solreffriction by sign; solimp width ``L``; adhesion force."""
    sc.scale(pr, "friction", DIMENSIONLESS, DIMENSIONLESS, LENGTH, LENGTH, LENGTH)
    sc.scale(pr, "margin", LENGTH)
    sc.scale(pr, "gap", LENGTH)
    sc.solref(pr, "solref")
    sc.solref(pr, "solreffriction")
    sc.solimp(pr, "solimp", LENGTH)
    sc.scale(pr, "adhesion", FORCE)
    scaled = {"friction", "margin", "gap", "solref", "solreffriction", "solimp", "adhesion"}
    sc.leftovers(label, pr, scaled | {"condim", "geomname1", "geomname2"}, p.pair)


def _scale_mesh(sc: _Scaler, label: str, me: mujoco.MjsMesh, p: _Pristine) -> None:
    """scale ``L`` (vertices and refpos are in the mesh's own units, multiplied by scale)."""
    sc.scale(me, "scale", LENGTH)
    _check_plugin_and_user(sc, label, me)
    kept = {"refpos", "refquat", "file", "inertia", "maxhullvert", "smoothnormal", "material", "content_type", "octree_maxdepth", "needsdf"}
    kept |= {"userface", "userfacenormal", "userfacetexcoord", "usernode", "usernormal", "usertet", "usertexcoord", "uservert"}
    sc.leftovers(label, me, kept | {"scale"}, p.mesh)


def _scale_material(sc: _Scaler, label: str, ma: mujoco.MjsMaterial, p: _Pristine) -> None:
    """Visual only. With texuniform, texrepeat counts repeats per unit length: ``1/L``."""
    if ma.texuniform:
        sc.scale(ma, "texrepeat", LENGTH**-1)
    kept = {"emission", "metallic", "reflectance", "rgba", "roughness", "shininess", "specular", "textures", "texuniform", "texrepeat"}
    sc.leftovers(label, ma, kept, p.material)


_TEXTURE_KEPT = {"builtin", "colorspace", "content_type", "cubefiles", "data", "embed", "file", "gridlayout", "gridsize", "height"}
_TEXTURE_KEPT |= {"hflip", "mark", "markrgb", "nchannel", "random", "rgb1", "rgb2", "type", "vflip", "width"}


# ------------------------------------------------------------------ sensors
_S = mujoco.mjtSensor
_SENSOR_DIMS: dict[mujoco.mjtSensor, Dimension] = {
    _S.mjSENS_TOUCH: FORCE,
    _S.mjSENS_ACCELEROMETER: ACCELERATION,
    _S.mjSENS_VELOCIMETER: VELOCITY,
    _S.mjSENS_GYRO: FREQUENCY,
    _S.mjSENS_FORCE: FORCE,
    _S.mjSENS_TORQUE: TORQUE,
    _S.mjSENS_RANGEFINDER: LENGTH,
    _S.mjSENS_CAMPROJECTION: DIMENSIONLESS,
    _S.mjSENS_BALLQUAT: DIMENSIONLESS,
    _S.mjSENS_BALLANGVEL: FREQUENCY,
    _S.mjSENS_FRAMEPOS: LENGTH,
    _S.mjSENS_FRAMEQUAT: DIMENSIONLESS,
    _S.mjSENS_FRAMEXAXIS: DIMENSIONLESS,
    _S.mjSENS_FRAMEYAXIS: DIMENSIONLESS,
    _S.mjSENS_FRAMEZAXIS: DIMENSIONLESS,
    _S.mjSENS_FRAMELINVEL: VELOCITY,
    _S.mjSENS_FRAMEANGVEL: FREQUENCY,
    _S.mjSENS_FRAMELINACC: ACCELERATION,
    _S.mjSENS_FRAMEANGACC: FREQUENCY**2,
    _S.mjSENS_SUBTREECOM: LENGTH,
    _S.mjSENS_SUBTREELINVEL: VELOCITY,
    _S.mjSENS_SUBTREEANGMOM: ANGULAR_MOMENTUM,
    _S.mjSENS_GEOMDIST: LENGTH,
    _S.mjSENS_GEOMNORMAL: DIMENSIONLESS,
    _S.mjSENS_GEOMFROMTO: LENGTH,
    _S.mjSENS_E_POTENTIAL: ENERGY,
    _S.mjSENS_E_KINETIC: ENERGY,
    _S.mjSENS_CLOCK: TIME,
}
#: Sensors of a joint's, tendon's or actuator's coordinate ``Q``: (power of Q, power of T, force?).
_SENSOR_Q: dict[mujoco.mjtSensor, tuple[str, str]] = {
    _S.mjSENS_JOINTPOS: ("joint", "pos"),
    _S.mjSENS_JOINTVEL: ("joint", "vel"),
    _S.mjSENS_JOINTACTFRC: ("joint", "frc"),
    _S.mjSENS_JOINTLIMITPOS: ("joint", "pos"),
    _S.mjSENS_JOINTLIMITVEL: ("joint", "vel"),
    _S.mjSENS_JOINTLIMITFRC: ("joint", "frc"),
    _S.mjSENS_TENDONPOS: ("tendon", "pos"),
    _S.mjSENS_TENDONVEL: ("tendon", "vel"),
    _S.mjSENS_TENDONACTFRC: ("tendon", "frc"),
    _S.mjSENS_TENDONLIMITPOS: ("tendon", "pos"),
    _S.mjSENS_TENDONLIMITVEL: ("tendon", "vel"),
    _S.mjSENS_TENDONLIMITFRC: ("tendon", "frc"),
    _S.mjSENS_ACTUATORPOS: ("actuator", "pos"),
    _S.mjSENS_ACTUATORVEL: ("actuator", "vel"),
    _S.mjSENS_ACTUATORFRC: ("actuator", "frc"),
}


# ------------------------------------------------------------------ the model
@dataclass(frozen=True)
class ScaleReport:
    """What a transform did: the factors, and the dimension and factor of each actuator's ctrl."""

    factors: ScaleFactors
    controls: tuple[tuple[str, Dimension, float], ...]

    @property
    def control(self) -> float | None:
        """The one factor every actuator's ctrl is multiplied by, or ``None`` if they differ."""
        if not self.controls:
            return None
        first = self.controls[0][2]
        return first if all(abs(f - first) <= _SAME * abs(first) for _, _, f in self.controls) else None

    def to_dict(self) -> dict[str, object]:
        out = self.factors.to_dict()
        out["system2_over_system1"]["control"] = self.control  # type: ignore[index]
        out["system1_over_system2"]["control"] = 1 / self.control if self.control else None  # type: ignore[index]
        out["controls"] = [{"actuator": n, "dimension": str(d), "factor": f} for n, d, f in self.controls]
        out["base_ratios"] = {"mass": self.factors.mass, "length": self.factors.length, "time": self.factors.time}
        return out


def _class_names(spec: mujoco.MjSpec) -> list[str]:
    """Every default class of a spec (MjSpec has no list of them: read them off its XML)."""
    try:
        spec.compiler.savecompiled = False
        root = ET.fromstring(spec.to_xml())
    except Exception:
        return ["main"]
    names = ["main"]
    for el in root.iter("default"):
        c = el.get("class")
        if c and c not in names:
            names.append(c)
    return names


def _numeric_dimensions(names: Iterable[str]) -> dict[str, Dimension]:
    """Dimensions of the ``equiv_*`` fields the project's generators write (``equiv_Omega`` is a
    frequency; the flexible-link fields come from its generator, imported only when needed)."""
    dims = {"equiv_Omega": FREQUENCY}
    if any(n.startswith("equiv_") and n not in dims for n in names):
        try:
            from equiv_bench.models.flexible_link import NUMERIC_DIMENSIONS
        except ImportError:  # pragma: no cover - the generator is optional here
            NUMERIC_DIMENSIONS = {}
        dims |= {f"equiv_{k}": d for k, d in NUMERIC_DIMENSIONS.items()}
    return dims


class _Context:
    """Coordinates of joints and tendons and actuator units, by element."""

    def __init__(self, spec: mujoco.MjSpec, problems: list[str]) -> None:
        self.spec, self.problems = spec, problems
        tendons = list(spec.tendons)
        self.tendon_q: list[Dimension] = [self._tendon_coordinate(t, _label("tendon", t, i)) for i, t in enumerate(tendons)]
        self._tendon_index = {t.name: i for i, t in enumerate(tendons) if t.name}
        self.actuators: list[ActuatorUnits] = [self._actuator(a, i) for i, a in enumerate(spec.actuators)]

    def _tendon_coordinate(self, t: mujoco.MjsTendon, label: str) -> Dimension:
        wraps = list(t.path)
        if wraps and all(w.type == mujoco.mjtWrap.mjWRAP_JOINT for w in wraps):
            qs = {joint_coordinate(w.target.type) for w in wraps}
            if len(qs) != 1 or None in qs:
                self.problems.append(f"{label}: fixed tendon over joints of different kinds (its coefficients would need rescaling)")
                return LENGTH
            return qs.pop()  # type: ignore[return-value]
        return LENGTH

    def joint_q(self, name: str, label: str) -> Dimension:
        j = self.spec.joint(name) if name else None
        if j is None:
            self.problems.append(f"{label}: joint '{name}' not found")
            return DIMENSIONLESS
        q = joint_coordinate(j.type)
        return q if q is not None else LENGTH

    def tendon_coordinate(self, name: str, label: str) -> Dimension:
        if name not in self._tendon_index:
            self.problems.append(f"{label}: tendon '{name}' not found")
            return LENGTH
        return self.tendon_q[self._tendon_index[name]]

    def _actuator(self, a: mujoco.MjsActuator, i: int) -> ActuatorUnits:
        label = _label("actuator", a, i)
        trn = a.trntype
        gear_length = False
        if trn in (mujoco.mjtTrn.mjTRN_JOINT, mujoco.mjtTrn.mjTRN_JOINTINPARENT):
            j = self.spec.joint(a.target)
            q = self.joint_q(a.target, label)
            gear_length = j is not None and j.type == mujoco.mjtJoint.mjJNT_FREE
        elif trn == mujoco.mjtTrn.mjTRN_TENDON:
            q = self.tendon_coordinate(a.target, label)
        elif trn in (mujoco.mjtTrn.mjTRN_SITE, mujoco.mjtTrn.mjTRN_SLIDERCRANK, mujoco.mjtTrn.mjTRN_BODY):
            q, gear_length = LENGTH, trn == mujoco.mjtTrn.mjTRN_SITE
        else:
            self.problems.append(f"{label}: transmission {trn.name.split('_', 1)[1].lower()} (not supported)")
            q = DIMENSIONLESS
        return actuator_units(a, q, gear_length, label, self.problems)


def spec_actuator_units(spec: mujoco.MjSpec) -> list[ActuatorUnits]:
    """Units of every actuator of a spec (raises :class:`InputError` for unsupported ones)."""
    problems: list[str] = []
    units = _Context(spec, problems).actuators
    if problems:
        raise InputError("<model>", "actuators", "; ".join(problems), "actuators the transform can scale")
    return units


def scale_spec(
    spec: mujoco.MjSpec,
    factors: ScaleFactors,
    *,
    numeric_dimensions: Mapping[str, Dimension] | None = None,
    source: str = "<model>",
    compiled: mujoco.MjModel | None = None,
) -> ScaleReport:
    """Apply the similitude transform to ``spec`` in place and return the report.

    ``compiled`` is the spec's compiled model if the caller has it (keyframes need its layout).
    Raises :class:`InputError` (one line) listing every quantity that cannot be scaled; the spec is
    then left partly scaled and should be discarded.
    """
    problems: list[str] = []
    sc = _Scaler(factors, problems)
    p = _Pristine()
    ctx = _Context(spec, problems)
    if compiled is None and len(spec.keys) and not problems:
        compiled = _compile_quiet(spec.copy(), source)

    for kind, items in (("plugin", spec.plugins), ("flex", spec.flexes)):
        for i, item in enumerate(items):
            problems.append(f"{_label(kind, item, i)} ({kind}s are not supported)")

    # default classes: scaled like the elements that use them; elements always carry their own value
    class_names = _class_names(spec.copy())
    users: dict[str, dict[str, object]] = {}
    for a, u in zip(spec.actuators, ctx.actuators, strict=True):
        users.setdefault(a.classname.name, {}).setdefault("actuator", u)
    for q in ctx.tendon_q:  # MjsTendon does not expose its class: the first tendon stands for all
        users.setdefault("main", {}).setdefault("tendon", q)
    for name in class_names:
        d = spec.find_default(name)
        if d is None:
            continue
        label = f"default class '{name}'"
        use = users.get(name, {})
        _scale_body_default_items(sc, label, d, p, use)

    for i, b in enumerate(spec.bodies):
        _scale_body(sc, _label("body", b, i), b, p)
    for i, f in enumerate(spec.frames):
        _scale_frame(sc, _label("frame", f, i), f, p)
    for i, g in enumerate(spec.geoms):
        _scale_geom(sc, _label("geom", g, i), g, p)
    for i, s in enumerate(spec.sites):
        _scale_site(sc, _label("site", s, i), s, p)
    for i, j in enumerate(spec.joints):
        _scale_joint(sc, _label("joint", j, i), j, p)
    for i, c in enumerate(spec.cameras):
        _scale_camera(sc, _label("camera", c, i), c, p)
    for i, li in enumerate(spec.lights):
        _scale_light(sc, _label("light", li, i), li, p)
    for i, (a, u) in enumerate(zip(spec.actuators, ctx.actuators, strict=True)):
        _scale_actuator(sc, _label("actuator", a, i), a, u, p)
    for i, t in enumerate(spec.tendons):
        _scale_tendon(sc, _label("tendon", t, i), t, ctx.tendon_q[i], p)
    for i, e in enumerate(spec.equalities):
        label = _label("equality", e, i)
        if e.type == mujoco.mjtEq.mjEQ_JOINT:
            q1 = ctx.joint_q(e.name1, label)
            q2 = ctx.joint_q(e.name2, label) if e.name2 else q1
        elif e.type == mujoco.mjtEq.mjEQ_TENDON:
            q1 = ctx.tendon_coordinate(e.name1, label)
            q2 = ctx.tendon_coordinate(e.name2, label) if e.name2 else q1
        else:
            q1 = q2 = LENGTH
        _scale_equality(sc, label, e, q1, q2, p)
    for i, pr in enumerate(spec.pairs):
        _scale_pair(sc, _label("pair", pr, i), pr, p)
    for i, ex in enumerate(spec.excludes):
        sc.leftovers(_label("exclude", ex, i), ex, {"bodyname1", "bodyname2"}, p.exclude)
    for i, me in enumerate(spec.meshes):
        _scale_mesh(sc, _label("mesh", me, i), me, p)
    for i, hf in enumerate(spec.hfields):
        label = _label("hfield", hf, i)
        sc.scale(hf, "size", LENGTH)  # (radius x, radius y, elevation z, base): lengths; the data are normalised
        sc.leftovers(label, hf, {"size", "file", "nrow", "ncol", "userdata", "content_type"}, p.hfield)
    for i, ma in enumerate(spec.materials):
        _scale_material(sc, _label("material", ma, i), ma, p)
    for i, tx in enumerate(spec.textures):
        sc.leftovers(_label("texture", tx, i), tx, _TEXTURE_KEPT, p.texture)
    for i, sk in enumerate(spec.skins):
        label = _label("skin", sk, i)
        if sk.file:
            problems.append(f"{label}: skin file '{sk.file}' (its vertices cannot be scaled in the spec)")
        for attr in ("vert", "bindpos", "inflate"):
            sc.scale(sk, attr, LENGTH)
        kept = {
            "vert",
            "bindpos",
            "inflate",
            "bindquat",
            "bodyname",
            "face",
            "file",
            "group",
            "material",
            "rgba",
            "texcoord",
            "vertid",
            "vertweight",
        }
        sc.leftovers(label, sk, kept, p.skin)
    for i, s in enumerate(spec.sensors):
        _scale_sensor(sc, _label("sensor", s, i), s, ctx, p)
    for i, tu in enumerate(spec.tuples):
        label = _label("tuple", tu, i)
        if any(x != 0 for x in tu.objprm):
            problems.append(f"{label}: objprm {_short(tu.objprm)} (tuple parameters have no known dimension)")
        sc.leftovers(label, tu, {"objname", "objtype", "objprm"}, p.tuple)
    known = _numeric_dimensions(n.name for n in spec.numerics)
    _scale_numerics(sc, spec, factors, {**known, **(numeric_dimensions or {})})
    if compiled is not None:
        for i, k in enumerate(spec.keys):
            _scale_key(sc, _label("key", k, i), k, compiled, ctx.actuators)
    _scale_globals(sc, spec, p)
    if problems:
        raise InputError(source, "unscalable", "; ".join(dict.fromkeys(problems)), "a model whose every quantity has a known dimension")
    return ScaleReport(factors, tuple((u.name, u.ctrl, factors.factor(u.ctrl)) for u in ctx.actuators))


def _scale_body_default_items(sc: _Scaler, label: str, d: mujoco.MjsDefault, p: _Pristine, use: Mapping[str, object]) -> None:
    _scale_geom(sc, f"{label} geom", d.geom, p)
    _scale_site(sc, f"{label} site", d.site, p)
    _scale_joint(sc, f"{label} joint", d.joint, p)
    _scale_camera(sc, f"{label} camera", d.camera, p)
    _scale_light(sc, f"{label} light", d.light, p)
    _scale_mesh(sc, f"{label} mesh", d.mesh, p)
    _scale_material(sc, f"{label} material", d.material, p)
    _scale_pair(sc, f"{label} pair", d.pair, p)
    _scale_equality(sc, f"{label} equality", d.equality, LENGTH, LENGTH, p, default=True)
    tq = use.get("tendon", LENGTH)
    _scale_tendon(sc, f"{label} tendon", d.tendon, tq, p)  # type: ignore[arg-type]
    u = use.get("actuator")
    if not isinstance(u, ActuatorUnits):
        u = actuator_units(d.actuator, DIMENSIONLESS, False, f"{label} actuator", sc.problems)
    else:  # the same conventions, re-derived from the default's own gain/bias/dynamics
        u = actuator_units(d.actuator, u.length, u.gear_length, f"{label} actuator", sc.problems)
    _scale_actuator(sc, f"{label} actuator", d.actuator, u, p)
    sc.leftovers(f"{label} texture", d.texture, _TEXTURE_KEPT, p.texture)


def _scale_sensor(sc: _Scaler, label: str, s: mujoco.MjsSensor, ctx: _Context, p: _Pristine) -> None:
    """cutoff and noise by the sensor's output dimension; delay and interval ``T``."""
    sc.scale(s, "delay", TIME)
    sc.scale(s, "interval", TIME, TIME)
    if s.cutoff != 0 or s.noise != 0:
        dim: Dimension | None = _SENSOR_DIMS.get(s.type)
        if s.type in _SENSOR_Q:
            kind, what = _SENSOR_Q[s.type]
            if kind == "joint":
                q = ctx.joint_q(s.objname, label)
            elif kind == "tendon":
                q = ctx.tendon_coordinate(s.objname, label)
            else:
                names = [a.name for a in ctx.spec.actuators]
                q = ctx.actuators[names.index(s.objname)].length if s.objname in names else DIMENSIONLESS
            dim = {"pos": q, "vel": q / TIME, "frc": generalized_force(q)}[what]
        if dim is None:
            sc.problems.append(f"{label}: cutoff/noise of a {s.type.name.split('_', 1)[1].lower()} sensor (no single output dimension)")
        else:
            sc.scale(s, "cutoff", dim)
            sc.scale(s, "noise", dim)
    _check_plugin_and_user(sc, label, s)
    kept = {"type", "objtype", "objname", "reftype", "refname", "intprm", "datatype", "needstage", "dim", "nsample", "interp"}
    sc.leftovers(label, s, kept | {"cutoff", "noise", "delay", "interval"}, p.sensor)


def _scale_numerics(sc: _Scaler, spec: mujoco.MjSpec, factors: ScaleFactors, dims: Mapping[str, Dimension]) -> None:
    """Custom numeric fields of known dimension are scaled; the scale fields are composed; others are errors."""
    present = {n.name: n for n in spec.numerics}
    base = {"time": factors.time, "length": factors.length, "mass": factors.mass}
    for key, fname in SCALE_FIELDS.items():
        n = present.get(fname)
        if n is None:
            spec.add_numeric(name=fname, data=[base[key]], size=1)
        else:
            n.data = [float(next(iter(n.data))) * base[key]]
    for name, n in present.items():
        if name in SCALE_FIELDS.values():
            continue
        if name in dims:
            sc.scale(n, "data", dims[name])
        else:
            sc.problems.append(f"numeric '{name}' (a custom field of unknown dimension: give it with --numeric {name}=UNIT)")


def _scale_key(sc: _Scaler, label: str, k: mujoco.MjsKey, model: mujoco.MjModel, units: Sequence[ActuatorUnits]) -> None:
    """time ``T``; qpos, qvel by joint type; act, ctrl by actuator; mpos ``L``; plastic by joint type."""
    sc.scale(k, "time", TIME)
    for attr, dims in (("qpos", qpos_dimensions(model)), ("qvel", qvel_dimensions(model))):
        if len(getattr(k, attr)):
            sc.scale(k, attr, *dims)
    if len(k.ctrl):
        sc.scale(k, "ctrl", *[u.ctrl for u in units])
    if len(k.act):
        act_dims: list[Dimension] = [DIMENSIONLESS] * model.na
        for i, u in enumerate(units):
            adr, num = int(model.actuator_actadr[i]), int(model.actuator_actnum[i])
            if adr >= 0 and u.act is not None:
                act_dims[adr : adr + num] = [u.act] * num
        sc.scale(k, "act", *act_dims)
    if len(k.mpos):
        sc.scale(k, "mpos", LENGTH)
    if len(k.plastic) and any(x != 0 for x in k.plastic):
        plastic: list[Dimension] = [DIMENSIONLESS] * len(k.plastic)
        adrs = getattr(model, "jnt_plasticadr", None)
        if adrs is None:
            sc.problems.append(f"{label}: plastic state (no layout known)")
        else:
            for j in range(model.njnt):
                if adrs[j] >= 0 and model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE:
                    plastic[int(adrs[j])] = LENGTH
            sc.scale(k, "plastic", *plastic)


def _scale_globals(sc: _Scaler, spec: mujoco.MjSpec, p: _Pristine) -> None:
    """option, compiler, statistic and visual settings."""
    o = spec.option
    sc.scale(o, "timestep", TIME)
    sc.scale(o, "gravity", ACCELERATION)
    sc.scale(o, "wind", VELOCITY)
    sc.scale(o, "density", DENSITY)
    sc.scale(o, "viscosity", VISCOSITY)
    sc.scale(o, "o_margin", LENGTH)
    sc.solref(o, "o_solref")
    sc.solimp(o, "o_solimp", LENGTH)
    sc.scale(o, "o_friction", DIMENSIONLESS, DIMENSIONLESS, LENGTH, LENGTH, LENGTH)
    sc.scale(o, "ccd_tolerance", LENGTH)
    sc.scale(o, "sleep_tolerance", VELOCITY)
    scaled = {
        "timestep",
        "gravity",
        "wind",
        "density",
        "viscosity",
        "o_margin",
        "o_solref",
        "o_solimp",
        "o_friction",
        "ccd_tolerance",
        "sleep_tolerance",
    }
    kept = {"magnetic", "impratio", "tolerance", "ls_tolerance", "noslip_tolerance", "iterations", "ls_iterations", "noslip_iterations"}
    kept |= {
        "ccd_iterations",
        "sdf_iterations",
        "sdf_initpoints",
        "integrator",
        "cone",
        "jacobian",
        "solver",
        "disableflags",
        "enableflags",
        "disableactuator",
    }
    sc.leftovers("option", o, scaled | kept, p.option)

    c = spec.compiler
    sc.scale(c, "boundmass", MASS)
    sc.scale(c, "boundinertia", INERTIA)
    if c.settotalmass > 0:
        sc.scale(c, "settotalmass", MASS)
    lr = c.LRopt
    for attr in ("timeconst", "timestep", "inttotal", "interval"):
        sc.scale(lr, attr, TIME)
    if lr.mode in (int(mujoco.mjtLRMode.mjLRMODE_ALL), int(mujoco.mjtLRMode.mjLRMODE_MUSCLEUSER)) and len(spec.actuators):
        sc.problems.append(
            "compiler lengthrange mode 'all'/'muscleuser' (actuator length ranges computed by simulation are not scaled exactly)"
        )
    kept = {
        "alignfree",
        "authored",
        "autolimits",
        "balanceinertia",
        "conflict",
        "degree",
        "discardvisual",
        "eulerseq",
        "fitaabb",
        "fusestatic",
    }
    kept |= {
        "inertiafromgeom",
        "inertiagrouprange",
        "meshdir",
        "passthrough",
        "savecanonical",
        "savecompiled",
        "saveinertial",
        "texturedir",
        "usethread",
    }
    sc.leftovers("compiler", c, kept | {"boundmass", "boundinertia", "settotalmass", "LRopt"}, p.compiler)

    st = spec.stat
    sc.scale_unless_nan(st, "center", LENGTH)
    for attr, dim in (("extent", LENGTH), ("meansize", LENGTH), ("meanmass", MASS), ("meaninertia", INERTIA)):
        sc.scale_unless_nan(st, attr, dim)

    v = spec.visual
    g = v.global_
    sc.scale(g, "ipd", LENGTH)
    if g.orthographic:
        sc.scale(g, "fovy", LENGTH)
    m = v.map
    sc.scale(m, "stiffness", FREQUENCY**2)
    sc.scale(m, "stiffnessrot", FREQUENCY**2)
    sc.scale(m, "force", TIME**2)
    sc.scale(m, "torque", LENGTH**-1 * TIME**2)


# ---------------------------------------------------------------- files
def _compile_quiet(spec: mujoco.MjSpec, source: str | Path) -> mujoco.MjModel:
    """Compile, turning MuJoCo's errors into :class:`InputError` and hiding its deprecation warnings."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return spec.compile()
        except ValueError as exc:
            raise InputError(source, "model", str(exc).splitlines()[0] if str(exc) else "?", "an MJCF model MuJoCo compiles") from None


def load_spec(path: str | Path) -> mujoco.MjSpec:
    """Parse an MJCF file (includes resolved relative to it); a bad file is an :class:`InputError`."""
    p = Path(path)
    if not p.is_file():
        raise InputError(p, "file", str(p), "an existing MJCF .xml file")
    try:
        return mujoco.MjSpec.from_file(str(p))
    except ValueError as exc:
        raise InputError(p, "model", " ".join(str(exc).split()), "an MJCF model MuJoCo can parse") from None


def model_gravity(spec: mujoco.MjSpec) -> float:
    return float(np.linalg.norm(np.asarray(spec.option.gravity, dtype=float)))


def _fix_asset_dirs(spec: mujoco.MjSpec, source: Path, out: Path) -> dict[str, tuple[str, str]]:
    """Point meshdir/texturedir at the input's asset directories, so relative asset files
    (meshes, textures, height fields) stay reachable from the output's directory.

    The spec gets absolute directories (``to_xml`` opens the files); the returned
    ``{attr: (absolute, relative)}`` lets :func:`scale_file` write them relative to the output.
    """
    has_files = any(x.file for x in [*spec.meshes, *spec.hfields, *spec.skins]) or any(t.file or len(t.cubefiles) for t in spec.textures)
    if not has_files:
        return {}
    src_dir = source.resolve().parent
    dirs = {}
    for attr in ("meshdir", "texturedir"):
        current = getattr(spec.compiler, attr) or getattr(spec, attr, "")
        target = Path(current) if current and Path(current).is_absolute() else (src_dir / current).resolve()
        setattr(spec.compiler, attr, str(target))
        if hasattr(spec, attr):
            setattr(spec, attr, str(target))
        dirs[attr] = (str(target), os.path.relpath(target, out.resolve().parent))
    return dirs


def scaled_xml(spec: mujoco.MjSpec) -> str:
    """Full-precision MJCF of a spec (``savecompiled`` off, see MUJOCO_NOTES.md)."""
    spec.compiler.savecompiled = False
    return spec.to_xml()


def scale_file(
    source: str | Path,
    output: str | Path,
    *,
    length: float | None = None,
    mass: float | None = None,
    time: float | None = None,
    gravity: float | None = None,
    force: bool = False,
    name: str | None = None,
    numeric_dimensions: Mapping[str, Dimension] | None = None,
) -> ScaleReport:
    """``equiv-bench scale``: read ``source``, transform it by three choices, write ``output``."""
    src, out = Path(source), Path(output)
    if out.exists() and not force:
        raise OutputExistsError(f"{out} exists; pass --force to overwrite it")
    spec = load_spec(src)
    factors = resolve_factors(length=length, mass=mass, time=time, gravity=gravity, model_gravity=model_gravity(spec))
    model = _compile_quiet(spec.copy(), src)
    g1 = np.asarray(spec.option.gravity, dtype=float)
    report = scale_spec(spec, factors, numeric_dimensions=numeric_dimensions, source=str(src), compiled=model)
    if gravity is not None:  # the requested magnitude exactly, along the model's own direction
        spec.option.gravity = (g1 / np.linalg.norm(g1) * gravity).tolist()
    if name:
        spec.modelname = name
        t = next((t for t in spec.texts if t.name == "equiv_name"), None)
        if t is not None:
            t.data = name
    dirs = _fix_asset_dirs(spec, src, out)
    try:
        xml = scaled_xml(spec)  # compiles the scaled spec
    except ValueError as exc:
        raise InputError(f"{src} (scaled)", "model", " ".join(str(exc).split()), "a scaled model MuJoCo compiles") from None
    for attr, (absolute, relative) in dirs.items():
        xml = xml.replace(f'{attr}="{absolute}"', f'{attr}="{relative}"')
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(xml)
    return report


def parse_numeric_dimensions(items: Sequence[str]) -> dict[str, Dimension]:
    """``NAME=UNIT`` pairs (``--numeric equiv_Omega=1/s``; ``UNIT`` 1 for dimensionless)."""
    out: dict[str, Dimension] = {}
    for item in items:
        name, sep, unit = item.partition("=")
        if not sep or not name.strip():
            raise InputError("<argument>", "--numeric", item, "NAME=UNIT, e.g. equiv_Omega=1/s or my_gain=1")
        q = parse_quantity(f"1 {unit.strip()}" if unit.strip() not in ("", "1") else "1", file="<argument>", key="--numeric")
        out[name.strip()] = q.dimension
    return out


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


@dataclass(frozen=True)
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


__all__ = [
    "SCALE_FIELDS",
    "ActuatorUnits",
    "CheckResult",
    "ScaleReport",
    "check_scaled",
    "factors_between",
    "load_spec",
    "model_factors",
    "parse_gravity",
    "random_controls",
    "resolve_factors",
    "scale_file",
    "scale_spec",
]
