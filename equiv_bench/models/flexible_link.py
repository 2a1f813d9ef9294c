"""The flexible link (Sec. IV, Tables 4 and 6) as a MuJoCo hinge chain, built with ``MjSpec``.

Layout, at rest (the link lies along +x, horizontal; ``dl = l / N``; each segment's joints sit a
fraction ``f`` along it: ``f = 1/2`` for ``discretisation: uniform``, 0.36 for ``modal``)::

    joint1 (z) + joint2 (-y)           bend{k}_z, bend{k}_y [, twist{k}] at x_k = (k - 1 + f) dl
    hub ======|=========|=========|= ... =|=========|====  tip site at x = l
        stub   seg1      seg2              seg{N-1}  seg{N}
        f dl    dl        dl                 dl     (1 - f) dl

- The hub has two actuated hinges at the origin: ``joint1`` about +z (horizontal motion) and
  ``joint2`` about -y (a positive angle raises the link). Its rotor inertias ``Ih1`` and ``Ih2``
  are the joints' ``armature``; the hub has no other mass.
- The link is cut into ``N`` segments of length ``dl``; the flexibility of each segment is lumped
  into a pair of bending hinges: ``bend{k}_z`` (horizontal plane, stiffness ``c_k E Ix / dl``) and
  ``bend{k}_y`` (vertical plane, ``c'_k E Iy / dl``), plus ``twist{k}`` about x (``c''_k G Jt / dl``)
  when the file gives ``G`` and ``Jt``. The rigid bodies between hinges are therefore a stub fixed
  to the hub, ``N - 1`` full segments and the rest of the last segment at the tip.
- ``discretisation: uniform``: the hinges at the segment midpoints and ``c_k = 1`` (the beam's own
  stiffness): the static compliance is the midpoint rule of ``int (l - x)^2 / EI dx`` and the
  first-frequency error falls as ``1 / N^2`` (docs/flexible_link.md). ``discretisation: modal``: the
  factors ``c_k`` fitted per plane (:mod:`equiv_bench.models.modal_fit`) so that the first three
  flexible modes are the hub-beam's (Eq. 4-5) for the plane's hub ratio ``Ih / (rho l^3)`` and the
  static tip deflection is the cantilever's ``F l^3 / (3 E I)``; torsion likewise against the
  clamped-free shaft's first mode; the joints 0.36 along each segment. The factors are functions
  of pi groups (the hub ratio, the section's rotary-inertia ratio ``I / (A l^2)``) and ``N`` only.
- Full segments with the hinges at their ends (``layout="clamp"``, uniform only) are second order
  too when the clamp spring is ``2 E I / dl``; ``layout="clamp-naive"`` has the ``E I / dl`` clamp
  spring that docs/mujoco_notes.md warns about (first order). Both are kept for the convergence
  study only.
- Each rigid piece of length ``L`` has mass ``rho L`` at its centre and the inertia of a thin
  rod plus the section's rotary inertia: ``(j_x L, rho L^3/12 + j_y L, rho L^3/12 + j_z L)``
  with ``j_z = rho_v Ix``, ``j_y = rho_v Iy``, ``j_x = rho_v (Ix + Iy)`` (``rho_v = rho / A``).
- Kelvin-Voigt structural damping ``sigma = E eps + eta eps_dot`` gives each bending hinge the
  damping ``c_k eta I / dl`` (the same factor as its stiffness); the torsion hinges get
  ``c''_k eta (G / E) Jt / dl`` (the same retardation time ``eta / E``).

Everything in the model, visual elements included, is derived from the parameters (lengths from
``l`` and the section, times from ``1 / Omega``), so two dynamically equivalent systems give
models whose compiled fields differ exactly by the scale factors.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

from equiv_bench.models.hub_beam import HubBeam, inertia_ratio, torsion_frequencies
from equiv_bench.models.modal_fit import MODAL_HINGE_FRACTION, UNIFORM_HINGE_FRACTION, bending_fit, torsion_fit
from equiv_bench.models.modes import natural_frequencies, stiffness_and_mass
from equiv_bench.models.timestep import DEFAULT_INTEGRATOR, default_timestep
from equiv_bench.similitude.parameters import DEFAULT_SEGMENTS, DISCRETISATIONS, FLEXIBLE_LINK_CUSTOM_FIELDS, OPTION_DEFAULTS
from equiv_bench.similitude.system import System
from equiv_bench.similitude.units import Dimension

#: Hinge layouts of ``discretisation: uniform`` (``midpoint`` the model; the clamp layouts for the
#: convergence study only). ``discretisation: modal`` has its own (``modal``).
LAYOUTS: tuple[str, ...] = ("midpoint", "clamp", "clamp-naive")

#: Joint-name patterns of the dofs of each decoupled plane of motion (at rest).
PLANES: dict[str, re.Pattern[str]] = {
    "horizontal": re.compile(r"^(joint1|bend\d+_z)$"),
    "vertical": re.compile(r"^(joint2|bend\d+_y)$"),
    "torsion": re.compile(r"^twist\d+$"),
}

#: Numeric ``<custom>`` fields that let a model file alone give the analytic frequencies.
NUMERIC_FIELDS: tuple[str, ...] = ("l", "rho", "E", "Ix", "Iy", "Ih1", "Ih2", "jx", "eta", "segments")
#: Dimension of every numeric ``<custom>`` field ``equiv_<key>`` a flexible-link model may have
#: (defined with the parameters, where the MJCF transform reads it too).
NUMERIC_DIMENSIONS: dict[str, Dimension] = FLEXIBLE_LINK_CUSTOM_FIELDS

_Z = (0.0, 0.0, 1.0)
_UP = (0.0, -1.0, 0.0)  # rotation about -y takes +x towards +z: a positive angle raises the link
_X = (1.0, 0.0, 0.0)
_LINK_RGBA = (0.75, 0.75, 0.8, 1.0)
_HUB_RGBA = (0.3, 0.3, 0.35, 1.0)


def section_area(values: Mapping[str, float]) -> float:
    """Cross-section area: ``A``, ``d^2``, or (linear density only) the rectangle with these ``Ix, Iy``.

    A ``b x h`` rectangle has ``Ix Iy = A^4 / 144``, so ``A = sqrt(12) (Ix Iy)^(1/4)``; it only
    sets the section's rotary inertia (a ``(d/l)^2`` effect) and the size of the visual boxes.
    """
    if "A" in values:
        return values["A"]
    if "d" in values:
        return values["d"] ** 2
    return math.sqrt(12.0) * (values["Ix"] * values["Iy"]) ** 0.25


@dataclass(frozen=True)
class _Link:
    """The SI values the generator needs, read once from the system."""

    length: float
    rho: float
    E: float
    Ix: float
    Iy: float
    Ih1: float
    Ih2: float
    g: float
    Omega: float
    area: float
    eta: float
    GJt: float | None
    tau_max: tuple[float | None, float | None]

    @property
    def rho_v(self) -> float:
        return self.rho / self.area

    @property
    def side(self) -> float:
        return math.sqrt(self.area)

    @property
    def jx(self) -> float:
        """Polar mass moment of inertia per unit length, ``rho_v (Ix + Iy)``."""
        return self.rho_v * (self.Ix + self.Iy)

    def piece_inertia(self, L: float) -> tuple[float, float, float]:
        rod = self.rho * L**3 / 12.0
        return (self.jx * L, rod + self.rho_v * self.Iy * L, rod + self.rho_v * self.Ix * L)


def _read(system: System) -> _Link:
    if system.kind != "flexible_link":
        raise ValueError(f"flexible_link_spec needs a flexible_link system, not {system.kind!r}")
    values = system.values()
    has_torsion = "G" in values and "Jt" in values
    return _Link(
        length=system.value("l"),
        rho=system.value("rho"),
        E=system.value("E"),
        Ix=system.value("Ix"),
        Iy=system.value("Iy"),
        Ih1=system.value("Ih1"),
        Ih2=system.value("Ih2"),
        g=system.value("g"),
        Omega=system.value("Omega"),
        area=section_area(values),
        eta=system.get("eta", 0.0),
        GJt=values["G"] * values["Jt"] if has_torsion else None,
        tau_max=(values.get("tau_max1"), values.get("tau_max2")),
    )


def flexible_link_spec(
    system: System,
    segments: int | None = None,
    *,
    discretisation: str | None = None,
    layout: str = "midpoint",
    hinge_fraction: float | None = None,
) -> mujoco.MjSpec:
    """The MjSpec of a flexible link: hub, ``segments`` bending segments, tip site, motors.

    ``segments`` and ``discretisation`` default to the system's options (``modal`` or
    ``uniform``). ``layout`` is for ``uniform`` only: ``"midpoint"`` (the model; second order) or,
    for convergence studies, ``"clamp"`` / ``"clamp-naive"`` (full segments, hinges at their
    ends, clamp spring ``2 E I / dl`` or ``E I / dl``); ``hinge_fraction`` moves the modal
    layout's joints (default :data:`~equiv_bench.models.modal_fit.MODAL_HINGE_FRACTION`), for
    studies of it only. The timestep is :func:`~equiv_bench.models.timestep.default_timestep` of
    the compiled model's fastest mode.
    """
    disc = str(system.options.get("discretisation", OPTION_DEFAULTS["flexible_link"]["discretisation"]) if discretisation is None else discretisation)
    n = int(system.options.get("segments", DEFAULT_SEGMENTS.get(disc, 1)) if segments is None else segments)
    if n < 1:
        raise ValueError(f"segments must be >= 1, got {n}")
    if disc not in DISCRETISATIONS:
        raise ValueError(f"discretisation must be one of {DISCRETISATIONS}, got {disc!r}")
    if layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {LAYOUTS}, got {layout!r}")
    if disc == "modal" and layout != "midpoint":
        raise ValueError(f"layout {layout!r} is a uniform layout (discretisation: uniform)")
    if hinge_fraction is not None and (disc != "modal" or not 0.0 < hinge_fraction < 1.0):
        raise ValueError(f"hinge_fraction is for the modal layout, strictly between 0 and 1, got {hinge_fraction!r}")
    p = _read(system)
    ln, dl, s = p.length, p.length / n, p.side
    t0 = 1.0 / p.Omega  # the system's unit of time

    spec = mujoco.MjSpec()
    spec.modelname = system.name
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.gravity = [0.0, 0.0, -p.g]
    spec.option.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{DEFAULT_INTEGRATOR.upper()}")
    spec.option.timestep = 1e-3 * t0  # replaced below, once the fastest mode is known
    spec.stat.extent = 2.0 * ln
    spec.stat.center = [0.5 * ln, 0.0, 0.0]

    # Defaults: nothing collides, and every constant with a unit is tied to l or 1/Omega.
    dg = spec.default.geom
    dg.contype = 0
    dg.conaffinity = 0
    dg.solref = [0.02 * t0, 1.0]
    dg.friction = [1.0, 0.005 * ln, 1e-4 * ln]
    dj = spec.default.joint
    dj.solref_limit = [0.02 * t0, 1.0]
    dj.solref_friction = [0.02 * t0, 1.0]
    spec.default.site.size = [0.5 * s, 0.5 * s, 0.5 * s]

    world = spec.worldbody
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        pos=[0.5 * ln, 0.0, -0.9 * ln],
        size=[2.0 * ln, 2.0 * ln, 0.1 * ln],
        rgba=[0.85, 0.85, 0.8, 1.0],
    )
    world.add_light(
        name="light",
        pos=[0.5 * ln, -1.0 * ln, 2.0 * ln],
        dir=[0.0, 0.5, -1.0],
        range=10.0 * ln,
        bulbradius=0.02 * ln,
        castshadow=False,
    )
    # Looking along +y from 2.4 l, 0.25 l above the hub: at 45 degrees fovy the view spans
    # about -0.75 l .. 1.25 l vertically, so a 1 rad raise of the link stays in frame, and the
    # floor (at -0.9 l) shows at the bottom.
    world.add_camera(name="side", pos=[0.5 * ln, -2.4 * ln, 0.25 * ln], xyaxes=[1.0, 0.0, 0.0, 0.0, 0.0, 1.0], ipd=0.068 * ln)

    hub = world.add_body(name="hub", pos=[0.0, 0.0, 0.0])
    hub.add_joint(name="joint1", type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(_Z), armature=p.Ih1)
    hub.add_joint(name="joint2", type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(_UP), armature=p.Ih2)
    hub.add_geom(
        name="hub_geom",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[2.0 * s, 1.5 * s, 0.0],
        rgba=list(_HUB_RGBA),
    )

    # Stiffness factors of each joint (units of the uniform E I / dl, G Jt / dl), per plane.
    if disc == "modal":
        fraction = MODAL_HINGE_FRACTION if hinge_fraction is None else float(hinge_fraction)
        cz = bending_fit(inertia_ratio(p.Ih1, p.rho, ln), p.Ix / (p.area * ln**2), n, fraction).factors
        cy = bending_fit(inertia_ratio(p.Ih2, p.rho, ln), p.Iy / (p.area * ln**2), n, fraction).factors
        ct = torsion_fit(n, fraction).factors if p.GJt is not None else (1.0,) * n
    else:
        cz = cy = ct = (1.0,) * n
        fraction = UNIFORM_HINGE_FRACTION

    def add_hinges(body: mujoco.MjsBody, k: int, c: float = 1.0) -> None:
        hinge = mujoco.mjtJoint.mjJNT_HINGE
        z, y, t = c * cz[k - 1], c * cy[k - 1], c * ct[k - 1]
        body.add_joint(name=f"bend{k}_z", type=hinge, axis=list(_Z), stiffness=z * p.E * p.Ix / dl, damping=z * p.eta * p.Ix / dl)
        body.add_joint(name=f"bend{k}_y", type=hinge, axis=list(_UP), stiffness=y * p.E * p.Iy / dl, damping=y * p.eta * p.Iy / dl)
        if p.GJt is not None:
            body.add_joint(name=f"twist{k}", type=hinge, axis=list(_X), stiffness=t * p.GJt / dl, damping=t * p.eta * p.GJt / (p.E * dl))

    def add_piece(body: mujoco.MjsBody, name: str, L: float) -> None:
        _set_piece(body, p, L)
        box = mujoco.mjtGeom.mjGEOM_BOX
        body.add_geom(name=name, type=box, pos=[0.5 * L, 0, 0], size=[0.5 * L, 0.5 * s, 0.5 * s], rgba=list(_LINK_RGBA))

    if layout == "midpoint":
        # The stub (the first segment up to its hinge) is fixed to the hub; hinges a fraction along each segment.
        add_piece(hub, "seg0_geom", fraction * dl)
        first, offsets = 1, [fraction * dl] + [dl] * (n - 1)
        lengths = [dl] * (n - 1) + [(1.0 - fraction) * dl]
    else:
        # Full segments with hinges at their ends. The clamp hinges sit with the hub joints in the
        # hub body, which carries segment 1 (a massless hub body would not compile).
        add_hinges(hub, 1, 2.0 if layout == "clamp" else 1.0)
        add_piece(hub, "seg1_geom", dl)
        first, offsets, lengths = 2, [0.0] + [dl] * (n - 1), [dl] * n

    parent = hub
    for k in range(first, n + 1):
        body = parent.add_body(name=f"seg{k}", pos=[offsets[k - 1], 0.0, 0.0])
        add_hinges(body, k)
        add_piece(body, f"seg{k}_geom", lengths[k - 1])
        parent = body
    parent.add_site(name="tip", pos=[lengths[-1], 0.0, 0.0], rgba=[0.9, 0.2, 0.2, 1.0])

    for j, joint in enumerate(("joint1", "joint2"), start=1):
        act = spec.add_actuator(name=f"motor{j}", target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        act.gear = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        tau = p.tau_max[j - 1]
        if tau is not None:
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.ctrlrange = [-tau, tau]
        else:
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE

    spec.add_text(name="equiv_kind", data=system.kind)
    spec.add_text(name="equiv_name", data=system.name)
    spec.add_text(name="equiv_discretisation", data=disc)
    spec.add_text(name="equiv_layout", data="modal" if disc == "modal" else layout)
    spec.add_numeric(name="equiv_Omega", data=[p.Omega], size=1)
    numeric = {"l": p.length, "rho": p.rho, "E": p.E, "Ix": p.Ix, "Iy": p.Iy, "Ih1": p.Ih1, "Ih2": p.Ih2, "jx": p.jx, "eta": p.eta}
    numeric["segments"] = float(n)
    for key in NUMERIC_FIELDS:
        spec.add_numeric(name=f"equiv_{key}", data=[numeric[key]], size=1)
    if p.GJt is not None:
        spec.add_numeric(name="equiv_GJt", data=[p.GJt], size=1)

    omega_max = float(natural_frequencies(spec.compile()).max(initial=0.0))
    spec.option.timestep = default_timestep(omega_max, p.Omega, DEFAULT_INTEGRATOR)
    return spec


def _set_piece(body: mujoco.MjsBody, p: _Link, L: float) -> None:
    """Explicit inertial of a rigid piece ``[0, L]`` along the body's x axis (``ipos`` always set)."""
    body.explicitinertial = True
    body.ipos = [0.5 * L, 0.0, 0.0]
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    body.mass = p.rho * L
    body.inertia = list(p.piece_inertia(L)) if L > 0 else [0.0, 0.0, 0.0]


