"""Where an experiment's two systems come from: system files, or MJCF models of any arm.

A system file (or a design) gives a :class:`~equiv_bench.similitude.system.System` whose MJCF
the generators build (:func:`load_side`). An MJCF model (``system1: {model: arm.xml}``) is
used as it is (:func:`equiv_bench.experiment.arms.model_pair`, which imports the MJCF
machinery only for such an experiment): system 2 is another model file or the MJCF similitude
transform of system 1's (``system2: {scale: {gravity: 1.62 m/s^2, length: 2, mass: 8}}``). This
module holds what both kinds share: the system-file loader and the records of an MJCF side.
"""


from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from equiv_bench.control.joints import JointMap
from equiv_bench.errors import InputError
from equiv_bench.experiment.compare import References
from equiv_bench.experiment.files import Experiment, SystemRef
from equiv_bench.similitude.design import load_design
from equiv_bench.similitude.scaling import ScaleFactors
from equiv_bench.similitude.system import System, load_system, system_from_dict
from equiv_bench.similitude.units import format_si

LABELS = ("system1", "system2")


def experiment_dir(exp: Experiment) -> Path:
    """The folder the experiment's relative paths start from (its file's, or ``base_dir`` in memory)."""
    return exp.folder


# ================================================================== system files
def load_side(ref: SystemRef, exp: Experiment, label: str) -> tuple[System, System]:
    """``(nominal, as built)`` for one system-file reference of an experiment (a file, a design, or inline)."""
    base = experiment_dir(exp)
    for key, name, what in ((label, ref.file, "system file"), (f"{label}.design", ref.design, "design file")):
        if name and not (base / str(name)).is_file():
            raise InputError(exp.source, key, str(name), f"an existing {what} (there is no file {base / str(name)})")
    if ref.file:
        nominal = load_system(base / ref.file)
    elif ref.system is not None:
        nominal = system_from_dict(ref.system, source=f"{exp.source} ({label}.system)")
    else:
        design = load_design(base / str(ref.design))
        nominal = design.system1 if ref.side == "system1" else design.system2
    if not ref.errors and not ref.set:
        return nominal, nominal
    data = nominal.to_dict()
    params = data["parameters"]
    for name, err in ref.errors.items():
        if name not in nominal.parameters:
            raise InputError(exp.source, f"{label}.errors.{name}", err, f"a parameter of {nominal.name}: {', '.join(nominal.parameters)}")
        q = nominal.parameters[name]
        params[name] = format_si(q.value * (1 + err), q.dimension)
    params.update(ref.set)
    plant = system_from_dict(data | {"name": f"{nominal.name}_as_built"}, source=f"{exp.source} ({label} as built)")
    return nominal, plant


# ================================================================== MJCF models
@dataclass(frozen=True)
class ModelSide:
    """One MJCF system of an experiment, ready to simulate."""

    name: str
    xml: str  #: the as-built plant, actuation edited for the controller
    design_xml: str  #: the nominal model with the same edits (the controller's design model)
    refs: References
    joints: JointMap
    actuation: str  #: ``model`` (its own actuators) or ``motors`` (added torque motors)
    errors: dict[str, float]
    gravity: float  #: |g|, m/s^2
    spec: Any = field(default=None, compare=False, repr=False)
    """The as-built plant's ``MjSpec`` with the actuation edits (what ``xml`` was written from; its
    attributes are the model file's, e.g. a ``fullinertia`` the written MJCF gives as ``diaginertia``):
    where sampled plants are made (:func:`equiv_bench.experiment.arms.model_variant`). Not pickled:
    a worker gets the runs' MJCF."""

    def __getstate__(self) -> dict[str, Any]:
        return self.__dict__ | {"spec": None}


@dataclass(frozen=True)
class ModelPlant:
    """An as-built variant of an MJCF side (a sampled or perturbed plant): its MJCF, and the field
    values that made it (address -> the value written, as in the sample's row)."""

    name: str
    xml: str
    values: tuple[tuple[str, float], ...] = ()


#: Compiled fields that are vectors in space: a change of one is told by its magnitude and direction.
SPATIAL_FIELDS: frozenset[str] = frozenset({"body_pos", "body_ipos", "jnt_pos", "jnt_axis", "geom_pos", "site_pos", "opt_gravity"})
#: An angle below this (rad) is rounding: the vector kept its direction.
_SAME_DIRECTION = 1e-9


