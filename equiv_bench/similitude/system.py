"""A physical system described once, with units: the YAML system file and its validation.

A system file looks like::

    kind: rigid_arm          # or flexible_link
    name: moon_arm
    description: optional free text
    parameters:              # the paper's symbols, values with units
      m1: 60 kg
      J1xx: 0.044 kg*m^2
      g: 1.64 m/s^2
      ...
    controller:              # optional: published controller gains (for the audit)
      kind: sliding_mode
      gains: {lambda: 1.76 1/s, K: 10 1/s^2, Delta: 0.03 1/s}
    base: [m1, k1, Omega]    # optional: base variables of the pi groups
    options: {J1: J1xx}      # optional settings (J1 for rigid arms; discretisation, segments for links)

Every value is parsed into SI by :mod:`equiv_bench.similitude.units`; an unknown key, a missing
parameter, a value of the wrong dimension or sign is an :class:`InputError`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from equiv_bench.errors import InputError, article
from equiv_bench.similitude.parameters import (
    CATALOGUE,
    DEFAULT_BASE,
    DEFAULT_SEGMENTS,
    DERIVED,
    DISCRETISATIONS,
    KINDS,
    OPTION_DEFAULTS,
    find_spec,
)
from equiv_bench.similitude.units import Dimension, Quantity, format_si, parse_quantity
from equiv_bench.similitude.yamlfile import file_kind, read_yaml

SYSTEM_KEYS = ("kind", "name", "description", "parameters", "controller", "base", "options")
CONTROLLER_KEYS = ("kind", "gains")


@dataclass(frozen=True)
class ControllerGains:
    """Published controller gains of one system: ``name -> per-joint quantities``."""

    kind: str
    gains: dict[str, tuple[Quantity, ...]]


@dataclass(frozen=True, repr=False)
class System:
    """A validated system: SI parameter values with dimensions, plus settings."""

    kind: str
    name: str
    parameters: dict[str, Quantity]
    options: dict[str, Any] = field(default_factory=dict)
    base: tuple[str, ...] = ()
    controller: ControllerGains | None = None
    description: str = ""
    source: str = "<memory>"

    def __repr__(self) -> str:
        shown = list(self.parameters.items())[:4]
        params = ", ".join(f"{k}={q.text}" for k, q in shown) + (", ..." if len(self.parameters) > len(shown) else "")
        extra = f", controller {self.controller.kind}" if self.controller else ""
        return (
            f"System({self.kind} {self.name!r}: {self.n_joints} joints, {len(self.parameters)} parameters ({params}), "
            f"base {', '.join(self.base)}{extra})"
        )

    # ----------------------------------------------------------------- values
    def value(self, name: str) -> float:
        """SI value of a parameter or derived quantity (``k1``, ``rho``, ``m``)."""
        if name in self.parameters:
            return self.parameters[name].value
        return self.quantities()[name][0]

    def has(self, name: str) -> bool:
        return name in self.parameters

    def values(self) -> dict[str, float]:
        """SI values of the parameters only."""
        return {k: q.value for k, q in self.parameters.items()}

    def quantities(self) -> dict[str, tuple[float, Dimension]]:
        """Parameters and derived quantities: ``name -> (SI value, dimension)``."""
        out = {k: (q.value, q.dimension) for k, q in self.parameters.items()}
        values = self.values()
        for d in DERIVED[self.kind]:
            if d.name not in out:
                out[d.name] = (d.compute(values, self.options), d.dimension)
        return out

    @property
    def n_links(self) -> int:
        """Number of links (rigid arm) or 1 (flexible link)."""
        if self.kind != "rigid_arm":
            return 1
        return sum(1 for k in self.parameters if find_spec(self.kind, k)[0].pattern == "m{i}")  # type: ignore[index]

    @property
    def n_joints(self) -> int:
        """Number of actuated joints: n for an n-link arm, 2 for the flexible link's hub."""
        return self.n_links if self.kind == "rigid_arm" else 2

    def get(self, name: str, default: float) -> float:
        """SI value of an optional parameter, or ``default`` when the file leaves it out."""
        return self.parameters[name].value if name in self.parameters else default

    # ----------------------------------------------------------------- output
    def to_dict(self) -> dict[str, Any]:
        """The system as a system-file mapping, values written in SI with full precision."""
        out: dict[str, Any] = {"kind": self.kind, "name": self.name}
        if self.description:
            out["description"] = self.description
        out["parameters"] = {k: format_si(q.value, q.dimension) for k, q in self.parameters.items()}
        if self.controller is not None:
            out["controller"] = {
                "kind": self.controller.kind,
                "gains": {
                    k: [format_si(q.value, q.dimension) for q in qs] if len(qs) > 1 else format_si(qs[0].value, qs[0].dimension)
                    for k, qs in self.controller.gains.items()
                },
            }
        if self.base and self.base != DEFAULT_BASE[self.kind]:
            out["base"] = list(self.base)
        if self.options:
            out["options"] = dict(self.options)
        return out

    def write(self, path: str | Path) -> None:
        """Write as a system file (YAML), whole or not at all (:func:`equiv_bench.files.write_text`)."""
        from equiv_bench.files import write_text

        write_text(path, yaml.safe_dump(self.to_dict(), sort_keys=False))


