"""What of MuJoCo's contact and constraint model cannot scale exactly, and where a model sets it.

The transform (:mod:`~equiv_bench.mjcf.transform`) scales every contact parameter that has a
dimension: ``solref`` time constants by ``T`` (or direct stiffness by ``T^-2`` and damping by
``T^-1``), ``solimp`` widths by ``L``, torsional and rolling friction by ``L``, ``margin`` and
``gap`` by ``L``; sliding friction, ``condim``, ``impratio``, ``solmix`` and ``priority`` are
dimensionless. MuJoCo's soft-contact regulariser, ``R = (1 - d) / d * A_ii`` with ``A_ii`` from the
inverse inertia, then scales as the dynamics do (a free body settles alike at any mass). What does
not scale (docs/scaling_models.md, "Contact"):

- the constraint solver's stopping tests: ``tolerance``, ``ls_tolerance`` and ``noslip_tolerance``
  compare a cost in the model's own units, so two scaled models may stop at different iterates
  (agreement to about the tolerance, 1e-8, not to rounding); with ``tolerance = 0`` both run their
  ``iterations`` to the end and agree to rounding;
- MuJoCo's floor on friction coefficients, ``mjMINMU = 1e-5``: a torsional or rolling coefficient
  (a length) that is below it in either model is clamped there, in one model and not the other.

:func:`inexact_settings` lists where a model (and its scaled version) sets one of these while
constraints can act; ``equiv-bench scale`` prints each as a warning.
"""

from __future__ import annotations

import mujoco
import numpy as np

#: MuJoCo's smallest friction coefficient (``mjMINMU``): smaller ones are raised to it.
MIN_MU = 1e-5


def can_collide(model: mujoco.MjModel) -> bool:
    """Whether any two geoms can make contact: an explicit pair, or contype/conaffinity bits that match
    between geoms of different bodies (the filter MuJoCo applies first)."""
    if model.npair > 0:
        return True
    t, a = model.geom_contype.astype(np.int64), model.geom_conaffinity.astype(np.int64)
    if model.ngeom < 2 or not (t.any() and a.any()):
        return False
    match = ((t[:, None] & a[None, :]) | (a[:, None] & t[None, :])) != 0
    different = model.geom_bodyid[:, None] != model.geom_bodyid[None, :]
    return bool(np.any(match & different))


def has_constraints(model: mujoco.MjModel) -> bool:
    """Whether the constraint solver acts whenever the model moves: contacts, equalities, friction loss (in
    joints or tendons). Joint and tendon limits are constraints too, but only once reached, and most arms set
    ranges they never reach: they are not counted here (docs/scaling_models.md, "Contact")."""
    return (
        can_collide(model)
        or model.neq > 0
        or bool(np.any(model.dof_frictionloss > 0))
        or (model.ntendon > 0 and bool(np.any(model.tendon_frictionloss > 0)))
    )


def inexact_settings(model: mujoco.MjModel, length: float, label: str = "the model") -> list[str]:
    """Each setting of ``model`` (scaled by the length ratio ``length``) that MuJoCo does not scale exactly, in words."""
    out: list[str] = []
    disabled = model.opt.disableflags
    if has_constraints(model) and not disabled & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT:
        if model.opt.tolerance > 0:
            out.append(
                f"{label}: option tolerance {model.opt.tolerance:g} is a stopping test in the model's own units, not scaled: with contacts, "
                "equalities or friction loss acting the two models may stop at different iterates (agreement to about the tolerance, not to rounding); "
                "tolerance=\"0\" (an experiment's simulation.solver_tolerance: 0) runs every iteration on both"
            )
        if model.opt.noslip_iterations > 0 and model.opt.noslip_tolerance > 0:
            out.append(f"{label}: option noslip_tolerance {model.opt.noslip_tolerance:g} is not scaled (noslip_iterations {model.opt.noslip_iterations})")
    if can_collide(model) and not disabled & mujoco.mjtDisableBit.mjDSBL_CONTACT:
        for what, table, n, names in (("geom", model.geom_friction, model.ngeom, mujoco.mjtObj.mjOBJ_GEOM), ("pair", model.pair_friction, model.npair, mujoco.mjtObj.mjOBJ_PAIR)):
            for i in range(n):
                lengths = table[i, 1:] if what == "geom" else table[i, 2:]  # torsional, rolling (a pair: two rolling)
                for value in lengths:
                    small = [v for v in (value, value * length) if 0 < v < MIN_MU]
                    if small:
                        name = mujoco.mj_id2name(model, names, i) or f"#{i}"
                        out.append(
                            f"{label}: {what} '{name}' friction {value:g} (a length: {value * length:g} scaled) is below MuJoCo's floor "
                            f"{MIN_MU:g} in one of the models, which raises it there: set it to 0 or at least {MIN_MU / min(1.0, length):g}"
                        )
                        break
    return out
