"""A stable default timestep by construction, and the divergence check.

MuJoCo integrates joint stiffness explicitly with every integrator (``implicit`` and
``implicitfast`` make only damping implicit), so the step must satisfy
``h < c / omega_max`` with ``c = 2`` (Euler, implicit, implicitfast) or ``2.785`` (RK4),
where ``omega_max`` is the model's fastest natural frequency (docs/mujoco_notes.md). The default
is a quarter of that limit, and never coarser than ``1e-3 / Omega`` (a thousand steps per
unit of nondimensional time), so it scales with ``1/Omega`` and two equivalent models get
steps in the ratio of their time scales.

The generated models step with MuJoCo's ``Euler``, which is semi-implicit and integrates joint
damping implicitly, as ``implicitfast`` does; ``implicitfast`` adds only the velocity
derivatives of actuator and fluid forces, and these models have neither (plain torque motors,
no fluid). The two give bit-identical trajectories on every generated model (tested), and
``Euler`` costs less per step: 0-4% on the rigid arm, 10-34% on the flexible link at 6-20
segments (two runs of docs/benchmarks.md).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from equiv_bench.errors import SimulationError

#: Stability limit ``omega_max h`` of each integrator for an undamped linear spring.
STABILITY_LIMIT: dict[str, float] = {"Euler": 2.0, "implicit": 2.0, "implicitfast": 2.0, "RK4": 2.785}
#: Fraction of the stability limit used by the default step.
SAFETY = 0.25
#: Nondimensional step ``Omega h`` used when nothing stiffer limits it.
MAX_TAU_STEP = 1e-3
#: The generated models' integrator (equal to ``implicitfast`` on them, and cheaper; see above).
DEFAULT_INTEGRATOR = "Euler"

BAD_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL)


def stable_limit(omega_max: float, integrator: str = DEFAULT_INTEGRATOR) -> float:
    """Largest stable step ``c / omega_max`` (infinite when nothing is stiff)."""
    return STABILITY_LIMIT[integrator] / omega_max if omega_max > 0 else math.inf


def default_timestep(omega_max: float, Omega: float, integrator: str = DEFAULT_INTEGRATOR) -> float:
    """``min(SAFETY c / omega_max, MAX_TAU_STEP / Omega)`` in seconds."""
    return min(SAFETY * stable_limit(omega_max, integrator), MAX_TAU_STEP / Omega)


def integrator_name(model: mujoco.MjModel) -> str:
    return {
        mujoco.mjtIntegrator.mjINT_EULER: "Euler",
        mujoco.mjtIntegrator.mjINT_RK4: "RK4",
        mujoco.mjtIntegrator.mjINT_IMPLICIT: "implicit",
        mujoco.mjtIntegrator.mjINT_IMPLICITFAST: "implicitfast",
    }.get(model.opt.integrator, DEFAULT_INTEGRATOR)


def stepped_with(model: mujoco.MjModel) -> str:
    """The model's integrator by name, noting explicit damping (``euler_explicit``)."""
    explicit = model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER and model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_EULERDAMP
    return integrator_name(model) + (" (damping explicit)" if explicit else "")


#: MuJoCo's warning texts since :func:`capture_mujoco_warnings` (at most the first 1000).
_MUJOCO_WARNINGS: list[str] = []


def capture_mujoco_warnings() -> None:
    """Keep MuJoCo's warnings (which it would print, and append to MUJOCO_LOG.TXT) for the errors.

    MuJoCo reports an unstable simulation once per warning type and ``MjData``, with the time
    it happened ("... The simulation is unstable. Time = 6.79."); :func:`check_healthy` quotes
    the first one of the run instead of letting it reach the terminal as extra lines.
    """

    def keep(message: str) -> None:
        if len(_MUJOCO_WARNINGS) < 1000:
            _MUJOCO_WARNINGS.append(message)

    mujoco.set_mju_user_warning(keep)


def warnings_mark() -> int:
    """A mark to pass to :func:`check_healthy`: only warnings after it belong to the run."""
    return len(_MUJOCO_WARNINGS)


def disable_autoreset(model: mujoco.MjModel) -> None:
    """Keep a diverged state (NaN) instead of MuJoCo's silent reset, so it can be reported."""
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET


def check_healthy(model: mujoco.MjModel, data: mujoco.MjData, where: str, since: int | None = None) -> None:
    """Raise :class:`SimulationError` if the run diverged (MuJoCo warning or non-finite state).

    The message names the step used, the model's fastest mode and a stable step, and quotes
    MuJoCo's first warning after the mark ``since`` (:func:`warnings_mark`), which gives the time
    it went unstable; the check itself may come later.
    """
    warned = [mujoco.mjtWarning(w).name for w in BAD_WARNINGS if data.warning[w].number > 0]
    finite = bool(np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all())
    if not warned and finite:
        return
    from equiv_bench.models.modes import natural_frequencies

    omega_max = float(natural_frequencies(model).max(initial=0.0))
    integ = integrator_name(model)
    limit = stable_limit(omega_max, integ)
    why = ", ".join(warned) if warned else "non-finite state"
    if since is not None and len(_MUJOCO_WARNINGS) > since:
        why += f"; MuJoCo, at the step it went unstable: {_MUJOCO_WARNINGS[since].strip()}"
    if math.isfinite(limit):
        advice = (
            f"the fastest mode is {omega_max:.6g} rad/s, so {integ} is stable only for steps below {limit:.3g} s; "
            f"use timestep {SAFETY * limit:.3g} s or less"
        )
    else:
        advice = "the model has no stiff mode; the controller or the inputs drive it unstable (try a smaller timestep or gains)"
    raise SimulationError(
        f"{where}: simulation diverged, seen by the check at t = {data.time:.6g} s ({why}) with timestep {model.opt.timestep:.3g} s: {advice}"
    )
