"""MJCF generators: a system file becomes a MuJoCo model, built with ``mujoco.MjSpec``.

Conventions shared by every generated model (the runner relies on them):

- actuated joints are named ``joint1 .. jointn`` and driven by torque motors
  ``motor1 .. motorn`` (gear 1, so ``ctrl`` is the joint torque in N m);
- gravity points along -z with the file's ``g``; the default timestep comes from
  :func:`equiv_bench.models.timestep.default_timestep`;
- the system's kind, name and Omega are stored as MJCF ``<custom>`` fields
  ``equiv_kind``, ``equiv_name`` (text) and ``equiv_Omega`` (numeric), so a model file
  alone says which time scale it runs on.
"""

from __future__ import annotations

import math
import re

import mujoco

from equiv_bench.errors import InputError
from equiv_bench.similitude.system import System


def build_spec(system: System) -> mujoco.MjSpec:
    """The MjSpec of a system, by kind; a model MuJoCo refuses or that overflows is an :class:`InputError`."""
    if system.kind == "rigid_arm":
        from equiv_bench.models.rigid_arm import rigid_arm_spec as generator
    elif system.kind == "flexible_link":
        from equiv_bench.models.flexible_link import flexible_link_spec as generator
    else:
        raise ValueError(f"no generator for kind {system.kind!r}")
    try:
        spec = generator(system)
    except ValueError as exc:  # MuJoCo's compiler: "Error: mass and inertia ... Element name 'link2', id 5"
        raise model_error(system, " ".join(str(exc).split())) from None
    if not (math.isfinite(spec.option.timestep) and spec.option.timestep > 0):
        raise model_error(system, f"its stable time step is {spec.option.timestep!r}")
    return spec


def model_error(system: System, why: str) -> InputError:
    """The error for a system whose model MuJoCo cannot compile or run, naming the parameters of the element MuJoCo names."""
    match = re.search(r"Element name '([A-Za-z_]*?)(\d+)", why)
    suspects = [n for n in system.parameters if match and re.fullmatch(rf"[A-Za-z_]+{match.group(2)}[a-z]*", n)] if match else []
    if not suspects:  # the most extreme values, where MuJoCo names nothing of ours
        suspects = sorted(system.parameters, key=lambda n: -abs(math.log10(abs(system.parameters[n].value) or 1.0)))[:3]
    return InputError(
        system.source,
        "parameters",
        ", ".join(f"{n}: {system.parameters[n].text}" for n in suspects),
        f"values MuJoCo can compile and simulate (MuJoCo: {why})",
    )


def build_model(system: System) -> mujoco.MjModel:
    """Compile a system's model."""
    return build_spec(system).compile()


def to_xml(spec: mujoco.MjSpec) -> str:
    """MJCF text with full float precision (``savecompiled`` off, docs/mujoco_notes.md)."""
    spec.compiler.savecompiled = False
    return spec.to_xml()


def build_xml(system: System) -> str:
    """The MJCF text of a system's model."""
    return to_xml(build_spec(system))