# ------------------------------------------------------------------ model side
def custom_numeric(model: mujoco.MjModel, name: str) -> float | None:
    """A scalar ``<custom><numeric>`` field of a compiled model, or ``None``."""
    idx = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if idx < 0:
        return None
    return float(model.numeric_data[model.numeric_adr[idx]])


def custom_text(model: mujoco.MjModel, name: str) -> str | None:
    """A ``<custom><text>`` field of a compiled model, or ``None``."""
    idx = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, name)
    if idx < 0:
        return None
    adr, size = model.text_adr[idx], model.text_size[idx]
    return bytes(model.text_data[adr : adr + size]).split(b"\0", 1)[0].decode()


def is_flexible_link(model: mujoco.MjModel) -> bool:
    return custom_text(model, "equiv_kind") == "flexible_link"


def hub_beams_from_model(model: mujoco.MjModel) -> dict[str, HubBeam]:
    """The analytic hub-beam of each bending plane, from a flexible-link model's ``<custom>`` fields."""
    f = {k: custom_numeric(model, f"equiv_{k}") for k in NUMERIC_FIELDS}
    missing = [k for k, v in f.items() if v is None and k in ("l", "rho", "E", "Ix", "Iy", "Ih1", "Ih2")]
    if missing:
        raise ValueError(f"model lacks the custom fields {', '.join('equiv_' + k for k in missing)}")
    return {
        "horizontal": HubBeam(E=f["E"], I_area=f["Ix"], rho=f["rho"], length=f["l"], Ih=f["Ih1"]),  # type: ignore[arg-type]
        "vertical": HubBeam(E=f["E"], I_area=f["Iy"], rho=f["rho"], length=f["l"], Ih=f["Ih2"]),  # type: ignore[arg-type]
    }


