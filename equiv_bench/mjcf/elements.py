"""Per-element rules of the similitude transform: which attribute of each MJCF element scales by which dimension.

A :class:`Scaler` multiplies an attribute by the factor of its dimension and collects what it
cannot scale; every attribute a rule neither scales nor knows to be dimensionless must keep
MuJoCo's default (:meth:`Scaler.leftovers`), so nothing dimensional is copied silently.
The conventions (generalised coordinates, actuator signals) are in :mod:`equiv_bench.mjcf.dimensions`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from equiv_bench.mjcf import fields
from equiv_bench.mjcf.dimensions import (
    AREAL_DENSITY,
    DENSITY,
    SAME_RTOL,
    SENSOR_COORDINATES,
    SENSOR_DIMENSIONS,
    VELOCITY,
    ActuatorUnits,
    actuator_units,
    generalized_force,
    joint_coordinate,
)
from equiv_bench.similitude.scaling import ScaleFactors
from equiv_bench.similitude.units import (
    DIMENSIONLESS,
    FORCE,
    FREQUENCY,
    INERTIA,
    LENGTH,
    MASS,
    TIME,
    Dimension,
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


def same_value(a: object, b: object) -> bool:
    a, b = _values(a), _values(b)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a_arr, b_arr = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        return a_arr.shape == b_arr.shape and bool(np.array_equal(a_arr, b_arr, equal_nan=True))
    try:
        return bool(a == b)
    except Exception:  # objects without comparison
        return False


def short_value(v: object) -> str:
    v = _values(v)
    if isinstance(v, np.ndarray):
        return "[" + " ".join(f"{x:g}" for x in v[:6]) + (" ..." if v.size > 6 else "") + "]"
    return repr(v)


def element_label(kind: str, obj: object, index: int | None = None) -> str:
    """``geom 'rod'``, or ``geom #4`` for an element without a name (:func:`equiv_bench.mjcf.fields.element_label`)."""
    name = getattr(obj, "name", "") or ""
    return fields.element_label(kind, name, index) if name or index is not None else kind


@dataclass
class Scaler:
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
        if not same_value(getattr(obj, attr), getattr(pristine, attr)):
            self.problems.append(f"{label}: {attr} = {short_value(getattr(obj, attr))} ({why})")

    def leftovers(self, label: str, obj: object, classified: Iterable[str], pristine: object) -> None:
        """Every attribute neither scaled nor known to be dimensionless must keep MuJoCo's default."""
        known = set(classified) | _COMMON
        for attr in dir(obj):
            if attr.startswith("_") or attr in known or not isinstance(getattr(type(obj), attr, None), property):
                continue
            value = getattr(obj, attr)
            if callable(value):
                continue
            if not same_value(value, getattr(pristine, attr, None)):
                self.problems.append(f"{label}: {attr} = {short_value(value)} (an attribute the transform does not know)")


_COMMON = frozenset({"name", "info", "id", "signature", "classname", "compiler", "frame", "parent", "plugin", "userdata"})


def check_plugin_and_user(sc: Scaler, label: str, obj: object) -> None:
    plugin = getattr(obj, "plugin", None)
    if plugin is not None and (plugin.active or plugin.plugin_name):
        sc.problems.append(f"{label}: plugin '{plugin.plugin_name or plugin.name}' (plugins have no known dimensions)")
    user = getattr(obj, "userdata", None)
    if user is not None and len(user) and any(x != 0 for x in user):
        sc.problems.append(f"{label}: user data {short_value(user)} (user parameters have no known dimension)")


# ---------------------------------------------------------------- pristine
class Pristine:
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
def scale_body(sc: Scaler, label: str, b: mujoco.MjsBody, p: Pristine) -> None:
    """pos, ipos ``L``; mass ``M``; inertia, fullinertia ``M L^2``; orientations and gravcomp dimensionless."""
    sc.scale(b, "pos", LENGTH)
    sc.scale_unless_nan(b, "ipos", LENGTH)
    sc.scale(b, "mass", MASS)
    sc.scale(b, "inertia", INERTIA)
    sc.scale_unless_nan(b, "fullinertia", INERTIA)
    check_plugin_and_user(sc, label, b)
    kept = {"quat", "alt", "iquat", "ialt", "gravcomp", "mocap", "explicitinertial", "childclass", "sleep", "fuse", "simple"}
    kept |= {"bodies", "geoms", "sites", "joints", "cameras", "lights", "frames"}
    sc.leftovers(label, b, kept | {"pos", "ipos", "mass", "inertia", "fullinertia"}, p.body)


