"""Natural frequencies of a MuJoCo model linearised at rest (Eq. 3-6).

With gravity off and the actuators passive, small motions about ``qpos0`` obey
``M qdd + K q = 0``; the natural frequencies are ``omega_k = sqrt(lambda_k)`` of the
generalised eigenproblem ``K v = lambda M v``. ``M`` comes from ``mj_fullM``, ``K`` from a
central difference of the passive forces (exact for MuJoCo's linear joint springs).
"""

from __future__ import annotations

import mujoco
import numpy as np

#: Relative size of the position perturbation used to difference the passive forces.
_FD_EPS = 1e-6


def stiffness_and_mass(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """``(K, M)`` at ``qpos0`` with gravity off: ``K = -d qfrc_passive / dq``."""
    m = model.__copy__()
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_GRAVITY
    d = mujoco.MjData(m)
    nv = m.nv
    mujoco.mj_forward(m, d)
    M = np.zeros((nv, nv))
    mujoco.mj_fullM(m, d, M)
    K = np.zeros((nv, nv))
    dq = np.zeros(nv)
    for i in range(nv):
        cols = []
        for sign in (+1.0, -1.0):
            d.qpos[:] = m.qpos0
            d.qvel[:] = 0
            dq[:] = 0
            dq[i] = sign * _FD_EPS
            mujoco.mj_integratePos(m, d.qpos, dq, 1.0)
            mujoco.mj_forward(m, d)
            cols.append(d.qfrc_passive.copy())
        K[:, i] = -(cols[0] - cols[1]) / (2 * _FD_EPS)
    return 0.5 * (K + K.T), M


def natural_frequencies(model: mujoco.MjModel) -> np.ndarray:
    """All natural frequencies in rad/s, ascending (rigid-body modes are 0).

    A model with no stiffness at all (``K = 0``: a rigid arm) has only rigid-body modes; that
    case is answered without the eigensolver (and without importing scipy, 0.2 s of a short run).
    """
    if model.nv == 0:
        return np.zeros(0)
    K, M = stiffness_and_mass(model)
    if not K.any():
        return np.zeros(model.nv)
    import scipy.linalg

    lam = scipy.linalg.eigh(K, M, eigvals_only=True)
    scale = max(float(np.max(np.abs(lam))), 1e-300)
    lam[np.abs(lam) < 1e-9 * scale] = 0.0
    return np.sqrt(np.clip(lam, 0.0, None))
