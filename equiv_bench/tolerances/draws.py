"""The toleranced parameters of an experiment, the samples drawn from them, and the as-built plants.

The ``tolerances.parameters`` of an experiment are checked against the plant of the manufactured
system (:func:`tolerance_specs`), drawn up front, sample by sample and within a sample in the
order the parameters are written, from ``numpy.random.default_rng(seed)`` (:func:`draw_values`:
sample ``i`` is the same in a sweep of any size, on any executor), checked for draws no real arm
has (:func:`check_physical`: an :class:`InputError` naming the parameter and the sample, never a
clipped or redrawn value), and turned into as-built plants (:func:`sampled_runs`). Sweeps, Sobol
indices, sensitivity and allocation all take their parameters from here, so one address is one
random variable in every one of them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.experiment.files import Experiment, ToleranceSpec
from equiv_bench.experiment.runner import Prepared
from equiv_bench.similitude.parameters import find_spec
from equiv_bench.similitude.system import System
from equiv_bench.similitude.units import Quantity, format_si, parse_quantity
from equiv_bench.tolerances.runs import RunContext, reference_of, run_path


@dataclass(frozen=True)
class ParameterTolerance:
    """One toleranced parameter: its as-built value, distribution and width in SI."""

    name: str
    nominal: float  #: SI, the experiment's as-built value the draws centre on
    unit: str  #: SI unit text
    distribution: str
    relative: bool
    width: float  #: relative, or SI absolute (uniform half-width, or normal sigma)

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
    return format_si(1.0, q.dimension).partition(" ")[2]


def tolerance_specs(exp: Experiment, plant: System | None) -> list[ParameterTolerance]:
    """The ``tolerances.parameters`` of ``exp`` checked against ``plant``, in the order written."""
    if plant is None:
        label = exp.tolerances.system if exp.tolerances is not None else "system2"
        raise InputError(
            exp.source, f"tolerances (of {label})", getattr(exp, label).as_written(), "an experiment of system files (tolerances of an MJCF arm's fields are not supported)"
        )
    if exp.tolerances is None:
        raise InputError(exp.source, "tolerances", None, "a tolerances: section (system, samples, seed, parameters) for sweep")
    if not exp.tolerances.parameters:
        raise InputError(exp.source, "tolerances.parameters", {}, "at least one parameter with a tolerance")
    out = []
    for name, spec in exp.tolerances.parameters.items():
        key = f"tolerances.parameters.{name}"
        if name not in plant.parameters:
            raise InputError(exp.source, key, name, f"a parameter of {plant.name}: {', '.join(plant.parameters)}")
        if name == "Omega":
            raise InputError(exp.source, key, name, "a manufactured property (Omega is the time scale of the pi groups)")
        q = plant.parameters[name]
        out.append(_one_tolerance(exp, key, name, q, spec))
    return out


def _one_tolerance(exp: Experiment, key: str, name: str, q: Quantity, spec: ToleranceSpec) -> ParameterTolerance:
    if spec.relative is not None:
        if q.value == 0:
            raise InputError(exp.source, f"{key}.relative", spec.relative, f"an absolute width ({name} is 0, a relative one does nothing)")
        return ParameterTolerance(name, q.value, _unit(q), spec.distribution, True, float(spec.relative))
    w = parse_quantity(spec.absolute, file=exp.source, key=f"{key}.absolute")
    if w.dimension != q.dimension:
        raise InputError(exp.source, f"{key}.absolute", spec.absolute, f"a width of {name}'s dimension {q.dimension}, not {w.dimension}")
    if not w.value >= 0:
        raise InputError(exp.source, f"{key}.absolute", spec.absolute, "a width >= 0")
    return ParameterTolerance(name, q.value, _unit(q), spec.distribution, False, w.value)


def draw_values(params: Sequence[ParameterTolerance], samples: int, seed: int) -> np.ndarray:
    """``(samples, len(params))`` SI values: sample by sample, parameter by parameter, from ``default_rng(seed)``."""
    rng = np.random.default_rng(seed)
    values = np.empty((samples, len(params)))
    for i in range(samples):
        for j, p in enumerate(params):
            e = rng.uniform(-p.width, p.width) if p.distribution == "uniform" else rng.normal(0.0, p.width)
            values[i, j] = p.nominal * (1.0 + e) if p.relative else p.nominal + e
    return values


def check_physical(exp: Experiment, plant: System, params: Sequence[ParameterTolerance], values: np.ndarray) -> None:
    """InputError for the first draw that no real arm has (the catalogue's signs, real-body inertias)."""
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


def sampled_runs(prepared: Prepared, label: str, params: Sequence[ParameterTolerance], values: np.ndarray) -> tuple[list[System], RunContext]:
    """The as-built plants of ``label``, one per row of drawn ``values``, and what their runs share:
    the path, and the other system's run as the reference their deviations are measured from."""
    side = prepared.sides[label]
    plants = [as_built(side.plant, side.nominal, {p.name: float(v) for p, v in zip(params, row, strict=True)}) for row in values]
    return plants, RunContext(prepared, label, run_path(prepared, label), reference_of(prepared, label))