def scale_frame(sc: Scaler, label: str, f: mujoco.MjsFrame, p: Pristine) -> None:
    """pos ``L``; a frame's own ``scale``/``massscale`` are ratios, kept."""
    sc.scale(f, "pos", LENGTH)
    sc.leftovers(label, f, {"pos", "quat", "alt", "childclass", "scale", "massscale", "scaling"}, p.frame)


def scale_geom(sc: Scaler, label: str, g: mujoco.MjsGeom, p: Pristine) -> None:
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
    check_plugin_and_user(sc, label, g)
    scaled = {"pos", "size", "fromto", "mass", "density", "friction", "margin", "gap", "solref", "solimp", "surfacevel", "adhesion"}
    kept = {"quat", "alt", "type", "contype", "conaffinity", "condim", "priority", "solmix", "group", "rgba", "material", "castshadow"}
    kept |= {"fluid_coefs", "fluid_ellipsoid", "fitscale", "typeinertia", "meshname", "hfieldname"}
    sc.leftovers(label, g, scaled | kept, p.geom)


def scale_site(sc: Scaler, label: str, s: mujoco.MjsSite, p: Pristine) -> None:
    """pos, size, fromto ``L``."""
    sc.scale(s, "pos", LENGTH)
    sc.scale(s, "size", LENGTH)
    sc.scale_unless_nan(s, "fromto", LENGTH)
    check_plugin_and_user(sc, label, s)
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