@dataclass(frozen=True)
class FieldMismatch:
    """A compiled model field of system 2 that differs from the transform of system 1's."""

    field: str  #: e.g. ``body_mass``
    element: str  #: e.g. ``body 'forearm'``, or ``geom #4`` for an element without a name
    index: int  #: component within the element's row
    expected: float  #: the transform of system 1's value
    actual: float  #: system 2's value
    scalar: bool = False  #: the field is one number per element (``body 'forearm' mass``, no component)
    expected_vector: tuple[float, ...] = ()  #: a spatial field's whole vector, expected (:data:`SPATIAL_FIELDS`)
    actual_vector: tuple[float, ...] = ()  #: ... and system 2's

    @property
    def relative(self) -> float:
        """``(actual - expected) / |expected|`` (inf where expected is 0)."""
        if self.expected == 0:
            return 0.0 if self.actual == 0 else math.inf
        return (self.actual - self.expected) / abs(self.expected)

    @property
    def label(self) -> str:
        """``body 'forearm' mass``, ``body 'forearm' ipos[2]``: the field as an address names it (``body.forearm.ipos[2]``)."""
        name = self.field.split("_", 1)[1]
        return f"{self.element} {name}" if self.scalar else f"{self.element} {name}[{self.index}]"

    @property
    def vector_label(self) -> str:
        """A spatial field's whole vector: ``gravity``, ``body 'link3' ipos``."""
        name = self.field.split("_", 1)[1]
        return name if self.element == "option" else f"{self.element} {name}"

    @property
    def change(self) -> str:
        """How the field changed, in words: ``+5.00%``, or a spatial vector's :func:`vector_change`."""
        if self.expected_vector:
            return vector_change(self).removeprefix(self.vector_label + " ")
        return _signed(self.relative) if self.expected != 0 else f"0 -> {self.actual:.4g}"

    def to_dict(self) -> dict[str, object]:
        return {
            "field": self.field,
            "element": self.element,
            "index": self.index,
            "label": self.label,
            "expected": self.expected,
            "actual": self.actual,
            "relative_difference": self.relative,
            "change": self.change,
        }


def _signed(x: float) -> str:
    return f"{x:+.2%}" if abs(x) >= 1e-4 else f"{x:+.1e}"


def _amount(x: float) -> str:
    return f"{abs(x):.2%}" if abs(x) >= 1e-4 else f"{abs(x):.1e}"


def vector_change(m: FieldMismatch) -> str:
    """A spatial vector's change by magnitude and direction: ``gravity 1.23% stronger``, ``body 'link3' ipos
    0.85% longer, turned 0.31 deg`` (never a signed percentage of one component, which reads backwards
    for a negative one: -1.64 against -1.62 is stronger, not -1.23%)."""
    a, b = np.asarray(m.expected_vector, dtype=float), np.asarray(m.actual_vector, dtype=float)
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if na == 0:
        return f"{m.vector_label} 0 -> [{' '.join(f'{x:.4g}' for x in b)}]"
    if nb == 0:
        return f"{m.vector_label} [{' '.join(f'{x:.4g}' for x in a)}] -> 0"
    words = ("stronger", "weaker") if m.field == "opt_gravity" else ("longer", "shorter")
    rel = (nb - na) / na
    parts = [f"{_amount(rel)} {words[0] if rel > 0 else words[1]}"] if abs(rel) > 1e-12 else []
    angle = math.atan2(float(np.linalg.norm(np.cross(a, b))), float(a @ b))
    if angle > _SAME_DIRECTION:
        parts.append(f"turned {math.degrees(angle):.3g} deg")
    return f"{m.vector_label} {', '.join(parts) or 'unchanged'}"


def mismatch_causes(mismatches: Sequence[FieldMismatch], limit: int = 8) -> list[str]:
    """The verdict's causes from the fields that break the common scale: a number by its signed relative
    change (``body 'forearm' mass +5.00%``), a spatial vector once, by :func:`vector_change`; at most ``limit``."""
    out: list[str] = []
    seen: set[tuple[str, str]] = set()
    for m in mismatches:
        if m.expected_vector:
            if (m.field, m.element) in seen:
                continue
            seen.add((m.field, m.element))
            out.append(vector_change(m))
        else:
            out.append(f"{m.label} {m.change}")
    if len(out) > limit:
        return [*out[:limit], f"and {len(out) - limit} more model fields"]
    return out


@dataclass(frozen=True)
class ModelPair:
    """Both MJCF systems of an experiment and the transform between them."""

    sides: dict[str, ModelSide]
    factors: ScaleFactors  #: system 1 -> system 2 (base mass, length, time)
    mismatches: list[FieldMismatch]


