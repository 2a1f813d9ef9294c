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

import mujoco

from equiv_bench.similitude.system import System


def build_spec(system: System) -> mujoco.MjSpec:
    """The MjSpec of a system, by kind."""
    if system.kind == "rigid_arm":
        from equiv_bench.models.rigid_arm import rigid_arm_spec

        return rigid_arm_spec(system)
    if system.kind == "flexible_link":
        from equiv_bench.models.flexible_link import flexible_link_spec

        return flexible_link_spec(system)
    raise ValueError(f"no generator for kind {system.kind!r}")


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
