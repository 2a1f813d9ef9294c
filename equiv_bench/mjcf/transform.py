"""The similitude transform of a whole MJCF file: every element, the defaults, keys, custom fields and global settings.

``q2 = s_M^a s_L^b s_T^c q1`` for a quantity of dimension ``M^a L^b T^c`` (the rules per element
are in :mod:`equiv_bench.mjcf.elements`, the dimensions in :mod:`equiv_bench.mjcf.dimensions`).
Anything that cannot be scaled is reported as one :class:`InputError` listing all of it.
"""

from __future__ import annotations

import os
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.files import check_output_file, note_input, write_text
from equiv_bench.mjcf.dimensions import (
    DENSITY,
    SAME_RTOL,
    SCALE_FIELDS,
    VELOCITY,
    VISCOSITY,
    ActuatorUnits,
    qpos_dimensions,
    qvel_dimensions,
    resolve_factors,
)
from equiv_bench.mjcf.elements import (
    TEXTURE_KEPT,
    ModelContext,
    Pristine,
    Scaler,
    element_label,
    scale_actuator,
    scale_body,
    scale_camera,
    scale_defaults,
    scale_equality,
    scale_frame,
    scale_geom,
    scale_joint,
    scale_light,
    scale_material,
    scale_mesh,
    scale_pair,
    scale_sensor,
    scale_site,
    scale_tendon,
    short_value,
)
from equiv_bench.similitude.parameters import FLEXIBLE_LINK_CUSTOM_FIELDS
from equiv_bench.similitude.scaling import ScaleFactors
from equiv_bench.similitude.units import (
    ACCELERATION,
    DIMENSIONLESS,
    FREQUENCY,
    INERTIA,
    LENGTH,
    MASS,
    TIME,
    Dimension,
    parse_quantity,
)


# ------------------------------------------------------------------ the model
@dataclass(frozen=True, repr=False)
class ScaleReport:
    """What a transform did: the factors, and the dimension and factor of each actuator's ctrl."""

    factors: ScaleFactors
    controls: tuple[tuple[str, Dimension, float], ...]

    def __repr__(self) -> str:
        f = self.factors
        one = self.control
        ctrl = f"every ctrl x{one:.6g}" if one is not None else f"{len(self.controls)} actuators, each ctrl by its own factor"
        return f"ScaleReport(mass x{f.mass:.6g}, length x{f.length:.6g}, time x{f.time:.6g}, torque x{f.torque:.6g}; {ctrl})"

    @property
    def control(self) -> float | None:
        """The one factor every actuator's ctrl is multiplied by, or ``None`` if they differ."""
        if not self.controls:
            return None
        first = self.controls[0][2]
        return first if all(abs(f - first) <= SAME_RTOL * abs(first) for _, _, f in self.controls) else None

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
    frequency; the flexible-link generator's fields are listed with the parameters)."""
    dims = {"equiv_Omega": FREQUENCY}
    if any(n.startswith("equiv_") and n not in dims for n in names):
        dims |= {f"equiv_{k}": d for k, d in FLEXIBLE_LINK_CUSTOM_FIELDS.items()}
    return dims


