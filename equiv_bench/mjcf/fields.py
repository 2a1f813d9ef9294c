"""Addresses of a model's fields, their dimensions and their physical limits.

An address names one attribute of one element of a model, as its MJCF file sets it::

    body.forearm.mass          the forearm's mass
    body.forearm.ipos          its centre of mass, the whole vector
    body.forearm.ipos[2]       one component of it: the height of the centre of mass
    joint.elbow.damping        the elbow's viscous damping
    geom.#4.size[0]            the radius of geom 4, which has no name

The element is one of :data:`ELEMENTS`; an element without a name is ``#i``, its index among
the model's elements of that kind (the compiled id), which is how every message shows it
(``geom #4``): messages write an element ``body 'forearm'`` or ``geom #4`` and a field
``body 'forearm' ipos[2]``, addresses ``body.forearm.ipos[2]`` and ``geom.#4.size[0]``. An
element that has a name is addressed by it.

**A whole vector is one quantity.** ``errors: {body.forearm.ipos: 0.05}`` scales the whole
vector, ``v (1 + e)``, and a tolerance on it is one random variable: the vector's magnitude
``|v|`` (its direction kept), so ``{relative: 0.02}`` scales it and ``{absolute: 1 mm}`` moves
its tip by up to 1 mm along it. A vector whose one nonzero entry is the field (a joint's
``damping``, stored as the polynomial ``[c, 0, 0]``) is thus that number. A component
(``ipos[2]``) is a number of its own: what an engineer writes for "centre-of-mass height +-1 mm".

**Dimensions** come from the similitude transform itself (:mod:`equiv_bench.mjcf.elements`),
not from a second table: :func:`field_dimensions` transforms copies of the model with the mass,
length and time probe factors 2 (one at a time) and reads each field's factor ``2^a``, so a
field of dimension ``M^a L^b T^c`` is found exactly as the transform scales it.

**Physical limits** of a changed value (:func:`limit_violation`): a body's mass and a geom's
size, mass and density stay positive where they were; joint and tendon damping, armature,
friction loss and stiffness, actuator armature and damping stay >= 0; a body's principal
inertias (``inertia``) and full inertia tensor (``fullinertia``) stay those of a real body
(positive, and each principal moment at most the sum of the other two).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import mujoco
import numpy as np

from equiv_bench.errors import InputError, article
from equiv_bench.mjcf.dimensions import model_factors
from equiv_bench.similitude.units import Dimension

#: Element kinds an address may name.
ELEMENTS: tuple[str, ...] = ("body", "joint", "geom", "site", "actuator", "tendon")
_LISTS = {"body": "bodies", "joint": "joints", "geom": "geoms", "site": "sites", "actuator": "actuators", "tendon": "tendons"}
#: A body's attributes that its geoms give when it has no explicit inertial.
INERTIAL: frozenset[str] = frozenset({"mass", "inertia", "fullinertia", "ipos", "iquat"})
#: The base ratio each probe transform sets to 2 (the other two 1).
PROBE = 2.0
_ADDRESS = re.compile(r"^(?P<kind>[a-z]+)\.(?P<name>.+)\.(?P<attr>[A-Za-z_][A-Za-z0-9_]*)(?:\[(?P<component>[^\]]*)\])?$")


class FieldError(ValueError):
    """An address or value that does not fit the model: ``expected`` says what would (the caller names file and key)."""

    def __init__(self, expected: str) -> None:
        self.expected = expected
        super().__init__(expected)


def element_label(kind: str, name: str, index: int | None) -> str:
    """How messages show an element: ``body 'forearm'``, or ``geom #4`` when it has no name."""
    return f"{kind} '{name}'" if name else f"{kind} #{index}"


@dataclass(frozen=True)
class FieldAddress:
    """``kind.name.attr`` or ``kind.name.attr[component]``; ``name`` is ``#i`` for an element without one."""

    kind: str
    name: str  #: the element's name, or ``#i``
    attr: str
    component: int | None = None

    @property
    def index(self) -> int | None:
        """The element's index when the address gives it by ``#i``."""
        return int(self.name[1:]) if self.name.startswith("#") else None

    @property
    def text(self) -> str:
        """The address as a file writes it: ``body.forearm.ipos[2]``."""
        return f"{self.kind}.{self.name}.{self.attr}" + (f"[{self.component}]" if self.component is not None else "")

    @property
    def element(self) -> str:
        """``body 'forearm'`` or ``geom #4``."""
        return element_label(self.kind, "" if self.index is not None else self.name, self.index)

    @property
    def label(self) -> str:
        """The field as messages show it: ``body 'forearm' ipos[2]``."""
        return f"{self.element} {self.attr}" + (f"[{self.component}]" if self.component is not None else "")

    @property
    def whole(self) -> FieldAddress:
        """The address of the whole attribute."""
        return FieldAddress(self.kind, self.name, self.attr)