def scale_joint(sc: Scaler, label: str, j: mujoco.MjsJoint, p: Pristine) -> None:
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
            if np.allclose(ka, kb, rtol=SAME_RTOL, atol=0):
                sc.scale(j, attr, *lin[attr])
            else:
                sc.problems.append(
                    f"{label}: free-joint {attr} = {short_value(v)} (acts on translations and rotations at once; no single dimension)"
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
    check_plugin_and_user(sc, label, j)
    scaled = {"pos", *_JOINT_Q_ATTRS, "solref_limit", "solref_friction", "solimp_limit", "solimp_friction", "springdamper"}
    sc.leftovers(label, j, scaled | {"axis", "type", "limited", "actfrclimited", "actgravcomp", "align", "group"}, p.joint)


def scale_camera(sc: Scaler, label: str, c: mujoco.MjsCamera, p: Pristine) -> None:
    """pos, ipd, focal and principal lengths, sensor size, intrinsic ``L``; fovy is an angle, or a
    length for an orthographic camera; pixel quantities and resolution are kept."""
    for attr in ("pos", "ipd", "focal_length", "principal_length", "sensor_size", "intrinsic"):
        sc.scale(c, attr, LENGTH)
    if c.proj == mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC:
        sc.scale(c, "fovy", LENGTH)
    check_plugin_and_user(sc, label, c)
    kept = {"quat", "alt", "mode", "targetbody", "resolution", "focal_pixel", "principal_pixel", "output", "proj", "fovy"}
    sc.leftovers(label, c, kept | {"pos", "ipd", "focal_length", "principal_length", "sensor_size", "intrinsic"}, p.camera)


def scale_light(sc: Scaler, label: str, li: mujoco.MjsLight, p: Pristine) -> None:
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


def scale_actuator(sc: Scaler, label: str, a: mujoco.MjsActuator, u: ActuatorUnits, p: Pristine) -> None:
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
            sc.problems.append(f"{label}: {attr}[{n}:] = {short_value(vals[n:])} (parameters the {attr[:-3]} type does not use)")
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
    check_plugin_and_user(sc, label, a)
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


def scale_tendon(sc: Scaler, label: str, t: mujoco.MjsTendon, q: Dimension, p: Pristine) -> None:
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
    check_plugin_and_user(sc, label, t)
    scaled = set(_JOINT_Q_ATTRS) - {"ref", "springref"} | {
        "springlength",
        "solref_limit",
        "solref_friction",
        "solimp_limit",
        "solimp_friction",
        "width",
    }
    sc.leftovers(label, t, scaled | {"limited", "actfrclimited", "group", "material", "rgba", "path"}, p.tendon)


def scale_equality(sc: Scaler, label: str, e: mujoco.MjsEquality, q1: Dimension, q2: Dimension, p: Pristine, default: bool = False) -> None:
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


def scale_pair(sc: Scaler, label: str, pr: mujoco.MjsPair, p: Pristine) -> None:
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


def scale_mesh(sc: Scaler, label: str, me: mujoco.MjsMesh, p: Pristine) -> None:
    """scale ``L`` (vertices and refpos are in the mesh's own units, multiplied by scale)."""
    sc.scale(me, "scale", LENGTH)
    check_plugin_and_user(sc, label, me)
    kept = {"refpos", "refquat", "file", "inertia", "maxhullvert", "smoothnormal", "material", "content_type", "octree_maxdepth", "needsdf"}
    kept |= {"userface", "userfacenormal", "userfacetexcoord", "usernode", "usernormal", "usertet", "usertexcoord", "uservert"}
    sc.leftovers(label, me, kept | {"scale"}, p.mesh)


def scale_material(sc: Scaler, label: str, ma: mujoco.MjsMaterial, p: Pristine) -> None:
    """Visual only. With texuniform, texrepeat counts repeats per unit length: ``1/L``."""
    if ma.texuniform:
        sc.scale(ma, "texrepeat", LENGTH**-1)
    kept = {"emission", "metallic", "reflectance", "rgba", "roughness", "shininess", "specular", "textures", "texuniform", "texrepeat"}
    sc.leftovers(label, ma, kept, p.material)


TEXTURE_KEPT = {"builtin", "colorspace", "content_type", "cubefiles", "data", "embed", "file", "gridlayout", "gridsize", "height"}
TEXTURE_KEPT |= {"hflip", "mark", "markrgb", "nchannel", "random", "rgb1", "rgb2", "type", "vflip", "width"}


class ModelContext:
    """Coordinates of joints and tendons and actuator units, by element."""

    def __init__(self, spec: mujoco.MjSpec, problems: list[str]) -> None:
        self.spec, self.problems = spec, problems
        tendons = list(spec.tendons)
        self.tendon_q: list[Dimension] = [self._tendon_coordinate(t, element_label("tendon", t, i)) for i, t in enumerate(tendons)]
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
        label = element_label("actuator", a, i)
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


def scale_defaults(sc: Scaler, label: str, d: mujoco.MjsDefault, p: Pristine, use: Mapping[str, object]) -> None:
    scale_geom(sc, f"{label} geom", d.geom, p)
    scale_site(sc, f"{label} site", d.site, p)
    scale_joint(sc, f"{label} joint", d.joint, p)
    scale_camera(sc, f"{label} camera", d.camera, p)
    scale_light(sc, f"{label} light", d.light, p)
    scale_mesh(sc, f"{label} mesh", d.mesh, p)
    scale_material(sc, f"{label} material", d.material, p)
    scale_pair(sc, f"{label} pair", d.pair, p)
    scale_equality(sc, f"{label} equality", d.equality, LENGTH, LENGTH, p, default=True)
    tq = use.get("tendon", LENGTH)
    scale_tendon(sc, f"{label} tendon", d.tendon, tq, p)  # type: ignore[arg-type]
    u = use.get("actuator")
    if not isinstance(u, ActuatorUnits):
        u = actuator_units(d.actuator, DIMENSIONLESS, False, f"{label} actuator", sc.problems)
    else:  # the same conventions, re-derived from the default's own gain/bias/dynamics
        u = actuator_units(d.actuator, u.length, u.gear_length, f"{label} actuator", sc.problems)
    scale_actuator(sc, f"{label} actuator", d.actuator, u, p)
    sc.leftovers(f"{label} texture", d.texture, TEXTURE_KEPT, p.texture)


def scale_sensor(sc: Scaler, label: str, s: mujoco.MjsSensor, ctx: ModelContext, p: Pristine) -> None:
    """cutoff and noise by the sensor's output dimension; delay and interval ``T``."""
    sc.scale(s, "delay", TIME)
    sc.scale(s, "interval", TIME, TIME)
    if s.cutoff != 0 or s.noise != 0:
        dim: Dimension | None = SENSOR_DIMENSIONS.get(s.type)
        if s.type in SENSOR_COORDINATES:
            kind, what = SENSOR_COORDINATES[s.type]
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
    check_plugin_and_user(sc, label, s)
    kept = {"type", "objtype", "objname", "reftype", "refname", "intprm", "datatype", "needstage", "dim", "nsample", "interp"}
    sc.leftovers(label, s, kept | {"cutoff", "noise", "delay", "interval"}, p.sensor)
