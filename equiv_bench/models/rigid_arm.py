"""Rigid n-link arm (the paper's two-link elbow of Fig. 2) as an MjSpec.

Geometry, in each link's frame: the link runs along +x from joint i to joint i+1 (length
``l_i``); joint axes are horizontal, along -y, so gravity (-z) acts in the plane of motion and
a positive angle raises the link; ``q = 0`` holds every link horizontal.

Physics, exactly as the system file says (nothing is recomputed from a geometry):

- link i: mass ``m_i`` at ``(lc_i, 0, 0)`` with principal inertias ``(J_i^xx, J_i^yy, J_i^zz)``
  about its COM, x along the link, y the joint axis;
- joint j: hinge with armature ``I_j^h`` (rotor inertia) and damping ``c_vj`` (Eq. 18), and
  ``frictionloss`` ``f_cj`` (Coulomb friction) when the file gives it; its mass ``M_j`` is a
  point-mass body at the joint, carried by the link before it;
- a payload, when the file gives ``mp``: a body ``payload`` at the tip of the last link with
  mass ``m_p`` and inertia ``J_p`` about every axis through its centre;
- torque motors ``motor_j`` with gear 1, limited to ``tau_max_j`` if the file gives it.

Visual geoms (cylinders of the link's length and radius, spheres at the joints) have no mass
and never collide. Every size and distance is a multiple of the arm's lengths, so two
equivalent arms give models that differ exactly by the length scale.
"""

from __future__ import annotations

import mujoco

from equiv_bench.models.timestep import DEFAULT_INTEGRATOR, default_timestep
from equiv_bench.similitude.system import System

JOINT_AXIS = (0.0, -1.0, 0.0)
_INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}
_LINK_RGBA = (0.75, 0.75, 0.8, 1.0)
_JOINT_RGBA = (0.85, 0.45, 0.1, 1.0)


def link_radius(system: System, i: int) -> float:
    """Radius of link i: ``r_i`` if given, else that of a solid cylinder, ``sqrt(2 J_i^xx / m_i)``."""
    return system.get(f"r{i}", (2 * system.value(f"J{i}xx") / system.value(f"m{i}")) ** 0.5)


