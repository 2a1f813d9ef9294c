"""equiv_bench: a MuJoCo testbench for the dynamic equivalence of controlled manipulators.

Data flows one way, through sub-packages named for the stages: :mod:`similitude` (system
files, pi groups, design, scale factors) -> :mod:`models` (MJCF generators) and :mod:`mjcf`
(scaling any MJCF) -> :mod:`control` (controllers) -> :mod:`experiment` (simulation and
comparison) -> :mod:`output` (report, plots, video) and :mod:`tolerances` (many runs).

The public API is exported here (``docs/api.md`` is the worked example)::

    import equiv_bench as eb
    moon = eb.load_system("experiments/systems/rigid_arm_moon.yaml")
    earth = eb.design(moon, {"g": "9.81 m/s^2", "m1": "1.27 kg", "J1xx": "0.72 kg*cm^2"}, name="earth_arm").system2
    result = eb.run("experiments/rigid_arm_sliding_mode.yaml")
    eb.assert_equivalent(result)

The names are imported on first use (PEP 562), so ``import equiv_bench`` (and the command
line, which imports it) costs nothing until one is asked for.
"""

# ruff: noqa: F401  (the TYPE_CHECKING imports below re-export the lazy names for type checkers)
from __future__ import annotations

import importlib
import os
from typing import TYPE_CHECKING, Any

# One BLAS thread unless the user asks for more: the testbench's matrices are small (a 7-joint arm's
# regressor reduces to 100 x 100), where OpenBLAS's threads gain nothing, and beside MuJoCo's own thread
# pools (mujoco.rollout, mujoco.batch) or other work on a 2-core machine they spin: an SVD of 196 x 98
# took 492 ms with its default threads on a loaded machine, 10 ms with one (docs/benchmarks.md).
for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

__version__ = "0.1.0"

#: Exported name -> the module that defines it.
_EXPORTS: dict[str, str] = {
    # systems, pi groups, designs, scale factors
    "System": "equiv_bench.similitude.system",
    "load_system": "equiv_bench.similitude.system",
    "system_from_dict": "equiv_bench.similitude.system",
    "make_system": "equiv_bench.api",
    "Design": "equiv_bench.similitude.design",
    "load_design": "equiv_bench.similitude.design",
    "design": "equiv_bench.api",
    "pi_groups": "equiv_bench.similitude.pi_groups",
    "PiGroup": "equiv_bench.similitude.pi_groups",
    "ScaleFactors": "equiv_bench.similitude.scaling",
    "audit_controllers": "equiv_bench.similitude.scaling",
    "parse_quantity": "equiv_bench.similitude.units",
    "Quantity": "equiv_bench.similitude.units",
    "Dimension": "equiv_bench.similitude.units",
    # experiments and results
    "Experiment": "equiv_bench.experiment.files",
    "load_experiment": "equiv_bench.experiment.files",
    "experiment_from_dict": "equiv_bench.experiment.files",
    "make_experiment": "equiv_bench.api",
    "run": "equiv_bench.api",
    "Result": "equiv_bench.api",
    "assert_equivalent": "equiv_bench.api",
    "assert_not_equivalent": "equiv_bench.api",
    "Controller": "equiv_bench.control.base",
    # many runs, any MJCF, environments, examples
    "sweep": "equiv_bench.api",
    "Sweep": "equiv_bench.api",
    "scale_mjcf": "equiv_bench.api",
    "check_mjcf": "equiv_bench.api",
    "load_environment": "equiv_bench.envs",
    "ScaledEnvironment": "equiv_bench.envs",
    "paired_environments": "equiv_bench.envs",
    "write_examples": "equiv_bench.examples",
    # errors
    "EquivBenchError": "equiv_bench.errors",
    "InputError": "equiv_bench.errors",
    "SimulationError": "equiv_bench.errors",
    "OutputExistsError": "equiv_bench.errors",
    "OutputError": "equiv_bench.errors",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'equiv_bench' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups are plain attribute reads
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})


if TYPE_CHECKING:  # for type checkers and editors: the same names, imported eagerly
    from equiv_bench.api import (
        Result,
        Sweep,
        assert_equivalent,
        assert_not_equivalent,
        check_mjcf,
        design,
        make_experiment,
        make_system,
        run,
        scale_mjcf,
        sweep,
    )
    from equiv_bench.control.base import Controller
    from equiv_bench.envs import ScaledEnvironment, load_environment, paired_environments
    from equiv_bench.errors import EquivBenchError, InputError, OutputError, OutputExistsError, SimulationError
    from equiv_bench.examples import write_examples
    from equiv_bench.experiment.files import Experiment, experiment_from_dict, load_experiment
    from equiv_bench.similitude.design import Design, load_design
    from equiv_bench.similitude.pi_groups import PiGroup, pi_groups
    from equiv_bench.similitude.scaling import ScaleFactors, audit_controllers
    from equiv_bench.similitude.system import System, load_system, system_from_dict
    from equiv_bench.similitude.units import Dimension, Quantity, parse_quantity
