"""The toleranced parameters of an experiment, the samples drawn from them, and the as-built plants.

The ``tolerances.parameters`` of an experiment are checked against the plant of the manufactured
system (:func:`tolerance_specs`), drawn up front, sample by sample and within a sample in the
order the parameters are written, from ``numpy.random.default_rng(seed)`` (:func:`draw_values`:
sample ``i`` is the same in a sweep of any size, on any executor), checked for draws no real arm
has (:func:`check_physical`: an :class:`InputError` naming the parameter and the sample, never a
clipped or redrawn value), and turned into as-built plants (:func:`sampled_runs`). Sweeps, Sobol
indices, sensitivity and allocation all take their parameters from here, so one address is one
random variable in every one of them.

A system file's parameters are named as in the file (``m2``). An MJCF arm's are the addresses
``errors:`` takes (:mod:`equiv_bench.mjcf.fields`): ``body.link3.mass``, ``body.link3.ipos[2]``
(one component: the centre of mass's height), ``body.link3.ipos`` (the whole vector: its
magnitude is drawn, its direction kept), ``joint.joint2.damping``, ``actuator.motor1.gear[0]``,
``geom.#4.size[0]`` (an element without a name, by its index). Each is one number: the value, or a
whole vector's magnitude ``|v|``, in the field's SI unit (its dimension is the similitude
transform's); an absolute width must have that dimension. A draw outside a field's physical limits
(:func:`equiv_bench.mjcf.fields.limit_violation`: a mass or size <= 0, a damping, armature or friction
loss < 0, inertias no real body has) is the same one-line error as for a system file.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.experiment.files import Experiment, ToleranceSpec
from equiv_bench.experiment.runner import Prepared, SideSetup
from equiv_bench.mjcf.fields import (
    FieldAddress,
    FieldError,
    field_dimensions,
    limit_of,
    limit_violation,
    magnitude,
    parse_address,
    read_field,
    with_magnitude,
)
from equiv_bench.similitude.parameters import find_spec
from equiv_bench.similitude.system import System
from equiv_bench.similitude.units import Dimension, Quantity, format_si, parse_quantity
from equiv_bench.tolerances.runs import Plant, RunContext, reference_of, run_path


@dataclass(frozen=True)
class ParameterTolerance:
    """One toleranced parameter: its as-built value, distribution and width in SI."""

    name: str
    nominal: float  #: SI, the experiment's as-built value the draws centre on
    unit: str  #: SI unit text
    distribution: str
    relative: bool
    width: float  #: relative, or SI absolute (uniform half-width, or normal sigma)
    field: ModelField | None = field(default=None, compare=False, repr=False)  #: an MJCF arm's: the field the name addresses

    def to_dict(self) -> dict[str, Any]:
        return {
            "parameter": self.name,
            "nominal": self.nominal,
            "unit": self.unit,
            "distribution": self.distribution,
            "width": self.width,
            "width_kind": "relative" if self.relative else f"absolute ({self.unit or 'dimensionless'})",
        }


def _unit(q: Quantity) -> str:
    return unit_of(q.dimension)


def unit_of(dimension: Dimension) -> str:
    """The SI unit text of a dimension (``kg*m^2``; ``''`` dimensionless)."""
    return format_si(1.0, dimension).partition(" ")[2]


def _section(exp: Experiment) -> Any:
    if exp.tolerances is None:
        raise InputError(exp.source, "tolerances", None, "a tolerances: section (system, samples, seed, parameters) for sweep")
    if not exp.tolerances.parameters:
        raise InputError(exp.source, "tolerances.parameters", {}, "at least one parameter with a tolerance")
    return exp.tolerances


def tolerance_specs(exp: Experiment, side: SideSetup) -> list[ParameterTolerance]:
    """The ``tolerances.parameters`` of ``exp`` checked against the plant of ``side``, in the order written."""
    tol = _section(exp)
    if side.model is not None:
        return [f.tolerance(exp) for f in model_fields(exp, side, list(tol.parameters))]
    plant = side.plant
    assert plant is not None
    out = []
    for name, spec in tol.parameters.items():
        key = f"tolerances.parameters.{name}"
        if name not in plant.parameters:
            raise InputError(exp.source, key, name, f"a parameter of {plant.name}: {', '.join(plant.parameters)}")
        if name == "Omega":
            raise InputError(exp.source, key, name, "a manufactured property (Omega is the time scale of the pi groups)")
        q = plant.parameters[name]
        out.append(_one_tolerance(exp, key, name, q, spec))
    return out


def _one_tolerance(exp: Experiment, key: str, name: str, q: Quantity, spec: ToleranceSpec) -> ParameterTolerance:
    return _width(exp, key, name, q.value, q.dimension, spec)


def _width(exp: Experiment, key: str, name: str, nominal: float, dimension: Dimension | None, spec: ToleranceSpec) -> ParameterTolerance:
    """A tolerance on a value of ``dimension`` (``None``: no one dimension, a relative width only)."""
    unit = unit_of(dimension) if dimension is not None else ""
    if spec.relative is not None:
        if nominal == 0:
            raise InputError(exp.source, f"{key}.relative", spec.relative, f"an absolute width ({name} is 0, a relative one does nothing)")
        return ParameterTolerance(name, nominal, unit, spec.distribution, True, float(spec.relative))
    w = parse_quantity(spec.absolute, file=exp.source, key=f"{key}.absolute")
    if dimension is None:
        raise InputError(exp.source, f"{key}.absolute", spec.absolute, f"a relative width ({name}'s entries have different dimensions), or one component of it")
    if w.dimension != dimension:
        raise InputError(exp.source, f"{key}.absolute", spec.absolute, f"a width of {name}'s dimension {dimension}, not {w.dimension}")
    if not w.value >= 0:
        raise InputError(exp.source, f"{key}.absolute", spec.absolute, "a width >= 0")
    return ParameterTolerance(name, nominal, unit, spec.distribution, False, w.value)


# ================================================================== MJCF fields
@dataclass(frozen=True)
class ModelField:
    """One addressed field of an MJCF side's plant: its as-built values and dimension."""

    address: FieldAddress
    values: np.ndarray  #: the addressed values (one entry, or a whole vector)
    whole: np.ndarray  #: the whole attribute (for its limits)
    dimension: Dimension | None  #: of the values (``None``: a vector whose entries differ)
    name: str  #: the address as the file writes it
    key: str  #: where the file names it, e.g. ``tolerances.parameters.body.link3.mass``

    @property
    def nominal(self) -> float:
        """The number a draw or a step changes: the value, or a whole vector's magnitude."""
        return magnitude(self.values)

    def tolerance(self, exp: Experiment) -> ParameterTolerance:
        tol = exp.tolerances
        assert tol is not None
        name = self.name
        if self.values.size > 1 and not np.any(self.values):
            raise InputError(exp.source, self.key, self.name, f"a component of {name} (the vector is 0: it has no direction to scale along)")
        return replace(_width(exp, self.key, name, self.nominal, self.dimension, tol.parameters[self.name]), field=self)

    def changed(self, new: float) -> np.ndarray:
        """The addressed values with :attr:`nominal` set to ``new``."""
        return with_magnitude(self.values, new)

    def whole_with(self, new: float) -> np.ndarray:
        """The whole attribute with :attr:`nominal` set to ``new``."""
        whole = self.whole.copy()
        if self.address.component is None:
            whole[:] = self.changed(new)
        else:
            whole[self.address.component] = new
        return whole