def spec_actuator_units(spec: mujoco.MjSpec) -> list[ActuatorUnits]:
    """Units of every actuator of a spec (raises :class:`InputError` for unsupported ones)."""
    problems: list[str] = []
    units = ModelContext(spec, problems).actuators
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
    sc = Scaler(factors, problems)
    p = Pristine()
    ctx = ModelContext(spec, problems)
    if compiled is None and len(spec.keys) and not problems:
        compiled = _compile_quiet(spec.copy(), source)

    for kind, items in (("plugin", spec.plugins), ("flex", spec.flexes)):
        for i, item in enumerate(items):
            problems.append(f"{element_label(kind, item, i)} ({kind}s are not supported)")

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
        scale_defaults(sc, label, d, p, use)

    for i, b in enumerate(spec.bodies):
        scale_body(sc, element_label("body", b, i), b, p)
    for i, f in enumerate(spec.frames):
        scale_frame(sc, element_label("frame", f, i), f, p)
    for i, g in enumerate(spec.geoms):
        scale_geom(sc, element_label("geom", g, i), g, p)
    for i, s in enumerate(spec.sites):
        scale_site(sc, element_label("site", s, i), s, p)
    for i, j in enumerate(spec.joints):
        scale_joint(sc, element_label("joint", j, i), j, p)
    for i, c in enumerate(spec.cameras):
        scale_camera(sc, element_label("camera", c, i), c, p)
    for i, li in enumerate(spec.lights):
        scale_light(sc, element_label("light", li, i), li, p)
    for i, (a, u) in enumerate(zip(spec.actuators, ctx.actuators, strict=True)):
        scale_actuator(sc, element_label("actuator", a, i), a, u, p)
    for i, t in enumerate(spec.tendons):
        scale_tendon(sc, element_label("tendon", t, i), t, ctx.tendon_q[i], p)
    for i, e in enumerate(spec.equalities):
        label = element_label("equality", e, i)
        if e.type == mujoco.mjtEq.mjEQ_JOINT:
            q1 = ctx.joint_q(e.name1, label)
            q2 = ctx.joint_q(e.name2, label) if e.name2 else q1
        elif e.type == mujoco.mjtEq.mjEQ_TENDON:
            q1 = ctx.tendon_coordinate(e.name1, label)
            q2 = ctx.tendon_coordinate(e.name2, label) if e.name2 else q1
        else:
            q1 = q2 = LENGTH
        scale_equality(sc, label, e, q1, q2, p)
    for i, pr in enumerate(spec.pairs):
        scale_pair(sc, element_label("pair", pr, i), pr, p)
    for i, ex in enumerate(spec.excludes):
        sc.leftovers(element_label("exclude", ex, i), ex, {"bodyname1", "bodyname2"}, p.exclude)
    for i, me in enumerate(spec.meshes):
        scale_mesh(sc, element_label("mesh", me, i), me, p)
    for i, hf in enumerate(spec.hfields):
        label = element_label("hfield", hf, i)
        sc.scale(hf, "size", LENGTH)  # (radius x, radius y, elevation z, base): lengths; the data are normalised
        sc.leftovers(label, hf, {"size", "file", "nrow", "ncol", "userdata", "content_type"}, p.hfield)
    for i, ma in enumerate(spec.materials):
        scale_material(sc, element_label("material", ma, i), ma, p)
    for i, tx in enumerate(spec.textures):
        sc.leftovers(element_label("texture", tx, i), tx, TEXTURE_KEPT, p.texture)
    for i, sk in enumerate(spec.skins):
        label = element_label("skin", sk, i)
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
        scale_sensor(sc, element_label("sensor", s, i), s, ctx, p)
    for i, tu in enumerate(spec.tuples):
        label = element_label("tuple", tu, i)
        if any(x != 0 for x in tu.objprm):
            problems.append(f"{label}: objprm {short_value(tu.objprm)} (tuple parameters have no known dimension)")
        sc.leftovers(label, tu, {"objname", "objtype", "objprm"}, p.tuple)
    known = _numeric_dimensions(n.name for n in spec.numerics)
    _scale_numerics(sc, spec, factors, {**known, **(numeric_dimensions or {})})
    if compiled is not None:
        for i, k in enumerate(spec.keys):
            _scale_key(sc, element_label("key", k, i), k, compiled, ctx.actuators)
    _scale_globals(sc, spec, p)
    if problems:
        raise InputError(source, "unscalable", "; ".join(dict.fromkeys(problems)), "a model whose every quantity has a known dimension")
    return ScaleReport(factors, tuple((u.name, u.ctrl, factors.factor(u.ctrl)) for u in ctx.actuators))


def _scale_numerics(sc: Scaler, spec: mujoco.MjSpec, factors: ScaleFactors, dims: Mapping[str, Dimension]) -> None:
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


def _scale_key(sc: Scaler, label: str, k: mujoco.MjsKey, model: mujoco.MjModel, units: Sequence[ActuatorUnits]) -> None:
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


def _scale_globals(sc: Scaler, spec: mujoco.MjSpec, p: Pristine) -> None:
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
    note_input(p)
    try:
        spec = mujoco.MjSpec.from_file(str(p))
    except ValueError as exc:
        raise InputError(p, "model", " ".join(str(exc).split()), "an MJCF model MuJoCo can parse") from None
    # MuJoCo's own reason when the model does not compile. Compiled from a second parse: a copy of
    # the spec (what the stages compile) silently drops an actuator whose joint does not exist, so
    # its error showed only later as "no actuator on that joint".
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            mujoco.MjSpec.from_file(str(p)).compile()
        except ValueError as exc:
            raise InputError(p, "model", " ".join(str(exc).split()), "an MJCF model MuJoCo compiles") from None
    return spec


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
    """Full-precision MJCF of a spec (``savecompiled`` off, see docs/mujoco_notes.md)."""
    spec.compiler.savecompiled = False
    return spec.to_xml()


def scaled_text(
    source: str | Path,
    output: str | Path,
    *,
    length: float | None = None,
    mass: float | None = None,
    time: float | None = None,
    gravity: float | None = None,
    name: str | None = None,
    numeric_dimensions: Mapping[str, Dimension] | None = None,
) -> tuple[str, ScaleReport]:
    """The MJCF text of ``source`` transformed by three choices, and the report; ``output`` is where
    it will be written (relative asset directories are made relative to it)."""
    src, out = Path(source), Path(output)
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
    return xml, report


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
    """``equiv-bench scale``: read ``source``, transform it by three choices, write ``output`` (whole or not at all)."""
    check_output_file(output, force=force, what="scaled model")
    xml, report = scaled_text(
        source, output, length=length, mass=mass, time=time, gravity=gravity, name=name, numeric_dimensions=numeric_dimensions
    )
    write_text(output, xml)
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