# --------------------------------------------------------------------- loading
#: Most segments of a flexible link: building one costs about the cube of its segments (the
#: time step comes from the stiffness and mass matrices, 97 s at 500), and 200 put the first
#: frequency within 0.01% of the continuous beam's.
MAX_SEGMENTS = 200

def check_keys(data: Mapping[str, Any], allowed: tuple[str, ...], file: str | Path, prefix: str = "") -> None:
    """Unknown keys are errors that name the key and list the allowed ones."""
    for key in data:
        if key not in allowed:
            raise InputError(file, f"{prefix}{key}", data[key], f"one of the keys {', '.join(allowed)}")


def load_system(path: str | Path) -> System:
    """Load and validate a system file."""
    data = read_yaml(path)
    kind = file_kind(data)
    if kind in ("design", "experiment"):
        use = "its system 2 is written by 'equiv-bench design --write'" if kind == "design" else "run it with 'equiv-bench run'"
        raise InputError(path, "<file>", str(path), f"a system file (kind, name, parameters); this is {article(kind)} {kind} file ({use})")
    return system_from_dict(data, source=str(path))


def system_from_dict(data: Mapping[str, Any], source: str = "<memory>") -> System:
    """Validate a system mapping (as read from YAML) into a :class:`System`."""
    if not isinstance(data, Mapping):
        raise InputError(source, "<top level>", type(data).__name__, "a mapping of keys to values (kind, name, parameters)")
    check_keys(data, SYSTEM_KEYS, source)
    for key in ("kind", "name", "parameters"):
        if key not in data:
            raise InputError(source, key, None, f"the key '{key}' (a system file needs kind, name and parameters)")
    kind = data["kind"]
    if kind not in KINDS:
        raise InputError(source, "kind", kind, f"one of {', '.join(KINDS)}")
    name = data["name"]
    if not isinstance(name, str) or not name.strip():
        raise InputError(source, "name", name, "a non-empty string")
    raw = data["parameters"]
    if not isinstance(raw, dict) or not raw:
        raise InputError(source, "parameters", raw, "a mapping of parameter names to values with units")

    params = {str(k): _parse_parameter(kind, str(k), v, source) for k, v in raw.items()}
    options = _parse_options(kind, data.get("options") or {}, source)
    _check_complete(kind, params, options, source)
    controller = _parse_controller(data["controller"], source) if data.get("controller") is not None else None
    base = data.get("base", DEFAULT_BASE[kind])
    if kind == "flexible_link" and "base" not in data and "rho" in params:
        base = ("rho", "l", "Omega")
    if not isinstance(base, (list, tuple)) or not all(isinstance(b, str) for b in base):
        raise InputError(source, "base", base, "a list of parameter names, e.g. [m1, k1, Omega]")
    system = System(
        kind=kind,
        name=name,
        parameters=params,
        options=options,
        base=tuple(base),
        controller=controller,
        description=str(data.get("description", "")),
        source=source,
    )
    for gain, qs in controller.gains.items() if controller else ():
        if len(qs) not in (1, system.n_joints):
            raise InputError(source, f"controller.gains.{gain}", [q.text for q in qs], f"one value or {system.n_joints} (one per joint)")
    known = system.quantities()
    for b in system.base:
        if b not in known:
            raise InputError(source, "base", b, f"a parameter or derived quantity of this system ({', '.join(known)})")
    return system


def _parse_parameter(kind: str, name: str, value: object, source: str) -> Quantity:
    key = f"parameters.{name}"
    found = find_spec(kind, name)
    if found is None:
        names = ", ".join(s.pattern for s in CATALOGUE[kind])
        raise InputError(source, key, value, f"a parameter of a {kind}: {names}")
    spec, _ = found
    q = parse_quantity(value, file=source, key=key)
    if q.dimension != spec.dimension:
        raise InputError(source, key, value, f"a value of dimension {spec.dimension} ({spec.description}), not {q.dimension}")
    if spec.constraint == "positive" and not q.value > 0:
        raise InputError(source, key, value, f"a positive value ({spec.description})")
    if spec.constraint == "nonnegative" and not q.value >= 0:
        raise InputError(source, key, value, f"a value >= 0 ({spec.description})")
    return q


