"""An experiment's prototype side simulated as built: its plant, its controller's timing, its sensors.

The experiment's controller (its gains on that side, its design model: the *nominal* system, as
``run`` builds it) runs in :class:`~equiv_bench.identify.timing.Timed`, at the experiment's own
sample period (``controller.period``, else every step of the experiment's timestep), with the
given transport delay and sensors, on the as-built plant's own MJCF. ``substeps`` physics steps
per experiment step (a finer "reality" for synthetic logs; 1 for models of the prototype).

What it returns is nondimensionalised by the *nominal* system's references, as ``run`` does, with
the torque channel the *commanded* torque (what a log records), not the delayed applied one.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from equiv_bench.experiment.compare import nondimensionalize
from equiv_bench.experiment.runner import Prepared, make_controller, plant_model
from equiv_bench.experiment.simulate import Trajectory, simulate
from equiv_bench.identify.timing import Timed, Timing
from equiv_bench.models import build_xml
from equiv_bench.similitude.system import System


@dataclass
class PrototypeRun:
    trajectory: Trajectory  #: true states on the experiment's log grid; ``u`` is the commanded torque
    controller: Timed  #: holds what the prototype's sensors and controller recorded
    nondimensional: dict[str, np.ndarray]


def controller_period(prepared: Prepared, label: str) -> float:
    """The experiment's sample period on ``label`` (s): ``controller.period``, or one step."""
    side = prepared.sides[label]
    return side.sample_steps * side.timestep


def run_prototype(
    prepared: Prepared,
    plant: System | str,
    timing: Timing,
    *,
    label: str = "system2",
    substeps: int = 1,
    rng: np.random.Generator | None = None,
    every_step: bool = False,
) -> PrototypeRun:
    """Simulate ``label`` of the experiment with ``plant`` as built (a system, or the side's plant MJCF
    with the as-built values in place) and ``timing`` (module docstring). ``every_step``: the
    trajectory at every physics step (a data logger samples it anywhere), else on the experiment's grid."""
    side = prepared.sides[label]
    if isinstance(plant, str):
        built = replace(side, xml=plant, compensate=False)
    else:
        built = replace(side, plant=plant, xml=build_xml(plant), compensate=False)
    model = plant_model(built)
    h = side.timestep / substeps
    model.opt.timestep = h
    period = timing.period if timing.period is not None else controller_period(prepared, label)
    timed = Timed(make_controller(prepared, built), replace(timing, period=period), h, rng)
    ref = prepared.reference
    Omega = side.Omega
    traj = simulate(
        model,
        timed,
        lambda t: ref.target(t, Omega),
        ref.start,
        side.duration,
        sample_steps=1,
        log_stride=1 if every_step else side.log_stride * substeps,
        where=f"{prepared.experiment.source}: {label} as built ({plant.name if isinstance(plant, System) else side.name})",
    )
    traj = replace(traj, u=traj.extra["command"])
    return PrototypeRun(traj, timed, nondimensionalize(traj, side.refs))
