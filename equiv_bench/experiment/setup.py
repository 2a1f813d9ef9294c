"""What a run of one experiment needs, resolved before any simulation: each system's setup
(:class:`SideSetup`), the whole experiment's (:class:`Prepared`), and how a side's plant model and
controller are made from it (:func:`plant_model`, :func:`make_controller`).

The runner (:mod:`~equiv_bench.experiment.runner`) fills these in and simulates; the verdict
(:mod:`~equiv_bench.experiment.verdict`) reads them to diagnose a difference. Both import this
module, which imports neither, so data flows one way.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from equiv_bench.control import Controller
from equiv_bench.control.compensation import Compensated
from equiv_bench.control.joints import JointMap
from equiv_bench.experiment.compare import References
from equiv_bench.experiment.files import Experiment
from equiv_bench.experiment.reference import JointReference
from equiv_bench.experiment.sources import FieldMismatch, ModelSide
from equiv_bench.similitude.scaling import ScaleFactors
from equiv_bench.similitude.system import System


@dataclass
class SideSetup:
    """One system of an experiment, ready to simulate.

    A system-file side has ``nominal`` and ``plant`` systems; an MJCF side has ``model``
    (:class:`~equiv_bench.experiment.sources.ModelSide`) and no systems.
    """

    label: str
    nominal: System | None
    plant: System | None
    xml: str  #: MJCF of the as-built plant
    design_xml: str  #: MJCF of the nominal system (the controller's design model)
    gains: dict[str, np.ndarray]
    duration: float  #: s
    timestep: float  #: s
    sample_steps: int
    log_stride: int
    integrator: str = "model"  #: as in ``simulation.integrator``
    compensate: bool = False  #: wrap the controller in Eq. 25 (plant differs from nominal)
    model: ModelSide | None = None  #: an MJCF system (instead of ``nominal``/``plant``)
    solver_tolerance: float | None = None  #: ``simulation.solver_tolerance`` (``None``: the model's own)
    solver_iterations: int | None = None  #: ``simulation.solver_iterations`` (``None``: the model's own)

    @property
    def name(self) -> str:
        """The as-built system's name."""
        return self.plant.name if self.plant is not None else self.model.name  # type: ignore[union-attr]

    @property
    def refs(self) -> References:
        """The references that make this system's signals nondimensional."""
        return References.of(self.nominal) if self.nominal is not None else self.model.refs  # type: ignore[union-attr]

    @property
    def Omega(self) -> float:
        return self.refs.Omega

    @property
    def joints(self) -> JointMap:
        return self.model.joints if self.model is not None else JointMap.first(self.nominal.n_joints)  # type: ignore[union-attr]

    @property
    def n_joints(self) -> int:
        return self.joints.n

    @property
    def gravity(self) -> float:
        """|g| of the as-built system, m/s^2."""
        return self.plant.value("g") if self.plant is not None else self.model.gravity  # type: ignore[union-attr]

    @property
    def as_built_differs(self) -> bool:
        return bool(self.model.errors) if self.model is not None else self.plant is not self.nominal


@dataclass
class Prepared:
    experiment: Experiment
    controller_cls: type[Controller]
    scales: ScaleFactors  #: nominal system 1 -> nominal system 2
    reference: JointReference
    sides: dict[str, SideSetup]
    mismatches: list[FieldMismatch] = field(default_factory=list)  #: MJCF systems: fields breaking the common scale


def make_controller(prepared: Prepared, side: SideSetup) -> Controller:
    """The side's controller; wrapped in the compensation of Eq. 25 when the side asks for it."""
    needs_design = prepared.controller_cls.NEEDS_MODEL or side.compensate
    design_model = mujoco.MjModel.from_xml_string(side.design_xml) if needs_design else None
    law = prepared.controller_cls(side.gains, side.n_joints, design_model, joints=side.joints)
    if not side.compensate:
        return law
    return Compensated(law, desired_model=design_model, built_model=mujoco.MjModel.from_xml_string(side.xml))  # type: ignore[arg-type]


_INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "euler_explicit": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
}


def apply_integrator(model: mujoco.MjModel, integrator: str) -> None:
    """Set the integrator; ``euler_explicit`` also integrates joint damping explicitly."""
    if integrator == "model":
        return
    model.opt.integrator = _INTEGRATORS[integrator]
    if integrator == "euler_explicit":
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_EULERDAMP


def apply_solver(model: mujoco.MjModel, side: SideSetup) -> None:
    """The experiment's solver tolerance and iterations (``simulation.solver_*``), where it sets them."""
    if side.solver_tolerance is not None:
        model.opt.tolerance = side.solver_tolerance
    if side.solver_iterations is not None:
        model.opt.iterations = side.solver_iterations


def plant_model(side: SideSetup) -> mujoco.MjModel:
    """The side's own MJCF compiled, with the experiment's step, integrator and solver settings."""
    model = mujoco.MjModel.from_xml_string(side.xml)
    model.opt.timestep = side.timestep
    apply_integrator(model, side.integrator)
    apply_solver(model, side)
    return model