def model_fields(exp: Experiment, side: SideSetup, names: Sequence[str], section: str = "tolerances.parameters") -> list[ModelField]:
    """The fields ``names`` (addresses) of an MJCF side's plant, checked: each element, attribute and
    component exists and is numeric; at most one address per number (a whole vector and one of its
    components are the same numbers twice)."""
    assert side.model is not None and side.model.spec is not None
    spec = side.model.spec
    addrs, fields = [], []
    for name in names:
        key = f"{section}.{name}"
        try:
            addr = parse_address(name)
            values = read_field(spec, addr, nonzero=False)
            whole = read_field(spec, addr.whole, nonzero=False)
        except FieldError as exc:
            raise InputError(exp.source, key, name, exc.expected) from None
        for other, other_name in zip(addrs, names, strict=False):
            if other.whole == addr.whole and (other.component is None or addr.component is None or other.component == addr.component):
                raise InputError(exp.source, key, name, f"one address per number ({other_name} names it too)")
        addrs.append(addr)
        fields.append((addr, values, whole, name, key))
    try:
        dims = field_dimensions(spec, addrs)
    except FieldError as exc:
        raise InputError(exp.source, section, list(names), exc.expected) from None
    return [ModelField(a, v, w, d, n, k) for (a, v, w, n, k), d in zip(fields, dims, strict=True)]


def fields_of(exp: Experiment, side: SideSetup, params: Sequence[ParameterTolerance]) -> list[ModelField]:
    """The MJCF fields of ``params`` (those :func:`tolerance_specs` found, or found again)."""
    if all(p.field is not None for p in params):
        return [p.field for p in params]  # type: ignore[misc]
    return model_fields(exp, side, [p.name for p in params])


def _check_fields(exp: Experiment, fields: Sequence[ModelField], params: Sequence[ParameterTolerance], values: np.ndarray) -> None:
    """The first draw that puts a field outside its physical limits, as one error (every address on one attribute together)."""
    groups: dict[FieldAddress, list[int]] = {}
    for j, f in enumerate(fields):
        if limit_of(f.address) is not None:
            groups.setdefault(f.address.whole, []).append(j)
    for whole_addr, js in groups.items():
        nominal = fields[js[0]].whole
        for i in range(len(values)):
            whole = nominal.copy()
            for j in js:
                f = fields[j]
                if f.address.component is None:
                    whole[:] = f.changed(values[i, j])
                else:
                    whole[f.address.component] = values[i, j]
            why = limit_violation(whole_addr, nominal, whole)
            if why is not None:
                p = params[js[0]]
                raise InputError(
                    exp.source, fields[js[0]].key, f"sample {i}: {float(values[i, js[0]])!r} {p.unit}".strip(),
                    f"a width narrow enough that every draw keeps {whole_addr.label} {limit_of(whole_addr)} ({why}; draws are not clipped)",
                )  # fmt: skip