def analytic_torsion(model: mujoco.MjModel, count: int) -> np.ndarray | None:
    """Clamped-free shaft frequencies of the link's torsion, when the model has torsion."""
    GJt, jx, length = (custom_numeric(model, f"equiv_{k}") for k in ("GJt", "jx", "l"))
    if GJt is None or jx is None or length is None:
        return None
    return torsion_frequencies(GJt, jx, length, count)


def plane_dofs(model: mujoco.MjModel) -> dict[str, list[int]]:
    """Dof indices of each plane's joints (horizontal: joint1 + bend*_z; vertical; torsion)."""
    out: dict[str, list[int]] = {}
    for plane, pattern in PLANES.items():
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or "" for j in range(model.njnt)]
        dofs = [int(model.jnt_dofadr[j]) for j, name in enumerate(names) if pattern.match(name)]
        if dofs:
            out[plane] = dofs
    return out


def plane_modes(model: mujoco.MjModel, rtol: float = 1e-8) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each plane's natural frequencies (rad/s, ascending, rigid modes 0) and ``M``-normalised mode vectors (columns).

    At rest the horizontal bending, vertical bending and torsion dofs decouple, so each
    plane's modes are those of ``K`` and ``M`` restricted to its dofs (:func:`plane_dofs`, in that
    order). Raises ``ValueError`` if the planes do not cover every dof or are coupled (above
    ``rtol`` of the largest entry).
    """
    import scipy.linalg

    groups = plane_dofs(model)
    K, M = stiffness_and_mass(model)
    covered = sorted(i for dofs in groups.values() for i in dofs)
    if covered != list(range(model.nv)):
        raise ValueError("the joints are not those of a flexible link (joint1, joint2, bend*_z, bend*_y, twist*)")
    mask = np.zeros((model.nv, model.nv), dtype=bool)
    for dofs in groups.values():
        mask[np.ix_(dofs, dofs)] = True
    for name, X in (("stiffness", K), ("mass", M)):
        if np.abs(X[~mask]).max(initial=0.0) > rtol * np.abs(X).max():
            raise ValueError(f"the planes are coupled through the {name} matrix: not a flexible link at rest")
    out = {}
    for plane, dofs in groups.items():
        lam, vectors = scipy.linalg.eigh(K[np.ix_(dofs, dofs)], M[np.ix_(dofs, dofs)])
        scale = max(float(np.max(np.abs(lam))), 1e-300)
        lam[np.abs(lam) < 1e-9 * scale] = 0.0
        out[plane] = (np.sqrt(np.clip(lam, 0.0, None)), vectors)
    return out


def plane_frequencies(model: mujoco.MjModel, rtol: float = 1e-8) -> dict[str, np.ndarray]:
    """Natural frequencies (rad/s, ascending, rigid modes 0) of each plane of a flexible link (:func:`plane_modes`)."""
    return {plane: omegas for plane, (omegas, _) in plane_modes(model, rtol).items()}