def parse_address(text: str) -> FieldAddress:
    """``body.forearm.ipos[2]`` -> its parts (the element is found by :func:`element_of`)."""
    m = _ADDRESS.match(text.strip()) if isinstance(text, str) else None
    example = "e.g. body.forearm.mass, body.forearm.ipos[2], geom.#4.size"
    if m is None or m["kind"] not in ELEMENTS:
        raise FieldError(f"a key element.name.attribute, element one of {', '.join(ELEMENTS)} ({example})")
    component = m["component"]
    if component is not None and not re.fullmatch(r"\d+", component):
        raise FieldError(f"a component index in brackets, a whole number from 0 ({m['kind']}.{m['name']}.{m['attr']}[0])")
    name = m["name"]
    if name.startswith("#") and not re.fullmatch(r"#\d+", name):
        raise FieldError(f"#i for an element without a name, i its index (e.g. {m['kind']}.#4.{m['attr']})")
    return FieldAddress(m["kind"], name, m["attr"], None if component is None else int(component))


def _elements(spec: mujoco.MjSpec, kind: str) -> list[object]:
    return list(getattr(spec, _LISTS[kind]))


def element_index(spec: mujoco.MjSpec, kind: str, element: object) -> int:
    """The index of ``element`` among the spec's elements of ``kind`` (the compiled id)."""
    return _elements(spec, kind).index(element)


def element_of(spec: mujoco.MjSpec, addr: FieldAddress) -> object:
    """The element an address names (by name, or by index when it has none)."""
    kind = addr.kind
    items = _elements(spec, kind)
    if addr.index is not None:
        i = addr.index
        if i >= len(items):
            raise FieldError(f"an index of {article(kind)} {kind} of the model: #0 to #{len(items) - 1} ({len(items)} {_LISTS[kind]})")
        name = getattr(items[i], "name", "")
        if name:
            raise FieldError(f"the {kind}'s name: {kind} #{i} is named '{name}' ({kind}.{name}.{addr.attr})")
        return items[i]
    element = getattr(spec, kind)(addr.name)
    if element is not None:
        return element
    head, _, rest = addr.name.partition(".")
    if rest and getattr(spec, kind)(head) is not None:  # body.upper_arm.pos.x: a sub-field
        first = rest.partition(".")[0]
        raise FieldError(
            f"one attribute after the {kind}'s name, a component in brackets: {kind}.{head}.{first} (the whole vector) "
            f"or {kind}.{head}.{first}[0]"
        )
    if addr.name.isdigit() and int(addr.name) < len(items) and not getattr(items[int(addr.name)], "name", ""):
        raise FieldError(f"the name of {article(kind)} {kind} of the model ({kind} #{addr.name} has no name: address it as {kind}.#{addr.name}.{addr.attr})")
    return_names = [n for n in (getattr(e, "name", "") for e in items) if n]
    shown = ", ".join(return_names[:12]) + (", ..." if len(return_names) > 12 else "")
    raise FieldError(f"the name of {article(kind)} {kind} of the model ({shown or 'none has a name: use #i'})")


def _array(element: object, kind: str, attr: str) -> np.ndarray:
    """The attribute as a 1-d float array (an error naming what it is when it is not a number)."""
    value = getattr(element, attr, None)
    numeric = f"a numeric attribute of {article(kind)} {kind} (e.g. mass, inertia, damping, armature)"
    if attr.startswith("_") or value is None or isinstance(value, (str, bool)) or callable(value):
        raise FieldError(numeric)
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):  # an orientation, a frame, an enum: not a number to scale
        raise FieldError(f"{numeric}; {attr} is a {type(value).__name__}") from None
    return array.reshape(-1)


def is_vector(spec: mujoco.MjSpec, addr: FieldAddress) -> bool:
    """Whether the attribute an address names is a vector in the spec."""
    return np.ndim(getattr(element_of(spec, addr), addr.attr)) > 0