def add_scene(spec: mujoco.MjSpec, reach: float, floor_depth: float, name: str = "scene") -> None:
    """Floor, light and a side camera, all at distances proportional to ``reach``."""
    world = spec.worldbody
    world.add_geom(
        name=f"{name}_floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        pos=(0, 0, -floor_depth),
        size=(3 * reach, 3 * reach, 0.1 * reach),
        rgba=(0.35, 0.35, 0.38, 1),
        contype=0,
        conaffinity=0,
    )
    world.add_light(name=f"{name}_light", pos=(0, -reach, 3 * reach), dir=(0, 0.3, -1), type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    world.add_camera(name="side", pos=(0.0, -3.2 * reach, 0.0), xyaxes=(1, 0, 0, 0, 0, 1))


def rigid_arm_spec(system: System, integrator: str = DEFAULT_INTEGRATOR) -> mujoco.MjSpec:
    """Build the MjSpec of a ``rigid_arm`` system; the timestep is :func:`default_timestep`."""
    if system.kind != "rigid_arm":
        raise ValueError(f"rigid_arm_spec needs a rigid_arm system, got {system.kind!r}")
    n = system.n_links
    spec = mujoco.MjSpec()
    spec.modelname = system.name
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.autolimits = True
    spec.option.gravity = (0.0, 0.0, -system.value("g"))
    spec.option.integrator = _INTEGRATORS[integrator]
    reach = sum(system.value(f"l{i}") for i in range(1, n + 1))
    # MuJoCo's defaults that carry units (a 0.02 s contact time constant, rolling and torsional
    # friction lengths) are tied to 1/Omega and the arm's reach, so they scale too.
    t0 = 1.0 / system.value("Omega")
    spec.default.geom.solref = [0.02 * t0, 1.0]
    spec.default.geom.friction = [1.0, 0.005 * reach, 1e-4 * reach]
    spec.default.joint.solref_limit = [0.02 * t0, 1.0]
    spec.default.joint.solref_friction = [0.02 * t0, 1.0]
    add_scene(spec, reach, floor_depth=1.05 * reach)

    parent = spec.worldbody.add_body(name="base")
    r1 = link_radius(system, 1)
    parent.add_geom(
        name="base_geom",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=(0, 0, -3 * r1),
        size=(3 * r1, 3 * r1, 3 * r1),
        rgba=(0.3, 0.3, 0.3, 1),
        contype=0,
        conaffinity=0,
    )
    joint_pos = (0.0, 0.0, 0.0)
    for i in range(1, n + 1):
        length = system.value(f"l{i}")
        radius = link_radius(system, i)
        # Joint i's mass: a point mass at the joint, carried by the body before it.
        jm = parent.add_body(name=f"joint{i}_mass", pos=joint_pos)
        jm.mass = system.value(f"M{i}")
        jm.ipos = (0.0, 0.0, 0.0)
        jm.inertia = (0.0, 0.0, 0.0)
        jm.explicitinertial = True
        jm.add_geom(
            name=f"joint{i}_geom", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=(1.6 * radius, 0, 0), rgba=_JOINT_RGBA, contype=0, conaffinity=0
        )

        link = parent.add_body(name=f"link{i}", pos=joint_pos)
        link.mass = system.value(f"m{i}")
        link.ipos = (system.get(f"lc{i}", length / 2), 0.0, 0.0)
        link.inertia = (system.value(f"J{i}xx"), system.value(f"J{i}yy"), system.value(f"J{i}zz"))
        link.explicitinertial = True
        joint = link.add_joint(
            name=f"joint{i}",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=JOINT_AXIS,
            armature=system.value(f"Ih{i}"),
            damping=system.get(f"cv{i}", 0.0),
        )
        if system.has(f"fc{i}"):
            joint.frictionloss = system.value(f"fc{i}")
        link.add_geom(
            name=f"link{i}_geom",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            fromto=(0, 0, 0, length, 0, 0),
            size=(radius, 0, 0),
            rgba=_LINK_RGBA,
            contype=0,
            conaffinity=0,
        )
        parent = link
        joint_pos = (length, 0.0, 0.0)
    parent.add_site(name="tip", pos=joint_pos, size=(link_radius(system, n), 0, 0))
    if system.has("mp"):
        add_payload(parent, joint_pos, system.value("mp"), system.get("Jp", 0.0), link_radius(system, n))

    for j in range(1, n + 1):
        act = spec.add_actuator(name=f"motor{j}", target=f"joint{j}", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        act.gear = (1, 0, 0, 0, 0, 0)
        if system.has(f"tau_max{j}"):
            limit = system.value(f"tau_max{j}")
            act.ctrllimited = True
            act.ctrlrange = (-limit, limit)
        else:
            act.ctrllimited = False

    spec.add_text(name="equiv_kind", data=system.kind)
    spec.add_text(name="equiv_name", data=system.name)
    spec.add_numeric(name="equiv_Omega", data=[system.value("Omega")])
    set_default_timestep(spec, system.value("Omega"), integrator)
    return spec


def add_payload(link: mujoco.MjsBody, pos: tuple[float, float, float], mass: float, inertia: float, radius: float) -> None:
    """The payload: a body at the tip with ``mass`` and ``inertia`` about every axis through its centre."""
    body = link.add_body(name="payload", pos=pos)
    body.mass = mass
    body.ipos = (0.0, 0.0, 0.0)
    body.inertia = (inertia, inertia, inertia)
    body.explicitinertial = True
    body.add_geom(name="payload_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=(2 * radius,) * 3, rgba=_JOINT_RGBA, contype=0, conaffinity=0)


def set_default_timestep(spec: mujoco.MjSpec, Omega: float, integrator: str) -> None:
    """Compile, find the fastest natural frequency, and set :func:`default_timestep`."""
    from equiv_bench.models.modes import natural_frequencies

    omega_max = float(natural_frequencies(spec.compile()).max(initial=0.0))
    spec.option.timestep = default_timestep(omega_max, Omega, integrator)
