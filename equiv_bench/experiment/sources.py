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
from dataclasses import dataclass
from pathlib import Path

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


@dataclass(frozen=True)
class FieldMismatch:
    """A compiled model field of system 2 that differs from the transform of system 1's."""

    field: str  #: e.g. ``body_mass``
    element: str  #: e.g. ``body 'forearm'``
    index: int  #: component within the element's row
    expected: float  #: the transform of system 1's value
    actual: float  #: system 2's value

    @property
    def relative(self) -> float:
        """``(actual - expected) / |expected|`` (inf where expected is 0)."""
        if self.expected == 0:
            return 0.0 if self.actual == 0 else math.inf
        return (self.actual - self.expected) / abs(self.expected)

    @property
    def label(self) -> str:
        return f"{self.element} {self.field.split('_', 1)[1]}[{self.index}]"

    def to_dict(self) -> dict[str, object]:
        return {
            "field": self.field,
            "element": self.element,
            "index": self.index,
            "expected": self.expected,
            "actual": self.actual,
            "relative_difference": self.relative,
        }


@dataclass(frozen=True)
class ModelPair:
    """Both MJCF systems of an experiment and the transform between them."""

    sides: dict[str, ModelSide]
    factors: ScaleFactors  #: system 1 -> system 2 (base mass, length, time)
    mismatches: list[FieldMismatch]