def read_field(spec: mujoco.MjSpec, addr: FieldAddress, *, nonzero: bool = True) -> np.ndarray:
    """The addressed values (one entry for a scalar or a component), checked to be numbers the model sets.

    ``nonzero``: refuse an attribute that is all zero (scaling it does nothing), pointing a body's
    inertial attributes to its geoms when they give them.
    """
    element = element_of(spec, addr)
    whole = _array(element, addr.kind, addr.attr)
    if np.ndim(getattr(element, addr.attr)) == 0 and addr.component is not None:
        raise FieldError(f"{addr.kind}.{addr.name}.{addr.attr} without a component ({addr.attr} is a number, not a vector)")
    if addr.component is not None and addr.component >= whole.size:
        raise FieldError(f"a component of {addr.attr} from [0] to [{whole.size - 1}] (it has {whole.size})")
    values = whole if addr.component is None else whole[addr.component : addr.component + 1]
    if addr.kind == "body" and addr.attr in INERTIAL and not np.any(np.nan_to_num(whole)):
        geoms = [g.name or f"#{element_index(spec, 'geom', g)}" for g in element.geoms]  # type: ignore[attr-defined]
        if geoms:  # the body's mass and inertia come from its geoms (their density or mass)
            raise FieldError(
                f"an attribute the body sets; its {addr.attr} comes from its geoms ({', '.join(geoms)}): "
                f"scale a geom's density or mass instead (e.g. geom.{geoms[0]}.density)"
            )
    if nonzero and not np.any(np.nan_to_num(values)):
        raise FieldError(f"an attribute this {addr.kind} sets to a nonzero value (it is 0 here)")
    if np.isnan(values).any():
        raise FieldError(f"an attribute this {addr.kind} sets (it is unset here)")
    return values.copy()


def write_field(spec: mujoco.MjSpec, addr: FieldAddress, values: np.ndarray | float) -> None:
    """Set the addressed values (the whole attribute, or one component of it), in place."""
    element = element_of(spec, addr)
    current = getattr(element, addr.attr)
    if np.ndim(current) == 0:
        setattr(element, addr.attr, float(np.asarray(values).reshape(-1)[0]))
        return
    array = np.asarray(current, dtype=float).reshape(-1).copy()
    if addr.component is None:
        array[:] = np.asarray(values, dtype=float).reshape(-1)
    else:
        array[addr.component] = float(np.asarray(values).reshape(-1)[0])
    setattr(element, addr.attr, array.tolist())


def scale_field(spec: mujoco.MjSpec, addr: FieldAddress, factor: float) -> None:
    """Multiply the addressed values by ``factor`` (``errors:``: ``1 + e``), in place."""
    write_field(spec, addr, read_field(spec, addr) * factor)


def magnitude(values: np.ndarray) -> float:
    """The number a tolerance draws for these values: the value itself, or a vector's magnitude ``|v|``."""
    return float(values[0]) if values.size == 1 else float(np.linalg.norm(values))


def with_magnitude(values: np.ndarray, new: float) -> np.ndarray:
    """``values`` with the number :func:`magnitude` gives set to ``new`` (a vector keeps its direction)."""
    if values.size == 1:
        return np.array([float(new)])
    return values * (float(new) / np.linalg.norm(values))


# ------------------------------------------------------------------ dimensions
def field_dimensions(spec: mujoco.MjSpec, addresses: Sequence[FieldAddress]) -> list[Dimension | None]:
    """The dimension of each addressed field, as the similitude transform scales it (``None``: mixed).

    Three copies of ``spec`` are transformed with one base ratio at 2 (mass, then length, then
    time); each field's factor ``2^a`` gives its exponent. A component that is 0 is set to 1 in
    the copies first (the transform scales any value of a field alike); the entries of a whole
    vector that are 0 are left out (a joint's ``damping`` ``[c, 0, 0]`` is ``c``'s dimension),
    and a vector whose nonzero entries differ in dimension gives ``None``.
    """
    from equiv_bench.mjcf.transform import scale_spec

    exponents: list[list[Fraction | None]] = [[] for _ in addresses]
    for which in range(3):
        probe = spec.copy()
        before = []
        for addr in addresses:
            v = read_field(probe, addr, nonzero=False)
            if addr.component is not None and v[0] == 0:
                write_field(probe, addr, 1.0)
                v = np.array([1.0])
            before.append(v)
        ratios = [PROBE if k == which else 1.0 for k in range(3)]
        compiled = _compile(probe.copy()) if len(probe.keys) else None
        try:
            scale_spec(probe, model_factors(*ratios), compiled=compiled)
        except InputError as exc:
            raise FieldError(f"a field of a model the similitude transform can scale ({exc.value})") from None
        for j, (addr, v0) in enumerate(zip(addresses, before, strict=True)):
            v1 = read_field(probe, addr, nonzero=False)
            used = v0 != 0
            powers = {_power(float(b / a)) for a, b in zip(v0[used], v1[used], strict=True)}
            exponents[j].append(powers.pop() if len(powers) == 1 else None)
    out: list[Dimension | None] = []
    for e in exponents:
        out.append(None if any(x is None for x in e) else Dimension.of(M=e[0], L=e[1], T=e[2]))  # type: ignore[arg-type]
    return out