def draw_values(params: Sequence[ParameterTolerance], samples: int, seed: int) -> np.ndarray:
    """``(samples, len(params))`` SI values: sample by sample, parameter by parameter, from ``default_rng(seed)``."""
    rng = np.random.default_rng(seed)
    values = np.empty((samples, len(params)))
    for i in range(samples):
        for j, p in enumerate(params):
            e = rng.uniform(-p.width, p.width) if p.distribution == "uniform" else rng.normal(0.0, p.width)
            values[i, j] = p.nominal * (1.0 + e) if p.relative else p.nominal + e
    return values


def check_physical(exp: Experiment, side: SideSetup, params: Sequence[ParameterTolerance], values: np.ndarray) -> None:
    """InputError for the first draw that no real arm has (the catalogue's signs or a field's limits, real-body inertias)."""
    if side.model is not None:
        _check_fields(exp, fields_of(exp, side, params), params, values)
        return
    plant = side.plant
    assert plant is not None
    names = [p.name for p in params]
    for j, p in enumerate(params):
        constraint = find_spec(plant.kind, p.name)[0].constraint  # type: ignore[index]
        bad = values[:, j] <= 0 if constraint == "positive" else values[:, j] < 0
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(
                exp.source,
                f"tolerances.parameters.{p.name}",
                f"sample {i}: {float(values[i, j])!r} {p.unit}".strip(),
                f"a width narrow enough that every draw is {'> 0' if constraint == 'positive' else '>= 0'} (draws are not clipped)",
            )
    if plant.kind != "rigid_arm":
        return
    for link in range(1, plant.n_links + 1):
        axes = [f"J{link}{a}" for a in ("xx", "yy", "zz")]
        if not any(a in names for a in axes):
            continue
        J = np.stack([values[:, names.index(a)] if a in names else np.full(len(values), plant.value(a)) for a in axes], axis=1)
        for c in range(3):
            a, b = J[:, (c + 1) % 3], J[:, (c + 2) % 3]
            bad = a + b < J[:, c] * (1 - 1e-12)
            if bad.any():
                i = int(np.argmax(bad))
                culprit = next(x for x in (axes[c], axes[(c + 1) % 3], axes[(c + 2) % 3]) if x in names)
                raise InputError(
                    exp.source,
                    f"tolerances.parameters.{culprit}",
                    f"sample {i}: {', '.join(f'{x} = {float(v)!r}' for x, v in zip(axes, J[i], strict=True))}",
                    f"the principal inertias of a real body in every draw ({axes[(c + 1) % 3]} + {axes[(c + 2) % 3]} >= {axes[c]}); "
                    f"a thin link's J_yy and J_zz differ by at most J_xx, so they cannot vary independently by more than that",
                )


def as_built(plant: System, nominal: System, values: dict[str, float]) -> System:
    """``plant`` with ``values`` (SI) replacing parameters: what ``runner.load_side`` builds from
    ``set: {name: '<repr(value)> <SI unit>'}``, without re-parsing every unit (tested equal)."""
    params = dict(plant.parameters)
    for name, v in values.items():
        q = params[name]
        params[name] = Quantity(float(v), q.dimension, format_si(float(v), q.dimension))
    return replace(plant, name=f"{nominal.name}_as_built", parameters=params, source=f"{nominal.source} (as built, sampled)")


def sampled_plants(prepared: Prepared, label: str, params: Sequence[ParameterTolerance], values: np.ndarray) -> list[Plant]:
    """The as-built plants of ``label``, one per row of drawn ``values``."""
    side = prepared.sides[label]
    if side.model is None:
        return [as_built(side.plant, side.nominal, {p.name: float(v) for p, v in zip(params, row, strict=True)}) for row in values]  # type: ignore[arg-type]
    from equiv_bench.experiment.arms import model_variant

    fields = fields_of(prepared.experiment, side, params)
    return [
        model_variant(side.model, [(f.address, f.changed(v)) for f, v in zip(fields, row, strict=True)], f"{side.name}_as_built",
                      tuple((p.name, float(v)) for p, v in zip(params, row, strict=True)))
        for row in values
    ]  # fmt: skip


def sampled_runs(prepared: Prepared, label: str, params: Sequence[ParameterTolerance], values: np.ndarray) -> tuple[list[Plant], RunContext]:
    """The as-built plants of ``label``, one per row of drawn ``values``, and what their runs share:
    the path, and the other system's run as the reference their deviations are measured from."""
    plants = sampled_plants(prepared, label, params, values)
    path = run_path(prepared, label, [p.name for p in params])
    return plants, RunContext(prepared, label, path, reference_of(prepared, label))