def _parse_options(kind: str, raw: object, source: str) -> dict[str, Any]:
    if not isinstance(raw, dict):
        raise InputError(source, "options", raw, "a mapping of settings")
    defaults = OPTION_DEFAULTS[kind]
    check_keys(raw, tuple(defaults), source, "options.")
    options = dict(defaults) | dict(raw)
    if kind == "flexible_link":
        disc = options["discretisation"]
        if not isinstance(disc, str) or disc not in DISCRETISATIONS:
            raise InputError(source, "options.discretisation", disc, f"one of {', '.join(DISCRETISATIONS)} (how the beam is cut into hinged segments)")
        if "segments" not in raw:
            options["segments"] = DEFAULT_SEGMENTS[disc]
        seg = options["segments"]
        if isinstance(seg, bool) or not isinstance(seg, int) or not 1 <= seg <= MAX_SEGMENTS:
            raise InputError(source, "options.segments", seg, f"a whole number of segments from 1 to {MAX_SEGMENTS}")
    if kind == "rigid_arm" and options["J1"] not in ("J1xx", "J1yy", "J1zz"):
        raise InputError(source, "options.J1", options["J1"], "one of J1xx, J1yy, J1zz (the inertia defining k1)")
    return options


def _check_complete(kind: str, params: dict[str, Quantity], options: dict[str, Any], source: str) -> None:
    """Every required parameter is present, for every link and joint of the system."""
    if kind == "rigid_arm":
        links = sorted(idx for name in params if (f := find_spec(kind, name)) and f[0].pattern == "m{i}" for idx in [f[1]])
        n = len(links)
        if links != list(range(1, n + 1)):
            raise InputError(source, "parameters", ", ".join(f"m{i}" for i in links) or "no m1", "link masses m1 ... mn numbered from 1")
        for name in params:
            spec, idx = find_spec(kind, name)  # type: ignore[misc]
            if idx is not None and idx > n:
                raise InputError(source, f"parameters.{name}", params[name].text, f"an index from 1 to {n} (the arm has {n} links)")
        indices = range(1, n + 1)
    else:
        indices = range(1, 3)
        for name in params:
            _, idx = find_spec(kind, name)  # type: ignore[misc]
            if idx is not None and idx > 2:
                raise InputError(source, f"parameters.{name}", params[name].text, "joint 1 or 2 (the hub has two joints)")
        has = params.keys()
        if ("rho" in has) == ("rho_v" in has):
            raise InputError(source, "parameters.rho_v", None, "exactly one of rho_v (volume density, with A or d) or rho (linear density)")
        if "A" in has and "d" in has:
            raise InputError(source, "parameters.A", params["A"].text, "either A or d, not both")
        if "rho_v" in has and not ("A" in has or "d" in has):
            raise InputError(source, "parameters.A", None, "the cross-section area A (or side d) with rho_v")
        if ("G" in has) != ("Jt" in has):
            raise InputError(source, "parameters.G", None, "G and Jt together (torsion needs both) or neither")
    for spec in CATALOGUE[kind]:
        if not spec.required:
            continue
        names = [spec.pattern.format(i=i, j=i) for i in indices] if spec.indexed else [spec.pattern]
        for name in names:
            if name not in params:
                raise InputError(source, f"parameters.{name}", None, f"the parameter {name} ({spec.description})")
    if kind == "rigid_arm":
        for i in indices:
            jxx, jyy, jzz = (params[f"J{i}{a}"].value for a in ("xx", "yy", "zz"))
            for a, b, c, name in ((jxx, jyy, jzz, "zz"), (jyy, jzz, jxx, "xx"), (jzz, jxx, jyy, "yy")):
                if a + b < c * (1 - 1e-12):
                    raise InputError(
                        source,
                        f"parameters.J{i}{name}",
                        params[f"J{i}{name}"].text,
                        f"principal inertias of a real body (each at most the sum of the other two: J{i}xx, J{i}yy, J{i}zz)",
                    )
    if kind == "rigid_arm" and "Jp" in params and "mp" not in params:
        raise InputError(source, "parameters.Jp", params["Jp"].text, "the payload mass mp with the payload inertia Jp")
    if kind == "rigid_arm" and options["J1"] not in params:
        raise InputError(source, "options.J1", options["J1"], "a parameter of this system")


def _parse_controller(raw: object, source: str) -> ControllerGains:
    if not isinstance(raw, dict):
        raise InputError(source, "controller", raw, "a mapping with kind and gains")
    check_keys(raw, CONTROLLER_KEYS, source, "controller.")
    kind = raw.get("kind")
    if not isinstance(kind, str):
        raise InputError(source, "controller.kind", kind, "the controller kind, e.g. sliding_mode, pd, pid")
    gains_raw = raw.get("gains")
    if not isinstance(gains_raw, dict) or not gains_raw:
        raise InputError(source, "controller.gains", gains_raw, "a mapping of gain names to values with units")
    gains: dict[str, tuple[Quantity, ...]] = {}
    for k, v in gains_raw.items():
        items = v if isinstance(v, list) else [v]
        if not items:
            raise InputError(source, f"controller.gains.{k}", v, "a value with a unit, or a list of one per joint")
        gains[str(k)] = tuple(parse_quantity(x, file=source, key=f"controller.gains.{k}") for x in items)
        dims = {q.dimension for q in gains[str(k)]}
        if len(dims) > 1:
            raise InputError(source, f"controller.gains.{k}", v, "the same dimension for every joint")
    return ControllerGains(kind=kind, gains=gains)
