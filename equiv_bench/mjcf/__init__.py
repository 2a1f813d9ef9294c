"""Scaling any MJCF model by the similitude transform, and checking that both models move alike.

``dimensions`` (what each MuJoCo quantity is in M, L, T; the three scale choices),
``elements`` (the per-element rules), ``transform`` (a whole spec or file in, scaled out) and
``check`` (both models simulated from the same nondimensional state).
"""

from equiv_bench.mjcf.check import CheckResult, check_scaled, factors_between, random_controls, read_scale_fields
from equiv_bench.mjcf.dimensions import SCALE_FIELDS, ActuatorUnits, model_factors, parse_gravity, resolve_factors
from equiv_bench.mjcf.transform import (
    ScaleReport,
    load_spec,
    model_gravity,
    parse_numeric_dimensions,
    scale_file,
    scale_spec,
    scaled_xml,
    spec_actuator_units,
)

__all__ = [
    "SCALE_FIELDS",
    "ActuatorUnits",
    "CheckResult",
    "ScaleReport",
    "check_scaled",
    "factors_between",
    "load_spec",
    "model_factors",
    "model_gravity",
    "parse_gravity",
    "parse_numeric_dimensions",
    "random_controls",
    "read_scale_fields",
    "resolve_factors",
    "scale_file",
    "scale_spec",
    "scaled_xml",
    "spec_actuator_units",
]