def _power(ratio: float) -> Fraction | None:
    """``a`` with ``ratio = 2^a`` (a multiple of 1/2), or ``None``."""
    if not ratio > 0:
        return None
    a = math.log2(ratio)
    k = Fraction(round(2 * a), 2)
    return k if abs(a - float(k)) < 1e-9 else None


def _compile(spec: mujoco.MjSpec) -> mujoco.MjModel:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return spec.compile()


# ------------------------------------------------------------------ physical limits
_POSITIVE = {("body", "mass"), ("geom", "size"), ("geom", "mass"), ("geom", "density"), ("site", "size")}
_NONNEGATIVE = {(k, a) for k in ("joint", "tendon") for a in ("damping", "armature", "frictionloss", "stiffness")}
_NONNEGATIVE |= {("actuator", "armature"), ("actuator", "damping")}


def limit_of(addr: FieldAddress) -> str | None:
    """What every changed value of the field must stay: ``> 0``, ``>= 0``, ``a real body's inertia``, or ``None``."""
    key = (addr.kind, addr.attr)
    if key in _POSITIVE:
        return "> 0"
    if key in _NONNEGATIVE:
        return ">= 0"
    if key in (("body", "inertia"), ("body", "fullinertia")):
        return "a real body's inertia (positive principal moments, each at most the sum of the other two)"
    return None


def limit_violation(addr: FieldAddress, nominal: np.ndarray, whole: np.ndarray) -> str | None:
    """Why the attribute's new values ``whole`` (the whole attribute) break its limit, or ``None``.

    ``nominal`` is the whole attribute before the change: entries that were 0 (a capsule's
    unused third size) are not held to ``> 0``.
    """
    limit = limit_of(addr)
    if limit == "> 0":
        bad = (whole <= 0) & (nominal > 0)
        return f"{addr.attr} {_shown(whole)} <= 0" if bad.any() else None
    if limit == ">= 0":
        return f"{addr.attr} {_shown(whole)} < 0" if (whole < 0).any() else None
    if limit is None:
        return None
    if addr.attr == "inertia":
        moments = whole[:3]
    else:
        xx, yy, zz, xy, xz, yz = whole[:6]
        moments = np.linalg.eigvalsh(np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]))
    if not (moments > 0).all():
        return f"principal inertias {_shown(moments)}, not all > 0"
    for c in range(3):
        a, b = moments[(c + 1) % 3], moments[(c + 2) % 3]
        if a + b < moments[c] * (1 - 1e-12):
            return f"principal inertias {_shown(moments)}: {moments[c]:.6g} > {a:.6g} + {b:.6g}"
    return None


def _shown(v: np.ndarray) -> str:
    return f"{float(v[0])!r}" if v.size == 1 else "[" + " ".join(f"{x:.6g}" for x in v) + "]"


# ------------------------------------------------------------------ the catalogue a sensitivity analysis takes
def sensitivity_fields(spec: mujoco.MjSpec, joints: Sequence[str]) -> list[FieldAddress]:
    """The physical fields of an arm a sensitivity analysis runs through when it is given none.

    Every body with its own inertial: ``mass``, each component of ``ipos`` and its inertia as a whole
    (``inertia``, or ``fullinertia``: one number, the tensor scaled); every controlled joint's
    ``damping``, ``armature``, ``frictionloss`` and ``stiffness``; the ``gear[0]`` of every actuator of
    the model on a controlled joint. Fields that are 0 are left out (a relative step does nothing).
    Geometry (``pos`` of bodies, geoms) is left to the caller: give its addresses.
    """
    out: list[FieldAddress] = []

    def add(addr: FieldAddress) -> None:
        try:
            if np.any(np.nan_to_num(read_field(spec, addr, nonzero=False))):
                out.append(addr)
        except FieldError:
            pass

    for i, b in enumerate(spec.bodies):
        if i == 0 or not (b.mass > 0):
            continue
        name = b.name or f"#{i}"
        add(FieldAddress("body", name, "mass"))
        for k in range(3):
            add(FieldAddress("body", name, "ipos", k))
        full = not np.isnan(np.asarray(b.fullinertia, dtype=float)[0])
        add(FieldAddress("body", name, "fullinertia" if full else "inertia"))
    joint_ids = {n: i for i, n in ((i, j.name) for i, j in enumerate(spec.joints)) if n}
    for jname in joints:
        if jname in joint_ids:
            for attr in ("damping", "armature", "frictionloss", "stiffness"):
                add(FieldAddress("joint", jname, attr))
    for i, a in enumerate(spec.actuators):
        if a.target in joints and not a.name.startswith("equiv_motor_"):
            add(FieldAddress("actuator", a.name or f"#{i}", "gear", 0))
    return out
